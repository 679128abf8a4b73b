/*
 * solve_pixels: a frame's pixels to its attitude in one call of the core (ss_solve_pixels), as flight
 * software would run it: the stars found, taken through the camera's lens, identified against a version-2
 * image (starsieve export --format binary --pairs) or a flight image (--format flight: confirmed against its
 * verification tier, and with FOCAL_PX 0 searched by shape over its whole range of fields).
 *
 *   solve_pixels IMAGE FRAME.pgm FOCAL_PX [CX_PX CY_PX K1 K2]
 *
 * FRAME.pgm: a binary PGM (P5), 8 or 16 bits (16-bit big-endian, as the format says), at most 64 megapixels;
 * the camera: its focal length in pixels, the principal point's offset from the image centre and the radial
 * distortion (default 0: a pinhole). Prints the attitude (boresight RA/Dec, roll and the matrix) and each
 * star found, with its catalog id. Exit 0 when solved, 1 when not (or a bad image), 2 for bad arguments or
 * input.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "example_input.h"
#include "starsieve.h"

/* The next header number of a PGM at *p (whitespace and # comments skipped); -1 if there is none. */
static long pgm_number(const unsigned char *buf, size_t n, size_t *p)
{
    while (*p < n && (buf[*p] == ' ' || buf[*p] == '\t' || buf[*p] == '\r' || buf[*p] == '\n' || buf[*p] == '#')) {
        if (buf[*p] == '#')
            while (*p < n && buf[*p] != '\n') (*p)++;
        else
            (*p)++;
    }
    long v = 0;
    int digits = 0;
    while (*p < n && buf[*p] >= '0' && buf[*p] <= '9' && digits < 9) v = 10 * v + (buf[(*p)++] - '0'), digits++;
    return digits ? v : -1;
}

/* A PGM's pixels as 16-bit values (native order), or NULL with the reason in why[]. */
static uint16_t *read_pgm(const unsigned char *buf, size_t n, int *w, int *h, char *why, size_t why_size)
{
    size_t p = 2;
    if (n < 2 || buf[0] != 'P' || buf[1] != '5') {
        snprintf(why, why_size, "not a binary PGM (P5)");
        return NULL;
    }
    long width = pgm_number(buf, n, &p), height = pgm_number(buf, n, &p), maxval = pgm_number(buf, n, &p);
    if (width < 16 || height < 16 || width > 65536 || height > 65536 || width * height > SS_FIND_MAX_PIXELS ||
        maxval < 1 || maxval > 65535 || p >= n) {
        snprintf(why, why_size, "a PGM header the finder cannot take (16 .. 65536 px a side, maxval 1 .. 65535)");
        return NULL;
    }
    p++; /* the one whitespace byte after maxval */
    size_t bytes = maxval > 255 ? 2 : 1, count = (size_t)width * (size_t)height;
    if (n - p != count * bytes) {
        snprintf(why, why_size, "%zu bytes of pixels, the header says %zu", n - p, count * bytes);
        return NULL;
    }
    uint16_t *pix = malloc(count * sizeof *pix);
    if (!pix) {
        snprintf(why, why_size, "out of memory");
        return NULL;
    }
    for (size_t i = 0; i < count; i++)
        pix[i] = bytes == 2 ? (uint16_t)((buf[p + 2 * i] << 8) | buf[p + 2 * i + 1]) : buf[p + i];
    *w = (int)width, *h = (int)height;
    return pix;
}

int main(int argc, char **argv)
{
    if (argc != 4 && argc != 8) {
        fprintf(stderr, "usage: %s IMAGE FRAME.pgm FOCAL_PX [CX_PX CY_PX K1 K2] (FOCAL_PX 0: a flight image's range)\n", argv[0]);
        return 2;
    }
    double v[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
    for (int k = 3; k < argc; k++) {
        char *end;
        v[k - 3] = strtod(argv[k], &end);
        if (*end || !isfinite(v[k - 3])) {
            fprintf(stderr, "%s: %s is not a number\n", argv[0], argv[k]);
            return 2;
        }
    }
    size_t size = 0, fsize = 0;
    char why[160];
    unsigned char *buf = read_regular_file(argv[1], &size, why, sizeof why);
    if (!buf) {
        fprintf(stderr, "%s: %s: %s\n", argv[0], argv[1], why);
        return 2;
    }
    /* a flight image (export --format flight: its tier and patterns attached) or a catalog image with pairs */
    ss_flight fl;
    int flight = size >= 8 && memcmp(buf, SS_FLIGHT_MAGIC, 8) == 0;
    int st = flight ? ss_flight_open(buf, size, &fl) : ss_image_open(buf, size, &fl.nav);
    const ss_image *img = &fl.nav;
    if (st || !img->pairs) {
        printf("%s: %s\n", argv[1], st ? ss_status_message(st) : "no pair section (export with --pairs)");
        free(buf);
        return 1;
    }
    if (v[0] == 0.0 && !flight) {
        fprintf(stderr, "%s: FOCAL_PX 0 (search the image's range of fields) needs a flight image\n", argv[0]);
        free(buf);
        return 2;
    }
    unsigned char *fbuf = read_regular_file(argv[2], &fsize, why, sizeof why);
    int w = 0, h = 0;
    uint16_t *pix = fbuf ? read_pgm(fbuf, fsize, &w, &h, why, sizeof why) : NULL;
    free(fbuf);
    if (!pix) {
        fprintf(stderr, "%s: %s: %s\n", argv[0], argv[2], why);
        free(buf);
        return 2;
    }
    ss_solve_params p;
    ss_solve_defaults(&p);
    if (v[0] == 0.0) { /* no field given: the flight image's range, as one focal length and its tolerance */
        ss_flight_search(&fl, w, &v[0], &p.lis.focal_tolerance[0]);
        p.lis.n_passes = 1;
        printf("no field given: searching %.4f to %.4f deg across (focal %.1f px +- %.4f)\n",
               (double)fl.fov_min_deg, (double)fl.fov_max_deg, v[0], p.lis.focal_tolerance[0]);
    }
    p.camera = (ss_camera){w, h, v[0], v[1], v[2], v[3], v[4]};
    if ((st = ss_camera_check(&p.camera)) != SS_OK) {
        fprintf(stderr, "%s: the camera: %s\n", argv[0], ss_status_message(st));
        free(buf), free(pix);
        return 2;
    }
    int64_t ws = ss_solve_work_size(img, &p);
    int64_t *work = ws > 0 ? malloc((size_t)ws * sizeof *work) : NULL;
    ss_star stars[64];
    int64_t record[64];
    ss_solve_result r;
    st = work ? ss_solve_pixels(img, &p, pix, SS_PIXEL_U16, w, h, w, stars, 64, record, &r, work, ws) : SS_ENULL;
    free(work), free(pix);
    if (st) {
        printf("%s: %s\n", argv[2], ss_status_message(st));
        free(buf);
        return 1;
    }
    printf("%lld stars found (background %.1f, noise %.1f)\n", (long long)r.stars, r.find.background,
           r.find.background_rms);
    if (r.solved) {
        double ra, dec, roll;
        ss_attitude_angles(r.R, &ra, &dec, &roll);
        printf("solved: RA %.5f Dec %+.5f roll %.4f deg, %lld stars identified, false-match bound %.1e\n", ra, dec,
               roll, (long long)r.matches, r.false_probability);
        for (int k = 0; k < 3; k++) printf("  R[%d] = %+.9f %+.9f %+.9f\n", k, r.R[3 * k], r.R[3 * k + 1], r.R[3 * k + 2]);
    } else {
        printf("not solved: %lld stars matched at best, false-match bound %.1e\n", (long long)r.matches,
               r.false_probability);
    }
    for (int64_t k = 0; k < r.stars; k++) {
        uint64_t id = 0;
        if (record[k] >= 0) ss_image_star(img, record[k], &id, NULL, NULL, NULL);
        printf("  star %2lld at (%9.3f, %9.3f) px, flux %10.1f%s: id %llu\n", (long long)k, stars[k].x_px,
               stars[k].y_px, stars[k].flux, stars[k].saturated ? " (saturated)" : "", (unsigned long long)id);
    }
    free(buf);
    return r.solved ? 0 : 1;
}
