/*
 * _kernel: the exact support polygon's C99 kernels, and the module's method table.
 *
 *   signed_distance(rows, pieces, points, aligned, out)   exact signed distances
 *   answer_query(...)      the node's whole answer to a CoM query on a polygon
 *
 * The tracer (trace) is _tracer.c, a stance's set-up (support_system, stance_polygon)
 * _stance.c, IPR's pieces _ipr_kernel.c (declared in _kernel.h).
 * The Python wrapper (robust_equilibrium_ros/kernel.py) validates and documents the
 * inputs; this file still checks every shape, dtype, stride and value it reads, so no
 * input can make it read or write out of bounds. No third-party library.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "_kernel.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>


/* ------------------------------------------------------------------ argument checks */

/* A C-contiguous float64 buffer: (rows, columns) when ndim is 2, (columns,) when 1. */
int kernel_get_matrix(PyObject *object, const char *name, Py_buffer *view, int ndim,
                      Py_ssize_t rows, Py_ssize_t columns, int writable)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(object, view, flags) != 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s: expected a C-contiguous%s float64 array", name,
                     writable ? " writable" : "");
        return 0;
    }
    const char *format = view->format ? view->format : "B";
    if (view->itemsize != (Py_ssize_t)sizeof(double)
        || !(strcmp(format, "d") == 0 || strcmp(format, "<d") == 0
             || strcmp(format, "=d") == 0)) {
        PyErr_Format(PyExc_ValueError, "%s: expected float64 values", name);
        PyBuffer_Release(view);
        return 0;
    }
    Py_ssize_t expected_rows = ndim == 2 ? rows : columns;
    if (view->ndim != ndim || view->shape == NULL || view->shape[0] != expected_rows
        || (ndim == 2 && view->shape[1] != columns)) {
        PyErr_Format(PyExc_ValueError, "%s: wrong shape", name);
        PyBuffer_Release(view);
        return 0;
    }
    if (view->len != expected_rows * (ndim == 2 ? columns : 1) * (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "%s: buffer size does not match its shape", name);
        PyBuffer_Release(view);
        return 0;
    }
    return 1;
}

int kernel_all_finite(const double *values, Py_ssize_t count)
{
    for (Py_ssize_t i = 0; i < count; ++i)
        if (!isfinite(values[i])) return 0;
    return 1;
}

#define MAX_ROWS 6
#define MAX_COLUMNS 100000

/* ------------------------------------------------------------------ trace() */

static const char kernel_trace_doc[] =
"trace(M, L, b, dx, dy, max_pivots) -> (status, vertices, ray, pivots, passes)\n\n"
"Boundary of { L beta : M beta = b, beta >= 0 }, traced counter-clockwise from the\n"
"vertex that maximizes (dx, dy) . L beta. M: (p, n) float64, 1 <= p <= 6; L: (2, n);\n"
"b: (p,). status: 0 closed, 1 open (ends in ray), 2 unbounded at the start direction\n"
"(ray only), 3 empty, <0 numerical failure (-1 pivot limit, -2 singular basis, -3\n"
"lost feasibility). vertices: bytes of (v, 2) float64; ray: (x, y); pivots: simplex\n"
"pivots (phase 1 included); passes: pricing passes over the columns.";

static PyObject *kernel_trace(PyObject *self, PyObject *args)
{
    PyObject *m_object, *l_object, *b_object;
    double dx, dy;
    long max_pivots;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOddl", &m_object, &l_object, &b_object, &dx, &dy,
                          &max_pivots))
        return NULL;
    if (!(isfinite(dx) && isfinite(dy)) || hypot(dx, dy) < 1e-300) {
        PyErr_SetString(PyExc_ValueError, "direction: must be finite and non-zero");
        return NULL;
    }
    if (max_pivots < 1 || max_pivots > 10000000L) {
        PyErr_SetString(PyExc_ValueError, "max_pivots: expected 1..10000000");
        return NULL;
    }
    Py_buffer m_view, l_view, b_view;
    if (PyObject_GetBuffer(m_object, &m_view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "M: expected a C-contiguous float64 array");
        return NULL;
    }
    if (m_view.ndim != 2 || m_view.shape == NULL) {
        PyBuffer_Release(&m_view);
        PyErr_SetString(PyExc_ValueError, "M: expected a 2-D array");
        return NULL;
    }
    Py_ssize_t p = m_view.shape[0], n = m_view.shape[1];
    PyBuffer_Release(&m_view);
    if (p < 1 || p > MAX_ROWS || n < 1 || n > MAX_COLUMNS) {
        PyErr_Format(PyExc_ValueError, "M: shape (%zd, %zd) outside (1..%d, 1..%d)", p, n,
                     MAX_ROWS, MAX_COLUMNS);
        return NULL;
    }
    if (!kernel_get_matrix(m_object, "M", &m_view, 2, p, n, 0)) return NULL;
    if (!kernel_get_matrix(l_object, "L", &l_view, 2, 2, n, 0)) {
        PyBuffer_Release(&m_view);
        return NULL;
    }
    if (!kernel_get_matrix(b_object, "b", &b_view, 1, 0, p, 0)) {
        PyBuffer_Release(&m_view);
        PyBuffer_Release(&l_view);
        return NULL;
    }
    const double *M = (const double *)m_view.buf, *L = (const double *)l_view.buf;
    const double *b = (const double *)b_view.buf;
    PyObject *result = NULL;
    if (!kernel_all_finite(M, p * n) || !kernel_all_finite(L, 2 * n)
        || !kernel_all_finite(b, p)) {
        PyErr_SetString(PyExc_ValueError, !kernel_all_finite(M, p * n) ? "M: contains NaN or inf"
                        : !kernel_all_finite(L, 2 * n) ? "L: contains NaN or inf"
                        : "b: contains NaN or inf");
        goto release;
    }
    {
        TraceResult out;
        if (!tracer_run(M, L, b, (int)p, n, dx, dy, max_pivots, &out)) goto release;
        Py_ssize_t count = out.status >= 0 && out.status != TRACE_EMPTY ? out.count : 0;
        PyObject *vertices = PyBytes_FromStringAndSize((const char *)out.vertices,
                                                       count * 2 * (Py_ssize_t)sizeof(double));
        if (vertices != NULL)
            result = Py_BuildValue("(iN(dd)ll)", out.status, vertices, out.ray[0], out.ray[1],
                                   out.pivots, out.passes);
        free(out.vertices);
    }
release:
    PyBuffer_Release(&m_view);
    PyBuffer_Release(&l_view);
    PyBuffer_Release(&b_view);
    return result;
}

/* ------------------------------------------------------------------ signed_distance() */

/* The offset (px, py) from the nearest point of a piece to (cx, cy). */
static void piece_offset(const double *piece, double cx, double cy, double *px, double *py)
{
    double dx = cx - piece[0], dy = cy - piece[1];
    double t = dx * piece[2] + dy * piece[3];
    if (t < piece[4]) t = piece[4];
    if (t > piece[5]) t = piece[5];
    *px = dx - t * piece[2];
    *py = dy - t * piece[3];
}

/* Squared distance to a piece, or -1 where the square could overflow (then the caller
 * measures with hypot). */
static double piece_square(const double *piece, double cx, double cy)
{
    double px, py;
    piece_offset(piece, cx, cy, &px, &py);
    if (fabs(px) < 1e150 && fabs(py) < 1e150) return px * px + py * py;
    return -1.0;
}

static double piece_distance(const double *piece, double cx, double cy)
{
    double px, py;
    piece_offset(piece, cx, cy, &px, &py);
    /* sqrt is several times cheaper than hypot; hypot only where squares overflow */
    if (fabs(px) < 1e150 && fabs(py) < 1e150) return sqrt(px * px + py * py);
    return hypot(px, py);
}

/* The region's rows in columns (a_x, a_y, -b), so that the per-point loop over them is a
 * plain vectorizable reduction. */
typedef struct {
    double *ax, *ay, *nb;
    Py_ssize_t e;
} Rows;

static int rows_in_columns(const double *rows, Py_ssize_t e, Rows *out)
{
    out->e = e;
    out->ax = (double *)malloc((size_t)(3 * (e > 0 ? e : 1)) * sizeof(double));
    if (out->ax == NULL) {
        PyErr_NoMemory();
        return 0;
    }
    out->ay = out->ax + e;
    out->nb = out->ay + e;
    for (Py_ssize_t i = 0; i < e; ++i) {
        out->ax[i] = rows[3 * i];
        out->ay[i] = rows[3 * i + 1];
        out->nb[i] = rows[3 * i + 2];
    }
    return 1;
}

/* The exterior distance of (cx, cy), which violates row worst_row by worst > 0 (the
 * most, first such row): the distance to the nearest boundary piece. */
static double exterior_distance(const double *pieces, Py_ssize_t q, int aligned, double cx,
                                double cy, double worst, Py_ssize_t worst_row)
{
    double nearest = HUGE_VAL;
    if (aligned && q > 5) {
        /* the nearest boundary point lies on the most violated row's piece or at one of
         * its ends. The distance to that piece is an upper bound and the violation a lower
         * bound of the true distance: equal, it is exact (the foot of the perpendicular
         * lies inside the piece). Otherwise the nearest point is a vertex, and the two
         * neighbours on each side are measured too, for rounding where rows nearly agree.
         * Squared distances, one square root (the same minimum: sqrt is monotone and
         * correctly rounded) */
        const double bound = worst * (1.0 + 1e-12);
        double square = piece_square(pieces + 6 * worst_row, cx, cy);
        if (square >= 0.0 && bound < 1e150) {
            if (square <= bound * bound) {
                nearest = sqrt(square);
                if (nearest <= bound) return nearest;
            }
            double least = square;
            for (Py_ssize_t s = -2; s <= 2 && least >= 0.0; ++s) {
                Py_ssize_t i = worst_row + s;
                i = i < 0 ? i + q : i >= q ? i - q : i;
                double candidate = piece_square(pieces + 6 * i, cx, cy);
                least = candidate < 0.0 ? -1.0 : candidate < least ? candidate : least;
            }
            if (least >= 0.0) return sqrt(least);
        }
        nearest = piece_distance(pieces + 6 * worst_row, cx, cy);   /* huge: hypot */
        if (nearest <= worst * (1.0 + 1e-12)) return nearest;
        for (Py_ssize_t s = -2; s <= 2; ++s) {
            Py_ssize_t i = worst_row + s;
            i = i < 0 ? i + q : i >= q ? i - q : i;
            double distance = piece_distance(pieces + 6 * i, cx, cy);
            if (distance < nearest) nearest = distance;
        }
    } else {
        double least = HUGE_VAL;           /* squared distances, one square root */
        for (Py_ssize_t i = 0; i < q && least >= 0.0; ++i) {
            double candidate = piece_square(pieces + 6 * i, cx, cy);
            least = candidate < 0.0 ? -1.0 : candidate < least ? candidate : least;
        }
        if (least >= 0.0) return sqrt(least);
        for (Py_ssize_t i = 0; i < q; ++i) {   /* squares would overflow: hypot */
            double distance = piece_distance(pieces + 6 * i, cx, cy);
            if (distance < nearest) nearest = distance;
        }
    }
    return nearest;
}

/* Points measured together: the loop over the rows runs once per block, each row's
 * violation computed for the block's points side by side (independent lanes, selects of
 * doubles: the compiler vectorizes it), instead of one max reduction per point. */
#define DISTANCE_BLOCK 32

/* out[l] = signed distance of (xs[l], ys[l]), l < count <= DISTANCE_BLOCK (the region
 * checked by the caller: e >= 1, q >= 1, q == e when aligned). Inside it is the smallest
 * slack -max_i (a_i . c - b_i); outside minus the exterior distance. The same operations
 * as one point at a time: the largest violation, its first row. */
KERNEL_COLUMN_LOOP static void block_distances(const Rows *rows, const double *pieces,
                                               Py_ssize_t q, int aligned, const double *xs,
                                               const double *ys, int count, double *out)
{
    const Py_ssize_t e = rows->e;
    const double *ax = rows->ax, *ay = rows->ay, *nb = rows->nb;
    double x[DISTANCE_BLOCK], y[DISTANCE_BLOCK], worst[DISTANCE_BLOCK], at[DISTANCE_BLOCK];
    for (int l = 0; l < DISTANCE_BLOCK; ++l) {
        x[l] = xs[l < count ? l : 0];
        y[l] = ys[l < count ? l : 0];
        worst[l] = -HUGE_VAL;
        at[l] = 0.0;
    }
    for (Py_ssize_t i = 0; i < e; ++i) {
        const double a = ax[i], c = ay[i], d = nb[i], index = (double)i;
        /* kept a loop (not unrolled into scalar code) so that it is vectorized. The row
         * index follows the strict increases as at (1 - up) + index up with up = 0 or 1
         * (exact: small integers): arithmetic the compiler vectorizes, where a select of
         * `at` becomes a masked store; with DISTANCE_BLOCK lanes its dependency chain
         * overlaps the other lanes' work */
#pragma GCC unroll 1
        for (int l = 0; l < DISTANCE_BLOCK; ++l) {
            const double violation = a * x[l] + c * y[l] + d, old = worst[l];
            const double up = (double)(violation > old);
            at[l] = at[l] * (1.0 - up) + index * up;
            worst[l] = violation > old ? violation : old;
        }
    }
    for (int l = 0; l < count; ++l)
        out[l] = worst[l] <= 0.0 ? -worst[l]
                 : -exterior_distance(pieces, q, aligned, x[l], y[l], worst[l],
                                      (Py_ssize_t)at[l]);
}

/* Signed distances of n interleaved points (x, y) into out. */
static void point_distances(const Rows *rows, const double *pieces, Py_ssize_t q,
                            int aligned, const double *points, Py_ssize_t n, double *out)
{
    double xs[DISTANCE_BLOCK], ys[DISTANCE_BLOCK];
    for (Py_ssize_t k = 0; k < n; k += DISTANCE_BLOCK) {
        int count = n - k < DISTANCE_BLOCK ? (int)(n - k) : DISTANCE_BLOCK;
        for (int l = 0; l < count; ++l) {
            xs[l] = points[2 * (k + l)];
            ys[l] = points[2 * (k + l) + 1];
        }
        block_distances(rows, pieces, q, aligned, xs, ys, count, out + k);
    }
}

/* Check the region's arrays (rows (e, 3), pieces (q, 6)) once; 0 with an exception set. */
static int check_region(const double *rows, Py_ssize_t e, const double *pieces, Py_ssize_t q,
                        int aligned)
{
    if (e < 1 || q < 1) {
        PyErr_SetString(PyExc_ValueError, "rows, pieces: need at least one of each");
        return 0;
    }
    if (aligned && q != e) {
        PyErr_SetString(PyExc_ValueError, "pieces: aligned needs one piece per row");
        return 0;
    }
    if (!kernel_all_finite(rows, 3 * e)) {
        PyErr_SetString(PyExc_ValueError, "rows: contains NaN or inf");
        return 0;
    }
    for (Py_ssize_t i = 0; i < q; ++i) {
        const double *piece = pieces + 6 * i;
        if (!kernel_all_finite(piece, 4) || isnan(piece[4]) || isnan(piece[5]) || piece[4] > piece[5]) {
            PyErr_SetString(PyExc_ValueError,
                            "pieces: need finite starts and units, t_low <= t_high");
            return 0;
        }
    }
    return 1;
}

PyDoc_STRVAR(distance_doc,
"signed_distance(rows, pieces, points, aligned, out) -> None\n\n"
"out[i] = signed distance of points[i] to the region { c : rows[:, :2] c + rows[:, 2] <= 0 }\n"
"(unit normals), positive inside: the smallest slack inside, minus the distance to the\n"
"nearest boundary piece outside. rows: (e, 3), e >= 1; pieces: (q, 6) of\n"
"(start x, start y, unit x, unit y, t_low, t_high), q >= 1; points: (n, 2); out: (n,).\n"
"aligned: piece i lies on row i (q == e), in boundary order, so only the pieces next\n"
"to the most violated row are measured.");

static PyObject *kernel_signed_distance(PyObject *self, PyObject *args)
{
    PyObject *rows_object, *pieces_object, *points_object, *out_object;
    int aligned;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOpO", &rows_object, &pieces_object, &points_object,
                          &aligned, &out_object))
        return NULL;
    Py_buffer views[4];
    PyObject *objects[4] = {rows_object, pieces_object, points_object, out_object};
    const char *names[4] = {"rows", "pieces", "points", "out"};
    const int widths[4] = {3, 6, 2, 0};
    Py_ssize_t lengths[4];
    int got = 0;
    for (; got < 4; ++got) {
        /* first read the leading dimension, then check the full shape */
        Py_buffer probe;
        if (PyObject_GetBuffer(objects[got], &probe, PyBUF_ND) != 0) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "%s: expected a float64 array", names[got]);
            break;
        }
        int ndim_ok = probe.ndim == (widths[got] ? 2 : 1) && probe.shape != NULL;
        lengths[got] = ndim_ok ? probe.shape[0] : -1;
        PyBuffer_Release(&probe);
        if (!ndim_ok) {
            PyErr_Format(PyExc_ValueError, "%s: wrong number of dimensions", names[got]);
            break;
        }
        if (!kernel_get_matrix(objects[got], names[got], &views[got], widths[got] ? 2 : 1,
                        lengths[got], widths[got] ? widths[got] : lengths[got], got == 3))
            break;
        if (widths[got] && lengths[got] > 0x7fffffff) {
            PyErr_Format(PyExc_ValueError, "%s: too many rows", names[got]);
            PyBuffer_Release(&views[got]);
            break;
        }
    }
    PyObject *result = NULL;
    if (got < 4) goto release;
    {
        const double *rows = (const double *)views[0].buf;
        const double *pieces = (const double *)views[1].buf;
        const double *points = (const double *)views[2].buf;
        double *out = (double *)views[3].buf;
        Py_ssize_t e = lengths[0], q = lengths[1], n = lengths[2];
        if (lengths[3] != n) {
            PyErr_SetString(PyExc_ValueError, "out: must have one entry per point");
            goto release;
        }
        if (!check_region(rows, e, pieces, q, aligned)) goto release;
        if (!kernel_all_finite(points, 2 * n)) {
            PyErr_SetString(PyExc_ValueError, "points: contains NaN or inf");
            goto release;
        }
        Rows columns;
        if (!rows_in_columns(rows, e, &columns)) goto release;
        point_distances(&columns, pieces, q, aligned, points, n, out);
        free(columns.ax);
        Py_INCREF(Py_None);
        result = Py_None;
    }
release:
    for (int i = 0; i < got && i < 4; ++i) PyBuffer_Release(&views[i]);
    return result;
}


/* ------------------------------------------------------------------ answer_query() */

/* A (count, width) float64 table: probe its leading dimension, then check it all. */
static int get_table(PyObject *object, const char *name, int width, Py_buffer *view,
                     Py_ssize_t *count)
{
    Py_buffer probe;
    if (PyObject_GetBuffer(object, &probe, PyBUF_ND) != 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s: expected a float64 array", name);
        return 0;
    }
    int ok = probe.ndim == 2 && probe.shape != NULL;
    *count = ok ? probe.shape[0] : -1;
    PyBuffer_Release(&probe);
    if (!ok) {
        PyErr_Format(PyExc_ValueError, "%s: expected a 2-D array", name);
        return 0;
    }
    return kernel_get_matrix(object, name, view, 2, *count, width, 0);
}

static void put_u32(unsigned char *out, uint32_t value)
{
    for (int i = 0; i < 4; ++i) out[i] = (unsigned char)(value >> (8 * i));
}

static void put_f64(unsigned char *out, double value)
{
    uint64_t bits;
    memcpy(&bits, &value, 8);
    for (int i = 0; i < 8; ++i) out[i] = (unsigned char)(bits >> (8 * i));
}

static double get_f64(const unsigned char *in, int big_endian)
{
    uint64_t bits = 0;
    for (int i = 0; i < 8; ++i)
        bits |= (uint64_t)in[big_endian ? 7 - i : i] << (8 * i);
    double value;
    memcpy(&value, &bits, 8);
    return value;
}

#define POSE_BYTES 56
#define POINT_STEP 48

PyDoc_STRVAR(answer_doc,
"answer_query(query, poses_offset, count, big_endian, head, fields, rows, pieces,\n"
"             aligned, region, tolerance, stance_sec, stance_nanosec)\n"
"    -> (result, invalid)\n\n"
"The node's whole answer to a CoM query on a polygon model, in one call: read `count`\n"
"poses (7 float64 each) at byte `poses_offset` of the serialized PoseArray `query`,\n"
"measure each CoM's signed distance to the region, and write the serialized result\n"
"PointCloud2: `head` (the query's header bytes, encapsulation included), padding, height\n"
"1, width count, the constant `fields` bytes, then the 48-byte points (x y z float64,\n"
"equilibrium uint8 @24, status uint8 @25, stance_sec uint32 @28, margin float64 @32,\n"
"stance_nanosec uint32 @40) and is_dense. region: 0 the rows/pieces, 1 empty (margin\n"
"-inf), 2 the whole plane (+inf). A CoM with a NaN or inf coordinate gets status 1,\n"
"margin NaN. equilibrium = margin >= -tolerance. invalid: how many got status 1.");

static PyObject *kernel_answer_query(PyObject *self, PyObject *args)
{
    PyObject *rows_object, *pieces_object;
    Py_buffer query, head, fields, rows_view, pieces_view;
    Py_ssize_t offset, count;
    int big_endian, aligned, region;
    double tolerance;
    unsigned long stance_sec, stance_nanosec;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*nnpy*y*OOpidkk", &query, &offset, &count, &big_endian,
                          &head, &fields, &rows_object, &pieces_object, &aligned, &region,
                          &tolerance, &stance_sec, &stance_nanosec))
        return NULL;
    PyObject *result = NULL;
    Py_ssize_t e = 0, q = 0;
    int have_rows = 0, have_pieces = 0;
    if (offset < 0 || count < 0 || offset > query.len
        || count > (query.len - offset) / POSE_BYTES) {
        PyErr_SetString(PyExc_ValueError, "query: the poses do not fit in the message");
        goto release;
    }
    if (region < 0 || region > 2 || !(tolerance >= 0.0) || !isfinite(tolerance)) {
        PyErr_SetString(PyExc_ValueError, "region, tolerance: out of range");
        goto release;
    }
    if (head.len < 4 || fields.len % 4 != 0 || count > (PY_SSIZE_T_MAX - 4096) / POINT_STEP) {
        PyErr_SetString(PyExc_ValueError, "head, fields: not a header and a field list");
        goto release;
    }
    if (!(have_rows = get_table(rows_object, "rows", 3, &rows_view, &e))) goto release;
    if (!(have_pieces = get_table(pieces_object, "pieces", 6, &pieces_view, &q))) goto release;
    const double *rows = (const double *)rows_view.buf;
    const double *pieces = (const double *)pieces_view.buf;
    if (region == 0 && !check_region(rows, e, pieces, q, aligned)) goto release;
    Rows columns = {NULL, NULL, NULL, 0};
    if (!rows_in_columns(rows, e, &columns)) goto release;
    {
        /* layout: head | pad to 4 (from the payload start, byte 4) | height width | fields
         * | is_bigendian pad3 point_step row_step data_length | points | is_dense */
        Py_ssize_t pad = (4 - (head.len - 4) % 4) % 4;
        Py_ssize_t size = head.len + pad + 8 + fields.len + 16 + POINT_STEP * count + 1;
        result = PyBytes_FromStringAndSize(NULL, size);
        if (result == NULL) {
            free(columns.ax);
            goto release;
        }
        unsigned char *out = (unsigned char *)PyBytes_AS_STRING(result);
        memset(out, 0, (size_t)size);
        memcpy(out, head.buf, (size_t)head.len);
        unsigned char *cursor = out + head.len + pad;
        put_u32(cursor, 1);
        put_u32(cursor + 4, (uint32_t)count);
        memcpy(cursor + 8, fields.buf, (size_t)fields.len);
        cursor += 8 + fields.len;
        put_u32(cursor + 4, POINT_STEP);
        put_u32(cursor + 8, (uint32_t)(POINT_STEP * count));
        put_u32(cursor + 12, (uint32_t)(POINT_STEP * count));
        cursor += 16;
        const unsigned char *poses = (const unsigned char *)query.buf + offset;
        Py_ssize_t invalid = 0;
        double xs[DISTANCE_BLOCK], ys[DISTANCE_BLOCK], margins[DISTANCE_BLOCK];
        int bad[DISTANCE_BLOCK];
        for (Py_ssize_t k = 0; k < count; k += DISTANCE_BLOCK) {
            const int block = count - k < DISTANCE_BLOCK ? (int)(count - k) : DISTANCE_BLOCK;
            for (int l = 0; l < block; ++l) {
                const unsigned char *pose = poses + POSE_BYTES * (k + l);
                unsigned char *point = cursor + POINT_STEP * (k + l);
                double x = get_f64(pose, big_endian), y = get_f64(pose + 8, big_endian);
                double z = get_f64(pose + 16, big_endian);
                put_f64(point, x);
                put_f64(point + 8, y);
                put_f64(point + 16, z);
                bad[l] = !(isfinite(x) && isfinite(y) && isfinite(z));
                xs[l] = bad[l] ? 0.0 : x;    /* measured, then replaced by NaN */
                ys[l] = bad[l] ? 0.0 : y;
            }
            if (region == 0) block_distances(&columns, pieces, q, aligned, xs, ys, block,
                                             margins);
            for (int l = 0; l < block; ++l) {
                unsigned char *point = cursor + POINT_STEP * (k + l);
                double margin = region == 1 ? -HUGE_VAL : region == 2 ? HUGE_VAL : margins[l];
                if (bad[l]) {
                    point[25] = 1;
                    margin = NAN;
                    invalid += 1;
                }
                point[24] = margin >= -tolerance ? 1 : 0;
                put_u32(point + 28, (uint32_t)stance_sec);
                put_f64(point + 32, margin);
                put_u32(point + 40, (uint32_t)stance_nanosec);
            }
        }
        out[size - 1] = invalid == 0 ? 1 : 0;
        free(columns.ax);
        PyObject *pair = Py_BuildValue("(Nn)", result, invalid);
        result = pair;
    }
release:
    if (have_rows) PyBuffer_Release(&rows_view);
    if (have_pieces) PyBuffer_Release(&pieces_view);
    PyBuffer_Release(&query);
    PyBuffer_Release(&head);
    PyBuffer_Release(&fields);
    return result;
}

static PyMethodDef kernel_methods[] = {
    {"trace", kernel_trace, METH_VARARGS, kernel_trace_doc},   /* _tracer.c */
    {"signed_distance", kernel_signed_distance, METH_VARARGS, distance_doc},
    {"answer_query", kernel_answer_query, METH_VARARGS, answer_doc},
    {"support_system", kernel_support_system, METH_VARARGS, kernel_support_system_doc},
    {"stance_polygon", kernel_stance_polygon, METH_VARARGS, kernel_stance_polygon_doc},
    /* IPR's LP (9) and bookkeeping: _ipr_kernel.c */
    {"dual_simplex", ipr_dual_simplex, METH_VARARGS, ipr_dual_simplex_doc},
    {"clip_outer", ipr_clip_outer, METH_VARARGS, ipr_clip_outer_doc},
    {"chord_region", ipr_chord_region, METH_VARARGS, ipr_chord_region_doc},
    {"beyond_bounds", ipr_beyond_bounds, METH_VARARGS, ipr_beyond_bounds_doc},
    {"settle", ipr_settle, METH_VARARGS, ipr_settle_doc},
    {"margin_simplex", margin_simplex, METH_VARARGS, margin_simplex_doc},
    {"force_qp", force_qp, METH_VARARGS, force_qp_doc},          /* _force_qp.c */
    {"force_check", force_check, METH_VARARGS, force_check_doc},
    {"force_faces", force_faces, METH_VARARGS, force_faces_doc},
    {"cone_faces", cone_faces, METH_VARARGS, cone_faces_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef kernel_module = {
    PyModuleDef_HEAD_INIT, "_kernel",
    "C kernels of the exact support polygon (see robust_equilibrium_ros/kernel.py).", -1,
    kernel_methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__kernel(void)
{
    return PyModule_Create(&kernel_module);
}
