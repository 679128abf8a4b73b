/*
 * What the example programs read, checked as the library checks its own
 * input: a regular file only (no directory, FIFO or device, so nothing
 * hangs or asks for an absurd allocation), of a bounded size; centroid
 * lines whole, every field a finite number and nothing after it.
 *
 * Header-only and static: each example includes it once. POSIX for stat().
 */
#ifndef EXAMPLE_INPUT_H
#define EXAMPLE_INPUT_H

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "starsieve.h"

#define EXAMPLE_MAX_FILE ((size_t)1 << 32) /* an image's size field is a u32 */
#define EXAMPLE_MAX_LINE (512)

/* The bytes of the regular file `path` (malloc'd, *n its length), or NULL with the reason in why[]. */
static unsigned char *read_regular_file(const char *path, size_t *n, char *why, size_t why_size)
{
    struct stat st;
    *n = 0;
    if (stat(path, &st) != 0) {
        snprintf(why, why_size, "%s", strerror(errno));
        return NULL;
    }
    if (!S_ISREG(st.st_mode)) {
        snprintf(why, why_size, "%s", S_ISDIR(st.st_mode) ? "is a directory" : "is not a regular file");
        return NULL;
    }
    if ((unsigned long long)st.st_size > EXAMPLE_MAX_FILE) {
        snprintf(why, why_size, "%lld bytes, more than an image can be", (long long)st.st_size);
        return NULL;
    }
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(why, why_size, "%s", strerror(errno));
        return NULL;
    }
    size_t len = (size_t)st.st_size;
    unsigned char *buf = malloc(len > 0 ? len : 1);
    if (!buf || fread(buf, 1, len, f) != len || fgetc(f) != EOF) { /* shorter or longer than stat said */
        snprintf(why, why_size, "%s", buf ? "changed while read" : "out of memory");
        free(buf);
        fclose(f);
        return NULL;
    }
    fclose(f);
    *n = len;
    return buf;
}

/* v as printed with `decimals` decimals, and never "-0": a value that rounds to zero prints as 0. */
static inline double shown(double v, int decimals)
{
    double scale = pow(10.0, decimals), r = round(v * scale) / scale;
    return r == 0.0 ? 0.0 : r;
}

/* The fields of one CSV line (split in place at commas, ends trimmed); the count, or -1 for too many. */
static inline int split_fields(char *line, char **field, int most)
{
    int k = 0;
    for (char *p = line;;) {
        while (*p == ' ' || *p == '\t') p++;
        if (k == most) return -1;
        field[k++] = p;
        char *comma = strchr(p, ',');
        char *end = comma ? comma : p + strlen(p);
        while (end > p && (end[-1] == ' ' || end[-1] == '\t' || end[-1] == '\r' || end[-1] == '\n')) end--;
        if (!comma) {
            *end = '\0';
            return k;
        }
        *end = '\0';
        p = comma + 1;
    }
}

/* A whole field as a finite number: nothing before or after it. */
static inline int finite_field(const char *s, double *v)
{
    char *end;
    if (!*s) return 0;
    errno = 0;
    *v = strtod(s, &end);
    return *end == '\0' && errno == 0 && isfinite(*v);
}

/*
 * One frame's centroids from a CSV file: "x,y" lines, or a header naming the
 * columns (x and y; frame and mag may be there too, as in starsieve's frame
 * files, whose first frame alone is read). Rows brightest first. At most
 * SS_LIS_MAX_CENTROIDS; lines of at most EXAMPLE_MAX_LINE characters. Returns
 * the count, or -1 with the reason (line and field) in why[].
 */
static inline int64_t read_centroids(const char *path, double *x, double *y, char *why, size_t why_size)
{
    size_t size;
    unsigned char *buf = read_regular_file(path, &size, why, why_size);
    if (!buf) return -1;
    char *text = realloc(buf, size + 1);
    if (!text) {
        free(buf);
        snprintf(why, why_size, "out of memory");
        return -1;
    }
    text[size] = '\0';
    if (strlen(text) != size) {
        free(text);
        snprintf(why, why_size, "holds a NUL byte: not a text file");
        return -1;
    }
    char *p = text;
    if (size >= 3 && (unsigned char)p[0] == 0xef && (unsigned char)p[1] == 0xbb && (unsigned char)p[2] == 0xbf)
        p += 3; /* a UTF-8 byte-order mark */
    int col_x = 0, col_y = 1, col_frame = -1, width = 2, lineno = 0;
    long first_frame = -1;
    int64_t n = 0;
    char *field[8];
    while (*p) {
        char *nl = strchr(p, '\n'), *line = p;
        size_t len = nl ? (size_t)(nl - p) : strlen(p);
        p = nl ? nl + 1 : p + len;
        lineno++;
        if (len > EXAMPLE_MAX_LINE) {
            snprintf(why, why_size, "line %d: longer than %d characters", lineno, EXAMPLE_MAX_LINE);
            n = -1;
            break;
        }
        line[len] = '\0';
        int k = split_fields(line, field, 8);
        if (k == 1 && !*field[0]) continue; /* a blank line */
        double v;
        if (lineno == 1 && k >= 2 && !finite_field(field[0], &v)) { /* a header: the columns by name */
            int unknown = 0;
            col_x = col_y = -1;
            for (int c = 0; c < k; c++) {
                if (!strcmp(field[c], "x")) col_x = c;
                else if (!strcmp(field[c], "y")) col_y = c;
                else if (!strcmp(field[c], "frame")) col_frame = c;
                else if (strcmp(field[c], "mag")) unknown = 1;
            }
            if (col_x < 0 || col_y < 0 || unknown) {
                snprintf(why, why_size, "line 1: the header is not x,y (or frame,x,y,mag)");
                n = -1;
                break;
            }
            width = k;
            continue;
        }
        if (k != width) {
            snprintf(why, why_size, "line %d: %d fields, not %d", lineno, k < 0 ? 9 : k, width);
            n = -1;
            break;
        }
        double vx, vy, fr = 0.0;
        for (int c = 0; c < k; c++)
            if (!finite_field(field[c], &v)) {
                snprintf(why, why_size, "line %d: field %d is not a finite number: '%.40s'", lineno, c + 1, field[c]);
                n = -1;
                break;
            }
        if (n < 0) break;
        finite_field(field[col_x], &vx);
        finite_field(field[col_y], &vy);
        if (col_frame >= 0) {
            finite_field(field[col_frame], &fr);
            if (first_frame < 0) first_frame = (long)fr;
            if ((long)fr != first_frame) continue; /* the first frame only */
        }
        if (n == SS_LIS_MAX_CENTROIDS) {
            snprintf(why, why_size, "line %d: more than %d centroids", lineno, SS_LIS_MAX_CENTROIDS);
            n = -1;
            break;
        }
        x[n] = vx;
        y[n] = vy;
        n++;
    }
    free(text);
    if (n == 0) snprintf(why, why_size, "holds no centroid");
    return n == 0 ? -1 : n;
}

#endif /* EXAMPLE_INPUT_H */
