/*
 * _tracer: the boundary of Y = { L beta : M beta = b, beta >= 0 }, part of the _kernel
 * extension module (method table in _kernel.c, declarations in _kernel.h).
 *
 *   tracer_run(M, L, b, p, n, dx, dy, max_pivots, out)   boundary of Y, counter-clockwise
 *   tracer_run_released(same)                           the same, the GIL released around it
 *
 * Its callers check the arrays: trace() in _kernel.c (the Python entry; the wrapper is
 * robust_equilibrium_ros/kernel.py) and stance_polygon() in _stance.c, so no input can
 * make it read or write out of bounds. It touches no Python object (its callers run it
 * without the GIL, _gil.h). No third-party library.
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
 * at a fixed objective.
 *
 * Cost per pivot (issue 17; the pricing in _tracer_pricing.h). The basis inverse B^-1
 * (p x p, row-major) and the reduced costs w_j are carried from pivot to pivot by the
 * rank-one (product form) step: with q entering at basis position r and rho = row r of
 * the new B^-1,
 *
 *     w_j <- w_j - w_q (rho . M_j),
 *
 * one pass of p + 2 multiply-adds per column over the row-major M, which the compiler
 * vectorizes; the pricing pass (reduced cost along d, the event angle) is a second
 * branch-free loop that keeps the lowest score's lane-wise minima in registers. Every
 * REFACTOR_EVERY pivots (and after a small pivot element) the basis is factorized afresh
 * (LU with partial pivoting), B^-1, the basic values and every reduced cost recomputed
 * from the input (one pass), so rounding does not accumulate. The event's winner enters at
 * once (no pricing pass between the event and its pivot), and the direction turns without
 * trigonometry. What a pivot costs besides its columns (the ratio test, the basis update,
 * the vertex and the event, the refactorizations and phase 1 spread over the pivots) is
 * ~0.1 us, as much as ~90 columns' pricing and update: at 4 generators (32 columns) it is
 * most of a trace (benchmarks/bench_kernel.py prints the split). Each pivot is a chain of
 * dependent steps: pricing, then the entering column, then the ratio test, then the pivot's
 * division, then the new row of B^-1, then every w, then the next pricing. No stage is most
 * of it, and fusing the update into the pricing pass measured slower, as did branch-free
 * selects in the ratio test, the LU and the lane merge (the branches are well predicted).
 * benchmarks/results/kernel_pivot.md has the profile.
 */
#include "_kernel.h"
#include "_tolerances.h"
#include "_gil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "_tracer_basis.h"
#include "_tracer_pricing.h"

/* ------------------------------------------------------------------ phase 1 */

/* Phase 1's entering column: the first non-basic j whose reduced cost (y M)_j exceeds
 * threshold (1 + size_j), or -1. Each column's cost is summed only until the first such
 * column (the first improving one usually comes early, and phase 1's pricing is the first
 * index, not the largest cost), over the rows with y_i != 0 in row order: the sums of
 * times_rows, the same bits. */
static Py_ssize_t phase_one_entering(const Tracer *t, const double *y, double threshold)
{
    const Py_ssize_t n = t->n;
    const double *rows[MAX_ROWS];
    double factors[MAX_ROWS];
    int live = 0;
    for (int i = 0; i < t->p; ++i)
        if (y[i] != 0.0) {
            rows[live] = t->rows + i * n;
            factors[live++] = y[i];
        }
    /* y = 0 (every artificial out): every cost is 0, below the positive threshold */
    if (live == 0 && threshold > 0.0) return -1;
    for (Py_ssize_t j = 0; j < n; ++j) {
        if (t->is_basic[j]) continue;
        double cost = 0.0;
        for (int k = 0; k < live; ++k) cost += factors[k] * rows[k][j];
        if (cost > threshold * (1.0 + t->size[j])) return j;
    }
    return -1;
}

/* Phase 1: maximize -sum(artificials) from the all-artificial basis. Then drive the
 * artificials out where a real column can replace them; those left sit on redundant rows
 * (e.g. one contact point: the vertical moment is a combination of the forces). */
static int phase_one(Tracer *t)
{
    const int p = t->p;
    const Py_ssize_t n = t->n;
    double y[MAX_ROWS], alpha[MAX_ROWS];
    int status, fresh;
    for (int i = 0; i < p; ++i) {
        t->basis[i] = n + i;
        t->is_basic[n + i] = 1;
    }
    if ((status = refactor_identity(t)) != 0) return status;
    for (;;) {
        double y_norm = 0.0;
        for (int k = 0; k < p; ++k) {     /* y = -(1 on artificial rows) B^-1 */
            double s = 0.0;
            for (int i = 0; i < p; ++i)
                if (t->basis[i] >= n) s -= t->inverse[i * p + k];
            y[k] = -s;            /* reduced costs -y_cost M = +(sum_art B^-1) M */
            y_norm += fabs(s);
        }
        const Py_ssize_t entering = phase_one_entering(
            t, y, TRACE_PHASE_ONE_PRICE * (1.0 + y_norm));
        if (entering < 0) break;
        basis_solve(t, entering, alpha);
        int row = leaving_row(t, alpha);
        if (row < 0) return TRACE_SINGULAR;   /* phase 1 is bounded: numerical trouble */
        if (t->pivots >= t->max_pivots) return TRACE_PIVOT_LIMIT;
        if ((status = pivot(t, row, entering, alpha, &fresh)) != 0) return status;
    }
    double infeasibility = 0.0;
    for (int i = 0; i < p; ++i)
        if (t->basis[i] >= n) infeasibility += t->x[i];
    if (infeasibility > t->feasibility_tol) return TRACE_EMPTY;
    for (int i = 0; i < p; ++i) {
        if (t->basis[i] < n) continue;
        Py_ssize_t replacement = -1;
        double best = TRACE_ARTIFICIAL_OUT;
        for (Py_ssize_t j = 0; j < n; ++j) {
            if (t->is_basic[j]) continue;
            basis_solve(t, j, alpha);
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
            basis_solve(t, replacement, alpha);
            if ((status = pivot(t, i, replacement, alpha, &fresh)) != 0) return status;
        }
    }
    return refactor(t);
}

/* ------------------------------------------------------------------ the chain */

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
    double *vertices;   /* 2 * capacity, malloc'ed */
    Py_ssize_t count, capacity, limit;   /* limit: the most vertices a trace can append */
    int out_of_memory;
    double ray[2];
    Py_ssize_t *bases;  /* NULL, or p * capacity: each vertex's basis (tracer_run_bases) */
    const Py_ssize_t *stop;   /* NULL, or stop_count sorted bases that end the sweep */
    Py_ssize_t stop_count, joined;   /* joined: the stop basis recorded, or -1 */
} Chain;

/* The basis of the tracer into vertex slot `slot`: the latest record of a point wins, the
 * one optimal at the normal of the edge that leaves it (tracer_run_bases); past the first
 * vertex, a basis of the stop set ends the sweep (chain->joined). */
static void keep_basis(Chain *chain, const Tracer *t, Py_ssize_t slot)
{
    const int p = t->p;
    if (chain->bases == NULL) return;
    memcpy(chain->bases + slot * p, t->basis, (size_t)p * sizeof(Py_ssize_t));
    if (chain->stop == NULL || slot == 0) return;
    Py_ssize_t sorted[MAX_ROWS];
    for (int k = 0; k < p; ++k) {            /* insertion sort of p <= 6 indices */
        int at = k;
        while (at > 0 && sorted[at - 1] > t->basis[k]) {
            sorted[at] = sorted[at - 1];
            --at;
        }
        sorted[at] = t->basis[k];
    }
    for (Py_ssize_t i = 0; i < chain->stop_count; ++i)
        if (memcmp(chain->stop + i * p, sorted, (size_t)p * sizeof(Py_ssize_t)) == 0) {
            chain->joined = i;
            return;
        }
}

/* The boundary runs straight on at b (from a to c): b is no vertex. */
static int straight(const double *a, const double *b, double cx, double cy)
{
    double ex = b[0] - a[0], ey = b[1] - a[1], fx = cx - b[0], fy = cy - b[1];
    double cross = ex * fy - ey * fx, dot = ex * fx + ey * fy;
    /* |e| |f| as one square root (vertices lie within ~1e4 m: no overflow) */
    return dot > 0.0 && cross < STRAIGHT_TURN * sqrt((ex * ex + ey * ey) * (fx * fx + fy * fy));
}

/* Room for one more vertex: the chain starts small (a polygon has about one vertex per
 * column) and doubles, up to its limit (max_pivots + 4 > the vertices a trace appends);
 * the vertices' bases (tracer_run_bases, p per vertex) grow with it. */
static int chain_room(Chain *chain, int p)
{
    if (chain->count < chain->capacity) return 1;
    if (chain->capacity >= chain->limit) return 0;
    Py_ssize_t capacity = 2 * chain->capacity;
    if (capacity > chain->limit) capacity = chain->limit;
    double *grown = (double *)realloc(chain->vertices, (size_t)capacity * 2 * sizeof(double));
    if (grown == NULL) {
        chain->out_of_memory = 1;
        return 0;
    }
    chain->vertices = grown;
    if (chain->bases != NULL) {
        Py_ssize_t *bases = (Py_ssize_t *)realloc(
            chain->bases, (size_t)(capacity * p) * sizeof(Py_ssize_t));
        if (bases == NULL) {
            chain->out_of_memory = 1;
            return 0;
        }
        chain->bases = bases;
    }
    chain->capacity = capacity;
    return 1;
}

static void append_vertex(Chain *chain, const Tracer *t, double x, double y,
                          double tolerance)
{
    if (chain->count > 0) {
        double dx = x - chain->vertices[2 * chain->count - 2];
        double dy = y - chain->vertices[2 * chain->count - 1];
        if (fabs(dx) <= tolerance && fabs(dy) <= tolerance) {
            keep_basis(chain, t, chain->count - 1);
            return;
        }
    }
    if (chain->count >= 2 && straight(chain->vertices + 2 * chain->count - 4,
                                      chain->vertices + 2 * chain->count - 2, x, y)) {
        chain->vertices[2 * chain->count - 2] = x;      /* the last point was on an edge */
        chain->vertices[2 * chain->count - 1] = y;
        keep_basis(chain, t, chain->count - 1);
        return;
    }
    if (!chain_room(chain, t->p)) return;
    chain->vertices[2 * chain->count] = x;
    chain->vertices[2 * chain->count + 1] = y;
    keep_basis(chain, t, chain->count);
    chain->count += 1;
}

/* A closed chain ends where it began: drop the repeated first vertex, and the points
 * where the boundary runs straight on across the seam. */
static int close_chain(Chain *chain, int p, double tolerance)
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
            if (chain->bases != NULL)
                memmove(chain->bases, chain->bases + p,
                        (size_t)(p * (n - 1)) * sizeof(Py_ssize_t));
            chain->count = n - 1;
        } else {
            break;
        }
    }
    return TRACE_CLOSED;
}

/* ------------------------------------------------------------------ the sweep */

/* 1 / sqrt(1 + EVENT_TURN^2), the scale of the usual turn */
#define EVENT_TURN_SCALE (1.0 / sqrt(1.0 + EVENT_TURN * EVENT_TURN))

/* Counter-clockwise pseudo-angle in [0, 4) of (x, y) (a monotone stand-in for atan2). */
static double pseudo_angle(double x, double y)
{
    double r = x / (fabs(x) + fabs(y));
    return y >= 0.0 ? 1.0 - r : 3.0 + r;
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
 * cannot cycle. The event's winner, improving there, enters first. Vertices whose two
 * edges differ by less than that turn are cut off, which moves the boundary inwards by at
 * most the edge length times the turn (~1e-9 m per m). The sweep ends when d passes the
 * start direction again (one full turn, followed by its pseudo-angle). */

static int sweep(Tracer *t, double dx, double dy, Chain *chain, double merge_tol)
{
    const int p = t->p;
    const double start_x = dx, start_y = dy;
    double alpha[MAX_ROWS], turned = 0.0;
    int started = 0, status, degenerate_run = 0, stalled = 0, fresh;
    Py_ssize_t pending = -1;      /* the event's winner, to enter before any pricing */
    fresh_costs(t);
    for (;;) {
        Pricing choice = {pending, -1, 0.0, 0.0};
        if (pending < 0) choice = price(t, dx, dy);
        pending = -1;
        if (choice.entering >= 0) {
            const Py_ssize_t q = choice.entering;
            const double qx = t->wx[q], qy = t->wy[q];
            basis_solve(t, q, alpha);
            int row = leaving_row(t, alpha);
            if (row < 0) {                             /* a ray of Y along w */
                chain->ray[0] = qx;
                chain->ray[1] = qy;
                if (!started) {                        /* unbounded at the start direction */
                    chain->count = 0;
                    return TRACE_RAY_AT_START;
                }
                double px, py;
                basic_point(t, &px, &py);
                append_vertex(chain, t, px, py, merge_tol);
                return TRACE_OPEN;
            }
            if (t->pivots >= t->max_pivots) return TRACE_PIVOT_LIMIT;
            degenerate_run = t->x[row] <= t->feasibility_tol ? degenerate_run + 1 : 0;
            stalled += 1;
            t->bland = degenerate_run > 2 * p || stalled > 4 * p;
            if ((status = pivot(t, row, q, alpha, &fresh)) != 0) return status;
            if (fresh) fresh_costs(t);
            else update_costs(t, row, qx, qy);
            continue;
        }
        /* optimal at d: the basic point is a vertex (or the whole region) */
        double px, py;
        basic_point(t, &px, &py);
        append_vertex(chain, t, px, py, merge_tol);
        if (chain->joined >= 0) return TRACE_JOINED;
        started = 1;
        if (choice.next < 0) return TRACE_CLOSED;      /* optimal in every direction */
        /* the event: d turned to (turning, across) in the (d, d rotated +90 degrees)
         * frame, an angle in [0, pi] (0 when rounding already put d on it or past it) */
        const double norm = choice.across < SQUARE_SAFE && fabs(choice.turning) < SQUARE_SAFE
            ? sqrt(choice.across * choice.across + choice.turning * choice.turning)
            : hypot(choice.across, choice.turning);    /* hypot only where squares overflow */
        const double c = choice.turning / norm, s = choice.across / norm;
        const double ex = dx * c - dy * s, ey = dx * s + dy * c;
        double turn = EVENT_TURN;
        if (2.0 * t->noise_tol > turn * norm) turn = 2.0 * t->noise_tol / norm;
        if (turn > MAX_EVENT_TURN) turn = MAX_EVENT_TURN;
        /* turned by atan(turn) (turn <= 1e-3: the same angle to 3e-7 of itself); the
         * usual turn's scale is a constant (sqrt is correctly rounded: the same bits) */
        const double scale = turn == EVENT_TURN ? EVENT_TURN_SCALE : 1.0 / sqrt(1.0 + turn * turn);
        const double nx = (ex - turn * ey) * scale, ny = (ey + turn * ex) * scale;
        const double angle = pseudo_angle(nx * start_x + ny * start_y,
                                          ny * start_x - nx * start_y);
        if (angle < turned - 1.0) return close_chain(chain, p, merge_tol);   /* a full turn */
        turned = angle;
        stalled = 0;
        degenerate_run = 0;
        t->bland = 0;
        dx = nx;
        dy = ny;
        const double wx = t->wx[choice.next], wy = t->wy[choice.next];
        if (wx * dx + wy * dy > t->angle_tol * (fabs(wx) + fabs(wy)) + t->noise_tol)
            pending = choice.next;
    }
}

/* ------------------------------------------------------------------ the C entry */

int tracer_run(const double *M, const double *L, const double *b, int p, Py_ssize_t n,
               double dx, double dy, long max_pivots, TraceResult *out)
{
    return tracer_run_bases(M, L, b, p, n, dx, dy, max_pivots, 0, NULL, NULL, 0, out);
}

/* tracer_run without the GIL when the work is worth a release (about a pivot per column,
 * p + 2 per column each: _gil.h's rule). The caller keeps M, L and b alive and unchanged
 * meanwhile: its own memory, or buffer views it holds. */
int tracer_run_released(const double *M, const double *L, const double *b, int p,
                        Py_ssize_t n, double dx, double dy, long max_pivots, TraceResult *out)
{
    PyThreadState *released = gil_release((double)(p + 2) * (double)n * (double)n);
    int ran = tracer_run(M, L, b, p, n, dx, dy, max_pivots, out);
    gil_take(released);
    return ran;
}

/* doubles of the largest work block kept on the stack (8 KiB: 5 n doubles up to n = 200) */
#define SMALL_BLOCK_DOUBLES 1024

/* max |values[j]| over finite values, as the scalar running maximum has it (a maximum
 * rounds nothing: the same value in any order), over 4 lanes at a time. */
KERNEL_COLUMN_LOOP static double largest_magnitude(const double *values, Py_ssize_t count)
{
    double largest = 0.0;
    Py_ssize_t j = 0;
#if defined(__GNUC__)
    /* the lanes as one 4-double vector, |v| by clearing the sign bit (fabs's bits), the
     * larger by a compare and a bit-mask select */
    typedef double doubles4 __attribute__((vector_size(32)));
    typedef long long longs4 __attribute__((vector_size(32)));
    const long long magnitude_bits = 0x7fffffffffffffffLL;
    const longs4 magnitude = {magnitude_bits, magnitude_bits, magnitude_bits, magnitude_bits};
    doubles4 lanes = {0.0, 0.0, 0.0, 0.0};
    for (; j + 4 <= count; j += 4) {
        doubles4 value;
        memcpy(&value, values + j, sizeof value);
        value = (doubles4)((longs4)value & magnitude);
        const longs4 larger = value > lanes;
        lanes = (doubles4)(((longs4)value & larger) | ((longs4)lanes & ~larger));
    }
#else
    double lanes[4] = {0.0, 0.0, 0.0, 0.0};
    for (; j + 4 <= count; j += 4)
        for (int l = 0; l < 4; ++l) {
            const double value = fabs(values[j + l]);
            lanes[l] = value > lanes[l] ? value : lanes[l];
        }
#endif
    for (; j < count; ++j) largest = fabs(values[j]) > largest ? fabs(values[j]) : largest;
    for (int l = 0; l < 4; ++l) largest = lanes[l] > largest ? lanes[l] : largest;
    return largest;
}

/* size_j = sum_i |M_ij|, summed in row order (phase 1's threshold), one pass per row. */
KERNEL_COLUMN_LOOP static void column_sizes(const double *M, int p, Py_ssize_t n,
                                            double *restrict size)
{
    memset(size, 0, (size_t)n * sizeof(double));
    for (int i = 0; i < p; ++i) {
        const double *restrict m = M + i * n;
        for (Py_ssize_t j = 0; j < n; ++j) size[j] += fabs(m[j]);
    }
}

/* hypot(dx, dy), exactly: hypot(x, +-0) is |x| (C99 F.9.4.3), taken without the call for
 * an axis direction (the usual start, (1, 0)). */
static double direction_norm(double dx, double dy)
{
    if (dy == 0.0) return fabs(dx);
    if (dx == 0.0) return fabs(dy);
    return hypot(dx, dy);
}

/* A warm start instead of phase 1: `basis` (p distinct indices of [M | I]) primal feasible
 * with no artificial above zero; 0 when taken, else the tracer as it was. */
static int warm_start(Tracer *t, const Py_ssize_t *basis)
{
    const Py_ssize_t n = t->n;
    int status = TRACE_SINGULAR;
    for (int i = 0; i < t->p; ++i) {
        if (basis[i] < 0 || basis[i] >= n + t->p || t->is_basic[basis[i]]) goto undo;
        t->basis[i] = basis[i];
        t->is_basic[basis[i]] = 1;
    }
    if ((status = refactor(t)) != 0) goto undo;
    for (int i = 0; i < t->p; ++i)
        if (t->basis[i] >= n && t->x[i] > t->feasibility_tol) {
            status = TRACE_LOST_FEASIBILITY;
            goto undo;
        }
    return 0;
undo:
    memset(t->is_basic, 0, (size_t)(n + t->p));
    return status;
}

int tracer_run_bases(const double *M, const double *L, const double *b, int p, Py_ssize_t n,
                     double dx, double dy, long max_pivots, int with_bases,
                     const Py_ssize_t *warm_basis, const Py_ssize_t *stop,
                     Py_ssize_t stop_count, TraceResult *out)
{
    Tracer t;
    /* every field the trace reads before writing it (the basis, its factorization and
     * B^-1 are written by phase 1's first refactorization) */
    t.p = p;
    t.n = n;
    t.lx = L;
    t.ly = L + n;
    t.max_pivots = max_pivots;
    t.pivots = t.passes = 0;
    t.since_refactor = 0;
    t.bland = 0;
    memset(out, 0, sizeof *out);
    Chain chain = {NULL, 0, 0, (Py_ssize_t)max_pivots + 4, 0, {0.0, 0.0},
                   NULL, with_bases ? stop : NULL, stop_count, -1};
    chain.capacity = 2 * n + 16 < chain.limit ? 2 * n + 16 : chain.limit;
    /* the rows of M flipped where b < 0 (so that b >= 0); M itself when none is (pp's
     * systems: b = (0, 0, m g, 0)), which spares a copy per trace */
    int flipped = 0;
    for (int i = 0; i < p; ++i) flipped |= b[i] < 0.0;
    /* one block: the flipped rows (p x n, if any), wx, wy (n + p each), key, row, size
     * (n each), then is_basic (n + p) */
    const size_t copied = flipped ? (size_t)p * (size_t)n : 0;
    const size_t doubles = copied + 5 * (size_t)n + 2 * (size_t)p;
    const size_t block_bytes = doubles * sizeof(double) + (size_t)(n + p);
    /* a small trace's block on the stack (a malloc and a free less per trace) */
    double small_block[SMALL_BLOCK_DOUBLES];
    double *block = block_bytes <= sizeof small_block ? small_block
                                                      : (double *)malloc(block_bytes);
    chain.vertices = (double *)malloc((size_t)chain.capacity * 2 * sizeof(double));
    if (with_bases)
        chain.bases = (Py_ssize_t *)malloc((size_t)(chain.capacity * p) * sizeof(Py_ssize_t));
    if (!block || !chain.vertices || (with_bases && !chain.bases)) {
        if (block != small_block) free(block);
        free(chain.vertices);
        free(chain.bases);
        return 0;                  /* no exception here: the caller may not hold the GIL */
    }
    t.rows = flipped ? block : M;
    t.wx = block + copied;
    t.wy = t.wx + n + p;
    t.key = t.wy + n + p;
    t.row = t.key + n;
    t.size = t.row + n;
    t.is_basic = (unsigned char *)(block + doubles);
    memset(t.is_basic, 0, (size_t)(n + p));
    double b_scale = 0.0, l_scale = 0.0;
    column_sizes(M, p, n, t.size);
    for (int i = 0; i < t.p; ++i) {
        const double sign = b[i] < 0.0 ? -1.0 : 1.0;
        t.b[i] = sign * b[i];
        if (t.b[i] > b_scale) b_scale = t.b[i];
        const double *restrict m = M + i * n;
        if (flipped) {
            double *restrict row = block + i * n;
            for (Py_ssize_t j = 0; j < n; ++j) row[j] = sign * m[j];
        }
    }
    l_scale = largest_magnitude(L, 2 * n);
    t.feasibility_tol = TRACE_FEASIBILITY_TOL * (1.0 + b_scale);
    t.pivot_tol = TRACE_PIVOT_TOL;
    t.angle_tol = TRACE_ANGLE_TOL;
    t.flat_tol = TRACE_FLAT_TOL * (1.0 + l_scale);
    t.noise_tol = TRACE_NOISE_TOL * (1.0 + l_scale);
    double norm = direction_norm(dx, dy);
    int status = warm_basis != NULL ? warm_start(&t, warm_basis) : -1;
    if (status != 0) status = phase_one(&t);
    if (status == 0)
        status = sweep(&t, dx / norm, dy / norm, &chain, TRACE_MERGE_TOL * (1.0 + l_scale));
    if (block != small_block) free(block);
    if (chain.out_of_memory) {
        free(chain.vertices);
        free(chain.bases);
        return 0;
    }
    out->status = status;
    out->vertices = chain.vertices;
    out->bases = chain.bases;
    out->joined = chain.joined;
    out->count = status >= 0 && status != TRACE_EMPTY ? chain.count : 0;
    out->ray[0] = chain.ray[0];
    out->ray[1] = chain.ray[1];
    out->pivots = t.pivots;
    out->passes = t.passes;
    return 1;
}
