/*
 * _kernel: the two hot loops of the exact support polygon, in C99.
 *
 *   trace(M, L, b, d0, max_pivots)   boundary of Y = { L beta : M beta = b, beta >= 0 }
 *   signed_distance(rows, pieces, points, aligned, out)   exact signed distances
 *
 * The Python wrapper (robust_equilibrium_ros/kernel.py) validates and documents the
 * inputs; this file still checks every shape, dtype, stride and value it reads, so no
 * input can make it read or write out of bounds. No third-party library.
 *
 * Tracing (the "rotating objective" parametric simplex). For a unit direction d, the
 * support function of Y is the standard-form LP
 *
 *     h(d) = max (d_x L_x + d_y L_y) . beta   s.t.  M beta = b,  beta >= 0,
 *
 * (p <= 6 rows; for the support region, M = the 4 rows of V_w without the two horizontal
 * moments, L = the two moment rows read as CoM coordinates; paper eq. (3) and LP (9)).
 * With a basis B the reduced cost of column j is w_j . d, where
 * w_j = L_j - L_B B^-1 M_j is a fixed 2-vector per basis: the basis stays optimal while
 * w_j . d <= 0 for every column. Rotating d counter-clockwise, the next event is the
 * first d that becomes orthogonal to some w_j; there column j enters (a primal simplex
 * pivot), and the basic point moves along w_j: an edge of Y with outward normal d. So
 * one pivot per edge traces the boundary, and a column without a leaving row is a ray
 * of Y along w_j. Ties are broken lexicographically (optimal for d rotated by +eps) and by
 * Bland's rule (smallest index enters, smallest basic index leaves), which cannot cycle
 * at a fixed objective. Each iteration refactorizes the p x p basis (LU, partial
 * pivoting) and recomputes every reduced cost from the input, so no error accumulates.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "_kernel.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define MAX_ROWS 6
#define MAX_COLUMNS 100000
#define TWO_PI 6.283185307179586476925286766559
#define M_PI_VALUE 3.141592653589793238462643383280
/* [rad] a vertex whose edges turn by less is a point on one straight edge (polygon.py's
 * MIN_TURN) */
#define STRAIGHT_TURN 1e-9

enum {
    TRACE_CLOSED = 0,        /* bounded: the chain is the whole boundary */
    TRACE_OPEN = 1,          /* the chain ends in a ray */
    TRACE_RAY_AT_START = 2,  /* unbounded in the start direction: only a ray */
    TRACE_EMPTY = 3,         /* M beta = b, beta >= 0 has no solution */
    TRACE_PIVOT_LIMIT = -1,
    TRACE_SINGULAR = -2,
    TRACE_LOST_FEASIBILITY = -3
};

typedef struct {
    int p;                       /* rows */
    Py_ssize_t n;                /* real columns; artificial column n + i is e_i */
    double *rows;                /* p x n, row i at rows + i n, sign-flipped so b >= 0 */
    double *wx, *wy;             /* (n,) work: the reduced costs of a pass */
    const double *lx, *ly;       /* (n,) the two rows of L */
    double b[MAX_ROWS];          /* sign-flipped so that b >= 0 */
    Py_ssize_t basis[MAX_ROWS];
    unsigned char *is_basic;     /* (n + p,) */
    double lu[MAX_ROWS * MAX_ROWS];
    int perm[MAX_ROWS];
    double x[MAX_ROWS];          /* basic values */
    long pivots, max_pivots, passes;   /* passes: reduced-cost sweeps over the columns */
    int bland;                   /* Bland's rule after a run of degenerate pivots */
    double feasibility_tol, pivot_tol, angle_tol, flat_tol, noise_tol;
} Tracer;

/* Column j of [M | I] (row-flipped) into out[p]. */
static void column_of(const Tracer *t, Py_ssize_t j, double *out)
{
    if (j < t->n) {
        for (int i = 0; i < t->p; ++i) out[i] = t->rows[i * t->n + j];
    } else {
        memset(out, 0, (size_t)t->p * sizeof(double));
        out[j - t->n] = 1.0;
    }
}

/* LU factorization with partial pivoting of the basis matrix; 0 when singular. */
static int factorize(Tracer *t)
{
    const int p = t->p;
    double *a = t->lu, scale = 0.0, column[MAX_ROWS];
    for (int k = 0; k < p; ++k) {
        column_of(t, t->basis[k], column);
        for (int i = 0; i < p; ++i) {
            a[i * p + k] = column[i];
            if (fabs(column[i]) > scale) scale = fabs(column[i]);
        }
    }
    for (int i = 0; i < p; ++i) t->perm[i] = i;
    for (int k = 0; k < p; ++k) {
        int best = k;
        for (int i = k + 1; i < p; ++i)
            if (fabs(a[i * p + k]) > fabs(a[best * p + k])) best = i;
        if (!(fabs(a[best * p + k]) > 1e-12 * scale)) return 0;
        if (best != k) {
            for (int c = 0; c < p; ++c) {
                double swap = a[k * p + c];
                a[k * p + c] = a[best * p + c];
                a[best * p + c] = swap;
            }
            int swap = t->perm[k];
            t->perm[k] = t->perm[best];
            t->perm[best] = swap;
        }
        for (int i = k + 1; i < p; ++i) {
            double factor = a[i * p + k] / a[k * p + k];
            a[i * p + k] = factor;
            for (int c = k + 1; c < p; ++c) a[i * p + c] -= factor * a[k * p + c];
        }
    }
    return 1;
}

/* Solve B out = rhs with the factorization (P B = L U). */
static void solve(const Tracer *t, const double *rhs, double *out)
{
    const int p = t->p;
    const double *a = t->lu;
    double z[MAX_ROWS];
    for (int i = 0; i < p; ++i) {
        double s = rhs[t->perm[i]];
        for (int c = 0; c < i; ++c) s -= a[i * p + c] * z[c];
        z[i] = s;
    }
    for (int i = p - 1; i >= 0; --i) {
        double s = z[i];
        for (int c = i + 1; c < p; ++c) s -= a[i * p + c] * out[c];
        out[i] = s / a[i * p + i];
    }
}

/* Solve B^T y = rhs (B^T = U^T L^T P). */
static void solve_transposed(const Tracer *t, const double *rhs, double *y)
{
    const int p = t->p;
    const double *a = t->lu;
    double z[MAX_ROWS], w[MAX_ROWS];
    for (int i = 0; i < p; ++i) {
        double s = rhs[i];
        for (int c = 0; c < i; ++c) s -= a[c * p + i] * z[c];
        z[i] = s / a[i * p + i];
    }
    for (int i = p - 1; i >= 0; --i) {
        double s = z[i];
        for (int c = i + 1; c < p; ++c) s -= a[c * p + i] * w[c];
        w[i] = s;
    }
    for (int i = 0; i < p; ++i) y[t->perm[i]] = w[i];
}

/* Refactorize and recompute the basic values; a TRACE_* error or 0. */
static int refresh(Tracer *t)
{
    if (!factorize(t)) return TRACE_SINGULAR;
    solve(t, t->b, t->x);
    for (int i = 0; i < t->p; ++i) {
        if (!(t->x[i] >= -t->feasibility_tol)) return TRACE_LOST_FEASIBILITY;
        if (t->x[i] < 0.0) t->x[i] = 0.0;
    }
    return 0;
}

/* Primal ratio test for entering column j: the leaving basis position, or -1 for a ray.
 * Ties go to the smallest basic column index (Bland). */
static int leaving_row(const Tracer *t, Py_ssize_t j)
{
    double column[MAX_ROWS] = {0.0}, alpha[MAX_ROWS], largest = 0.0, best_ratio = HUGE_VAL;
    int best = -1;
    column_of(t, j, column);
    solve(t, column, alpha);
    for (int i = 0; i < t->p; ++i)
        if (fabs(alpha[i]) > largest) largest = fabs(alpha[i]);
    for (int i = 0; i < t->p; ++i) {
        if (!(alpha[i] > t->pivot_tol * largest)) continue;
        double ratio = t->x[i] / alpha[i];
        if (best < 0 || ratio < best_ratio - 1e-12 * (1.0 + best_ratio)) {
            best = i;
            best_ratio = ratio;
        } else if (ratio <= best_ratio + 1e-12 * (1.0 + best_ratio)
                   && t->basis[i] < t->basis[best]) {
            best = i;
            if (ratio < best_ratio) best_ratio = ratio;
        }
    }
    return best;
}

static void pivot(Tracer *t, int row, Py_ssize_t entering)
{
    t->is_basic[t->basis[row]] = 0;
    t->basis[row] = entering;
    t->is_basic[entering] = 1;
    t->pivots += 1;
}

/* Reduced costs of every real column in one vectorizable pass over the rows:
 * wx = lx - yx M, and wy = ly - yy M when lx is given (phase 1: wx = -yx M). */
static void reduced_costs(Tracer *t, const double *yx, const double *lx, const double *yy,
                          const double *ly)
{
    const Py_ssize_t n = t->n;
    double *restrict wx = t->wx, *restrict wy = t->wy;
    if (lx == NULL) {
        for (Py_ssize_t j = 0; j < n; ++j) wx[j] = 0.0;
        for (int i = 0; i < t->p; ++i) {
            const double *restrict row = t->rows + i * n;
            const double a = yx[i];
            for (Py_ssize_t j = 0; j < n; ++j) wx[j] -= a * row[j];
        }
        return;
    }
    memcpy(wx, lx, (size_t)n * sizeof(double));
    memcpy(wy, ly, (size_t)n * sizeof(double));
    for (int i = 0; i < t->p; ++i) {
        const double *restrict row = t->rows + i * n;
        const double a = yx[i], c = yy[i];
        for (Py_ssize_t j = 0; j < n; ++j) {
            wx[j] -= a * row[j];
            wy[j] -= c * row[j];
        }
    }
}

/* Phase 1: maximize -sum(artificials) from the all-artificial basis. Then drive the
 * artificials out where a real column can replace them; those left sit on redundant rows
 * (e.g. one contact point: the vertical moment is a combination of the forces). */
static int phase_one(Tracer *t)
{
    const int p = t->p;
    double cost[MAX_ROWS], y[MAX_ROWS], column[MAX_ROWS], alpha[MAX_ROWS];
    int status;
    for (int i = 0; i < p; ++i) {
        t->basis[i] = t->n + i;
        t->is_basic[t->n + i] = 1;
    }
    for (;;) {
        if ((status = refresh(t)) != 0) return status;
        for (int i = 0; i < p; ++i) cost[i] = t->basis[i] >= t->n ? -1.0 : 0.0;
        solve_transposed(t, cost, y);
        Py_ssize_t entering = -1;
        double y_norm = 0.0;
        for (int i = 0; i < p; ++i) y_norm += fabs(y[i]);
        reduced_costs(t, y, NULL, NULL, NULL);
        for (Py_ssize_t j = 0; j < t->n && entering < 0; ++j) {
            if (t->is_basic[j]) continue;
            double size = 0.0;
            for (int i = 0; i < p; ++i) size += fabs(t->rows[i * t->n + j]);
            if (t->wx[j] > 1e-11 * (1.0 + y_norm) * (1.0 + size)) entering = j;
        }
        if (entering < 0) break;
        int row = leaving_row(t, entering);
        if (row < 0) return TRACE_SINGULAR;   /* phase 1 is bounded: numerical trouble */
        if (t->pivots >= t->max_pivots) return TRACE_PIVOT_LIMIT;
        pivot(t, row, entering);
    }
    double infeasibility = 0.0;
    for (int i = 0; i < p; ++i)
        if (t->basis[i] >= t->n) infeasibility += t->x[i];
    if (infeasibility > t->feasibility_tol) return TRACE_EMPTY;
    for (int i = 0; i < p; ++i) {
        if (t->basis[i] < t->n) continue;
        Py_ssize_t replacement = -1;
        double best = 1e-9;
        for (Py_ssize_t j = 0; j < t->n; ++j) {
            if (t->is_basic[j]) continue;
            column_of(t, j, column);
            solve(t, column, alpha);
            double largest = 0.0;
            for (int r = 0; r < p; ++r)
                if (fabs(alpha[r]) > largest) largest = fabs(alpha[r]);
            if (fabs(alpha[i]) > best * (1.0 + largest)) {
                best = fabs(alpha[i]) / (1.0 + largest);
                replacement = j;
            }
        }
        if (replacement >= 0) {
            if (t->pivots >= t->max_pivots) return TRACE_PIVOT_LIMIT;
            pivot(t, i, replacement);
            if ((status = refresh(t)) != 0) return status;
        }
    }
    return 0;
}

/* The basic point L_B x_B (artificial columns have L = 0). */
static void basic_point(const Tracer *t, double *px, double *py)
{
    double x = 0.0, y = 0.0;
    for (int i = 0; i < t->p; ++i) {
        Py_ssize_t j = t->basis[i];
        if (j < t->n) {
            x += t->lx[j] * t->x[i];
            y += t->ly[j] * t->x[i];
        }
    }
    *px = x;
    *py = y;
}

typedef struct {
    double *vertices;   /* 2 * capacity */
    Py_ssize_t count, capacity;
    double ray[2];
} Chain;

/* The boundary runs straight on at b (from a to c): b is no vertex. */
static int straight(const double *a, const double *b, double cx, double cy)
{
    double ex = b[0] - a[0], ey = b[1] - a[1], fx = cx - b[0], fy = cy - b[1];
    double cross = ex * fy - ey * fx, dot = ex * fx + ey * fy;
    return dot > 0.0 && cross < STRAIGHT_TURN * hypot(ex, ey) * hypot(fx, fy);
}

static void append_vertex(Chain *chain, double x, double y, double tolerance)
{
    if (chain->count > 0) {
        double dx = x - chain->vertices[2 * chain->count - 2];
        double dy = y - chain->vertices[2 * chain->count - 1];
        if (fabs(dx) <= tolerance && fabs(dy) <= tolerance) return;
    }
    if (chain->count >= 2 && straight(chain->vertices + 2 * chain->count - 4,
                                      chain->vertices + 2 * chain->count - 2, x, y)) {
        chain->vertices[2 * chain->count - 2] = x;      /* the last point was on an edge */
        chain->vertices[2 * chain->count - 1] = y;
        return;
    }
    if (chain->count >= chain->capacity) return;   /* capacity > max_pivots + 2 */
    chain->vertices[2 * chain->count] = x;
    chain->vertices[2 * chain->count + 1] = y;
    chain->count += 1;
}

/* A closed chain ends where it began: drop the repeated first vertex, and the points
 * where the boundary runs straight on across the seam. */
static int close_chain(Chain *chain, double tolerance)
{
    double *v = chain->vertices;
    Py_ssize_t last = chain->count - 1;
    if (last >= 1 && fabs(v[2 * last] - v[0]) <= tolerance
        && fabs(v[2 * last + 1] - v[1]) <= tolerance)
        chain->count = last;
    while (chain->count >= 4) {
        Py_ssize_t n = chain->count;
        if (straight(v + 2 * (n - 2), v + 2 * (n - 1), v[0], v[1])) {
            chain->count = n - 1;                       /* the last point */
        } else if (straight(v + 2 * (n - 1), v, v[2], v[3])) {
            memmove(v, v + 2, (size_t)(2 * (n - 1)) * sizeof(double));   /* the first */
            chain->count = n - 1;
        } else {
            break;
        }
    }
    return TRACE_CLOSED;
}

/* Phase 2 and the sweep.
 *
 * Each round optimizes one fixed direction d with the plain primal simplex (a column
 * enters when its reduced cost w . d exceeds a rounding-level threshold; Dantzig's rule,
 * Bland's after a run of degenerate pivots or of pivots within one round), records the
 * optimal basic point as a vertex, then finds the next event: the first direction, turning
 * counter-clockwise, orthogonal to some column's w. The next round's direction is that
 * event turned a little further (EVENT_TURN, or more for a nearly flat column, so that the
 * winner improves beyond rounding): a fixed objective per round, on which the simplex
 * cannot cycle. Vertices whose two edges differ by less than that turn are cut off, which
 * moves the boundary inwards by at most the edge length times the turn (~1e-9 m per m). */
#define EVENT_TURN 1e-9

static int sweep(Tracer *t, double dx, double dy, Chain *chain, double merge_tol)
{
    const int p = t->p;
    double cost_x[MAX_ROWS], cost_y[MAX_ROWS], yx[MAX_ROWS], yy[MAX_ROWS];
    double turned = 0.0;
    int started = 0, status, degenerate_run = 0, stalled = 0;
    for (;;) {
        if ((status = refresh(t)) != 0) return status;
        t->passes += 1;
        for (int i = 0; i < p; ++i) {
            Py_ssize_t j = t->basis[i];
            cost_x[i] = j < t->n ? t->lx[j] : 0.0;
            cost_y[i] = j < t->n ? t->ly[j] : 0.0;
        }
        solve_transposed(t, cost_x, yx);
        solve_transposed(t, cost_y, yy);
        /* (normal, tangent) = (d, d rotated by +90 degrees) */
        const double nx = dx, ny = dy, sx = -dy, sy = dx;
        Py_ssize_t entering = -1, next = -1;
        double entering_w[2] = {0.0, 0.0}, next_w[2] = {0.0, 0.0}, next_key = HUGE_VAL;
        double entering_gain = 0.0;
        reduced_costs(t, yx, t->lx, yy, t->ly);
        for (Py_ssize_t j = 0; j < t->n; ++j) {
            if (t->is_basic[j]) continue;
            const double wx = t->wx[j], wy = t->wy[j];
            double size = fabs(wx) + fabs(wy);
            if (!(size > t->flat_tol)) continue;   /* this column never moves the point */
            double along = wx * nx + wy * ny;          /* reduced cost at d */
            if (along > t->angle_tol * size + t->noise_tol) {
                if (entering < 0 || (!t->bland && along > entering_gain)) {
                    entering = j;
                    entering_w[0] = wx;
                    entering_w[1] = wy;
                    entering_gain = along;
                }
                continue;
            }
            /* the column becomes improving when d reaches (turning, -along) in the
             * (normal, tangent) frame, an angle in [0, pi]; pseudo-angle 1 - x/(|x|+|y|)
             * orders those angles without trigonometry */
            double turning = wx * sx + wy * sy;
            double across = -along > 0.0 ? -along : 0.0;
            double key = 1.0 - turning / (fabs(turning) + across);
            if (key < next_key) {
                next_key = key;
                next = j;
                next_w[0] = across;
                next_w[1] = turning;
            }
        }
        if (entering >= 0) {
            int row = leaving_row(t, entering);
            if (row < 0) {                             /* a ray of Y along w */
                chain->ray[0] = entering_w[0];
                chain->ray[1] = entering_w[1];
                if (!started) {                        /* unbounded at the start direction */
                    chain->count = 0;
                    return TRACE_RAY_AT_START;
                }
                double px, py;
                basic_point(t, &px, &py);
                append_vertex(chain, px, py, merge_tol);
                return TRACE_OPEN;
            }
            if (t->pivots >= t->max_pivots) return TRACE_PIVOT_LIMIT;
            degenerate_run = t->x[row] <= t->feasibility_tol ? degenerate_run + 1 : 0;
            stalled += 1;
            t->bland = degenerate_run > 2 * p || stalled > 4 * p;
            pivot(t, row, entering);
            continue;
        }
        /* optimal at d: the basic point is a vertex (or the whole region) */
        double px, py;
        basic_point(t, &px, &py);
        append_vertex(chain, px, py, merge_tol);
        started = 1;
        if (next < 0) return TRACE_CLOSED;             /* optimal in every direction */
        /* the event: d turned by the winner's angle in [0, pi] (0 when rounding already
         * put d on it or past it) */
        double norm = hypot(next_w[0], next_w[1]);
        double step = atan2(next_w[0], next_w[1]);
        double ex = dx * cos(step) - dy * sin(step), ey = dx * sin(step) + dy * cos(step);
        double turn = EVENT_TURN;
        if (2.0 * t->noise_tol > turn * norm) turn = 2.0 * t->noise_tol / norm;
        if (turn > 1e-3) turn = 1e-3;
        if (turned + step + turn >= TWO_PI) return close_chain(chain, merge_tol);
        turned += step + turn;
        stalled = 0;
        degenerate_run = 0;
        t->bland = 0;
        dx = ex * cos(turn) - ey * sin(turn);
        dy = ex * sin(turn) + ey * cos(turn);
    }
}

/* ------------------------------------------------------------------ argument checks */

/* A C-contiguous float64 buffer: (rows, columns) when ndim is 2, (columns,) when 1. */
static int get_matrix(PyObject *object, const char *name, Py_buffer *view, int ndim,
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

static int all_finite(const double *values, Py_ssize_t count)
{
    for (Py_ssize_t i = 0; i < count; ++i)
        if (!isfinite(values[i])) return 0;
    return 1;
}

/* ------------------------------------------------------------------ trace() */

PyDoc_STRVAR(trace_doc,
"trace(M, L, b, dx, dy, max_pivots) -> (status, vertices, ray, pivots, passes)\n\n"
"Boundary of { L beta : M beta = b, beta >= 0 }, traced counter-clockwise from the\n"
"vertex that maximizes (dx, dy) . L beta. M: (p, n) float64, 1 <= p <= 6; L: (2, n);\n"
"b: (p,). status: 0 closed, 1 open (ends in ray), 2 unbounded at the start direction\n"
"(ray only), 3 empty, <0 numerical failure (-1 pivot limit, -2 singular basis, -3\n"
"lost feasibility). vertices: bytes of (v, 2) float64; ray: (x, y); pivots: simplex\n"
"pivots (phase 1 included); passes: reduced-cost passes over the columns.");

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
    if (!get_matrix(m_object, "M", &m_view, 2, p, n, 0)) return NULL;
    if (!get_matrix(l_object, "L", &l_view, 2, 2, n, 0)) {
        PyBuffer_Release(&m_view);
        return NULL;
    }
    if (!get_matrix(b_object, "b", &b_view, 1, 0, p, 0)) {
        PyBuffer_Release(&m_view);
        PyBuffer_Release(&l_view);
        return NULL;
    }
    const double *M = (const double *)m_view.buf, *L = (const double *)l_view.buf;
    const double *b = (const double *)b_view.buf;
    PyObject *result = NULL;
    if (!all_finite(M, p * n) || !all_finite(L, 2 * n) || !all_finite(b, p)) {
        PyErr_SetString(PyExc_ValueError, !all_finite(M, p * n) ? "M: contains NaN or inf"
                        : !all_finite(L, 2 * n) ? "L: contains NaN or inf"
                        : "b: contains NaN or inf");
        goto release;
    }
    Tracer t;
    memset(&t, 0, sizeof t);
    t.p = (int)p;
    t.n = n;
    t.lx = L;
    t.ly = L + n;
    t.max_pivots = max_pivots;
    Chain chain = {NULL, 0, 0, {0.0, 0.0}};
    chain.capacity = (Py_ssize_t)max_pivots + 4;
    t.rows = (double *)malloc((size_t)((p + 2) * n) * sizeof(double));
    t.is_basic = (unsigned char *)calloc((size_t)(n + p), 1);
    chain.vertices = (double *)malloc((size_t)chain.capacity * 2 * sizeof(double));
    if (!t.rows || !t.is_basic || !chain.vertices) {
        PyErr_NoMemory();
        goto free_all;
    }
    double b_scale = 0.0, l_scale = 0.0;
    for (int i = 0; i < t.p; ++i) {
        double sign = b[i] < 0.0 ? -1.0 : 1.0;
        t.b[i] = sign * b[i];
        if (t.b[i] > b_scale) b_scale = t.b[i];
        for (Py_ssize_t j = 0; j < n; ++j) t.rows[i * n + j] = sign * M[i * n + j];
    }
    t.wx = t.rows + p * n;
    t.wy = t.wx + n;
    for (Py_ssize_t j = 0; j < 2 * n; ++j)
        if (fabs(L[j]) > l_scale) l_scale = fabs(L[j]);
    t.feasibility_tol = 1e-10 * (1.0 + b_scale);
    t.pivot_tol = 1e-9;
    t.angle_tol = 1e-11;     /* below EVENT_TURN: an event's winner is improving */
    t.flat_tol = 1e-10 * (1.0 + l_scale);
    t.noise_tol = 1e-13 * (1.0 + l_scale);
    double norm = hypot(dx, dy);
    int status = phase_one(&t);
    if (status == 0)
        status = sweep(&t, dx / norm, dy / norm, &chain, 1e-12 * (1.0 + l_scale));
    {
        Py_ssize_t count = status >= 0 && status != TRACE_EMPTY ? chain.count : 0;
        PyObject *vertices = PyBytes_FromStringAndSize((const char *)chain.vertices,
                                                       count * 2 * (Py_ssize_t)sizeof(double));
        if (vertices != NULL)
            result = Py_BuildValue("(iN(dd)ll)", status, vertices, chain.ray[0],
                                   chain.ray[1], t.pivots, t.passes);
    }
free_all:
    free(t.rows);
    free(t.is_basic);
    free(chain.vertices);
release:
    PyBuffer_Release(&m_view);
    PyBuffer_Release(&l_view);
    PyBuffer_Release(&b_view);
    return result;
}

/* ------------------------------------------------------------------ signed_distance() */

static double piece_distance(const double *piece, double cx, double cy)
{
    double dx = cx - piece[0], dy = cy - piece[1];
    double t = dx * piece[2] + dy * piece[3];
    if (t < piece[4]) t = piece[4];
    if (t > piece[5]) t = piece[5];
    double px = dx - t * piece[2], py = dy - t * piece[3];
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

/* Signed distance of (cx, cy) to the region of e rows and q pieces (checked by the
 * caller: e >= 1, q >= 1, q == e when aligned). */
static double point_distance(const Rows *rows, const double *pieces, Py_ssize_t q,
                             int aligned, double cx, double cy)
{
    const Py_ssize_t e = rows->e;
    const double *ax = rows->ax, *ay = rows->ay, *nb = rows->nb;
    double worst = -HUGE_VAL;
    for (Py_ssize_t i = 0; i < e; ++i) {      /* the common case: inside, max only */
        double violation = ax[i] * cx + ay[i] * cy + nb[i];
        worst = violation > worst ? violation : worst;
    }
    if (worst <= 0.0) return -worst;
    Py_ssize_t worst_row = 0;
    for (Py_ssize_t i = 0; i < e; ++i)
        if (ax[i] * cx + ay[i] * cy + nb[i] == worst) {
            worst_row = i;
            break;
        }
    double nearest = HUGE_VAL;
    if (aligned && q > 5) {
        /* the nearest boundary point lies on the most violated row's piece or at one of
         * its ends. The distance to that piece is an upper bound and the violation a lower
         * bound of the true distance: equal, it is exact (the foot of the perpendicular
         * lies inside the piece). Otherwise the nearest point is a vertex, and the two
         * neighbours on each side are measured too, for rounding where rows nearly agree */
        nearest = piece_distance(pieces + 6 * worst_row, cx, cy);
        if (nearest <= worst * (1.0 + 1e-12)) return -nearest;
        for (Py_ssize_t s = -2; s <= 2; ++s) {
            Py_ssize_t i = ((worst_row + s) % q + q) % q;
            double distance = piece_distance(pieces + 6 * i, cx, cy);
            if (distance < nearest) nearest = distance;
        }
    } else {
        for (Py_ssize_t i = 0; i < q; ++i) {
            double distance = piece_distance(pieces + 6 * i, cx, cy);
            if (distance < nearest) nearest = distance;
        }
    }
    return -nearest;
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
    if (!all_finite(rows, 3 * e)) {
        PyErr_SetString(PyExc_ValueError, "rows: contains NaN or inf");
        return 0;
    }
    for (Py_ssize_t i = 0; i < q; ++i) {
        const double *piece = pieces + 6 * i;
        if (!all_finite(piece, 4) || isnan(piece[4]) || isnan(piece[5]) || piece[4] > piece[5]) {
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
        if (!get_matrix(objects[got], names[got], &views[got], widths[got] ? 2 : 1,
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
        if (!all_finite(points, 2 * n)) {
            PyErr_SetString(PyExc_ValueError, "points: contains NaN or inf");
            goto release;
        }
        Rows columns;
        if (!rows_in_columns(rows, e, &columns)) goto release;
        for (Py_ssize_t k = 0; k < n; ++k)
            out[k] = point_distance(&columns, pieces, q, aligned, points[2 * k],
                                    points[2 * k + 1]);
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
    return get_matrix(object, name, view, 2, *count, width, 0);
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
        for (Py_ssize_t k = 0; k < count; ++k) {
            const unsigned char *pose = poses + POSE_BYTES * k;
            unsigned char *point = cursor + POINT_STEP * k;
            double x = get_f64(pose, big_endian), y = get_f64(pose + 8, big_endian);
            double z = get_f64(pose + 16, big_endian), margin;
            put_f64(point, x);
            put_f64(point + 8, y);
            put_f64(point + 16, z);
            if (!(isfinite(x) && isfinite(y) && isfinite(z))) {
                point[25] = 1;
                margin = NAN;
                invalid += 1;
            } else if (region == 1) {
                margin = -HUGE_VAL;
            } else if (region == 2) {
                margin = HUGE_VAL;
            } else {
                margin = point_distance(&columns, pieces, q, aligned, x, y);
            }
            point[24] = margin >= -tolerance ? 1 : 0;
            put_u32(point + 28, (uint32_t)stance_sec);
            put_f64(point + 32, margin);
            put_u32(point + 40, (uint32_t)stance_nanosec);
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

/* ------------------------------------------------------------------ support_system() */

PyDoc_STRVAR(system_doc,
"support_system(points, normals, tangents, bitangents, friction, generators, offsets,\n"
"               weight, origin, M, L, b, offset) -> None\n\n"
"Fill pp's tracing system Y = offset + {L beta : M beta = b, beta >= 0} of a stance\n"
"(tracing.py derives it from eqs. (2)-(3)): k contact points (k, 3) with orthonormal\n"
"frames (normals, tangents, bitangents), pyramid coefficients friction (k,), m\n"
"generators g_ij = (n + mu (cos phi_j t1 + sin phi_j t2)) / sqrt(1 + mu^2), phi_j =\n"
"pi/4 + 2 pi j / m, robust apex shifts offsets (k, 3) [N], weight W = m|g| [N], moments\n"
"about origin (3,) [m]. Outputs (C-contiguous float64, written): M (4, k m) = rows fx fy\n"
"fz tz of the generators' wrenches, L (2, k m) = (-ty, tx), b (4,) and offset (2,) from\n"
"d = (0, 0, W, 0, 0, 0) - A l - D_xy o, divided by W.");

static PyObject *kernel_support_system(PyObject *self, PyObject *args)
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
    {
        Py_buffer probe;
        if (PyObject_GetBuffer(objects[0], &probe, PyBUF_ND) != 0) {
            PyErr_Clear();
            PyErr_SetString(PyExc_ValueError, "points: expected a float64 array");
            return NULL;
        }
        k = probe.ndim == 2 && probe.shape != NULL ? probe.shape[0] : -1;
        PyBuffer_Release(&probe);
    }
    if (k < 1 || k > 100000 || generators < 3 || generators > 100000
        || k * (Py_ssize_t)generators > 10000000 || !(weight > 0.0) || !isfinite(weight)) {
        PyErr_SetString(PyExc_ValueError,
                        "points, generators, weight: need 1..1e5 points, 3..1e5 generators, "
                        "weight > 0");
        return NULL;
    }
    const Py_ssize_t n = k * generators;
    const char *names[11] = {"points", "normals", "tangents", "bitangents", "friction",
                             "offsets", "origin", "M", "L", "b", "offset"};
    const int ndims[11] = {2, 2, 2, 2, 1, 2, 1, 2, 2, 1, 1};
    const Py_ssize_t rows[11] = {k, k, k, k, 0, k, 0, 4, 2, 0, 0};
    const Py_ssize_t columns[11] = {3, 3, 3, 3, k, 3, 3, n, n, 4, 2};
    for (; got < 11; ++got)
        if (!get_matrix(objects[got], names[got], &views[got], ndims[got], rows[got],
                        columns[got], got >= 7))
            goto release;
    const double *points = views[0].buf, *normals = views[1].buf, *tangents = views[2].buf;
    const double *bitangents = views[3].buf, *friction = views[4].buf;
    const double *offsets = views[5].buf, *origin = views[6].buf;
    double *M = views[7].buf, *L = views[8].buf, *b = views[9].buf, *c0 = views[10].buf;
    if (!all_finite(points, 3 * k) || !all_finite(normals, 3 * k) || !all_finite(tangents, 3 * k)
        || !all_finite(bitangents, 3 * k) || !all_finite(friction, k)
        || !all_finite(offsets, 3 * k) || !all_finite(origin, 3)) {
        PyErr_SetString(PyExc_ValueError, "stance arrays: must be finite");
        goto release;
    }
    for (Py_ssize_t i = 0; i < k; ++i)
        if (!(friction[i] > 0.0)) {
            PyErr_SetString(PyExc_ValueError, "friction: coefficients must be > 0");
            goto release;
        }
    {
        double net[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        for (Py_ssize_t i = 0; i < k; ++i) {
            const double *nrm = normals + 3 * i, *t1 = tangents + 3 * i, *t2 = bitangents + 3 * i;
            const double ax = points[3 * i] - origin[0], ay = points[3 * i + 1] - origin[1];
            const double az = points[3 * i + 2] - origin[2];
            const double mu = friction[i], scale = 1.0 / sqrt(1.0 + mu * mu);
            for (int j = 0; j < generators; ++j) {
                const double phi = 0.25 * M_PI_VALUE + 2.0 * M_PI_VALUE * j / generators;
                const double c = cos(phi), s = sin(phi);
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
    Py_INCREF(Py_None);
    result = Py_None;
release:
    for (int i = 0; i < got; ++i) PyBuffer_Release(&views[i]);
    return result;
}

static PyMethodDef kernel_methods[] = {
    {"trace", kernel_trace, METH_VARARGS, trace_doc},
    {"signed_distance", kernel_signed_distance, METH_VARARGS, distance_doc},
    {"answer_query", kernel_answer_query, METH_VARARGS, answer_doc},
    {"support_system", kernel_support_system, METH_VARARGS, system_doc},
    /* IPR's LP (9) and bookkeeping: _ipr_kernel.c */
    {"dual_simplex", ipr_dual_simplex, METH_VARARGS, ipr_dual_simplex_doc},
    {"clip_outer", ipr_clip_outer, METH_VARARGS, ipr_clip_outer_doc},
    {"chord_region", ipr_chord_region, METH_VARARGS, ipr_chord_region_doc},
    {"beyond_bounds", ipr_beyond_bounds, METH_VARARGS, ipr_beyond_bounds_doc},
    {"settle", ipr_settle, METH_VARARGS, ipr_settle_doc},
    {"margin_simplex", margin_simplex, METH_VARARGS, margin_simplex_doc},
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
