/*
 * Fuzz target for the lost-in-space matcher's inputs: the input bytes are
 * centroids (16 bytes each: x, y as doubles, any bit pattern: NaN, infinity,
 * duplicates, collinear lines, a thousand of them, none) identified against
 * a fixed version-2 image (fuzz/corpus/valid_l3_150_pairs.img, or
 * $SS_FUZZ_IMAGE), lost in space and tracked from a fixed prior. Any input
 * must give a status, never a crash or a read outside the buffers.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "starsieve.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static unsigned char image[1 << 16];
static ss_image img;
static int64_t *work, work_size;
static ss_lis_params params;
static ss_camera camera = {1024, 1024, 3889.0, 0.0, 0.0, 0.0, 0.0};

static int load(void)
{
    static int done = 0;
    if (done) return done > 0;
    const char *path = getenv("SS_FUZZ_IMAGE") ? getenv("SS_FUZZ_IMAGE") : "fuzz/corpus/valid_l3_150_pairs.img";
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(image, 1, sizeof image, f) : 0;
    if (f) fclose(f);
    ss_lis_defaults(&params);
    if (ss_image_open(image, n, &img) != SS_OK || !img.pairs) {
        fprintf(stderr, "fuzz_identify: no version-2 image at %s\n", path);
        abort();
    }
    work_size = ss_lis_work_size(&img, &camera, &params);
    work = malloc((size_t)work_size * sizeof *work);
    done = work ? 1 : -1;
    return done > 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!load()) return 0;
    static double x[SS_LIS_MAX_CENTROIDS + 8], y[SS_LIS_MAX_CENTROIDS + 8];
    static int64_t record[SS_LIS_MAX_CENTROIDS + 8];
    int64_t n = (int64_t)(size / 16);
    if (n > SS_LIS_MAX_CENTROIDS + 8) n = SS_LIS_MAX_CENTROIDS + 8; /* past the bound too: SS_EDOMAIN */
    for (int64_t k = 0; k < n; k++) {
        memcpy(&x[k], data + 16 * k, 8);
        memcpy(&y[k], data + 16 * k + 8, 8);
    }
    ss_lis_result r;
    ss_identify_lis(&img, &camera, &params, n, x, y, record, &r, work, work_size);
    /* tracking from a fixed prior (boresight RA 83.8, Dec -1.2, as the seed frames), 1 deg */
    static const double prior[9] = {-0.862090874, 0.083120222, -0.499890341, -0.495116733, 0.072030264,
                                    0.865835470, 0.107975670, 0.993932930, -0.020942420};
    ss_identify_track(&img, &camera, &params, prior, 1.0, n, x, y, record, &r, work, work_size);
    return 0;
}
