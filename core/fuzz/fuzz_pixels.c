/*
 * Fuzz target for pixels to attitude: the input's first 16 bytes choose the frame's width and height (16 ..
 * 143 each), its pixel type, the finder's threshold and the camera's principal point and k1 (a fuzzed
 * camera may be refused: its status); the rest are the pixels, repeated to fill the frame (any bit pattern
 * as 8-bit, 16-bit or double pixels, NaN and infinity among them). ss_find_stars, and ss_solve_pixels
 * against a fixed version-2 image (fuzz/corpus/valid_l3_150_pairs.img, or $SS_FUZZ_IMAGE), must give a
 * status for any input, never a crash or a read outside the buffers.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "starsieve.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static unsigned char image[1 << 16];
static ss_image img;

static int load(void)
{
    static int done = 0;
    if (done) return done > 0;
    const char *path = getenv("SS_FUZZ_IMAGE") ? getenv("SS_FUZZ_IMAGE") : "fuzz/corpus/valid_l3_150_pairs.img";
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(image, 1, sizeof image, f) : 0;
    if (f) fclose(f);
    if (ss_image_open(image, n, &img) != SS_OK || !img.pairs) {
        fprintf(stderr, "fuzz_pixels: no version-2 image at %s\n", path);
        abort();
    }
    done = 1;
    return 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!load() || size < 16) return 0;
    int w = 16 + data[0] % 128, h = 16 + data[1] % 128, type = 1 + data[2] % 3;
    size_t bytes = type == SS_PIXEL_U8 ? 1 : type == SS_PIXEL_U16 ? 2 : 8, count = (size_t)w * (size_t)h;
    unsigned char *pix = malloc(count * bytes);
    if (!pix) return 0;
    size_t body = size - 16;
    for (size_t i = 0; i < count * bytes; i++) pix[i] = body ? data[16 + i % body] : 0;
    ss_solve_params p;
    ss_solve_defaults(&p);
    p.find.threshold_sigma = 1.0 + data[3] % 16;
    p.find.max_stars = 1 + data[4] % 64;
    p.camera = (ss_camera){w, h, 20.0 + 40.0 * data[5], (double)(int8_t)data[6], (double)(int8_t)data[7],
                           ((int8_t)data[8]) / 100.0, 0.0};
    p.refit_terms = data[9] % 4 - 1;
    int64_t fs = ss_find_work_size(w, h, &p.find), ws = ss_solve_work_size(&img, &p);
    int64_t need = fs > ws ? fs : ws;
    int64_t *work = malloc((size_t)(need > 0 ? need : 1) * sizeof *work);
    ss_star stars[64];
    int64_t record[64];
    ss_find_result fr;
    ss_solve_result sr;
    if (work) {
        ss_find_stars(pix, type, w, h, w, &p.find, stars, 64, &fr, work, fs);
        if (ws > 0) ss_solve_pixels(&img, &p, pix, type, w, h, w, stars, 64, record, &sr, work, ws);
    }
    free(work);
    free(pix);
    return 0;
}
