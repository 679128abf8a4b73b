/*
 * Exact selection (docs/exact_selection.md): a star s is in the union of
 * "the n_best first stars of the cone" over every cone centre iff some
 * centre p within r of s has fewer than n_best stars ranked before s within
 * r. The count is constant on each face of the arrangement of the radius-r
 * circles around s and the stars ranked before it (all within 2r of s), so
 * one point in every face is enough: points nudged off each vertex (two
 * circles' intersection) into its four quadrants, points nudged just
 * inside and outside each circle, and s itself. The same points, in the same
 * arithmetic, as starsieve.screening.methods.exact (the reference, tested).
 */
#include <math.h>
#include <string.h>

#include "ss_mesh_internal.h"
#include "starsieve.h"

#define SS_EXACT_NUDGE_RAD (1e-7) /* 0.02 arcsec off a vertex or an arc: inside the face, far above rounding */

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void cross3(const double *a, const double *b, double *o)
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static void unit3(double *v)
{
    double n = sqrt(dot3(v, v));
    v[0] /= n;
    v[1] /= n;
    v[2] /= n;
}

typedef struct {
    const double *xyz;      /* 3 n, caller's order */
    const double *s;        /* the star decided */
    const int64_t *brighter; /* its earlier-ranked neighbours */
    int64_t nb, n_best;
    double cos_r;
} face_ctx;

/* 1 when the point p (in s's circle) has fewer than n_best earlier-ranked stars within r. */
static int sparse_at(const face_ctx *f, const double *p)
{
    if (!(dot3(p, f->s) >= f->cos_r)) return 0; /* outside s's circle (or NaN): no field holding s */
    int64_t count = 0;
    for (int64_t k = 0; k < f->nb; k++) {
        count += dot3(p, f->xyz + 3 * f->brighter[k]) >= f->cos_r;
        if (count >= f->n_best) return 0;
    }
    return 1;
}

static const double *centre(const face_ctx *f, int64_t i) { return i == 0 ? f->s : f->xyz + 3 * f->brighter[i - 1]; }

/* A nudged point moves at most 2 SS_EXACT_NUDGE_RAD (plus rounding) from its vertex, so a star whose
 * dot with the vertex clears cos r by more than this is inside (or outside) at all four nudged points. */
#define SS_EXACT_SURE (4.0 * SS_EXACT_NUDGE_RAD)

/* The four points nudged off vertex p of circles a and b into its quadrants: whether one of them has
 * fewer than n_best earlier-ranked stars. One pass over the stars at p settles every star but a, b and
 * those whose circle passes within SS_EXACT_SURE of p; only those are tested at each point, so each
 * point's count is the one sparse_at would find, with a quarter of the work. */
static int sparse_near_vertex(const face_ctx *f, const double *p, const double *a, const double *b, int64_t *edge)
{
    if (!(dot3(p, f->s) >= f->cos_r - SS_EXACT_SURE)) return 0; /* every nudged point is outside s's circle */
    double pa = dot3(p, a), pb = dot3(p, b), ta[3], tb[3];
    int64_t sure = 0, n_edge = 0;
    for (int64_t k = 0; k < f->nb; k++) {
        const double *c = f->xyz + 3 * f->brighter[k];
        if (c == a || c == b) continue;
        double d = dot3(p, c) - f->cos_r;
        sure += d > SS_EXACT_SURE;
        if (sure >= f->n_best) return 0; /* as many inside at all four points */
        if (fabs(d) <= SS_EXACT_SURE) edge[n_edge++] = f->brighter[k];
    }
    for (int d = 0; d < 3; d++) {
        ta[d] = p[d] * pa - a[d]; /* outward normals of both circles at p */
        tb[d] = p[d] * pb - b[d];
    }
    unit3(ta);
    unit3(tb);
    int a_counts = a != f->s, b_counts = b != f->s; /* s itself is not ranked before s */
    for (int sa = 1; sa >= -1; sa -= 2)
        for (int sb = 1; sb >= -1; sb -= 2) {
            double q[3];
            for (int d = 0; d < 3; d++) q[d] = p[d] + SS_EXACT_NUDGE_RAD * (sa * ta[d] + sb * tb[d]);
            unit3(q);
            if (!(dot3(q, f->s) >= f->cos_r)) continue;
            int64_t count = sure + (a_counts && dot3(q, a) >= f->cos_r) + (b_counts && dot3(q, b) >= f->cos_r);
            for (int64_t k = 0; k < n_edge && count < f->n_best; k++) count += dot3(q, f->xyz + 3 * edge[k]) >= f->cos_r;
            if (count < f->n_best) return 1;
        }
    return 0;
}

/* Whether some face of the arrangement around s has fewer than n_best earlier-ranked stars. */
static int some_sparse_face(const face_ctx *f, int64_t *edge)
{
    int64_t k = f->nb + 1; /* centres: s, then the earlier-ranked */
    double r = acos(f->cos_r), meet = cos(2.0 * r) - 1e-15;
    for (int64_t i = 0; i < k; i++) {
        const double *a = centre(f, i);
        for (int64_t j = i + 1; j < k; j++) {
            const double *b = centre(f, j);
            double c = dot3(a, b);
            if (!(c > meet)) continue; /* the circles do not meet */
            /* p . a = p . b = cos r, |p| = 1: p = alpha (a + b) +- beta (a x b) */
            double alpha = f->cos_r / (1.0 + c), ab[3];
            double num = 1.0 - 2.0 * alpha * alpha * (1.0 + c), den = 1.0 - c * c;
            double beta = sqrt((num > 0.0 ? num : 0.0) / (den > 1e-300 ? den : 1e-300));
            cross3(a, b, ab);
            for (int sign = 1; sign >= -1; sign -= 2) {
                double p[3];
                for (int d = 0; d < 3; d++) p[d] = alpha * (a[d] + b[d]) + sign * beta * ab[d];
                if (sparse_near_vertex(f, p, a, b, edge)) return 1;
            }
        }
    }
    /* faces bounded by whole circles: just inside and outside each circle */
    double ref[3] = {0.0, 0.0, 1.0};
    if (!(fabs(f->s[2]) < 0.9)) ref[0] = 1.0, ref[2] = 0.0;
    for (int step = -1; step <= 1; step += 2) {
        double ang = r + step * SS_EXACT_NUDGE_RAD, ca = cos(ang), sa = sin(ang);
        for (int64_t i = 0; i < k; i++) {
            const double *a = centre(f, i);
            double u[3], q[3];
            cross3(a, ref, u);
            unit3(u);
            for (int d = 0; d < 3; d++) q[d] = ca * a[d] + sa * u[d];
            if (sparse_at(f, q)) return 1;
        }
    }
    return sparse_at(f, f->s);
}

/* Order the earlier-ranked stars nearest s first (a shell sort on their dots with s): the stars nearest
 * a point of s's circle come first, and a vertex's count reaches n_best sooner. The keys are the dots'
 * bits, which order as integers for dots >= 0 (all are, within 2r <= 90 deg, but for rounding). */
static void nearest_first(const double *xyz, const double *s, int64_t *idx, int64_t nb, int64_t *key)
{
    static const int64_t gaps[] = {701, 301, 132, 57, 23, 10, 4, 1};
    for (int64_t k = 0; k < nb; k++) {
        double d = dot3(xyz + 3 * idx[k], s);
        memcpy(&key[k], &d, sizeof d);
    }
    for (int g = 0; g < 8; g++) {
        int64_t h = gaps[g];
        for (int64_t i = h; i < nb; i++) {
            int64_t kv = key[i], iv = idx[i], j = i;
            for (; j >= h && key[j - h] < kv; j -= h) {
                key[j] = key[j - h];
                idx[j] = idx[j - h];
            }
            key[j] = kv;
            idx[j] = iv;
        }
    }
}

int ss_exact_union(const ss_index *ix, const double *xyz, const int64_t *rank, double radius_deg, int64_t n_best,
                   const unsigned char *only, int64_t first, int64_t count, int64_t *work, int64_t work_size,
                   unsigned char *chosen)
{
    if (!ix || !xyz || !rank || !work || !chosen) return SS_ENULL;
    int64_t n = ix->n_stars;
    if (!(radius_deg > 0.0 && radius_deg <= 45.0) || n_best < 1 || first < 0 || count < 0 || first + count > n)
        return SS_EDOMAIN;
    if (work_size < 3 * n) return SS_ETRUNC;
    int64_t *near = work, *brighter = work + n, *edge = work + 2 * n;
    double cos_r = cos(radius_deg * SS_DEG2RAD);
    for (int64_t s = first; s < first + count; s++) {
        if (only && !only[s]) continue;
        const double *v = xyz + 3 * s;
        double ra = atan2(v[1], v[0]) * SS_RAD2DEG, dec = asin(v[2] > 1.0 ? 1.0 : v[2] < -1.0 ? -1.0 : v[2]) *
                                                          SS_RAD2DEG;
        if (ra < 0.0) ra += 360.0;
        int64_t cnt = 0, nb = 0, within = 0;
        int st = ss_index_cone(ix, ra, dec, 2.0 * radius_deg + 1e-9, near, n, &cnt, NULL);
        if (st) return st;
        for (int64_t j = 0; j < cnt; j++)
            if (rank[near[j]] < rank[s]) {
                brighter[nb++] = near[j];
                within += dot3(xyz + 3 * near[j], v) >= cos_r;
            }
        if (nb < n_best || within < n_best) { /* the cone on s itself will do */
            chosen[s] = 1;
            continue;
        }
        nearest_first(xyz, v, brighter, nb, edge);
        face_ctx f = {xyz, v, brighter, nb, n_best, cos_r};
        if (some_sparse_face(&f, edge)) chosen[s] = 1;
    }
    return SS_OK;
}
