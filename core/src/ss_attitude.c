/*
 * Attitude from matched directions: Wahba's problem by Davenport's q-method,
 * the largest eigenvector of the 4 x 4 K matrix by cyclic Jacobi rotations;
 * and the median residual the matches' outlier gate is measured against.
 * Used by the lost-in-space search, tracking and the refit; no state.
 */
#include <math.h>

#include "ss_identify_internal.h"

void ss_wahba(int64_t k, const double (*body)[3], const double (*ref)[3], double R[9])
{
    double B[3][3] = {{0}};
    for (int64_t t = 0; t < k; t++)
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) B[a][b] += body[t][a] * ref[t][b];
    double S[3][3], sigma = B[0][0] + B[1][1] + B[2][2];
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) S[a][b] = B[a][b] + B[b][a];
    double z[3] = {B[1][2] - B[2][1], B[2][0] - B[0][2], B[0][1] - B[1][0]};
    double K[4][4], V[4][4];
    for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++) K[a][b] = S[a][b] - (a == b ? sigma : 0.0);
        K[a][3] = K[3][a] = z[a];
    }
    K[3][3] = sigma;
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++) V[a][b] = a == b;
    double scale = 0.0;
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++) scale += K[a][b] * K[a][b];
    for (int sweep = 0; sweep < 30; sweep++) { /* cyclic Jacobi, to the last bits of the matrix's scale */
        double off = 0.0;
        for (int a = 0; a < 4; a++)
            for (int b = a + 1; b < 4; b++) off += K[a][b] * K[a][b];
        if (off <= 1e-30 * scale) break;
        for (int pp = 0; pp < 4; pp++)
            for (int q = pp + 1; q < 4; q++) {
                if (fabs(K[pp][q]) < 1e-300) continue;
                double th = (K[q][q] - K[pp][pp]) / (2.0 * K[pp][q]);
                double t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1.0));
                double cth = 1.0 / sqrt(t * t + 1.0), sth = t * cth;
                for (int r = 0; r < 4; r++) {
                    double kp = K[r][pp], kq = K[r][q];
                    K[r][pp] = cth * kp - sth * kq;
                    K[r][q] = sth * kp + cth * kq;
                }
                for (int r = 0; r < 4; r++) {
                    double kp = K[pp][r], kq = K[q][r];
                    K[pp][r] = cth * kp - sth * kq;
                    K[q][r] = sth * kp + cth * kq;
                }
                for (int r = 0; r < 4; r++) {
                    double vp = V[r][pp], vq = V[r][q];
                    V[r][pp] = cth * vp - sth * vq;
                    V[r][q] = sth * vp + cth * vq;
                }
            }
    }
    int best = 0;
    for (int a = 1; a < 4; a++)
        if (K[a][a] > K[best][best]) best = a;
    double q1 = V[0][best], q2 = V[1][best], q3 = V[2][best], q4 = V[3][best];
    double nq = sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4);
    q1 /= nq, q2 /= nq, q3 /= nq, q4 /= nq;
    /* the attitude matrix of quaternion (q1, q2, q3, q4), scalar last: body = R ref */
    R[0] = q1 * q1 - q2 * q2 - q3 * q3 + q4 * q4;
    R[1] = 2.0 * (q1 * q2 + q3 * q4);
    R[2] = 2.0 * (q1 * q3 - q2 * q4);
    R[3] = 2.0 * (q1 * q2 - q3 * q4);
    R[4] = -q1 * q1 + q2 * q2 - q3 * q3 + q4 * q4;
    R[5] = 2.0 * (q2 * q3 + q1 * q4);
    R[6] = 2.0 * (q1 * q3 + q2 * q4);
    R[7] = 2.0 * (q2 * q3 - q1 * q4);
    R[8] = -q1 * q1 - q2 * q2 + q3 * q3 + q4 * q4;
}

double ss_median(const double *v, double *tmp, int64_t n)
{
    for (int64_t a = 0; a < n; a++) {
        double x = v[a];
        int64_t b = a - 1;
        while (b >= 0 && tmp[b] > x) {
            tmp[b + 1] = tmp[b];
            b--;
        }
        tmp[b + 1] = x;
    }
    return n % 2 ? tmp[n / 2] : 0.5 * (tmp[n / 2 - 1] + tmp[n / 2]);
}
