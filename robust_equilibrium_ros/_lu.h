/*
 * _lu.h: the in-place LU factorization with partial pivoting of a small dense p x p
 * matrix (row-major), shared by the tracer's basis (_tracer_basis.h) and the warm chains'
 * basis checks (_pair_chain.c), so both factor a basis with the same operations in the
 * same order: the same bits.
 */
#ifndef ROBUST_EQUILIBRIUM_LU_H
#define ROBUST_EQUILIBRIUM_LU_H

#include "_tolerances.h"

#include <math.h>

#if defined(__GNUC__)
#define LU_INLINE static inline __attribute__((always_inline))
#else
#define LU_INLINE static inline
#endif

/* a = L U with the rows permuted by perm (perm[i]: the original row now at i); L's unit
 * diagonal is implicit, its multipliers below the diagonal. scale is the matrix's largest
 * magnitude: a pivot at or below TRACE_SINGULAR_TOL * scale means singular (0 returned).
 * Always inlined, so a constant p (the tracer's p = 4) unrolls the loops. */
LU_INLINE int lu_factor_in_place(double *a, int *perm, int p, double scale)
{
    for (int i = 0; i < p; ++i) perm[i] = i;
    for (int k = 0; k < p; ++k) {
        int best = k;
        for (int i = k + 1; i < p; ++i)
            if (fabs(a[i * p + k]) > fabs(a[best * p + k])) best = i;
        if (!(fabs(a[best * p + k]) > TRACE_SINGULAR_TOL * scale)) return 0;
        if (best != k) {
            for (int c = 0; c < p; ++c) {
                double swap = a[k * p + c];
                a[k * p + c] = a[best * p + c];
                a[best * p + c] = swap;
            }
            int swap = perm[k];
            perm[k] = perm[best];
            perm[best] = swap;
        }
        for (int i = k + 1; i < p; ++i) {
            double factor = a[i * p + k] / a[k * p + k];
            a[i * p + k] = factor;
            for (int c = k + 1; c < p; ++c) a[i * p + c] -= factor * a[k * p + c];
        }
    }
    return 1;
}

#endif
