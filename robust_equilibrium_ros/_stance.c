/*
 * _stance: a stance's set-up in C99, part of the _kernel extension module (method table
 * in _kernel.c, declarations in _kernel.h).
 *
 *   support_system(points, normals, tangents, bitangents, friction, generators, offsets,
 *                  weight, origin, M, L, b, offset)      pp's system of a ContactSet
 *   stance_polygon(points, normals, friction, mass, tangents, gravity, generators, emax,
 *                  mode)      raw arrays -> checks -> frames -> system -> trace -> tables
 *
 * The Python wrappers (kernel.py, methods/direct.py) document the inputs; this file
 * checks every shape, dtype, stride and value it reads, with the messages of the
 * Python checks it stands in for (contacts.ContactSet), so no input can make it read or
 * write out of bounds. No third-party library.
 */
#include "_kernel.h"
#include "_tolerances.h"
#include "_gil.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* pp's tracing system of a validated stance (the docstring of support_system below):
 * M (4, n), L (2, n), b (4,), offset (2,) with n = k generators. */
static void fill_support_system(const double *points, const double *normals,
                                const double *tangents, const double *bitangents,
                                const double *friction, Py_ssize_t k, int generators,
                                const double *offsets, double weight, const double *origin,
                                double *M, double *L, double *b, double *c0)
{
    const Py_ssize_t n = k * generators;
    double net[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    /* cos and sin of phi_j once per generator (up to 256; beyond, per column) */
    double cosines[256], sines[256];
    for (int j = 0; j < generators && j < 256; ++j) {
        const double phi = GENERATOR_PHASE + 2.0 * M_PI_VALUE * j / generators;
        cosines[j] = cos(phi);
        sines[j] = sin(phi);
    }
    for (Py_ssize_t i = 0; i < k; ++i) {
        const double *nrm = normals + 3 * i, *t1 = tangents + 3 * i, *t2 = bitangents + 3 * i;
        const double ax = points[3 * i] - origin[0], ay = points[3 * i + 1] - origin[1];
        const double az = points[3 * i + 2] - origin[2];
        const double mu = friction[i], scale = 1.0 / sqrt(1.0 + mu * mu);
        for (int j = 0; j < generators; ++j) {
            const double phi = GENERATOR_PHASE + 2.0 * M_PI_VALUE * j / generators;
            const double c = j < 256 ? cosines[j] : cos(phi), s = j < 256 ? sines[j] : sin(phi);
            const double gx = (nrm[0] + mu * (c * t1[0] + s * t2[0])) * scale;
            const double gy = (nrm[1] + mu * (c * t1[1] + s * t2[1])) * scale;
            const double gz = (nrm[2] + mu * (c * t1[2] + s * t2[2])) * scale;
            const Py_ssize_t col = i * generators + j;
            M[col] = gx;
            M[n + col] = gy;
            M[2 * n + col] = gz;
            M[3 * n + col] = ax * gy - ay * gx;             /* moment z */
            L[col] = -(az * gx - ax * gz);                  /* -moment y */
            L[n + col] = ay * gz - az * gy;                 /* moment x */
        }
        const double *l = offsets + 3 * i;
        net[0] += l[0];
        net[1] += l[1];
        net[2] += l[2];
        net[3] += ay * l[2] - az * l[1];
        net[4] += az * l[0] - ax * l[2];
        net[5] += ax * l[1] - ay * l[0];
    }
    double d[6];
    for (int r = 0; r < 6; ++r) d[r] = -net[r];
    d[2] += weight;
    d[3] -= weight * origin[1];
    d[4] += weight * origin[0];
    b[0] = d[0] / weight;
    b[1] = d[1] / weight;
    b[2] = d[2] / weight;
    b[3] = d[5] / weight;
    c0[0] = d[4] / weight;
    c0[1] = -d[3] / weight;
}

/* ------------------------------------------------------------------ support_system() */

const char kernel_support_system_doc[] =
"support_system(points, normals, tangents, bitangents, friction, generators, offsets,\n"
"               weight, origin, M, L, b, offset) -> None\n\n"
"Fill pp's tracing system Y = offset + {L beta : M beta = b, beta >= 0} of a stance\n"
"(tracing.py derives it from eqs. (2)-(3)): k contact points (k, 3) with orthonormal\n"
"frames (normals, tangents, bitangents), pyramid coefficients friction (k,), m\n"
"generators g_ij = (n + mu (cos phi_j t1 + sin phi_j t2)) / sqrt(1 + mu^2), phi_j =\n"
"pi/4 + 2 pi j / m, robust apex shifts offsets (k, 3) [N], weight W = m|g| [N], moments\n"
"about origin (3,) [m]. Outputs (C-contiguous float64, written): M (4, k m) = rows fx fy\n"
"fz tz of the generators' wrenches, L (2, k m) = (-ty, tx), b (4,) and offset (2,) from\n"
"d = (0, 0, W, 0, 0, 0) - A l - D_xy o, divided by W.";

PyObject *kernel_support_system(PyObject *self, PyObject *args)
{
    PyObject *objects[13];
    int generators;
    double weight;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOOiOdOOOOO", &objects[0], &objects[1], &objects[2],
                          &objects[3], &objects[4], &generators, &objects[5], &weight,
                          &objects[6], &objects[7], &objects[8], &objects[9], &objects[10]))
        return NULL;
    Py_buffer views[11];
    int got = 0;
    PyObject *result = NULL;
    Py_ssize_t k = -1;
    if (!array_view(objects[0], "points", ARRAY_FLOAT64, 2, ARRAY_ANY, 3, 0, &views[0], &k,
                    NULL))
        return NULL;
    got = 1;
    if (k < 1 || k > STANCE_MAX_POINTS || generators < 3 || generators > STANCE_MAX_GENERATORS
        || k * (Py_ssize_t)generators > STANCE_MAX_COLUMNS || !(weight > 0.0)
        || !isfinite(weight)) {
        PyErr_SetString(PyExc_ValueError,
                        "points, generators, weight: need 1..1e5 points, 3..1e5 generators, "
                        "weight > 0");
        goto release;
    }
    const Py_ssize_t n = k * generators;
    /* (rows, columns) of each array; a 1-D one has `rows` entries */
    const char *names[11] = {"points", "normals", "tangents", "bitangents", "friction",
                             "offsets", "origin", "M", "L", "b", "offset"};
    const int ndims[11] = {2, 2, 2, 2, 1, 2, 1, 2, 2, 1, 1};
    const Py_ssize_t rows[11] = {k, k, k, k, k, k, 3, 4, 2, 4, 2};
    const Py_ssize_t columns[11] = {3, 3, 3, 3, 0, 3, 0, n, n, 0, 0};
    for (; got < 11; ++got)
        if (!array_view(objects[got], names[got], ARRAY_FLOAT64, ndims[got], rows[got],
                        columns[got], got >= 7 ? ARRAY_WRITABLE : 0, &views[got], NULL, NULL))
            goto release;
    const double *points = views[0].buf, *normals = views[1].buf, *tangents = views[2].buf;
    const double *bitangents = views[3].buf, *friction = views[4].buf;
    const double *offsets = views[5].buf, *origin = views[6].buf;
    double *M = views[7].buf, *L = views[8].buf, *b = views[9].buf, *c0 = views[10].buf;
    if (!array_all_finite(points, 3 * k) || !array_all_finite(normals, 3 * k)
        || !array_all_finite(tangents, 3 * k) || !array_all_finite(bitangents, 3 * k)
        || !array_all_finite(friction, k) || !array_all_finite(offsets, 3 * k)
        || !array_all_finite(origin, 3)) {
        PyErr_SetString(PyExc_ValueError, "stance arrays: must be finite");
        goto release;
    }
    for (Py_ssize_t i = 0; i < k; ++i)
        if (!(friction[i] > 0.0)) {
            PyErr_SetString(PyExc_ValueError, "friction: coefficients must be > 0");
            goto release;
        }
    fill_support_system(points, normals, tangents, bitangents, friction, k, generators,
                        offsets, weight, origin, M, L, b, c0);
    Py_INCREF(Py_None);
    result = Py_None;
release:
    for (int i = 0; i < got; ++i) PyBuffer_Release(&views[i]);
    return result;
}


/* ------------------------------------------------------------------ stance_polygon() */

static Py_ssize_t element_count(const Py_buffer *view)
{
    return view->len / 8;
}


/* The ring's edges v_{i+1} - v_i and their lengths; the shortest length. */
static double ring_edges(const double *v, Py_ssize_t count, double *edges, double *lengths)
{
    double shortest = HUGE_VAL;
    for (Py_ssize_t i = 0; i < count; ++i) {
        const Py_ssize_t j = i + 1 < count ? i + 1 : 0;
        edges[2 * i] = v[2 * j] - v[2 * i];
        edges[2 * i + 1] = v[2 * j + 1] - v[2 * i + 1];
        lengths[i] = hypot(edges[2 * i], edges[2 * i + 1]);
        if (lengths[i] < shortest) shortest = lengths[i];
    }
    return shortest;
}

/* polygon.py's _closed_polygon on the chain (count, 2), first half: rounding-level
 * duplicates merged, points on straight edges dropped, into v (room for count points),
 * the edges and lengths of the compacted ring left in work (3 count doubles: edges from
 * work, lengths from work + 2 count, for the chain's count). The vertex count
 * e, or 0 where the chain has no area (then polygon.py makes the segment or point). */
static Py_ssize_t compact_ring(const double *chain, Py_ssize_t count, double *v, double *work)
{
    double *edges = work, *lengths = work + 2 * count;
    if (count < 3) return 0;
    memcpy(v, chain, (size_t)(2 * count) * sizeof(double));
    if (ring_edges(v, count, edges, lengths) <= MIN_EDGE_LENGTH) {
        Py_ssize_t kept = 1;             /* each vertex against its original predecessor */
        double previous[2] = {v[0], v[1]};
        for (Py_ssize_t i = 1; i < count; ++i) {
            const double x = v[2 * i], y = v[2 * i + 1];
            if (hypot(x - previous[0], y - previous[1]) > MIN_EDGE_LENGTH) {
                v[2 * kept] = x;
                v[2 * kept + 1] = y;
                kept += 1;
            }
            previous[0] = x;
            previous[1] = y;
        }
        if (kept > 1 && hypot(v[2 * kept - 2] - v[0], v[2 * kept - 1] - v[1]) <= MIN_EDGE_LENGTH)
            kept -= 1;
        count = kept;
        if (count < 3) return 0;
        ring_edges(v, count, edges, lengths);
    }
    {   /* vertex i sits between edges i - 1 and i: drop it where they run straight on */
        Py_ssize_t kept = 0;
        double first_in[2] = {edges[2 * count - 2], edges[2 * count - 1]};
        for (Py_ssize_t i = 0; i < count; ++i) {
            const double *in = i ? edges + 2 * (i - 1) : first_in, *out = edges + 2 * i;
            const double cross = in[0] * out[1] - in[1] * out[0];
            const double size = hypot(in[0], in[1]) * hypot(out[0], out[1]);
            const int on_edge = cross < MIN_TURN * size && in[0] * out[0] + in[1] * out[1] > 0.0;
            lengths[i] = on_edge;          /* reused as the mask until the edges are redone */
        }
        for (Py_ssize_t i = 0; i < count; ++i)
            if (lengths[i] == 0.0) {
                v[2 * kept] = v[2 * i];
                v[2 * kept + 1] = v[2 * i + 1];
                kept += 1;
            }
        if (kept < count) {
            count = kept;
            if (count < 3) return 0;
        }
        ring_edges(v, count, edges, lengths);
    }
    double area = 0.0;
    for (Py_ssize_t i = 0; i < count; ++i)
        area += v[2 * i] * edges[2 * i + 1] - v[2 * i + 1] * edges[2 * i];
    if (area <= 2 * MIN_EDGE_LENGTH * MIN_EDGE_LENGTH) return 0;
    return count;
}

/* The second half (_kernel.h): the tables of the compacted ring v (count, 2) with the
 * edges and lengths compact_ring left, into out (14 count doubles). */
void ring_tables(const double *v, Py_ssize_t count, const double *edges,
                        const double *lengths, double *out)
{
    double *vertices = out, *normals = out + 2 * count, *offsets = out + 4 * count;
    double *pieces = out + 5 * count, *rows = out + 11 * count;
    memcpy(vertices, v, (size_t)(2 * count) * sizeof(double));
    for (Py_ssize_t i = 0; i < count; ++i) {
        double *piece = pieces + 6 * i;
        piece[0] = v[2 * i];
        piece[1] = v[2 * i + 1];
        piece[2] = edges[2 * i] / lengths[i];
        piece[3] = edges[2 * i + 1] / lengths[i];
        piece[4] = 0.0;
        piece[5] = lengths[i];
        normals[2 * i] = piece[3];
        normals[2 * i + 1] = -piece[2];
        offsets[i] = normals[2 * i] * v[2 * i] + normals[2 * i + 1] * v[2 * i + 1];
        rows[3 * i] = normals[2 * i];
        rows[3 * i + 1] = normals[2 * i + 1];
        rows[3 * i + 2] = -offsets[i];
    }
}

/* hull.py's convex_hull (Andrew's monotone chain, strict left turns) of k points' xy
 * (stride 3) into out (room for 2 k points while the chains are built; at most k hull
 * vertices, counter-clockwise); its vertex count. */
static Py_ssize_t convex_hull(const double *points, Py_ssize_t k, Py_ssize_t *order,
                              double *out)
{
    for (Py_ssize_t i = 0; i < k; ++i) order[i] = i;
    for (Py_ssize_t i = 1; i < k; ++i) {     /* stable insertion sort by (x, y): k is small */
        Py_ssize_t moving = order[i], j = i;
        const double x = points[3 * moving], y = points[3 * moving + 1];
        while (j > 0) {
            const double px = points[3 * order[j - 1]], py = points[3 * order[j - 1] + 1];
            if (!(px > x || (px == x && py > y))) break;
            order[j] = order[j - 1];
            j -= 1;
        }
        order[j] = moving;
    }
    if (k <= 2) {
        for (Py_ssize_t i = 0; i < k; ++i) {
            out[2 * i] = points[3 * order[i]];
            out[2 * i + 1] = points[3 * order[i] + 1];
        }
        return k;
    }
    Py_ssize_t count = 0;
    for (int pass = 0; pass < 2; ++pass) {    /* lower chain, then upper */
        const Py_ssize_t start = count;
        for (Py_ssize_t s = 0; s < k; ++s) {
            const Py_ssize_t i = order[pass == 0 ? s : k - 1 - s];
            const double x = points[3 * i], y = points[3 * i + 1];
            while (count - start >= 2) {
                const double ax = out[2 * count - 4], ay = out[2 * count - 3];
                const double bx = out[2 * count - 2], by = out[2 * count - 1];
                if ((bx - ax) * (y - ay) - (by - ay) * (x - ax) > 0.0) break;
                count -= 1;
            }
            out[2 * count] = x;
            out[2 * count + 1] = y;
            count += 1;
        }
        count -= 1;                            /* each chain's last point starts the next */
    }
    return count;
}

const char kernel_stance_polygon_doc[] =
"stance_polygon(points, normals, friction, mass, tangents, gravity, generators, emax,\n"
"               mode) -> None or (code, buffer, k, v, c, pivots)\n\n"
"From raw arrays to the exact support polygon in one call (methods/direct.py): the\n"
"stance's checks with ContactSet's ValueError messages, unit normals, tangents (given,\n"
"or the default rule), bitangents, then for pp (mode 0 inner, 1 outer pyramids) the\n"
"robust apex shifts, pp's system M, L, b (support_system), phase 1 and the trace from\n"
"(1, 0), and for qf (mode 2) the hull of the points' xy; then the polygon's tables.\n"
"None: an argument is no float64 C-contiguous array or plain number (the Python path\n"
"takes it). buffer (float64, exactly this long): points, normals, tangents, bitangents\n"
"(k, 3), friction (k,), then by code: 0 the polygon's c = v rows of vertices (c, 2),\n"
"normals (c, 2), offsets (c,), pieces (c, 6), rows (c, 3) = (normal, -offset); 2 the\n"
"traced or hull chain (v, 2) (c = v); 3 pp's system M (4, km), L (2, km), b (4,),\n"
"offset (2,). code: 0 polygon, 1 empty, 2 chain only (no area), 3 trace in Python\n"
"(unbounded, or numerical trouble), 4 qf: not quasi-flat.";

/* The stance's arrays, checked in ContactSet's order with its messages; 1, 0 with a
 * ValueError set, -1 to fall back. */
typedef struct {
    Py_buffer views[4];          /* points, normals, friction (if an array), tangents */
    int held[4];
    Py_ssize_t k;
    double friction_value, mass, gravity;
} StanceInput;

static void release_input(StanceInput *in)
{
    for (int i = 0; i < 4; ++i)
        if (in->held[i]) PyBuffer_Release(&in->views[i]);
}

static int check_stance(StanceInput *in, PyObject *points, PyObject *normals,
                        PyObject *friction, PyObject *mass, PyObject *tangents,
                        PyObject *gravity)
{
    char got[200], want[200];
    Py_buffer *p = &in->views[0], *nv = &in->views[1], *f = &in->views[2], *t = &in->views[3];
    if (!(in->held[0] = array_float64_or_fallback(points, p))) return -1;
    if (!(in->held[1] = array_float64_or_fallback(normals, nv))) return -1;
    if (!array_plain_number(friction, &in->friction_value)
        && !(in->held[2] = array_float64_or_fallback(friction, f))) return -1;
    if (!array_plain_number(mass, &in->mass) || !array_plain_number(gravity, &in->gravity)) return -1;
    if (tangents != Py_None && !(in->held[3] = array_float64_or_fallback(tangents, t))) return -1;
    const double *pts = p->buf;
    if (!array_all_finite(pts, element_count(p))) {
        PyErr_SetString(PyExc_ValueError, "points: contains NaN or inf");
        return 0;
    }
    if (p->ndim != 2 || p->shape[1] != 3) {
        array_shape_text(p, got, sizeof got);
        PyErr_Format(PyExc_ValueError, "points: expected shape (k, 3), got %s", got);
        return 0;
    }
    const Py_ssize_t k = in->k = p->shape[0];
    if (k == 0) {
        PyErr_SetString(PyExc_ValueError, "points: a stance needs at least one contact point");
        return 0;
    }
    for (Py_ssize_t i = 0; i < 3 * k; ++i)
        if (fabs(pts[i]) > MAX_COORDINATE) {
            PyErr_SetString(PyExc_ValueError, "points: coordinates beyond 1e+06 m from the "
                            "frame's origin; express the stance in a local frame");
            return 0;
        }
    if (!array_all_finite(nv->buf, element_count(nv))) {
        PyErr_SetString(PyExc_ValueError, "normals: contains NaN or inf");
        return 0;
    }
    if (nv->ndim != 2 || nv->shape[0] != k || nv->shape[1] != 3) {
        array_shape_text(p, want, sizeof want);
        array_shape_text(nv, got, sizeof got);
        PyErr_Format(PyExc_ValueError, "normals: expected shape %s, got %s", want, got);
        return 0;
    }
    for (Py_ssize_t i = 0; i < k; ++i) {
        const double *n = (const double *)nv->buf + 3 * i;
        if (sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) < MIN_NORMAL_NORM) {
            PyErr_Format(PyExc_ValueError, "normals: row %zd has zero length", i);
            return 0;
        }
    }
    if (in->held[2]) {
        if (!array_all_finite(f->buf, element_count(f))) {
            PyErr_SetString(PyExc_ValueError, "friction: contains NaN or inf");
            return 0;
        }
        if (f->ndim == 0) {
            in->friction_value = *(const double *)f->buf;
        } else if (f->ndim != 1 || f->shape[0] != k) {
            array_shape_text(f, got, sizeof got);
            PyErr_Format(PyExc_ValueError, "friction: expected a scalar or shape (%zd,), got %s",
                         k, got);
            return 0;
        }
    } else if (!isfinite(in->friction_value)) {
        PyErr_SetString(PyExc_ValueError, "friction: contains NaN or inf");
        return 0;
    }
    int positive = 1;
    if (in->held[2] && f->ndim == 1) {
        for (Py_ssize_t i = 0; i < k; ++i)
            if (!(((const double *)f->buf)[i] > 0.0)) positive = 0;
    } else {
        positive = in->friction_value > 0.0;
    }
    if (!positive) {
        PyErr_SetString(PyExc_ValueError, "friction: coefficients must be > 0");
        return 0;
    }
    const char *scalar_names[2] = {"mass", "gravity"};
    const double scalars[2] = {in->mass, in->gravity};
    for (int s = 0; s < 2; ++s) {
        if (!isfinite(scalars[s])) {
            PyErr_Format(PyExc_ValueError, "%s: contains NaN or inf", scalar_names[s]);
            return 0;
        }
        if (!(scalars[s] > 0.0)) {
            PyErr_SetString(PyExc_ValueError, s == 0 ? "mass: must be > 0 kg"
                            : "gravity: must be > 0 m/s^2");
            return 0;
        }
    }
    if (in->held[3]) {
        if (!array_all_finite(t->buf, element_count(t))) {
            PyErr_SetString(PyExc_ValueError, "tangents: contains NaN or inf");
            return 0;
        }
        if (t->ndim != 2 || t->shape[0] != k || t->shape[1] != 3) {
            array_shape_text(nv, want, sizeof want);
            array_shape_text(t, got, sizeof got);
            PyErr_Format(PyExc_ValueError, "tangents: expected shape %s, got %s", want, got);
            return 0;
        }
    }
    return 1;
}

/* Unit normals, tangents (given: projected on the normal's plane; else the default rule
 * of contacts.default_tangents), bitangents n x t and friction into the buffer's first
 * 13 k values; 0 with a ValueError (a tangent along its normal). */
static int contact_frames(const StanceInput *in, double *out)
{
    const Py_ssize_t k = in->k;
    const double *pts = in->views[0].buf, *raw = in->views[1].buf;
    double *points = out, *normals = out + 3 * k, *tangents = out + 6 * k;
    double *bitangents = out + 9 * k, *friction = out + 12 * k;
    memcpy(points, pts, (size_t)(3 * k) * sizeof(double));
    for (Py_ssize_t i = 0; i < k; ++i) {
        const double *r = raw + 3 * i;
        double *n = normals + 3 * i, *t = tangents + 3 * i, *b = bitangents + 3 * i;
        const double norm = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
        n[0] = r[0] / norm;
        n[1] = r[1] / norm;
        n[2] = r[2] / norm;
        if (in->held[3]) {
            const double *g = (const double *)in->views[3].buf + 3 * i;
            const double along = g[0] * n[0] + g[1] * n[1] + g[2] * n[2];
            t[0] = g[0] - along * n[0];
            t[1] = g[1] - along * n[1];
            t[2] = g[2] - along * n[2];
            const double size = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
            if (size < MIN_TANGENT_NORM) {
                PyErr_Format(PyExc_ValueError,
                             "tangents: row %zd is zero or parallel to its normal", i);
                return 0;
            }
            t[0] /= size;
            t[1] /= size;
            t[2] /= size;
        } else {
            /* t1 = normalize(n x e_y), or normalize(n x e_x) when n is nearly along e_y */
            t[0] = n[1] * 0.0 - n[2] * 1.0;
            t[1] = n[2] * 0.0 - n[0] * 0.0;
            t[2] = n[0] * 1.0 - n[1] * 0.0;
            double size = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
            if (size < TANGENT_RULE_SWITCH) {
                t[0] = n[1] * 0.0 - n[2] * 0.0;
                t[1] = n[2] * 1.0 - n[0] * 0.0;
                t[2] = n[0] * 0.0 - n[1] * 1.0;
                size = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
            }
            t[0] /= size;
            t[1] /= size;
            t[2] /= size;
        }
        b[0] = n[1] * t[2] - n[2] * t[1];
        b[1] = n[2] * t[0] - n[0] * t[2];
        b[2] = n[0] * t[1] - n[1] * t[0];
        friction[i] = in->held[2] && in->views[2].ndim == 1
                      ? ((const double *)in->views[2].buf)[i] : in->friction_value;
    }
    return 1;
}

/* Up to this many chain vertices the polygon's work space is on the stack. */
#define STACK_VERTICES 128

/* (code, buffer, k, v, c, pivots), or NULL */
static PyObject *stance_answer(int code, PyObject *buffer, Py_ssize_t k, Py_ssize_t count,
                               long pivots)
{
    PyObject *items[6] = {PyLong_FromLong(code), buffer, PyLong_FromSsize_t(k),
                          PyLong_FromSsize_t(count), PyLong_FromSsize_t(count),
                          PyLong_FromLong(pivots)};
    Py_INCREF(buffer);
    PyObject *answer = NULL;
    if (items[0] && items[2] && items[3] && items[4] && items[5]) answer = PyTuple_New(6);
    if (answer == NULL) {
        for (int i = 0; i < 6; ++i) Py_XDECREF(items[i]);
        return NULL;
    }
    for (int i = 0; i < 6; ++i) PyTuple_SET_ITEM(answer, i, items[i]);
    return answer;
}

/* METH_FASTCALL with PyArg_ParseTuple's "OOOOOOidi" conversions (its per-call cost
 * counts on a build of ~10 us) */
PyObject *kernel_stance_polygon(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 9) {
        PyErr_Format(PyExc_TypeError, "stance_polygon() takes exactly 9 arguments (%zd given)",
                     nargs);
        return NULL;
    }
    PyObject *points = args[0], *normals = args[1], *friction = args[2], *mass = args[3];
    PyObject *tangents = args[4], *gravity = args[5];
    int generators, mode;
    if (!array_int_argument(args[6], &generators)) return NULL;
    const double emax = PyFloat_AsDouble(args[7]);
    if (emax == -1.0 && PyErr_Occurred()) return NULL;
    if (!array_int_argument(args[8], &mode)) return NULL;
    if (generators < 3 || generators > STANCE_MAX_GENERATORS || mode < STANCE_PP_INNER
        || mode > STANCE_QF || !isfinite(emax)
        || emax < 0.0) {
        PyErr_SetString(PyExc_ValueError, "generators, emax, mode: need 3..1e5 generators, "
                        "a finite emax >= 0 and mode 0, 1 or 2");
        return NULL;
    }
    StanceInput in;
    memset(&in, 0, sizeof in);
    PyObject *result = NULL, *buffer = NULL;
    double *out = NULL, *heap_ring = NULL, *traced = NULL;
    int checked = check_stance(&in, points, normals, friction, mass, tangents, gravity);
    if (checked <= 0) {
        release_input(&in);
        if (checked < 0) Py_RETURN_NONE;
        return NULL;
    }
    const Py_ssize_t k = in.k, n = mode == STANCE_QF ? 0 : k * (Py_ssize_t)generators;
    if (n > STANCE_MAX_COLUMNS) {
        release_input(&in);
        Py_RETURN_NONE;
    }
    const double weight = in.mass * in.gravity;
    if (mode != STANCE_QF && emax > MAX_EMAX_PER_WEIGHT * weight) {
        char message[300];             /* PyErr_Format has no %g */
        snprintf(message, sizeof message, "emax: %g N is more than %g times the robot's "
                 "weight (%g N); the robust shift d - A l cannot be computed in float64 "
                 "that far out", emax, MAX_EMAX_PER_WEIGHT, weight);
        PyErr_SetString(PyExc_ValueError, message);
        release_input(&in);
        return NULL;
    }
    const long max_pivots = PIVOTS_PER_COLUMN * (n + 4) + 1000;
    /* scratch, compact (a new stance's work touches few cache lines): the frames, pp's
     * system, then the shifts and pyramids (4 k) or the hull's chains (2 k + 2 points)
     * and its sort order (k) */
    const Py_ssize_t frames = 13 * k, system = mode == STANCE_QF ? 0 : 6 * n + 6;
    const Py_ssize_t extra = mode == STANCE_QF ? 2 * (2 * k + 2) + k : 4 * k;
    out = (double *)malloc((size_t)(frames + system + extra) * sizeof(double));
    if (out == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    if (!contact_frames(&in, out)) goto done;
    const double *pts = out, *nrm = out + 3 * k, *tan = out + 6 * k, *bit = out + 9 * k;
    const double *mu = out + 12 * k;
    double *work = out + frames + system;
    const double *chain = NULL;
    int code = STANCE_POLYGON;
    Py_ssize_t count = 0;
    long pivots = 0;
    if (mode == STANCE_QF) {
        for (Py_ssize_t i = 0; i < k; ++i)
            if (!(nrm[3 * i + 2] >= 1.0 / sqrt(1.0 + mu[i] * mu[i]) - QUASI_FLAT_SLACK))
                code = STANCE_NOT_FLAT;
        if (code == STANCE_POLYGON) {
            count = convex_hull(pts, k, (Py_ssize_t *)(work + 2 * (2 * k + 2)), work);
            chain = work;
        }
    } else {
        /* robust apex shifts l_i = emax (sqrt 2 + mu_i) / mu_i n_i (Section V-B, inner
         * mu), the pyramids' coefficients (outer: mu / cos(pi / m)), the moment origin:
         * the points' mean rounded to a multiple of 8 m (wrench.py) */
        double *shifts = work, *pyramid = work + 3 * k, origin[3] = {0.0, 0.0, 0.0};
        for (Py_ssize_t i = 0; i < k; ++i) {
            const double scale = emax * (sqrt(2.0) + mu[i]) / mu[i];
            for (int c = 0; c < 3; ++c) {
                shifts[3 * i + c] = scale * nrm[3 * i + c];
                origin[c] += pts[3 * i + c];
            }
            pyramid[i] = mode == STANCE_PP_OUTER ? mu[i] / cos(M_PI_VALUE / generators)
                                                 : mu[i];
        }
        for (int c = 0; c < 3; ++c) origin[c] = ORIGIN_GRID * nearbyint(origin[c] / k / ORIGIN_GRID);
        double *M = out + frames, *L = M + 4 * n, *b = L + 2 * n, *offset = b + 4;
        fill_support_system(pts, nrm, tan, bit, pyramid, k, generators, shifts, weight,
                            origin, M, L, b, offset);
        TraceResult trace;
        /* on this call's own arrays (malloc'ed above); the work as in trace() */
        PyThreadState *released = gil_release(6.0 * (double)n * (double)n);
        int ran = tracer_run(M, L, b, 4, n, 1.0, 0.0, max_pivots, &trace);
        gil_take(released);
        if (!ran) {
            PyErr_NoMemory();
            goto done;
        }
        traced = trace.vertices;
        pivots = trace.pivots;
        if (trace.status == TRACE_EMPTY) {
            code = STANCE_EMPTY;
        } else if (trace.status != TRACE_CLOSED) {
            code = STANCE_TRACE;
        } else {
            count = trace.count;
            for (Py_ssize_t i = 0; i < 2 * count; ++i) {
                if (fabs(traced[i]) > MAX_VERTEX_DISTANCE) code = STANCE_TRACE;
                traced[i] += offset[i % 2];
            }
            chain = traced;
        }
    }
    /* the polygon: its ring compacted into ring (count points) with its edges and lengths
     * (3 count), on the stack for small chains */
    double stack_ring[5 * STACK_VERTICES], *ring = stack_ring;
    Py_ssize_t vertices = 0;
    if (code == STANCE_POLYGON) {
        if (count > STACK_VERTICES) {
            ring = heap_ring = (double *)malloc((size_t)(5 * count) * sizeof(double));
            if (ring == NULL) {
                PyErr_NoMemory();
                goto done;
            }
        }
        vertices = compact_ring(chain, count, ring, ring + 2 * count);
        if (vertices == 0) code = STANCE_CHAIN;
    }
    {   /* the answer, exactly as long as its code needs: frames, then the code's part */
        const Py_ssize_t tail = code == STANCE_POLYGON ? 14 * vertices
                                : code == STANCE_CHAIN ? 2 * count
                                : code == STANCE_TRACE ? system : 0;
        buffer = PyBytes_FromStringAndSize(NULL, (frames + tail) * (Py_ssize_t)sizeof(double));
        if (buffer == NULL) goto done;
        double *to = (double *)PyBytes_AS_STRING(buffer);
        memcpy(to, out, (size_t)frames * sizeof(double));
        to += frames;
        if (code == STANCE_POLYGON) {
            ring_tables(ring, vertices, ring + 2 * count, ring + 4 * count, to);
            count = vertices;
        } else if (code == STANCE_CHAIN) {
            memcpy(to, chain, (size_t)(2 * count) * sizeof(double));
        } else if (code == STANCE_TRACE) {
            memcpy(to, out + frames, (size_t)system * sizeof(double));
        }
        if (code != STANCE_POLYGON && code != STANCE_CHAIN) count = 0;
        result = stance_answer(code, buffer, k, count, pivots);
    }
done:
    Py_XDECREF(buffer);
    free(out);
    free(heap_ring);
    free(traced);
    release_input(&in);
    return result;
}
