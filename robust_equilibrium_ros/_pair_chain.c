/*
 * _pair_chain: a dynamic region's vertex chain from its vertices' bases, and the check that
 * another pair's chain of bases is this pair's region too (the warm start of
 * pair_margins, _dynamic.c). Part of the _kernel extension module; it touches no Python
 * object (its caller runs it without the GIL).
 *
 * The system is a pair's Y = { L beta : M beta = b, beta >= 0 } (M 4 x n, L 2 x n:
 * dynamic.py's module docstring). A basis B is 4 column indices of [M | S] (S = diag of
 * the signs that make b >= 0: the tracer's artificial columns, index n + i).
 *
 * One answer per basis. The vertex of B is computed afresh from the input: the indices
 * sorted, B factorized (LU, partial pivoting), x = B^-1 b, v = L_B x. So a vertex
 * depends only on its basis, not on the pivots that found it: where every vertex has one
 * optimal basis, the traced chain and a chain checked here give the same bits.
 *
 * The check (LP duality). A counter-clockwise chain v_0..v_{k-1} (k >= 3, every turn to
 * the left, one turn around) with bases B_i is exactly Y when
 *   (a) every B_i is primal feasible: x_i >= 0 (and no artificial above zero), so v_i is
 *       in Y and conv(v) is inside Y;
 *   (b) every B_i is optimal at the outward normal d_i of the edge v_i -> v_{i+1}: no
 *       column improves d_i . L beta, i.e. the reduced costs along d_i,
 *       d_i . L_j - u_i . M_j with u_i = B_i^-T (d_i . L_B), are <= the tracer's rounding
 *       level (TRACE_NOISE_TOL (1 + max |L|); the tracer itself lets a column improve
 *       only beyond that plus TRACE_ANGLE_TOL |w|_1, so nothing the tracer would see
 *       passes), so max over Y of d_i . y = d_i . v_i and Y lies inside every edge's
 *       half-plane, whose intersection is conv(v).
 * (b) costs one pass over the columns per edge (p + 2 multiply-adds per column), against
 * the tracer's ~38 pivots of two passes each per region (phase 1, phase 2, the sweep's
 * degenerate pivots). The check stops at the first vertex that fails.
 *
 * The walk (a chain that breaks). Going round the chain from a vertex that holds, each
 * next vertex is kept while (a) and (b) hold for its edge; across a break the tracer
 * runs from the vertex before (its basis optimal at that edge's normal: no phase 1 or 2)
 * with the rest of the chain as its stop set, and the piece it traces (exact by the
 * tracer's own rule) is spliced in where its sweep records one of those bases again. So
 * every edge of the walked chain is either checked by (b) or traced, and it is convex
 * once around: the region. Each break costs the pivots across it, not a whole trace.
 *
 * The local check (a pair needs its margin, not its whole region). With (a) on every
 * vertex and the chain convex, conv(v) is inside Y; let s be the CoM's signed distance to
 * conv(v) and F the edges that give it (the least slack inside, the nearest segment
 * outside; with ties, a nearest vertex's two edges). When (b) holds on F, those edges lie
 * on Y's boundary lines with Y on their inner side, so the signed distance to Y is s too:
 * inside, Y contains conv(v), whose depth is s, and no point of Y lies beyond F's least
 * slack; outside, the nearest point of conv(v) is in Y and the CoM lies in its normal
 * cone, which F's half-planes (containing Y) share. (b) is also checked on F's
 * neighbours, so that F's end points are Y's vertices: the margin is computed on the same
 * vertices (the same bases) as on Y's whole chain, the same bits where each vertex has
 * one optimal basis. It costs (a) and a few passes instead of (a) and a pass per vertex,
 * and it answers where a far vertex breaks the chain. pair_chain_distance computes the
 * margin with hypot only on the edges within 1e-9 (of the chain's scale) of the best:
 * the other edges cannot give the max or min of the exact values, so its bits are those
 * of every edge's exact values.
 */
#include "_kernel.h"
#include "_tolerances.h"
#include "_lu.h"

#include <math.h>
#include <string.h>

#define ROWS 4

/* The pair's tolerances, scaled as the tracer scales them (_tracer.c's tracer_run). */
void pair_system_init(PairSystem *s, const double *M, const double *L, const double *b,
                      Py_ssize_t n, double l_scale, long *passes, long *factors)
{
    s->passes = passes;
    s->factors = factors;
    double b_scale = 0.0;
    s->M = M;
    s->L = L;
    s->b = b;
    s->n = n;
    for (int i = 0; i < ROWS; ++i)
        if (fabs(b[i]) > b_scale) b_scale = fabs(b[i]);
    s->feasibility_tol = TRACE_FEASIBILITY_TOL * (1.0 + b_scale);
    s->noise_tol = TRACE_NOISE_TOL * (1.0 + l_scale);
}

double pair_l_scale(const double *L, Py_ssize_t n)
{
    double l_scale = 0.0;
    for (Py_ssize_t j = 0; j < 2 * n; ++j)
        if (fabs(L[j]) > l_scale) l_scale = fabs(L[j]);
    return l_scale;
}

typedef PairFactor Factor;

/* Sort the basis, check its indices and factorize it; 0 when invalid or singular. */
static int factor_basis(const PairSystem *s, const Py_ssize_t *basis, Factor *f)
{
    *s->factors += 1;
    const Py_ssize_t n = s->n;
    for (int k = 0; k < ROWS; ++k) {
        Py_ssize_t j = basis[k];
        if (j < 0 || j >= n + ROWS) return 0;       /* a basis from elsewhere: not trusted */
        int at = k;
        while (at > 0 && f->column[at - 1] > j) {
            f->column[at] = f->column[at - 1];
            --at;
        }
        f->column[at] = j;
    }
    double *a = f->lu, scale = 0.0;
    for (int k = 0; k < ROWS; ++k) {
        Py_ssize_t j = f->column[k];
        if (k > 0 && j == f->column[k - 1]) return 0;   /* a column twice */
        for (int i = 0; i < ROWS; ++i) {
            double value = j < n ? s->M[i * n + j]
                                 : (j - n == i ? (s->b[i] < 0.0 ? -1.0 : 1.0) : 0.0);
            a[i * ROWS + k] = value;
            if (fabs(value) > scale) scale = fabs(value);
        }
    }
    return lu_factor_in_place(a, f->perm, ROWS, scale);
}

/* x = B^-1 b. */
static void solve_basis(const Factor *f, const double *rhs, double *x)
{
    const double *a = f->lu;
    double z[ROWS];
    for (int i = 0; i < ROWS; ++i) {
        double sum = rhs[f->perm[i]];
        for (int c = 0; c < i; ++c) sum -= a[i * ROWS + c] * z[c];
        z[i] = sum;
    }
    for (int i = ROWS - 1; i >= 0; --i) {
        double sum = z[i];
        for (int c = i + 1; c < ROWS; ++c) sum -= a[i * ROWS + c] * x[c];
        x[i] = sum / a[i * ROWS + i];
    }
}

/* y = B^-T c (B^T = U^T L^T P). */
static void solve_transposed(const Factor *f, const double *c, double *y)
{
    const double *a = f->lu;
    double z[ROWS], u[ROWS];
    for (int i = 0; i < ROWS; ++i) {              /* U^T z = c */
        double sum = c[i];
        for (int r = 0; r < i; ++r) sum -= a[r * ROWS + i] * z[r];
        z[i] = sum / a[i * ROWS + i];
    }
    for (int i = ROWS - 1; i >= 0; --i) {         /* L^T u = z */
        double sum = z[i];
        for (int r = i + 1; r < ROWS; ++r) sum -= a[r * ROWS + i] * u[r];
        u[i] = sum;
    }
    for (int i = 0; i < ROWS; ++i) y[f->perm[i]] = u[i];
}

/* The vertex L_B x of a primal feasible basis (negative rounding clamped to 0, as the
 * tracer does); 0 when the basis is invalid, singular or infeasible. */
static int basis_vertex(const PairSystem *s, const Factor *f, double *v)
{
    double x[ROWS], vx = 0.0, vy = 0.0;
    solve_basis(f, s->b, x);
    for (int k = 0; k < ROWS; ++k) {
        Py_ssize_t j = f->column[k];
        if (!(x[k] >= -s->feasibility_tol)) return 0;
        if (x[k] < 0.0) x[k] = 0.0;
        if (j >= s->n) {
            if (x[k] > s->feasibility_tol) return 0;   /* an artificial carries load */
            continue;
        }
        vx += s->L[j] * x[k];
        vy += s->L[s->n + j] * x[k];
    }
    v[0] = vx;
    v[1] = vy;
    return 1;
}

int pair_chain_vertices(const PairSystem *s, const Py_ssize_t *bases, Py_ssize_t count,
                        double *vertices)
{
    Factor f;
    for (Py_ssize_t i = 0; i < count; ++i)
        if (!factor_basis(s, bases + ROWS * i, &f) || !basis_vertex(s, &f, vertices + 2 * i))
            return 0;
    return 1;
}

/* Counter-clockwise pseudo-angle in [0, 4) of (x, y). */
static double pseudo_angle(double x, double y)
{
    double r = x / (fabs(x) + fabs(y));
    return y >= 0.0 ? 1.0 - r : 3.0 + r;
}

/* |(x, y)| for decisions (not for a margin's bits): sqrt of the sum of squares, hypot
 * where that would overflow or underflow */
static double fast_length(double x, double y)
{
    const double square = x * x + y * y;
    return isfinite(square) && square > 1e-280 ? sqrt(square) : hypot(x, y);
}

/* A strictly convex counter-clockwise chain that goes once around. */
static int convex_chain(const double *v, Py_ssize_t count)
{
    Py_ssize_t wraps = 0;
    const double first = fast_length(v[2] - v[0], v[3] - v[1]);
    double e = first;
    for (Py_ssize_t i = 0; i < count; ++i) {
        const double *a = v + 2 * i, *b = v + 2 * ((i + 1) % count);
        const double *c = v + 2 * ((i + 2) % count);
        const double ex = b[0] - a[0], ey = b[1] - a[1], fx = c[0] - b[0], fy = c[1] - b[1];
        const double f = i + 1 < count ? fast_length(fx, fy) : first;
        if (!(e > MIN_EDGE_LENGTH) || !(f > MIN_EDGE_LENGTH)) return 0;
        /* a left turn by more than the tracer's straight-on bound */
        if (!(ex * fy - ey * fx > STRAIGHT_TURN * e * f)) return 0;
        if (pseudo_angle(fx, fy) < pseudo_angle(ex, ey)) ++wraps;
        e = f;
    }
    return wraps == 1;
}

/* (b) of the header: B (factorized) optimal at direction (dx, dy). */
KERNEL_COLUMN_LOOP static int optimal_at(const PairSystem *s, const Factor *f, double dx,
                                         double dy)
{
    const Py_ssize_t n = s->n;
    const double *restrict lx = s->L, *restrict ly = s->L + n;
    double c[ROWS], u[ROWS];
    for (int k = 0; k < ROWS; ++k) {
        Py_ssize_t j = f->column[k];
        c[k] = j < n ? dx * lx[j] + dy * ly[j] : 0.0;
    }
    solve_transposed(f, c, u);
    const double *restrict m0 = s->M, *restrict m1 = m0 + n, *restrict m2 = m1 + n;
    const double *restrict m3 = m2 + n;
    const double noise_tol = s->noise_tol;
    int improving = 0;
    *s->passes += 1;
    for (Py_ssize_t j = 0; j < n; ++j) {         /* branch-free: vectorized */
        const double along = (dx * lx[j] + dy * ly[j])
                             - (u[0] * m0[j] + u[1] * m1[j] + u[2] * m2[j] + u[3] * m3[j]);
        improving |= along > noise_tol;
    }
    return !improving;
}

/* Where a chain that failed the check lets the tracer start: at vertex `at` when its
 * basis is feasible, its next vertex too, and it is optimal at their edge's normal. */
static int start_at(const PairSystem *s, const PairFactor *factors, const double *vertices,
                    Py_ssize_t count, Py_ssize_t at, int checked, PairStart *start)
{
    const Py_ssize_t next = (at + 1) % count;
    if (!factors[at].feasible || !factors[next].feasible) return 0;
    const double *a = vertices + 2 * at, *b = vertices + 2 * next;
    const double ex = b[0] - a[0], ey = b[1] - a[1], length = hypot(ex, ey);
    if (!(length > MIN_EDGE_LENGTH)) return 0;
    if (!checked && !optimal_at(s, &factors[at], ey / length, -ex / length)) return 0;
    memcpy(start->basis, factors[at].column, sizeof start->basis);
    start->dx = ey / length;
    start->dy = -ex / length;
    start->at = at;
    start->found = 1;
    return 1;
}

/* vertices tried as a start by pair_chain_start */
#define START_TRIES 3

/* vertex i's factorization and feasibility, once */
static int vertex_feasible(const PairSystem *s, const Py_ssize_t *bases, Py_ssize_t i,
                           double *vertices, PairFactor *factors, unsigned char *known)
{
    if (!known[i]) {
        factors[i].feasible = factor_basis(s, bases + ROWS * i, &factors[i])
                              && basis_vertex(s, &factors[i], vertices + 2 * i);
        known[i] = 1;
    }
    return factors[i].feasible;
}

int pair_chain_check(const PairSystem *s, const Py_ssize_t *bases, Py_ssize_t count,
                     PairWalk *w, PairStart *start, int fresh)
{
    double *vertices = w->vertices;
    PairFactor *factors = w->factors;
    unsigned char *known = w->known;
    start->found = 0;
    start->broken = -1;
    if (count < 3 || count > PAIR_CHAIN_MAX) return 0;
    if (fresh) memset(known, 0, (size_t)count);
    /* (a) up to the first infeasible vertex: a chain that breaks costs that much */
    for (Py_ssize_t i = 0; i < count && start->broken < 0; ++i)
        if (!vertex_feasible(s, bases, i, vertices, factors, known)) start->broken = i;
    Py_ssize_t passed = 0;          /* vertices 0..passed-1 passed (b) */
    if (start->broken < 0) {
        if (!convex_chain(vertices, count)) return 0;
        for (; passed < count; ++passed) {
            const double *a = vertices + 2 * passed, *b = vertices + 2 * ((passed + 1) % count);
            const double ex = b[0] - a[0], ey = b[1] - a[1], length = hypot(ex, ey);
            if (!optimal_at(s, &factors[passed], ey / length, -ex / length)) break;
        }
        if (passed == count) return 1;
        start->broken = passed;
    }
    /* the tracer's start: two vertices before the break (_dynamic.c's partial trace) */
    const Py_ssize_t at = (start->broken + count - 2) % count, next = (at + 1) % count;
    if (vertex_feasible(s, bases, at, vertices, factors, known)
        && vertex_feasible(s, bases, next, vertices, factors, known))
        start_at(s, factors, vertices, count, at, at < passed, start);
    return 0;
}

int pair_chain_start(const PairSystem *s, const Py_ssize_t *bases, Py_ssize_t count,
                     PairWalk *w, PairStart *start)
{
    start->found = 0;
    start->broken = -1;
    if (count < 3 || count > PAIR_CHAIN_MAX) return 0;
    memset(w->known, 0, (size_t)count);
    for (Py_ssize_t i = 0; i < count && i < START_TRIES; ++i)
        if (vertex_feasible(s, bases, i, w->vertices, w->factors, w->known)
            && vertex_feasible(s, bases, (i + 1) % count, w->vertices, w->factors, w->known)
            && start_at(s, w->factors, w->vertices, count, i, 0, start))
            return 1;
    return 0;
}

/* ------------------------------------------------------------------ the local check */

/* the exact margin's candidates: edges whose cheap value is this close to the best one,
 * relative to the chain's scale (the cheap values err by ~1e-15 of it) */
#define CANDIDATE_TOLERANCE 1e-9

/* the exact values of every edge, the way chain_distance always computed them */
static int exact_distance(const double *v, Py_ssize_t count, double px, double py,
                          double min_edge, double *distance, unsigned char *critical)
{
    double worst = -HUGE_VAL, outside = HUGE_VAL;
    for (Py_ssize_t i = 0; i < count; ++i) {
        double violation, gap;
        if (!pair_edge_value(v + 2 * i, v + 2 * (i + 1 < count ? i + 1 : 0), px, py,
                             min_edge, &violation, &gap))
            return 0;
        if (violation > worst) worst = violation;
        if (gap < outside) outside = gap;
    }
    *distance = worst <= 0.0 ? -worst : -outside;
    if (critical != NULL)
        memset(critical, 1, (size_t)count);     /* (every edge: the caller certifies all) */
    return 1;
}

int pair_chain_distance(const double *v, Py_ssize_t count, double px, double py,
                        double min_edge, double *distance, unsigned char *critical)
{
    /* cheap values (no hypot) on every edge, then pair_edge_value's exact ones on the
     * edges whose cheap value is within the tolerance of the best: the others cannot
     * give the max (inside) or min (outside) of the exact values, so the bits are those
     * of exact_distance */
    double scale = fabs(px) > fabs(py) ? fabs(px) : fabs(py);
    for (Py_ssize_t i = 0; i < 2 * count; ++i)
        if (fabs(v[i]) > scale) scale = fabs(v[i]);
    if (!(scale < 1e100) || count > PAIR_CHAIN_MAX)
        return exact_distance(v, count, px, py, min_edge, distance, critical);
    const double tolerance = CANDIDATE_TOLERANCE * (1.0 + scale);
    double violation[PAIR_CHAIN_MAX], gap[PAIR_CHAIN_MAX], worst = -HUGE_VAL;
    for (Py_ssize_t i = 0; i < count; ++i) {
        const double *a = v + 2 * i, *b = v + 2 * (i + 1 < count ? i + 1 : 0);
        const double ex = b[0] - a[0], ey = b[1] - a[1], length = fast_length(ex, ey);
        if (!(length > min_edge * (1.0 + 1e-12) + 1e-300))   /* near it: the exact test */
            return exact_distance(v, count, px, py, min_edge, distance, critical);
        const double rx = px - a[0], ry = py - a[1];
        violation[i] = (rx * ey - ry * ex) / length;
        if (violation[i] > worst) worst = violation[i];
        double along = (rx * ex + ry * ey) / length;
        along = along > 0.0 ? along : 0.0;
        along = along < length ? along : length;
        gap[i] = fast_length(rx - along * ex / length, ry - along * ey / length);
    }
    if (!(fabs(worst) > tolerance))              /* on the boundary: inside or not, exactly */
        return exact_distance(v, count, px, py, min_edge, distance, critical);
    const int inside = worst < 0.0;
    double best = HUGE_VAL;
    if (!inside)
        for (Py_ssize_t i = 0; i < count; ++i)
            if (gap[i] < best) best = gap[i];
    double exact_worst = -HUGE_VAL, exact_outside = HUGE_VAL;
    for (Py_ssize_t i = 0; i < count; ++i) {
        const int candidate = inside ? violation[i] >= worst - tolerance
                                     : gap[i] <= best + tolerance;
        if (critical != NULL) critical[i] = (unsigned char)candidate;
        if (!candidate) continue;
        double exact_violation, exact_gap;
        if (!pair_edge_value(v + 2 * i, v + 2 * (i + 1 < count ? i + 1 : 0), px, py,
                             min_edge, &exact_violation, &exact_gap))
            return 0;
        if (exact_violation > exact_worst) exact_worst = exact_violation;
        if (exact_gap < exact_outside) exact_outside = exact_gap;
    }
    *distance = inside ? -exact_worst : -exact_outside;
    return 1;
}

/* (b) of the header for edge i of the chain (count vertices in w, factorized) */
static int edge_optimal(const PairSystem *s, const PairWalk *w, Py_ssize_t count,
                        Py_ssize_t i)
{
    const double *a = w->vertices + 2 * i, *b = w->vertices + 2 * ((i + 1) % count);
    const double ex = b[0] - a[0], ey = b[1] - a[1], length = hypot(ex, ey);
    return optimal_at(s, &w->factors[i], ey / length, -ex / length);
}

int pair_chain_local(const PairSystem *s, const Py_ssize_t *bases, Py_ssize_t count,
                     PairWalk *w, double px, double py, double min_edge, double max_vertex,
                     double *distance, int fresh)
{
    unsigned char critical[PAIR_CHAIN_MAX], certified[PAIR_CHAIN_MAX];
    if (count < 3 || count > PAIR_CHAIN_MAX) return 0;
    if (fresh) memset(w->known, 0, (size_t)count);
    /* (a): every vertex in Y, so conv(chain) is inside Y */
    for (Py_ssize_t i = 0; i < count; ++i)
        if (!vertex_feasible(s, bases, i, w->vertices, w->factors, w->known)) return 0;
    if (!convex_chain(w->vertices, count)) return 0;
    double largest = 0.0;
    for (Py_ssize_t i = 0; i < 2 * count; ++i)
        if (fabs(w->vertices[i]) > largest) largest = fabs(w->vertices[i]);
    if (largest > max_vertex
        || !pair_chain_distance(w->vertices, count, px, py, min_edge, distance, critical))
        return 0;
    /* (b) on the edges that give the distance and their neighbours: those faces are Y's,
     * their end points Y's vertices */
    memset(certified, 0, (size_t)count);
    for (Py_ssize_t i = 0; i < count; ++i) {
        if (!critical[i]) continue;
        for (Py_ssize_t step = -1; step <= 1; ++step) {
            const Py_ssize_t e = (i + step + count) % count;
            if (certified[e]) continue;
            if (!edge_optimal(s, w, count, e)) return 0;
            certified[e] = 1;
        }
    }
    return 1;
}

/* ------------------------------------------------------------------ the walk */

/* a trace piece's set-up (the tracer's copy of M, its first reduced costs), in passes */
#define PIECE_PASSES 12

static int same_basis(const Py_ssize_t *a, const Py_ssize_t *b)
{
    Py_ssize_t x[ROWS], y[ROWS];
    for (int k = 0; k < ROWS; ++k) {            /* both sorted (insertion, 4 values) */
        int i = k, j = k;
        while (i > 0 && x[i - 1] > a[k]) { x[i] = x[i - 1]; --i; }
        x[i] = a[k];
        while (j > 0 && y[j - 1] > b[k]) { y[j] = y[j - 1]; --j; }
        y[j] = b[k];
    }
    return memcmp(x, y, sizeof x) == 0;
}

/* Append a basis (and its vertex) to the walked chain; 0 when full. */
static int walk_append(PairWalk *w, Py_ssize_t *length, const Py_ssize_t *basis,
                       const double *vertex)
{
    if (*length >= PAIR_CHAIN_MAX) return 0;
    memcpy(w->out + ROWS * *length, basis, ROWS * sizeof(Py_ssize_t));
    w->out_vertices[2 * *length] = vertex[0];
    w->out_vertices[2 * *length + 1] = vertex[1];
    *length += 1;
    return 1;
}

/* The candidate's indices from `from` to `to` (cyclic, both included) as the sorted stop
 * set of a trace piece; their count. */
static Py_ssize_t stop_set(PairWalk *w, const Py_ssize_t *bases, Py_ssize_t count,
                           Py_ssize_t from, Py_ssize_t to)
{
    Py_ssize_t stops = 0;
    for (Py_ssize_t i = from;; i = (i + 1) % count) {
        Py_ssize_t *sorted = w->stop + ROWS * stops;
        for (int c = 0; c < ROWS; ++c) {
            const Py_ssize_t j = bases[ROWS * i + c];
            int place = c;
            while (place > 0 && sorted[place - 1] > j) {
                sorted[place] = sorted[place - 1];
                --place;
            }
            sorted[place] = j;
        }
        w->stop_index[stops++] = i;
        if (i == to) return stops;
    }
}

int pair_chain_walk(const PairSystem *s, const Py_ssize_t *bases, Py_ssize_t count,
                    Py_ssize_t first, long max_pivots, PairWalk *w, Py_ssize_t *length,
                    long *pivots, TraceResult *trace)
{
    Py_ssize_t cur = first;
    *length = 0;
    if (count < 3 || count > PAIR_CHAIN_MAX || first < 0 || first >= count
        || !vertex_feasible(s, bases, first, w->vertices, w->factors, w->known)
        || !walk_append(w, length, bases + ROWS * first, w->vertices + 2 * first))
        return -1;
    for (;;) {
        const Py_ssize_t next = (cur + 1) % count;
        /* the edge cur -> next holds: next feasible, cur's basis optimal at its normal */
        if (vertex_feasible(s, bases, next, w->vertices, w->factors, w->known)
            && vertex_feasible(s, bases, cur, w->vertices, w->factors, w->known)) {
            const double *a = w->vertices + 2 * cur, *b = w->vertices + 2 * next;
            const double ex = b[0] - a[0], ey = b[1] - a[1], edge = hypot(ex, ey);
            if (edge > MIN_EDGE_LENGTH && optimal_at(s, &w->factors[cur], ey / edge,
                                                     -ex / edge)) {
                if (next == first) break;                          /* closed */
                if (!walk_append(w, length, bases + ROWS * next, b)) return -1;
                cur = next;
                continue;
            }
        }
        /* a break after cur: trace from the vertex before it, whose basis is optimal at
         * the normal of their edge, until the sweep meets the chain again */
        if (*length < 2) return -1;
        const Py_ssize_t *before = w->out + ROWS * (*length - 2);
        const double *p = w->out_vertices + 2 * (*length - 2), *q = p + 2;
        const double ex = q[0] - p[0], ey = q[1] - p[1], edge = hypot(ex, ey);
        if (!(edge > MIN_EDGE_LENGTH)) return -1;
        const Py_ssize_t stops = stop_set(w, bases, count, next, first);
        TraceResult piece;
        *s->passes += PIECE_PASSES;
        if (!tracer_run_bases(s->M, s->L, s->b, ROWS, s->n, ey / edge, -ex / edge, max_pivots,
                              1, before, w->stop, stops, &piece))
            return -2;
        *pivots += piece.pivots;
        if (piece.status == TRACE_CLOSED) {          /* all the way round: a whole trace */
            *trace = piece;
            return 0;
        }
        int ok = piece.status == TRACE_JOINED && piece.bases != NULL && piece.count >= 2
                 && same_basis(piece.bases, before);
        Py_ssize_t joined = ok ? w->stop_index[piece.joined] : -1;
        *length -= 2;
        for (Py_ssize_t i = 0; ok && i < piece.count; ++i) {
            /* (its vertices afresh from their bases below; the tracer's meanwhile) */
            if (joined == first && i == piece.count - 1) break;   /* the start again */
            ok = walk_append(w, length, piece.bases + ROWS * i, piece.vertices + 2 * i);
        }
        free(piece.vertices);
        free(piece.bases);
        if (!ok) return -1;
        if (joined == first) break;
        cur = joined;
        if (!vertex_feasible(s, bases, cur, w->vertices, w->factors, w->known)) return -1;
    }
    /* the whole chain, its vertices from their bases alone, convex once around */
    if (*length < 3 || !pair_chain_vertices(s, w->out, *length, w->out_vertices)
        || !convex_chain(w->out_vertices, *length))
        return -1;
    return 1;
}
