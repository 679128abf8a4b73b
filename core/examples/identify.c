/*
 * identify: lost-in-space identification of one frame against a version-2
 * image (starsieve export --format binary --pairs), as flight software
 * would call the core.
 *
 *   identify IMAGE CENTROIDS.csv [WIDTH HEIGHT FOV_X_DEG]
 *
 * CENTROIDS.csv: lines "x,y" in pixels (origin at the image centre, x right,
 * y down), brightest first; a first line that is not two numbers is a
 * header. The camera defaults to the image's field across 1024 x 1024 px.
 * Prints the attitude (boresight RA/Dec and the matrix) and each centroid's
 * catalog id. Exit 0 when solved, 1 when not (or a bad image), 2 for bad
 * arguments or input.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "starsieve.h"

static unsigned char *read_file(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    unsigned char *buf = NULL;
    long len;
    if (!f) return NULL;
    if (fseek(f, 0, SEEK_END) == 0 && (len = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0) {
        buf = malloc(len > 0 ? (size_t)len : 1);
        if (buf && fread(buf, 1, (size_t)len, f) != (size_t)len) {
            free(buf);
            buf = NULL;
        }
        *n = (size_t)len;
    }
    fclose(f);
    return buf;
}

int main(int argc, char **argv)
{
    if (argc != 3 && argc != 6) {
        fprintf(stderr, "usage: %s IMAGE CENTROIDS.csv [WIDTH HEIGHT FOV_X_DEG]\n", argv[0]);
        return 2;
    }
    size_t size = 0;
    unsigned char *buf = read_file(argv[1], &size);
    if (!buf) {
        fprintf(stderr, "%s: cannot read %s\n", argv[0], argv[1]);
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
    p.width_px = p.height_px = 1024;
    if (argc == 6) {
        p.width_px = atoi(argv[3]);
        p.height_px = atoi(argv[4]);
        fov = atof(argv[5]);
        if (p.width_px < 1 || p.height_px < 1 || !(fov > 0.0 && fov < 180.0)) {
            fprintf(stderr, "%s: WIDTH, HEIGHT must be positive and FOV_X_DEG in (0, 180)\n", argv[0]);
            free(buf);
            return 2;
        }
    }
    p.focal_px = (p.width_px / 2.0) / tan(fov / 2.0 * 3.14159265358979323846 / 180.0);
    static double x[SS_LIS_MAX_CENTROIDS], y[SS_LIS_MAX_CENTROIDS];
    int64_t n = 0;
    FILE *f = fopen(argv[2], "r");
    if (!f) {
        fprintf(stderr, "%s: cannot read %s\n", argv[0], argv[2]);
        free(buf);
        return 2;
    }
    char line[512];
    int lineno = 0;
    while (fgets(line, sizeof line, f) && n < SS_LIS_MAX_CENTROIDS) {
        lineno++;
        char *end;
        double a = strtod(line, &end);
        if (end == line || *end != ',') {
            if (lineno == 1) continue; /* a header */
            fprintf(stderr, "%s: %s, line %d: not x,y\n", argv[0], argv[2], lineno);
            fclose(f);
            free(buf);
            return 2;
        }
        char *end2;
        double b = strtod(end + 1, &end2);
        if (end2 == end + 1 || !isfinite(a) || !isfinite(b)) {
            fprintf(stderr, "%s: %s, line %d: not two finite numbers\n", argv[0], argv[2], lineno);
            fclose(f);
            free(buf);
            return 2;
        }
        x[n] = a;
        y[n] = b;
        n++;
    }
    fclose(f);
    int64_t work_size = ss_lis_work_size(&img, &p);
    int64_t *work = malloc((size_t)work_size * sizeof *work);
    static int64_t record[SS_LIS_MAX_CENTROIDS];
    ss_lis_result r;
    if (!work) {
        free(buf);
        return 2;
    }
    st = ss_identify_lis(&img, &p, n, x, y, record, &r, work, work_size);
    if (st) {
        printf("status %d: %s\n", st, ss_status_message(st));
    } else if (!r.solved) {
        printf("not solved: %lld centroids, best false-match bound %.2g (%lld triads, %lld pyramids)\n", (long long)n,
               r.false_probability, (long long)r.triads, (long long)r.pyramids);
    } else {
        double ra = atan2(r.R[7], r.R[6]) * 180.0 / 3.14159265358979323846;
        double dec = asin(r.R[8]) * 180.0 / 3.14159265358979323846;
        printf("solved: boresight RA %.5f Dec %+.5f, %lld of %lld centroids matched, false-match bound %.2g\n",
               ra < 0 ? ra + 360.0 : ra, dec, (long long)r.matches, (long long)n, r.false_probability);
        printf("R (ICRS to camera): %.9f %.9f %.9f / %.9f %.9f %.9f / %.9f %.9f %.9f\n", r.R[0], r.R[1], r.R[2],
               r.R[3], r.R[4], r.R[5], r.R[6], r.R[7], r.R[8]);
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
