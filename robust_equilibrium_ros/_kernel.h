/*
 * _kernel.h: what the _kernel module's C files share: their enums and limits (exported as
 * module constants by _kernel.c, which kernel.py builds its enums from), the tracer's C
 * entry (_tracer.c) and the Python entry points that the method table in _kernel.c lists.
 *
 * One file per job (Del Prete, Tonneau, Mansard, ICRA 2016):
 *   _kernel.c         the module: method table, constants, trace() (the tracer's entry)
 *   _arrays.c         the argument checks of every entry (_arrays.h)
 *   _tracer.c         the boundary of { L beta : M beta = b, beta >= 0 } (pp, eq. 3);
 *                     its state and basis in _tracer_basis.h (its LU step in _lu.h),
 *                     its reduced costs and pricing in _tracer_pricing.h
 *   _distances.c      exact signed distances to a polygon (_distances.h)
 *   _stance.c         a stance's set-up: pp's system, raw arrays (or a ContactSet's
 *                     frames) -> polygon
 *   _stance_model.c   the stance, polygon and model objects around _stance.c's polygon
 *   _stance_frames.c  a stance's checks and contact frames (ContactSet's, in one call)
 *   _stance_tables.c  a traced chain -> the polygon's ring and tables; qf's hull
 *   _dual_simplex.c   IPR's LP (9), the warm dual simplex (Section III-A)
 *   _ipr_kernel.c     IPR's bookkeeping: Y_out's clip, the chord rule, the CoM tests
 *   _margin_kernel.c  the force-margin LP of many CoMs (force_margin.py)
 *   _dynamic.c        the margins of (CoM, acceleration) pairs, one region each (dynamic.py)
 *   _pair_chain.c     a pair's vertex chain from its bases; the check of a warm chain
 *   _dynamic_region.c the region of one acceleration as polygon tables; a batch's one
 *                     acceleration (dynamic.py)
 *   _force_qp.c       contact_forces' QP (dense active set) (force_qp.py)
 *   _force_check.c    its re-check and the pyramids' faces (force_qp.py)
 *   _force_problem.c  the QP of one stance as a C-owned object (kernel.ForceQP)
 * Validated inputs and the Python twins: robust_equilibrium_ros/kernel.py, the tests.
 */
#ifndef ROBUST_EQUILIBRIUM_KERNEL_H
#define ROBUST_EQUILIBRIUM_KERNEL_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "_arrays.h"

#include <math.h>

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

#define M_PI_VALUE 3.141592653589793238462643383280
/* [rad] the first generator's angle: phi_j = GENERATOR_PHASE + 2 pi j / m (cones.py) */
#define GENERATOR_PHASE (0.25 * M_PI_VALUE)

/* ------------------------------------------------------------------ _tracer.c */
enum {
    TRACE_CLOSED = 0,        /* bounded: the chain is the whole boundary */
    TRACE_OPEN = 1,          /* the chain ends in a ray */
    TRACE_RAY_AT_START = 2,  /* unbounded in the start direction: only a ray */
    TRACE_EMPTY = 3,         /* M beta = b, beta >= 0 has no solution */
    TRACE_JOINED = 4,        /* tracer_run_bases: the sweep met a basis of its stop set */
    TRACE_PIVOT_LIMIT = -1,
    TRACE_SINGULAR = -2,
    TRACE_LOST_FEASIBILITY = -3
};
/* trace()'s bounds on M (p, n) and on max_pivots */
#define TRACE_MAX_ROWS 6
#define TRACE_MAX_COLUMNS 100000
#define TRACE_MAX_PIVOTS 10000000L
typedef struct {
    int status;                  /* TRACE_* */
    double *vertices;            /* (count, 2), malloc'ed: the caller frees it */
    Py_ssize_t count;
    double ray[2];
    long pivots, passes;
    Py_ssize_t *bases;           /* NULL, or (count, p) malloc'ed (tracer_run_bases) */
    Py_ssize_t joined;           /* TRACE_JOINED: which stop basis the chain ends on */
} TraceResult;
/* Trace from direction (dx, dy) != 0; M (p, n) row-major, L (2, n), b (p,), all finite,
 * 1 <= p <= 6 (checked by the caller). 0 when out of memory (no exception set: it runs
 * without the GIL, the caller raises MemoryError), else 1 and *out filled. M and b are
 * copied first, L is read in place. */
int tracer_run(const double *M, const double *L, const double *b, int p, Py_ssize_t n,
               double dx, double dy, long max_pivots, TraceResult *out);
/* tracer_run with the GIL released around it when the work is worth it; the caller holds
 * the GIL and keeps M, L and b alive */
int tracer_run_released(const double *M, const double *L, const double *b, int p,
                        Py_ssize_t n, double dx, double dy, long max_pivots, TraceResult *out);
/* tracer_run, and with with_bases != 0 also out->bases: per chain vertex the basis (p
 * column indices; n + i is row i's artificial, +-e_i with the sign that makes b_i >= 0)
 * of the vertex's latest record, which is optimal at the normal of the edge leaving it
 * (the warm start of _pair_chain.c). The caller frees it (when not NULL). warm_basis:
 * NULL, or a basis to start from instead of phase 1 where it is primal feasible (best
 * one optimal at the start direction: then the sweep starts at once). stop: NULL, or
 * stop_count bases (p sorted indices each): the sweep ends (TRACE_JOINED, out->joined)
 * when a vertex after the first is recorded with one of them (with_bases only). */
int tracer_run_bases(const double *M, const double *L, const double *b, int p, Py_ssize_t n,
                     double dx, double dy, long max_pivots, int with_bases,
                     const Py_ssize_t *warm_basis, const Py_ssize_t *stop,
                     Py_ssize_t stop_count, TraceResult *out);

/* ------------------------------------------------------------------ _distances.c */
PyObject *kernel_signed_distance(PyObject *self, PyObject *args);
extern const char kernel_signed_distance_doc[];

/* ------------------------------------------------------------------ _stance.c */
/* stance_polygon's answer codes */
enum {
    STANCE_POLYGON = 0,    /* the polygon's tables are in the buffer */
    STANCE_EMPTY = 1,      /* no CoM allows equilibrium */
    STANCE_CHAIN = 2,      /* a chain without area (segment, point): polygon.py builds it */
    STANCE_TRACE = 3,      /* unbounded or numerical trouble: tracing.py traces M, L, b */
    STANCE_NOT_FLAT = 4    /* qf refuses the stance */
};
/* stance_polygon's modes */
enum { STANCE_PP_INNER = 0, STANCE_PP_OUTER = 1, STANCE_QF = 2 };
/* the bounds of a stance's set-up in C (more goes the general, Python way) */
#define STANCE_MAX_POINTS 100000
#define STANCE_MAX_GENERATORS 100000
#define STANCE_MAX_COLUMNS 10000000
/* [m] contact coordinates beyond this are refused (contacts.py) */
#define MAX_COORDINATE 1e6
/* emax beyond this many weights is refused (wrench.py) */
#define MAX_EMAX_PER_WEIGHT 1e6
/* [m] the moments' origin: the points' mean rounded to a multiple of this (wrench.py) */
#define ORIGIN_GRID 8.0
/* [m] a traced vertex farther out means an unbounded region traced as bounded
 * (tracing.py) */
#define MAX_VERTEX_DISTANCE 1e4
/* a trace gives up after this many pivots per column (plus 1000) (tracing.py) */
#define PIVOTS_PER_COLUMN 4
/* polygon.py's tables of a closed ring v (count, 2) whose edges (count, 2) and lengths
 * (count,) are known, into out (14 count doubles, one table after the other): vertices
 * (count, 2), unit outward normals (count, 2), offsets (count,), boundary pieces
 * (count, 6), rows (count, 3) = (normal, -offset); shared by stance_polygon and
 * dynamic_region so that both build them with the same operations */
void ring_tables(const double *v, Py_ssize_t count, const double *edges,
                 const double *lengths, double *out);
/* _stance_tables.c: polygon.py's _closed_polygon on a chain (count, 2), first half, into
 * v (count points) with the ring's edges and lengths in work (3 count); its vertex count,
 * 0 for a chain without area. hull.py's convex_hull of k points' xy (stride 3) into out
 * (2 k points), order (k) its scratch; its vertex count. */
Py_ssize_t compact_ring(const double *chain, Py_ssize_t count, double *v, double *work);
Py_ssize_t convex_hull(const double *points, Py_ssize_t k, Py_ssize_t *order, double *out);
PyObject *kernel_support_system(PyObject *self, PyObject *args);
PyObject *kernel_stance_polygon(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
extern const char kernel_support_system_doc[];
extern const char kernel_stance_polygon_doc[];
PyObject *kernel_stance_polygon_framed(PyObject *self, PyObject *const *args,
                                       Py_ssize_t nargs);
extern const char kernel_stance_polygon_framed_doc[];
/* stance_polygon of the node's frame bytes (the arguments of stance_model_values before
 * linearization and started): its answer, or NULL with an error */
PyObject *stance_polygon_values(PyObject *const *args);
/* ------------------------------------------------------------------ _stance_model.c */
PyObject *kernel_stance_objects(PyObject *self, PyObject *args);
extern const char kernel_stance_objects_doc[];
PyObject *kernel_stance_model(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
extern const char kernel_stance_model_doc[];
PyObject *kernel_stance_model_framed(PyObject *self, PyObject *const *args,
                                     Py_ssize_t nargs);
PyObject *kernel_stance_model_values(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
extern const char kernel_stance_model_values_doc[];
extern const char kernel_stance_model_framed_doc[];
/* ------------------------------------------------------------------ _stance_frames.c */
/* a stance's raw arrays as stance_check holds them (release with stance_release) */
typedef struct {
    Py_buffer views[4];          /* points, normals, friction (if an array), tangents */
    int held[4];
    Py_ssize_t k;
    double friction_value, mass, gravity;
    Py_ssize_t shape[2];         /* the (k, 3) shape of stance_check_values' views */
} StanceInput;
/* ContactSet's checks of the raw arguments, in its order with its messages: 1, 0 with a
 * ValueError set, -1 when an argument is no float64 C-contiguous array or plain number
 * (the Python path converts it) */
int stance_check(StanceInput *in, PyObject *points, PyObject *normals, PyObject *friction,
                 PyObject *mass, PyObject *tangents, PyObject *gravity);
/* the checked stance's frames into out (13 k doubles: points, unit normals, tangents,
 * bitangents (k, 3), friction (k,)); 0 with a ValueError (a tangent along its normal) */
int stance_frames(const StanceInput *in, double *out);
/* stance_check of points, normals, tangents given as values[0:9 k] ((k, 3) each, one
 * after the other: the node's stance reader's frames), with friction, mass and gravity
 * as stance_check takes them */
int stance_check_values(StanceInput *in, const double *values, Py_ssize_t k,
                        PyObject *friction, PyObject *mass, PyObject *gravity);
void stance_release(StanceInput *in);
PyObject *kernel_contact_set(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
extern const char kernel_contact_set_doc[];

/* ------------------------------------------------------------------ _dual_simplex.c */
enum { SIMPLEX_OPTIMAL = 0, SIMPLEX_INFEASIBLE = 1, SIMPLEX_GAVE_UP = 2 };
/* LP (9) in the dense form has n = 4 free variables; a little room for other uses */
#define SIMPLEX_MAX_VARIABLES 16
#define SIMPLEX_MAX_PIVOTS 1000000
PyObject *ipr_dual_simplex(PyObject *self, PyObject *args);
extern const char ipr_dual_simplex_doc[];

/* ------------------------------------------------------------------ _ipr_kernel.c */
enum { CLIP_ALONG = 0, CLIP_TOUCH = 1, CLIP_ALL_OUTSIDE = 2, CLIP_CUT = 3 };
/* the half-plane a Y_out edge lies on; a smaller value is better known */
enum { EDGE_REAL = 0, EDGE_TOUCHED = 1, EDGE_BOX = 2 };
PyObject *ipr_clip_outer(PyObject *self, PyObject *args);
PyObject *ipr_chord_region(PyObject *self, PyObject *args);
PyObject *ipr_beyond_bounds(PyObject *self, PyObject *args);
PyObject *ipr_settle(PyObject *self, PyObject *args);
extern const char ipr_clip_outer_doc[];
extern const char ipr_chord_region_doc[];
extern const char ipr_beyond_bounds_doc[];
extern const char ipr_settle_doc[];

/* ------------------------------------------------------------------ _margin_kernel.c */
enum { MARGIN_OPTIMAL = 0, MARGIN_UNBOUNDED_BELOW = 1, MARGIN_GAVE_UP = 2,
       MARGIN_NOT_FINITE = 3 };
#define MARGIN_MAX_PIVOTS 1000000
PyObject *margin_state(PyObject *self, PyObject *args);
PyObject *margin_state_basis(PyObject *self, PyObject *args);
PyObject *margin_state_wrenches(PyObject *self, PyObject *args);
PyObject *margin_state_coms(PyObject *self, PyObject *args);
extern const char margin_state_doc[], margin_state_basis_doc[], margin_state_wrenches_doc[],
    margin_state_coms_doc[];

/* ------------------------------------------------------------------ _dynamic.c */
/* the exact margins of (CoM, acceleration) pairs, one dynamic region each */
PyObject *dynamic_pair_margins(PyObject *self, PyObject *args);
/* views of V (6, n), robust (6,), origin (3,), shape-checked (dynamic_pair_margins and
 * dynamic_region take them alike): 1, or 0 with a ValueError; *got views held */
int wrench_views(PyObject *const objects[], Py_buffer views[], int *got, Py_ssize_t *n);
/* a batch's CoMs (n, 2|3) and accelerations (n, 3) as float64 views (dynamic_pair_keys
 * and dynamic_batch_acceleration): 1, or 0 for the Python path (no error set) */
int batch_views(PyObject *coms, PyObject *accelerations, Py_buffer views[], int *got,
                Py_ssize_t *n, Py_ssize_t *width);
extern const char dynamic_pair_margins_doc[];
/* the chain library of dynamic_pair_margins (_dynamic.c's ChainLibrary): the chains of
 * bases of the last PAIR_LIBRARY_SLOTS regions with at most PAIR_LIBRARY_VERTICES
 * vertices, kept by the caller across calls as PAIR_LIBRARY_WORDS int64 words */
#define PAIR_LIBRARY_SLOTS 64
#define PAIR_LIBRARY_VERTICES 64
#define PAIR_LIBRARY_WORDS \
    (PAIR_LIBRARY_SLOTS * (4 + 3 + 4 * PAIR_LIBRARY_VERTICES) + 4)
/* model.answer's classification of a batch with accelerations and its pairs' keys */
PyObject *dynamic_pair_keys(PyObject *self, PyObject *args);
extern const char dynamic_pair_keys_doc[];
/* ------------------------------------------------------------------ _pair_chain.c */
/* one pair's region system { L beta : M beta = b, beta >= 0 }, M (4, n), L (2, n), and
 * the tracer's tolerances for it */
typedef struct {
    const double *M, *L, *b;
    Py_ssize_t n;
    double feasibility_tol, noise_tol;
    long *passes;        /* += the check's passes over the columns (its cost) */
    long *factors;       /* += the bases it factorized (its cost) */
} PairSystem;
/* l_scale: max |L| (pair_l_scale: the same for both signs of L, so once per call) */
void pair_system_init(PairSystem *s, const double *M, const double *L, const double *b,
                      Py_ssize_t n, double l_scale, long *passes, long *factors);
double pair_l_scale(const double *L, Py_ssize_t n);
/* vertices (count, 2) from the bases (count, 4) (tracer_run_bases' numbering), each from
 * a fresh factorization of its sorted basis; 0 when one is invalid, singular or
 * infeasible */
int pair_chain_vertices(const PairSystem *s, const Py_ssize_t *bases, Py_ssize_t count,
                        double *vertices);
/* a sorted basis' factorization: P B = L U (L unit lower, below the diagonal), row i of
 * P B is row perm[i] of B */
typedef struct {
    Py_ssize_t column[4];
    double lu[16];
    int perm[4];
    int feasible;        /* factorized, and its vertex primal feasible */
} PairFactor;
/* where a chain that failed the check lets the tracer start (tracer_run_bases' warm
 * basis): when found, the basis of its vertex `at`, optimal at (dx, dy); broken: the
 * first vertex whose basis fails (-1: none, or the chain is not convex) */
typedef struct {
    int found;
    Py_ssize_t basis[4];
    double dx, dy;
    Py_ssize_t at, broken;
} PairStart;
/* the longest chain pair_chain_check takes */
#define PAIR_CHAIN_MAX 256
/* the check's and the walk's work: the candidate chain's factorizations and vertices
 * (known: computed), the walked chain, a trace piece's stop set */
typedef struct {
    PairFactor factors[PAIR_CHAIN_MAX];
    double vertices[2 * PAIR_CHAIN_MAX];
    unsigned char known[PAIR_CHAIN_MAX];
    Py_ssize_t out[4 * PAIR_CHAIN_MAX];
    double out_vertices[2 * PAIR_CHAIN_MAX];
    Py_ssize_t stop[4 * PAIR_CHAIN_MAX], stop_index[PAIR_CHAIN_MAX];
} PairWalk;
/* 1 when the chain of bases (count, 4) is exactly this system's region, its vertices in
 * w->vertices (count, 2); 0 otherwise, with start->broken the first vertex that fails
 * and, where found, the basis two vertices before it as the tracer's start (it skips
 * phase 1 and 2). count <= PAIR_CHAIN_MAX. */
int pair_chain_check(const PairSystem *s, const Py_ssize_t *bases, Py_ssize_t count,
                     PairWalk *w, PairStart *start, int fresh);
/* Edge a -> b of a counter-clockwise chain and the point (px, py): *violation, how far
 * the point lies beyond the edge's line (> 0 outside), *gap, its distance to the segment
 * [m]; 0 when the edge is not longer than min_edge. The one arithmetic of a pair's
 * margin (_dynamic.c's chain_distance and _pair_chain.c's local check: the same bits). */
static inline int pair_edge_value(const double *a, const double *b, double px, double py,
                                  double min_edge, double *violation, double *gap)
{
    const double ex = b[0] - a[0], ey = b[1] - a[1];
    const double length = hypot(ex, ey);
    if (!(length > min_edge)) return 0;
    const double ux = ex / length, uy = ey / length;
    const double rx = px - a[0], ry = py - a[1];
    /* outward normal of a counter-clockwise edge (u_x, u_y) is (u_y, -u_x) */
    *violation = rx * uy - ry * ux;
    double along = rx * ux + ry * uy;
    along = along > 0.0 ? along : 0.0;
    along = along < length ? along : length;
    /* hypot, not a sum of squares: a CoM 1e200 m out is that far, not inf */
    *gap = hypot(rx - along * ux, ry - along * uy);
    return 1;
}
/* The signed distance [m] of (px, py) to the closed counter-clockwise chain v (count >= 3)
 * (+ inside: the least slack over its edges; outside: minus the distance to the nearest
 * edge segment), the bits of pair_edge_value's max/min over every edge, with hypot only on
 * the edges that can give them; critical (count, may be NULL) marks those edges. 0 where
 * an edge is not longer than min_edge. */
int pair_chain_distance(const double *v, Py_ssize_t count, double px, double py,
                        double min_edge, double *distance, unsigned char *critical);
/* The signed distance of (px, py) to the region, from the chain of bases (count, 4)
 * without checking every vertex's optimality (_pair_chain.c's local check): 1 with
 * *distance when every vertex is feasible, the chain convex within max_vertex, and the
 * edges that give the distance (and their neighbours) pass (b); else 0, w->known left for
 * pair_chain_check(..., fresh = 0). fresh = 0: w->known is this candidate's already. */
int pair_chain_local(const PairSystem *s, const Py_ssize_t *bases, Py_ssize_t count,
                     PairWalk *w, double px, double py, double min_edge, double max_vertex,
                     double *distance, int fresh);
/* Only a start for the tracer from the chain (its first vertices, pair_chain_check's
 * rule): 1 when found. */
int pair_chain_start(const PairSystem *s, const Py_ssize_t *bases, Py_ssize_t count,
                     PairWalk *w, PairStart *start);
/* The candidate chain walked from vertex `first` (feasible, optimal at the normal of its
 * edge to the next): each vertex whose basis is feasible and optimal at its edge's normal
 * is kept; across a break the region is traced from the vertex before (tracer_run_bases
 * with the rest of the chain as its stop set) until the sweep records a basis of the
 * chain again. 1: the walked chain (*length bases in w->out, vertices from their bases
 * in w->out_vertices) is this region; 0: a piece went all the way round, *trace is the
 * whole region (the caller frees it); -1: no chain (trace it); -2: out of memory.
 * w->known must be that of this candidate (pair_chain_check, or zeroed). */
int pair_chain_walk(const PairSystem *s, const Py_ssize_t *bases, Py_ssize_t count,
                    Py_ssize_t first, long max_pivots, PairWalk *w, Py_ssize_t *length,
                    long *pivots, TraceResult *trace);
/* ------------------------------------------------------------------ _dynamic_region.c */
/* the region of one acceleration as a polygon's tables; a batch's one acceleration */
PyObject *dynamic_region(PyObject *self, PyObject *args);
PyObject *dynamic_batch_acceleration(PyObject *self, PyObject *args);
extern const char dynamic_region_doc[];
extern const char dynamic_batch_acceleration_doc[];
/* ------------------------------------------------------------------ _force_qp.c */
/* the minimum-norm contact forces of one CoM, a dense active-set QP; the pyramids' faces */
enum { FORCE_QP_OPTIMAL = 0, FORCE_QP_INFEASIBLE = 1, FORCE_QP_GAVE_UP = 2 };
#define FORCE_QP_MAX_POINTS 256     /* the Gram factor is (3k)^2 doubles: 4.7 MB at most */
#define FORCE_QP_MAX_ITERATIONS 10000000L
#define FORCE_QP_REFINES 3          /* recomputations of x from its active rows, at most */
/* the force problem's four arrays (arms, faces, wrench, offsets) viewed and shape-checked,
 * and their finiteness: force_check's (_force_problem.c) */
int force_problem_views(PyObject *const objects[], Py_buffer views[], int *got,
                        Py_ssize_t *k, Py_ssize_t *rows);
int force_problem_finite(const Py_buffer views[], Py_ssize_t k, Py_ssize_t rows);
/* the re-check's three numbers and the pyramids' faces from the frames (_force_check.c),
 * shared with the C-owned problem of _force_problem.c */
void force_residuals(const double *arms, const double *faces, Py_ssize_t k, Py_ssize_t m,
                     const double *wrench, const double *offsets, const double *forces,
                     double out[3]);
int pyramid_faces(const double *n, const double *t1, const double *t2, const double *mu,
                  Py_ssize_t k, Py_ssize_t m, double *faces);
PyObject *force_problem(PyObject *self, PyObject *args);
PyObject *force_problem_frames(PyObject *self, PyObject *args);
PyObject *force_problem_arrays(PyObject *self, PyObject *args);
PyObject *force_problem_solve(PyObject *self, PyObject *args);
PyObject *force_problem_static(PyObject *self, PyObject *args);
PyObject *force_problem_warm(PyObject *self, PyObject *args);
PyObject *force_check(PyObject *self, PyObject *args);
PyObject *force_faces(PyObject *self, PyObject *args);
extern const char force_faces_doc[];
extern const char force_problem_doc[], force_problem_frames_doc[], force_problem_arrays_doc[],
    force_problem_solve_doc[], force_problem_static_doc[], force_problem_warm_doc[];
extern const char force_check_doc[];

#endif
