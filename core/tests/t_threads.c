/*
 * The core called from several tasks at once: threads that each solve
 * (lost in space), track and query cones on one shared, read-only image,
 * each with its own work buffer, must get exactly what one thread gets; and pixels to attitude
 * (ss_solve_pixels: finder, lens, search, refit in one call) on frames rendered from those stars.
 *
 *   t_threads [IMAGE [THREADS [RUNS]]]
 *
 * IMAGE is a catalog image with its pair section (default: tests/data/nav_v45_pairs.img,
 * the embedded catalog to V 4.5, 1058 stars); THREADS 8 and RUNS 20 by default. Frames are the
 * image's own stars seen by a 1024 x 1024 px, 15 deg camera pointed at each
 * record in turn, at a roll of its own. Build with ThreadSanitizer
 * (make tsan) to have data races reported too.
 */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "starsieve.h"

#define MAX_FRAMES (64)
#define CONE_CAP (4096)

#define PIX_FRAMES (4)
#define PIX_W (1024)

typedef struct {
    int64_t n;
    double x[SS_LIS_MAX_CENTROIDS], y[SS_LIS_MAX_CENTROIDS], mag[SS_LIS_MAX_CENTROIDS];
    double prior[9]; /* the true attitude turned by 0.5 deg: tracking's prior */
    double ra, dec;
} frame;

typedef struct { /* one frame's outcome: every number a caller sees */
    ss_lis_result lis, track;
    int64_t lis_rec[SS_LIS_MAX_CENTROIDS], track_rec[SS_LIS_MAX_CENTROIDS];
    int64_t cone_n;
    int64_t cone[CONE_CAP];
    int st_lis, st_track, st_cone;
} outcome;

static ss_image img;
static ss_lis_params params;
static ss_camera camera; /* the search's pinhole: 1024 px across 15 deg */
static frame frames[MAX_FRAMES];
static int n_frames;
static int64_t work_size;

static void attitude(double ra_deg, double dec_deg, double roll_deg, double R[9])
{
    double a = ra_deg * SS_DEG2RAD, d = dec_deg * SS_DEG2RAD, r = roll_deg * SS_DEG2RAD;
    double z[3] = {cos(d) * cos(a), cos(d) * sin(a), sin(d)}, e[3] = {-sin(a), cos(a), 0.0};
    double n[3] = {z[1] * e[2] - z[2] * e[1], z[2] * e[0] - z[0] * e[2], z[0] * e[1] - z[1] * e[0]};
    double x[3], y[3];
    for (int k = 0; k < 3; k++) x[k] = cos(r) * e[k] + sin(r) * n[k];
    y[0] = z[1] * x[2] - z[2] * x[1], y[1] = z[2] * x[0] - z[0] * x[2], y[2] = z[0] * x[1] - z[1] * x[0];
    for (int k = 0; k < 3; k++) R[k] = x[k], R[3 + k] = y[k], R[6 + k] = z[k];
}

/* The frame seen at boresight (ra, dec) and roll: the image's stars inside, brightest first. */
static int make_frame(double ra, double dec, double roll, frame *fr)
{
    static int64_t ids[CONE_CAP];
    double R[9], mag[SS_LIS_MAX_CENTROIDS];
    int64_t cnt = 0;
    attitude(ra, dec, roll, R);
    if (ss_image_cone(&img, ra, dec, 11.0, ids, CONE_CAP, &cnt)) return 0;
    fr->n = 0;
    for (int64_t k = 0; k < cnt && fr->n < SS_LIS_MAX_CENTROIDS; k++) {
        double v[3], m, c[3];
        ss_image_star(&img, ids[k], NULL, v, &m, NULL);
        for (int q = 0; q < 3; q++) c[q] = R[3 * q] * v[0] + R[3 * q + 1] * v[1] + R[3 * q + 2] * v[2];
        double px, py;
        if (!ss_camera_pixel(&camera, c, &px, &py) || !ss_camera_on_detector(&camera, px, py, 0.0)) continue;
        int64_t at = fr->n++; /* insertion by magnitude */
        while (at > 0 && mag[at - 1] > m) {
            fr->x[at] = fr->x[at - 1], fr->y[at] = fr->y[at - 1], mag[at] = mag[at - 1];
            at--;
        }
        fr->x[at] = px, fr->y[at] = py, mag[at] = m;
    }
    memcpy(fr->mag, mag, (size_t)fr->n * sizeof *mag);
    attitude(ra + 0.3, dec - 0.4, roll + 0.5, fr->prior);
    fr->ra = ra, fr->dec = dec;
    return fr->n >= 5;
}

static void run_frame(const frame *fr, int64_t *work, outcome *o)
{
    memset(o, 0, sizeof *o);
    o->st_lis = ss_identify_lis(&img, &camera, &params, fr->n, fr->x, fr->y, o->lis_rec, &o->lis, work, work_size);
    o->st_track = ss_identify_track(&img, &camera, &params, fr->prior, 1.0, fr->n, fr->x, fr->y, o->track_rec, &o->track,
                                    work, work_size);
    o->st_cone = ss_image_cone(&img, fr->ra, fr->dec, 10.0, o->cone, CONE_CAP, &o->cone_n);
}

static outcome reference[MAX_FRAMES];

/* Pixel frames: the stars of frames[k] as Gaussian images over a noisy sky (a deterministic generator),
 * and what ss_solve_pixels makes of each. */
typedef struct {
    ss_solve_result res;
    ss_star stars[64];
    int64_t record[64];
    int st;
} pix_outcome;
static uint16_t *pixels[PIX_FRAMES];
static pix_outcome pix_reference[PIX_FRAMES];
static ss_solve_params solve_params;
static int64_t solve_work_size;
static int n_pix;

static void render(const frame *fr, uint16_t *pix)
{
    unsigned long long z = 99;
    for (int64_t i = 0; i < (int64_t)PIX_W * PIX_W; i++) {
        z = z * 6364136223846793005ULL + 1442695040888963407ULL;
        pix[i] = (uint16_t)(200 + (int)((z >> 33) % 17));
    }
    for (int64_t k = 0; k < fr->n; k++) {
        double col = fr->x[k] + (PIX_W - 1) / 2.0, row = fr->y[k] + (PIX_W - 1) / 2.0;
        double flux = 2e5 * pow(10.0, -0.4 * (fr->mag[k] - 2.0)), s2 = 2.0 * 1.2 * 1.2;
        for (int r = (int)row - 7; r <= (int)row + 8; r++)
            for (int c = (int)col - 7; c <= (int)col + 8; c++) {
                if (r < 0 || c < 0 || r >= PIX_W || c >= PIX_W) continue;
                double v = pix[r * PIX_W + c] + flux / (SS_PI * s2) * exp(-((c - col) * (c - col) + (r - row) * (r - row)) / s2);
                pix[r * PIX_W + c] = (uint16_t)(v > 65535.0 ? 65535.0 : v);
            }
    }
}

static void run_pixels(int k, int64_t *work, pix_outcome *o)
{
    memset(o, 0, sizeof *o);
    o->st = ss_solve_pixels(&img, &solve_params, pixels[k], SS_PIXEL_U16, PIX_W, PIX_W, PIX_W, o->stars, 64, o->record,
                            &o->res, work, solve_work_size);
}

/* The search by shape: the corpus image of 150 stars with its pattern table attached (fuzz/corpus_patterns)
 * and its frame (fuzz/corpus_identify/frame_0.bin), the focal length told 20% long and searched to 25%. */
static ss_image pat_img, pat_tier; /* the tier: the corpus's version-1 image of the same stars */
static ss_patterns pat_table;
static uint32_t pat_words[5 << 8];
static ss_lis_params pat_params;
static ss_camera pat_camera;
static double pat_x[64], pat_y[64];
static int64_t pat_n, pat_work_size;
static ss_lis_result pat_reference;
static int64_t pat_reference_rec[64];

static int run_patterns(int64_t *work, ss_lis_result *res, int64_t *rec)
{
    return ss_identify_lis(&pat_img, &pat_camera, &pat_params, pat_n, pat_x, pat_y, rec, res, work, pat_work_size);
}

typedef struct {
    int first;
    int mismatches;
    int64_t *work, *pix_work, *pat_work;
    outcome out;
    pix_outcome pix_out;
    ss_lis_result pat_out;
    int64_t pat_rec[64];
} task;

static int same(const outcome *a, const outcome *b, int64_t n)
{
    return a->st_lis == b->st_lis && a->st_track == b->st_track && a->st_cone == b->st_cone &&
           !memcmp(&a->lis, &b->lis, sizeof a->lis) && !memcmp(&a->track, &b->track, sizeof a->track) &&
           !memcmp(a->lis_rec, b->lis_rec, (size_t)n * sizeof(int64_t)) &&
           !memcmp(a->track_rec, b->track_rec, (size_t)n * sizeof(int64_t)) && a->cone_n == b->cone_n &&
           !memcmp(a->cone, b->cone, (size_t)(a->cone_n < CONE_CAP ? a->cone_n : CONE_CAP) * sizeof(int64_t));
}

static void *worker(void *arg)
{
    task *t = arg;
    for (int k = 0; k < n_frames; k++) { /* each thread starts at a frame of its own */
        int f = (t->first + k) % n_frames;
        run_frame(&frames[f], t->work, &t->out);
        if (!same(&t->out, &reference[f], frames[f].n)) t->mismatches++;
    }
    for (int k = 0; k < n_pix; k++) {
        int f = (t->first + k) % n_pix;
        run_pixels(f, t->pix_work, &t->pix_out);
        if (memcmp(&t->pix_out, &pix_reference[f], sizeof t->pix_out)) t->mismatches++;
    }
    for (int k = 0; k < 4; k++) {
        memset(&t->pat_out, 0, sizeof t->pat_out);
        if (run_patterns(t->pat_work, &t->pat_out, t->pat_rec) != SS_OK ||
            memcmp(&t->pat_out, &pat_reference, sizeof pat_reference) ||
            memcmp(t->pat_rec, pat_reference_rec, (size_t)pat_n * sizeof(int64_t)))
            t->mismatches++;
    }
    return NULL;
}

static unsigned char *read_file(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    unsigned char *buf = NULL;
    size_t cap = 0, len = 0, got;
    do {
        if (len == cap) {
            unsigned char *b = realloc(buf, cap = cap ? 2 * cap : 1 << 16);
            if (!b) break;
            buf = b;
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
    } while (got > 0);
    fclose(f);
    *n = len;
    return buf;
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "tests/data/nav_v45_pairs.img";
    int threads = argc > 2 ? atoi(argv[2]) : 8, runs = argc > 3 ? atoi(argv[3]) : 20;
    size_t n = 0;
    unsigned char *buf = read_file(path, &n);
    int st = buf ? ss_image_open(buf, n, &img) : SS_ENULL;
    if (st || threads < 1 || threads > 64 || runs < 1) {
        fprintf(stderr, "t_threads: %s: %s\n", path, buf ? ss_status_message(st) : "cannot read");
        return 2;
    }
    ss_lis_defaults(&params);
    camera = (ss_camera){1024, 1024, 512.0 / tan(7.5 * SS_DEG2RAD), 0.0, 0.0, 0.0, 0.0};
    work_size = ss_lis_work_size(&img, &camera, &params);
    for (int64_t s = 0; s < img.n_stars && n_frames < MAX_FRAMES; s += 1 + img.n_stars / MAX_FRAMES) {
        double v[3];
        ss_image_star(&img, s, NULL, v, NULL, NULL);
        double ra = atan2(v[1], v[0]) * SS_RAD2DEG, dec = asin(v[2]) * SS_RAD2DEG;
        n_frames += make_frame(ra < 0 ? ra + 360.0 : ra, dec, 37.0 * (double)s, &frames[n_frames]);
    }
    int64_t *work = malloc((size_t)work_size * sizeof *work);
    int solved = 0, tracked = 0;
    for (int f = 0; f < n_frames && work; f++) {
        run_frame(&frames[f], work, &reference[f]);
        solved += reference[f].lis.solved;
        tracked += reference[f].track.solved;
    }
    free(work);
    ss_solve_defaults(&solve_params);
    solve_params.camera = (ss_camera){PIX_W, PIX_W, camera.focal_px, 0.0, 0.0, 0.0, 0.0};
    solve_params.refit_terms = 1;
    solve_work_size = ss_solve_work_size(&img, &solve_params);
    int64_t *pix_work = malloc((size_t)solve_work_size * sizeof(int64_t));
    int pix_solved = 0;
    for (int f = 0; f < n_frames && n_pix < PIX_FRAMES && pix_work; f++) {
        if (frames[f].n < 8) continue;
        pixels[n_pix] = malloc((size_t)PIX_W * PIX_W * sizeof(uint16_t));
        if (!pixels[n_pix]) break;
        render(&frames[f], pixels[n_pix]);
        run_pixels(n_pix, pix_work, &pix_reference[n_pix]);
        pix_solved += pix_reference[n_pix].res.solved;
        n_pix++;
    }
    free(pix_work);
    if (n_pix < PIX_FRAMES || pix_solved < n_pix) {
        fprintf(stderr, "t_threads: %d pixel frames, %d solved alone: too few to test with\n", n_pix, pix_solved);
        return 1;
    }
    if (n_frames < 8 || solved < n_frames / 2) {
        fprintf(stderr, "t_threads: %s: %d frames, %d solved alone: too few to test with\n", path, n_frames, solved);
        return 1;
    }
    /* the search by shape: its corpus lives under core/fuzz, the fourth argument is core/ (default: here) */
    const char *core_dir = argc > 4 ? argv[4] : ".";
    char p_img[1024], p_tab[1024], p_fr[1024];
    snprintf(p_img, sizeof p_img, "%s/fuzz/corpus/valid_l3_150_pairs.img", core_dir);
    snprintf(p_tab, sizeof p_tab, "%s/fuzz/corpus_patterns/l3_150_9.5-17.5.bin", core_dir);
    snprintf(p_fr, sizeof p_fr, "%s/fuzz/corpus_identify/frame_0.bin", core_dir);
    char p_tier[1024];
    snprintf(p_tier, sizeof p_tier, "%s/fuzz/corpus/valid_l3_150.img", core_dir);
    size_t n_img = 0, n_tab = 0, n_fr = 0, n_tier = 0;
    unsigned char *vbuf = read_file(p_tier, &n_tier);
    if (!vbuf || ss_image_open(vbuf, n_tier, &pat_tier)) {
        fprintf(stderr, "t_threads: %s is not readable\n", p_tier);
        return 2;
    }
    unsigned char *pbuf = read_file(p_img, &n_img);
    unsigned char *tbuf = read_file(p_tab, &n_tab);
    unsigned char *fbuf = read_file(p_fr, &n_fr);
    if (!pbuf || !tbuf || !fbuf || n_tab != sizeof pat_words || ss_image_open(pbuf, n_img, &pat_img)) {
        fprintf(stderr, "t_threads: the pattern corpus under %s/fuzz is not readable (the fourth argument is core/)\n",
                core_dir);
        return 2;
    }
    memcpy(pat_words, tbuf, sizeof pat_words);
    pat_table = (ss_patterns){pat_words, pat_words + 256, 8, 2, 97, 9.5, 17.5};
    pat_n = (int64_t)(n_fr / 16) < 64 ? (int64_t)(n_fr / 16) : 64;
    for (int64_t k = 0; k < pat_n; k++) {
        memcpy(&pat_x[k], fbuf + 16 * k, 8);
        memcpy(&pat_y[k], fbuf + 16 * k + 8, 8);
    }
    ss_lis_defaults(&pat_params);
    pat_camera = (ss_camera){1024, 1024, 1.2 * 512.0 / tan(7.5 * SS_DEG2RAD), 0.0, 0.0, 0.0, 0.0};
    pat_params.focal_tolerance[0] = 0.25;
    pat_params.n_passes = 1;
    pat_work_size = ss_lis_work_size(&pat_img, &pat_camera, &pat_params);
    int64_t *pw = malloc((size_t)pat_work_size * sizeof(int64_t));
    if (ss_patterns_attach(&pat_img, &pat_table) || ss_tier_attach(&pat_img, &pat_tier) || !pw || run_patterns(pw, &pat_reference, pat_reference_rec) ||
        !pat_reference.solved) {
        fprintf(stderr, "t_threads: the pattern frame is not solved alone\n");
        return 1;
    }
    free(pw);
    static task tasks[64];
    pthread_t tid[64];
    int mismatches = 0, failures = 0;
    for (int r = 0; r < runs; r++) {
        for (int k = 0; k < threads; k++) {
            tasks[k].first = (k * n_frames) / threads + r;
            tasks[k].mismatches = 0;
            tasks[k].work = malloc((size_t)work_size * sizeof(int64_t));
            tasks[k].pix_work = malloc((size_t)solve_work_size * sizeof(int64_t));
            tasks[k].pat_work = malloc((size_t)pat_work_size * sizeof(int64_t));
            if (!tasks[k].work || !tasks[k].pix_work || !tasks[k].pat_work ||
                pthread_create(&tid[k], NULL, worker, &tasks[k])) {
                fprintf(stderr, "t_threads: cannot start thread %d\n", k);
                return 2;
            }
        }
        for (int k = 0; k < threads; k++) {
            pthread_join(tid[k], NULL);
            mismatches += tasks[k].mismatches;
            free(tasks[k].work);
            free(tasks[k].pix_work);
            free(tasks[k].pat_work);
        }
        failures += mismatches > 0;
    }
    free(buf);
    free(pbuf);
    free(tbuf);
    free(vbuf);
    free(fbuf);
    for (int k = 0; k < n_pix; k++) free(pixels[k]);
    printf("%d threads x %d runs x %d frames (%d solved, %d tracked alone), %d pixel frames (solved from their "
           "pixels) and 4 frames by shape (a pattern table and a tier attached): %d results differ from one thread's\n",
           threads, runs, n_frames, solved, tracked, n_pix, mismatches);
    printf("%d passed, %d failed\n", runs - failures, failures);
    return mismatches ? 1 : 0;
}
