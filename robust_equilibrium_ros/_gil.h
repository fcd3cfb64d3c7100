/*
 * _gil.h: when the C loops let other Python threads run.
 *
 * The tracer and the loops over a batch of points release the GIL (PyEval_SaveThread,
 * what Py_BEGIN_ALLOW_THREADS does) once their work is worth the hand-over: releasing and
 * taking it back cost ~0.3 us even with no other thread (measured on a stance_polygon call
 * of ~9 us: +4 %), and a call shorter than ~50 us holds the GIL for much less than the
 * interpreter's switch interval (5 ms) anyway. Work is counted in multiply-adds of the
 * loop (about a nanosecond each); GIL_FREE_WORK of them is ~50 us. Inside, no Python
 * object is touched (no allocation, no exception: errors are reported after the GIL is
 * back) and every buffer view the loop reads or writes stays held, so its array can be
 * neither freed nor resized meanwhile.
 */
#ifndef ROBUST_EQUILIBRIUM_GIL_H
#define ROBUST_EQUILIBRIUM_GIL_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#define GIL_FREE_WORK 65536.0

/* NULL (the GIL kept) for less work than GIL_FREE_WORK; else the released thread state */
static inline PyThreadState *gil_release(double work)
{
    return work >= GIL_FREE_WORK ? PyEval_SaveThread() : NULL;
}

static inline void gil_take(PyThreadState *state)
{
    if (state != NULL) PyEval_RestoreThread(state);
}

#endif
