/*
 * _kernel.h: what the _kernel module's C files share: the tracer (_tracer.c), IPR's
 * functions (_ipr_kernel.c) that the method table in _kernel.c lists, and _kernel.c's
 * argument checks.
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

/* Column loops (the tracer's pricing, the distances' rows) compiled twice on x86-64 with
 * GCC, for AVX2 and the baseline, the CPU picking one at load time: the same IEEE
 * operations element by element (C99 does not contract a * b + c into an FMA), so the
 * same answers, on twice as many values per instruction. Elsewhere the portable loop. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) \
    && !defined(KERNEL_NO_CLONES)
#define KERNEL_COLUMN_LOOP __attribute__((target_clones("avx2", "default")))
#else
#define KERNEL_COLUMN_LOOP
#endif

/* _kernel.c: a C-contiguous float64 buffer of shape (rows, columns) when ndim is 2,
 * (columns,) when 1, writable if asked; 0 with a ValueError naming it otherwise */
int kernel_get_matrix(PyObject *object, const char *name, Py_buffer *view, int ndim,
                      Py_ssize_t rows, Py_ssize_t columns, int writable);
int kernel_all_finite(const double *values, Py_ssize_t count);

/* _tracer.c: the boundary of { L beta : M beta = b, beta >= 0 } */
enum {
    TRACE_CLOSED = 0,        /* bounded: the chain is the whole boundary */
    TRACE_OPEN = 1,          /* the chain ends in a ray */
    TRACE_RAY_AT_START = 2,  /* unbounded in the start direction: only a ray */
    TRACE_EMPTY = 3,         /* M beta = b, beta >= 0 has no solution */
    TRACE_PIVOT_LIMIT = -1,
    TRACE_SINGULAR = -2,
    TRACE_LOST_FEASIBILITY = -3
};
typedef struct {
    int status;                  /* TRACE_* */
    double *vertices;            /* (count, 2), malloc'ed: the caller frees it */
    Py_ssize_t count;
    double ray[2];
    long pivots, passes;
} TraceResult;
/* Trace from direction (dx, dy) != 0; M (p, n) row-major, L (2, n), b (p,), all finite,
 * 1 <= p <= 6 (checked by the caller). 0 with MemoryError set, else 1 and *out filled. */
int tracer_run(const double *M, const double *L, const double *b, int p, Py_ssize_t n,
               double dx, double dy, long max_pivots, TraceResult *out);

/* _stance.c: a stance's set-up */
PyObject *kernel_support_system(PyObject *self, PyObject *args);
PyObject *kernel_stance_polygon(PyObject *self, PyObject *args);
extern const char kernel_support_system_doc[];
extern const char kernel_stance_polygon_doc[];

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

/* the minimum-norm contact forces of one CoM, a dense active-set QP (_force_qp.c) */
PyObject *force_qp(PyObject *self, PyObject *args);
PyObject *force_check(PyObject *self, PyObject *args);
PyObject *force_faces(PyObject *self, PyObject *args);
PyObject *cone_faces(PyObject *self, PyObject *args);
extern const char force_faces_doc[];
extern const char cone_faces_doc[];
extern const char force_qp_doc[];
extern const char force_check_doc[];

#endif
