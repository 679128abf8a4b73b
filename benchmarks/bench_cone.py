#!/usr/bin/env python3
"""Cap queries: starsieve's MeshIndex against scipy cKDTree.query_ball_point and
healpy query_disc + per-pixel buckets + an exact filter, in the same run.

    python benchmarks/bench_cone.py [--queries 20000]

Catalogs: uniform random skies of 5k, 1e5 and 1e6 stars and, when present,
the Big Sky file (../shared/data). Radii 5.66 and 10.55 deg. Prints
queries per second, ratios, candidates examined per hit, and checks that
every method returns the same number of stars.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from starsieve.sky.geometry import chord_for_angle, radec_to_unit
from starsieve.sky.mesh import MeshIndex


def uniform(n, rng):
    return rng.random(n) * 360.0, np.degrees(np.arcsin(rng.random(n) * 2 - 1))


def timed(fn, min_time=0.5):
    """Best time of repeated calls over at least ``min_time`` s (the machine is shared and noisy)."""
    best, total, out = float("inf"), 0.0, None
    while total < min_time:
        t = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t
        best, total = min(best, dt), total + dt
    return best, out


class HealpyBuckets:
    """healpy query_disc (inclusive) over per-pixel star buckets, then an exact distance filter."""

    def __init__(self, ra, dec, nside):
        import healpy as hp
        self.hp, self.nside = hp, nside
        self.xyz = radec_to_unit(ra, dec)
        pix = hp.ang2pix(nside, ra, dec, lonlat=True, nest=True)
        self.order = np.argsort(pix, kind="stable")
        self.start = np.searchsorted(pix[self.order], np.arange(hp.nside2npix(nside) + 1))

    def counts(self, cra, cdec, r):
        hp, out = self.hp, np.empty(cra.size, np.int64)
        cxyz = radec_to_unit(cra, cdec)
        cos_r = np.cos(np.radians(r))
        for k in range(cra.size):
            pixels = hp.query_disc(self.nside, cxyz[k], np.radians(r), inclusive=True, nest=True)
            idx = np.concatenate([self.order[self.start[p]:self.start[p + 1]] for p in pixels])
            out[k] = np.count_nonzero(self.xyz[idx] @ cxyz[k] >= cos_r)
        return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=20000)
    ap.add_argument("--sizes", default="5000,100000,1000000")
    ap.add_argument("--no-bigsky", action="store_true", help="skip the Big Sky file even if present")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    skies = [(f"uniform {int(float(s))}", *uniform(int(float(s)), rng)) for s in args.sizes.split(",")]
    bigsky = Path(__file__).resolve().parents[2] / "shared" / "data" / "bigsky.0.4.0.stars.mag11.parquet"
    if bigsky.exists() and not args.no_bigsky:
        from starsieve.io.readers import read_parquet
        cat = read_parquet(bigsky)
        skies.append((f"bigsky {len(cat)}", cat.ra_deg, cat.dec_deg))
    qra, qdec = uniform(args.queries, rng)
    print(f"{'catalog':<17}{'r deg':>6}{'level':>6}{'mesh q/s':>11}{'kdtree q/s':>11}{'ratio':>7}"
          f"{'healpy q/s':>11}{'ratio':>7}{'cand/hit':>9}")
    for name, ra, dec in skies:
        tree = cKDTree(radec_to_unit(ra, dec))
        # the same centres for every method: fewer for the big skies, where
        # cKDTree and the Python lists it returns are slow
        nq = min(args.queries, 2000 if ra.size > 200_000 else args.queries)
        cq = radec_to_unit(qra[:nq], qdec[:nq])
        for r in (5.66, 10.55):
            ix = MeshIndex(ra, dec, radius_deg=r)
            buf = np.empty(1024 + nq * ix._expected_hits(r) * 3 // 2, np.int64)  # reused, as a caller would
            t_mesh, c_mesh = timed(lambda: ix.cone_batch(qra[:nq], qdec[:nq], r, sort=False, out=buf)[0])
            ix.count_batch(qra[:nq], qdec[:nq], r)
            cells, cand, hits = ix.last_stats
            t_kd, c_kd = timed(lambda: tree.query_ball_point(cq, chord_for_angle(r), return_length=False), 0.2)
            hb = HealpyBuckets(ra, dec, nside=64 if ra.size > 50_000 else 16)
            nh = min(nq, 1000)
            t_hp, c_hp = timed(lambda: hb.counts(qra[:nh], qdec[:nh], r), 0.2)
            same = np.array_equal(np.diff(c_mesh), [len(x) for x in c_kd]) and \
                np.array_equal(np.diff(c_mesh)[:nh], c_hp)
            mq, kq, hq = nq / t_mesh, nq / t_kd, nh / t_hp
            print(f"{name:<17}{r:>6.2f}{ix.level:>6}{mq:>11.0f}{kq:>11.0f}{mq / kq:>6.1f}x{hq:>11.0f}"
                  f"{mq / hq:>6.1f}x{cand / hits:>9.3f}{'' if same else '  COUNTS DIFFER'}", flush=True)
            if not same:
                return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
