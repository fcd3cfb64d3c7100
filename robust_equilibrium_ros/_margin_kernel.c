/*
 * _margin_kernel.c: the force-margin LP of many CoMs on one stance, warm-started.
 *
 * The margin of a CoM (force_margin.py, WrenchLP) is the LP
 *
 *     maximize e  s.t.  e u + V beta = w,  beta >= 0,  e free          (6 rows)
 *
 * (u = A l^1 the apex shift's wrench per newton, V the generators' wrenches, w the
 * Newton-Euler wrench of the CoM, all over the weight W). Its dual has a fixed feasible
 * set and the CoM only in the objective:
 *
 *     minimize w . y  s.t.  g_j . y >= 0 (g_j the columns of V),  u . y = 1
 *
 * so the optimal vertex of one CoM is a feasible vertex for the next: primal simplex
 * pivots on y from it. A basis is 5 rows j_1..j_5 with B = [u; g_j1; ...; g_j5]
 * invertible; its vertex is y = B^-1 e_0 and its multipliers lambda = B^-T w, where
 * lambda_0 = w . y is e and lambda_1..5 are the basic beta. lambda_1..5 >= -tol is
 * optimality (then e* = lambda_0); otherwise the most negative one leaves along
 * d = B^-1 e_k and the ratio test picks the entering row. No entering row: the dual is
 * unbounded below, the margin LP infeasible (e* = -inf). B^-1 is recomputed from scratch
 * (Gauss-Jordan, partial pivoting) after every pivot, so the answer carries no drift.
 */
#include "_kernel.h"
#include "_tolerances.h"
#include "_gil.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

/* B = [u; rows[basis]] (6 x 6), inverted into inverse; 0 when (nearly) singular */
static int margin_invert(const double *rows, const double *shift, const int64_t *basis,
                         double *inverse)
{
    double a[6][12];
    for (int i = 0; i < 6; ++i) {
        const double *source = i == 0 ? shift : rows + 6 * basis[i - 1];
        for (int c = 0; c < 6; ++c) {
            a[i][c] = source[c];
            a[i][6 + c] = (i == c) ? 1.0 : 0.0;
        }
    }
    for (int c = 0; c < 6; ++c) {
        int pivot = c;
        for (int i = c + 1; i < 6; ++i)
            if (fabs(a[i][c]) > fabs(a[pivot][c])) pivot = i;
        if (!(fabs(a[pivot][c]) > MARGIN_SINGULAR_TOL)) return 0;
        if (pivot != c)
            for (int k = 0; k < 12; ++k) {
                double t = a[c][k];
                a[c][k] = a[pivot][k];
                a[pivot][k] = t;
            }
        double scale = 1.0 / a[c][c];
        for (int k = 0; k < 12; ++k) a[c][k] *= scale;
        for (int i = 0; i < 6; ++i)
            if (i != c && a[i][c] != 0.0) {
                double factor = a[i][c];
                for (int k = 0; k < 12; ++k) a[i][k] -= factor * a[c][k];
            }
    }
    for (int i = 0; i < 6; ++i)
        for (int c = 0; c < 6; ++c) inverse[6 * i + c] = a[i][6 + c];
    return 1;
}

/* one CoM: pivots from the current basis; returns the status, e in *margin */
static int margin_one(const double *rows, Py_ssize_t M, const double *shift, const double *w,
                      int64_t *basis, double *inverse, long max_pivots, long *pivots,
                      double *margin)
{
    int degenerate = 0;                 /* consecutive pivots of zero step */
    for (long iteration = 0; iteration <= max_pivots; ++iteration) {
        double lambda[6], y[6], d[6];
        /* after 8 degenerate pivots in a row, Bland's rule (lowest row index leaves and
         * enters) until a step moves: it cannot cycle */
        int bland = degenerate >= 8;
        for (int k = 0; k < 6; ++k) {          /* lambda = B^-T w: column k of B^-1 . w */
            double sum = 0.0;
            for (int i = 0; i < 6; ++i) sum += inverse[6 * i + k] * w[i];
            lambda[k] = sum;
        }
        int leaving = -1;
        double worst = -MARGIN_OPTIMALITY_TOL;
        for (int k = 1; k < 6; ++k)
            if (bland ? (lambda[k] < -MARGIN_OPTIMALITY_TOL
                         && (leaving < 0 || basis[k - 1] < basis[leaving - 1]))
                      : lambda[k] < worst) {
                worst = lambda[k];
                leaving = k;
            }
        if (leaving < 0) {
            *margin = lambda[0];
            return MARGIN_OPTIMAL;
        }
        if (iteration == max_pivots) break;
        for (int i = 0; i < 6; ++i) {
            y[i] = inverse[6 * i];                       /* B^-1 e_0 */
            d[i] = inverse[6 * i + leaving];             /* B^-1 e_k */
        }
        Py_ssize_t entering = -1;
        double step = 0.0, slope_best = 0.0, d_norm = 0.0;
        int tiny = 0;       /* a row with a slope too small to pivot on, but not >= 0 */
        for (int i = 0; i < 6; ++i) d_norm += d[i] * d[i];
        d_norm = sqrt(d_norm);
        for (Py_ssize_t j = 0; j < M; ++j) {
            const double *g = rows + 6 * j;
            double slope = 0.0, slack = 0.0, g_norm = 0.0;
            for (int i = 0; i < 6; ++i) {
                slope += g[i] * d[i];
                slack += g[i] * y[i];
                g_norm += g[i] * g[i];
            }
            /* a pivot on a slope ~ rounding would make B singular */
            double threshold = MARGIN_SLOPE_TOL * sqrt(g_norm) * d_norm;
            if (slope >= -threshold) {
                if (slope < -MARGIN_TINY_SLOPE * sqrt(g_norm) * d_norm) tiny = 1;
                continue;
            }
            int basic = 0;
            for (int k = 0; k < 5; ++k)
                if (basis[k] == j) basic = 1;
            if (basic) continue;
            double ratio = (slack > 0.0 ? slack : 0.0) / -slope;
            if (entering < 0 || ratio < step - MARGIN_STEP_TIE
                || (!bland && ratio <= step + MARGIN_STEP_TIE && -slope > slope_best)) {
                entering = j;
                step = ratio;
                slope_best = -slope;
            }
        }
        if (entering < 0) return tiny ? MARGIN_GAVE_UP : MARGIN_UNBOUNDED_BELOW;
        degenerate = step <= MARGIN_STEP_TIE ? degenerate + 1 : 0;
        int64_t previous = basis[leaving - 1];
        basis[leaving - 1] = entering;
        if (!margin_invert(rows, shift, basis, inverse)) {
            basis[leaving - 1] = previous;
            margin_invert(rows, shift, basis, inverse);
            return MARGIN_GAVE_UP;
        }
        ++*pivots;
    }
    return MARGIN_GAVE_UP;
}

/* the cached optimal basis whose vertex gives w the lowest w . y: the best start (the
 * optimum is the lowest w . y over all vertices, so the cached argmin is usually it).
 * The cached inverses only rank the candidates (they are not trusted: a NaN is never
 * chosen); the chosen one's inverse is recomputed from its basis, and stored back. A
 * singular one empties the cache and the current basis stays. */
static void margin_best_start(const double *rows, const double *shift, const double *w,
                              int64_t *cache_bases, double *cache_inverses,
                              int64_t *cache_count, int64_t *basis, double *inverse)
{
    /* the current basis (the previous wrench's optimum) unless a cached one is lower */
    Py_ssize_t best = -1;
    double lowest = 0.0;
    for (int i = 0; i < 6; ++i) lowest += w[i] * inverse[6 * i];
    for (Py_ssize_t v = 0; v < (Py_ssize_t)cache_count[0]; ++v) {
        const double *inv = cache_inverses + 36 * v;
        double value = 0.0;
        for (int i = 0; i < 6; ++i) value += w[i] * inv[6 * i];       /* w . B^-1 e_0 */
        if (value < lowest - MARGIN_START_TIE * (fabs(lowest) + 1.0)) {
            best = v;
            lowest = value;
        }
    }
    if (best < 0) return;
    double exact[36];
    if (!margin_invert(rows, shift, cache_bases + 5 * best, exact)) {
        cache_count[0] = 0;
        return;
    }
    memcpy(cache_inverses + 36 * best, exact, sizeof exact);
    memcpy(basis, cache_bases + 5 * best, 5 * sizeof(int64_t));
    memcpy(inverse, exact, sizeof exact);
}

const char margin_simplex_doc[] =
"margin_simplex(rows, shift, wrenches, basis, inverse, margins, status, max_pivots,\n"
"               cache_bases, cache_inverses, cache_count) -> pivots\n\n"
"The force-margin LP of each wrench (module comment of _margin_kernel.c). rows: (M, 6)\n"
"float64, the generators' wrenches g_j; shift: (6,) u; wrenches: (n, 6). basis: (5,)\n"
"int64 row indices and inverse: (6, 6) = [u; rows[basis]]^-1, updated in place (the warm\n"
"start of the next call). margins: (n,) float64 receives e* (where status is 0);\n"
"status: (n,) int64 receives 0 optimal, 1 unbounded below (e* = -inf), 2 gave up\n"
"(max_pivots or a singular basis: solve that one elsewhere).\n"
"cache_bases: (C, 5) int64, cache_inverses: (C, 36) float64, cache_count: (1,) int64:\n"
"optimal bases seen so far (the first cache_count rows); each wrench starts from the\n"
"cached basis whose vertex gives it the lowest objective, and an optimum reached by\n"
"pivots is appended while there is room (updated in place).";

PyObject *margin_simplex(PyObject *self, PyObject *args)
{
    PyObject *objects[10];
    Py_ssize_t max_pivots;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOOOOnOOO", &objects[0], &objects[1], &objects[2],
                          &objects[3], &objects[4], &objects[5], &objects[6], &max_pivots,
                          &objects[7], &objects[8], &objects[9]))
        return NULL;
    Py_buffer views[10];
    Py_ssize_t capacity = 0;
    int got = 0;
    Py_ssize_t M = 0, n = 0;
    PyObject *result = NULL;
    if (max_pivots < 0 || max_pivots > MARGIN_MAX_PIVOTS) {
        PyErr_SetString(PyExc_ValueError, "max_pivots: must be in 0..10^6");
        return NULL;
    }
    if (!array_view(objects[0], "rows", ARRAY_FLOAT64, 2, ARRAY_ANY, 6, ARRAY_LIMITED, &views[0],
                    &M, NULL)) return NULL;
    got = 1;
    if (M < 5) {
        PyErr_SetString(PyExc_ValueError, "rows: need at least 5 rows");
        goto release;
    }
    if (!array_view(objects[1], "shift", ARRAY_FLOAT64, 1, 6, 0, ARRAY_LIMITED, &views[1], NULL,
                    NULL)) goto release;
    got = 2;
    if (!array_view(objects[2], "wrenches", ARRAY_FLOAT64, 2, ARRAY_ANY, 6, ARRAY_LIMITED,
                    &views[2], &n, NULL)) goto release;
    got = 3;
    if (!array_view(objects[3], "basis", ARRAY_INT64, 1, 5, 0, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[3], NULL, NULL)) goto release;
    got = 4;
    if (!array_view(objects[4], "inverse", ARRAY_FLOAT64, 2, 6, 6, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[4], NULL, NULL)) goto release;
    got = 5;
    if (!array_view(objects[5], "margins", ARRAY_FLOAT64, 1, n, 0, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[5], NULL, NULL)) goto release;
    got = 6;
    if (!array_view(objects[6], "status", ARRAY_INT64, 1, n, 0, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[6], NULL, NULL)) goto release;
    got = 7;
    if (!array_view(objects[7], "cache_bases", ARRAY_INT64, 2, ARRAY_ANY, 5,
                    ARRAY_LIMITED | ARRAY_WRITABLE, &views[7], &capacity, NULL))
        goto release;
    got = 8;
    if (!array_view(objects[8], "cache_inverses", ARRAY_FLOAT64, 2, capacity, 36,
                    ARRAY_LIMITED | ARRAY_WRITABLE, &views[8], NULL, NULL))
        goto release;
    got = 9;
    if (!array_view(objects[9], "cache_count", ARRAY_INT64, 1, 1, 0,
                    ARRAY_LIMITED | ARRAY_WRITABLE, &views[9], NULL, NULL))
        goto release;
    got = 10;
    {
        const double *rows = (const double *)views[0].buf;
        const double *shift = (const double *)views[1].buf;
        const double *wrenches = (const double *)views[2].buf;
        int64_t *basis = (int64_t *)views[3].buf;
        double *inverse = (double *)views[4].buf, *margins = (double *)views[5].buf;
        int64_t *status = (int64_t *)views[6].buf;
        if (!array_finite(rows, M * 6, "rows") || !array_finite(shift, 6, "shift")
            || !array_finite(wrenches, n * 6, "wrenches"))
            goto release;
        for (int k = 0; k < 5; ++k) {
            if (basis[k] < 0 || basis[k] >= M) {
                PyErr_SetString(PyExc_ValueError, "basis: row index out of range");
                goto release;
            }
            for (int other = 0; other < k; ++other)
                if (basis[other] == basis[k]) {
                    PyErr_SetString(PyExc_ValueError, "basis: repeated row");
                    goto release;
                }
        }
        /* the caller's inverse is not trusted: recomputed from the basis */
        if (!margin_invert(rows, shift, basis, inverse)) {
            PyErr_SetString(PyExc_ValueError, "basis: [shift; rows[basis]] is singular");
            goto release;
        }
        int64_t *cache_bases = (int64_t *)views[7].buf;
        double *cache_inverses = (double *)views[8].buf;
        int64_t *cache_count = (int64_t *)views[9].buf;
        if (cache_count[0] < 0 || cache_count[0] > capacity) {
            PyErr_SetString(PyExc_ValueError, "cache_count: must be in 0..len(cache_bases)");
            goto release;
        }
        /* the cached bases are not trusted either: each one must index rows (a bad one
         * empties the cache); margin_best_start recomputes the inverse of the one it
         * takes (inverting them all here cost ~0.7 us each on every call) */
        for (Py_ssize_t v = 0; v < cache_count[0]; ++v) {
            int ok = 1;
            for (int k = 0; k < 5; ++k)
                if (cache_bases[5 * v + k] < 0 || cache_bases[5 * v + k] >= M) ok = 0;
            if (!ok) {
                cache_count[0] = 0;
                break;
            }
        }
        long pivots = 0;
        /* a CoM's ratio test runs over the rows (6 each) when it pivots */
        PyThreadState *released = gil_release(6.0 * (double)n * (double)M);
        for (Py_ssize_t c = 0; c < n; ++c) {
            const double *w = wrenches + 6 * c;
            long before = pivots;
            margins[c] = 0.0;
            /* the previous optimum first (0 pivots: optimal as it stands), then the
             * lowest cached vertex, then pivots */
            status[c] = margin_one(rows, M, shift, w, basis, inverse, 0, &pivots,
                                   &margins[c]);
            if (status[c] != MARGIN_OPTIMAL) {
                margin_best_start(rows, shift, w, cache_bases, cache_inverses, cache_count,
                                  basis, inverse);
                status[c] = margin_one(rows, M, shift, w, basis, inverse, (long)max_pivots,
                                       &pivots, &margins[c]);
            }
            if (status[c] == MARGIN_OPTIMAL && (pivots > before || cache_count[0] == 0)
                && cache_count[0] < capacity) {
                memcpy(cache_bases + 5 * cache_count[0], basis, 5 * sizeof(int64_t));
                memcpy(cache_inverses + 36 * cache_count[0], inverse, 36 * sizeof(double));
                ++cache_count[0];
            }
        }
        gil_take(released);
        result = PyLong_FromLong(pivots);
    }
release:
    array_release(views, got);
    return result;
}
