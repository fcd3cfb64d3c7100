/*
 * _kernel: the exact support polygon's C99 kernels, and the module's method table.
 *
 *   trace(M, L, b, dx, dy, max_pivots)   the tracer's entry (the tracer is _tracer.c)
 *
 * and the module's constants (the enums, limits and shared tolerances). The other entry
 * points live in the file of their job (the list in _kernel.h).
 * The Python wrapper (robust_equilibrium_ros/kernel.py) validates and documents the
 * inputs; this file still checks every shape, dtype, stride and value it reads, so no
 * input can make it read or write out of bounds. No third-party library.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "_kernel.h"
#include "_tolerances.h"
#include "_distances.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ trace() */

static const char kernel_trace_doc[] =
"trace(M, L, b, dx, dy, max_pivots) -> (status, vertices, ray, pivots, passes)\n\n"
"Boundary of { L beta : M beta = b, beta >= 0 }, traced counter-clockwise from the\n"
"vertex that maximizes (dx, dy) . L beta. M: (p, n) float64, 1 <= p <= 6; L: (2, n);\n"
"b: (p,). status: 0 closed, 1 open (ends in ray), 2 unbounded at the start direction\n"
"(ray only), 3 empty, <0 numerical failure (-1 pivot limit, -2 singular basis, -3\n"
"lost feasibility). vertices: bytes of (v, 2) float64; ray: (x, y); pivots: simplex\n"
"pivots (phase 1 included); passes: pricing passes over the columns.";

/* The ray (0.0, 0.0) of every closed trace, made once (a tuple is immutable): three
 * objects fewer per call. NULL until the first such answer. */
static PyObject *no_ray = NULL;

/* (status, vertices bytes, (ray x, ray y), pivots, passes), or NULL */
static PyObject *trace_answer(const TraceResult *out, Py_ssize_t count)
{
    PyObject *items[5] = {PyLong_FromLong(out->status), NULL, NULL, PyLong_FromLong(out->pivots),
                          PyLong_FromLong(out->passes)};
    items[1] = PyBytes_FromStringAndSize((const char *)out->vertices,
                                         count * 2 * (Py_ssize_t)sizeof(double));
    const double zero[2] = {0.0, 0.0};
    const int positive_zero = memcmp(out->ray, zero, sizeof zero) == 0;   /* not -0.0 */
    if (positive_zero) {
        if (no_ray == NULL) no_ray = Py_BuildValue("(dd)", 0.0, 0.0);
        Py_XINCREF(no_ray);
        items[2] = no_ray;         /* NULL (its error set) when it could not be made */
    } else if ((items[2] = PyTuple_New(2)) != NULL) {
        PyObject *x = PyFloat_FromDouble(out->ray[0]), *y = PyFloat_FromDouble(out->ray[1]);
        if (x == NULL || y == NULL) {
            Py_XDECREF(x);
            Py_XDECREF(y);
            Py_CLEAR(items[2]);
        } else {
            PyTuple_SET_ITEM(items[2], 0, x);
            PyTuple_SET_ITEM(items[2], 1, y);
        }
    }
    PyObject *answer = NULL;
    if (items[0] && items[1] && items[2] && items[3] && items[4]) answer = PyTuple_New(5);
    if (answer == NULL) {
        for (int i = 0; i < 5; ++i) Py_XDECREF(items[i]);
        return NULL;
    }
    for (int i = 0; i < 5; ++i) PyTuple_SET_ITEM(answer, i, items[i]);
    return answer;
}

/* METH_FASTCALL with the conversions PyArg_ParseTuple's "OOOddl" makes (the per-call
 * cost counts on a trace of a few microseconds) */
static PyObject *kernel_trace(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 6) {
        PyErr_Format(PyExc_TypeError, "trace() takes exactly 6 arguments (%zd given)", nargs);
        return NULL;
    }
    PyObject *m_object = args[0], *l_object = args[1], *b_object = args[2];
    const double dx = PyFloat_AsDouble(args[3]);
    if (dx == -1.0 && PyErr_Occurred()) return NULL;
    const double dy = PyFloat_AsDouble(args[4]);
    if (dy == -1.0 && PyErr_Occurred()) return NULL;
    const long max_pivots = PyLong_AsLong(args[5]);
    if (max_pivots == -1 && PyErr_Occurred()) return NULL;
    /* hypot(x, +-0) is |x| (C99 F.9.4.3): no call for an axis direction */
    const double norm = dy == 0.0 ? fabs(dx) : dx == 0.0 ? fabs(dy) : hypot(dx, dy);
    if (!(isfinite(dx) && isfinite(dy)) || norm < MIN_DIRECTION_NORM) {
        PyErr_SetString(PyExc_ValueError, "direction: must be finite and non-zero");
        return NULL;
    }
    if (max_pivots < 1 || max_pivots > TRACE_MAX_PIVOTS) {
        PyErr_SetString(PyExc_ValueError, "max_pivots: expected 1..10000000");
        return NULL;
    }
    Py_buffer m_view, l_view, b_view;
    Py_ssize_t p = 0, n = 0;
    if (!array_view(m_object, "M", ARRAY_FLOAT64, 2, ARRAY_ANY, ARRAY_ANY, 0, &m_view, &p, &n))
        return NULL;
    if (p < 1 || p > TRACE_MAX_ROWS || n < 1 || n > TRACE_MAX_COLUMNS) {
        PyBuffer_Release(&m_view);
        PyErr_Format(PyExc_ValueError, "M: shape (%zd, %zd) outside (1..%d, 1..%d)", p, n,
                     TRACE_MAX_ROWS, TRACE_MAX_COLUMNS);
        return NULL;
    }
    if (!array_view(l_object, "L", ARRAY_FLOAT64, 2, 2, n, 0, &l_view, NULL, NULL)) {
        PyBuffer_Release(&m_view);
        return NULL;
    }
    if (!array_view(b_object, "b", ARRAY_FLOAT64, 1, p, 0, 0, &b_view, NULL, NULL)) {
        PyBuffer_Release(&m_view);
        PyBuffer_Release(&l_view);
        return NULL;
    }
    const double *M = (const double *)m_view.buf, *L = (const double *)l_view.buf;
    const double *b = (const double *)b_view.buf;
    PyObject *result = NULL;
    if (!array_finite(M, p * n, "M") || !array_finite(L, 2 * n, "L")
        || !array_finite(b, p, "b"))
        goto release;
    {
        TraceResult out;
        /* the views stay held while the GIL is released */
        int ran = tracer_run_released(M, L, b, (int)p, n, dx, dy, max_pivots, &out);
        if (!ran) {
            PyErr_NoMemory();
            goto release;
        }
        Py_ssize_t count = out.status >= 0 && out.status != TRACE_EMPTY ? out.count : 0;
        result = trace_answer(&out, count);
        free(out.vertices);
    }
release:
    PyBuffer_Release(&m_view);
    PyBuffer_Release(&l_view);
    PyBuffer_Release(&b_view);
    return result;
}

static PyMethodDef kernel_methods[] = {
    {"trace", (PyCFunction)(void (*)(void))kernel_trace, METH_FASTCALL,
     kernel_trace_doc},   /* _tracer.c */
    {"signed_distance", kernel_signed_distance, METH_VARARGS, kernel_signed_distance_doc},
    /* a stance's set-up: _stance.c */
    {"support_system", kernel_support_system, METH_VARARGS, kernel_support_system_doc},
    {"stance_polygon", (PyCFunction)(void (*)(void))kernel_stance_polygon, METH_FASTCALL,
     kernel_stance_polygon_doc},
    {"stance_polygon_framed", (PyCFunction)(void (*)(void))kernel_stance_polygon_framed,
     METH_FASTCALL, kernel_stance_polygon_framed_doc},
    {"contact_set", (PyCFunction)(void (*)(void))kernel_contact_set, METH_FASTCALL,
     kernel_contact_set_doc},
    {"stance_objects", kernel_stance_objects, METH_VARARGS, kernel_stance_objects_doc},
    {"stance_model", (PyCFunction)(void (*)(void))kernel_stance_model, METH_FASTCALL,
     kernel_stance_model_doc},
    {"stance_model_framed", (PyCFunction)(void (*)(void))kernel_stance_model_framed,
     METH_FASTCALL, kernel_stance_model_framed_doc},
    {"stance_model_values", (PyCFunction)(void (*)(void))kernel_stance_model_values,
     METH_FASTCALL, kernel_stance_model_values_doc},
    {"dual_simplex", ipr_dual_simplex, METH_VARARGS, ipr_dual_simplex_doc},  /* LP (9) */
    /* IPR's bookkeeping: _ipr_kernel.c */
    {"clip_outer", ipr_clip_outer, METH_VARARGS, ipr_clip_outer_doc},
    {"chord_region", ipr_chord_region, METH_VARARGS, ipr_chord_region_doc},
    {"beyond_bounds", ipr_beyond_bounds, METH_VARARGS, ipr_beyond_bounds_doc},
    {"settle", ipr_settle, METH_VARARGS, ipr_settle_doc},
    /* force_margin's LP: _margin_kernel.c */
    {"margin_state", margin_state, METH_VARARGS, margin_state_doc},
    {"margin_state_basis", margin_state_basis, METH_VARARGS, margin_state_basis_doc},
    {"margin_state_wrenches", margin_state_wrenches, METH_VARARGS, margin_state_wrenches_doc},
    {"margin_state_coms", margin_state_coms, METH_VARARGS, margin_state_coms_doc},
    {"pair_margins", dynamic_pair_margins, METH_VARARGS, dynamic_pair_margins_doc},
    {"pair_keys", dynamic_pair_keys, METH_VARARGS, dynamic_pair_keys_doc},
    /* one acceleration's region, a batch's one acceleration: _dynamic_region.c */
    {"dynamic_region", dynamic_region, METH_VARARGS, dynamic_region_doc},
    {"batch_acceleration", dynamic_batch_acceleration, METH_VARARGS,
     dynamic_batch_acceleration_doc},
    /* contact_forces' QP, owned by C: _force_problem.c */
    {"force_problem", force_problem, METH_VARARGS, force_problem_doc},
    {"force_problem_frames", force_problem_frames, METH_VARARGS, force_problem_frames_doc},
    {"force_problem_arrays", force_problem_arrays, METH_VARARGS, force_problem_arrays_doc},
    {"force_problem_solve", force_problem_solve, METH_VARARGS, force_problem_solve_doc},
    {"force_problem_static", force_problem_static, METH_VARARGS, force_problem_static_doc},
    {"force_problem_warm", force_problem_warm, METH_VARARGS, force_problem_warm_doc},
    {"force_check", force_check, METH_VARARGS, force_check_doc},
    {"force_faces", force_faces, METH_VARARGS, force_faces_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef kernel_module = {
    PyModuleDef_HEAD_INIT, "_kernel",
    "C kernels of the exact support polygon (see robust_equilibrium_ros/kernel.py).", -1,
    kernel_methods, NULL, NULL, NULL, NULL,
};

/* The enums, limits and tolerances that Python shares, as module constants: kernel.py
 * builds its enums from them and the Python checks read their bounds there, so no number
 * is written down twice. */
#define INT_CONSTANT(name) {#name, name}
static const struct { const char *name; long value; } int_constants[] = {
    INT_CONSTANT(TRACE_CLOSED), INT_CONSTANT(TRACE_OPEN), INT_CONSTANT(TRACE_RAY_AT_START),
    INT_CONSTANT(TRACE_EMPTY), INT_CONSTANT(TRACE_PIVOT_LIMIT), INT_CONSTANT(TRACE_SINGULAR),
    INT_CONSTANT(TRACE_LOST_FEASIBILITY), INT_CONSTANT(TRACE_MAX_ROWS),
    INT_CONSTANT(TRACE_MAX_COLUMNS), INT_CONSTANT(TRACE_MAX_PIVOTS),
    INT_CONSTANT(REGION_POLYGON), INT_CONSTANT(REGION_EMPTY), INT_CONSTANT(REGION_WHOLE_PLANE),
    INT_CONSTANT(STANCE_POLYGON), INT_CONSTANT(STANCE_EMPTY), INT_CONSTANT(STANCE_CHAIN),
    INT_CONSTANT(STANCE_TRACE), INT_CONSTANT(STANCE_NOT_FLAT), INT_CONSTANT(STANCE_PP_INNER),
    INT_CONSTANT(STANCE_PP_OUTER), INT_CONSTANT(STANCE_QF), INT_CONSTANT(STANCE_MAX_POINTS),
    INT_CONSTANT(STANCE_MAX_GENERATORS), INT_CONSTANT(STANCE_MAX_COLUMNS),
    INT_CONSTANT(PIVOTS_PER_COLUMN),
    INT_CONSTANT(SIMPLEX_OPTIMAL), INT_CONSTANT(SIMPLEX_INFEASIBLE),
    INT_CONSTANT(SIMPLEX_GAVE_UP), INT_CONSTANT(SIMPLEX_MAX_VARIABLES),
    INT_CONSTANT(SIMPLEX_MAX_PIVOTS),
    INT_CONSTANT(CLIP_ALONG), INT_CONSTANT(CLIP_TOUCH), INT_CONSTANT(CLIP_ALL_OUTSIDE),
    INT_CONSTANT(CLIP_CUT), INT_CONSTANT(EDGE_REAL), INT_CONSTANT(EDGE_TOUCHED),
    INT_CONSTANT(EDGE_BOX),
    INT_CONSTANT(MARGIN_OPTIMAL), INT_CONSTANT(MARGIN_UNBOUNDED_BELOW),
    INT_CONSTANT(MARGIN_GAVE_UP), INT_CONSTANT(MARGIN_NOT_FINITE),
    INT_CONSTANT(MARGIN_MAX_PIVOTS),
    INT_CONSTANT(FORCE_QP_OPTIMAL), INT_CONSTANT(FORCE_QP_INFEASIBLE),
    INT_CONSTANT(FORCE_QP_GAVE_UP), INT_CONSTANT(FORCE_QP_MAX_POINTS),
    INT_CONSTANT(FORCE_QP_MAX_ITERATIONS),
    INT_CONSTANT(ARRAY_MAX_ROWS), INT_CONSTANT(PAIR_LIBRARY_WORDS),
};
#define FLOAT_CONSTANT(name) {#name, (double)(name)}
static const struct { const char *name; double value; } float_constants[] = {
    FLOAT_CONSTANT(GENERATOR_PHASE), FLOAT_CONSTANT(MAX_COORDINATE),
    FLOAT_CONSTANT(MAX_EMAX_PER_WEIGHT), FLOAT_CONSTANT(ORIGIN_GRID),
    FLOAT_CONSTANT(MAX_VERTEX_DISTANCE), FLOAT_CONSTANT(MIN_EDGE_LENGTH),
    FLOAT_CONSTANT(MIN_TURN), FLOAT_CONSTANT(STRAIGHT_TURN), FLOAT_CONSTANT(MIN_NORMAL_NORM),
    FLOAT_CONSTANT(MIN_TANGENT_NORM), FLOAT_CONSTANT(TANGENT_RULE_SWITCH),
    FLOAT_CONSTANT(QUASI_FLAT_SLACK),
};

static int add_constants(PyObject *module)
{
    for (size_t i = 0; i < sizeof int_constants / sizeof int_constants[0]; ++i)
        if (PyModule_AddIntConstant(module, int_constants[i].name, int_constants[i].value) < 0)
            return 0;
    for (size_t i = 0; i < sizeof float_constants / sizeof float_constants[0]; ++i) {
        PyObject *value = PyFloat_FromDouble(float_constants[i].value);
        if (value == NULL || PyModule_AddObject(module, float_constants[i].name, value) < 0) {
            Py_XDECREF(value);
            return 0;
        }
    }
    return 1;
}

PyMODINIT_FUNC PyInit__kernel(void)
{
    PyObject *module = PyModule_Create(&kernel_module);
    if (module != NULL && !add_constants(module)) Py_CLEAR(module);
    return module;
}
