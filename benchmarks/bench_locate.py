#!/usr/bin/env python3
"""Locate: starsieve Mesh.locate against healpy ang2pix, same directions, same run.

    python benchmarks/bench_locate.py [--n 1000000]

Compares levels and nsides of about the same number of cells (8 * 4**(L-1)
against 12 * nside**2).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from starsieve.sky.mesh import Mesh


def best(fn, repeat=5):
    t_best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        t_best = min(t_best, time.perf_counter() - t)
    return t_best


def main(argv=None):
    import healpy as hp

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    ra, dec = rng.random(args.n) * 360, np.degrees(np.arcsin(rng.random(args.n) * 2 - 1))
    print(f"{args.n} directions")
    print(f"{'level':>5}{'cells':>10}{'Mpts/s':>9}{'nside':>7}{'pixels':>10}{'healpy Mpts/s':>14}{'ratio':>7}")
    for level, nside in ((4, 4), (6, 16), (8, 64), (12, 1024)):
        m = Mesh(level)
        t_m = best(lambda: m.locate(ra, dec))
        t_h = best(lambda: hp.ang2pix(nside, ra, dec, lonlat=True, nest=True))
        print(f"{level:>5}{m.n_cells:>10}{args.n / t_m / 1e6:>9.1f}{nside:>7}{12 * nside**2:>10}"
              f"{args.n / t_h / 1e6:>14.1f}{t_h / t_m:>6.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
