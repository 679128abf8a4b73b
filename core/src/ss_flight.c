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
    if (!(isfinite(fov_min) && isfinite(fov_max) && fov_min > 0.0f && fov_min <= fov_max && fov_max <= 90.0f))
        return SS_EIMG_HEADER;
    if (tier_size ? !isfinite(tier_mag) : (tier_off != 0 || tier_mag != 0.0f)) return SS_EIMG_HEADER;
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
    if (!st && tier_size) {
        st = ss_image_open(b + tier_off, tier_size, &fl->tier);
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
    double half = width_px / 2.0;
    double f_wide = half / tan((double)fl->fov_max_deg * SS_DEG2RAD / 2.0);
    double f_narrow = half / tan((double)fl->fov_min_deg * SS_DEG2RAD / 2.0);
    *focal_px = 0.5 * (f_wide + f_narrow);
    *focal_tolerance = (f_narrow - f_wide) / (f_narrow + f_wide);
    return SS_OK;
}
