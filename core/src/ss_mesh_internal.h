/* Shared between the mesh and index sources; not part of the public API. */
#ifndef SS_MESH_INTERNAL_H
#define SS_MESH_INTERNAL_H

#include <math.h>
#include <stdint.h>

#include "starsieve.h"

/* A position the core accepts: RA finite and within SS_MAX_ABS_RA_DEG (past it, reducing RA modulo 360
 * keeps no digit of the angle meant), Dec in [-90, 90]; NaN fails both tests. */
static inline int ss_position_ok(double ra_deg, double dec_deg)
{
    return fabs(ra_deg) <= SS_MAX_ABS_RA_DEG && dec_deg >= -90.0 && dec_deg <= 90.0;
}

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
 * (contiguous ids). Every star of cells f1..f2 lies inside the cap, with no
 * distance test needed: those cells lie wholly inside the band's inner RA
 * window (the cap shrunk by a margin). */
typedef struct {
    int octant;
    int64_t band, p1, p2;
    int64_t f1, f2; /* cells f1..f2 lie wholly inside the inner window (none if f1 > f2) */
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

/* A true field: the gnomonic rectangle |x| <= tan_x w, |y| <= tan_y w about
 * the boresight b (w, x, y: a star's components along b, u, v). r_deg is its
 * circumscribed radius, cos_r its cosine; stars with w >= cos_in (a hair
 * inside the inscribed cap) are inside whatever rounding does at an edge. */
typedef struct {
    double tan_x, tan_y, r_deg, cos_r, cos_in;
} ss_rect;

/* Status SS_EDOMAIN for a half-size outside (0, 90). */
static inline int ss_rect_init(ss_rect *f, double half_x_deg, double half_y_deg)
{
    if (!(half_x_deg > 0.0 && half_x_deg < 90.0 && half_y_deg > 0.0 && half_y_deg < 90.0)) return SS_EDOMAIN;
    f->tan_x = tan(half_x_deg * SS_DEG2RAD);
    f->tan_y = tan(half_y_deg * SS_DEG2RAD);
    f->r_deg = atan(sqrt(f->tan_x * f->tan_x + f->tan_y * f->tan_y)) * SS_RAD2DEG;
    f->cos_r = cos(f->r_deg * SS_DEG2RAD);
    f->cos_in = cos((half_x_deg < half_y_deg ? half_x_deg : half_y_deg) * SS_DEG2RAD) + 1e-12;
    return SS_OK;
}

/* The field's boresight b (as ss_radec_unit forms it, bit for bit) and axes at a roll, as
 * starsieve.sky.geometry.sensor_axes forms them: the camera's convention (docs/conventions.md), u (x)
 * east and v (y) north at roll 0, the roll the position angle of v, from north through east. One sine and
 * cosine each of RA, Dec and roll; cos Dec too when asked (b[2] is sin Dec). */
static inline void ss_rect_axes(double ra_deg, double dec_deg, double roll_deg, double b[3], double u[3], double v[3],
                                double *cos_dec)
{
    double a = ra_deg * SS_DEG2RAD, d = dec_deg * SS_DEG2RAD, rl = roll_deg * SS_DEG2RAD;
    double sd = sin(d), cd = cos(d), sa = sin(a), ca = cos(a);
    double e[3] = {-sa, ca, 0.0}, n[3];
    b[0] = cd * ca;
    b[1] = cd * sa;
    b[2] = sd;
    if (cos_dec) *cos_dec = cd;
    n[0] = b[1] * e[2] - b[2] * e[1];
    n[1] = b[2] * e[0] - b[0] * e[2];
    n[2] = b[0] * e[1] - b[1] * e[0];
    double cr = cos(rl), sr = sin(rl);
    for (int j = 0; j < 3; j++) {
        u[j] = cr * e[j] - sr * n[j];
        v[j] = sr * e[j] + cr * n[j];
    }
}

/* 1 if star x (unit vector) is in the field with boresight c and axes u, v; no branch. */
static inline int ss_rect_inside(const ss_rect *f, const double *x, const double c[3], const double u[3],
                                 const double v[3])
{
    double w = x[0] * c[0] + x[1] * c[1] + x[2] * c[2];
    double xu = x[0] * u[0] + x[1] * u[1] + x[2] * u[2];
    double yv = x[0] * v[0] + x[1] * v[1] + x[2] * v[2];
    return (w >= f->cos_r) & ((w >= f->cos_in) | ((w > 0.0) & (fabs(xu) <= f->tan_x * w) & (fabs(yv) <= f->tan_y * w)));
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

/* a[0 .. n) ascending, a[n .. room) serving as working space (ss_sort.c): a radix sort when it holds
 * n ids, else a heapsort in place. The sort of every list the core returns ascending, with the unused
 * end of the caller's buffer (whose contents it leaves unspecified). */
void ss_sort_ids(int64_t *a, int64_t n, int64_t room);
/* a[0 .. n_first) and a[n_first .. n), each ascending, merged through a[n .. room) when it holds
 * n_first ids (else sorted in place). */
void ss_merge_ids(int64_t *a, int64_t n_first, int64_t n, int64_t room);

/* A cell-cap list holds every record within its radius plus the cell's, plus this much (degrees). */
#define SS_CELLCAP_EPS_DEG (1e-9)

/* Cell `cell`'s centre (RA, Dec in degrees and unit vector) and a radius rho_deg that every direction of the
 * cell lies within, bounded from its edges (ss_cellcap.c). */
int ss_cell_centre(int level, int64_t cell, double *ra_c, double *dec_c, double c[3], double *rho_deg);

static inline int64_t ss_cells_per_octant(int level) { return (int64_t)1 << (2 * (level - 1)); }

#endif
