#!/usr/bin/env python3
"""The eight real images of ../shared/data/real_images (ESA/Gustav Pettersson CC BY-SA 3.0 IGO), end to end.

    python benchmarks/bench_real_images.py [--catalog DIR]

A catalog for the camera (11.42 x 8.58 deg) from Hipparcos, at most 5,000 stars (the command is printed;
``--catalog`` takes one already built); each image read, its stars found (sep), solved with the field given
only as 11.4 deg known to 5% by the built-in matcher, C and Python engines; against tetra3rs with its own
bundled Gaia database from the same pixels (its extract_centroids, 50 brightest). Per image: stars found,
stars matched, the attitude difference from tetra3rs's, the fitted field, and the time of read + find +
solve against tetra3rs's tifffile + extract_centroids + solve_from_centroids, same run.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from starsieve.identify.attitude import rotation_angle_deg
from starsieve.camera import Camera
from starsieve.identify.solvers import Solver
from starsieve.images.read import image_files, read_image
from starsieve.images.stars import StarFinder
from starsieve.io.rundir import open_run

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
BUILD = ["--catalog", str(DATA / "hip_main.dat.gz"), "--fov", "11.42x8.58", "--mag-limit", "6.0", "--pool-mag",
         "7.0", "--method", "greedy-cover", "--method-option", "objective=detections", "--method-option",
         "min_stars=6", "--method-option", "detections=10", "--method-option", "detect_mag=7.5"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--catalog", default=None, help="a build directory for this camera (default: build one)")
    ap.add_argument("--repeat", type=int, default=5, help="timed runs of each image (best kept)")
    args = ap.parse_args()
    import tetra3rs
    import tifffile

    tmp = tempfile.TemporaryDirectory()
    out = args.catalog
    if out is None:
        out = str(Path(tmp.name) / "nav")
        subprocess.run([sys.executable, "-m", "starsieve", "build", *BUILD, "--out", out], check=True,
                       stdout=subprocess.DEVNULL)
    print("starsieve build " + " ".join(BUILD[2:]) + " --out DIR   (--catalog hipparcos)")
    cat = open_run(out, "build").catalog
    cam = Camera.of_field(11.4, width_px=1024, height_px=768)
    finder = StarFinder()
    solvers = {e: Solver(cat, cam, engine=e, focal_tolerance=(0.05,), distortion="k1") for e in ("c", "python")}
    db = tetra3rs.SolverDatabase.generate_from_gaia(max_fov_deg=12.0, min_fov_deg=10.5)
    print(f"catalog: {len(cat)} stars; tetra3rs's Gaia database: {db.num_stars} stars\n")
    print("| image | stars found | matched (C / Python) | from tetra3rs, arcsec (C / Python) | field, deg | "
          "tetra3rs field | ms: starsieve / tetra3rs |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    ours, theirs, focal = [], [], []
    for p in image_files([DATA / "real_images"]):
        best_a = best_b = float("inf")
        for _ in range(args.repeat):
            t = time.perf_counter()
            st = finder.find(read_image(p))
            rc = solvers["c"].solve(st.x, st.y, st.mag)
            best_a = min(best_a, time.perf_counter() - t)
            t = time.perf_counter()
            pix = tifffile.imread(p)
            ref = db.solve_from_centroids(tetra3rs.extract_centroids(pix, max_centroids=50).centroids,
                                          fov_estimate_deg=11.4, image_width=1024, image_height=768)
            best_b = min(best_b, time.perf_counter() - t)
        rp = solvers["python"].solve(st.x, st.y, st.mag)
        R_ref = np.asarray(ref.rotation_matrix_icrs_to_camera, float)
        cells = []
        for r in (rc, rp):
            cells.append(f"{3600 * rotation_angle_deg(r['R'], R_ref):.1f}" if r["solved"] else "unsolved")
        fov = 2 * math.degrees(math.atan(512 / rc["focal_px"])) if rc["solved"] else float("nan")
        focal.append(rc.get("focal_px", np.nan))
        ours.append(best_a)
        theirs.append(best_b)
        print(f"| {p.name.split('_', 1)[1].rsplit('_', 1)[0]} | {len(st)} | {rc['matches']} / {rp['matches']} | "
              f"{cells[0]} / {cells[1]} | {fov:.4f} | {ref.fov_deg:.4f} | {1e3 * best_a:.1f} / {1e3 * best_b:.1f} |")
    f = np.array(focal)
    print(f"\nfocal length: median {np.nanmedian(f):.1f} px, spread {100 * (np.nanmax(f) - np.nanmin(f)) / np.nanmedian(f):.3f}%;"
          f" median time per image {1e3 * np.median(ours):.1f} ms against tetra3rs's {1e3 * np.median(theirs):.1f} ms "
          f"(ratio {np.median(ours) / np.median(theirs):.2f})")


if __name__ == "__main__":
    main()
