/*
 * Catalog index on the mesh: stars grouped by cell (CSR offsets), ordered by
 * RA inside a cell. A query takes, band by band, the run of cells meeting
 * the cap (ss_cap_runs): the stars of the cells wholly inside it are
 * accepted as one range, those of the cells on its edge are tested, read as
 * one stream each (a search of each edge cell's RA costs more in waits on
 * memory than the tests it saves). Counts on large catalogs, and lists on
 * AVX-512 hosts, test on single-precision copies of the unit vectors
 * (ss_index_attach_f32).
 */
#include <math.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
#include <immintrin.h> /* AVX-512 intrinsics, used only in functions compiled for it (target attribute) */
#endif

#include "ss_mesh_internal.h"
#include "starsieve.h"

/* Heapsort of (key, id) pairs by key then id; in place, no allocation. */
static int pair_less(double ka, int64_t ia, double kb, int64_t ib) { return ka < kb || (ka == kb && ia < ib); }

static void sift(double *key, int64_t *id, int64_t start, int64_t end)
{
    int64_t root = start;
    while (2 * root + 1 <= end) {
        int64_t child = 2 * root + 1, sw = root;
        if (pair_less(key[sw], id[sw], key[child], id[child])) sw = child;
        if (child + 1 <= end && pair_less(key[sw], id[sw], key[child + 1], id[child + 1])) sw = child + 1;
        if (sw == root) return;
        double tk = key[root];
        int64_t ti = id[root];
        key[root] = key[sw];
        id[root] = id[sw];
        key[sw] = tk;
        id[sw] = ti;
        root = sw;
    }
}

static void sort_pairs(double *key, int64_t *id, int64_t n)
{
    if (n < 2) return;
    for (int64_t start = (n - 2) / 2; start >= 0; start--) sift(key, id, start, n - 1);
    for (int64_t end = n - 1; end > 0; end--) {
        double tk = key[0];
        int64_t ti = id[0];
        key[0] = key[end];
        id[0] = id[end];
        key[end] = tk;
        id[end] = ti;
        sift(key, id, 0, end - 1);
    }
}

int ss_index_build(int level, int64_t n, const double *ra_deg, const double *dec_deg, const double *mag,
                   int64_t *cell_start, int64_t *star_id, double *ra_sorted, double *xyz, double *mag_sorted,
                   ss_index *index)
{
    if (!index || !cell_start || (n > 0 && (!ra_deg || !dec_deg || !star_id || !ra_sorted || !xyz || !mag_sorted)))
        return SS_ENULL;
    memset(index, 0, sizeof *index);
    if (level < 1 || level > SS_MAX_LEVEL) return SS_ELEVEL;
    if (n < 0) return SS_EDOMAIN;
    int64_t nc = ss_mesh_n_cells(level);
    for (int64_t k = 0; k <= nc; k++) cell_start[k] = 0;
    /* pass 1: count per cell; ra_sorted holds each star's cell for now
     * (exact as a double) */
    for (int64_t i = 0; i < n; i++) {
        int64_t cell;
        int st = ss_mesh_locate(level, ra_deg[i], dec_deg[i], &cell);
        if (st) return st;
        ra_sorted[i] = (double)cell;
        cell_start[cell + 1]++;
    }
    for (int64_t k = 0; k < nc; k++) cell_start[k + 1] += cell_start[k];
    /* pass 2: stable placement, cell_start[k] serving as cell k's cursor;
     * afterwards it holds the end of cell k, so shift it back by one */
    for (int64_t i = 0; i < n; i++) star_id[cell_start[(int64_t)ra_sorted[i]]++] = i;
    for (int64_t k = nc; k > 0; k--) cell_start[k] = cell_start[k - 1];
    cell_start[0] = 0;
    for (int64_t p = 0; p < n; p++) {
        double ra = fmod(ra_deg[star_id[p]], 360.0);
        if (ra < 0.0) ra += 360.0;
        if (ra >= 360.0) ra = 0.0;
        ra_sorted[p] = ra;
    }
    for (int64_t k = 0; k < nc; k++) {
        int64_t s = cell_start[k], e = cell_start[k + 1];
        sort_pairs(ra_sorted + s, star_id + s, e - s);
    }
    for (int64_t p = 0; p < n; p++) {
        int64_t i = star_id[p];
        double a = ra_sorted[p] * SS_DEG2RAD, d = dec_deg[i] * SS_DEG2RAD;
        xyz[3 * p] = cos(d) * cos(a);
        xyz[3 * p + 1] = cos(d) * sin(a);
        xyz[3 * p + 2] = sin(d);
        mag_sorted[p] = mag ? mag[i] : 0.0;
    }
    index->level = level;
    index->n_stars = n;
    index->cell_start = cell_start;
    index->star_id = star_id;
    index->ra_deg = ra_sorted;
    index->xyz = xyz;
    index->mag = mag_sorted;
    return SS_OK;
}

int ss_index_attach_f32(ss_index *ix, float *buf)
{
    if (!ix || (!buf && ix->n_stars > 0) || (ix->n_stars > 0 && !ix->xyz)) return SS_ENULL;
    int64_t n = ix->n_stars;
    for (int64_t p = 0; p < n; p++) {
        buf[p] = (float)ix->xyz[3 * p];
        buf[n + p] = (float)ix->xyz[3 * p + 1];
        buf[2 * n + p] = (float)ix->xyz[3 * p + 2];
    }
    ix->xyz32 = buf;
    return SS_OK;
}

/* Whether a star at (ra, dec) lies in cell k up to rounding: the index located it from the caller's Dec,
 * the check has only asin(z), which may put a star on a cell's edge across it. */
static int located_near(int level, double ra, double dec, int64_t k)
{
    static const double step[3] = {0.0, -1e-9, 1e-9};
    for (int i = 0; i < 9; i++) {
        int64_t cell;
        double d = dec + step[i / 3];
        d = d > 90.0 ? 90.0 : (d < -90.0 ? -90.0 : d);
        if (!ss_mesh_locate(level, ra + step[i % 3], d, &cell) && cell == k) return 1;
    }
    return 0;
}

int ss_index_check(const ss_index *ix)
{
    if (!ix || !ix->cell_start) return SS_ENULL;
    if (ix->level < 1 || ix->level > SS_MAX_LEVEL) return SS_ELEVEL;
    int64_t nc = ss_mesh_n_cells(ix->level);
    if (ix->cell_start[0] != 0 || ix->cell_start[nc] != ix->n_stars) return SS_EUNSORTED;
    for (int64_t k = 0; k < nc; k++) {
        int64_t s = ix->cell_start[k], e = ix->cell_start[k + 1];
        if (e < s || e > ix->n_stars) return SS_EUNSORTED;
        for (int64_t p = s; p < e; p++) {
            int64_t cell;
            double dec = asin(fmax(-1.0, fmin(1.0, ix->xyz[3 * p + 2]))) * SS_RAD2DEG;
            if (ss_mesh_locate(ix->level, ix->ra_deg[p], dec, &cell) || cell != k)
                if (!located_near(ix->level, ix->ra_deg[p], dec, k)) return SS_EUNSORTED;
            if (p > s && ix->ra_deg[p] < ix->ra_deg[p - 1]) return SS_EUNSORTED;
        }
    }
    return SS_OK;
}

/* ---- queries ------------------------------------------------------------- */

enum { MODE_LIST, MODE_COUNT, MODE_BRIGHTEST, MODE_RECT };

/* A true field for tests on single-precision copies: axes, and the bounds (with the margins of
 * set_rect32) beyond which a star is surely inside or surely outside. */
typedef struct {
    float u[3], v[3];
    float out_lo, out_hi; /* w <= out_lo: outside the cap; w >= out_hi: inside it */
    float in_lo, in_hi;   /* w <= in_lo: outside the inscribed cap; w >= in_hi: inside it */
    float tx, ty, mx, my; /* |x| <= tx w - mx surely inside the side, |x| >= tx w + mx surely outside */
} rect32;

typedef struct {
    const ss_index *ix;
    double c[3], cos_r;
    double u[3], v[3]; /* MODE_RECT: the field's axes */
    ss_rect rect;      /* MODE_RECT: its shape */
    int mode;
    int64_t *out, capacity, count, n_best;
    ss_query_stats st;
    ss_cap_batch cb;
    int entries; /* MODE_LIST writes entry positions instead of the caller's indices */
    int64_t from; /* entries before this one are left out (ss_index_pair_count) */
    int prefetch; /* a count on a large catalog: add_span prefetches the spans it will test */
    struct span_list *spans; /* the query's spans waiting to be played */
    int avx2;                /* the host runs AVX2 (count_f32_avx2) */
    int avx512;              /* and AVX-512F (list_f32_avx512) */
    int stream;              /* MODE_LIST into a large buffer: copy_ids streams */
    float c32[3], lo32, hi32; /* with ix->xyz32: the centre; dot products <= lo32 are outside, >= hi32 inside */
    rect32 r32;               /* MODE_RECT with ix->xyz32: the field in single precision */
} query_ctx;

/* Entries [a, b) of one query: tested (accept = 0) or inside the cap (accept = 1). */
typedef struct {
    int64_t a, b;
    int accept;
} span;

/* Counts on catalogs from this many stars (their single-precision copies alone 3 MB, past a core's
 * L2) prefetch the first lines of each span they will test (add_span). */
#define SS_PREFETCH_FROM (1 << 18)

/* Spans gathered before they are played (about 4 KB of stack); a cap with more plays them as they
 * fill. */
#define SS_SPANS (160)

typedef struct span_list {
    span s[SS_SPANS];
    int n;
} span_list;

static void keep_brightest(query_ctx *q, int64_t p)
{
    const ss_index *ix = q->ix;
    double m = ix->mag[p];
    int64_t id = ix->star_id[p], k = q->count < q->n_best ? q->count : q->n_best;
    /* out[] holds entry positions p while the query runs, sorted by (mag, id) */
    if (k == q->n_best) {
        int64_t last = q->out[k - 1];
        if (!pair_less(m, id, ix->mag[last], ix->star_id[last])) {
            q->count++;
            return;
        }
        k--;
    }
    int64_t j = k - 1;
    while (j >= 0 && pair_less(m, id, ix->mag[q->out[j]], ix->star_id[q->out[j]])) {
        q->out[j + 1] = q->out[j];
        j--;
    }
    q->out[j + 1] = p;
    q->count++;
}

/* MODE_RECT: count the stars p in [a, b) of the cap that lie in the true field (ss_rect_inside). */
static int64_t rect_f32(const query_ctx *q, int64_t a, int64_t b);

static void rect_range(query_ctx *q, int64_t a, int64_t b)
{
    const double *s = q->ix->xyz;
    int64_t n = 0;
    q->st.candidates += b - a;
    if (q->ix->xyz32) n = rect_f32(q, a, b);
    else
        for (int64_t p = a; p < b; p++) n += ss_rect_inside(&q->rect, s + 3 * p, q->c, q->u, q->v);
    q->st.hits += n;
    q->count += n;
}

/* Single-precision dot products are within 3e-7 of the true one (5 roundings of 2^-24 on terms
 * whose magnitudes sum to at most 1); stars farther than SS_F32_EDGE from cos r are decided by them. */
#define SS_F32_EDGE (5e-7)

/* The single-precision bounds about v beyond which a dot product is surely below (<= lo) or above
 * (>= hi) it, rounded outwards. */
static void edge_bounds(double v, float *lo, float *hi)
{
    *lo = nextafterf((float)(v - SS_F32_EDGE), -2.0f);
    *hi = nextafterf((float)(v + SS_F32_EDGE), 2.0f);
}

static void set_centre32(query_ctx *q)
{
    for (int j = 0; j < 3; j++) q->c32[j] = (float)q->c[j];
    edge_bounds(q->cos_r, &q->lo32, &q->hi32);
}

/* sure: stars p in [a, b) with dot >= hi, surely inside; beyond: those with dot > lo (the
 * difference lies near the edge); no branch, so the loop vectorises. */
static inline void count_f32_loop(const float *x, const float *y, const float *z, int64_t a, int64_t b,
                                  const float c[3], float lo, float hi, int32_t *sure, int32_t *beyond)
{
    int32_t s = 0, n = 0;
    for (int64_t p = a; p < b; p++) {
        float d = x[p] * c[0] + y[p] * c[1] + z[p] * c[2];
        s += d >= hi;
        n += d > lo;
    }
    *sure = s;
    *beyond = n;
}
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
/* Hosts with AVX2 test eight stars at a time (the loop inlined here), elsewhere four or one. */
#define SS_F32_LANES 1
#ifdef __clang__
__attribute__((target("avx2")))
#else
__attribute__((target("avx2"), optimize("tree-loop-vectorize")))
#endif
static void count_f32_avx2(const float *x, const float *y, const float *z, int64_t a, int64_t b, const float c[3],
                           float lo, float hi, int32_t *sure, int32_t *beyond)
{
    count_f32_loop(x, y, z, a, b, c, lo, hi, sure, beyond);
}
#endif

#ifdef SS_F32_LANES
/* MODE_LIST on the single-precision copies, sixteen stars at a time on AVX-512 hosts: the ids of
 * the stars surely inside (dot >= hi) packed into out[] in entry order, two compress stores of eight;
 * masked loads and stores never touch memory past the span or past its b - a places in out.
 * Returns how many; *near = 1 when some star lay within the margin of the edge (then the caller
 * redoes the span in double precision). */
__attribute__((target("avx512f")))
static int64_t list_f32_avx512(const float *x, const float *y, const float *z, const int64_t *id, int64_t a,
                               int64_t b, const float c[3], float lo, float hi, int64_t *out, int *near)
{
    __m512 c0 = _mm512_set1_ps(c[0]), c1 = _mm512_set1_ps(c[1]), c2 = _mm512_set1_ps(c[2]);
    __m512 vlo = _mm512_set1_ps(lo), vhi = _mm512_set1_ps(hi);
    int64_t n = 0;
    unsigned edge = 0;
    for (int64_t p = a; p < b; p += 16) {
        int64_t left = b - p;
        __mmask16 m = left >= 16 ? (__mmask16)0xFFFF : (__mmask16)((1u << left) - 1u);
        /* the products and sums of count_f32_loop, in the same order */
        __m512 d = _mm512_mul_ps(_mm512_maskz_loadu_ps(m, x + p), c0);
        d = _mm512_add_ps(d, _mm512_mul_ps(_mm512_maskz_loadu_ps(m, y + p), c1));
        d = _mm512_add_ps(d, _mm512_mul_ps(_mm512_maskz_loadu_ps(m, z + p), c2));
        __mmask16 sure = _mm512_mask_cmp_ps_mask(m, d, vhi, _CMP_GE_OQ);
        edge |= (unsigned)(_mm512_mask_cmp_ps_mask(m, d, vlo, _CMP_GT_OQ) ^ sure);
        for (int half = 0; half < 2 && half * 8 < left; half++) {
            __mmask8 s = (__mmask8)(sure >> (8 * half)), in = (__mmask8)(m >> (8 * half));
            __m512i ids = _mm512_maskz_compress_epi64(s, _mm512_maskz_loadu_epi64(in, id + p + 8 * half));
            int k = __builtin_popcount(s);
            _mm512_mask_storeu_epi64(out + n, (__mmask8)((1u << k) - 1u), ids);
            n += k;
        }
    }
    *near = edge != 0;
    return n;
}
#endif

/* MODE_COUNT on the single-precision copies: those surely inside counted, the few near the edge
 * tested in double precision. */
static int64_t count_f32(const query_ctx *q, int64_t a, int64_t b)
{
    const ss_index *ix = q->ix;
    const float *x = ix->xyz32, *y = x + ix->n_stars, *z = y + ix->n_stars;
    const float *c = q->c32;
    float lo = q->lo32, hi = q->hi32;
    int32_t sure, beyond;
#ifdef SS_F32_LANES
    if (q->avx2) count_f32_avx2(x, y, z, a, b, c, lo, hi, &sure, &beyond);
    else
#endif
        count_f32_loop(x, y, z, a, b, c, lo, hi, &sure, &beyond);
    if (beyond == sure) return sure;
    /* some star near the edge: the span counted again, each star on its own (so this pass need not
     * round as the vector one did), those near the edge in double precision */
    const double *v = ix->xyz;
    int64_t n = 0;
    for (int64_t p = a; p < b; p++) {
        float d = x[p] * c[0] + y[p] * c[1] + z[p] * c[2];
        if (d >= hi) n++;
        else if (d > lo) n += v[3 * p] * q->c[0] + v[3 * p + 1] * q->c[1] + v[3 * p + 2] * q->c[2] >= q->cos_r;
    }
    return n;
}

/* The field of q (q->c, q->u, q->v, q->rect) for rect_f32. Each single-precision dot product of unit
 * vectors is within 3e-7 of the true one, tan w - m within tan (3e-7 + 1.8e-7) of tan w - m: a side
 * test is settled when |x| clears tan w by 5e-7 (1 + 2 tan). */
static void set_rect32(query_ctx *q)
{
    rect32 *f = &q->r32;
    const ss_rect *r = &q->rect;
    for (int j = 0; j < 3; j++) {
        f->u[j] = (float)q->u[j];
        f->v[j] = (float)q->v[j];
    }
    edge_bounds(r->cos_r, &f->out_lo, &f->out_hi);
    edge_bounds(r->cos_in, &f->in_lo, &f->in_hi);
    f->tx = (float)r->tan_x;
    f->ty = (float)r->tan_y;
    f->mx = (float)(SS_F32_EDGE * (1.0 + 2.0 * r->tan_x));
    f->my = (float)(SS_F32_EDGE * (1.0 + 2.0 * r->tan_y));
}

/* The single-precision verdict on star (x0, x1, x2): *yes if surely inside the field, *no if surely
 * outside (neither: the double test decides); no branch. */
static inline void rect_f32_verdict(const rect32 *f, const float c[3], float x0, float x1, float x2, int *yes,
                                    int *no)
{
    float w = x0 * c[0] + x1 * c[1] + x2 * c[2];
    float xu = fabsf(x0 * f->u[0] + x1 * f->u[1] + x2 * f->u[2]);
    float yv = fabsf(x0 * f->v[0] + x1 * f->v[1] + x2 * f->v[2]);
    int sides_in = (xu <= f->tx * w - f->mx) & (yv <= f->ty * w - f->my);
    int sides_out = (xu >= f->tx * w + f->mx) | (yv >= f->ty * w + f->my);
    *yes = (w >= f->out_hi) & ((w >= f->in_hi) | sides_in);
    *no = (w <= f->out_lo) | ((w <= f->in_lo) & sides_out);
}

/* inside, settled: the stars p in [a, b) surely inside and those surely inside or outside. */
static inline void rect_f32_loop(const float *x, const float *y, const float *z, int64_t a, int64_t b,
                                 const rect32 *f, const float c[3], int32_t *inside, int32_t *settled)
{
    int32_t in = 0, known = 0;
    for (int64_t p = a; p < b; p++) {
        int yes, no;
        rect_f32_verdict(f, c, x[p], y[p], z[p], &yes, &no);
        in += yes;
        known += yes | no;
    }
    *inside = in;
    *settled = known;
}
#ifdef SS_F32_LANES
#ifdef __clang__
__attribute__((target("avx2")))
#else
__attribute__((target("avx2"), optimize("tree-loop-vectorize")))
#endif
static void rect_f32_avx2(const float *x, const float *y, const float *z, int64_t a, int64_t b, const rect32 *f,
                          const float c[3], int32_t *inside, int32_t *settled)
{
    rect_f32_loop(x, y, z, a, b, f, c, inside, settled);
}
#endif

/* MODE_RECT on the single-precision copies: the stars p in [a, b) in the true field, those the
 * single-precision test cannot settle tested as ss_rect_inside does. */
static int64_t rect_f32(const query_ctx *q, int64_t a, int64_t b)
{
    const ss_index *ix = q->ix;
    const float *x = ix->xyz32, *y = x + ix->n_stars, *z = y + ix->n_stars;
    int32_t inside, settled;
#ifdef SS_F32_LANES
    if (q->avx2) rect_f32_avx2(x, y, z, a, b, &q->r32, q->c32, &inside, &settled);
    else
#endif
        rect_f32_loop(x, y, z, a, b, &q->r32, q->c32, &inside, &settled);
    if (settled == b - a) return inside;
    int64_t n = 0; /* as count_f32: the span again, star by star */
    for (int64_t p = a; p < b; p++) {
        int yes, no;
        rect_f32_verdict(&q->r32, q->c32, x[p], y[p], z[p], &yes, &no);
        n += (yes | no) ? yes : ss_rect_inside(&q->rect, ix->xyz + 3 * p, q->c, q->u, q->v);
    }
    return n;
}

/* Stars p in [a, b) need the distance test. */
static void test_range(query_ctx *q, int64_t a, int64_t b)
{
    const ss_index *ix = q->ix;
    const double *v = ix->xyz;
    double c0 = q->c[0], c1 = q->c[1], c2 = q->c[2], cr = q->cos_r;
    if (q->mode == MODE_RECT) {
        rect_range(q, a, b);
        return;
    }
    q->st.candidates += b - a;
    if (q->mode == MODE_COUNT) { /* branch-free: stars near the edge make the test unpredictable */
        int64_t n = 0;
        if (ix->xyz32) n = count_f32(q, a, b);
        else
            for (int64_t p = a; p < b; p++) n += v[3 * p] * c0 + v[3 * p + 1] * c1 + v[3 * p + 2] * c2 >= cr;
        q->st.hits += n;
        q->count += n;
        return;
    }
#ifdef SS_F32_LANES
    if (q->mode == MODE_LIST && q->avx512 && ix->xyz32 && !q->entries && q->count + (b - a) <= q->capacity) {
        const float *x = ix->xyz32, *y = x + ix->n_stars, *z = y + ix->n_stars;
        int near;
        int64_t n = list_f32_avx512(x, y, z, ix->star_id, a, b, q->c32, q->lo32, q->hi32, q->out + q->count, &near);
        if (!near) {
            q->st.hits += n;
            q->count += n;
            return;
        } /* a star near the edge: the span again below, in double precision, over what was written */
    }
#endif
    if (q->mode == MODE_LIST && q->count + (b - a) <= q->capacity) { /* room for all: write, keep if inside */
        int64_t n = q->count;
        for (int64_t p = a; p < b; p++) {
            q->out[n] = q->entries ? p : ix->star_id[p];
            n += v[3 * p] * c0 + v[3 * p + 1] * c1 + v[3 * p + 2] * c2 >= cr;
        }
        q->st.hits += n - q->count;
        q->count = n;
        return;
    }
    for (int64_t p = a; p < b; p++) {
        if (v[3 * p] * c0 + v[3 * p + 1] * c1 + v[3 * p + 2] * c2 < cr) continue;
        q->st.hits++;
        if (q->mode == MODE_BRIGHTEST) keep_brightest(q, p);
        else {
            if (q->mode == MODE_LIST && q->count < q->capacity) q->out[q->count] = q->entries ? p : ix->star_id[p];
            q->count++;
        }
    }
}

/* n ids from src to dst; with stream, the whole cache lines of dst by non-temporal stores, which
 * skip reading them in first. */
static void copy_ids(int64_t *dst, const int64_t *src, int64_t n, int stream)
{
#if defined(__SSE2__)
    if (stream && n >= 16) {
        int64_t i = 0;
        while (i < n && ((uintptr_t)(dst + i) & 63)) {
            dst[i] = src[i];
            i++;
        }
        for (; i + 8 <= n; i += 8)
            for (int j = 0; j < 8; j += 2)
                _mm_stream_si128((__m128i *)(dst + i + j), _mm_loadu_si128((const __m128i *)(src + i + j)));
        for (; i < n; i++) dst[i] = src[i];
        return;
    }
#endif
    (void)stream;
    memcpy(dst, src, (size_t)n * sizeof *dst);
}

/* Stars p in [a, b) are inside the cap. */
static void accept_range(query_ctx *q, int64_t a, int64_t b)
{
    const ss_index *ix = q->ix;
    if (q->mode == MODE_RECT) { /* inside the cap is not inside the rectangle */
        rect_range(q, a, b);
        return;
    }
    q->st.candidates += b - a;
    q->st.hits += b - a;
    if (q->mode == MODE_COUNT) {
        q->count += b - a;
    } else if (q->mode == MODE_LIST && q->count + (b - a) <= q->capacity) { /* room: a straight copy */
        int64_t *o = q->out + q->count;
        if (q->entries)
            for (int64_t p = a; p < b; p++) *o++ = p;
        else
            copy_ids(o, ix->star_id + a, b - a, q->stream);
        q->count += b - a;
    } else if (q->mode == MODE_LIST) {
        for (int64_t p = a; p < b; p++) {
            if (q->count < q->capacity) q->out[q->count] = q->entries ? p : ix->star_id[p];
            q->count++;
        }
    } else {
        for (int64_t p = a; p < b; p++) keep_brightest(q, p);
    }
}

/* The spans gathered so far, tested or accepted in entry order. */
static void play_spans(query_ctx *q)
{
    span_list *l = q->spans;
    for (int i = 0; i < l->n; i++) {
        if (l->s[i].accept) accept_range(q, l->s[i].a, l->s[i].b);
        else test_range(q, l->s[i].a, l->s[i].b);
    }
    l->n = 0;
}

/* Entries [a, b) after those gathered, joined to the last span when they follow it. */
static void add_span(query_ctx *q, int64_t a, int64_t b, int accept)
{
    span_list *l = q->spans;
    if (a < q->from) a = q->from;
    if (a >= b) return;
    if (l->n > 0 && l->s[l->n - 1].b == a && l->s[l->n - 1].accept == accept) { /* cells run on */
        l->s[l->n - 1].b = b;
        return;
    }
    if (l->n == SS_SPANS) play_spans(q);
    l->s[l->n++] = (span){a, b, accept};
#if defined(__GNUC__) || defined(__clang__)
    /* counts: the first lines a span will test, asked for while the query's other spans are found, since
     * on large catalogs each span starts with a wait on memory (1e6 stars: 4-6% faster; lists,
     * which also copy ids, gain nothing). Written here, not in a function of its own, which GCC finds
     * free of effects and drops with its prefetches. */
    const ss_index *ix = q->ix;
    if (!q->prefetch || (accept && q->mode != MODE_RECT)) return; /* true fields test accepted spans too */
    if (ix->xyz32) {
        __builtin_prefetch(ix->xyz32 + a);
        __builtin_prefetch(ix->xyz32 + ix->n_stars + a);
        __builtin_prefetch(ix->xyz32 + 2 * ix->n_stars + a);
    } else __builtin_prefetch(ix->xyz + 3 * a);
#endif
}

/* A run as spans: the stars of its cells wholly inside the inner window accepted, those of the
 * others all tested. The cells of a run are contiguous, so each span is read as one stream; that
 * costs fewer waits than a search of each edge cell's RA for the part of it in the window. */
static int visit_run(void *vctx, const ss_run *r)
{
    query_ctx *q = (query_ctx *)vctx;
    const ss_index *ix = q->ix;
    int64_t base = (int64_t)r->octant * ss_cells_per_octant(ix->level) + r->band * r->band;
    int64_t first = base + r->p1, last = base + r->p2;
    q->st.cells += last - first + 1;
    if (r->f1 > r->f2) {
        add_span(q, ix->cell_start[first], ix->cell_start[last + 1], 0);
        return 0;
    }
    q->st.cells -= r->f2 - r->f1; /* the cells wholly inside count as one visit */
    int64_t b = ix->cell_start[base + r->f1], c = ix->cell_start[base + r->f2 + 1];
    add_span(q, ix->cell_start[first], b, 0);
    add_span(q, b, c, 1);
    add_span(q, c, ix->cell_start[last + 1], 0);
    return 0;
}

/* Prepare a batch of queries at one radius. Inner windows (accepted without
 * distance tests) pay off only when cells hold several stars. */
static int start_batch(query_ctx *q, const ss_index *ix, double radius_deg)
{
    int64_t nc = ss_mesh_n_cells(ix->level);
    int inner = nc > 0 && ix->n_stars >= 4 * nc;
    int st = ss_cap_batch_init(&q->cb, ix->level, radius_deg, inner);
    q->cos_r = cos(radius_deg * SS_DEG2RAD);
    return st;
}

/* The query about q->c, already formed from (ra_deg, dec_deg) with its Dec's sine and cosine. */
static int run_query_at(query_ctx *q, double ra_deg, double dec_deg, double sin_dec, double cos_dec)
{
    span_list l;
    l.n = 0;
    q->spans = &l;
    q->count = 0;
    if (q->ix->xyz32 && q->mode != MODE_BRIGHTEST) set_centre32(q); /* the modes that read the copies */
    if (q->ix->xyz32 && q->mode == MODE_RECT) set_rect32(q);
    int st = ss_cap_runs(&q->cb, ra_deg, dec_deg, sin_dec, cos_dec, visit_run, q);
    if (!st) play_spans(q);
    q->spans = NULL;
    return st;
}

static int run_query(query_ctx *q, double ra_deg, double dec_deg)
{
    if (!ss_position_ok(ra_deg, dec_deg)) return SS_EDOMAIN;
    double sd, cd;
    ss_radec_unit(ra_deg, dec_deg, q->c, &sd, &cd);
    return run_query_at(q, ra_deg, dec_deg, sd, cd);
}

static void add_stats(ss_query_stats *to, const ss_query_stats *from)
{
    if (!to) return;
    to->cells += from->cells;
    to->candidates += from->candidates;
    to->hits += from->hits;
}

/* One cone of a prepared batch into out[0 .. capacity-1]. */
static int cone(query_ctx *q, double ra_deg, double dec_deg, int sorted, int64_t *out, int64_t capacity,
                int64_t *count)
{
    q->out = out;
    q->capacity = capacity < 0 ? 0 : capacity;
    int st = run_query(q, ra_deg, dec_deg);
    *count = st ? 0 : q->count;
    if (st) return st;
    if (q->count > q->capacity) return SS_ETRUNC;
    if (sorted) ss_sort_ids(out, q->count, q->capacity);
    return SS_OK;
}

/* Lists into buffers of this many ids or more (16 MiB) stream their copies past the caches: a
 * tenth off cones of 8,000 stars at 1e6 stars (benchmarks/bench_cone.py), nothing off small ones. */
#define SS_STREAM_IDS (2 << 20)

static query_ctx new_query(const ss_index *ix, int mode)
{
    query_ctx q;
    memset(&q, 0, sizeof q);
    q.ix = ix;
    q.mode = mode;
    q.prefetch = (mode == MODE_COUNT || mode == MODE_RECT) && ix->n_stars >= SS_PREFETCH_FROM;
#ifdef SS_F32_LANES
    q.avx2 = __builtin_cpu_supports("avx2") != 0;
    q.avx512 = q.avx2 && __builtin_cpu_supports("avx512f") != 0;
#endif
    return q;
}

int ss_index_cone(const ss_index *ix, double ra_deg, double dec_deg, double radius_deg, int64_t *out,
                  int64_t capacity, int64_t *count, ss_query_stats *stats)
{
    if (!ix || !count || (!out && capacity > 0)) return SS_ENULL;
    *count = 0;
    query_ctx q = new_query(ix, MODE_LIST);
    int st = start_batch(&q, ix, radius_deg);
    if (!st) st = cone(&q, ra_deg, dec_deg, 1, out, capacity, count);
    add_stats(stats, &q.st);
    return st;
}

int ss_index_cone_batch(const ss_index *ix, int64_t m, const double *ra_deg, const double *dec_deg,
                        double radius_deg, int sorted, int64_t *offsets, int64_t *out, int64_t capacity,
                        int64_t *done, ss_query_stats *stats)
{
    if (!ix || !offsets || !done || (m > 0 && (!ra_deg || !dec_deg)) || (!out && capacity > 0)) return SS_ENULL;
    *done = 0;
    offsets[0] = 0;
    query_ctx q = new_query(ix, MODE_LIST);
    int st = start_batch(&q, ix, radius_deg);
    int64_t used = 0;
    q.stream = capacity >= SS_STREAM_IDS && !sorted; /* a sort reads the list back */
    for (int64_t k = 0; k < m && !st; k++) {
        int64_t cnt;
        st = cone(&q, ra_deg[k], dec_deg[k], sorted, out ? out + used : NULL, capacity - used, &cnt);
        if (st) break;
        used += cnt;
        offsets[k + 1] = used;
        *done = k + 1;
    }
#if defined(__SSE2__)
    if (q.stream) _mm_sfence();
#endif
    add_stats(stats, &q.st);
    return st;
}

int ss_index_count_batch(const ss_index *ix, int64_t m, const double *ra_deg, const double *dec_deg,
                         double radius_deg, int64_t *counts, ss_query_stats *stats)
{
    if (!ix || !counts || (m > 0 && (!ra_deg || !dec_deg))) return SS_ENULL;
    query_ctx q = new_query(ix, MODE_COUNT);
    int st = start_batch(&q, ix, radius_deg);
    for (int64_t k = 0; k < m && !st; k++) {
        st = run_query(&q, ra_deg[k], dec_deg[k]);
        counts[k] = st ? 0 : q.count;
    }
    add_stats(stats, &q.st);
    return st;
}

int ss_index_pair_count(const ss_index *ix, double radius_deg, int64_t *pairs, ss_query_stats *stats)
{
    if (!ix || !pairs) return SS_ENULL;
    *pairs = 0;
    if (ix->n_stars > 0 && (!ix->cell_start || !ix->ra_deg || !ix->xyz)) return SS_ENULL;
    query_ctx q = new_query(ix, MODE_COUNT);
    int st = start_batch(&q, ix, radius_deg);
    int64_t total = 0;
    /* entry p's cone about its own unit vector, counting the entries after p: each pair once, and
     * the cones in entry order read nearly the stars the last one read */
    for (int64_t p = 0; p < ix->n_stars && !st; p++) {
        const double *v = ix->xyz + 3 * p;
        double cos_dec = sqrt(v[0] * v[0] + v[1] * v[1]);
        q.c[0] = v[0];
        q.c[1] = v[1];
        q.c[2] = v[2];
        q.from = p + 1;
        st = run_query_at(&q, ix->ra_deg[p], atan2(v[2], cos_dec) * SS_RAD2DEG, v[2], cos_dec);
        total += q.count;
    }
    if (!st) *pairs = total;
    add_stats(stats, &q.st);
    return st;
}

int ss_index_rect_count_batch(const ss_index *ix, int64_t m, const double *ra_deg, const double *dec_deg,
                              const double *roll_deg, double half_x_deg, double half_y_deg, int64_t *counts,
                              ss_query_stats *stats)
{
    if (!ix || !counts || (m > 0 && (!ra_deg || !dec_deg || !roll_deg))) return SS_ENULL;
    query_ctx q = new_query(ix, MODE_RECT);
    int st = ss_rect_init(&q.rect, half_x_deg, half_y_deg);
    if (st) return st;
    st = start_batch(&q, ix, q.rect.r_deg);
    for (int64_t k = 0; k < m && !st; k++) {
        if (!isfinite(roll_deg[k]) || !ss_position_ok(ra_deg[k], dec_deg[k])) {
            st = SS_EDOMAIN;
            break;
        }
        double cd; /* the boresight as ss_radec_unit forms it, with the axes */
        ss_rect_axes(ra_deg[k], dec_deg[k], roll_deg[k], q.c, q.u, q.v, &cd);
        st = run_query_at(&q, ra_deg[k], dec_deg[k], q.c[2], cd);
        counts[k] = st ? 0 : q.count;
    }
    add_stats(stats, &q.st);
    return st;
}

int ss_index_brightest_batch(const ss_index *ix, int64_t m, const double *ra_deg, const double *dec_deg,
                             double radius_deg, int64_t n, int64_t *out, int64_t *counts, ss_query_stats *stats)
{
    if (!ix || !counts || (m > 0 && (!ra_deg || !dec_deg || (n > 0 && !out)))) return SS_ENULL;
    if (n < 1) return SS_EDOMAIN;
    query_ctx q = new_query(ix, MODE_BRIGHTEST);
    q.n_best = n;
    int st = start_batch(&q, ix, radius_deg);
    for (int64_t k = 0; k < m && !st; k++) {
        q.out = out + k * n;
        st = run_query(&q, ra_deg[k], dec_deg[k]);
        if (st) break;
        int64_t c = q.count < n ? q.count : n;
        for (int64_t j = 0; j < c; j++) out[k * n + j] = ix->star_id[out[k * n + j]];
        counts[k] = c;
    }
    add_stats(stats, &q.st);
    return st;
}

int ss_index_brightest_union(const ss_index *ix, int64_t m, const double *ra_deg, const double *dec_deg,
                             double radius_deg, int64_t n, int64_t *scratch, unsigned char *chosen, int64_t *counts,
                             ss_query_stats *stats)
{
    if (!ix || !chosen || (n > 0 && !scratch) || (m > 0 && (!ra_deg || !dec_deg))) return SS_ENULL;
    if (n < 1) return SS_EDOMAIN;
    query_ctx q = new_query(ix, MODE_BRIGHTEST);
    q.n_best = n;
    q.out = scratch;
    int st = start_batch(&q, ix, radius_deg);
    for (int64_t k = 0; k < m && !st; k++) {
        st = run_query(&q, ra_deg[k], dec_deg[k]);
        if (st) break;
        int64_t c = q.count < n ? q.count : n;
        for (int64_t j = 0; j < c; j++) chosen[ix->star_id[scratch[j]]] = 1;
        if (counts) counts[k] = c;
    }
    add_stats(stats, &q.st);
    return st;
}

/* ---- grouped brightest-N union --------------------------------------------- */

static int entry_less(const ss_index *ix, int64_t a, int64_t b)
{
    return pair_less(ix->mag[a], ix->star_id[a], ix->mag[b], ix->star_id[b]);
}

static void sift_entries(const ss_index *ix, int64_t *a, int64_t start, int64_t end)
{
    int64_t root = start;
    while (2 * root + 1 <= end) {
        int64_t child = 2 * root + 1, sw = root;
        if (entry_less(ix, a[sw], a[child])) sw = child;
        if (child + 1 <= end && entry_less(ix, a[sw], a[child + 1])) sw = child + 1;
        if (sw == root) return;
        int64_t t = a[root];
        a[root] = a[sw];
        a[sw] = t;
        root = sw;
    }
}

/* Entries in (magnitude, caller's index) order: heapsort, no allocation. */
static void sort_entries_by_mag(const ss_index *ix, int64_t *a, int64_t n)
{
    if (n < 2) return;
    for (int64_t start = (n - 2) / 2; start >= 0; start--) sift_entries(ix, a, start, n - 1);
    for (int64_t end = n - 1; end > 0; end--) {
        int64_t t = a[0];
        a[0] = a[end];
        a[end] = t;
        sift_entries(ix, a, 0, end - 1);
    }
}

/* Margin on a group's spread: acos near 1 loses about sqrt(2 eps) rad. */
#define SS_GROUP_MARGIN_DEG (1e-6)

int ss_index_brightest_union_grouped(const ss_index *ix, int64_t m, const double *ra_deg, const double *dec_deg,
                                     const int64_t *order, int64_t n_groups, const int64_t *group_start,
                                     double radius_deg, int64_t n, int64_t *work, int64_t work_capacity,
                                     unsigned char *chosen, int64_t *counts, ss_query_stats *stats)
{
    if (!ix || !chosen || !group_start || !work || (m > 0 && (!ra_deg || !dec_deg || !order || !counts)))
        return SS_ENULL;
    if (n < 1 || work_capacity < n || n_groups < 0 || !(radius_deg > 0.0 && radius_deg <= 90.0)) return SS_EDOMAIN;
    if (group_start[0] != 0 || group_start[n_groups] != m) return SS_EUNSORTED;
    for (int64_t g = 0; g < n_groups; g++)
        if (group_start[g + 1] < group_start[g]) return SS_EUNSORTED;
    for (int64_t i = 0; i < m; i++)
        if (order[i] < 0 || order[i] >= m) return SS_EUNSORTED;
    for (int64_t i = 0; i < m; i++)
        if (!ss_position_ok(ra_deg[i], dec_deg[i])) return SS_EDOMAIN;

    query_ctx q = new_query(ix, MODE_LIST);
    q.entries = 1;
    query_ctx qb = new_query(ix, MODE_BRIGHTEST); /* one boresight at a time, when a group cannot share */
    qb.n_best = n;
    qb.out = work;
    int st = start_batch(&qb, ix, radius_deg);
    if (st) return st;
    double cos_r = qb.cos_r;
    const double *xyz = ix->xyz;
    ss_query_stats extra = {0, 0, 0};
    for (int64_t g = 0; g < n_groups && !st; g++) {
        int64_t i0 = group_start[g], i1 = group_start[g + 1];
        if (i0 == i1) continue;
        /* the cap of radius r + (the group's spread about its first member)
         * holds every star any member's field holds */
        double c0[3], v[3], min_dot = 1.0;
        ss_radec_unit(ra_deg[order[i0]], dec_deg[order[i0]], c0, NULL, NULL);
        for (int64_t i = i0 + 1; i < i1; i++) {
            ss_radec_unit(ra_deg[order[i]], dec_deg[order[i]], v, NULL, NULL);
            double d = v[0] * c0[0] + v[1] * c0[1] + v[2] * c0[2];
            if (d < min_dot) min_dot = d;
        }
        double spread = acos(min_dot < -1.0 ? -1.0 : min_dot) * SS_RAD2DEG;
        double big = radius_deg + spread + SS_GROUP_MARGIN_DEG;
        int64_t nc = -1;
        if (big <= 90.0 && !start_batch(&q, ix, big)) {
            q.out = work;
            q.capacity = work_capacity;
            if (!run_query(&q, ra_deg[order[i0]], dec_deg[order[i0]]) && q.count <= work_capacity) nc = q.count;
        }
        if (nc < 0) { /* too wide or too many stars to share: one query each */
            for (int64_t i = i0; i < i1 && !st; i++) {
                int64_t b = order[i];
                st = run_query(&qb, ra_deg[b], dec_deg[b]);
                int64_t c = qb.count < n ? qb.count : n;
                for (int64_t j = 0; j < c; j++) chosen[ix->star_id[work[j]]] = 1;
                counts[b] = c;
            }
            continue;
        }
        sort_entries_by_mag(ix, work, nc);
        /* each member scans the shared list brightest first, stopping at n */
        for (int64_t i = i0; i < i1; i++) {
            int64_t b = order[i], hits = 0, j = 0;
            ss_radec_unit(ra_deg[b], dec_deg[b], v, NULL, NULL);
            for (; j < nc && hits < n; j++) {
                int64_t p = work[j];
                if (xyz[3 * p] * v[0] + xyz[3 * p + 1] * v[1] + xyz[3 * p + 2] * v[2] < cos_r) continue;
                chosen[ix->star_id[p]] = 1;
                hits++;
            }
            extra.candidates += j;
            extra.hits += hits;
            counts[b] = hits;
        }
    }
    /* cells and candidates of the shared cones, plus the members' scans */
    q.st.hits = 0;
    add_stats(stats, &q.st);
    add_stats(stats, &qb.st);
    add_stats(stats, &extra);
    return st;
}
