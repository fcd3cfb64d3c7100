/*
 * _stance: a stance's set-up in C99, part of the _kernel extension module (method table
 * in _kernel.c, declarations in _kernel.h).
 *
 *   support_system(points, normals, tangents, bitangents, friction, generators, offsets,
 *                  weight, origin, M, L, b, offset)      pp's system of a ContactSet
 *   stance_polygon(points, normals, friction, mass, tangents, gravity, generators, emax,
 *                  mode)      raw arrays -> checks -> frames -> system -> trace -> tables
 *   stance_polygon_framed(frames, k, weight, generators, emax, mode)
 *                             a ContactSet's frames -> system -> trace -> tables
 *   stance_polygon_values(args)
 *                             the node's frame bytes -> checks -> frames -> ... -> tables
 *                             (the objects around the answers: _stance_model.c)
 *
 * The Python wrappers (kernel.py, methods/direct.py) document the inputs; this file
 * checks every shape, dtype, stride and value it reads (the stance's arrays with
 * _stance_frames.c's stance_check, ContactSet's checks and messages), so no input can make
 * it read or write out of bounds. No third-party library.
 */
#include "_kernel.h"
#include "_tolerances.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* pp's tracing system of a validated stance (the docstring of support_system below):
 * M (4, n), L (2, n), b (4,), offset (2,) with n = k generators. */
static void fill_support_system(const double *points, const double *normals,
                                const double *tangents, const double *bitangents,
                                const double *friction, Py_ssize_t k, int generators,
                                const double *offsets, double weight, const double *origin,
                                double *M, double *L, double *b, double *c0)
{
    const Py_ssize_t n = k * generators;
    double net[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    /* cos and sin of phi_j once per generator (up to 256; beyond, per column) */
    double cosines[256], sines[256];
    for (int j = 0; j < generators && j < 256; ++j) {
        const double phi = GENERATOR_PHASE + 2.0 * M_PI_VALUE * j / generators;
        cosines[j] = cos(phi);
        sines[j] = sin(phi);
    }
    for (Py_ssize_t i = 0; i < k; ++i) {
        const double *nrm = normals + 3 * i, *t1 = tangents + 3 * i, *t2 = bitangents + 3 * i;
        const double ax = points[3 * i] - origin[0], ay = points[3 * i + 1] - origin[1];
        const double az = points[3 * i + 2] - origin[2];
        const double mu = friction[i], scale = 1.0 / sqrt(1.0 + mu * mu);
        for (int j = 0; j < generators; ++j) {
            const double phi = GENERATOR_PHASE + 2.0 * M_PI_VALUE * j / generators;
            const double c = j < 256 ? cosines[j] : cos(phi), s = j < 256 ? sines[j] : sin(phi);
            const double gx = (nrm[0] + mu * (c * t1[0] + s * t2[0])) * scale;
            const double gy = (nrm[1] + mu * (c * t1[1] + s * t2[1])) * scale;
            const double gz = (nrm[2] + mu * (c * t1[2] + s * t2[2])) * scale;
            const Py_ssize_t col = i * generators + j;
            M[col] = gx;
            M[n + col] = gy;
            M[2 * n + col] = gz;
            M[3 * n + col] = ax * gy - ay * gx;             /* moment z */
            L[col] = -(az * gx - ax * gz);                  /* -moment y */
            L[n + col] = ay * gz - az * gy;                 /* moment x */
        }
        const double *l = offsets + 3 * i;
        net[0] += l[0];
        net[1] += l[1];
        net[2] += l[2];
        net[3] += ay * l[2] - az * l[1];
        net[4] += az * l[0] - ax * l[2];
        net[5] += ax * l[1] - ay * l[0];
    }
    double d[6];
    for (int r = 0; r < 6; ++r) d[r] = -net[r];
    d[2] += weight;
    d[3] -= weight * origin[1];
    d[4] += weight * origin[0];
    b[0] = d[0] / weight;
    b[1] = d[1] / weight;
    b[2] = d[2] / weight;
    b[3] = d[5] / weight;
    c0[0] = d[4] / weight;
    c0[1] = -d[3] / weight;
}

/* ------------------------------------------------------------------ support_system() */

const char kernel_support_system_doc[] =
"support_system(points, normals, tangents, bitangents, friction, generators, offsets,\n"
"               weight, origin, M, L, b, offset) -> None\n\n"
"Fill pp's tracing system Y = offset + {L beta : M beta = b, beta >= 0} of a stance\n"
"(tracing.py derives it from eqs. (2)-(3)): k contact points (k, 3) with orthonormal\n"
"frames (normals, tangents, bitangents), pyramid coefficients friction (k,), m\n"
"generators g_ij = (n + mu (cos phi_j t1 + sin phi_j t2)) / sqrt(1 + mu^2), phi_j =\n"
"pi/4 + 2 pi j / m, robust apex shifts offsets (k, 3) [N], weight W = m|g| [N], moments\n"
"about origin (3,) [m]. Outputs (C-contiguous float64, written): M (4, k m) = rows fx fy\n"
"fz tz of the generators' wrenches, L (2, k m) = (-ty, tx), b (4,) and offset (2,) from\n"
"d = (0, 0, W, 0, 0, 0) - A l - D_xy o, divided by W.";

PyObject *kernel_support_system(PyObject *self, PyObject *args)
{
    PyObject *objects[13];
    int generators;
    double weight;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOOiOdOOOOO", &objects[0], &objects[1], &objects[2],
                          &objects[3], &objects[4], &generators, &objects[5], &weight,
                          &objects[6], &objects[7], &objects[8], &objects[9], &objects[10]))
        return NULL;
    Py_buffer views[11];
    int got = 0;
    PyObject *result = NULL;
    Py_ssize_t k = -1;
    if (!array_view(objects[0], "points", ARRAY_FLOAT64, 2, ARRAY_ANY, 3, 0, &views[0], &k,
                    NULL))
        return NULL;
    got = 1;
    if (k < 1 || k > STANCE_MAX_POINTS || generators < 3 || generators > STANCE_MAX_GENERATORS
        || k * (Py_ssize_t)generators > STANCE_MAX_COLUMNS || !(weight > 0.0)
        || !isfinite(weight)) {
        PyErr_SetString(PyExc_ValueError,
                        "points, generators, weight: need 1..1e5 points, 3..1e5 generators, "
                        "weight > 0");
        goto release;
    }
    const Py_ssize_t n = k * generators;
    /* (rows, columns) of each array; a 1-D one has `rows` entries */
    const char *names[11] = {"points", "normals", "tangents", "bitangents", "friction",
                             "offsets", "origin", "M", "L", "b", "offset"};
    const int ndims[11] = {2, 2, 2, 2, 1, 2, 1, 2, 2, 1, 1};
    const Py_ssize_t rows[11] = {k, k, k, k, k, k, 3, 4, 2, 4, 2};
    const Py_ssize_t columns[11] = {3, 3, 3, 3, 0, 3, 0, n, n, 0, 0};
    for (; got < 11; ++got)
        if (!array_view(objects[got], names[got], ARRAY_FLOAT64, ndims[got], rows[got],
                        columns[got], got >= 7 ? ARRAY_WRITABLE : 0, &views[got], NULL, NULL))
            goto release;
    const double *points = views[0].buf, *normals = views[1].buf, *tangents = views[2].buf;
    const double *bitangents = views[3].buf, *friction = views[4].buf;
    const double *offsets = views[5].buf, *origin = views[6].buf;
    double *M = views[7].buf, *L = views[8].buf, *b = views[9].buf, *c0 = views[10].buf;
    if (!array_all_finite(points, 3 * k) || !array_all_finite(normals, 3 * k)
        || !array_all_finite(tangents, 3 * k) || !array_all_finite(bitangents, 3 * k)
        || !array_all_finite(friction, k) || !array_all_finite(offsets, 3 * k)
        || !array_all_finite(origin, 3)) {
        PyErr_SetString(PyExc_ValueError, "stance arrays: must be finite");
        goto release;
    }
    for (Py_ssize_t i = 0; i < k; ++i)
        if (!(friction[i] > 0.0)) {
            PyErr_SetString(PyExc_ValueError, "friction: coefficients must be > 0");
            goto release;
        }
    fill_support_system(points, normals, tangents, bitangents, friction, k, generators,
                        offsets, weight, origin, M, L, b, c0);
    Py_INCREF(Py_None);
    result = Py_None;
release:
    for (int i = 0; i < got; ++i) PyBuffer_Release(&views[i]);
    return result;
}


/* ------------------------------------------------------------------ stance_polygon() */



const char kernel_stance_polygon_doc[] =
"stance_polygon(points, normals, friction, mass, tangents, gravity, generators, emax,\n"
"               mode) -> None or (code, buffer, k, v, c, pivots)\n\n"
"From raw arrays to the exact support polygon in one call (methods/direct.py): the\n"
"stance's checks with ContactSet's ValueError messages, unit normals, tangents (given,\n"
"or the default rule), bitangents, then for pp (mode 0 inner, 1 outer pyramids) the\n"
"robust apex shifts, pp's system M, L, b (support_system), phase 1 and the trace from\n"
"(1, 0), and for qf (mode 2) the hull of the points' xy; then the polygon's tables.\n"
"None: an argument is no float64 C-contiguous array or plain number (the Python path\n"
"takes it). buffer (float64, exactly this long): points, normals, tangents, bitangents\n"
"(k, 3), friction (k,), then by code: 0 the polygon's c = v rows of vertices (c, 2),\n"
"normals (c, 2), offsets (c,), pieces (c, 6), rows (c, 3) = (normal, -offset); 2 the\n"
"traced or hull chain (v, 2) (c = v); 3 pp's system M (4, km), L (2, km), b (4,),\n"
"offset (2,). code: 0 polygon, 1 empty, 2 chain only (no area), 3 trace in Python\n"
"(unbounded, or numerical trouble), 4 qf: not quasi-flat.";

/* Up to this many chain vertices the polygon's work space is on the stack. */
#define STACK_VERTICES 128

/* (code, buffer, k, v, c, pivots), or NULL */
static PyObject *stance_answer(int code, PyObject *buffer, Py_ssize_t k, Py_ssize_t count,
                               long pivots)
{
    PyObject *items[6] = {PyLong_FromLong(code), buffer, PyLong_FromSsize_t(k),
                          PyLong_FromSsize_t(count), PyLong_FromSsize_t(count),
                          PyLong_FromLong(pivots)};
    Py_INCREF(buffer);
    PyObject *answer = NULL;
    if (items[0] && items[2] && items[3] && items[4] && items[5]) answer = PyTuple_New(6);
    if (answer == NULL) {
        for (int i = 0; i < 6; ++i) Py_XDECREF(items[i]);
        return NULL;
    }
    for (int i = 0; i < 6; ++i) PyTuple_SET_ITEM(answer, i, items[i]);
    return answer;
}

/* scratch for polygon_of_frames, compact (a new stance's work touches few cache lines):
 * the frames (13 k), pp's system (6 n + 6), then the shifts and pyramids (4 k) or the
 * hull's chains (2 k + 2 points) and its sort order (k); NULL with MemoryError */
static double *stance_scratch(Py_ssize_t k, Py_ssize_t n, int mode)
{
    const Py_ssize_t system = mode == STANCE_QF ? 0 : 6 * n + 6;
    const Py_ssize_t extra = mode == STANCE_QF ? 2 * (2 * k + 2) + k : 4 * k;
    double *out = (double *)malloc((size_t)(13 * k + system + extra) * sizeof(double));
    if (out == NULL) PyErr_NoMemory();
    return out;
}

static PyObject *polygon_of_frames(double *out, Py_ssize_t k, double weight, int generators,
                                   double emax, int mode);

static int settings_in_range(int generators, double emax, int mode);
static int settings_arguments(PyObject *const *three, int *generators, double *emax,
                              int *mode);
static PyObject *polygon_of_input(StanceInput *in, int checked, int generators, double emax,
                                  int mode);

/* METH_FASTCALL with PyArg_ParseTuple's "OOOOOOidi" conversions (its per-call cost
 * counts on a build of ~10 us) */
PyObject *kernel_stance_polygon(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 9) {
        PyErr_Format(PyExc_TypeError, "stance_polygon() takes exactly 9 arguments (%zd given)",
                     nargs);
        return NULL;
    }
    PyObject *points = args[0], *normals = args[1], *friction = args[2], *mass = args[3];
    PyObject *tangents = args[4], *gravity = args[5];
    int generators, mode;
    double emax;
    if (!settings_arguments(args + 6, &generators, &emax, &mode)
        || !settings_in_range(generators, emax, mode))
        return NULL;
    StanceInput in;
    memset(&in, 0, sizeof in);
    return polygon_of_input(&in, stance_check(&in, points, normals, friction, mass, tangents,
                                              gravity), generators, emax, mode);
}

/* generators, emax, mode from three consecutive arguments (their conversions, in that
 * order): 1, or 0 with the conversion's error; the range is checked apart (the framed
 * entry's message also names the weight) */
static int settings_arguments(PyObject *const *three, int *generators, double *emax,
                              int *mode)
{
    if (!array_int_argument(three[0], generators)) return 0;
    *emax = PyFloat_AsDouble(three[1]);
    if (*emax == -1.0 && PyErr_Occurred()) return 0;
    return array_int_argument(three[2], mode);
}

/* stance_polygon's (and stance_model_values') checks of generators, emax and mode: 1, or
 * 0 with a ValueError */
static int settings_in_range(int generators, double emax, int mode)
{
    if (generators < 3 || generators > STANCE_MAX_GENERATORS || mode < STANCE_PP_INNER
        || mode > STANCE_QF || !isfinite(emax)
        || emax < 0.0) {
        PyErr_SetString(PyExc_ValueError, "generators, emax, mode: need 3..1e5 generators, "
                        "a finite emax >= 0 and mode 0, 1 or 2");
        return 0;
    }
    return 1;
}

/* The rest of stance_polygon after its stance check (`checked`: stance_check's answer on
 * `in`): the frames, then polygon_of_frames; releases `in`. */
static PyObject *polygon_of_input(StanceInput *in, int checked, int generators, double emax,
                                  int mode)
{
    double *out = NULL;
    if (checked <= 0) {
        stance_release(in);
        if (checked < 0) Py_RETURN_NONE;
        return NULL;
    }
    const Py_ssize_t k = in->k, n = mode == STANCE_QF ? 0 : k * (Py_ssize_t)generators;
    if (n > STANCE_MAX_COLUMNS) {
        stance_release(in);
        Py_RETURN_NONE;
    }
    const double weight = in->mass * in->gravity;
    if (mode != STANCE_QF && emax > MAX_EMAX_PER_WEIGHT * weight) {
        char message[300];             /* PyErr_Format has no %g */
        snprintf(message, sizeof message, "emax: %g N is more than %g times the robot's "
                 "weight (%g N); the robust shift d - A l cannot be computed in float64 "
                 "that far out", emax, MAX_EMAX_PER_WEIGHT, weight);
        PyErr_SetString(PyExc_ValueError, message);
        stance_release(in);
        return NULL;
    }
    out = stance_scratch(k, n, mode);
    if (out == NULL) {
        stance_release(in);
        return NULL;
    }
    if (!stance_frames(in, out)) {
        free(out);
        stance_release(in);
        return NULL;
    }
    stance_release(in);
    return polygon_of_frames(out, k, weight, generators, emax, mode);
}

/* The rest of stance_polygon from the frames in out[0:13 k] (see stance_scratch): the
 * system, the trace (or qf's hull) and the answer; frees out. */
static PyObject *polygon_of_frames(double *out, Py_ssize_t k, double weight, int generators,
                                   double emax, int mode)
{
    const Py_ssize_t n = mode == STANCE_QF ? 0 : k * (Py_ssize_t)generators;
    PyObject *result = NULL, *buffer = NULL;
    double *heap_ring = NULL, *traced = NULL;
    const long max_pivots = PIVOTS_PER_COLUMN * (n + 4) + 1000;
    const Py_ssize_t frames = 13 * k, system = mode == STANCE_QF ? 0 : 6 * n + 6;
    const double *pts = out, *nrm = out + 3 * k, *tan = out + 6 * k, *bit = out + 9 * k;
    const double *mu = out + 12 * k;
    double *work = out + frames + system;
    const double *chain = NULL;
    int code = STANCE_POLYGON;
    Py_ssize_t count = 0;
    long pivots = 0;
    if (mode == STANCE_QF) {
        for (Py_ssize_t i = 0; i < k; ++i)
            if (!(nrm[3 * i + 2] >= 1.0 / sqrt(1.0 + mu[i] * mu[i]) - QUASI_FLAT_SLACK))
                code = STANCE_NOT_FLAT;
        if (code == STANCE_POLYGON) {
            count = convex_hull(pts, k, (Py_ssize_t *)(work + 2 * (2 * k + 2)), work);
            chain = work;
        }
    } else {
        /* robust apex shifts l_i = emax (sqrt 2 + mu_i) / mu_i n_i (Section V-B, inner
         * mu), the pyramids' coefficients (outer: mu / cos(pi / m)), the moment origin:
         * the points' mean rounded to a multiple of 8 m (wrench.py) */
        double *shifts = work, *pyramid = work + 3 * k, origin[3] = {0.0, 0.0, 0.0};
        for (Py_ssize_t i = 0; i < k; ++i) {
            const double scale = emax * (sqrt(2.0) + mu[i]) / mu[i];
            for (int c = 0; c < 3; ++c) {
                shifts[3 * i + c] = scale * nrm[3 * i + c];
                origin[c] += pts[3 * i + c];
            }
            pyramid[i] = mode == STANCE_PP_OUTER ? mu[i] / cos(M_PI_VALUE / generators)
                                                 : mu[i];
        }
        for (int c = 0; c < 3; ++c) origin[c] = ORIGIN_GRID * nearbyint(origin[c] / k / ORIGIN_GRID);
        double *M = out + frames, *L = M + 4 * n, *b = L + 2 * n, *offset = b + 4;
        fill_support_system(pts, nrm, tan, bit, pyramid, k, generators, shifts, weight,
                            origin, M, L, b, offset);
        TraceResult trace;
        /* on this call's own arrays (malloc'ed above), as trace() does */
        int ran = tracer_run_released(M, L, b, 4, n, 1.0, 0.0, max_pivots, &trace);
        if (!ran) {
            PyErr_NoMemory();
            goto done;
        }
        traced = trace.vertices;
        pivots = trace.pivots;
        if (trace.status == TRACE_EMPTY) {
            code = STANCE_EMPTY;
        } else if (trace.status != TRACE_CLOSED) {
            code = STANCE_TRACE;
        } else {
            count = trace.count;
            for (Py_ssize_t i = 0; i < 2 * count; ++i) {
                if (fabs(traced[i]) > MAX_VERTEX_DISTANCE) code = STANCE_TRACE;
                traced[i] += offset[i % 2];
            }
            chain = traced;
        }
    }
    /* the polygon: its ring compacted into ring (count points) with its edges and lengths
     * (3 count), on the stack for small chains */
    double stack_ring[5 * STACK_VERTICES], *ring = stack_ring;
    Py_ssize_t vertices = 0;
    if (code == STANCE_POLYGON) {
        if (count > STACK_VERTICES) {
            ring = heap_ring = (double *)malloc((size_t)(5 * count) * sizeof(double));
            if (ring == NULL) {
                PyErr_NoMemory();
                goto done;
            }
        }
        vertices = compact_ring(chain, count, ring, ring + 2 * count);
        if (vertices == 0) code = STANCE_CHAIN;
    }
    {   /* the answer, exactly as long as its code needs: frames, then the code's part */
        const Py_ssize_t tail = code == STANCE_POLYGON ? 14 * vertices
                                : code == STANCE_CHAIN ? 2 * count
                                : code == STANCE_TRACE ? system : 0;
        buffer = PyBytes_FromStringAndSize(NULL, (frames + tail) * (Py_ssize_t)sizeof(double));
        if (buffer == NULL) goto done;
        double *to = (double *)PyBytes_AS_STRING(buffer);
        memcpy(to, out, (size_t)frames * sizeof(double));
        to += frames;
        if (code == STANCE_POLYGON) {
            ring_tables(ring, vertices, ring + 2 * count, ring + 4 * count, to);
            count = vertices;
        } else if (code == STANCE_CHAIN) {
            memcpy(to, chain, (size_t)(2 * count) * sizeof(double));
        } else if (code == STANCE_TRACE) {
            memcpy(to, out + frames, (size_t)system * sizeof(double));
        }
        if (code != STANCE_POLYGON && code != STANCE_CHAIN) count = 0;
        result = stance_answer(code, buffer, k, count, pivots);
    }
done:
    Py_XDECREF(buffer);
    free(out);
    free(heap_ring);
    free(traced);
    return result;
}

const char kernel_stance_polygon_framed_doc[] =
"stance_polygon_framed(frames, k, weight, generators, emax, mode)\n"
"    -> None or (code, buffer, k, v, c, pivots)\n\n"
"stance_polygon's answer for a stance whose frames are already made (a ContactSet's:\n"
"build_model of pp traced, or of qf): frames = a C-contiguous float64 array or bytes\n"
"whose first 13 k float64 are points, normals, tangents, bitangents (k, 3), friction\n"
"(k,) (a ContactSet's _frames), used as they are (no normalization, so the system is the\n"
"one kernel.support_system builds from the same arrays); weight = m g [N].\n"
"None: frames is no such buffer, or k is out of range (the Python path takes it).";

/* METH_FASTCALL (frames, k, weight, generators, emax, mode) */
PyObject *kernel_stance_polygon_framed(PyObject *self, PyObject *const *args,
                                       Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 6) {
        PyErr_Format(PyExc_TypeError,
                     "stance_polygon_framed() takes exactly 6 arguments (%zd given)", nargs);
        return NULL;
    }
    int generators, mode;
    double emax;
    const Py_ssize_t k = PyLong_AsSsize_t(args[1]);
    if (k == -1 && PyErr_Occurred()) return NULL;
    const double weight = PyFloat_AsDouble(args[2]);
    if (weight == -1.0 && PyErr_Occurred()) return NULL;
    if (!settings_arguments(args + 3, &generators, &emax, &mode)) return NULL;
    if (generators < 3 || generators > STANCE_MAX_GENERATORS || mode < STANCE_PP_INNER
        || mode > STANCE_QF || !isfinite(emax) || emax < 0.0 || !isfinite(weight)
        || !(weight > 0.0) || emax > MAX_EMAX_PER_WEIGHT * weight) {
        PyErr_SetString(PyExc_ValueError, "weight, generators, emax, mode: need a finite "
                        "weight > 0, 3..1e5 generators, a finite emax in [0, 1e6 weight] "
                        "and mode 0, 1 or 2");
        return NULL;
    }
    const Py_ssize_t n = mode == STANCE_QF ? 0 : k * (Py_ssize_t)generators;
    if (k < 1 || k > STANCE_MAX_POINTS || n > STANCE_MAX_COLUMNS) Py_RETURN_NONE;
    Py_buffer view;
    if (PyObject_GetBuffer(args[0], &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        Py_RETURN_NONE;
    }
    const char *format = view.format == NULL ? "B" : view.format;
    const int float64 = view.itemsize == 8 && (strcmp(format, "d") == 0
                                               || strcmp(format, "<d") == 0
                                               || strcmp(format, "=d") == 0);
    const int raw = view.itemsize == 1 && strcmp(format, "B") == 0;     /* bytes */
    const Py_ssize_t values = 13 * k;
    if (!(float64 || raw) || view.len < values * (Py_ssize_t)sizeof(double)) {
        PyBuffer_Release(&view);
        Py_RETURN_NONE;
    }
    double *out = stance_scratch(k, n, mode);
    if (out != NULL) memcpy(out, view.buf, (size_t)values * sizeof(double));   /* any alignment */
    PyBuffer_Release(&view);
    if (out == NULL) return NULL;
    for (Py_ssize_t i = 0; i < values; ++i) {
        if (!isfinite(out[i]) || (i >= 12 * k && !(out[i] > 0.0))) {
            free(out);
            PyErr_SetString(PyExc_ValueError, "frames: need finite values and friction > 0");
            return NULL;
        }
    }
    return polygon_of_frames(out, k, weight, generators, emax, mode);
}

/* ------------------------------------------------------------------ stance_polygon_values() */
/* stance_polygon of points, normals, tangents given as the first 9 k float64 of the
 * buffer args[0] (k = args[1]) with friction, mass, gravity, generators, emax, mode =
 * args[2..7]: its answer (None where the buffer is no such one: too short, misaligned),
 * or NULL with an error (stance_model_values, _stance_model.c) */
PyObject *stance_polygon_values(PyObject *const *args)
{
    const Py_ssize_t k = PyLong_AsSsize_t(args[1]);
    if (k == -1 && PyErr_Occurred()) return NULL;
    int generators, mode;
    double emax;
    if (!settings_arguments(args + 5, &generators, &emax, &mode)
        || !settings_in_range(generators, emax, mode))
        return NULL;
    if (k < 1 || k > STANCE_MAX_POINTS) Py_RETURN_NONE;
    Py_buffer values;
    if (PyObject_GetBuffer(args[0], &values, PyBUF_SIMPLE) < 0) {
        PyErr_Clear();
        Py_RETURN_NONE;
    }
    if (values.len < 9 * k * (Py_ssize_t)sizeof(double)
        || (uintptr_t)values.buf % sizeof(double) != 0) {
        PyBuffer_Release(&values);
        Py_RETURN_NONE;
    }
    StanceInput in;
    memset(&in, 0, sizeof in);
    const int checked = stance_check_values(&in, (const double *)values.buf, k, args[2],
                                            args[3], args[4]);
    PyObject *answer = polygon_of_input(&in, checked, generators, emax, mode);
    PyBuffer_Release(&values);
    return answer;
}
