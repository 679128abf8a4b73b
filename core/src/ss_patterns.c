/*
 * The pattern table's check: ss_patterns_attach validates a table of four-star patterns (identify/patterns.py
 * builds it) against an opened image once, so that every lookup of the search stays in its arrays and finds
 * each key as the Python reference does.
 */
#include "starsieve.h"

#include <math.h>

/* A key's home slot: the top bits of key x 2^64 / phi. */
static uint64_t home_of(uint32_t key, int bits) { return ((uint64_t)key * 0x9E3779B97F4A7C15ULL) >> (64 - bits); }

int ss_patterns_attach(ss_image *img, const ss_patterns *pt)
{
    if (!img || !pt || !pt->keys || !pt->stars) return SS_ENULL;
    if (!img->data || pt->bits < 4 || pt->bits > 28 || pt->longest_run < 0 || pt->patterns < 1) return SS_EDOMAIN;
    if (!(pt->fov_min_deg >= 0.1 && pt->fov_min_deg <= pt->fov_max_deg && pt->fov_max_deg <= 90.0)) return SS_EDOMAIN;
    const uint64_t slots = (uint64_t)1 << pt->bits, mask = slots - 1;
    const uint32_t max_key = SS_PAT_BINS * SS_PAT_BINS * SS_PAT_BINS * SS_PAT_BINS * SS_PAT_BINS;
    uint64_t empty = slots; /* an empty slot: the walk starts after it, so no run wraps past its start */
    for (uint64_t h = 0; h < slots && empty == slots; h++)
        if (pt->keys[h] == SS_PAT_EMPTY) empty = h;
    if (empty == slots) return SS_EDOMAIN;
    int64_t used = 0;
    uint64_t run_start = (empty + 1) & mask; /* the first slot after the last empty one */
    for (uint64_t step = 1; step <= slots; step++) {
        uint64_t h = (empty + step) & mask;
        uint32_t key = pt->keys[h];
        if (key == SS_PAT_EMPTY) {
            run_start = (h + 1) & mask;
            continue;
        }
        if (key >= max_key) return SS_EDOMAIN;
        const uint32_t *s = pt->stars + 4 * h;
        for (int a = 0; a < 4; a++)
            if (s[a] >= img->n_stars || (a > 0 && s[a] <= s[a - 1])) return SS_EDOMAIN;
        uint64_t home = home_of(key, pt->bits), from_home = (h - home) & mask, in_run = (h - run_start) & mask;
        if (from_home > (uint64_t)pt->longest_run || from_home > in_run) return SS_EDOMAIN;
        used++;
    }
    if (used != pt->patterns) return SS_EDOMAIN;
    img->patterns = pt;
    return SS_OK;
}
