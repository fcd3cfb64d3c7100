/*
 * _force_qp.c: the minimum-norm contact forces of one CoM, a small dense QP in C99
 * (part of the _kernel extension; method table in _kernel.c; the problem's C-owned state
 * and its Python entries are _force_problem.c, wrapper kernel.ForceQP; the re-check and
 * the pyramids' faces are _force_check.c).
 *
 * The problem (force_qp.py, ContactForceQP, face form; Del Prete, Tonneau, Mansard, ICRA
 * 2016, eq. 2 with zero angular-momentum rate and Section V-B's apex shift l_i):
 *
 *     minimize over f in R^3k   sum_i |f_i|^2
 *     subject to                sum_i f_i = w_F,  sum_i a_i x f_i = w_M     (6 rows)
 *                               n_ij . f_i >= n_ij . l_i                    (k m rows)
 *
 * a_i the moment arms p_i - o, n_ij the inward face normals of point i's pyramid, l_i its
 * apex. Unknowns and rows are divided by a scale W (the weight): x = f / W, so the
 * tolerances below are relative to W.
 *
 * Method: Goldfarb and Idnani's dual active-set method (Math. Programming 27, 1983) with
 * the Hessian the identity, in range-space form: the active rows' normals N are held
 * through the Cholesky factor L of their Gram matrix G = N^T N = L L^T (O(q^2) per step,
 * no full Q). It starts from an unconstrained minimum
 * (x = 0), adds the six equalities (a dependent one, from collinear points, is skipped
 * when consistent), then the caller's warm rows (the previous CoM's active faces; those
 * whose multiplier is negative on the new right-hand side are dropped first), and then
 * adds the most violated face row at a time, dropping rows whose multiplier would turn
 * negative, until no row is violated (the optimum) or a violated row can be reached by
 * no step (the QP is infeasible). A row that enters appends one row to L; a row that
 * leaves is removed from L by plane rotations of its columns; once no row is violated, x is recomputed from the active rows directly (no drift from the steps) and
 * the rows are scanned again.
 *
 * The caller re-checks every answer in physical units (force_qp.py); this file only
 * promises not to read or write out of bounds and to report its status honestly.
 * No third-party library.
 */
#include "_force_qp.h"
#include "_kernel.h"
#include "_tolerances.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>


/* ------------------------------------------------------------------ rows */

/* the point of face row c: (c - 6) / m by a multiplication by 1 / m, corrected to the
 * exact quotient (an integer division costs ~40 cycles, and this is on every dot) */
static int qp_point(const ForceQP *qp, int c)
{
    int face = c - 6, point = (int)(face * qp->inverse_m);
    if (point * qp->m > face) --point;
    else if ((point + 1) * qp->m <= face) ++point;
    return point;
}

static double qp_rhs(const ForceQP *qp, int c)
{
    return c >= 6 ? qp->lower[c - 6] : qp->eb[c];
}

/* row c . v (n) */
static double qp_dot(const ForceQP *qp, int c, const double *v)
{
    if (c >= 6) {
        const double *normal = qp->faces + 3 * (Py_ssize_t)(c - 6), *f = v + 3 * qp_point(qp, c);
        return normal[0] * f[0] + normal[1] * f[1] + normal[2] * f[2];
    }
    const double *row = qp->E + (size_t)c * qp->n;
    double sum = 0.0;
    for (int i = 0; i < qp->n; ++i) sum += row[i] * v[i];
    return sum;
}

/* row a . row b: faces of different points are orthogonal, a face meets an equality
 * row in its point's three entries */
static double qp_dot_rows(const ForceQP *qp, int a, int b)
{
    if (a < 6 && b < 6) return qp_dot(qp, a, qp->E + (size_t)b * qp->n);
    if (a < 6) {
        int t = a;
        a = b;
        b = t;
    }
    const double *normal = qp->faces + 3 * (Py_ssize_t)(a - 6);
    if (b >= 6) {
        if (qp_point(qp, a) != qp_point(qp, b)) return 0.0;
        const double *other = qp->faces + 3 * (Py_ssize_t)(b - 6);
        return normal[0] * other[0] + normal[1] * other[1] + normal[2] * other[2];
    }
    const double *row = qp->E + (size_t)b * qp->n + 3 * qp_point(qp, a);
    return normal[0] * row[0] + normal[1] * row[1] + normal[2] * row[2];
}

/* v += alpha row c */
static void qp_axpy(const ForceQP *qp, int c, double alpha, double *v)
{
    if (c >= 6) {
        const double *normal = qp->faces + 3 * (Py_ssize_t)(c - 6);
        double *f = v + 3 * qp_point(qp, c);
        f[0] += alpha * normal[0];
        f[1] += alpha * normal[1];
        f[2] += alpha * normal[2];
        return;
    }
    const double *row = qp->E + (size_t)c * qp->n;
    for (int i = 0; i < qp->n; ++i) v[i] += alpha * row[i];
}

static double qp_slack(const ForceQP *qp, int c, const double *v)
{
    return qp_dot(qp, c, v) - qp_rhs(qp, c);
}

/* ------------------------------------------------------------------ factorization */

/* a . b over count entries, four partial sums (a single chain of adds is latency-bound) */
static double qp_dot_n(const double *a, const double *b, int count)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int i = 0;
    for (; i + 4 <= count; i += 4) {
        s0 += a[i] * b[i];
        s1 += a[i + 1] * b[i + 1];
        s2 += a[i + 2] * b[i + 2];
        s3 += a[i + 3] * b[i + 3];
    }
    for (; i < count; ++i) s0 += a[i] * b[i];
    return (s0 + s1) + (s2 + s3);
}

/* L out = in over the first q rows (in and out may alias) */
static void qp_forward(const ForceQP *qp, const double *in, double *out, int q)
{
    for (int i = 0; i < q; ++i) {
        const double *row = qp->L + (size_t)i * qp->n;
        out[i] = (in[i] - qp_dot_n(row, out, i)) * qp->inverse_diagonal[i];
    }
}

/* L^T out = t in place, column by column (rows of L are contiguous) */
static void qp_backward(const ForceQP *qp, double *t)
{
    for (int i = qp->q - 1; i >= 0; --i) {
        const double *row = qp->L + (size_t)i * qp->n;
        double value = t[i] * qp->inverse_diagonal[i];
        t[i] = value;
        for (int j = 0; j < i; ++j) t[j] -= row[j] * value;
    }
}

/* out = G^-1 in with G = L L^T the active rows' Gram matrix (in and out may alias) */
static void qp_gram_solve(const ForceQP *qp, const double *in, double *out)
{
    qp_forward(qp, in, out, qp->q);
    qp_backward(qp, out);
}

/* for row c: v = N^T n_c, y = L^-1 v, r = G^-1 v (n_c's coefficients on the active
 * rows), z = n_c - N r (its part outside their span, once refined); returns |z| and
 * stores |n_c| in *norm */
static double qp_directions(ForceQP *qp, int c, double *norm)
{
    int n = qp->n, q = qp->q;
    for (int j = 0; j < q; ++j) qp->v[j] = qp_dot_rows(qp, qp->active[j], c);
    qp_forward(qp, qp->v, qp->y, q);
    memcpy(qp->r, qp->y, (size_t)q * sizeof(double));
    qp_backward(qp, qp->r);
    memset(qp->z, 0, (size_t)n * sizeof(double));
    qp_axpy(qp, c, 1.0, qp->z);
    *norm = sqrt(qp_dot(qp, c, qp->z));
    for (int j = 0; j < q; ++j) qp_axpy(qp, qp->active[j], -qp->r[j], qp->z);
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += qp->z[i] * qp->z[i];
    /* near the span, one refinement (the Gram matrix squares N's condition, and the
     * dependence test is on |z|): N^T z should be 0 */
    if (q > 0 && !(sqrt(sum) > FORCE_QP_REFINE_BELOW * *norm)) {
        for (int j = 0; j < q; ++j) qp->e[j] = qp_dot(qp, qp->active[j], qp->z);
        qp_gram_solve(qp, qp->e, qp->e);
        for (int j = 0; j < q; ++j) {
            qp->r[j] += qp->e[j];
            qp_axpy(qp, qp->active[j], -qp->e[j], qp->z);
        }
        sum = 0.0;
        for (int i = 0; i < n; ++i) sum += qp->z[i] * qp->z[i];
    }
    qp->z_norm = sqrt(sum);
    return qp->z_norm;
}

/* append row c with multiplier u: L's new row is (y, |z|) of qp_directions(c) */
static void qp_add(ForceQP *qp, int c, double u)
{
    int n = qp->n, q = qp->q;
    double *row = qp->L + (size_t)q * n;
    for (int j = 0; j < q; ++j) row[j] = qp->y[j];
    row[q] = qp->z_norm;
    qp->inverse_diagonal[q] = 1.0 / qp->z_norm;
    qp->active[q] = c;
    qp->u[q] = u;
    if (c >= 6) qp->is_active[c - 6] = 1;
    qp->q = q + 1;
}

/* remove the active row at position l: L without its row l, made lower triangular
 * again by rotations of columns (i, i + 1) */
static void qp_drop(ForceQP *qp, int l)
{
    int n = qp->n, q = qp->q;
    if (qp->active[l] >= 6) qp->is_active[qp->active[l] - 6] = 0;
    for (int i = l; i < q - 1; ++i) {
        memcpy(qp->L + (size_t)i * n, qp->L + (size_t)(i + 1) * n, (size_t)q * sizeof(double));
        qp->active[i] = qp->active[i + 1];
        qp->u[i] = qp->u[i + 1];
    }
    for (int i = l; i < q - 1; ++i) {
        double a = qp->L[(size_t)i * n + i], b = qp->L[(size_t)i * n + i + 1];
        double h = sqrt(a * a + b * b);
        if (!(h > 0.0 && isfinite(h))) h = hypot(a, b);
        if (b == 0.0 || !(h > 0.0)) continue;
        double cs = a / h, sn = b / h;
        for (int t = i; t < q - 1; ++t) {
            double *row = qp->L + (size_t)t * n;
            double la = row[i], lb = row[i + 1];
            row[i] = cs * la + sn * lb;
            row[i + 1] = -sn * la + cs * lb;
        }
    }
    for (int t = 0; t < q; ++t) qp->L[(size_t)t * n + q - 1] = 0.0;
    for (int i = l; i < q - 1; ++i) qp->inverse_diagonal[i] = 1.0 / qp->L[(size_t)i * n + i];
    qp->q = q - 1;
}

/* x and u of the active rows held as equalities: u = G^-1 rhs, x = N u, refined once */
static void qp_solve_active(ForceQP *qp)
{
    int n = qp->n, q = qp->q;
    for (int j = 0; j < q; ++j) qp->e[j] = qp_rhs(qp, qp->active[j]);
    qp_gram_solve(qp, qp->e, qp->u);
    memset(qp->x, 0, (size_t)n * sizeof(double));
    for (int j = 0; j < q; ++j) qp_axpy(qp, qp->active[j], qp->u[j], qp->x);
    for (int j = 0; j < q; ++j) qp->e[j] = -qp_slack(qp, qp->active[j], qp->x);
    qp_gram_solve(qp, qp->e, qp->e);
    for (int j = 0; j < q; ++j) {
        qp->u[j] += qp->e[j];
        qp_axpy(qp, qp->active[j], qp->e[j], qp->x);
    }
}

/* ------------------------------------------------------------------ the method */

/* the most violated face row (-1: none) and its slack */
static Py_ssize_t qp_most_violated(const ForceQP *qp, double *slack)
{
    Py_ssize_t worst = -1;
    double lowest = -qp->violation;
    for (int point = 0; point < qp->k; ++point) {
        const double *f = qp->x + 3 * point;
        Py_ssize_t first = (Py_ssize_t)point * qp->m;
        for (Py_ssize_t face = first; face < first + qp->m; ++face) {
            const double *normal = qp->faces + 3 * face;
            double s = normal[0] * f[0] + normal[1] * f[1] + normal[2] * f[2]
                       - qp->lower[face];
            if (s < lowest && !qp->is_active[face]) {
                lowest = s;
                worst = face;
            }
        }
    }
    *slack = lowest;
    return worst;
}

/* add violated row p (slack s < 0): Goldfarb-Idnani's step 2; returns a status or -1 */
static int qp_add_violated(ForceQP *qp, int p, double s, long *iterations, long limit)
{
    double u_p = 0.0;
    for (;;) {
        if (++*iterations > limit) return FORCE_QP_GAVE_UP;
        double norm;
        double outside = qp_directions(qp, p, &norm);
        int q = qp->q, leaving = -1;
        double t1 = INFINITY, t2 = INFINITY;
        for (int j = 0; j < q; ++j)
            if (qp->active[j] >= 6 && qp->r[j] > FORCE_QP_RATIO_TOL) {
                double ratio = qp->u[j] / qp->r[j];
                if (ratio < t1) {
                    t1 = ratio;
                    leaving = j;
                }
            }
        if (outside > FORCE_QP_DEPENDENT * norm) {
            double zn = qp_dot(qp, p, qp->z);          /* = |z|^2 > 0 */
            if (zn > 0.0) t2 = -s / zn;
        }
        double t = t1 < t2 ? t1 : t2;
        if (!isfinite(t)) return FORCE_QP_INFEASIBLE;      /* no step reaches row p */
        if (t < 0.0) t = 0.0;
        for (int j = 0; j < q; ++j) qp->u[j] -= t * qp->r[j];
        u_p += t;
        if (isfinite(t2)) {
            for (int i = 0; i < qp->n; ++i) qp->x[i] += t * qp->z[i];
            if (t2 <= t1) {                         /* full step: p becomes active */
                qp_add(qp, p, u_p);
                return -1;
            }
        }
        if (leaving >= 0) qp->u[leaving] = 0.0;
        qp_drop(qp, leaving);                       /* partial step: p still to add */
        s = qp_slack(qp, p, qp->x);
    }
}

/* the equalities, then the warm rows (dual feasible: negative multipliers dropped) */
static int qp_start(ForceQP *qp, const int64_t *warm, Py_ssize_t warm_count)
{
    /* equalities are never dropped and their multipliers have no sign */
    for (int c = 0; c < 6; ++c) {
        double norm;
        if (qp->enorm[c] > 0.0 && qp_directions(qp, c, &norm) > FORCE_QP_DEPENDENT * norm) {
            qp_add(qp, c, 0.0);
            continue;
        }
        qp_solve_active(qp);                 /* dependent on earlier rows (or zero) */
        if (fabs(qp_slack(qp, c, qp->x)) > FORCE_QP_EQUALITY)
            return FORCE_QP_INFEASIBLE;      /* inconsistent: no forces */
    }
    /* the warm rows by Cholesky rows alone (no direction z: a cheap start); one whose
     * new pivot is small is left out (dependent, or nearly: it comes back if violated) */
    for (Py_ssize_t i = 0; i < warm_count && qp->q < qp->n; ++i) {
        int c = (int)(6 + warm[i]), q = qp->q;
        double norm2 = qp_dot_rows(qp, c, c);
        for (int j = 0; j < q; ++j) qp->v[j] = qp_dot_rows(qp, qp->active[j], c);
        qp_forward(qp, qp->v, qp->y, q);
        double pivot2 = norm2 - qp_dot_n(qp->y, qp->y, q);
        if (!(pivot2 > FORCE_QP_WARM_PIVOT * norm2)) continue;
        qp->z_norm = sqrt(pivot2);
        qp_add(qp, c, 0.0);
    }
    /* every warm row with a negative multiplier leaves at once (last first, so that
     * the positions stay valid), until none is left: any dual feasible set will do */
    for (;;) {
        qp_solve_active(qp);
        int dropped = 0;
        for (int j = qp->q - 1; j >= 0; --j)
            if (qp->active[j] >= 6 && qp->u[j] < 0.0) {
                qp_drop(qp, j);
                dropped = 1;
            }
        if (!dropped) return -1;
    }
}

int qp_run(ForceQP *qp, const int64_t *warm, Py_ssize_t warm_count, long limit,
                  long *iterations)
{
    int status = qp_start(qp, warm, warm_count);
    if (status >= 0) return status;
    int refines = 0;
    for (;;) {
        double s;
        Py_ssize_t p = qp_most_violated(qp, &s);
        if (p < 0) {
            if (refines == FORCE_QP_REFINES) break;
            ++refines;
            qp_solve_active(qp);             /* x from the active rows: no drift */
            for (int j = 0; j < qp->q; ++j)
                if (qp->active[j] >= 6 && qp->u[j] < 0.0) qp->u[j] = 0.0;
            if (qp_most_violated(qp, &s) < 0) break;
            continue;
        }
        status = qp_add_violated(qp, (int)(6 + p), s, iterations, limit);
        if (status >= 0) return status;
    }
    for (int i = 0; i < qp->n; ++i)
        if (!isfinite(qp->x[i])) return FORCE_QP_GAVE_UP;
    return FORCE_QP_OPTIMAL;
}
