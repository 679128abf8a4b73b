"""The uncertainty of a solved attitude: what ss_attitude_covariance (ss_uncertainty.c) computes, in numpy.

The attitude is perturbed by a small rotation ``e`` about the camera's axes, ``R = (I + [e]x) R_true`` to first
order (:func:`error_rotation` measures it between two attitudes); the pixel least squares of ``e`` beside the lens
terms the frame fitted (focal length, k1, k2: they share its uncertainty) gives ``(J^T J)^-1``, and the noise is the
residuals' own, ``SSR / (2m - p)`` over m matched stars and p parameters. ``e_x`` and ``e_y`` turn the boresight
across the field (about the detector's x and y axes), ``e_z`` is the roll about it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["attitude_covariance", "uncertainty_record", "axis_sigma_deg", "error_rotation", "ARCSEC_PER_RAD"]

ARCSEC_PER_RAD = 180.0 / math.pi * 3600.0


def attitude_covariance(lens, R, xyz, x_px, y_px, terms=-1, noise_px=None):
    """(covariance 3 x 3 in rad^2, noise_px per axis), or (None, 0.0) where the matches fix no attitude.

    ``lens``: the solution's pinhole :class:`~starsieve.camera.Camera` (its focal length, k1, k2); ``R``: ICRS to
    camera; ``xyz``: the matched stars' ICRS unit vectors (m, 3); ``x_px``, ``y_px``: their centroids' pinhole
    pixels; ``terms``: the lens terms fitted with the attitude (-1 none, 0 the focal length, 1 and k1, 2 and k2);
    ``noise_px``: the centroids' noise when it is known (the Cramer-Rao bound of stars at their true places),
    else (None) the residuals'.
    """
    xyz = np.asarray(xyz, float).reshape(-1, 3)
    m, p = len(xyz), 3 + (terms + 1 if terms >= 0 else 0)
    if 2 * m - p < 1:
        return None, 0.0
    d = xyz @ np.asarray(R, float).T
    px, py, _ = lens.project(d)
    dx, dy, front = lens.pixel_partials(d)
    if not front.all():
        return None, 0.0
    J = np.concatenate([dx[:, :p], dy[:, :p]])
    r = np.concatenate([np.asarray(x_px, float) - px, np.asarray(y_px, float) - py])
    var = float(r @ r) / (2 * m - p) if noise_px is None else float(noise_px) ** 2
    try:
        L = np.linalg.cholesky(J.T @ J)
    except np.linalg.LinAlgError:
        return None, 0.0
    inv = np.linalg.solve(L.T, np.linalg.solve(L, np.eye(p)[:, :3]))[:3]
    cov = var * 0.5 * (inv + inv.T)
    return cov, math.sqrt(var)


def uncertainty_record(cov, noise_px):
    """The JSON record of a covariance (rad^2): 1-sigma across the boresight about the detector's x and y axes,
    their quadrature sum, the roll (arcsec), the matrix (arcsec^2) and the inferred noise; None without one."""
    if cov is None:
        return None
    c = np.asarray(cov, float) * ARCSEC_PER_RAD ** 2
    sx, sy, sr = (math.sqrt(max(c[k, k], 0.0)) for k in range(3))
    return {"cross_x_arcsec": round(sx, 4), "cross_y_arcsec": round(sy, 4),
            "cross_arcsec": round(math.hypot(sx, sy), 4), "roll_arcsec": round(sr, 4),
            "covariance_arcsec2": [[float(f"{v:.6g}") for v in row] for row in c],
            "noise_px": round(float(noise_px), 5)}


def axis_sigma_deg(cov):
    """The principal axis's 1-sigma error on the sky per axis, deg: the mean of the two cross-boresight
    variances (the error is near isotropic across the boresight), what a FITS header's CRDER cards hold."""
    c = np.asarray(cov, float)
    return math.degrees(math.sqrt(max(0.5 * (c[0, 0] + c[1, 1]), 0.0)))


def error_rotation(R_est, R_true):
    """The small rotation e (rad, camera axes) with R_est = (I + [e]x) R_true: the vee of R_est R_true^T's
    antisymmetric part, exact to first order (the error that :func:`attitude_covariance` bounds)."""
    A = np.asarray(R_est, float) @ np.asarray(R_true, float).T
    return 0.5 * np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]])
