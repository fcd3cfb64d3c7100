/*
 * _dynamic_region: the dynamic region of one acceleration as a polygon's tables, and the
 * check of a CoM batch that shares one acceleration, part of the _kernel extension module
 * (method table in _kernel.c). Python faces: dynamic.DynamicWrench.region and
 * dynamic.one_acceleration_key (robust_equilibrium_ros/dynamic.py, whose module
 * docstring derives the system); numpy twins: DynamicWrench.region_system +
 * tracing.trace_system, and the general path of model.check.
 *
 *   dynamic_region(V, robust, origin, mass, weight, ax, ay, az, height, free_fall,
 *                  max_vertex, xy, out) -> None | (REGION_EMPTY, None, 0)
 *                                          | (REGION_POLYGON, tables, e)
 *   batch_acceleration(coms, accelerations, max_acceleration, xy)
 *                                       -> None | (key, ax, ay, az, height)
 *
 * dynamic_region does what DynamicWrench.region_system, tracing.trace_system (its first
 * start direction, (1, 0)) and polygon.py's from_chain/_closed_polygon do, with the same
 * IEEE operations in the same order (C99 does not contract into FMAs), so the same bits:
 * with F = m a + (0, 0, m |g|), z' = height - o_z and r the robust shift plus
 * (F, -z' F_y, z' F_x, 0),
 *
 *     M = [V_0; V_1; V_2; V_5 + (F_y V_4 + F_x V_3) / F_z],
 *     b = (r_0, r_1, r_2, r_5 + (F_y r_4 + F_x r_3) / F_z) / |F_z|,
 *     L = (|F_z| / F_z) [-V_4; V_3],   offset = o_xy + (r_4, -r_3) / F_z,
 *
 * traced once, the chain moved by the offset, and the tables of its polygon (vertices,
 * unit outward normals, offsets, boundary pieces, rows (a_x, a_y, -b)). Whatever
 * from_chain would have to repair (a short edge, a vertex on a straight edge, an area too
 * small to be sure of the Python test's verdict), and every other outcome (free fall,
 * unbounded, a failed trace, a vertex beyond max_vertex, a value that is not finite) is
 * None: the caller then takes the Python path, which answers (or raises) as before. Given
 * CoMs, it measures their signed distances to the polygon as well, with signed_distance's
 * loop (_distances.c) on those tables: a batch's answer without a SupportPolygon.
 *
 * batch_acceleration is model.check's test for "one acceleration for the whole batch":
 * coms (n, 2 or 3) and accelerations (n, 3) C-contiguous float64, n >= 2, every xy and
 * acceleration finite, no |a| beyond max_acceleration, every row equal (==) to the first,
 * which is not zero, and, with a horizontal acceleration, every height finite and equal
 * to the first. Then it copies the CoMs' xy into xy (n, 2) and returns the region's key,
 * the 32 bytes of the float64s (a_x, a_y, a_z, height) (height 0 without a horizontal
 * acceleration: dynamic.region_keys), and those four numbers. Anything else is None, and
 * the general path answers, or raises with the field's name, as before. No third-party
 * library.
 */
#include "_kernel.h"
#include "_tolerances.h"
#include "_distances.h"
#include "_gil.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* the doubles per vertex of dynamic_region's tables: vertices (2), normals (2),
 * offsets (1), pieces (6), rows (3) */
#define REGION_TABLE_WIDTH 14

/* DynamicWrench.region_system's M (4, n), L (2, n), b (4,), offset (2,) for the
 * acceleration (ax, ay, az) and height: 0 in free fall (|F_z| <= free_fall weight). */
static int region_system(const double *V, Py_ssize_t n, const double *robust,
                         const double *origin, double mass, double weight, double ax,
                         double ay, double az, double height, double free_fall, double *M,
                         double *L, double *b, double *offset)
{
    const double fx = mass * ax, fy = mass * ay, fz = mass * az + weight;
    if (fabs(fz) <= free_fall * weight) return 0;
    const double arm_z = height - origin[2];
    const double r0 = robust[0] + fx, r1 = robust[1] + fy, r2 = robust[2] + fz;
    const double r3 = robust[3] + -arm_z * fy, r4 = robust[4] + arm_z * fx;
    const double r5 = robust[5], scale = fabs(fz), sign = scale / fz;
    const double *V3 = V + 3 * n, *V4 = V + 4 * n, *V5 = V + 5 * n;
    memcpy(M, V, (size_t)(3 * n) * sizeof(double));
    for (Py_ssize_t j = 0; j < n; ++j) {
        M[3 * n + j] = V5[j] + (fy * V4[j] + fx * V3[j]) / fz;
        L[j] = V4[j] * -sign;
        L[n + j] = V3[j] * sign;
    }
    b[0] = r0 / scale;
    b[1] = r1 / scale;
    b[2] = r2 / scale;
    b[3] = (r5 + (fy * r4 + fx * r3) / fz) / scale;
    offset[0] = origin[0] + r4 / fz;
    offset[1] = origin[1] + -r3 / fz;
    return 1;
}

/* polygon.py's _closed_polygon on the chain v (count >= 3, moved by the offset) when it
 * keeps every vertex (no edge of MIN_EDGE_LENGTH or less, no vertex on a straight edge)
 * and its area test is sure to pass: the tables (REGION_TABLE_WIDTH count doubles, each
 * table one after the other) and 1; else 0. work: 3 count doubles. */
static int closed_tables(const double *v, Py_ssize_t count, double *work, double *tables)
{
    double *edges = work, *lengths = work + 2 * count;
    for (Py_ssize_t i = 0; i < count; ++i) {
        const Py_ssize_t j = i + 1 < count ? i + 1 : 0;
        edges[2 * i] = v[2 * j] - v[2 * i];
        edges[2 * i + 1] = v[2 * j + 1] - v[2 * i + 1];
        lengths[i] = hypot(edges[2 * i], edges[2 * i + 1]);
        if (!(lengths[i] > MIN_EDGE_LENGTH)) return 0;
    }
    /* vertex i sits between edges i - 1 and i: one on a straight edge is from_chain's to
     * drop. (Near such a turn |in . out| is about |in| |out|: the sign of the dot
     * product, which numpy sums by einsum, is not in doubt.) */
    for (Py_ssize_t i = 0; i < count; ++i) {
        const double *in = edges + 2 * (i ? i - 1 : count - 1), *out = edges + 2 * i;
        const double cross = in[0] * out[1] - in[1] * out[0];
        const double size = hypot(in[0], in[1]) * hypot(out[0], out[1]);
        if (cross < MIN_TURN * size && in[0] * out[0] + in[1] * out[1] > 0.0) return 0;
    }
    /* twice the area, sum of v_i x e_i: numpy takes two dot products (BLAS, its own
     * order of summation), so the test is taken here only where no order of summation
     * can change its verdict: each sum is within (count + 2) eps of the sum of its
     * terms' magnitudes of the exact value, in both orders */
    double first = 0.0, second = 0.0, size = 0.0;
    for (Py_ssize_t i = 0; i < count; ++i) {
        const double a = v[2 * i] * edges[2 * i + 1], c = v[2 * i + 1] * edges[2 * i];
        first += a;
        second += c;
        size += fabs(a) + fabs(c);
    }
    const double area = first - second;
    const double doubt = 4.0 * ((double)count + 2.0) * DBL_EPSILON * size
                         + 4.0 * DBL_EPSILON * fabs(area);
    if (!(area - doubt > 2.0 * MIN_EDGE_LENGTH * MIN_EDGE_LENGTH)) return 0;
    ring_tables(v, count, edges, lengths, tables);
    return 1;
}

const char dynamic_region_doc[] =
"dynamic_region(V, robust, origin, mass, weight, ax, ay, az, height, free_fall,\n"
"               max_vertex, xy, out) -> None | (code, tables, e)\n\n"
"The CoMs at `height` [m] that balance the acceleration (ax, ay, az) [m/s^2]\n"
"(dynamic.DynamicWrench.region): V (6, n) float64 the wrench generators, robust (6,)\n"
"the robust shift, origin (3,) the moments' origin, mass [kg], weight [N]. code\n"
"REGION_EMPTY (tables None, e 0), or REGION_POLYGON with tables the bytes of e\n"
"vertices (e, 2), normals (e, 2), offsets (e,), pieces (e, 6), rows (e, 3) one after\n"
"the other, as polygon.py's from_chain builds them. None: the Python path decides (free\n"
"fall below free_fall weights, unbounded, a failed trace, a vertex beyond max_vertex\n"
"[m], a chain from_chain repairs, a value that is not finite). xy (N, 2) and out (N,)\n"
"float64, or both None: with a polygon, out receives the signed distances [m] of the\n"
"finite points xy to it, as signed_distance measures them (untouched otherwise).";

/* out[i] = the signed distance of xy[i] (i < count) to the polygon of the tables (e
 * vertices): signed_distance()'s loop (_distances.c) on the same rows and pieces. 0 when
 * out of memory (no exception set: the GIL may be released). */
static int table_distances(const double *tables, Py_ssize_t e, const double *xy,
                           Py_ssize_t count, double *out)
{
    Rows columns;
    columns.e = e;
    columns.ax = (double *)malloc((size_t)(3 * e) * sizeof(double));
    if (columns.ax == NULL) return 0;
    columns.ay = columns.ax + e;
    columns.nb = columns.ay + e;
    columns.unit_normals = 1;
    const double *rows = tables + 11 * e, *pieces = tables + 5 * e;
    for (Py_ssize_t i = 0; i < e; ++i) {
        columns.ax[i] = rows[3 * i];
        columns.ay[i] = rows[3 * i + 1];
        columns.nb[i] = rows[3 * i + 2];
        if (!(fabs(columns.ax[i]) <= 1.0 && fabs(columns.ay[i]) <= 1.0)) columns.unit_normals = 0;
    }
    double xs[DISTANCE_BLOCK], ys[DISTANCE_BLOCK];
    for (Py_ssize_t k = 0; k < count; k += DISTANCE_BLOCK) {
        const int block = count - k < DISTANCE_BLOCK ? (int)(count - k) : DISTANCE_BLOCK;
        for (int l = 0; l < block; ++l) {
            xs[l] = xy[2 * (k + l)];
            ys[l] = xy[2 * (k + l) + 1];
        }
        block_distances(&columns, pieces, e, 1, xs, ys, block, out + k);
    }
    free(columns.ax);
    return 1;
}

PyObject *dynamic_region(PyObject *self, PyObject *args)
{
    PyObject *objects[5];
    double mass, weight, ax, ay, az, height, free_fall, max_vertex;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOddddddddOO", &objects[0], &objects[1], &objects[2], &mass,
                          &weight, &ax, &ay, &az, &height, &free_fall, &max_vertex,
                          &objects[3], &objects[4]))
        return NULL;
    if (!(mass > 0.0) || !isfinite(mass) || !(weight > 0.0) || !isfinite(weight)
        || !(free_fall >= 0.0) || !(max_vertex > 0.0)) {
        PyErr_SetString(PyExc_ValueError,
                        "mass, weight, free_fall, max_vertex: out of range");
        return NULL;
    }
    Py_buffer views[5];
    Py_ssize_t n = 0, points = 0;
    int got = 0;
    PyObject *result = NULL;
    double *system = NULL;
    if (!wrench_views(objects, views, &got, &n)) goto release;
    const int measure = objects[3] != Py_None || objects[4] != Py_None;
    if (measure) {
        if (!array_view(objects[3], "xy", ARRAY_FLOAT64, 2, ARRAY_ANY, 2, 0, &views[3], &points,
                        NULL))
            goto release;
        got = 4;
        if (!array_view(objects[4], "out", ARRAY_FLOAT64, 1, points, 0, ARRAY_WRITABLE,
                        &views[4], NULL, NULL))
            goto release;
        got = 5;
    }
    static const char *const inputs[4] = {"V", "robust", "origin", "xy"};
    for (int i = 0; i < got && i < 4; ++i)
        if (!array_finite((const double *)views[i].buf,
                          views[i].len / (Py_ssize_t)sizeof(double), inputs[i]))
            goto release;
    const double acceleration[4] = {ax, ay, az, height};
    if (!array_all_finite(acceleration, 4)) {
        PyErr_SetString(PyExc_ValueError, "ax, ay, az, height: must be finite");
        goto release;
    }
    system = (double *)malloc((size_t)(6 * n + 6) * sizeof(double));
    if (system == NULL) {
        PyErr_NoMemory();
        goto release;
    }
    {
        double *M = system, *L = M + 4 * n, *b = L + 2 * n, *offset = b + 4;
        if (!region_system((const double *)views[0].buf, n, (const double *)views[1].buf,
                           (const double *)views[2].buf, mass, weight, ax, ay, az, height,
                           free_fall, M, L, b, offset)
            || !array_all_finite(M + 3 * n, n) || !array_all_finite(b, 6)) {
            Py_INCREF(Py_None);         /* free fall, or the Python path's own error */
            result = Py_None;
            goto release;
        }
        /* trace_system's first trace: from (1, 0), its pivot bound, kernel.trace's GIL
         * rule (the system is this call's own memory) */
        const long max_pivots = PIVOTS_PER_COLUMN * (long)(n + 4) + 1000;
        TraceResult trace;
        int ran = tracer_run_released(M, L, b, 4, n, 1.0, 0.0, max_pivots, &trace);
        if (!ran) {
            PyErr_NoMemory();
            goto release;
        }
        if (trace.status == TRACE_EMPTY) {
            free(trace.vertices);
            result = Py_BuildValue("(iOi)", REGION_EMPTY, Py_None, 0);
            goto release;
        }
        const Py_ssize_t count = trace.count;
        int closed = trace.status == TRACE_CLOSED && count >= 3;
        for (Py_ssize_t i = 0; closed && i < 2 * count; ++i)
            if (!(fabs(trace.vertices[i]) <= max_vertex)) closed = 0;
        double *work = closed ? (double *)malloc((size_t)((5 + REGION_TABLE_WIDTH) * count)
                                                 * sizeof(double)) : NULL;
        if (closed && work == NULL) {
            free(trace.vertices);
            PyErr_NoMemory();
            goto release;
        }
        PyObject *tables = NULL;
        if (closed) {
            double *chain = work + 3 * count, *out = chain + 2 * count;
            for (Py_ssize_t i = 0; i < 2 * count; ++i)
                chain[i] = trace.vertices[i] + offset[i % 2];
            closed = array_all_finite(chain, 2 * count) && closed_tables(chain, count, work, out);
            if (closed && measure) {
                PyThreadState *free_gil = gil_release((double)points * (double)count);
                int measured = table_distances(out, count, (const double *)views[3].buf, points,
                                               (double *)views[4].buf);
                gil_take(free_gil);
                if (!measured) {
                    free(work);
                    free(trace.vertices);
                    PyErr_NoMemory();
                    goto release;
                }
            }
            if (closed)
                tables = PyBytes_FromStringAndSize((const char *)out, REGION_TABLE_WIDTH * count
                                                   * (Py_ssize_t)sizeof(double));
        }
        free(work);
        free(trace.vertices);
        if (!closed) {
            Py_INCREF(Py_None);
            result = Py_None;
        } else if (tables != NULL) {
            result = Py_BuildValue("(iNn)", REGION_POLYGON, tables, count);
        }
    }
release:
    free(system);
    array_release(views, got);
    return result;
}

const char dynamic_batch_acceleration_doc[] =
"batch_acceleration(coms, accelerations, max_acceleration, xy) -> None | (key, ax, ay,\n"
"                   az, height)\n\n"
"model.check's one-acceleration batch: coms (n, 2 or 3) and accelerations (n, 3)\n"
"C-contiguous float64 with n >= 2, finite xy and accelerations, none beyond\n"
"max_acceleration [m/s^2], every row equal to the first, which is not zero, and with a\n"
"horizontal acceleration every height finite and equal to the first. Then the CoMs' xy\n"
"are copied into xy (n, 2) float64 and the answer is the 32 bytes of the region key\n"
"(ax, ay, az, height) (height 0.0 without a horizontal acceleration) and those numbers.\n"
"None for anything else (the general path then answers or names the field).";

/* 1 when the batch is one acceleration's (the conditions of the doc string above): the
 * key in key[4], xy written; else 0. coms (n, width), accelerations (n, 3). */
static int one_acceleration(const double *coms, Py_ssize_t width, const double *accelerations,
                            Py_ssize_t n, double max_acceleration, double *xy, double key[4])
{
    const double *first = accelerations;
    for (int c = 0; c < 3; ++c)
        if (!(fabs(first[c]) <= max_acceleration)) return 0;     /* NaN, inf, too large */
    if (first[0] == 0.0 && first[1] == 0.0 && first[2] == 0.0) return 0;   /* static */
    /* a row equal to the finite first one is finite and within the bound as well */
    for (Py_ssize_t i = 1; i < n; ++i) {
        const double *a = accelerations + 3 * i;
        if (a[0] != first[0] || a[1] != first[1] || a[2] != first[2]) return 0;
    }
    const int horizontal = first[0] != 0.0 || first[1] != 0.0;
    if (horizontal && width != 3) return 0;
    const double height = horizontal ? coms[2] : 0.0;
    for (Py_ssize_t i = 0; i < n; ++i) {
        const double *com = coms + width * i;
        if (!isfinite(com[0]) || !isfinite(com[1])) return 0;
        if (horizontal && !(com[2] == height && isfinite(com[2]))) return 0;
        xy[2 * i] = com[0];
        xy[2 * i + 1] = com[1];
    }
    key[0] = first[0];
    key[1] = first[1];
    key[2] = first[2];
    key[3] = height;
    return 1;
}

PyObject *dynamic_batch_acceleration(PyObject *self, PyObject *args)
{
    PyObject *coms_object, *accelerations_object, *xy_object;
    double max_acceleration;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOdO", &coms_object, &accelerations_object,
                          &max_acceleration, &xy_object))
        return NULL;
    Py_buffer views[3];
    int got = 0;
    Py_ssize_t n = 0, width = 0;
    PyObject *result = NULL;
    if (!batch_views(coms_object, accelerations_object, views, &got, &n, &width) || n < 2
        || !(max_acceleration >= 0.0))
        goto none;
    if (!array_view(xy_object, "xy", ARRAY_FLOAT64, 2, n, 2, ARRAY_WRITABLE, &views[2], NULL,
                    NULL))
        goto release;
    got = 3;
    {
        double key[4];
        if (!one_acceleration((const double *)views[0].buf, width,
                              (const double *)views[1].buf, n, max_acceleration,
                              (double *)views[2].buf, key))
            goto none;
        PyObject *tag = PyBytes_FromStringAndSize((const char *)key, sizeof key);
        if (tag != NULL)
            result = Py_BuildValue("(Ndddd)", tag, key[0], key[1], key[2], key[3]);
        goto release;
    }
none:
    Py_INCREF(Py_None);
    result = Py_None;
release:
    array_release(views, got);
    return result;
}
