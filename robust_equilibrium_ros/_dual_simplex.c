/*
 * _dual_simplex: IPR's 4-variable LP (9) in C99, part of the _kernel extension module
 * (method table in _kernel.c, declarations in _kernel.h).
 *
 *   dual_simplex(G, q, r, row_scale, real_rows, basis, inverse, z, max_pivots)
 *       the warm dual simplex of LP (9) (solvers/dual_simplex4.py writes LP (9) out)
 *
 * Paper: Del Prete, Tonneau, Mansard, "Fast Algorithms to Test Robust Static Equilibrium
 * for Legged Robots", ICRA 2016, Section III-A. The exact twin of the numpy pivots kept in
 * the tests (test/ipr_twins.py), operation for operation. The Python wrapper (kernel.py)
 * documents the inputs; this file checks every shape, dtype and value it reads, so no
 * input can make it read or write out of bounds. No third-party library.
 */
#include "_kernel.h"
#include "_tolerances.h"

#include <math.h>
#include <stdint.h>

/* ------------------------------------------------------------------ dual_simplex() */

const char ipr_dual_simplex_doc[] =
"dual_simplex(G, q, r, row_scale, real_rows, basis, inverse, z, max_pivots)\n"
"    -> (status, objective, pivots, on_box)\n\n"
"maximize q . z  s.t.  G z <= r, z free, by dual simplex pivots from a dual feasible\n"
"basis. G: (M, n) float64, 1 <= n <= 16, M >= n; q: (n,); r, row_scale: (M,), scale > 0;\n"
"rows real_rows.. M - 1 are the far box. basis: (n,) int64 row indices and inverse:\n"
"(n, n) = G_B^-1 are updated in place; z: (n,) receives the last basic point.\n"
"status 0 optimal, 1 infeasible, 2 gave up (near-singular pivot or max_pivots).\n"
"on_box: a box row is basic with a positive multiplier (the true LP is unbounded).";

PyObject *ipr_dual_simplex(PyObject *self, PyObject *args)
{
    PyObject *objects[8];
    Py_ssize_t real_rows, max_pivots;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOnOOOn", &objects[0], &objects[1], &objects[2],
                          &objects[3], &real_rows, &objects[4], &objects[5], &objects[6],
                          &max_pivots))
        return NULL;
    Py_buffer views[7];
    int got = 0;
    Py_ssize_t M = 0, n = 0;
    PyObject *result = NULL;
    if (!array_view(objects[0], "G", ARRAY_FLOAT64, 2, ARRAY_ANY, ARRAY_ANY, ARRAY_LIMITED,
                    &views[0], &M, &n))
        return NULL;
    got = 1;
    if (n < 1 || n > SIMPLEX_MAX_VARIABLES) {
        PyErr_SetString(PyExc_ValueError, "G: 1 to 16 columns");
        goto release;
    }
    if (M < n) {
        PyErr_SetString(PyExc_ValueError, "G: fewer rows than columns");
        goto release;
    }
    if (real_rows < 0 || real_rows > M) {
        PyErr_SetString(PyExc_ValueError, "real_rows: must be in 0..M");
        goto release;
    }
    if (max_pivots < 0 || max_pivots > SIMPLEX_MAX_PIVOTS) {
        PyErr_SetString(PyExc_ValueError, "max_pivots: must be in 0..10^6");
        goto release;
    }
    if (!array_view(objects[1], "q", ARRAY_FLOAT64, 1, n, 0, ARRAY_LIMITED, &views[1], NULL,
                    NULL)) goto release;
    got = 2;
    if (!array_view(objects[2], "r", ARRAY_FLOAT64, 1, M, 0, ARRAY_LIMITED, &views[2], NULL,
                    NULL)) goto release;
    got = 3;
    if (!array_view(objects[3], "row_scale", ARRAY_FLOAT64, 1, M, 0, ARRAY_LIMITED, &views[3],
                    NULL, NULL)) goto release;
    got = 4;
    if (!array_view(objects[4], "basis", ARRAY_INT64, 1, n, 0, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[4], NULL, NULL)) goto release;
    got = 5;
    if (!array_view(objects[5], "inverse", ARRAY_FLOAT64, 2, n, n, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[5], NULL, NULL)) goto release;
    got = 6;
    if (!array_view(objects[6], "z", ARRAY_FLOAT64, 1, n, 0, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[6], NULL, NULL)) goto release;
    got = 7;
    {
        const double *G = (const double *)views[0].buf, *q = (const double *)views[1].buf;
        const double *r = (const double *)views[2].buf;
        const double *scale = (const double *)views[3].buf;
        int64_t *basis = (int64_t *)views[4].buf;
        double *inverse = (double *)views[5].buf, *z = (double *)views[6].buf;
        if (!array_finite(G, M * n, "G") || !array_finite(q, n, "q") || !array_finite(r, M, "r")
            || !array_finite(scale, M, "row_scale") || !array_finite(inverse, n * n, "inverse"))
            goto release;
        for (Py_ssize_t i = 0; i < M; ++i)
            if (!(scale[i] > 0.0)) {
                PyErr_SetString(PyExc_ValueError, "row_scale: must be positive");
                goto release;
            }
        for (Py_ssize_t k = 0; k < n; ++k)
            if (basis[k] < 0 || basis[k] >= M) {
                PyErr_SetString(PyExc_ValueError, "basis: row index out of range");
                goto release;
            }
        double multipliers[SIMPLEX_MAX_VARIABLES], alpha[SIMPLEX_MAX_VARIABLES];
        double column[SIMPLEX_MAX_VARIABLES];
        /* multipliers = G_B^-T q (dual feasible: >= 0 by the caller's choice of basis) */
        for (Py_ssize_t k = 0; k < n; ++k) {
            double sum = 0.0;
            for (Py_ssize_t i = 0; i < n; ++i) sum += inverse[i * n + k] * q[i];
            multipliers[k] = sum;
        }
        double largest = 0.0;
        for (Py_ssize_t i = 0; i < real_rows; ++i)
            if (fabs(r[i]) > largest) largest = fabs(r[i]);
        double tolerance = SIMPLEX_FEASIBILITY_TOL * (largest > 1.0 ? largest : 1.0);
        int status = SIMPLEX_GAVE_UP, on_box = 0;
        long pivots = 0;
        double objective = 0.0;
        for (Py_ssize_t iteration = 0; iteration < max_pivots; ++iteration) {
            /* z = G_B^-1 r_B: the basic point */
            for (Py_ssize_t i = 0; i < n; ++i) {
                double sum = 0.0;
                for (Py_ssize_t k = 0; k < n; ++k) sum += inverse[i * n + k] * r[basis[k]];
                z[i] = sum;
            }
            /* the most violated row (scaled slack), first one on ties */
            Py_ssize_t entering = -1;
            double worst = 0.0;
            for (Py_ssize_t j = 0; j < M; ++j) {
                double gz = 0.0;
                for (Py_ssize_t i = 0; i < n; ++i) gz += G[j * n + i] * z[i];
                double slack = (r[j] - gz) / scale[j];
                if (entering < 0 || slack < worst) {
                    entering = j;
                    worst = slack;
                }
            }
            if (worst >= -tolerance) {
                for (Py_ssize_t k = 0; k < n; ++k)
                    if (basis[k] >= real_rows && multipliers[k] > SIMPLEX_POSITIVE_TOL) on_box = 1;
                objective = 0.0;
                for (Py_ssize_t i = 0; i < n; ++i) objective += q[i] * z[i];
                status = SIMPLEX_OPTIMAL;
                break;
            }
            /* alpha = G_B^-T g_entering */
            double alpha_max = 0.0;
            for (Py_ssize_t k = 0; k < n; ++k) {
                double sum = 0.0;
                for (Py_ssize_t i = 0; i < n; ++i) sum += inverse[i * n + k] * G[entering * n + i];
                alpha[k] = sum;
                if (fabs(sum) > alpha_max) alpha_max = fabs(sum);
            }
            Py_ssize_t leaving = -1;
            double step = 0.0;
            for (Py_ssize_t k = 0; k < n; ++k)
                if (alpha[k] > SIMPLEX_POSITIVE_TOL) {
                    double ratio = multipliers[k] / alpha[k];
                    if (leaving < 0 || ratio < step) {
                        leaving = k;
                        step = ratio;
                    }
                }
            if (leaving < 0) {
                status = SIMPLEX_INFEASIBLE;      /* no dual step: the rows admit no z */
                break;
            }
            if (fabs(alpha[leaving]) < SIMPLEX_SINGULAR_TOL * alpha_max) break;
            for (Py_ssize_t k = 0; k < n; ++k) multipliers[k] -= step * alpha[k];
            multipliers[leaving] = step;
            /* row `leaving` of G_B becomes g_entering: Sherman-Morrison update */
            for (Py_ssize_t i = 0; i < n; ++i)
                column[i] = inverse[i * n + leaving] / alpha[leaving];
            alpha[leaving] -= 1.0;
            for (Py_ssize_t i = 0; i < n; ++i)
                for (Py_ssize_t k = 0; k < n; ++k) inverse[i * n + k] -= column[i] * alpha[k];
            basis[leaving] = entering;
            ++pivots;
        }
        result = Py_BuildValue("(idli)", status, objective, pivots, on_box);
    }
release:
    array_release(views, got);
    return result;
}
