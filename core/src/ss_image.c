/*
 * The on-board catalog image (docs/image_format.md): validation of a
 * caller's buffer and mesh queries run on it in place.
 *
 * Every multi-byte field is little-endian and is read byte by byte, so the
 * buffer needs no alignment and the code no knowledge of the host's byte
 * order. ss_image_open checks every size, count and offset against the
 * buffer and against each other before anything else reads there; the
 * queries then trust only what it checked.
 */
#include <math.h>
#include <string.h>

#include "ss_bytes_internal.h"
#include "ss_crc_table.h"
#include "ss_mesh_internal.h"
#include "starsieve.h"

#define HEADER_SIZE (160u)    /* version 1 */
#define HEADER_SIZE_V2 (224u) /* version 2: the pair section's fields after version 1's */
#define HEADER_SIZE_V3 (288u) /* version 3: the cell-cap section's fields after version 2's */
#define RECORD_SIZE SS_RECORD_SIZE
#define VECTOR_SCALE (1073741824.0) /* 2^30 */
#define UNIT_TOLERANCE (1e-6)       /* |v| of a stored vector, after rounding to 2^-30 */
#define MIN_STARS (4u)              /* fewer cannot make a pattern: no navigation catalog */
#define MAG_MIN (-2000)             /* millimagnitudes: V in [-2, 30], the catalogs' bound */
#define MAG_MAX (30000)
#define ID_MAX (9223372036854775807ull) /* ids are int64 catalog numbers, 1 or more */
#define KEY_TOLERANCE (1e-6)        /* |key / 2^60 - cos(angle)| of the pair range's keys: float32 angles */
#define CAP_SLACK_DEG (1e-8)        /* a record this near a cap list's rim may be in the list or not */

/* The CRC register after eight more bytes (slicing by 8). */
static inline uint32_t crc_step8(uint32_t c, const unsigned char *p)
{
    uint32_t lo = c ^ ((uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24);
    uint32_t hi = (uint32_t)p[4] | (uint32_t)p[5] << 8 | (uint32_t)p[6] << 16 | (uint32_t)p[7] << 24;
    return SS_CRC_T[7][lo & 0xffu] ^ SS_CRC_T[6][(lo >> 8) & 0xffu] ^ SS_CRC_T[5][(lo >> 16) & 0xffu] ^
           SS_CRC_T[4][lo >> 24] ^ SS_CRC_T[3][hi & 0xffu] ^ SS_CRC_T[2][(hi >> 8) & 0xffu] ^
           SS_CRC_T[1][(hi >> 16) & 0xffu] ^ SS_CRC_T[0][hi >> 24];
}

/* a x b modulo the CRC polynomial, in its reflected bit order (zlib's multmodp) */
static uint32_t crc_multmodp(uint32_t a, uint32_t b)
{
    uint32_t m = 0x80000000u, p = 0;
    for (; m; m >>= 1) {
        if (a & m) p ^= b;
        b = (b & 1u) ? (b >> 1) ^ 0xEDB88320u : b >> 1;
    }
    return p;
}

/* The CRC of A followed by B from the CRCs of each (B of `len_b` bytes): zlib's crc32_combine. */
static uint32_t crc_combine(uint32_t crc_a, uint32_t crc_b, uint64_t len_b)
{
    uint32_t x = 0x80000000u; /* x^(8 len_b): 1, times x^(2^k) for each bit k of 8 len_b */
    for (unsigned k = 3; len_b && k < 67; len_b >>= 1, k++)
        if (len_b & 1u) x = crc_multmodp(SS_CRC_X2N[k & 31u], x);
    return crc_multmodp(x, crc_a) ^ crc_b;
}

#define CRC_BLOCKS_FROM (3u * 4096u) /* shorter buffers: one run */

uint32_t ss_crc32(const void *data, size_t n)
{
    /* CRC-32 of IEEE 802.3 (zlib's crc32), eight bytes at a time (slicing by 8); a long buffer as three
     * blocks side by side, whose table reads overlap where one chain waits on its last, their CRCs then
     * combined: a flight image of 24 MB in about 6.5 ms, where one chain took 11 and a nibble table 120 */
    const unsigned char *p = (const unsigned char *)data;
    uint32_t c = 0xffffffffu;
    if (n >= CRC_BLOCKS_FROM) {
        size_t len = (n / 3u) & ~(size_t)7u;
        const unsigned char *pb = p + len, *pc = p + 2u * len;
        uint32_t b = 0xffffffffu, d = 0xffffffffu;
        for (size_t k = 0; k < len; k += 8) {
            c = crc_step8(c, p + k);
            b = crc_step8(b, pb + k);
            d = crc_step8(d, pc + k);
        }
        uint32_t crc = crc_combine(c ^ 0xffffffffu, b ^ 0xffffffffu, len);
        c = crc_combine(crc, d ^ 0xffffffffu, len) ^ 0xffffffffu; /* the register, to run on */
        p += 3u * len;
        n -= 3u * len;
    }
    for (; n >= 8; n -= 8, p += 8) c = crc_step8(c, p);
    for (; n > 0; n--, p++) c = SS_CRC_T[0][(c ^ *p) & 0xffu] ^ (c >> 8);
    return c ^ 0xffffffffu;
}

static void star_vector(const ss_image *img, uint32_t k, double v[3])
{
    const unsigned char *r = img->stars + (size_t)k * RECORD_SIZE;
    v[0] = (double)rdi32(r) / VECTOR_SCALE;
    v[1] = (double)rdi32(r + 4) / VECTOR_SCALE;
    v[2] = (double)rdi32(r + 8) / VECTOR_SCALE;
}

static uint32_t cell_start(const ss_image *img, int64_t cell) { return rd32(img->cells + 4 * (size_t)cell); }

/* a table of `count` entries of `size` bytes at `off` lies inside [lo, hi) */
static int table_fits(uint32_t off, uint64_t count, uint32_t size, uint32_t lo, uint32_t hi)
{
    return off >= lo && off % 8 == 0 && off <= hi && count * size <= (uint64_t)(hi - off);
}

static int angle_ok(float a) { return isfinite(a) && a > 0.0f && a <= 90.0f; }

static int64_t record_dot(const ss_image *img, uint32_t i, uint32_t j) { return ss_record_dot(img->stars, i, j); }

static void pair_at(const ss_image *img, uint32_t p, uint32_t *i, uint32_t *j)
{
    const unsigned char *r = img->pairs + (size_t)p * img->pair_record;
    if (img->pair_record == 4) {
        *i = rd16(r);
        *j = rd16(r + 2);
    } else {
        *i = rd32(r);
        *j = rd32(r + 4);
    }
}

/* Version 2's pair section (docs/image_format.md): fields, table places, then every pair: record
 * indices i < j, its key (dot product) inside [key_min, key_max], keys not increasing (ties by i, j),
 * and in the k-vector bin its key falls in. Status SS_OK or an SS_EIMG_* code. */
static int pairs_ok(const unsigned char *b, ss_image *img, uint32_t off_ids, uint32_t end)
{
    uint32_t off_pairs = rd32(b + 160), n_pairs = rd32(b + 164), rec = rd16(b + 168);
    uint32_t off_k = rd32(b + 172), bins = rd32(b + 176);
    float d_min = rdf32(b + 180), d_max = rdf32(b + 184);
    int64_t key_min = rdi64(b + 192), key_max = rdi64(b + 200), width = rdi64(b + 208);
    if (rd16(b + 170) != 0 || rd32(b + 188) != 0 || rd64(b + 216) != 0) return SS_EIMG_HEADER;
    if (!(isfinite(d_min) && isfinite(d_max) && d_min >= 0.0f && d_min < d_max && d_max <= 180.0f))
        return SS_EIMG_HEADER;
    if (!(rec == 4 || rec == 8) || (rec == 4 && img->n_stars > 65536u)) return SS_EIMG_LAYOUT;
    const int64_t one = (int64_t)1 << 60;
    if (!(key_min <= key_max && key_min >= -one - 8 && key_max <= one + 8 && width >= 1) || bins < 1)
        return SS_EIMG_HEADER;
    if ((uint64_t)(key_max - key_min) / (uint64_t)width + 1 != bins) return SS_EIMG_LAYOUT;
    const double two60 = 1152921504606846976.0;
    if (!(fabs((double)key_min / two60 - cos((double)d_max * SS_DEG2RAD)) <= KEY_TOLERANCE &&
          fabs((double)key_max / two60 - cos((double)d_min * SS_DEG2RAD)) <= KEY_TOLERANCE))
        return SS_EIMG_HEADER; /* the keys are not the stated angles' */
    uint32_t ids_end = off_ids + 8 * img->n_stars;
    if (!(off_pairs >= ids_end && off_pairs <= off_k)) return SS_EIMG_ORDER;
    if (!table_fits(off_pairs, n_pairs, rec, ids_end, off_k) || !table_fits(off_k, (uint64_t)bins + 1, 4, off_k, end))
        return SS_EIMG_SIZE;
    /* exactly where the layout puts them, padding zero, the section ending at `end` */
    uint32_t pairs_end = off_pairs + rec * n_pairs, k_end = off_k + 4 * (bins + 1);
    if (off_pairs != ids_end || off_k != align8(pairs_end) || align8(k_end) != align8(end) ||
        !zero_gap(b, pairs_end, off_k) || !zero_gap(b, k_end, end))
        return SS_EIMG_LAYOUT;
    img->pairs = b + off_pairs;
    img->kvector = b + off_k;
    img->n_pairs = n_pairs;
    img->pair_record = rec;
    img->n_bins = bins;
    img->key_min = key_min;
    img->key_max = key_max;
    img->key_width = width;
    img->pair_min_deg = d_min;
    img->pair_max_deg = d_max;
    if (rd32(img->kvector) != 0 || rd32(img->kvector + 4 * (size_t)bins) != n_pairs) return SS_EIMG_ORDER;
    for (uint32_t k = 0; k < bins; k++)
        if (rd32(img->kvector + 4 * (size_t)(k + 1)) < rd32(img->kvector + 4 * (size_t)k)) return SS_EIMG_ORDER;
    int64_t last_key = 0;
    uint32_t last_i = 0, last_j = 0;
    for (uint32_t p = 0; p < n_pairs; p++) {
        uint32_t i, j;
        pair_at(img, p, &i, &j);
        if (!(i < j && j < img->n_stars)) return SS_EIMG_PAIRS;
        int64_t key = record_dot(img, i, j);
        if (key < key_min || key > key_max) return SS_EIMG_PAIRS;
        if (p > 0 && (key > last_key || (key == last_key && (i < last_i || (i == last_i && j <= last_j)))))
            return SS_EIMG_PAIRS;
        uint32_t bin = (uint32_t)((uint64_t)(key_max - key) / (uint64_t)width);
        if (!(rd32(img->kvector + 4 * (size_t)bin) <= p && p < rd32(img->kvector + 4 * (size_t)(bin + 1))))
            return SS_EIMG_PAIRS;
        last_key = key;
        last_i = i;
        last_j = j;
    }
    return SS_OK;
}

static uint32_t cap_start(const ss_image *img, int64_t cell) { return rd32(img->caps + 4 * (size_t)cell); }
static uint32_t cap_entry(const ss_image *img, uint32_t e)
{
    const unsigned char *p = img->cap_entries + (size_t)e * img->cap_entry;
    return img->cap_entry == 2 ? rd16(p) : rd32(p);
}

/* A cap cell's list under test: the records a visit finds within the inner radius must all be in it. */
typedef struct {
    const ss_image *img;
    double c[3], cos_lo;
    uint32_t s, e; /* the list: entries s .. e-1, ascending */
    int missing;
} cap_probe;

static int cap_visit(void *vctx, const ss_run *r)
{
    cap_probe *q = (cap_probe *)vctx;
    const ss_image *img = q->img;
    int64_t base = (int64_t)r->octant * ss_cells_per_octant(img->level) + r->band * r->band;
    uint32_t s = rd32(img->cells + 4 * (size_t)(base + r->p1)), e = rd32(img->cells + 4 * (size_t)(base + r->p2 + 1));
    for (uint32_t k = s; k < e && !q->missing; k++) {
        double v[3];
        star_vector(img, k, v);
        if (v[0] * q->c[0] + v[1] * q->c[1] + v[2] * q->c[2] < q->cos_lo) continue;
        uint32_t lo = q->s, hi = q->e; /* k in the ascending list? */
        while (lo < hi) {
            uint32_t mid = lo + (hi - lo) / 2;
            if (cap_entry(img, mid) < k) lo = mid + 1;
            else hi = mid;
        }
        q->missing = !(lo < q->e && cap_entry(img, lo) == k);
    }
    return 0;
}

/* Each cap cell's list is what the writer promises: every record within R + rho of the cell's centre
 * (rho: the cell's radius, as ss_cellcap_geometry bounds it) and none farther, to CAP_SLACK_DEG. One
 * cone per cell through the image's own mesh: O(cells x a cone). */
static int caps_complete(const ss_image *img)
{
    for (int64_t k = 0; k < (int64_t)img->n_cap_cells; k++) {
        double ra_c, dec_c, rho, sd, cd;
        cap_probe q = {img, {0, 0, 0}, 0.0, cap_start(img, k), cap_start(img, k + 1), 0};
        if (ss_cell_centre(img->cap_level, k, &ra_c, &dec_c, q.c, &rho)) return SS_EIMG_CAPS;
        double outer = (double)img->cap_radius_deg + rho + SS_CELLCAP_EPS_DEG;
        double hi = outer + CAP_SLACK_DEG, lo = outer - CAP_SLACK_DEG;
        double cos_hi = cos((hi > 180.0 ? 180.0 : hi) * SS_DEG2RAD);
        for (uint32_t i = q.s; i < q.e; i++) { /* none farther than the cap */
            double v[3];
            star_vector(img, cap_entry(img, i), v);
            if (v[0] * q.c[0] + v[1] * q.c[1] + v[2] * q.c[2] < cos_hi) return SS_EIMG_CAPS;
        }
        if (lo > 90.0) lo = 90.0;
        q.cos_lo = cos(lo * SS_DEG2RAD);
        ss_cap_batch cb;
        if (ss_cap_batch_init(&cb, img->level, lo, 0)) return SS_EIMG_CAPS;
        ss_radec_unit(ra_c, dec_c, q.c, &sd, &cd);
        if (ss_cap_runs(&cb, ra_c, dec_c, sd, cd, cap_visit, &q) || q.missing) return SS_EIMG_CAPS;
    }
    return SS_OK;
}

/* Version 3's cell-cap section (docs/image_format.md): fields, table places after the pair section's,
 * offsets from 0 to the entries never decreasing, and each list's records below n and ascending.
 * Completeness (every record within the radius plus the cell's of its centre listed) is the writer's
 * promise. Status SS_OK or an SS_EIMG_* code. */
static int caps_ok(const unsigned char *b, ss_image *img, uint32_t after_pairs, uint32_t end)
{
    uint32_t off_start = rd32(b + 224), off_entries = rd32(b + 228), ncells = rd32(b + 232);
    uint32_t entries = rd32(b + 236), level = rd16(b + 240), rec = rd16(b + 242);
    float radius = rdf32(b + 244);
    for (int k = 248; k < 288; k++)
        if (b[k] != 0) return SS_EIMG_HEADER;
    if (!(isfinite(radius) && radius > 0.0f && radius <= 80.0f)) return SS_EIMG_HEADER;
    if (level < 1 || level > SS_MAX_LEVEL || (int64_t)ncells != ss_mesh_n_cells((int)level)) return SS_EIMG_LAYOUT;
    if (!(rec == 2 || rec == 4) || (rec == 2 && img->n_stars > 65536u)) return SS_EIMG_LAYOUT;
    if (!(off_start >= after_pairs && off_start < off_entries)) return SS_EIMG_ORDER;
    if (!table_fits(off_start, (uint64_t)ncells + 1, 4, after_pairs, off_entries) ||
        !table_fits(off_entries, entries, rec, off_entries, end))
        return SS_EIMG_SIZE;
    uint32_t starts_end = off_start + 4 * (ncells + 1);
    if (off_start != align8(after_pairs) || off_entries != align8(starts_end) || off_entries + rec * entries != end ||
        !zero_gap(b, after_pairs, off_start) || !zero_gap(b, starts_end, off_entries))
        return SS_EIMG_LAYOUT;
    img->caps = b + off_start;
    img->cap_entries = b + off_entries;
    img->n_cap_cells = ncells;
    img->n_cap_entries = entries;
    img->cap_entry = rec;
    img->cap_level = (int)level;
    img->cap_radius_deg = radius;
    if (cap_start(img, 0) != 0 || cap_start(img, ncells) != entries) return SS_EIMG_CAPS;
    for (uint32_t k = 0; k < ncells; k++) /* every offset checked before any list is read */
        if (cap_start(img, k + 1) < cap_start(img, k)) return SS_EIMG_CAPS;
    for (uint32_t k = 0; k < ncells; k++) {
        uint32_t s = cap_start(img, k), e = cap_start(img, k + 1);
        for (uint32_t i = s; i < e; i++) {
            uint32_t r = cap_entry(img, i);
            if (r >= img->n_stars || (i > s && r <= cap_entry(img, i - 1))) return SS_EIMG_CAPS;
        }
    }
    return caps_complete(img);
}

/* The header's fields past the layout: what the sensor and provenance fields may hold. */
static int header_ok(const unsigned char *b)
{
    double epoch = rdf64(b + 48);
    if (!(isfinite(epoch) && epoch >= 1900.0 && epoch <= 2100.0)) return 0;
    if (!angle_ok(rdf32(b + 56)) || !angle_ok(rdf32(b + 60)) || !angle_ok(rdf32(b + 72))) return 0;
    if (!isfinite(rdf32(b + 64)) || !isfinite(rdf32(b + 68)) || rdf32(b + 68) < 0.0f) return 0;
    unsigned nb = rd16(b + 76), min_stars = rd16(b + 78);
    if (nb < 1 || min_stars < 1 || min_stars > nb) return 0;
    if (rd32(b + 44) != 0) return 0;
    for (int k = 144; k < 160; k++)
        if (b[k] != 0) return 0;
    int k = 112;
    for (; k < 144 && b[k] != 0; k++)
        if (b[k] < 0x20 || b[k] > 0x7e) return 0;
    for (; k < 144; k++) /* NUL padding to the end */
        if (b[k] != 0) return 0;
    return 1;
}

int ss_image_open(const void *buffer, size_t length, ss_image *img)
{
    if (!img) return SS_ENULL;
    memset(img, 0, sizeof *img);
    if (!buffer) return SS_ENULL;
    const unsigned char *b = (const unsigned char *)buffer;
    if (length < 12) return SS_EIMG_TRUNC;
    if (memcmp(b, SS_IMAGE_MAGIC, 8) != 0) return SS_EIMG_MAGIC;
    unsigned version = rd16(b + 8);
    if (version < 1 || version > SS_IMAGE_VERSION) return SS_EIMG_VERSION;
    if (b[10] != 0xff || b[11] != 0xfe) return SS_EIMG_BYTEORDER;
    uint32_t want = version == 1 ? HEADER_SIZE : (version == 2 ? HEADER_SIZE_V2 : HEADER_SIZE_V3);
    if (length < want) return SS_EIMG_TRUNC;
    uint32_t header = rd32(b + 12), size = rd32(b + 16);
    if (header != want || rd16(b + 30) != RECORD_SIZE) return SS_EIMG_LAYOUT;
    if (size < want + 4) return SS_EIMG_LAYOUT;
    if (length < size) return SS_EIMG_TRUNC;
    if (length > size) return SS_EIMG_TRAILING;
#ifndef SS_FUZZING_IGNORE_CRC /* fuzz builds only: let mutated images reach the checks below */
    if (ss_crc32(b, size - 4) != rd32(b + size - 4)) return SS_EIMG_CRC;
#endif
    if (!header_ok(b)) return SS_EIMG_HEADER;

    uint32_t n = rd32(b + 20), ncells = rd32(b + 24), level = rd16(b + 28);
    uint32_t off_cells = rd32(b + 32), off_stars = rd32(b + 36), off_ids = rd32(b + 40);
    if (level < 1 || level > SS_MAX_LEVEL || (int64_t)ncells != ss_mesh_n_cells((int)level)) return SS_EIMG_LAYOUT;
    /* tables in order, aligned, inside the image before its CRC */
    if (!(off_cells < off_stars && off_stars <= off_ids)) return SS_EIMG_ORDER;
    uint32_t end = size - 4, ids_end = version == 1 ? end : rd32(b + 160);
    if (version != 1 && !(ids_end >= off_ids && ids_end <= end)) return SS_EIMG_ORDER;
    if (!table_fits(off_cells, (uint64_t)ncells + 1, 4, want, off_stars) ||
        !table_fits(off_stars, n, RECORD_SIZE, off_stars, off_ids) || !table_fits(off_ids, n, 8, off_ids, ids_end))
        return SS_EIMG_SIZE;
    /* the tables exactly where the layout puts them (nothing unchecked between or after them), padding zero */
    uint32_t cells_end = off_cells + 4 * (ncells + 1);
    if (off_cells != want || off_stars != align8(cells_end) || off_ids != off_stars + RECORD_SIZE * n ||
        off_ids + 8 * n != ids_end || !zero_gap(b, cells_end, off_stars))
        return SS_EIMG_LAYOUT;
    if (n < MIN_STARS) return SS_EIMG_STARS;
    img->data = b;
    img->size = size;
    img->level = (int)level;
    img->n_stars = n;
    img->cells = b + off_cells;
    img->stars = b + off_stars;
    img->ids = b + off_ids;
    /* cell offsets from 0 to n, never decreasing */
    if (cell_start(img, 0) != 0 || cell_start(img, ncells) != n) {
        memset(img, 0, sizeof *img);
        return SS_EIMG_ORDER;
    }
    for (uint32_t k = 0; k < ncells; k++)
        if (cell_start(img, k + 1) < cell_start(img, k)) {
            memset(img, 0, sizeof *img);
            return SS_EIMG_ORDER;
        }
    /* ids 1 .. 2^63 - 1, magnitudes in range, each cell's records by (magnitude, id) strictly */
    for (uint32_t k = 0; k < ncells; k++) {
        for (uint32_t s = cell_start(img, k); s < cell_start(img, k + 1); s++) {
            uint64_t id = rd64(img->ids + 8 * (size_t)s);
            int mag = (int16_t)rd16(img->stars + (size_t)s * RECORD_SIZE + 12);
            int ordered = 1;
            if (s > cell_start(img, k)) {
                int prev = (int16_t)rd16(img->stars + (size_t)(s - 1) * RECORD_SIZE + 12);
                uint64_t prev_id = rd64(img->ids + 8 * (size_t)(s - 1));
                ordered = prev < mag || (prev == mag && prev_id < id);
            }
            if (id < 1 || id > ID_MAX || mag < MAG_MIN || mag > MAG_MAX || !ordered) {
                memset(img, 0, sizeof *img);
                return SS_EIMG_STARS;
            }
        }
    }
    /* every record a unit vector in the cell that lists it */
    for (uint32_t k = 0; k < ncells; k++) {
        for (uint32_t s = cell_start(img, k); s < cell_start(img, k + 1); s++) {
            double v[3];
            int64_t cell;
            star_vector(img, s, v);
            double norm = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            if (!(fabs(norm - 1.0) <= UNIT_TOLERANCE) || ss_mesh_locate_vec((int)level, v, &cell) || cell != k) {
                memset(img, 0, sizeof *img);
                return SS_EIMG_RECORD;
            }
        }
    }
    if (version != 1) {
        /* version 3: the pair section ends where the cell caps begin */
        uint32_t pairs_end = version == 3 ? rd32(b + 224) : end;
        int st = pairs_end <= end ? pairs_ok(b, img, off_ids, pairs_end) : SS_EIMG_ORDER;
        if (!st && version == 3) st = caps_ok(b, img, rd32(b + 172) + 4 * (img->n_bins + 1), end);
        if (st) {
            memset(img, 0, sizeof *img);
            return st;
        }
    }
    img->version = (int)version;
    img->epoch_yr = rdf64(b + 48);
    img->fov_x_deg = rdf32(b + 56);
    img->fov_y_deg = rdf32(b + 60);
    img->mag_limit = rdf32(b + 64);
    img->min_sep_deg = rdf32(b + 68);
    img->radius_deg = rdf32(b + 72);
    img->stars_per_fov = rd16(b + 76);
    img->min_stars = rd16(b + 78);
    memcpy(img->source_sha256, b + 80, 32);
    memcpy(img->source_name, b + 112, 32);
    img->source_name[32] = '\0';
    return SS_OK;
}

int ss_image_star(const ss_image *img, int64_t k, uint64_t *id, double xyz[3], double *mag, unsigned *flags)
{
    if (!img || !img->data) return SS_ENULL;
    if (img->tier && k >= (int64_t)img->n_stars) { /* the tier's record k - n_stars */
        k -= (int64_t)img->n_stars;
        img = img->tier;
    }
    if (k < 0 || k >= (int64_t)img->n_stars) return SS_EDOMAIN;
    const unsigned char *r = img->stars + (size_t)k * RECORD_SIZE;
    if (xyz) star_vector(img, (uint32_t)k, xyz);
    if (mag) *mag = (double)(int16_t)rd16(r + 12) / 1000.0;
    if (flags) *flags = rd16(r + 14);
    if (id) *id = rd64(img->ids + 8 * (size_t)k);
    return SS_OK;
}

int ss_tier_attach(ss_image *img, const ss_image *tier)
{
    if (!img || !tier) return SS_ENULL;
    if (!img->data || !tier->data || tier->tier || tier == img) return SS_EDOMAIN;
    if (!(fabs(img->epoch_yr - tier->epoch_yr) <= 1e-6)) return SS_EDOMAIN;
    if ((uint64_t)img->n_stars + tier->n_stars >= ((uint64_t)1 << 31)) return SS_EDOMAIN;
    img->tier = tier;
    return SS_OK;
}

/* ---- queries on the image --------------------------------------------------- */

typedef struct {
    const ss_image *img;
    double c[3], cos_r;
    int64_t *out, capacity, count, n_best;
} image_query;

static double record_mag(const ss_image *img, int64_t k)
{
    return (double)(int16_t)rd16(img->stars + (size_t)k * RECORD_SIZE + 12);
}

static void keep(image_query *q, int64_t k)
{
    if (q->n_best <= 0) { /* all stars */
        if (q->count < q->capacity) q->out[q->count] = k;
        q->count++;
        return;
    }
    /* out[] holds the n brightest so far, by (magnitude, record) */
    double m = record_mag(q->img, k);
    int64_t have = q->count < q->n_best ? q->count : q->n_best;
    q->count++;
    if (have == q->n_best) {
        int64_t last = q->out[have - 1];
        double ml = record_mag(q->img, last);
        if (m > ml || (m == ml && k > last)) return;
        have--;
    }
    int64_t j = have - 1;
    while (j >= 0) {
        double mj = record_mag(q->img, q->out[j]);
        if (mj < m || (mj == m && q->out[j] < k)) break;
        q->out[j + 1] = q->out[j];
        j--;
    }
    q->out[j + 1] = k;
}

static int image_visit(void *vctx, const ss_run *r)
{
    image_query *q = (image_query *)vctx;
    const ss_image *img = q->img;
    int64_t base = (int64_t)r->octant * ss_cells_per_octant(img->level) + r->band * r->band;
    uint32_t s = cell_start(img, base + r->p1), e = cell_start(img, base + r->p2 + 1);
    for (uint32_t k = s; k < e; k++) {
        double v[3];
        star_vector(img, k, v);
        if (v[0] * q->c[0] + v[1] * q->c[1] + v[2] * q->c[2] >= q->cos_r) keep(q, k);
    }
    return 0;
}

static int image_query_run(image_query *q, double ra_deg, double dec_deg, double radius_deg)
{
    if (!q->img || !q->img->data) return SS_ENULL;
    ss_cap_batch cb;
    int st = ss_cap_batch_init(&cb, q->img->level, radius_deg, 0);
    if (st) return st;
    if (!ss_position_ok(ra_deg, dec_deg)) return SS_EDOMAIN;
    double sd, cd;
    ss_radec_unit(ra_deg, dec_deg, q->c, &sd, &cd);
    q->cos_r = cos(radius_deg * SS_DEG2RAD);
    return ss_cap_runs(&cb, ra_deg, dec_deg, sd, cd, image_visit, q);
}

int ss_image_cone(const ss_image *img, double ra_deg, double dec_deg, double radius_deg, int64_t *out,
                  int64_t capacity, int64_t *count)
{
    if (!img || !count || (!out && capacity > 0)) return SS_ENULL;
    *count = 0;
    image_query q = {img, {0, 0, 0}, 0, out, capacity < 0 ? 0 : capacity, 0, 0};
    int st = image_query_run(&q, ra_deg, dec_deg, radius_deg);
    if (st) return st;
    *count = q.count;
    if (q.count > q.capacity) return SS_ETRUNC;
    ss_sort_ids(out, q.count, q.capacity);
    return SS_OK;
}

int ss_image_verify_cone(const ss_image *img, double ra_deg, double dec_deg, double radius_deg, int64_t *out,
                         int64_t capacity, int64_t *count)
{
    if (!img || !count || (!out && capacity > 0)) return SS_ENULL;
    *count = 0;
    int64_t own = 0, more = 0;
    int st = ss_image_cone(img, ra_deg, dec_deg, radius_deg, out, capacity, &own);
    if (st && st != SS_ETRUNC) return st;
    if (!img->tier) {
        *count = own;
        return st;
    }
    int64_t room = capacity > own ? capacity - own : 0;
    int st2 = ss_image_cone(img->tier, ra_deg, dec_deg, radius_deg, room ? out + own : NULL, room, &more);
    if (st2 && st2 != SS_ETRUNC) return st2;
    for (int64_t k = 0; k < more && k < room; k++) out[own + k] += (int64_t)img->n_stars;
    *count = own + more;
    return *count > capacity ? SS_ETRUNC : SS_OK;
}

int ss_image_brightest(const ss_image *img, double ra_deg, double dec_deg, double radius_deg, int64_t n,
                       int64_t *out, int64_t *count)
{
    if (!img || !count || !out) return SS_ENULL;
    *count = 0;
    if (n < 1) return SS_EDOMAIN;
    image_query q = {img, {0, 0, 0}, 0, out, n, 0, n};
    int st = image_query_run(&q, ra_deg, dec_deg, radius_deg);
    if (st) return st;
    *count = q.count < n ? q.count : n;
    return SS_OK;
}

int ss_image_caps_cone(const ss_image *img, double ra_deg, double dec_deg, double radius_deg, int64_t *out,
                       int64_t capacity, int64_t *count)
{
    if (!img || !count || (!out && capacity > 0)) return SS_ENULL;
    *count = 0;
    if (!img->data || !img->caps) return SS_EDOMAIN;
    if (!(radius_deg > 0.0 && radius_deg <= (double)img->cap_radius_deg)) return SS_EDOMAIN;
    if (!ss_position_ok(ra_deg, dec_deg)) return SS_EDOMAIN;
    double c[3], sd, cd, cos_r = cos(radius_deg * SS_DEG2RAD);
    int64_t cell, n = 0;
    ss_radec_unit(ra_deg, dec_deg, c, &sd, &cd); /* as ss_image_cone: the same records */
    int st = ss_mesh_locate(img->cap_level, ra_deg, dec_deg, &cell);
    if (st) return st;
    for (uint32_t i = cap_start(img, cell), e = cap_start(img, cell + 1); i < e; i++) {
        uint32_t k = cap_entry(img, i);
        double v[3];
        star_vector(img, k, v);
        if (v[0] * c[0] + v[1] * c[1] + v[2] * c[2] >= cos_r) {
            if (n < capacity) out[n] = k;
            n++;
        }
    }
    *count = n;
    return n > capacity ? SS_ETRUNC : SS_OK;
}

/* ---- the pair section (version 2) ------------------------------------------- */

static int64_t angle_key(double deg, int up)
{
    double k = cos(deg * SS_DEG2RAD) * 1152921504606846976.0; /* 2^60 */
    return (int64_t)(up ? ceil(k) : floor(k));
}

int ss_image_pair_range(const ss_image *img, double lo_deg, double hi_deg, int64_t *first, int64_t *last)
{
    if (!img || !first || !last) return SS_ENULL;
    *first = *last = 0;
    if (!img->data || !img->pairs) return SS_EDOMAIN;
    if (!(lo_deg >= 0.0 && lo_deg <= hi_deg && hi_deg <= 180.0)) return SS_EDOMAIN; /* NaN fails too */
    /* keys (cosines) of the range, widened by one: the keys between them are the pairs' in [lo, hi] */
    int64_t k_hi = lo_deg <= 0.0 ? img->key_max : angle_key(lo_deg, 1) + 1;
    int64_t k_lo = hi_deg >= 180.0 ? img->key_min : angle_key(hi_deg, 0) - 1;
    if (k_hi > img->key_max) k_hi = img->key_max;
    if (k_lo < img->key_min) k_lo = img->key_min;
    if (k_lo > k_hi) return SS_OK; /* outside the section's range: no pair */
    uint32_t b0 = (uint32_t)((uint64_t)(img->key_max - k_hi) / (uint64_t)img->key_width);
    uint32_t b1 = (uint32_t)((uint64_t)(img->key_max - k_lo) / (uint64_t)img->key_width);
    *first = rd32(img->kvector + 4 * (size_t)b0);
    *last = rd32(img->kvector + 4 * (size_t)(b1 + 1));
    return SS_OK;
}

int ss_image_pair(const ss_image *img, int64_t p, uint32_t *i, uint32_t *j, double *cos_angle)
{
    if (!img || !i || !j) return SS_ENULL;
    *i = *j = 0;
    if (!img->data || !img->pairs || p < 0 || p >= (int64_t)img->n_pairs) return SS_EDOMAIN;
    pair_at(img, (uint32_t)p, i, j);
    if (cos_angle) *cos_angle = (double)record_dot(img, *i, *j) / 1152921504606846976.0;
    return SS_OK;
}
