/*
 * Cell caps: for every mesh cell, the stars of the cap around it, stored once,
 * so that a cone query is one locate and one scan of a short list.
 *
 * Every direction of a cell lies within rho of its centre c (ss_cell_centre). A cone of radius r <= R
 * centred in the cell therefore holds only stars within R + rho of c (the
 * cell's list), and every star within R - rho of c (the list's first n_inner
 * entries) is inside a cone of radius R from anywhere in the cell.
 */
#include <math.h>
#include <string.h>

#include "ss_mesh_internal.h"
#include "starsieve.h"

/* Rounding allowance on the two radii (degrees): far below any star spacing, far above float error. */

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* Samples per edge when bounding a cell's radius. */
#define SS_CELLCAP_SAMPLES (32)

/* Farthest a point of the RA/Dec segment (a0, d0)-(a1, d1) lies from c (degrees): the farthest of
 * SS_CELLCAP_SAMPLES + 1 samples, plus the largest way from a point of a piece to the piece's
 * nearer sample (along its meridian, then along the sample's parallel). */
static double edge_reach(const double c[3], double a0, double d0, double a1, double d1)
{
    double far = 0.0, piece = 0.0, da = fabs(a1 - a0) / SS_CELLCAP_SAMPLES, dd = fabs(d1 - d0) / SS_CELLCAP_SAMPLES;
    for (int i = 0; i <= SS_CELLCAP_SAMPLES; i++) {
        double f = (double)i / SS_CELLCAP_SAMPLES, v[3], sd, cd;
        ss_radec_unit(a0 + f * (a1 - a0), d0 + f * (d1 - d0), v, &sd, &cd);
        double cosang = dot3(v, c);
        double ang = acos(cosang > 1.0 ? 1.0 : cosang < -1.0 ? -1.0 : cosang) * SS_RAD2DEG;
        if (ang > far) far = ang;
        double reach = dd + da * cd;
        if (reach > piece) piece = reach;
    }
    return far + piece;
}

/* A cell's centre (the normalised mean of its corners) and a radius rho (degrees) that every direction
 * of the cell lies within. The farthest point of a small region from a point inside it lies on its
 * boundary, whose edges are straight lines in (RA, Dec); a cell touching a pole is the whole
 * RA/Dec rectangle of its bounds. */
int ss_cell_centre(int level, int64_t cell, double *ra_c, double *dec_c, double c[3], double *rho_deg)
{
    double ra[3], dec[3], sd, cd;
    int st = ss_mesh_vertices(level, cell, ra, dec);
    if (st) return st;
    c[0] = c[1] = c[2] = 0.0;
    for (int i = 0; i < 3; i++) {
        double v[3];
        ss_radec_unit(ra[i], dec[i], v, &sd, &cd);
        c[0] += v[0];
        c[1] += v[1];
        c[2] += v[2];
    }
    double norm = sqrt(dot3(c, c));
    c[0] /= norm;
    c[1] /= norm;
    c[2] /= norm;
    *dec_c = asin(c[2] > 1.0 ? 1.0 : c[2] < -1.0 ? -1.0 : c[2]) * SS_RAD2DEG;
    *ra_c = atan2(c[1], c[0]) * SS_RAD2DEG;
    if (*ra_c < 0.0) *ra_c += 360.0;
    int pole = fabs(dec[0]) == 90.0 || fabs(dec[1]) == 90.0 || fabs(dec[2]) == 90.0;
    double rho = 0.0;
    if (pole) {
        double a0, a1, d0, d1;
        st = ss_mesh_bounds(level, cell, &a0, &a1, &d0, &d1);
        if (st) return st;
        double e[4] = {edge_reach(c, a0, d0, a1, d0), edge_reach(c, a1, d0, a1, d1), edge_reach(c, a1, d1, a0, d1),
                       edge_reach(c, a0, d1, a0, d0)};
        for (int i = 0; i < 4; i++) rho = e[i] > rho ? e[i] : rho;
    } else {
        for (int i = 0; i < 3; i++) {
            int j = (i + 1) % 3;
            double r = edge_reach(c, ra[i], dec[i], ra[j], dec[j]);
            rho = r > rho ? r : rho;
        }
    }
    *rho_deg = rho;
    return SS_OK;
}

int ss_cellcap_geometry(int level, double *geometry)
{
    if (!geometry) return SS_ENULL;
    int64_t nc = ss_mesh_n_cells(level);
    if (!nc) return SS_ELEVEL;
    for (int64_t k = 0; k < nc; k++) {
        double *g = geometry + SS_CELLCAP_GEOMETRY * k;
        int st = ss_cell_centre(level, k, &g[0], &g[1], g + 2, &g[5]);
        if (st) return st;
    }
    return SS_OK;
}

int ss_cellcap_build(const ss_index *ix, int level, const double *geometry, double radius_deg,
                     const int64_t *rank, const int64_t *order, int64_t *scratch, int64_t *start, int64_t *n_inner,
                     int32_t *star, int64_t capacity, double *xyz, int64_t *n_entries, ss_cellcap *table)
{
    if (!ix || !scratch || !start || !n_inner || !xyz || !n_entries || !table || (!star && capacity > 0) ||
        (!rank != !order))
        return SS_ENULL;
    int64_t nc = ss_mesh_n_cells(level);
    if (!nc) return SS_ELEVEL;
    if (!(radius_deg > 0.0 && radius_deg <= 80.0)) return SS_EDOMAIN;
    if (ix->n_stars > INT32_MAX) return SS_EDOMAIN;
    int st = ss_index_check(ix);
    if (st) return st;
    if (rank) /* two inverse permutations of 0 .. n-1 */
        for (int64_t i = 0; i < ix->n_stars; i++)
            if (order[i] < 0 || order[i] >= ix->n_stars || rank[order[i]] != i) return SS_EDOMAIN;
    for (int64_t p = 0; p < ix->n_stars; p++) {
        int64_t s = ix->star_id[p];
        if (s < 0 || s >= ix->n_stars) return SS_EUNSORTED;
        memcpy(xyz + 3 * s, ix->xyz + 3 * p, 3 * sizeof(double));
    }
    int64_t used = 0;
    start[0] = 0;
    for (int64_t k = 0; k < nc; k++) {
        double ra_c, dec_c, c[3], rho;
        int64_t cnt = 0, n_in = 0;
        if (geometry) {
            const double *g = geometry + SS_CELLCAP_GEOMETRY * k;
            ra_c = g[0], dec_c = g[1], c[0] = g[2], c[1] = g[3], c[2] = g[4], rho = g[5];
            if (!(rho >= 0.0 && rho <= 90.0 && dec_c >= -90.0 && dec_c <= 90.0 && isfinite(ra_c) &&
                  fabs(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - 1.0) < 1e-9))
                return SS_EDOMAIN;
        } else {
            st = ss_cell_centre(level, k, &ra_c, &dec_c, c, &rho);
            if (st) return st;
        }
        double outer = radius_deg + rho + SS_CELLCAP_EPS_DEG;
        st = ss_index_cone(ix, ra_c, dec_c, outer > 90.0 ? 90.0 : outer, scratch, ix->n_stars, &cnt, NULL);
        if (st) return st;
        if (rank) { /* the list in order of preference, no inner part */
            for (int64_t j = 0; j < cnt; j++) scratch[j] = rank[scratch[j]];
            ss_sort_ids(scratch, cnt, ix->n_stars);
            for (int64_t j = 0; j < cnt; j++, used++)
                if (used < capacity) star[used] = (int32_t)order[scratch[j]];
            n_inner[k] = 0;
            start[k + 1] = used;
            continue;
        }
        double inner = radius_deg - rho - SS_CELLCAP_EPS_DEG;
        double cos_in = inner > 0.0 ? cos(inner * SS_DEG2RAD) : 2.0; /* 2: no star is inner */
        /* the inner stars first, then the rest, each in ascending order of the caller's index */
        for (int pass = 0; pass < 2; pass++) {
            for (int64_t j = 0; j < cnt; j++) {
                int is_in = dot3(xyz + 3 * scratch[j], c) >= cos_in;
                if (is_in != (pass == 0)) continue;
                if (used < capacity) star[used] = (int32_t)scratch[j];
                used++;
                n_in += pass == 0;
            }
        }
        n_inner[k] = n_in;
        start[k + 1] = used;
    }
    *n_entries = used;
    if (used > capacity) return SS_ETRUNC;
    table->level = level;
    table->by_rank = rank != NULL;
    table->radius_deg = radius_deg;
    table->n_stars = ix->n_stars;
    table->start = start;
    table->n_inner = n_inner;
    table->star = star;
    table->xyz = xyz;
    return SS_OK;
}

int ss_cellcap_check(const ss_cellcap *t)
{
    if (!t || !t->start || !t->n_inner || !t->xyz || (!t->star && t->n_stars > 0)) return SS_ENULL;
    int64_t nc = ss_mesh_n_cells(t->level);
    if (!nc) return SS_ELEVEL;
    if (!(t->radius_deg > 0.0 && t->radius_deg <= 80.0) || t->n_stars < 0 || t->n_stars > INT32_MAX)
        return SS_EDOMAIN;
    if (t->start[0] != 0) return SS_EUNSORTED;
    for (int64_t k = 0; k < nc; k++)
        if (t->start[k + 1] < t->start[k] || t->n_inner[k] < 0 || t->n_inner[k] > t->start[k + 1] - t->start[k])
            return SS_EUNSORTED;
    for (int64_t e = 0; e < t->start[nc]; e++)
        if (t->star[e] < 0 || t->star[e] >= t->n_stars) return SS_EUNSORTED;
    return SS_OK;
}

/* The cell of a query and its centre vector; SS_EDOMAIN for a bad direction or radius. */
static int locate_query(const ss_cellcap *t, double ra_deg, double dec_deg, double radius_deg, double c[3],
                        int64_t *cell)
{
    double sd, cd;
    if (!ss_position_ok(ra_deg, dec_deg)) return SS_EDOMAIN;
    if (!(radius_deg > 0.0 && radius_deg <= t->radius_deg)) return SS_EDOMAIN;
    ss_radec_unit(ra_deg, dec_deg, c, &sd, &cd);
    return ss_mesh_locate(t->level, ra_deg, dec_deg, cell); /* from RA/Dec: no inverse trigonometry */
}

int ss_cellcap_count_batch(const ss_cellcap *t, int64_t m, const double *ra_deg, const double *dec_deg,
                           double radius_deg, int64_t *counts)
{
    if (!t || !counts || (m > 0 && (!ra_deg || !dec_deg))) return SS_ENULL;
    double cos_r = cos(radius_deg * SS_DEG2RAD);
    int whole = radius_deg == t->radius_deg; /* the inner stars count without a test */
    const double *xyz = t->xyz;
    for (int64_t q = 0; q < m; q++) {
        double c[3];
        int64_t cell;
        int st = locate_query(t, ra_deg[q], dec_deg[q], radius_deg, c, &cell);
        if (st) return st;
        int64_t s = t->start[cell], e = t->start[cell + 1], n = 0;
        if (whole) {
            n = t->n_inner[cell];
            s += n;
        }
        for (int64_t k = s; k < e; k++) n += dot3(xyz + 3 * (int64_t)t->star[k], c) >= cos_r;
        counts[q] = n;
    }
    return SS_OK;
}

#define RING_BLOCK 256

int ss_cellcap_rect_count_batch(const ss_cellcap *t, int64_t m, const double *ra_deg, const double *dec_deg,
                                const double *roll_deg, double half_x_deg, double half_y_deg, int64_t *counts)
{
    if (!t || !counts || (m > 0 && (!ra_deg || !dec_deg || !roll_deg))) return SS_ENULL;
    ss_rect f;
    int st = ss_rect_init(&f, half_x_deg, half_y_deg);
    if (st) return st;
    for (int64_t q = 0; q < m; q++) {
        double c[3], u[3], v[3];
        int64_t cell, n = 0;
        if (!isfinite(roll_deg[q]) || !ss_position_ok(ra_deg[q], dec_deg[q]))
            return SS_EDOMAIN;
        /* the lists hold the circumscribed cap; its radius may pass the table's by rounding */
        if (!(f.r_deg <= t->radius_deg + 0.5 * SS_CELLCAP_EPS_DEG)) return SS_EDOMAIN;
        st = ss_mesh_locate(t->level, ra_deg[q], dec_deg[q], &cell);
        if (st) return st;
        ss_rect_axes(ra_deg[q], dec_deg[q], roll_deg[q], c, u, v, NULL); /* c: ss_radec_unit's boresight */
        /* the inscribed cap counts on one dot; the ring out to the circumscribed one takes the
         * field test (ss_rect_inside's, on the same dots), a block of the list at a time */
        for (int64_t k0 = t->start[cell], e = t->start[cell + 1]; k0 < e; k0 += RING_BLOCK) {
            int32_t ring[RING_BLOCK];
            int64_t k1 = k0 + RING_BLOCK < e ? k0 + RING_BLOCK : e, n_ring = 0;
            for (int64_t k = k0; k < k1; k++) {
                const double *x = t->xyz + 3 * (int64_t)t->star[k];
                double w = dot3(x, c);
                n += w >= f.cos_in;
                ring[n_ring] = t->star[k];
                n_ring += (w >= f.cos_r) & (w < f.cos_in);
            }
            for (int64_t j = 0; j < n_ring; j++) n += ss_rect_inside(&f, t->xyz + 3 * (int64_t)ring[j], c, u, v);
        }
        counts[q] = n;
    }
    return SS_OK;
}

/* Stars of list [a, b) inside the cone, appended to o[n..]; every entry when `all`. Branch-free: each
 * entry is written, then kept if inside, so o[] needs room for b - a. */
static int64_t take(const ss_cellcap *t, int64_t a, int64_t b, const double *c, double cos_r, int all, int64_t *o,
                    int64_t n)
{
    if (all) {
        for (int64_t k = a; k < b; k++) o[n++] = t->star[k];
        return n;
    }
    for (int64_t k = a; k < b; k++) {
        int32_t id = t->star[k];
        o[n] = id;
        n += dot3(t->xyz + 3 * (int64_t)id, c) >= cos_r;
    }
    return n;
}

int ss_cellcap_cone_batch(const ss_cellcap *t, int64_t m, const double *ra_deg, const double *dec_deg,
                          double radius_deg, int sorted, int64_t *offsets, int64_t *out, int64_t capacity,
                          int64_t *done)
{
    if (!t || !offsets || !done || (m > 0 && (!ra_deg || !dec_deg)) || (!out && capacity > 0)) return SS_ENULL;
    *done = 0;
    offsets[0] = 0;
    double cos_r = cos(radius_deg * SS_DEG2RAD);
    int whole = radius_deg == t->radius_deg; /* the inner stars are inside without a test */
    int64_t used = 0;
    for (int64_t q = 0; q < m; q++) {
        double c[3];
        int64_t cell;
        int st = locate_query(t, ra_deg[q], dec_deg[q], radius_deg, c, &cell);
        if (st) return st;
        int64_t s = t->start[cell], e = t->start[cell + 1], mid = s + t->n_inner[cell];
        if (used + (e - s) > capacity) { /* too little room for the whole list: does the cone fit? */
            int64_t need = 0;
            for (int64_t k = s; k < e; k++)
                need += (whole && k < mid) || dot3(t->xyz + 3 * (int64_t)t->star[k], c) >= cos_r;
            if (used + need > capacity) return SS_ETRUNC;
            /* it fits: the same stars, written one by one */
            int64_t *o = out + used, n = 0;
            for (int64_t k = s; k < e; k++)
                if ((whole && k < mid) || dot3(t->xyz + 3 * (int64_t)t->star[k], c) >= cos_r) o[n++] = t->star[k];
            if (sorted) ss_sort_ids(o, n, capacity - used);
            used += n;
        } else {
            int64_t *o = out + used;
            int64_t n_in = take(t, s, mid, c, cos_r, whole, o, 0);
            int64_t n = take(t, mid, e, c, cos_r, 0, o, n_in);
            /* two ascending runs, the inner stars and the rest: merged when asked (rank tables: sorted),
             * through the unused end of out */
            if (sorted && t->by_rank) ss_sort_ids(o, n, capacity - used);
            else if (sorted) ss_merge_ids(o, n_in, n, capacity - used);
            used += n;
        }
        offsets[q + 1] = used;
        *done = q + 1;
    }
    return SS_OK;
}

int ss_cellcap_brightest_union(const ss_cellcap *t, int64_t m, const double *ra_deg, const double *dec_deg,
                               double radius_deg, int64_t n, unsigned char *chosen, int64_t *counts)
{
    if (!t || !chosen || !counts || (m > 0 && (!ra_deg || !dec_deg))) return SS_ENULL;
    if (!t->by_rank || n < 1) return SS_EDOMAIN;
    double cos_r = cos(radius_deg * SS_DEG2RAD);
    for (int64_t q = 0; q < m; q++) {
        double c[3];
        int64_t cell, found = 0;
        int st = locate_query(t, ra_deg[q], dec_deg[q], radius_deg, c, &cell);
        if (st) return st;
        for (int64_t k = t->start[cell], e = t->start[cell + 1]; k < e && found < n; k++) {
            int32_t id = t->star[k];
            int inside = dot3(t->xyz + 3 * (int64_t)id, c) >= cos_r; /* branch-free: the test is unpredictable */
            chosen[id] |= (unsigned char)inside;
            found += inside;
        }
        counts[q] = found;
    }
    return SS_OK;
}
