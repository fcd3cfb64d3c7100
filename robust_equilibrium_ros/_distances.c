/*
 * _distances: exact signed distances of points to a convex polygon, part of the _kernel
 * extension module (method table in _kernel.c; declarations in _distances.h, which the
 * ros layer's result writer includes too).
 *
 *   signed_distance(rows, pieces, points, aligned, out)   exact signed distances
 *
 * The Python wrapper (robust_equilibrium_ros/kernel.py) validates and documents the
 * inputs; this file still checks every shape, dtype, stride and value it reads, so no
 * input can make it read or write out of bounds. No third-party library.
 */
#include "_kernel.h"
#include "_tolerances.h"
#include "_distances.h"
#include "_gil.h"

#include <math.h>
#include <stdlib.h>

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
    if (fabs(px) < SQUARE_SAFE && fabs(py) < SQUARE_SAFE) return px * px + py * py;
    return -1.0;
}

static double piece_distance(const double *piece, double cx, double cy)
{
    double px, py;
    piece_offset(piece, cx, cy, &px, &py);
    /* sqrt is several times cheaper than hypot; hypot only where squares overflow */
    if (fabs(px) < SQUARE_SAFE && fabs(py) < SQUARE_SAFE) return sqrt(px * px + py * py);
    return hypot(px, py);
}

int rows_in_columns(const double *rows, Py_ssize_t e, Rows *out)
{
    out->e = e;
    out->ax = (double *)malloc((size_t)(3 * (e > 0 ? e : 1)) * sizeof(double));
    if (out->ax == NULL) {
        PyErr_NoMemory();
        return 0;
    }
    out->ay = out->ax + e;
    out->nb = out->ay + e;
    out->unit_normals = 1;
    for (Py_ssize_t i = 0; i < e; ++i) {
        out->ax[i] = rows[3 * i];
        out->ay[i] = rows[3 * i + 1];
        out->nb[i] = rows[3 * i + 2];
        if (!(fabs(out->ax[i]) <= 1.0 && fabs(out->ay[i]) <= 1.0)) out->unit_normals = 0;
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
        const double bound = worst * (1.0 + DISTANCE_BOUND_SLACK);
        double square = piece_square(pieces + 6 * worst_row, cx, cy);
        if (square >= 0.0 && bound < SQUARE_SAFE) {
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
        if (nearest <= worst * (1.0 + DISTANCE_BOUND_SLACK)) return nearest;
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

/* Points measured together (DISTANCE_BLOCK): the loop over the rows runs once per block,
 * each row's violation computed for the block's points side by side (independent lanes,
 * selects of doubles: the compiler vectorizes it), instead of one max reduction per point. */

/* out[l] = signed distance of (xs[l], ys[l]), l < count <= DISTANCE_BLOCK (the region
 * checked by the caller: e >= 1, q >= 1, q == e when aligned). Inside it is the smallest
 * slack -max_i (a_i . c - b_i); outside minus the exterior distance. The same operations
 * as one point at a time: the largest violation, its first row. */
KERNEL_COLUMN_LOOP void block_distances(const Rows *rows, const double *pieces, Py_ssize_t q,
                                        int aligned, const double *xs, const double *ys,
                                        int count, double *out)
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
    /* Eight rows at a time where no violation can be NaN (|a| <= 1 and a finite point:
     * a_x x + a_y y is finite or infinite, never inf - inf, and b is finite): their
     * largest violation and its first row by a tree of strict selects (a later row wins
     * only when strictly larger), then one update of the running maximum. The same
     * maximum and first row as eight row-by-row updates, with about a third fewer
     * vector operations per row. */
    Py_ssize_t i = 0;
    for (; rows->unit_normals && i + 8 <= e; i += 8) {
        const double *ra = ax + i, *rc = ay + i, *rd = nb + i;
        const double index = (double)i;
#pragma GCC unroll 1
        for (int l = 0; l < DISTANCE_BLOCK; ++l) {
            const double px = x[l], py = y[l];
            const double v0 = ra[0] * px + rc[0] * py + rd[0], v1 = ra[1] * px + rc[1] * py + rd[1];
            const double v2 = ra[2] * px + rc[2] * py + rd[2], v3 = ra[3] * px + rc[3] * py + rd[3];
            const double v4 = ra[4] * px + rc[4] * py + rd[4], v5 = ra[5] * px + rc[5] * py + rd[5];
            const double v6 = ra[6] * px + rc[6] * py + rd[6], v7 = ra[7] * px + rc[7] * py + rd[7];
            const double r01 = v1 > v0 ? 1.0 : 0.0, m01 = v1 > v0 ? v1 : v0;
            const double r23 = v3 > v2 ? 3.0 : 2.0, m23 = v3 > v2 ? v3 : v2;
            const double r45 = v5 > v4 ? 5.0 : 4.0, m45 = v5 > v4 ? v5 : v4;
            const double r67 = v7 > v6 ? 7.0 : 6.0, m67 = v7 > v6 ? v7 : v6;
            const double m03 = m23 > m01 ? m23 : m01, r03 = m23 > m01 ? r23 : r01;
            const double m47 = m67 > m45 ? m67 : m45, r47 = m67 > m45 ? r67 : r45;
            const double m = m47 > m03 ? m47 : m03, row = m47 > m03 ? r47 : r03;
            const double old = worst[l];
            const double up = (double)(m > old);
            at[l] = at[l] * (1.0 - up) + (index + row) * up;
            worst[l] = m > old ? m : old;
        }
    }
    for (; i < e; ++i) {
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
int check_region(const double *rows, Py_ssize_t e, const double *pieces, Py_ssize_t q,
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
    if (!array_finite(rows, 3 * e, "rows")) return 0;
    for (Py_ssize_t i = 0; i < q; ++i) {
        const double *piece = pieces + 6 * i;
        if (!array_all_finite(piece, 4) || isnan(piece[4]) || isnan(piece[5])
            || piece[4] > piece[5]) {
            PyErr_SetString(PyExc_ValueError,
                            "pieces: need finite starts and units, t_low <= t_high");
            return 0;
        }
    }
    return 1;
}

const char kernel_signed_distance_doc[] =
"signed_distance(rows, pieces, points, aligned, out) -> None\n\n"
"out[i] = signed distance of points[i] to the region { c : rows[:, :2] c + rows[:, 2] <= 0 }\n"
"(unit normals), positive inside: the smallest slack inside, minus the distance to the\n"
"nearest boundary piece outside. rows: (e, 3), e >= 1; pieces: (q, 6) of\n"
"(start x, start y, unit x, unit y, t_low, t_high), q >= 1; points: (n, 2); out: (n,).\n"
"aligned: piece i lies on row i (q == e), in boundary order, so only the pieces next\n"
"to the most violated row are measured.";

PyObject *kernel_signed_distance(PyObject *self, PyObject *args)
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
        if (!array_view(objects[got], names[got], ARRAY_FLOAT64, widths[got] ? 2 : 1,
                        ARRAY_ANY, widths[got], got == 3 ? ARRAY_WRITABLE : 0, &views[got],
                        &lengths[got], NULL))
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
        if (!array_finite(points, 2 * n, "points")) goto release;
        Rows columns;
        if (!rows_in_columns(rows, e, &columns)) goto release;
        PyThreadState *released = gil_release((double)n * (double)e);
        point_distances(&columns, pieces, q, aligned, points, n, out);
        gil_take(released);
        free(columns.ax);
        Py_INCREF(Py_None);
        result = Py_None;
    }
release:
    for (int i = 0; i < got && i < 4; ++i) PyBuffer_Release(&views[i]);
    return result;
}
