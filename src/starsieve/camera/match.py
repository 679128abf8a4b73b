"""Centroids matched to projected stars: the one gated one-to-one match, and the one RMS.

:func:`match` is what the matcher's verification, the per-frame refit, calibrate and the truth of images
share: every (centroid, star) within ``radius`` taken closest pair first, each centroid and each star once
(the order ss_lis.c's match takes: ties by centroid, then star); then the gate: a match further than
``GATE`` median residuals (never less than ``GATE_FLOOR_PX``) is a neighbour taken for the star and is
dropped, and, with ``ambiguous``, so is a star another centroid lies within ``GATE`` median residuals of (a
pair the noise cannot tell apart).

:func:`rms_px` is the RMS residual *per axis* everywhere (calibrate, solve, the fit's records): sqrt(mean
(dx^2 + dy^2) / 2), the estimate of the centroid noise sigma.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core

__all__ = ["one_to_one", "match", "rms_px", "GATE", "GATE_FLOOR_PX"]

GATE = _core.MATCH_GATE  # a match's residual over the median's past which it is dropped (SS_MATCH_GATE)
GATE_FLOOR_PX = _core.MATCH_FLOOR_PX  # ... never below this, pixels (SS_MATCH_FLOOR_PX)


def one_to_one(d2, radius):
    """One-to-one nearest matches (row, column) of a squared-distance matrix within ``radius``: the closest
    pair first (ties by row, then column), each row and column used once."""
    ci, si = np.nonzero(d2 <= radius * radius)
    o = np.argsort(d2[ci, si], kind="stable")  # nonzero is row-major: ties stay in (row, column) order
    used_c, used_s, mc, ms = set(), set(), [], []
    for c, s in zip(ci[o].tolist(), si[o].tolist()):
        if c not in used_c and s not in used_s:
            used_c.add(c)
            used_s.add(s)
            mc.append(c)
            ms.append(s)
    return np.array(mc, np.int64), np.array(ms, np.int64)


def match(x, y, px, py, radius, ambiguous=False):
    """(centroid, star, residual) of the gated one-to-one match (module doc) of centroids (x, y) to stars
    projected at (px, py), pixels."""
    x, y, px, py = (np.asarray(a, float) for a in (x, y, px, py))
    if x.size == 0 or px.size == 0:
        z = np.zeros(0, np.int64)
        return z, z, np.zeros(0)
    d2 = (x[:, None] - px[None, :]) ** 2 + (y[:, None] - py[None, :]) ** 2
    mc, ms = one_to_one(d2, radius)
    if mc.size == 0:
        return mc, ms, np.zeros(0)
    resid = np.sqrt(d2[mc, ms])
    spread = GATE * float(np.median(resid))
    keep = resid <= max(GATE_FLOOR_PX, spread)
    if ambiguous:
        near = d2[:, ms].T <= spread * spread  # star s against every centroid
        near[np.arange(mc.size), mc] = False
        keep &= ~near.any(axis=1)
    return mc[keep], ms[keep], resid[keep]


def rms_px(dx, dy=None):
    """The RMS residual per axis: sqrt(mean(dx^2 + dy^2) / 2); ``dy`` None: ``dx`` holds radial residuals."""
    dx = np.asarray(dx, float)
    if dx.size == 0:
        return 0.0
    r2 = dx * dx if dy is None else dx * dx + np.asarray(dy, float) ** 2
    return math.sqrt(float(np.mean(r2)) / 2.0)
