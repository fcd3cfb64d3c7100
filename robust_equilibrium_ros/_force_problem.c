/*
 * _force_problem.c: contact_forces' QP as a C-owned object (part of the _kernel
 * extension; method table in _kernel.c, wrapper kernel.ForceQP): one stance's rows and
 * scratch in a capsule, built in one call from the arms and faces or from the contact
 * frames, and solved per CoM with only what changes handed in (the method is
 * _force_qp.c; the re-check and the pyramids' faces _force_check.c). Nothing here trusts
 * its input: every array is viewed and checked, and the capsule's name is checked.
 */
#include "_force_qp.h"
#include "_kernel.h"
#include "_tolerances.h"
#include "_gil.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ Python entry */

/* The four arrays of the force problem that force_qp and force_check share, objects[0..3]:
 * arms (k, 3), faces (k m, 3), wrench (6,), offsets (k, 3), viewed and shape-checked in
 * that order into views[0..3]. *got counts the views taken: the caller releases
 * views[0 .. *got - 1], on failure too. 1 on success, else 0 with a ValueError naming the
 * field. */
int force_problem_views(PyObject *const objects[], Py_buffer views[], int *got,
                        Py_ssize_t *k, Py_ssize_t *rows)
{
    if (!array_view(objects[0], "arms", ARRAY_FLOAT64, 2, ARRAY_ANY, 3, ARRAY_LIMITED,
                    &views[0], k, NULL)) return 0;
    *got = 1;
    if (*k < 1 || *k > FORCE_QP_MAX_POINTS) {
        PyErr_SetString(PyExc_ValueError, "arms: need 1..256 points");
        return 0;
    }
    if (!array_view(objects[1], "faces", ARRAY_FLOAT64, 2, ARRAY_ANY, 3, ARRAY_LIMITED,
                    &views[1], rows, NULL)) return 0;
    *got = 2;
    if (*rows < 3 * *k || *rows % *k != 0) {
        PyErr_SetString(PyExc_ValueError, "faces: need k m rows, m >= 3");
        return 0;
    }
    if (!array_view(objects[2], "wrench", ARRAY_FLOAT64, 1, 6, 0, ARRAY_LIMITED,
                    &views[2], NULL, NULL)) return 0;
    *got = 3;
    if (!array_view(objects[3], "offsets", ARRAY_FLOAT64, 2, *k, 3, ARRAY_LIMITED,
                    &views[3], NULL, NULL)) return 0;
    *got = 4;
    return 1;
}

/* 1 when the four arrays of force_problem_views hold only finite values, else 0 with
 * "<name>: contains NaN or inf". The callers check it after all their views are taken,
 * so that a wrong shape anywhere is reported ahead of a NaN. */
int force_problem_finite(const Py_buffer views[], Py_ssize_t k, Py_ssize_t rows)
{
    return array_finite(views[0].buf, 3 * k, "arms")
           && array_finite(views[1].buf, 3 * rows, "faces")
           && array_finite(views[2].buf, 6, "wrench")
           && array_finite(views[3].buf, 3 * k, "offsets");
}

/* ------------------------------------------------------------------ the C-owned problem */

/* One stance's QP, owned by C in a capsule: the arms and faces (copied, or made from the
 * contact frames), the equality rows E (normalized once), the scratch of a solve and the
 * warm start (the previous optimum's active faces). A call hands in only what changes per
 * CoM (the wrench, or the static CoM's x and y, the apexes and the scale). */
#define FORCE_CAPSULE "robust_equilibrium_ros.force_problem"

typedef struct {
    ForceQP qp;               /* arms, faces, E, enorm: fixed; the rest per solve */
    double origin[3];         /* o [m] (force_problem_frames; zeros otherwise) */
    int64_t *warm;            /* (3k) the previous optimum's active faces */
    Py_ssize_t warm_count;
    size_t scratch_bytes;     /* what one solve needs (force_problem_layout) */
    int busy;                 /* a solve is running (the GIL may be released meanwhile) */
    double storage[];         /* arms (3k), faces (3 k m), E (6 n) */
} ForceProblem;

/* One solve's scratch (the Gram factor, the vectors, the face bounds, the active rows),
 * shared by every problem while the solve holds the GIL (a small solve: no other thread
 * can run meanwhile): a first contact_forces on a new stance touches no fresh memory for
 * it (a page fault costs more than the solve). A solve that releases the GIL has its
 * own. Grown as needed, kept for the process. */
static void *shared_scratch = NULL;
static size_t shared_scratch_bytes = 0;

static void force_problem_free(PyObject *capsule)
{
    ForceProblem *problem = PyCapsule_GetPointer(capsule, FORCE_CAPSULE);
    if (problem == NULL) {
        PyErr_Clear();
        return;
    }
    free(problem->warm);
    free(problem);
}

/* qp's scratch pointers into scratch (problem->scratch_bytes, zeroed by the caller) */
static void force_problem_layout(ForceProblem *problem, void *scratch)
{
    ForceQP *qp = &problem->qp;
    int n = qp->n;
    double *cursor = scratch;
    qp->L = cursor; cursor += (size_t)n * n;
    qp->x = cursor; cursor += n;
    qp->u = cursor; cursor += n;
    qp->v = cursor; cursor += n;
    qp->y = cursor; cursor += n;
    qp->r = cursor; cursor += n;
    qp->z = cursor; cursor += n;
    qp->e = cursor; cursor += n;
    qp->inverse_diagonal = cursor; cursor += n;
    qp->lower = cursor; cursor += qp->rows;
    qp->active = (int *)cursor;
    qp->is_active = (unsigned char *)(qp->active + n);
}

/* a problem for k points with m faces each, its arms and faces left to the caller; then
 * force_problem_finish. NULL with MemoryError. */
static ForceProblem *force_problem_alloc(Py_ssize_t k, Py_ssize_t m)
{
    int n = (int)(3 * k);
    Py_ssize_t rows = k * m;
    ForceProblem *problem = calloc(1, sizeof(ForceProblem)
                                   + (3 * (size_t)k + 3 * (size_t)rows + 6 * (size_t)n)
                                   * sizeof(double));
    if (problem == NULL) return (ForceProblem *)PyErr_NoMemory();
    problem->scratch_bytes = ((size_t)n * n + 8 * (size_t)n + (size_t)rows) * sizeof(double)
                             + (size_t)n * sizeof(int) + (size_t)rows;
    problem->warm = malloc(3 * (size_t)k * sizeof(int64_t));
    if (!problem->warm) {
        free(problem);
        return (ForceProblem *)PyErr_NoMemory();
    }
    ForceQP *qp = &problem->qp;
    qp->k = (int)k;
    qp->m = (int)m;
    qp->inverse_m = 1.0 / qp->m;
    qp->n = n;
    qp->rows = rows;
    qp->arms = problem->storage;
    qp->faces = problem->storage + 3 * k;
    qp->E = problem->storage + 3 * k + 3 * rows;
    return problem;
}

/* E: A of eq. (2) from the arms, each row divided by its norm (the right-hand side is
 * divided by the same norm per solve): (a x f)_x = a_y f_z - a_z f_y, and so on */
static PyObject *force_problem_finish(ForceProblem *problem)
{
    ForceQP *qp = &problem->qp;
    int n = qp->n;
    for (int i = 0; i < qp->k; ++i) {
        const double *a = qp->arms + 3 * i;
        double *column = qp->E + 3 * i;
        column[0] = column[n + 1] = column[2 * n + 2] = 1.0;
        column[3 * n + 1] = -a[2];
        column[3 * n + 2] = a[1];
        column[4 * n + 0] = a[2];
        column[4 * n + 2] = -a[0];
        column[5 * n + 0] = -a[1];
        column[5 * n + 1] = a[0];
    }
    for (int c = 0; c < 6; ++c) {
        double *row = qp->E + (size_t)c * n, sum = 0.0;
        for (int i = 0; i < n; ++i) sum += row[i] * row[i];
        qp->enorm[c] = sqrt(sum);
        double divisor = qp->enorm[c] > 0.0 ? qp->enorm[c] : 1.0;
        for (int i = 0; i < n; ++i) row[i] /= divisor;
    }
    PyObject *capsule = PyCapsule_New(problem, FORCE_CAPSULE, force_problem_free);
    if (capsule == NULL) {
        free(problem->warm);
        free(problem);
    }
    return capsule;
}

const char force_problem_doc[] =
"force_problem(arms, faces) -> problem\n\n"
"The minimum-norm force QP of one stance (module comment of _force_qp.c), owned by C:\n"
"arms (k, 3) float64 p_i - o [m], 1 <= k <= 256; faces (k m, 3) float64, point i's\n"
"inward unit face normals in rows i m .. i m + m - 1, m >= 3 (both copied, finite).";

PyObject *force_problem(PyObject *self, PyObject *args)
{
    PyObject *objects[4];
    (void)self;
    if (!PyArg_ParseTuple(args, "OO", &objects[0], &objects[1])) return NULL;
    Py_buffer views[4];
    int got = 0;
    Py_ssize_t k = 0, rows = 0;
    PyObject *result = NULL;
    /* force_problem_views' first two arrays: the same checks as the solve's */
    if (!array_view(objects[0], "arms", ARRAY_FLOAT64, 2, ARRAY_ANY, 3, ARRAY_LIMITED,
                    &views[0], &k, NULL)) return NULL;
    got = 1;
    if (k < 1 || k > FORCE_QP_MAX_POINTS) {
        PyErr_SetString(PyExc_ValueError, "arms: need 1..256 points");
        goto release;
    }
    if (!array_view(objects[1], "faces", ARRAY_FLOAT64, 2, ARRAY_ANY, 3, ARRAY_LIMITED,
                    &views[1], &rows, NULL)) goto release;
    got = 2;
    if (rows < 3 * k || rows % k != 0) {
        PyErr_SetString(PyExc_ValueError, "faces: need k m rows, m >= 3");
        goto release;
    }
    if (!array_finite(views[0].buf, 3 * k, "arms") || !array_finite(views[1].buf, 3 * rows, "faces"))
        goto release;
    {
        ForceProblem *problem = force_problem_alloc(k, rows / k);
        if (problem == NULL) goto release;
        memcpy((double *)problem->qp.arms, views[0].buf, 3 * (size_t)k * sizeof(double));
        memcpy((double *)problem->qp.faces, views[1].buf, 3 * (size_t)rows * sizeof(double));
        result = force_problem_finish(problem);
    }
release:
    array_release(views, got);
    return result;
}

const char force_problem_frames_doc[] =
"force_problem_frames(points, normals, tangents, bitangents, friction, m) -> problem\n\n"
"force_problem of a stance from its contact frames, in one call: points, normals,\n"
"tangents, bitangents (k, 3) float64 [m] and the orthonormal frames, friction (k,) the\n"
"pyramids' mu' > 0, m >= 3 faces per point. The moment origin o is the points' mean\n"
"rounded to a multiple of ORIGIN_GRID (wrench.moment_origin, the same float operations:\n"
"a sum over the points in order, a division by k, rint), the arms p_i - o, the faces\n"
"of the pyramids (pyramid_faces, _force_check.c). force_problem_arrays gives them back.";

PyObject *force_problem_frames(PyObject *self, PyObject *args)
{
    PyObject *objects[5];
    Py_ssize_t m;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOOn", &objects[0], &objects[1], &objects[2], &objects[3],
                          &objects[4], &m))
        return NULL;
    static const char *const names[4] = {"points", "normals", "tangents", "bitangents"};
    Py_buffer views[5];
    int got = 0;
    Py_ssize_t k = 0;
    PyObject *result = NULL;
    if (m < 3 || m > ARRAY_MAX_ROWS) {
        PyErr_SetString(PyExc_ValueError, "m: need 3 <= m <= 10^6");
        return NULL;
    }
    for (int i = 0; i < 4; ++i) {
        if (!array_view(objects[i], names[i], ARRAY_FLOAT64, 2, i == 0 ? ARRAY_ANY : k, 3,
                        ARRAY_LIMITED, &views[i], i == 0 ? &k : NULL, NULL)) goto release;
        got = i + 1;
        if (i == 0 && (k < 1 || k > FORCE_QP_MAX_POINTS || k * m > ARRAY_MAX_ROWS)) {
            PyErr_SetString(PyExc_ValueError, "points: need 1..256 points and k m <= 10^6");
            goto release;
        }
        if (!array_finite(views[i].buf, 3 * k, names[i])) goto release;
    }
    if (!array_view(objects[4], "friction", ARRAY_FLOAT64, 1, k, 0, ARRAY_LIMITED, &views[4],
                    NULL, NULL)) goto release;
    got = 5;
    {
        const double *points = views[0].buf, *mu = views[4].buf;
        if (!array_finite(mu, k, "friction")) goto release;
        for (Py_ssize_t i = 0; i < k; ++i)
            if (!(mu[i] > 0.0)) {
                PyErr_SetString(PyExc_ValueError, "friction: must be > 0");
                goto release;
            }
        ForceProblem *problem = force_problem_alloc(k, m);
        if (problem == NULL) goto release;
        if (!pyramid_faces(views[1].buf, views[2].buf, views[3].buf, mu, k, m,
                           (double *)problem->qp.faces)) {
            free(problem->warm);
            free(problem);
            PyErr_NoMemory();
            goto release;
        }
        for (int c = 0; c < 3; ++c) {
            double sum = points[c];
            for (Py_ssize_t i = 1; i < k; ++i) sum += points[3 * i + c];
            double mean = sum / (double)k;
            problem->origin[c] = ORIGIN_GRID * rint(mean / ORIGIN_GRID);
        }
        double *arms = (double *)problem->qp.arms;
        for (Py_ssize_t i = 0; i < 3 * k; ++i) arms[i] = points[i] - problem->origin[i % 3];
        result = force_problem_finish(problem);
    }
release:
    array_release(views, got);
    return result;
}

static ForceProblem *force_problem_of(PyObject *capsule)
{
    if (!PyCapsule_IsValid(capsule, FORCE_CAPSULE)) {
        PyErr_SetString(PyExc_ValueError, "problem: not a force_problem capsule");
        return NULL;
    }
    ForceProblem *problem = PyCapsule_GetPointer(capsule, FORCE_CAPSULE);
    if (problem->busy) {
        PyErr_SetString(PyExc_ValueError, "problem: in use by another thread");
        return NULL;
    }
    return problem;
}

const char force_problem_arrays_doc[] =
"force_problem_arrays(problem) -> (origin, arms, faces, k, m)\n\n"
"Copies of the problem's origin o (3,) [m] (zeros unless made by force_problem_frames),\n"
"arms (k, 3) [m] and inward unit face normals (k m, 3), as native float64 bytes.";

PyObject *force_problem_arrays(PyObject *self, PyObject *args)
{
    PyObject *capsule;
    (void)self;
    if (!PyArg_ParseTuple(args, "O", &capsule)) return NULL;
    ForceProblem *problem = force_problem_of(capsule);
    if (problem == NULL) return NULL;
    const ForceQP *qp = &problem->qp;
    PyObject *origin = PyBytes_FromStringAndSize((const char *)problem->origin,
                                                 3 * sizeof(double));
    PyObject *arms = PyBytes_FromStringAndSize((const char *)qp->arms,
                                               3 * (Py_ssize_t)qp->k * sizeof(double));
    PyObject *faces = PyBytes_FromStringAndSize((const char *)qp->faces,
                                                3 * qp->rows * sizeof(double));
    PyObject *result = NULL;
    if (origin && arms && faces) result = Py_BuildValue("(OOOii)", origin, arms, faces,
                                                        qp->k, qp->m);
    Py_XDECREF(origin);
    Py_XDECREF(arms);
    Py_XDECREF(faces);
    return result;
}

/* one solve on the problem: the wrench (6,) [N, N m], the apexes (k, 3) [N], the scale
 * W; forces (k, 3) [N] and the warm start written when optimal; residuals out[0..2] of
 * the forces (force_residuals) when optimal. -1 with MemoryError when no scratch. */
static int force_problem_run(ForceProblem *problem, const double *wrench,
                             const double *offsets, double scale, double *forces,
                             long max_iterations, long *iterations, double residuals[3])
{
    ForceQP *qp = &problem->qp;
    int n = qp->n;
    /* a solve is about n steps, each the q^2 of the Gram factor (q <= n) and a scan of
     * the faces */
    double work = (double)n * ((double)n * n + 3.0 * qp->rows);
    int own = work >= GIL_FREE_WORK;         /* the GIL is released: a scratch of its own */
    void *scratch = NULL;
    if (own) {
        scratch = calloc(1, problem->scratch_bytes);
    } else {
        if (shared_scratch_bytes < problem->scratch_bytes) {
            void *grown = realloc(shared_scratch, problem->scratch_bytes);
            if (grown != NULL) {
                shared_scratch = grown;
                shared_scratch_bytes = problem->scratch_bytes;
            }
        }
        if (shared_scratch_bytes >= problem->scratch_bytes) {
            scratch = shared_scratch;
            memset(scratch, 0, problem->scratch_bytes);   /* force_qp's calloc */
        }
    }
    if (scratch == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    force_problem_layout(problem, scratch);
    qp->q = 0;
    qp->z_norm = 0.0;
    qp->violation = FORCE_QP_VIOLATION_N / scale;
    if (qp->violation < FORCE_QP_VIOLATION_FLOOR) qp->violation = FORCE_QP_VIOLATION_FLOOR;
    for (int c = 0; c < 6; ++c) {
        double divisor = qp->enorm[c] > 0.0 ? qp->enorm[c] : 1.0;
        qp->eb[c] = wrench[c] / scale / divisor;
    }
    for (Py_ssize_t face = 0, point = 0; point < qp->k; ++point) {
        const double *l = offsets + 3 * point;
        for (int j = 0; j < qp->m; ++j, ++face) {
            const double *normal = qp->faces + 3 * face;
            qp->lower[face] = (normal[0] * l[0] + normal[1] * l[1] + normal[2] * l[2]) / scale;
        }
    }
    problem->busy = 1;
    PyThreadState *released = gil_release(work);
    int status = qp_run(qp, problem->warm, problem->warm_count, max_iterations, iterations);
    if (status == FORCE_QP_OPTIMAL) {
        for (int i = 0; i < n; ++i) forces[i] = qp->x[i] * scale;
        Py_ssize_t count = 0;
        for (int j = 0; j < qp->q; ++j)
            if (qp->active[j] >= 6) problem->warm[count++] = qp->active[j] - 6;
        problem->warm_count = count;
        force_residuals(qp->arms, qp->faces, qp->k, qp->m, wrench, offsets, forces, residuals);
    }
    gil_take(released);
    problem->busy = 0;
    if (own) free(scratch);
    return status;
}

/* the arguments every solve takes after its wrench: offsets (k, 3), scale, forces (k, 3)
 * out, max_iterations; views[0..1] */
static int force_solve_views(const ForceProblem *problem, PyObject *offsets, double scale,
                             PyObject *forces, long max_iterations, Py_buffer views[],
                             int *got)
{
    if (!(isfinite(scale) && scale > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "scale: must be finite and > 0");
        return 0;
    }
    if (max_iterations < 1 || max_iterations > FORCE_QP_MAX_ITERATIONS) {
        PyErr_SetString(PyExc_ValueError, "max_iterations: must be in 1..10^7");
        return 0;
    }
    Py_ssize_t k = problem->qp.k;
    if (!array_view(offsets, "offsets", ARRAY_FLOAT64, 2, k, 3, ARRAY_LIMITED, &views[0], NULL,
                    NULL)) return 0;
    *got = 1;
    if (!array_view(forces, "forces", ARRAY_FLOAT64, 2, k, 3, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[1], NULL, NULL)) return 0;
    *got = 2;
    return array_finite(views[0].buf, 3 * k, "offsets");
}

const char force_problem_solve_doc[] =
"force_problem_solve(problem, wrench, offsets, scale, forces, max_iterations)\n"
"    -> (status, iterations, force_residual, moment_residual, cone_slack)\n\n"
"The minimum-norm forces for one CoM, warm-started from the previous optimum's active\n"
"faces. wrench: (6,) the target (force [N], moment about o [N m]); offsets: (k, 3) the\n"
"apexes l_i [N]; scale: W > 0 [N]; forces: (k, 3) float64 receives the forces [N].\n"
"status: 0 optimal, 1 infeasible, 2 gave up (max_iterations, or a non-finite value):\n"
"solve it elsewhere. When optimal, the forces' re-check in physical units (force_check's\n"
"three numbers) and the warm start of the next call; otherwise NaN and unchanged.";

/* the solve of one wrench with the views force_solve_views made (offsets, forces) and
 * its answer tuple; NULL with the error set when force_problem_run failed (status < 0) */
static PyObject *force_problem_reply(ForceProblem *problem, const double *wrench,
                                     const Py_buffer views[], double scale,
                                     long max_iterations)
{
    long iterations = 0;
    double r[3] = {NAN, NAN, NAN};
    int status = force_problem_run(problem, wrench, views[0].buf, scale, views[1].buf,
                                   max_iterations, &iterations, r);
    if (status < 0) return NULL;
    return Py_BuildValue("ilddd", status, iterations, r[0], r[1], r[2]);
}

PyObject *force_problem_solve(PyObject *self, PyObject *args)
{
    PyObject *capsule, *wrench_object, *offsets, *forces;
    double scale;
    long max_iterations;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOdOl", &capsule, &wrench_object, &offsets, &scale, &forces,
                          &max_iterations))
        return NULL;
    ForceProblem *problem = force_problem_of(capsule);
    if (problem == NULL) return NULL;
    Py_buffer views[3];
    int got = 0;
    PyObject *result = NULL;
    if (!array_view(wrench_object, "wrench", ARRAY_FLOAT64, 1, 6, 0, ARRAY_LIMITED, &views[0],
                    NULL, NULL)) return NULL;
    got = 1;
    if (!array_finite(views[0].buf, 6, "wrench")) goto release;
    int more = 0;
    if (!force_solve_views(problem, offsets, scale, forces, max_iterations, views + 1, &more)) {
        got += more;
        goto release;
    }
    got += more;
    result = force_problem_reply(problem, views[0].buf, views + 1, scale, max_iterations);
release:
    array_release(views, got);
    return result;
}

const char force_problem_static_doc[] =
"force_problem_static(problem, com_x, com_y, offsets, scale, forces, max_iterations)\n"
"    -> (status, iterations, force_residual, moment_residual, cone_slack)\n\n"
"force_problem_solve for a static CoM [m] (c_z plays no role) on a problem made by\n"
"force_problem_frames: the wrench is (0, 0, W, W (c_y - o_y), -W (c_x - o_x), 0) with\n"
"W = scale (forces.ForceDistribution's static wrench: the same float operations).";

PyObject *force_problem_static(PyObject *self, PyObject *args)
{
    PyObject *capsule, *offsets, *forces;
    double com_x, com_y, scale;
    long max_iterations;
    (void)self;
    if (!PyArg_ParseTuple(args, "OddOdOl", &capsule, &com_x, &com_y, &offsets, &scale, &forces,
                          &max_iterations))
        return NULL;
    ForceProblem *problem = force_problem_of(capsule);
    if (problem == NULL) return NULL;
    if (!(isfinite(com_x) && isfinite(com_y))) {
        PyErr_SetString(PyExc_ValueError, "com: contains NaN or inf");
        return NULL;
    }
    Py_buffer views[2];
    int got = 0;
    PyObject *result = NULL;
    if (!force_solve_views(problem, offsets, scale, forces, max_iterations, views, &got))
        goto release;
    {
        double wrench[6] = {0.0, 0.0, scale, scale * (com_y - problem->origin[1]),
                            -scale * (com_x - problem->origin[0]), 0.0};
        result = force_problem_reply(problem, wrench, views, scale, max_iterations);
    }
release:
    array_release(views, got);
    return result;
}

const char force_problem_warm_doc[] =
"force_problem_warm(problem, active) -> active faces\n\n"
"The warm start: active None reads it, as an int64 array of face rows (the last optimum's\n"
"active faces); an empty sequence clears it (the next solve starts from the equalities).";

PyObject *force_problem_warm(PyObject *self, PyObject *args)
{
    PyObject *capsule, *clear;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO", &capsule, &clear)) return NULL;
    ForceProblem *problem = force_problem_of(capsule);
    if (problem == NULL) return NULL;
    if (clear != Py_None) {
        Py_ssize_t size = PyObject_Length(clear);
        if (size != 0) {
            if (size > 0 || !PyErr_Occurred())
                PyErr_SetString(PyExc_ValueError, "active: only an empty sequence clears it");
            return NULL;
        }
        problem->warm_count = 0;
    }
    PyObject *list = PyList_New(problem->warm_count);
    if (list == NULL) return NULL;
    for (Py_ssize_t i = 0; i < problem->warm_count; ++i) {
        PyObject *value = PyLong_FromLongLong(problem->warm[i]);
        if (value == NULL) {
            Py_DECREF(list);
            return NULL;
        }
        PyList_SET_ITEM(list, i, value);
    }
    return list;
}
