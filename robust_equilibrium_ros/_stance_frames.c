/*
 * _stance_frames: a stance's checks and contact frames in C99, part of the _kernel
 * extension module (declarations in _kernel.h):
 *
 *   contact_set(points, normals, friction, mass, tangents, gravity)
 *       raw arrays -> ContactSet's checks -> its frames (contacts.ContactSet's one call)
 *   stance_check, stance_frames, stance_release
 *       the same for _stance.c's stance_polygon (raw arrays -> polygon)
 *
 * The checks are contacts.py's, in its order and with its messages naming the field; the
 * frames are its twin's (_python_frames) operations in the same order, so both give the
 * same bits. Every shape, dtype, stride and value read is checked, so no input can make
 * it read or write out of bounds. No third-party library.
 */
#include "_kernel.h"
#include "_tolerances.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static Py_ssize_t element_count(const Py_buffer *view)
{
    return view->len / 8;
}

/* |v| and a . b of 3-vectors summed as (x + z) + y: the order in which numpy's
 * einsum("ij,ij->i") summed a row of three when contacts.py normalized the frames with it
 * (two SIMD lanes: x and z in one, y in the other), so that a stance keeps the bits it
 * had; contacts.py's twin (_python_frames) spells the same order out. */
static double row_dot(const double *a, const double *b)
{
    return (a[0] * b[0] + a[2] * b[2]) + a[1] * b[1];
}

static double row_norm(const double *v)
{
    return sqrt(row_dot(v, v));
}

/* v / |v| into out; where |v|^2 overflows (components beyond ~1e154), (v / s) / |v / s|
 * with s = max |v_c| instead (the same direction: dividing by inf would give zero). */
static void unit_row(const double *v, double norm, double *out)
{
    if (norm == HUGE_VAL) {
        const double s = fmax(fmax(fabs(v[0]), fabs(v[1])), fabs(v[2]));
        double scaled[3] = {v[0] / s, v[1] / s, v[2] / s};
        norm = row_norm(scaled);
        out[0] = scaled[0] / norm;
        out[1] = scaled[1] / norm;
        out[2] = scaled[2] / norm;
        return;
    }
    out[0] = v[0] / norm;
    out[1] = v[1] / norm;
    out[2] = v[2] / norm;
}

/* A given tangent g without its part along the unit normal n, t = g - (g . n) n, into t;
 * |t| (not finite: g so large that (g . n) n or |t|^2 overflows, then t is made from
 * g / max |g_c|, the same direction). */
static double tangent_off_normal(const double *g, const double *n, double *t)
{
    double along = row_dot(g, n);
    t[0] = g[0] - along * n[0];
    t[1] = g[1] - along * n[1];
    t[2] = g[2] - along * n[2];
    double size = row_norm(t);
    if (!isfinite(size)) {
        const double s = fmax(fmax(fabs(g[0]), fabs(g[1])), fabs(g[2]));
        const double scaled[3] = {g[0] / s, g[1] / s, g[2] / s};
        along = row_dot(scaled, n);
        t[0] = scaled[0] - along * n[0];
        t[1] = scaled[1] - along * n[1];
        t[2] = scaled[2] - along * n[2];
        size = row_norm(t);
    }
    return size;
}

/* The stance's arrays, checked in ContactSet's order with its messages; 1, 0 with a
 * ValueError set, -1 to fall back. */
void stance_release(StanceInput *in)
{
    for (int i = 0; i < 4; ++i)
        if (in->held[i]) PyBuffer_Release(&in->views[i]);
}

static int check_views(StanceInput *in);

int stance_check(StanceInput *in, PyObject *points, PyObject *normals,
                 PyObject *friction, PyObject *mass, PyObject *tangents,
                 PyObject *gravity)
{
    Py_buffer *p = &in->views[0], *nv = &in->views[1], *f = &in->views[2], *t = &in->views[3];
    if (!(in->held[0] = array_float64_or_fallback(points, p))) return -1;
    if (!(in->held[1] = array_float64_or_fallback(normals, nv))) return -1;
    if (!array_plain_number(friction, &in->friction_value)
        && !(in->held[2] = array_float64_or_fallback(friction, f))) return -1;
    if (!array_plain_number(mass, &in->mass) || !array_plain_number(gravity, &in->gravity)) return -1;
    if (tangents != Py_None && !(in->held[3] = array_float64_or_fallback(tangents, t))) return -1;
    return check_views(in);
}

/* a (k, 3) float64 view of values[0:3 k] that owns nothing (PyBuffer_Release of it is a
 * no-op: no obj) */
static void table_view(Py_buffer *view, const double *values, Py_ssize_t *shape)
{
    memset(view, 0, sizeof *view);
    view->buf = (void *)values;
    view->len = 3 * shape[0] * (Py_ssize_t)sizeof(double);
    view->itemsize = sizeof(double);
    view->readonly = 1;
    view->ndim = 2;
    view->format = "d";
    view->shape = shape;
}

int stance_check_values(StanceInput *in, const double *values, Py_ssize_t k,
                        PyObject *friction, PyObject *mass, PyObject *gravity)
{
    in->shape[0] = k;
    in->shape[1] = 3;
    table_view(&in->views[0], values, in->shape);
    table_view(&in->views[1], values + 3 * k, in->shape);
    table_view(&in->views[3], values + 6 * k, in->shape);
    in->held[0] = in->held[1] = in->held[3] = 1;
    if (!array_plain_number(friction, &in->friction_value)
        && !(in->held[2] = array_float64_or_fallback(friction, &in->views[2]))) return -1;
    if (!array_plain_number(mass, &in->mass) || !array_plain_number(gravity, &in->gravity)) return -1;
    return check_views(in);
}

/* the checks of the views stance_check (or stance_check_values) holds */
static int check_views(StanceInput *in)
{
    char got[200], want[200];
    Py_buffer *p = &in->views[0], *nv = &in->views[1], *f = &in->views[2], *t = &in->views[3];
    const double *pts = p->buf;
    if (!array_all_finite(pts, element_count(p))) {
        PyErr_SetString(PyExc_ValueError, "points: contains NaN or inf");
        return 0;
    }
    if (p->ndim != 2 || p->shape[1] != 3) {
        array_shape_text(p, got, sizeof got);
        PyErr_Format(PyExc_ValueError, "points: expected shape (k, 3), got %s", got);
        return 0;
    }
    const Py_ssize_t k = in->k = p->shape[0];
    if (k == 0) {
        PyErr_SetString(PyExc_ValueError, "points: a stance needs at least one contact point");
        return 0;
    }
    for (Py_ssize_t i = 0; i < 3 * k; ++i)
        if (fabs(pts[i]) > MAX_COORDINATE) {
            PyErr_SetString(PyExc_ValueError, "points: coordinates beyond 1e+06 m from the "
                            "frame's origin; express the stance in a local frame");
            return 0;
        }
    if (!array_all_finite(nv->buf, element_count(nv))) {
        PyErr_SetString(PyExc_ValueError, "normals: contains NaN or inf");
        return 0;
    }
    if (nv->ndim != 2 || nv->shape[0] != k || nv->shape[1] != 3) {
        array_shape_text(p, want, sizeof want);
        array_shape_text(nv, got, sizeof got);
        PyErr_Format(PyExc_ValueError, "normals: expected shape %s, got %s", want, got);
        return 0;
    }
    for (Py_ssize_t i = 0; i < k; ++i) {
        const double *n = (const double *)nv->buf + 3 * i;
        if (row_norm(n) < MIN_NORMAL_NORM) {
            PyErr_Format(PyExc_ValueError, "normals: row %zd has zero length", i);
            return 0;
        }
    }
    if (in->held[2]) {
        if (!array_all_finite(f->buf, element_count(f))) {
            PyErr_SetString(PyExc_ValueError, "friction: contains NaN or inf");
            return 0;
        }
        if (f->ndim == 0) {
            in->friction_value = *(const double *)f->buf;
        } else if (f->ndim != 1 || f->shape[0] != k) {
            array_shape_text(f, got, sizeof got);
            PyErr_Format(PyExc_ValueError, "friction: expected a scalar or shape (%zd,), got %s",
                         k, got);
            return 0;
        }
    } else if (!isfinite(in->friction_value)) {
        PyErr_SetString(PyExc_ValueError, "friction: contains NaN or inf");
        return 0;
    }
    int positive = 1;
    if (in->held[2] && f->ndim == 1) {
        for (Py_ssize_t i = 0; i < k; ++i)
            if (!(((const double *)f->buf)[i] > 0.0)) positive = 0;
    } else {
        positive = in->friction_value > 0.0;
    }
    if (!positive) {
        PyErr_SetString(PyExc_ValueError, "friction: coefficients must be > 0");
        return 0;
    }
    const char *scalar_names[2] = {"mass", "gravity"};
    const double scalars[2] = {in->mass, in->gravity};
    for (int s = 0; s < 2; ++s) {
        if (!isfinite(scalars[s])) {
            PyErr_Format(PyExc_ValueError, "%s: contains NaN or inf", scalar_names[s]);
            return 0;
        }
        if (!(scalars[s] > 0.0)) {
            PyErr_SetString(PyExc_ValueError, s == 0 ? "mass: must be > 0 kg"
                            : "gravity: must be > 0 m/s^2");
            return 0;
        }
    }
    if (in->held[3]) {
        if (!array_all_finite(t->buf, element_count(t))) {
            PyErr_SetString(PyExc_ValueError, "tangents: contains NaN or inf");
            return 0;
        }
        if (t->ndim != 2 || t->shape[0] != k || t->shape[1] != 3) {
            array_shape_text(nv, want, sizeof want);
            array_shape_text(t, got, sizeof got);
            PyErr_Format(PyExc_ValueError, "tangents: expected shape %s, got %s", want, got);
            return 0;
        }
    }
    return 1;
}

/* Unit normals, tangents (given: projected on the normal's plane; else the default rule
 * of contacts.default_tangents), bitangents n x t and friction into the buffer's first
 * 13 k values; 0 with a ValueError (a tangent along its normal). */
int stance_frames(const StanceInput *in, double *out)
{
    const Py_ssize_t k = in->k;
    const double *pts = in->views[0].buf, *raw = in->views[1].buf;
    double *points = out, *normals = out + 3 * k, *tangents = out + 6 * k;
    double *bitangents = out + 9 * k, *friction = out + 12 * k;
    memcpy(points, pts, (size_t)(3 * k) * sizeof(double));
    for (Py_ssize_t i = 0; i < k; ++i) {
        const double *r = raw + 3 * i;
        double *n = normals + 3 * i, *t = tangents + 3 * i, *b = bitangents + 3 * i;
        unit_row(r, row_norm(r), n);
        if (in->held[3]) {
            const double *g = (const double *)in->views[3].buf + 3 * i;
            const double size = tangent_off_normal(g, n, t);
            if (size < MIN_TANGENT_NORM) {
                PyErr_Format(PyExc_ValueError,
                             "tangents: row %zd is zero or parallel to its normal", i);
                return 0;
            }
            t[0] /= size;
            t[1] /= size;
            t[2] /= size;
        } else {
            /* t1 = normalize(n x e_y), or normalize(n x e_x) when n is nearly along e_y */
            t[0] = n[1] * 0.0 - n[2] * 1.0;
            t[1] = n[2] * 0.0 - n[0] * 0.0;
            t[2] = n[0] * 1.0 - n[1] * 0.0;
            double size = row_norm(t);
            if (size < TANGENT_RULE_SWITCH) {
                t[0] = n[1] * 0.0 - n[2] * 0.0;
                t[1] = n[2] * 1.0 - n[0] * 0.0;
                t[2] = n[0] * 0.0 - n[1] * 1.0;
                size = row_norm(t);
            }
            t[0] /= size;
            t[1] /= size;
            t[2] /= size;
        }
        b[0] = n[1] * t[2] - n[2] * t[1];
        b[1] = n[2] * t[0] - n[0] * t[2];
        b[2] = n[0] * t[1] - n[1] * t[0];
        friction[i] = in->held[2] && in->views[2].ndim == 1
                      ? ((const double *)in->views[2].buf)[i] : in->friction_value;
    }
    return 1;
}

const char kernel_contact_set_doc[] =
"contact_set(points, normals, friction, mass, tangents, gravity)\n"
"    -> None or (frames, k, mass, gravity)\n\n"
"ContactSet's checks and normalization in one call (contacts.py; its twin there,\n"
"_python_frames, gives the same messages and bits): points (k, 3), normals (k, 3),\n"
"friction (k,) or 0-d, tangents (k, 3): float64 C-contiguous arrays (tangents may be\n"
"None); friction, mass, gravity may be Python floats or ints. None: an argument is\n"
"none of these (the caller converts it). Raises ValueError naming the field, in\n"
"ContactSet's order. frames (bytes, 13 k float64): points, unit normals, tangents\n"
"(given: their normal part removed, normalized; else the default rule), bitangents\n"
"n x t (k, 3) and friction (k,); mass [kg] and gravity [m/s^2] as floats.";

/* METH_FASTCALL (points, normals, friction, mass, tangents, gravity) */
PyObject *kernel_contact_set(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 6) {
        PyErr_Format(PyExc_TypeError, "contact_set() takes exactly 6 arguments (%zd given)",
                     nargs);
        return NULL;
    }
    StanceInput in;
    memset(&in, 0, sizeof in);
    const int checked = stance_check(&in, args[0], args[1], args[2], args[3], args[4],
                                     args[5]);
    if (checked <= 0) {
        stance_release(&in);
        if (checked < 0) Py_RETURN_NONE;
        return NULL;
    }
    PyObject *frames = PyBytes_FromStringAndSize(NULL, 13 * in.k * (Py_ssize_t)sizeof(double));
    PyObject *answer = NULL;
    if (frames != NULL && stance_frames(&in, (double *)PyBytes_AS_STRING(frames))) {
        PyObject *items[4] = {frames, PyLong_FromSsize_t(in.k), PyFloat_FromDouble(in.mass),
                              PyFloat_FromDouble(in.gravity)};
        if (items[1] && items[2] && items[3]) answer = PyTuple_New(4);
        if (answer == NULL) {
            for (int i = 1; i < 4; ++i) Py_XDECREF(items[i]);
        } else {
            Py_INCREF(frames);
            for (int i = 0; i < 4; ++i) PyTuple_SET_ITEM(answer, i, items[i]);
        }
    }
    Py_XDECREF(frames);
    stance_release(&in);
    return answer;
}

