/*
 * _stance_tables: a traced chain -> the polygon's ring and tables, and qf's hull, in C99,
 * part of the _kernel extension module (declarations in _kernel.h). Used by _stance.c
 * (stance_polygon, stance_polygon_framed) and _dynamic_region.c (ring_tables), with
 * polygon.py's and hull.py's operations so that both paths give the same bits. No
 * third-party library.
 */
#include "_kernel.h"
#include "_tolerances.h"

#include <math.h>

/* The ring's edges v_{i+1} - v_i and their lengths; the shortest length. */
static double ring_edges(const double *v, Py_ssize_t count, double *edges, double *lengths)
{
    double shortest = HUGE_VAL;
    for (Py_ssize_t i = 0; i < count; ++i) {
        const Py_ssize_t j = i + 1 < count ? i + 1 : 0;
        edges[2 * i] = v[2 * j] - v[2 * i];
        edges[2 * i + 1] = v[2 * j + 1] - v[2 * i + 1];
        lengths[i] = hypot(edges[2 * i], edges[2 * i + 1]);
        if (lengths[i] < shortest) shortest = lengths[i];
    }
    return shortest;
}

/* polygon.py's _closed_polygon on the chain (count, 2), first half: rounding-level
 * duplicates merged, points on straight edges dropped, into v (room for count points),
 * the edges and lengths of the compacted ring left in work (3 count doubles: edges from
 * work, lengths from work + 2 count, for the chain's count). The vertex count
 * e, or 0 where the chain has no area (then polygon.py makes the segment or point). */
Py_ssize_t compact_ring(const double *chain, Py_ssize_t count, double *v, double *work)
{
    double *edges = work, *lengths = work + 2 * count;
    if (count < 3) return 0;
    memcpy(v, chain, (size_t)(2 * count) * sizeof(double));
    if (ring_edges(v, count, edges, lengths) <= MIN_EDGE_LENGTH) {
        Py_ssize_t kept = 1;             /* each vertex against its original predecessor */
        double previous[2] = {v[0], v[1]};
        for (Py_ssize_t i = 1; i < count; ++i) {
            const double x = v[2 * i], y = v[2 * i + 1];
            if (hypot(x - previous[0], y - previous[1]) > MIN_EDGE_LENGTH) {
                v[2 * kept] = x;
                v[2 * kept + 1] = y;
                kept += 1;
            }
            previous[0] = x;
            previous[1] = y;
        }
        if (kept > 1 && hypot(v[2 * kept - 2] - v[0], v[2 * kept - 1] - v[1]) <= MIN_EDGE_LENGTH)
            kept -= 1;
        count = kept;
        if (count < 3) return 0;
        ring_edges(v, count, edges, lengths);
    }
    {   /* vertex i sits between edges i - 1 and i: drop it where they run straight on */
        Py_ssize_t kept = 0;
        double first_in[2] = {edges[2 * count - 2], edges[2 * count - 1]};
        for (Py_ssize_t i = 0; i < count; ++i) {
            const double *in = i ? edges + 2 * (i - 1) : first_in, *out = edges + 2 * i;
            const double cross = in[0] * out[1] - in[1] * out[0];
            const double size = hypot(in[0], in[1]) * hypot(out[0], out[1]);
            const int on_edge = cross < MIN_TURN * size && in[0] * out[0] + in[1] * out[1] > 0.0;
            lengths[i] = on_edge;          /* reused as the mask until the edges are redone */
        }
        for (Py_ssize_t i = 0; i < count; ++i)
            if (lengths[i] == 0.0) {
                v[2 * kept] = v[2 * i];
                v[2 * kept + 1] = v[2 * i + 1];
                kept += 1;
            }
        if (kept < count) {
            count = kept;
            if (count < 3) return 0;
        }
        ring_edges(v, count, edges, lengths);
    }
    double area = 0.0;
    for (Py_ssize_t i = 0; i < count; ++i)
        area += v[2 * i] * edges[2 * i + 1] - v[2 * i + 1] * edges[2 * i];
    if (area <= 2 * MIN_EDGE_LENGTH * MIN_EDGE_LENGTH) return 0;
    return count;
}

/* The second half (_kernel.h): the tables of the compacted ring v (count, 2) with the
 * edges and lengths compact_ring left, into out (14 count doubles). */
void ring_tables(const double *v, Py_ssize_t count, const double *edges,
                        const double *lengths, double *out)
{
    double *vertices = out, *normals = out + 2 * count, *offsets = out + 4 * count;
    double *pieces = out + 5 * count, *rows = out + 11 * count;
    memcpy(vertices, v, (size_t)(2 * count) * sizeof(double));
    for (Py_ssize_t i = 0; i < count; ++i) {
        double *piece = pieces + 6 * i;
        piece[0] = v[2 * i];
        piece[1] = v[2 * i + 1];
        piece[2] = edges[2 * i] / lengths[i];
        piece[3] = edges[2 * i + 1] / lengths[i];
        piece[4] = 0.0;
        piece[5] = lengths[i];
        normals[2 * i] = piece[3];
        normals[2 * i + 1] = -piece[2];
        offsets[i] = normals[2 * i] * v[2 * i] + normals[2 * i + 1] * v[2 * i + 1];
        rows[3 * i] = normals[2 * i];
        rows[3 * i + 1] = normals[2 * i + 1];
        rows[3 * i + 2] = -offsets[i];
    }
}

/* hull.py's convex_hull (Andrew's monotone chain, strict left turns) of k points' xy
 * (stride 3) into out (room for 2 k points while the chains are built; at most k hull
 * vertices, counter-clockwise); its vertex count. */
Py_ssize_t convex_hull(const double *points, Py_ssize_t k, Py_ssize_t *order,
                       double *out)
{
    for (Py_ssize_t i = 0; i < k; ++i) order[i] = i;
    for (Py_ssize_t i = 1; i < k; ++i) {     /* stable insertion sort by (x, y): k is small */
        Py_ssize_t moving = order[i], j = i;
        const double x = points[3 * moving], y = points[3 * moving + 1];
        while (j > 0) {
            const double px = points[3 * order[j - 1]], py = points[3 * order[j - 1] + 1];
            if (!(px > x || (px == x && py > y))) break;
            order[j] = order[j - 1];
            j -= 1;
        }
        order[j] = moving;
    }
    if (k <= 2) {
        for (Py_ssize_t i = 0; i < k; ++i) {
            out[2 * i] = points[3 * order[i]];
            out[2 * i + 1] = points[3 * order[i] + 1];
        }
        return k;
    }
    Py_ssize_t count = 0;
    for (int pass = 0; pass < 2; ++pass) {    /* lower chain, then upper */
        const Py_ssize_t start = count;
        for (Py_ssize_t s = 0; s < k; ++s) {
            const Py_ssize_t i = order[pass == 0 ? s : k - 1 - s];
            const double x = points[3 * i], y = points[3 * i + 1];
            while (count - start >= 2) {
                const double ax = out[2 * count - 4], ay = out[2 * count - 3];
                const double bx = out[2 * count - 2], by = out[2 * count - 1];
                if ((bx - ax) * (y - ay) - (by - ay) * (x - ax) > 0.0) break;
                count -= 1;
            }
            out[2 * count] = x;
            out[2 * count + 1] = y;
            count += 1;
        }
        count -= 1;                            /* each chain's last point starts the next */
    }
    return count;
}
