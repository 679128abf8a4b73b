/*
 * Tracking: a frame identified from a prior attitude known to a few degrees.
 * The predicted field's stars are projected, the image shift most of them
 * agree on is found by voting, nearest-neighbour matches give Wahba's
 * attitude, which is matched and refit twice; too few matches fall back to
 * the lost-in-space search (ss_lis.c). All state sits in the caller's work
 * buffer (the context at its start), so calls on separate buffers may run
 * at once; no allocation.
 */
#include <math.h>
#include <string.h>

#include "ss_identify_internal.h"
#include "ss_mesh_internal.h"

#define TRACK_GRID (32) /* the projected stars' grid over the detector, for nearest-neighbour lookups */
#define TRACK_CAND (16 * SS_LIS_MAX_CENTROIDS) /* match candidates: past it the nearer ones found first */

typedef struct {
    int64_t np;
    int64_t id[SS_MAXPROJ], src[SS_MAXPROJ]; /* record, and its place in the predicted field's list */
    double px[SS_MAXPROJ], py[SS_MAXPROJ];
    int32_t head[TRACK_GRID * TRACK_GRID], next[SS_MAXPROJ];
    double cell_w, cell_h, x0, y0;
} track_grid;

/* A grid coordinate (cells from the grid's edge) as a cell index, clamped into the grid; NaN and any
 * magnitude are safe (never converted out of int's range). */
static int grid_cell(double v)
{
    if (!(v >= 0.0)) return 0;
    if (v >= TRACK_GRID) return TRACK_GRID - 1;
    return (int)v;
}

/* Everything a tracked frame needs, at the start of the caller's work buffer. */
typedef struct {
    int64_t ids[SS_MAXPROJ];         /* the predicted field's stars (image records) */
    double xyz[SS_MAXPROJ][3];       /* ... their directions, decoded once a frame */
    track_grid g;                    /* ... projected */
    track_grid cg;                   /* the centroids, in a grid of their own */
    int64_t cand[TRACK_CAND];        /* the match's (centroid, projected star) candidates (ss_match.c) */
    double cand_d2[TRACK_CAND];
    double resid[SS_LIS_MAX_CENTROIDS], sorted[SS_LIS_MAX_CENTROIDS];
    int64_t mp[SS_LIS_MAX_CENTROIDS];   /* a match's projected star */
    double body[SS_LIS_MAX_CENTROIDS][3], ref[SS_LIS_MAX_CENTROIDS][3]; /* the matches' directions */
    int64_t mc[SS_LIS_MAX_CENTROIDS], ms[SS_LIS_MAX_CENTROIDS];          /* ... centroid and record */
} track_ctx;

#define TRACK_WORDS SS_WORDS(sizeof(track_ctx))

int64_t ss_track_work_size(void) { return TRACK_WORDS; }

/* Point e of grid g at (px, py), in the cell that holds it. */
static void grid_insert(track_grid *g, int64_t e, double px, double py)
{
    int gx = grid_cell((px - g->x0) / g->cell_w), gy = grid_cell((py - g->y0) / g->cell_h);
    g->next[e] = g->head[gy * TRACK_GRID + gx];
    g->head[gy * TRACK_GRID + gx] = (int32_t)e;
}

/* An empty grid over the detector of w x h pixels and a margin. */
static void grid_clear(track_grid *g, double margin_px, int w, int h)
{
    double hw = w / 2.0 + margin_px, hh = h / 2.0 + margin_px;
    g->np = 0;
    g->x0 = -hw;
    g->y0 = -hh;
    g->cell_w = 2.0 * hw / TRACK_GRID;
    g->cell_h = 2.0 * hh / TRACK_GRID;
    for (int k = 0; k < TRACK_GRID * TRACK_GRID; k++) g->head[k] = -1;
}

/* The cnt stars of the predicted field projected with R through the pinhole cam, those within the detector
 * and a margin into t->g. */
static void project_all(track_ctx *t, const double R[9], const ss_camera *cam, double margin_px, int64_t cnt)
{
    track_grid *g = &t->g;
    grid_clear(g, margin_px, cam->width_px, cam->height_px);
    for (int64_t k = 0; k < cnt && g->np < SS_MAXPROJ; k++) {
        double cv[3], px, py;
        ss_to_camera(R, t->xyz[k], cv);
        if (!ss_camera_pixel(cam, cv, &px, &py) || !ss_camera_on_detector(cam, px, py, margin_px)) continue;
        int64_t e = g->np++;
        g->id[e] = t->ids[k];
        g->src[e] = k;
        g->px[e] = px;
        g->py[e] = py;
        grid_insert(g, e, px, py);
    }
}

/* The projected star nearest (x, y) within r, or -1 (ties: the lower entry). */
static int64_t nearest(const track_grid *g, double x, double y, double r)
{
    double ix = 1.0 / g->cell_w, iy = 1.0 / g->cell_h, ax = (x - r - g->x0) * ix, ay = (y - r - g->y0) * iy;
    double bx = (x + r - g->x0) * ix, by = (y + r - g->y0) * iy;
    if (bx < 0.0 || by < 0.0 || ax >= TRACK_GRID || ay >= TRACK_GRID) return -1; /* off the grid */
    /* truncation is floor here: a negative start is clamped to 0 anyway */
    int gx0 = grid_cell(ax), gx1 = grid_cell(bx), gy0 = grid_cell(ay), gy1 = grid_cell(by);
    gx0 = gx0 < 0 ? 0 : gx0;
    gy0 = gy0 < 0 ? 0 : gy0;
    gx1 = gx1 >= TRACK_GRID ? TRACK_GRID - 1 : gx1;
    gy1 = gy1 >= TRACK_GRID ? TRACK_GRID - 1 : gy1;
    int64_t best = -1;
    double bd = r * r;
    for (int gy = gy0; gy <= gy1; gy++)
        for (int gx = gx0; gx <= gx1; gx++)
            for (int32_t e = g->head[gy * TRACK_GRID + gx]; e >= 0; e = g->next[e]) {
                double dx = g->px[e] - x, dy = g->py[e] - y, d2 = dx * dx + dy * dy;
                if (d2 < bd || (d2 == bd && best >= 0 && e < best)) {
                    bd = d2;
                    best = e;
                }
            }
    return best;
}

/* Every projected star of g within r of centroid k at (x, y), as match candidates (code k * g->np + e);
 * SS_ETRUNC once the work is full. */
static int candidates_near(const track_grid *g, int64_t k, double x, double y, double r, ss_match_work *w,
                           int64_t *n_cand)
{
    double ix = 1.0 / g->cell_w, iy = 1.0 / g->cell_h, ax = (x - r - g->x0) * ix, ay = (y - r - g->y0) * iy;
    double bx = (x + r - g->x0) * ix, by = (y + r - g->y0) * iy;
    if (bx < 0.0 || by < 0.0 || ax >= TRACK_GRID || ay >= TRACK_GRID) return SS_OK; /* off the grid */
    int gx0 = grid_cell(ax), gx1 = grid_cell(bx), gy0 = grid_cell(ay), gy1 = grid_cell(by);
    for (int gy = gy0; gy <= gy1; gy++)
        for (int gx = gx0; gx <= gx1; gx++)
            for (int32_t e = g->head[gy * TRACK_GRID + gx]; e >= 0; e = g->next[e]) {
                double dx = g->px[e] - x, dy = g->py[e] - y, d2 = dx * dx + dy * dy;
                if (d2 <= r * r && ss_match_add(w, n_cand, k * g->np + e, d2) != SS_OK) return SS_ETRUNC;
            }
    return SS_OK;
}

/* Match m: centroid k (at x, y) and predicted star e of the grid; returns m + 1. */
static int64_t add_match(track_ctx *t, int64_t m, int64_t k, double x, double y, const ss_camera *cam, int64_t e)
{
    ss_camera_direction(cam, x, y, t->body[m]);
    memcpy(t->ref[m], t->xyz[t->g.src[e]], sizeof t->ref[m]);
    t->mc[m] = k;
    t->ms[m] = t->g.id[e];
    return m + 1;
}

/* The m matches' squared residuals in pixels: (sum, largest) and the largest's place in *worst. */
static double residuals(int64_t m, const double (*ref)[3], const int64_t *mc, const double R[9], const ss_camera *cam,
                        const double *x_px, const double *y_px, double *largest, int64_t *worst)
{
    double sum = 0.0;
    *largest = -1.0;
    *worst = 0;
    for (int64_t t = 0; t < m; t++) {
        double cv[3], px = 0.0, py = 0.0;
        ss_to_camera(R, ref[t], cv);
        ss_camera_pixel(cam, cv, &px, &py);
        double dx = px - x_px[mc[t]], dy = py - y_px[mc[t]], d2 = dx * dx + dy * dy;
        sum += d2;
        if (d2 > *largest) *largest = d2, *worst = t;
    }
    return sum;
}

/* While more than `keep` matches remain and they do not fit (the largest residual above `max_px`, or the RMS
 * above `rms_px`; either may be 0: not asked), the worst match goes and the attitude R is refit: a wrong
 * correspondence (a detection that is not a catalog star, near one) pulls the fit, and the fit then shows
 * it. Returns the matches kept; *rms their RMS residual. */
static int64_t drop_outliers(int64_t m, double (*body)[3], double (*ref)[3], int64_t *mc, int64_t *ms, double R[9],
                             const ss_camera *cam, const double *x_px, const double *y_px, double max_px, double rms_px,
                             int64_t keep, double *rms)
{
    for (;;) {
        double largest;
        int64_t wi;
        double sum = residuals(m, (const double(*)[3])ref, mc, R, cam, x_px, y_px, &largest, &wi);
        ss_match_fit fit;
        ss_match_rms(m, sum, &fit);
        *rms = fit.rms_radial_px; /* radial: what a solution is accepted on, as the search's */
        int bad = (max_px > 0.0 && largest > max_px * max_px) || (rms_px > 0.0 && *rms > rms_px);
        if (m <= keep || !bad) return m;
        for (int64_t t = wi; t + 1 < m; t++) {
            memcpy(body[t], body[t + 1], sizeof body[t]);
            memcpy(ref[t], ref[t + 1], sizeof ref[t]);
            mc[t] = mc[t + 1];
            ms[t] = ms[t + 1];
        }
        m--;
        ss_wahba(m, (const double(*)[3])body, (const double(*)[3])ref, R);
    }
}

/* Whether some point of the grid lies within r of (x, y): the first found will do. */
static int any_within(const track_grid *g, double x, double y, double r)
{
    double ix = 1.0 / g->cell_w, iy = 1.0 / g->cell_h, ax = (x - r - g->x0) * ix, ay = (y - r - g->y0) * iy;
    double bx = (x + r - g->x0) * ix, by = (y + r - g->y0) * iy, r2 = r * r;
    if (bx < 0.0 || by < 0.0 || ax >= TRACK_GRID || ay >= TRACK_GRID) return 0;
    int gx0 = grid_cell(ax), gy0 = grid_cell(ay), gx1 = grid_cell(bx), gy1 = grid_cell(by);
    for (int gy = gy0; gy <= gy1; gy++)
        for (int gx = gx0; gx <= gx1; gx++)
            for (int32_t e = g->head[gy * TRACK_GRID + gx]; e >= 0; e = g->next[e]) {
                double dx = g->px[e] - x, dy = g->py[e] - y;
                if (dx * dx + dy * dy <= r2) return 1;
            }
    return 0;
}

int ss_identify_track(const ss_image *img, const ss_camera *cam, const ss_lis_params *p, const double R_prior[9],
                      double sigma_deg, int64_t n, const double *x_px, const double *y_px, int64_t *record,
                      ss_lis_result *res, int64_t *work, int64_t work_size)
{
    if (!img || !cam || !p || !R_prior || !res || !record || !work || (n > 0 && (!x_px || !y_px))) return SS_ENULL;
    memset(res, 0, sizeof *res);
    for (int64_t i = 0; i < n; i++) record[i] = -1;
    if (!img->data) return SS_EDOMAIN;
    if (n < 0 || n > SS_LIS_MAX_CENTROIDS || !(sigma_deg >= 0.0 && sigma_deg <= 10.0)) return SS_EDOMAIN;
    if (ss_camera_check(cam) != SS_OK || cam->cx_px != 0.0 || cam->cy_px != 0.0 || cam->k1 != 0.0 || cam->k2 != 0.0)
        return SS_EDOMAIN; /* a pinhole: the centroids come through the lens first */
    for (int k = 0; k < 9; k++)
        if (!isfinite(R_prior[k])) return SS_EDOMAIN;
    for (int64_t i = 0; i < n; i++)
        if (!isfinite(x_px[i]) || !isfinite(y_px[i])) return SS_EDOMAIN;
    if (work_size < TRACK_WORDS) return SS_ETRUNC;
    track_ctx *t = (track_ctx *)work;
    track_grid *g = &t->g, *cg = &t->cg;
    double f = cam->focal_px, sigma = p->centroid_noise_px;
    double match_r = p->match_radius_px > 0.0 ? p->match_radius_px : fmax(3.0, 8.0 * sigma);
    double rms_limit = p->rms_limit_px > 0.0 ? p->rms_limit_px : fmax(1.0, 2.5 * sigma);
    double s_rad = sigma_deg * SS_DEG2RAD;
    double axis_off[3] = {sin(s_rad), 0.0, cos(s_rad)}, shift_px = 0.0, unused; /* how far a star may have moved */
    ss_camera_pixel(cam, axis_off, &shift_px, &unused);
    double shift_r = shift_px + match_r;
    double half_diag = hypot(cam->width_px, cam->height_px) / 2.0;
    double vote_r = match_r + s_rad * half_diag * 1.2 + 2.0;             /* after a shift: the roll part */
    double fov_radius = ss_camera_reach_deg(cam, f);
    int64_t cnt = 0;
    double ra, dec;
    ss_boresight(R_prior, &ra, &dec);
    double radius = fov_radius + sigma_deg + 0.1;
    int st = ss_image_cone(img, ra, dec, radius > 90.0 ? 90.0 : radius, t->ids, SS_MAXPROJ, &cnt);
    if (st && st != SS_ETRUNC) return st;
    if (cnt > SS_MAXPROJ) cnt = SS_MAXPROJ;
    for (int64_t k = 0; k < cnt; k++) ss_star_xyz(img, t->ids[k], t->xyz[k]);
    project_all(t, R_prior, cam, shift_r, cnt);
    /* the shift most of the predicted stars agree on: each star's centroids within the prior's error give a
     * shift; the shift that brings most other stars onto a centroid wins (stars, not centroids, vote:
     * detections that are not catalog stars cannot outvote them) */
    grid_clear(cg, shift_r, cam->width_px, cam->height_px);
    for (int64_t k = 0; k < n; k++) {
        int64_t e = cg->np++;
        cg->id[e] = k;
        cg->src[e] = k;
        cg->px[e] = x_px[k];
        cg->py[e] = y_px[k];
        grid_insert(cg, e, x_px[k], y_px[k]);
    }
    int64_t best_votes = 0;
    double best_dx = 0.0, best_dy = 0.0;
    int64_t ns = g->np < 24 ? g->np : 24;
    for (int64_t a = 0; a < ns && best_votes < 6; a++) { /* six stars agreeing leave no doubt: stop there */
        int gx0 = grid_cell((g->px[a] - shift_r - cg->x0) / cg->cell_w);
        int gx1 = grid_cell((g->px[a] + shift_r - cg->x0) / cg->cell_w);
        int gy0 = grid_cell((g->py[a] - shift_r - cg->y0) / cg->cell_h);
        int gy1 = grid_cell((g->py[a] + shift_r - cg->y0) / cg->cell_h);
        for (int gy = gy0; gy <= gy1; gy++)
            for (int gx = gx0; gx <= gx1; gx++)
                for (int32_t e = cg->head[gy * TRACK_GRID + gx]; e >= 0; e = cg->next[e]) {
                    double dx = g->px[a] - cg->px[e], dy = g->py[a] - cg->py[e]; /* star - centroid */
                    if (dx * dx + dy * dy > shift_r * shift_r) continue;
                    int64_t votes = 1;
                    for (int64_t b = 0; b < ns && votes + (ns - b) >= best_votes; b++)
                        if (b != a) votes += any_within(cg, g->px[b] - dx, g->py[b] - dy, vote_r);
                    if (votes > best_votes ||
                        (votes == best_votes && dx * dx + dy * dy < best_dx * best_dx + best_dy * best_dy)) {
                        best_votes = votes;
                        best_dx = dx;
                        best_dy = dy;
                    }
                }
    }
    /* correspondences under the winning shift, an attitude from them, then nearest matches at the match
     * radius and a refit, twice */
    double(*body)[3] = t->body, (*ref)[3] = t->ref;
    int64_t *mc = t->mc, *ms = t->ms;
    double R[9];
    memcpy(R, R_prior, sizeof R);
    int64_t m = 0;
    if (best_votes >= 2) {
        for (int64_t k = 0; k < n; k++) {
            int64_t e = nearest(g, x_px[k] + best_dx, y_px[k] + best_dy, vote_r);
            if (e < 0) continue;
            m = add_match(t, m, k, x_px[k], y_px[k], cam, e);
        }
        if (m >= 2) ss_wahba(m, (const double(*)[3])body, (const double(*)[3])ref, R);
        double rms0;
        m = drop_outliers(m, body, ref, mc, ms, R, cam, x_px, y_px, match_r, 0.0, 3, &rms0);
        for (int it = 0; it < 2 && m >= 2; it++) {
            project_all(t, R, cam, match_r, cnt);
            /* one to one, nearest first (ss_match_one_to_one, the search's and the refit's rule) */
            ss_match_work w = {t->cand, t->cand_d2, TRACK_CAND, t->resid, t->sorted};
            int64_t n_cand = 0;
            for (int64_t k = 0; k < n; k++)
                if (candidates_near(g, k, x_px[k], y_px[k], match_r, &w, &n_cand) != SS_OK) break;
            int64_t n_one = ss_match_one_to_one(&w, n_cand, g->np, t->mc, t->mp);
            m = 0;
            for (int64_t q = 0; q < n_one; q++) {
                int64_t k = t->mc[q], e = t->mp[q];
                m = add_match(t, m, k, x_px[k], y_px[k], cam, e);
            }
            if (m >= 2) ss_wahba(m, (const double(*)[3])body, (const double(*)[3])ref, R);
        }
    }
    /* while the RMS is above its limit, the worst match goes and the attitude is refit */
    double rms = 0.0;
    m = drop_outliers(m, body, ref, mc, ms, R, cam, x_px, y_px, 0.0, rms_limit, 3, &rms);
    res->triads = 0;
    res->pyramids = best_votes;
    if (m >= 3 && rms <= rms_limit) { /* with the prior, three stars agreeing are enough */
        res->solved = 1;
        res->matches = m;
        res->false_probability = 0.0;
        res->focal_px = f;
        memcpy(res->R, R, sizeof R);
        for (int64_t q = 0; q < m; q++) record[mc[q]] = ms[q];
        return SS_OK;
    }
    /* too few matches: lost in space (needs the pair section) */
    if (!img->pairs) return SS_OK;
    st = ss_identify_lis(img, cam, p, n, x_px, y_px, record, res, work, work_size);
    res->lost_in_space = 1;
    return st;
}
