/*
 * The flight image (ss_flight_open): one buffer holding what a star tracker loads, the navigation image (with
 * its pair section), its verification tier and its pattern table, with the range of fields it serves. Each part
 * is checked by its own reader (ss_image_open, ss_patterns_attach, ss_tier_attach) and attached to the
 * navigation image in place: nothing is copied or allocated. Layout: docs/image_format.md.
 */
#include "starsieve.h"

#include <math.h>
#include <string.h>

#include "ss_bytes_internal.h"

#define FLIGHT_HEADER (64)

/* The header's range against the navigation image it was written with: the writer's search camera is the
 * navigation image's field Fx at the mean focal length of the narrowest and widest fields (f ~ 1 / tan(F / 2)),
 * their tolerance within the search's, and past the band search's exactly when a pattern table is there. */
static int range_fits(float fov_min, float fov_max, const ss_image *nav, int with_table)
{
    if (!(fov_min >= 0.1f && fov_min <= fov_max && fov_max <= 90.0f)) return 0;
    double f_mid, tol; /* across 2 px: focal lengths 1 / tan(F / 2) */
    ss_camera_focal_range((double)fov_min, (double)fov_max, 2.0, &f_mid, &tol);
    if (!(fabs(f_mid / ss_camera_focal_px((double)nav->fov_x_deg, 2.0) - 1.0) <= 1e-5)) return 0;
    if (!(tol <= SS_LIS_MAX_FOCAL_TOLERANCE + 1e-6)) return 0;
    return with_table ? tol > SS_LIS_BAND_TOLERANCE : tol <= SS_LIS_BAND_TOLERANCE + 1e-6;
}

/* The pattern table against the widest field: every pattern's four stars lie in one disk of radius
 * SS_PAT_DISK_FILL times the inscribed half-field of a field at most fov_max across (of the navigation image's
 * aspect), so no angle of a pattern passes that disk's diameter; and the widest fields' disks give patterns
 * of nearly that size, so the largest is more than half of it. O(patterns), on the records' exact integer
 * dot products (ss_patterns_attach has checked every star index below the image's count). */
static int patterns_fit(const ss_patterns *pt, const ss_image *nav, float fov_max)
{
    double aspect = ss_camera_focal_px((double)nav->fov_x_deg, 2.0) / ss_camera_focal_px((double)nav->fov_y_deg, 2.0);
    double diameter = SS_PAT_DISK_FILL * (double)fov_max * (aspect < 1.0 ? aspect : 1.0) * SS_DEG2RAD;
    double cos_max = cos(diameter + 1e-8);
    int64_t least = INT64_MAX; /* the least 2^60-scaled cosine of any pattern's pair */
    const uint64_t slots = (uint64_t)1 << pt->bits;
    for (uint64_t h = 0; h < slots; h++) {
        if (pt->keys[h] == SS_PAT_EMPTY) continue;
        const uint32_t *s = pt->stars + 4 * h;
        int64_t v[4][3]; /* the four records' 2^30-scaled vectors, each read once */
        for (int a = 0; a < 4; a++) {
            if (s[a] >= nav->n_stars) return 0;
            const unsigned char *r = nav->stars + (size_t)s[a] * SS_RECORD_SIZE;
            v[a][0] = rdi32(r), v[a][1] = rdi32(r + 4), v[a][2] = rdi32(r + 8);
        }
        for (int a = 0; a < 4; a++)
            for (int b = a + 1; b < 4; b++) {
                int64_t c = v[a][0] * v[b][0] + v[a][1] * v[b][1] + v[a][2] * v[b][2]; /* exact: |c| <= 3 2^60 */
                least = c < least ? c : least;
            }
    }
    double c = (double)least / 1152921504606846976.0; /* 2^60 */
    double largest = acos(c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c));
    return c >= cos_max && largest > 0.5 * diameter;
}

/* The tier's depth: a magnitude records can hold, and no tier star fainter (to the records' millimagnitude). */
static int tier_depth_fits(const ss_image *tier, float tier_mag)
{
    if (!(tier_mag >= -2.0f && tier_mag <= 30.0f)) return 0;
    for (int64_t k = 0; k < tier->n_stars; k++) {
        double mag;
        if (ss_image_star(tier, k, NULL, NULL, &mag, NULL) || mag > (double)tier_mag + 0.0015) return 0;
    }
    return 1;
}

static int little_endian_host(void)
{
    const uint32_t one = 1;
    unsigned char c;
    memcpy(&c, &one, 1);
    return c == 1;
}

int ss_flight_open(const void *buffer, size_t length, ss_flight *fl)
{
    if (!fl) return SS_ENULL;
    memset(fl, 0, sizeof *fl);
    if (!buffer) return SS_ENULL;
    const unsigned char *b = (const unsigned char *)buffer;
    if (length < 12) return SS_EIMG_TRUNC;
    if (memcmp(b, SS_FLIGHT_MAGIC, 8) != 0) return SS_EIMG_MAGIC;
    if ((b[8] | (b[9] << 8)) != SS_FLIGHT_VERSION) return SS_EIMG_VERSION;
    if (b[10] != 0xff || b[11] != 0xfe) return SS_EIMG_BYTEORDER;
    if (length < FLIGHT_HEADER) return SS_EIMG_TRUNC;
    uint32_t header = rd32(b + 12), size = rd32(b + 16);
    if (header != FLIGHT_HEADER || size < FLIGHT_HEADER + 4) return SS_EIMG_LAYOUT;
    if (length < size) return SS_EIMG_TRUNC;
    if (length > size) return SS_EIMG_TRAILING;
#ifndef SS_FUZZING_IGNORE_CRC
    if (ss_crc32(b, size - 4) != rd32(b + size - 4)) return SS_EIMG_CRC;
#endif
    uint32_t nav_off = rd32(b + 20), nav_size = rd32(b + 24), tier_off = rd32(b + 28), tier_size = rd32(b + 32);
    uint32_t pat_off = rd32(b + 36), bits = rd32(b + 40), run = rd32(b + 44), count = rd32(b + 48);
    float fov_min = rdf32(b + 52), fov_max = rdf32(b + 56), tier_mag = rdf32(b + 60);
    if (!(isfinite(fov_min) && isfinite(fov_max) && fov_min >= 0.1f && fov_min <= fov_max && fov_max <= 90.0f))
        return SS_EIMG_HEADER;
    if (tier_size ? !(tier_mag >= -2.0f && tier_mag <= 30.0f) : (tier_off != 0 || tier_mag != 0.0f))
        return SS_EIMG_HEADER;
    if (!pat_off && (bits || run || count)) return SS_EIMG_HEADER;
    /* the parts in order, each 8-aligned right after the one before, padding zero, the last ending at the CRC */
    uint32_t end = size - 4, at = FLIGHT_HEADER;
    if (nav_off != at || nav_size > end - at) return SS_EIMG_LAYOUT;
    at += nav_size;
    if (tier_size) {
        if (tier_off != align8(at) || tier_off > end || tier_size > end - tier_off || !zero_gap(b, at, tier_off))
            return SS_EIMG_LAYOUT;
        at = tier_off + tier_size;
    }
    if (pat_off) {
        if (bits < 4 || bits > 28 || run >= ((uint32_t)1 << bits) || count < 1) return SS_EIMG_HEADER;
        uint64_t pat_bytes = (uint64_t)20 << bits;
        if (pat_off != align8(at) || pat_off > end || pat_bytes > end - pat_off || !zero_gap(b, at, pat_off))
            return SS_EIMG_LAYOUT;
        at = pat_off + (uint32_t)pat_bytes;
    }
    if (at != end) return SS_EIMG_LAYOUT;
    int st = ss_image_open(b + nav_off, nav_size, &fl->nav);
    if (!st && !fl->nav.pairs) st = SS_EIMG_LAYOUT; /* a solver's image holds its pairs */
    if (!st && !range_fits(fov_min, fov_max, &fl->nav, pat_off != 0)) st = SS_EIMG_HEADER;
    if (!st && tier_size) {
        st = ss_image_open(b + tier_off, tier_size, &fl->tier);
        if (!st && !tier_depth_fits(&fl->tier, tier_mag)) st = SS_EIMG_HEADER;
        if (!st) st = ss_tier_attach(&fl->nav, &fl->tier);
    }
    if (!st && pat_off) {
        /* the table is read in place as uint32: it needs a little-endian host and a 4-aligned buffer */
        if (!little_endian_host()) st = SS_EIMG_BYTEORDER;
        else if (((uintptr_t)(b + pat_off)) % 4 != 0) st = SS_EIMG_LAYOUT;
        else {
            fl->patterns.keys = (const uint32_t *)(const void *)(b + pat_off);
            fl->patterns.stars = fl->patterns.keys + ((size_t)1 << bits);
            fl->patterns.bits = (int)bits;
            fl->patterns.longest_run = (int)run;
            fl->patterns.patterns = (int64_t)count;
            fl->patterns.fov_min_deg = fov_min;
            fl->patterns.fov_max_deg = fov_max;
            st = ss_patterns_attach(&fl->nav, &fl->patterns) ? SS_EIMG_PATTERNS : SS_OK;
            if (!st && !patterns_fit(&fl->patterns, &fl->nav, fov_max)) st = SS_EIMG_PATTERNS;
        }
    }
    if (st) {
        memset(fl, 0, sizeof *fl);
        return st;
    }
    fl->size = size;
    fl->fov_min_deg = fov_min;
    fl->fov_max_deg = fov_max;
    fl->tier_mag_limit = tier_mag;
    return SS_OK;
}

int ss_flight_search(const ss_flight *fl, int width_px, double *focal_px, double *focal_tolerance)
{
    if (!fl || !focal_px || !focal_tolerance) return SS_ENULL;
    if (!fl->nav.data || width_px < 1) return SS_EDOMAIN;
    ss_camera_focal_range((double)fl->fov_min_deg, (double)fl->fov_max_deg, (double)width_px, focal_px,
                          focal_tolerance);
    return SS_OK;
}
