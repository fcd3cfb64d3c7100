/*
 * _force_check.c: contact_forces' re-check and the pyramids' faces (part of the _kernel
 * extension; method table in _kernel.c, wrappers kernel.ForceQP.check and
 * kernel.face_normals; force_residuals and pyramid_faces are also the C-owned problem's,
 * _force_problem.c). The QP itself is _force_qp.c; force_check reads the force problem's
 * arrays through force_problem_views (_kernel.h).
 */
#include "_kernel.h"
#include "_tolerances.h"
#include "_gil.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ the re-check */

/* |sum f - w_F|_inf, |sum a_i x f_i - w_M|_inf, min_ij n_ij . (f_i - l_i) into out[0..2]
 * (a NaN anywhere wins: a failed check) */
void force_residuals(const double *arms, const double *faces, Py_ssize_t k, Py_ssize_t m,
                     const double *wrench, const double *offsets, const double *forces,
                     double out[3])
{
    double produced[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double slack = INFINITY;
    for (Py_ssize_t i = 0; i < k; ++i) {
        const double *a = arms + 3 * i, *f = forces + 3 * i, *l = offsets + 3 * i;
        produced[0] += f[0];
        produced[1] += f[1];
        produced[2] += f[2];
        produced[3] += a[1] * f[2] - a[2] * f[1];
        produced[4] += a[2] * f[0] - a[0] * f[2];
        produced[5] += a[0] * f[1] - a[1] * f[0];
        double e[3] = {f[0] - l[0], f[1] - l[1], f[2] - l[2]};
        for (Py_ssize_t j = 0; j < m; ++j) {
            const double *normal = faces + 3 * (i * m + j);
            double s = normal[0] * e[0] + normal[1] * e[1] + normal[2] * e[2];
            if (!(s >= slack)) slack = s;          /* a NaN wins */
        }
    }
    double residual[2] = {0.0, 0.0};
    for (int c = 0; c < 6; ++c) {
        double error = fabs(produced[c] - wrench[c]);
        if (!(error <= residual[c / 3])) residual[c / 3] = error;
    }
    out[0] = residual[0];
    out[1] = residual[1];
    out[2] = slack;
}

const char force_check_doc[] =
"force_check(arms, faces, wrench, offsets, forces) -> (force_residual, moment_residual,\n"
"                                                     cone_slack)\n\n"
"How well forces (k, 3) [N] satisfy the problem of force_qp, in physical units and\n"
"independently of the solver: |sum f - w_F|_inf [N], |sum a_i x f_i - w_M|_inf [N m],\n"
"min_ij n_ij . (f_i - l_i) [N]. Arguments as in force_qp; a NaN in forces gives NaN\n"
"residuals (a check that fails), not an error.";

PyObject *force_check(PyObject *self, PyObject *args)
{
    PyObject *objects[5];
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOO", &objects[0], &objects[1], &objects[2], &objects[3],
                          &objects[4]))
        return NULL;
    Py_buffer views[5];
    int got = 0;
    Py_ssize_t k = 0, rows = 0;
    PyObject *result = NULL;
    if (!force_problem_views(objects, views, &got, &k, &rows)) goto release;
    if (!array_view(objects[4], "forces", ARRAY_FLOAT64, 2, k, 3, ARRAY_LIMITED,
                    &views[4], NULL, NULL)) goto release;
    got = 5;
    {
        const double *arms = views[0].buf, *faces = views[1].buf, *wrench = views[2].buf;
        const double *offsets = views[3].buf, *forces = views[4].buf;
        if (!force_problem_finite(views, k, rows)) goto release;
        double out[3];
        force_residuals(arms, faces, k, rows / k, wrench, offsets, forces, out);
        result = Py_BuildValue("ddd", out[0], out[1], out[2]);
    }
release:
    for (int i = 0; i < got; ++i) PyBuffer_Release(&views[i]);
    return result;
}

/* ------------------------------------------------------------------ the pyramids' faces */

/* The inward unit face normals of the m-sided pyramids from the contact frames n, t1, t2
 * (k, 3) (orthonormal) and mu' (k,) > 0, into faces (k m, 3); 0 when out of memory.
 * Generator j is n + mu' (cos phi_j t1 + sin phi_j t2) over its norm, phi_j = pi/4 +
 * 2 pi j / m (cones.cone_generators), so the face between generators j and j + 1 has the
 * inward unit normal
 *     (mu' cos(pi/m) n - (cos phi t1 + sin phi t2)) / sqrt(1 + mu'^2 cos^2(pi/m)),
 * phi = phi_j + pi / m (force_faces' faces of those generators, to rounding). */
int pyramid_faces(const double *n, const double *t1, const double *t2, const double *mu,
                  Py_ssize_t k, Py_ssize_t m, double *faces)
{
    double *angles = malloc(2 * (size_t)m * sizeof(double));
    if (!angles) return 0;
    const double pi = M_PI_VALUE;
    for (Py_ssize_t j = 0; j < m; ++j) {
        double phi = GENERATOR_PHASE + 2 * pi * (double)j / (double)m + pi / (double)m;
        angles[2 * j] = cos(phi);
        angles[2 * j + 1] = sin(phi);
    }
    double half = cos(pi / (double)m);
    for (Py_ssize_t i = 0; i < k; ++i) {
        double axial = mu[i] * half, scale = 1.0 / sqrt(1.0 + axial * axial);
        const double *ni = n + 3 * i, *a = t1 + 3 * i, *b = t2 + 3 * i;
        for (Py_ssize_t j = 0; j < m; ++j) {
            double c = angles[2 * j], s = angles[2 * j + 1];
            double *face = faces + 3 * (i * m + j);
            for (int t = 0; t < 3; ++t)
                face[t] = (axial * ni[t] - (c * a[t] + s * b[t])) * scale;
        }
    }
    free(angles);
    return 1;
}

const char force_faces_doc[] =
"force_faces(generators, m, faces)\n\n"
"The inward unit face normals of each linearized cone (forces.face_normals, its numpy\n"
"twin): generators (k m, 3) float64, point i's m unit generators counter-clockwise about\n"
"its normal in rows i m .. i m + m - 1; faces (k m, 3) float64 receives\n"
"g_j x g_{j+1} / |g_j x g_{j+1}| (j + 1 modulo m). A face of zero length (two equal\n"
"generators) is a ValueError.";

PyObject *force_faces(PyObject *self, PyObject *args)
{
    PyObject *objects[2];
    Py_ssize_t m;
    (void)self;
    if (!PyArg_ParseTuple(args, "OnO", &objects[0], &m, &objects[1])) return NULL;
    Py_buffer views[2];
    Py_ssize_t rows = 0;
    PyObject *result = NULL;
    int got = 0;
    if (!array_view(objects[0], "generators", ARRAY_FLOAT64, 2, ARRAY_ANY, 3, ARRAY_LIMITED,
                    &views[0], &rows, NULL)) return NULL;
    got = 1;
    if (m < 3 || rows < m || rows % m != 0) {
        PyErr_SetString(PyExc_ValueError, "m: need m >= 3 dividing len(generators)");
        goto release;
    }
    if (!array_view(objects[1], "faces", ARRAY_FLOAT64, 2, rows, 3, ARRAY_LIMITED | ARRAY_WRITABLE,
                    &views[1], NULL, NULL)) goto release;
    got = 2;
    {
        const double *g = views[0].buf;
        double *faces = views[1].buf;
        if (!array_finite(g, 3 * rows, "generators")) goto release;
        for (Py_ssize_t row = 0; row < rows; ++row) {
            Py_ssize_t next = (row + 1) % m == 0 ? row + 1 - m : row + 1;
            const double *a = g + 3 * row, *b = g + 3 * next;
            double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                           a[0] * b[1] - a[1] * b[0]};
            double norm = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
            if (!(norm > 0.0)) {
                PyErr_SetString(PyExc_ValueError, "generators: two consecutive generators "
                                "are parallel (a face of zero length)");
                goto release;
            }
            for (int t = 0; t < 3; ++t) faces[3 * row + t] = c[t] / norm;
        }
        Py_INCREF(Py_None);
        result = Py_None;
    }
release:
    for (int i = 0; i < got; ++i) PyBuffer_Release(&views[i]);
    return result;
}
