/*
 * _dynamic: exact margins of (CoM, acceleration) pairs that each have a dynamic region of
 * their own (a trajectory's points), part of the _kernel extension module (method table
 * in _kernel.c). Its Python face and numpy twin: dynamic.PairMargins
 * (robust_equilibrium_ros/dynamic.py, whose module docstring derives the system).
 *
 * Per pair (key = (a_x, a_y, a_z, z), CoM xy), with F = m a + (0, 0, m |g|), q = F / F_z,
 * the robust right-hand side r (r_0..2 += F, r_3 -= z' F_y, r_4 += z' F_x, z' = z - o_z):
 *
 *     M = [V_0; V_1; V_2; V_5 + q_y V_4 + q_x V_3],   b = (r_0, r_1, r_2,
 *         r_5 + (F_y r_4 + F_x r_3) / F_z) / |F_z|,   L = sign(F_z) [-V_4; V_3],
 *
 * and the pair's signed distance measured on its vertex chain: inside, min over edges of
 * the slack; outside, the distance to the nearest edge segment.
 *
 * The chain (issue 18: a stance's dynamic regions take few combinatorial shapes, and a
 * trajectory's consecutive points have close accelerations, so a new pair's region is
 * most often the chain of vertex bases of a region found before). Each pair first tries,
 * nearest first in (q = F_xy / F_z, F_z, height), up to LIBRARY_TRIES chains of the chain
 * library (ChainLibrary: the last PAIR_LIBRARY_SLOTS regions with the same sign of F_z,
 * kept by the caller across calls) by the local check of _pair_chain.c: every vertex's
 * feasibility and a pass over the columns only on the edges that give the margin, which
 * proves by LP duality that the margin measured on that chain is this pair's; the first
 * WARM_TRIES also by the whole check (exactly this pair's region: a pass per vertex,
 * against a trace's ~38 pivots of two passes). Where none holds, the nearest that broke
 * is walked round, traced only across its breaks (pair_chain_walk); else the region is
 * traced (tracer_run_bases, _tracer.c), from a basis of that chain where one is optimal,
 * and its chain of bases kept in the library. A gate (WarmGate) turns the attempts off
 * for the rest of a call once they cost more than whole traces (random accelerations on
 * big regions).
 * Either way each vertex is computed afresh from its basis alone (pair_chain_vertices),
 * so the margin depends on the bases and not on the path that found them: where every
 * vertex has one optimal basis, warm and traced give the same bits in any order of the
 * pairs (a degenerate vertex, several bases at one point, may differ in the last bits).
 * A pair whose trace is not a closed
 * chain of >= 3 vertices within max_vertex [m], with edges longer than min_edge [m], or
 * with |F_z| <= free_fall |g| m (free fall), is flagged for the caller, which measures it
 * on a SupportPolygon instead; an empty region is -inf.
 */
#include "_kernel.h"
#include "_gil.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* The signed distance of (px, py) to the closed counter-clockwise chain v (count >= 3);
 * 0 (and *distance untouched) where an edge is not longer than min_edge. */
static int chain_distance(const double *v, Py_ssize_t count, double px, double py,
                          double min_edge, double *distance)
{
    return pair_chain_distance(v, count, px, py, min_edge, distance, NULL);
}

const char dynamic_pair_margins_doc[] =
"pair_margins(V, robust, origin, mass, weight, xy, keys, max_pivots, free_fall,\n"
"             max_vertex, min_edge, out, fallback, warm, library=None)\n"
"    -> (checked, repaired, traced, pivots)\n\n"
"out[i] = the signed distance [m] of xy[i] to the CoMs at height keys[i, 3] that balance\n"
"the acceleration keys[i, :3] (dynamic.PairMargins). V: (6, n) float64 the wrench\n"
"generators; robust: (6,) the robust shift; origin: (3,) the moments' origin; mass [kg],\n"
"weight [N] > 0; xy: (N, 2); keys: (N, 4); out: (N,) float64; fallback: (N,) bool, set\n"
"where the caller must measure the pair itself (out[i] is then meaningless).\n"
"warm: 0 traces every region; else a region may be a checked chain of the library, or\n"
"one repaired by a partial trace. library: None (the call's own, empty), or\n"
"PAIR_LIBRARY_WORDS int64 words that calls share (kernel.pair_library; read and\n"
"written here, its content checked where it is read). checked, repaired, traced: how\n"
"many regions were each; pivots: the traces' simplex pivots.";

/* The chain library: the chains of bases of the last PAIR_LIBRARY_SLOTS regions (least
 * recently used replaced) with at most PAIR_LIBRARY_VERTICES vertices. dynamic.PairMargins
 * keeps it across calls (a stance's regions take few shapes: a new pair's region is most
 * often a chain some earlier call traced), a call without one uses a fresh one of its own.
 * Nothing in it is trusted: a slot whose count is outside {0} U [3, PAIR_LIBRARY_VERTICES]
 * or whose sign is not 0 or 1 is empty (read afresh at every use), and its bases are
 * checked like any candidate's (factor_basis refuses indices out of range or twice). A
 * chain is only ever a candidate, confirmed for the pair at hand by LP duality or else
 * traced, so what the library holds decides the cost and never the verdict (the margin's
 * last bits only, at a vertex with several optimal bases). */
typedef struct {
    double key[PAIR_LIBRARY_SLOTS][4];
    int64_t positive[PAIR_LIBRARY_SLOTS];   /* F_z > 0 (L's sign) */
    int64_t count[PAIR_LIBRARY_SLOTS];      /* vertices; 0: an empty slot */
    uint64_t used[PAIR_LIBRARY_SLOTS];      /* the clock when it was last used */
    uint64_t clock;                         /* one tick per pair */
    /* the tries beyond WARM_TRIES: their cost and the traces they saved, and the pivots
     * of a trace here (a running mean), all in pivots */
    double extra_cost, extra_saved, trace_pivots;
    Py_ssize_t bases[PAIR_LIBRARY_SLOTS][4 * PAIR_LIBRARY_VERTICES];
} ChainLibrary;
typedef char chain_library_fits[sizeof(ChainLibrary) <= 8 * PAIR_LIBRARY_WORDS ? 1 : -1];

/* the weights of F_z / (m |g|) and of the height [m] next to q in a chain's key */
#define NEAR_LOAD 0.1
#define NEAR_HEIGHT 0.01

/* candidates tried per pair (the nearest first) and, of those, the first WARM_TRIES also
 * by the whole check (whose broken chain gives the walk its start) */
#define LIBRARY_TRIES 16
#define WARM_TRIES 3
/* The tries beyond WARM_TRIES pay where the library holds the region's chain but not as
 * the nearest (random accelerations on a stance with few region shapes), and cost failed
 * checks where regions vary more (four random contacts): they are made while the traces
 * they saved (their hits times a trace's mean pivots) outweigh their cost (a basis
 * factorized as FACTOR_PIVOTS of a pivot, a pass over the columns as 1 / PASSES_PER_PIVOT),
 * over roughly the last EXTRA_WINDOW pivots of theirs, always over the first EXTRA_LEARN,
 * and else on every EXTRA_PROBE-th pair, to learn again. A function of the calls made, as
 * the library's content is. */
#define FACTOR_PIVOTS 0.75
#define PASSES_PER_PIVOT 4.0
#define EXTRA_WINDOW 4096.0
#define EXTRA_LEARN 256.0
#define EXTRA_PROBE 16u

/* whether this pair makes the tries beyond WARM_TRIES (the statistics are the caller's
 * buffer too: anything out of range starts afresh) */
static int extra_tries_pay(ChainLibrary *library)
{
    if (!(library->extra_cost >= 0.0 && library->extra_cost <= 2.0 * EXTRA_WINDOW
          && library->extra_saved >= 0.0 && library->extra_saved <= 1e12))
        library->extra_cost = library->extra_saved = 0.0;
    if (library->extra_cost > EXTRA_WINDOW) {
        library->extra_cost *= 0.5;
        library->extra_saved *= 0.5;
    }
    return library->extra_cost < EXTRA_LEARN || library->extra_saved >= library->extra_cost
           || library->clock % EXTRA_PROBE == 0;
}

/* a trace's pivots into the running mean */
static void record_trace(ChainLibrary *library, long pivots)
{
    const double mean = library->trace_pivots;
    library->trace_pivots = mean > 0.0 && mean <= (double)TRACE_MAX_PIVOTS
                            ? 0.9 * mean + 0.1 * (double)pivots : (double)pivots;
}

/* the cost of the tries beyond WARM_TRIES since (factors, passes), a hit among them */
static void record_extra(ChainLibrary *library, const PairSystem *s, long factors,
                         long passes, int hit)
{
    library->extra_cost += (double)(*s->factors - factors) * FACTOR_PIVOTS
                           + (double)(*s->passes - passes) / PASSES_PER_PIVOT;
    if (hit) library->extra_saved += library->trace_pivots;
}

/* slot i's vertex count, 0 when empty or not a slot's (see ChainLibrary) */
static Py_ssize_t slot_count(const ChainLibrary *library, int i)
{
    const int64_t count = library->count[i], positive = library->positive[i];
    return count >= 3 && count <= PAIR_LIBRARY_VERTICES && (positive == 0 || positive == 1)
           ? (Py_ssize_t)count : 0;
}

/* every slot's squared distance in key to `key` (HUGE_VAL: empty or the other sign) */
static void chain_distances(const ChainLibrary *library, const double *key, int positive,
                            double *distance)
{
    for (int i = 0; i < PAIR_LIBRARY_SLOTS; ++i) {
        distance[i] = HUGE_VAL;
        if (library->positive[i] != positive || slot_count(library, i) == 0) continue;
        double sum = 0.0;
        for (int c = 0; c < 4; ++c)
            sum += (library->key[i][c] - key[c]) * (library->key[i][c] - key[c]);
        distance[i] = sum;
    }
}

/* The nearest slot (a tried one's distance is set to HUGE_VAL), or -1 (NaN is never
 * near). */
static int nearest_chain(const double *distance)
{
    int best = -1;
    double closest = HUGE_VAL;
    for (int i = 0; i < PAIR_LIBRARY_SLOTS; ++i)
        if (distance[i] < closest) {
            closest = distance[i];
            best = i;
        }
    return best;
}

/* slot i follows the pair that used it (a trajectory's next points are nearer) */
static void chain_used(ChainLibrary *library, int i, const double *key)
{
    memcpy(library->key[i], key, sizeof library->key[i]);
    library->used[i] = library->clock;
}

/* Keep a traced chain (count <= PAIR_LIBRARY_VERTICES) in the least recently used slot. */
static void keep_chain(ChainLibrary *library, const double *key, int positive,
                       const Py_ssize_t *bases, Py_ssize_t count)
{
    int slot = 0;
    for (int i = 0; i < PAIR_LIBRARY_SLOTS && slot_count(library, slot) != 0; ++i)
        if (slot_count(library, i) == 0 || library->used[i] < library->used[slot]) slot = i;
    library->count[slot] = 0;
    memcpy(library->bases[slot], bases, (size_t)(4 * count) * sizeof(Py_ssize_t));
    library->positive[slot] = positive;
    chain_used(library, slot, key);
    library->count[slot] = count;
}

/* The pair's chain: a library chain whose local check gives the CoM (px, py)'s distance
 * (*checked = 1, *measured = 1, *distance set: pair_chain_local), or that passes the whole
 * check (*checked = 1), or the nearest broken one walked round with trace pieces across
 * its breaks (*checked = 2), else traced (from a chain's basis where one is optimal). 0
 * when out of memory; else 1 with *status a TRACE_* and, when CLOSED, *vertices (count of
 * them) valid until the next call; the traces' pivots added to *pivots. */
static int pair_chain(const PairSystem *s, const double *key, int positive, long max_pivots,
                      ChainLibrary *library, int checks, PairWalk *work,
                      double px, double py, double min_edge, double max_vertex,
                      int *measured, double *distance,
                      int *status, const double **vertices, Py_ssize_t *count,
                      TraceResult *trace, int *checked, long *pivots)
{
    *checked = 0;
    *measured = 0;
    PairStart start = {0, {0, 0, 0, 0}, 1.0, 0.0, -1, -1}, found;
    int broken = -1;
    double near[PAIR_LIBRARY_SLOTS];
    if (library != NULL) chain_distances(library, key, positive, near);
    if (library != NULL && !checks) {     /* the gate is shut: only a start for the trace */
        const int i = nearest_chain(near);
        const Py_ssize_t length = i < 0 ? 0 : slot_count(library, i);
        if (length) pair_chain_start(s, library->bases[i], length, work, &start);
    }
    const int tries = library != NULL && extra_tries_pay(library) ? LIBRARY_TRIES : WARM_TRIES;
    long factors = 0, passes = 0;        /* at the first try beyond WARM_TRIES */
    int extra = 0;                       /* one was made */
    for (int attempt = 0; library != NULL && checks && attempt < tries; ++attempt) {
        const int i = nearest_chain(near);
        if (i < 0) break;
        if (attempt == WARM_TRIES) {
            factors = *s->factors;
            passes = *s->passes;
            extra = 1;
        }
        near[i] = HUGE_VAL;                      /* tried */
        const Py_ssize_t length = slot_count(library, i);
        if (length == 0) continue;
        const Py_ssize_t *bases = library->bases[i];
        /* the faces that give the distance are enough (the local check's argument) */
        if (pair_chain_local(s, bases, length, work, px, py, min_edge, max_vertex, distance,
                             1)) {
            chain_used(library, i, key);
            if (extra) record_extra(library, s, factors, passes, 1);
            *checked = 1;
            *measured = 1;
            *status = TRACE_CLOSED;
            *vertices = work->vertices;
            *count = length;
            return 1;
        }
        if (attempt >= WARM_TRIES) continue;
        if (!pair_chain_check(s, bases, length, work, &found, 0)) {
            if (found.found && !start.found) {       /* the nearest's start */
                start = found;
                broken = i;
            }
            continue;
        }
        chain_used(library, i, key);
        *checked = 1;
        *status = TRACE_CLOSED;
        *vertices = work->vertices;
        *count = length;
        return 1;
    }
    if (extra) record_extra(library, s, factors, passes, 0);
    int walked = -1;
    const Py_ssize_t broken_length = broken < 0 ? 0 : slot_count(library, broken);
    if (broken_length) {
        memset(work->known, 0, sizeof work->known);   /* (the last check's were another's) */
        walked = pair_chain_walk(s, library->bases[broken], broken_length, start.at,
                                 max_pivots, work, count, pivots, trace);
        if (walked == -2) return 0;
        if (walked == 1) {
            if (*count <= PAIR_LIBRARY_VERTICES)
                keep_chain(library, key, positive, work->out, *count);
            *checked = 2;
            *status = TRACE_CLOSED;
            *vertices = work->out_vertices;
            return 1;
        }
    }
    /* traced: from a basis of a checked chain optimal at some direction, else cold (or
     * the walk's piece that went all the way round) */
    if (walked != 0) {
        if (!tracer_run_bases(s->M, s->L, s->b, 4, s->n, start.dx, start.dy, max_pivots, 1,
                              start.found ? start.basis : NULL, NULL, 0, trace))
            return 0;
        *pivots += trace->pivots;
        if (library != NULL) record_trace(library, trace->pivots);
    }
    *status = trace->status;
    *vertices = trace->vertices;
    *count = trace->count;
    if (trace->status == TRACE_CLOSED && trace->count >= 3 && trace->bases != NULL
        && pair_chain_vertices(s, trace->bases, trace->count, trace->vertices)) {
        /* (the vertices now from their bases; should one fail, the tracer's own stay) */
        if (library != NULL && trace->count <= PAIR_LIBRARY_VERTICES)
            keep_chain(library, key, positive, trace->bases, trace->count);
    }
    return 1;
}

/* Whether the warm chains pay in this call: their cost per pair that tried them (its
 * pivots, and a pass over the columns as a quarter of a pivot's two) against the pivots
 * of a whole trace; once they cost more (after GATE_PAIRS tries), the call's remaining
 * pairs are traced. A function of the batch alone, as the answers are. */
#define GATE_PAIRS 8

typedef struct {
    int on;
    double warm_cost;       /* pivots of the pairs that tried */
    long tries;
    double trace_pivots;    /* of their whole traces */
    long traces;
} WarmGate;

static void gate_record(WarmGate *gate, long pivots, long passes, long trace_pivots,
                        int traced)
{
    gate->warm_cost += (double)pivots + (double)passes / PASSES_PER_PIVOT;
    gate->tries += 1;
    if (traced) {
        gate->trace_pivots += (double)trace_pivots;
        gate->traces += 1;
    }
    if (gate->tries >= GATE_PAIRS && gate->traces > 0
        && gate->warm_cost / (double)gate->tries
           > gate->trace_pivots / (double)gate->traces)
        gate->on = 0;
}

/* The pairs' loop, without Python objects (it may run without the GIL): 1, or 0 when out
 * of memory. `system` holds (4, n) and both signs of L (2, n) each. */
static int pair_loop(const double *V, Py_ssize_t n, const double *robust, const double *origin,
                     double mass, double weight, const double *xy, const double *keys,
                     Py_ssize_t count, long max_pivots, double free_fall, double max_vertex,
                     double min_edge, double *system, ChainLibrary *library, PairWalk *work,
                     double *out, unsigned char *fallback, Py_ssize_t *counts)
{
    double *positive = system + 4 * n, *negative = positive + 2 * n;
    const double *V3 = V + 3 * n, *V4 = V + 4 * n, *V5 = V + 5 * n;
    memcpy(system, V, (size_t)(3 * n) * sizeof(double));
    for (Py_ssize_t j = 0; j < n; ++j) {
        positive[j] = -V4[j];
        positive[n + j] = V3[j];
        negative[j] = V4[j];
        negative[n + j] = -V3[j];
    }
    const double l_scale = pair_l_scale(positive, n);
    WarmGate gate = {1, 0.0, 0, 0.0, 0};
    for (Py_ssize_t k = 0; k < count; ++k) {
        const double *key = keys + 4 * k;
        out[k] = 0.0;
        fallback[k] = 0;
        const double fx = mass * key[0], fy = mass * key[1];
        const double fz = mass * key[2] + weight;
        if (!(fabs(fz) > free_fall * weight)) {      /* free fall: a strip */
            fallback[k] = 1;
            continue;
        }
        const double arm_z = key[3] - origin[2];
        const double r0 = robust[0] + fx, r1 = robust[1] + fy, r2 = robust[2] + fz;
        const double r3 = robust[3] - arm_z * fy, r4 = robust[4] + arm_z * fx;
        const double r5 = robust[5], scale = fabs(fz);
        const double qy = fy / fz, qx = fx / fz;
        double *row = system + 3 * n;
        for (Py_ssize_t j = 0; j < n; ++j) row[j] = V5[j] + qy * V4[j] + qx * V3[j];
        const double b[4] = {r0 / scale, r1 / scale, r2 / scale,
                             (r5 + (fy * r4 + fx * r3) / fz) / scale};
        if (!array_all_finite(row, n) || !array_all_finite(b, 4)) {
            fallback[k] = 1;
            continue;
        }
        /* the CoM relative to the region's offset o_xy + (r_4, -r_3) / F_z */
        const double px = (xy[2 * k] - origin[0]) - r4 / fz;
        const double py = (xy[2 * k + 1] - origin[1]) + r3 / fz;
        PairSystem s;
        long passes = 0, factors = 0, pivots = 0;
        pair_system_init(&s, system, fz > 0.0 ? positive : negative, b, n, l_scale, &passes,
                         &factors);
        TraceResult trace;
        memset(&trace, 0, sizeof trace);
        const double *vertices = NULL;
        Py_ssize_t vertex_count = 0;
        int status, checked, measured;
        double distance = 0.0;
        const int tried = gate.on && library != NULL;
        if (library != NULL) library->clock += 1;
        /* where the library looks for a chain: what the system depends on (M on
         * q = F_xy / F_z alone, b also on F_z through the robust shift and on the height
         * through w_0), weighted by how much each moves the region's bases */
        const double near[4] = {qx, qy, NEAR_LOAD * fz / weight, NEAR_HEIGHT * key[3]};
        if (!pair_chain(&s, near, fz > 0.0, max_pivots, library, gate.on, work, px, py, min_edge, max_vertex, &measured, &distance, &status,
                        &vertices, &vertex_count, &trace, &checked, &pivots))
            return 0;
        counts[checked] += 1;
        counts[3] += pivots;
        if (tried) gate_record(&gate, pivots, passes, trace.pivots, checked == 0);
        if (measured) {
            out[k] = distance;
        } else if (status == TRACE_EMPTY) {              /* no CoM balances it */
            out[k] = -HUGE_VAL;
        } else {
            int on_chain = 0;
            if (status == TRACE_CLOSED && vertex_count >= 3) {
                double largest = 0.0;
                for (Py_ssize_t i = 0; i < 2 * vertex_count; ++i)
                    if (fabs(vertices[i]) > largest) largest = fabs(vertices[i]);
                if (!(largest > max_vertex))
                    on_chain = chain_distance(vertices, vertex_count, px, py, min_edge,
                                              &out[k]);
            }
            fallback[k] = !on_chain;
        }
        free(trace.vertices);
        free(trace.bases);
    }
    return 1;
}

/* the three arrays that give a stance's wrenches, shape-checked: V (6, n) the generators,
 * 1 <= n <= TRACE_MAX_COLUMNS, robust (6,) the robust shift, origin (3,) the moments'
 * origin; 1, or 0 with a ValueError naming the array. *got: the views held (release
 * them either way). */
int wrench_views(PyObject *const objects[], Py_buffer views[], int *got, Py_ssize_t *n)
{
    if (!array_view(objects[0], "V", ARRAY_FLOAT64, 2, 6, ARRAY_ANY, 0, &views[0], NULL, n))
        return 0;
    *got = 1;
    if (*n < 1 || *n > TRACE_MAX_COLUMNS) {
        PyErr_SetString(PyExc_ValueError, "V: expected shape (6, n), 1 <= n <= 100000");
        return 0;
    }
    if (!array_view(objects[1], "robust", ARRAY_FLOAT64, 1, 6, 0, 0, &views[1], NULL, NULL))
        return 0;
    *got = 2;
    if (!array_view(objects[2], "origin", ARRAY_FLOAT64, 1, 3, 0, 0, &views[2], NULL, NULL))
        return 0;
    *got = 3;
    return 1;
}

/* a batch's CoMs (n, 2 or 3) and accelerations (n, 3) as float64 C-contiguous views, for
 * a caller that leaves every other batch to the Python path (which raises the field's
 * ValueError): 1 with *n, *width set, or 0 with no error set. *got: the views held
 * (release them either way). */
int batch_views(PyObject *coms, PyObject *accelerations, Py_buffer views[], int *got,
                Py_ssize_t *n, Py_ssize_t *width)
{
    if (!array_float64_or_fallback(coms, &views[0])) return 0;
    *got = 1;
    if (!array_float64_or_fallback(accelerations, &views[1])) return 0;
    *got = 2;
    if (views[0].ndim != 2 || views[1].ndim != 2) return 0;
    *n = views[0].shape[0];
    *width = views[0].shape[1];
    return (*width == 2 || *width == 3) && views[1].shape[0] == *n
           && views[1].shape[1] == 3;
}

PyObject *dynamic_pair_margins(PyObject *self, PyObject *args)
{
    PyObject *objects[8] = {NULL, NULL, NULL, NULL, NULL, NULL, NULL, Py_None};
    double mass, weight, free_fall, max_vertex, min_edge;
    long max_pivots;
    int warm;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOddOOldddOOp|O", &objects[0], &objects[1], &objects[2],
                          &mass, &weight, &objects[3], &objects[4], &max_pivots, &free_fall,
                          &max_vertex, &min_edge, &objects[5], &objects[6], &warm,
                          &objects[7]))
        return NULL;
    if (!(mass > 0.0) || !isfinite(mass) || !(weight > 0.0) || !isfinite(weight)
        || !(free_fall >= 0.0) || !(max_vertex > 0.0) || !(min_edge >= 0.0)
        || max_pivots < 1 || max_pivots > TRACE_MAX_PIVOTS) {
        PyErr_SetString(PyExc_ValueError,
                        "mass, weight, max_pivots, free_fall, max_vertex, min_edge: out of range");
        return NULL;
    }
    Py_buffer views[8];
    Py_ssize_t n = 0, count = 0;
    int got = 0;
    PyObject *result = NULL;
    if (!wrench_views(objects, views, &got, &n)) goto release;
    if (!array_view(objects[3], "xy", ARRAY_FLOAT64, 2, ARRAY_ANY, 2, 0, &views[3], &count,
                    NULL))
        goto release;
    got = 4;
    if (!array_view(objects[4], "keys", ARRAY_FLOAT64, 2, count, 4, 0, &views[4], NULL, NULL))
        goto release;
    got = 5;
    if (!array_view(objects[5], "out", ARRAY_FLOAT64, 1, count, 0, ARRAY_WRITABLE, &views[5],
                    NULL, NULL))
        goto release;
    got = 6;
    if (!array_view(objects[6], "fallback", ARRAY_BOOL, 1, count, 0, ARRAY_WRITABLE,
                    &views[6], NULL, NULL))
        goto release;
    got = 7;
    if (objects[7] != Py_None) {
        if (!array_view(objects[7], "library", ARRAY_INT64, 1, PAIR_LIBRARY_WORDS, 0,
                        ARRAY_WRITABLE, &views[7], NULL, NULL))
            goto release;
        got = 8;
        /* read as a ChainLibrary (doubles and int64s): a buffer at an odd address is
         * refused, not read misaligned */
        if ((uintptr_t)views[7].buf % sizeof(int64_t) != 0) {
            PyErr_SetString(PyExc_ValueError, "library: must be 8-byte aligned "
                            "(kernel.pair_library makes one)");
            goto release;
        }
    }
    static const char *const inputs[5] = {"V", "robust", "origin", "xy", "keys"};
    for (int i = 0; i < 5; ++i)
        if (!array_finite((const double *)views[i].buf,
                          views[i].len / (Py_ssize_t)sizeof(double), inputs[i]))
            goto release;
    {
        /* the system (4, n) and both signs of L (2, n): rows 0-2 and L are shared */
        double *system = (double *)malloc((size_t)(8 * n) * sizeof(double));
        /* the chain library: the caller's, else (for more than one pair) the call's own */
        ChainLibrary *library = NULL, *own = NULL;
        if (warm && got == 8) library = (ChainLibrary *)views[7].buf;
        else if (warm && count > 1) library = own = (ChainLibrary *)calloc(1, sizeof *own);
        PairWalk *work = (PairWalk *)malloc(sizeof(PairWalk));
        if (system == NULL || work == NULL || (warm && count > 1 && library == NULL)) {
            free(system);
            free(own);
            free(work);
            PyErr_NoMemory();
            goto release;
        }
        /* regions traced, checked warm, repaired; pivots */
        Py_ssize_t counts[4] = {0, 0, 0, 0};
        /* every view stays held; the loop touches no Python object (_gil.h) */
        PyThreadState *released = gil_release((double)count * (double)n * 64.0);
        int done = pair_loop((const double *)views[0].buf, n, (const double *)views[1].buf,
                             (const double *)views[2].buf, mass, weight,
                             (const double *)views[3].buf, (const double *)views[4].buf, count,
                             max_pivots, free_fall, max_vertex, min_edge, system, library,
                             work,
                             (double *)views[5].buf, (unsigned char *)views[6].buf, counts);
        gil_take(released);
        free(system);
        free(own);
        free(work);
        if (!done) {
            PyErr_NoMemory();
            goto release;
        }
        result = Py_BuildValue("(nnnn)", counts[1], counts[2], counts[0], counts[3]);
    }
release:
    array_release(views, got);
    return result;
}

/* ------------------------------------------------------------------ pair_keys() */
const char dynamic_pair_keys_doc[] =
"pair_keys(coms, accelerations, max_acceleration, xy, keys, invalid, moving)\n"
"    -> None | (valid, moving, equal_rows, distinct)\n\n"
"model.answer's per-point classification of a batch with accelerations, in one pass:\n"
"coms (n, 3) and accelerations (n, 3) C-contiguous float64 (else None). invalid[i]\n"
"(n,) bool: a coordinate of com i or of its acceleration is NaN or inf or an |a| is\n"
"beyond max_acceleration [m/s^2] (status INVALID_COM); moving[i] (n,) bool: valid and\n"
"its acceleration is not zero; xy[i] (n, 2): the CoM's xy (every row);\n"
"keys (n, 4): the moving rows' region keys in order, (a_x, a_y, a_z, height), height 0\n"
"without a horizontal acceleration (dynamic.region_keys). valid, moving: how many;\n"
"equal_rows: every valid row's acceleration equals (==) the first valid one's;\n"
"distinct: no two moving keys are equal (==, every column).";

/* lexicographic order of two keys (finite: a strict weak order whose ties are ==) */
static int compare_keys(const void *a, const void *b)
{
    const double *x = (const double *)a, *y = (const double *)b;
    for (int c = 0; c < 4; ++c) {
        if (x[c] < y[c]) return -1;
        if (x[c] > y[c]) return 1;
    }
    return 0;
}

/* 1 when no two of the count keys (count, 4) are equal, 0 when two are, -1 out of memory */
static int keys_distinct(const double *keys, Py_ssize_t count)
{
    if (count < 2) return 1;
    double *sorted = (double *)malloc((size_t)(4 * count) * sizeof(double));
    if (sorted == NULL) return -1;
    memcpy(sorted, keys, (size_t)(4 * count) * sizeof(double));
    qsort(sorted, (size_t)count, 4 * sizeof(double), compare_keys);
    int distinct = 1;
    for (Py_ssize_t i = 1; i < count && distinct; ++i)
        distinct = compare_keys(sorted + 4 * (i - 1), sorted + 4 * i) != 0;
    free(sorted);
    return distinct;
}

PyObject *dynamic_pair_keys(PyObject *self, PyObject *args)
{
    PyObject *coms_object, *accelerations_object, *objects[4];
    double max_acceleration;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOdOOOO", &coms_object, &accelerations_object,
                          &max_acceleration, &objects[0], &objects[1], &objects[2],
                          &objects[3]))
        return NULL;
    Py_buffer views[6];
    int got = 0;
    Py_ssize_t n = 0, width = 0;
    PyObject *result = NULL;
    if (!batch_views(coms_object, accelerations_object, views, &got, &n, &width)
        || width != 3 || !(max_acceleration >= 0.0))
        goto none;
    if (!array_view(objects[0], "xy", ARRAY_FLOAT64, 2, n, 2, ARRAY_WRITABLE, &views[2], NULL,
                    NULL))
        goto release;
    got = 3;
    if (!array_view(objects[1], "keys", ARRAY_FLOAT64, 2, n, 4, ARRAY_WRITABLE, &views[3],
                    NULL, NULL))
        goto release;
    got = 4;
    if (!array_view(objects[2], "invalid", ARRAY_BOOL, 1, n, 0, ARRAY_WRITABLE, &views[4],
                    NULL, NULL))
        goto release;
    got = 5;
    if (!array_view(objects[3], "moving", ARRAY_BOOL, 1, n, 0, ARRAY_WRITABLE, &views[5],
                    NULL, NULL))
        goto release;
    got = 6;
    {
        const double *coms = (const double *)views[0].buf;
        const double *accelerations = (const double *)views[1].buf;
        double *xy = (double *)views[2].buf, *keys = (double *)views[3].buf;
        unsigned char *invalid = (unsigned char *)views[4].buf;
        unsigned char *move = (unsigned char *)views[5].buf;
        const double *first = NULL;
        Py_ssize_t valid = 0, moving = 0;
        int equal_rows = 1;
        for (Py_ssize_t i = 0; i < n; ++i) {
            const double *c = coms + 3 * i, *a = accelerations + 3 * i;
            xy[2 * i] = c[0];
            xy[2 * i + 1] = c[1];
            invalid[i] = 0;
            move[i] = 0;
            /* model.answer: finite CoM, finite acceleration within the bound */
            if (!(isfinite(c[0]) && isfinite(c[1]) && isfinite(c[2])
                  && fabs(a[0]) <= max_acceleration && fabs(a[1]) <= max_acceleration
                  && fabs(a[2]) <= max_acceleration)) {
                invalid[i] = 1;
                continue;
            }
            ++valid;
            if (first == NULL) first = a;
            else if (a[0] != first[0] || a[1] != first[1] || a[2] != first[2]) equal_rows = 0;
            if (a[0] == 0.0 && a[1] == 0.0 && a[2] == 0.0) continue;     /* static */
            move[i] = 1;
            double *key = keys + 4 * moving++;
            key[0] = a[0];
            key[1] = a[1];
            key[2] = a[2];
            key[3] = a[0] != 0.0 || a[1] != 0.0 ? c[2] : 0.0;
        }
        const int distinct = keys_distinct(keys, moving);
        if (distinct < 0) {
            PyErr_NoMemory();
            goto release;
        }
        result = Py_BuildValue("(nnii)", valid, moving, equal_rows, distinct);
        goto release;
    }
none:
    Py_INCREF(Py_None);
    result = Py_None;
release:
    array_release(views, got);
    return result;
}
