/*
 * Pixels to attitude in one call, for flight software: the frame's stars (ss_find_stars), their pixels
 * through the camera's principal point and lens to its pinhole (ss_camera_undistort), the lost-in-space
 * search (ss_identify_lis) and the per-frame fit of focal length and distortion (ss_refit). One work
 * buffer serves every step in turn: the finder's mask and stack, once the stars are out, become the search's
 * windows. No allocation, no state: calls with work buffers of their own may run at once.
 */
#include <math.h>
#include <string.h>

#include "ss_identify_internal.h"

void ss_solve_defaults(ss_solve_params *p)
{
    memset(p, 0, sizeof *p);
    ss_find_defaults(&p->find);
    ss_lis_defaults(&p->lis);
    p->refit_terms = -1;
    p->refit_radius_px = 0.0;
}

void ss_attitude_angles(const double R[9], double *ra_deg, double *dec_deg, double *roll_deg)
{
    const double *b = R + 6, *y = R + 3; /* the boresight and the detector's y axis (down), in ICRS */
    double a = atan2(b[1], b[0]), e[3] = {-sin(a), cos(a), 0.0}; /* east at the boresight */
    double n[3] = {b[1] * e[2] - b[2] * e[1], b[2] * e[0] - b[0] * e[2], b[0] * e[1] - b[1] * e[0]}; /* north */
    double ra = a * SS_RAD2DEG, roll = atan2(y[0] * e[0] + y[1] * e[1], y[0] * n[0] + y[1] * n[1] + y[2] * n[2]);
    *ra_deg = ra < 0.0 ? ra + 360.0 : ra;
    *dec_deg = asin(b[2] > 1.0 ? 1.0 : b[2] < -1.0 ? -1.0 : b[2]) * SS_RAD2DEG;
    roll *= SS_RAD2DEG;
    *roll_deg = roll < 0.0 ? roll + 360.0 : roll;
}

/* Entries past the stars' pinhole pixels (2 SS_LIS_MAX_CENTROIDS doubles) and the matches (2 of int64). */
#define HEAD (4 * (int64_t)SS_LIS_MAX_CENTROIDS)

int64_t ss_solve_work_size(const ss_image *img, const ss_solve_params *p)
{
    if (!img || !p || ss_camera_check(&p->camera) != SS_OK) return 0;
    ss_camera pin = ss_camera_pinhole(&p->camera); /* the search's camera: the centroids come through the lens */
    int64_t find = ss_find_work_size(p->camera.width_px, p->camera.height_px, &p->find);
    int64_t search = ss_lis_work_size(img, &pin, &p->lis), refit = ss_refit_work_size(img, SS_LIS_MAX_CENTROIDS);
    if (!find || !search) return 0;
    int64_t later = search > refit ? search : refit;
    return 3 * HEAD + (find > later ? find : later); /* the stars' pixels, the scratch, the largest step */
}

/* Steps 2 to 4 on n stars at raw pixels x[], y[] (brightest first): through the lens, identified, fitted.
 * record[n] out; the scratch of HEAD entries at work[0 ..], the rest after. */
static int solve_stars(const ss_image *img, const ss_solve_params *p, int64_t n, const double *x, const double *y,
                       int64_t *record, ss_solve_result *res, int64_t *work, int64_t work_size)
{
    double *xp = (double *)work, *yp = xp + SS_LIS_MAX_CENTROIDS;
    int64_t *mc = work + 2 * SS_LIS_MAX_CENTROIDS, *ms = mc + SS_LIS_MAX_CENTROIDS, *rest = work + HEAD;
    int64_t rest_size = work_size - HEAD;
    res->stars = n;
    for (int64_t i = 0; i < n; i++) record[i] = -1;
    /* 2: through the lens to the pinhole */
    int st = ss_camera_undistort(&p->camera, n, x, y, xp, yp);
    if (st) return st;
    /* 3: the search, on the camera's pinhole */
    ss_camera pin = ss_camera_pinhole(&p->camera);
    st = ss_identify_lis(img, &pin, &p->lis, n, xp, yp, record, &res->lis, rest, rest_size);
    if (st) return st;
    res->false_probability = res->lis.false_probability;
    if (!res->lis.solved) {
        res->matches = res->lis.matches;
        for (int64_t i = 0; i < n; i++) record[i] = -1;
        return SS_OK;
    }
    res->solved = 1;
    memcpy(res->R, res->lis.R, sizeof res->R);
    res->focal_px = res->lis.focal_px;
    int64_t m = 0;
    for (int64_t i = 0; i < n; i++)
        if (record[i] >= 0) mc[m] = i, ms[m++] = record[i];
    res->matches = m;
    if (p->refit_terms < 0 || m < 4) { /* the search's attitude: its focal length fitted if the field was not told */
        ss_camera lens = pin;
        lens.focal_px = res->focal_px;
        int terms = p->lis.focal_tolerance[0] > 0.0 || p->lis.focal_tolerance[1] > 0.0 ? 0 : -1;
        (void)ss_attitude_covariance(img, &lens, terms, res->R, m, mc, ms, n, xp, yp, res->covariance,
                                     &res->noise_px);
        return SS_OK;
    }
    /* 4: the per-frame fit, about the pinhole's centre */
    double radius = p->refit_radius_px > 0.0 ? p->refit_radius_px : fmax(3.0, 8.0 * p->lis.centroid_noise_px);
    int64_t *oc = rest, *os = rest + SS_LIS_MAX_CENTROIDS;
    st = ss_refit(img, &pin, p->refit_terms, n, xp, yp, res->R, res->focal_px, m, mc, ms, radius, oc, os, &res->refit,
                  rest + 2 * SS_LIS_MAX_CENTROIDS, rest_size - 2 * SS_LIS_MAX_CENTROIDS);
    if (st) return st;
    memcpy(res->R, res->refit.R, sizeof res->R);
    res->focal_px = res->refit.focal_px;
    res->k1 = res->refit.k1;
    res->k2 = res->refit.k2;
    res->matches = res->refit.matches;
    for (int64_t i = 0; i < n; i++) record[i] = -1;
    for (int64_t t = 0; t < res->refit.matches; t++) record[oc[t]] = os[t];
    ss_camera lens = pin;
    lens.focal_px = res->focal_px, lens.k1 = res->k1, lens.k2 = res->k2;
    (void)ss_attitude_covariance(img, &lens, res->refit.order, res->R, res->refit.matches, oc, os, n, xp, yp,
                                 res->covariance, &res->noise_px);
    return SS_OK;
}

static int check_params(const ss_image *img, const ss_solve_params *p, int64_t work_size)
{
    int st = ss_camera_check(&p->camera);
    if (st) return st;
    if (p->refit_terms < -1 || p->refit_terms > 2 || !(p->refit_radius_px >= 0.0 && isfinite(p->refit_radius_px)))
        return SS_EDOMAIN;
    int64_t need = ss_solve_work_size(img, p);
    if (!need) return SS_EDOMAIN;
    return work_size < need ? SS_ETRUNC : SS_OK;
}

int ss_solve_pixels(const ss_image *img, const ss_solve_params *p, const void *pixels, int type, int width, int height,
                    int64_t row_stride, ss_star *stars, int64_t capacity, int64_t *record, ss_solve_result *res,
                    int64_t *work, int64_t work_size)
{
    if (!img || !p || !pixels || !res || !work || (capacity > 0 && (!stars || !record))) return SS_ENULL;
    memset(res, 0, sizeof *res);
    int st = check_params(img, p, work_size);
    if (st) return st;
    if (width != p->camera.width_px || height != p->camera.height_px || capacity < 0) return SS_EDOMAIN;
    int64_t cap = capacity < SS_LIS_MAX_CENTROIDS ? capacity : SS_LIS_MAX_CENTROIDS;
    ss_find_params find = p->find;
    for (int look = 0; look < 2; look++) {
        /* 1: the stars, brightest first (the finder's work: all past the scratch) */
        st = ss_find_stars(pixels, type, width, height, row_stride, &find, stars, cap, &res->find, work + HEAD,
                           work_size - HEAD);
        if (st) return st;
        int64_t n = res->find.found;
        /* their pixels: in the scratch's pinhole slots, which solve_stars reads before it writes them */
        double *x = (double *)(work + HEAD), *y = x + SS_LIS_MAX_CENTROIDS;
        for (int64_t i = 0; i < n; i++) x[i] = stars[i].x_px, y[i] = stars[i].y_px;
        /* the rest of the work (past the pixels) is solve_stars's: the search never reaches back to them */
        int64_t *w2 = work + HEAD + 2 * SS_LIS_MAX_CENTROIDS;
        ss_find_result found = res->find;
        st = solve_stars(img, p, n, x, y, record, res, w2, work_size - HEAD - 2 * SS_LIS_MAX_CENTROIDS);
        res->find = found;
        res->second_look = look;
        if (st || res->solved || n >= SS_SECOND_LOOK_STARS || n >= cap) return st;
        /* a frame of few stars that solved nothing: a second look, deeper */
        find.threshold_sigma = fmax(1.0, SS_SECOND_LOOK_SIGMA * p->find.threshold_sigma);
    }
    return st;
}

int ss_solve_centroids(const ss_image *img, const ss_solve_params *p, int64_t n, const double *x_px,
                       const double *y_px, int64_t *record, ss_solve_result *res, int64_t *work, int64_t work_size)
{
    if (!img || !p || !res || !work || (n > 0 && (!x_px || !y_px || !record))) return SS_ENULL;
    memset(res, 0, sizeof *res);
    int st = check_params(img, p, work_size);
    if (st) return st;
    if (n < 0 || n > SS_LIS_MAX_CENTROIDS) return SS_EDOMAIN;
    for (int64_t i = 0; i < n; i++)
        if (!isfinite(x_px[i]) || !isfinite(y_px[i])) return SS_EDOMAIN;
    return solve_stars(img, p, n, x_px, y_px, record, res, work, work_size);
}
