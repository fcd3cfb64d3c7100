/*
 * _stance_model: the objects around a stance's polygon, in C99, part of the _kernel
 * extension module (method table in _kernel.c, declarations in _kernel.h).
 *
 *   stance_objects(ContactSet, TabledPolygon, PPModel, QFModel, perf_counter)
 *                             the classes the objects are made of (methods/direct.py)
 *   stance_model(...), stance_model_framed(stance, ...), stance_model_values(...)
 *                             _stance.c's stance_polygon (of raw arrays, of a ContactSet's
 *                             frames, of the node's frame bytes), then the stance, polygon
 *                             and model objects around a polygon's answer
 *
 * The Python wrappers (kernel.py, methods/direct.py) document the inputs; _stance.c checks
 * every shape, dtype, stride and value it reads. No third-party library.
 */
#include "_kernel.h"

#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ stance_model() */
/* build_from_arrays' objects made here around stance_polygon's answer (methods/direct.py
 * registers their classes once with stance_objects): ContactSet._checked's stance,
 * SupportPolygon._tabled's polygon, PPModel._traced_around's or PolygonModel._around's
 * model, with exactly the attributes those Python constructors store (test_core_direct.py
 * compares their dicts). Made by object.__new__ and generic attribute stores, as the
 * Python constructors do, without their ~1-2 us of interpreter. */
enum { NAME_FRAMES, NAME_K, NAME_MASS, NAME_GRAVITY, NAME_TABLES, NAME_START, NAME_COUNT,
       NAME_STANCE, NAME_GENERATORS, NAME_EMAX, NAME_LINEARIZATION, NAME_POLYGON,
       NAME_COUNTERS, NAME_SECONDS, NAME_PIVOTS, NAME_TRACES, NAME_USED, NAME_TOTAL };
static const char *const model_name_text[NAME_TOTAL] = {
    "_frames", "_k", "mass", "gravity", "_tables", "_start", "_count", "stance",
    "_generators", "_emax", "linearization", "_polygon", "_counters", "_build_seconds",
    "pivots", "traces", "generators_used"};
static PyObject *model_names[NAME_TOTAL];
/* ContactSet, the tabled polygon's class, PPModel, QFModel; time.perf_counter */
static PyObject *model_types[4], *model_clock;

const char kernel_stance_objects_doc[] =
"stance_objects(ContactSet, TabledPolygon, PPModel, QFModel, perf_counter) -> None\n\n"
"The classes stance_model makes its objects of, and the clock of the models'\n"
"build_seconds (methods/direct.py calls it once, at import).";

PyObject *kernel_stance_objects(PyObject *self, PyObject *args)
{
    PyObject *types[4], *clock;
    (void)self;
    if (!PyArg_ParseTuple(args, "O!O!O!O!O", &PyType_Type, &types[0], &PyType_Type,
                          &types[1], &PyType_Type, &types[2], &PyType_Type, &types[3],
                          &clock))
        return NULL;
    if (!PyCallable_Check(clock)) {
        PyErr_SetString(PyExc_TypeError, "perf_counter: expected a callable");
        return NULL;
    }
    for (int i = 0; i < NAME_TOTAL; ++i)
        if (model_names[i] == NULL
            && (model_names[i] = PyUnicode_InternFromString(model_name_text[i])) == NULL)
            return NULL;
    for (int i = 0; i < 4; ++i) {
        Py_INCREF(types[i]);
        Py_XSETREF(model_types[i], types[i]);
    }
    Py_INCREF(clock);
    Py_XSETREF(model_clock, clock);
    Py_RETURN_NONE;
}

/* object.__new__(type) with the attributes names[i] = values[i] (stolen references,
 * NULL values allowed: then nothing is made); a new reference or NULL */
static PyObject *made_object(PyObject *type, int count, const int *names, PyObject **values)
{
    PyObject *object = NULL, *empty = PyTuple_New(0);
    int ok = empty != NULL;
    for (int i = 0; i < count; ++i) ok = ok && values[i] != NULL;
    if (ok) object = PyBaseObject_Type.tp_new((PyTypeObject *)type, empty, NULL);
    for (int i = 0; i < count && object != NULL; ++i)
        if (PyObject_GenericSetAttr(object, model_names[names[i]], values[i]) < 0)
            Py_CLEAR(object);
    for (int i = 0; i < count; ++i) Py_XDECREF(values[i]);
    Py_XDECREF(empty);
    return object;
}

/* a float's exact float (float(value) in Python), a new reference */
static PyObject *exact_float(PyObject *value)
{
    if (PyFloat_CheckExact(value)) {
        Py_INCREF(value);
        return value;
    }
    const double number = PyFloat_AsDouble(value);
    return number == -1.0 && PyErr_Occurred() ? NULL : PyFloat_FromDouble(number);
}

static PyObject *new_reference(PyObject *value)
{
    Py_INCREF(value);
    return value;
}

/* The polygon and the model around stance_polygon's polygon answer (its tuple), for
 * stance (a new reference, stolen; NULL with an error set: nothing is made) with the
 * model's generators, emax, linearization (borrowed), qf or pp; a new reference or NULL */
static PyObject *model_around(PyObject *answer, PyObject *stance, PyObject *generators,
                              PyObject *emax, PyObject *linearization, int qf,
                              double started)
{
    PyObject *buffer = PyTuple_GET_ITEM(answer, 1), *k = PyTuple_GET_ITEM(answer, 2);
    PyObject *v = PyTuple_GET_ITEM(answer, 3), *pivots = PyTuple_GET_ITEM(answer, 5);
    static const int polygon_names[3] = {NAME_TABLES, NAME_START, NAME_COUNT};
    PyObject *polygon_values[3] = {new_reference(buffer),
                                   PyLong_FromSsize_t(13 * PyLong_AsSsize_t(k)),
                                   new_reference(v)};
    PyObject *polygon = made_object(model_types[1], 3, polygon_names, polygon_values);
    PyObject *counters = qf ? NULL : PyDict_New(), *one = PyLong_FromLong(1);
    int ok = stance != NULL && polygon != NULL && one != NULL && (qf || counters != NULL);
    if (ok && !qf)
        ok = PyDict_SetItem(counters, model_names[NAME_PIVOTS], pivots) == 0
             && PyDict_SetItem(counters, model_names[NAME_TRACES], one) == 0
             && PyDict_SetItem(counters, model_names[NAME_USED], generators) == 0;
    Py_XDECREF(one);
    PyObject *model = NULL;
    if (ok) {
        PyObject *now = PyObject_CallNoArgs(model_clock);
        PyObject *seconds = NULL;
        if (now != NULL) {
            const double at = PyFloat_AsDouble(now);
            if (!(at == -1.0 && PyErr_Occurred())) seconds = PyFloat_FromDouble(at - started);
            Py_DECREF(now);
        }
        static const int names[7] = {NAME_STANCE, NAME_GENERATORS, NAME_EMAX,
                                     NAME_LINEARIZATION, NAME_POLYGON, NAME_SECONDS,
                                     NAME_COUNTERS};
        PyObject *values[7] = {new_reference(stance), new_reference(generators),
                               new_reference(emax), new_reference(linearization),
                               new_reference(polygon), seconds, counters};
        counters = NULL;                         /* stolen (or not made: qf) */
        model = made_object(model_types[qf ? 3 : 2], qf ? 6 : 7, names, values);
    }
    Py_XDECREF(counters);
    Py_XDECREF(stance);
    Py_XDECREF(polygon);
    return model;
}

/* the common checks of stance_model's extra arguments: 1, or 0 with an error */
static int model_arguments(PyObject *linearization, PyObject *started, double *at)
{
    if (model_types[0] == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "stance_model: stance_objects() was not called");
        return 0;
    }
    if (!PyUnicode_Check(linearization)) {
        PyErr_SetString(PyExc_TypeError, "linearization: expected a str");
        return 0;
    }
    *at = PyFloat_AsDouble(started);
    return !(*at == -1.0 && PyErr_Occurred());
}

static int is_polygon(PyObject *answer)
{
    return answer != NULL && PyTuple_Check(answer)
           && PyLong_AsLong(PyTuple_GET_ITEM(answer, 0)) == STANCE_POLYGON;
}

/* The stance object (frames, k, mass, gravity) and the model around stance_polygon's
 * polygon answer `answer` (its reference consumed), as the two stance_model entry points
 * make them; NULL with an error */
static PyObject *stance_and_model(PyObject *answer, PyObject *mass, PyObject *gravity,
                                  PyObject *generators, PyObject *emax, PyObject *mode,
                                  PyObject *linearization, double started)
{
    static const int stance_names[4] = {NAME_FRAMES, NAME_K, NAME_MASS, NAME_GRAVITY};
    PyObject *stance_values[4] = {new_reference(PyTuple_GET_ITEM(answer, 1)),
                                  new_reference(PyTuple_GET_ITEM(answer, 2)),
                                  exact_float(mass), exact_float(gravity)};
    PyObject *stance = made_object(model_types[0], 4, stance_names, stance_values);
    PyObject *model = model_around(answer, stance, generators, emax, linearization,
                                   PyLong_AsLong(mode) == STANCE_QF, started);
    Py_DECREF(answer);
    return model;
}

const char kernel_stance_model_doc[] =
"stance_model(points, normals, friction, mass, tangents, gravity, generators, emax,\n"
"             mode, linearization, started) -> model, or stance_polygon's answer\n\n"
"stance_polygon, and where it answers a polygon, the model around it made here\n"
"(methods/direct.py's build_from_arrays: the objects its Python would make, of the\n"
"classes given to stance_objects); any other answer (None, or the tuple of another code)\n"
"is returned as it is. linearization: the model's (a str); started: perf_counter() at\n"
"the build's start [s].";

/* METH_FASTCALL: stance_polygon's 9 arguments, linearization, started */
PyObject *kernel_stance_model(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double started;
    if (nargs != 11) {
        PyErr_Format(PyExc_TypeError, "stance_model() takes exactly 11 arguments (%zd given)",
                     nargs);
        return NULL;
    }
    if (!model_arguments(args[9], args[10], &started)) return NULL;
    PyObject *answer = kernel_stance_polygon(self, args, 9);
    if (!is_polygon(answer)) return answer;
    /* points, normals, friction, mass, tangents, gravity, generators, emax, mode */
    return stance_and_model(answer, args[3], args[5], args[6], args[7], args[8], args[9],
                            started);
}

const char kernel_stance_model_values_doc[] =
"stance_model_values(values, k, friction, mass, gravity, generators, emax, mode,\n"
"                    linearization, started) -> model, or stance_polygon's answer\n\n"
"stance_model with points, normals and tangents (k, 3) given as the first 9 k float64\n"
"of the buffer `values`, one table after the other (the node's stance reader's frames),\n"
"checked with the same messages; None also when `values` is no such buffer (too short,\n"
"not 8-byte aligned).";

/* METH_FASTCALL: values, k, friction, mass, gravity, generators, emax, mode,
 * linearization, started */
PyObject *kernel_stance_model_values(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double started;
    (void)self;
    if (nargs != 10) {
        PyErr_Format(PyExc_TypeError,
                     "stance_model_values() takes exactly 10 arguments (%zd given)", nargs);
        return NULL;
    }
    if (!model_arguments(args[8], args[9], &started)) return NULL;
    PyObject *answer = stance_polygon_values(args);
    if (!is_polygon(answer)) return answer;
    /* values, k, friction, mass, gravity, generators, emax, mode */
    return stance_and_model(answer, args[3], args[4], args[5], args[6], args[7], args[8],
                            started);
}

const char kernel_stance_model_framed_doc[] =
"stance_model_framed(stance, frames, k, weight, generators, emax, mode, linearization,\n"
"                    started) -> model, or stance_polygon_framed's answer\n\n"
"stance_polygon_framed(frames, k, weight, generators, emax, mode), and where it answers a\n"
"polygon, the model of stance (a ContactSet: its frames) around it, made here\n"
"(methods/direct.py's model_of_stance, build_model's way); any other answer is returned\n"
"as it is.";

/* METH_FASTCALL: stance, stance_polygon_framed's 6 arguments, linearization, started */
PyObject *kernel_stance_model_framed(PyObject *self, PyObject *const *args,
                                     Py_ssize_t nargs)
{
    double started;
    if (nargs != 9) {
        PyErr_Format(PyExc_TypeError,
                     "stance_model_framed() takes exactly 9 arguments (%zd given)", nargs);
        return NULL;
    }
    if (!model_arguments(args[7], args[8], &started)) return NULL;
    if (!PyObject_TypeCheck(args[0], (PyTypeObject *)model_types[0])) {
        PyErr_SetString(PyExc_TypeError, "stance: expected a ContactSet");
        return NULL;
    }
    PyObject *answer = kernel_stance_polygon_framed(self, args + 1, 6);
    if (!is_polygon(answer)) return answer;
    PyObject *model = model_around(answer, new_reference(args[0]), args[4], args[5], args[7],
                                   PyLong_AsLong(args[6]) == STANCE_QF, started);
    Py_DECREF(answer);
    return model;
}
