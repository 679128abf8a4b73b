/*
 * What the lost-in-space search (ss_lis.c) and tracking (ss_track.c) share:
 * the camera's geometry (pinhole, origin at the detector's centre, x right,
 * y down, z along the boresight) and Wahba's attitude (ss_attitude.c).
 * Nothing here keeps state.
 */
#ifndef SS_IDENTIFY_INTERNAL_H
#define SS_IDENTIFY_INTERNAL_H

#include <math.h>
#include <stdint.h>

#include "starsieve.h"

#define SS_MAXPROJ (4096) /* catalog stars projected into one field */

static inline double ss_dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static inline void ss_cross3(const double *a, const double *b, double *o)
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static inline double ss_clamp1(double c) { return c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c); }

/* The camera-frame vector R v. */
static inline void ss_to_camera(const double R[9], const double v[3], double c[3])
{
    c[0] = R[0] * v[0] + R[1] * v[1] + R[2] * v[2];
    c[1] = R[3] * v[0] + R[4] * v[1] + R[5] * v[2];
    c[2] = R[6] * v[0] + R[7] * v[1] + R[8] * v[2];
}

static inline void ss_star_xyz(const ss_image *img, int64_t s, double v[3]) { ss_image_star(img, s, NULL, v, NULL, NULL); }

/* The boresight of attitude R (its third row) as RA in [0, 360) and Dec, degrees. */
static inline void ss_boresight(const double R[9], double *ra_deg, double *dec_deg)
{
    double ra = atan2(R[7], R[6]) * SS_RAD2DEG;
    *ra_deg = ra < 0.0 ? ra + 360.0 : ra;
    *dec_deg = asin(ss_clamp1(R[8])) * SS_RAD2DEG;
}

/* Wahba's problem: the rotation R (row-major, body = R ref) that best maps the k reference directions onto
 * the body ones, by Davenport's q-method. */
void ss_wahba(int64_t k, const double (*body)[3], const double (*ref)[3], double R[9]);


/* The median of v[n] (n >= 1), sorted into tmp[n]: insertion sort (n is a frame's matches), ties in order. */
double ss_median(const double *v, double *tmp, int64_t n);

/* The int64 entries that hold a struct of `bytes` bytes at the start of a work buffer. */
#define SS_WORDS(bytes) ((int64_t)(((bytes) + sizeof(int64_t) - 1) / sizeof(int64_t)))

/* ---- the gated one-to-one match (ss_match.c) ---- */

typedef struct {
    int64_t *cand;    /* candidate (centroid, star) codes, centroid * n_p + star, and their squared distances */
    double *cand_d2;
    int64_t cand_cap; /* past it, candidates are not taken (SS_ETRUNC) */
    double *resid, *sorted; /* SS_LIS_MAX_CENTROIDS each: the matches' residuals, px */
} ss_match_work;

typedef struct {
    int64_t n;            /* matches kept by the gate */
    double gate_px;       /* max(SS_MATCH_FLOOR_PX, SS_MATCH_GATE x the median residual) */
    double rms_radial_px; /* sqrt(mean(dx^2 + dy^2)): what a solution is accepted on */
    double rms_axis_px;   /* the same per axis, rms_radial_px / sqrt(2): what is reported */
} ss_match_fit;

/* One candidate into the work; SS_ETRUNC (and not taken) past cand_cap. */
int ss_match_add(ss_match_work *w, int64_t *n_cand, int64_t code, double d2);

/* Every (centroid i, star k) pair within radius_px, into the work (*n_cand); SS_ETRUNC past cand_cap (the
 * pairs before it kept). */
int ss_match_candidates(ss_match_work *w, int64_t n_c, const double *x, const double *y, int64_t n_p,
                        const double *px, const double *py, double radius_px, int64_t *n_cand);

/* The candidates nearest first (ties in (centroid, star) order), each centroid and star once: matches
 * (mc[t], mp[t]) with their residuals in w->resid; returns their count (at most SS_LIS_MAX_CENTROIDS). */
int64_t ss_match_one_to_one(ss_match_work *w, int64_t n_cand, int64_t n_p, int64_t *mc, int64_t *mp);

/* The gate over m matches (residuals in w->resid, stars' pixels px[mp[t]], py[mp[t]]); with `ambiguity`, a
 * star with another of the n_c centroids within SS_MATCH_GATE median residuals goes too. Keeps the matches in
 * order, compacted; returns and names their count and fit in *fit. */
int64_t ss_match_gate(ss_match_work *w, int64_t m, int64_t *mc, int64_t *mp, int64_t n_c, const double *x,
                      const double *y, const double *px, const double *py, int ambiguity, ss_match_fit *fit);

/* The radial and per-axis RMS of m matches whose squared residuals sum to sum_d2. */
void ss_match_rms(int64_t m, double sum_d2, ss_match_fit *fit);

/* ss_match_candidates, ss_match_one_to_one and ss_match_gate: the whole match; its status the candidates'. */
int ss_match_gated(ss_match_work *w, int64_t n_c, const double *x, const double *y, int64_t n_p, const double *px,
                   const double *py, double radius_px, int ambiguity, int64_t *mc, int64_t *mp, ss_match_fit *fit);

#endif /* SS_IDENTIFY_INTERNAL_H */
