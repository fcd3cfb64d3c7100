/*
 * _tracer_pricing.h: the tracer's reduced costs and pricing (part of _tracer.c, included
 * by it alone): the reduced costs w_j of every column, fresh from the input or by the
 * rank-one step after a pivot, and the pricing pass at a direction (the entering column
 * or the next event). _tracer.c runs phase 1, the sweep and the chain.
 *
 * Costs (issue 17): the pricing pass computes each column's score and keeps the lowest
 * score's lane-wise minima in registers (no stored scores, no second scan), the rank-one
 * update and the fresh costs are one pass over the p = 4 rows of M each, all vectorized
 * (AVX2 clones where the CPU has it, _kernel.h's KERNEL_COLUMN_LOOP). Every loop does the
 * operations of the scalar definition element by element, in the same order: the same
 * bits on every path.
 */
#ifndef ROBUST_EQUILIBRIUM_TRACER_PRICING_H
#define ROBUST_EQUILIBRIUM_TRACER_PRICING_H

/* lanes of the pricing's minimum search */
#define SCAN_LANES 8
#if defined(__GNUC__)
#define PRICE_INLINE __attribute__((always_inline))
#else
#define PRICE_INLINE
#endif

#include "_tracer_basis.h"

#include <math.h>
#include <string.h>

/* ------------------------------------------------------------------ reduced costs */

/* out = y M over the real columns, one vectorizable pass per row. */
KERNEL_COLUMN_LOOP static void times_rows(const Tracer *t, const double *y, double *restrict out)
{
    const Py_ssize_t n = t->n;
    memset(out, 0, (size_t)n * sizeof(double));
    for (int i = 0; i < t->p; ++i) {
        const double *restrict row = t->rows + i * n;
        const double a = y[i];
        if (a == 0.0) continue;
        for (Py_ssize_t j = 0; j < n; ++j) out[j] += a * row[j];
    }
}

/* Basic columns have w = 0 exactly (rounding would leave ~1e-17): never priced. An
 * artificial basic column writes its slot past the n real ones (never read), so no test. */
static void zero_basic(Tracer *t)
{
    for (int i = 0; i < t->p; ++i) t->wx[t->basis[i]] = t->wy[t->basis[i]] = 0.0;
}

/* fresh_costs' p = 4 pass: w = L - y M with the rows subtracted in row order, as the
 * pass-per-row loop does (the same bits), in one pass without copying L first. */
static inline PRICE_INLINE void fresh_costs_4(Py_ssize_t n, const double *restrict m0,
                                              const double *restrict m1,
                                              const double *restrict m2,
                                              const double *restrict m3,
                                              const double *restrict lx,
                                              const double *restrict ly, const double *yx,
                                              const double *yy, double *restrict wx,
                                              double *restrict wy)
{
    const double a0 = yx[0], a1 = yx[1], a2 = yx[2], a3 = yx[3];
    const double c0 = yy[0], c1 = yy[1], c2 = yy[2], c3 = yy[3];
    for (Py_ssize_t j = 0; j < n; ++j) {
        wx[j] = lx[j] - a0 * m0[j] - a1 * m1[j] - a2 * m2[j] - a3 * m3[j];
        wy[j] = ly[j] - c0 * m0[j] - c1 * m1[j] - c2 * m2[j] - c3 * m3[j];
    }
}

/* w = L - L_B B^-1 M from the input. */
KERNEL_COLUMN_LOOP static void fresh_costs(Tracer *t)
{
    const int p = t->p;
    const Py_ssize_t n = t->n;
    double yx[MAX_ROWS], yy[MAX_ROWS];
    for (int k = 0; k < p; ++k) {
        double sx = 0.0, sy = 0.0;
        for (int i = 0; i < p; ++i) {
            Py_ssize_t j = t->basis[i];
            if (j >= n) continue;
            sx += t->lx[j] * t->inverse[i * p + k];
            sy += t->ly[j] * t->inverse[i * p + k];
        }
        yx[k] = sx;
        yy[k] = sy;
    }
    if (p == 4) {
        const double *m = t->rows;
        fresh_costs_4(n, m, m + n, m + 2 * n, m + 3 * n, t->lx, t->ly, yx, yy, t->wx, t->wy);
    } else {
        double *restrict wx = t->wx, *restrict wy = t->wy;
        memcpy(wx, t->lx, (size_t)n * sizeof(double));
        memcpy(wy, t->ly, (size_t)n * sizeof(double));
        for (int i = 0; i < p; ++i) {
            const double *restrict row = t->rows + i * n;
            const double a = yx[i], c = yy[i];
            for (Py_ssize_t j = 0; j < n; ++j) {
                wx[j] -= a * row[j];
                wy[j] -= c * row[j];
            }
        }
    }
    zero_basic(t);
}

/* The p = 4 pass of update_costs; restrict parameters, so that GCC vectorizes it without
 * run-time alias checks (a trace's few columns make those a visible part of the pass). */
static inline PRICE_INLINE void rank_one_4(Py_ssize_t n, const double *restrict m0,
                                           const double *restrict m1,
                                           const double *restrict m2,
                                           const double *restrict m3, const double *rho,
                                           double qx, double qy, double *restrict wx,
                                           double *restrict wy)
{
    const double r0 = rho[0], r1 = rho[1], r2 = rho[2], r3 = rho[3];
    for (Py_ssize_t j = 0; j < n; ++j) {
        const double a = r0 * m0[j] + r1 * m1[j] + r2 * m2[j] + r3 * m3[j];
        wx[j] -= qx * a;
        wy[j] -= qy * a;
    }
}

/* After column q (reduced cost (qx, qy)) entered at basis position r: the rank-one step
 * w_j -= w_q (rho . M_j), rho = row r of the new B^-1, in one pass (p = 4, pp's
 * systems, unrolled) or one pass per row. */
KERNEL_COLUMN_LOOP static void update_costs(Tracer *t, int r, double qx, double qy)
{
    const Py_ssize_t n = t->n;
    const double *rho = t->inverse + r * t->p;
    if (t->p == 4) {
        const double *m = t->rows;
        rank_one_4(n, m, m + n, m + 2 * n, m + 3 * n, rho, qx, qy, t->wx, t->wy);
    } else {
        double *restrict wx = t->wx, *restrict wy = t->wy;
        times_rows(t, rho, t->row);
        const double *restrict a = t->row;
        for (Py_ssize_t j = 0; j < n; ++j) {
            wx[j] -= qx * a[j];
            wy[j] -= qy * a[j];
        }
    }
    zero_basic(t);
}

typedef struct {
    Py_ssize_t entering, next;   /* -1: none */
    double across, turning;      /* the event of `next` in the (normal, tangent) frame */
} Pricing;

/* The first index of the smallest score (ties: the smallest index, as one scalar scan
 * would pick), or -1 when every score is +inf or NaN. Lane-wise minima with the first
 * index of each (strict <: NaN never wins, a tie keeps the earlier index), merged. With
 * GCC's vector extensions one pass of 8 lanes (two 4-double vectors: AVX2 registers in
 * the AVX2 clone, pairs of SSE2 ones otherwise), selects as bit masks; elsewhere the
 * lane-wise minima, then a scan for the first index holding the smallest. */
static inline PRICE_INLINE Py_ssize_t first_lowest(const double *restrict score, Py_ssize_t n)
{
    double low = HUGE_VAL;
    Py_ssize_t j = 0, best = -1;
#if defined(__GNUC__)
    typedef double doubles4 __attribute__((vector_size(32)));
    typedef long long longs4 __attribute__((vector_size(32)));
    doubles4 low0 = {HUGE_VAL, HUGE_VAL, HUGE_VAL, HUGE_VAL}, low1 = low0;
    longs4 at0 = {-1, -1, -1, -1}, at1 = at0, index0 = {0, 1, 2, 3}, index1 = {4, 5, 6, 7};
    const longs4 step = {8, 8, 8, 8};
    for (; j + 8 <= n; j += 8) {
        doubles4 a, b;
        memcpy(&a, score + j, sizeof a);
        memcpy(&b, score + j + 4, sizeof b);
        const longs4 lower0 = a < low0, lower1 = b < low1;    /* all ones where lower */
        low0 = (doubles4)(((longs4)a & lower0) | ((longs4)low0 & ~lower0));
        low1 = (doubles4)(((longs4)b & lower1) | ((longs4)low1 & ~lower1));
        at0 = (index0 & lower0) | (at0 & ~lower0);
        at1 = (index1 & lower1) | (at1 & ~lower1);
        index0 += step;
        index1 += step;
    }
    for (int l = 0; l < 8; ++l) {
        const double value = l < 4 ? low0[l] : low1[l - 4];
        const Py_ssize_t at = (Py_ssize_t)(l < 4 ? at0[l] : at1[l - 4]);
        if (at >= 0 && (value < low || (value == low && at < best))) {
            low = value;
            best = at;
        }
    }
    for (; j < n; ++j)             /* the tail: later indices, so only a smaller one wins */
        if (score[j] < low) {
            low = score[j];
            best = j;
        }
    return best;
#else
    double lanes[SCAN_LANES];
    for (int l = 0; l < SCAN_LANES; ++l) lanes[l] = HUGE_VAL;
    for (; j + SCAN_LANES <= n; j += SCAN_LANES)
        for (int l = 0; l < SCAN_LANES; ++l) {
            const double value = score[j + l], old = lanes[l];
            lanes[l] = value < old ? value : old;
        }
    for (int l = 0; l < SCAN_LANES; ++l) low = lanes[l] < low ? lanes[l] : low;
    for (; j < n; ++j) low = score[j] < low ? score[j] : low;
    if (!(low < HUGE_VAL)) return -1;
    for (best = 0; best < n && score[best] != low; ++best) {
    }
    return best < n ? best : -1;               /* best < n: low is one of the scores */
#endif
}

/* The pricing score of a column with reduced cost (wx, wy) at direction (nx, ny), tangent
 * (sx, sy) = (nx, ny) turned +90 degrees: -(reduced cost) < 0 for an improving column (the
 * smallest is Dantzig's choice), the event's pseudo-angle for the others, +inf for a column
 * that never moves the point (|w| <= flat_tol). The event of column j is at the angle
 * (turning, across) in the (normal, tangent) frame, in [0, pi]; the pseudo-angle
 * 1 - x/(|x|+|y|) in [0, 2] orders those angles without trigonometry. Selects of doubles,
 * no branch: the loop that calls it vectorizes. */
static inline PRICE_INLINE double column_score(double wx, double wy, double nx, double ny,
                                               double angle_tol, double noise_tol,
                                               double flat_tol)
{
    const double sx = -ny, sy = nx;
    const double size = fabs(wx) + fabs(wy);
    const double along = wx * nx + wy * ny;
    const double turning = wx * sx + wy * sy;
    const double across = along < 0.0 ? -along : 0.0;
    const double angle = 1.0 - turning / (fabs(turning) + across);
    const double margin = along - (angle_tol * size + noise_tol);
    const double value = margin > 0.0 ? -along : angle;
    return size > flat_tol ? value : HUGE_VAL;
}

/* Every column's score into t->key. */
static inline PRICE_INLINE void score_columns(Tracer *t, double nx, double ny)
{
    const Py_ssize_t n = t->n;
    const double angle_tol = t->angle_tol, noise_tol = t->noise_tol, flat_tol = t->flat_tol;
    const double *restrict wx = t->wx, *restrict wy = t->wy;
    double *restrict score = t->key;
    for (Py_ssize_t j = 0; j < n; ++j)
        score[j] = column_score(wx[j], wy[j], nx, ny, angle_tol, noise_tol, flat_tol);
}

/* The first index of the smallest score (first_lowest of the scores, the same index), or
 * -1; *lowest its score. With GCC's vector extensions the scores of 4 columns at a time,
 * column_score's operations element by element (the same IEEE operations: the same bits),
 * and their lane-wise minima in registers: no pass to store the scores and none to scan
 * them. */
static inline PRICE_INLINE Py_ssize_t lowest_score(Tracer *t, double nx, double ny,
                                                   double *lowest)
{
    const Py_ssize_t n = t->n;
    const double angle_tol = t->angle_tol, noise_tol = t->noise_tol, flat_tol = t->flat_tol;
    const double *restrict wx = t->wx, *restrict wy = t->wy;
#if defined(__GNUC__)
    typedef double doubles4 __attribute__((vector_size(32)));
    typedef long long longs4 __attribute__((vector_size(32)));
    const double sx = -ny, sy = nx, back_x = -nx, back_y = -ny;
    const double minus_angle_tol = -angle_tol, minus_noise_tol = -noise_tol;
    const long long magnitude_bits = 0x7fffffffffffffffLL;
    const longs4 magnitude = {magnitude_bits, magnitude_bits, magnitude_bits, magnitude_bits};
    const doubles4 never = {HUGE_VAL, HUGE_VAL, HUGE_VAL, HUGE_VAL};
    doubles4 low = never;
    longs4 at = {-1, -1, -1, -1}, index = {0, 1, 2, 3};
    const longs4 step = {4, 4, 4, 4};
    Py_ssize_t j = 0;
    for (; j + 4 <= n; j += 4) {
        doubles4 x, y;
        memcpy(&x, wx + j, sizeof x);
        memcpy(&y, wy + j, sizeof y);
        const doubles4 size = (doubles4)((longs4)x & magnitude)
                              + (doubles4)((longs4)y & magnitude);
        /* -along as x (-nx) + y (-ny): rounding is symmetric, so the same magnitude and
         * the opposite sign (only a zero's sign may differ: across and the tests below
         * treat both zeros alike, and a zero never scores -along) */
        const doubles4 against = x * back_x + y * back_y;
        const doubles4 turning = x * sx + y * sy;
        const doubles4 across = (doubles4)((longs4)against & (against > 0.0));
        const doubles4 angle = 1.0 - turning / ((doubles4)((longs4)turning & magnitude) + across);
        /* along - (angle_tol size + noise_tol) > 0 exactly when -along < -angle_tol size
         * - noise_tol (an IEEE difference is positive exactly when its first operand is
         * the larger, and negating rounds symmetrically; NaN: neither) */
        const longs4 improving = against < size * minus_angle_tol + minus_noise_tol;
        const longs4 moving = size > flat_tol;
        const longs4 value = ((longs4)against & improving) | ((longs4)angle & ~improving);
        const doubles4 score = (doubles4)((value & moving) | ((longs4)never & ~moving));
        const longs4 lower = score < low;              /* strict: NaN never wins */
        low = (doubles4)(((longs4)score & lower) | ((longs4)low & ~lower));
        at = (index & lower) | (at & ~lower);
        index += step;
    }
    double best_score = HUGE_VAL;
    Py_ssize_t best = -1;
    for (int l = 0; l < 4; ++l)
        if (at[l] >= 0 && (low[l] < best_score || (low[l] == best_score && at[l] < best))) {
            best_score = low[l];
            best = (Py_ssize_t)at[l];
        }
    for (; j < n; ++j) {           /* the tail: later indices, so only a smaller one wins */
        const double score = column_score(wx[j], wy[j], nx, ny, angle_tol, noise_tol,
                                          flat_tol);
        if (score < best_score) {
            best_score = score;
            best = j;
        }
    }
    *lowest = best_score;
    return best;
#else
    score_columns(t, nx, ny);
    const Py_ssize_t best = first_lowest(t->key, n);
    *lowest = best >= 0 ? t->key[best] : HUGE_VAL;
    return best;
#endif
}

/* The pricing's answer from the column with the lowest score (best, -1 for none). */
static inline PRICE_INLINE Pricing pricing_of(const Tracer *t, Py_ssize_t best, double lowest,
                                              double nx, double ny)
{
    Pricing out = {-1, -1, 0.0, 0.0};
    if (best < 0) return out;
    if (lowest < 0.0) {
        out.entering = best;
        return out;
    }
    const double wx = t->wx[best], wy = t->wy[best];
    const double along = wx * nx + wy * ny;
    out.next = best;
    out.across = along < 0.0 ? -along : 0.0;
    out.turning = wx * -ny + wy * nx;
    return out;
}

/* One pricing pass at direction (nx, ny): an improving column to enter (Dantzig's largest
 * reduced cost, or Bland's smallest index), else the next event: the first column whose
 * reduced cost turns positive as d turns counter-clockwise. One score per column
 * (column_score), so that one scan finds both. */
KERNEL_COLUMN_LOOP static Pricing price(Tracer *t, double nx, double ny)
{
    Pricing out = {-1, -1, 0.0, 0.0};
    Py_ssize_t best = -1;
    double lowest = HUGE_VAL;
    t->passes += 1;
    if (t->bland) {
        score_columns(t, nx, ny);
        for (Py_ssize_t j = 0; j < t->n; ++j)
            if (t->key[j] < 0.0) {
                out.entering = j;
                return out;
            }
        best = first_lowest(t->key, t->n);
        if (best >= 0) lowest = t->key[best];
    } else {
        best = lowest_score(t, nx, ny, &lowest);
    }
    return pricing_of(t, best, lowest, nx, ny);
}

#endif
