/*
 * _ipr_kernel: IPR's bookkeeping in C99, part of the _kernel extension module (method
 * table in _kernel.c, declarations in _kernel.h; its LP (9) is _dual_simplex.c).
 *
 *   clip_outer(vertices, kinds, nx, ny, offset, kind, tolerance, out_vertices, out_kinds)
 *       Y_out cut by one half-plane, edges labelled (methods/incremental.py)
 *   chord_region(vertices, kinds, snap, slack, out_normals, out_offsets, out_corners)
 *       the chord rule of Section III-B and its polygon (methods/ipr.py)
 *   beyond_bounds(normals, offsets, points, tolerance, out)
 *       CoMs beyond a tight bound of Y_out: certainly not in equilibrium
 *   settle(distance, normals, offsets, points, tolerance, equilibrium, margin, undecided)
 *       the verdicts and margins of the CoMs that need no LP: in Y_in, or beyond a
 *       tight bound of Y_out (the rest are undecided)
 *
 * Paper: Del Prete, Tonneau, Mansard, "Fast Algorithms to Test Robust Static Equilibrium
 * for Legged Robots", ICRA 2016, Section III. Each function is the exact twin of a numpy
 * one kept in the tests (test/ipr_twins.py), operation for operation, so that verdicts
 * do not move. The Python wrapper (kernel.py) validates and documents the inputs; this
 * file still checks every shape, dtype and value it reads, so no input can make it read
 * or write out of bounds. No third-party library.
 */
#include "_kernel.h"
#include "_tolerances.h"
#include "_gil.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

/* ------------------------------------------------------------------ clip_outer() */

const char ipr_clip_outer_doc[] =
"clip_outer(vertices, kinds, nx, ny, offset, kind, tolerance, out_vertices, out_kinds)\n"
"    -> (count, case)\n\n"
"Y_out (CCW vertices (v, 2), v >= 1, kinds (v,) int64: edge i runs from vertex i to\n"
"i + 1) intersected with { c : (nx, ny) . c <= offset }; the new polygon's count\n"
"vertices and kinds go to out_vertices (cap, 2) / out_kinds (cap,), cap >= v + 2.\n"
"case 0: the line runs along edges (their kind improves), 1: it touches a vertex\n"
"(kept as a zero-length edge), 2: every vertex outside (rounding noise), 3: a cut.";

PyObject *ipr_clip_outer(PyObject *self, PyObject *args)
{
    PyObject *vertices_object, *kinds_object, *out_vertices_object, *out_kinds_object;
    double nx, ny, offset, tolerance;
    long kind;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOdddldOO", &vertices_object, &kinds_object, &nx, &ny,
                          &offset, &kind, &tolerance, &out_vertices_object, &out_kinds_object))
        return NULL;
    Py_buffer views[4];
    int got = 0;
    Py_ssize_t v = 0, capacity = 0;
    PyObject *result = NULL;
    if (!array_view(vertices_object, "vertices", ARRAY_FLOAT64, 2, ARRAY_ANY, 2, ARRAY_LIMITED,
                    &views[0], &v, NULL)) return NULL;
    got = 1;
    if (!array_view(kinds_object, "kinds", ARRAY_INT64, 1, v, 0, ARRAY_LIMITED, &views[1], NULL,
                    NULL)) goto release;
    got = 2;
    if (!array_view(out_vertices_object, "out_vertices", ARRAY_FLOAT64, 2, ARRAY_ANY, 2,
                    ARRAY_LIMITED | ARRAY_WRITABLE, &views[2], &capacity, NULL))
        goto release;
    got = 3;
    if (!array_view(out_kinds_object, "out_kinds", ARRAY_INT64, 1, capacity, 0,
                    ARRAY_LIMITED | ARRAY_WRITABLE, &views[3], NULL, NULL))
        goto release;
    got = 4;
    {
        const double *vertex = (const double *)views[0].buf;
        const int64_t *kinds = (const int64_t *)views[1].buf;
        double *out = (double *)views[2].buf;
        int64_t *out_kinds = (int64_t *)views[3].buf;
        if (v < 1) {
            PyErr_SetString(PyExc_ValueError, "vertices: at least one");
            goto release;
        }
        if (capacity < v + 2) {
            PyErr_SetString(PyExc_ValueError, "out_vertices: needs room for v + 2 vertices");
            goto release;
        }
        if (!array_finite(vertex, 2 * v, "vertices")) goto release;
        if (!isfinite(nx) || !isfinite(ny) || !isfinite(offset)) {
            PyErr_SetString(PyExc_ValueError, "half-plane: contains NaN or inf");
            goto release;
        }
        if (!(tolerance >= 0.0) || !isfinite(tolerance)) {
            PyErr_SetString(PyExc_ValueError, "tolerance: must be finite and >= 0");
            goto release;
        }
        if (kind < EDGE_REAL || kind > EDGE_BOX) {
            PyErr_SetString(PyExc_ValueError, "kind: must be 0, 1 or 2");
            goto release;
        }
        for (Py_ssize_t i = 0; i < v; ++i)
            if (kinds[i] < EDGE_REAL || kinds[i] > EDGE_BOX) {
                PyErr_SetString(PyExc_ValueError, "kinds: must be 0, 1 or 2");
                goto release;
            }
        /* value_i = n . v_i - offset: > tolerance outside */
        Py_ssize_t outside_count = 0, largest = 0, smallest = 0;
        for (Py_ssize_t i = 0; i < v; ++i) {
            double value = vertex[2 * i] * nx + vertex[2 * i + 1] * ny - offset;
            if (value > tolerance) ++outside_count;
            double best_large = vertex[2 * largest] * nx + vertex[2 * largest + 1] * ny - offset;
            double best_small = vertex[2 * smallest] * nx + vertex[2 * smallest + 1] * ny - offset;
            if (value > best_large) largest = i;
            if (value < best_small) smallest = i;
        }
#define VALUE(i) (vertex[2 * (i)] * nx + vertex[2 * (i) + 1] * ny - offset)
        Py_ssize_t count;
        int clip_case;
        if (outside_count == 0) {
            int along = 0;
            for (Py_ssize_t i = 0; i < v; ++i) {
                Py_ssize_t next = (i + 1) % v;
                if (fabs(VALUE(i)) <= tolerance && fabs(VALUE(next)) <= tolerance) along = 1;
            }
            if (along) {
                /* the bound runs along edges: they carry the better-known kind */
                for (Py_ssize_t i = 0; i < v; ++i) {
                    Py_ssize_t next = (i + 1) % v;
                    out[2 * i] = vertex[2 * i];
                    out[2 * i + 1] = vertex[2 * i + 1];
                    out_kinds[i] = kinds[i];
                    if (fabs(VALUE(i)) <= tolerance && fabs(VALUE(next)) <= tolerance
                        && kind < kinds[i])
                        out_kinds[i] = kind;
                }
                count = v;
                clip_case = CLIP_ALONG;
            } else {
                /* the bound passes through vertex `largest`: a zero-length edge there */
                Py_ssize_t w = 0;
                for (Py_ssize_t i = 0; i < v; ++i) {
                    out[2 * w] = vertex[2 * i];
                    out[2 * w + 1] = vertex[2 * i + 1];
                    if (i == largest) {
                        out_kinds[w] = kind;
                        ++w;
                        out[2 * w] = vertex[2 * i];
                        out[2 * w + 1] = vertex[2 * i + 1];
                    }
                    out_kinds[w] = kinds[i];
                    ++w;
                }
                count = v + 1;
                clip_case = CLIP_TOUCH;
            }
        } else if (outside_count == v) {
            /* only rounding noise does this: Y lies inside every bound */
            for (int k = 0; k < 3; ++k) {
                out[2 * k] = vertex[2 * smallest];
                out[2 * k + 1] = vertex[2 * smallest + 1];
            }
            out_kinds[0] = kinds[smallest];
            out_kinds[1] = kind;
            out_kinds[2] = kinds[(smallest + v - 1) % v];
            count = 3;
            clip_case = CLIP_ALL_OUTSIDE;
        } else {
            /* the run of outside vertices first..last (cyclic) is replaced by the two
             * points where the line crosses the edges before..first and last..after */
            Py_ssize_t first = -1, last = -1;
            for (Py_ssize_t i = 0; i < v && first < 0; ++i)
                if (VALUE(i) > tolerance && !(VALUE((i + v - 1) % v) > tolerance)) first = i;
            for (Py_ssize_t i = 0; i < v && last < 0; ++i)
                if (VALUE(i) > tolerance && !(VALUE((i + 1) % v) > tolerance)) last = i;
            Py_ssize_t before = (first + v - 1) % v, after = (last + 1) % v;
            double value_before = VALUE(before), value_first = VALUE(first);
            double value_last = VALUE(last), value_after = VALUE(after);
            double t_entry = value_before / (value_before - value_first);
            double t_leave = value_last / (value_last - value_after);
            Py_ssize_t keep = ((before - after) % v + v) % v + 1;
            for (Py_ssize_t k = 0; k < keep; ++k) {
                Py_ssize_t i = (after + k) % v;
                out[2 * k] = vertex[2 * i];
                out[2 * k + 1] = vertex[2 * i + 1];
                if (k < keep - 1) out_kinds[k] = kinds[i];
            }
            for (int axis = 0; axis < 2; ++axis) {
                out[2 * keep + axis] = vertex[2 * before + axis]
                    + t_entry * (vertex[2 * first + axis] - vertex[2 * before + axis]);
                out[2 * (keep + 1) + axis] = vertex[2 * last + axis]
                    + t_leave * (vertex[2 * after + axis] - vertex[2 * last + axis]);
            }
            out_kinds[keep - 1] = kinds[before];
            out_kinds[keep] = kind;
            out_kinds[keep + 1] = kinds[last];
            count = keep + 2;
            clip_case = CLIP_CUT;
        }
#undef VALUE
        result = Py_BuildValue("(ni)", count, clip_case);
    }
release:
    array_release(views, got);
    return result;
}

/* ------------------------------------------------------------------ chord_region() */

const char ipr_chord_region_doc[] =
"chord_region(vertices, kinds, snap, slack, out_normals, out_offsets, out_corners)\n"
"    -> (chords, corners)\n\n"
"The chord rule of Section III-B on Y_out (CCW vertices (v, 2), kinds (v,) int64):\n"
"vertices closer than snap [m] to their predecessor are made equal, then chord i joins\n"
"v_i and v_{i+2}, its half-plane on the side away from v_{i+1}. chords: how many\n"
"half-planes went to out_normals (v, 2) / out_offsets (v,) (0: the rule does not apply:\n"
"fewer than 5 vertices, a BOX edge, two TOUCHED edges in a row, or no chord of positive\n"
"length). corners: their polygon from consecutive intersections in out_corners (v, 2),\n"
"0 when chords < 3, -1 when those intersections are not the polygon (nearly parallel\n"
"chords, or a corner beyond another chord by more than slack [m]).";

PyObject *ipr_chord_region(PyObject *self, PyObject *args)
{
    PyObject *objects[5];
    double snap, slack_tolerance;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOddOOO", &objects[0], &objects[1], &snap, &slack_tolerance,
                          &objects[2], &objects[3], &objects[4]))
        return NULL;
    Py_buffer views[5];
    int got = 0;
    Py_ssize_t v = 0;
    PyObject *result = NULL;
    if (!array_view(objects[0], "vertices", ARRAY_FLOAT64, 2, ARRAY_ANY, 2, ARRAY_LIMITED,
                    &views[0], &v, NULL)) return NULL;
    got = 1;
    if (!array_view(objects[1], "kinds", ARRAY_INT64, 1, v, 0, ARRAY_LIMITED, &views[1], NULL,
                    NULL)) goto release;
    got = 2;
    if (!array_view(objects[2], "out_normals", ARRAY_FLOAT64, 2, v, 2,
                    ARRAY_LIMITED | ARRAY_WRITABLE, &views[2], NULL, NULL)) goto release;
    got = 3;
    if (!array_view(objects[3], "out_offsets", ARRAY_FLOAT64, 1, v, 0,
                    ARRAY_LIMITED | ARRAY_WRITABLE, &views[3], NULL, NULL)) goto release;
    got = 4;
    if (!array_view(objects[4], "out_corners", ARRAY_FLOAT64, 2, v, 2,
                    ARRAY_LIMITED | ARRAY_WRITABLE, &views[4], NULL, NULL)) goto release;
    got = 5;
    {
        const double *vertex = (const double *)views[0].buf;
        const int64_t *kinds = (const int64_t *)views[1].buf;
        double *normals = (double *)views[2].buf, *offsets = (double *)views[3].buf;
        double *corners = (double *)views[4].buf;
        if (!array_finite(vertex, 2 * v, "vertices")) goto release;
        if (!(snap >= 0.0) || !isfinite(snap) || !(slack_tolerance >= 0.0)
            || !isfinite(slack_tolerance)) {
            PyErr_SetString(PyExc_ValueError, "snap, slack: must be finite and >= 0");
            goto release;
        }
        for (Py_ssize_t i = 0; i < v; ++i)
            if (kinds[i] < EDGE_REAL || kinds[i] > EDGE_BOX) {
                PyErr_SetString(PyExc_ValueError, "kinds: must be 0, 1 or 2");
                goto release;
            }
        Py_ssize_t chords = 0, corner_count = 0;
        int usable = v >= 5;
        for (Py_ssize_t i = 0; i < v && usable; ++i) {
            /* every edge needs a point of Y: no far box left, no two virtual edges in a
             * row (they may cut Y's crossing of their lines off) */
            if (kinds[i] == EDGE_BOX) usable = 0;
            if (kinds[i] == EDGE_TOUCHED && kinds[(i + 1) % v] == EDGE_TOUCHED) usable = 0;
        }
        if (usable) {
            /* snap: a run of vertices each within snap of its predecessor becomes its
             * first vertex; the last run joins the first if it ends that close to it */
            double *snapped = corners;       /* scratch: corners are written after */
            Py_ssize_t anchor = 0, last_start = 0;
            snapped[0] = vertex[0];
            snapped[1] = vertex[1];
            for (Py_ssize_t i = 1; i < v; ++i) {
                double dx = vertex[2 * i] - vertex[2 * (i - 1)];
                double dy = vertex[2 * i + 1] - vertex[2 * (i - 1) + 1];
                if (sqrt(dx * dx + dy * dy) > snap) {
                    anchor = i;
                    last_start = i;
                }
                snapped[2 * i] = vertex[2 * anchor];
                snapped[2 * i + 1] = vertex[2 * anchor + 1];
            }
            double dx = snapped[2 * (v - 1)] - snapped[0];
            double dy = snapped[2 * (v - 1) + 1] - snapped[1];
            if (sqrt(dx * dx + dy * dy) <= snap)
                for (Py_ssize_t i = last_start; i < v; ++i) {
                    snapped[2 * i] = snapped[0];
                    snapped[2 * i + 1] = snapped[1];
                }
            /* chord i: from v_i to v_{i+2}; outward normal (chord_y, -chord_x) / length */
            for (Py_ssize_t i = 0; i < v; ++i) {
                Py_ssize_t j = (i + 2) % v;
                double cx = snapped[2 * j] - snapped[2 * i];
                double cy = snapped[2 * j + 1] - snapped[2 * i + 1];
                double length = sqrt(cx * cx + cy * cy);
                if (!(length > 0.0)) continue;
                double ax = cy / length, ay = -cx / length;
                normals[2 * chords] = ax;
                normals[2 * chords + 1] = ay;
                offsets[chords] = ax * snapped[2 * i] + ay * snapped[2 * i + 1];
                ++chords;
            }
        }
        if (chords >= 3) {
            /* corner i: chord line i meets line i + 1 (Cramer's rule, lines.py) */
            corner_count = chords;
            for (Py_ssize_t i = 0; i < chords && corner_count > 0; ++i) {
                Py_ssize_t j = (i + 1) % chords;
                double a1x = normals[2 * i], a1y = normals[2 * i + 1], b1 = offsets[i];
                double a2x = normals[2 * j], a2y = normals[2 * j + 1], b2 = offsets[j];
                double det = a1x * a2y - a1y * a2x;
                if (fabs(det) < CHORD_PARALLEL_TOL) {
                    corner_count = -1;
                    break;
                }
                corners[2 * i] = (b1 * a2y - b2 * a1y) / det;
                corners[2 * i + 1] = (a1x * b2 - a2x * b1) / det;
            }
            for (Py_ssize_t i = 0; i < chords && corner_count > 0; ++i)
                for (Py_ssize_t k = 0; k < chords; ++k) {
                    double slack = corners[2 * i] * normals[2 * k]
                        + corners[2 * i + 1] * normals[2 * k + 1] - offsets[k];
                    if (!(slack <= slack_tolerance)) {
                        corner_count = -1;
                        break;
                    }
                }
        }
        result = Py_BuildValue("(nn)", chords, corner_count);
    }
release:
    array_release(views, got);
    return result;
}

/* ------------------------------------------------------------------ beyond_bounds() */

const char ipr_beyond_bounds_doc[] =
"beyond_bounds(normals, offsets, points, tolerance, out) -> count\n\n"
"out[i] = some bound k has normals[k] . points[i] - offsets[k] > tolerance (the point\n"
"is beyond a tight bound of Y_out, so not in equilibrium). normals: (k, 2) float64,\n"
"offsets: (k,), points: (n, 2), out: (n,) bool. count: how many are beyond.";

PyObject *ipr_beyond_bounds(PyObject *self, PyObject *args)
{
    PyObject *objects[4];
    double tolerance;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOdO", &objects[0], &objects[1], &objects[2], &tolerance,
                          &objects[3]))
        return NULL;
    Py_buffer views[4];
    int got = 0;
    Py_ssize_t k = 0, n = 0;
    PyObject *result = NULL;
    if (!array_view(objects[0], "normals", ARRAY_FLOAT64, 2, ARRAY_ANY, 2, ARRAY_LIMITED,
                    &views[0], &k, NULL)) return NULL;
    got = 1;
    if (!array_view(objects[1], "offsets", ARRAY_FLOAT64, 1, k, 0, ARRAY_LIMITED, &views[1], NULL,
                    NULL)) goto release;
    got = 2;
    if (!array_view(objects[2], "points", ARRAY_FLOAT64, 2, ARRAY_ANY, 2, ARRAY_LIMITED, &views[2],
                    &n, NULL)) goto release;
    got = 3;
    if (!array_view(objects[3], "out", ARRAY_BOOL, 1, n, 0, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[3], NULL, NULL)) goto release;
    got = 4;
    {
        const double *normals = (const double *)views[0].buf;
        const double *offsets = (const double *)views[1].buf;
        const double *points = (const double *)views[2].buf;
        unsigned char *out = (unsigned char *)views[3].buf;
        if (!array_finite(normals, 2 * k, "normals") || !array_finite(offsets, k, "offsets")
            || !array_finite(points, 2 * n, "points"))
            goto release;
        if (isnan(tolerance)) {
            PyErr_SetString(PyExc_ValueError, "tolerance: NaN");
            goto release;
        }
        Py_ssize_t beyond = 0;
        PyThreadState *released = gil_release((double)n * (double)k);
        for (Py_ssize_t i = 0; i < n; ++i) {
            unsigned char flag = 0;
            double x = points[2 * i], y = points[2 * i + 1];
            for (Py_ssize_t j = 0; j < k && !flag; ++j)
                if (x * normals[2 * j] + y * normals[2 * j + 1] - offsets[j] > tolerance) flag = 1;
            out[i] = flag;
            beyond += flag;
        }
        gil_take(released);
        result = PyLong_FromSsize_t(beyond);
    }
release:
    array_release(views, got);
    return result;
}

/* ------------------------------------------------------------------ settle() */

const char ipr_settle_doc[] =
"settle(distance, normals, offsets, points, tolerance, equilibrium, margin, undecided)\n"
"    -> count\n\n"
"The decision of the incremental methods for CoMs that need no LP. distance: (n,)\n"
"signed distance [m] of each point to Y_in (-inf while Y_in is empty, +inf for the\n"
"whole plane; NaN refused);\n"
"normals (k, 2), offsets (k,): the tight bounds of Y_out; points: (n, 2).\n"
"distance >= -tolerance: in Y_in, equilibrium, margin max(distance, 0); else beyond a\n"
"tight bound (by more than tolerance): not in equilibrium, margin min(distance, 0);\n"
"else undecided (margin = distance). Writes equilibrium (n,) bool, margin (n,),\n"
"undecided (n,) bool; count: how many are undecided.";

PyObject *ipr_settle(PyObject *self, PyObject *args)
{
    PyObject *objects[7];
    double tolerance;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOdOOO", &objects[0], &objects[1], &objects[2],
                          &objects[3], &tolerance, &objects[4], &objects[5], &objects[6]))
        return NULL;
    Py_buffer views[7];
    int got = 0;
    Py_ssize_t n = 0, k = 0;
    PyObject *result = NULL;
    if (!array_view(objects[0], "distance", ARRAY_FLOAT64, 1, ARRAY_ANY, 0, ARRAY_LIMITED,
                    &views[0], &n, NULL)) return NULL;
    got = 1;
    if (!array_view(objects[1], "normals", ARRAY_FLOAT64, 2, ARRAY_ANY, 2, ARRAY_LIMITED,
                    &views[1], &k, NULL)) goto release;
    got = 2;
    if (!array_view(objects[2], "offsets", ARRAY_FLOAT64, 1, k, 0, ARRAY_LIMITED, &views[2], NULL,
                    NULL)) goto release;
    got = 3;
    if (!array_view(objects[3], "points", ARRAY_FLOAT64, 2, n, 2, ARRAY_LIMITED, &views[3], NULL,
                    NULL)) goto release;
    got = 4;
    if (!array_view(objects[4], "equilibrium", ARRAY_BOOL, 1, n, 0, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[4], NULL, NULL)) goto release;
    got = 5;
    if (!array_view(objects[5], "margin", ARRAY_FLOAT64, 1, n, 0, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[5], NULL, NULL)) goto release;
    got = 6;
    if (!array_view(objects[6], "undecided", ARRAY_BOOL, 1, n, 0, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[6], NULL, NULL)) goto release;
    got = 7;
    {
        const double *distance = (const double *)views[0].buf;
        const double *normals = (const double *)views[1].buf;
        const double *offsets = (const double *)views[2].buf;
        const double *points = (const double *)views[3].buf;
        unsigned char *equilibrium = (unsigned char *)views[4].buf;
        double *margin = (double *)views[5].buf;
        unsigned char *undecided = (unsigned char *)views[6].buf;
        if (!array_finite(normals, 2 * k, "normals") || !array_finite(offsets, k, "offsets")
            || !array_finite(points, 2 * n, "points"))
            goto release;
        for (Py_ssize_t i = 0; i < n; ++i)
            if (isnan(distance[i])) {
                PyErr_SetString(PyExc_ValueError, "distance: NaN");
                goto release;
            }
        if (!(tolerance >= 0.0) || !isfinite(tolerance)) {
            PyErr_SetString(PyExc_ValueError, "tolerance: must be finite and >= 0");
            goto release;
        }
        Py_ssize_t open_count = 0;
        PyThreadState *released = gil_release((double)n * (double)k);
        for (Py_ssize_t i = 0; i < n; ++i) {
            double d = distance[i];
            if (d >= -tolerance) {              /* in Y_in, a subset of Y */
                equilibrium[i] = 1;
                margin[i] = d > 0.0 ? d : 0.0;
                undecided[i] = 0;
                continue;
            }
            int beyond = 0;
            double x = points[2 * i], y = points[2 * i + 1];
            for (Py_ssize_t j = 0; j < k && !beyond; ++j)
                if (x * normals[2 * j] + y * normals[2 * j + 1] - offsets[j] > tolerance)
                    beyond = 1;
            equilibrium[i] = 0;
            margin[i] = d < 0.0 ? d : 0.0;
            undecided[i] = (unsigned char)!beyond;
            open_count += !beyond;
        }
        gil_take(released);
        result = PyLong_FromSsize_t(open_count);
    }
release:
    array_release(views, got);
    return result;
}
