/*
 * The camera: a detector, a focal length, a principal point and radial distortion (the model of
 * starsieve.camera.Camera, the same formulas in the same order, so both give the same numbers).
 *
 * A camera-frame direction d (z along the principal axis, x right, y down) has pinhole coordinates
 * u = (d_x / d_z, d_y / d_z) and lands at the pixel f u (1 + k1 r^2 + k2 r^4) + (cx, cy), r = |u|,
 * measured from the detector's centre. Undistortion inverts the radius by SS_CAMERA_UNDISTORT_STEPS
 * Newton steps, valid where the lens is one to one (ss_camera_check: out to the detector's corner).
 */
#include <math.h>

#include "starsieve.h"

/* The corner of the detector furthest from the principal point, in focal-length units (distorted). */
static double corner_radius(const ss_camera *cam)
{
    return hypot(cam->width_px / 2.0 + fabs(cam->cx_px), cam->height_px / 2.0 + fabs(cam->cy_px)) / cam->focal_px;
}

/* Whether the distorted radius r (1 + k1 r^2 + k2 r^4) grows from 0 until it reaches rd_max: its slope
 * 1 + 3 k1 t + 5 k2 t^2 (t = r^2) must stay positive out to there (starsieve.camera.model.one_to_one_out_to). */
static int one_to_one(double k1, double k2, double rd_max)
{
    if (k1 == 0.0 && k2 == 0.0) return 1;
    double a = 5.0 * k2, b = 3.0 * k1, t0 = -1.0; /* the least positive root of a t^2 + b t + 1 */
    if (a == 0.0) {
        if (b < 0.0) t0 = -1.0 / b;
    } else {
        double disc = b * b - 4.0 * a;
        if (disc >= 0.0) {
            double s = sqrt(disc), r1 = (-b - s) / (2.0 * a), r2 = (-b + s) / (2.0 * a);
            double lo = r1 < r2 ? r1 : r2, hi = r1 < r2 ? r2 : r1;
            t0 = lo > 0.0 ? lo : (hi > 0.0 ? hi : -1.0);
        }
    }
    if (!(t0 > 0.0)) return 1;
    return sqrt(t0) * (1.0 + k1 * t0 + k2 * t0 * t0) >= rd_max;
}

int ss_camera_check(const ss_camera *cam)
{
    if (!cam) return SS_ENULL;
    if (cam->width_px < 16 || cam->width_px > 65536 || cam->height_px < 16 || cam->height_px > 65536) return SS_EDOMAIN;
    if (!(cam->focal_px >= 1.0 && cam->focal_px <= 1e7)) return SS_EDOMAIN;
    if (!(fabs(cam->cx_px) <= cam->width_px / 2.0 && fabs(cam->cy_px) <= cam->height_px / 2.0)) return SS_EDOMAIN;
    if (!(fabs(cam->k1) <= 1.0 && fabs(cam->k2) <= 10.0)) return SS_EDOMAIN;
    if (!one_to_one(cam->k1, cam->k2, corner_radius(cam))) return SS_EDOMAIN;
    return SS_OK;
}

/* Pinhole coordinates (focal-length units) of distorted ones, by Newton's method on the radius. */
static void undistort_uv(double k1, double k2, double ud, double vd, double *u, double *v)
{
    if (k1 == 0.0 && k2 == 0.0) {
        *u = ud, *v = vd;
        return;
    }
    double rd = hypot(ud, vd), r = rd;
    for (int s = 0; s < SS_CAMERA_UNDISTORT_STEPS; s++) {
        double r2 = r * r;
        double g = r * (1.0 + k1 * r2 + k2 * r2 * r2) - rd;
        double dg = 1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2;
        r = r - g / dg;
    }
    double scale = rd > 0.0 ? r / rd : 1.0;
    *u = ud * scale, *v = vd * scale;
}

int ss_camera_undistort(const ss_camera *cam, int64_t n, const double *x_px, const double *y_px, double *xp_px,
                        double *yp_px)
{
    if (!cam || (n > 0 && (!x_px || !y_px || !xp_px || !yp_px))) return SS_ENULL;
    int st = ss_camera_check(cam);
    if (st) return st;
    if (n < 0) return SS_EDOMAIN;
    double f = cam->focal_px;
    for (int64_t i = 0; i < n; i++) {
        if (!isfinite(x_px[i]) || !isfinite(y_px[i])) return SS_EDOMAIN;
        double u, v;
        undistort_uv(cam->k1, cam->k2, (x_px[i] - cam->cx_px) / f, (y_px[i] - cam->cy_px) / f, &u, &v);
        xp_px[i] = f * u, yp_px[i] = f * v;
    }
    return SS_OK;
}

int ss_camera_distort(const ss_camera *cam, int64_t n, const double *xp_px, const double *yp_px, double *x_px,
                      double *y_px)
{
    if (!cam || (n > 0 && (!x_px || !y_px || !xp_px || !yp_px))) return SS_ENULL;
    int st = ss_camera_check(cam);
    if (st) return st;
    if (n < 0) return SS_EDOMAIN;
    double f = cam->focal_px;
    for (int64_t i = 0; i < n; i++) {
        if (!isfinite(xp_px[i]) || !isfinite(yp_px[i])) return SS_EDOMAIN;
        double u = xp_px[i] / f, v = yp_px[i] / f, r2 = u * u + v * v, s = 1.0 + cam->k1 * r2 + cam->k2 * r2 * r2;
        x_px[i] = f * (u * s) + cam->cx_px, y_px[i] = f * (v * s) + cam->cy_px;
    }
    return SS_OK;
}

ss_camera ss_camera_pinhole(const ss_camera *cam)
{
    ss_camera pin = *cam;
    pin.cx_px = pin.cy_px = pin.k1 = pin.k2 = 0.0;
    return pin;
}

int ss_camera_pinhole_uv(const double d[3], double *u, double *v)
{
    if (!(d[2] > 0.0)) return 0;
    *u = d[0] / d[2], *v = d[1] / d[2];
    return 1;
}

int ss_camera_sees(const ss_camera *cam, const double d[3], double margin_px, double *x_px, double *y_px)
{
    if (!ss_camera_pixel(cam, d, x_px, y_px)) return 0;
    if (cam->k1 != 0.0 || cam->k2 != 0.0) { /* past twice the detector's corner the lens model does not hold */
        double u = d[0] / d[2], v = d[1] / d[2], corner = 2.0 * corner_radius(cam);
        if (u * u + v * v > corner * corner) return 0;
    }
    return ss_camera_on_detector(cam, *x_px, *y_px, margin_px);
}

int ss_camera_pixel(const ss_camera *cam, const double d[3], double *x_px, double *y_px)
{
    if (!(d[2] > 0.0)) return 0;
    double u = d[0] / d[2], v = d[1] / d[2], s = 1.0;
    if (cam->k1 != 0.0 || cam->k2 != 0.0) {
        double r2 = u * u + v * v;
        s = 1.0 + cam->k1 * r2 + cam->k2 * r2 * r2;
    }
    *x_px = cam->focal_px * (u * s) + cam->cx_px;
    *y_px = cam->focal_px * (v * s) + cam->cy_px;
    return 1;
}

int ss_camera_pixel_partials(const ss_camera *cam, const double d[3], double dx[6], double dy[6])
{
    if (!(d[2] > 0.0)) return 0;
    double u = d[0] / d[2], v = d[1] / d[2], r2 = u * u + v * v, f = cam->focal_px;
    double s = 1.0 + cam->k1 * r2 + cam->k2 * r2 * r2, ds = cam->k1 + 2.0 * cam->k2 * r2; /* s and ds/d(r^2) */
    /* the pixel against the pinhole coordinates, and those against the direction */
    double xu = f * (s + 2.0 * u * u * ds), xv = f * 2.0 * u * v * ds, yu = xv, yv = f * (s + 2.0 * v * v * ds);
    double iz = 1.0 / d[2];
    /* d turned by a small rotation e: d + e x d; its partials about the camera's x, y and z axes */
    const double turn[3][3] = {{0.0, -d[2], d[1]}, {d[2], 0.0, -d[0]}, {-d[1], d[0], 0.0}};
    for (int k = 0; k < 3; k++) {
        double du = (turn[k][0] - u * turn[k][2]) * iz, dv = (turn[k][1] - v * turn[k][2]) * iz;
        dx[k] = xu * du + xv * dv;
        dy[k] = yu * du + yv * dv;
    }
    dx[3] = u * s, dy[3] = v * s;                       /* the focal length */
    dx[4] = f * u * r2, dy[4] = f * v * r2;             /* k1 */
    dx[5] = f * u * r2 * r2, dy[5] = f * v * r2 * r2;   /* k2 */
    return 1;
}

int ss_camera_on_detector(const ss_camera *cam, double x_px, double y_px, double margin_px)
{
    return fabs(x_px) <= cam->width_px / 2.0 + margin_px && fabs(y_px) <= cam->height_px / 2.0 + margin_px;
}

void ss_camera_direction(const ss_camera *cam, double x_px, double y_px, double d[3])
{
    double u, v;
    undistort_uv(cam->k1, cam->k2, (x_px - cam->cx_px) / cam->focal_px, (y_px - cam->cy_px) / cam->focal_px, &u, &v);
    double n = sqrt(u * u + v * v + 1.0);
    d[0] = u / n, d[1] = v / n, d[2] = 1.0 / n;
}

double ss_camera_field_deg(double focal_px, double pixels) { return 2.0 * atan(pixels / 2.0 / focal_px) * SS_RAD2DEG; }

double ss_camera_focal_px(double field_deg, double pixels) { return pixels / 2.0 / tan(field_deg * SS_DEG2RAD / 2.0); }

double ss_camera_reach_deg(const ss_camera *cam, double focal_px)
{
    return atan(hypot(cam->width_px, cam->height_px) / 2.0 / focal_px) * SS_RAD2DEG;
}

void ss_camera_focal_range(double narrowest_deg, double widest_deg, double pixels, double *focal_px,
                           double *tolerance)
{
    double f_n = ss_camera_focal_px(narrowest_deg, pixels), f_w = ss_camera_focal_px(widest_deg, pixels);
    *focal_px = 0.5 * (f_n + f_w);
    *tolerance = (f_n - f_w) / (f_n + f_w);
}
