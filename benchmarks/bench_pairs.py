#!/usr/bin/env python3
"""Pairs of stars closer than a radius (the size of a k-vector pair database): starsieve's
``MeshIndex.pair_count`` against what a user would do instead, in the same run.

    python benchmarks/bench_pairs.py [--sizes 1e4,1e5] [--radii 5,21.2132] [--kd-max 1e5] [--no-bigsky]

Rivals: scipy cKDTree's dual-tree ``count_neighbors`` (the library a user would pick), and
every star's cone counted with ``count_batch`` in the catalog's order, summed (what starsieve's
pair database did before). Uniform random skies and, when present, the Big Sky file
(../shared/data). Prints seconds, ratios and whether every method found the same pairs.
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

sys.path.insert(0, str(Path(__file__).resolve().parent))
from skies import sizes_and_radii, uniform  # noqa: E402
from timing import best_over  # noqa: E402


def seconds(fn):
    """(seconds, result) of ``fn``: one run, or the best of repeats over 0.5 s when one is quicker."""
    t = time.perf_counter()
    out = fn()
    dt = time.perf_counter() - t
    return (dt, out) if dt >= 0.5 else best_over(fn, 0.5)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="10000,100000")
    ap.add_argument("--radii", default="5,21.2132", help="degrees; 21.2132 is the 15x15 deg field's diagonal")
    ap.add_argument("--kd-max", type=float, default=1e5, help="largest catalog given to cKDTree (it is slow)")
    ap.add_argument("--no-bigsky", action="store_true", help="skip the Big Sky file even if present")
    args = ap.parse_args(argv)
    sizes, radii = sizes_and_radii(ap, args.sizes, args.radii, 2, 90.0)
    rng = np.random.default_rng(0)
    skies = []
    for n in sizes:
        skies.append((f"uniform {n}", *uniform(n, rng)))
    bigsky = Path(__file__).resolve().parents[2] / "shared" / "data" / "bigsky.0.4.0.stars.mag11.parquet"
    if bigsky.exists() and not args.no_bigsky:
        from starsieve.io.readers import read_parquet
        cat = read_parquet(bigsky)
        skies.append((f"bigsky {len(cat)}", np.asarray(cat.ra_deg), np.asarray(cat.dec_deg)))
    print("seconds for all pairs, single thread; pairs checked equal between methods")
    print(f"{'catalog':<16}{'r':>8}{'pairs':>14}{'pair_count':>12}{'cones':>10}{'kd':>10}"
          f"{'cones/pc':>10}{'kd/pc':>8}")
    ok = True
    for name, ra, dec in skies:
        for r in radii:
            ix = MeshIndex(ra, dec, radius_deg=r)
            t_pc, pairs = seconds(lambda: ix.pair_count(r))
            t_cones, counts = seconds(lambda: ix.count_batch(ra, dec, r))
            same = (int(counts.sum()) - ra.size) // 2 == pairs
            kd_txt = ratio_txt = "-"
            if ra.size <= args.kd_max:
                tree = cKDTree(radec_to_unit(ra, dec))
                t_kd, kd = seconds(lambda: tree.count_neighbors(tree, chord_for_angle(r)))
                same &= (int(kd) - ra.size) // 2 == pairs
                kd_txt, ratio_txt = f"{t_kd:.3f}", f"{t_kd / t_pc:.1f}x"
            ok &= same
            print(f"{name:<16}{r:>8.2f}{pairs:>14}{t_pc:>12.3f}{t_cones:>10.3f}{kd_txt:>10}"
                  f"{t_cones / t_pc:>9.1f}x{ratio_txt:>8}{'' if same else '  PAIRS DIFFER'}")
            sys.stdout.flush()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
