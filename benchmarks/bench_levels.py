#!/usr/bin/env python3
"""The mesh index at every level around its automatic one (starsieve.sky.mesh.auto_level): counts and
lists per query, single thread, on uniform skies, so the level rule can be checked against the
fastest level.

    python benchmarks/bench_levels.py [--sizes 5e3,2e4,5e4,1e5,3e5,1e6] [--radii 2.5,5.66,10.55,21]

Each row: stars, radius, the automatic level, the fastest level for counts and for lists, then
microseconds per count / per list at each level (lists into a reused buffer, unsorted). 2e4
queries (2e3 from 3e5 stars on), best of repeated batches.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from starsieve.sky.mesh import MAX_LEVEL, MeshIndex, auto_level
from skies import sizes_and_radii, uniform
from timing import best_over


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="5e3,2e4,5e4,1e5,3e5,1e6")
    ap.add_argument("--radii", default="2.5,5.66,10.55,21")
    args = ap.parse_args(argv)
    sizes, radii = sizes_and_radii(ap, args.sizes, args.radii, 1, 45.0)
    rng = np.random.default_rng(0)
    print("us per count / per list at each level; auto: starsieve's choice")
    for n in sizes:
        ra, dec = uniform(n, rng)
        nq = 2000 if n >= 300_000 else 20_000
        qra, qdec = uniform(nq, rng)
        for r in radii:
            auto = auto_level(n, r)
            rows = []
            for level in range(max(2, auto - 3), min(MAX_LEVEL, auto + 2) + 1):
                ix = MeshIndex(ra, dec, level=level)
                buf = np.empty(1024 + nq * ix._expected_hits(r) * 3 // 2, np.int64)
                t_count = best_over(lambda: ix.count_batch(qra, qdec, r), 0.4)[0] / nq * 1e6
                t_list = best_over(lambda: ix.cone_batch(qra, qdec, r, sort=False, out=buf), 0.4)[0] / nq * 1e6
                rows.append((level, t_count, t_list))
            fast_count = min(rows, key=lambda x: x[1])[0]
            fast_list = min(rows, key=lambda x: x[2])[0]
            cells = " ".join(f"L{lv} {c:.2f}/{li:.2f}" for lv, c, li in rows)
            print(f"{n:>8} stars {r:>6.2f} deg  auto L{auto}  fastest count L{fast_count} list L{fast_list} | {cells}",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
