/* Shared between the mesh and index sources; not part of the public API. */
#ifndef SS_MESH_INTERNAL_H
#define SS_MESH_INTERNAL_H

#include <math.h>
#include <stdint.h>

#include "starsieve.h"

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

/* What the runs of a batch of caps share, computed once: the level and its
 * band height's sine and cosine, and the radius terms. inner = 0 skips the
 * inner windows (worth it only when cells hold many stars). */
typedef struct {
    int level;
    double sin_step, cos_step;
    double radius_deg, r_out, cos_out, cos_in;
    int inner;
} ss_cap_batch;

/* Status SS_ELEVEL, or SS_EDOMAIN for a radius outside (0, 90]. */
int ss_cap_batch_init(ss_cap_batch *cb, int level, double radius_deg, int inner);

/* Visit every run a cap may touch; stops early if visit returns non-zero.
 * The centre is checked here; sin_dec and cos_dec are its Dec's sine and
 * cosine (the caller has them for the centre's unit vector). */
typedef int (*ss_run_visitor)(void *ctx, const ss_run *run);
int ss_cap_runs(const ss_cap_batch *cb, double ra_deg, double dec_deg, double sin_dec, double cos_dec,
                ss_run_visitor visit, void *ctx);

static inline double ss_fmin(double a, double b) { return a < b ? a : b; }
static inline double ss_fmax(double a, double b) { return a > b ? a : b; }

/* Unit vector of (ra, dec) in degrees; every query path uses this one, so
 * their distance tests agree bit for bit. sin_dec/cos_dec returned too. */
static inline void ss_radec_unit(double ra_deg, double dec_deg, double v[3], double *sin_dec, double *cos_dec)
{
    double a = ra_deg * SS_DEG2RAD, d = dec_deg * SS_DEG2RAD, sd = sin(d), cd = cos(d);
    v[0] = cd * cos(a);
    v[1] = cd * sin(a);
    v[2] = sd;
    if (sin_dec) *sin_dec = sd;
    if (cos_dec) *cos_dec = cd;
}

/* floor for |v| < 2^62, without a libm call */
static inline int64_t ss_ifloor(double v)
{
    int64_t t = (int64_t)v;
    return t - (v < (double)t);
}

/* floor(log2 v) for v >= 1 */
static inline int ss_ilog2(int64_t v)
{
    int lg = 0;
    while (((int64_t)2 << lg) <= v) lg++;
    return lg;
}

/* Ascending sort in place (insertion for short arrays, else heapsort). */
void ss_sort_i64(int64_t *a, int64_t n);

static inline int64_t ss_cells_per_octant(int level) { return (int64_t)1 << (2 * (level - 1)); }

#endif
