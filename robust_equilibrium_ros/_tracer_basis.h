/*
 * _tracer_basis.h: the tracer's state and its basis (part of _tracer.c, included by it
 * alone): the Tracer struct, the factorization of the basis B of [M | I], its solves, the
 * ratio test and the pivots (rank-one updates of B^-1, a fresh factorization every
 * REFACTOR_EVERY pivots). _tracer.c prices the columns, runs phase 1 and the sweep.
 */
#ifndef ROBUST_EQUILIBRIUM_TRACER_BASIS_H
#define ROBUST_EQUILIBRIUM_TRACER_BASIS_H

#include "_kernel.h"
#include "_tolerances.h"
#include "_lu.h"

#include <math.h>
#include <string.h>

#define MAX_ROWS TRACE_MAX_ROWS

/* The basis helpers run over the p rows; pp's systems all have p = 4, so each helper's
 * body is an always-inlined function of p, instantiated for p = 4 (its loops unrolled at
 * compile time) and for any p: the same operations in the same order, so the same
 * answers. The dispatching wrappers (basis_solve, leaving_row, pivot) are inlined too: a
 * pivot's few dozen operations of basis work then cost no calls (~5 % of a 4-8 generator
 * trace). */
#if defined(__GNUC__)
#define ROWS_BODY static inline __attribute__((always_inline))
#else
#define ROWS_BODY static inline
#endif
#define FOR_ROWS(t, call, ...) ((t)->p == 4 ? call(4, __VA_ARGS__) : call((t)->p, __VA_ARGS__))

/* pivots between two fresh factorizations of the basis */
#define REFACTOR_EVERY 16


typedef struct {
    int p;                       /* rows */
    Py_ssize_t n;                /* real columns; artificial column n + i is e_i */
    const double *rows;          /* p x n, row i at rows + i n, sign-flipped so b >= 0 */
    double *wx, *wy;             /* (n,) the reduced costs of the current basis, then p
                                  * slots for the artificial columns (written, never read) */
    double *key, *row;           /* (n,) pricing work: scores, a row of B^-1 M */
    double *size;                /* (n,) sum_i |M_ij| (phase 1's threshold) */
    const double *lx, *ly;       /* (n,) the two rows of L */
    double b[MAX_ROWS];          /* sign-flipped so that b >= 0 */
    Py_ssize_t basis[MAX_ROWS];
    unsigned char *is_basic;     /* (n + p,) */
    double lu[MAX_ROWS * MAX_ROWS];
    int perm[MAX_ROWS];
    double inverse[MAX_ROWS * MAX_ROWS];   /* B^-1, row-major */
    double x[MAX_ROWS];          /* basic values */
    int since_refactor;          /* pivots since the last fresh factorization */
    long pivots, max_pivots, passes;   /* passes: pricing passes over the columns */
    int bland;                   /* Bland's rule after a run of degenerate pivots */
    double feasibility_tol, pivot_tol, angle_tol, flat_tol, noise_tol;
} Tracer;

/* ------------------------------------------------------------------ the basis */

/* Column j of [M | I] (row-flipped) into out[p]. */
ROWS_BODY void column_of(int p, const Tracer *t, Py_ssize_t j, double *out)
{
    if (j < t->n) {
        for (int i = 0; i < p; ++i) out[i] = t->rows[i * t->n + j];
    } else {
        for (int i = 0; i < p; ++i) out[i] = 0.0;
        out[j - t->n] = 1.0;
    }
}

/* LU factorization with partial pivoting of the basis matrix; 0 when singular. */
ROWS_BODY int factorize(int p, Tracer *t)
{
    double *a = t->lu, scale = 0.0, column[MAX_ROWS];
    for (int k = 0; k < p; ++k) {
        column_of(p, t, t->basis[k], column);
        for (int i = 0; i < p; ++i) {
            a[i * p + k] = column[i];
            if (fabs(column[i]) > scale) scale = fabs(column[i]);
        }
    }
    return lu_factor_in_place(a, t->perm, p, scale);
}

/* Solve B out = rhs with the factorization (P B = L U). */
ROWS_BODY void solve(int p, const Tracer *t, const double *rhs, double *out)
{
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

/* After a fresh factorization: the basic values x = B^-1 b, feasible to the tolerance
 * (tiny negatives clipped to 0); TRACE_LOST_FEASIBILITY or 0. */
ROWS_BODY int fresh_basic_values(int p, Tracer *t)
{
    solve(p, t, t->b, t->x);
    for (int i = 0; i < p; ++i) {
        if (!(t->x[i] >= -t->feasibility_tol)) return TRACE_LOST_FEASIBILITY;
        if (t->x[i] < 0.0) t->x[i] = 0.0;
    }
    t->since_refactor = 0;
    return 0;
}

/* B^-1 by p solves of B column_k = e_k (column k of B^-1). */
ROWS_BODY void inverse_by_columns(int p, Tracer *t)
{
    double unit[MAX_ROWS], column[MAX_ROWS];
    for (int k = 0; k < p; ++k) {
        memset(unit, 0, sizeof unit);
        unit[k] = 1.0;
        solve(p, t, unit, column);
        for (int i = 0; i < p; ++i) t->inverse[i * p + k] = column[i];
    }
}

#if defined(__GNUC__)
/* inverse_by_columns for p = 4 with the four solves side by side: lane k of each 4-double
 * vector is the solve of e_k, so row i of B^-1 is the vector of the i-th unknowns. Each
 * lane does solve's operations in solve's order (the same bits), but the four chains of
 * divisions run at once instead of one after the other (a fresh factorization cost ~4x
 * a pivot's basis work). */
static inline __attribute__((always_inline)) void inverse_by_rows_4(Tracer *t)
{
    typedef double doubles4 __attribute__((vector_size(32)));
    const double *a = t->lu;
    doubles4 z[4], out[4];
    for (int i = 0; i < 4; ++i) {
        doubles4 s = {0.0, 0.0, 0.0, 0.0};
        s[t->perm[i]] = 1.0;                   /* row perm[i] of the identity */
        for (int c = 0; c < i; ++c) s -= a[i * 4 + c] * z[c];
        z[i] = s;
    }
    for (int i = 3; i >= 0; --i) {
        doubles4 s = z[i];
        for (int c = i + 1; c < 4; ++c) s -= a[i * 4 + c] * out[c];
        out[i] = s / a[i * 4 + i];
    }
    memcpy(t->inverse, out, sizeof out);
}
#endif

/* A fresh factorization: B^-1 and the basic values from the input; a TRACE_* error or 0. */
ROWS_BODY int refactor_rows(int p, Tracer *t)
{
    if (!factorize(p, t)) return TRACE_SINGULAR;
#if defined(__GNUC__)
    if (p == 4)
        inverse_by_rows_4(t);
    else
#endif
        inverse_by_columns(p, t);
    return fresh_basic_values(p, t);
}

/* refactor_rows for the all-artificial basis B = I: its LU (identity, no row exchange) and
 * B^-1 = I are what refactor_rows computes, exactly (every multiplier 0, every pivot 1);
 * only the basic values x = solve(b) are computed as it does (the same bits, signed
 * zeros included); a TRACE_* error or 0. */
ROWS_BODY int refactor_identity_rows(int p, Tracer *t)
{
    for (int i = 0; i < p; ++i) {
        t->perm[i] = i;
        for (int k = 0; k < p; ++k) t->lu[i * p + k] = t->inverse[i * p + k] = i == k;
    }
    return fresh_basic_values(p, t);
}

static int refactor_identity(Tracer *t)
{
    return FOR_ROWS(t, refactor_identity_rows, t);
}

/* (not inlined: a fresh factorization is rare next to the pivots, and its unrolled body is
 * large; one copy keeps a new stance's trace on fewer cache lines) */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int refactor(Tracer *t)
{
    return FOR_ROWS(t, refactor_rows, t);
}

/* alpha = B^-1 (column j of [M | I]). */
ROWS_BODY void basis_solve_rows(int p, const Tracer *t, Py_ssize_t j, double *alpha)
{
    double column[MAX_ROWS];
    column_of(p, t, j, column);
    for (int i = 0; i < p; ++i) {
        double s = 0.0;
        for (int k = 0; k < p; ++k) s += t->inverse[i * p + k] * column[k];
        alpha[i] = s;
    }
}

ROWS_BODY void basis_solve(const Tracer *t, Py_ssize_t j, double *alpha)
{
    FOR_ROWS(t, basis_solve_rows, t, j, alpha);
}

/* Primal ratio test for an entering column with B^-1 column alpha: the leaving basis
 * position, or -1 for a ray. Ties go to the smallest basic column index (Bland). */
ROWS_BODY int leaving_row_rows(int p, const Tracer *t, const double *alpha)
{
    double largest = 0.0, best_ratio = HUGE_VAL;
    int best = -1;
    for (int i = 0; i < p; ++i)
        if (fabs(alpha[i]) > largest) largest = fabs(alpha[i]);
    for (int i = 0; i < p; ++i) {
        if (!(alpha[i] > t->pivot_tol * largest)) continue;
        double ratio = t->x[i] / alpha[i];
        if (best < 0 || ratio < best_ratio - TRACE_RATIO_TIE * (1.0 + best_ratio)) {
            best = i;
            best_ratio = ratio;
        } else if (ratio <= best_ratio + TRACE_RATIO_TIE * (1.0 + best_ratio)
                   && t->basis[i] < t->basis[best]) {
            best = i;
            if (ratio < best_ratio) best_ratio = ratio;
        }
    }
    return best;
}

ROWS_BODY int leaving_row(const Tracer *t, const double *alpha)
{
    return FOR_ROWS(t, leaving_row_rows, t, alpha);
}

/* Column `entering` replaces basis position `row` (alpha = B^-1 of its column): B^-1
 * and the basic values by the rank-one step, or afresh every REFACTOR_EVERY pivots and
 * after a small pivot element. *fresh says which; a TRACE_* error or 0. */
ROWS_BODY int pivot_rows(int p, Tracer *t, int row, Py_ssize_t entering,
                         const double *alpha, int *fresh)
{
    double largest = 0.0, *inv = t->inverse;
    for (int i = 0; i < p; ++i)
        if (fabs(alpha[i]) > largest) largest = fabs(alpha[i]);
    t->is_basic[t->basis[row]] = 0;
    t->basis[row] = entering;
    t->is_basic[entering] = 1;
    t->pivots += 1;
    t->since_refactor += 1;
    if (t->since_refactor >= REFACTOR_EVERY || fabs(alpha[row]) < TRACE_SMALL_PIVOT * largest) {
        *fresh = 1;
        return refactor(t);
    }
    *fresh = 0;
    const double scale = 1.0 / alpha[row];
#if defined(__GNUC__)
    if (p == 4) {
        /* the rows of B^-1 as 4-double vectors: lane k is the scalar loop's element k */
        typedef double rows4 __attribute__((vector_size(32)));
        rows4 pivot_row;
        memcpy(&pivot_row, inv + 4 * row, sizeof pivot_row);
        pivot_row *= scale;
        memcpy(inv + 4 * row, &pivot_row, sizeof pivot_row);
        t->x[row] *= scale;
        for (int i = 0; i < 4; ++i) {
            if (i == row || alpha[i] == 0.0) continue;
            const double f = alpha[i];
            rows4 other;
            memcpy(&other, inv + 4 * i, sizeof other);
            other -= f * pivot_row;
            memcpy(inv + 4 * i, &other, sizeof other);
            t->x[i] -= f * t->x[row];
        }
    } else
#endif
    {
        for (int k = 0; k < p; ++k) inv[row * p + k] *= scale;
        t->x[row] *= scale;
        for (int i = 0; i < p; ++i) {
            if (i == row || alpha[i] == 0.0) continue;
            const double f = alpha[i];
            for (int k = 0; k < p; ++k) inv[i * p + k] -= f * inv[row * p + k];
            t->x[i] -= f * t->x[row];
        }
    }
    for (int i = 0; i < p; ++i) {
        if (!(t->x[i] >= -t->feasibility_tol)) {   /* confirm on a fresh factorization */
            *fresh = 1;
            return refactor(t);
        }
        if (t->x[i] < 0.0) t->x[i] = 0.0;
    }
    return 0;
}

ROWS_BODY int pivot(Tracer *t, int row, Py_ssize_t entering, const double *alpha,
                    int *fresh)
{
    return FOR_ROWS(t, pivot_rows, t, row, entering, alpha, fresh);
}

#endif
