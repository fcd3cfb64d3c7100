/*
 * _arrays: the argument checks of every C entry point (declared in _arrays.h).
 *
 * A buffer is refused, with a ValueError that names it, when it cannot be had
 * C-contiguous (and writable, for an output), holds other items than the kind asked for,
 * has another shape, more rows than allowed, or a length that does not match its shape
 * (a buffer exporter that lies). What passes can be read (and written) at every index its
 * shape says, so no input can make a C loop read or write out of bounds.
 */
#include "_arrays.h"

#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static const char *kind_name(char kind)
{
    return kind == ARRAY_FLOAT64 ? "float64" : kind == ARRAY_INT64 ? "int64" : "bool";
}

/* the struct-module format of the view against the kind: native or little-endian
 * ('<', '=', '@' prefixes; the package is built for little-endian machines) */
static int format_matches(const Py_buffer *view, char kind)
{
    const char *format = view->format ? view->format : "B";
    if (*format == '<' || *format == '=' || *format == '@') ++format;
    if (kind == ARRAY_FLOAT64)
        return strcmp(format, "d") == 0 && view->itemsize == (Py_ssize_t)sizeof(double);
    if (kind == ARRAY_INT64)
        return (strcmp(format, "q") == 0 || strcmp(format, "l") == 0) && view->itemsize == 8;
    return strcmp(format, "?") == 0 && view->itemsize == 1;
}

static int refuse(Py_buffer *view, const char *name, const char *what)
{
    PyErr_Format(PyExc_ValueError, "%s: %s", name, what);
    PyBuffer_Release(view);
    return 0;
}

int array_view(PyObject *object, const char *name, char kind, int ndim, Py_ssize_t rows,
               Py_ssize_t columns, int flags, Py_buffer *view, Py_ssize_t *rows_out,
               Py_ssize_t *columns_out)
{
    const int writable = (flags & ARRAY_WRITABLE) != 0;
    int request = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(object, view, request) != 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s: expected a C-contiguous%s %s array", name,
                     writable ? " writable" : "", kind_name(kind));
        return 0;
    }
    if (!format_matches(view, kind)) {
        PyErr_Format(PyExc_ValueError, "%s: expected %s values", name, kind_name(kind));
        PyBuffer_Release(view);
        return 0;
    }
    if (view->ndim != ndim || view->shape == NULL) return refuse(view, name, "wrong shape");
    const Py_ssize_t found_rows = view->shape[0];
    const Py_ssize_t found_columns = ndim == 2 ? view->shape[1] : 1;
    if ((rows != ARRAY_ANY && found_rows != rows)
        || (ndim == 2 && columns != ARRAY_ANY && found_columns != columns)
        || found_rows < 0 || found_columns < 0)
        return refuse(view, name, "wrong shape");
    if ((flags & ARRAY_LIMITED) && found_rows > ARRAY_MAX_ROWS)
        return refuse(view, name, "too many rows");
    /* the length the shape says, without overflow: a lying exporter is refused */
    if (found_columns > 0 && found_rows > PY_SSIZE_T_MAX / found_columns / view->itemsize)
        return refuse(view, name, "buffer size does not match its shape");
    if (view->len != found_rows * found_columns * view->itemsize)
        return refuse(view, name, "buffer size does not match its shape");
    if (rows_out) *rows_out = found_rows;
    if (columns_out) *columns_out = found_columns;
    return 1;
}

int array_float64_or_fallback(PyObject *object, Py_buffer *view)
{
    if (PyObject_GetBuffer(object, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0) {
        PyErr_Clear();
        return 0;
    }
    int ok = format_matches(view, ARRAY_FLOAT64) && view->ndim <= 8
             && (view->ndim == 0 || view->shape != NULL);
    Py_ssize_t count = 1;       /* the shape's element count must be the buffer's */
    for (int i = 0; ok && i < view->ndim; ++i) {
        if (view->shape[i] < 0 || (view->shape[i] > 0 && count > PY_SSIZE_T_MAX / 8
                                   / view->shape[i]))
            ok = 0;
        else
            count *= view->shape[i];
    }
    if (!ok || view->len != count * 8) {
        PyBuffer_Release(view);
        return 0;
    }
    return 1;
}

/* A double is NaN or inf exactly when its exponent bits are all ones: tested on the bits
 * with integer operations, a block at a time without a branch per value (the loop
 * vectorizes; isfinite's branch per value cost ~1 ns each, 6 n of them per trace). */
#define FINITE_BLOCK 64
int array_all_finite(const double *values, Py_ssize_t count)
{
    const uint64_t exponent = UINT64_C(0x7ff0000000000000);
    for (Py_ssize_t start = 0; start < count; start += FINITE_BLOCK) {
        const Py_ssize_t end = start + FINITE_BLOCK < count ? start + FINITE_BLOCK : count;
        uint64_t bad = 0;
        for (Py_ssize_t i = start; i < end; ++i) {
            uint64_t bits;
            memcpy(&bits, values + i, sizeof bits);
            /* x = the exponent bits xor all ones: 0 for NaN and inf, else within bits
             * 52..62, so x - 1 has bit 63 set exactly when x = 0 */
            bad |= ((bits & exponent) ^ exponent) - 1;
        }
        if (bad >> 63) return 0;
    }
    return 1;
}

int array_finite(const double *values, Py_ssize_t count, const char *name)
{
    if (array_all_finite(values, count)) return 1;
    PyErr_Format(PyExc_ValueError, "%s: contains NaN or inf", name);
    return 0;
}

void array_release(Py_buffer *views, int count)
{
    for (int i = 0; i < count; ++i) PyBuffer_Release(&views[i]);
}

/* numpy's repr of a shape: (), (4,), (2, 3), ... */
void array_shape_text(const Py_buffer *view, char *out, size_t size)
{
    size_t used = (size_t)snprintf(out, size, "(");
    for (int i = 0; i < view->ndim && used < size; ++i)
        used += (size_t)snprintf(out + used, size - used, i ? ", %zd" : "%zd", view->shape[i]);
    if (view->ndim == 1 && used < size) used += (size_t)snprintf(out + used, size - used, ",");
    if (used < size) snprintf(out + used, size - used, ")");
}

/* A Python float or int as a double: 1, or 0 to fall back (numpy scalars, bools, huge
 * ints...); the value may be NaN or inf (the caller refuses it by name). */
int array_plain_number(PyObject *object, double *value)
{
    if (PyFloat_Check(object)) {
        *value = PyFloat_AsDouble(object);
        return 1;
    }
    if (PyLong_CheckExact(object)) {
        *value = PyLong_AsDouble(object);
        if (*value == -1.0 && PyErr_Occurred()) {
            PyErr_Clear();
            return 0;
        }
        return 1;
    }
    return 0;
}

/* An int argument as PyArg_ParseTuple's "i" converts it; 0 with an exception set. */
int array_int_argument(PyObject *object, int *value)
{
    const long wide = PyLong_AsLong(object);
    if (wide == -1 && PyErr_Occurred()) return 0;
    if (wide > INT_MAX || wide < INT_MIN) {
        PyErr_SetString(PyExc_OverflowError, wide > INT_MAX
                        ? "signed integer is greater than maximum"
                        : "signed integer is less than minimum");
        return 0;
    }
    *value = (int)wide;
    return 1;
}
