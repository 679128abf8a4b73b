/*
 * Tests of the starsieve core, in the manner of ERFA's t_erfa_c.c: each
 * check prints on failure and counts; the exit status is the failure count.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ss_identify_internal.h"
#include "ss_mesh_internal.h"
#include "starsieve.h"

static int failures = 0, checks = 0;

static void viv(long long got, long long want, const char *what)
{
    checks++;
    if (got != want) {
        failures++;
        printf("FAIL %s: %lld, expected %lld\n", what, got, want);
    }
}

static void vvd(double got, double want, double tol, const char *what)
{
    checks++;
    if (!(fabs(got - want) <= tol)) {
        failures++;
        printf("FAIL %s: %.15g, expected %.15g (tol %g)\n", what, got, want, tol);
    }
}

/* splitmix64: a seeded, portable generator for the property checks */
static unsigned long long rng_state = 12345;
static double urand(void)
{
    unsigned long long z = (rng_state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return (double)(z >> 11) / 9007199254740992.0;
}
static void random_dir(double *ra, double *dec)
{
    *ra = 360.0 * urand();
    *dec = asin(2.0 * urand() - 1.0) * SS_RAD2DEG;
}
static double sep_deg(double ra1, double de1, double ra2, double de2)
{
    double a1 = ra1 * SS_DEG2RAD, d1 = de1 * SS_DEG2RAD, a2 = ra2 * SS_DEG2RAD, d2 = de2 * SS_DEG2RAD;
    double x = cos(d1) * cos(a1) * cos(d2) * cos(a2) + cos(d1) * sin(a1) * cos(d2) * sin(a2) + sin(d1) * sin(d2);
    double cx = cos(d1) * sin(a1) * sin(d2) - sin(d1) * cos(d2) * sin(a2);
    double cy = sin(d1) * cos(d2) * cos(a2) - cos(d1) * cos(a1) * sin(d2);
    double cz = cos(d1) * cos(a1) * cos(d2) * sin(a2) - cos(d1) * sin(a1) * cos(d2) * cos(a2);
    return atan2(sqrt(cx * cx + cy * cy + cz * cz), x) * SS_RAD2DEG;
}

static void t_paper_example(void)
{
    int64_t cell;
    int o, la, lo;
    double r0, r1, d0, d1;
    viv(ss_mesh_locate(3, 45.0, 35.0, &cell), SS_OK, "locate status");
    viv(ss_mesh_code(3, cell, &o, &la, &lo), SS_OK, "code status");
    viv(o, 0, "paper (45,35) octant");
    viv(la, 2, "paper (45,35) latitude code");
    viv(lo, 3, "paper (45,35) longitude code");
    ss_mesh_bounds(3, cell, &r0, &r1, &d0, &d1);
    vvd(r0, 22.5, 1e-12, "paper cell RA min");
    vvd(r1, 67.5, 1e-12, "paper cell RA max");
    vvd(d0, 22.5, 1e-12, "paper cell Dec min");
    vvd(d1, 45.0, 1e-12, "paper cell Dec max");
    /* the band Dec 22.5-45 of octant 0 at level 3: five cells (DESIGN.md) */
    const double want[5][2] = {{0, 22.5}, {0, 45}, {22.5, 67.5}, {45, 90}, {67.5, 90}};
    for (int k = 0; k < 5; k++) {
        viv(ss_mesh_from_code(3, 0, 2, k + 1, &cell), SS_OK, "from_code");
        ss_mesh_bounds(3, cell, &r0, &r1, &d0, &d1);
        vvd(r0, want[k][0], 1e-12, "band 2 RA min");
        vvd(r1, want[k][1], 1e-12, "band 2 RA max");
    }
}

static void t_counts_codes_areas(void)
{
    for (int L = 1; L <= 7; L++) {
        int64_t nc = ss_mesh_n_cells(L), n = (int64_t)1 << (L - 1);
        viv(nc, 8LL << (2 * (L - 1)), "n_cells");
        double total = 0.0;
        for (int64_t c = 0; c < nc; c++) {
            int o, la, lo;
            int64_t back;
            double a;
            ss_mesh_code(L, c, &o, &la, &lo);
            if (la < 1 || la > n || lo < 1 || lo > 2 * (n - la) + 1) viv(0, 1, "code in range");
            ss_mesh_from_code(L, o, la, lo, &back);
            if (back != c) viv(back, c, "from_code(code(c)) == c");
            ss_mesh_area(L, c, &a);
            if (!(a > 0.0)) vvd(a, 1.0, 0.0, "area > 0");
            total += a;
            /* the centroid of the cell's corners lies in the cell */
            double ra[3], de[3];
            ss_mesh_vertices(L, c, ra, de);
            double rc = (ra[0] + ra[1] + ra[2]) / 3.0, dc = (de[0] + de[1] + de[2]) / 3.0;
            int64_t got;
            ss_mesh_locate(L, rc, dc, &got);
            if (got != c) {
                printf("  level %d cell %lld centroid (%g, %g)\n", L, (long long)c, rc, dc);
                viv(got, c, "locate(centroid) == cell");
            }
        }
        vvd(total, 4.0 * SS_PI, 1e-11, "areas sum to 4 pi");
    }
    /* band j from the pole holds 2j+1 cells */
    int64_t cell;
    viv(ss_mesh_from_code(4, 0, 1, 15, &cell), SS_OK, "equator band has 15 cells at level 4");
    viv(ss_mesh_from_code(4, 0, 1, 16, &cell), SS_ECELL, "no 16th cell");
    viv(ss_mesh_from_code(4, 0, 8, 1, &cell), SS_OK, "pole band at level 4");
    viv(ss_mesh_from_code(4, 0, 9, 1, &cell), SS_ECELL, "no band 9");
}

static void t_locate_agrees_with_shapes(void)
{
    /* every random point lies inside the shape of the cell locate gives */
    for (int L = 1; L <= 12; L++) {
        for (int t = 0; t < 20000; t++) {
            double ra, dec;
            random_dir(&ra, &dec);
            if (t < 8) {
                ra = 90.0 * (t % 4);
                dec = t < 4 ? 90.0 : -90.0 + 1e-13;
            }
            int64_t c, band, pos;
            int o;
            ss_mesh_locate(L, ra, dec, &c);
            ss_split_cell(L, c, &o, &band, &pos);
            ss_shape s;
            ss_cell_shape(L, band, pos, &s);
            double x = (fmod(ra, 360.0) - 90.0 * (o % 4)) / 90.0, y = fabs(dec) / 90.0;
            double f = (y - s.ylo) / (s.yhi - s.ylo);
            double left = s.xb[0] + f * (s.xt[0] - s.xb[0]), right = s.xb[1] + f * (s.xt[1] - s.xb[1]);
            int ok = y >= s.ylo - 1e-12 && y <= s.yhi + 1e-12 && x >= left - 1e-12 && x <= right + 1e-12 &&
                     ((dec < 0) == (o >= 4));
            if (!ok) {
                printf("  L %d (%g, %g) -> cell %lld band %lld pos %lld\n", L, ra, dec, (long long)c,
                       (long long)band, (long long)pos);
                viv(0, 1, "point inside its cell");
                return;
            }
        }
    }
    checks++;
}

static int cmp64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static void t_cap_cells_complete(void)
{
    static int64_t cells[1 << 20];
    for (int t = 0; t < 3000; t++) {
        int L = 1 + t % 10;
        double ra, dec, r = 0.5 + 44.5 * urand();
        random_dir(&ra, &dec);
        if (t % 50 == 0) dec = 90.0 - 0.3 * urand(); /* near the poles */
        if (t % 50 == 1) dec = -90.0 + 0.3 * urand();
        if (t % 50 == 2) dec = 0.0;
        if (t % 50 == 3) ra = 359.9 + 0.1 * urand();
        int64_t count;
        int st = ss_mesh_cap_cells(L, ra, dec, r, cells, 1 << 20, &count);
        if (st) {
            viv(st, SS_OK, "cap_cells status");
            return;
        }
        for (int64_t k = 1; k < count; k++)
            if (cells[k] <= cells[k - 1]) {
                viv(0, 1, "cap cells ascending and unique");
                return;
            }
        /* points inside the cap, including its rim */
        for (int s = 0; s < 200; s++) {
            double pr, pd;
            random_dir(&pr, &pd);
            if (s < 100) { /* concentrate samples near the cap */
                double rho = r * sqrt(urand()) * (s < 20 ? 1.0 : 0.999999), phi = 2 * SS_PI * urand();
                double a = ra * SS_DEG2RAD, d = dec * SS_DEG2RAD, rr = rho * SS_DEG2RAD;
                double x = cos(rr), y = sin(rr) * cos(phi), z = sin(rr) * sin(phi);
                /* rotate (1,0,0)-centred offsets onto the centre */
                double X = x * cos(d) * cos(a) - y * sin(a) - z * sin(d) * cos(a);
                double Y = x * cos(d) * sin(a) + y * cos(a) - z * sin(d) * sin(a);
                double Z = x * sin(d) + z * cos(d);
                pr = atan2(Y, X) * SS_RAD2DEG;
                if (pr < 0) pr += 360.0;
                pd = atan2(Z, hypot(X, Y)) * SS_RAD2DEG;
            }
            if (sep_deg(ra, dec, pr, pd) > r) continue;
            int64_t c;
            ss_mesh_locate(L, pr, pd, &c);
            if (!bsearch(&c, cells, (size_t)count, sizeof c, cmp64)) {
                printf("  L %d cap (%.12g, %.12g, %.12g) misses point (%.12g, %.12g) in cell %lld\n", L, ra, dec,
                       r, pr, pd, (long long)c);
                viv(0, 1, "cap_cells is complete");
                return;
            }
        }
    }
    checks++;
}

static void t_index_matches_brute_force(void)
{
    enum { N = 5000 };
    static double ra[N], dec[N], mag[N], ras[N], xyz[3 * N], mags[N];
    static int64_t star_id[N], start[8 * 4096 + 1], out[N], best[15];
    for (int i = 0; i < N; i++) {
        random_dir(&ra[i], &dec[i]);
        mag[i] = floor(80.0 * urand()) / 10.0;
    }
    ra[0] = 0.0;
    dec[0] = 90.0;
    ra[1] = 123.0;
    dec[1] = -90.0;
    for (int L = 1; L <= 7; L++) {
        ss_index ix;
        viv(ss_index_build(L, N, ra, dec, mag, start, star_id, ras, xyz, mags, &ix), SS_OK, "index build");
        viv(ss_index_check(&ix), SS_OK, "index check");
        for (int t = 0; t < 150; t++) {
            double cra, cde, r = 0.2 + 30.0 * urand();
            random_dir(&cra, &cde);
            if (t == 0) cde = 90.0;
            if (t == 1) cde = -89.9;
            if (t == 2) cra = 359.99;
            int64_t count, want = 0;
            viv(ss_index_cone(&ix, cra, cde, r, out, N, &count, NULL), SS_OK, "cone status");
            int64_t k = 0;
            for (int i = 0; i < N; i++) {
                double sd = sep_deg(cra, cde, ra[i], dec[i]);
                if (fabs(sd - r) < 1e-9) { /* on the rim: either answer is right; skip the case */
                    want = -1;
                    break;
                }
                if (sd <= r) {
                    if (k >= count || out[k] != i) {
                        viv(k < count ? out[k] : -1, i, "cone == brute force");
                        return;
                    }
                    k++;
                    want++;
                }
            }
            if (want >= 0) viv(count, want, "cone count == brute force");
            if (want < 0) continue;
            int64_t nb;
            viv(ss_index_brightest_batch(&ix, 1, &cra, &cde, r, 15, best, &nb, NULL), SS_OK, "brightest");
            viv(nb, count < 15 ? count : 15, "brightest count");
            for (int64_t j = 0; j < nb; j++) { /* rank j: exactly j brighter stars (ties by index) */
                int64_t brighter = 0;
                for (int64_t q = 0; q < count; q++) {
                    int64_t a = out[q], b = best[j];
                    if (mag[a] < mag[b] || (mag[a] == mag[b] && a < b)) brighter++;
                }
                if (brighter != j) {
                    viv(brighter, j, "brightest order");
                    return;
                }
            }
        }
    }
}

/* A star at distance rho (deg) from (ra0, dec0) towards position angle pa (deg). */
static void offset_dir(double ra0, double dec0, double rho, double pa, double *ra, double *dec)
{
    double d0 = dec0 * SS_DEG2RAD, r = rho * SS_DEG2RAD, p = pa * SS_DEG2RAD;
    double sd = sin(d0) * cos(r) + cos(d0) * sin(r) * cos(p);
    *dec = asin(sd > 1.0 ? 1.0 : (sd < -1.0 ? -1.0 : sd)) * SS_RAD2DEG;
    double a = atan2(sin(p) * sin(r) * cos(d0), cos(r) - sin(d0) * sd);
    *ra = fmod(ra0 + a * SS_RAD2DEG + 360.0, 360.0);
}

static void t_index_f32(void)
{
    /* Single-precision copies give the double test's answer star for star: a dense random sky plus,
     * about a few centres, stars within 1e-5 deg of the rim, where the two precisions disagree. */
    enum { NR = 30000, NE = 3000, N = NR + NE, M = 40 };
    static double ra[N], dec[N], mag[N], ras[N], xyz[3 * N], mags[N], cra[M], cde[M];
    static int64_t id[N], start[8 * 4096 + 1], counts[M], counts32[M], off[M + 1], off32[M + 1];
    static int64_t out[M * N / 4], out32[M * N / 4];
    static float x32[3 * N];
    const double r = 5.66, offs[6] = {0.0, 1e-12, 1e-9, 1e-7, 1e-6, 1e-5};
    for (int i = 0; i < NR; i++) {
        random_dir(&ra[i], &dec[i]);
        mag[i] = 0.0;
    }
    for (int k = 0; k < M; k++) random_dir(&cra[k], &cde[k]);
    cde[0] = 88.0; /* a cap over the pole */
    cra[1] = 359.5; /* across RA 0 */
    for (int i = NR; i < N; i++) { /* rim stars about the first ten centres */
        int k = (i - NR) % 10, j = (i - NR) / 10 % 12;
        offset_dir(cra[k], cde[k], r + (j % 2 ? 1.0 : -1.0) * offs[j / 2], 360.0 * urand(), &ra[i], &dec[i]);
        mag[i] = 0.0;
    }
    int disagree = 0; /* rim stars the single-precision test alone would get wrong */
    for (int L = 4; L <= 6; L++) {
        ss_index ix;
        viv(ss_index_build(L, N, ra, dec, mag, start, id, ras, xyz, mags, &ix), SS_OK, "f32 index build");
        ss_index ix32 = ix;
        viv(ss_index_attach_f32(&ix32, x32), SS_OK, "attach f32");
        viv(ix32.xyz32 == x32 && ix.xyz32 == NULL, 1, "attach sets xyz32");
        const double radii[3] = {r, 1.5, 60.0}; /* 60: more spans than a query gathers at once */
        for (int t = 0; t < 3; t++) {
            int64_t done, done32;
            viv(ss_index_count_batch(&ix, M, cra, cde, radii[t], counts, NULL), SS_OK, "count");
            viv(ss_index_count_batch(&ix32, M, cra, cde, radii[t], counts32, NULL), SS_OK, "count f32");
            int64_t cap = radii[t] > 10.0 ? 0 : M * N / 4;
            int lists = cap > 0;
            if (lists) {
                viv(ss_index_cone_batch(&ix, M, cra, cde, radii[t], 0, off, out, cap, &done, NULL), SS_OK, "cone");
                viv(ss_index_cone_batch(&ix32, M, cra, cde, radii[t], 0, off32, out32, cap, &done32, NULL), SS_OK,
                    "cone f32");
            }
            for (int k = 0; k < M; k++) {
                double c[3];
                ss_radec_unit(cra[k], cde[k], c, NULL, NULL);
                double cr = cos(radii[t] * SS_DEG2RAD);
                int64_t want = 0;
                for (int64_t p = 0; p < N; p++) { /* the index's own test, over every entry */
                    int in = xyz[3 * p] * c[0] + xyz[3 * p + 1] * c[1] + xyz[3 * p + 2] * c[2] >= cr;
                    want += in;
                    float d = x32[p] * (float)c[0] + x32[N + p] * (float)c[1] + x32[2 * N + p] * (float)c[2];
                    if (L == 4 && t == 0 && (d >= (float)cr) != in) disagree++;
                }
                if (counts[k] != want || counts32[k] != want) {
                    viv(counts32[k], want, "f32 count == double brute force");
                    viv(counts[k], want, "double count == brute force");
                    return;
                }
                if (!lists) continue;
                int same = off32[k + 1] == off[k + 1];
                for (int64_t j = off[k]; same && j < off[k + 1]; j++) same = out32[j] == out[j];
                if (!same) {
                    viv(same, 1, "f32 cone == double cone, in order");
                    return;
                }
            }
            checks++;
        }
        int64_t small[4], o2[2], d2; /* a list too long for the buffer still reports its size */
        viv(ss_index_cone_batch(&ix32, 1, cra, cde, r, 0, o2, small, 4, &d2, NULL), SS_ETRUNC, "f32 truncated");
    }
    viv(disagree > 0, 1, "rim stars where single precision alone is wrong");
    ss_index none;
    memset(&none, 0, sizeof none);
    none.n_stars = 5;
    viv(ss_index_attach_f32(NULL, x32), SS_ENULL, "attach NULL index");
    viv(ss_index_attach_f32(&none, NULL), SS_ENULL, "attach NULL buffer");
}

static void t_index_f32_rect(void)
{
    /* True-field counts on the single-precision copies equal the double test's (ss_rect_inside) star
     * for star: a random sky plus stars within 1e-5 deg of a side of ten fields at several rolls. */
    enum { NR = 30000, NS = 2400, N = NR + NS, M = 30 };
    static double ra[N], dec[N], mag[N], ras[N], xyz[3 * N], mags[N], cra[M], cde[M], roll[M];
    static int64_t id[N], start[8 * 4096 + 1], rc[M], rc32[M];
    static float x32[3 * N];
    const double hx = 7.5, hy = 5.0, offs[6] = {0.0, 1e-12, 1e-9, 1e-7, 1e-6, 1e-5};
    for (int i = 0; i < NR; i++) random_dir(&ra[i], &dec[i]);
    for (int k = 0; k < M; k++) {
        random_dir(&cra[k], &cde[k]);
        roll[k] = 37.0 * k;
    }
    cde[0] = 88.0;
    for (int i = NR; i < N; i++) { /* on a side: centre + a u + b v, one of |a|, |b| at the side */
        int k = (i - NR) % 10, j = (i - NR) / 10 % 24;
        double b[3], u[3], v[3], cd, t = 2.0 * urand() - 1.0, d = (j % 2 ? 1.0 : -1.0) * offs[j / 2 % 6];
        double sgn = j / 12 ? -1.0 : 1.0, ax = t * tan(hx * SS_DEG2RAD), ay = t * tan(hy * SS_DEG2RAD);
        ss_rect_axes(cra[k], cde[k], roll[k], b, u, v, &cd);
        if (j % 4 < 2) ax = sgn * tan((hx + d) * SS_DEG2RAD);
        else ay = sgn * tan((hy + d) * SS_DEG2RAD);
        double s3[3];
        for (int q = 0; q < 3; q++) s3[q] = b[q] + ax * u[q] + ay * v[q];
        ra[i] = fmod(atan2(s3[1], s3[0]) * SS_RAD2DEG + 360.0, 360.0);
        dec[i] = atan2(s3[2], hypot(s3[0], s3[1])) * SS_RAD2DEG;
    }
    for (int i = 0; i < N; i++) mag[i] = 0.0;
    ss_rect f;
    viv(ss_rect_init(&f, hx, hy), SS_OK, "rect init");
    int disagree = 0;
    for (int L = 4; L <= 6; L++) {
        ss_index ix, ix32;
        viv(ss_index_build(L, N, ra, dec, mag, start, id, ras, xyz, mags, &ix), SS_OK, "rect f32 index");
        ix32 = ix;
        viv(ss_index_attach_f32(&ix32, x32), SS_OK, "rect attach f32");
        viv(ss_index_rect_count_batch(&ix, M, cra, cde, roll, hx, hy, rc, NULL), SS_OK, "rect count");
        viv(ss_index_rect_count_batch(&ix32, M, cra, cde, roll, hx, hy, rc32, NULL), SS_OK, "rect count f32");
        for (int k = 0; k < M; k++) {
            double b[3], u[3], v[3], cd;
            ss_rect_axes(cra[k], cde[k], roll[k], b, u, v, &cd);
            int64_t want = 0;
            for (int64_t p = 0; p < N; p++) {
                int in = ss_rect_inside(&f, xyz + 3 * p, b, u, v);
                want += in;
                if (L == 4 && k < 10) { /* would single precision alone decide otherwise? */
                    float w = 0.0f, xu = 0.0f, yv = 0.0f;
                    for (int q = 0; q < 3; q++) {
                        w += x32[q * N + p] * (float)b[q];
                        xu += x32[q * N + p] * (float)u[q];
                        yv += x32[q * N + p] * (float)v[q];
                    }
                    int in32 = w >= (float)f.cos_r && fabsf(xu) <= (float)f.tan_x * w && fabsf(yv) <= (float)f.tan_y * w;
                    disagree += in32 != in;
                }
            }
            if (rc[k] != want || rc32[k] != want) {
                viv(rc32[k], want, "f32 rect count == double brute force");
                viv(rc[k], want, "double rect count == brute force");
                return;
            }
        }
        checks++;
    }
    viv(disagree > 0, 1, "side stars where single precision alone is wrong");
}

static void t_locate_batch(void)
{
    /* the batch equals one-by-one locate, on band edges, quadrant edges and
     * wrapped RA included, and names the first bad direction */
    enum { M = 64 };
    double ra[M], dec[M];
    int64_t cells[M], done, one;
    for (int L = 1; L <= SS_MAX_LEVEL; L += 3) {
        int64_t n = (int64_t)1 << (L - 1);
        for (int i = 0; i < M; i++) {
            int64_t j = i % (n + 1);
            ra[i] = (i % 4) * 90.0 + (i % 3 == 0 ? 0.0 : (i % 3 == 1 ? -360.0 : 1e-13));
            dec[i] = (i % 2 ? -1.0 : 1.0) * 90.0 * (1.0 - (double)j / (double)n);
        }
        viv(ss_mesh_locate_batch(L, M, ra, dec, cells, &done), SS_OK, "batch status");
        viv(done, M, "batch done");
        for (int i = 0; i < M; i++) {
            ss_mesh_locate(L, ra[i], dec[i], &one);
            viv(cells[i], one, "batch == single");
            int oct;
            int64_t band, pos;
            ss_shape s;
            ss_split_cell(L, one, &oct, &band, &pos);
            ss_cell_shape(L, band, pos, &s);
            double y = fabs(dec[i]) / 90.0;
            checks++;
            if (!(y >= s.ylo - 1e-15 && y <= s.yhi + 1e-15)) {
                failures++;
                printf("FAIL band edge: level %d dec %.17g in band %lld [%g, %g]\n", L, dec[i], (long long)band,
                       s.ylo, s.yhi);
            }
        }
    }
    dec[3] = NAN;
    viv(ss_mesh_locate_batch(5, M, ra, dec, cells, &done), SS_EDOMAIN, "batch bad direction");
    viv(done, 3, "batch names the first bad direction");
    viv(ss_mesh_locate_batch(5, 1, NULL, dec, cells, &done), SS_ENULL, "batch NULL input");
}

static void t_locate_batch_edges(void)
{
    /* the batch (vector lanes on AVX2 hosts) equals one-by-one locate at
     * every level, on random directions and on a grid of RA and Dec steps
     * 90 / 2^k that puts points on band, quadrant and pole edges, with
     * neighbours one ulp off, -0, +-90 and RA outside [0, 360) */
    enum { M = 3000 };
    static double ra[M], dec[M];
    static int64_t cells[M];
    int64_t done, one;
    for (int L = 1; L <= SS_MAX_LEVEL; L++) {
        for (int i = 0; i < M; i++) {
            if (i % 3 == 0) {
                random_dir(&ra[i], &dec[i]);
                continue;
            }
            double s = 90.0 / (double)((int64_t)1 << (int)(urand() * 18.0));
            ra[i] = s * floor(urand() * (360.0 / s + 1.0)) + (i % 5 == 0 ? -360.0 : 0.0);
            dec[i] = (urand() < 0.5 ? -1.0 : 1.0) * (90.0 - s * floor(urand() * (90.0 / s + 1.0)));
            if (i % 7 == 0) dec[i] = nextafter(dec[i], 0.0);
            if (i % 11 == 0) ra[i] = nextafter(ra[i], -1.0);
        }
        dec[1] = -0.0;
        dec[2] = 90.0;
        dec[4] = -90.0;
        viv(ss_mesh_locate_batch(L, M, ra, dec, cells, &done), SS_OK, "edge batch status");
        for (int i = 0; i < M; i++) {
            ss_mesh_locate(L, ra[i], dec[i], &one);
            checks++;
            if (cells[i] != one) {
                failures++;
                printf("FAIL batch != single: level %d (%.17g, %.17g) %lld %lld\n", L, ra[i], dec[i],
                       (long long)cells[i], (long long)one);
            }
        }
    }
    /* a bad direction past the first block: the cells before it are filled */
    for (int i = 0; i < M; i++) random_dir(&ra[i], &dec[i]);
    dec[700] = INFINITY;
    cells[699] = -1;
    viv(ss_mesh_locate_batch(6, M, ra, dec, cells, &done), SS_EDOMAIN, "bad direction in a later block");
    viv(done, 700, "done names it");
    ss_mesh_locate(6, ra[699], dec[699], &one);
    viv(cells[699], one, "the cell before it is filled");
}

static void t_brightest_union(void)
{
    /* grouped union == one query per boresight, with shared lists, with
     * groups too wide to share and with a work buffer too small to share */
    enum { N = 3000, M = 400, NB = 7 };
    static double ra[N], dec[N], mag[N], ras[N], xyz[3 * N], mags[N], bra[M], bde[M];
    static int64_t star_id[N], start[8 * 1024 + 1], order[M], gstart[M + 1], work[N], cnt_a[M], cnt_b[M], best[NB];
    static unsigned char want[N], got[N];
    for (int i = 0; i < N; i++) {
        random_dir(&ra[i], &dec[i]);
        mag[i] = floor(60.0 * urand()) / 10.0;
    }
    for (int k = 0; k < M; k++) { /* clustered boresights, some at the poles */
        double c = floor(k / 20.0);
        bra[k] = fmod(37.0 * c + 3.0 * urand(), 360.0);
        bde[k] = k % 50 == 0 ? 90.0 : fmax(-90.0, fmin(90.0, 80.0 - 9.0 * c + 3.0 * urand()));
        order[k] = M - 1 - k;
    }
    ss_index ix;
    ss_index_build(5, N, ra, dec, mag, start, star_id, ras, xyz, mags, &ix);
    memset(want, 0, sizeof want);
    for (int k = 0; k < M; k++) {
        int64_t nb;
        ss_index_brightest_batch(&ix, 1, &bra[k], &bde[k], 9.0, NB, best, &nb, NULL);
        for (int64_t j = 0; j < nb; j++) want[best[j]] = 1;
        cnt_a[k] = nb;
    }
    memset(got, 0, sizeof got);
    viv(ss_index_brightest_union(&ix, M, bra, bde, 9.0, NB, work, got, cnt_b, NULL), SS_OK, "union status");
    viv(memcmp(want, got, N) == 0, 1, "union == per-boresight brightest");
    viv(memcmp(cnt_a, cnt_b, sizeof cnt_a) == 0, 1, "union counts");
    /* groups of 20 in reverse order, then one group of all (too wide), then a small buffer */
    int64_t sizes[3] = {20, M, 20}, caps[3] = {N, N, NB};
    for (int v = 0; v < 3; v++) {
        int64_t ng = M / sizes[v];
        for (int64_t g = 0; g <= ng; g++) gstart[g] = g * sizes[v];
        memset(got, 0, sizeof got);
        ss_query_stats qs = {0, 0, 0};
        viv(ss_index_brightest_union_grouped(&ix, M, bra, bde, order, ng, gstart, 9.0, NB, work, caps[v], got, cnt_b,
                                             &qs),
            SS_OK, "grouped status");
        viv(memcmp(want, got, N) == 0, 1, "grouped union == per-boresight brightest");
        viv(memcmp(cnt_a, cnt_b, sizeof cnt_a) == 0, 1, "grouped counts");
        checks++;
        if (!(qs.candidates >= qs.hits && qs.hits > 0)) viv(0, 1, "grouped stats");
    }
    gstart[0] = 0;
    gstart[1] = M + 1;
    viv(ss_index_brightest_union_grouped(&ix, M, bra, bde, order, 1, gstart, 9.0, NB, work, N, got, cnt_b, NULL),
        SS_EUNSORTED, "group_start beyond m");
    gstart[1] = M;
    order[5] = M;
    viv(ss_index_brightest_union_grouped(&ix, M, bra, bde, order, 1, gstart, 9.0, NB, work, N, got, cnt_b, NULL),
        SS_EUNSORTED, "order entry beyond m");
    order[5] = 5;
    viv(ss_index_brightest_union_grouped(&ix, M, bra, bde, order, 1, gstart, 9.0, NB, work, NB - 1, got, cnt_b, NULL),
        SS_EDOMAIN, "work smaller than n");
}

/* little-endian field writes for hand-made damage, then a fresh CRC */
static void t_ss_mesh_locate_vec(void)
{
    /* a vector of any length lands in the cell of its direction; bad vectors are refused */
    for (int L = 1; L <= SS_MAX_LEVEL; L += 5)
        for (int t = 0; t < 2000; t++) {
            double ra, dec, v[3], scale = t % 3 == 0 ? 1e-150 : (t % 3 == 1 ? 1.0 : 1e150);
            int64_t a, b;
            random_dir(&ra, &dec);
            if (t == 0) dec = 90.0;
            if (t == 1) dec = -90.0;
            v[0] = scale * cos(dec * SS_DEG2RAD) * cos(ra * SS_DEG2RAD);
            v[1] = scale * cos(dec * SS_DEG2RAD) * sin(ra * SS_DEG2RAD);
            v[2] = scale * sin(dec * SS_DEG2RAD);
            viv(ss_mesh_locate_vec(L, v, &a), SS_OK, "locate_vec status");
            /* the vector's own RA/Dec, as locate_vec computes them, so band edges agree bit for bit */
            double r = hypot(v[0], v[1]);
            ss_mesh_locate(L, atan2(v[1], v[0]) * SS_RAD2DEG, atan2(v[2], r) * SS_RAD2DEG, &b);
            if (a != b) {
                viv(a, b, "locate_vec == locate");
                return;
            }
        }
    double zero[3] = {0, 0, 0}, nan3[3] = {NAN, 0, 1}, inf3[3] = {0, INFINITY, 0}, ok[3] = {1, 0, 0};
    int64_t cell = 7;
    viv(ss_mesh_locate_vec(4, zero, &cell), SS_EDOMAIN, "zero vector");
    viv(cell, 0, "zeroed on error");
    viv(ss_mesh_locate_vec(4, nan3, &cell), SS_EDOMAIN, "NaN component");
    viv(ss_mesh_locate_vec(4, inf3, &cell), SS_EDOMAIN, "infinite component");
    viv(ss_mesh_locate_vec(0, ok, &cell), SS_ELEVEL, "level 0");
    viv(ss_mesh_locate_vec(4, NULL, &cell), SS_ENULL, "NULL vector");
    viv(ss_mesh_locate_vec(4, ok, NULL), SS_ENULL, "NULL cell");
}

enum { BN = 2000, BM = 60 };
static double b_ra[BN], b_dec[BN], b_mag[BN], b_ras[BN], b_xyz[3 * BN], b_mags[BN], c_ra[BM], c_dec[BM];
static int64_t b_id[BN], b_start[8 * 256 + 1];

static ss_index batch_index(void)
{
    ss_index ix;
    for (int i = 0; i < BN; i++) {
        random_dir(&b_ra[i], &b_dec[i]);
        b_mag[i] = floor(60.0 * urand()) / 10.0;
    }
    for (int k = 0; k < BM; k++) random_dir(&c_ra[k], &c_dec[k]);
    c_dec[0] = 90.0;
    c_ra[1] = 359.9999;
    viv(ss_index_build(5, BN, b_ra, b_dec, b_mag, b_start, b_id, b_ras, b_xyz, b_mags, &ix), SS_OK, "batch index");
    return ix;
}

static void t_ss_index_cone_batch(void)
{
    /* each cone of a batch equals ss_index_cone; a buffer too small stops at the first cone that does not
     * fit (SS_ETRUNC, *done), and calling again from *done with room gives the rest, unchanged */
    static int64_t offsets[BM + 1], out[BM * BN], one[BN], off2[BM + 1], out2[BM * BN];
    ss_index ix = batch_index();
    double r = 12.0;
    int64_t done = -1, count;
    viv(ss_index_cone_batch(&ix, BM, c_ra, c_dec, r, 1, offsets, out, BM * BN, &done, NULL), SS_OK, "batch ok");
    viv(done, BM, "batch done = m");
    for (int k = 0; k < BM; k++) {
        viv(ss_index_cone(&ix, c_ra[k], c_dec[k], r, one, BN, &count, NULL), SS_OK, "single cone");
        viv(offsets[k + 1] - offsets[k], count, "batch cone size == single");
        for (int64_t j = 0; j < count; j++)
            if (out[offsets[k] + j] != one[j]) {
                viv(out[offsets[k] + j], one[j], "batch cone == single, ascending");
                return;
            }
    }
    int64_t cap = offsets[BM / 2] + 1; /* room for half the cones and one star more */
    viv(ss_index_cone_batch(&ix, BM, c_ra, c_dec, r, 1, off2, out2, cap, &done, NULL), SS_ETRUNC, "truncated");
    viv(done, BM / 2, "*done = the first cone that did not fit");
    for (int k = 0; k <= done; k++) viv(off2[k], offsets[k], "offsets of the completed cones");
    int64_t first = done, done2;
    viv(ss_index_cone_batch(&ix, BM - first, c_ra + first, c_dec + first, r, 1, off2, out2, BM * BN, &done2, NULL),
        SS_OK, "resume from *done");
    viv(done2, BM - first, "resume completes");
    int same = 1;
    for (int k = 0; k < BM - first; k++) same &= off2[k + 1] == offsets[first + k + 1] - offsets[first];
    for (int64_t j = 0; j < off2[BM - first]; j++) same &= out2[j] == out[offsets[first] + j];
    viv(same, 1, "resumed cones == the whole batch's");
    /* unsorted: the same stars per cone */
    viv(ss_index_cone_batch(&ix, BM, c_ra, c_dec, r, 0, off2, out2, BM * BN, &done, NULL), SS_OK, "unsorted");
    for (int k = 0; k < BM; k++) {
        qsort(out2 + off2[k], (size_t)(off2[k + 1] - off2[k]), sizeof(int64_t), cmp64);
        for (int64_t j = off2[k]; j < off2[k + 1]; j++) same &= out2[j] == out[j];
    }
    viv(same, 1, "unsorted cones hold the same stars");
    double bad_dec[3] = {0, 91.0, 0}, ra3[3] = {0, 0, 0};
    viv(ss_index_cone_batch(&ix, 3, ra3, bad_dec, r, 1, off2, out2, BN, &done, NULL), SS_EDOMAIN, "bad centre");
    viv(done, 1, "*done names the bad centre");
    viv(ss_index_cone_batch(&ix, 3, ra3, ra3, 0.0, 1, off2, out2, BN, &done, NULL), SS_EDOMAIN, "radius 0");
    viv(ss_index_cone_batch(&ix, 3, ra3, ra3, r, 1, NULL, out2, BN, &done, NULL), SS_ENULL, "NULL offsets");
}

static void t_ss_index_count_batch(void)
{
    /* counts equal the sizes of the cones, at several radii */
    static int64_t counts[BM], offsets[BM + 1], out[BM * BN];
    ss_index ix = batch_index();
    int64_t done;
    const double radii[3] = {0.5, 7.0, 40.0};
    for (int t = 0; t < 3; t++) {
        viv(ss_index_count_batch(&ix, BM, c_ra, c_dec, radii[t], counts, NULL), SS_OK, "count batch");
        viv(ss_index_cone_batch(&ix, BM, c_ra, c_dec, radii[t], 0, offsets, out, BM * BN, &done, NULL), SS_OK,
            "cone batch for counts");
        int same = 1;
        for (int k = 0; k < BM; k++) same &= counts[k] == offsets[k + 1] - offsets[k];
        viv(same, 1, "count == cone size");
    }
    double ra1 = NAN, dec1 = 0;
    viv(ss_index_count_batch(&ix, 1, &ra1, &dec1, 5.0, counts, NULL), SS_EDOMAIN, "NaN centre");
    viv(counts[0], 0, "count of a bad centre is 0");
    ra1 = 1e300;
    viv(ss_index_count_batch(&ix, 1, &ra1, &dec1, 5.0, counts, NULL), SS_EDOMAIN, "centre at RA 1e300");
    ra1 = NAN;
    viv(ss_index_count_batch(&ix, 1, &ra1, &dec1, 5.0, NULL, NULL), SS_ENULL, "NULL counts");
}

static void t_ss_index_rect_count_batch(void)
{
    /* true-field counts equal a brute force over every star, at poles, wraps and both aspect ratios */
    static int64_t counts[BM];
    static double roll[BM];
    ss_index ix = batch_index();
    for (int k = 0; k < BM; k++) roll[k] = 360.0 * urand();
    const double halves[2][2] = {{7.5, 7.5}, {10.0, 4.0}};
    for (int h = 0; h < 2; h++) {
        double hx = halves[h][0], hy = halves[h][1], tx = tan(hx * SS_DEG2RAD), ty = tan(hy * SS_DEG2RAD);
        viv(ss_index_rect_count_batch(&ix, BM, c_ra, c_dec, roll, hx, hy, counts, NULL), SS_OK, "rect count");
        for (int k = 0; k < BM; k++) {
            double a = c_ra[k] * SS_DEG2RAD, d = c_dec[k] * SS_DEG2RAD, r = roll[k] * SS_DEG2RAD;
            double b[3] = {cos(d) * cos(a), cos(d) * sin(a), sin(d)}, e[3] = {-sin(a), cos(a), 0.0}, n[3], u[3], v[3];
            n[0] = b[1] * e[2] - b[2] * e[1];
            n[1] = b[2] * e[0] - b[0] * e[2];
            n[2] = b[0] * e[1] - b[1] * e[0];
            for (int j = 0; j < 3; j++) { /* the camera's roll: the position angle of v, north through east */
                u[j] = cos(r) * e[j] - sin(r) * n[j];
                v[j] = sin(r) * e[j] + cos(r) * n[j];
            }
            int64_t want = 0;
            for (int i = 0; i < BN; i++) {
                double s[3] = {cos(b_dec[i] * SS_DEG2RAD) * cos(b_ra[i] * SS_DEG2RAD),
                               cos(b_dec[i] * SS_DEG2RAD) * sin(b_ra[i] * SS_DEG2RAD), sin(b_dec[i] * SS_DEG2RAD)};
                double w = s[0] * b[0] + s[1] * b[1] + s[2] * b[2];
                double x = s[0] * u[0] + s[1] * u[1] + s[2] * u[2], y = s[0] * v[0] + s[1] * v[1] + s[2] * v[2];
                want += w > 0 && fabs(x) <= tx * w && fabs(y) <= ty * w;
            }
            if (counts[k] != want) {
                viv(counts[k], want, "rect count == brute force");
                return;
            }
        }
        viv(1, 1, "rect counts == brute force");
    }
    double bad_roll = NAN;
    viv(ss_index_rect_count_batch(&ix, 1, c_ra, c_dec, &bad_roll, 7.5, 7.5, counts, NULL), SS_EDOMAIN, "NaN roll");
    viv(ss_index_rect_count_batch(&ix, 1, c_ra, c_dec, roll, 0.0, 7.5, counts, NULL), SS_EDOMAIN, "zero size");
    viv(ss_index_rect_count_batch(&ix, 1, c_ra, c_dec, NULL, 7.5, 7.5, counts, NULL), SS_ENULL, "NULL roll");
}

static void put32(unsigned char *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (unsigned char)(v >> (8 * i));
}
static uint32_t get32(const unsigned char *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static void reseal(unsigned char *img, size_t size) { put32(img + size - 4, ss_crc32(img, size - 4)); }

static void t_image(void)
{
    /* a small image written by the Python side (scripts/make_fuzz_corpus.py) */
    static unsigned char img[1 << 16], bad[1 << 16];
    FILE *f = fopen("fuzz/corpus/valid_l3_150.img", "rb");
    if (!f) {
        viv(0, 1, "fuzz/corpus/valid_l3_150.img readable (run from core/)");
        return;
    }
    size_t n = fread(img, 1, sizeof img, f);
    fclose(f);
    ss_image im;
    viv(ss_image_open(img, n, &im), SS_OK, "image opens");
    viv(im.n_stars, 150, "image stars");
    viv(im.level, 3, "image level");
    viv(im.size, (long long)n, "image size");
    vvd(im.radius_deg, 10.5468, 1e-4, "image radius");
    viv(ss_crc32("123456789", 9), 0xcbf43926, "CRC-32 check value");
    /* queries equal brute force over the stored vectors */
    for (int t = 0; t < 300; t++) {
        double ra, dec, r = 1.0 + 40.0 * urand(), c[3], v[3];
        random_dir(&ra, &dec);
        if (t == 0) dec = 90.0;
        if (t == 1) ra = 359.999;
        int64_t out[150], count, want = 0;
        c[0] = cos(dec * SS_DEG2RAD) * cos(ra * SS_DEG2RAD);
        c[1] = cos(dec * SS_DEG2RAD) * sin(ra * SS_DEG2RAD);
        c[2] = sin(dec * SS_DEG2RAD);
        viv(ss_image_cone(&im, ra, dec, r, out, 150, &count), SS_OK, "image cone");
        for (int64_t k = 0; k < 150; k++) {
            ss_image_star(&im, k, NULL, v, NULL, NULL);
            if (v[0] * c[0] + v[1] * c[1] + v[2] * c[2] >= cos(r * SS_DEG2RAD)) {
                if (want >= count || out[want] != k) viv(want < count ? out[want] : -1, k, "image cone == brute force");
                want++;
            }
        }
        viv(count, want, "image cone count");
    }
    /* truncation at every length */
    int all = 1;
    for (size_t len = 0; len < n; len++) all &= ss_image_open(img, len, &im) == SS_EIMG_TRUNC;
    viv(all, 1, "every truncation -> SS_EIMG_TRUNC");
    /* every flipped bit is caught */
    all = 1;
    for (size_t bit = 0; bit < 8 * n; bit++) {
        memcpy(bad, img, n);
        bad[bit / 8] ^= (unsigned char)(1u << (bit % 8));
        all &= ss_image_open(bad, n, &im) != SS_OK;
    }
    viv(all, 1, "every flipped bit -> an error");
    memcpy(bad, img, n);
    bad[0] = 'X';
    viv(ss_image_open(bad, n, &im), SS_EIMG_MAGIC, "wrong magic");
    memcpy(bad, img, n);
    bad[8] = 4;
    viv(ss_image_open(bad, n, &im), SS_EIMG_VERSION, "wrong version");
    memcpy(bad, img, n);
    bad[10] = 0xfe;
    bad[11] = 0xff;
    viv(ss_image_open(bad, n, &im), SS_EIMG_BYTEORDER, "big-endian mark");
    memcpy(bad, img, n);
    bad[n / 2] ^= 1;
    viv(ss_image_open(bad, n, &im), SS_EIMG_CRC, "corrupt body -> CRC");
    /* consistent CRCs, inconsistent contents */
    memcpy(bad, img, n);
    put32(bad + 20, 0x7fffffffu); /* stars beyond the buffer */
    reseal(bad, n);
    viv(ss_image_open(bad, n, &im), SS_EIMG_SIZE, "star count beyond the image");
    memcpy(bad, img, n);
    put32(bad + 40, get32(bad + 40) + 8u * 1000u); /* id table moved past the end */
    reseal(bad, n);
    viv(ss_image_open(bad, n, &im), SS_EIMG_SIZE, "id table beyond the image");
    memcpy(bad, img, n);
    put32(bad + 36, get32(img + 40));
    put32(bad + 40, get32(img + 36)); /* star and id tables swapped */
    reseal(bad, n);
    viv(ss_image_open(bad, n, &im), SS_EIMG_ORDER, "tables out of order");
    memcpy(bad, img, n);
    {
        unsigned char *cells = bad + get32(img + 32);
        put32(cells + 4 * 10, get32(cells + 4 * 11) + 1); /* a cell ending before it starts */
    }
    reseal(bad, n);
    viv(ss_image_open(bad, n, &im), SS_EIMG_ORDER, "cell offsets out of order");
    memcpy(bad, img, n);
    put32(bad + get32(img + 36), 0); /* first record's x := 0: not a unit vector */
    reseal(bad, n);
    viv(ss_image_open(bad, n, &im), SS_EIMG_RECORD, "record not a unit vector");
    memcpy(bad, img, n);
    bad[28] = 4; /* level 4 with level 3's cell count */
    reseal(bad, n);
    viv(ss_image_open(bad, n, &im), SS_EIMG_LAYOUT, "level and cell count disagree");
    viv(ss_image_open(NULL, n, &im), SS_ENULL, "NULL buffer");
    viv(ss_image_open(img, n, &im), SS_OK, "image opens again");
    /* ss_image_brightest: brute force over the records (ties by record index) */
    for (int t = 0; t < 200; t++) {
        double ra, dec, r = 2.0 + 30.0 * urand(), c[3], v[3], mk, mj;
        int64_t best[20], count, nb = 1 + t % 20, inside[150], ni = 0;
        random_dir(&ra, &dec);
        c[0] = cos(dec * SS_DEG2RAD) * cos(ra * SS_DEG2RAD);
        c[1] = cos(dec * SS_DEG2RAD) * sin(ra * SS_DEG2RAD);
        c[2] = sin(dec * SS_DEG2RAD);
        for (int64_t k = 0; k < 150; k++) {
            ss_image_star(&im, k, NULL, v, NULL, NULL);
            if (v[0] * c[0] + v[1] * c[1] + v[2] * c[2] >= cos(r * SS_DEG2RAD)) inside[ni++] = k;
        }
        viv(ss_image_brightest(&im, ra, dec, r, nb, best, &count), SS_OK, "image brightest");
        viv(count, ni < nb ? ni : nb, "image brightest count");
        for (int64_t j = 0; j < count; j++) {
            int64_t brighter = 0, found = 0;
            ss_image_star(&im, best[j], NULL, NULL, &mj, NULL);
            for (int64_t q = 0; q < ni; q++) {
                ss_image_star(&im, inside[q], NULL, NULL, &mk, NULL);
                brighter += mk < mj || (mk == mj && inside[q] < best[j]);
                found += inside[q] == best[j];
            }
            if (brighter != j || found != 1) {
                viv(brighter * 10 + found, j * 10 + 1, "image brightest == brute force rank");
                break;
            }
        }
    }
    {
        int64_t best[4], count = 9;
        viv(ss_image_brightest(&im, 10.0, 10.0, 5.0, 0, best, &count), SS_EDOMAIN, "brightest n = 0");
        viv(ss_image_brightest(&im, 10.0, NAN, 5.0, 4, best, &count), SS_EDOMAIN, "brightest bad centre");
        viv(ss_image_brightest(&im, 10.0, 10.0, 5.0, 4, NULL, &count), SS_ENULL, "brightest NULL out");
    }
    /* header fields the reader cannot use, under a good CRC */
    {
        static const struct { int off, len; unsigned char byte; const char *what; } cases[] = {
            {55, 1, 0x7f, "epoch NaN"}, {59, 1, 0x7f, "field width infinite"}, {63, 1, 0xc3, "field height < 0"},
            {76, 2, 0x00, "N_B = 0"}, {78, 1, 0x40, "min stars > N_B"}, {44, 1, 0x01, "reserved word"},
            {150, 1, 0x01, "reserved bytes"}, {112, 1, 0xe4, "name not ASCII"}, {140, 1, 'x', "name after NUL"},
        };
        for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
            memcpy(bad, img, n);
            for (int k = 0; k < cases[c].len; k++) bad[cases[c].off + k] = cases[c].byte;
            if (cases[c].off == 55) bad[54] = 0xf8; /* 0x7ff8... : a NaN */
            if (cases[c].off == 59) { bad[56] = bad[57] = 0; bad[58] = 0x80; } /* 0x7f800000: +inf */
            reseal(bad, n);
            if (ss_image_open(bad, n, &im) != SS_EIMG_HEADER) viv(ss_image_open(bad, n, &im), SS_EIMG_HEADER, cases[c].what);
            else viv(1, 1, cases[c].what);
        }
        memcpy(bad, img, n);
        bad[n] = 0;
        viv(ss_image_open(bad, n + 1, &im), SS_EIMG_TRAILING, "a byte after the CRC");
        viv(ss_image_open(img, n, &im), SS_OK, "the good image still opens");
    }
}

static void t_bad_input(void)
{
    int64_t cell = 99, count = 99, buf[4];
    viv(ss_mesh_locate(0, 0, 0, &cell), SS_ELEVEL, "level 0");
    viv(ss_mesh_locate(17, 0, 0, &cell), SS_ELEVEL, "level 17");
    viv(ss_mesh_locate(3, NAN, 0, &cell), SS_EDOMAIN, "RA NaN");
    viv(ss_mesh_locate(3, 0, 90.5, &cell), SS_EDOMAIN, "Dec 90.5");
    viv(ss_mesh_locate(3, 1e300, 0, &cell), SS_EDOMAIN, "RA 1e300: modulo 360 it keeps no digit");
    viv(ss_mesh_locate(3, -SS_MAX_ABS_RA_DEG * 1.5, 0, &cell), SS_EDOMAIN, "RA past -SS_MAX_ABS_RA_DEG");
    viv(ss_mesh_locate(3, INFINITY, 0, &cell), SS_EDOMAIN, "RA infinite");
    viv(ss_mesh_locate(3, 360.0 * 1048576.0 + 45.0, 35.0, &cell), SS_OK, "RA within the bound, far turned");
    viv(cell, 6, "... lands where RA 45 does");
    viv(ss_mesh_locate(3, NAN, 0, &cell), SS_EDOMAIN, "RA NaN again");
    viv(cell, 0, "output zeroed on error");
    viv(ss_mesh_locate(3, 0, 0, NULL), SS_ENULL, "NULL output");
    viv(ss_mesh_code(3, -1, (int *)buf, (int *)buf, (int *)buf), SS_ECELL, "cell -1");
    viv(ss_mesh_code(3, 128, (int *)buf, (int *)buf, (int *)buf), SS_ECELL, "cell 128 at level 3");
    viv(ss_mesh_cap_cells(3, 0, 0, 0.0, buf, 4, &count), SS_EDOMAIN, "radius 0");
    viv(ss_mesh_cap_cells(3, 0, 0, 91.0, buf, 4, &count), SS_EDOMAIN, "radius 91");
    viv(ss_mesh_cap_cells(5, 10, 10, 20.0, buf, 4, &count), SS_ETRUNC, "truncated cap cells");
    checks++;
    if (count <= 4) viv(count, 5, "full count reported when truncated");
    vvd(ss_mesh_locate(3, 720.0 + 45.0, 35.0, &cell) == SS_OK ? (double)cell : -1.0, 6.0, 0, "RA taken mod 360");
    if (strcmp(ss_status_message(SS_ETRUNC), "output buffer too small") != 0) viv(0, 1, "status message");
}

static void t_ss_cellcap(void)
{
    /* cell caps give the index's cones exactly (as ss_index_cone: ascending, same stars), at the
     * table's radius and below it, from random centres, the poles, RA 0/360 and every cell's corners;
     * a small buffer stops at the first cone that does not fit; bad input gets its status */
    enum { NC4 = 8 * 64, CAP = 400000, NQ = BM + 3 * NC4 };
    static int64_t scratch[BN], start[NC4 + 1], inner[NC4], offsets[NQ + 1], out[NQ * 200], counts[NQ], one[BN];
    static int32_t star[CAP];
    static double xyz[3 * BN], q_ra[NQ], q_dec[NQ];
    ss_index ix = batch_index();
    ss_cellcap t;
    int64_t need = -1, done, count;
    double R = 9.0;
    viv(ss_cellcap_build(&ix, 4, NULL, R, NULL, NULL, scratch, start, inner, star, 10, xyz, &need, &t), SS_ETRUNC, "capacity 10");
    checks++;
    if (need <= 10) viv(need, 11, "entries needed reported");
    viv(ss_cellcap_build(&ix, 4, NULL, R, NULL, NULL, scratch, start, inner, star, CAP, xyz, &need, &t), SS_OK, "build");
    viv(ss_cellcap_check(&t), SS_OK, "check");
    viv(start[NC4], need, "entries");
    { /* from a precomputed geometry: the same table; a bad entry is refused */
        static double geom[SS_CELLCAP_GEOMETRY * NC4];
        static int64_t start2[NC4 + 1], inner2[NC4];
        static int32_t star2[CAP];
        static double xyz2[3 * BN];
        int64_t need2 = -1;
        ss_cellcap t2;
        viv(ss_cellcap_geometry(4, geom), SS_OK, "geometry");
        viv(ss_cellcap_geometry(0, geom), SS_ELEVEL, "geometry level 0");
        viv(ss_cellcap_build(&ix, 4, geom, R, NULL, NULL, scratch, start2, inner2, star2, CAP, xyz2, &need2, &t2), SS_OK,
            "build from geometry");
        viv(need2, need, "same entries");
        int same = memcmp(start, start2, sizeof start) == 0 && memcmp(inner, inner2, sizeof inner) == 0 &&
                   memcmp(star, star2, (size_t)need * sizeof star[0]) == 0;
        viv(same, 1, "same table from a precomputed geometry");
        geom[SS_CELLCAP_GEOMETRY * 7 + 5] = NAN;
        viv(ss_cellcap_build(&ix, 4, geom, R, NULL, NULL, scratch, start2, inner2, star2, CAP, xyz2, &need2, &t2),
            SS_EDOMAIN, "a NaN radius in the geometry");
    }
    int n = 0;
    for (int k = 0; k < BM; k++, n++) q_ra[n] = c_ra[k], q_dec[n] = c_dec[k];
    for (int64_t cell = 0; cell < NC4; cell++) { /* the corners, where a cell is farthest from its centre */
        double vra[3], vdec[3];
        ss_mesh_vertices(4, cell, vra, vdec);
        for (int a = 0; a < 3; a++, n++) q_ra[n] = fmod(vra[a], 360.0), q_dec[n] = vdec[a];
    }
    const double radii[3] = {9.0, 6.5, 0.3};
    for (int tr = 0; tr < 3; tr++) {
        double r = radii[tr];
        viv(ss_cellcap_count_batch(&t, n, q_ra, q_dec, r, counts), SS_OK, "cellcap counts");
        viv(ss_cellcap_cone_batch(&t, n, q_ra, q_dec, r, 1, offsets, out, NQ * 200, &done), SS_OK, "cellcap cones");
        int same = 1;
        for (int k = 0; k < n && same; k++) {
            viv(ss_index_cone(&ix, q_ra[k], q_dec[k], r, one, BN, &count, NULL), SS_OK, "index cone");
            same &= counts[k] == count && offsets[k + 1] - offsets[k] == count;
            for (int64_t j = 0; j < count && same; j++) same &= out[offsets[k] + j] == one[j];
        }
        viv(same, 1, "cellcap cones == index cones, ascending");
    }
    /* unsorted: the same stars */
    static int64_t off2[NQ + 1], out2[NQ * 200];
    viv(ss_cellcap_cone_batch(&t, n, q_ra, q_dec, R, 0, off2, out2, NQ * 200, &done), SS_OK, "unsorted");
    viv(ss_cellcap_cone_batch(&t, n, q_ra, q_dec, R, 1, offsets, out, NQ * 200, &done), SS_OK, "sorted");
    int same = 1;
    for (int k = 0; k < n; k++) {
        qsort(out2 + off2[k], (size_t)(off2[k + 1] - off2[k]), sizeof(int64_t), cmp64);
        for (int64_t j = off2[k]; j < off2[k + 1]; j++) same &= out2[j] == out[j];
    }
    viv(same, 1, "unsorted cones hold the same stars");
    int64_t cap = offsets[BM / 2] + 1;
    viv(ss_cellcap_cone_batch(&t, n, q_ra, q_dec, R, 1, off2, out2, cap, &done), SS_ETRUNC, "truncated");
    viv(done, BM / 2, "*done = the first cone that did not fit");
    viv(off2[done], offsets[done], "offsets up to it");
    double bad[2] = {0.0, 91.0}, zero[2] = {0.0, 0.0};
    viv(ss_cellcap_count_batch(&t, 2, zero, bad, R, counts), SS_EDOMAIN, "Dec 91");
    viv(ss_cellcap_count_batch(&t, 2, zero, zero, R + 0.1, counts), SS_EDOMAIN, "radius above the table's");
    viv(ss_cellcap_count_batch(&t, 2, zero, zero, 0.0, counts), SS_EDOMAIN, "radius 0");
    viv(ss_cellcap_cone_batch(&t, 2, zero, zero, R, 1, NULL, out2, 10, &done), SS_ENULL, "NULL offsets");
    viv(ss_cellcap_build(&ix, 4, NULL, 81.0, NULL, NULL, scratch, start, inner, star, CAP, xyz, &need, &t), SS_EDOMAIN, "radius 81");
    viv(ss_cellcap_build(&ix, 0, NULL, R, NULL, NULL, scratch, start, inner, star, CAP, xyz, &need, &t), SS_ELEVEL, "level 0");
    viv(ss_cellcap_build(&ix, 4, NULL, R, NULL, NULL, NULL, start, inner, star, CAP, xyz, &need, &t), SS_ENULL, "NULL scratch");
    ss_cellcap bad_t = t;
    int32_t saved = star[0];
    star[0] = BN; /* an entry outside the stars */
    viv(ss_cellcap_check(&bad_t), SS_EUNSORTED, "entry out of range");
    star[0] = saved;
    int64_t saved_in = inner[3];
    inner[3] = start[4] - start[3] + 1;
    viv(ss_cellcap_check(&bad_t), SS_EUNSORTED, "inner count above the list");
    inner[3] = saved_in;
    viv(ss_cellcap_check(&bad_t), SS_OK, "restored");
}

static const double *sort_mag;
static int by_mag_then_index(const void *a, const void *b)
{
    int64_t i = *(const int64_t *)a, j = *(const int64_t *)b;
    if (sort_mag[i] != sort_mag[j]) return sort_mag[i] < sort_mag[j] ? -1 : 1;
    return i < j ? -1 : (i > j);
}

static void t_ss_cellcap_brightest(void)
{
    /* a table in brightness order marks the same stars, with the same counts, as the index's own
     * brightest union, for n below and above the stars of a cone; bad rank and a table without rank
     * are refused */
    enum { NC5 = 8 * 256, CAP = 400000 };
    static int64_t scratch[BN], start[NC5 + 1], inner[NC5], rank[BN], order[BN], counts[BM], want_counts[BM], work[64];
    static int32_t star[CAP];
    static double xyz[3 * BN];
    static unsigned char chosen[BN], want[BN];
    ss_index ix = batch_index();
    ss_cellcap t;
    int64_t need;
    for (int64_t i = 0; i < BN; i++) order[i] = i;
    sort_mag = b_mag;
    qsort(order, BN, sizeof(int64_t), by_mag_then_index);
    for (int64_t i = 0; i < BN; i++) rank[order[i]] = i;
    double r = 10.5;
    viv(ss_cellcap_build(&ix, 5, NULL, r, rank, order, scratch, start, inner, star, CAP, xyz, &need, &t), SS_OK,
        "build by rank");
    viv(t.by_rank, 1, "by_rank");
    const int64_t ns[3] = {1, 15, 60};
    for (int k = 0; k < 3; k++) {
        memset(chosen, 0, sizeof chosen);
        memset(want, 0, sizeof want);
        viv(ss_cellcap_brightest_union(&t, BM, c_ra, c_dec, r, ns[k], chosen, counts), SS_OK, "caps union");
        viv(ss_index_brightest_union(&ix, BM, c_ra, c_dec, r, ns[k], work, want, want_counts, NULL), SS_OK,
            "index union");
        int same = 1;
        for (int i = 0; i < BN; i++) same &= chosen[i] == want[i];
        for (int q = 0; q < BM; q++) same &= counts[q] == want_counts[q];
        viv(same, 1, "caps union == index union");
    }
    viv(ss_cellcap_brightest_union(&t, BM, c_ra, c_dec, r, 0, chosen, counts), SS_EDOMAIN, "n = 0");
    rank[order[0]] = 1; /* not a permutation's inverse */
    viv(ss_cellcap_build(&ix, 5, NULL, r, rank, order, scratch, start, inner, star, CAP, xyz, &need, &t), SS_EDOMAIN,
        "bad rank");
    rank[order[0]] = 0;
    viv(ss_cellcap_build(&ix, 5, NULL, r, rank, NULL, scratch, start, inner, star, CAP, xyz, &need, &t), SS_ENULL,
        "rank without order");
    viv(ss_cellcap_build(&ix, 5, NULL, r, NULL, NULL, scratch, start, inner, star, CAP, xyz, &need, &t), SS_OK, "plain");
    viv(ss_cellcap_brightest_union(&t, BM, c_ra, c_dec, r, 15, chosen, counts), SS_EDOMAIN, "table without rank");
}

static void t_ss_exact_union(void)
{
    /* a star with fewer than n_best earlier-ranked stars around it is always in; on the batch sky the
     * first n_best by rank are in, the union grows with n_best, and bad input gets its status */
    static int64_t rank[BN], order[BN], work[3 * BN];
    static double xyz[3 * BN];
    static unsigned char chosen[BN], more[BN];
    ss_index ix = batch_index();
    for (int64_t i = 0; i < BN; i++) order[i] = i;
    sort_mag = b_mag;
    qsort(order, BN, sizeof(int64_t), by_mag_then_index);
    for (int64_t i = 0; i < BN; i++) rank[order[i]] = i;
    for (int64_t p = 0; p < BN; p++) memcpy(xyz + 3 * b_id[p], b_xyz + 3 * p, 3 * sizeof(double));
    memset(chosen, 0, sizeof chosen);
    memset(more, 0, sizeof more);
    viv(ss_exact_union(&ix, xyz, rank, 10.0, 3, NULL, 0, BN, work, 3 * BN, chosen), SS_OK, "exact, n = 3");
    viv(ss_exact_union(&ix, xyz, rank, 10.0, 6, NULL, 0, BN, work, 3 * BN, more), SS_OK, "exact, n = 6");
    int first_in = 1, grows = 1, some = 0, all = 1;
    for (int i = 0; i < 3; i++) first_in &= chosen[order[i]];
    for (int i = 0; i < BN; i++) {
        grows &= !chosen[i] || more[i];
        some += chosen[i];
        all &= chosen[i];
    }
    viv(first_in, 1, "the 3 first by rank are in");
    viv(grows, 1, "the union for 3 lies in the union for 6");
    viv(some > 3 && !all, 1, "some stars in, not all");
    viv(ss_exact_union(&ix, xyz, rank, 10.0, 3, NULL, 0, BN, work, 3 * BN - 1, chosen), SS_ETRUNC, "work too small");
    viv(ss_exact_union(&ix, xyz, rank, 46.0, 3, NULL, 0, BN, work, 3 * BN, chosen), SS_EDOMAIN, "radius 46");
    viv(ss_exact_union(&ix, xyz, rank, 10.0, 0, NULL, 0, BN, work, 3 * BN, chosen), SS_EDOMAIN, "n_best 0");
    viv(ss_exact_union(&ix, xyz, rank, 10.0, 3, NULL, BN - 1, 2, work, 3 * BN, chosen), SS_EDOMAIN, "past the end");
    viv(ss_exact_union(&ix, NULL, rank, 10.0, 3, NULL, 0, BN, work, 3 * BN, chosen), SS_ENULL, "NULL xyz");
}

/* Stars of the field at boresight g and roll psi (camera x = cos psi east + sin psi north), shrunk by the
 * chord c, among stars[0 .. n-1] (all of xyz when NULL): the half-space definition, star by star. */
static int64_t shrunk_count(const double *xyz, const int64_t *stars, int64_t n, const double g[3], double psi,
                            double hx, double hy, double c)
{
    double e[3] = {-g[1], g[0], 0.0}, en = sqrt(e[0] * e[0] + e[1] * e[1]), nn[3];
    if (en < 1e-12) {
        e[0] = 0.0;
        e[1] = 1.0;
    } else {
        e[0] /= en;
        e[1] /= en;
    }
    nn[0] = g[1] * e[2] - g[2] * e[1];
    nn[1] = g[2] * e[0] - g[0] * e[2];
    nn[2] = g[0] * e[1] - g[1] * e[0];
    double cp = cos(psi), sp = sin(psi), cx = cos(hx), sx = sin(hx), cy = cos(hy), sy = sin(hy);
    int64_t k = 0;
    for (int64_t i = 0; i < n; i++) {
        const double *p = xyz + 3 * (stars ? stars[i] : i);
        double w = p[0] * g[0] + p[1] * g[1] + p[2] * g[2];
        double pe = p[0] * e[0] + p[1] * e[1] + p[2] * e[2], pn = p[0] * nn[0] + p[1] * nn[1] + p[2] * nn[2];
        double x = cp * pe - sp * pn, y = sp * pe + cp * pn; /* the camera's axes at roll psi */
        k += fabs(x) * cx - w * sx <= -c && fabs(y) * cy - w * sy <= -c;
    }
    return k;
}

/* Stars in a polygon field at roll r (the camera's axes: x = cos r east - sin r north, y = sin r east +
 * cos r north, z = g), each at least c inside every edge: the brute force of ss_fewest_over_roll_polygon. */
static int64_t polygon_count(const double *xyz, const int64_t *stars, int64_t n, const double g[3], double r,
                             int n_edges, const double *nrm, double c)
{
    double e[3] = {-g[1], g[0], 0.0}, en = sqrt(e[0] * e[0] + e[1] * e[1]), nn[3];
    if (en < 1e-12) {
        e[0] = 0.0;
        e[1] = 1.0;
    } else {
        e[0] /= en;
        e[1] /= en;
    }
    nn[0] = g[1] * e[2] - g[2] * e[1];
    nn[1] = g[2] * e[0] - g[0] * e[2];
    nn[2] = g[0] * e[1] - g[1] * e[0];
    int64_t k = 0;
    for (int64_t i = 0; i < n; i++) {
        const double *p = xyz + 3 * (stars ? stars[i] : i);
        double w = p[0] * g[0] + p[1] * g[1] + p[2] * g[2];
        double pe = p[0] * e[0] + p[1] * e[1] + p[2] * e[2], pn = p[0] * nn[0] + p[1] * nn[1] + p[2] * nn[2];
        double x = cos(r) * pe - sin(r) * pn, y = sin(r) * pe + cos(r) * pn;
        int in = 1;
        for (int j = 0; j < n_edges && in; j++) in = nrm[3 * j] * x + nrm[3 * j + 1] * y + nrm[3 * j + 2] * w >= c;
        k += in;
    }
    return k;
}

/* The rectangle's four edges as a polygon: inward unit normals, x right, y down, z the boresight; shifted by
 * (ox, oy) in the tangent plane (a principal point off the centre: the field no longer symmetric). */
static void rectangle_edges(double hx, double hy, double ox, double oy, double nrm[12])
{
    double t[4][3] = {{-1.0, 0.0, tan(hx) + ox}, {1.0, 0.0, tan(hx) - ox}, {0.0, -1.0, tan(hy) + oy},
                      {0.0, 1.0, tan(hy) - oy}};
    for (int i = 0; i < 4; i++) {
        double norm = sqrt(t[i][0] * t[i][0] + t[i][1] * t[i][1] + t[i][2] * t[i][2]);
        for (int k = 0; k < 3; k++) nrm[3 * i + k] = t[i][k] / norm;
    }
}

static void t_ss_fewest_over_roll_polygon(void)
{
    enum { NS = 4000, NQ = 30, NR = 7200 };
    static ss_roll_event work[4 * 8 * 4000 + 1], wr[8 * 4000 + 1];
    static double xyz[3 * NS];
    static int64_t cand[NQ * NS], offs[NQ + 1];
    const double two_pi = 2.0 * 3.14159265358979323846;
    double gq[3 * NQ], margin[NQ], rolls[NQ], rolls_r[NQ], nrm[12];
    int64_t few[NQ], few_r[NQ], done = 0, used = 0;
    for (int i = 0; i < NS; i++) {
        double ra, dec, sd, cd;
        random_dir(&ra, &dec);
        ss_radec_unit(ra, dec, xyz + 3 * i, &sd, &cd);
    }
    offs[0] = 0;
    for (int q = 0; q < NQ; q++) {
        double ra, dec, sd, cd;
        random_dir(&ra, &dec);
        if (q == 0) dec = 90.0;
        ss_radec_unit(ra, dec, gq + 3 * q, &sd, &cd);
        margin[q] = q % 3 == 0 ? 0.0 : 0.01 * urand();
        for (int i = 0; i < NS; i++)
            if (xyz[3 * i] * gq[3 * q] + xyz[3 * i + 1] * gq[3 * q + 1] + xyz[3 * i + 2] * gq[3 * q + 2] >=
                cos(15.0 * SS_DEG2RAD))
                cand[used++] = i;
        offs[q + 1] = used;
    }
    /* the rectangle as four edges: the rectangle's own minimum (its roll modulo its period) */
    double hx = 10.0 * SS_DEG2RAD, hy = 6.0 * SS_DEG2RAD;
    rectangle_edges(hx, hy, 0.0, 0.0, nrm);
    viv(ss_fewest_over_roll_polygon(NQ, gq, margin, offs, cand, NS, xyz, 4, nrm, work, 4 * 4 * 4000 + 1, few, rolls,
                                    &done), SS_OK, "polygon: the rectangle's edges");
    viv(ss_fewest_over_roll(NQ, gq, margin, offs, cand, NS, xyz, hx, hy, wr, 8 * 4000 + 1, few_r, rolls_r, &done),
        SS_OK, "polygon: the rectangle");
    int same = 1, at = 1;
    for (int q = 0; q < NQ; q++) {
        same &= few[q] == few_r[q];
        at &= polygon_count(xyz, cand + offs[q], offs[q + 1] - offs[q], gq + 3 * q, rolls[q], 4, nrm, margin[q]) ==
              few[q] && rolls[q] >= 0.0 && rolls[q] < two_pi;
    }
    viv(same, 1, "polygon: four edges give the rectangle's minimum at every boresight");
    viv(at, 1, "polygon: the roll returned holds it, in [0, 2 pi)");
    /* off the centre (a principal point 1.5 deg right, 1 deg down): no period; against a sweep of 7200 rolls */
    rectangle_edges(hx, hy, tan(1.5 * SS_DEG2RAD), tan(1.0 * SS_DEG2RAD), nrm);
    viv(ss_fewest_over_roll_polygon(NQ, gq, margin, offs, cand, NS, xyz, 4, nrm, work, 4 * 4 * 4000 + 1, few, rolls,
                                    &done), SS_OK, "polygon: off the centre");
    int below = 0, equal = 0;
    at = 1;
    for (int q = 0; q < NQ; q++) {
        const int64_t *in = cand + offs[q];
        int64_t nin = offs[q + 1] - offs[q], lo = INT64_MAX;
        for (int r = 0; r < NR; r++) {
            int64_t k = polygon_count(xyz, in, nin, gq + 3 * q, two_pi * r / NR, 4, nrm, margin[q]);
            lo = k < lo ? k : lo;
        }
        below += lo < few[q];
        equal += lo == few[q];
        at &= polygon_count(xyz, in, nin, gq + 3 * q, rolls[q], 4, nrm, margin[q]) == few[q];
    }
    viv(below, 0, "polygon off the centre: no sampled roll below the minimum");
    viv(equal >= NQ - 2, 1, "polygon off the centre: the sweep finds the minimum");
    viv(at, 1, "polygon off the centre: the roll returned holds it");
    /* bad input */
    double bad[12];
    for (int k = 0; k < 12; k++) bad[k] = nrm[k];
    bad[0] *= 1.01;
    viv(ss_fewest_over_roll_polygon(1, gq, margin, offs, cand, NS, xyz, 4, bad, work, 4 * 4 * 4000 + 1, few, rolls,
                                    &done), SS_EDOMAIN, "polygon: a normal not of unit length");
    viv(ss_fewest_over_roll_polygon(1, gq, margin, offs, cand, NS, xyz, 2, nrm, work, 4 * 4 * 4000 + 1, few, rolls,
                                    &done), SS_EDOMAIN, "polygon: two edges");
    viv(ss_fewest_over_roll_polygon(1, gq, margin, offs, cand, NS, xyz, 4, nrm, work, 8, few, rolls, &done), SS_ETRUNC,
        "polygon: work too small");
    viv(ss_fewest_over_roll_polygon(1, gq, margin, offs, cand, NS, xyz, 4, NULL, work, 8, few, rolls, &done), SS_ENULL,
        "polygon: no normals");
}

static void t_ss_fewest_over_roll(void)
{
    /* a hand-computed sky about the pole, 10 x 10 deg: a star on the axis and one 4 deg off it are in at
     * every roll, one 6 deg off only near the diagonals, one 8 deg off (past the corner) never */
    static ss_roll_event work[8 * 4000 + 1];
    const double pi = 3.14159265358979323846;
    double sky[12], g[3] = {0.0, 0.0, 1.0}, zero = 0.0, roll;
    const double off[4] = {0.0, 4.0, 6.0, 8.0};
    for (int i = 0; i < 4; i++) {
        double t = off[i] * SS_DEG2RAD, a = (30.0 + 50.0 * i) * SS_DEG2RAD;
        sky[3 * i] = sin(t) * cos(a);
        sky[3 * i + 1] = sin(t) * sin(a);
        sky[3 * i + 2] = cos(t);
    }
    int64_t offsets[2] = {0, 4}, stars[4] = {0, 1, 2, 3}, fewest = -1, done = -1;
    double h = 5.0 * SS_DEG2RAD;
    viv(ss_fewest_over_roll(1, g, &zero, offsets, stars, 4, sky, h, h, work, 33, &fewest, &roll, &done), SS_OK,
        "pole sky");
    viv(fewest, 2, "pole sky: two stars at every roll");
    viv(done, 1, "pole sky: done");
    viv(shrunk_count(sky, NULL, 4, g, roll, h, h, 0.0), 2, "pole sky: two at the roll returned");
    viv(roll >= 0.0 && roll < pi / 2.0, 1, "pole sky: a square field's roll in [0, pi/2)");
    double wide = 7.0 * SS_DEG2RAD; /* 14 x 14: the 6 deg star is in at every roll, the 8 deg one not */
    viv(ss_fewest_over_roll(1, g, &zero, offsets, stars, 4, sky, wide, wide, work, 33, &fewest, &roll, &done), SS_OK,
        "pole sky, 14 deg");
    viv(fewest, 3, "pole sky, 14 deg: three");
    /* shrunk by 1.5 deg: the axis star stays in at every roll, the 4 deg one only away from the axes */
    double shrink = 2.0 * sin(1.5 * SS_DEG2RAD / 2.0);
    viv(ss_fewest_over_roll(1, g, &shrink, offsets, stars, 4, sky, h, h, work, 33, &fewest, &roll, &done), SS_OK,
        "pole sky, margin");
    viv(fewest, 1, "pole sky, margin 1.5 deg: the axis star alone at the worst roll");

    /* random skies: the minimum over a dense roll sweep is never below it and almost always equal,
     * and the roll returned holds exactly that many */
    enum { NS = 4000, NQ = 40, NR = 3600 };
    static double xyz[3 * NS];
    static int64_t cand[NQ * NS], offs[NQ + 1];
    double gq[3 * NQ], margin[NQ], rolls[NQ];
    int64_t few[NQ];
    for (int i = 0; i < NS; i++) {
        double ra, dec;
        random_dir(&ra, &dec);
        double sd, cd;
        ss_radec_unit(ra, dec, xyz + 3 * i, &sd, &cd);
    }
    const double fovs[2][2] = {{7.5, 7.5}, {10.0, 6.0}};
    for (int f = 0; f < 2; f++) {
        double hx = fovs[f][0] * SS_DEG2RAD, hy = fovs[f][1] * SS_DEG2RAD, period = f == 0 ? pi / 2.0 : pi;
        int64_t used = 0;
        offs[0] = 0;
        for (int q = 0; q < NQ; q++) {
            double ra, dec, sd, cd;
            random_dir(&ra, &dec);
            if (q == 0) dec = 90.0; /* the pole's frame */
            ss_radec_unit(ra, dec, gq + 3 * q, &sd, &cd);
            margin[q] = q % 3 == 0 ? 0.0 : 0.01 * urand();
            for (int i = 0; i < NS; i++) /* a cone of 15 deg: more than the field's corners */
                if (xyz[3 * i] * gq[3 * q] + xyz[3 * i + 1] * gq[3 * q + 1] + xyz[3 * i + 2] * gq[3 * q + 2] >=
                    cos(15.0 * SS_DEG2RAD))
                    cand[used++] = i;
            offs[q + 1] = used;
        }
        viv(ss_fewest_over_roll(NQ, gq, margin, offs, cand, NS, xyz, hx, hy, work, 8 * 4000 + 1, few, rolls, &done),
            SS_OK, "random skies");
        int below = 0, equal = 0, at_roll = 0, in_period = 1;
        for (int q = 0; q < NQ; q++) {
            int64_t lo = INT64_MAX;
            /* the cone of 15 deg holds every star of these fields (their corners are within 12 deg) */
            const int64_t *in = cand + offs[q];
            int64_t nin = offs[q + 1] - offs[q];
            for (int r = 0; r < NR; r++) {
                int64_t k = shrunk_count(xyz, in, nin, gq + 3 * q, period * r / NR, hx, hy, margin[q]);
                if (k < lo) lo = k;
            }
            below += lo < few[q];
            equal += lo == few[q];
            at_roll += shrunk_count(xyz, NULL, NS, gq + 3 * q, rolls[q], hx, hy, margin[q]) == few[q];
            in_period &= rolls[q] >= 0.0 && rolls[q] < period;
        }
        viv(below, 0, "random skies: no sampled roll below the minimum");
        viv(equal >= NQ - 2, 1, "random skies: the sweep finds the minimum (all but the narrowest dips)");
        viv(at_roll, NQ, "random skies: the roll returned holds the minimum");
        viv(in_period, 1, "random skies: rolls in [0, period)");
    }

    /* bad input: its status, nothing read past the buffers */
    int64_t bad[4] = {0, 1, 2, 4};
    viv(ss_fewest_over_roll(1, g, &zero, offsets, stars, 4, sky, h, h, work, 4, &fewest, &roll, &done), SS_ETRUNC,
        "work too small");
    viv(ss_fewest_over_roll(1, g, &zero, offsets, bad, 4, sky, h, h, work, 33, &fewest, &roll, &done), SS_EDOMAIN,
        "star index past the catalog");
    double neg = -1e-3, nan = NAN;
    viv(ss_fewest_over_roll(1, g, &neg, offsets, stars, 4, sky, h, h, work, 33, &fewest, &roll, &done), SS_EDOMAIN,
        "negative margin");
    viv(ss_fewest_over_roll(1, g, &nan, offsets, stars, 4, sky, h, h, work, 33, &fewest, &roll, &done), SS_EDOMAIN,
        "NaN margin");
    viv(ss_fewest_over_roll(1, g, &zero, offsets, stars, 4, sky, 0.0, h, work, 33, &fewest, &roll, &done), SS_EDOMAIN,
        "half-angle 0");
    viv(ss_fewest_over_roll(1, g, &zero, offsets, stars, 4, sky, h, pi / 2.0, work, 33, &fewest, &roll, &done),
        SS_EDOMAIN, "half-angle 90 deg");
    int64_t past[3] = {0, 5, 4}; /* a cone running past the stars the last offset counts */
    double g2[6] = {0.0, 0.0, 1.0, 0.0, 0.0, 1.0}, zeros[2] = {0.0, 0.0}, rolls2[2];
    int64_t few2[2];
    viv(ss_fewest_over_roll(2, g2, zeros, past, stars, 4, sky, h, h, work, 33, few2, rolls2, &done), SS_EDOMAIN,
        "an offset past the last");
    int64_t back[2] = {0, -1};
    viv(ss_fewest_over_roll(1, g, &zero, back, stars, 4, sky, h, h, work, 33, &fewest, &roll, &done), SS_EDOMAIN,
        "offsets going back");
    double gnan[3] = {NAN, 0.0, 1.0};
    viv(ss_fewest_over_roll(1, gnan, &zero, offsets, stars, 4, sky, h, h, work, 33, &fewest, &roll, &done), SS_EDOMAIN,
        "NaN boresight");
    viv(done, 0, "NaN boresight: none done");
    viv(ss_fewest_over_roll(1, g, &zero, offsets, stars, 4, sky, h, h, NULL, 33, &fewest, &roll, &done), SS_ENULL,
        "NULL work");
    viv(ss_fewest_over_roll(0, NULL, NULL, NULL, NULL, 0, NULL, h, h, NULL, 0, NULL, NULL, &done), SS_OK,
        "no boresights");
}

/* A corpus file (run from core/) into buf: its length; 0, and a failed check, if it cannot be read. */
static size_t read_corpus(const char *path, unsigned char *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    size_t n = 0;
    if (f) {
        n = fread(buf, 1, cap, f);
        fclose(f);
    }
    checks++;
    if (!n) {
        failures++;
        printf("FAIL %s is not readable (run the tests from core/)\n", path);
    }
    return n;
}

static void t_image_pairs(void)
{
    /* a version-2 image (scripts/make_fuzz_corpus.py): every pair of records up to its range is listed
     * once, by angle, and the k-vector's range for any angles holds every pair of those angles */
    static unsigned char img[1 << 16];
    size_t n = read_corpus("fuzz/corpus/valid_l3_150_pairs.img", img, sizeof img);
    if (!n) return;
    ss_image im;
    viv(ss_image_open(img, n, &im), SS_OK, "version 2 opens");
    viv(im.version, 2, "version");
    int64_t total = 0, first, last;
    double cmax = cos((double)im.pair_max_deg * SS_DEG2RAD);
    for (uint32_t a = 0; a < im.n_stars; a++)
        for (uint32_t b = a + 1; b < im.n_stars; b++) {
            double va[3], vb[3];
            ss_image_star(&im, a, NULL, va, NULL, NULL);
            ss_image_star(&im, b, NULL, vb, NULL, NULL);
            total += va[0] * vb[0] + va[1] * vb[1] + va[2] * vb[2] >= cmax + 1e-9;
        }
    checks++;
    if (!(im.n_pairs >= total && im.n_pairs <= total + 2)) viv(im.n_pairs, total, "every pair in range, once");
    double prev = 2.0;
    int sorted = 1;
    for (int64_t p = 0; p < im.n_pairs; p++) {
        uint32_t i, j;
        double c;
        viv(ss_image_pair(&im, p, &i, &j, &c), SS_OK, "pair");
        sorted &= c <= prev && i < j;
        prev = c;
    }
    viv(sorted, 1, "pairs by angle, i < j");
    for (int t = 0; t < 200; t++) {
        double lo = 21.0 * urand(), hi = lo + 2.0 * urand() * urand();
        viv(ss_image_pair_range(&im, lo, hi, &first, &last), SS_OK, "pair range");
        int ok = 1;
        for (int64_t p = 0; p < im.n_pairs; p++) {
            uint32_t i, j;
            double c;
            ss_image_pair(&im, p, &i, &j, &c);
            double ang = acos(c > 1.0 ? 1.0 : c) * SS_RAD2DEG;
            if (ang >= lo && ang <= hi) ok &= p >= first && p < last;
        }
        viv(ok, 1, "every pair of the angles in the k-vector's range");
    }
    viv(ss_image_pair(&im, im.n_pairs, (uint32_t *)&first, (uint32_t *)&last, NULL), SS_EDOMAIN, "pair past the end");
    viv(ss_image_pair_range(&im, 5.0, 1.0, &first, &last), SS_EDOMAIN, "reversed range");
    viv(ss_image_pair_range(&im, NAN, 1.0, &first, &last), SS_EDOMAIN, "NaN range");
    ss_image v1;
    static unsigned char img1[1 << 16];
    size_t n1 = read_corpus("fuzz/corpus/valid_l3_150.img", img1, sizeof img1);
    viv(ss_image_open(img1, n1, &v1), SS_OK, "version 1 still opens");
    viv(v1.version, 1, "its version");
    viv(ss_image_pair_range(&v1, 1.0, 2.0, &first, &last), SS_EDOMAIN, "no pair section in version 1");
}

static void t_image_caps(void)
{
    /* a version-3 image (scripts/make_fuzz_corpus.py): its cell caps give ss_image_cone's records at
     * every radius up to the section's, from random centres, the poles, RA 0/360 and every cap cell's
     * corners; past the radius, or on an image without caps, EDOMAIN; a list that is not ascending or
     * points past the stars, and offsets out of order, are refused (resealed with a good CRC) */
    static unsigned char img[1 << 16], bad[1 << 16];
    size_t n = read_corpus("fuzz/corpus/valid_l3_150_caps.img", img, sizeof img);
    if (!n) return;
    ss_image im;
    viv(ss_image_open(img, n, &im), SS_OK, "version 3 opens");
    viv(im.version, 3, "version");
    viv(im.cap_level, 4, "cap level");
    checks++;
    if (!(im.n_pairs > 0 && im.n_cap_entries > im.n_stars)) viv(0, 1, "pairs and caps present");
    enum { M = 600 };
    static double q_ra[M + 3 * 512 + 3], q_dec[M + 3 * 512 + 3];
    int nq = 0;
    for (int k = 0; k < M; k++, nq++) random_dir(&q_ra[nq], &q_dec[nq]);
    for (int64_t cell = 0; cell < (int64_t)im.n_cap_cells; cell++) {
        double vra[3], vdec[3];
        ss_mesh_vertices(im.cap_level, cell, vra, vdec);
        for (int a = 0; a < 3; a++, nq++) q_ra[nq] = fmod(vra[a], 360.0), q_dec[nq] = vdec[a];
    }
    q_ra[nq] = 0.0, q_dec[nq++] = 90.0;
    q_ra[nq] = 0.0, q_dec[nq++] = -90.0;
    q_ra[nq] = 359.9999, q_dec[nq++] = 0.0;
    int64_t a[200], b[200], na, nb;
    int same = 1;
    for (int k = 0; k < nq; k++) {
        double r = k % 2 ? (double)im.cap_radius_deg : (double)im.cap_radius_deg * urand();
        if (r <= 0.0) r = 1.0;
        int sa = ss_image_cone(&im, q_ra[k], q_dec[k], r, a, 200, &na);
        int sb = ss_image_caps_cone(&im, q_ra[k], q_dec[k], r, b, 200, &nb);
        same &= sa == SS_OK && sb == SS_OK && na == nb && memcmp(a, b, (size_t)na * sizeof a[0]) == 0;
    }
    viv(same, 1, "cell caps give ss_image_cone's records");
    viv(ss_image_caps_cone(&im, 10.0, 10.0, (double)im.cap_radius_deg * 1.01, b, 200, &nb), SS_EDOMAIN,
        "past the section's radius");
    viv(ss_image_caps_cone(&im, NAN, 10.0, 5.0, b, 200, &nb), SS_EDOMAIN, "NaN centre");
    int full = 0; /* a cone with at least two records, answered into a buffer one short */
    for (int k = 0; k < nq && !full; k++) {
        ss_image_caps_cone(&im, q_ra[k], q_dec[k], (double)im.cap_radius_deg, b, 200, &nb);
        if (nb < 2) continue;
        int64_t want = nb;
        viv(ss_image_caps_cone(&im, q_ra[k], q_dec[k], (double)im.cap_radius_deg, b, want - 1, &nb), SS_ETRUNC,
            "a buffer one short");
        viv(nb, want, "the count past a full buffer");
        full = 1;
    }
    viv(full, 1, "a cone with two records");
    ss_image v2;
    static unsigned char img2[1 << 16];
    size_t n2 = read_corpus("fuzz/corpus/valid_l3_150_pairs.img", img2, sizeof img2);
    viv(ss_image_open(img2, n2, &v2), SS_OK, "version 2 still opens");
    viv(ss_image_caps_cone(&v2, 10.0, 10.0, 5.0, b, 200, &nb), SS_EDOMAIN, "no caps in version 2");
    /* corrupted lists, resealed */
    const unsigned char *h = img + 224;
    uint32_t off_start = h[0] | h[1] << 8 | (uint32_t)h[2] << 16 | (uint32_t)h[3] << 24;
    uint32_t off_entries = h[4] | h[5] << 8 | (uint32_t)h[6] << 16 | (uint32_t)h[7] << 24;
    memcpy(bad, img, n);
    bad[off_entries] = 0xff, bad[off_entries + 1] = 0xff; /* the first entry past the stars */
    reseal(bad, n);
    viv(ss_image_open(bad, n, &im), SS_EIMG_CAPS, "an entry past the stars");
    uint32_t k2 = 0, s2 = 0; /* a list of two records or more: its second made a repeat of its first */
    for (uint32_t k = 0; k < 8u * 64u; k++) {
        const unsigned char *c = img + off_start + 4 * k;
        uint32_t s0 = c[0] | c[1] << 8 | (uint32_t)c[2] << 16, s1 = c[4] | c[5] << 8 | (uint32_t)c[6] << 16;
        if (s1 >= s0 + 2) {
            k2 = k + 1, s2 = s0;
            break;
        }
    }
    viv(k2 > 0, 1, "a list of two");
    memcpy(bad, img, n);
    bad[off_entries + 2 * s2 + 2] = bad[off_entries + 2 * s2], bad[off_entries + 2 * s2 + 3] = bad[off_entries + 2 * s2 + 1];
    reseal(bad, n);
    viv(ss_image_open(bad, n, &im), SS_EIMG_CAPS, "a list not ascending");
    memcpy(bad, img, n);
    bad[off_start + 8] = 0xff; /* offsets out of order */
    reseal(bad, n);
    viv(ss_image_open(bad, n, &im), SS_EIMG_CAPS, "offsets out of order");
    memcpy(bad, img, n);
    bad[off_start + 6] = 0x7f; /* the second offset far past the entries, the third back below it */
    reseal(bad, n);
    viv(ss_image_open(bad, n, &im), SS_EIMG_CAPS, "an offset past the entries before a smaller one");
    memcpy(bad, img, n);
    bad[250] = 1; /* a reserved byte */
    reseal(bad, n);
    viv(ss_image_open(bad, n, &im), SS_EIMG_HEADER, "reserved byte of the cap header");
    memcpy(bad, img, n);
    bad[224] ^= 8; /* the cap table moved */
    reseal(bad, n);
    checks++;
    if (ss_image_open(bad, n, &im) == SS_OK) viv(1, 0, "a moved cap table is refused");
}

static void t_identify_lis(void)
{
    /* a frame of the image's own stars (fuzz/corpus_identify/frame_0.bin: boresight RA 83.8, Dec -1.2,
     * roll 30, f = 3889 px for 15 deg across 1024 px) is solved, every centroid matched; bad input gets
     * its status, never a crash */
    static unsigned char img[1 << 16], frame[1 << 14];
    size_t n = read_corpus("fuzz/corpus/valid_l3_150_pairs.img", img, sizeof img);
    size_t nf = read_corpus("fuzz/corpus_identify/frame_0.bin", frame, sizeof frame);
    ss_image im;
    viv(ss_image_open(img, n, &im), SS_OK, "the matcher's image");
    int64_t nc = (int64_t)(nf / 16);
    static double x[SS_LIS_MAX_CENTROIDS + 1], y[SS_LIS_MAX_CENTROIDS + 1];
    for (int64_t k = 0; k < nc; k++) {
        memcpy(&x[k], frame + 16 * k, 8);
        memcpy(&y[k], frame + 16 * k + 8, 8);
    }
    viv(nc >= 6, 1, "the frame holds 6 or more centroids");
    ss_lis_params p;
    ss_lis_defaults(&p);
    ss_camera cam = {1024, 1024, 512.0 / tan(7.5 * SS_DEG2RAD), 0.0, 0.0, 0.0, 0.0}; /* the search's pinhole */
    int64_t ws = ss_lis_work_size(&im, &cam, &p);
    static int64_t work[4000000], record[SS_LIS_MAX_CENTROIDS + 1];
    viv(ws > 0 && ws <= 4000000, 1, "work size");
    ss_lis_result r;
    viv(ss_identify_lis(&im, &cam, &p, nc, x, y, record, &r, work, ws), SS_OK, "identify");
    viv(r.solved, 1, "solved");
    viv(r.matches, nc, "every centroid matched");
    double ra = atan2(r.R[7], r.R[6]) * SS_RAD2DEG, dec = asin(r.R[8]) * SS_RAD2DEG;
    vvd(ra, 83.8, 1e-5, "boresight RA");
    vvd(dec, -1.2, 1e-5, "boresight Dec");
    int matched = 1;
    for (int64_t k = 0; k < nc; k++) { /* each centroid's record projects onto it */
        double v[3];
        if (record[k] < 0) {
            matched = 0;
            continue;
        }
        ss_image_star(&im, record[k], NULL, v, NULL, NULL);
        double cx = r.R[0] * v[0] + r.R[1] * v[1] + r.R[2] * v[2], cy = r.R[3] * v[0] + r.R[4] * v[1] + r.R[5] * v[2];
        double cz = r.R[6] * v[0] + r.R[7] * v[1] + r.R[8] * v[2];
        matched &= fabs(r.focal_px * cx / cz - x[k]) < 0.01 && fabs(r.focal_px * cy / cz - y[k]) < 0.01;
    }
    viv(matched, 1, "each centroid's record projects onto it");
    /* the focal length told 20% long, searched to 25%: in bands, the middle first; solved at the true one */
    {
        ss_lis_params pb = p;
        ss_lis_result rb;
        double f_true = cam.focal_px, tb;
        ss_camera camb = cam;
        camb.focal_px = 1.2 * f_true;
        pb.focal_tolerance[0] = 0.25;
        pb.n_passes = 1;
        int bands = ss_lis_bands(0.25);
        viv(bands, (int)ceil(log(1.25 / 0.75) / log((1.0 + SS_LIS_BAND_TOLERANCE) / (1.0 - SS_LIS_BAND_TOLERANCE))),
            "the fewest bands");
        double lo = 1e300, hi = 0.0, width = 0.0;
        for (int b = 0; b < bands; b++) {
            double fb = ss_lis_band(camb.focal_px, 0.25, b, &tb);
            lo = fmin(lo, fb * (1.0 - tb));
            hi = fmax(hi, fb * (1.0 + tb));
            width += log((1.0 + tb) / (1.0 - tb));
        }
        vvd(lo, 0.75 * camb.focal_px, 1e-9 * camb.focal_px, "the bands start at f (1 - t)");
        vvd(hi, 1.25 * camb.focal_px, 1e-9 * camb.focal_px, "... end at f (1 + t)");
        vvd(width, log(1.25 / 0.75), 1e-12, "... and tile it: no gap, no overlap");
        viv(tb <= SS_LIS_BAND_TOLERANCE, 1, "each band at most SS_LIS_BAND_TOLERANCE");
        viv(isnan(ss_lis_band(camb.focal_px, 0.25, bands, NULL)) && isnan(ss_lis_band(camb.focal_px, 0.25, -1, NULL)), 1,
            "a band out of range is NaN");
        viv(ss_lis_bands((double)NAN) == 0 && ss_lis_bands(1.0) == 0 && ss_lis_bands(-0.1) == 0 &&
                ss_lis_bands(SS_LIS_BAND_TOLERANCE) == 1, 1, "bands of bad tolerances: 0; of a narrow one: 1");
        int64_t wsb = ss_lis_work_size(&im, &camb, &pb);
        viv(wsb > 0 && wsb <= 4000000, 1, "banded work size");
        viv(ss_identify_lis(&im, &camb, &pb, nc, x, y, record, &rb, work, wsb), SS_OK, "identify, banded");
        viv(rb.solved && rb.matches == nc, 1, "solved in its band, every centroid matched");
        vvd(rb.focal_px, f_true, 1e-3 * f_true, "at the true focal length");
        /* the same by shape: the image's pattern table (fuzz/corpus_patterns, identify/patterns.py's of this
         * image for fields 9.5 .. 17.5 deg: 2^8 slots, 97 patterns, the longest run 2) attached */
        static uint32_t table[5 << 8];
        static int64_t rec2[SS_LIS_MAX_CENTROIDS + 1]; /* record[] stays lost-in-space's, for tracking */
        size_t nt = read_corpus("fuzz/corpus_patterns/l3_150_9.5-17.5.bin", (unsigned char *)table, sizeof table);
        viv((long long)nt, (long long)sizeof table, "the pattern table's file");
        ss_patterns pt = {table, table + 256, 8, 2, 97, 9.5, 17.5}, bad = pt;
        ss_image ip = im;
        viv(ss_patterns_attach(&ip, &pt), SS_OK, "the table attached");
        viv(ip.patterns == &pt && im.patterns == NULL, 1, "to the one image");
        bad.patterns = 96;
        viv(ss_patterns_attach(&im, &bad), SS_EDOMAIN, "a wrong count is refused");
        bad = pt;
        bad.longest_run = 1;
        viv(ss_patterns_attach(&im, &bad), SS_EDOMAIN, "an understated run is refused");
        bad = pt;
        bad.bits = 3;
        viv(ss_patterns_attach(&im, &bad), SS_EDOMAIN, "too few slots are refused");
        viv(ss_patterns_attach(&im, NULL) == SS_ENULL && im.patterns == NULL, 1, "no table: SS_ENULL, untouched");
        int64_t wsp = ss_lis_work_size(&ip, &camb, &pb);
        viv(wsp > 0 && wsp <= wsb, 1, "the pattern pass needs no more work than the pairs'");
        viv(ss_identify_lis(&ip, &camb, &pb, nc, x, y, rec2, &rb, work, wsp), SS_OK, "identify by shape");
        viv(rb.solved && rb.matches == nc, 1, "solved by shape, every centroid matched");
        vvd(rb.focal_px, f_true, 1e-3 * f_true, "by shape at the true focal length");
        double ra_p = atan2(rb.R[7], rb.R[6]) * SS_RAD2DEG, dec_p = asin(rb.R[8]) * SS_RAD2DEG;
        vvd(ra_p, 83.8, 1e-5, "by shape: boresight RA");
        vvd(dec_p, -1.2, 1e-5, "by shape: boresight Dec");
        for (int t = 0; t < 20; t++) { /* random centroids: never solved, the work bounded */
            double rx[20], ry[20];
            for (int q = 0; q < 20; q++) {
                rx[q] = 1000.0 * ((double)((t * 7919 + q * 104729) % 1000) / 1000.0 - 0.5);
                ry[q] = 1000.0 * ((double)((t * 15485863 + q * 32452843) % 1000) / 1000.0 - 0.5);
            }
            viv(ss_identify_lis(&ip, &camb, &pb, 20, rx, ry, rec2, &rb, work, wsp), SS_OK, "random frame by shape");
            viv(rb.solved, 0, "random centroids are not solved by shape");
        }
    }
    /* tracking from that attitude turned by 1 deg about an axis: the same records, the same attitude */
    {
        double Rp[9], ax[3] = {0.3, -0.5, 0.81}, na = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
        double a = 1.0 * SS_DEG2RAD, c = cos(a), sn = sin(a), K[9], T[9];
        for (int q = 0; q < 3; q++) ax[q] /= na;
        double Kx[9] = {0, -ax[2], ax[1], ax[2], 0, -ax[0], -ax[1], ax[0], 0};
        for (int q = 0; q < 9; q++) K[q] = Kx[q];
        for (int i2 = 0; i2 < 3; i2++) /* T = I + sin K + (1 - cos) K K */
            for (int j2 = 0; j2 < 3; j2++) {
                double kk = 0.0;
                for (int l = 0; l < 3; l++) kk += K[3 * i2 + l] * K[3 * l + j2];
                T[3 * i2 + j2] = (i2 == j2) + sn * K[3 * i2 + j2] + (1.0 - c) * kk;
            }
        for (int i2 = 0; i2 < 3; i2++)
            for (int j2 = 0; j2 < 3; j2++) {
                Rp[3 * i2 + j2] = 0.0;
                for (int l = 0; l < 3; l++) Rp[3 * i2 + j2] += T[3 * i2 + l] * r.R[3 * l + j2];
            }
        static int64_t trec[SS_LIS_MAX_CENTROIDS + 1];
        ss_lis_result tr;
        viv(ss_identify_track(&im, &cam, &p, Rp, 1.0, nc, x, y, trec, &tr, work, ws), SS_OK, "track");
        viv(tr.solved && !tr.lost_in_space && tr.triads >= 0, 1, "tracked, without lost-in-space");
        int same = 1;
        for (int64_t k = 0; k < nc; k++) same &= trec[k] == record[k];
        viv(same, 1, "tracking matches the records lost-in-space found");
        double dmax = 0.0;
        for (int q = 0; q < 9; q++) dmax = fmax(dmax, fabs(tr.R[q] - r.R[q]));
        vvd(dmax, 0.0, 1e-9, "tracking's attitude");
        viv(ss_identify_track(&im, &cam, &p, Rp, 11.0, nc, x, y, trec, &tr, work, ws), SS_EDOMAIN, "sigma above 10 deg");
        Rp[4] = NAN;
        viv(ss_identify_track(&im, &cam, &p, Rp, 1.0, nc, x, y, trec, &tr, work, ws), SS_EDOMAIN, "a NaN prior");
    }
    /* the same frame with its brightest three only: not solvable, not an error */
    viv(ss_identify_lis(&im, &cam, &p, 3, x, y, record, &r, work, ws), SS_OK, "3 centroids");
    viv(r.solved, 0, "3 centroids: unsolved");
    viv(record[0], -1, "no record for an unsolved frame");
    double keep = x[1];
    x[1] = NAN;
    viv(ss_identify_lis(&im, &cam, &p, nc, x, y, record, &r, work, ws), SS_EDOMAIN, "NaN centroid");
    x[1] = keep;
    viv(ss_identify_lis(&im, &cam, &p, SS_LIS_MAX_CENTROIDS + 1, x, y, record, &r, work, ws), SS_EDOMAIN,
        "more centroids than the bound");
    viv(ss_identify_lis(&im, &cam, &p, nc, x, y, record, &r, work, 100), SS_ETRUNC, "work too small");
    ss_camera badc = cam;
    badc.focal_px = -1.0;
    viv(ss_identify_lis(&im, &badc, &p, nc, x, y, record, &r, work, ws), SS_EDOMAIN, "negative focal length");
    badc = cam;
    badc.k1 = 0.1;
    viv(ss_identify_lis(&im, &badc, &p, nc, x, y, record, &r, work, ws), SS_EDOMAIN, "a camera with a lens");
    ss_lis_params bad = p;
    bad.pattern_stars = SS_LIS_MAX_PATTERN + 1;
    viv(ss_identify_lis(&im, &cam, &bad, nc, x, y, record, &r, work, ws), SS_EDOMAIN, "pattern too large");
    viv(ss_identify_lis(NULL, &cam, &p, nc, x, y, record, &r, work, ws), SS_ENULL, "NULL image");
    static unsigned char img1[1 << 16];
    size_t n1 = read_corpus("fuzz/corpus/valid_l3_150.img", img1, sizeof img1);
    ss_image v1;
    viv(ss_image_open(img1, n1, &v1), SS_OK, "version 1");
    viv(ss_identify_lis(&v1, &cam, &p, nc, x, y, record, &r, work, ws), SS_EDOMAIN, "no pair section");
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* A random id: a few values (many equal), a catalog's range, or any int64 (the extremes included). */
static int64_t random_id(int kind)
{
    if (kind == 0) return (int64_t)(urand() * 7.0);
    if (kind == 1) return (int64_t)(urand() * 1e6);
    double u = urand();
    if (u < 0.05) return INT64_MIN;
    if (u < 0.1) return INT64_MAX;
    return (int64_t)(((uint64_t)(urand() * 4294967296.0) << 32) ^ (uint64_t)(urand() * 4294967296.0));
}

static void t_ss_sort_ids(void)
{
    /* the radix sort (room for n more), the sort in place (less) and the merge of two runs each equal
     * qsort's order, and nothing past room is written */
    enum { MAXN = 5000, PAD = 8 };
    static int64_t a[2 * MAXN + PAD], want[MAXN];
    const int64_t sizes[] = {0, 1, 2, 39, 40, 41, 100, 1000, MAXN};
    const int64_t sentinel = 0x5a5a5a5a5a5a5a5aLL;
    for (int kind = 0; kind < 3; kind++)
        for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++)
            for (int r = 0; r < 3; r++) {
                int64_t n = sizes[si], room = r == 0 ? n : r == 1 ? 2 * n - 1 : 2 * n;
                if (room < n) room = n;
                for (int64_t i = 0; i < n; i++) want[i] = a[i] = random_id(kind);
                for (int64_t i = n; i < room + PAD; i++) a[i] = sentinel;
                for (int64_t i = n; i < room; i++) a[i] = -1; /* the work area: anything */
                qsort(want, (size_t)n, sizeof want[0], cmp_i64);
                ss_sort_ids(a, n, room);
                int same = 1, kept = 1;
                for (int64_t i = 0; i < n; i++) same &= a[i] == want[i];
                for (int64_t i = room; i < room + PAD; i++) kept &= a[i] == sentinel;
                viv(same, 1, "ss_sort_ids: qsort's order");
                viv(kept, 1, "ss_sort_ids: nothing past room");
                /* two ascending runs, split at random, merged */
                int64_t first = n ? (int64_t)(urand() * (double)(n + 1)) : 0;
                if (first > n) first = n;
                for (int64_t i = 0; i < n; i++) a[i] = random_id(kind);
                qsort(a, (size_t)first, sizeof a[0], cmp_i64);
                qsort(a + first, (size_t)(n - first), sizeof a[0], cmp_i64);
                memcpy(want, a, (size_t)n * sizeof a[0]);
                qsort(want, (size_t)n, sizeof want[0], cmp_i64);
                ss_merge_ids(a, first, n, r == 1 ? n + first - 1 : room);
                same = 1;
                kept = 1;
                for (int64_t i = 0; i < n; i++) same &= a[i] == want[i];
                for (int64_t i = room; i < room + PAD; i++) kept &= a[i] == sentinel;
                viv(same, 1, "ss_merge_ids: qsort's order");
                viv(kept, 1, "ss_merge_ids: nothing past room");
            }
}

static void t_ss_index_pair_count(void)
{
    /* pairs at most r apart, against every pair tested by brute force on the same unit vectors, and
     * against the cones of ss_index_count_batch (sum - n = 2 pairs); with the single-precision
     * copies attached too, on a sky with repeated positions (pairs at 0 deg) */
    enum { PN = 1500 };
    static double ra[PN], dec[PN], ras[PN], xyz[3 * PN], mags[PN];
    static float x32[3 * PN];
    static int64_t id[PN], start[8 * 4096 + 1], counts[PN];
    for (int i = 0; i < PN; i++) {
        if (i % 10 == 9) {
            ra[i] = ra[i - 1];
            dec[i] = dec[i - 1];
        } else random_dir(&ra[i], &dec[i]);
    }
    const double radii[] = {0.3, 5.0, 21.2132, 60.0, 90.0};
    for (int level = 3; level <= 6; level += 3) {
        ss_index ix;
        viv(ss_index_build(level, PN, ra, dec, NULL, start, id, ras, xyz, mags, &ix), SS_OK, "pair index");
        for (int f32 = 0; f32 < 2; f32++) {
            if (f32) viv(ss_index_attach_f32(&ix, x32), SS_OK, "pair index f32");
            for (size_t t = 0; t < sizeof radii / sizeof radii[0]; t++) {
                double cr = cos(radii[t] * SS_DEG2RAD);
                int64_t want = 0, got = -1, sum = 0;
                for (int p = 0; p < PN; p++)
                    for (int q = p + 1; q < PN; q++) {
                        const double *a = xyz + 3 * p, *b = xyz + 3 * q;
                        want += b[0] * a[0] + b[1] * a[1] + b[2] * a[2] >= cr;
                    }
                viv(ss_index_pair_count(&ix, radii[t], &got, NULL), SS_OK, "pair count");
                viv(got, want, "pair count == brute force");
                viv(ss_index_count_batch(&ix, PN, ra, dec, radii[t], counts, NULL), SS_OK, "pair cones");
                for (int p = 0; p < PN; p++) sum += counts[p];
                viv(sum - PN, 2 * got, "pair count == (cones - n) / 2");
            }
        }
    }
    ss_index ix;
    int64_t got = 5;
    viv(ss_index_build(3, PN, ra, dec, NULL, start, id, ras, xyz, mags, &ix), SS_OK, "pair index");
    viv(ss_index_pair_count(&ix, 0.0, &got, NULL), SS_EDOMAIN, "pair radius 0");
    viv(got, 0, "pairs zeroed on error");
    viv(ss_index_pair_count(&ix, 91.0, &got, NULL), SS_EDOMAIN, "pair radius 91");
    viv(ss_index_pair_count(&ix, NAN, &got, NULL), SS_EDOMAIN, "pair radius NaN");
    viv(ss_index_pair_count(NULL, 1.0, &got, NULL), SS_ENULL, "pair NULL index");
    viv(ss_index_pair_count(&ix, 1.0, NULL, NULL), SS_ENULL, "pair NULL result");
    ras[7] = NAN;
    viv(ss_index_pair_count(&ix, 1.0, &got, NULL), SS_EDOMAIN, "pair entry RA NaN");
    ss_index empty;
    viv(ss_index_build(3, 0, ra, dec, NULL, start, id, ras, xyz, mags, &empty), SS_OK, "empty index");
    viv(ss_index_pair_count(&empty, 10.0, &got, NULL), SS_OK, "pairs of no stars");
    viv(got, 0, "no pairs");
}


static void put_f32(unsigned char *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    put32(p, u);
}

static void put16(unsigned char *p, uint16_t v) { p[0] = (unsigned char)v, p[1] = (unsigned char)(v >> 8); }

static void t_image_invariants(void)
{
    /* what the writer guarantees across sections, refused when broken (each mutation resealed with a good
     * CRC): cap lists that do not hold what their cell's cones see, a relabelled version, keys that are
     * not the stated angles, ids of 0 or 2^64 - 1, a magnitude of -32.768, a cell out of (mag, id) order,
     * padding that is not zero, a pair range outside [0, 180] */
    static unsigned char v1[1 << 16], v2[1 << 16], v3[1 << 16], bad[1 << 16];
    size_t n1 = read_corpus("fuzz/corpus/valid_l3_150.img", v1, sizeof v1);
    size_t n2 = read_corpus("fuzz/corpus/valid_l3_150_pairs.img", v2, sizeof v2);
    size_t n3 = read_corpus("fuzz/corpus/valid_l3_150_caps.img", v3, sizeof v3);
    if (!n1 || !n2 || !n3) return;
    ss_image im;
    viv(ss_image_open(v3, n3, &im), SS_OK, "version 3 opens");
    uint32_t off_start = get32(v3 + 224), off_entries = get32(v3 + 228), ncells = get32(v3 + 232);
    for (int k = 0; k < 3; k++) { /* the cap radius changed: the lists no longer hold what it sees */
        float radius[3] = {30.0f, 80.0f, 5.0f};
        memcpy(bad, v3, n3);
        put_f32(bad + 244, radius[k]);
        reseal(bad, n3);
        viv(ss_image_open(bad, n3, &im), SS_EIMG_CAPS, "a cap radius the lists were not made for");
    }
    { /* one list a record short: the record moves to the next list's front (or breaks its order) */
        uint32_t k = ncells / 3;
        while (k + 1 < ncells && get32(v3 + off_start + 4 * (k + 1)) == get32(v3 + off_start + 4 * k)) k++;
        memcpy(bad, v3, n3);
        put32(bad + off_start + 4 * (k + 1), get32(v3 + off_start + 4 * (k + 1)) - 1);
        reseal(bad, n3);
        viv(ss_image_open(bad, n3, &im), SS_EIMG_CAPS, "a cap list a record short");
    }
    { /* every list emptied into the last cell's: offsets all 0 but the end */
        memcpy(bad, v3, n3);
        for (uint32_t k = 1; k < ncells; k++) put32(bad + off_start + 4 * k, 0);
        reseal(bad, n3);
        int st = ss_image_open(bad, n3, &im);
        viv(st == SS_EIMG_CAPS, 1, "emptied cap lists");
    }
    (void)off_entries;
    /* relabelled versions: 3 as 2, 2 as 1, with header sizes to match */
    memcpy(bad, v3, n3);
    put16(bad + 8, 2);
    put32(bad + 12, 224);
    reseal(bad, n3);
    viv(ss_image_open(bad, n3, &im), SS_EIMG_LAYOUT, "version 3 relabelled 2");
    memcpy(bad, v2, n2);
    put16(bad + 8, 1);
    put32(bad + 12, 160);
    reseal(bad, n2);
    viv(ss_image_open(bad, n2, &im), SS_EIMG_LAYOUT, "version 2 relabelled 1");
    /* d_min, d_max not those of the keys */
    memcpy(bad, v2, n2);
    put_f32(bad + 184, 30.0f);
    reseal(bad, n2);
    viv(ss_image_open(bad, n2, &im), SS_EIMG_HEADER, "d_max not the keys' angle");
    memcpy(bad, v2, n2);
    put_f32(bad + 180, 1.0f);
    reseal(bad, n2);
    viv(ss_image_open(bad, n2, &im), SS_EIMG_HEADER, "d_min not the keys' angle");
    /* ids and magnitudes */
    uint32_t off_stars = get32(v1 + 36), off_ids = get32(v1 + 40);
    const unsigned char zero8[8] = {0}, ones8[8] = {255, 255, 255, 255, 255, 255, 255, 255};
    memcpy(bad, v1, n1);
    memcpy(bad + off_ids + 8 * 5, zero8, 8);
    reseal(bad, n1);
    viv(ss_image_open(bad, n1, &im), SS_EIMG_STARS, "an id of 0");
    memcpy(bad, v1, n1);
    memcpy(bad + off_ids + 8 * 5, ones8, 8);
    reseal(bad, n1);
    viv(ss_image_open(bad, n1, &im), SS_EIMG_STARS, "an id of 2^64 - 1");
    memcpy(bad, v1, n1);
    put16(bad + off_stars + 16 * 7 + 12, 0x8000);
    reseal(bad, n1);
    viv(ss_image_open(bad, n1, &im), SS_EIMG_STARS, "a magnitude of -32.768");
    { /* two records of one cell swapped: the cell out of (magnitude, id) order */
        uint32_t off_cells = get32(v1 + 32), k = 0;
        while (get32(v1 + off_cells + 4 * (k + 1)) - get32(v1 + off_cells + 4 * k) < 2) k++;
        uint32_t s = get32(v1 + off_cells + 4 * k);
        memcpy(bad, v1, n1);
        memcpy(bad + off_stars + 16 * s, v1 + off_stars + 16 * (s + 1), 16);
        memcpy(bad + off_stars + 16 * (s + 1), v1 + off_stars + 16 * s, 16);
        memcpy(bad + off_ids + 8 * s, v1 + off_ids + 8 * (s + 1), 8);
        memcpy(bad + off_ids + 8 * (s + 1), v1 + off_ids + 8 * s, 8);
        reseal(bad, n1);
        viv(ss_image_open(bad, n1, &im), SS_EIMG_STARS, "a cell out of (magnitude, id) order");
        memcpy(bad, v1, n1); /* one star twice: a record and its id repeated in its cell */
        memcpy(bad + off_stars + 16 * (s + 1), v1 + off_stars + 16 * s, 16);
        memcpy(bad + off_ids + 8 * (s + 1), v1 + off_ids + 8 * s, 8);
        reseal(bad, n1);
        int st = ss_image_open(bad, n1, &im);
        viv(st == SS_EIMG_STARS, 1, "a cell's id repeated");
    }
    { /* padding between the cell table and the stars not zero */
        uint32_t off_cells = get32(v1 + 32), cells_end = off_cells + 4 * (get32(v1 + 24) + 1);
        if (cells_end < off_stars) {
            memcpy(bad, v1, n1);
            bad[cells_end] = 1;
            reseal(bad, n1);
            viv(ss_image_open(bad, n1, &im), SS_EIMG_LAYOUT, "padding not zero");
        }
    }
    int64_t first, last;
    viv(ss_image_open(v2, n2, &im), SS_OK, "version 2 opens");
    viv(ss_image_pair_range(&im, -1.0, 5.0, &first, &last), SS_EDOMAIN, "a pair range below 0 deg");
    viv(ss_image_pair_range(&im, 5.0, 181.0, &first, &last), SS_EDOMAIN, "a pair range past 180 deg");
    viv(ss_image_pair_range(&im, 0.0, 180.0, &first, &last), SS_OK, "the whole pair range");
    viv(last - first, im.n_pairs, "the whole range holds every pair");
}


static void t_identify_bounded(void)
{
    /* the work bound holds for every input: a camera past the search's range is refused, and the most
     * costly search the parameters allow (every pattern star, a million triads and pyramids, centroids of
     * random places) stops at SS_LIS_MAX_STEPS: counted, not timed */
    static unsigned char img[1 << 18];
    size_t n = read_corpus("tests/data/nav_v45_pairs.img", img, sizeof img);
    ss_image im;
    viv(ss_image_open(img, n, &im), SS_OK, "the matcher's image");
    ss_lis_params p;
    ss_lis_defaults(&p);
    ss_camera cam = {1024, 1024, 512.0 / tan(7.5 * SS_DEG2RAD), 0.0, 0.0, 0.0, 0.0};
    static double x[SS_LIS_MAX_CENTROIDS], y[SS_LIS_MAX_CENTROIDS];
    static int64_t record[SS_LIS_MAX_CENTROIDS], work[10000000];
    for (int k = 0; k < SS_LIS_MAX_CENTROIDS; k++) x[k] = 1024.0 * urand() - 512.0, y[k] = 1024.0 * urand() - 512.0;
    ss_lis_result r;
    ss_camera badc = cam;
    badc.focal_px = 1e-300;
    viv(ss_identify_lis(&im, &badc, &p, 40, x, y, record, &r, work, 8000000), SS_EDOMAIN, "a focal length of 1e-300 px");
    viv(ss_lis_work_size(&im, &badc, &p) == 0, 1, "no work size for it");
    badc = cam;
    badc.width_px = badc.height_px = 16;
    badc.focal_px = 8.0; /* 16 px across 90 deg: 7 deg pixels */
    viv(ss_identify_lis(&im, &badc, &p, 40, x, y, record, &r, work, 8000000), SS_EDOMAIN, "16 px across 90 deg");
    badc = cam;
    badc.width_px = badc.height_px = 1;
    badc.focal_px = 0.5 / tan(7.5 * SS_DEG2RAD);
    viv(ss_identify_lis(&im, &badc, &p, 40, x, y, record, &r, work, 8000000), SS_EDOMAIN, "1 px across 15 deg");
    ss_lis_params bad = p;
    bad.tolerance_px = 1e6;
    viv(ss_identify_lis(&im, &cam, &bad, 40, x, y, record, &r, work, 8000000), SS_EDOMAIN, "an angle tolerance of 1e6 px");
    p.pattern_stars = p.deep_pattern_stars = SS_LIS_MAX_PATTERN;
    p.max_triads = p.max_pyramids = 1000000;
    p.focal_tolerance[0] = 0.001;
    p.focal_tolerance[1] = 0.001;
    p.tolerance_px = 16.0; /* windows as wide as 4 px and a focal tolerance of 0.01 made, and a scale check
                              as loose: most pyramids reach verification */
    p.centroid_noise_px = 1.0;
    p.noise_steps = 1;
    int64_t ws = ss_lis_work_size(&im, &cam, &p);
    viv(ws > 0 && ws <= 26000000, 1, "its work size: at most 26 M entries (200 MB)");
    int64_t *big = malloc((size_t)ws * sizeof *big);
    if (!big) return;
    int st = ss_identify_lis(&im, &cam, &p, SS_LIS_MAX_CENTROIDS, x, y, record, &r, big, ws);
    free(big);
    viv(st == SS_OK || st == SS_ETRUNC, 1, "the costliest search ends");
    viv(r.steps > SS_LIS_MAX_STEPS / 2 && r.steps <= SS_LIS_MAX_STEPS, 1, "its steps: up to the bound, not past it");
    viv(r.solved, 0, "random centroids: not solved");
}


/* ---- the camera, stars from pixels, and pixels to attitude ---- */

static void t_ss_camera(void)
{
    ss_camera c = {1024, 768, 5000.0, 12.0, -8.0, 0.1, 0.0};
    viv(ss_camera_check(&c), SS_OK, "a camera with a principal point and k1");
    double x[5] = {0.0, 511.0, -500.0, 300.0, -1.0}, y[5] = {0.0, 383.0, 380.0, -200.0, 7.0}, xp[5], yp[5], xb[5], yb[5];
    viv(ss_camera_undistort(&c, 5, x, y, xp, yp), SS_OK, "undistort");
    viv(ss_camera_distort(&c, 5, xp, yp, xb, yb), SS_OK, "distort");
    double worst = 0.0;
    for (int k = 0; k < 5; k++) worst = fmax(worst, fmax(fabs(xb[k] - x[k]), fabs(yb[k] - y[k])));
    vvd(worst, 0.0, 1e-9, "distort(undistort(p)) = p over the detector");
    vvd(xp[0], -12.0 * (1.0 - 0.1 * (144.0 + 64.0) / 25e6), 1e-7, "the image centre: the principal point's offset away, its distortion out");
    /* a corner star through k1 = 0.1: r = 0.126 in focal units, moved r^3 k1 f = 1 px */
    double r = hypot(511.0 - 12.0, 383.0 + 8.0) / 5000.0;
    vvd(hypot(xp[1] + 12.0 - 511.0, yp[1] - 8.0 - 383.0), 0.1 * r * r * r * 5000.0, 0.05, "the lens moves a corner star");
    ss_camera bad = c;
    bad.k1 = -1.0, bad.k2 = -10.0, bad.focal_px = 1000.0;
    viv(ss_camera_check(&bad), SS_EDOMAIN, "a lens folding back before the corner");
    bad = c, bad.cx_px = 600.0;
    viv(ss_camera_check(&bad), SS_EDOMAIN, "a principal point off the detector");
    bad = c, bad.width_px = 15;
    viv(ss_camera_check(&bad), SS_EDOMAIN, "a detector under 16 px");
    bad = c, bad.focal_px = NAN;
    viv(ss_camera_check(&bad), SS_EDOMAIN, "a NaN focal length");
    double nan_x = NAN;
    viv(ss_camera_undistort(&c, 1, &nan_x, y, xp, yp), SS_EDOMAIN, "a NaN pixel");
    viv(ss_camera_undistort(NULL, 1, x, y, xp, yp), SS_ENULL, "no camera");
}

/* The angles of rotations built by hand from a boresight and a roll (north towards east to the y axis). */
static void t_ss_attitude_angles(void)
{
    const double cases[4][3] = {{30.0, 45.0, 10.0}, {359.5, -80.0, 350.0}, {180.0, 0.0, 0.0}, {123.4, -41.9, 271.3}};
    for (int k = 0; k < 4; k++) {
        double a = cases[k][0] * SS_DEG2RAD, d = cases[k][1] * SS_DEG2RAD, q = cases[k][2] * SS_DEG2RAD;
        double b[3] = {cos(d) * cos(a), cos(d) * sin(a), sin(d)}, e[3] = {-sin(a), cos(a), 0.0};
        double n[3] = {b[1] * e[2] - b[2] * e[1], b[2] * e[0] - b[0] * e[2], b[0] * e[1] - b[1] * e[0]}, y[3], R[9];
        for (int i = 0; i < 3; i++) y[i] = cos(q) * n[i] + sin(q) * e[i];
        double x[3] = {y[1] * b[2] - y[2] * b[1], y[2] * b[0] - y[0] * b[2], y[0] * b[1] - y[1] * b[0]};
        for (int i = 0; i < 3; i++) R[i] = x[i], R[3 + i] = y[i], R[6 + i] = b[i];
        double ra, dec, roll;
        ss_attitude_angles(R, &ra, &dec, &roll);
        vvd(ra, cases[k][0], 1e-10, "the boresight's RA");
        vvd(dec, cases[k][1], 1e-10, "the boresight's Dec");
        vvd(roll, cases[k][2], 1e-10, "the roll");
    }
    double pole[9] = {0, 1, 0, -1, 0, 0, 0, 0, 1}, ra, dec, roll; /* boresight at the north pole */
    ss_attitude_angles(pole, &ra, &dec, &roll);
    vvd(dec, 90.0, 1e-12, "a boresight at the pole");
    vvd(ra >= 0.0 && ra < 360.0 && roll >= 0.0 && roll < 360.0, 1.0, 0, "its angles in range");
}

/* A frame of Gaussian stars (sigma px) at (col, row, flux) over a sky of 200 with deterministic noise of
 * RMS about 5. */
static void render(uint16_t *pix, int w, int h, const double *col, const double *row, const double *flux, int n,
                   double sigma)
{
    for (int64_t i = 0; i < (int64_t)w * h; i++) pix[i] = (uint16_t)(200.0 + 17.3 * (urand() - 0.5) + 0.5);
    for (int k = 0; k < n; k++) {
        int c0 = (int)floor(col[k]), r0 = (int)floor(row[k]);
        for (int r = r0 - 7; r <= r0 + 8; r++)
            for (int c = c0 - 7; c <= c0 + 8; c++) {
                if (r < 0 || c < 0 || r >= h || c >= w) continue;
                double dx = c - col[k], dy = r - row[k];
                double v = pix[r * w + c] + flux[k] / (2.0 * SS_PI * sigma * sigma) * exp(-(dx * dx + dy * dy) / (2.0 * sigma * sigma));
                pix[r * w + c] = (uint16_t)(v > 65535.0 ? 65535.0 : v);
            }
    }
}

static void t_ss_find_stars(void)
{
    enum { W = 300, H = 200 };
    static uint16_t pix[W * H];
    static int64_t work[1 << 19];
    double col[4] = {150.3, 40.7, 250.2, 90.5}, row[4] = {80.7, 30.2, 150.6, 170.1}, flux[4] = {20000, 8000, 40000, 3000};
    render(pix, W, H, col, row, flux, 4, 1.2);
    pix[100 * W + 200] = 9000;                                /* a hot pixel */
    for (int k = 0; k < 6; k++) pix[(60 + k) * W + 220] = 9000; /* a streak one pixel wide */
    ss_find_params p;
    ss_find_defaults(&p);
    int64_t ws = ss_find_work_size(W, H, &p);
    viv(ws > 0 && ws <= (1 << 19), 1, "the finder's work size");
    ss_star stars[10];
    ss_find_result r;
    viv(ss_find_stars(pix, SS_PIXEL_U16, W, H, W, &p, stars, 10, &r, work, ws), SS_OK, "find");
    viv(r.found, 4, "four stars, no hot pixel, no streak");
    int order[4] = {2, 0, 1, 3}; /* brightest first */
    double worst = 0.0;
    for (int k = 0; k < 4 && k < r.found; k++)
        worst = fmax(worst, hypot(stars[k].x_px - (col[order[k]] - (W - 1) / 2.0),
                                  stars[k].y_px - (row[order[k]] - (H - 1) / 2.0)));
    vvd(worst, 0.0, 0.05, "each where it is, to 0.05 px, brightest first");
    viv(r.rejected >= 2, 1, "the hot pixel and the streak counted as rejected");
    vvd(r.background, 200.0, 2.0, "the background");
    /* the same pixels in 8 bits and as doubles give the same stars */
    static uint8_t p8[W * H];
    static double pd[W * H];
    for (int i = 0; i < W * H; i++) p8[i] = (uint8_t)(pix[i] / 64), pd[i] = pix[i];
    ss_star s2[10];
    ss_find_result r2;
    viv(ss_find_stars(pd, SS_PIXEL_F64, W, H, W, &p, s2, 10, &r2, work, ws), SS_OK, "find in doubles");
    viv(r2.found == r.found && fabs(s2[0].x_px - stars[0].x_px) < 1e-6, 1, "doubles: the same stars");
    /* doubles times any factor, plus any offset: the same stars, their numbers in the frame's units */
    const double scales[5][2] = {{1e35, 0.0}, {1e300, 0.0}, {1e-300, 0.0}, {1.0, 1e15}, {-1.0, 0.0}};
    for (int c = 0; c < 5; c++) {
        static double ps[W * H];
        for (int i = 0; i < W * H; i++) ps[i] = fabs(scales[c][0]) * pix[i] + scales[c][1];
        ss_star s3[10];
        ss_find_result r3;
        viv(ss_find_stars(ps, SS_PIXEL_F64, W, H, W, &p, s3, 10, &r3, work, ws), SS_OK, "find in scaled doubles");
        int same = r3.found == r.found;
        for (int k = 0; same && k < r.found; k++)
            same = fabs(s3[k].x_px - stars[k].x_px) < 1e-6 && fabs(s3[k].y_px - stars[k].y_px) < 1e-6 &&
                   fabs(s3[k].flux / (fabs(scales[c][0]) * stars[k].flux) - 1.0) < 1e-6;
        viv(same, 1, "scaled doubles: the same stars and fluxes");
        double want = fabs(scales[c][0]) * r2.background + scales[c][1]; /* to the rounding of its units */
        vvd(r3.background, want, 1e-15 * fabs(want) + 1e-9 * fabs(scales[c][0] * r2.background), "... and background");
    }
    for (int i = 0; i < W * H; i++) pd[i] = 1e290 * pix[i]; /* a star whose light is past the largest double */
    for (int dy = 0; dy < 5; dy++)
        for (int dx = 0; dx < 5; dx++) pd[(120 + dy) * W + 60 + dx] = 1.7e308;
    viv(ss_find_stars(pd, SS_PIXEL_F64, W, H, W, &p, s2, 10, &r2, work, ws), SS_EDOMAIN, "a flux no double holds");
    for (int i = 0; i < W * H; i++) pd[i] = pix[i];
    pd[7 * W + 9] = NAN;
    viv(ss_find_stars(pd, SS_PIXEL_F64, W, H, W, &p, s2, 10, &r2, work, ws), SS_EDOMAIN, "a NaN pixel");
    viv(ss_find_stars(p8, SS_PIXEL_U8, W, H, W, &p, s2, 10, &r2, work, ws), SS_OK, "find in 8 bits");
    viv(r2.found >= 2 && fabs(s2[0].x_px - stars[0].x_px) < 0.2, 1, "8 bits: the bright stars where they are");
    /* bounds: capacity, work, sizes, types */
    viv(ss_find_stars(pix, SS_PIXEL_U16, W, H, W, &p, stars, 2, &r, work, ws), SS_OK, "capacity 2");
    viv(r.found, 2, "two kept: the brightest");
    viv(ss_find_stars(pix, SS_PIXEL_U16, W, H, W, &p, stars, 10, &r, work, ws - 1), SS_ETRUNC, "work too small");
    viv(ss_find_stars(pix, SS_PIXEL_U16, 15, H, 15, &p, stars, 10, &r, work, ws), SS_EDOMAIN, "15 px wide");
    viv(ss_find_stars(pix, 9, W, H, W, &p, stars, 10, &r, work, ws), SS_EDOMAIN, "an unknown pixel type");
    viv(ss_find_stars(pix, SS_PIXEL_U16, W, H, W - 1, &p, stars, 10, &r, work, ws), SS_EDOMAIN, "a short stride");
    ss_find_params bad = p;
    bad.threshold_sigma = NAN;
    viv(ss_find_stars(pix, SS_PIXEL_U16, W, H, W, &bad, stars, 10, &r, work, ws), SS_EDOMAIN, "a NaN threshold");
    viv(ss_find_stars(NULL, SS_PIXEL_U16, W, H, W, &p, stars, 10, &r, work, ws), SS_ENULL, "no pixels");
    /* a flat frame: nothing found, no failure */
    for (int i = 0; i < W * H; i++) pix[i] = 300;
    viv(ss_find_stars(pix, SS_PIXEL_U16, W, H, W, &p, stars, 10, &r, work, ws), SS_OK, "a flat frame");
    viv(r.found, 0, "... holds no star");
}

/* R (row-major, ICRS to camera) of a boresight and roll (docs/conventions.md). */
static void attitude_of(double ra_deg, double dec_deg, double roll_deg, double R[9])
{
    double a = ra_deg * SS_DEG2RAD, d = dec_deg * SS_DEG2RAD, r = roll_deg * SS_DEG2RAD;
    double z[3] = {cos(d) * cos(a), cos(d) * sin(a), sin(d)}, e[3] = {-sin(a), cos(a), 0.0};
    double n[3] = {z[1] * e[2] - z[2] * e[1], z[2] * e[0] - z[0] * e[2], z[0] * e[1] - z[1] * e[0]}, x[3], y[3];
    for (int k = 0; k < 3; k++) x[k] = cos(r) * e[k] - sin(r) * n[k], y[k] = sin(r) * e[k] + cos(r) * n[k];
    for (int k = 0; k < 3; k++) R[k] = x[k], R[3 + k] = y[k], R[6 + k] = z[k];
}

static void t_attitude_covariance(void)
{
    /* the image's stars in a 15 deg field, their pinhole pixels moved by a known +-s pattern: the inferred
     * noise is that pattern's, and the attitude's variances those of m stars at focal f (s^2 / (f^2 m) across
     * the boresight to a few per cent in so small a field, s^2 / (f^2 sum r^2) in roll) */
    static unsigned char img[1 << 16];
    size_t nb = read_corpus("fuzz/corpus/valid_l3_150_pairs.img", img, sizeof img);
    ss_image im;
    viv(ss_image_open(img, nb, &im), SS_OK, "the catalog image");
    ss_camera lens = {1024, 1024, 512.0 / tan(7.5 * SS_DEG2RAD), 0.0, 0.0, 0.0, 0.0};
    double R[9], x[64], y[64], s = 0.5, r2 = 0.0;
    attitude_of(83.8, -1.2, 30.0, R);
    int64_t cent[64], rec[64], m = 0;
    for (int64_t k = 0; k < im.n_stars && m < 64; k++) {
        double v[3], c[3];
        ss_image_star(&im, k, NULL, v, NULL, NULL);
        for (int q = 0; q < 3; q++) c[q] = R[3 * q] * v[0] + R[3 * q + 1] * v[1] + R[3 * q + 2] * v[2];
        double px, py;
        if (!ss_camera_sees(&lens, c, 0.0, &px, &py)) continue;
        x[m] = px + ((m & 1) ? s : -s), y[m] = py + ((m & 2) ? s : -s);
        r2 += px * px + py * py;
        cent[m] = m, rec[m] = k, m++;
    }
    viv(m >= 6, 1, "the field holds 6 stars or more");
    double cov[9], noise;
    viv(ss_attitude_covariance(&im, &lens, -1, R, m, cent, rec, m, x, y, cov, &noise), SS_OK, "covariance");
    double var = s * s * (2.0 * m) / (2.0 * m - 3.0), f = lens.focal_px;
    vvd(noise, sqrt(var), 0.02 * s, "the noise the residuals give");
    vvd(sqrt(cov[0]) * f * sqrt((double)m), sqrt(var), 0.1 * sqrt(var), "across the boresight, x");
    vvd(sqrt(cov[4]) * f * sqrt((double)m), sqrt(var), 0.1 * sqrt(var), "across the boresight, y");
    vvd(sqrt(cov[8]) * sqrt(r2), sqrt(var), 0.15 * sqrt(var), "roll");
    viv(cov[1] == cov[3] && cov[2] == cov[6] && cov[5] == cov[7], 1, "symmetric");
    double cf[9];
    viv(ss_attitude_covariance(&im, &lens, 0, R, m, cent, rec, m, x, y, cf, &noise), SS_OK, "with the focal length");
    viv(cf[0] >= cov[0] && cf[4] >= cov[4] && cf[8] >= cov[8], 1, "a free focal length only adds uncertainty");
    /* bad input: a status, the covariance zero */
    viv(ss_attitude_covariance(&im, &lens, 3, R, m, cent, rec, m, x, y, cov, &noise), SS_EDOMAIN, "terms 3");
    viv(cov[0] == 0.0 && noise == 0.0, 1, "zero when refused");
    viv(ss_attitude_covariance(&im, &lens, -1, R, 1, cent, rec, m, x, y, cov, &noise), SS_EDOMAIN, "one star");
    cent[0] = m;
    viv(ss_attitude_covariance(&im, &lens, -1, R, m, cent, rec, m, x, y, cov, &noise), SS_EDOMAIN,
        "a centroid past the n given");
    cent[0] = 0, rec[0] = im.n_stars;
    viv(ss_attitude_covariance(&im, &lens, -1, R, m, cent, rec, m, x, y, cov, &noise), SS_EDOMAIN, "a record past");
    rec[0] = 0, x[0] = NAN;
    viv(ss_attitude_covariance(&im, &lens, -1, R, m, cent, rec, m, x, y, cov, &noise), SS_EDOMAIN, "a NaN centroid");
    viv(ss_attitude_covariance(&im, &lens, -1, R, m, cent, NULL, m, x, y, cov, &noise), SS_ENULL, "no records");
    viv(ss_attitude_covariance(&im, &lens, -1, R, SS_LIS_MAX_CENTROIDS + 1, cent, rec, m, x, y, cov, &noise),
        SS_EDOMAIN, "more than the core's centroids");
}

static void t_ss_solve_pixels(void)
{
    /* the image's own stars seen through a camera with a principal point (+12, -8) px and k1 0.1, rendered
     * into 16-bit pixels: solved in one call, the attitude where it was drawn */
    static unsigned char img[1 << 16];
    size_t n = read_corpus("fuzz/corpus/valid_l3_150_pairs.img", img, sizeof img);
    ss_image im;
    viv(ss_image_open(img, n, &im), SS_OK, "the catalog image");
    enum { W = 1024, H = 1024 };
    static uint16_t pix[W * H];
    ss_camera cam = {W, H, 512.0 / tan(7.5 * SS_DEG2RAD), 12.0, -8.0, 0.1, 0.0};
    double R[9], ra0 = 83.8, dec0 = -1.2;
    attitude_of(ra0, dec0, 30.0, R);
    double col[256], row[256], flux[256];
    int ns = 0;
    for (int64_t k = 0; k < im.n_stars && ns < 256; k++) {
        double v[3], m, c[3];
        ss_image_star(&im, k, NULL, v, &m, NULL);
        for (int q = 0; q < 3; q++) c[q] = R[3 * q] * v[0] + R[3 * q + 1] * v[1] + R[3 * q + 2] * v[2];
        if (c[2] <= 0.0) continue;
        double xp = cam.focal_px * c[0] / c[2], yp = cam.focal_px * c[1] / c[2], x, y;
        ss_camera_distort(&cam, 1, &xp, &yp, &x, &y);
        if (fabs(x) > W / 2.0 - 4 || fabs(y) > H / 2.0 - 4) continue;
        col[ns] = x + (W - 1) / 2.0, row[ns] = y + (H - 1) / 2.0, flux[ns] = 2e5 * pow(10.0, -0.4 * (m - 2.0));
        ns++;
    }
    viv(ns >= 6, 1, "the field holds 6 stars or more");
    render(pix, W, H, col, row, flux, ns, 1.2);
    ss_solve_params p;
    ss_solve_defaults(&p);
    p.camera = cam;
    int64_t ws = ss_solve_work_size(&im, &p);
    static int64_t work[12000000];
    viv(ws > 0 && ws <= 12000000, 1, "the pipeline's work size");
    static ss_star stars[64];
    static int64_t record[64];
    ss_solve_result r;
    viv(ss_solve_pixels(&im, &p, pix, SS_PIXEL_U16, W, H, W, stars, 64, record, &r, work, ws), SS_OK, "solve");
    viv(r.solved, 1, "solved from its pixels");
    double ra, dec;
    ra = atan2(r.R[7], r.R[6]) * SS_RAD2DEG, dec = asin(r.R[8]) * SS_RAD2DEG;
    ra = ra < 0 ? ra + 360.0 : ra;
    vvd(sep_deg(ra, dec, ra0, dec0) * 3600.0, 0.0, 5.0, "the principal axis within 5 arcsec");
    viv(r.matches >= ns - 1, 1, "nearly every star identified");
    /* the same pixels as a pinhole camera, its lens fitted per frame: the focal length found, k1 as drawn */
    p.camera.cx_px = p.camera.cy_px = p.camera.k1 = 0.0;
    p.refit_terms = 1;
    p.lis.focal_tolerance[0] = 0.02, p.lis.n_passes = 1;
    ws = ss_solve_work_size(&im, &p);
    viv(ss_solve_pixels(&im, &p, pix, SS_PIXEL_U16, W, H, W, stars, 64, record, &r, work, ws), SS_OK, "solve, fit");
    viv(r.solved, 1, "solved as a pinhole with the lens fitted");
    vvd(r.focal_px / cam.focal_px, 1.0, 2e-3, "its focal length");
    /* bad input: its status, no crash */
    viv(ss_solve_pixels(&im, &p, pix, SS_PIXEL_U16, W - 1, H, W, stars, 64, record, &r, work, ws), SS_EDOMAIN,
        "pixels not of the camera's size");
    viv(ss_solve_pixels(&im, &p, pix, SS_PIXEL_U16, W, H, W, stars, 64, record, &r, work, ws / 4), SS_ETRUNC,
        "work too small");
    p.refit_terms = 3;
    viv(ss_solve_pixels(&im, &p, pix, SS_PIXEL_U16, W, H, W, stars, 64, record, &r, work, ws), SS_EDOMAIN,
        "refit terms 3");
    viv(ss_solve_pixels(&im, &p, NULL, SS_PIXEL_U16, W, H, W, stars, 64, record, &r, work, ws), SS_ENULL, "no pixels");
}


static void wr32le(unsigned char *p, uint32_t v)
{
    for (int k = 0; k < 4; k++) p[k] = (unsigned char)(v >> (8 * k));
}

static void wrf32le(unsigned char *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    wr32le(p, u);
}

/* A flight image of the corpus's parts: header, navigation image, tier, pattern table (each 8-aligned), CRC. */
static size_t flight_of(unsigned char *out, const unsigned char *nav, size_t n_nav, const unsigned char *tier,
                        size_t n_tier, const uint32_t *table, int bits, int run, int count, float lo, float hi)
{
    size_t at = 64, tier_off = 0, pat_off = 0;
    memset(out, 0, 64);
    memcpy(out + at, nav, n_nav);
    at += n_nav;
    if (tier) {
        tier_off = (at + 7) & ~(size_t)7;
        memset(out + at, 0, tier_off - at);
        memcpy(out + tier_off, tier, n_tier);
        at = tier_off + n_tier;
    }
    if (table) {
        pat_off = (at + 7) & ~(size_t)7;
        memset(out + at, 0, pat_off - at);
        memcpy(out + pat_off, table, (size_t)20 << bits);
        at = pat_off + ((size_t)20 << bits);
    }
    size_t size = at + 4;
    memcpy(out, SS_FLIGHT_MAGIC, 8);
    out[8] = SS_FLIGHT_VERSION, out[9] = 0, out[10] = 0xff, out[11] = 0xfe;
    wr32le(out + 12, 64), wr32le(out + 16, (uint32_t)size), wr32le(out + 20, 64), wr32le(out + 24, (uint32_t)n_nav);
    wr32le(out + 28, (uint32_t)tier_off), wr32le(out + 32, tier ? (uint32_t)n_tier : 0);
    wr32le(out + 36, (uint32_t)pat_off), wr32le(out + 40, table ? (uint32_t)bits : 0);
    wr32le(out + 44, table ? (uint32_t)run : 0), wr32le(out + 48, table ? (uint32_t)count : 0);
    wrf32le(out + 52, lo), wrf32le(out + 56, hi), wrf32le(out + 60, tier ? 7.5f : 0.0f);
    wr32le(out + at, ss_crc32(out, at));
    return size;
}

/* The verification tier (ss_tier_attach, ss_image_verify_cone, records past n_stars) and the flight image
 * (ss_flight_open) on the corpus's images: the 150-star image with pairs, the same stars as a version-1 tier. */
static void t_tier_and_flight(void)
{
    static unsigned char v1[1 << 16], v2[1 << 20], moved[1 << 16], buf[(1 << 20) + (1 << 16) + 8192];
    static uint32_t table[5 << 8];
    size_t n1 = read_corpus("fuzz/corpus/valid_l3_150.img", v1, sizeof v1);
    size_t n2 = read_corpus("fuzz/corpus/valid_l3_150_pairs.img", v2, sizeof v2);
    size_t nt = read_corpus("fuzz/corpus_patterns/l3_150_9.5-17.5.bin", (unsigned char *)table, sizeof table);
    if (!n1 || !n2 || nt != sizeof table) return;
    ss_image nav, tier, other;
    viv(ss_image_open(v2, n2, &nav), SS_OK, "tier: the navigation image");
    viv(ss_image_open(v1, n1, &tier), SS_OK, "tier: the tier image");
    viv(nav.tier == NULL, 1, "an opened image has no tier");
    viv(ss_tier_attach(&nav, NULL), SS_ENULL, "no tier: SS_ENULL");
    viv(ss_tier_attach(&nav, &nav), SS_EDOMAIN, "an image is not its own tier");
    viv(ss_tier_attach(&nav, &tier), SS_OK, "the tier attached");
    viv(nav.tier == &tier, 1, "img->tier set");
    other = nav;
    viv(ss_tier_attach(&tier, &other), SS_EDOMAIN, "a tier with a tier of its own is refused");
    /* another epoch: the tier's header moved to 2016.0, its CRC made again */
    memcpy(moved, v1, n1);
    double e = 2016.0;
    uint64_t u;
    memcpy(&u, &e, sizeof u);
    for (int k = 0; k < 8; k++) moved[48 + k] = (unsigned char)(u >> (8 * k));
    wr32le(moved + n1 - 4, ss_crc32(moved, n1 - 4));
    viv(ss_image_open(moved, n1, &other), SS_OK, "the tier at J2016 opens");
    ss_image plain;
    viv(ss_image_open(v2, n2, &plain), SS_OK, "the navigation image again");
    viv(ss_tier_attach(&plain, &other), SS_EDOMAIN, "a tier at another epoch is refused");
    /* records past n_stars are the tier's */
    uint64_t id_a = 0, id_b = 0;
    double xa[3], xb[3], ma = 0, mb = 0;
    viv(ss_image_star(&nav, (int64_t)nav.n_stars + 7, &id_a, xa, &ma, NULL), SS_OK, "record n + 7");
    viv(ss_image_star(&tier, 7, &id_b, xb, &mb, NULL), SS_OK, "the tier's record 7");
    viv(id_a == id_b && xa[0] == xb[0] && xa[2] == xb[2] && ma == mb, 1, "are one star");
    viv(ss_image_star(&nav, (int64_t)nav.n_stars + tier.n_stars, NULL, xa, NULL, NULL), SS_EDOMAIN,
        "past the tier: SS_EDOMAIN");
    viv(ss_image_star(&plain, (int64_t)plain.n_stars, NULL, xa, NULL, NULL), SS_EDOMAIN,
        "record n without a tier: SS_EDOMAIN");
    /* the verification cone: the image's cone, then the tier's numbered after it */
    static int64_t all[1024], own[1024], more[1024];
    int ok = 1;
    for (int t = 0; t < 40; t++) {
        double ra = fmod(37.0 * t + 11.0, 360.0), dec = -80.0 + 4.0 * t, r = 5.0 + (t % 5) * 6.0;
        int64_t na = 0, no = 0, nm = 0;
        int sa = ss_image_verify_cone(&nav, ra, dec, r, all, 1024, &na);
        int so = ss_image_cone(&plain, ra, dec, r, own, 1024, &no);
        int sm = ss_image_cone(&tier, ra, dec, r, more, 1024, &nm);
        ok &= sa == SS_OK && so == SS_OK && sm == SS_OK && na == no + nm;
        for (int64_t k = 0; ok && k < no; k++) ok &= all[k] == own[k];
        for (int64_t k = 0; ok && k < nm; k++) ok &= all[no + k] == more[k] + (int64_t)nav.n_stars;
        int64_t nc = 0;
        if (no + nm > 2) { /* past capacity: SS_ETRUNC with the whole count */
            int st = ss_image_verify_cone(&nav, ra, dec, r, all, no + nm - 1, &nc);
            ok &= st == SS_ETRUNC && nc == no + nm;
        }
    }
    viv(ok, 1, "verify cone = the image's cone, then the tier's after n_stars (40 cones), SS_ETRUNC past capacity");
    int64_t cnt = 0;
    viv(ss_image_verify_cone(&nav, 10.0, 95.0, 5.0, all, 1024, &cnt), SS_EDOMAIN, "a bad centre: SS_EDOMAIN");

    /* the flight image: its navigation image at the field of the search the writer makes for 9.5 .. 17.5 deg,
     * whose focal length is the mean of the two ends' (f ~ 1 / tan(F / 2)), the header's range tied to it */
    static unsigned char v2r[1 << 20];
    memcpy(v2r, v2, n2);
    double c_mid = 0.5 * (1.0 / tan(9.5 * SS_DEG2RAD / 2.0) + 1.0 / tan(17.5 * SS_DEG2RAD / 2.0));
    float f_mid = (float)(2.0 * atan(1.0 / c_mid) * SS_RAD2DEG); /* 12.32 deg */
    wrf32le(v2r + 56, f_mid), wrf32le(v2r + 60, f_mid);
    wr32le(v2r + n2 - 4, ss_crc32(v2r, n2 - 4));
    ss_flight fl;
    size_t n = flight_of(buf, v2, n2, v1, n1, table, 8, 2, 97, 9.5f, 17.5f);
    viv(ss_flight_open(buf, n, &fl), SS_EIMG_HEADER, "flight: a range whose mean is not the navigation image's field");
    /* headers its writer never makes: each field within what the writer writes */
    const float ranges[4][2] = {{1e-45f, 1e-45f}, {0.05f, 0.05f}, {0.1f, 90.0f}, {15.0f, 30.0f}};
    for (int c = 0; c < 4; c++) {
        static unsigned char v2c[1 << 20];
        memcpy(v2c, v2, n2);
        double cm = 0.5 * (1.0 / tan((double)ranges[c][0] * SS_DEG2RAD / 2.0) +
                           1.0 / tan((double)ranges[c][1] * SS_DEG2RAD / 2.0));
        float fm = (float)(2.0 * atan(1.0 / cm) * SS_RAD2DEG);
        wrf32le(v2c + 56, fm), wrf32le(v2c + 60, fm);
        wr32le(v2c + n2 - 4, ss_crc32(v2c, n2 - 4));
        n = flight_of(buf, v2c, n2, NULL, 0, NULL, 0, 0, 0, ranges[c][0], ranges[c][1]);
        int st = ss_flight_open(buf, n, &fl);
        /* under 0.1 deg; wider than one search spans; a range past the band search with no table */
        viv(st, SS_EIMG_HEADER, "flight: a range no writer writes");
    }
    {
        static unsigned char v2c[1 << 20]; /* a table for 9.5 .. 17.5 under a header for 40 .. 61 */
        memcpy(v2c, v2, n2);
        double cm = 0.5 * (1.0 / tan(40.0 * SS_DEG2RAD / 2.0) + 1.0 / tan(61.0 * SS_DEG2RAD / 2.0));
        float fm = (float)(2.0 * atan(1.0 / cm) * SS_RAD2DEG);
        wrf32le(v2c + 56, fm), wrf32le(v2c + 60, fm);
        wr32le(v2c + n2 - 4, ss_crc32(v2c, n2 - 4));
        n = flight_of(buf, v2c, n2, v1, n1, table, 8, 2, 97, 40.0f, 61.0f);
        viv(ss_flight_open(buf, n, &fl), SS_EIMG_PATTERNS, "flight: a table for another range");
        n = flight_of(buf, v2r, n2, NULL, 0, NULL, 0, 0, 0, 9.5f, 17.5f);
        viv(ss_flight_open(buf, n, &fl), SS_EIMG_HEADER, "flight: a range past the band search without a table");
    }
    n = flight_of(buf, v2r, n2, v1, n1, table, 8, 2, 97, 9.5f, 17.5f);
    viv(ss_flight_open(buf, n, &fl), SS_OK, "flight: opened");
    viv(fl.nav.tier == &fl.tier && fl.nav.patterns == &fl.patterns, 1, "flight: tier and table attached");
    viv(fl.tier.n_stars == tier.n_stars && fl.patterns.patterns == 97 && fl.size == n, 1, "flight: its parts");
    vvd(fl.fov_min_deg, 9.5, 0.0, "flight: narrowest field");
    vvd(fl.fov_max_deg, 17.5, 0.0, "flight: widest field");
    vvd(fl.tier_mag_limit, 7.5, 0.0, "flight: the tier's depth");
    double f_search = 0.0, t_search = 0.0;
    viv(ss_flight_search(&fl, 1024, &f_search, &t_search), SS_OK, "flight: its search");
    /* starsieve.camera.focal_range(*fields_as_share(9.5, 17.5), 1024) */
    vvd(f_search, 4744.122021606301, 1e-9 * 4744.0, "flight: the search's focal length");
    vvd(t_search, 0.2988128467917769, 1e-12, "flight: its tolerance, spanning 9.5 .. 17.5 deg");
    viv(ss_flight_search(&fl, 0, &f_search, &t_search), SS_EDOMAIN, "flight: a detector of 0 px");
    const float depths[4] = {-5.0f, 1e30f, -2.5f, 1.0f}; /* out of a record's range, or brighter than a tier star */
    for (int c = 0; c < 4; c++) {
        n = flight_of(buf, v2r, n2, v1, n1, table, 8, 2, 97, 9.5f, 17.5f);
        wrf32le(buf + 60, depths[c]);
        wr32le(buf + n - 4, ss_crc32(buf, n - 4));
        viv(ss_flight_open(buf, n, &fl), SS_EIMG_HEADER, "flight: a tier depth no writer writes");
    }
    n = flight_of(buf, v2, n2, NULL, 0, NULL, 0, 0, 0, 15.0f, 15.0f);
    viv(ss_flight_open(buf, n, &fl), SS_OK, "flight: navigation image alone");
    viv(fl.nav.tier == NULL && fl.nav.patterns == NULL, 1, "flight: nothing attached");
    n = flight_of(buf, v1, n1, NULL, 0, NULL, 0, 0, 0, 15.0f, 15.0f);
    viv(ss_flight_open(buf, n, &fl), SS_EIMG_LAYOUT, "flight: a navigation image without pairs");
    n = flight_of(buf, v2r, n2, v1, n1, table, 8, 2, 96, 9.5f, 17.5f);
    viv(ss_flight_open(buf, n, &fl), SS_EIMG_PATTERNS, "flight: a pattern count not its own");
    n = flight_of(buf, v2, n2, moved, n1, NULL, 0, 0, 0, 15.0f, 15.0f);
    viv(ss_flight_open(buf, n, &fl), SS_EDOMAIN, "flight: a tier at another epoch");
    n = flight_of(buf, v2r, n2, v1, n1, table, 8, 2, 97, 17.5f, 9.5f);
    viv(ss_flight_open(buf, n, &fl), SS_EIMG_HEADER, "flight: a range that runs backwards");
    n = flight_of(buf, v2r, n2, v1, n1, table, 8, 2, 97, 9.5f, 17.5f);
    viv(ss_flight_open(buf, n - 1, &fl), SS_EIMG_TRUNC, "flight: one byte short");
    viv(ss_flight_open(buf, n + 1, &fl), SS_EIMG_TRAILING, "flight: one byte more");
    buf[64 + 100] ^= 1;
    viv(ss_flight_open(buf, n, &fl), SS_EIMG_CRC, "flight: a flipped bit");
    buf[64 + 100] ^= 1;
    wr32le(buf + 28, 64 + (uint32_t)n2 + 8); /* the tier one word later than its place */
    wr32le(buf + n - 4, ss_crc32(buf, n - 4));
    viv(ss_flight_open(buf, n, &fl), SS_EIMG_LAYOUT, "flight: a part off its place");
    viv(fl.nav.data == NULL && fl.size == 0, 1, "flight: zeroed when refused");
    viv(ss_flight_open(NULL, n, &fl), SS_ENULL, "flight: no buffer");
    memcpy(buf, "SSNAVIMG", 8);
    viv(ss_flight_open(buf, n, &fl), SS_EIMG_MAGIC, "flight: a catalog image is not a flight image");
    /* every truncation and every single-byte change of the header: refused or opened, never read outside */
    n = flight_of(buf, v2r, n2, v1, n1, table, 8, 2, 97, 9.5f, 17.5f);
    int refused = 0;
    for (size_t k = 0; k < 64; k++) {
        unsigned char keep = buf[k];
        buf[k] ^= 0x5a;
        wr32le(buf + n - 4, ss_crc32(buf, n - 4));
        int st = ss_flight_open(buf, n, &fl);
        refused += st != SS_OK;
        if (st == SS_OK && !(k == 44 || (k >= 52 && k < 64))) printf("FAIL flight: header byte %d changed opens\n", (int)k);
        buf[k] = keep;
    }
    wr32le(buf + n - 4, ss_crc32(buf, n - 4));
    /* all but the run's low byte (a longer run only searches further) and the floats' bytes that keep them
     * in range (a range, a depth) */
    viv(refused >= 44, 1, "flight: a changed header byte is refused, but for a run and the floats");
    int truncs = 0, tries = 0;
    for (size_t len = 0; len < n; len += 997, tries++) truncs += ss_flight_open(buf, len, &fl) == SS_EIMG_TRUNC;
    viv(truncs, tries, "flight: every truncation is SS_EIMG_TRUNC");
    viv(ss_flight_open(buf, n, &fl), SS_OK, "flight: opened again");
}


/* The gated one-to-one match (ss_match.c) on a hand-made frame: nearest first, each centroid and star once,
 * the gate of 4 median residuals (floor 2 px), the ambiguity rule, the named RMS, the candidates' bound. */
static void t_ss_match(void)
{
    /* five centroids; stars at known offsets: 0.3, 0.4, 0.5, 0.6 px, and centroid 4 is 9 px from star 4 */
    double x[5] = {0, 100, 200, 300, 400}, y[5] = {0, 0, 0, 0, 0};
    double px[6] = {0.3, 100, 200.5, 300, 409, 100.8}, py[6] = {0, 0.4, 0, 0.6, 0, 0};
    int64_t cand[64], mc[SS_LIS_MAX_CENTROIDS], mp[SS_LIS_MAX_CENTROIDS];
    double cand_d2[64], resid[SS_LIS_MAX_CENTROIDS], sorted[SS_LIS_MAX_CENTROIDS];
    ss_match_work w = {cand, cand_d2, 64, resid, sorted};
    ss_match_fit fit;
    /* star 5 (0.8 px from centroid 1) loses centroid 1 to star 1 (0.4 px): one to one, nearest first */
    viv(ss_match_gated(&w, 5, x, y, 6, px, py, 10.0, 0, mc, mp, &fit), SS_OK, "match: status");
    viv(fit.n, 4, "match: the 9 px neighbour is past the gate (4 x median 0.5 = 2 px floor)");
    int ok = 1;
    int64_t want_c[4] = {0, 1, 2, 3}, want_p[4] = {0, 1, 2, 3};
    for (int t = 0; t < 4; t++) ok &= mc[t] == want_c[t] && mp[t] == want_p[t];
    viv(ok, 1, "match: the nearest star of each centroid, nearest first");
    vvd(fit.gate_px, 2.0, 1e-12, "match: the gate's floor");
    double radial = sqrt((0.09 + 0.16 + 0.25 + 0.36) / 4.0);
    vvd(fit.rms_radial_px, radial, 1e-12, "match: radial RMS");
    vvd(fit.rms_axis_px, radial / sqrt(2.0), 1e-12, "match: per-axis RMS");
    /* with the ambiguity rule: no star has a second centroid within the spread (4 x 0.45 = 1.8 px): all kept */
    viv(ss_match_gated(&w, 5, x, y, 6, px, py, 10.0, 1, mc, mp, &fit), SS_OK, "ambiguity: status");
    viv(fit.n, 4, "ambiguity: no star two centroids could be");
    /* a centroid 1.2 px from star 2 beside its own: star 2 is ambiguous and goes */
    double x2[6] = {0, 100, 200, 300, 400, 201.2}, y2[6] = {0, 0, 0, 0, 0, 0};
    viv(ss_match_gated(&w, 6, x2, y2, 6, px, py, 10.0, 1, mc, mp, &fit), SS_OK, "ambiguous: status");
    ok = 1;
    for (int64_t t = 0; t < fit.n; t++) ok &= mp[t] != 2;
    viv(ok && fit.n == 3, 1, "ambiguous: star 2 dropped, the other three kept");
    /* a larger spread: the gate is 4 median residuals, not the floor */
    double px3[4] = {1, 101, 203, 306}, py3[4] = {0, 0, 0, 0};
    viv(ss_match_gated(&w, 4, x, y, 4, px3, py3, 10.0, 0, mc, mp, &fit), SS_OK, "gate: status");
    vvd(fit.gate_px, 4.0 * 2.0, 1e-12, "gate: 4 x the median of 1, 1, 3, 6");
    viv(fit.n, 4, "gate: 6 px is inside 8 px");
    /* the candidates' bound: 2 slots, 4 pairs within reach: SS_ETRUNC, the first two matched */
    ss_match_work small = {cand, cand_d2, 2, resid, sorted};
    viv(ss_match_gated(&small, 4, x, y, 4, px3, py3, 10.0, 0, mc, mp, &fit), SS_ETRUNC, "bound: SS_ETRUNC");
    viv(fit.n, 2, "bound: the candidates taken are matched");
    /* no candidates: nothing, an empty fit */
    viv(ss_match_gated(&w, 4, x, y, 4, px3, py3, 0.5, 0, mc, mp, &fit), SS_OK, "none: status");
    viv(fit.n, 0, "none: no match");
    vvd(fit.rms_radial_px, 0.0, 0.0, "none: RMS 0");
    /* against brute force: random frames, the greedy matching is one to one and each match is the nearest
     * free pair at its turn */
    for (int trial = 0; trial < 50; trial++) {
        double rx[20], ry[20], sx[30], sy[30];
        for (int i = 0; i < 20; i++) rx[i] = urand() * 100.0, ry[i] = urand() * 100.0;
        for (int k = 0; k < 30; k++) sx[k] = urand() * 100.0, sy[k] = urand() * 100.0;
        int64_t bc[640];
        double bd[640];
        ss_match_work wb = {bc, bd, 640, resid, sorted};
        int64_t n_cand = 0;
        ss_match_candidates(&wb, 20, rx, ry, 30, sx, sy, 12.0, &n_cand);
        int64_t m = ss_match_one_to_one(&wb, n_cand, 30, mc, mp);
        int used_c[20] = {0}, used_s[30] = {0}, good = 1;
        for (int64_t t = 0; t < m; t++) {
            /* no free pair (both unused so far) nearer than this one */
            double d2 = (rx[mc[t]] - sx[mp[t]]) * (rx[mc[t]] - sx[mp[t]]) + (ry[mc[t]] - sy[mp[t]]) * (ry[mc[t]] - sy[mp[t]]);
            for (int i = 0; i < 20; i++)
                for (int k = 0; k < 30; k++) {
                    if (used_c[i] || used_s[k]) continue;
                    double e2 = (rx[i] - sx[k]) * (rx[i] - sx[k]) + (ry[i] - sy[k]) * (ry[i] - sy[k]);
                    if (e2 < d2) good = 0;
                }
            good &= !used_c[mc[t]] && !used_s[mp[t]] && fabs(resid[t] - sqrt(d2)) < 1e-12;
            used_c[mc[t]] = used_s[mp[t]] = 1;
        }
        for (int i = 0; i < 20; i++) /* and no free pair left within reach */
            for (int k = 0; k < 30; k++)
                if (!used_c[i] && !used_s[k] && (rx[i] - sx[k]) * (rx[i] - sx[k]) + (ry[i] - sy[k]) * (ry[i] - sy[k]) <= 144.0)
                    good = 0;
        viv(good, 1, "match: greedy nearest-first one to one, as brute force");
    }
}

/* The camera's geometry against hand-computed values. */
static void t_camera_geometry(void)
{
    ss_camera c = {1024, 768, 1500.0, 12.0, -8.0, 0.1, 0.0};
    double d[3] = {0.1, -0.05, 1.0}, x, y;
    viv(ss_camera_pixel(&c, d, &x, &y), 1, "pixel: in front");
    double u = 0.1, v = -0.05, r2 = u * u + v * v, g = 1.0 + 0.1 * r2;
    vvd(x, 1500.0 * u * g + 12.0, 1e-9, "pixel x: f u (1 + k1 r^2) + cx");
    vvd(y, 1500.0 * v * g - 8.0, 1e-9, "pixel y");
    double back[3] = {0.0, 0.0, -1.0};
    viv(ss_camera_pixel(&c, back, &x, &y), 0, "pixel: behind");
    double dd[3];
    ss_camera_pixel(&c, d, &x, &y);
    ss_camera_direction(&c, x, y, dd);
    double n = sqrt(0.01 + 0.0025 + 1.0);
    vvd(dd[0], 0.1 / n, 1e-12, "direction: the pixel's own direction x");
    vvd(dd[1], -0.05 / n, 1e-12, "direction y");
    vvd(dd[2], 1.0 / n, 1e-12, "direction z");
    vvd(ss_camera_field_deg(1000.0, 2000.0), 90.0, 1e-12, "field: 2 atan(1) = 90 deg");
    vvd(ss_camera_focal_px(90.0, 2000.0), 1000.0, 1e-9, "focal: the inverse");
    ss_camera pin = ss_camera_pinhole(&c);
    viv(pin.cx_px == 0.0 && pin.cy_px == 0.0 && pin.k1 == 0.0 && pin.focal_px == 1500.0, 1, "pinhole: no lens, no offset");
    vvd(ss_camera_reach_deg(&c, 1500.0), atan(hypot(512.0, 384.0) / 1500.0) * SS_RAD2DEG, 1e-12, "reach: the corner");
    double f, tol;
    ss_camera_focal_range(10.0, 20.0, 1000.0, &f, &tol);
    double fn = 500.0 / tan(5.0 * SS_DEG2RAD), fw = 500.0 / tan(10.0 * SS_DEG2RAD);
    vvd(f, (fn + fw) / 2.0, 1e-9, "focal range: the mean");
    vvd(tol, (fn - fw) / (fn + fw), 1e-12, "focal range: the tolerance");
    viv(ss_camera_on_detector(&c, 512.0, -384.0, 0.0), 1, "on detector: the corner");
    viv(ss_camera_on_detector(&c, 512.5, 0.0, 0.0), 0, "on detector: past the edge");
    viv(ss_camera_on_detector(&c, 512.5, 0.0, 1.0), 1, "on detector: inside the margin");
    viv(ss_camera_on_detector(&c, NAN, 0.0, 1.0), 0, "on detector: NaN is not");
    double far[3] = {3.0, 0.0, 1.0};
    viv(ss_camera_sees(&c, far, 1e6, &x, &y), 0, "sees: not past twice the corner's radius, whatever the margin");
}

int main(void)
{
    t_ss_match();
    t_camera_geometry();
    t_paper_example();
    t_counts_codes_areas();
    t_locate_agrees_with_shapes();
    t_cap_cells_complete();
    t_index_matches_brute_force();
    t_index_f32();
    t_index_f32_rect();
    t_locate_batch();
    t_locate_batch_edges();
    t_brightest_union();
    t_ss_mesh_locate_vec();
    t_ss_sort_ids();
    t_ss_index_cone_batch();
    t_ss_index_count_batch();
    t_ss_index_pair_count();
    t_ss_index_rect_count_batch();
    t_ss_cellcap();
    t_ss_cellcap_brightest();
    t_ss_exact_union();
    t_ss_fewest_over_roll();
    t_image();
    t_image_pairs();
    t_image_caps();
    t_image_invariants();
    t_identify_lis();
    t_identify_bounded();
    t_ss_camera();
    t_ss_attitude_angles();
    t_ss_find_stars();
    t_ss_fewest_over_roll_polygon();
    t_attitude_covariance();
    t_ss_solve_pixels();
    t_tier_and_flight();
    t_bad_input();
    printf("%d passed, %d failed\n", checks - failures, failures);
    return failures ? 1 : 0;
}
