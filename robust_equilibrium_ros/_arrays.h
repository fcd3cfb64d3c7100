/*
 * _arrays.h: the one argument check that every C file of the _kernel module and the ros
 * layer's result writer runs on the buffers it is handed (_arrays.c): nothing in C
 * trusts its input.
 */
#ifndef ROBUST_EQUILIBRIUM_ARRAYS_H
#define ROBUST_EQUILIBRIUM_ARRAYS_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

/* item kinds */
#define ARRAY_FLOAT64 'd'
#define ARRAY_INT64 'q'
#define ARRAY_BOOL '?'
/* a dimension of any size, read back by the caller */
#define ARRAY_ANY ((Py_ssize_t)-1)
/* flags: the buffer is written; at most ARRAY_MAX_ROWS rows (IPR's and the margin LP's
 * tables: their loops are quadratic in it at worst) */
#define ARRAY_WRITABLE 1
#define ARRAY_LIMITED 2
#define ARRAY_MAX_ROWS 1000000

/* `object` as a C-contiguous buffer of `kind` items of shape (rows,) when ndim is 1 or
 * (rows, columns) when 2; ARRAY_ANY accepts any size there and writes what it found to
 * *rows_out / *columns_out (either may be NULL). 1 with the view held (the caller
 * releases it), or 0 with a ValueError naming the array and the view released. */
int array_view(PyObject *object, const char *name, char kind, int ndim, Py_ssize_t rows,
               Py_ssize_t columns, int flags, Py_buffer *view, Py_ssize_t *rows_out,
               Py_ssize_t *columns_out);

/* `object` as a C-contiguous float64 buffer of any shape (at most 8 dimensions): 1 with
 * the view held, or 0 with no error set (the caller falls back to a Python path that
 * converts the value and names what is wrong). */
int array_float64_or_fallback(PyObject *object, Py_buffer *view);

/* PyBuffer_Release of views[0..count-1] */
void array_release(Py_buffer *views, int count);

/* 1 when every value is finite; array_finite also sets "<name>: contains NaN or inf" */
int array_all_finite(const double *values, Py_ssize_t count);
int array_finite(const double *values, Py_ssize_t count, const char *name);

/* numpy's repr of a buffer's shape ((), (4,), (2, 3), ...) into out */
void array_shape_text(const Py_buffer *view, char *out, size_t size);

/* A Python float or int as a double: 1, or 0 for anything else (numpy scalars, bools, ints
 * beyond a double; the caller falls back to Python); the value may be NaN or inf. */
int array_plain_number(PyObject *object, double *value);

/* An int argument as PyArg_ParseTuple's "i" converts it: 1, or 0 with an exception set. */
int array_int_argument(PyObject *object, int *value);

#endif
