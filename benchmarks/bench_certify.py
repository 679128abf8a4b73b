#!/usr/bin/env python3
"""Small catalogs with a proof: the certificate and the identification of each candidate, in one run.

    python benchmarks/bench_certify.py [--frames 10000] [--seed 0]

For the paper's catalog and the covers of issue "smallest catalog that
provably covers every attitude and identifies every frame", from the embedded
Hipparcos catalog (V <= 5.6, pool to the detection limit V 6.0 where asked):
stars, the greedy grid cover and its LP lower bound, the certified minimum
of the true 15x15 field over every attitude (``starsieve certify``), the
worst attitude the search of ``compare`` finds, and availability and false
identifications of the built-in matcher and tetra3rs on the same simulated
frames (default noise: 0.3 px, 2 false stars a frame, detection limit 6.0).
The ``starsieve build`` command of each row follows the table.
"""

from __future__ import annotations

import argparse
import importlib.util
import time

import starsieve
from starsieve.evaluation.visibility import worst_true_field
from starsieve.camera import Camera
from starsieve.identify.score import score
from starsieve.identify.simulate import Detection, simulate_frames
from starsieve.identify.solvers import Solver
from starsieve.screening.pipeline import screen
from starsieve.sky.certificate import certify

CANDIDATES = [  # (label, method, method options, pool_mag)
    ("paper (mc)", "mc", {}, None),
    ("greedy-cover, 4 in the field", "greedy-cover", {}, None),
    ("certified 4, pool 6.0", "greedy-cover", {"certified_min": 4}, 6.0),
    ("6 of 10 brightest detections, certified 4, pool 6.0", "greedy-cover",
     {"objective": "detections", "min_stars": 6, "detections": 10, "certified_min": 4}, 6.0),
    ("7 of 10 brightest detections, certified 4, pool 6.0", "greedy-cover",
     {"objective": "detections", "min_stars": 7, "detections": 10, "certified_min": 4}, 6.0),
]


def command(method, opts, pool):
    parts = ["starsieve build"]
    if method != "mc":
        parts.append(f"--method {method}")
    parts += [f"--method-option {k}={v}" for k, v in opts.items()]
    if pool is not None:
        parts.append(f"--pool-mag {pool:g}")
    return " ".join(parts + ["--out DIR"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--samples", type=int, default=100_000, help="boresights of mc and of the check")
    ap.add_argument("--only", default=None, help="comma-separated row numbers (from 1) to run")
    args = ap.parse_args()

    sky = starsieve.propagate(starsieve.read_embedded(), 2000.0)
    sensor = starsieve.Sensor()
    cam, det = Camera(), Detection()
    frames = simulate_frames(sky, cam, det, args.frames, seed=args.seed)
    solvers = ["builtin"] + (["tetra3rs"] if importlib.util.find_spec("tetra3rs") else [])
    rows = CANDIDATES if not args.only else [CANDIDATES[int(i) - 1] for i in args.only.split(",")]
    print(f"{args.frames} frames; solvers: {', '.join(solvers)}")
    print("| catalog | stars | grid cover / LP bound | certified min | search min | "
          + " | ".join(f"{s} available / false" for s in solvers) + " | build s |")
    print("|---|---:|---:|---:|---:|" + "---:|" * len(solvers) + "---:|")
    for label, method, opts, pool in rows:
        t = time.perf_counter()
        res = screen(sky, sensor, samples=args.samples, seed=args.seed, method=method, method_options=dict(opts),
                     pool_mag=pool)
        seconds = time.perf_counter() - t
        cat, rec = res.catalog, res.steps[-1].record
        cert = certify(cat, sensor)
        fewest, _ = worst_true_field(cat, sensor)
        cover = f"{rec['grid_cover']} / {rec['lp_lower_bound']:.0f}" if "lp_lower_bound" in rec else "-"
        cells = []
        for name in solvers:
            sc = score(frames, Solver(cat, cam, name).solve_frames(frames), cat.id)
            cells.append(f"{100 * sc['availability']:.2f}% / {sc['false']}")
        print(f"| {label} | {len(cat)} | {cover} | {cert['certified_min']} | {fewest} | " + " | ".join(cells)
              + f" | {seconds:.1f} |", flush=True)
    print()
    for label, method, opts, pool in rows:
        print(f"{label}: {command(method, opts, pool)}")


if __name__ == "__main__":
    main()
