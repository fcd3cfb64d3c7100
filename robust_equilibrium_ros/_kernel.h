/*
 * _kernel.h: the functions of _ipr_kernel.c that the _kernel module's method table lists.
 *
 * IPR's hot pieces (Section III of Del Prete, Tonneau, Mansard, ICRA 2016): the warm dual
 * simplex of LP (9), the clip of Y_out by one half-plane, the chord rule of Y_in and the
 * test of CoMs against the tight bounds of Y_out. Documented in _ipr_kernel.c; validated
 * inputs and twins in robust_equilibrium_ros/kernel.py.
 */
#ifndef ROBUST_EQUILIBRIUM_KERNEL_H
#define ROBUST_EQUILIBRIUM_KERNEL_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

PyObject *ipr_dual_simplex(PyObject *self, PyObject *args);
PyObject *ipr_clip_outer(PyObject *self, PyObject *args);
PyObject *ipr_chord_region(PyObject *self, PyObject *args);
PyObject *ipr_beyond_bounds(PyObject *self, PyObject *args);
PyObject *ipr_settle(PyObject *self, PyObject *args);

extern const char ipr_dual_simplex_doc[];
extern const char ipr_clip_outer_doc[];
extern const char ipr_chord_region_doc[];
extern const char ipr_beyond_bounds_doc[];
extern const char ipr_settle_doc[];

/* argument checks shared by the kernels (_ipr_kernel.c): item kind 'd' float64, 'q'
 * int64, '?' bool; rows < 0: any; sets ValueError naming the field and returns 0 */
int kernel_buffer(PyObject *object, const char *name, char kind, int ndim, Py_ssize_t rows,
                  Py_ssize_t columns, int writable, Py_buffer *view, Py_ssize_t *rows_out);
int kernel_finite(const double *values, Py_ssize_t count, const char *name);

/* the force-margin LP of many CoMs, warm-started (_margin_kernel.c) */
PyObject *margin_simplex(PyObject *self, PyObject *args);
extern const char margin_simplex_doc[];

#endif
