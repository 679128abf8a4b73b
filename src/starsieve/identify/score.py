"""Solver results scored against the truth of simulated frames.

A frame is *available* when the solver solved it, every id it gave is right
(a blended centroid may take the id of any of its members) and its boresight
lies within 0.05 deg of the truth; a *false identification* is a solved frame
that is not: any wrong id, or the boresight further off. Unsolved frames are
neither, and each is explained by how many catalog stars it held among its
centroids.
"""

from __future__ import annotations

import numpy as np

from .attitude import boresight_angle_deg, rotation_angle_deg

__all__ = ["score", "BORESIGHT_TOLERANCE_DEG", "frame_outcomes"]

BORESIGHT_TOLERANCE_DEG = 0.05


def frame_outcomes(frames, results):
    """Per frame: 'right', 'false' or 'unsolved', the boresight and whole-attitude errors (deg, NaN if
    unsolved) and the number of wrong ids."""
    Rt = frames.attitudes()
    outcome, bore, whole, wrong = [], [], [], []
    for k, r in enumerate(results):
        lo, hi = int(frames.offsets[k]), int(frames.offsets[k + 1])
        if not r["solved"]:
            outcome.append("unsolved")
            bore.append(np.nan)
            whole.append(np.nan)
            wrong.append(0)
            continue
        ids = np.asarray(r["ids"], dtype=np.int64)
        truth = frames.truth_id[lo:hi]
        bad = 0
        for row in np.flatnonzero((ids != 0) & (ids != truth)):
            if int(ids[row]) not in frames.blends.get(lo + int(row), ()):
                bad += 1
        b = float(boresight_angle_deg(r["R"], Rt[k]))
        bore.append(b)
        whole.append(float(rotation_angle_deg(r["R"], Rt[k])))
        wrong.append(bad)
        outcome.append("right" if bad == 0 and b <= BORESIGHT_TOLERANCE_DEG else "false")
    return outcome, np.array(bore), np.array(whole), np.array(wrong)


def score(frames, results, catalog_ids):
    """The scores of one solver on one set of frames (JSON-ready), with every unsolved or false frame listed."""
    outcome, bore, whole, wrong = frame_outcomes(frames, results)
    n = len(frames)
    outcome = np.array(outcome)
    right = outcome == "right"
    secs = np.array([r["seconds"] for r in results], float)
    in_cat = np.isin(frames.truth_id, np.asarray(catalog_ids, np.int64))
    owner = np.repeat(np.arange(n), np.diff(frames.offsets))  # each centroid's frame (a frame may have none)
    per_frame_cat = np.bincount(owner, weights=in_cat, minlength=n).astype(np.int64)
    bad = []
    for k in np.flatnonzero(~right).tolist():
        bad.append({"frame": k, "outcome": str(outcome[k]), "ra_deg": round(float(frames.ra_deg[k]), 4),
                    "dec_deg": round(float(frames.dec_deg[k]), 4), "roll_deg": round(float(frames.roll_deg[k]), 3),
                    "centroids": int(frames.offsets[k + 1] - frames.offsets[k]),
                    "catalog_stars": int(per_frame_cat[k]),
                    "catalog_stars_in_brightest_10": int(np.count_nonzero(
                        in_cat[frames.offsets[k]:min(frames.offsets[k + 1], frames.offsets[k] + 10)])),
                    "wrong_ids": int(wrong[k]),
                    "boresight_error_deg": None if np.isnan(bore[k]) else round(float(bore[k]), 5),
                    "reason": results[k].get("reason", "")})
    ok_b = bore[right] * 3600.0
    ok_w = whole[right] * 3600.0

    def pct(a, q):
        return round(float(np.percentile(a, q)), 3) if a.size else None

    unsolved_cat = [b["catalog_stars"] for b in bad if b["outcome"] == "unsolved"]
    return {
        "frames": n,
        "available": int(right.sum()),
        "availability": round(float(right.mean()), 6) if n else None,
        "false": int(np.count_nonzero(outcome == "false")),
        "false_rate": round(float(np.mean(outcome == "false")), 6) if n else None,
        "unsolved": int(np.count_nonzero(outcome == "unsolved")),
        "boresight_error_arcsec": {"median": pct(ok_b, 50), "p95": pct(ok_b, 95)},
        "attitude_error_arcsec": {"median": pct(ok_w, 50), "p95": pct(ok_w, 95)},
        "ms_per_frame": {"mean": round(float(secs.mean() * 1e3), 4) if n else None, "median": pct(secs * 1e3, 50),
                         "p95": pct(secs * 1e3, 95), "max": round(float(secs.max() * 1e3), 3) if n else None},
        "catalog_stars_per_frame": {"min": int(per_frame_cat.min()) if n else None,
                                    "mean": round(float(per_frame_cat.mean()), 2) if n else None},
        "unsolved_catalog_stars": {str(k): unsolved_cat.count(k) for k in sorted(set(unsolved_cat))},
        "not_available": bad,
    }
