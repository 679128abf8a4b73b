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
 * the memory by the caller's work buffer: no allocation.
 */
#include <math.h>
#include <string.h>

#include "ss_mesh_internal.h"
#include "starsieve.h"

#define MAXC SS_LIS_MAX_PATTERN /* centroids a pattern may use */
#define NWIN (MAXC * (MAXC - 1) / 2)
#define MAXPROJ (4096) /* catalog stars projected into one field */
#define SS_PI (3.14159265358979323846)
/* The fixed part of the work buffer (int64 entries): projections (id, x, y) and match candidates (code, d2). */
#define CAND_CAP(n) (64 * (int64_t)(n) + 64)
#define FIXED_WORK(n) (3 * (int64_t)MAXPROJ + 2 * CAND_CAP(n))
#define DIRECT_STARS (16384) /* up to this many stars, a window's partners are found by direct address */

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void cross3(const double *a, const double *b, double *o)
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static double clamp1(double c) { return c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c); }

void ss_lis_defaults(ss_lis_params *p)
{
    memset(p, 0, sizeof *p);
    p->centroid_noise_px = 0.3;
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

static uint64_t hash64(uint64_t k) { return k * 0x9e3779b97f4a7c15ULL; }

static int bits_for(int64_t n)
{
    int b = 4;
    while (((int64_t)1 << b) < 2 * n) b++;
    return b;
}

typedef struct {
    const ss_image *img;
    const ss_lis_params *p;
    double f0, tol, match_r, rms_limit, density, fov_radius;
    int64_t n;        /* centroids */
    const double *x, *y;
    double d[MAXC][3]; /* directions of the pattern centroids at the pass's focal length */
    double (*d0)[3];   /* directions of every centroid at the nominal focal length */
    window win[NWIN];
    int64_t *work, work_size, used;
    int64_t *proj_id;  /* MAXPROJ */
    double *proj_xy;   /* 2 MAXPROJ */
    int64_t *cand;     /* candidate (centroid, star) codes for matching */
    double *cand_d2;
    int64_t cand_cap;
    int overflow;
} lis_ctx;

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

/* The window of centroids i, j at focal tolerance ftol (built on first use, then cached for the pass). */
static window *get_window(lis_ctx *c, int i, int j, double ftol)
{
    window *w = &c->win[widx(i, j)];
    if (w->ready) return w;
    double ang = acos(clamp1(dot3(c->d[i], c->d[j])));
    double eps = c->tol + ftol * ang;
    double lo = ang - eps, hi = ang + eps;
    int64_t first, last;
    if (ss_image_pair_range(c->img, lo * SS_RAD2DEG, hi * SS_RAD2DEG, &first, &last)) first = last = 0;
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

static void wahba(int64_t k, const double (*body)[3], const double (*ref)[3], double R[9])
{
    double B[3][3] = {{0}};
    for (int64_t t = 0; t < k; t++)
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) B[a][b] += body[t][a] * ref[t][b];
    double S[3][3], sigma = B[0][0] + B[1][1] + B[2][2];
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) S[a][b] = B[a][b] + B[b][a];
    double z[3] = {B[1][2] - B[2][1], B[2][0] - B[0][2], B[0][1] - B[1][0]};
    double K[4][4], V[4][4];
    for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++) K[a][b] = S[a][b] - (a == b ? sigma : 0.0);
        K[a][3] = K[3][a] = z[a];
    }
    K[3][3] = sigma;
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++) V[a][b] = a == b;
    double scale = 0.0;
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++) scale += K[a][b] * K[a][b];
    for (int sweep = 0; sweep < 30; sweep++) { /* cyclic Jacobi, to the last bits of the matrix's scale */
        double off = 0.0;
        for (int a = 0; a < 4; a++)
            for (int b = a + 1; b < 4; b++) off += K[a][b] * K[a][b];
        if (off <= 1e-30 * scale) break;
        for (int pp = 0; pp < 4; pp++)
            for (int q = pp + 1; q < 4; q++) {
                if (fabs(K[pp][q]) < 1e-300) continue;
                double th = (K[q][q] - K[pp][pp]) / (2.0 * K[pp][q]);
                double t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1.0));
                double cth = 1.0 / sqrt(t * t + 1.0), sth = t * cth;
                for (int r = 0; r < 4; r++) {
                    double kp = K[r][pp], kq = K[r][q];
                    K[r][pp] = cth * kp - sth * kq;
                    K[r][q] = sth * kp + cth * kq;
                }
                for (int r = 0; r < 4; r++) {
                    double kp = K[pp][r], kq = K[q][r];
                    K[pp][r] = cth * kp - sth * kq;
                    K[q][r] = sth * kp + cth * kq;
                }
                for (int r = 0; r < 4; r++) {
                    double vp = V[r][pp], vq = V[r][q];
                    V[r][pp] = cth * vp - sth * vq;
                    V[r][q] = sth * vp + cth * vq;
                }
            }
    }
    int best = 0;
    for (int a = 1; a < 4; a++)
        if (K[a][a] > K[best][best]) best = a;
    double q1 = V[0][best], q2 = V[1][best], q3 = V[2][best], q4 = V[3][best];
    double nq = sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4);
    q1 /= nq, q2 /= nq, q3 /= nq, q4 /= nq;
    /* the attitude matrix of quaternion (q1, q2, q3, q4), scalar last: body = R ref */
    R[0] = q1 * q1 - q2 * q2 - q3 * q3 + q4 * q4;
    R[1] = 2.0 * (q1 * q2 + q3 * q4);
    R[2] = 2.0 * (q1 * q3 - q2 * q4);
    R[3] = 2.0 * (q1 * q2 - q3 * q4);
    R[4] = -q1 * q1 + q2 * q2 - q3 * q3 + q4 * q4;
    R[5] = 2.0 * (q2 * q3 + q1 * q4);
    R[6] = 2.0 * (q1 * q3 + q2 * q4);
    R[7] = 2.0 * (q2 * q3 - q1 * q4);
    R[8] = -q1 * q1 - q2 * q2 + q3 * q3 + q4 * q4;
}

/* The camera-frame vector R v. */
static void to_camera(const double R[9], const double v[3], double c[3])
{
    c[0] = R[0] * v[0] + R[1] * v[1] + R[2] * v[2];
    c[1] = R[3] * v[0] + R[4] * v[1] + R[5] * v[2];
    c[2] = R[6] * v[0] + R[7] * v[1] + R[8] * v[2];
}

static void direction(double x, double y, double f, double d[3])
{
    double v[3] = {x / f, y / f, 1.0}, n = sqrt(dot3(v, v));
    d[0] = v[0] / n, d[1] = v[1] / n, d[2] = v[2] / n;
}

static void star_xyz(const ss_image *img, int64_t s, double v[3]) { ss_image_star(img, s, NULL, v, NULL, NULL); }

/* ---- verification ---- */

typedef struct {
    int64_t n;           /* matches */
    int64_t c[SS_LIS_MAX_CENTROIDS];
    int64_t s[SS_LIS_MAX_CENTROIDS];
    int64_t n_proj;
} matches;

/* One-to-one nearest matches of centroids to the catalog stars projected with R at focal f. */
static int match(lis_ctx *c, const double R[9], double f, matches *out)
{
    const ss_image *img = c->img;
    double ra = atan2(R[7], R[6]) * SS_RAD2DEG, dec = asin(clamp1(R[8])) * SS_RAD2DEG;
    if (ra < 0.0) ra += 360.0;
    double radius = c->fov_radius * 1.02 + 0.1;
    int64_t cnt = 0;
    int st = ss_image_cone(img, ra, dec, radius > 90.0 ? 90.0 : radius, c->proj_id, MAXPROJ, &cnt);
    if (st == SS_ETRUNC) cnt = MAXPROJ;
    else if (st) return st;
    int64_t np = 0;
    double hw = c->p->width_px / 2.0, hh = c->p->height_px / 2.0;
    for (int64_t k = 0; k < cnt; k++) {
        double v[3];
        double cv[3];
        star_xyz(img, c->proj_id[k], v);
        to_camera(R, v, cv);
        if (!(cv[2] > 0.0)) continue;
        double px = f * cv[0] / cv[2], py = f * cv[1] / cv[2];
        if (fabs(px) <= hw && fabs(py) <= hh) {
            c->proj_id[np] = c->proj_id[k];
            c->proj_xy[2 * np] = px;
            c->proj_xy[2 * np + 1] = py;
            np++;
        }
    }
    out->n = 0;
    out->n_proj = np;
    if (np == 0) return SS_OK;
    double r2 = c->match_r * c->match_r;
    int64_t nc = 0;
    for (int64_t i = 0; i < c->n; i++)
        for (int64_t k = 0; k < np; k++) {
            double dx = c->x[i] - c->proj_xy[2 * k], dy = c->y[i] - c->proj_xy[2 * k + 1], d2 = dx * dx + dy * dy;
            if (d2 <= r2) {
                if (nc >= c->cand_cap) return SS_ETRUNC;
                c->cand[nc] = i * np + k;
                c->cand_d2[nc] = d2;
                nc++;
            }
        }
    /* by distance, ties in (centroid, star) order: insertion sort of a short list */
    for (int64_t a = 1; a < nc; a++) {
        int64_t ck = c->cand[a];
        double dk = c->cand_d2[a];
        int64_t b = a - 1;
        while (b >= 0 && (c->cand_d2[b] > dk || (c->cand_d2[b] == dk && c->cand[b] > ck))) {
            c->cand[b + 1] = c->cand[b];
            c->cand_d2[b + 1] = c->cand_d2[b];
            b--;
        }
        c->cand[b + 1] = ck;
        c->cand_d2[b + 1] = dk;
    }
    for (int64_t a = 0; a < nc; a++) {
        int64_t i = c->cand[a] / np, k = c->cand[a] % np, dup = 0;
        for (int64_t t = 0; t < out->n && !dup; t++) dup = out->c[t] == i || out->s[t] == c->proj_id[k];
        if (dup) continue;
        out->c[out->n] = i;
        out->s[out->n] = c->proj_id[k];
        out->n++;
    }
    return SS_OK;
}

static double binomial_tail(int64_t k, int64_t n, double p)
{
    /* P(X >= k), X ~ Binomial(n, p) */
    if (k <= 0) return 1.0;
    if (k > n) return 0.0;
    if (p <= 0.0) return 0.0;
    if (p >= 1.0) return 1.0;
    double sum = 0.0, lp = log(p), lq = log1p(-p);
    for (int64_t i = k; i <= n; i++)
        sum += exp(lgamma((double)n + 1) - lgamma((double)i + 1) - lgamma((double)(n - i) + 1) + i * lp + (n - i) * lq);
    return sum > 1.0 ? 1.0 : sum;
}

static double sin_crossing(const double (*d)[3], int apex, int u, int v)
{
    const double *p = d[apex];
    double tu[3], tv[3], cr[3], du = dot3(d[u], p), dv = dot3(d[v], p);
    for (int a = 0; a < 3; a++) tu[a] = d[u][a] - du * p[a], tv[a] = d[v][a] - dv * p[a];
    double nu = sqrt(dot3(tu, tu)), nv = sqrt(dot3(tv, tv));
    if (nu == 0.0 || nv == 0.0) return 0.0;
    cross3(tu, tv, cr);
    return sqrt(dot3(cr, cr)) / (nu * nv);
}

static double chance_pyramids(const lis_ctx *c, int i, int j, int k, int r, double ftol)
{
    double cij = dot3(c->d[i], c->d[j]);
    double eps = c->tol + ftol * acos(cij > 1.0 ? 1.0 : cij);
    double rho = c->density, n = (double)c->img->n_stars;
    double sin_ij = sqrt(fmax(0.0, 1.0 - cij * cij));
    double s_k = fmax(sin_crossing((const double(*)[3])c->d, k, i, j), 0.1);
    double s_r = fmax(sin_crossing((const double(*)[3])c->d, r, i, j), 0.1);
    return n * (rho * 4.0 * SS_PI * sin_ij * eps) * (rho * 4.0 * eps * eps / s_k) * (rho * 4.0 * eps * eps / s_r);
}

typedef struct {
    double R[9], f, p_false;
    matches m;
} solution;

static int verify(lis_ctx *c, const int quad[4], const int64_t stars[4], int64_t tried, double chance, double ftol,
                  solution *out, int *ok)
{
    static double d_fit[SS_LIS_MAX_CENTROIDS][3]; /* the directions at a fitted focal length */
    double(*d_all)[3] = c->d0;                     /* at the nominal one, made once a frame */
    double f0 = c->f0, f = f0, body[SS_LIS_MAX_CENTROIDS][3], ref[SS_LIS_MAX_CENTROIDS][3];
    int fit_focal = ftol > 0.002;
    *ok = 0;
    if (fit_focal) { /* the pyramid's own six angles give the scale */
        double meas = 0.0, cat = 0.0;
        for (int a = 0; a < 4; a++)
            for (int b = a + 1; b < 4; b++) {
                double va[3], vb[3];
                meas += acos(clamp1(dot3(d_all[quad[a]], d_all[quad[b]])));
                star_xyz(c->img, stars[a], va);
                star_xyz(c->img, stars[b], vb);
                cat += acos(clamp1(dot3(va, vb)));
            }
        if (cat > 0.0) {
            f = fmin(fmax(f0 * meas / cat, f0 * (1.0 - ftol)), f0 * (1.0 + ftol));
            for (int64_t i = 0; i < c->n; i++) direction(c->x[i], c->y[i], f, d_fit[i]);
            d_all = d_fit;
        }
    }
    for (int a = 0; a < 4; a++) {
        memcpy(body[a], d_all[quad[a]], sizeof body[a]);
        star_xyz(c->img, stars[a], ref[a]);
    }
    double R[9];
    wahba(4, (const double(*)[3])body, (const double(*)[3])ref, R);
    matches m;
    int st;
    for (int it = 0; it < (fit_focal ? 3 : 1); it++) {
        st = match(c, R, f, &m);
        if (st) return st;
        if (m.n < 4) return SS_OK;
        if (fit_focal && m.n >= 5) {
            double num = 0.0, den = 0.0;
            for (int64_t t = 0; t < m.n; t++) {
                double v[3], cv[3];
                star_xyz(c->img, m.s[t], v);
                to_camera(R, v, cv);
                double ux = cv[0] / cv[2], uy = cv[1] / cv[2];
                num += c->x[m.c[t]] * ux + c->y[m.c[t]] * uy;
                den += ux * ux + uy * uy;
            }
            f = fmin(fmax(num / den, f0 * (1.0 - ftol)), f0 * (1.0 + ftol));
            for (int64_t i = 0; i < c->n; i++) direction(c->x[i], c->y[i], f, d_fit[i]);
            d_all = d_fit;
        }
        for (int64_t t = 0; t < m.n; t++) {
            memcpy(body[t], d_all[m.c[t]], sizeof body[t]);
            star_xyz(c->img, m.s[t], ref[t]);
        }
        wahba(m.n, (const double(*)[3])body, (const double(*)[3])ref, R);
    }
    st = match(c, R, f, &m);
    if (st) return st;
    /* the pyramid's four stars must be among the matches, as the pyramid said */
    for (int a = 0; a < 4; a++) {
        int found = 0;
        for (int64_t t = 0; t < m.n; t++)
            if (m.c[t] == quad[a]) found = m.s[t] == stars[a] ? 1 : -1;
        if (found != 1) return SS_OK;
    }
    double ss = 0.0;
    for (int64_t t = 0; t < m.n; t++) {
        double v[3], cv[3];
        star_xyz(c->img, m.s[t], v);
        to_camera(R, v, cv);
        double dx = f * cv[0] / cv[2] - c->x[m.c[t]], dy = f * cv[1] / cv[2] - c->y[m.c[t]];
        ss += dx * dx + dy * dy;
    }
    if (sqrt(ss / (double)m.n) > c->rms_limit) return SS_OK;
    double p_hit = fmin(1.0, (double)m.n_proj * SS_PI * c->match_r * c->match_r /
                                 ((double)c->p->width_px * (double)c->p->height_px));
    int64_t others = c->n - 4, extra = m.n - 4;
    double p_extra = extra <= 0 ? 1.0 : binomial_tail(extra, others, p_hit);
    memcpy(out->R, R, sizeof R);
    out->f = f;
    out->p_false = fmin(1.0, (double)tried * chance) * p_extra;
    out->m = m;
    *ok = 1;
    return SS_OK;
}

/* ---- the search ---- */

static int search(lis_ctx *c, int n, double ftol, int64_t max_triads, int64_t max_pyramids, solution *best,
                  int *have_best, ss_lis_result *res, int *solved)
{
    c->used = 0;
    for (int w = 0; w < NWIN; w++) c->win[w].ready = 0;
    for (int i = 0; i < n; i++) direction(c->x[i], c->y[i], c->f0, c->d[i]);
    int64_t tried = 0, t = 0;
    *solved = 0;
    for (int dj = 1; dj < n - 1; dj++)
        for (int dk = 1; dk < n - dj; dk++)
            for (int i = 0; i < n - dj - dk; i++, t++) {
                if (t >= max_triads || tried >= max_pyramids) return SS_OK;
                res->triads = t + 1;
                int j = i + dj, k = j + dk;
                window *wij = get_window(c, i, j, ftol), *wik = get_window(c, i, k, ftol),
                       *wjk = get_window(c, j, k, ftol);
                if (!wij || !wik || !wjk) return SS_ETRUNC;
                if (!wij->m || !wik->m || !wjk->m) continue;
                if (!need_member(c, wij) || !need_partners(c, wjk)) return SS_ETRUNC;
                double cr[3];
                cross3(c->d[j], c->d[k], cr);
                double hd = dot3(c->d[i], cr), hand = hd > 0.0 ? 1.0 : (hd < 0.0 ? -1.0 : 0.0);
                /* the triangles: every I-K pair in both orientations, joined on K with every J-K pair, kept
                 * where I-J is a pair, of the triad's handedness; in that order */
                int64_t mark = c->used, n_tri = 0, *tri = c->work + c->used;
                for (int64_t o = 0; o < 2 * wik->m; o++) {
                    int64_t I = o < wik->m ? wik->a[o] : wik->b[o - wik->m];
                    int64_t K = o < wik->m ? wik->b[o] : wik->a[o - wik->m];
                    for (int32_t q = first_entry(wjk, K); q >= 0; q = wjk->next[q]) {
                        int64_t J = wjk->partner[q];
                        if (J == I || !has_pair(wij, I, J)) continue;
                        double vi[3], vj[3], vk[3], cc[3];
                        star_xyz(c->img, I, vi);
                        star_xyz(c->img, J, vj);
                        star_xyz(c->img, K, vk);
                        cross3(vj, vk, cc);
                        double h = dot3(vi, cc);
                        if ((h > 0.0 ? 1.0 : (h < 0.0 ? -1.0 : 0.0)) != hand) continue;
                        if (!take(c, 3)) return SS_ETRUNC;
                        tri[3 * n_tri] = I, tri[3 * n_tri + 1] = J, tri[3 * n_tri + 2] = K;
                        n_tri++;
                    }
                }
                for (int r = 0; r < n && n_tri; r++) { /* each confirmed by a fourth centroid */
                    if (r == i || r == j || r == k) continue;
                    window *wir = get_window(c, i, r, ftol), *wjr = get_window(c, j, r, ftol),
                           *wkr = get_window(c, k, r, ftol);
                    if (!wir || !wjr || !wkr) return SS_ETRUNC;
                    if (!wir->m || !wjr->m || !wkr->m) continue;
                    if (!need_partners(c, wir) || !need_member(c, wjr) || !need_member(c, wkr)) return SS_ETRUNC;
                    for (int64_t tt = 0; tt < n_tri; tt++) {
                        int64_t I = tri[3 * tt], J = tri[3 * tt + 1], K = tri[3 * tt + 2];
                        for (int32_t z = first_entry(wir, I); z >= 0; z = wir->next[z]) {
                            int64_t Rs = wir->partner[z];
                            if (Rs == J || Rs == K || !has_pair(wjr, J, Rs) || !has_pair(wkr, K, Rs))
                                continue;
                            if (tried >= max_pyramids) return SS_OK;
                            tried++;
                            res->pyramids++;
                            int quad[4] = {i, j, k, r}, ok;
                            int64_t stars[4] = {I, J, K, Rs};
                            solution sol;
                            int st = verify(c, quad, stars, tried, chance_pyramids(c, i, j, k, r, ftol), ftol, &sol,
                                            &ok);
                            if (st) return st;
                            if (!ok) continue;
                            if (!*have_best || sol.p_false < best->p_false) {
                                *best = sol;
                                *have_best = 1;
                            }
                            if (sol.p_false <= c->p->max_false_probability) {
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

/* Pairs in the widest window of a pass at focal tolerance ftol: the most pairs within 2 eps of one angle. */
static int64_t widest_window(const ss_image *img, double tol, double ftol)
{
    double eps_deg = (tol + ftol * img->pair_max_deg * SS_DEG2RAD) * SS_RAD2DEG;
    int64_t widest = 0;
    for (double a = 0.0; a <= img->pair_max_deg; a += eps_deg) {
        int64_t first, last;
        if (ss_image_pair_range(img, a, a + 2.0 * eps_deg, &first, &last) == SS_OK && last - first > widest)
            widest = last - first;
    }
    return widest;
}

int64_t ss_lis_work_size(const ss_image *img, const ss_lis_params *p)
{
    if (!img || !p || !img->pairs || !(p->focal_px > 0.0) || p->n_passes < 1 || p->n_passes > 2) return 0;
    double tol = (p->tolerance_px > 0.0 ? p->tolerance_px : fmax(1.5, 4.0 * p->centroid_noise_px)) / p->focal_px;
    /* per pass: C(N, 2) windows of at most W pairs, each at most 26 (W + 2) + 48 entries (its pairs, pair
     * set, partner chains and their filters), N the pass's pattern stars; the largest pass wins */
    int64_t need = 0;
    for (int k = 0; k <= p->n_passes; k++) {
        int stars = k < p->n_passes ? p->pattern_stars : p->deep_pattern_stars;
        double ftol = k < p->n_passes ? p->focal_tolerance[k] : p->focal_tolerance[0];
        if (k == p->n_passes && p->deep_pattern_stars <= p->pattern_stars) break;
        int64_t w = widest_window(img, tol, ftol), windows = (int64_t)stars * (stars - 1) / 2;
        int64_t direct = img->n_stars <= DIRECT_STARS ? ((int64_t)img->n_stars + 1) / 2 + 2 : 0;
        int64_t pass = windows * (26 * (w + 2) + 48 + direct) + 2 * w;
        if (pass > need) need = pass;
    }
    /* plus the triangles of a triad (3 each, up to 65536) and the fixed part: projections, match candidates */
    return need + 3 * 65536 + FIXED_WORK(SS_LIS_MAX_CENTROIDS);
}

int ss_identify_lis(const ss_image *img, const ss_lis_params *p, int64_t n, const double *x_px, const double *y_px,
                    int64_t *record, ss_lis_result *res, int64_t *work, int64_t work_size)
{
    if (!img || !p || !res || !record || !work || (n > 0 && (!x_px || !y_px))) return SS_ENULL;
    memset(res, 0, sizeof *res);
    for (int64_t i = 0; i < n; i++) record[i] = -1;
    if (!img->data || !img->pairs) return SS_EDOMAIN;
    if (n < 0 || n > SS_LIS_MAX_CENTROIDS) return SS_EDOMAIN;
    if (!(p->focal_px > 0.0 && isfinite(p->focal_px)) || p->width_px < 1 || p->height_px < 1 ||
        !(p->centroid_noise_px >= 0.0) || p->n_passes < 1 || p->n_passes > 2 || p->pattern_stars < 3 ||
        p->pattern_stars > MAXC || p->deep_pattern_stars > MAXC || p->max_triads < 1 || p->max_pyramids < 1 ||
        !(p->max_false_probability > 0.0))
        return SS_EDOMAIN;
    for (int k = 0; k < p->n_passes; k++)
        if (!(p->focal_tolerance[k] >= 0.0 && p->focal_tolerance[k] < 0.5)) return SS_EDOMAIN;
    for (int64_t i = 0; i < n; i++)
        if (!isfinite(x_px[i]) || !isfinite(y_px[i])) return SS_EDOMAIN;
    if (n < 4) return SS_OK; /* unsolved: fewer than 4 centroids */
    static lis_ctx c; /* large (the windows' headers); one matcher at a time per program */
    memset(&c, 0, sizeof c);
    c.img = img;
    c.p = p;
    c.f0 = p->focal_px;
    double sigma = p->centroid_noise_px;
    c.tol = (p->tolerance_px > 0.0 ? p->tolerance_px : fmax(1.5, 4.0 * sigma)) / c.f0;
    c.match_r = p->match_radius_px > 0.0 ? p->match_radius_px : fmax(3.0, 8.0 * sigma);
    c.rms_limit = p->rms_limit_px > 0.0 ? p->rms_limit_px : fmax(1.0, 2.5 * sigma);
    c.density = (double)img->n_stars / (4.0 * SS_PI);
    c.fov_radius = atan(hypot(p->width_px, p->height_px) / 2.0 / c.f0) * SS_RAD2DEG;
    c.n = n;
    c.x = x_px;
    c.y = y_px;
    static double d0[SS_LIS_MAX_CENTROIDS][3];
    for (int64_t i = 0; i < n; i++) direction(x_px[i], y_px[i], c.f0, d0[i]);
    c.d0 = d0;
    /* fixed parts of the work buffer first: projections and match candidates */
    int64_t fixed = FIXED_WORK(n);
    if (work_size < fixed + 1024) return SS_ETRUNC;
    c.proj_id = work;
    c.proj_xy = (double *)(work + MAXPROJ);
    c.cand_cap = CAND_CAP(n);
    c.cand = work + 3 * MAXPROJ;
    c.cand_d2 = (double *)(work + 3 * MAXPROJ + c.cand_cap);
    c.work = work + fixed;
    c.work_size = work_size - fixed;
    /* the passes: the focal tolerances over the brightest pattern_stars (all but the last a quick look,
     * a fifth of the work), then the deeper pool at the narrow tolerance */
    struct { double ftol; int stars; int quick; } plan[3];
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
    solution best;
    int have_best = 0, solved = 0;
    for (int k = 0; k < n_plan && !solved; k++) {
        int stars = (int)(n < plan[k].stars ? n : plan[k].stars);
        int64_t triads = plan[k].quick ? (p->max_triads / 5 > 1 ? p->max_triads / 5 : 1) : p->max_triads;
        int64_t pyramids = plan[k].quick ? (p->max_pyramids / 5 > 1 ? p->max_pyramids / 5 : 1) : p->max_pyramids;
        have_best = 0;
        int st = search(&c, stars, plan[k].ftol, triads, pyramids, &best, &have_best, res, &solved);
        if (st) return st;
    }
    res->false_probability = have_best ? best.p_false : 1.0;
    res->matches = have_best ? best.m.n : 0;
    if (!solved) return SS_OK;
    res->solved = 1;
    memcpy(res->R, best.R, sizeof res->R);
    res->focal_px = best.f;
    for (int64_t t = 0; t < best.m.n; t++) record[best.m.c[t]] = best.m.s[t];
    return SS_OK;
}

/* ---- tracking: from a prior attitude ---------------------------------------- */

#define TRACK_GRID (32) /* the projected stars' grid over the detector, for nearest-neighbour lookups */

typedef struct {
    int64_t np;
    int64_t id[MAXPROJ], src[MAXPROJ]; /* record, and its place in the predicted field's list */
    double px[MAXPROJ], py[MAXPROJ];
    int32_t head[TRACK_GRID * TRACK_GRID], next[MAXPROJ];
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

static double track_xyz[MAXPROJ][3]; /* the predicted field's stars, decoded once a frame */
static int64_t track_best[MAXPROJ], track_near[SS_LIS_MAX_CENTROIDS];
static double track_d2[MAXPROJ];

static void project_all(const double R[9], double f, double margin_px, int w, int h, const int64_t *ids,
                        int64_t cnt, track_grid *g)
{
    double hw = w / 2.0 + margin_px, hh = h / 2.0 + margin_px;
    g->np = 0;
    g->x0 = -hw;
    g->y0 = -hh;
    g->cell_w = 2.0 * hw / TRACK_GRID;
    g->cell_h = 2.0 * hh / TRACK_GRID;
    for (int k = 0; k < TRACK_GRID * TRACK_GRID; k++) g->head[k] = -1;
    for (int64_t k = 0; k < cnt && g->np < MAXPROJ; k++) {
        double cv[3];
        to_camera(R, track_xyz[k], cv);
        if (!(cv[2] > 0.0)) continue;
        double px = f * cv[0] / cv[2], py = f * cv[1] / cv[2];
        if (!(fabs(px) <= hw && fabs(py) <= hh)) continue;
        int64_t e = g->np++;
        g->id[e] = ids[k];
        g->src[e] = k;
        g->px[e] = px;
        g->py[e] = py;
        int gx = grid_cell((px - g->x0) / g->cell_w), gy = grid_cell((py - g->y0) / g->cell_h);
        gx = gx < 0 ? 0 : (gx >= TRACK_GRID ? TRACK_GRID - 1 : gx);
        gy = gy < 0 ? 0 : (gy >= TRACK_GRID ? TRACK_GRID - 1 : gy);
        g->next[e] = g->head[gy * TRACK_GRID + gx];
        g->head[gy * TRACK_GRID + gx] = (int32_t)e;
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

/* Match m: centroid k (at x, y) and predicted star e of the grid; returns m + 1. */
static int64_t add_match(int64_t m, int64_t k, double x, double y, double f, const track_grid *g, int64_t e,
                         double (*body)[3], double (*ref)[3], int64_t *mc, int64_t *ms)
{
    direction(x, y, f, body[m]);
    memcpy(ref[m], track_xyz[g->src[e]], sizeof ref[m]);
    mc[m] = k;
    ms[m] = g->id[e];
    return m + 1;
}

/* The m matches' squared residuals in pixels: (sum, largest) and the largest's place in *worst. */
static double residuals(int64_t m, const double (*ref)[3], const int64_t *mc, const double R[9], double f,
                        const double *x_px, const double *y_px, double *largest, int64_t *worst)
{
    double sum = 0.0;
    *largest = -1.0;
    *worst = 0;
    for (int64_t t = 0; t < m; t++) {
        double cv[3];
        to_camera(R, ref[t], cv);
        double dx = f * cv[0] / cv[2] - x_px[mc[t]], dy = f * cv[1] / cv[2] - y_px[mc[t]], d2 = dx * dx + dy * dy;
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
                             double f, const double *x_px, const double *y_px, double max_px, double rms_px,
                             int64_t keep, double *rms)
{
    for (;;) {
        double largest;
        int64_t wi;
        double sum = residuals(m, (const double(*)[3])ref, mc, R, f, x_px, y_px, &largest, &wi);
        *rms = m > 0 ? sqrt(sum / (double)m) : 0.0;
        int bad = (max_px > 0.0 && largest > max_px * max_px) || (rms_px > 0.0 && *rms > rms_px);
        if (m <= keep || !bad) return m;
        for (int64_t t = wi; t + 1 < m; t++) {
            memcpy(body[t], body[t + 1], sizeof body[t]);
            memcpy(ref[t], ref[t + 1], sizeof ref[t]);
            mc[t] = mc[t + 1];
            ms[t] = ms[t + 1];
        }
        m--;
        wahba(m, (const double(*)[3])body, (const double(*)[3])ref, R);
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

int ss_identify_track(const ss_image *img, const ss_lis_params *p, const double R_prior[9], double sigma_deg,
                      int64_t n, const double *x_px, const double *y_px, int64_t *record, ss_lis_result *res,
                      int64_t *work, int64_t work_size)
{
    if (!img || !p || !R_prior || !res || !record || !work || (n > 0 && (!x_px || !y_px))) return SS_ENULL;
    memset(res, 0, sizeof *res);
    for (int64_t i = 0; i < n; i++) record[i] = -1;
    if (!img->data) return SS_EDOMAIN;
    if (n < 0 || n > SS_LIS_MAX_CENTROIDS || !(sigma_deg >= 0.0 && sigma_deg <= 10.0)) return SS_EDOMAIN;
    if (!(p->focal_px > 0.0 && isfinite(p->focal_px)) || p->width_px < 1 || p->height_px < 1) return SS_EDOMAIN;
    for (int k = 0; k < 9; k++)
        if (!isfinite(R_prior[k])) return SS_EDOMAIN;
    for (int64_t i = 0; i < n; i++)
        if (!isfinite(x_px[i]) || !isfinite(y_px[i])) return SS_EDOMAIN;
    static track_grid g;
    double f = p->focal_px, sigma = p->centroid_noise_px;
    double match_r = p->match_radius_px > 0.0 ? p->match_radius_px : fmax(3.0, 8.0 * sigma);
    double rms_limit = p->rms_limit_px > 0.0 ? p->rms_limit_px : fmax(1.0, 2.5 * sigma);
    double s_rad = sigma_deg * SS_DEG2RAD;
    double shift_r = f * tan(s_rad) + match_r;                            /* how far a star may have moved */
    double half_diag = hypot(p->width_px, p->height_px) / 2.0;
    double vote_r = match_r + s_rad * half_diag * 1.2 + 2.0;             /* after a shift: the roll part */
    double fov_radius = atan(half_diag / f) * SS_RAD2DEG;
    int64_t cnt = 0;
    int64_t *ids = work;
    if (work_size < MAXPROJ) return SS_ETRUNC;
    double ra = atan2(R_prior[7], R_prior[6]) * SS_RAD2DEG, dec = asin(clamp1(R_prior[8])) * SS_RAD2DEG;
    if (ra < 0.0) ra += 360.0;
    double radius = fov_radius + sigma_deg + 0.1;
    int st = ss_image_cone(img, ra, dec, radius > 90.0 ? 90.0 : radius, ids, MAXPROJ, &cnt);
    if (st && st != SS_ETRUNC) return st;
    if (cnt > MAXPROJ) cnt = MAXPROJ;
    for (int64_t k = 0; k < cnt; k++) star_xyz(img, ids[k], track_xyz[k]);
    project_all(R_prior, f, shift_r, p->width_px, p->height_px, ids, cnt, &g);
    /* the shift most of the predicted stars agree on: each star's centroids within the prior's error give a
     * shift; the shift that brings most other stars onto a centroid wins (stars, not centroids, vote:
     * detections that are not catalog stars cannot outvote them) */
    static track_grid cg; /* the centroids, in a grid of their own */
    {
        int64_t nc = n;
        double hw = p->width_px / 2.0 + shift_r, hh = p->height_px / 2.0 + shift_r;
        cg.np = 0;
        cg.x0 = -hw;
        cg.y0 = -hh;
        cg.cell_w = 2.0 * hw / TRACK_GRID;
        cg.cell_h = 2.0 * hh / TRACK_GRID;
        for (int k = 0; k < TRACK_GRID * TRACK_GRID; k++) cg.head[k] = -1;
        for (int64_t k = 0; k < nc; k++) {
            int64_t e = cg.np++;
            cg.id[e] = k;
            cg.src[e] = k;
            cg.px[e] = x_px[k];
            cg.py[e] = y_px[k];
            int gx = grid_cell((x_px[k] - cg.x0) / cg.cell_w), gy = grid_cell((y_px[k] - cg.y0) / cg.cell_h);
            gx = gx < 0 ? 0 : (gx >= TRACK_GRID ? TRACK_GRID - 1 : gx);
            gy = gy < 0 ? 0 : (gy >= TRACK_GRID ? TRACK_GRID - 1 : gy);
            cg.next[e] = cg.head[gy * TRACK_GRID + gx];
            cg.head[gy * TRACK_GRID + gx] = (int32_t)e;
        }
    }
    int64_t best_votes = 0;
    double best_dx = 0.0, best_dy = 0.0;
    int64_t ns = g.np < 24 ? g.np : 24;
    for (int64_t a = 0; a < ns && best_votes < 6; a++) { /* six stars agreeing leave no doubt: stop there */
        int gx0 = grid_cell((g.px[a] - shift_r - cg.x0) / cg.cell_w), gx1 = grid_cell((g.px[a] + shift_r - cg.x0) / cg.cell_w);
        int gy0 = grid_cell((g.py[a] - shift_r - cg.y0) / cg.cell_h), gy1 = grid_cell((g.py[a] + shift_r - cg.y0) / cg.cell_h);
        gx0 = gx0 < 0 ? 0 : gx0;
        gy0 = gy0 < 0 ? 0 : gy0;
        gx1 = gx1 >= TRACK_GRID ? TRACK_GRID - 1 : gx1;
        gy1 = gy1 >= TRACK_GRID ? TRACK_GRID - 1 : gy1;
        for (int gy = gy0; gy <= gy1; gy++)
            for (int gx = gx0; gx <= gx1; gx++)
                for (int32_t e = cg.head[gy * TRACK_GRID + gx]; e >= 0; e = cg.next[e]) {
                    double dx = g.px[a] - cg.px[e], dy = g.py[a] - cg.py[e]; /* star - centroid */
                    if (dx * dx + dy * dy > shift_r * shift_r) continue;
                    int64_t votes = 1;
                    for (int64_t b = 0; b < ns && votes + (ns - b) >= best_votes; b++)
                        if (b != a) votes += any_within(&cg, g.px[b] - dx, g.py[b] - dy, vote_r);
                    if (votes > best_votes || (votes == best_votes && dx * dx + dy * dy < best_dx * best_dx +
                                                                                          best_dy * best_dy)) {
                        best_votes = votes;
                        best_dx = dx;
                        best_dy = dy;
                    }
                }
    }
    /* correspondences under the winning shift, an attitude from them, then nearest matches at the match
     * radius and a refit, twice */
    static double body[SS_LIS_MAX_CENTROIDS][3], ref[SS_LIS_MAX_CENTROIDS][3];
    static int64_t mc[SS_LIS_MAX_CENTROIDS], ms[SS_LIS_MAX_CENTROIDS];
    double R[9];
    memcpy(R, R_prior, sizeof R);
    int64_t m = 0;
    if (best_votes >= 2) {
        for (int64_t k = 0; k < n; k++) {
            int64_t e = nearest(&g, x_px[k] + best_dx, y_px[k] + best_dy, vote_r);
            if (e < 0) continue;
            m = add_match(m, k, x_px[k], y_px[k], f, &g, e, body, ref, mc, ms);
        }
        if (m >= 2) wahba(m, (const double(*)[3])body, (const double(*)[3])ref, R);
        double rms0;
        m = drop_outliers(m, body, ref, mc, ms, R, f, x_px, y_px, match_r, 0.0, 3, &rms0);
        for (int it = 0; it < 2 && m >= 2; it++) {
            project_all(R, f, match_r, p->width_px, p->height_px, ids, cnt, &g);
            /* one to one: each centroid's nearest star, a star kept by its nearest centroid */
            for (int64_t e = 0; e < g.np; e++) track_best[e] = -1;
            for (int64_t k = 0; k < n; k++) {
                int64_t e = nearest(&g, x_px[k], y_px[k], match_r);
                track_near[k] = e;
                if (e < 0) continue;
                double dx = g.px[e] - x_px[k], dy = g.py[e] - y_px[k], d2 = dx * dx + dy * dy;
                if (track_best[e] < 0 || d2 < track_d2[e]) {
                    track_best[e] = k;
                    track_d2[e] = d2;
                }
            }
            m = 0;
            for (int64_t k = 0; k < n; k++) {
                int64_t e = track_near[k];
                if (e < 0 || track_best[e] != k) continue;
                m = add_match(m, k, x_px[k], y_px[k], f, &g, e, body, ref, mc, ms);
            }
            if (m >= 2) wahba(m, (const double(*)[3])body, (const double(*)[3])ref, R);
        }
    }
    /* while the RMS is above its limit, the worst match goes and the attitude is refit */
    double rms = 0.0;
    m = drop_outliers(m, body, ref, mc, ms, R, f, x_px, y_px, 0.0, rms_limit, 3, &rms);
    res->triads = 0;
    res->pyramids = best_votes;
    if (m >= 3 && rms <= rms_limit) { /* with the prior, three stars agreeing are enough */
        res->solved = 1;
        res->matches = m;
        res->false_probability = 0.0;
        res->focal_px = f;
        memcpy(res->R, R, sizeof R);
        for (int64_t t = 0; t < m; t++) record[mc[t]] = ms[t];
        return SS_OK;
    }
    /* too few matches: lost in space (needs the pair section) */
    if (!img->pairs) return SS_OK;
    st = ss_identify_lis(img, p, n, x_px, y_px, record, res, work, work_size);
    if (!st) res->triads = -res->triads - 1; /* marks the fallback: -(triads + 1) */
    return st;
}
