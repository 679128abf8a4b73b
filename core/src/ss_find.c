/*
 * The stars of a frame, from its pixels: what starsieve.images.stars does with sep, in the core, on the
 * caller's buffers (no allocation), its work bounded by the frame's pixels and its stack by a few hundred
 * bytes, no state kept between calls.
 *
 * 1. Background: the frame cut in meshes of background_box pixels; in each, the mean and the RMS of its
 *    pixels, clipped at 3 sigma three times; both maps median-filtered over 3 x 3 meshes and read between
 *    mesh centres by bilinear interpolation. The threshold's noise is the median of the RMS map (for integer
 *    pixels at least their quantisation's, 1 / sqrt(12); a flat double frame's, that of its range in 16 bits).
 *    A double frame is read as (v - off) / scale, its values in [-1, 1], before anything is computed (the rows
 *    below hold floats): the same stars in the frame times any factor, plus any offset; its background, noise
 *    and fluxes come back in its own units.
 * 2. Hot pixels: a pixel 5 RMS above the background whose eight neighbours all hold under a quarter of its
 *    excess (no PSF is that sharp) reads as its neighbours' median from here on.
 * 3. Detection: the background-subtracted frame through the 3 x 3 matched filter [1 2 1; 2 4 2; 1 2 1] / 16;
 *    a pixel is a detection pixel where it exceeds threshold_sigma times the filtered noise (0.375 RMS).
 *    Stars are 8-connected groups of at least min_pixels detection pixels.
 * 4. Each group: its flux (its pixels above the background), its barycentre, its saturation, and its
 *    widths: the standard deviations along its major and minor axes of its pixels more than
 *    threshold_sigma RMS up (unfiltered), weighted by their excess. A minor width under min_width_px (a hot
 *    pixel, a one-pixel cosmic ray: one pixel, two, or a line of them read 0; the faintest star, three
 *    pixels in an L, reads 0.33, so the default is 0.3) or a major one over max_elongation times the minor (a
 *    streak) rejects it.
 * 5. Centroids: the windowed position (Source Extractor's XWIN): a Gaussian window of sigma WIN_SCALE times
 *    the frame's PSF width (the median width of its 9 brightest unsaturated stars, whose light is nearly all
 *    past the threshold) or the group's own if wider (a saturated star), between 0.5 and 20 px, moved by
 *    twice the weighted mean offset until it moves less than 1e-4 px (at most 16 times); a window that runs
 *    off (more than 2 px, or no light) leaves the barycentre.
 * 6. Brightest first (flux, then row, then column), at most max_stars, in the frame convention: the origin
 *    at the detector's centre, x right, y down.
 */
#include <math.h>
#include <string.h>

#include "starsieve.h"
#include "ss_identify_internal.h" /* ss_median */

#define MESH_MAX (4096) /* meshes a frame may have */
#define HOT_SIGMA (5.0)
#define HOT_RATIO (0.25)
#define FILTER_NOISE (0.375) /* sqrt(sum k^2) / sum k of the 3 x 3 kernel */
#define WIN_NSIG (4.0)
#define QUANTUM_NOISE (0.28867513459481287) /* 1 / sqrt(12) */
#define WIN_STEPS (16)
#define WIN_SCALE (1.15) /* window sigma over the PSF width: the best on simulated PSFs of sigma 0.65-1.5 px */
#define FRAME_PSF_STARS (9) /* the brightest stars whose median width is the frame's PSF */

enum { BELOW = 0, DETECTED = 1, VISITED = 2, HOT = 3, HOT_VISITED = 4 };

typedef struct {
    double sum, sx, sy;            /* light above the background, and its first moments (column, row) */
    double tw, tx, ty, txx, tyy, txy; /* the moments of the pixels past the raw threshold */
    int64_t pixels;
    int64_t x0, x1, y0, y1;
    int saturated;
} blob;

typedef struct {
    const void *pix;
    int type, w, h;
    int64_t stride;
    double off, scale; /* a double frame's values are read as (v - off) / scale, in [-1, 1]; integers as they are */
    int nx, ny, box;
    double *back, *rms; /* mesh maps, nx * ny each */
    unsigned char *mask;
} frame;

static double raw(const frame *f, int64_t x, int64_t y)
{
    int64_t i = y * f->stride + x;
    switch (f->type) {
    case SS_PIXEL_U8: return (double)((const uint8_t *)f->pix)[i];
    case SS_PIXEL_U16: return (double)((const uint16_t *)f->pix)[i];
    default: return (((const double *)f->pix)[i] - f->off) / f->scale;
    }
}

/* The background at (x, y): the mesh maps read between mesh centres (bilinear, held at the edges). */
static void background_at(const frame *f, double x, double y, double *b, double *r)
{
    double gx = (x + 0.5) / f->box - 0.5, gy = (y + 0.5) / f->box - 0.5;
    gx = gx < 0.0 ? 0.0 : (gx > f->nx - 1 ? f->nx - 1 : gx);
    gy = gy < 0.0 ? 0.0 : (gy > f->ny - 1 ? f->ny - 1 : gy);
    int ix = (int)gx, iy = (int)gy;
    if (ix > f->nx - 2) ix = f->nx > 1 ? f->nx - 2 : 0;
    if (iy > f->ny - 2) iy = f->ny > 1 ? f->ny - 2 : 0;
    double tx = f->nx > 1 ? gx - ix : 0.0, ty = f->ny > 1 ? gy - iy : 0.0;
    int jx = f->nx > 1 ? ix + 1 : ix, jy = f->ny > 1 ? iy + 1 : iy;
    const double *m[2] = {f->back, f->rms};
    double out[2];
    for (int k = 0; k < 2; k++) {
        double a = m[k][iy * f->nx + ix], c = m[k][iy * f->nx + jx], d = m[k][jy * f->nx + ix], e = m[k][jy * f->nx + jx];
        out[k] = (a * (1.0 - tx) + c * tx) * (1.0 - ty) + (d * (1.0 - tx) + e * tx) * ty;
    }
    *b = out[0];
    if (r) *r = out[1];
}

/* The background along row y, out[0 .. w-1] (floats, for the detection pass): the same bilinear read as
 * background_at, the mesh values interpolated down to the row once (tmp[nx]), then across, a step a pixel;
 * *low the least of it. */
static void row_background(const frame *f, int64_t y, double *tmp, float *out, double *low)
{
    double gy = (y + 0.5) / f->box - 0.5;
    gy = gy < 0.0 ? 0.0 : (gy > f->ny - 1 ? f->ny - 1 : gy);
    int iy = (int)gy;
    if (iy > f->ny - 2) iy = f->ny > 1 ? f->ny - 2 : 0;
    double ty = f->ny > 1 ? gy - iy : 0.0;
    int jy = f->ny > 1 ? iy + 1 : iy;
    double least = HUGE_VAL;
    for (int k = 0; k < f->nx; k++) {
        tmp[k] = f->back[iy * f->nx + k] * (1.0 - ty) + f->back[jy * f->nx + k] * ty;
        least = tmp[k] < least ? tmp[k] : least;
    }
    *low = least; /* linear between the values: never below the least */
    /* across: held before the first mesh centre and past the last, linear between centres */
    double half = 0.5 * f->box - 0.5; /* the first centre's column */
    int64_t x = 0;
    for (; x < f->w && x <= half; x++) out[x] = (float)tmp[0];
    for (int k = 0; k + 1 < f->nx; k++) {
        double c0 = half + (double)k * f->box, step = (tmp[k + 1] - tmp[k]) / f->box, v = tmp[k] + step * ((double)x - c0);
        int64_t end = (int64_t)floor(c0 + f->box);
        for (; x < f->w && x <= end; x++, v += step) out[x] = (float)v;
    }
    for (; x < f->w; x++) out[x] = (float)tmp[f->nx - 1];
}

/* The median of eight values (sorted in place). */
static double median8(double *v)
{
    for (int a = 1; a < 8; a++) {
        double t = v[a];
        int b = a - 1;
        while (b >= 0 && v[b] > t) {
            v[b + 1] = v[b];
            b--;
        }
        v[b + 1] = t;
    }
    return 0.5 * (v[3] + v[4]);
}

/* A pixel's light above the background there, a hot pixel read as its neighbours' median. */
static double over(const frame *f, int64_t x, int64_t y, double b);

static double excess(const frame *f, int64_t x, int64_t y)
{
    double b;
    background_at(f, (double)x, (double)y, &b, NULL);
    return over(f, x, y, b);
}

/* One pass of mesh_stats over rows y0, y0 + step, ... and columns x0, x0 + step, ... of type T, each value
 * read as (src[x] - off) / scale. */
#define MESH_PASS(T, off, scale)                                                                                  \
    for (int64_t y = y0; y < y1; y += step) {                                                                     \
        const T *src = (const T *)f->pix + y * f->stride;                                                         \
        for (int64_t x = x0; x < x1; x += step) {                                                                 \
            double v = ((double)src[x] - (off)) / (scale);                                                        \
            if (it == 0 || (v >= lo && v <= hi)) {                                                                \
                n += 1.0;                                                                                         \
                sum += v;                                                                                         \
                sum2 += v * v;                                                                                    \
            }                                                                                                     \
        }                                                                                                         \
    }

/* Mean and RMS of a mesh's pixels (every fourth one each way, at least 256 of them: plenty for two numbers),
 * clipped at 3 sigma three times. */
static void mesh_stats(const frame *f, int mx, int my, double *mean, double *rms)
{
    int step = f->box >= 64 ? 4 : (f->box >= 32 ? 2 : 1);
    int64_t x0 = (int64_t)mx * f->box, y0 = (int64_t)my * f->box;
    int64_t x1 = x0 + f->box < f->w ? x0 + f->box : f->w, y1 = y0 + f->box < f->h ? y0 + f->box : f->h;
    double m = 0.0, s = INFINITY, kept = -1.0;
    for (int it = 0; it < 4; it++) {
        double n = 0.0, sum = 0.0, sum2 = 0.0, lo = m - 3.0 * s, hi = m + 3.0 * s;
        switch (f->type) {
        case SS_PIXEL_U8: MESH_PASS(uint8_t, 0.0, 1.0) break;
        case SS_PIXEL_U16: MESH_PASS(uint16_t, 0.0, 1.0) break;
        default: MESH_PASS(double, f->off, f->scale) break;
        }
        if (n < 2.0) break;
        m = sum / n;
        double var = sum2 / n - m * m;
        s = var > 0.0 ? sqrt(var) : 0.0;
        if (s == 0.0 || n == kept) break; /* the clip kept every pixel: it has converged */
        kept = n;
    }
    *mean = m;
    *rms = isfinite(s) ? s : 0.0;
}

/* The 3 x 3 median filter of a mesh map (out = in filtered; tmp holds nx * ny). */
static void median_filter(const double *in, double *out, int nx, int ny)
{
    for (int y = 0; y < ny; y++)
        for (int x = 0; x < nx; x++) {
            double v[9], sorted[9];
            int k = 0;
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++) {
                    int xx = x + dx, yy = y + dy;
                    if (xx >= 0 && xx < nx && yy >= 0 && yy < ny) v[k++] = in[yy * nx + xx];
                }
            out[y * nx + x] = ss_median(v, sorted, k);
        }
}

void ss_find_defaults(ss_find_params *p)
{
    memset(p, 0, sizeof *p);
    p->threshold_sigma = 3.0;
    p->min_pixels = 3;
    p->background_box = 64;
    p->min_width_px = 0.3;
    p->max_elongation = 4.0;
    p->max_stars = 50;
    p->saturation = 0.0;
}

static int params_ok(const ss_find_params *p, int w, int h, int type)
{
    return p->threshold_sigma >= 1.0 && p->threshold_sigma <= 1000.0 && p->min_pixels >= 1 &&
           p->min_pixels <= 10000 && p->background_box >= 8 && p->background_box <= 4096 &&
           p->min_width_px >= 0.0 && p->min_width_px <= 10.0 && p->max_elongation >= 1.0 &&
           p->max_elongation <= 1000.0 && p->max_stars >= 1 && p->max_stars <= SS_FIND_MAX_STARS &&
           p->saturation >= 0.0 && isfinite(p->saturation) && w >= 16 && h >= 16 && w <= 65536 && h <= 65536 &&
           (int64_t)w * h <= SS_FIND_MAX_PIXELS && (type == SS_PIXEL_U8 || type == SS_PIXEL_U16 || type == SS_PIXEL_F64);
}

static int mesh_box(const ss_find_params *p, int w, int h)
{
    int side = w < h ? w : h, box = p->background_box;
    if (box > side / 4) box = side / 4 > 8 ? side / 4 : 8;
    /* at most MESH_MAX meshes: a larger box for a larger frame */
    while ((int64_t)((w + box - 1) / box) * ((h + box - 1) / box) > MESH_MAX) box *= 2;
    return box;
}

/* Work, in int64 entries: the mask (a byte a pixel), the flood fill's stack (an int32 a pixel), four rows of
 * the filter, the mesh maps and the groups. */
#define BLOB_WORDS SS_FIND_MAX_BLOBS *(int64_t)((sizeof(blob) + 7) / 8)
int64_t ss_find_work_size(int width, int height, const ss_find_params *p)
{
    if (!p || width < 16 || height < 16 || width > 65536 || height > 65536 ||
        (int64_t)width * height > SS_FIND_MAX_PIXELS)
        return 0;
    int64_t px = (int64_t)width * height;
    return (px + 7) / 8 + (4 * px + 7) / 8 + 10 * (int64_t)width + 5 * MESH_MAX + BLOB_WORDS + SS_FIND_MAX_BLOBS + 16;
}

/* The blob order: the brighter first, then the upper, then the left. */
static int brighter(const blob *a, const blob *b)
{
    if (a->sum != b->sum) return a->sum > b->sum;
    double ay = a->sy / a->sum, by = b->sy / b->sum;
    if (ay != by) return ay < by;
    return a->sx / a->sum < b->sx / b->sum;
}

/* Widths (sigma along the major and minor axes) of a blob's pixels past the raw threshold. */
static void widths(const blob *b, double *major, double *minor)
{
    if (!(b->tw > 0.0)) {
        *major = *minor = 0.0;
        return;
    }
    double mx = b->tx / b->tw, my = b->ty / b->tw;
    double cxx = b->txx / b->tw - mx * mx, cyy = b->tyy / b->tw - my * my, cxy = b->txy / b->tw - mx * my;
    double half = 0.5 * (cxx + cyy), root = sqrt(0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy);
    *major = sqrt(fmax(half + root, 0.0));
    *minor = sqrt(fmax(half - root, 0.0));
}

/* A pixel's light above a given background level, a hot pixel read as its neighbours' median. */
static double over(const frame *f, int64_t x, int64_t y, double b)
{
    unsigned char m = f->mask[y * f->w + x];
    if (m != HOT && m != HOT_VISITED) return raw(f, x, y) - b;
    double v[8];
    int k = 0;
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            if (!dx && !dy) continue;
            int64_t xx = x + dx, yy = y + dy;
            xx = xx < 0 ? 0 : (xx >= f->w ? f->w - 1 : xx);
            yy = yy < 0 ? 0 : (yy >= f->h ? f->h - 1 : yy);
            v[k++] = raw(f, xx, yy) - b;
        }
    return median8(v);
}

/* The windowed centroid of a star starting at (x, y) with window sigma sig, over the background at its
 * centre (the background barely changes across a window); 0 if the window runs off. */
static int windowed(const frame *f, double sig, double *x, double *y)
{
    double x0 = *x, y0 = *y, cx = x0, cy = y0, r = WIN_NSIG * sig, inv = 1.0 / (2.0 * sig * sig), b;
    background_at(f, x0, y0, &b, NULL);
    for (int it = 0; it < WIN_STEPS; it++) {
        int64_t xa = (int64_t)floor(cx - r), xb = (int64_t)ceil(cx + r), ya = (int64_t)floor(cy - r),
                yb = (int64_t)ceil(cy + r);
        if (xa < 0) xa = 0;
        if (ya < 0) ya = 0;
        if (xb > f->w - 1) xb = f->w - 1;
        if (yb > f->h - 1) yb = f->h - 1;
        double sw = 0.0, dx = 0.0, dy = 0.0;
        for (int64_t yy = ya; yy <= yb; yy++)
            for (int64_t xx = xa; xx <= xb; xx++) {
                double ex = xx - cx, ey = yy - cy, r2 = ex * ex + ey * ey;
                if (r2 > r * r) continue;
                double wv = exp(-r2 * inv) * over(f, xx, yy, b);
                sw += wv;
                dx += wv * ex;
                dy += wv * ey;
            }
        if (!(sw > 0.0)) return 0;
        double sx = 2.0 * dx / sw, sy = 2.0 * dy / sw;
        cx += sx;
        cy += sy;
        if (hypot(cx - x0, cy - y0) > 2.0 || !isfinite(cx) || !isfinite(cy)) return 0;
        if (sx * sx + sy * sy < 1e-8) break;
    }
    *x = cx, *y = cy;
    return 1;
}

/* Row `load` of integer type T less its background, into row[]. */
#define LOAD_ROW(T)                                                                                               \
    {                                                                                                             \
        const T *src = (const T *)pixels + load * row_stride;                                                     \
        T most = src[0];                                                                                          \
        for (int64_t x = 0; x < width; x++) row[x] = (float)src[x] - bgf[x];                                     \
        for (int64_t x = 1; x < width; x++) most = src[x] > most ? src[x] : most;                                 \
        row_top[load % 4] = (double)most - bg_low;                                                                \
    }

/* A double frame's range: off and scale that read its values into [-1, 1] (so that the finder, whose rows are
 * floats, finds the same stars in the frame times any factor, plus any offset); 0 if a value is not finite. */
static int double_range(const double *pix, int64_t width, int64_t height, int64_t row_stride, double *off,
                        double *scale)
{
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (int64_t y = 0; y < height; y++) {
        const double *src = pix + y * row_stride;
        int finite = 1;
        for (int64_t x = 0; x < width; x++) {
            double v = src[x];
            finite &= isfinite(v) != 0;
            lo = v < lo ? v : lo;
            hi = v > hi ? v : hi;
        }
        if (!finite) return 0;
    }
    *off = 0.5 * lo + 0.5 * hi; /* halves first: never past the largest double */
    *scale = 0.5 * hi - 0.5 * lo;
    if (!(*scale > 0.0)) *scale = 1.0; /* a flat frame: read as it is */
    return 1;
}

int ss_find_stars(const void *pixels, int type, int width, int height, int64_t row_stride, const ss_find_params *p,
                  ss_star *stars, int64_t capacity, ss_find_result *res, int64_t *work, int64_t work_size)
{
    if (!p || !res || !work || !pixels || (capacity > 0 && !stars)) return SS_ENULL;
    memset(res, 0, sizeof *res);
    if (!params_ok(p, width, height, type) || row_stride < width || capacity < 0) return SS_EDOMAIN;
    if (work_size < ss_find_work_size(width, height, p)) return SS_ETRUNC;
    int64_t npx = (int64_t)width * height;
    frame f = {pixels, type, width, height, row_stride, 0.0, 1.0, 0, 0, mesh_box(p, width, height), NULL, NULL, NULL};
    if (type == SS_PIXEL_F64 && !double_range((const double *)pixels, width, height, row_stride, &f.off, &f.scale))
        return SS_EDOMAIN; /* a pixel that is not a number: no frame */
    f.nx = (width + f.box - 1) / f.box;
    f.ny = (height + f.box - 1) / f.box;
    /* the work buffer: mask | stack | rows | meshes | blobs | order */
    unsigned char *mask = (unsigned char *)work;
    int32_t *stack = (int32_t *)(work + (npx + 7) / 8);
    double *rowmem = (double *)(work + (npx + 7) / 8 + (4 * npx + 7) / 8);
    float *rows = (float *)rowmem; /* 4 rows of the excess and 4 of their horizontal filter, in floats */
    double *meshes = rowmem + 8 * (int64_t)width; /* rows and their horizontal filter (8 rows); the maps (4
                                                    MESH_MAX), then a row's background and its mesh column
                                                    values (2 width + MESH_MAX) */
    blob *blobs = (blob *)(meshes + 4 * MESH_MAX + 2 * (int64_t)width + MESH_MAX);
    int64_t *order = (int64_t *)(blobs + SS_FIND_MAX_BLOBS);
    f.mask = mask;
    /* 1: the background */
    int nm = f.nx * f.ny;
    double *raw_back = meshes, *raw_rms = meshes + nm;
    f.back = meshes + 2 * nm;
    f.rms = meshes + 3 * nm;
    for (int my = 0; my < f.ny; my++)
        for (int mx = 0; mx < f.nx; mx++) mesh_stats(&f, mx, my, raw_back + my * f.nx + mx, raw_rms + my * f.nx + mx);
    median_filter(raw_back, f.back, f.nx, f.ny);
    median_filter(raw_rms, f.rms, f.nx, f.ny);
    for (int k = 0; k < nm; k++) raw_back[k] = f.rms[k];
    for (int a = 1; a < nm; a++) { /* the median of the RMS map */
        double t = raw_back[a];
        int b = a - 1;
        while (b >= 0 && raw_back[b] > t) {
            raw_back[b + 1] = raw_back[b];
            b--;
        }
        raw_back[b + 1] = t;
    }
    double rms = nm % 2 ? raw_back[nm / 2] : 0.5 * (raw_back[nm / 2 - 1] + raw_back[nm / 2]);
    double bsum = 0.0;
    for (int k = 0; k < nm; k++) bsum += f.back[k];
    res->background = bsum / nm * f.scale + f.off;
    /* integer pixels hold at least their quantisation's noise, 1 / sqrt(12) of a unit: a sky under one unit
     * reads as a constant, and its stars still stand out */
    /* (a flat double frame: the quantisation of its range in 16 bits, 2 / 65535 of [-1, 1]) */
    if (type != SS_PIXEL_F64 && rms < QUANTUM_NOISE) rms = QUANTUM_NOISE;
    if (type == SS_PIXEL_F64 && rms == 0.0) rms = QUANTUM_NOISE * (2.0 / 65535.0);
    res->background_rms = rms * f.scale;
    if (!(rms > 0.0)) return SS_EDOMAIN; /* a frame without noise is no camera's */
    double saturation = p->saturation > 0.0 ? (p->saturation - f.off) / f.scale
                                            : (type == SS_PIXEL_U8 ? 255.0 : (type == SS_PIXEL_U16 ? 65535.0 : HUGE_VAL));
    double raw_t = p->threshold_sigma * rms, filt_t = p->threshold_sigma * rms * FILTER_NOISE, hot_t = HOT_SIGMA * rms;
    memset(mask, BELOW, (size_t)npx);
    /* 2 and 3, a row at a time: rows (a ring of 4) hold the excess of rows y-1 .. y+2; a row's hot pixels are
     * repaired once the row after it is read, and row y is filtered over rows y-1 .. y+1 (all repaired) */
    int64_t hot = 0;
    double *tmp = meshes + 4 * MESH_MAX, row_top[4];
    float *hrows = rows + 4 * (int64_t)width, *bgf = (float *)(rows + 8 * (int64_t)width);
    int row_hot[4] = {0, 0, 0, 0};
    for (int64_t y = -2; y < height; y++) {
        int64_t load = y + 2;
        if (load < height) {
            float *row = rows + (load % 4) * width;
            double bg_low;
            row_background(&f, load, tmp, bgf, &bg_low);
            switch (type) {
            case SS_PIXEL_U8: LOAD_ROW(uint8_t) break;
            case SS_PIXEL_U16: LOAD_ROW(uint16_t) break;
            default: { /* in double until the value is over the background: the float holds the excess */
                const double *src = (const double *)pixels + load * row_stride;
                double most = -HUGE_VAL;
                for (int64_t x = 0; x < width; x++) {
                    double v = (src[x] - f.off) / f.scale;
                    row[x] = (float)(v - (double)bgf[x]);
                    most = v > most ? v : most;
                }
                row_top[load % 4] = most - bg_low;
            } break;
            }
        }
        int64_t fix = y + 1; /* row fix + 1 is read now (or fix is the last row) */
        if (fix >= 0 && fix < height) row_hot[fix % 4] = 0;
        if (fix >= 0 && fix < height && row_top[fix % 4] > hot_t) { /* a row of no pixel 5 sigma up has no hot one */
            float *up = rows + ((fix > 0 ? fix - 1 : fix + 1 < height ? fix + 1 : fix) % 4) * width;
            float *mid = rows + (fix % 4) * width;
            float *dn = rows + ((fix + 1 < height ? fix + 1 : fix > 0 ? fix - 1 : fix) % 4) * width;
            float hot_f = (float)hot_t;
            for (int64_t x = 0; x < width; x++) {
                if (!(x & 15) && x + 16 <= width) { /* sixteen pixels at a time: most hold nothing 5 sigma up */
                    float most16 = mid[x];
                    for (int k = 1; k < 16; k++) most16 = mid[x + k] > most16 ? mid[x + k] : most16;
                    if (!(most16 > hot_f)) {
                        x += 15;
                        continue;
                    }
                }
                double v = mid[x];
                if (!(v > hot_t)) continue;
                int64_t xl = x > 0 ? x - 1 : x + 1, xr = x + 1 < width ? x + 1 : x - 1;
                double nb[8] = {up[xl], up[x], up[xr], mid[xl], mid[xr], dn[xl], dn[x], dn[xr]}, most = nb[0];
                for (int k = 1; k < 8; k++) most = nb[k] > most ? nb[k] : most;
                if (most < HOT_RATIO * v) {
                    mid[x] = (float)median8(nb);
                    mask[fix * width + x] = HOT;
                    row_hot[fix % 4] = 1;
                    hot++;
                }
            }
        }
        if (fix >= 0 && fix < height) { /* the filter's horizontal pass of the repaired row: [1 2 1] */
            const float *mid = rows + (fix % 4) * width;
            float *hr = hrows + (fix % 4) * width;
            hr[0] = 2.0f * mid[0] + 2.0f * mid[1 < width ? 1 : 0];
            for (int64_t x = 1; x + 1 < width; x++) hr[x] = mid[x - 1] + 2.0f * mid[x] + mid[x + 1];
            hr[width - 1] = 2.0f * mid[width - 1] + 2.0f * mid[width - 2];
        }
        if (y >= 0) { /* the vertical pass: [1 2 1] over rows y-1 .. y+1 (reflected at the edges) */
            const float *up = hrows + ((y > 0 ? y - 1 : y + 1 < height ? y + 1 : y) % 4) * width;
            const float *mid = hrows + (y % 4) * width;
            const float *dn = hrows + ((y + 1 < height ? y + 1 : y > 0 ? y - 1 : y) % 4) * width;
            unsigned char *mrow = mask + y * width;
            float t16 = (float)(16.0 * filt_t);
            if (row_hot[y % 4]) /* a row with a hot pixel keeps its mark */
                for (int64_t x = 0; x < width; x++) {
                    unsigned char m = mrow[x], d = (unsigned char)(up[x] + 2.0f * mid[x] + dn[x] > t16);
                    mrow[x] = m == HOT ? m : d;
                }
            else
                for (int64_t x = 0; x < width; x++) mrow[x] = (unsigned char)(up[x] + 2.0f * mid[x] + dn[x] > t16);
        }
    }
    res->rejected = hot;
    /* 4: the groups, by flood fill from each detection pixel in row order */
    int64_t nb = 0;
    for (int64_t seed = 0; seed < npx; seed++) {
        if (!(seed & 7) && seed + 8 <= npx) { /* eight pixels of nothing at a time */
            uint64_t word;
            memcpy(&word, mask + seed, sizeof word);
            if (word == 0) {
                seed += 7;
                continue;
            }
        }
        if (mask[seed] != DETECTED) continue;
        blob b;
        memset(&b, 0, sizeof b);
        b.x0 = b.x1 = seed % width;
        b.y0 = b.y1 = seed / width;
        int64_t top = 0;
        stack[top++] = (int32_t)seed;
        mask[seed] = VISITED;
        while (top > 0) {
            int64_t i = stack[--top], x = i % width, y = i / width;
            double v = excess(&f, x, y), r = raw(&f, x, y);
            b.pixels++;
            b.sum += v;
            b.sx += v * x;
            b.sy += v * y;
            if (v > raw_t) {
                b.tw += v;
                b.tx += v * x;
                b.ty += v * y;
                b.txx += v * x * x;
                b.tyy += v * y * y;
                b.txy += v * x * y;
            }
            if (r >= 0.98 * saturation) b.saturated = 1;
            b.x0 = x < b.x0 ? x : b.x0;
            b.x1 = x > b.x1 ? x : b.x1;
            b.y0 = y < b.y0 ? y : b.y0;
            b.y1 = y > b.y1 ? y : b.y1;
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++) {
                    int64_t xx = x + dx, yy = y + dy;
                    if ((!dx && !dy) || xx < 0 || yy < 0 || xx >= width || yy >= height) continue;
                    int64_t j = yy * width + xx;
                    if (mask[j] == DETECTED) { /* each pixel pushed once: the stack never passes npx */
                        mask[j] = VISITED;
                        stack[top++] = (int32_t)j;
                    }
                }
        }
        if (b.pixels < p->min_pixels || !(b.sum > 0.0)) continue;
        res->detections++;
        if (nb < SS_FIND_MAX_BLOBS) {
            blobs[nb++] = b;
        } else { /* keep the brightest SS_FIND_MAX_BLOBS: this one replaces the faintest if brighter */
            int64_t faint = 0;
            for (int64_t k = 1; k < nb; k++)
                if (brighter(blobs + faint, blobs + k)) faint = k;
            if (brighter(&b, blobs + faint)) blobs[faint] = b;
        }
    }
    /* 6 (the order), then 4's rejection and 5 on the way, until max_stars are kept */
    for (int64_t k = 0; k < nb; k++) order[k] = k;
    for (int64_t a = 1; a < nb; a++) { /* insertion sort: the groups are few, and mostly in order already */
        int64_t t = order[a], c = a - 1;
        while (c >= 0 && brighter(blobs + t, blobs + order[c])) {
            order[c + 1] = order[c];
            c--;
        }
        order[c + 1] = t;
    }
    int64_t kept = 0, limit = capacity < p->max_stars ? capacity : p->max_stars;
    /* the frame's PSF: the median width of its brightest unsaturated stars (their light is nearly all past
     * the threshold, so their width is the PSF's; a faint star's is the part of it above the noise) */
    double best[FRAME_PSF_STARS];
    int nbest = 0;
    for (int64_t k = 0; k < nb && nbest < FRAME_PSF_STARS; k++) {
        const blob *b = blobs + order[k];
        double major, minor;
        widths(b, &major, &minor);
        if (b->saturated || minor < p->min_width_px || major > p->max_elongation * fmax(minor, 1e-6)) continue;
        double w = 0.5 * (major + minor);
        int at = nbest++;
        while (at > 0 && best[at - 1] > w) best[at] = best[at - 1], at--;
        best[at] = w;
    }
    double psf = nbest ? 0.5 * (best[(nbest - 1) / 2] + best[nbest / 2]) : 0.0;
    for (int64_t k = 0; k < nb && kept < limit; k++) {
        const blob *b = blobs + order[k];
        double major, minor;
        widths(b, &major, &minor);
        if (minor < p->min_width_px || major > p->max_elongation * fmax(minor, 1e-6)) {
            res->rejected++;
            continue;
        }
        double own = 0.5 * (major + minor), x = b->sx / b->sum, y = b->sy / b->sum;
        double sig = WIN_SCALE * (b->saturated || own > psf ? own : psf);
        sig = sig < 0.5 ? 0.5 : (sig > 20.0 ? 20.0 : sig);
        windowed(&f, sig, &x, &y);
        ss_star *s = stars + kept++;
        s->x_px = x - (width - 1) / 2.0;
        s->y_px = y - (height - 1) / 2.0;
        s->flux = b->sum * f.scale;
        if (!isfinite(s->flux)) return SS_EDOMAIN; /* a double frame's light past what a double holds */
        s->pixels = (int32_t)b->pixels;
        s->saturated = b->saturated;
    }
    res->found = kept;
    return SS_OK;
}
