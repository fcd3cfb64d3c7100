/*
 * _gil.h: when the C loops let other Python threads run.
 *
 * The tracer and the loops over a batch of points release the GIL (Py_BEGIN_ALLOW_THREADS)
 * once their work is worth the hand-over (two atomic operations, and a wait for the GIL
 * afterwards if another thread holds it), here about 4096 multiply-adds. Inside, no
 * Python object is touched (no allocation, no exception: errors are reported after the
 * GIL is back) and every buffer view the loop reads or writes stays held, so its array
 * can be neither freed nor resized meanwhile.
 */
#ifndef ROBUST_EQUILIBRIUM_GIL_H
#define ROBUST_EQUILIBRIUM_GIL_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#define GIL_FREE_WORK 4096.0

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
