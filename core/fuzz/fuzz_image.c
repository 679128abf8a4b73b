/*
 * Fuzz target for the catalog image reader (libFuzzer entry point; also
 * linked with replay.c for a plain replay of the corpus under sanitizers).
 * Any input must give a status, never a crash or a read outside the input;
 * an accepted image must answer queries.
 */
#include <stddef.h>
#include <stdint.h>

#include "starsieve.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ss_image img;
    if (ss_image_open(data, size, &img) != SS_OK) return 0;
    int64_t out[256], count;
    static const double centres[4][2] = {{0.0, 90.0}, {123.4, -41.9}, {359.99, 0.0}, {45.0, 35.0}};
    for (int k = 0; k < 4; k++) {
        ss_image_cone(&img, centres[k][0], centres[k][1], 20.0, out, 256, &count);
        ss_image_brightest(&img, centres[k][0], centres[k][1], 10.5, 15, out, &count);
    }
    for (int64_t k = 0; k < (int64_t)img.n_stars && k < 8; k++) {
        uint64_t id;
        double v[3], mag;
        unsigned flags;
        ss_image_star(&img, k, &id, v, &mag, &flags);
    }
    return 0;
}
