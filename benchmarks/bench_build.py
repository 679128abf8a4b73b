#!/usr/bin/env python3
"""Wall time of the seed-000 screening (steps 1-3 and the check) against a
plain scipy cKDTree implementation of the same steps, in the same run.

    python benchmarks/bench_build.py [--samples 1e4,1e5,1e6] [--catalog embedded]

Prints one row per sample count: both times and their ratio, and checks that
both give the same navigation catalog.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import starsieve  # noqa: E402
from kdtree_baseline import screen_kdtree  # noqa: E402
from timing import best_of  # noqa: E402
from starsieve.screening.pipeline import screen  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", default="1e4,1e5,1e6")
    ap.add_argument("--catalog", default="embedded")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    cat = starsieve.propagate(starsieve.load_catalog(args.catalog), 2000.0)
    sensor = starsieve.Sensor()
    print(f"catalog {args.catalog}: {len(cat)} stars; sensor 15x15 deg, V <= 5.6, 1 deg, N_B = 15")
    print(f"{'M':>9} {'starsieve s':>12} {'cKDTree s':>10} {'ratio':>7}  catalog")
    rows = []
    for m in (int(float(x)) for x in args.samples.split(",")):
        t_ss, res = best_of(lambda: screen(cat, sensor, samples=m, seed=0), args.repeat)
        t_kd, (steps, _) = best_of(lambda: screen_kdtree(cat, sensor, m, seed=0), 1 if m >= 10**6 else args.repeat)
        same = np.array_equal(np.sort(res.catalog.id), np.sort(steps[-1].id))
        rows.append((m, t_ss, t_kd))
        print(f"{m:>9} {t_ss:>12.3f} {t_kd:>10.3f} {t_kd / t_ss:>6.1f}x  {len(res.catalog)} stars, "
              f"{'identical' if same else 'DIFFERENT'}")
        if not same:
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
