/*
 * Cells a spherical cap can touch.
 *
 * Cell edges are straight in (RA, Dec), not great circles, so the cap is
 * tested in those terms: band by band, the cap's RA half-width over the
 * band's Dec interval (its maximum is at an end or at sin d = sin d0 / cos r,
 * seed 000's eq. 3) gives an RA window; the cells of the band meeting that
 * window form one contiguous run, found in O(1) from the closed-form edges.
 *
 * Edges of a band, in u = 2 N x and v = row + s (s in [0, 1] up the band),
 * for the halved pole cell with N rows in each of A, C, B: in A, E_2c = c
 * and E_2c+1 = c + 1 - s; in C (shifted by N - row), E_2c = 2c - s and
 * E_2c+1 = 2c + s; B mirrors A. A vertical line crosses at most one edge in
 * a band, so the cell index along it is monotone in s and the run's ends
 * are found at the ends of the Dec interval.
 */
#include <math.h>

#include "ss_mesh_internal.h"
#include "starsieve.h"

#define SS_MARGIN_DEG (1e-9)

/* Position, within band `band`, of the cell holding local x at fraction s. */
static int64_t pos_in_band(int64_t band, double x, double s)
{
    if (band == 0) return 0;
    int lg = 0;
    while (((int64_t)2 << lg) <= band) lg++;
    int64_t N = (int64_t)1 << lg, kv = 2 * N - 1 - band, na = 2 * (N - kv) - 1;
    double u = 2.0 * (double)N * (x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x));
    if (s < 0.0) s = 0.0;
    if (s > 1.0) s = 1.0;
    double v = (double)kv + s;
    if (u + v < (double)N) { /* A */
        int64_t c = (int64_t)floor(u);
        if (c > N - kv - 1) c = N - kv - 1;
        return 2 * c + (u >= (double)c + 1.0 - s ? 1 : 0);
    }
    if (u - v > (double)N) { /* B, mirrored into A */
        double w = 2.0 * (double)N - u;
        int64_t c = (int64_t)floor(w);
        if (c > N - kv - 1) c = N - kv - 1;
        int64_t pm = 2 * c + (w >= (double)c + 1.0 - s ? 1 : 0);
        if (pm > na - 1) pm = na - 1;
        return na + 2 * kv + 1 + (na - 1 - pm);
    }
    double w = u - (double)(N - kv); /* C */
    int64_t c = (int64_t)floor((w + s) / 2.0);
    if (c < 0) c = 0;
    if (c > kv) c = kv;
    int64_t pc = 2 * c + (w >= 2.0 * (double)c + s ? 1 : 0);
    if (pc > 2 * kv) pc = 2 * kv;
    return na + pc;
}

typedef struct {
    double sd0, cd0, cos_r, dec0, r;
    int pole_n, pole_s;
} cap_t;

/* Cap half-width in RA (deg) at a declination d (deg) given with its sine and cosine. */
static double half_width_sc(const cap_t *c, double d, double sd, double cd)
{
    if (d >= 90.0 - 1e-12) return c->pole_n ? 180.0 : 0.0;
    if (d <= -90.0 + 1e-12) return c->pole_s ? 180.0 : 0.0;
    if (c->cd0 < 1e-15) return 180.0; /* centred on a pole: whole circles */
    double arg = (c->cos_r - sd * c->sd0) / (cd * c->cd0);
    if (arg <= -1.0) return 180.0;
    if (arg >= 1.0) return 0.0;
    return acos(arg) * SS_RAD2DEG;
}

static double half_width(const cap_t *c, double d)
{
    return half_width_sc(c, d, sin(d * SS_DEG2RAD), cos(d * SS_DEG2RAD));
}

/* Largest half-width over [d1, d2], given the values h1, h2 at the ends. */
static double half_width_max(const cap_t *c, double d1, double d2, double h1, double h2)
{
    double h = fmax(h1, h2);
    double t = c->sd0 / c->cos_r;
    if (c->cos_r > 0.0 && fabs(t) <= 1.0) {
        double ds = asin(t) * SS_RAD2DEG;
        if (ds > d1 && ds < d2) h = fmax(h, half_width(c, ds));
    }
    return h;
}

/* The window [lo, hi] in local x of quadrant o for RA (ra0 - hw, ra0 + hw); 0 if none. */
static int quadrant_window(double ra0, double hw, int o, double *lo, double *hi)
{
    double q0 = 90.0 * o, q1 = q0 + 90.0;
    if (hw >= 180.0) {
        *lo = 0.0;
        *hi = 1.0;
        return 1;
    }
    int any = 0;
    for (int k = -1; k <= 1; k++) {
        double a = fmax(ra0 - hw + 360.0 * k, q0), b = fmin(ra0 + hw + 360.0 * k, q1);
        if (a <= b) {
            double xa = (a - q0) / 90.0, xb = (b - q0) / 90.0;
            if (!any) {
                *lo = xa;
                *hi = xb;
            } else {
                *lo = fmin(*lo, xa);
                *hi = fmax(*hi, xb);
            }
            any = 1;
        }
    }
    return any;
}

/* The part of (ra0 - hw, ra0 + hw) inside quadrant o, if it is one piece; 0 otherwise. */
static int inner_window(double ra0, double hw, int o, double *lo, double *hi)
{
    double q0 = 90.0 * o, q1 = q0 + 90.0;
    int pieces = 0;
    if (hw <= 0.0) return 0;
    if (hw >= 180.0) {
        *lo = q0;
        *hi = q1;
        return 1;
    }
    for (int k = -1; k <= 1; k++) {
        double a = fmax(ra0 - hw + 360.0 * k, q0), b = fmin(ra0 + hw + 360.0 * k, q1);
        if (a < b) {
            *lo = a;
            *hi = b;
            pieces++;
        }
    }
    return pieces == 1;
}

int ss_cap_runs(int level, double ra_deg, double dec_deg, double radius_deg, ss_run_visitor visit, void *ctx)
{
    if (level < 1 || level > SS_MAX_LEVEL) return SS_ELEVEL;
    if (!isfinite(ra_deg) || !(dec_deg >= -90.0 && dec_deg <= 90.0) || !(radius_deg > 0.0 && radius_deg <= 90.0))
        return SS_EDOMAIN;
    double ra0 = fmod(ra_deg, 360.0);
    if (ra0 < 0.0) ra0 += 360.0;
    double r = radius_deg + SS_MARGIN_DEG;
    cap_t c = {sin(dec_deg * SS_DEG2RAD), cos(dec_deg * SS_DEG2RAD), cos(r * SS_DEG2RAD), dec_deg, r,
               dec_deg + r >= 90.0, dec_deg - r <= -90.0};
    /* the cap shrunk by the margin, for windows that need no distance test */
    cap_t ci = c;
    ci.cos_r = cos((radius_deg - SS_MARGIN_DEG) * SS_DEG2RAD);
    ci.pole_n = dec_deg + radius_deg - SS_MARGIN_DEG > 90.0;
    ci.pole_s = dec_deg - radius_deg + SS_MARGIN_DEG < -90.0;
    double dmin = dec_deg - r, dmax = dec_deg + r;
    int64_t n = (int64_t)1 << (level - 1);
    for (int north = 1; north >= 0; north--) {
        double alo, ahi; /* |Dec| range of the cap within this hemisphere */
        if (north) {
            if (dmax < 0.0) continue;
            alo = fmax(dmin, 0.0);
            ahi = fmin(dmax, 90.0);
        } else {
            if (dmin > 0.0) continue;
            alo = fmax(-dmax, 0.0);
            ahi = fmin(-dmin, 90.0);
        }
        int64_t j1 = (int64_t)floor((1.0 - ahi / 90.0) * (double)n);
        int64_t j2 = (int64_t)floor((1.0 - alo / 90.0) * (double)n);
        if (j1 < 0) j1 = 0;
        if (j2 > n - 1) j2 = n - 1;
        /* half-widths at the band's upper |Dec| end, carried from band to band */
        double up = -1.0, up_out = 0.0, up_in = 0.0;
        for (int64_t j = j1; j <= j2; j++) {
            double ylo = 1.0 - (double)(j + 1) / (double)n, yhi = 1.0 - (double)j / (double)n;
            double a1 = fmax(90.0 * ylo, alo), a2 = fmin(90.0 * yhi, ahi); /* |Dec| interval */
            if (a1 > a2) continue;
            double d2 = north ? a2 : -a2, d1 = north ? a1 : -a1; /* signed Dec of the ends */
            if (up != a2) {
                double sd = sin(d2 * SS_DEG2RAD), cd = cos(d2 * SS_DEG2RAD);
                up_out = half_width_sc(&c, d2, sd, cd);
                up_in = half_width_sc(&ci, d2, sd, cd);
            }
            double sd = sin(d1 * SS_DEG2RAD), cd = cos(d1 * SS_DEG2RAD);
            double lo_out = half_width_sc(&c, d1, sd, cd), lo_in = half_width_sc(&ci, d1, sd, cd);
            double hw = (north ? half_width_max(&c, a1, a2, lo_out, up_out)
                               : half_width_max(&c, -a2, -a1, up_out, lo_out)) + SS_MARGIN_DEG;
            /* inside the shrunk cap over the whole band: the smaller end value
             * (the half-width has no interior minimum) */
            double hw_in = 0.0;
            if (90.0 * ylo >= alo && 90.0 * yhi <= ahi) hw_in = fmin(lo_in, up_in) - SS_MARGIN_DEG;
            up = a1;
            up_out = lo_out;
            up_in = lo_in;
            double s1 = (a1 / 90.0 - ylo) / (yhi - ylo), s2 = (a2 / 90.0 - ylo) / (yhi - ylo);
            for (int o = 0; o < 4; o++) {
                double xa, xb;
                if (!quadrant_window(ra0, hw, o, &xa, &xb)) continue;
                double ea = xa - 1e-12, eb = xb + 1e-12;
                int64_t q1 = pos_in_band(j, ea, s1), q2 = pos_in_band(j, ea, s2);
                int64_t r1 = pos_in_band(j, eb, s1), r2 = pos_in_band(j, eb, s2);
                ss_run r = {north ? o : o + 4, j, q1 < q2 ? q1 : q2, r1 > r2 ? r1 : r2,
                            90.0 * o + 90.0 * xa - 1e-10, 90.0 * o + 90.0 * xb + 1e-10, 1.0, 0.0};
                if (!inner_window(ra0, hw_in, o, &r.in_lo, &r.in_hi)) {
                    r.in_lo = 1.0;
                    r.in_hi = 0.0;
                }
                if (visit(ctx, &r)) return SS_OK;
            }
        }
    }
    return SS_OK;
}

typedef struct {
    int level;
    int64_t *cells, capacity, count;
} cells_ctx;

static int collect_cells(void *vctx, const ss_run *r)
{
    cells_ctx *x = (cells_ctx *)vctx;
    int64_t base = (int64_t)r->octant * ss_cells_per_octant(x->level) + r->band * r->band;
    for (int64_t p = r->p1; p <= r->p2; p++) {
        if (x->count < x->capacity) x->cells[x->count] = base + p;
        x->count++;
    }
    return 0;
}

int ss_mesh_cap_cells(int level, double ra_deg, double dec_deg, double radius_deg, int64_t *cells,
                      int64_t capacity, int64_t *count)
{
    if (!count || (!cells && capacity > 0)) return SS_ENULL;
    *count = 0;
    cells_ctx x = {level, cells, capacity < 0 ? 0 : capacity, 0};
    int st = ss_cap_runs(level, ra_deg, dec_deg, radius_deg, collect_cells, &x);
    if (st) return st;
    *count = x.count;
    if (x.count > x.capacity) return SS_ETRUNC;
    /* runs come hemisphere by hemisphere, band by band: put ids in order */
    ss_sort_i64(cells, x.count);
    return SS_OK;
}
