/*
 * _arrays.h: the argument checks shared by the C files of the _kernel module and the ros
 * layer's result writer (_arrays.c): nothing in C trusts a buffer it is handed.
 */
#ifndef ROBUST_EQUILIBRIUM_ARRAYS_H
#define ROBUST_EQUILIBRIUM_ARRAYS_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

/* a C-contiguous float64 buffer of shape (rows, columns) when ndim is 2, (columns,) when
 * 1, writable if asked; 0 with a ValueError naming it otherwise */
int kernel_get_matrix(PyObject *object, const char *name, Py_buffer *view, int ndim,
                      Py_ssize_t rows, Py_ssize_t columns, int writable);
int kernel_all_finite(const double *values, Py_ssize_t count);

/* item kind 'd' float64, 'q' int64, '?' bool; rows < 0: any; sets ValueError naming the
 * field and returns 0 */
int kernel_buffer(PyObject *object, const char *name, char kind, int ndim, Py_ssize_t rows,
                  Py_ssize_t columns, int writable, Py_buffer *view, Py_ssize_t *rows_out);
int kernel_finite(const double *values, Py_ssize_t count, const char *name);

#endif
