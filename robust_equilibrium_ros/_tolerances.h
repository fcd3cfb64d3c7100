/*
 * _tolerances.h: every tolerance of the C kernel, named once (relative ones are multiplied
 * by the scale their comment gives). Those a Python check shares (the geometry's and the
 * stance's) are exported by the _kernel module (module constants, read by kernel.py), so
 * that the Python twin uses the very same number.
 */
#ifndef ROBUST_EQUILIBRIUM_TOLERANCES_H
#define ROBUST_EQUILIBRIUM_TOLERANCES_H

/* ------------------------------------------------- geometry (shared with polygon.py) */
/* [m] vertices closer than this are one (polygon.py's MIN_EDGE_LENGTH) */
#define MIN_EDGE_LENGTH 1e-10
/* [rad] a vertex whose edges turn by less is a point on one straight edge (polygon.py's
 * MIN_TURN; the tracer's chain uses the same bound) */
#define MIN_TURN 1e-9
#define STRAIGHT_TURN MIN_TURN
/* below this a square of a coordinate difference may overflow: hypot instead */
#define SQUARE_SAFE 1e150

/* ------------------------------------------------- the stance (shared with contacts.py) */
/* a normal shorter than this is zero (contacts.py) */
#define MIN_NORMAL_NORM 1e-9
/* a given tangent with less than this left off its normal is parallel to it */
#define MIN_TANGENT_NORM 1e-6
/* the default tangent rule switches from n x e_y to n x e_x below this |n x e_y| */
#define TANGENT_RULE_SWITCH 1e-5
/* quasi-flat: n_z >= 1 / sqrt(1 + mu^2) - this (contacts.ContactSet.is_quasi_flat) */
#define QUASI_FLAT_SLACK 1e-12

/* ------------------------------------------------- the tracer (_tracer.c) */
/* relative to 1 + max |b|: a basic value below -this is lost feasibility */
#define TRACE_FEASIBILITY_TOL 1e-10
/* relative to the entering column's largest entry: a smaller one is no pivot */
#define TRACE_PIVOT_TOL 1e-9
/* an improving column has w . d > this |w|_1 + the noise (below EVENT_TURN, so that an
 * event's winner improves) */
#define TRACE_ANGLE_TOL 1e-11
/* relative to 1 + max |L|: a reduced cost |w|_1 below this never moves the point */
#define TRACE_FLAT_TOL 1e-10
/* relative to 1 + max |L|: the rounding level of w . d */
#define TRACE_NOISE_TOL 1e-13
/* relative to 1 + max |L|: chain vertices this close (per coordinate) are one */
#define TRACE_MERGE_TOL 1e-12
/* relative to the basis' largest entry: a smaller LU pivot means a singular basis */
#define TRACE_SINGULAR_TOL 1e-12
/* relative to 1 + the ratio: ratio-test ties (then the smallest basic index leaves) */
#define TRACE_RATIO_TIE 1e-12
/* relative to the column's largest entry: a smaller pivot element refactorizes */
#define TRACE_SMALL_PIVOT 1e-3
/* phase 1: a column enters when its reduced cost exceeds this (1 + |y|_1)(1 + |M_j|_1) */
#define TRACE_PHASE_ONE_PRICE 1e-11
/* phase 1: a real column replaces an artificial when |alpha_i| > this (1 + max |alpha|) */
#define TRACE_ARTIFICIAL_OUT 1e-9
/* [rad] how far past an event the direction turns, and at most (tan of the turn) */
#define EVENT_TURN 1e-9
#define MAX_EVENT_TURN 1e-3

/* ------------------------------------------------- the tracer's entry (_kernel.c) */
/* a start direction shorter than this is zero */
#define MIN_DIRECTION_NORM 1e-300

/* ------------------------------------------------- distances (_distances.c) */
/* relative: a piece's distance within this of the violation is the exact distance */
#define DISTANCE_BOUND_SLACK 1e-12

/* ------------------------------------------------- LP (9)'s dual simplex (_dual_simplex.c) */
/* relative to max(1, max |r|): a scaled slack above -this is feasible */
#define SIMPLEX_FEASIBILITY_TOL 1e-9
/* a multiplier or a ratio-test entry above this counts as positive */
#define SIMPLEX_POSITIVE_TOL 1e-12
/* relative to the largest ratio-test entry: a smaller pivot is near-singular */
#define SIMPLEX_SINGULAR_TOL 1e-9

/* ------------------------------------------------- IPR's helpers (_ipr_kernel.c) */
/* |det| of two chord normals below this: nearly parallel chords */
#define CHORD_PARALLEL_TOL 1e-12

/* ------------------------------------------------- the margin LP (_margin_kernel.c) */
/* a Gauss-Jordan pivot below this: a singular basis */
#define MARGIN_SINGULAR_TOL 1e-12
/* a basic beta above -this is optimal */
#define MARGIN_OPTIMALITY_TOL 1e-12
/* relative to |g_j| |d|: a slope above -this is no entering row, above -MARGIN_TINY_SLOPE
 * it is not even a candidate */
#define MARGIN_SLOPE_TOL 1e-9
#define MARGIN_TINY_SLOPE 1e-14
/* ratio-test ties; a step at most this is degenerate */
#define MARGIN_STEP_TIE 1e-15
/* relative to 1 + |lowest|: a cached vertex must beat the current one by this */
#define MARGIN_START_TIE 1e-12

/* ------------------------------------------------- the force QP (_force_qp.c) */
/* [N] a face row counts as violated below this slack (a tenth of force_qp.py's -1e-9 N
 * acceptance), and never below FORCE_QP_VIOLATION_FLOOR in units of the weight */
#define FORCE_QP_VIOLATION_N 1e-10
#define FORCE_QP_VIOLATION_FLOOR 1e-15
/* relative to its norm: a row whose part outside the active rows' span is this small is
 * linearly dependent on them */
#define FORCE_QP_DEPENDENT 1e-10
/* in units of the weight: a dependent equality is consistent when its residual is this
 * small */
#define FORCE_QP_EQUALITY 1e-12
/* relative to its row: a direction z this short is refined once before it is used */
#define FORCE_QP_REFINE_BELOW 1e-3
/* a warm row enters when its Cholesky pivot^2 exceeds this fraction of |row|^2 */
#define FORCE_QP_WARM_PIVOT 1e-12
/* the multipliers' ratio test: a coefficient r_j above this can leave */
#define FORCE_QP_RATIO_TOL 1e-14

#endif
