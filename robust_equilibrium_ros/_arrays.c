/*
 * _arrays: the argument checks that every C file of the _kernel module (and the ros
 * layer's result writer) runs on the buffers it is handed, declared in _arrays.h.
 */
#include "_arrays.h"

#include <math.h>
#include <string.h>

/* leading dimensions beyond this are refused (IPR's tables, the margin LP's rows) */
#define ARRAY_MAX_ROWS 1000000

/* A C-contiguous float64 buffer: (rows, columns) when ndim is 2, (columns,) when 1. */
int kernel_get_matrix(PyObject *object, const char *name, Py_buffer *view, int ndim,
                      Py_ssize_t rows, Py_ssize_t columns, int writable)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(object, view, flags) != 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s: expected a C-contiguous%s float64 array", name,
                     writable ? " writable" : "");
        return 0;
    }
    const char *format = view->format ? view->format : "B";
    if (view->itemsize != (Py_ssize_t)sizeof(double)
        || !(strcmp(format, "d") == 0 || strcmp(format, "<d") == 0
             || strcmp(format, "=d") == 0)) {
        PyErr_Format(PyExc_ValueError, "%s: expected float64 values", name);
        PyBuffer_Release(view);
        return 0;
    }
    Py_ssize_t expected_rows = ndim == 2 ? rows : columns;
    if (view->ndim != ndim || view->shape == NULL || view->shape[0] != expected_rows
        || (ndim == 2 && view->shape[1] != columns)) {
        PyErr_Format(PyExc_ValueError, "%s: wrong shape", name);
        PyBuffer_Release(view);
        return 0;
    }
    if (view->len != expected_rows * (ndim == 2 ? columns : 1) * (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "%s: buffer size does not match its shape", name);
        PyBuffer_Release(view);
        return 0;
    }
    return 1;
}

int kernel_all_finite(const double *values, Py_ssize_t count)
{
    for (Py_ssize_t i = 0; i < count; ++i)
        if (!isfinite(values[i])) return 0;
    return 1;
}

/* What one buffer must be: item kind ('d' float64, 'q' int64, '?' bool) and shape;
 * rows < 0 accepts any leading dimension (returned in *rows_out). */
int kernel_buffer(PyObject *object, const char *name, char kind, int ndim,
                      Py_ssize_t rows, Py_ssize_t columns, int writable, Py_buffer *view,
                      Py_ssize_t *rows_out)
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
    int format_ok;
    Py_ssize_t itemsize;
    if (kind == 'd') {
        format_ok = strcmp(format, "d") == 0;
        itemsize = (Py_ssize_t)sizeof(double);
    } else if (kind == 'q') {
        format_ok = (strcmp(format, "q") == 0 || strcmp(format, "l") == 0);
        itemsize = 8;
    } else {
        format_ok = strcmp(format, "?") == 0;
        itemsize = 1;
    }
    if (!format_ok || view->itemsize != itemsize) {
        PyErr_Format(PyExc_ValueError, "%s: expected %s values", name,
                     kind == 'd' ? "float64" : (kind == 'q' ? "int64" : "bool"));
        PyBuffer_Release(view);
        return 0;
    }
    if (view->ndim != ndim || view->shape == NULL
        || (rows >= 0 && view->shape[0] != rows)
        || (ndim == 2 && view->shape[1] != columns)) {
        PyErr_Format(PyExc_ValueError, "%s: wrong shape", name);
        PyBuffer_Release(view);
        return 0;
    }
    Py_ssize_t count = view->shape[0];
    if (count > ARRAY_MAX_ROWS) {
        PyErr_Format(PyExc_ValueError, "%s: too many rows", name);
        PyBuffer_Release(view);
        return 0;
    }
    if (view->len != count * (ndim == 2 ? columns : 1) * itemsize) {
        PyErr_Format(PyExc_ValueError, "%s: buffer size does not match its shape", name);
        PyBuffer_Release(view);
        return 0;
    }
    if (rows_out) *rows_out = count;
    return 1;
}

int kernel_finite(const double *values, Py_ssize_t count, const char *name)
{
    for (Py_ssize_t i = 0; i < count; ++i)
        if (!isfinite(values[i])) {
            PyErr_Format(PyExc_ValueError, "%s: contains NaN or inf", name);
            return 0;
        }
    return 1;
}
