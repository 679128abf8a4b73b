/*
 * The fewest stars of a shrunk field over every roll at a fixed boresight
 * (the certificate's step 3, docs/certificate.md).
 *
 * In the tangent frame of the boresight g a star has w = p . g, its distance
 * rho from the axis and its position angle phi. At roll psi, with
 * theta = phi - psi, it lies in the field shrunk by the margin c iff
 * |cos theta| <= C_a = (w sin a - c) / (rho cos a) and
 * |sin theta| <= C_b = (w sin b - c) / (rho cos b). So each star is inside at
 * every roll, at none, or on one or two intervals of roll (mod pi; mod pi/2
 * for a square field, whose second interval is its first turned by 90 deg).
 * The count as a function of roll is a sum of those intervals' indicators:
 * a sweep of their ends, sorted, finds its minimum. Intervals are taken as
 * open (an end is passed before a start at the same roll), so the minimum
 * is never above the true count at the roll returned.
 */
#include <math.h>

#include "ss_mesh_internal.h"
#include "starsieve.h"

#define SS_PI (3.14159265358979323846)

/* Whether event a sorts before b: by roll, then ends (and the probe) before starts, then the order made. */
static int event_less(const ss_roll_event *a, const ss_roll_event *b)
{
    return a->pos < b->pos || (a->pos == b->pos && a->order < b->order);
}

static void sift_events(ss_roll_event *e, int64_t start, int64_t end)
{
    int64_t root = start;
    while (2 * root + 1 < end) {
        int64_t child = 2 * root + 1;
        if (child + 1 < end && event_less(e + child, e + child + 1)) child++;
        if (!event_less(e + root, e + child)) return;
        ss_roll_event t = e[root];
        e[root] = e[child];
        e[child] = t;
        root = child;
    }
}

/* Heapsort: in place, no allocation; every key is distinct (order), so the result is unique. */
static void sort_events(ss_roll_event *e, int64_t n)
{
    for (int64_t s = n / 2 - 1; s >= 0; s--) sift_events(e, s, n);
    for (int64_t end = n - 1; end > 0; end--) {
        ss_roll_event t = e[0];
        e[0] = e[end];
        e[end] = t;
        sift_events(e, 0, end);
    }
}

/* x mod period (> 0), in [0, period] (period itself only when x lies a rounding below a multiple of
 * it; such a start is entered turned back to 0 as well, as any start past the period is). */
static double mod_period(double x, double period)
{
    double m = fmod(x, period);
    return m < 0.0 ? m + period : m;
}

typedef struct {
    double sa, ca, sb, cb, period;
    int square;
} field_t;

/* A star's theta ranges inside the shrunk field, [lo[j], hi[j]]: returns -1 when it is inside at
 * every roll, else how many (0, 1 or 2). */
static int star_pieces(const field_t *f, double w, double radial, double margin, double lo[2], double hi[2])
{
    if (!(w * f->sa > margin && w * f->sb > margin)) return 0;
    double c_a = radial > 0.0 ? (w * f->sa - margin) / (radial * f->ca) : (double)INFINITY;
    double c_b = radial > 0.0 ? (w * f->sb - margin) / (radial * f->cb) : (double)INFINITY;
    int ok_a = c_a >= 1.0, ok_b = c_b >= 1.0;
    if (ok_a && ok_b) return -1;
    if (!(c_a >= 0.0 && c_b >= 0.0)) return 0;
    double t1 = ok_a ? 0.0 : acos(c_a > 1.0 ? 1.0 : c_a);
    double t2 = ok_b ? SS_PI / 2.0 : asin(c_b > 1.0 ? 1.0 : c_b);
    if (!(t1 < t2)) return 0;
    if (ok_b) { /* |sin theta| always within: theta in [t1, pi - t1] */
        lo[0] = t1;
        hi[0] = SS_PI - t1;
        return 1;
    }
    if (ok_a) { /* |cos theta| always within: theta in [pi - t2, pi + t2] */
        lo[0] = SS_PI - t2;
        hi[0] = SS_PI + t2;
        return 1;
    }
    lo[0] = t1;
    hi[0] = t2;
    lo[1] = SS_PI - t2;
    hi[1] = SS_PI - t1;
    return f->square ? 1 : 2;
}

/* The boresight's east and north (the tangent frame of g; east (0, 1, 0) at a pole). */
static void tangent_frame(const double g[3], double east[3], double north[3])
{
    east[0] = -g[1];
    east[1] = g[0];
    east[2] = 0.0;
    double norm = sqrt(east[0] * east[0] + east[1] * east[1]);
    if (norm < 1e-12) {
        east[0] = 0.0;
        east[1] = 1.0;
    } else {
        east[0] /= norm;
        east[1] /= norm;
    }
    north[0] = g[1] * east[2] - g[2] * east[1];
    north[1] = g[2] * east[0] - g[0] * east[2];
    north[2] = g[0] * east[1] - g[1] * east[0];
}

/* Event n: roll pos, the count's step, and its place in the sort (ends and the probe, kind 0, before
 * starts at the same roll; then the order made, so that every key is distinct). */
static void add_event(ss_roll_event *e, int64_t *n, double pos, int delta, int kind)
{
    e[*n].pos = pos;
    e[*n].order = (int64_t)kind << 40 | *n;
    e[*n].delta = delta;
    (*n)++;
}

static int64_t sweep(ss_roll_event *e, int64_t n, double period, double *at_pos);

/* One boresight: each interval of each star gives a start and an end, and both again turned back by
 * one period when it runs past the period (so that every roll in [0, period) is covered once; the
 * pieces overhang both ends, so the cut makes no false dip); a probe at roll 0; then the sweep. */
static int one_boresight(const field_t *f, const double g[3], double margin, const int64_t *stars, int64_t k,
                         const double *xyz, ss_roll_event *e, int64_t cap, int64_t *fewest, double *roll)
{
    double east[3], north[3];
    tangent_frame(g, east, north);
    int64_t always = 0, n = 0;
    for (int64_t i = 0; i < k; i++) {
        const double *p = xyz + 3 * stars[i];
        double w = p[0] * g[0] + p[1] * g[1] + p[2] * g[2];
        double x = p[0] * east[0] + p[1] * east[1] + p[2] * east[2];
        double y = p[0] * north[0] + p[1] * north[1] + p[2] * north[2];
        double lo[2], hi[2];
        int pieces = star_pieces(f, w, hypot(x, y), margin, lo, hi);
        if (pieces < 0) {
            always++;
            continue;
        }
        double phi = atan2(y, x);
        for (int j = 0; j < pieces; j++) {
            if (n + 4 > cap - 1) return SS_ETRUNC; /* the probe's place kept */
            /* psi = phi - theta: theta in [lo, hi] is psi in [phi - hi, phi - lo] */
            double s = mod_period(phi - hi[j], f->period), len = ss_fmin(hi[j] - lo[j], f->period);
            double end = s + len;
            add_event(e, &n, s, 1, 1);
            add_event(e, &n, end, -1, 0);
            if (end > f->period) {
                add_event(e, &n, s - f->period, 1, 1);
                add_event(e, &n, end - f->period, -1, 0);
            }
        }
    }
    if (n + 1 > cap) return SS_ETRUNC;
    double psi;
    *fewest = always + sweep(e, n, f->period, &psi);
    /* the sweep's angle psi turns u from east towards north; the camera's roll (docs/conventions.md) turns v
     * from north through east, the other way: roll = -psi, modulo the field's period */
    *roll = psi > 0.0 ? f->period - psi : 0.0;
    return SS_OK;
}

/* The sweep of events e[0 .. n-1] (a probe at 0 added; n + 1 <= the buffer): the least count over the ends
 * and the probe inside [0, period), and *at a position holding it, midway from the first event holding the
 * minimum to the next. */
static int64_t sweep(ss_roll_event *e, int64_t n, double period, double *at_pos)
{
    add_event(e, &n, 0.0, 0, 0);
    sort_events(e, n);
    int64_t run = 0, best = INT64_MAX, at = 0;
    for (int64_t i = 0; i < n; i++) {
        run += e[i].delta;
        if ((e[i].order >> 40) == 0 && e[i].pos >= 0.0 && e[i].pos < period && run < best) {
            best = run;
            at = i;
        }
    }
    double next = at + 1 < n ? ss_fmin(e[at + 1].pos, period) : period;
    *at_pos = 0.5 * (e[at].pos + next);
    return best;
}

/* ---- a convex polygon about the boresight ---- */

#define TWO_PI (2.0 * SS_PI)
#define MAX_PIECES (SS_ROLL_MAX_EDGES + 2)

/* The rolls (in [s0, s0 + 2 pi), pieces lo[k] .. hi[k]) at which a star at position angle phi (from east
 * through north), distance radial from the axis and w along it lies inside every edge, margin c inside: the
 * camera's polar angle of it at roll r is phi + r (docs/conventions.md), so edge i (inward unit normal
 * (a, b, c_i), s = |(a, b)| at angle alpha) holds it where s radial cos(phi + r - alpha) >= c - c_i w: an arc
 * of half-width acos of that over s radial. Returns -1 when it is inside at every roll, else the pieces
 * (0 when never). */
static int polygon_pieces(int n_edges, const double *nrm, double w, double radial, double phi, double c,
                          double lo[MAX_PIECES], double hi[MAX_PIECES])
{
    int np = -1; /* -1: no edge constrains it yet */
    double s0 = 0.0;
    for (int i = 0; i < n_edges; i++) {
        const double *q = nrm + 3 * i;
        double s = hypot(q[0], q[1]), need = c - q[2] * w;
        if (!(s * radial > 0.0)) { /* on the axis, or an edge facing the axis: in or out at every roll */
            if (!(need <= 0.0)) return 0;
            continue;
        }
        double t = need / (s * radial);
        if (t <= -1.0) continue; /* inside this edge at every roll */
        if (!(t <= 1.0)) return 0;
        double beta = acos(t), start = atan2(q[1], q[0]) - phi - beta, len = 2.0 * beta;
        if (np < 0) {
            s0 = mod_period(start, TWO_PI);
            lo[0] = s0, hi[0] = s0 + len, np = 1;
            continue;
        }
        /* the arc in the window [s0, s0 + 2 pi): one interval, or two where it runs past its end */
        double a0 = s0 + mod_period(start - s0, TWO_PI), arc_lo[2] = {a0, s0}, arc_hi[2] = {a0 + len, a0 + len - TWO_PI};
        int arcs = a0 + len > s0 + TWO_PI ? 2 : 1;
        if (arcs == 1) arc_hi[0] = a0 + len;
        else arc_hi[0] = s0 + TWO_PI;
        double nl[MAX_PIECES], nh[MAX_PIECES];
        int nn = 0;
        for (int k = 0; k < np; k++)
            for (int j = 0; j < arcs; j++) {
                double l = lo[k] > arc_lo[j] ? lo[k] : arc_lo[j], h = hi[k] < arc_hi[j] ? hi[k] : arc_hi[j];
                if (l < h) {
                    if (nn == MAX_PIECES) return -2; /* more pieces than a convex polygon makes */
                    nl[nn] = l, nh[nn] = h, nn++;
                }
            }
        for (int k = 0; k < nn; k++) lo[k] = nl[k], hi[k] = nh[k];
        np = nn;
        if (!np) return 0;
    }
    return np;
}

/* One boresight of the polygon field: as one_boresight, the pieces over a whole turn. */
static int one_boresight_polygon(int n_edges, const double *nrm, const double g[3], double margin, const int64_t *stars,
                                 int64_t k, const double *xyz, ss_roll_event *e, int64_t cap, int64_t *fewest,
                                 double *roll)
{
    double east[3], north[3];
    tangent_frame(g, east, north);
    int64_t always = 0, n = 0;
    for (int64_t i = 0; i < k; i++) {
        const double *p = xyz + 3 * stars[i];
        double w = p[0] * g[0] + p[1] * g[1] + p[2] * g[2];
        double x = p[0] * east[0] + p[1] * east[1] + p[2] * east[2];
        double y = p[0] * north[0] + p[1] * north[1] + p[2] * north[2];
        double lo[MAX_PIECES], hi[MAX_PIECES];
        int pieces = polygon_pieces(n_edges, nrm, w, hypot(x, y), atan2(y, x), margin, lo, hi);
        if (pieces == -1) {
            always++;
            continue;
        }
        if (pieces < -1) return SS_EDOMAIN; /* not a convex polygon's field */
        for (int j = 0; j < pieces; j++) {
            if (n + 4 > cap - 1) return SS_ETRUNC; /* the probe's place kept */
            double st = mod_period(lo[j], TWO_PI), len = ss_fmin(hi[j] - lo[j], TWO_PI), end = st + len;
            add_event(e, &n, st, 1, 1);
            add_event(e, &n, end, -1, 0);
            if (end > TWO_PI) {
                add_event(e, &n, st - TWO_PI, 1, 1);
                add_event(e, &n, end - TWO_PI, -1, 0);
            }
        }
    }
    if (n + 1 > cap) return SS_ETRUNC;
    double at;
    *fewest = always + sweep(e, n, TWO_PI, &at);
    *roll = at < TWO_PI ? at : 0.0;
    return SS_OK;
}

int ss_fewest_over_roll_polygon(int64_t m, const double *g, const double *margin, const int64_t *offsets,
                                const int64_t *stars, int64_t n, const double *xyz, int n_edges, const double *normals,
                                ss_roll_event *work, int64_t work_size, int64_t *fewest, double *roll_rad,
                                int64_t *done)
{
    if (!done || (m > 0 && (!g || !margin || !offsets || !fewest || !roll_rad)) || (n > 0 && !xyz) || !normals)
        return SS_ENULL;
    *done = 0;
    if (m < 0 || n < 0 || n_edges < 3 || n_edges > SS_ROLL_MAX_EDGES) return SS_EDOMAIN;
    for (int i = 0; i < n_edges; i++) {
        const double *q = normals + 3 * i;
        double norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
        if (!(fabs(norm - 1.0) <= 1e-9)) return SS_EDOMAIN; /* unit normals: the margin is a chord */
    }
    if (m == 0) return SS_OK;
    if (!work || (offsets[m] > 0 && !stars)) return SS_ENULL;
    if (offsets[0] != 0) return SS_EDOMAIN;
    for (int64_t q = 0; q < m; q++) {
        int64_t a = offsets[q], b = offsets[q + 1];
        if (b < a || b > offsets[m] || !(margin[q] >= 0.0 && margin[q] < 2.0)) return SS_EDOMAIN;
        for (int64_t i = a; i < b; i++)
            if (stars[i] < 0 || stars[i] >= n) return SS_EDOMAIN;
        const double *gq = g + 3 * q;
        if (!(isfinite(gq[0]) && isfinite(gq[1]) && isfinite(gq[2]))) return SS_EDOMAIN;
        int st = one_boresight_polygon(n_edges, normals, gq, margin[q], stars + a, b - a, xyz, work, work_size,
                                       fewest + q, roll_rad + q);
        if (st) return st;
        *done = q + 1;
    }
    return SS_OK;
}

int ss_fewest_over_roll(int64_t m, const double *g, const double *margin, const int64_t *offsets,
                        const int64_t *stars, int64_t n, const double *xyz, double half_x_rad, double half_y_rad,
                        ss_roll_event *work, int64_t work_size, int64_t *fewest, double *roll_rad, int64_t *done)
{
    if (!done || (m > 0 && (!g || !margin || !offsets || !fewest || !roll_rad)) || (n > 0 && !xyz)) return SS_ENULL;
    *done = 0;
    if (m < 0 || n < 0 || !(half_x_rad > 0.0 && half_x_rad < SS_PI / 2.0) ||
        !(half_y_rad > 0.0 && half_y_rad < SS_PI / 2.0))
        return SS_EDOMAIN;
    if (m == 0) return SS_OK;
    if (!work || (offsets[m] > 0 && !stars)) return SS_ENULL;
    if (offsets[0] != 0) return SS_EDOMAIN;
    field_t f = {sin(half_x_rad), cos(half_x_rad), sin(half_y_rad), cos(half_y_rad), 0.0, half_x_rad == half_y_rad};
    f.period = f.square ? SS_PI / 2.0 : SS_PI;
    for (int64_t q = 0; q < m; q++) {
        int64_t a = offsets[q], b = offsets[q + 1];
        if (b < a || b > offsets[m] || !(margin[q] >= 0.0 && margin[q] < 2.0)) return SS_EDOMAIN; /* stars[] ends at offsets[m] */
        for (int64_t i = a; i < b; i++)
            if (stars[i] < 0 || stars[i] >= n) return SS_EDOMAIN;
        const double *gq = g + 3 * q;
        if (!(isfinite(gq[0]) && isfinite(gq[1]) && isfinite(gq[2]))) return SS_EDOMAIN;
        int st = one_boresight(&f, gq, margin[q], stars + a, b - a, xyz, work, work_size, fewest + q, roll_rad + q);
        if (st) return st;
        *done = q + 1;
    }
    return SS_OK;
}
