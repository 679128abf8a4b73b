/*
 * The uncertainty of a solved frame's attitude: the least squares of the attitude on its matched stars in
 * pixels (a small rotation e about the camera's axes, R_estimate = (I + [e]x) R_true to first order), beside
 * the lens terms the frame fitted, whose uncertainty it shares; the noise is the residuals' own,
 * SSR / (2m - p) over m stars and p parameters. The attitude block of the inverse normal matrix, times that
 * variance, is the covariance. No allocation, no state, bounded by the m stars given.
 */
#include <math.h>
#include <string.h>

#include "ss_identify_internal.h"

#define PARAMS (6)

/* Cholesky of the p x p block of a (in place, lower); 0 if it is not positive definite. */
static int cholesky(double a[PARAMS][PARAMS], int p)
{
    for (int j = 0; j < p; j++) {
        double d = a[j][j];
        for (int k = 0; k < j; k++) d -= a[j][k] * a[j][k];
        if (!(d > 1e-300)) return 0;
        a[j][j] = sqrt(d);
        for (int i = j + 1; i < p; i++) {
            double s = a[i][j];
            for (int k = 0; k < j; k++) s -= a[i][k] * a[j][k];
            a[i][j] = s / a[j][j];
        }
    }
    return 1;
}

/* x = A^-1 b by the Cholesky factor L of A (p x p). */
static void chol_solve(double L[PARAMS][PARAMS], int p, const double *b, double *x)
{
    double z[PARAMS];
    for (int i = 0; i < p; i++) {
        double s = b[i];
        for (int k = 0; k < i; k++) s -= L[i][k] * z[k];
        z[i] = s / L[i][i];
    }
    for (int i = p - 1; i >= 0; i--) {
        double s = z[i];
        for (int k = i + 1; k < p; k++) s -= L[k][i] * x[k];
        x[i] = s / L[i][i];
    }
}

int ss_attitude_covariance(const ss_image *img, const ss_camera *lens, int terms, const double R[9], int64_t m,
                           const int64_t *centroid, const int64_t *record, int64_t n, const double *x_px,
                           const double *y_px, double cov[9], double *noise_px)
{
    if (!img || !lens || !R || !cov || !noise_px || (m > 0 && (!centroid || !record || !x_px || !y_px)))
        return SS_ENULL;
    memset(cov, 0, 9 * sizeof *cov);
    *noise_px = 0.0;
    if (terms < -1 || terms > 2 || m < 0 || m > SS_LIS_MAX_CENTROIDS || n < 0) return SS_EDOMAIN;
    int p = 3 + (terms >= 0 ? terms + 1 : 0);
    if (2 * m - p < 1) return SS_EDOMAIN;
    int64_t stars = (int64_t)img->n_stars + (img->tier ? (int64_t)img->tier->n_stars : 0);
    double N[PARAMS][PARAMS] = {{0}}, ssr = 0.0;
    for (int64_t t = 0; t < m; t++) {
        if (record[t] < 0 || record[t] >= stars || centroid[t] < 0 || centroid[t] >= n) return SS_EDOMAIN;
        double v[3], d[3], x, y, dx[PARAMS], dy[PARAMS];
        ss_star_xyz(img, record[t], v);
        for (int i = 0; i < 3; i++) d[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
        if (!ss_camera_pixel(lens, d, &x, &y) || !ss_camera_pixel_partials(lens, d, dx, dy)) return SS_EDOMAIN;
        double ex = x_px[centroid[t]] - x, ey = y_px[centroid[t]] - y;
        if (!isfinite(ex) || !isfinite(ey)) return SS_EDOMAIN;
        ssr += ex * ex + ey * ey;
        for (int i = 0; i < p; i++)
            for (int j = 0; j <= i; j++) N[i][j] += dx[i] * dx[j] + dy[i] * dy[j];
    }
    if (!cholesky(N, p)) return SS_EDOMAIN;
    double var = ssr / (double)(2 * m - p);
    for (int k = 0; k < 3; k++) { /* the attitude's columns of the inverse */
        double b[PARAMS] = {0}, x[PARAMS];
        b[k] = 1.0;
        chol_solve(N, p, b, x);
        for (int i = 0; i < 3; i++) cov[3 * i + k] = var * x[i];
    }
    for (int i = 0; i < 3; i++) /* the same matrix, made exactly symmetric */
        for (int k = 0; k < i; k++) cov[3 * i + k] = cov[3 * k + i] = 0.5 * (cov[3 * i + k] + cov[3 * k + i]);
    *noise_px = sqrt(var);
    return SS_OK;
}
