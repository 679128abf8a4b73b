#!/usr/bin/env python3
"""The built-in lost-in-space matcher (its Python reference and the C core's ss_identify_lis) against
tetra3rs (and cedar-solve, where installed) on the same simulated frames, in the same run: availability,
false identifications, time per frame, database size.

    python benchmarks/bench_identify.py [--frames 10000] [--cedar-frames 1000] [--seed 0]

Frames come from the embedded catalog (the full source, never the navigation
catalog) at the default noise: 15x15 deg on 1024 x 1024 px, detection limit
V 6.0, 0.3 px centroid noise, 2 false stars a frame. Catalogs: the paper's
(mc, V <= 5.6) and the solver's own (every star to the detection limit).
Times are wall time of each solver's own call, single thread (tetra3rs's
solve_from_centroids, the C core's ss_identify_lis, the Python matcher's
whole solve); the ratio rows compare the medians. The C engine's database is
the version-2 image (catalog and pair section). cedar-solve is installed with ``pip install --no-deps cedar-solve``
(its wheel pins Pillow<9, which Python 3.11 has no wheel for).
"""

from __future__ import annotations

import argparse
import importlib.util

import starsieve
from starsieve.camera import Camera
from starsieve.identify.score import score
from starsieve.identify.simulate import Detection, simulate_frames
from starsieve.identify.solvers import Solver
from starsieve.screening.steps import magnitude_limit


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10_000)
    ap.add_argument("--cedar-frames", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--samples", type=int, default=100_000, help="boresights of the paper's catalog")
    ap.add_argument("--solvers", default="builtin,builtin-c,tetra3rs,cedar", help="solvers, where installed")
    args = ap.parse_args()

    sky = starsieve.propagate(starsieve.read_embedded(), 2000.0)
    sensor = starsieve.Sensor()
    cam, det = Camera(), Detection()
    catalogs = {"paper (mc, V <= 5.6)": starsieve.screen(sky, sensor, samples=args.samples, seed=0).catalog,
                f"solver's own (V <= {cam.detection_limit_mag:g})": magnitude_limit(sky, cam.detection_limit_mag).catalog}
    frames = simulate_frames(sky, cam, det, args.frames, seed=args.seed)
    wanted = args.solvers.split(",")
    solvers = ["builtin"] + [s for s, m in (("builtin-c", None), ("tetra3rs", "tetra3rs"), ("cedar", "tetra3"))
                             if s in wanted and (m is None or importlib.util.find_spec(m))]
    print(f"{args.frames} frames, {frames.offsets[-1] / len(frames):.1f} centroids a frame; "
          f"solvers: {', '.join(solvers)}")
    print(f"{'catalog':<26} {'solver':<9} {'frames':>6} {'stars':>5} {'available':>9} {'false':>5} "
          f"{'median ms':>9} {'p95 ms':>7} {'mean ms':>8} {'database':>10}")
    for label, cat in catalogs.items():
        medians = {}
        for name in solvers:
            fr = frames if name != "cedar" else simulate_frames(sky, cam, det, args.cedar_frames, seed=args.seed)
            s = Solver(cat, cam, "builtin", engine="c") if name == "builtin-c" else Solver(cat, cam, name)
            sc = score(fr, s.solve_frames(fr), cat.id)
            t = sc["ms_per_frame"]
            medians[name] = t["median"]
            print(f"{label:<26} {name:<9} {len(fr):>6} {len(cat):>5} {100 * sc['availability']:>8.2f}% "
                  f"{sc['false']:>5} {t['median']:>9.3f} {t['p95']:>7.3f} {t['mean']:>8.3f} "
                  f"{s.database_bytes / 1024:>8.0f} KiB", flush=True)
        for name in solvers[1:]:
            print(f"{'':<26} median time builtin / {name}: {medians['builtin'] / medians[name]:.2f}x")
        if "builtin-c" in medians and "tetra3rs" in medians:
            print(f"{'':<26} median time builtin-c / tetra3rs: {medians['builtin-c'] / medians['tetra3rs']:.2f}x")


if __name__ == "__main__":
    main()
