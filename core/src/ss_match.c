/*
 * The gated one-to-one match of centroids to projected catalog stars (starsieve.camera.match's rule), the one
 * the search's acceptance, the per-frame refit and tracking all take: every (centroid, star) pair within the
 * match radius, nearest first (ties in (centroid, star) order), each centroid and each star used once; then
 * the gate: a match further than SS_MATCH_GATE median residuals (never under SS_MATCH_FLOOR_PX) is a
 * neighbour taken for the star, not the star. Its fit is named: the radial RMS (what a solution is accepted
 * on) beside the per-axis RMS (what is reported). No allocation, no state: the caller's work holds it all.
 */
#include <math.h>

#include "ss_identify_internal.h"

int ss_match_add(ss_match_work *w, int64_t *n_cand, int64_t code, double d2)
{
    if (*n_cand >= w->cand_cap) return SS_ETRUNC;
    w->cand[*n_cand] = code;
    w->cand_d2[*n_cand] = d2;
    (*n_cand)++;
    return SS_OK;
}

int ss_match_candidates(ss_match_work *w, int64_t n_c, const double *x, const double *y, int64_t n_p,
                        const double *px, const double *py, double radius_px, int64_t *n_cand)
{
    double r2 = radius_px * radius_px;
    *n_cand = 0;
    for (int64_t i = 0; i < n_c; i++)
        for (int64_t k = 0; k < n_p; k++) {
            double dx = x[i] - px[k], dy = y[i] - py[k], d2 = dx * dx + dy * dy;
            if (d2 <= r2 && ss_match_add(w, n_cand, i * n_p + k, d2) != SS_OK) return SS_ETRUNC;
        }
    return SS_OK;
}

int64_t ss_match_one_to_one(ss_match_work *w, int64_t n_cand, int64_t n_p, int64_t *mc, int64_t *mp)
{
    for (int64_t a = 1; a < n_cand; a++) { /* by distance, ties in (centroid, star) order: a short list */
        int64_t ck = w->cand[a];
        double dk = w->cand_d2[a];
        int64_t b = a - 1;
        while (b >= 0 && (w->cand_d2[b] > dk || (w->cand_d2[b] == dk && w->cand[b] > ck))) {
            w->cand[b + 1] = w->cand[b];
            w->cand_d2[b + 1] = w->cand_d2[b];
            b--;
        }
        w->cand[b + 1] = ck;
        w->cand_d2[b + 1] = dk;
    }
    int64_t m = 0;
    for (int64_t a = 0; a < n_cand && m < SS_LIS_MAX_CENTROIDS; a++) {
        int64_t i = w->cand[a] / n_p, k = w->cand[a] % n_p, dup = 0;
        for (int64_t t = 0; t < m && !dup; t++) dup = mc[t] == i || mp[t] == k;
        if (dup) continue;
        mc[m] = i;
        mp[m] = k;
        w->resid[m++] = sqrt(w->cand_d2[a]);
    }
    return m;
}

int64_t ss_match_gate(ss_match_work *w, int64_t m, int64_t *mc, int64_t *mp, int64_t n_c, const double *x,
                      const double *y, const double *px, const double *py, int ambiguity, ss_match_fit *fit)
{
    fit->n = 0;
    fit->gate_px = fit->rms_radial_px = fit->rms_axis_px = 0.0;
    if (m <= 0) return 0;
    double spread = SS_MATCH_GATE * ss_median(w->resid, w->sorted, m), gate = fmax(SS_MATCH_FLOOR_PX, spread);
    int64_t kept = 0;
    double ss = 0.0;
    for (int64_t t = 0; t < m; t++) {
        int ambiguous = 0; /* a star with another centroid within the spread: a pair the noise cannot tell apart */
        for (int64_t i = 0; ambiguity && i < n_c && !ambiguous; i++) {
            double dx = px[mp[t]] - x[i], dy = py[mp[t]] - y[i];
            ambiguous = i != mc[t] && dx * dx + dy * dy <= spread * spread;
        }
        if (w->resid[t] > gate || ambiguous) continue;
        ss += w->resid[t] * w->resid[t];
        w->resid[kept] = w->resid[t];
        mc[kept] = mc[t];
        mp[kept++] = mp[t];
    }
    fit->n = kept;
    fit->gate_px = gate;
    ss_match_rms(kept, ss, fit);
    return kept;
}

void ss_match_rms(int64_t m, double sum_d2, ss_match_fit *fit)
{
    fit->rms_radial_px = m > 0 ? sqrt(sum_d2 / (double)m) : 0.0;
    fit->rms_axis_px = fit->rms_radial_px / sqrt(2.0);
}

int ss_match_gated(ss_match_work *w, int64_t n_c, const double *x, const double *y, int64_t n_p, const double *px,
                   const double *py, double radius_px, int ambiguity, int64_t *mc, int64_t *mp, ss_match_fit *fit)
{
    int64_t n_cand = 0;
    int st = ss_match_candidates(w, n_c, x, y, n_p, px, py, radius_px, &n_cand);
    int64_t m = ss_match_one_to_one(w, n_cand, n_p, mc, mp);
    ss_match_gate(w, m, mc, mp, n_c, x, y, px, py, ambiguity, fit);
    return st;
}
