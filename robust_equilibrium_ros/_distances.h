/*
 * _distances.h: exact signed distances of CoMs to a convex polygon (_distances.c), for the
 * _kernel module's signed_distance and for the ros layer's result writer, which measures
 * a query's CoMs with the same loop.
 *
 * A region is its rows (e, 3) = (a_x, a_y, -b) with unit a, { c : a . c <= b }, and its
 * boundary pieces (q, 6) = (start x, start y, unit x, unit y, t_low, t_high).
 */
#ifndef ROBUST_EQUILIBRIUM_DISTANCES_H
#define ROBUST_EQUILIBRIUM_DISTANCES_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

/* What a region's distance tables stand for (polygon.py's SupportPolygon.distance_tables) */
enum {
    REGION_POLYGON = 0,      /* the rows and pieces */
    REGION_EMPTY = 1,        /* no point: distance -inf */
    REGION_WHOLE_PLANE = 2   /* every point: distance +inf */
};

/* Points measured together: the loop over the rows runs once per block */
#define DISTANCE_BLOCK 32

/* The region's rows in columns (a_x, a_y, -b), so that the per-point loop over them is a
 * plain vectorizable reduction; ax owns the one allocation (free(ax)). */
typedef struct {
    double *ax, *ay, *nb;
    Py_ssize_t e;
    int unit_normals;     /* every |a_x|, |a_y| <= 1: no violation of a finite point is NaN */
} Rows;

/* 0 with MemoryError set */
int rows_in_columns(const double *rows, Py_ssize_t e, Rows *out);

/* Check the region's arrays (rows (e, 3), pieces (q, 6)) once; 0 with a ValueError set. */
int check_region(const double *rows, Py_ssize_t e, const double *pieces, Py_ssize_t q,
                 int aligned);

/* out[l] = signed distance of (xs[l], ys[l]), l < count <= DISTANCE_BLOCK, to a region
 * that check_region accepted; positive inside. Touches no Python object. */
void block_distances(const Rows *rows, const double *pieces, Py_ssize_t q, int aligned,
                     const double *xs, const double *ys, int count, double *out);

#endif
