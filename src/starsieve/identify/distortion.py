"""The per-frame fit of a solved frame's focal length, radial distortion and attitude.

The lens model is the camera's (:mod:`starsieve.camera.model`: a direction whose pinhole image in
focal-length units is u lands at u (1 + k1 r^2 + k2 r^4), r = |u|, f times that in pixels; for a field of
11.4 deg r reaches 0.12 at the corners, so k1 = -0.1 moves a corner star about 1 px there). The principal
point is the image centre here: a camera calibrated with one takes its centroids through it first.

:func:`refine` takes a frame the matcher solved (attitude, focal length and its matches) and fits the focal
length, k1 (and k2) and the attitude together to every centroid it can match, matching again with each fit:
linear least squares for (f, f k1, f k2) on the catalog stars' pinhole images, Wahba's problem on the
centroids' undistorted directions, alternately, a fixed number of rounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..camera.match import match, rms_px
from ..camera.model import pinhole_uv
from .attitude import wahba_svd

__all__ = ["Refined", "refine", "DISTORTION_TERMS", "fit_record"]

#: The distortion terms a fit may take: none, k1, or k1 and k2.
DISTORTION_TERMS = {"none": 0, "k1": 1, "k1k2": 2}
MIN_MATCHES = {0: 4, 1: 20, 2: 40}  # the matches a fit of each order needs: k1 from fewer follows the noise
ROUNDS = 4


@dataclass
class Refined:
    """A frame's fitted camera and attitude: R (ICRS to camera), focal_px, k1, k2 and their 1-sigma
    uncertainties (from the fit's residuals), the matches (centroid index, catalog index), the RMS residual
    (pixels) of the pinhole solution it started from and of the fit, over the same first matches."""
    R: np.ndarray
    focal_px: float
    k1: float
    k2: float
    sigma_focal_px: float
    sigma_k1: float
    sigma_k2: float
    centroid: np.ndarray
    star: np.ndarray
    rms_start_px: float
    rms_px: float
    order: int = 0  # the distortion terms fitted (DISTORTION_TERMS)

    def record(self):
        return fit_record({"order": self.order, "sigma_focal_px": self.sigma_focal_px, "sigma_k1": self.sigma_k1,
                           "sigma_k2": self.sigma_k2, "rms_start_px": self.rms_start_px, "rms_px": self.rms_px},
                          self.centroid.size, self.k1, self.k2, self.focal_px)


_TERMS = {v: k for k, v in DISTORTION_TERMS.items()}


def fit_record(refit, matches, k1, k2, focal_px):
    """A per-frame fit as a solve reports it, the same for both engines: the ``refit`` by name (the C core's
    ss_refit_result as the binding gives it: order, sigma_focal_px, sigma_k1, sigma_k2, rms_start_px, rms_px),
    over ``matches`` centroids, of lens ``k1``, ``k2`` at ``focal_px``."""
    return {"terms": _TERMS[refit["order"]], "focal_px": round(focal_px, 4),
            "sigma_focal_px": round(refit["sigma_focal_px"], 4), "k1": round(k1, 6), "sigma_k1": round(refit["sigma_k1"], 6),
            "k2": round(k2, 6), "sigma_k2": round(refit["sigma_k2"], 6), "matches": int(matches),
            "rms_start_px": round(refit["rms_start_px"], 4), "rms_px": round(refit["rms_px"], 4)}


def _lens(camera, f, k1, k2):
    """The frame's camera as the fit has it: the detector, focal length f, distortion k1, k2 about the centre."""
    return camera.replace(focal_px=f, cx_px=0.0, cy_px=0.0, k1=k1, k2=k2)


def _rms(x, y, d_cam, lens):
    px, py, _ = lens.project(d_cam)
    return rms_px(px - x, py - y)


def refine(x, y, xyz, R, focal_px, centroid, star, camera, terms="k1", match_radius_px=3.0):
    """Fit the focal length, ``terms`` of distortion and the attitude of a solved frame.

    ``x, y``: every centroid (pixels); ``xyz``: the catalog's unit vectors; ``R``, ``focal_px``: the
    matcher's solution; ``centroid``, ``star``: its matches (indices into x and xyz); ``camera``: the
    :class:`~starsieve.camera.Camera` (its detector bounds the stars projected). A fit of an order
    its matches cannot carry (fewer than 20 for k1, 40 for k2) falls back to the order below, and so does a
    fit whose RMS over the matcher's matches is worse than the order below's.
    """
    fit = _refine(x, y, xyz, R, focal_px, centroid, star, camera, DISTORTION_TERMS[terms], match_radius_px)
    while fit.order > 0:
        lower = _refine(x, y, xyz, R, focal_px, centroid, star, camera, fit.order - 1, match_radius_px)
        if lower.rms_px <= fit.rms_px:
            fit = lower
        else:
            break
    return fit


def _refine(x, y, xyz, R, focal_px, centroid, star, camera, order, match_radius_px):
    x, y = np.asarray(x, float), np.asarray(y, float)
    R = np.asarray(R, float)
    f, k1, k2 = float(focal_px), 0.0, 0.0
    cos_r = math.cos(math.radians(min(camera.radius_deg * 1.05 + 0.2, 89.0)))
    near = np.flatnonzero(xyz @ R[2] >= cos_r)
    rms_start = _rms(x[centroid], y[centroid], xyz[star] @ R.T, _lens(camera, f, 0.0, 0.0))
    mc, ms = np.asarray(centroid, np.int64), np.asarray(star, np.int64)
    cov = np.zeros((3, 3))
    for _ in range(ROUNDS):
        k = order
        while k > 0 and mc.size < MIN_MATCHES[k]:
            k -= 1
        u, v, _ = pinhole_uv(xyz[ms] @ R.T)
        r2 = u * u + v * v
        A = np.concatenate([np.stack([u, u * r2, u * r2 * r2], 1), np.stack([v, v * r2, v * r2 * r2], 1)])[:, :k + 1]
        b = np.concatenate([x[mc], y[mc]])
        p, *_ = np.linalg.lstsq(A, b, rcond=None)
        resid = b - A @ p
        dof = max(b.size - (k + 1) - 3, 1)  # the attitude's three angles too
        cov = np.zeros((3, 3))
        cov[:k + 1, :k + 1] = np.linalg.pinv(A.T @ A) * float(resid @ resid) / dof
        f = float(p[0])
        k1 = float(p[1] / f) if k >= 1 else 0.0
        k2 = float(p[2] / f) if k >= 2 else 0.0
        try:
            lens = _lens(camera, f, k1, k2)
        except ValueError:  # a fit no lens can be (folding back, a field past 90 deg): the order below
            k1 = k2 = 0.0
            k = 0
            lens = _lens(camera, f, 0.0, 0.0)
        d = lens.directions(x, y)
        R = wahba_svd(d[mc], xyz[ms])
        px, py, ok = lens.project(xyz[near] @ R.T, margin_px=2.0)
        cand = near[ok]
        c2, s2, _ = match(x, y, px[ok], py[ok], match_radius_px)
        if c2.size >= mc.size:  # a refit that loses matches is not taken
            mc, ms = c2, cand[s2]
    rms = _rms(x[centroid], y[centroid], xyz[star] @ R.T, _lens(camera, f, k1, k2))
    sf = math.sqrt(max(cov[0, 0], 0.0))
    # k1 = p1 / f: its variance from p1's (f's share is negligible: relative 1e-4 against k1's 1e-1)
    s1 = math.sqrt(max(cov[1, 1], 0.0)) / f
    s2 = math.sqrt(max(cov[2, 2], 0.0)) / f
    return Refined(R, f, k1, k2, sf, s1, s2, mc, ms, rms_start, rms, k)
