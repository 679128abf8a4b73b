/* Shared between the mesh and index sources; not part of the public API. */
#ifndef SS_MESH_INTERNAL_H
#define SS_MESH_INTERNAL_H

#include <stdint.h>

/* A cell in octant-local coordinates x = (RA - RA0)/90, y = |Dec|/90:
 * the band [ylo, yhi] and the cell's left/right edges at the bottom (xb)
 * and top (xt) of the band; edges are straight between them. */
typedef struct {
    double ylo, yhi;
    double xb[2], xt[2];
} ss_shape;

void ss_locate_xy(int level, double x, double y, int64_t *band, int64_t *pos);
void ss_cell_shape(int level, int64_t band, int64_t pos, ss_shape *s);
int ss_split_cell(int level, int64_t cell, int *octant, int64_t *band, int64_t *pos);

/* A run of cells a cap may touch: cells p1..p2 of one band of one octant
 * (contiguous ids). Stars of the band outside RA [ra_lo, ra_hi] are outside
 * the cap; stars inside [in_lo, in_hi] (empty if in_lo > in_hi) are inside
 * it, with no distance test needed. RA in degrees within the octant's
 * quadrant. */
typedef struct {
    int octant;
    int64_t band, p1, p2;
    double ra_lo, ra_hi, in_lo, in_hi;
} ss_run;

/* Visit every run a cap may touch; stops early if visit returns non-zero. */
typedef int (*ss_run_visitor)(void *ctx, const ss_run *run);
int ss_cap_runs(int level, double ra_deg, double dec_deg, double radius_deg, ss_run_visitor visit, void *ctx);

/* Ascending sort in place (insertion for short arrays, else heapsort). */
void ss_sort_i64(int64_t *a, int64_t n);

static inline int64_t ss_cells_per_octant(int level) { return (int64_t)1 << (2 * (level - 1)); }

#endif
