"""The search that needs no scale: four-star patterns looked up by their shape (the reference of ss_lis.c's).

A frame's four-star combinations (its brightest ``pattern_stars`` centroids, then ``deep_pattern_stars``; the
combinations of the first four, then each with the fifth, and so on) are each turned into the keys their shape
can have over the pass's focal range: the six angles between the four, sorted, the five smaller over the
largest, at the range's two ends and middle, widened by the centroid noise (the rung's angle tolerance over the
largest angle, times one plus the ratio), each ratio's interval a run of bins (``PATTERN_BINS``); a
combination of more than ``MAX_KEYS`` keys is too vague to look up and is passed over. The table's patterns
of those keys (:class:`~starsieve.identify.patterns.PatternTable`) are candidates whatever the scale; one
whose own sorted ratios all lie in the intervals gives the focal length (three fixed-point steps on the sum of
its six angles over the measured ones, from the range's middle), which must lie in the range; then the one
correspondence of the 24 whose six angles all agree to twice the rung's tolerance with the triple product's
sign of the catalog's, and the pyramid matcher's verification at that focal length (fitted within
``VERIFY_TOLERANCE``).

False-match bound: the expected number of the table's patterns that would pass the ratio check by chance,
from the patterns the keys held (the local density) times the share of the keys' volume the intervals take,
times the candidates verified so far, times the binomial chance of the extra matches (as the pyramid's).
"""

from __future__ import annotations

import math
from itertools import permutations

from .patterns import EDGES, PATTERN_BINS

__all__ = ["MAX_CANDIDATES", "MAX_KEYS", "VERIFY_TOLERANCE", "combinations_in_order", "search_patterns"]

MAX_KEYS = 64  # SS_PAT_MAX_KEYS: the keys of one combination looked up at most
MAX_CANDIDATES = 64  # SS_PAT_MAX_CANDIDATES: the candidates of one combination kept at most
VERIFY_TOLERANCE = 0.01  # the focal length a candidate's verification fits, about its own
FOCAL_STEPS = 3  # fixed-point steps of a candidate's focal length
RANGE_SLACK = 0.002  # a candidate's focal length may lie this share outside the pass's range
PERMS = tuple(permutations(range(4)))  # lexicographic, as ss_lis.c's


def combinations_in_order(n):
    """Four of n centroids in the search's order: those of the first four, then every one with the fifth, ..."""
    for d in range(3, n):
        for a in range(0, d - 2):
            for b in range(a + 1, d - 1):
                for c in range(b + 1, d):
                    yield a, b, c, d


def _direction(x, y, f):
    vx, vy = x / f, y / f
    n = math.sqrt(vx * vx + vy * vy + 1.0)
    return (vx / n, vy / n, 1.0 / n)


def _angle(u, v):
    c = u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    return math.acos(min(1.0, max(-1.0, c)))


def _edges(d):
    return [_angle(d[a], d[b]) for a, b in EDGES]


def _triple(u, v, w):
    return u[0] * (v[1] * w[2] - v[2] * w[1]) + u[1] * (v[2] * w[0] - v[0] * w[2]) + u[2] * (v[0] * w[1] - v[1] * w[0])


def _sign(v):
    return 1 if v > 0.0 else (-1 if v < 0.0 else 0)


def _ratios(edges):
    s = sorted(edges)
    return [s[k] / s[5] for k in range(5)], s[5]


def _intervals(x, y, quad, f_lo, f_hi, tol_px):
    """The five sorted ratios' intervals of centroids ``quad`` over focal lengths f_lo .. f_hi, widened by the
    noise: ([lo], [hi]), or None for a degenerate shape."""
    f_mid = 0.5 * (f_lo + f_hi)
    lo, hi = [2.0] * 5, [-1.0] * 5
    largest = 0.0
    for f in (f_lo, f_mid, f_hi):
        r, a5 = _ratios(_edges([_direction(x[q], y[q], f) for q in quad]))
        if not a5 > 0.0:
            return None
        if f == f_mid:
            largest = a5
        for k in range(5):
            lo[k], hi[k] = min(lo[k], r[k]), max(hi[k], r[k])
    t = tol_px / f_mid / largest
    for k in range(5):
        lo[k], hi[k] = max(0.0, lo[k] - t * (1.0 + hi[k])), min(1.0, hi[k] + t * (1.0 + hi[k]))
    return lo, hi


def _bins(lo, hi):
    b_lo = [min(int(math.floor(v * PATTERN_BINS)), PATTERN_BINS - 1) for v in lo]
    b_hi = [min(int(math.floor(v * PATTERN_BINS)), PATTERN_BINS - 1) for v in hi]
    return b_lo, b_hi


def _keys(b_lo, b_hi):
    """Every key of the bins' box, ascending (the last ratio's bin the most significant: ss_lis.c's loops)."""
    out = [0]
    scale = 1
    for k in range(5):
        out = [key + b * scale for b in range(b_lo[k], b_hi[k] + 1) for key in out]
        scale *= PATTERN_BINS
    return sorted(out)


def search_patterns(m, table, x, y, ids, t0, rung, f_lo, f_hi, stars, max_combos, max_tried):
    """One pattern pass of matcher ``m`` (a PyramidMatcher) over the brightest ``stars`` centroids at focal lengths
    f_lo .. f_hi and the tolerances of ``rung``: a MatchResult (solved or not)."""
    n = min(len(x), stars)
    xyz = m.xyz
    combos = tried = 0
    best = None
    for quad in combinations_in_order(n):
        if combos >= max_combos or tried >= max_tried:
            break
        combos += 1
        iv = _intervals(x, y, quad, f_lo, f_hi, rung.tolerance_px)
        if iv is None:
            continue
        lo, hi = iv
        b_lo, b_hi = _bins(lo, hi)
        n_keys = 1
        for k in range(5):
            n_keys *= b_hi[k] - b_lo[k] + 1
        if n_keys > MAX_KEYS:
            continue
        read, candidates = 0, []
        for key in _keys(b_lo, b_hi):
            for slot in table.lookup(key):
                read += 1
                P = [int(m.pattern_rows[s]) for s in table.stars[slot]]
                r, _ = _ratios(_edges([xyz[s] for s in P]))
                if all(lo[k] <= r[k] <= hi[k] for k in range(5)) and len(candidates) < MAX_CANDIDATES:
                    candidates.append(P)
        if not candidates:
            continue
        vol = 1.0
        for k in range(5):
            vol *= (hi[k] - lo[k]) / ((b_hi[k] - b_lo[k] + 1) / PATTERN_BINS)
        chance = read * vol
        for P in candidates:
            if tried >= max_tried:
                break
            cat = [_angle(xyz[P[a]], xyz[P[b]]) for a, b in EDGES]
            f = 0.5 * (f_lo + f_hi)
            for _ in range(FOCAL_STEPS):
                f *= sum(_edges([_direction(x[q], y[q], f) for q in quad])) / sum(cat)
            if not f_lo * (1.0 - RANGE_SLACK) <= f <= f_hi * (1.0 + RANGE_SLACK):
                continue
            d4 = [_direction(x[q], y[q], f) for q in quad]
            meas = _edges(d4)
            eps = 2.0 * rung.tolerance_px / f
            hand = _sign(_triple(d4[0], d4[1], d4[2]))
            stars4 = None
            for p in PERMS:
                S = [P[p[a]] for a in range(4)]
                if all(abs(_angle(xyz[S[a]], xyz[S[b]]) - meas[e]) <= eps for e, (a, b) in enumerate(EDGES)) and \
                        _sign(_triple(xyz[S[0]], xyz[S[1]], xyz[S[2]])) == hand:
                    stars4 = S
                    break
            if stars4 is None:
                continue
            tried += 1
            d = m._at(f).directions(x, y)
            out = m._verify(d, x, y, quad, tuple(stars4), tried, chance, VERIFY_TOLERANCE, rung, f)
            if out is None:
                continue
            if best is None or out[3] < best[3]:
                best = out
            if out[3] <= m.max_false:
                return m._solved(out, ids, combos, t0, rung, tried)
    return m._unsolved(best, "pattern", ids, combos, t0, tried)
