"""Radial lens distortion about the image centre, and its fit to a solved frame.

The model (Brown's radial terms): a direction whose pinhole image in focal-length units is u = (X/Z, Y/Z)
lands at u (1 + k1 r^2 + k2 r^4), r = |u|, in pixels f times that. For a field of 11.4 deg r reaches 0.12 at
the corners, so k1 = -0.1 moves a corner star about 1 px there. The principal point is the image centre.

:func:`refine` takes a frame the matcher solved (attitude, focal length and its matches) and fits the focal
length, k1 (and k2) and the attitude together to every centroid it can match, matching again with each fit:
linear least squares for (f, f k1, f k2) on the catalog stars' pinhole images, Wahba's problem on the
centroids' undistorted directions, alternately, a fixed number of rounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .attitude import wahba_svd
from .matcher import one_to_one

__all__ = ["distort", "undistort", "one_to_one_out_to", "Refined", "refine", "DISTORTION_TERMS"]

#: The distortion terms a fit may take: none, k1, or k1 and k2.
DISTORTION_TERMS = {"none": 0, "k1": 1, "k1k2": 2}
MIN_MATCHES = {0: 4, 1: 20, 2: 40}  # the matches a fit of each order needs: k1 from fewer follows the noise
ROUNDS = 4
GATE, GATE_FLOOR_PX = 4.0, 1.0  # matches kept: within GATE median residuals, or GATE_FLOOR_PX


def distort(u, v, k1=0.0, k2=0.0):
    """Distorted focal-plane coordinates of pinhole ones (focal-length units)."""
    r2 = u * u + v * v
    s = 1.0 + k1 * r2 + k2 * r2 * r2
    return u * s, v * s


def undistort(ud, vd, k1=0.0, k2=0.0, iterations=12):
    """Pinhole coordinates of distorted ones: Newton's method on the radius, a fixed number of steps (the
    model is monotonic over a star camera's field: |k r^2| << 1)."""
    rd = np.hypot(ud, vd)
    r = rd.copy()
    for _ in range(iterations):
        r2 = r * r
        g = r * (1.0 + k1 * r2 + k2 * r2 * r2) - rd
        dg = 1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2
        r = r - g / dg
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(rd > 0, r / rd, 1.0)
    return ud * s, vd * s


def one_to_one_out_to(k1, k2, rd_max):
    """Whether the lens maps pinhole radii one to one onto distorted radii out to ``rd_max`` (focal-length
    units, e.g. the detector's corner): the distorted radius r (1 + k1 r^2 + k2 r^4) must grow from r = 0
    until it reaches ``rd_max``. Past a turn two directions land on one pixel, and no undistortion holds."""
    r = np.linspace(0.0, 4.0 * rd_max + 1.0, 40001)
    r2 = r * r
    rd = r * (1.0 + k1 * r2 + k2 * r2 * r2)
    reach = np.flatnonzero(rd >= rd_max)
    if reach.size == 0:
        return False
    slope = 1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2
    return bool(np.all(slope[:reach[0] + 1] > 0.0))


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
        terms = {v: k for k, v in DISTORTION_TERMS.items()}[self.order]
        return {"terms": terms, "focal_px": round(self.focal_px, 4), "sigma_focal_px": round(self.sigma_focal_px, 4),
                "k1": round(self.k1, 6), "sigma_k1": round(self.sigma_k1, 6), "k2": round(self.k2, 6),
                "sigma_k2": round(self.sigma_k2, 6), "matches": int(self.centroid.size),
                "rms_start_px": round(self.rms_start_px, 4), "rms_px": round(self.rms_px, 4)}


def _pinhole(xyz, R):
    cam = xyz @ R.T
    with np.errstate(divide="ignore", invalid="ignore"):
        return cam[:, 0] / cam[:, 2], cam[:, 1] / cam[:, 2], cam[:, 2] > 0


def _rms(x, y, u, v, f, k1, k2):
    ud, vd = distort(u, v, k1, k2)
    return float(math.sqrt(np.mean((f * ud - x) ** 2 + (f * vd - y) ** 2)))


def _match(x, y, pu, pv, f, k1, k2, radius):
    """One-to-one nearest matches (centroid, star) within ``radius`` pixels of the model's images."""
    ud, vd = distort(pu, pv, k1, k2)
    d2 = (x[:, None] - f * ud[None, :]) ** 2 + (y[:, None] - f * vd[None, :]) ** 2
    mc, ms = one_to_one(d2, radius)
    if mc.size:  # a match past 4 median residuals is a neighbour taken for the star (the matcher's gate)
        r = np.sqrt(d2[mc, ms])
        keep = r <= max(GATE_FLOOR_PX, GATE * float(np.median(r)))
        mc, ms = mc[keep], ms[keep]
    return mc, ms


def refine(x, y, xyz, R, focal_px, centroid, star, camera, terms="k1", match_radius_px=3.0):
    """Fit the focal length, ``terms`` of distortion and the attitude of a solved frame.

    ``x, y``: every centroid (pixels); ``xyz``: the catalog's unit vectors; ``R``, ``focal_px``: the
    matcher's solution; ``centroid``, ``star``: its matches (indices into x and xyz); ``camera``: the
    :class:`~starsieve.identify.camera.Camera` (its detector bounds the stars projected). A fit of an order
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
    u0, v0, _ = _pinhole(xyz[star], R)
    rms_start = _rms(x[centroid], y[centroid], u0, v0, f, 0.0, 0.0)
    mc, ms = np.asarray(centroid, np.int64), np.asarray(star, np.int64)
    cov = np.zeros((3, 3))
    for _ in range(ROUNDS):
        k = order
        while k > 0 and mc.size < MIN_MATCHES[k]:
            k -= 1
        u, v, _ = _pinhole(xyz[ms], R)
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
        ud, vd = undistort(x / f, y / f, k1, k2)
        d = np.stack([ud, vd, np.ones_like(ud)], 1)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        R = wahba_svd(d[mc], xyz[ms])
        pu, pv, front = _pinhole(xyz[near], R)
        ok = front & (np.abs(f * pu) <= camera.width_px / 2.0 + 2.0) & (np.abs(f * pv) <= camera.height_px / 2.0 + 2.0)
        cand = near[ok]
        c2, s2 = _match(x, y, pu[ok], pv[ok], f, k1, k2, match_radius_px)
        if c2.size >= mc.size:  # a refit that loses matches is not taken
            mc, ms = c2, cand[s2]
    u, v, _ = _pinhole(xyz[star], R)
    rms = _rms(x[centroid], y[centroid], u, v, f, k1, k2)
    sf = math.sqrt(max(cov[0, 0], 0.0))
    # k1 = p1 / f: its variance from p1's (f's share is negligible: relative 1e-4 against k1's 1e-1)
    s1 = math.sqrt(max(cov[1, 1], 0.0)) / f
    s2 = math.sqrt(max(cov[2, 2], 0.0)) / f
    return Refined(R, f, k1, k2, sf, s1, s2, mc, ms, rms_start, rms, k)
