#!/usr/bin/env python3
"""Tracking (ss_identify_track) from a prior attitude off by a known error, on the same frames as
lost-in-space: re-identified frames, false identifications, fallbacks to lost-in-space and time.

    python benchmarks/bench_track.py [--frames 10000] [--error-deg 1.0] [--seed 0]

Frames of the default sensor from the embedded catalog (the full source), the paper's navigation
catalog; each prior is the true attitude turned by --error-deg about a random axis, and the
tracker is told that error. Times are the C call's own (as bench_identify's).
"""

from __future__ import annotations

import argparse

import numpy as np

import starsieve
from starsieve.camera import Camera
from starsieve.identify.score import score
from starsieve.identify.simulate import Detection, simulate_frames
from starsieve.identify.solvers import Solver


def turned(R, rng, error_deg):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = np.radians(error_deg)
    return (np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K) @ R


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10_000)
    ap.add_argument("--error-deg", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    sky = starsieve.propagate(starsieve.read_embedded(), 2000.0)
    nav = starsieve.screen(sky, starsieve.Sensor(), samples=100_000).catalog
    cam = Camera()
    frames = simulate_frames(sky, cam, Detection(), args.frames, seed=args.seed)
    solver = Solver(nav, cam, "builtin", engine="c")
    truth = frames.attitudes()
    rng = np.random.default_rng(args.seed + 1)
    tracked, lost = [], []
    for k in range(args.frames):
        sl = slice(int(frames.offsets[k]), int(frames.offsets[k + 1]))
        prior = turned(truth[k], rng, args.error_deg)
        tracked.append(solver.track(frames.x[sl], frames.y[sl], frames.mag[sl], prior, args.error_deg))
        lost.append(solver.solve(frames.x[sl], frames.y[sl], frames.mag[sl]))
    print(f"{args.frames} frames, prior off by {args.error_deg:g} deg; paper's catalog ({len(nav)} stars)")
    print(f"{'':<16}{'available':>10}{'false':>6}{'median us':>10}{'p95 us':>8}{'mean us':>8}")
    for name, res in (("tracking", tracked), ("lost-in-space", lost)):
        sc = score(frames, res, nav.id)
        t = sc["ms_per_frame"]
        print(f"{name:<16}{100 * sc['availability']:>9.3f}%{sc['false']:>6}{1e3 * t['median']:>10.1f}"
              f"{1e3 * t['p95']:>8.1f}{1e3 * t['mean']:>8.1f}")
    print(f"tracking fell back to lost-in-space on {sum(r['lost_in_space'] for r in tracked)} frames")


if __name__ == "__main__":
    main()
