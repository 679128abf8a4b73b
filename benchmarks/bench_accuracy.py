#!/usr/bin/env python3
"""Accuracy against the truth, the Cramer-Rao bound and each solution's own uncertainty.

    python benchmarks/bench_accuracy.py [--frames 300] [--seed 7]

Frames of a 15 x 15 deg, 1024 px pinhole camera detecting to V 6.0 (2 false stars a frame), simulated from the
whole embedded catalog at 0.3 and 1.0 px of centroid noise; the solvers are not told the noise. The catalog is the
paper's default build (V 5.6, its verification tier to the same depth). For each solved frame:
- the error of the attitude against the truth, a small rotation about the camera's axes
  (identify.uncertainty.error_rotation): across the boresight (x, y) and in roll;
- the Cramer-Rao bound of that frame: the attitude's covariance from every true star the camera detected in it,
  at its true place, with the simulated noise and the focal length known (attitude_covariance(noise_px=...));
- the solution's own covariance (starsieve's): the truth's Mahalanobis distance, chi-square with 3 degrees of
  freedom if the covariance is calibrated (99.73% of frames inside its 3-sigma region, d^2 <= 14.16).
Printed per noise: frames solved, RMS error across the boresight (per axis) and in roll, those over the RMS
bound, the worst frame's error over its own bound, the share inside 3 sigma; tetra3rs (its solve_from_centroids
on the same catalog and frames) beside it.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

import starsieve
from starsieve.camera import Camera
from starsieve.identify.simulate import Detection, simulate_frames
from starsieve.identify.solvers import Solver
from starsieve.identify.uncertainty import ARCSEC_PER_RAD, attitude_covariance, error_rotation

CHI2_3_997 = 14.156


def bounds(frames, sky, cam, noise):
    """Each frame's Cramer-Rao covariance (rad^2) of the attitude from its detected true stars."""
    row = {int(i): k for k, i in enumerate(sky.id.tolist())}
    xyz, R = sky.unit_vectors(), frames.attitudes()
    pin = cam.pinhole()
    out = []
    for k in range(len(frames)):
        sl = slice(int(frames.offsets[k]), int(frames.offsets[k + 1]))
        ids = frames.truth_id[sl]
        keep = np.flatnonzero(ids > 0)
        v = xyz[[row[int(i)] for i in ids[keep]]]
        x, y = cam.to_pinhole(frames.x[sl][keep], frames.y[sl][keep])
        out.append(attitude_covariance(pin, R[k], v, x, y, -1, noise_px=noise)[0])
    return out


def summarise(name, results, frames, crb, own_covariance):
    truth = frames.attitudes()
    err, bound, d2, worst = [], [], [], []
    for k, r in enumerate(results):
        if not r["solved"] or crb[k] is None:
            continue
        e = error_rotation(r["R"], truth[k])
        if np.degrees(np.linalg.norm(e)) > 1.0:  # a wrong solution: counted apart, not in the RMS
            continue
        err.append(e)
        bound.append(np.diag(crb[k]))
        worst.append(math.hypot(e[0], e[1]) / math.sqrt(crb[k][0, 0] + crb[k][1, 1]))
        if own_covariance:
            d2.append(float(e @ np.linalg.solve(r["covariance"], e)))
    err, bound = np.array(err), np.array(bound)
    rms = np.sqrt((err ** 2).mean(axis=0)) * ARCSEC_PER_RAD
    rms_bound = np.sqrt(bound.mean(axis=0)) * ARCSEC_PER_RAD
    cross, cross_b = math.sqrt((rms[0] ** 2 + rms[1] ** 2) / 2), math.sqrt((rms_bound[0] ** 2 + rms_bound[1] ** 2) / 2)
    wrong = sum(r["solved"] for r in results) - len(err)
    inside = f"{100 * np.mean(np.array(d2) <= CHI2_3_997):.1f}%" if d2 else "-"
    print(f"| {name} | {len(err)} (+{wrong} wrong) | {cross:.2f}\" | {cross / cross_b:.2f}x | {rms[2]:.1f}\" | "
          f"{rms[2] / rms_bound[2]:.2f}x | {max(worst):.1f}x | {inside} |")
    return cross, cross / cross_b


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--verify-mag", default=None, help="the build's tier depth (default: the build's own)")
    args = ap.parse_args(argv)
    import tempfile

    from starsieve.cli import main as cli
    from starsieve.io.rundir import open_run

    with tempfile.TemporaryDirectory() as tmp:
        tier = ["--verify-mag", args.verify_mag] if args.verify_mag else []
        if cli(["build", "--out", f"{tmp}/nav", *tier]) != 0:
            sys.exit("the default build failed")
        b = open_run(f"{tmp}/nav")
        source = starsieve.propagate(starsieve.read_embedded(), 2000.0)
        print(f"\n{args.frames} frames a noise, 15 x 15 deg, 1024 px, detected to V 6.0, seed {args.seed}\n")
        print("| noise, solver | solved | cross-boresight RMS | over the bound | roll RMS | over the bound | "
              "worst frame over its bound | truth inside 3 sigma |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|")
        for noise in (0.3, 1.0):
            cam = Camera.of_field(15.0, width_px=1024, height_px=1024, detection_limit_mag=6.0,
                                  centroid_noise_px=noise)
            frames = simulate_frames(source, cam, Detection(), args.frames, seed=args.seed)
            crb = bounds(frames, source, cam, noise)
            t = time.perf_counter()
            ours = Solver(b.catalog, cam, engine="c", verify=b.verify).solve_frames(frames)
            t_ours = time.perf_counter() - t
            summarise(f"{noise} px, starsieve", ours, frames, crb, True)
            if args.verify_mag:
                continue
            try:
                rival = Solver(b.catalog, cam, solver="tetra3rs")
            except starsieve.StarsieveError as exc:
                print(f"| {noise} px, tetra3rs | {exc} |")
                continue
            t = time.perf_counter()
            theirs = rival.solve_frames(frames)
            t_theirs = time.perf_counter() - t
            summarise(f"{noise} px, tetra3rs", theirs, frames, crb, False)
            print(f"| (time per frame) | starsieve {1e3 * t_ours / len(frames):.2f} ms, tetra3rs "
                  f"{1e3 * t_theirs / len(frames):.2f} ms ({t_ours / t_theirs:.2f}x) | | | | | | |")


if __name__ == "__main__":
    main()
