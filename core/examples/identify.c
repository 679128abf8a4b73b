/*
 * identify: lost-in-space identification of one frame against a version-2
 * image (starsieve export --format binary --pairs), as flight software
 * would call the core.
 *
 *   identify IMAGE CENTROIDS.csv [WIDTH HEIGHT FOV_X_DEG]
 *
 * CENTROIDS.csv: lines "x,y" in pixels (origin at the image centre, x right,
 * y down), brightest first, or a header naming its columns (a starsieve
 * frames file, frame,x,y,mag: its first frame); every field a finite number,
 * at most 512 centroids (example_input.h). The camera defaults to the image's
 * field across 1024 x 1024 px.
 * Prints the attitude (boresight RA/Dec and the matrix) and each centroid's
 * catalog id. Exit 0 when solved, 1 when not (or a bad image), 2 for bad
 * arguments or input.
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
    if (argc != 3 && argc != 6) {
        fprintf(stderr, "usage: %s IMAGE CENTROIDS.csv [WIDTH HEIGHT FOV_X_DEG]\n", argv[0]);
        return 2;
    }
    size_t size = 0;
    char why[160];
    unsigned char *buf = read_regular_file(argv[1], &size, why, sizeof why);
    if (!buf) {
        fprintf(stderr, "%s: %s: %s\n", argv[0], argv[1], why);
        return 2;
    }
    ss_image img;
    int st = ss_image_open(buf, size, &img);
    if (st || !img.pairs) {
        printf("%s: %s\n", argv[1], st ? ss_status_message(st) : "no pair section (export with --pairs)");
        free(buf);
        return 1;
    }
    ss_lis_params p;
    ss_lis_defaults(&p);
    double fov = img.fov_x_deg;
    ss_camera cam = {1024, 1024, 1.0, 0.0, 0.0, 0.0, 0.0}; /* the pinhole the centroids are on */
    if (argc == 6) {
        char *e1, *e2, *e3;
        long w = strtol(argv[3], &e1, 10), h = strtol(argv[4], &e2, 10);
        fov = strtod(argv[5], &e3);
        if (*e1 || *e2 || *e3 || w < 16 || w > 65536 || h < 16 || h > 65536 || !(fov > 0.0 && fov <= 90.0)) {
            fprintf(stderr, "%s: WIDTH and HEIGHT must be 16 .. 65536 pixels and FOV_X_DEG in (0, 90]\n", argv[0]);
            free(buf);
            return 2;
        }
        cam.width_px = (int)w;
        cam.height_px = (int)h;
    }
    cam.focal_px = ss_camera_focal_px(fov, cam.width_px);
    static double x[SS_LIS_MAX_CENTROIDS], y[SS_LIS_MAX_CENTROIDS];
    int64_t n = read_centroids(argv[2], x, y, why, sizeof why);
    if (n < 0) {
        fprintf(stderr, "%s: %s: %s\n", argv[0], argv[2], why);
        free(buf);
        return 2;
    }
    int64_t work_size = ss_lis_work_size(&img, &cam, &p);
    if (work_size <= 0) {
        fprintf(stderr, "%s: the camera (%d x %d px, %g deg) is past the search's range\n", argv[0], cam.width_px,
                cam.height_px, fov);
        free(buf);
        return 2;
    }
    int64_t *work = malloc((size_t)work_size * sizeof *work);
    static int64_t record[SS_LIS_MAX_CENTROIDS];
    ss_lis_result r;
    if (!work) {
        fprintf(stderr, "%s: out of memory for %lld work entries\n", argv[0], (long long)work_size);
        free(buf);
        return 2;
    }
    st = ss_identify_lis(&img, &cam, &p, n, x, y, record, &r, work, work_size);
    if (st) {
        printf("status %d: %s\n", st, ss_status_message(st));
    } else if (!r.solved) {
        printf("not solved: %lld centroids, best false-match bound %.2g (%lld triads, %lld pyramids)\n", (long long)n,
               r.false_probability, (long long)r.triads, (long long)r.pyramids);
    } else {
        double ra = atan2(r.R[7], r.R[6]) * 180.0 / 3.14159265358979323846;
        double dec = asin(r.R[8]) * 180.0 / 3.14159265358979323846;
        printf("solved: boresight RA %.5f Dec %+.5f, %lld of %lld centroids matched, false-match bound %.2g\n",
               shown(ra < 0 ? ra + 360.0 : ra, 5), shown(dec, 5), (long long)r.matches, (long long)n,
               r.false_probability);
        printf("R (ICRS to camera):");
        for (int q = 0; q < 9; q++) printf(" %.9f%s", shown(r.R[q], 9), q == 2 || q == 5 ? " /" : "");
        printf("\n");
        for (int64_t k = 0; k < n; k++) {
            uint64_t id = 0;
            if (record[k] >= 0) ss_image_star(&img, record[k], &id, NULL, NULL, NULL);
            printf("  centroid %3lld: %s%llu\n", (long long)k, record[k] >= 0 ? "" : "-", (unsigned long long)id);
        }
    }
    free(work);
    free(buf);
    return st || !r.solved ? 1 : 0;
}
