/*
 * _force_qp.h: the dense active-set QP of contact_forces (_force_qp.c) as the C-owned
 * problem of _force_problem.c holds it: its rows (arms, faces, the normalized equality
 * rows E), one solve's scratch, and qp_run.
 */
#ifndef ROBUST_EQUILIBRIUM_FORCE_QP_H
#define ROBUST_EQUILIBRIUM_FORCE_QP_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>

typedef struct {
    int k, m, n;              /* points, faces per point, unknowns n = 3k */
    Py_ssize_t rows;          /* face rows k m */
    const double *arms;       /* (k, 3) [m] */
    const double *faces;      /* (k m, 3) inward normals */
    double *E;                /* (6, n) the equality rows, each of unit norm */
    double eb[6];             /* their right-hand sides (the wrench over the scale) */
    double enorm[6];          /* the norms the rows were divided by */
    double *lower;            /* (k m) n_ij . l_i over the scale */
    double *L;                /* (n, n) row-major: N^T N = L L^T in its q x q corner */
    double *x, *u, *v, *y, *r, *z, *e;
    double *inverse_diagonal; /* (n) 1 / L_ii */
    int *active;              /* (n) row ids: 0..5 equality, 6 + face row */
    unsigned char *is_active; /* (k m) */
    int q;                    /* active rows */
    double z_norm;            /* |z| of the last qp_directions */
    double violation;         /* scaled slack below which a face row is violated */
    double inverse_m;         /* 1 / m */
} ForceQP;

/* the method on qp (its rows set, its scratch zeroed, q = 0): the equalities, the warm
 * face rows (warm[0 .. warm_count - 1]), then the violated ones; FORCE_QP_OPTIMAL with x,
 * the active rows and their multipliers, FORCE_QP_INFEASIBLE or FORCE_QP_GAVE_UP (more
 * than limit steps, counted in *iterations, or a value not finite) */
int qp_run(ForceQP *qp, const int64_t *warm, Py_ssize_t warm_count, long limit,
           long *iterations);

#endif
