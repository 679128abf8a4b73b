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

/* Position, within band `band` (lg = floor(log2 band)), of the cell holding
 * local x at fraction s. */
static int64_t pos_in_band(int64_t band, int lg, double x, double s)
{
    if (band == 0) return 0;
    int64_t N = (int64_t)1 << lg, kv = 2 * N - 1 - band, na = 2 * (N - kv) - 1;
    double u = 2.0 * (double)N * (x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x));
    if (s < 0.0) s = 0.0;
    if (s > 1.0) s = 1.0;
    double v = (double)kv + s;
    if (u + v < (double)N) { /* A */
        int64_t c = ss_ifloor(u);
        if (c > N - kv - 1) c = N - kv - 1;
        return 2 * c + (u >= (double)c + 1.0 - s ? 1 : 0);
    }
    if (u - v > (double)N) { /* B, mirrored into A */
        double w = 2.0 * (double)N - u;
        int64_t c = ss_ifloor(w);
        if (c > N - kv - 1) c = N - kv - 1;
        int64_t pm = 2 * c + (w >= (double)c + 1.0 - s ? 1 : 0);
        if (pm > na - 1) pm = na - 1;
        return na + 2 * kv + 1 + (na - 1 - pm);
    }
    double w = u - (double)(N - kv); /* C */
    int64_t c = ss_ifloor((w + s) / 2.0);
    if (c < 0) c = 0;
    if (c > kv) c = kv;
    int64_t pc = 2 * c + (w >= 2.0 * (double)c + s ? 1 : 0);
    if (pc > 2 * kv) pc = 2 * kv;
    return na + pc;
}

int ss_cap_batch_init(ss_cap_batch *cb, int level, double radius_deg, int inner)
{
    if (level < 1 || level > SS_MAX_LEVEL) return SS_ELEVEL;
    if (!(radius_deg > 0.0 && radius_deg <= 90.0)) return SS_EDOMAIN;
    double step = 90.0 / (double)((int64_t)1 << (level - 1)) * SS_DEG2RAD;
    cb->level = level;
    cb->sin_step = sin(step);
    cb->cos_step = cos(step);
    cb->radius_deg = radius_deg;
    cb->r_out = radius_deg + SS_MARGIN_DEG;
    cb->cos_out = cos(cb->r_out * SS_DEG2RAD);
    cb->cos_in = cos((radius_deg - SS_MARGIN_DEG) * SS_DEG2RAD);
    cb->inner = inner;
    return SS_OK;
}

typedef struct {
    double sd0, cd0, cos_r;
    int pole_n, pole_s;
} cap_t;

/* Cap half-width in RA (deg) at a declination given by its sine and cosine. */
static double half_width(const cap_t *c, double sd, double cd)
{
    if (cd < 1e-13) return (sd > 0.0 ? c->pole_n : c->pole_s) ? 180.0 : 0.0; /* at a pole */
    if (c->cd0 < 1e-15) return 180.0; /* centred on a pole: whole circles */
    double arg = (c->cos_r - sd * c->sd0) / (cd * c->cd0);
    if (arg <= -1.0) return 180.0;
    if (arg >= 1.0) return 0.0;
    return acos(arg) * SS_RAD2DEG;
}

/* Largest half-width over a Dec interval with sines (s1, s2), s1 < s2, given
 * the values h1, h2 at the ends: the interior maximum, if any, is where
 * sin d = sin d0 / cos r (seed 000's eq. 3). */
static double half_width_max(const cap_t *c, double s1, double s2, double h1, double h2)
{
    double h = ss_fmax(h1, h2);
    if (c->cos_r > 0.0) {
        double t = c->sd0 / c->cos_r;
        if (t > s1 && t < s2) h = ss_fmax(h, half_width(c, t, sqrt(1.0 - t * t)));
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
        double a = ss_fmax(ra0 - hw + 360.0 * k, q0), b = ss_fmin(ra0 + hw + 360.0 * k, q1);
        if (a <= b) {
            double xa = (a - q0) * (1.0 / 90.0), xb = (b - q0) * (1.0 / 90.0);
            if (!any) {
                *lo = xa;
                *hi = xb;
            } else {
                *lo = ss_fmin(*lo, xa);
                *hi = ss_fmax(*hi, xb);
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
        double a = ss_fmax(ra0 - hw + 360.0 * k, q0), b = ss_fmin(ra0 + hw + 360.0 * k, q1);
        if (a < b) {
            *lo = a;
            *hi = b;
            pieces++;
        }
    }
    return pieces == 1;
}

/* One band of one hemisphere, between fractions s1 and s2 of its height. */
typedef struct {
    int64_t j;
    int lg, north;
    double s1, s2;
    ss_run_visitor visit;
    void *ctx;
} band_ctx;

/* The run of band b in quadrant o over local x in [xa, xb]; inner window
 * [ia, ib] in RA (empty if ia > ib). Returns the visitor's verdict. */
static int emit_run(const band_ctx *b, int o, double xa, double xb, double ia, double ib)
{
    double ea = xa - 1e-12, eb = xb + 1e-12;
    int64_t q1 = pos_in_band(b->j, b->lg, ea, b->s1), q2 = pos_in_band(b->j, b->lg, ea, b->s2);
    int64_t r1 = pos_in_band(b->j, b->lg, eb, b->s1), r2 = pos_in_band(b->j, b->lg, eb, b->s2);
    ss_run run = {b->north ? o : o + 4, b->j, q1 < q2 ? q1 : q2, r1 > r2 ? r1 : r2, 1, 0};
    if (ia <= ib) {
        /* the cells meeting the vertical line at either end of the inner window, from the band's
         * bottom to its top (monotone in s); the cells between lie wholly inside it */
        double la = (ia - 90.0 * o) * (1.0 / 90.0) + 1e-12, lb = (ib - 90.0 * o) * (1.0 / 90.0) - 1e-12;
        if (la < lb) {
            int64_t a1 = pos_in_band(b->j, b->lg, la, 0.0), a2 = pos_in_band(b->j, b->lg, la, 1.0);
            int64_t b1 = pos_in_band(b->j, b->lg, lb, 0.0), b2 = pos_in_band(b->j, b->lg, lb, 1.0);
            run.f1 = (a1 > a2 ? a1 : a2) + 1;
            run.f2 = (b1 < b2 ? b1 : b2) - 1;
            if (run.f1 < run.p1) run.f1 = run.p1;
            if (run.f2 > run.p2) run.f2 = run.p2;
        }
    }
    return b->visit(b->ctx, &run);
}

int ss_cap_runs(const ss_cap_batch *cb, double ra_deg, double dec_deg, double sin_dec, double cos_dec,
                ss_run_visitor visit, void *ctx)
{
    if (!ss_position_ok(ra_deg, dec_deg)) return SS_EDOMAIN;
    double ra0 = ra_deg;
    if (!(ra0 >= 0.0 && ra0 < 360.0)) {
        ra0 = fmod(ra0, 360.0);
        if (ra0 < 0.0) ra0 += 360.0;
    }
    double r = cb->r_out, rd = cb->radius_deg;
    int inner = cb->inner;
    cap_t c = {sin_dec, cos_dec, cb->cos_out, dec_deg + r >= 90.0, dec_deg - r <= -90.0};
    /* the cap shrunk by the margin, for windows that need no distance test */
    cap_t ci = {sin_dec, cos_dec, cb->cos_in, dec_deg + rd - SS_MARGIN_DEG > 90.0,
                dec_deg - rd + SS_MARGIN_DEG < -90.0};
    double dmin = dec_deg - r, dmax = dec_deg + r;
    int64_t n = (int64_t)1 << (cb->level - 1);
    double inv_n = 1.0 / (double)n; /* a power of two: products with it are exact */
    for (int north = 1; north >= 0; north--) {
        double alo, ahi; /* |Dec| range of the cap within this hemisphere */
        if (north) {
            if (dmax < 0.0) continue;
            alo = ss_fmax(dmin, 0.0);
            ahi = ss_fmin(dmax, 90.0);
        } else {
            if (dmin > 0.0) continue;
            alo = ss_fmax(-dmax, 0.0);
            ahi = ss_fmin(-dmin, 90.0);
        }
        double sgn = north ? 1.0 : -1.0;
        int64_t j1 = ss_ifloor((1.0 - ahi * (1.0 / 90.0)) * (double)n);
        int64_t j2 = ss_ifloor((1.0 - alo * (1.0 / 90.0)) * (double)n);
        if (j1 < 0) j1 = 0;
        if (j2 > n - 1) j2 = n - 1;
        /* sine and cosine of the band edge |Dec| = 90 (1 - j / n), stepped
         * down band by band with the angle-difference formulas */
        double edge = 90.0 * (1.0 - (double)j1 * inv_n);
        double se = sin(edge * SS_DEG2RAD), ce = cos(edge * SS_DEG2RAD);
        /* the band's upper |Dec| end, its sine and half-widths, carried from
         * band to band */
        double up = -1.0, up_s = 0.0, up_out = 0.0, up_in = 0.0;
        for (int64_t j = j1; j <= j2; j++) {
            double ylo = 1.0 - (double)(j + 1) * inv_n, yhi = 1.0 - (double)j * inv_n; /* exact */
            double a1 = ss_fmax(90.0 * ylo, alo), a2 = ss_fmin(90.0 * yhi, ahi); /* |Dec| interval */
            double se_hi = se, ce_hi = ce;
            double t = se * cb->cos_step - ce * cb->sin_step;
            ce = ce * cb->cos_step + se * cb->sin_step;
            se = t;
            if (a1 > a2) continue;
            if (up != a2) {
                double sd = se_hi, cd = ce_hi;
                if (a2 != 90.0 * yhi) {
                    sd = sin(a2 * SS_DEG2RAD);
                    cd = cos(a2 * SS_DEG2RAD);
                }
                up_s = sgn * sd;
                up_out = half_width(&c, up_s, cd);
                up_in = inner ? half_width(&ci, up_s, cd) : 0.0;
            }
            double lo_s = se, cd = ce;
            if (a1 != 90.0 * ylo) {
                lo_s = sin(a1 * SS_DEG2RAD);
                cd = cos(a1 * SS_DEG2RAD);
            }
            lo_s *= sgn;
            double lo_out = half_width(&c, lo_s, cd), lo_in = inner ? half_width(&ci, lo_s, cd) : 0.0;
            double hw = (north ? half_width_max(&c, lo_s, up_s, lo_out, up_out)
                               : half_width_max(&c, up_s, lo_s, up_out, lo_out)) + SS_MARGIN_DEG;
            /* inside the shrunk cap over the whole band: the smaller end value
             * (the half-width has no interior minimum) */
            double hw_in = 0.0;
            if (inner && 90.0 * ylo >= alo && 90.0 * yhi <= ahi) hw_in = ss_fmin(lo_in, up_in) - SS_MARGIN_DEG;
            up = a1;
            up_s = lo_s;
            up_out = lo_out;
            up_in = lo_in;
            double s1 = (a1 * (1.0 / 90.0) - ylo) * (double)n, s2 = (a2 * (1.0 / 90.0) - ylo) * (double)n;
            band_ctx b = {j, j > 0 ? ss_ilog2(j) : 0, north, s1, s2, visit, ctx};
            if (hw < 135.0) {
                /* the window (ra0 - hw, ra0 + hw), unwrapped, meets each
                 * quadrant in at most one piece */
                double lo = ra0 - hw, hi = ra0 + hw, ilo = ra0 - hw_in, ihi = ra0 + hw_in;
                for (int64_t qi = ss_ifloor(lo * (1.0 / 90.0)); qi <= ss_ifloor(hi * (1.0 / 90.0)); qi++) {
                    double q0 = 90.0 * (double)qi, ia = ss_fmax(ilo, q0), ib = ss_fmin(ihi, q0 + 90.0);
                    int o = (int)(((qi % 4) + 4) % 4);
                    double shift = 90.0 * o - q0, xa = (ss_fmax(lo, q0) - q0) * (1.0 / 90.0),
                           xb = (ss_fmin(hi, q0 + 90.0) - q0) * (1.0 / 90.0);
                    if (xa > xb) continue;
                    int has_in = hw_in > 0.0 && ia < ib;
                    if (emit_run(&b, o, xa, xb, has_in ? ia + shift : 1.0, has_in ? ib + shift : 0.0)) return SS_OK;
                }
                continue;
            }
            for (int o = 0; o < 4; o++) {
                double xa = 0.0, xb = 0.0, ia = 1.0, ib = 0.0;
                if (!quadrant_window(ra0, hw, o, &xa, &xb)) continue;
                if (!(hw_in > 0.0 && inner_window(ra0, hw_in, o, &ia, &ib))) {
                    ia = 1.0;
                    ib = 0.0;
                }
                if (emit_run(&b, o, xa, xb, ia, ib)) return SS_OK;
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
    ss_cap_batch cb;
    int st = ss_cap_batch_init(&cb, level, radius_deg, 0);
    if (!st) {
        double d = dec_deg * SS_DEG2RAD;
        st = ss_cap_runs(&cb, ra_deg, dec_deg, sin(d), cos(d), collect_cells, &x);
    }
    if (st) return st;
    *count = x.count;
    if (x.count > x.capacity) return SS_ETRUNC;
    /* runs come hemisphere by hemisphere, band by band: put ids in order */
    ss_sort_ids(cells, x.count, x.capacity);
    return SS_OK;
}
