/*
 * Fuzz target for the catalog image reader (libFuzzer entry point; also
 * linked with replay.c for a plain replay of the corpus under sanitizers).
 * Any input must give a status, never a crash or a read outside the input;
 * an accepted image must answer queries (and, in format version 2, its
 * pair section's k-vector ranges and pairs; in version 3, its cell caps).
 * The oracle: an accepted image's cell caps give ss_image_cone's records at
 * every probe, record for record (the reader checks the lists are complete).
 */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "starsieve.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ss_image img;
    if (size >= 8 && memcmp(data, SS_FLIGHT_MAGIC, 8) == 0) { /* a flight image: its parts, then its cones */
        ss_flight fl;
        if (ss_flight_open(data, size, &fl) != SS_OK) return 0;
        int64_t all[512], n_all;
        ss_image_verify_cone(&fl.nav, 123.4, -41.9, 20.0, all, 512, &n_all);
        return 0;
    }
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
    if (img.version >= 2) { /* the pair section: k-vector ranges and the pairs they give */
        static const double ranges[4][2] = {{0.0, 180.0}, {3.0, 3.2}, {10.0, 10.0}, {25.0, 30.0}};
        for (int k = 0; k < 4; k++) {
            int64_t first, last;
            if (ss_image_pair_range(&img, ranges[k][0], ranges[k][1], &first, &last) != SS_OK) continue;
            for (int64_t p = first; p < last && p < first + 64; p++) {
                uint32_t i, j;
                double c;
                ss_image_pair(&img, p, &i, &j, &c);
                ss_image_star(&img, (int64_t)j, NULL, NULL, &c, NULL);
            }
        }
    }
    if (img.version >= 3) { /* the cell caps: cones up to the section's radius, equal to the mesh's; past it */
        static int64_t mesh[4096], caps[4096];
        static const double probes[8][2] = {{0.0, 90.0}, {123.4, -41.9}, {359.99, 0.0}, {45.0, 35.0},
                                            {0.0, -90.0}, {180.0, 0.001}, {271.3, 66.7}, {90.0, -12.5}};
        for (int k = 0; k < 8; k++) {
            for (int f = 1; f <= 2; f++) {
                double r = (double)img.cap_radius_deg * f / 2.0;
                int64_t n_mesh = 0, n_caps = 0;
                int sm = ss_image_cone(&img, probes[k][0], probes[k][1], r, mesh, 4096, &n_mesh);
                int sc = ss_image_caps_cone(&img, probes[k][0], probes[k][1], r, caps, 4096, &n_caps);
                if (sm == SS_OK && (sc != SS_OK || n_caps != n_mesh ||
                                    memcmp(mesh, caps, (size_t)n_mesh * sizeof mesh[0]) != 0))
                    abort(); /* an accepted image whose caps disagree with its mesh */
            }
            ss_image_caps_cone(&img, probes[k][0], probes[k][1], 2.0 * (double)img.cap_radius_deg, out, 256, &count);
        }
    }
    return 0;
}
