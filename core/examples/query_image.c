/*
 * query_image: load a starsieve catalog image and print the stars a field
 * sees, the way flight software would use the core.
 *
 *   query_image IMAGE RA_DEG DEC_DEG
 *
 * Prints the header, then the N_B brightest stars within the circumscribed
 * radius of the boresight, brightest first. Exit status 0, or 1 with the
 * reader's reason for a bad image, or 2 for bad arguments.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "example_input.h"
#include "starsieve.h"

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: %s IMAGE RA_DEG DEC_DEG\n", argv[0]);
        return 2;
    }
    char *end1, *end2;
    double ra = strtod(argv[2], &end1), dec = strtod(argv[3], &end2);
    if (end1 == argv[2] || end2 == argv[3] || *end1 || *end2 || !isfinite(ra) || !(dec >= -90.0 && dec <= 90.0)) {
        fprintf(stderr, "%s: RA_DEG and DEC_DEG must be numbers, Dec in [-90, 90]\n", argv[0]);
        return 2;
    }
    size_t n = 0;
    char why[160];
    unsigned char *buf = read_regular_file(argv[1], &n, why, sizeof why);
    if (!buf) {
        fprintf(stderr, "%s: %s: %s\n", argv[0], argv[1], why);
        return 2;
    }
    ss_image img;
    int st = ss_image_open(buf, n, &img);
    if (st) {
        printf("%s: bad image: %s (status %d)\n", argv[1], ss_status_message(st), st);
        free(buf);
        return 1;
    }
    printf("%s: %u stars, level %d, epoch %.2f, field %gx%g deg, radius %.4f deg, N_B %u\n", argv[1],
           (unsigned)img.n_stars, img.level, img.epoch_yr, (double)img.fov_x_deg, (double)img.fov_y_deg,
           (double)img.radius_deg, img.stars_per_fov);
    int64_t best[64], count = 0;
    int64_t nb = img.stars_per_fov < 64 ? img.stars_per_fov : 64;
    st = ss_image_brightest(&img, ra, dec, img.radius_deg, nb, best, &count);
    if (st) {
        printf("query failed: %s\n", ss_status_message(st));
        free(buf);
        return 1;
    }
    printf("boresight (%.4f, %.4f): the %lld brightest of the field\n", shown(ra, 4), shown(dec, 4), (long long)count);
    printf("%5s %12s %10s %10s %7s\n", "rank", "id", "ra_deg", "dec_deg", "vmag");
    for (int64_t j = 0; j < count; j++) {
        uint64_t id;
        double v[3], mag, r, d;
        ss_image_star(&img, best[j], &id, v, &mag, NULL);
        r = atan2(v[1], v[0]) * SS_RAD2DEG;
        d = asin(v[2] > 1.0 ? 1.0 : (v[2] < -1.0 ? -1.0 : v[2])) * SS_RAD2DEG;
        printf("%5lld %12llu %10.5f %10.5f %7.3f\n", (long long)j + 1, (unsigned long long)id,
               shown(r < 0 ? r + 360.0 : r, 5), shown(d, 5), shown(mag, 3));
    }
    if (img.version >= 3) { /* the flight path: one locate, one scan of the cell's list */
        static int64_t mesh[4096], caps[4096];
        int64_t n_mesh = 0, n_caps = 0;
        int sm = ss_image_cone(&img, ra, dec, img.radius_deg, mesh, 4096, &n_mesh);
        int sc = ss_image_caps_cone(&img, ra, dec, img.radius_deg, caps, 4096, &n_caps);
        int same = !sm && !sc && n_mesh == n_caps && memcmp(mesh, caps, (size_t)n_caps * sizeof caps[0]) == 0;
        printf("cell caps (level %d): %lld stars in the field's circle, %s the mesh query\n", img.cap_level,
               (long long)n_caps, same ? "the same as" : "DIFFERENT from");
        if (!same) {
            free(buf);
            return 1;
        }
    }
    free(buf);
    return 0;
}
