/*
 * _force_qp.c: the minimum-norm contact forces of one CoM, a small dense QP in C99
 * (part of the _kernel extension; method table in _kernel.c, wrapper kernel.ForceQP).
 *
 * The problem (forces.py, ContactForceQP, face form; Del Prete, Tonneau, Mansard, ICRA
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
 * the Hessian the identity, so its J = L^-T Q is the Q of the QR factorization
 * N = J [R; 0] of the active rows' normals. It starts from an unconstrained minimum
 * (x = 0), adds the six equalities (a dependent one, from collinear points, is skipped
 * when consistent), then the caller's warm rows (the previous CoM's active faces; those
 * whose multiplier is negative on the new right-hand side are dropped first), and then
 * adds the most violated face row at a time, dropping rows whose multiplier would turn
 * negative, until no row is violated (the optimum) or a violated row can be reached by
 * no step (the QP is infeasible). J and R are updated by Givens rotations; once no row is
 * violated, x is recomputed from the active rows directly (no drift from the steps) and
 * the rows are scanned again.
 *
 * The caller re-checks every answer in physical units (forces.py); this file only
 * promises not to read or write out of bounds and to report its status honestly.
 * No third-party library.
 */
#include "_kernel.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { FORCE_QP_OPTIMAL = 0, FORCE_QP_INFEASIBLE = 1, FORCE_QP_GAVE_UP = 2 };

#define FORCE_QP_MAX_POINTS 256            /* J is (3k)^2 doubles: 4.7 MB at the limit */
#define FORCE_QP_MAX_ROWS 1000000
#define FORCE_QP_MAX_ITERATIONS 10000000L
/* a face row counts as violated below this slack [N] (a tenth of the caller's -1e-9 N
 * acceptance), and never below 1e-15 in scaled units (rounding) */
#define FORCE_QP_VIOLATION_N 1e-10
#define FORCE_QP_VIOLATION_FLOOR 1e-15
/* a row whose normal's part outside the active rows' span is this small (relative to its
 * norm) is linearly dependent on them */
#define FORCE_QP_DEPENDENT 1e-10
/* a dependent equality is consistent when its residual is this small (scaled) */
#define FORCE_QP_EQUALITY 1e-12
#define FORCE_QP_REFINES 3

typedef struct {
    int k, m, n;              /* points, faces per point, unknowns n = 3k */
    Py_ssize_t rows;          /* face rows k m */
    const double *arms;       /* (k, 3) [m] */
    const double *faces;      /* (k m, 3) inward normals */
    double b[6];              /* the wrench over the scale */
    double *lower;            /* (k m) n_ij . l_i over the scale */
    double *J;                /* (n, n) orthogonal, column-major: column c at J + c n */
    double *R;                /* (n, n) row-major, upper triangular in its q x q corner */
    double *x, *u, *d, *z, *r, *dense, *w;
    int *active;              /* (n) row ids: 0..5 equality, 6 + face row */
    unsigned char *is_active; /* (k m) */
    int q;                    /* active rows */
    double violation;         /* scaled slack below which a face row is violated */
} ForceQP;

/* ------------------------------------------------------------------ rows */

/* row id c as a dense vector (n) */
static void qp_row(const ForceQP *qp, int c, double *out)
{
    memset(out, 0, (size_t)qp->n * sizeof(double));
    if (c >= 6) {
        Py_ssize_t face = c - 6;
        int point = (int)(face / qp->m);
        for (int a = 0; a < 3; ++a) out[3 * point + a] = qp->faces[3 * face + a];
        return;
    }
    for (int i = 0; i < qp->k; ++i) {
        const double *arm = qp->arms + 3 * i;
        double *f = out + 3 * i;
        switch (c) {
        case 0: f[0] = 1.0; break;
        case 1: f[1] = 1.0; break;
        case 2: f[2] = 1.0; break;
        /* (a x f)_x = a_y f_z - a_z f_y, and so on */
        case 3: f[1] = -arm[2]; f[2] = arm[1]; break;
        case 4: f[0] = arm[2]; f[2] = -arm[0]; break;
        default: f[0] = -arm[1]; f[1] = arm[0]; break;
        }
    }
}

/* row c . v minus its right-hand side */
static double qp_slack(const ForceQP *qp, int c, const double *v)
{
    if (c >= 6) {
        Py_ssize_t face = c - 6;
        int point = (int)(face / qp->m);
        const double *normal = qp->faces + 3 * face, *f = v + 3 * point;
        return normal[0] * f[0] + normal[1] * f[1] + normal[2] * f[2] - qp->lower[face];
    }
    double sum = 0.0;
    for (int i = 0; i < qp->k; ++i) {
        const double *arm = qp->arms + 3 * i, *f = v + 3 * i;
        switch (c) {
        case 0: sum += f[0]; break;
        case 1: sum += f[1]; break;
        case 2: sum += f[2]; break;
        case 3: sum += arm[1] * f[2] - arm[2] * f[1]; break;
        case 4: sum += arm[2] * f[0] - arm[0] * f[2]; break;
        default: sum += arm[0] * f[1] - arm[1] * f[0]; break;
        }
    }
    return sum - qp->b[c];
}

static double qp_rhs(const ForceQP *qp, int position)
{
    int c = qp->active[position];
    return c >= 6 ? qp->lower[c - 6] : qp->b[c];
}

/* ------------------------------------------------------------------ factorization */

/* d = J^T (row c), |row| in *norm; a face row has 3 non-zeros */
static void qp_project(const ForceQP *qp, int c, double *norm)
{
    int n = qp->n;
    if (c >= 6) {
        Py_ssize_t face = c - 6;
        int point = (int)(face / qp->m);
        const double *normal = qp->faces + 3 * face;
        for (int col = 0; col < n; ++col) {
            const double *Jc = qp->J + (size_t)col * n + 3 * point;
            qp->d[col] = Jc[0] * normal[0] + Jc[1] * normal[1] + Jc[2] * normal[2];
        }
        *norm = sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
        return;
    }
    qp_row(qp, c, qp->dense);
    double sum = 0.0;
    for (int row = 0; row < n; ++row) sum += qp->dense[row] * qp->dense[row];
    for (int col = 0; col < n; ++col) {
        const double *Jc = qp->J + (size_t)col * n;
        double dot = 0.0;
        for (int row = 0; row < n; ++row) dot += Jc[row] * qp->dense[row];
        qp->d[col] = dot;
    }
    *norm = sqrt(sum);
}

/* from d = J^T n_p: z = J2 d2 (n_p's part outside the active span), r = R^-1 d1;
 * returns |d2| */
static double qp_directions(ForceQP *qp)
{
    int n = qp->n, q = qp->q;
    double outside = 0.0;
    for (int col = q; col < n; ++col) outside += qp->d[col] * qp->d[col];
    memset(qp->z, 0, (size_t)n * sizeof(double));
    for (int col = q; col < n; ++col) {
        const double *Jc = qp->J + (size_t)col * n;
        double dc = qp->d[col];
        for (int row = 0; row < n; ++row) qp->z[row] += Jc[row] * dc;
    }
    for (int i = q - 1; i >= 0; --i) {
        double sum = qp->d[i];
        for (int j = i + 1; j < q; ++j) sum -= qp->R[(size_t)i * n + j] * qp->r[j];
        qp->r[i] = sum / qp->R[(size_t)i * n + i];
    }
    return sqrt(outside);
}

/* sqrt(a^2 + b^2): hypot's care for overflow only on huge values (it costs ~10x) */
static double qp_norm2(double a, double b)
{
    double h = sqrt(a * a + b * b);
    return (isfinite(h) && h > 1e-150) ? h : hypot(a, b);
}

/* rotate columns a, b of J by (c, s) */
static void qp_rotate_J(ForceQP *qp, int a, int b, double c, double s)
{
    int n = qp->n;
    double *Ja = qp->J + (size_t)a * n, *Jb = qp->J + (size_t)b * n;
    for (int row = 0; row < n; ++row) {
        double ja = Ja[row], jb = Jb[row];
        Ja[row] = c * ja + s * jb;
        Jb[row] = -s * ja + c * jb;
    }
}

/* append row c (d = J^T n_c already computed) with multiplier u */
static void qp_add(ForceQP *qp, int c, double u)
{
    int n = qp->n, q = qp->q;
    for (int j = n - 1; j > q; --j) {           /* zero d[q+1..n-1], bottom up */
        double a = qp->d[j - 1], b = qp->d[j];
        if (b == 0.0) continue;
        double h = qp_norm2(a, b), cs = a / h, sn = b / h;
        qp->d[j - 1] = h;
        qp->d[j] = 0.0;
        qp_rotate_J(qp, j - 1, j, cs, sn);
    }
    for (int i = 0; i <= q; ++i) qp->R[(size_t)i * n + q] = qp->d[i];
    qp->active[q] = c;
    qp->u[q] = u;
    if (c >= 6) qp->is_active[c - 6] = 1;
    qp->q = q + 1;
}

/* remove the active row at position l, re-triangularize R by rotations */
static void qp_drop(ForceQP *qp, int l)
{
    int n = qp->n, q = qp->q;
    if (qp->active[l] >= 6) qp->is_active[qp->active[l] - 6] = 0;
    for (int j = l; j < q - 1; ++j) {
        for (int i = 0; i < q; ++i) qp->R[(size_t)i * n + j] = qp->R[(size_t)i * n + j + 1];
        qp->active[j] = qp->active[j + 1];
        qp->u[j] = qp->u[j + 1];
    }
    for (int j = l; j < q - 1; ++j) {           /* R[j+1][j] is the sub-diagonal left */
        double a = qp->R[(size_t)j * n + j], b = qp->R[(size_t)(j + 1) * n + j];
        if (b == 0.0) continue;
        double h = qp_norm2(a, b), cs = a / h, sn = b / h;
        for (int col = j; col < q - 1; ++col) {
            double ra = qp->R[(size_t)j * n + col], rb = qp->R[(size_t)(j + 1) * n + col];
            qp->R[(size_t)j * n + col] = cs * ra + sn * rb;
            qp->R[(size_t)(j + 1) * n + col] = -sn * ra + cs * rb;
        }
        qp_rotate_J(qp, j, j + 1, cs, sn);
    }
    for (int i = 0; i < q; ++i) qp->R[(size_t)i * n + q - 1] = 0.0;
    qp->q = q - 1;
}

/* x and u of the active rows held as equalities: x = J1 R^-T rhs, u = R^-1 R^-T rhs */
static void qp_solve_active(ForceQP *qp)
{
    int n = qp->n, q = qp->q;
    for (int i = 0; i < q; ++i) {                 /* w = R^-T rhs (forward) */
        double sum = qp_rhs(qp, i);
        for (int j = 0; j < i; ++j) sum -= qp->R[(size_t)j * n + i] * qp->w[j];
        qp->w[i] = sum / qp->R[(size_t)i * n + i];
    }
    memset(qp->x, 0, (size_t)n * sizeof(double));
    for (int i = 0; i < q; ++i) {
        const double *Jc = qp->J + (size_t)i * n;
        double wi = qp->w[i];
        for (int row = 0; row < n; ++row) qp->x[row] += Jc[row] * wi;
    }
    for (int i = q - 1; i >= 0; --i) {
        double sum = qp->w[i];
        for (int j = i + 1; j < q; ++j) sum -= qp->R[(size_t)i * n + j] * qp->u[j];
        qp->u[i] = sum / qp->R[(size_t)i * n + i];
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
        qp_project(qp, p, &norm);
        double outside = qp_directions(qp);
        int q = qp->q, leaving = -1;
        double t1 = INFINITY, t2 = INFINITY;
        for (int j = 0; j < q; ++j)
            if (qp->active[j] >= 6 && qp->r[j] > 1e-14) {
                double ratio = qp->u[j] / qp->r[j];
                if (ratio < t1) {
                    t1 = ratio;
                    leaving = j;
                }
            }
        double zn = 0.0;
        if (outside > FORCE_QP_DEPENDENT * norm) {
            int point = (int)((p - 6) / qp->m);
            const double *normal = qp->faces + 3 * (p - 6);
            for (int a = 0; a < 3; ++a) zn += qp->z[3 * point + a] * normal[a];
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
    /* equalities are never dropped and their multipliers have no sign, so they enter
     * as they are, x solved once at the end */
    for (int c = 0; c < 6; ++c) {
        double norm;
        qp_project(qp, c, &norm);
        if (!(qp_directions(qp) > FORCE_QP_DEPENDENT * norm)) {  /* on earlier rows */
            qp_solve_active(qp);
            if (fabs(qp_slack(qp, c, qp->x)) <= FORCE_QP_EQUALITY) continue;
            return FORCE_QP_INFEASIBLE;                  /* inconsistent: no forces */
        }
        qp_add(qp, c, 0.0);
    }
    qp_solve_active(qp);
    int added = 0;
    for (Py_ssize_t i = 0; i < warm_count && qp->q < qp->n; ++i) {
        int c = (int)(6 + warm[i]);
        double norm;
        qp_project(qp, c, &norm);
        if (qp_directions(qp) > FORCE_QP_DEPENDENT * norm) {
            qp_add(qp, c, 0.0);
            added = 1;
        }
    }
    if (!added) return -1;
    for (;;) {
        qp_solve_active(qp);
        int worst = -1;
        double lowest = 0.0;
        for (int j = 0; j < qp->q; ++j)
            if (qp->active[j] >= 6 && qp->u[j] < lowest) {
                lowest = qp->u[j];
                worst = j;
            }
        if (worst < 0) return -1;
        qp_drop(qp, worst);
    }
}

static int qp_run(ForceQP *qp, const int64_t *warm, Py_ssize_t warm_count, long limit,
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

/* ------------------------------------------------------------------ Python entry */

/* a C-contiguous buffer of item kind 'd' (float64) or 'q' (int64), ndim 1 or 2;
 * rows < 0: any leading dimension; 0 with a ValueError naming it otherwise */
static int qp_buffer(PyObject *object, const char *name, char kind, int ndim, Py_ssize_t rows,
                     Py_ssize_t columns, int writable, Py_buffer *view, Py_ssize_t *rows_out)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(object, view, flags) != 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s: expected a C-contiguous%s array", name,
                     writable ? " writable" : "");
        return 0;
    }
    const char *format = view->format ? view->format : "B";
    if (*format == '<' || *format == '=' || *format == '@') ++format;
    int format_ok = kind == 'd' ? strcmp(format, "d") == 0
                                : (strcmp(format, "q") == 0 || strcmp(format, "l") == 0);
    if (!format_ok || view->itemsize != 8) {
        PyErr_Format(PyExc_ValueError, "%s: expected %s values", name,
                     kind == 'd' ? "float64" : "int64");
        PyBuffer_Release(view);
        return 0;
    }
    if (view->ndim != ndim || view->shape == NULL || (rows >= 0 && view->shape[0] != rows)
        || (ndim == 2 && view->shape[1] != columns)) {
        PyErr_Format(PyExc_ValueError, "%s: wrong shape", name);
        PyBuffer_Release(view);
        return 0;
    }
    Py_ssize_t count = view->shape[0];
    if (count > FORCE_QP_MAX_ROWS
        || view->len != count * (ndim == 2 ? columns : 1) * 8) {
        PyErr_Format(PyExc_ValueError, "%s: too many rows or a size that does not match "
                     "its shape", name);
        PyBuffer_Release(view);
        return 0;
    }
    if (rows_out) *rows_out = count;
    return 1;
}

static int qp_finite(const double *values, Py_ssize_t count, const char *name)
{
    for (Py_ssize_t i = 0; i < count; ++i)
        if (!isfinite(values[i])) {
            PyErr_Format(PyExc_ValueError, "%s: contains NaN or inf", name);
            return 0;
        }
    return 1;
}

const char force_qp_doc[] =
"force_qp(arms, faces, wrench, offsets, scale, active, active_count, forces,\n"
"         max_iterations) -> (status, iterations)\n\n"
"The minimum-norm contact forces (module comment of _force_qp.c). arms: (k, 3) float64\n"
"p_i - o [m]; faces: (k m, 3) float64, point i's inward face normals in rows i m ..\n"
"i m + m - 1; wrench: (6,) the target (force [N], moment about o [N m]); offsets: (k, 3)\n"
"the apexes l_i [N]; scale: W > 0 [N]. active: (3k,) int64 face rows (0..k m - 1) and\n"
"active_count: (1,) int64: in, the warm start (the previous optimum's active faces);\n"
"out, this optimum's (untouched unless status is 0). forces: (k, 3) float64 receives\n"
"the forces [N]. status: 0 optimal, 1 infeasible, 2 gave up (max_iterations, or a\n"
"non-finite value): solve it elsewhere.";

PyObject *force_qp(PyObject *self, PyObject *args)
{
    PyObject *objects[7];
    double scale;
    long max_iterations;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOdOOOl", &objects[0], &objects[1], &objects[2],
                          &objects[3], &scale, &objects[4], &objects[5], &objects[6],
                          &max_iterations))
        return NULL;
    Py_buffer views[7];
    int got = 0;
    Py_ssize_t k = 0, rows = 0, capacity = 0;
    PyObject *result = NULL;
    void *memory = NULL;
    if (!(isfinite(scale) && scale > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "scale: must be finite and > 0");
        return NULL;
    }
    if (max_iterations < 1 || max_iterations > FORCE_QP_MAX_ITERATIONS) {
        PyErr_SetString(PyExc_ValueError, "max_iterations: must be in 1..10^7");
        return NULL;
    }
    if (!qp_buffer(objects[0], "arms", 'd', 2, -1, 3, 0, &views[0], &k)) return NULL;
    got = 1;
    if (k < 1 || k > FORCE_QP_MAX_POINTS) {
        PyErr_SetString(PyExc_ValueError, "arms: need 1..256 points");
        goto release;
    }
    if (!qp_buffer(objects[1], "faces", 'd', 2, -1, 3, 0, &views[1], &rows)) goto release;
    got = 2;
    if (rows < 3 * k || rows % k != 0) {
        PyErr_SetString(PyExc_ValueError, "faces: need k m rows, m >= 3");
        goto release;
    }
    if (!qp_buffer(objects[2], "wrench", 'd', 1, 6, 0, 0, &views[2], NULL)) goto release;
    got = 3;
    if (!qp_buffer(objects[3], "offsets", 'd', 2, k, 3, 0, &views[3], NULL)) goto release;
    got = 4;
    if (!qp_buffer(objects[4], "active", 'q', 1, 3 * k, 0, 1, &views[4], &capacity))
        goto release;
    got = 5;
    if (!qp_buffer(objects[5], "active_count", 'q', 1, 1, 0, 1, &views[5], NULL))
        goto release;
    got = 6;
    if (!qp_buffer(objects[6], "forces", 'd', 2, k, 3, 1, &views[6], NULL)) goto release;
    got = 7;
    {
        const double *arms = views[0].buf, *faces = views[1].buf;
        const double *wrench = views[2].buf, *offsets = views[3].buf;
        int64_t *active = views[4].buf, *active_count = views[5].buf;
        double *forces = views[6].buf;
        if (!qp_finite(arms, 3 * k, "arms") || !qp_finite(faces, 3 * rows, "faces")
            || !qp_finite(wrench, 6, "wrench") || !qp_finite(offsets, 3 * k, "offsets"))
            goto release;
        Py_ssize_t warm_count = active_count[0];
        if (warm_count < 0 || warm_count > capacity) {
            PyErr_SetString(PyExc_ValueError, "active_count: must be in 0..3k");
            goto release;
        }
        int n = (int)(3 * k);
        size_t doubles = (size_t)2 * n * n + 7 * (size_t)n + (size_t)rows;
        size_t bytes = doubles * sizeof(double) + (size_t)n * sizeof(int) + (size_t)rows;
        memory = calloc(1, bytes);
        if (!memory) {
            PyErr_NoMemory();
            goto release;
        }
        ForceQP qp;
        qp.k = (int)k;
        qp.m = (int)(rows / k);
        qp.n = n;
        qp.rows = rows;
        qp.arms = arms;
        qp.faces = faces;
        double *cursor = memory;
        qp.J = cursor; cursor += (size_t)n * n;
        qp.R = cursor; cursor += (size_t)n * n;
        qp.x = cursor; cursor += n;
        qp.u = cursor; cursor += n;
        qp.d = cursor; cursor += n;
        qp.z = cursor; cursor += n;
        qp.r = cursor; cursor += n;
        qp.dense = cursor; cursor += n;
        qp.w = cursor; cursor += n;
        qp.lower = cursor; cursor += rows;
        qp.active = (int *)cursor;
        qp.is_active = (unsigned char *)(qp.active + n);
        qp.q = 0;
        qp.violation = FORCE_QP_VIOLATION_N / scale;
        if (qp.violation < FORCE_QP_VIOLATION_FLOOR) qp.violation = FORCE_QP_VIOLATION_FLOOR;
        for (int i = 0; i < 6; ++i) qp.b[i] = wrench[i] / scale;
        for (Py_ssize_t face = 0, point = 0; point < k; ++point) {
            const double *l = offsets + 3 * point;
            for (int j = 0; j < qp.m; ++j, ++face) {
                const double *normal = faces + 3 * face;
                qp.lower[face] = (normal[0] * l[0] + normal[1] * l[1] + normal[2] * l[2])
                                 / scale;
            }
        }
        for (int i = 0; i < n; ++i) qp.J[(size_t)i * n + i] = 1.0;
        /* the warm rows are not trusted: in range and not repeated, else refused */
        for (Py_ssize_t i = 0; i < warm_count; ++i) {
            if (active[i] < 0 || active[i] >= rows) {
                PyErr_SetString(PyExc_ValueError, "active: face row out of range");
                goto release;
            }
            if (qp.is_active[active[i]]) {
                PyErr_SetString(PyExc_ValueError, "active: repeated face row");
                goto release;
            }
            qp.is_active[active[i]] = 1;
        }
        memset(qp.is_active, 0, (size_t)rows);
        long iterations = 0;
        int status;
        Py_BEGIN_ALLOW_THREADS
        status = qp_run(&qp, active, warm_count, max_iterations, &iterations);
        Py_END_ALLOW_THREADS
        if (status == FORCE_QP_OPTIMAL) {
            for (int i = 0; i < n; ++i) forces[i] = qp.x[i] * scale;
            Py_ssize_t count = 0;
            for (int j = 0; j < qp.q; ++j)
                if (qp.active[j] >= 6) active[count++] = qp.active[j] - 6;
            active_count[0] = count;
        }
        result = Py_BuildValue("il", status, iterations);
    }
release:
    free(memory);
    for (int i = 0; i < got; ++i) PyBuffer_Release(&views[i]);
    return result;
}
