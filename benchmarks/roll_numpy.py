"""The certificate's minimum over roll written in numpy: the rival the C sweep
(``ss_fewest_over_roll``, used by starsieve.sky.certificate) is timed against in
benchmarks/bench_waits.py, on the same boresights, with its answers compared.

The same steps, whole chunks at a time: each star's tangent-frame position, its
roll intervals in closed form, then one lexsort of every interval end of the
chunk by (boresight, roll, ends first) and a running sum.
"""

from __future__ import annotations

import math

import numpy as np

from starsieve.sky.fields import FieldIndex
from starsieve.sky.geometry import radec_to_unit

_CHUNK = 20_000


def _local(xyz, g):
    """Stars (k, 3) paired with centres (k, 3): (w, radial distance, position angle) in the tangent frame of g."""
    z = np.array([0.0, 0.0, 1.0])
    east = np.cross(z, g)
    norm = np.linalg.norm(east, axis=1)
    pole = norm < 1e-12
    east[pole] = [0.0, 1.0, 0.0]
    east /= np.where(pole, 1.0, norm)[:, None]
    north = np.cross(g, east)
    w = np.einsum("ij,ij->i", xyz, g)
    x = np.einsum("ij,ij->i", xyz, east)
    y = np.einsum("ij,ij->i", xyz, north)
    return w, np.hypot(x, y), np.arctan2(y, x)


def _roll_intervals(w, radial, phi, half_x, half_y, margin, square):
    """Each star's rolls inside the shrunk field as (owner-aligned) intervals.

    Returns (always, start, length, which): ``always`` marks stars inside at
    every roll; the others give intervals [start, start + length) of roll
    (mod pi, or mod pi / 2 for a ``square`` field) and ``which`` their index into the inputs.
    """
    sa, ca, sb, cb = math.sin(half_x), math.cos(half_x), math.sin(half_y), math.cos(half_y)
    with np.errstate(divide="ignore", invalid="ignore"):
        c_a = np.where(radial > 0, (w * sa - margin) / (radial * ca), np.inf)
        c_b = np.where(radial > 0, (w * sb - margin) / (radial * cb), np.inf)
    # the star is inside at roll psi iff theta = phi - psi has |cos theta| <= c_a and |sin theta| <= c_b
    inside_any = (w * sa > margin) & (w * sb > margin)
    ok_a, ok_b = c_a >= 1.0, c_b >= 1.0
    always = inside_any & ok_a & ok_b
    t1 = np.where(ok_a, 0.0, np.arccos(np.clip(c_a, -1.0, 1.0)))
    t2 = np.where(ok_b, np.pi / 2, np.arcsin(np.clip(c_b, -1.0, 1.0)))
    some = inside_any & ~always & (c_a >= 0.0) & (c_b >= 0.0) & (t1 < t2)
    starts, lengths, which = [], [], []
    idx = np.flatnonzero(some)
    a_full, b_full = ok_a[idx], ok_b[idx]
    lo, hi, ph = t1[idx], t2[idx], phi[idx]
    # theta in [lo, hi] and [pi - hi, pi - lo] (mod pi); the two touch when one bound is whole
    one_b = b_full & ~a_full  # |sin| always fine: theta in [lo, pi - lo]
    one_a = a_full & ~b_full  # |cos| always fine: theta in [pi - hi, pi + hi]
    two = ~(one_a | one_b)
    pieces = [(one_b, lo, np.pi - lo), (one_a, np.pi - hi, np.pi + hi), (two, lo, hi)]
    if not square:  # a square's second piece is its first turned by 90 deg, the same mod its period
        pieces.append((two, np.pi - hi, np.pi - lo))
    for mask, th_lo, th_hi in pieces:
        k = np.flatnonzero(mask)
        # psi = phi - theta: theta in [th_lo, th_hi] is psi in [phi - th_hi, phi - th_lo]
        starts.append(ph[k] - th_hi[k])
        lengths.append(th_hi[k] - th_lo[k])
        which.append(idx[k])
    period = np.pi / 2 if square else np.pi
    start = np.mod(np.concatenate(starts), period)
    return always, start, np.minimum(np.concatenate(lengths), period), np.concatenate(which)


def fewest_over_roll(catalog, sensor, ra_deg, dec_deg, margin_rad=0.0, index=None):
    """starsieve.sky.certificate.fewest_over_roll, in numpy: the same arguments and answers."""
    ra_deg, dec_deg = np.asarray(ra_deg, float), np.asarray(dec_deg, float)
    margin_rad = np.broadcast_to(np.asarray(margin_rad, float), ra_deg.shape)
    index = index or FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=sensor.circumscribed_radius_deg)
    xyz = catalog.unit_vectors()
    square = sensor.fov_x_deg == sensor.fov_y_deg
    period = np.pi / 2 if square else np.pi
    half_x, half_y = math.radians(sensor.fov_x_deg / 2), math.radians(sensor.fov_y_deg / 2)
    fewest = np.empty(ra_deg.size, np.int64)
    worst_roll = np.empty(ra_deg.size)
    for lo in range(0, ra_deg.size, _CHUNK):
        sl = slice(lo, lo + _CHUNK)
        n = ra_deg[sl].size
        offsets, stars = index.cone_batch(ra_deg[sl], dec_deg[sl], sensor.circumscribed_radius_deg)
        owner = np.repeat(np.arange(n), np.diff(offsets))
        g = radec_to_unit(ra_deg[sl], dec_deg[sl])
        w, radial, phi = _local(xyz[stars], g[owner])
        always, start, length, which = _roll_intervals(w, radial, phi, half_x, half_y, margin_rad[sl][owner], square)
        base = np.bincount(owner[always], minlength=n)
        grp = owner[which]
        end = start + length
        wrap = end > period
        # events: +1 at a start, -1 at an end. An interval past the period is also entered
        # turned back by one period, so each roll in [0, period) is covered once; the
        # pieces overhang both ends, so the cut makes no false dip
        ws, we, wg = start[wrap] - period, end[wrap] - period, grp[wrap]
        pos = np.concatenate([start, ws, end, we, np.zeros(n)])
        m = grp.size + wg.size
        delta = np.concatenate([np.ones(m, np.int64), -np.ones(m, np.int64), np.zeros(n, np.int64)])
        kind = np.concatenate([np.ones(m), np.zeros(m), np.zeros(n)])  # ends (and the probe at 0) first
        own = np.concatenate([grp, wg, grp, wg, np.arange(n)])
        order = np.lexsort((kind, pos, own))
        run = np.cumsum(delta[order])
        eligible = (kind[order] == 0) & (pos[order] >= 0.0) & (pos[order] < period)
        val = np.where(eligible, run, np.iinfo(np.int64).max)
        firsts = np.searchsorted(own[order], np.arange(n))
        mins = np.minimum.reduceat(val, firsts)
        # the roll where each minimum is reached: midway from the first event holding it to the next
        so, sp = own[order], pos[order]
        nxt = np.append(sp[1:], period)
        nxt = np.where(np.append(so[1:], -1) == so, np.minimum(nxt, period), period)
        hit = np.flatnonzero(eligible & (val == mins[so]))[::-1]
        at = np.zeros(n)
        at[so[hit]] = 0.5 * (sp[hit] + nxt[hit])
        fewest[sl] = base + mins
        # the sweep's psi turns u from east towards north; the camera's roll (docs/conventions.md) the other way
        worst_roll[sl] = np.degrees(np.where(at > 0.0, period - at, 0.0))
    return fewest, worst_roll
