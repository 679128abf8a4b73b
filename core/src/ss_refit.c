/*
 * The per-frame fit of a solved frame's focal length, radial distortion and attitude (what
 * starsieve.identify.distortion.refine does, the same steps in the same order): from the search's attitude,
 * focal length and matches, ROUNDS times: linear least squares for (f, f k1, f k2) on the matched stars'
 * pinhole images (the normal equations, 3 x 3 at most), Wahba's attitude on the centroids' directions through
 * that lens, and every catalog star of the field projected and matched again (one to one, nearest first,
 * then the gate of 4 median residuals, never under 2 px); a round that loses matches is not taken. A fit of
 * an order its matches cannot carry (4, 20, 40 for none, k1, k2) takes the order below, and so does one whose
 * RMS over the search's matches is no better than the order below's. No allocation, no state: the caller's
 * work holds the projections.
 */
#include <math.h>
#include <string.h>

#include "ss_identify_internal.h"

#define ROUNDS (4)
static const int64_t MIN_MATCHES[3] = {4, 20, 40};

typedef struct {
    const ss_image *img;
    const ss_camera *cam; /* the detector (its principal point and lens are the fit's, about the centre) */
    int64_t n;
    const double *x, *y;
    int64_t n_near;
    const int64_t *near; /* the catalog records within the field's reach */
    double *px, *py;     /* n_near: the projections of those on the detector, compacted */
    int64_t *on;         /* n_near: which of near[] each is */
    int64_t *cand;       /* candidates (centroid, star) and their distances, for the match */
    double *cand_d2;
    int64_t cand_cap;
    double *resid, *sorted;
    double (*uu)[2], (*body)[3], (*ref)[3]; /* SS_LIS_MAX_CENTROIDS each: a round's pinhole images and directions */
    int64_t *m2c, *m2s;                     /* SS_LIS_MAX_CENTROIDS each: a round's matches */
} refit_ctx;

/* The work refit's context takes past the projections (int64 entries, SS_LIS_MAX_CENTROIDS of each array). */
#define SCRATCH_WORDS (14 * (int64_t)SS_LIS_MAX_CENTROIDS)

/* The fit's lens: the detector of cam with focal length f and distortion k1, k2, about the centre. */
static ss_camera lens_of(const ss_camera *cam, double f, double k1, double k2)
{
    ss_camera lens = ss_camera_pinhole(cam);
    lens.focal_px = f, lens.k1 = k1, lens.k2 = k2;
    return lens;
}

/* The gated one-to-one match (ss_match_gated, no ambiguity rule: the search has settled the solution) of the
 * centroids to the n_on on-detector projections (c->px, c->py): (mc, ms, ms an index into near[]), their
 * count. Past the candidates' cap the nearer ones found first are matched (the bound on the work). */
static int64_t match(refit_ctx *c, int64_t n_on, double radius, int64_t *mc, int64_t *ms)
{
    ss_match_work w = {c->cand, c->cand_d2, c->cand_cap, c->resid, c->sorted};
    ss_match_fit fit;
    (void)ss_match_gated(&w, c->n, c->x, c->y, n_on, c->px, c->py, radius, 0, mc, ms, &fit);
    for (int64_t t = 0; t < fit.n; t++) ms[t] = c->on[ms[t]];
    return fit.n;
}

/* The RMS per axis over matches (centroid mc, near star ms) of the lens (f, k1, k2) at attitude R. */
static double rms(const refit_ctx *c, const double R[9], double f, double k1, double k2, int64_t m, const int64_t *mc,
                  const int64_t *ms, int star_is_record)
{
    double ss = 0.0;
    ss_camera lens = lens_of(c->cam, f, k1, k2);
    for (int64_t t = 0; t < m; t++) {
        double v[3], cv[3], px = 0.0, py = 0.0;
        ss_star_xyz(c->img, star_is_record ? ms[t] : c->near[ms[t]], v);
        ss_to_camera(R, v, cv);
        ss_camera_pixel(&lens, cv, &px, &py);
        double dx = px - c->x[mc[t]], dy = py - c->y[mc[t]];
        ss += dx * dx + dy * dy;
    }
    ss_match_fit fit;
    ss_match_rms(m, ss, &fit);
    return fit.rms_axis_px;
}

/* Solve the symmetric k x k system A p = b (k <= 3) by Gauss-Jordan with partial pivoting; its inverse into
 * inv (for the covariance). 0 if singular. */
static int solve_sym(int k, double A[3][3], double b[3], double p[3], double inv[3][3])
{
    double M[3][7];
    for (int i = 0; i < k; i++) {
        for (int j = 0; j < k; j++) M[i][j] = A[i][j];
        for (int j = 0; j < k; j++) M[i][k + j] = i == j;
        M[i][2 * k] = b[i];
    }
    for (int col = 0; col < k; col++) {
        int piv = col;
        for (int r = col + 1; r < k; r++)
            if (fabs(M[r][col]) > fabs(M[piv][col])) piv = r;
        if (!(fabs(M[piv][col]) > 0.0)) return 0;
        if (piv != col)
            for (int j = 0; j <= 2 * k; j++) {
                double t = M[col][j];
                M[col][j] = M[piv][j];
                M[piv][j] = t;
            }
        double d = M[col][col];
        for (int j = 0; j <= 2 * k; j++) M[col][j] /= d;
        for (int r = 0; r < k; r++) {
            if (r == col) continue;
            double fac = M[r][col];
            for (int j = 0; j <= 2 * k; j++) M[r][j] -= fac * M[col][j];
        }
    }
    for (int i = 0; i < k; i++) {
        p[i] = M[i][2 * k];
        for (int j = 0; j < k; j++) inv[i][j] = M[i][k + j];
    }
    return 1;
}

/* One fit at `order` (0, 1, 2); its result in *out (rms over the search's matches). */
static void fit_order(refit_ctx *c, int order, const double R0[9], double f0, int64_t m0, const int64_t *c0,
                      const int64_t *s0, double radius, int64_t *mc, int64_t *ms, ss_refit_result *out)
{
    double R[9], f = f0, k1 = 0.0, k2 = 0.0, cov[3][3] = {{0}};
    memset(out, 0, sizeof *out); /* its padding too: a result is the same bytes on every call */
    memcpy(R, R0, sizeof R);
    out->rms_start_px = rms(c, R, f, 0.0, 0.0, m0, c0, s0, 1);
    /* the search's matches, as indices into near[] */
    int64_t m = 0;
    for (int64_t t = 0; t < m0; t++)
        for (int64_t q = 0; q < c->n_near; q++)
            if (c->near[q] == s0[t]) {
                mc[m] = c0[t];
                ms[m++] = q;
                break;
            }
    int k = order;
    for (int round = 0; round < ROUNDS; round++) {
        k = order;
        while (k > 0 && m < MIN_MATCHES[k]) k--;
        double A[3][3] = {{0}}, b[3] = {0}, p[3] = {0, 0, 0}, inv[3][3];
        double(*uu)[2] = c->uu;
        for (int64_t t = 0; t < m; t++) {
            double v[3], cv[3];
            ss_star_xyz(c->img, c->near[ms[t]], v);
            ss_to_camera(R, v, cv);
            double u = 0.0, w = 0.0;
            ss_camera_pinhole_uv(cv, &u, &w);
            double r2 = u * u + w * w;
            uu[t][0] = u, uu[t][1] = w;
            double au[3] = {u, u * r2, u * r2 * r2}, av[3] = {w, w * r2, w * r2 * r2};
            for (int i = 0; i <= k; i++) {
                for (int j = 0; j <= k; j++) A[i][j] += au[i] * au[j] + av[i] * av[j];
                b[i] += au[i] * c->x[mc[t]] + av[i] * c->y[mc[t]];
            }
        }
        if (!solve_sym(k + 1, A, b, p, inv)) break;
        double ssr = 0.0;
        for (int64_t t = 0; t < m; t++) {
            double u = uu[t][0], w = uu[t][1], r2 = u * u + w * w, au[3] = {u, u * r2, u * r2 * r2},
                   av[3] = {w, w * r2, w * r2 * r2}, ex = c->x[mc[t]], ey = c->y[mc[t]];
            for (int i = 0; i <= k; i++) ex -= p[i] * au[i], ey -= p[i] * av[i];
            ssr += ex * ex + ey * ey;
        }
        int64_t dof = 2 * m - (k + 1) - 3;
        memset(cov, 0, sizeof cov);
        for (int i = 0; i <= k; i++)
            for (int j = 0; j <= k; j++) cov[i][j] = inv[i][j] * ssr / (double)(dof > 1 ? dof : 1);
        f = p[0];
        k1 = k >= 1 ? p[1] / f : 0.0;
        k2 = k >= 2 ? p[2] / f : 0.0;
        ss_camera lens = lens_of(c->cam, f, k1, k2);
        if (ss_camera_check(&lens) != SS_OK || !(ss_camera_field_deg(f, lens.width_px) <= 90.0)) {
            k1 = k2 = 0.0; /* a fit no lens can be: the pinhole */
            k = 0;
            lens.k1 = lens.k2 = 0.0;
            if (ss_camera_check(&lens) != SS_OK) break;
        }
        double(*body)[3] = c->body, (*ref)[3] = c->ref;
        for (int64_t t = 0; t < m; t++) {
            ss_camera_direction(&lens, c->x[mc[t]], c->y[mc[t]], body[t]);
            ss_star_xyz(c->img, c->near[ms[t]], ref[t]);
        }
        ss_wahba(m, (const double(*)[3])body, (const double(*)[3])ref, R);
        /* every star of the field through the new lens: those on the detector (2 px margin) */
        int64_t n_on = 0;
        for (int64_t q = 0; q < c->n_near; q++) {
            double v[3], cv[3];
            ss_star_xyz(c->img, c->near[q], v);
            ss_to_camera(R, v, cv);
            if (ss_camera_sees(&lens, cv, 2.0, c->px + n_on, c->py + n_on)) c->on[n_on++] = q; /* compacted */
        }
        int64_t *m2c = c->m2c, *m2s = c->m2s;
        int64_t m2 = match(c, n_on, radius, m2c, m2s);
        if (m2 >= m) {
            memcpy(mc, m2c, (size_t)m2 * sizeof *mc);
            memcpy(ms, m2s, (size_t)m2 * sizeof *ms);
            m = m2;
        }
    }
    memcpy(out->R, R, sizeof out->R);
    out->focal_px = f, out->k1 = k1, out->k2 = k2, out->order = k;
    out->sigma_focal_px = sqrt(fmax(cov[0][0], 0.0));
    out->sigma_k1 = sqrt(fmax(cov[1][1], 0.0)) / f;
    out->sigma_k2 = sqrt(fmax(cov[2][2], 0.0)) / f;
    out->matches = m;
    out->rms_px = rms(c, R, f, k1, k2, m0, c0, s0, 1);
}

int64_t ss_refit_work_size(const ss_image *img, int64_t n)
{
    (void)img;
    return 6 * (int64_t)SS_MAXPROJ + 2 * (64 * (n > 0 ? n : 1) + 64) + 6 * (int64_t)SS_LIS_MAX_CENTROIDS +
           SCRATCH_WORDS + 16;
}

int ss_refit(const ss_image *img, const ss_camera *cam, int terms, int64_t n, const double *x_px, const double *y_px,
             const double R[9], double focal_px, int64_t n_matches, const int64_t *centroid, const int64_t *record,
             double match_radius_px, int64_t *out_centroid, int64_t *out_record, ss_refit_result *res, int64_t *work,
             int64_t work_size)
{
    if (!img || !cam || !R || !res || !work || (n > 0 && (!x_px || !y_px)) ||
        (n_matches > 0 && (!centroid || !record || !out_centroid || !out_record)))
        return SS_ENULL;
    memset(res, 0, sizeof *res);
    if (ss_camera_check(cam) != SS_OK || terms < 0 || terms > 2 || n < 0 || n > SS_LIS_MAX_CENTROIDS ||
        n_matches < 4 || n_matches > n || !(focal_px > 0.0 && isfinite(focal_px)) ||
        !(match_radius_px > 0.0 && isfinite(match_radius_px)))
        return SS_EDOMAIN;
    for (int k = 0; k < 9; k++)
        if (!isfinite(R[k])) return SS_EDOMAIN;
    for (int64_t t = 0; t < n_matches; t++)
        if (centroid[t] < 0 || centroid[t] >= n || record[t] < 0 ||
            record[t] >= (int64_t)img->n_stars + (img->tier ? (int64_t)img->tier->n_stars : 0))
            return SS_EDOMAIN;
    if (work_size < ss_refit_work_size(img, n)) return SS_ETRUNC;
    refit_ctx c;
    memset(&c, 0, sizeof c);
    c.img = img, c.cam = cam, c.n = n, c.x = x_px, c.y = y_px;
    int64_t *near = work;
    c.px = (double *)(work + SS_MAXPROJ);
    c.py = (double *)(work + 2 * SS_MAXPROJ);
    c.on = work + 3 * SS_MAXPROJ;
    c.cand_cap = 64 * n + 64;
    c.cand = work + 6 * SS_MAXPROJ;
    c.cand_d2 = (double *)(c.cand + c.cand_cap);
    c.resid = (double *)(c.cand + 2 * c.cand_cap);
    c.sorted = c.resid + SS_LIS_MAX_CENTROIDS;
    int64_t *mc = (int64_t *)(c.sorted + SS_LIS_MAX_CENTROIDS), *ms = mc + SS_LIS_MAX_CENTROIDS;
    int64_t *lc = ms + SS_LIS_MAX_CENTROIDS, *ls = lc + SS_LIS_MAX_CENTROIDS, *scratch = ls + SS_LIS_MAX_CENTROIDS;
    c.uu = (double(*)[2])scratch;
    c.body = (double(*)[3])(scratch + 2 * SS_LIS_MAX_CENTROIDS);
    c.ref = (double(*)[3])(scratch + 5 * SS_LIS_MAX_CENTROIDS);
    c.m2c = scratch + 8 * SS_LIS_MAX_CENTROIDS;
    c.m2s = scratch + 9 * SS_LIS_MAX_CENTROIDS;
    /* the stars within the field's reach of the boresight (the pinhole's corner, 5% and 0.2 deg more), at the
     * shorter of the told focal length and the search's: a field told too narrow is the wider one found */
    double f_reach = focal_px < cam->focal_px ? focal_px : cam->focal_px;
    double ra, dec, reach = ss_camera_reach_deg(cam, f_reach) * 1.05 + 0.2;
    ss_boresight(R, &ra, &dec);
    int st = ss_image_verify_cone(img, ra, dec, reach > 89.0 ? 89.0 : reach, near, SS_MAXPROJ, &c.n_near);
    if (st == SS_ETRUNC) c.n_near = SS_MAXPROJ;
    else if (st) return st;
    c.near = near;
    ss_refit_result fit, lower;
    fit_order(&c, terms, R, focal_px, n_matches, centroid, record, match_radius_px, mc, ms, &fit);
    while (fit.order > 0) {
        fit_order(&c, fit.order - 1, R, focal_px, n_matches, centroid, record, match_radius_px, lc, ls, &lower);
        if (lower.rms_px <= fit.rms_px) {
            memcpy(&fit, &lower, sizeof fit);
            memcpy(mc, lc, (size_t)lower.matches * sizeof *mc);
            memcpy(ms, ls, (size_t)lower.matches * sizeof *ms);
        } else {
            break;
        }
    }
    memcpy(res, &fit, sizeof fit);
    for (int64_t t = 0; t < fit.matches; t++) {
        out_centroid[t] = mc[t];
        out_record[t] = near[ms[t]];
    }
    return SS_OK;
}
