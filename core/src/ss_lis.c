/*
 * Lost-in-space identification on an image with its pair section (version 2 or 3): the
 * pyramid of Mortari et al. (2004), as starsieve.identify.matcher does it
 * (the reference; the tests compare the two frame by frame).
 *
 * For each triad of the brightest centroids, in the pyramid's order, the
 * catalog triangles whose sides fall in the angle windows of the triad's
 * sides and whose handedness agrees; each confirmed by a fourth centroid
 * whose three angles match too. A pyramid gives an attitude (Wahba's
 * problem, Davenport's q-method); the catalog stars of that field are
 * projected and each centroid takes the nearest free one within the match
 * radius; the attitude is refit to all matches and matched again. A
 * solution is accepted when its false-match bound (chance pyramids of this
 * shape times pyramids tried times the binomial chance of its extra
 * matches) is below the limit. The work is bounded by triads and pyramids,
 * the memory by the caller's work buffer: no allocation, and no state kept
 * between calls: the search's context (its windows, directions and matches)
 * sits at the start of the caller's work buffer, so calls on separate
 * buffers may run at once.
 */
#include <math.h>
#include <string.h>

#include "ss_identify_internal.h"
#include "ss_mesh_internal.h"

#define MAXC SS_LIS_MAX_PATTERN /* centroids a pattern may use */
#define NWIN (MAXC * (MAXC - 1) / 2)
/* The fixed part of the work buffer (int64 entries): projections (id, x, y) and match candidates (code, d2). */
#define CAND_CAP(n) (64 * (int64_t)(n) + 64)
#define FIXED_WORK(n) (3 * (int64_t)SS_MAXPROJ + 2 * CAND_CAP(n))
#define DIRECT_STARS (16384) /* up to this many stars, a window's partners are found by direct address */

void ss_lis_defaults(ss_lis_params *p)
{
    memset(p, 0, sizeof *p);
    p->centroid_noise_px = 0.3;
    p->noise_steps = 3;
    p->focal_tolerance[0] = 0.001;
    p->focal_tolerance[1] = 0.01;
    p->n_passes = 2;
    p->pattern_stars = 10;
    p->deep_pattern_stars = 16;
    p->max_triads = 200;
    p->max_pyramids = 100;
    p->max_false_probability = 1e-7;
}

/* ---- a pair window: the catalog pairs of one centroid pair's angle, with its lookups ---- */

typedef struct {
    int ready;
    int64_t m;       /* pairs */
    uint32_t *a, *b; /* m: the pairs, in angle order */
    int64_t *pset;   /* 2^pbits: the pairs' keys lo << 32 | hi, open addressing, -1 empty (membership) */
    int64_t *skey;   /* 2^sbits: stars, open addressing, -1 empty */
    int32_t *shead, *stail; /* 2^sbits: each star's first and last oriented entry */
    int32_t *next;   /* 2m: the star's next oriented entry, -1 at its end (the oriented list's order) */
    int32_t *direct; /* n_stars (small catalogs): each star's first oriented entry, -1 if none */
    uint32_t *partner; /* 2m: the other star of each oriented entry */
    int pbits, sbits;
    int has_set, has_partners; /* each lookup structure is built on first use */
    uint64_t *sfilter, *pfilter; /* bit filters of the stars and the pairs, 16 bits an entry: most misses stop */
    int sfbits, pfbits;
} window;

typedef struct {
    int64_t n;           /* matches */
    int64_t c[SS_LIS_MAX_CENTROIDS];
    int64_t s[SS_LIS_MAX_CENTROIDS];
    int64_t n_proj;
} matches;

typedef struct {
    double R[9], f, p_false;
    matches m;
} solution;

static uint64_t hash64(uint64_t k) { return k * 0x9e3779b97f4a7c15ULL; }

/* The directions of centroids 0 .. n-1 through the search's pinhole at focal length f (ss_camera_direction). */
static void directions_at(const ss_camera *cam, double f, const double *x, const double *y, int64_t n, double (*d)[3])
{
    ss_camera pin = *cam;
    pin.focal_px = f;
    for (int64_t i = 0; i < n; i++) ss_camera_direction(&pin, x[i], y[i], d[i]);
}

static int bits_for(int64_t n)
{
    int b = 4;
    while (((int64_t)1 << b) < 2 * n) b++;
    return b;
}

typedef struct {
    const ss_image *img;
    ss_camera cam;   /* the pinhole the centroids are on (its focal length the told one; each pass's band's own) */
    const ss_lis_params *p;
    double f0, tol, match_r, rms_limit, density;
    int64_t tried_before, band_tried; /* pyramids verified by the pass's bands before this one, and by this */
    int64_t n;        /* centroids */
    const double *x, *y;
    double d[MAXC][3]; /* directions of the pattern centroids at the pass's focal length */
    double ang[MAXC][MAXC]; /* their angles, radians */
    double d0[SS_LIS_MAX_CENTROIDS][3];    /* every centroid's direction at the nominal focal length */
    double d_fit[SS_LIS_MAX_CENTROIDS][3]; /* ... and at a fitted one */
    double body[SS_LIS_MAX_CENTROIDS][3], ref[SS_LIS_MAX_CENTROIDS][3]; /* a fit's matched directions */
    double resid[SS_LIS_MAX_CENTROIDS], sorted[SS_LIS_MAX_CENTROIDS];   /* a solution's residuals, px */
    int64_t proj_of[SS_LIS_MAX_CENTROIDS];                               /* a match's projected star */
    double xt[SS_LIS_MAX_CENTROIDS], yt[SS_LIS_MAX_CENTROIDS];           /* the centroids turned: the fainter pass */
    window win[NWIN];
    int64_t *work, work_size, used;
    int64_t *proj_id;  /* SS_MAXPROJ */
    double *proj_x, *proj_y; /* SS_MAXPROJ each */
    int64_t *cand;     /* candidate (centroid, star) codes for matching */
    double *cand_d2;
    int64_t cand_cap;
    int overflow;
    matches m;               /* a verification's matches */
    solution sol, best;      /* the search's latest and best solutions */
    solution kept;           /* the first passes' best, while the fainter pass searches */
    int64_t steps;           /* work done: pairs read, candidates tested */
    int64_t max_steps;       /* the frame's bound: SS_LIS_MAX_STEPS times the bands of its widest pass */
    int64_t pat_cand[SS_PAT_MAX_CANDIDATES][4]; /* a pattern pass's candidates of one combination */
    int stopped;             /* the bound was reached */
} lis_ctx;

#define STOP (1) /* an internal status: the step bound is spent, the search ends unsolved */

typedef struct {
    double ftol; /* the pass's focal tolerance */
    int stars;   /* its pool: the brightest centroids its patterns are drawn from */
    int quick;   /* a fifth of the work */
} pass_plan;

/* Count k steps of work before doing it; 1 (and c->stopped), with the work not done, when it would pass the
 * frame's bound: c->steps never exceeds c->max_steps. */
static int spend(lis_ctx *c, int64_t k)
{
    if (c->stopped || c->steps + k > c->max_steps) {
        c->stopped = 1;
        return 1;
    }
    c->steps += k;
    return 0;
}

/* The work buffer's first entries hold the context; the fixed part and the windows follow. */
#define CTX_WORDS SS_WORDS(sizeof(lis_ctx))

static int64_t *take(lis_ctx *c, int64_t n)
{
    if (c->used + n > c->work_size) {
        c->overflow = 1;
        return NULL;
    }
    int64_t *p = c->work + c->used;
    c->used += n;
    return p;
}

static int widx(int i, int j)
{
    if (i > j) {
        int t = i;
        i = j;
        j = t;
    }
    return j * (j - 1) / 2 + i;
}

/* The tolerances of rung k of the noise ladder (pixels): the noise SS_LIS_NOISE_STEP^k times the first,
 * and from it whatever the caller left 0. */
static void rung_tolerances(const ss_lis_params *p, int k, double *tol_px, double *match_px, double *rms_px)
{
    double sigma = p->centroid_noise_px;
    for (int s = 0; s < k; s++) sigma *= SS_LIS_NOISE_STEP;
    *tol_px = p->tolerance_px > 0.0 ? p->tolerance_px : fmax(1.5, 4.0 * sigma);
    *match_px = p->match_radius_px > 0.0 ? p->match_radius_px : fmax(3.0, 8.0 * sigma);
    *rms_px = p->rms_limit_px > 0.0 ? p->rms_limit_px : fmax(1.0, 2.5 * sigma);
}

/* The angle of image records s and t, radians. */
static double star_angle(const lis_ctx *c, int64_t s, int64_t t)
{
    double vs[3], vt[3];
    ss_star_xyz(c->img, s, vs);
    ss_star_xyz(c->img, t, vt);
    return acos(ss_clamp1(ss_dot3(vs, vt)));
}

/* The scale check: the catalog angles cat_a, cat_b of two centroid pairs measured m_a, m_b must share one
 * scale, whatever the focal length: cat = s m + e, |e| <= tol each, so |cat_b m_a - cat_a m_b| <= tol (m_a +
 * m_b). A pass over a wide focal range keeps only the triangles and pyramids of one scale. */
static int same_scale(double cat_a, double m_a, double cat_b, double m_b, double tol)
{
    return fabs(cat_b * m_a - cat_a * m_b) <= tol * (m_a + m_b);
}

/* The window of centroids i, j at focal tolerance ftol (built on first use, then cached for the pass). */
static window *get_window(lis_ctx *c, int i, int j, double ftol)
{
    window *w = &c->win[widx(i, j)];
    if (w->ready) return w;
    double ang = c->ang[i][j];
    double eps = c->tol + ftol * ang;
    double lo = ang - eps, hi = ang + eps;
    int64_t first, last;
    double lo_deg = lo > 0.0 ? lo * SS_RAD2DEG : 0.0, hi_deg = hi * SS_RAD2DEG < 180.0 ? hi * SS_RAD2DEG : 180.0;
    if (ss_image_pair_range(c->img, lo_deg, hi_deg, &first, &last)) first = last = 0;
    /* trim the k-vector's superset to the exact window (pairs sorted by angle), in cosines: angle >= lo
     * is cos <= cos(lo) */
    double c_lo = lo > 0.0 ? cos(lo) : 2.0, c_hi = cos(hi), cs;
    uint32_t pi, pj;
    while (first < last) {
        ss_image_pair(c->img, first, &pi, &pj, &cs);
        if (cs <= c_lo) break;
        first++;
    }
    while (last > first) {
        ss_image_pair(c->img, last - 1, &pi, &pj, &cs);
        if (cs >= c_hi) break;
        last--;
    }
    int64_t m = last - first;
    if (spend(c, m + 1)) return NULL;
    int64_t *mem = take(c, m + 1);
    if (!mem) return NULL;
    w->m = m;
    w->a = (uint32_t *)mem;
    w->b = w->a + m;
    w->has_set = w->has_partners = 0;
    const unsigned char *pr = c->img->pairs;
    if (c->img->pair_record == 4) {
        for (int64_t k = 0; k < m; k++) {
            const unsigned char *r = pr + 4 * (size_t)(first + k);
            w->a[k] = (uint32_t)(r[0] | (r[1] << 8));
            w->b[k] = (uint32_t)(r[2] | (r[3] << 8));
        }
    } else {
        for (int64_t k = 0; k < m; k++) ss_image_pair(c->img, first + k, &w->a[k], &w->b[k], NULL);
    }
    w->ready = 1;
    return w;
}

/* The window's pair set (membership), built on first use. */
static int need_set(lis_ctx *c, window *w)
{
    if (w->has_set) return 1;
    int64_t m = w->m;
    if (spend(c, m + 1)) return 0;
    int pbits = bits_for(m);
    int64_t psize = (int64_t)1 << pbits;
    int fbits = bits_for(8 * m); /* 2^fbits >= 16 bits a pair, and one word at least */
    if (fbits < 6) fbits = 6;
    int64_t fwords = ((int64_t)1 << fbits) / 64;
    int64_t *mem = take(c, psize + fwords);
    if (!mem) return 0;
    w->pset = mem;
    w->pbits = pbits;
    w->pfilter = (uint64_t *)(mem + psize);
    w->pfbits = fbits;
    memset(w->pset, 0xff, (size_t)psize * sizeof(int64_t)); /* -1: empty */
    memset(w->pfilter, 0, (size_t)fwords * sizeof(uint64_t));
    for (int64_t k = 0; k < m; k++) {
        int64_t key = ((int64_t)w->a[k] << 32) | w->b[k]; /* a < b in the image */
        uint64_t f = hash64((uint64_t)key) >> (64 - fbits);
        w->pfilter[f >> 6] |= (uint64_t)1 << (f & 63);
        uint64_t h = hash64((uint64_t)key) >> (64 - pbits);
        while (w->pset[h] != -1) h = (h + 1) & (uint64_t)(psize - 1);
        w->pset[h] = key;
    }
    w->has_set = 1;
    return 1;
}

/* The window's partners by star (both orientations, in the oriented list's order: (a, b) of every pair,
 * then (b, a)), built on first use: per star a chain of its entries. */
static int need_partners(lis_ctx *c, window *w)
{
    if (w->has_partners) return 1;
    int64_t m = w->m;
    if (spend(c, 2 * m + 1)) return 0;
    int64_t ns = (int64_t)c->img->n_stars;
    if (ns <= DIRECT_STARS) { /* a table of the catalog's stars: no hashing, and pair tests walk a chain */
        int64_t *mem = take(c, (ns + 1) / 2 + 1 + 2 * m + (2 * m + 1) / 2 + 1);
        if (!mem) return 0;
        w->direct = (int32_t *)mem;
        w->next = (int32_t *)(mem + (ns + 1) / 2 + 1);
        w->partner = (uint32_t *)(w->next + 2 * m);
        memset(w->direct, 0xff, (size_t)ns * sizeof(int32_t));
        /* entries appended in the oriented order: walk from the end so each chain comes out in order */
        for (int64_t e = 2 * m - 1; e >= 0; e--) {
            int64_t star = e < m ? w->a[e] : w->b[e - m];
            w->partner[e] = e < m ? w->b[e] : w->a[e - m];
            w->next[e] = w->direct[star];
            w->direct[star] = (int32_t)e;
        }
        w->has_partners = 1;
        return 1;
    }
    w->direct = NULL;
    int sbits = bits_for(2 * m);
    int64_t ssize = (int64_t)1 << sbits;
    int fbits = bits_for(16 * m); /* 2^fbits >= 16 bits a star entry (2m of them), one word at least */
    if (fbits < 6) fbits = 6;
    int64_t fwords = ((int64_t)1 << fbits) / 64;
    int64_t *mem = take(c, ssize + ssize + 2 * m + 1 + fwords);
    if (!mem) return 0;
    w->skey = mem;
    w->shead = (int32_t *)(mem + ssize);
    w->stail = w->shead + ssize;
    w->next = (int32_t *)(mem + 2 * ssize);
    w->partner = (uint32_t *)(w->next + 2 * m);
    w->sfilter = (uint64_t *)(mem + 2 * ssize + 2 * m + 1);
    w->sfbits = fbits;
    w->sbits = sbits;
    memset(w->skey, 0xff, (size_t)ssize * sizeof(int64_t));
    memset(w->sfilter, 0, (size_t)fwords * sizeof(uint64_t));
    for (int64_t e = 0; e < 2 * m; e++) {
        int64_t star = e < m ? w->a[e] : w->b[e - m];
        w->partner[e] = e < m ? w->b[e] : w->a[e - m];
        w->next[e] = -1;
        uint64_t hs = hash64((uint64_t)star), f = hs >> (64 - fbits), h = hs >> (64 - sbits);
        w->sfilter[f >> 6] |= (uint64_t)1 << (f & 63);
        while (w->skey[h] != -1 && w->skey[h] != star) h = (h + 1) & (uint64_t)(ssize - 1);
        if (w->skey[h] == -1) {
            w->skey[h] = star;
            w->shead[h] = (int32_t)e;
        } else {
            w->next[w->stail[h]] = (int32_t)e;
        }
        w->stail[h] = (int32_t)e;
    }
    w->has_partners = 1;
    return 1;
}

static int has_pair(const window *w, int64_t s, int64_t t)
{
    if (w->has_partners && w->direct) { /* the chain of s holds t if the pair is there */
        for (int32_t e = w->direct[s]; e >= 0; e = w->next[e])
            if (w->partner[e] == (uint32_t)t) return 1;
        return 0;
    }
    int64_t key = s < t ? (s << 32) | t : (t << 32) | s, mask = ((int64_t)1 << w->pbits) - 1;
    uint64_t hk = hash64((uint64_t)key), f = hk >> (64 - w->pfbits);
    if (!(w->pfilter[f >> 6] >> (f & 63) & 1)) return 0;
    uint64_t h = hk >> (64 - w->pbits);
    while (w->pset[h] != -1) {
        if (w->pset[h] == key) return 1;
        h = (h + 1) & (uint64_t)mask;
    }
    return 0;
}

/* Whatever pair tests need: the partner chains for a small catalog, else the pair set. */
static int need_member(lis_ctx *c, window *w)
{
    return c->img->n_stars <= DIRECT_STARS ? need_partners(c, w) : need_set(c, w);
}

/* The first oriented entry of star s in window w (then w->next), or -1. */
static int32_t first_entry(const window *w, int64_t s)
{
    if (w->direct) return w->direct[s];
    int64_t mask = ((int64_t)1 << w->sbits) - 1;
    uint64_t hs = hash64((uint64_t)s), f = hs >> (64 - w->sfbits);
    if (!(w->sfilter[f >> 6] >> (f & 63) & 1)) return -1;
    uint64_t h = hs >> (64 - w->sbits);
    while (w->skey[h] != -1) {
        if (w->skey[h] == s) return w->shead[h];
        h = (h + 1) & (uint64_t)mask;
    }
    return -1;
}

/* ---- attitude: Wahba's problem by Davenport's q-method (largest eigenvector, Jacobi) ---- */

/* ---- verification ---- */


/* One-to-one nearest matches of centroids to the catalog stars projected with R at focal f (and the tier's,
 * with_tier: the final match, which the solution is judged and fitted on; the refinements before it, of an
 * attitude and a focal length from the pyramid, need only the catalog's). */
static int match(lis_ctx *c, const double R[9], double f, int with_tier, matches *out)
{
    const ss_image *img = c->img;
    double ra, dec;
    ss_boresight(R, &ra, &dec);
    /* the field's half-diagonal at the focal length being fitted: a short focal length sees a wider field */
    ss_camera pin = c->cam;
    pin.focal_px = f;
    double radius = ss_camera_reach_deg(&pin, f) * 1.02 + 0.1;
    int64_t cnt = 0;
    int st = with_tier ? ss_image_verify_cone(img, ra, dec, radius > 90.0 ? 90.0 : radius, c->proj_id, SS_MAXPROJ, &cnt)
                       : ss_image_cone(img, ra, dec, radius > 90.0 ? 90.0 : radius, c->proj_id, SS_MAXPROJ, &cnt);
    if (st == SS_ETRUNC) cnt = SS_MAXPROJ;
    else if (st) return st;
    if (spend(c, cnt + 1)) return STOP;
    int64_t np = 0;
    for (int64_t k = 0; k < cnt; k++) {
        double v[3], cv[3], px, py;
        ss_star_xyz(img, c->proj_id[k], v);
        ss_to_camera(R, v, cv);
        if (ss_camera_pixel(&pin, cv, &px, &py) && ss_camera_on_detector(&pin, px, py, 0.0)) {
            c->proj_id[np] = c->proj_id[k];
            c->proj_x[np] = px;
            c->proj_y[np] = py;
            np++;
        }
    }
    out->n = 0;
    out->n_proj = np;
    if (np == 0) return SS_OK;
    if (spend(c, c->n * np)) return STOP;
    ss_match_work w = {c->cand, c->cand_d2, c->cand_cap, c->resid, c->sorted};
    int64_t n_cand = 0;
    if (ss_match_candidates(&w, c->n, c->x, c->y, np, c->proj_x, c->proj_y, c->match_r, &n_cand) != SS_OK)
        return SS_ETRUNC;
    out->n = ss_match_one_to_one(&w, n_cand, np, out->c, c->proj_of);
    for (int64_t t = 0; t < out->n; t++) out->s[t] = c->proj_id[c->proj_of[t]];
    return SS_OK;
}


static double binomial_tail(int64_t k, int64_t n, double p)
{
    /* P(X >= k), X ~ Binomial(n, p): the first term from log C(n, k), then each from the last (lgamma
     * would do, but it writes the global signgam: not safe in several tasks at once) */
    if (k <= 0) return 1.0;
    if (k > n) return 0.0;
    if (p <= 0.0) return 0.0;
    if (p >= 1.0) return 1.0;
    double log_c = 0.0, ratio = p / (1.0 - p);
    for (int64_t j = 1; j <= k; j++) log_c += log((double)(n - k + j) / (double)j);
    double term = exp(log_c + (double)k * log(p) + (double)(n - k) * log1p(-p)), sum = 0.0;
    for (int64_t i = k; i <= n && term > 0.0; i++) {
        sum += term;
        term *= (double)(n - i) / (double)(i + 1) * ratio;
    }
    return sum > 1.0 ? 1.0 : sum;
}

static double sin_crossing(const double (*d)[3], int apex, int u, int v)
{
    const double *p = d[apex];
    double tu[3], tv[3], cr[3], du = ss_dot3(d[u], p), dv = ss_dot3(d[v], p);
    for (int a = 0; a < 3; a++) tu[a] = d[u][a] - du * p[a], tv[a] = d[v][a] - dv * p[a];
    double nu = sqrt(ss_dot3(tu, tu)), nv = sqrt(ss_dot3(tv, tv));
    if (nu == 0.0 || nv == 0.0) return 0.0;
    ss_cross3(tu, tv, cr);
    return sqrt(ss_dot3(cr, cr)) / (nu * nv);
}

/* The half-width of the annulus a catalog star must fall in, of centroid pair (a, b) given the reference
 * pair's scale: its window, and the scale check against the pair (i, j), whichever is narrower. */
static double annulus(const lis_ctx *c, int i, int j, int a, int b, double ftol)
{
    double m = c->ang[a][b], by_window = c->tol + ftol * m, by_scale = c->tol * (1.0 + m / c->ang[i][j]);
    return by_window < by_scale ? by_window : by_scale;
}

static double chance_pyramids(const lis_ctx *c, int i, int j, int k, int r, double ftol)
{
    double cij = ss_dot3(c->d[i], c->d[j]);
    double eps = c->tol + ftol * c->ang[i][j];
    double rho = c->density, n = (double)c->img->n_stars;
    double sin_ij = sqrt(fmax(0.0, 1.0 - cij * cij));
    double s_k = fmax(sin_crossing((const double(*)[3])c->d, k, i, j), 0.1);
    double s_r = fmax(sin_crossing((const double(*)[3])c->d, r, i, j), 0.1);
    return n * (rho * 4.0 * SS_PI * sin_ij * eps) *
           (rho * 4.0 * annulus(c, i, j, i, k, ftol) * annulus(c, i, j, j, k, ftol) / s_k) *
           (rho * 4.0 * annulus(c, i, j, i, r, ftol) * annulus(c, i, j, j, r, ftol) / s_r);
}


static int verify(lis_ctx *c, const int quad[4], const int64_t stars[4], int64_t tried, double chance, double ftol,
                  solution *out, int *ok)
{
    double(*d_fit)[3] = c->d_fit;            /* the directions at a fitted focal length */
    double(*d_all)[3] = c->d0;               /* at the nominal one, made once a frame */
    double(*body)[3] = c->body, (*ref)[3] = c->ref;
    matches *m = &c->m;
    double f0 = c->f0, f = f0;
    int fit_focal = ftol > 0.002;
    ss_camera unit = c->cam; /* the pinhole at unit focal length */
    unit.focal_px = 1.0;
    *ok = 0;
    if (fit_focal) { /* the pyramid's own six angles give the scale */
        double meas = 0.0, cat = 0.0;
        for (int a = 0; a < 4; a++)
            for (int b = a + 1; b < 4; b++) {
                double va[3], vb[3];
                meas += acos(ss_clamp1(ss_dot3(d_all[quad[a]], d_all[quad[b]])));
                ss_star_xyz(c->img, stars[a], va);
                ss_star_xyz(c->img, stars[b], vb);
                cat += acos(ss_clamp1(ss_dot3(va, vb)));
            }
        if (cat > 0.0) {
            f = fmin(fmax(f0 * meas / cat, f0 * (1.0 - ftol)), f0 * (1.0 + ftol));
            directions_at(&c->cam, f, c->x, c->y, c->n, d_fit);
            d_all = d_fit;
        }
    }
    for (int a = 0; a < 4; a++) {
        memcpy(body[a], d_all[quad[a]], sizeof body[a]);
        ss_star_xyz(c->img, stars[a], ref[a]);
    }
    double R[9];
    ss_wahba(4, (const double(*)[3])body, (const double(*)[3])ref, R);
    int st;
    for (int it = 0; it < (fit_focal ? 3 : 1); it++) {
        st = match(c, R, f, 0, m);
        if (st) return st;
        if (m->n < 4) return SS_OK;
        if (fit_focal && m->n >= 5) {
            double num = 0.0, den = 0.0;
            for (int64_t t = 0; t < m->n; t++) {
                double v[3], cv[3];
                ss_star_xyz(c->img, m->s[t], v);
                ss_to_camera(R, v, cv);
                double ux, uy; /* pinhole coordinates: the pixel of a pinhole of unit focal length */
                ss_camera_pixel(&unit, cv, &ux, &uy);
                num += c->x[m->c[t]] * ux + c->y[m->c[t]] * uy;
                den += ux * ux + uy * uy;
            }
            f = fmin(fmax(num / den, f0 * (1.0 - ftol)), f0 * (1.0 + ftol));
            directions_at(&c->cam, f, c->x, c->y, c->n, d_fit);
            d_all = d_fit;
        }
        for (int64_t t = 0; t < m->n; t++) {
            memcpy(body[t], d_all[m->c[t]], sizeof body[t]);
            ss_star_xyz(c->img, m->s[t], ref[t]);
        }
        ss_wahba(m->n, (const double(*)[3])body, (const double(*)[3])ref, R);
    }
    st = match(c, R, f, 1, m);
    if (st) return st;
    /* the gated match (ss_match_gate): a neighbour taken for the star, or a star two centroids could be, is
     * dropped; the pyramid's four stars must be among the matches kept, as the pyramid said */
    if (spend(c, m->n * (m->n + c->n) + 1)) return STOP;
    ss_match_work w = {c->cand, c->cand_d2, c->cand_cap, c->resid, c->sorted};
    ss_match_fit fit;
    m->n = ss_match_gate(&w, m->n, m->c, c->proj_of, c->n, c->x, c->y, c->proj_x, c->proj_y, 1, &fit);
    for (int64_t t = 0; t < m->n; t++) m->s[t] = c->proj_id[c->proj_of[t]];
    for (int a = 0; a < 4; a++) {
        int found = 0;
        for (int64_t t = 0; t < m->n; t++)
            if (m->c[t] == quad[a]) found = m->s[t] == stars[a];
        if (!found) return SS_OK;
    }
    if (fit.rms_radial_px > c->rms_limit) return SS_OK;
    for (int64_t t = 0; t < m->n; t++) { /* the attitude of the matches it reports */
        memcpy(body[t], d_all[m->c[t]], sizeof body[t]);
        ss_star_xyz(c->img, m->s[t], ref[t]);
    }
    ss_wahba(m->n, (const double(*)[3])body, (const double(*)[3])ref, R);
    double p_hit = fmin(1.0, (double)m->n_proj * SS_PI * c->match_r * c->match_r /
                                 ((double)c->cam.width_px * (double)c->cam.height_px));
    int64_t others = c->n - 4, extra = m->n - 4;
    double p_extra = extra <= 0 ? 1.0 : binomial_tail(extra, others, p_hit);
    memcpy(out->R, R, sizeof R);
    out->f = f;
    out->p_false = fmin(1.0, (double)(c->tried_before + tried) * chance) * p_extra;
    out->m = *m;
    *ok = 1;
    return SS_OK;
}

/* ---- the search ---- */

static int search(lis_ctx *c, int n, double ftol, int64_t max_triads, int64_t max_pyramids, solution *best,
                  int *have_best, ss_lis_result *res, int *solved)
{
    c->used = 0;
    for (int w = 0; w < NWIN; w++) c->win[w].ready = 0;
    directions_at(&c->cam, c->f0, c->x, c->y, n, c->d);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) c->ang[i][j] = i == j ? 0.0 : acos(ss_clamp1(ss_dot3(c->d[i], c->d[j])));
    int64_t t = 0;
    c->band_tried = 0;
    *solved = 0;
    for (int dj = 1; dj < n - 1; dj++)
        for (int dk = 1; dk < n - dj; dk++)
            for (int i = 0; i < n - dj - dk; i++, t++) {
                if (t >= max_triads || c->band_tried >= max_pyramids) return SS_OK;
                res->triads = t + 1;
                int j = i + dj, k = j + dk;
                window *wij = get_window(c, i, j, ftol), *wik = get_window(c, i, k, ftol),
                       *wjk = get_window(c, j, k, ftol);
                if (!wij || !wik || !wjk) return c->stopped ? STOP : SS_ETRUNC;
                if (!wij->m || !wik->m || !wjk->m) continue;
                if (!need_member(c, wij) || !need_partners(c, wjk)) return c->stopped ? STOP : SS_ETRUNC;
                double cr[3];
                ss_cross3(c->d[j], c->d[k], cr);
                double hd = ss_dot3(c->d[i], cr), hand = hd > 0.0 ? 1.0 : (hd < 0.0 ? -1.0 : 0.0);
                /* the triangles: every I-K pair in both orientations, joined on K with every J-K pair, kept
                 * where I-J is a pair, of the triad's handedness; in that order */
                int64_t mark = c->used, n_tri = 0, *tri = c->work + c->used;
                for (int64_t o = 0; o < 2 * wik->m; o++) {
                    int64_t I = o < wik->m ? wik->a[o] : wik->b[o - wik->m];
                    int64_t K = o < wik->m ? wik->b[o] : wik->a[o - wik->m];
                    for (int32_t q = first_entry(wjk, K); q >= 0; q = wjk->next[q]) {
                        if (spend(c, 1)) return STOP;
                        int64_t J = wjk->partner[q];
                        if (J == I || !has_pair(wij, I, J)) continue;
                        double vi[3], vj[3], vk[3], cc[3];
                        ss_star_xyz(c->img, I, vi);
                        ss_star_xyz(c->img, J, vj);
                        ss_star_xyz(c->img, K, vk);
                        ss_cross3(vj, vk, cc);
                        double h = ss_dot3(vi, cc);
                        if ((h > 0.0 ? 1.0 : (h < 0.0 ? -1.0 : 0.0)) != hand) continue;
                        double a_ij = star_angle(c, I, J);
                        if (!same_scale(a_ij, c->ang[i][j], star_angle(c, I, K), c->ang[i][k], c->tol) ||
                            !same_scale(a_ij, c->ang[i][j], star_angle(c, J, K), c->ang[j][k], c->tol))
                            continue;
                        if (!take(c, 3)) return SS_ETRUNC;
                        tri[3 * n_tri] = I, tri[3 * n_tri + 1] = J, tri[3 * n_tri + 2] = K;
                        n_tri++;
                    }
                }
                for (int r = 0; r < n && n_tri; r++) { /* each confirmed by a fourth centroid */
                    if (r == i || r == j || r == k) continue;
                    window *wir = get_window(c, i, r, ftol), *wjr = get_window(c, j, r, ftol),
                           *wkr = get_window(c, k, r, ftol);
                    if (!wir || !wjr || !wkr) return c->stopped ? STOP : SS_ETRUNC;
                    if (!wir->m || !wjr->m || !wkr->m) continue;
                    if (!need_partners(c, wir) || !need_member(c, wjr) || !need_member(c, wkr))
                        return c->stopped ? STOP : SS_ETRUNC;
                    for (int64_t tt = 0; tt < n_tri; tt++) {
                        int64_t I = tri[3 * tt], J = tri[3 * tt + 1], K = tri[3 * tt + 2];
                        for (int32_t z = first_entry(wir, I); z >= 0; z = wir->next[z]) {
                            if (spend(c, 1)) return STOP;
                            int64_t Rs = wir->partner[z];
                            if (Rs == J || Rs == K || !has_pair(wjr, J, Rs) || !has_pair(wkr, K, Rs))
                                continue;
                            double a_ij = star_angle(c, I, J);
                            if (!same_scale(a_ij, c->ang[i][j], star_angle(c, I, Rs), c->ang[i][r], c->tol) ||
                                !same_scale(a_ij, c->ang[i][j], star_angle(c, J, Rs), c->ang[j][r], c->tol) ||
                                !same_scale(a_ij, c->ang[i][j], star_angle(c, K, Rs), c->ang[k][r], c->tol))
                                continue;
                            if (c->band_tried >= max_pyramids) return SS_OK;
                            c->band_tried++;
                            res->pyramids++;
                            int quad[4] = {i, j, k, r}, ok;
                            int64_t stars[4] = {I, J, K, Rs};
                            solution *sol = &c->sol;
                            int st = verify(c, quad, stars, c->band_tried, chance_pyramids(c, i, j, k, r, ftol),
                                            ftol, sol, &ok);
                            if (st) return st;
                            if (!ok) continue;
                            if (!*have_best || sol->p_false < best->p_false) {
                                *best = *sol;
                                *have_best = 1;
                            }
                            if (sol->p_false <= c->p->max_false_probability) {
                                *solved = 1;
                                return SS_OK;
                            }
                        }
                    }
                }
                /* the triangles' room is free again; windows built meanwhile stay (they sit above it) */
                if (c->used == mark + 3 * n_tri) c->used = mark;
            }
    return SS_OK;
}

int ss_lis_bands(double focal_tolerance)
{
    if (!(focal_tolerance >= 0.0 && focal_tolerance < 1.0)) return 0;
    if (focal_tolerance <= SS_LIS_BAND_TOLERANCE) return 1;
    double total = log((1.0 + focal_tolerance) / (1.0 - focal_tolerance));
    double one = log((1.0 + SS_LIS_BAND_TOLERANCE) / (1.0 - SS_LIS_BAND_TOLERANCE));
    return (int)ceil(total / one - 1e-9);
}

/* The centre focal length of band idx of a pass of focal tolerance ftol in bands (idx 0 the shortest), and
 * the band's tolerance: bands of one ratio tiling f (1 - ftol) .. f (1 + ftol) exactly. */
static double band_at(double f, double ftol, int bands, int idx, double *band_tol)
{
    double ratio = exp(log((1.0 + ftol) / (1.0 - ftol)) / bands); /* each band's f_hi / f_lo */
    *band_tol = (ratio - 1.0) / (ratio + 1.0);
    return f * (1.0 - ftol) * pow(ratio, idx) / (1.0 - *band_tol);
}

double ss_lis_band(double focal_px, double focal_tolerance, int b, double *band_tolerance)
{
    int bands = ss_lis_bands(focal_tolerance);
    double tol = focal_tolerance, f = bands == 1 && b == 0 ? focal_px : (double)NAN;
    if (bands > 1 && b >= 0 && b < bands) {
        int lo = (bands - 1) / 2; /* the middle band (of two, the shorter focal length's) first, then outward */
        int idx = bands % 2 ? (b % 2 ? lo - (b + 1) / 2 : lo + b / 2) : (b % 2 ? lo + (b + 1) / 2 : lo - b / 2);
        f = band_at(focal_px, focal_tolerance, bands, idx, &tol);
    }
    if (band_tolerance) *band_tolerance = tol;
    return f;
}

/* ---- the scale-free pass: four-star patterns by shape (identify/pattern_search.py: its reference) ---- */

static const int EDGE[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
#define PAT_VERIFY_TOLERANCE (0.01) /* the focal length a candidate's verification fits, about its own */
#define PAT_FOCAL_STEPS (3)         /* fixed-point steps of a candidate's focal length */
#define PAT_RANGE_SLACK (0.002)     /* a candidate's focal length may lie this share outside the range */

static double angle_of(const double u[3], const double v[3]) { return acos(ss_clamp1(ss_dot3(u, v))); }

static double triple_of(const double u[3], const double v[3], const double w[3])
{
    return u[0] * (v[1] * w[2] - v[2] * w[1]) + u[1] * (v[2] * w[0] - v[0] * w[2]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

static int sign_of(double v) { return v > 0.0 ? 1 : (v < 0.0 ? -1 : 0); }

/* The six angles of four directions, in EDGE order. */
static void edges_of(const double d[4][3], double e[6])
{
    for (int k = 0; k < 6; k++) e[k] = angle_of(d[EDGE[k][0]], d[EDGE[k][1]]);
}

/* The five smaller of six angles over the largest, ascending; the largest returned. */
static double ratios_of(const double e[6], double r[5])
{
    double s[6];
    for (int k = 0; k < 6; k++) s[k] = e[k];
    for (int i = 1; i < 6; i++) /* insertion sort: six values */
        for (int j = i; j > 0 && s[j - 1] > s[j]; j--) {
            double t = s[j];
            s[j] = s[j - 1];
            s[j - 1] = t;
        }
    for (int k = 0; k < 5; k++) r[k] = s[k] / s[5];
    return s[5];
}

static void quad_directions(const lis_ctx *c, const int quad[4], double f, double d[4][3])
{
    for (int a = 0; a < 4; a++) directions_at(&c->cam, f, c->x + quad[a], c->y + quad[a], 1, d + a);
}

/* The intervals of the five sorted ratios of centroids quad over focal lengths f_lo .. f_hi (both ends and
 * the middle), widened by the noise (tol_px); 0 for a degenerate shape. */
static int ratio_intervals(const lis_ctx *c, const int quad[4], double f_lo, double f_hi, double tol_px, double lo[5],
                           double hi[5])
{
    double f_mid = 0.5 * (f_lo + f_hi), fs[3] = {f_lo, f_mid, f_hi}, largest = 0.0;
    for (int k = 0; k < 5; k++) lo[k] = 2.0, hi[k] = -1.0;
    for (int q = 0; q < 3; q++) {
        double d[4][3], e[6], r[5];
        quad_directions(c, quad, fs[q], d);
        edges_of((const double(*)[3])d, e);
        double a5 = ratios_of(e, r);
        if (!(a5 > 0.0)) return 0;
        if (q == 1) largest = a5;
        for (int k = 0; k < 5; k++) lo[k] = fmin(lo[k], r[k]), hi[k] = fmax(hi[k], r[k]);
    }
    double t = tol_px / f_mid / largest;
    for (int k = 0; k < 5; k++) {
        double w = t * (1.0 + hi[k]);
        lo[k] = fmax(0.0, lo[k] - w);
        hi[k] = fmin(1.0, hi[k] + w);
    }
    return 1;
}

static int bin_of(double r)
{
    int b = (int)floor(r * SS_PAT_BINS);
    return b < SS_PAT_BINS - 1 ? b : SS_PAT_BINS - 1;
}

/* The lexicographic permutations of four. */
static const unsigned char PERM[24][4] = {
    {0, 1, 2, 3}, {0, 1, 3, 2}, {0, 2, 1, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {0, 3, 2, 1}, {1, 0, 2, 3}, {1, 0, 3, 2},
    {1, 2, 0, 3}, {1, 2, 3, 0}, {1, 3, 0, 2}, {1, 3, 2, 0}, {2, 0, 1, 3}, {2, 0, 3, 1}, {2, 1, 0, 3}, {2, 1, 3, 0},
    {2, 3, 0, 1}, {2, 3, 1, 0}, {3, 0, 1, 2}, {3, 0, 2, 1}, {3, 1, 0, 2}, {3, 1, 2, 0}, {3, 2, 0, 1}, {3, 2, 1, 0}};

/* A candidate pattern P (four records) of centroids quad: its focal length (in f_lo .. f_hi) and the order of
 * its stars that matches the centroids (stars[a] for quad[a]); 0 if none. */
static int candidate_fit(lis_ctx *c, const int quad[4], const int64_t P[4], double f_lo, double f_hi, double tol_px,
                         double *f_out, int64_t stars[4])
{
    double v[4][3], cat = 0.0, f = 0.5 * (f_lo + f_hi);
    for (int a = 0; a < 4; a++) ss_star_xyz(c->img, P[a], v[a]);
    for (int k = 0; k < 6; k++) cat += angle_of(v[EDGE[k][0]], v[EDGE[k][1]]);
    for (int it = 0; it < PAT_FOCAL_STEPS; it++) {
        double d[4][3], e[6], meas = 0.0;
        quad_directions(c, quad, f, d);
        edges_of((const double(*)[3])d, e);
        for (int k = 0; k < 6; k++) meas += e[k];
        f *= meas / cat;
    }
    if (!(f >= f_lo * (1.0 - PAT_RANGE_SLACK) && f <= f_hi * (1.0 + PAT_RANGE_SLACK))) return 0;
    double d4[4][3], meas[6], eps = 2.0 * tol_px / f;
    quad_directions(c, quad, f, d4);
    edges_of((const double(*)[3])d4, meas);
    int hand = sign_of(triple_of(d4[0], d4[1], d4[2]));
    for (int q = 0; q < 24; q++) {
        int ok = 1;
        for (int k = 0; k < 6 && ok; k++)
            ok = fabs(angle_of(v[PERM[q][EDGE[k][0]]], v[PERM[q][EDGE[k][1]]]) - meas[k]) <= eps;
        if (!ok || sign_of(triple_of(v[PERM[q][0]], v[PERM[q][1]], v[PERM[q][2]])) != hand) continue;
        for (int a = 0; a < 4; a++) stars[a] = P[PERM[q][a]];
        *f_out = f;
        return 1;
    }
    return 0;
}

/* The patterns under every key of the bins' box lo_b .. hi_b, ascending (the last ratio's bin the most
 * significant): *read of them, the first SS_PAT_MAX_CANDIDATES whose own ratios lie in lo .. hi kept in
 * c->pat_cand (*n_cand); STOP at the step bound. */
static int read_box(lis_ctx *c, const int lo_b[5], const int hi_b[5], const double lo[5], const double hi[5],
                    int64_t *read, int64_t *n_cand)
{
    const ss_patterns *pt = c->img->patterns;
    const uint64_t mask = ((uint64_t)1 << pt->bits) - 1;
    int bk[5];
    for (bk[4] = lo_b[4]; bk[4] <= hi_b[4]; bk[4]++)
        for (bk[3] = lo_b[3]; bk[3] <= hi_b[3]; bk[3]++)
            for (bk[2] = lo_b[2]; bk[2] <= hi_b[2]; bk[2]++)
                for (bk[1] = lo_b[1]; bk[1] <= hi_b[1]; bk[1]++)
                    for (bk[0] = lo_b[0]; bk[0] <= hi_b[0]; bk[0]++) {
                        uint32_t key = 0, scale = 1;
                        for (int k = 0; k < 5; k++, scale *= SS_PAT_BINS) key += (uint32_t)bk[k] * scale;
                        uint64_t h = ((uint64_t)key * 0x9E3779B97F4A7C15ULL) >> (64 - pt->bits);
                        for (uint64_t probe = 0; probe <= mask && pt->keys[h] != SS_PAT_EMPTY;
                             probe++, h = (h + 1) & mask) {
                            if (spend(c, 1)) return STOP;
                            if (pt->keys[h] != key) continue;
                            (*read)++;
                            double v[4][3], ev[6], r[5];
                            int64_t P[4];
                            for (int q = 0; q < 4; q++) {
                                P[q] = pt->stars[4 * h + (uint64_t)q];
                                ss_star_xyz(c->img, P[q], v[q]);
                            }
                            edges_of((const double(*)[3])v, ev);
                            ratios_of(ev, r);
                            int in = 1;
                            for (int k = 0; k < 5 && in; k++) in = lo[k] <= r[k] && r[k] <= hi[k];
                            if (in && *n_cand < SS_PAT_MAX_CANDIDATES) {
                                for (int q = 0; q < 4; q++) c->pat_cand[*n_cand][q] = P[q];
                                (*n_cand)++;
                            }
                        }
                    }
    return SS_OK;
}

/* One pattern pass over the brightest n centroids at focal lengths f_lo .. f_hi and the rung's tolerances. */
static int pattern_pass(lis_ctx *c, int n, double f_lo, double f_hi, double tol_px, int64_t max_combos,
                        int64_t max_tried, solution *best, int *have_best, ss_lis_result *res, int *solved)
{
    int64_t combos = 0, tried = 0, (*cand)[4] = c->pat_cand;
    c->tried_before = 0;
    *solved = 0;
    for (int d = 3; d < n; d++)
        for (int a = 0; a < d - 2; a++)
            for (int b = a + 1; b < d - 1; b++)
                for (int e = b + 1; e < d; e++) {
                    if (combos >= max_combos || tried >= max_tried) return SS_OK;
                    combos++;
                    res->triads = combos;
                    int quad[4] = {a, b, e, d}, lo_b[5], hi_b[5];
                    double lo[5], hi[5];
                    if (!ratio_intervals(c, quad, f_lo, f_hi, tol_px, lo, hi)) continue;
                    int64_t n_keys = 1;
                    for (int k = 0; k < 5; k++) {
                        lo_b[k] = bin_of(lo[k]);
                        hi_b[k] = bin_of(hi[k]);
                        n_keys *= hi_b[k] - lo_b[k] + 1;
                    }
                    if (n_keys > SS_PAT_MAX_KEYS) continue;
                    int64_t read = 0, n_cand = 0;
                    int st = read_box(c, lo_b, hi_b, lo, hi, &read, &n_cand);
                    if (st) return st;
                    if (!n_cand) continue;
                    double vol = 1.0;
                    for (int k = 0; k < 5; k++)
                        vol *= (hi[k] - lo[k]) / ((double)(hi_b[k] - lo_b[k] + 1) / SS_PAT_BINS);
                    double chance = (double)read * vol;
                    for (int64_t q = 0; q < n_cand; q++) {
                        if (tried >= max_tried) break;
                        double f;
                        int64_t stars[4];
                        if (!candidate_fit(c, quad, cand[q], f_lo, f_hi, tol_px, &f, stars)) continue;
                        tried++;
                        res->pyramids++;
                        c->f0 = f;
                        directions_at(&c->cam, f, c->x, c->y, c->n, c->d0);
                        int ok;
                        solution *sol = &c->sol;
                        st = verify(c, quad, stars, tried, chance, PAT_VERIFY_TOLERANCE, sol, &ok);
                        if (st) return st;
                        if (!ok) continue;
                        if (!*have_best || sol->p_false < best->p_false) {
                            *best = *sol;
                            *have_best = 1;
                        }
                        if (sol->p_false <= c->p->max_false_probability) {
                            *solved = 1;
                            return SS_OK;
                        }
                    }
                }
    return SS_OK;
}

/* Pairs in the widest window of a pass at focal tolerance ftol: the most pairs within 2 eps of one angle. */
static int64_t widest_window(const ss_image *img, double tol, double ftol)
{
    double max_deg = (double)img->pair_max_deg, eps_deg = (tol + ftol * max_deg * SS_DEG2RAD) * SS_RAD2DEG;
    int64_t widest = 0;
    for (double a = 0.0; a <= max_deg; a += eps_deg) {
        int64_t first, last;
        double hi = a + 2.0 * eps_deg < 180.0 ? a + 2.0 * eps_deg : 180.0;
        if (ss_image_pair_range(img, a, hi, &first, &last) == SS_OK && last - first > widest)
            widest = last - first;
    }
    return widest;
}

/* The camera a search can run on: a pixel of at most SS_LIS_MAX_PIXEL_DEG and a field of at most
 * SS_LIS_MAX_FIELD_DEG across its diagonal, each pass's angle tolerance at most 1 deg at the pairs' largest
 * angle. Anything wider makes every window hold most pairs: work without a use. */
static int lis_geometry_ok(const ss_camera *cam, const ss_lis_params *p)
{
    if (!cam || ss_camera_check(cam) != SS_OK || cam->cx_px != 0.0 || cam->cy_px != 0.0 || cam->k1 != 0.0 ||
        cam->k2 != 0.0) /* the search's camera is a pinhole: the centroids come through its lens first */
        return 0;
    double pixel_deg = ss_camera_field_deg(cam->focal_px, 2.0) / 2.0; /* a pixel at the centre */
    double field_deg = 2.0 * ss_camera_reach_deg(cam, cam->focal_px);
    if (p->noise_steps < 1 || p->noise_steps > SS_LIS_MAX_NOISE_STEPS) return 0;
    double tol_px, match_px, rms_px; /* the last rung's tolerance: the widest */
    rung_tolerances(p, p->noise_steps - 1, &tol_px, &match_px, &rms_px);
    return pixel_deg <= SS_LIS_MAX_PIXEL_DEG && field_deg <= SS_LIS_MAX_FIELD_DEG && isfinite(tol_px) &&
           tol_px / cam->focal_px * SS_RAD2DEG <= 1.0;
}

int64_t ss_lis_work_size(const ss_image *img, const ss_camera *cam, const ss_lis_params *p)
{
    if (!img || !p || !img->pairs || !lis_geometry_ok(cam, p) || p->n_passes < 1 || p->n_passes > 2) return 0;
    double tol, match_px, rms_px; /* the last rung of the noise ladder has the widest windows */
    rung_tolerances(p, p->noise_steps - 1, &tol, &match_px, &rms_px);
    tol /= cam->focal_px;
    /* per pass: C(N, 2) windows of at most W pairs, each at most 26 (W + 2) + 48 entries (its pairs, pair
     * set, partner chains and their filters), N the pass's pattern stars; the largest pass wins */
    int64_t need = 0;
    for (int k = 0; k <= p->n_passes && !img->patterns; k++) { /* (the pattern pass builds no windows) */
        int stars = k < p->n_passes ? p->pattern_stars : p->deep_pattern_stars;
        double ftol = k < p->n_passes ? p->focal_tolerance[k] : p->focal_tolerance[0];
        if (k == p->n_passes && p->deep_pattern_stars <= p->pattern_stars) break;
        /* a banded pass's widest windows are its shortest band's: the angle tolerance is largest there */
        int bands = ss_lis_bands(ftol);
        double band_tol = ftol, f_short = bands > 1 ? band_at(cam->focal_px, ftol, bands, 0, &band_tol) : cam->focal_px;
        int64_t w = widest_window(img, tol * cam->focal_px / f_short, band_tol);
        int64_t windows = (int64_t)stars * (stars - 1) / 2;
        int64_t direct = img->n_stars <= DIRECT_STARS ? ((int64_t)img->n_stars + 1) / 2 + 2 : 0;
        int64_t pass = windows * (26 * (w + 2) + 48 + direct) + 2 * w;
        if (pass > need) need = pass;
    }
    /* plus the triangles of a triad (3 each, up to 65536) and the fixed part: projections, match candidates */
    int64_t lis = CTX_WORDS + need + 3 * 65536 + FIXED_WORK(SS_LIS_MAX_CENTROIDS), track = ss_track_work_size();
    return lis > track ? lis : track; /* tracking falls back to this search in the same buffer */
}

/* The passes of ``plan`` over the centroids c->x, c->y: with a pattern table, the pattern passes over the widest
 * pass's range, rung by rung (the plan's pools); else the noise ladder: every pass at the first rung's
 * tolerances, then, while unsolved, at the next, a pass wider than SS_LIS_BAND_TOLERANCE band by band
 * (ss_lis_band), each with the pass's budget. */
static int ladder(lis_ctx *c, const pass_plan *plan, int n_plan, solution *best, int *have_best, ss_lis_result *res,
                  int *solved, int *stop)
{
    const ss_lis_params *p = c->p;
    int64_t n = c->n;
    if (c->img->patterns) {
        double t = p->focal_tolerance[0];
        for (int k = 1; k < p->n_passes; k++) t = fmax(t, p->focal_tolerance[k]);
        for (int rung = 0; rung < p->noise_steps && !*solved && !*stop; rung++) {
            double tol_px;
            rung_tolerances(p, rung, &tol_px, &c->match_r, &c->rms_limit);
            for (int k = 0; k < n_plan && !*solved; k++) {
                if (k > 0 && plan[k].stars == plan[k - 1].stars) continue; /* one pool a size */
                int stars = (int)(n < plan[k].stars ? n : plan[k].stars);
                c->tol = tol_px / c->cam.focal_px;
                int st = pattern_pass(c, stars, c->cam.focal_px * (1.0 - t), c->cam.focal_px * (1.0 + t), tol_px,
                                      (int64_t)SS_PAT_COMBOS * p->max_triads, p->max_pyramids, best, have_best, res,
                                      solved);
                res->steps = c->steps;
                if (st == STOP) {
                    *stop = 1;
                    break;
                }
                if (st) return st;
            }
        }
        return SS_OK;
    }
    for (int rung = 0; rung < p->noise_steps && !*solved && !*stop; rung++) {
        double tol_px;
        rung_tolerances(p, rung, &tol_px, &c->match_r, &c->rms_limit);
        for (int k = 0; k < n_plan && !*solved && !*stop; k++) {
            int stars = (int)(n < plan[k].stars ? n : plan[k].stars);
            int64_t triads = plan[k].quick ? (p->max_triads / 5 > 1 ? p->max_triads / 5 : 1) : p->max_triads;
            int64_t pyramids = plan[k].quick ? (p->max_pyramids / 5 > 1 ? p->max_pyramids / 5 : 1) : p->max_pyramids;
            int bands = ss_lis_bands(plan[k].ftol);
            c->tried_before = 0;
            *have_best = 0;
            for (int b = 0; b < bands && !*solved; b++) {
                double band_tol;
                c->f0 = ss_lis_band(c->cam.focal_px, plan[k].ftol, b, &band_tol);
                c->tol = tol_px / c->f0;
                directions_at(&c->cam, c->f0, c->x, c->y, n, c->d0);
                int st = search(c, stars, band_tol, triads, pyramids, best, have_best, res, solved);
                res->steps = c->steps;
                if (st == STOP) { /* the frame's work bound: unsolved unless a pass already solved it */
                    *stop = 1;
                    break;
                }
                if (st) return st;
                c->tried_before += c->band_tried;
            }
        }
    }
    return SS_OK;
}

int ss_identify_lis(const ss_image *img, const ss_camera *cam, const ss_lis_params *p, int64_t n, const double *x_px,
                    const double *y_px, int64_t *record, ss_lis_result *res, int64_t *work, int64_t work_size)
{
    if (!img || !cam || !p || !res || !record || !work || (n > 0 && (!x_px || !y_px))) return SS_ENULL;
    memset(res, 0, sizeof *res);
    for (int64_t i = 0; i < n; i++) record[i] = -1;
    if (!img->data || !img->pairs) return SS_EDOMAIN;
    if (n < 0 || n > SS_LIS_MAX_CENTROIDS) return SS_EDOMAIN;
    if (!(p->centroid_noise_px >= 0.0) || p->n_passes < 1 || p->n_passes > 2 || p->pattern_stars < 3 ||
        p->pattern_stars > MAXC || p->deep_pattern_stars > MAXC || p->max_triads < 1 || p->max_pyramids < 1 ||
        !(p->max_false_probability > 0.0))
        return SS_EDOMAIN;
    for (int k = 0; k < p->n_passes; k++)
        if (!(p->focal_tolerance[k] >= 0.0 && p->focal_tolerance[k] <= SS_LIS_MAX_FOCAL_TOLERANCE)) return SS_EDOMAIN;
    for (int64_t i = 0; i < n; i++)
        if (!isfinite(x_px[i]) || !isfinite(y_px[i])) return SS_EDOMAIN;
    if (!lis_geometry_ok(cam, p)) return SS_EDOMAIN;
    if (n < 4) return SS_OK; /* unsolved: fewer than 4 centroids */
    /* the context first, then the fixed parts of the work buffer (projections and match candidates) */
    int64_t fixed = FIXED_WORK(n);
    if (work_size < CTX_WORDS + fixed + 1024) return SS_ETRUNC;
    lis_ctx *c = (lis_ctx *)work;
    memset(c, 0, sizeof *c);
    c->img = img;
    c->cam = *cam;
    c->p = p;
    c->f0 = cam->focal_px;
    c->density = (double)img->n_stars / (4.0 * SS_PI);
    int most_bands = ss_lis_bands(p->focal_tolerance[0]);
    if (p->n_passes > 1 && ss_lis_bands(p->focal_tolerance[1]) > most_bands)
        most_bands = ss_lis_bands(p->focal_tolerance[1]);
    c->max_steps = (int64_t)SS_LIS_MAX_STEPS * most_bands;
    c->n = n;
    c->x = x_px;
    c->y = y_px;
    int64_t *rest = work + CTX_WORDS;
    c->proj_id = rest;
    c->proj_x = (double *)(rest + SS_MAXPROJ);
    c->proj_y = c->proj_x + SS_MAXPROJ;
    c->cand_cap = CAND_CAP(n);
    c->cand = rest + 3 * SS_MAXPROJ;
    c->cand_d2 = (double *)(rest + 3 * SS_MAXPROJ + c->cand_cap);
    c->work = rest + fixed;
    c->work_size = work_size - CTX_WORDS - fixed;
    /* the passes: the focal tolerances over the brightest pattern_stars (all but the last a quick look,
     * a fifth of the work), then the deeper pool at the narrow tolerance */
    pass_plan plan[3];
    int n_plan = 0;
    for (int k = 0; k < p->n_passes; k++) {
        plan[n_plan].ftol = p->focal_tolerance[k];
        plan[n_plan].stars = p->pattern_stars;
        plan[n_plan++].quick = k < p->n_passes - 1;
    }
    if (p->deep_pattern_stars > p->pattern_stars && n > p->pattern_stars) {
        plan[n_plan].ftol = p->focal_tolerance[0];
        plan[n_plan].stars = p->deep_pattern_stars;
        plan[n_plan++].quick = 0;
    }
    solution *best = &c->best;
    int have_best = 0, solved = 0, stop = 0, turned = 0;
    int st = ladder(c, plan, n_plan, best, &have_best, res, &solved, &stop);
    if (st) return st;
    /* the fainter pass: a frame whose brightest detections are not stars (a foreground, hot spots, a planet's
     * glare) has its stars further down. The centroids are turned so that those past the brightest
     * pattern_stars come first, and the deep pass's pool of them is searched as the first passes were (every
     * centroid still verifies); the same in identify/matcher.py */
    int64_t skip = p->pattern_stars;
    if (!solved && !stop && n - skip >= 4) {
        for (int64_t i = 0; i < n; i++) c->xt[i] = x_px[(i + skip) % n], c->yt[i] = y_px[(i + skip) % n];
        c->x = c->xt;
        c->y = c->yt;
        plan[0].ftol = p->focal_tolerance[0];
        plan[0].stars = p->deep_pattern_stars > p->pattern_stars ? p->deep_pattern_stars : p->pattern_stars;
        plan[0].quick = 0;
        int had = have_best, found = 0;
        c->kept = *best;
        st = ladder(c, plan, 1, best, &found, res, &solved, &stop);
        if (st) return st;
        if (solved) {
            turned = (int)skip, have_best = 1;
        } else { /* the first passes' best stays the frame's best */
            *best = c->kept;
            have_best = had;
        }
        c->x = x_px;
        c->y = y_px;
    }
    res->false_probability = have_best ? best->p_false : 1.0;
    res->matches = have_best ? best->m.n : 0;
    if (!solved) return SS_OK;
    res->solved = 1;
    memcpy(res->R, best->R, sizeof res->R);
    res->focal_px = best->f;
    for (int64_t t = 0; t < best->m.n; t++) record[(best->m.c[t] + turned) % n] = best->m.s[t];
    return SS_OK;
}
