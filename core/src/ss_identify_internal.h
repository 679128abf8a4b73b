/*
 * What the lost-in-space search (ss_lis.c) and tracking (ss_track.c) share:
 * the camera's geometry (pinhole, origin at the detector's centre, x right,
 * y down, z along the boresight) and Wahba's attitude (ss_attitude.c).
 * Nothing here keeps state.
 */
#ifndef SS_IDENTIFY_INTERNAL_H
#define SS_IDENTIFY_INTERNAL_H

#include <math.h>
#include <stdint.h>

#include "starsieve.h"

#define SS_MAXPROJ (4096) /* catalog stars projected into one field */

static inline double ss_dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static inline void ss_cross3(const double *a, const double *b, double *o)
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static inline double ss_clamp1(double c) { return c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c); }

/* The camera-frame vector R v. */
static inline void ss_to_camera(const double R[9], const double v[3], double c[3])
{
    c[0] = R[0] * v[0] + R[1] * v[1] + R[2] * v[2];
    c[1] = R[3] * v[0] + R[4] * v[1] + R[5] * v[2];
    c[2] = R[6] * v[0] + R[7] * v[1] + R[8] * v[2];
}

static inline void ss_star_xyz(const ss_image *img, int64_t s, double v[3]) { ss_image_star(img, s, NULL, v, NULL, NULL); }

/* The boresight of attitude R (its third row) as RA in [0, 360) and Dec, degrees. */
static inline void ss_boresight(const double R[9], double *ra_deg, double *dec_deg)
{
    double ra = atan2(R[7], R[6]) * SS_RAD2DEG;
    *ra_deg = ra < 0.0 ? ra + 360.0 : ra;
    *dec_deg = asin(ss_clamp1(R[8])) * SS_RAD2DEG;
}

/* Wahba's problem: the rotation R (row-major, body = R ref) that best maps the k reference directions onto
 * the body ones, by Davenport's q-method. */
void ss_wahba(int64_t k, const double (*body)[3], const double (*ref)[3], double R[9]);


/* The median of v[n] (n >= 1), sorted into tmp[n]: insertion sort (n is a frame's matches), ties in order. */
double ss_median(const double *v, double *tmp, int64_t n);

/* The int64 entries that hold a struct of `bytes` bytes at the start of a work buffer. */
#define SS_WORDS(bytes) ((int64_t)(((bytes) + sizeof(int64_t) - 1) / sizeof(int64_t)))

#endif /* SS_IDENTIFY_INTERNAL_H */
