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
 *
 * The state of one stance (the rows, the current basis and the optimal bases seen so far,
 * with their inverses) is owned by C, in a capsule made by margin_state: the inverses it
 * holds are the ones it computed, so a CoM that starts from a cached basis copies its
 * inverse instead of inverting it again, and nothing a caller hands in later can make
 * them wrong. A stance's margin function has a few dozen linear pieces: the cache holds
 * each optimal basis once.
 */
#include "_kernel.h"
#include "_tolerances.h"
#include "_gil.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* the capsule's name (MARGIN_NOT_FINITE, _kernel.h: the status of a CoM that is not
 * finite in margin_state_coms, which gets NaN and changes nothing) */
#define MARGIN_CAPSULE "robust_equilibrium_ros.margin_state"

typedef struct {
    Py_ssize_t M;             /* rows */
    double *rows;             /* (M, 6) the generators' wrenches g_j (a copy) */
    double *row_norms;        /* (M) |g_j| (the ratio test's scale, computed once) */
    double shift[6];          /* u */
    double weight;            /* W [N]: wrenches are divided by it, margins multiplied */
    double origin[2];         /* o_x, o_y [m]: the static wrench's moment arms */
    int has_basis;
    int busy;                 /* a call is running (the GIL may be released meanwhile) */
    int64_t basis[5];         /* the own basis (pivots run here) */
    double inverse[36];       /* [u; rows[basis]]^-1 */
    Py_ssize_t current;       /* the current basis: -1 the own one, else a cached one */
    Py_ssize_t capacity, count;
    int64_t *cache_bases;     /* (capacity, 5) */
    double *cache_inverses;   /* (capacity, 36) */
    double *cache_vertices;   /* (capacity, 6) column 0 of each inverse, y = B^-1 e_0 (the
                               * start's scan reads these alone: 48 bytes a basis) */
} MarginState;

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
static int margin_one(const double *rows, const double *row_norms, Py_ssize_t M,
                      const double *shift, const double *w, int64_t *basis, double *inverse,
                      long max_pivots, long *pivots, double *margin)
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
            double slope = 0.0, slack = 0.0;
            for (int i = 0; i < 6; ++i) {
                slope += g[i] * d[i];
                slack += g[i] * y[i];
            }
            /* a pivot on a slope ~ rounding would make B singular */
            double threshold = MARGIN_SLOPE_TOL * row_norms[j] * d_norm;
            if (slope >= -threshold) {
                if (slope < -MARGIN_TINY_SLOPE * row_norms[j] * d_norm) tiny = 1;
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

/* lambda_1..5 = (B^-T w)_1..5 >= -tol: the basis of inverse is optimal for w (margin_one's
 * test, the same arithmetic) */
static int margin_is_optimal(const double *inverse, const double *w)
{
    /* the five sums side by side (independent chains), each in margin_one's order */
    double lambda[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
    for (int i = 0; i < 6; ++i)
        for (int k = 1; k < 6; ++k) lambda[k - 1] += inverse[6 * i + k] * w[i];
    for (int k = 0; k < 5; ++k)
        if (lambda[k] < -MARGIN_OPTIMALITY_TOL) return 0;
    return 1;
}

/* the current basis's inverse: the state's own (after pivots) or a cached one's */
static const double *margin_current(const MarginState *state)
{
    return state->current < 0 ? state->inverse : state->cache_inverses + 36 * state->current;
}

/* the cached optimal basis whose vertex gives w the lowest w . y: the best start (the
 * optimum is the lowest w . y over all vertices, so the cached argmin is usually it),
 * its index and its w . y in *value (= margin_one's lambda_0 there: the same products in
 * the same order); -1 when the current basis (the previous wrench's optimum) stays, no
 * cached one being lower. */
static Py_ssize_t margin_best_start(const MarginState *state, const double *w, double *value)
{
    Py_ssize_t best = -1;
    const double *current = margin_current(state);
    double lowest = 0.0;
    for (int i = 0; i < 6; ++i) lowest += w[i] * current[6 * i];
    /* w . B^-1 e_0 of a block of cached vertices at a time (independent sums, each in
     * the order margin_one's lambda_0 takes), then the running choice over them */
    enum { BLOCK = 16 };
    double candidates[BLOCK];
    for (Py_ssize_t first = 0; first < state->count; first += BLOCK) {
        Py_ssize_t size = state->count - first < BLOCK ? state->count - first : BLOCK;
        const double *y = state->cache_vertices + 6 * first;
        for (Py_ssize_t v = 0; v < size; ++v) {
            double candidate = 0.0;
            for (int i = 0; i < 6; ++i) candidate += w[i] * y[6 * v + i];
            candidates[v] = candidate;
        }
        for (Py_ssize_t v = 0; v < size; ++v)
            if (candidates[v] < lowest - MARGIN_START_TIE * (fabs(lowest) + 1.0)) {
                best = first + v;
                lowest = candidates[v];
            }
    }
    *value = lowest;
    if (best < 0) return -1;
    /* a vertex where several bases meet (degenerate) may be optimal in one of them and
     * not in another: among the cached bases of the lowest vertex (to the same tie), one
     * that is optimal for w as it stands saves the degenerate pivots to it */
    if (!margin_is_optimal(state->cache_inverses + 36 * best, w)) {
        double tie = MARGIN_START_TIE * (fabs(lowest) + 1.0);
        for (Py_ssize_t v = 0; v < state->count; ++v) {
            const double *y = state->cache_vertices + 6 * v;
            double candidate = 0.0;
            for (int i = 0; i < 6; ++i) candidate += w[i] * y[i];
            if (v != best && candidate <= lowest + tie
                && margin_is_optimal(state->cache_inverses + 36 * v, w)) {
                *value = candidate;
                return v;
            }
        }
    }
    return best;
}

/* the basis to pivot from into the state's own buffers: cached entry v, or (v < 0) the
 * current one */
static void margin_take(MarginState *state, Py_ssize_t v)
{
    if (v < 0) v = state->current;
    if (v >= 0) {
        memcpy(state->basis, state->cache_bases + 5 * v, 5 * sizeof(int64_t));
        memcpy(state->inverse, state->cache_inverses + 36 * v, 36 * sizeof(double));
    }
    state->current = -1;
}

/* 1 when the cache holds basis (as a set of rows: the same vertex) */
static int margin_cached(const MarginState *state, const int64_t *basis)
{
    for (Py_ssize_t v = 0; v < state->count; ++v) {
        const int64_t *other = state->cache_bases + 5 * v;
        int same = 1;
        for (int k = 0; k < 5 && same; ++k) {
            int found = 0;
            for (int t = 0; t < 5; ++t) found |= other[t] == basis[k];
            same = found;
        }
        if (same) return 1;
    }
    return 0;
}

/* one scaled wrench w (6,): its status, e* [N] in *margin (-inf: unbounded below, NaN:
 * gave up); the basis it ends on is the next one's start */
static int margin_solve(MarginState *state, const double *w, long max_pivots, long *pivots,
                        double *margin)
{
    long before = *pivots;
    double e = 0.0;
    int status;
    /* the previous optimum first (optimal as it stands: no pivot, no copy), then the
     * lowest cached vertex (the same), then pivots from there in the own buffers */
    const double *current = margin_current(state);
    if (margin_is_optimal(current, w)) {
        for (int i = 0; i < 6; ++i) e += current[6 * i] * w[i];     /* margin_one's lambda_0 */
        status = MARGIN_OPTIMAL;
    } else {
        double value;
        Py_ssize_t start = margin_best_start(state, w, &value);
        if (start >= 0 && margin_is_optimal(state->cache_inverses + 36 * start, w)) {
            state->current = start;
            e = value;
            status = MARGIN_OPTIMAL;
        } else {
            margin_take(state, start);
            status = margin_one(state->rows, state->row_norms, state->M, state->shift, w,
                                state->basis, state->inverse, max_pivots, pivots, &e);
        }
    }
    if (status == MARGIN_OPTIMAL && (*pivots > before || state->count == 0)
        && state->count < state->capacity && !margin_cached(state, state->basis)) {
        memcpy(state->cache_bases + 5 * state->count, state->basis, 5 * sizeof(int64_t));
        memcpy(state->cache_inverses + 36 * state->count, state->inverse, 36 * sizeof(double));
        for (int i = 0; i < 6; ++i)
            state->cache_vertices[6 * state->count + i] = state->inverse[6 * i];
        ++state->count;
    }
    if (status == MARGIN_OPTIMAL) *margin = e * state->weight;
    else *margin = status == MARGIN_UNBOUNDED_BELOW ? -INFINITY : NAN;
    return status;
}

/* ------------------------------------------------------------------ Python entries */

/* a state and its buffers (any of them may be NULL: a calloc'd state half made) */
static void margin_state_release(MarginState *state)
{
    if (state == NULL) return;
    free(state->rows);
    free(state->row_norms);
    free(state->cache_bases);
    free(state->cache_inverses);
    free(state->cache_vertices);
    free(state);
}

static void margin_state_free(PyObject *capsule)
{
    MarginState *state = PyCapsule_GetPointer(capsule, MARGIN_CAPSULE);
    if (state == NULL) {
        PyErr_Clear();
        return;
    }
    margin_state_release(state);
}

/* the state of a capsule argument, marked busy; NULL with a ValueError naming it */
static MarginState *margin_state_of(PyObject *capsule)
{
    if (!PyCapsule_IsValid(capsule, MARGIN_CAPSULE)) {
        PyErr_SetString(PyExc_ValueError, "state: not a margin_state capsule");
        return NULL;
    }
    MarginState *state = PyCapsule_GetPointer(capsule, MARGIN_CAPSULE);
    if (state->busy) {
        PyErr_SetString(PyExc_ValueError, "state: in use by another thread");
        return NULL;
    }
    return state;
}

const char margin_state_doc[] =
"margin_state(rows, shift, weight, origin, capacity) -> state\n\n"
"The force-margin LP of one stance (module comment of _margin_kernel.c), owned by C.\n"
"rows: (M, 6) float64, M >= 5, the unit generators' wrenches g_j (copied); shift: (6,) u;\n"
"weight: W > 0 [N]; origin: (3,) o [m] (its x and y place the static wrench); capacity:\n"
"1..10^6 optimal bases to remember. No basis yet: margin_state_basis gives the first.";

PyObject *margin_state(PyObject *self, PyObject *args)
{
    PyObject *objects[3];
    double weight;
    Py_ssize_t capacity;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOdOn", &objects[0], &objects[1], &weight, &objects[2],
                          &capacity))
        return NULL;
    if (!(isfinite(weight) && weight > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "weight: must be finite and > 0");
        return NULL;
    }
    if (capacity < 1 || capacity > ARRAY_MAX_ROWS) {
        PyErr_SetString(PyExc_ValueError, "capacity: must be in 1..10^6");
        return NULL;
    }
    Py_buffer views[3];
    int got = 0;
    Py_ssize_t M = 0;
    PyObject *result = NULL;
    MarginState *state = NULL;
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
    if (!array_view(objects[2], "origin", ARRAY_FLOAT64, 1, 3, 0, ARRAY_LIMITED, &views[2], NULL,
                    NULL)) goto release;
    got = 3;
    if (!array_finite(views[0].buf, 6 * M, "rows") || !array_finite(views[1].buf, 6, "shift")
        || !array_finite(views[2].buf, 3, "origin"))
        goto release;
    state = calloc(1, sizeof *state);
    if (state != NULL) {
        state->rows = malloc((size_t)M * 6 * sizeof(double));
        state->row_norms = malloc((size_t)M * sizeof(double));
        state->cache_bases = malloc((size_t)capacity * 5 * sizeof(int64_t));
        state->cache_inverses = malloc((size_t)capacity * 36 * sizeof(double));
        state->cache_vertices = malloc((size_t)capacity * 6 * sizeof(double));
    }
    if (state == NULL || !state->rows || !state->row_norms || !state->cache_bases
        || !state->cache_inverses || !state->cache_vertices) {
        margin_state_release(state);
        PyErr_NoMemory();
        goto release;
    }
    state->M = M;
    memcpy(state->rows, views[0].buf, (size_t)M * 6 * sizeof(double));
    for (Py_ssize_t j = 0; j < M; ++j) {
        const double *g = state->rows + 6 * j;
        double g_norm = 0.0;
        for (int i = 0; i < 6; ++i) g_norm += g[i] * g[i];
        state->row_norms[j] = sqrt(g_norm);
    }
    memcpy(state->shift, views[1].buf, 6 * sizeof(double));
    state->weight = weight;
    state->origin[0] = ((const double *)views[2].buf)[0];
    state->origin[1] = ((const double *)views[2].buf)[1];
    state->capacity = capacity;
    state->current = -1;
    result = PyCapsule_New(state, MARGIN_CAPSULE, margin_state_free);
    if (result == NULL) margin_state_release(state);
release:
    array_release(views, got);
    return result;
}

const char margin_state_basis_doc[] =
"margin_state_basis(state, basis)\n\n"
"Start from basis: (5,) int64 distinct row indices with [u; rows[basis]] invertible (an\n"
"optimal basis of a first LP solve elsewhere); ValueError naming basis otherwise.";

PyObject *margin_state_basis(PyObject *self, PyObject *args)
{
    PyObject *capsule, *object;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO", &capsule, &object)) return NULL;
    MarginState *state = margin_state_of(capsule);
    if (state == NULL) return NULL;
    Py_buffer view;
    if (!array_view(object, "basis", ARRAY_INT64, 1, 5, 0, ARRAY_LIMITED, &view, NULL, NULL))
        return NULL;
    int64_t basis[5];
    memcpy(basis, view.buf, sizeof basis);
    PyBuffer_Release(&view);
    for (int k = 0; k < 5; ++k) {
        if (basis[k] < 0 || basis[k] >= state->M) {
            PyErr_SetString(PyExc_ValueError, "basis: row index out of range");
            return NULL;
        }
        for (int other = 0; other < k; ++other)
            if (basis[other] == basis[k]) {
                PyErr_SetString(PyExc_ValueError, "basis: repeated row");
                return NULL;
            }
    }
    double inverse[36];
    if (!margin_invert(state->rows, state->shift, basis, inverse)) {
        PyErr_SetString(PyExc_ValueError, "basis: [shift; rows[basis]] is singular");
        return NULL;
    }
    memcpy(state->basis, basis, sizeof basis);
    memcpy(state->inverse, inverse, sizeof inverse);
    state->current = -1;
    state->has_basis = 1;
    Py_RETURN_NONE;
}

/* the common part of margin_state_wrenches and margin_state_coms: the state (with a
 * basis), the points (n, columns >= min_columns), the outputs (n,) and max_pivots */
static MarginState *margin_batch_views(PyObject *const objects[], Py_ssize_t max_pivots,
                                       Py_ssize_t columns, Py_buffer views[], int *got,
                                       Py_ssize_t *n, Py_ssize_t *width)
{
    MarginState *state = margin_state_of(objects[0]);
    if (state == NULL) return NULL;
    if (!state->has_basis) {
        PyErr_SetString(PyExc_ValueError, "state: no basis yet (margin_state_basis)");
        return NULL;
    }
    if (max_pivots < 0 || max_pivots > MARGIN_MAX_PIVOTS) {
        PyErr_SetString(PyExc_ValueError, "max_pivots: must be in 0..10^6");
        return NULL;
    }
    const char *name = columns == 6 ? "wrenches" : "coms";
    if (!array_view(objects[1], name, ARRAY_FLOAT64, 2, ARRAY_ANY, columns == 6 ? 6 : ARRAY_ANY,
                    ARRAY_LIMITED, &views[0], n, width))
        return NULL;
    *got = 1;
    if (*width < columns) {
        PyErr_SetString(PyExc_ValueError, "coms: need at least 2 columns (x, y)");
        return NULL;
    }
    if (!array_view(objects[2], "margins", ARRAY_FLOAT64, 1, *n, 0,
                    ARRAY_LIMITED | ARRAY_WRITABLE, &views[1], NULL, NULL))
        return NULL;
    *got = 2;
    if (!array_view(objects[3], "status", ARRAY_INT64, 1, *n, 0,
                    ARRAY_LIMITED | ARRAY_WRITABLE, &views[2], NULL, NULL))
        return NULL;
    *got = 3;
    return state;
}

const char margin_state_wrenches_doc[] =
"margin_state_wrenches(state, wrenches, margins, status, max_pivots)\n"
"    -> (pivots, gave_up, skipped)\n\n"
"The force margin of each wrench: wrenches (n, 6) float64 (force [N], moment about o\n"
"[N m]), all finite; margins (n,) float64 receives e* [N] (-inf when no emax balances it,\n"
"NaN when the kernel gave up); status (n,) int64 receives 0 optimal, 1 unbounded below,\n"
"2 gave up (max_pivots per wrench, or a singular basis: solve that one elsewhere);\n"
"returns the pivots spent, how many gave up, and 0 (margin_state_coms' skipped).";

/* margin_state_wrenches (static_coms 0) and margin_state_coms (1): one loop, the scaled
 * wrench of point c made by the entry's own rule */
static PyObject *margin_batch(PyObject *args, int static_coms)
{
    PyObject *objects[4];
    Py_ssize_t max_pivots;
    if (!PyArg_ParseTuple(args, "OOOOn", &objects[0], &objects[1], &objects[2], &objects[3],
                          &max_pivots))
        return NULL;
    Py_buffer views[3];
    int got = 0;
    Py_ssize_t n = 0, width = static_coms ? 0 : 6;
    PyObject *result = NULL;
    MarginState *state = margin_batch_views(objects, max_pivots, static_coms ? 2 : 6, views,
                                            &got, &n, &width);
    if (state == NULL) goto release;
    const double *points = views[0].buf;
    double *margins = views[1].buf;
    int64_t *status = views[2].buf;
    /* a wrench that is not finite is an error; a CoM that is not finite is skipped */
    if (!static_coms && !array_finite(points, 6 * n, "wrenches")) goto release;
    long pivots = 0;
    Py_ssize_t gave_up = 0, skipped = 0;
    const double weight = state->weight;
    state->busy = 1;
    /* a point's ratio test runs over the rows (6 each) when it pivots */
    PyThreadState *released = gil_release(6.0 * (double)n * (double)state->M);
    for (Py_ssize_t c = 0; c < n; ++c) {
        const double *point = points + width * c;
        double w[6];
        if (!static_coms) {
            for (int i = 0; i < 6; ++i) w[i] = point[i] / weight;
        } else if (!array_all_finite(point, width)) {
            margins[c] = NAN;
            status[c] = MARGIN_NOT_FINITE;
            ++skipped;
            continue;
        } else {
            /* target_wrench's operations: W (c_y - o_y) and (-W) (c_x - o_x), then over W */
            w[0] = 0.0 / weight;
            w[1] = 0.0 / weight;
            w[2] = weight / weight;
            w[3] = (weight * (point[1] - state->origin[1])) / weight;
            w[4] = (-weight * (point[0] - state->origin[0])) / weight;
            w[5] = 0.0 / weight;
        }
        status[c] = margin_solve(state, w, (long)max_pivots, &pivots, &margins[c]);
        gave_up += status[c] == MARGIN_GAVE_UP;
    }
    gil_take(released);
    state->busy = 0;
    result = Py_BuildValue("lnn", pivots, gave_up, skipped);
release:
    array_release(views, got);
    return result;
}

PyObject *margin_state_wrenches(PyObject *self, PyObject *args)
{
    (void)self;
    return margin_batch(args, 0);
}

const char margin_state_coms_doc[] =
"margin_state_coms(state, coms, margins, status, max_pivots)\n"
"    -> (pivots, gave_up, skipped)\n\n"
"margin_state_wrenches of static CoMs: coms (n, c) float64, c >= 2, x and y [m] in its\n"
"first two columns (c_z plays no role); the wrench of a CoM is (0, 0, W, W (c_y - o_y),\n"
"-W (c_x - o_x), 0) (forces.target_wrench, the same float operations). A CoM with a\n"
"value that is not finite (in any of its c columns) gets NaN and status 3 and changes\n"
"nothing; skipped counts them.";

PyObject *margin_state_coms(PyObject *self, PyObject *args)
{
    (void)self;
    return margin_batch(args, 1);
}
