"""The truth of simulated images, laid over the stars found in them: each found star takes the id of the
true star it is (the brightest within ``match_px``), so the frames score as simulated centroids do
(:func:`~starsieve.identify.score.score`), and the centroid error against the truth is measured."""

from __future__ import annotations

import numpy as np

from ..identify.simulate import Detection, Frames

__all__ = ["frames_with_truth", "centroid_errors"]


def _brightest_near(fx, fy, tx, ty, tv, match_px):
    """Per found star: the index of the brightest true star within match_px (-1: none): a found star on a
    bright star is that star, whatever faint one lies nearer."""
    if fx.size == 0 or tx.size == 0:
        return np.full(fx.size, -1)
    d2 = (fx[:, None] - tx[None, :]) ** 2 + (fy[:, None] - ty[None, :]) ** 2
    v = np.where(d2 <= match_px * match_px, tv[None, :], np.inf)
    k = np.argmin(v, axis=1)
    return np.where(np.isfinite(v[np.arange(fx.size), k]), k, -1)


def _nearest(fx, fy, tx, ty, match_px):
    """Per found star: the index of the nearest true star within match_px (-1: none), and the distance."""
    if fx.size == 0 or tx.size == 0:
        return np.full(fx.size, -1), np.full(fx.size, np.inf)
    d2 = (fx[:, None] - tx[None, :]) ** 2 + (fy[:, None] - ty[None, :]) ** 2
    k = np.argmin(d2, axis=1)
    d = np.sqrt(d2[np.arange(fx.size), k])
    return np.where(d <= match_px, k, -1), d


def frames_with_truth(found, truths, camera, match_px=1.5, blend_px=3.0):
    """:class:`~starsieve.identify.simulate.Frames` of the stars ``found`` in images (one
    :class:`~starsieve.images.stars.FoundStars` each) whose truth is ``truths`` (one
    :class:`~starsieve.images.render.RenderedFrame` each, or anything with ra_deg, dec_deg, roll_deg, ids, x,
    y, vmag): a found star is the brightest true star within ``match_px`` of it (0: none, a false star), and
    any true star within ``blend_px`` (3 px: stars closer than three PSF sigmas make one blob) is a member
    of its blend."""
    xs, ys, ms, tid, blends, counts = [], [], [], [], {}, []
    row = 0
    for st, tr in zip(found, truths):
        tx, ty, ids = np.asarray(tr.x, float), np.asarray(tr.y, float), np.asarray(tr.ids, np.int64)
        k = _brightest_near(st.x, st.y, tx, ty, np.asarray(tr.vmag, float), match_px)
        xs.append(st.x)
        ys.append(st.y)
        ms.append(st.mag)
        tid.append(np.where(k >= 0, ids[np.maximum(k, 0)] if ids.size else 0, 0))
        for i in range(st.x.size):  # a blob of several stars, or a star cut by the edge (its centroid pulled in)
            near = np.flatnonzero((tx - st.x[i]) ** 2 + (ty - st.y[i]) ** 2 <= blend_px * blend_px)
            if near.size > 1 or (near.size == 1 and k[i] < 0):
                blends[row + i] = [int(v) for v in ids[near]]
        row += st.x.size
        counts.append(st.x.size)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    cat = (lambda parts, dt: np.concatenate(parts).astype(dt) if parts else np.zeros(0, dt))
    return Frames(offsets, cat(xs, float), cat(ys, float), cat(ms, float), cat(tid, np.int64),
                  np.array([t.ra_deg for t in truths], float), np.array([t.dec_deg for t in truths], float),
                  np.array([t.roll_deg for t in truths], float), camera, Detection(), {"images": len(truths)}, blends)


def centroid_errors(found, truths, match_px=1.5, brighter_than=None):
    """(dx, dy) of every found star matched to a true one (within ``match_px``; only true stars of V below
    ``brighter_than`` if given), found minus true, pixels."""
    dx, dy = [], []
    for st, tr in zip(found, truths):
        tx, ty, v = np.asarray(tr.x, float), np.asarray(tr.y, float), np.asarray(tr.vmag, float)
        keep = np.ones(tx.size, bool) if brighter_than is None else v < brighter_than
        k, _ = _nearest(st.x, st.y, tx[keep], ty[keep], match_px)
        hit = k >= 0
        dx.append(st.x[hit] - tx[keep][k[hit]])
        dy.append(st.y[hit] - ty[keep][k[hit]])
    return (np.concatenate(dx) if dx else np.zeros(0)), (np.concatenate(dy) if dy else np.zeros(0))
