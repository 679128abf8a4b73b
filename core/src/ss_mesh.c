/*
 * The octahedral lat/lon mesh (Huang et al. 2018).
 *
 * Geometry, in one octant with x = (RA - RA0)/90 and y = |Dec|/90: level 1
 * is the octant, whose top edge y = 1 is the pole. Splitting the pole cell
 * [0,1] x [y0,1] gives a pole cell above ym = (y0+1)/2 and, below it, two
 * corner triangles A (x0,y0)-(xm,y0)-(x0,ym), B (xm,y0)-(x1,y0)-(x1,ym) and
 * an inverted centre triangle C (x0,ym)-(x1,ym)-(xm,y0); other triangles
 * split at their edge midpoints in the (x, y) plane. So the lower half of a
 * pole cell is A, C and B, each a regular triangular grid, and its upper
 * half is again a pole cell: a point with 1 - y in [2^-(q+1), 2^-q) lies in
 * the lower half after q halvings. That makes locate O(1): one frexp for q,
 * then barycentric floors in A, B or C.
 */
#include <math.h>
#include <string.h>

#include "ss_mesh_internal.h"
#include "starsieve.h"

int64_t ss_mesh_n_cells(int level)
{
    if (level < 1 || level > SS_MAX_LEVEL) return 0;
    return 8 * ss_cells_per_octant(level);
}

/* Triangle corners of A, B, C (upper half scaled into [0, 1/2]). */
static const double TRI[3][3][2] = {
    {{0.0, 0.0}, {0.5, 0.0}, {0.0, 0.5}}, /* A */
    {{0.0, 0.5}, {1.0, 0.5}, {0.5, 0.0}}, /* C (apex down) */
    {{0.5, 0.0}, {1.0, 0.0}, {1.0, 0.5}}, /* B */
};

static int64_t clamp64(int64_t v, int64_t lo, int64_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* q = halvings of the pole cell above a point at w = 1 - y in (0, 1]: the
 * point is in the lower half of pole cell q when w is in (2^-(q+1), 2^-q].
 * Read off the IEEE exponent: w = 1.f * 2^E gives q = -E - 1, or -E when
 * f = 0 (w a power of two). */
static inline int halvings(double w)
{
    uint64_t bits;
    memcpy(&bits, &w, sizeof bits);
    int e = (int)((bits >> 52) & 0x7ff) - 1023;
    return (bits & 0xfffffffffffffULL) ? -e - 1 : -e;
}

void ss_locate_xy(int level, double x, double y, int64_t *band, int64_t *pos)
{
    double w = 1.0 - y, yp, l0, l1, lam1, lam2;
    int q, region;
    int64_t N, kv, k, jb, fa, row_cells_a, inv;

    *band = 0;
    *pos = 0;
    if (level == 1 || w <= 0.0) return;
    if (w < 1e-300) return; /* subnormal: far inside the smallest pole cell */
    q = halvings(w);
    if (q >= level - 1) return; /* inside the smallest pole cell */
    yp = 1.0 - w * (double)((int64_t)1 << q); /* y in the halved pole cell, [0, 1/2) */
    if (yp < 0.0) yp = 0.0;
    N = (int64_t)1 << (level - q - 2); /* rows of A, B, C */
    kv = clamp64((int64_t)(2.0 * yp * (double)N), 0, N - 1); /* truncation: floor once clamped at 0 */
    if (x < 0.0) x = 0.0;
    if (x > 1.0) x = 1.0;
    if (x + yp < 0.5) region = 0;
    else if (x - yp > 0.5) region = 2;
    else region = 1;
    /* barycentric coordinates (lambda0, lambda1, lambda2) in the region */
    if (region == 0) {
        lam1 = 2.0 * x;
        lam2 = 2.0 * yp;
    } else if (region == 2) {
        lam2 = 2.0 * yp;
        lam1 = 2.0 * x - 1.0 - lam2;
    } else {
        lam2 = 1.0 - 2.0 * yp;
        lam1 = x - 0.5 * lam2;
    }
    l1 = lam1 * (double)N;
    l0 = (double)N - l1 - lam2 * (double)N;
    k = (region == 1) ? N - 1 - kv : kv; /* lattice row of the band */
    jb = clamp64((int64_t)l1, 0, N - 1 - k);
    fa = ss_ifloor(l0);
    inv = (jb <= N - 2 - k) & (fa + jb <= N - 2 - k);
    row_cells_a = 2 * (N - kv) - 1;
    *band = 2 * N - 1 - kv;
    *pos = 2 * jb + inv;
    if (region == 1) *pos += row_cells_a;
    else if (region == 2) *pos += row_cells_a + 2 * kv + 1;
}

void ss_cell_shape(int level, int64_t band, int64_t pos, ss_shape *s)
{
    int64_t n = (int64_t)1 << (level - 1);
    if (band == 0) {
        s->ylo = 1.0 - 1.0 / (double)n;
        s->yhi = 1.0;
        s->xb[0] = s->xt[0] = 0.0;
        s->xb[1] = s->xt[1] = 1.0;
        return;
    }
    int lg = 0;
    while (((int64_t)2 << lg) <= band) lg++;
    int64_t N = (int64_t)1 << lg; /* highest power of 2 <= band */
    int q = level - 2 - lg;
    int64_t kv = 2 * N - 1 - band;
    int64_t na = 2 * (N - kv) - 1, nc = 2 * kv + 1;
    int region = pos < na ? 0 : (pos < na + nc ? 1 : 2);
    int64_t p = region == 0 ? pos : (region == 1 ? pos - na : pos - na - nc);
    int64_t k = region == 1 ? N - 1 - kv : kv;
    int64_t jb = p / 2, inv = p % 2;
    int64_t lat[3][3];
    if (!inv) {
        int64_t i = N - 1 - k - jb;
        int64_t v[3][3] = {{i + 1, jb, k}, {i, jb + 1, k}, {i, jb, k + 1}};
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) lat[a][b] = v[a][b];
    } else {
        int64_t i = N - 2 - k - jb;
        int64_t v[3][3] = {{i + 1, jb + 1, k}, {i + 1, jb, k + 1}, {i, jb + 1, k + 1}};
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) lat[a][b] = v[a][b];
    }
    double scale = ldexp(1.0, -q), vx[3], vy[3];
    for (int a = 0; a < 3; a++) {
        double l0 = (double)lat[a][0] / (double)N, l1 = (double)lat[a][1] / (double)N,
               l2 = (double)lat[a][2] / (double)N;
        vx[a] = l0 * TRI[region][0][0] + l1 * TRI[region][1][0] + l2 * TRI[region][2][0];
        double yp = l0 * TRI[region][0][1] + l1 * TRI[region][1][1] + l2 * TRI[region][2][1];
        vy[a] = 1.0 - (1.0 - yp) * scale;
    }
    s->ylo = 1.0 - (1.0 - (double)kv / (2.0 * (double)N)) * scale;
    s->yhi = 1.0 - (1.0 - (double)(kv + 1) / (2.0 * (double)N)) * scale;
    /* two corners on one line, one (the apex) on the other */
    double mid = 0.5 * (s->ylo + s->yhi), lo[3], hi[3];
    int nlo = 0, nhi = 0;
    for (int a = 0; a < 3; a++) {
        if (vy[a] < mid) lo[nlo++] = vx[a];
        else hi[nhi++] = vx[a];
    }
    if (nlo == 2) {
        s->xb[0] = fmin(lo[0], lo[1]);
        s->xb[1] = fmax(lo[0], lo[1]);
        s->xt[0] = s->xt[1] = hi[0];
    } else {
        s->xt[0] = fmin(hi[0], hi[1]);
        s->xt[1] = fmax(hi[0], hi[1]);
        s->xb[0] = s->xb[1] = lo[0];
    }
}

int ss_split_cell(int level, int64_t cell, int *octant, int64_t *band, int64_t *pos)
{
    if (level < 1 || level > SS_MAX_LEVEL) return SS_ELEVEL;
    if (cell < 0 || cell >= ss_mesh_n_cells(level)) return SS_ECELL;
    int64_t per = ss_cells_per_octant(level), local = cell % per;
    int64_t j = (int64_t)sqrt((double)local);
    while (j * j > local) j--;
    while ((j + 1) * (j + 1) <= local) j++;
    *octant = (int)(cell / per);
    *band = j;
    *pos = local - j * j;
    return SS_OK;
}

/* Octant, band and shape of a cell; status as ss_split_cell. */
static int shape_of(int level, int64_t cell, int *octant, int64_t *band, ss_shape *s)
{
    int64_t pos;
    int st = ss_split_cell(level, cell, octant, band, &pos);
    if (!st) ss_cell_shape(level, *band, pos, s);
    return st;
}

/* RA into [0, 360); the common case needs no fmod */
static inline double wrap_ra(double ra)
{
    if (!(ra >= 0.0 && ra < 360.0)) {
        ra = fmod(ra, 360.0);
        if (ra < 0.0) ra += 360.0;
        if (ra >= 360.0) ra = 0.0;
    }
    return ra;
}

static inline int64_t locate_valid(int level, double ra_deg, double dec_deg)
{
    double ra = wrap_ra(ra_deg);
    double t = ra * (1.0 / 90.0);
    int quad = (int)t;
    if (quad > 3) quad = 3;
    double x = (ra - 90.0 * quad) * (1.0 / 90.0), y = fabs(dec_deg) * (1.0 / 90.0);
    int64_t band, pos;
    ss_locate_xy(level, x, y, &band, &pos);
    int octant = quad + (dec_deg < 0.0 ? 4 : 0);
    return (int64_t)octant * ss_cells_per_octant(level) + band * band + pos;
}

int ss_mesh_locate(int level, double ra_deg, double dec_deg, int64_t *cell)
{
    if (!cell) return SS_ENULL;
    *cell = 0;
    if (level < 1 || level > SS_MAX_LEVEL) return SS_ELEVEL;
    if (!ss_position_ok(ra_deg, dec_deg)) return SS_EDOMAIN;
    *cell = locate_valid(level, ra_deg, dec_deg);
    return SS_OK;
}

/* The batch kernel: locate_valid's arithmetic with every branch made a
 * select, so that a compiler can run it on vector lanes. The same operations
 * on the same values, so the same cells bit for bit (the C tests compare it
 * with locate_valid on band, quadrant and pole edges). RA must be in
 * [0, 360) and Dec in [-90, 90]; quantities are kept as doubles (exact
 * integers below 2^31 here) and the selects as bit masks, since a C
 * conditional lets the compiler move work into branches it then cannot
 * vectorize. */
static inline uint64_t bits_of(double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}
static inline double of_bits(uint64_t u)
{
    double v;
    memcpy(&v, &u, sizeof v);
    return v;
}
static inline uint64_t mask_of(int c) { return (uint64_t)0 - (uint64_t)c; }
static inline double pick(uint64_t m, double a, double b) { return of_bits((bits_of(a) & m) | (bits_of(b) & ~m)); }

static inline int64_t locate_lane(int level, double P, double ra, double dec)
{
    double qd = (double)(int32_t)(ra * (1.0 / 90.0));
    qd = pick(mask_of(qd > 3.0), 3.0, qd);
    double x = (ra - 90.0 * qd) * (1.0 / 90.0), w = 1.0 - fabs(dec) * (1.0 / 90.0);
    x = pick(mask_of(x < 0.0), 0.0, x);
    x = pick(mask_of(x > 1.0), 1.0, x);
    /* halvings(w), unsigned: a negative q wraps to a huge value */
    uint64_t b = bits_of(w);
    uint64_t q = (uint64_t)1023 - (b >> 52) - ((b & 0xfffffffffffffULL) != 0);
    uint64_t pole = mask_of((q >= (uint64_t)(level - 1)) | (q > 2046) | (w < 1e-300));
    q &= ~pole;
    double scale = of_bits((1023 + q) << 52); /* 2^q */
    double N = P / scale;                      /* rows of A, B, C: a power of two */
    double yp = 1.0 - w * scale;
    yp = pick(mask_of(yp < 0.0), 0.0, yp);
    double nm1 = N - 1.0, kv = (double)(int32_t)(2.0 * yp * N);
    kv = pick(mask_of(kv > nm1), nm1, kv);
    uint64_t r0 = mask_of(x + yp < 0.5), r2 = ~r0 & mask_of(x - yp > 0.5), r1 = ~r0 & ~r2;
    double lam2c = 1.0 - 2.0 * yp, lam2 = pick(r1, lam2c, 2.0 * yp);
    double lam1 = pick(r0, 2.0 * x, pick(r2, 2.0 * x - 1.0 - lam2, x - 0.5 * lam2c));
    double l1 = lam1 * N, l0 = N - l1 - lam2 * N;
    double jmax = nm1 - pick(r1, nm1 - kv, kv), jb = (double)(int32_t)l1;
    jb = pick(mask_of(jb > jmax), jmax, jb);
    jb = pick(mask_of(jb < 0.0), 0.0, jb);
    double fa = (double)(int32_t)l0;
    fa = pick(mask_of(l0 < fa), fa - 1.0, fa);
    double lim = jmax - 1.0;
    double inv = pick(mask_of(jb <= lim) & mask_of(fa + jb <= lim), 1.0, 0.0);
    double rca = 2.0 * (N - kv) - 1.0, band = 2.0 * N - 1.0 - kv;
    double off = pick(r1, rca, pick(r2, rca + 2.0 * kv + 1.0, 0.0));
    double local = pick(pole, 0.0, band * band + 2.0 * jb + inv + off); /* < 2^31 */
    uint64_t octant = (uint64_t)(uint32_t)((int32_t)qd + (dec < 0.0 ? 4 : 0));
    return (int64_t)((octant << (2 * (level - 1))) + (uint64_t)(uint32_t)(int32_t)local);
}

#define LANE_BLOCK 256
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
/* Hosts with AVX2 run the kernel four lanes at a time (3x the scalar
 * locate); elsewhere, and in flight builds, the batch is scalar. */
#define SS_LANES 1
#ifdef __clang__
#define LANES_TARGET __attribute__((target("avx2")))
#else /* GCC vectorizes loops from -O3 only, unless told */
#define LANES_TARGET __attribute__((target("avx2"), optimize("tree-loop-vectorize")))
#endif
LANES_TARGET static void locate_lanes(int level, int n, const double *ra, const double *dec, int64_t *cells)
{
    double P = (double)((int64_t)1 << (level >= 2 ? level - 2 : 0));
    for (int i = 0; i < n; i++) cells[i] = locate_lane(level, P, ra[i], dec[i]);
}
/* a read of the CPU model the runtime filled at start: no state of ours, so safe from any thread */
static int have_lanes(void) { return __builtin_cpu_supports("avx2") != 0; }
#endif

int ss_mesh_locate_batch(int level, int64_t n, const double *ra_deg, const double *dec_deg, int64_t *cells,
                         int64_t *done)
{
    if (!done) return SS_ENULL;
    *done = 0;
    if (n > 0 && (!ra_deg || !dec_deg || !cells)) return SS_ENULL;
    if (level < 1 || level > SS_MAX_LEVEL) return SS_ELEVEL;
#ifdef SS_LANES
    if (have_lanes()) {
        double ra[LANE_BLOCK];
        for (int64_t i0 = 0; i0 < n; i0 += LANE_BLOCK) {
            int m = (int)(n - i0 < LANE_BLOCK ? n - i0 : LANE_BLOCK), bad = m;
            for (int i = 0; i < m; i++) {
                double a = ra_deg[i0 + i], d = dec_deg[i0 + i];
                if (!ss_position_ok(a, d)) {
                    bad = i;
                    break;
                }
                ra[i] = wrap_ra(a);
            }
            locate_lanes(level, bad, ra, dec_deg + i0, cells + i0);
            if (bad < m) {
                *done = i0 + bad;
                return SS_EDOMAIN;
            }
        }
        *done = n;
        return SS_OK;
    }
#endif
    for (int64_t i = 0; i < n; i++) {
        double ra = ra_deg[i], dec = dec_deg[i];
        if (!ss_position_ok(ra, dec)) {
            *done = i;
            return SS_EDOMAIN;
        }
        cells[i] = locate_valid(level, ra, dec);
    }
    *done = n;
    return SS_OK;
}

int ss_mesh_locate_vec(int level, const double xyz[3], int64_t *cell)
{
    if (!cell || !xyz) return SS_ENULL;
    *cell = 0;
    if (level < 1 || level > SS_MAX_LEVEL) return SS_ELEVEL;
    double rxy = hypot(xyz[0], xyz[1]);
    if (!isfinite(rxy) || !isfinite(xyz[2]) || (rxy == 0.0 && xyz[2] == 0.0)) return SS_EDOMAIN;
    double ra = atan2(xyz[1], xyz[0]) * SS_RAD2DEG, dec = atan2(xyz[2], rxy) * SS_RAD2DEG;
    *cell = locate_valid(level, ra, dec);
    return SS_OK;
}

int ss_mesh_code(int level, int64_t cell, int *octant, int *lat_code, int *lon_code)
{
    if (!octant || !lat_code || !lon_code) return SS_ENULL;
    *octant = *lat_code = *lon_code = 0;
    int64_t band, pos;
    int st = ss_split_cell(level, cell, octant, &band, &pos);
    if (st) return st;
    *lat_code = (int)(((int64_t)1 << (level - 1)) - band);
    *lon_code = (int)(pos + 1);
    return SS_OK;
}

int ss_mesh_from_code(int level, int octant, int lat_code, int lon_code, int64_t *cell)
{
    if (!cell) return SS_ENULL;
    *cell = 0;
    if (level < 1 || level > SS_MAX_LEVEL) return SS_ELEVEL;
    int64_t n = (int64_t)1 << (level - 1);
    if (octant < 0 || octant > 7 || lat_code < 1 || lat_code > n) return SS_ECELL;
    int64_t band = n - lat_code;
    if (lon_code < 1 || lon_code > 2 * band + 1) return SS_ECELL;
    *cell = (int64_t)octant * ss_cells_per_octant(level) + band * band + (lon_code - 1);
    return SS_OK;
}

int ss_mesh_vertices(int level, int64_t cell, double ra_deg[3], double dec_deg[3])
{
    if (!ra_deg || !dec_deg) return SS_ENULL;
    int octant;
    int64_t band;
    ss_shape s;
    int st = shape_of(level, cell, &octant, &band, &s);
    if (st) {
        for (int a = 0; a < 3; a++) ra_deg[a] = dec_deg[a] = 0.0;
        return st;
    }
    double ra0 = 90.0 * (octant % 4), sign = octant < 4 ? 1.0 : -1.0;
    if (band == 0) {
        ra_deg[0] = ra0;
        dec_deg[0] = sign * 90.0;
        ra_deg[1] = ra0;
        ra_deg[2] = ra0 + 90.0;
        dec_deg[1] = dec_deg[2] = sign * 90.0 * s.ylo;
    } else if (s.xb[0] != s.xb[1]) { /* base at the bottom (equator side) */
        ra_deg[0] = ra0 + 90.0 * s.xb[0];
        ra_deg[1] = ra0 + 90.0 * s.xb[1];
        ra_deg[2] = ra0 + 90.0 * s.xt[0];
        dec_deg[0] = dec_deg[1] = sign * 90.0 * s.ylo;
        dec_deg[2] = sign * 90.0 * s.yhi;
    } else {
        ra_deg[0] = ra0 + 90.0 * s.xt[0];
        ra_deg[1] = ra0 + 90.0 * s.xt[1];
        ra_deg[2] = ra0 + 90.0 * s.xb[0];
        dec_deg[0] = dec_deg[1] = sign * 90.0 * s.yhi;
        dec_deg[2] = sign * 90.0 * s.ylo;
    }
    return SS_OK;
}

int ss_mesh_bounds(int level, int64_t cell, double *ra_min, double *ra_max, double *dec_min, double *dec_max)
{
    if (!ra_min || !ra_max || !dec_min || !dec_max) return SS_ENULL;
    *ra_min = *ra_max = *dec_min = *dec_max = 0.0;
    int octant;
    int64_t band;
    ss_shape s;
    int st = shape_of(level, cell, &octant, &band, &s);
    if (st) return st;
    double ra0 = 90.0 * (octant % 4);
    *ra_min = ra0 + 90.0 * fmin(s.xb[0], s.xt[0]);
    *ra_max = ra0 + 90.0 * fmax(s.xb[1], s.xt[1]);
    if (octant < 4) {
        *dec_min = 90.0 * s.ylo;
        *dec_max = 90.0 * s.yhi;
    } else {
        *dec_min = -90.0 * s.yhi;
        *dec_max = -90.0 * s.ylo;
    }
    return SS_OK;
}

/* integral of (a + b d) cos d over [d0, d1], d in radians */
static double width_integral(double a, double b, double d0, double d1)
{
    double f1 = a * sin(d1) + b * (cos(d1) + d1 * sin(d1));
    double f0 = a * sin(d0) + b * (cos(d0) + d0 * sin(d0));
    return f1 - f0;
}

int ss_mesh_area(int level, int64_t cell, double *area_sr)
{
    if (!area_sr) return SS_ENULL;
    *area_sr = 0.0;
    int octant;
    int64_t band;
    ss_shape s;
    int st = shape_of(level, cell, &octant, &band, &s);
    if (st) return st;
    /* width in RA (rad) is linear in Dec across the band; the area is
     * symmetric between hemispheres */
    double d0 = 0.5 * SS_PI * s.ylo, d1 = 0.5 * SS_PI * s.yhi;
    double w0 = 0.5 * SS_PI * (s.xb[1] - s.xb[0]), w1 = 0.5 * SS_PI * (s.xt[1] - s.xt[0]);
    double b = (w1 - w0) / (d1 - d0), a = w0 - b * d0;
    *area_sr = width_integral(a, b, d0, d1);
    return SS_OK;
}
