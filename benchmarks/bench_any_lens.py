#!/usr/bin/env python3
"""Any lens: one catalog for cameras of 10 to 21 deg, images solved with no field given, against tetra3rs.

    python benchmarks/bench_any_lens.py [--images 100] [--frames 1000]

1. WIDE: ``starsieve build --catalog hipparcos --fov 10x7.5 --fov-max 21 --pool-mag auto`` (the command is
   printed, its stars, its verification tier and its time too).
2. Images (``simulate --images``'s renderer, the sky all of Hipparcos) of pinhole cameras of 10, 14 and 20 deg
   across 1024 x 768 pixels, solved with no field given: starsieve's path of ``solve WIDE --images`` (one C call
   an image: find, the pattern search over 10 .. 21 deg, the focal length and k1 fitted) against tetra3rs
   (extract_centroids + solve_from_centroids, its database generated from the same stars for 10 .. 21 deg,
   fov_max_error_deg covering the range; and again with a database of the catalog and its tier, every star
   starsieve confirms against): availability (solved within 0.05 deg of the truth), false
   identifications, time per image (read + find + solve, median), and the ratio.
3. The engines: C and Python ids on --frames centroid frames of the 14 deg camera, the field given as 14 deg
   +- 5%, +- 20%, and not at all (the build's range).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import starsieve
from starsieve.catalog import Catalog
from starsieve.camera import Camera, fields_as_share, focal_range
from starsieve.identify.attitude import attitude_matrix, boresight_angle_deg
from starsieve.identify.frames import Detection
from starsieve.images.pixels import PixelSolver
from starsieve.identify.simulate import simulate_frames
from starsieve.identify.solvers import Solver
from starsieve.images.read import read_image
from starsieve.images.render import ImageModel, image_file_bytes, render_frames
from starsieve.images.stars import StarFinder
from starsieve.io.export.formats import gdr3_bytes
from starsieve.io.rundir import open_run

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
FOV_MIN, FOV_MAX = 10.0, 21.0
BUILD = ["build", "--catalog", str(DATA / "hip_main.dat.gz"), "--fov", "10x7.5", "--fov-max", str(FOV_MAX),
         "--pool-mag", "auto"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=int, default=100, help="images of each camera (default 100)")
    ap.add_argument("--frames", type=int, default=1000, help="centroid frames of the engines' check (default 1000)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    import tetra3rs

    tmp = tempfile.TemporaryDirectory()
    d = Path(tmp.name)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "starsieve", *BUILD, "--out", str(d / "wide")], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wide = open_run(d / "wide", "build")
    cat, tier = wide.catalog, wide.verify
    print(f"starsieve build --catalog hipparcos --fov 10x7.5 --fov-max 21 --pool-mag auto: {len(cat)} stars "
          f"(+ {len(tier)} to confirm, V <= {wide.report['verification']['mag_limit']:g}), "
          f"{time.perf_counter() - t:.1f} s\n")
    mid, share = fields_as_share(FOV_MIN, FOV_MAX)  # solve's _build_range
    f0, tol = focal_range(mid, share, 1024)
    search = Camera.of_field(mid, width_px=1024, height_px=768).replace(focal_px=f0)
    t = time.perf_counter()
    ps = PixelSolver(cat, search, StarFinder(), "k1", patterns=True, focal_tolerance=(tol,), verify=tier)
    print(f"starsieve database: {ps.database_bytes} bytes ({ps.patterns.patterns} patterns in 2^{ps.patterns.bits} "
          f"slots), made in {time.perf_counter() - t:.1f} s")
    dbs = {}
    for name, stars in (("tetra3rs", cat), ("tetra3rs + tier", Catalog.from_columns(
            **{k: np.concatenate([getattr(cat, k), getattr(tier, k)]) for k in ("id", "ra_deg", "dec_deg", "vmag")},
            epoch_yr=cat.epoch_yr))):
        with open(d / "cat.bin", "wb") as f:
            f.write(gdr3_bytes(stars))
        t = time.perf_counter()
        dbs[name] = tetra3rs.SolverDatabase.generate_from_gaia(
            catalog_path=str(d / "cat.bin"), max_fov_deg=FOV_MAX, min_fov_deg=FOV_MIN, epoch_proper_motion_year=None,
            star_max_magnitude=float(np.max(stars.sensor_mag)) + 0.01)
        dbs[name].save_to_file(str(d / "t3.bin"))
        print(f"{name} database ({len(stars)} stars): {(d / 't3.bin').stat().st_size} bytes, made in "
              f"{time.perf_counter() - t:.1f} s")
    print()
    sky = starsieve.propagate(starsieve.load_catalog(str(DATA / "hip_main.dat.gz")), 2000.0)

    print("| camera | solver | available | false | ms an image (median) |")
    print("|---|---|---:|---:|---:|")
    ratios = []
    for fov in (10.0, 14.0, 20.0):
        cam = Camera.of_field(fov, width_px=1024, height_px=768)
        folder = d / f"img{fov:g}"
        folder.mkdir()
        truth = []
        for k, fr in enumerate(render_frames(sky, cam, ImageModel(), args.images, seed=args.seed + int(fov))):
            (folder / f"f{k:04d}.tif").write_bytes(image_file_bytes(fr.pixels))
            truth.append(attitude_matrix(fr.ra_deg, fr.dec_deg, fr.roll_deg))
        rows = {"starsieve": [], **{name: [] for name in dbs}}
        for p, R_true in zip(sorted(folder.glob("*.tif")), truth):  # interleaved: the machine's load touches both
            t = time.perf_counter()
            r = ps.solve(read_image(p, checksum=False).pixels)
            dt = time.perf_counter() - t
            rows["starsieve"].append((r["solved"], r["solved"] and boresight_angle_deg(r["R"], R_true) < 0.05, dt))
            for name, db in dbs.items():
                t = time.perf_counter()
                pixels = read_image(p, checksum=False).pixels
                ref = db.solve_from_centroids(tetra3rs.extract_centroids(pixels, max_centroids=50).centroids,
                                              fov_estimate_deg=mid, fov_max_error_deg=0.5 * (FOV_MAX - FOV_MIN),
                                              image_width=1024, image_height=768)
                dt = time.perf_counter() - t
                ok = bool(ref) and boresight_angle_deg(np.asarray(ref.rotation_matrix_icrs_to_camera, float),
                                                       R_true) < 0.05
                rows[name].append((bool(ref), ok, dt))
        med = {}
        for name, res in rows.items():
            solved, good = sum(s for s, _, _ in res), sum(o for _, o, _ in res)
            med[name] = float(np.median([t for _, _, t in res]))
            print(f"| {fov:g} deg | {name} | {100 * good / len(res):.1f}% | {solved - good} | {1e3 * med[name]:.2f} |")
        ratios.append(med["starsieve"] / med["tetra3rs"])
    print("\ntime per image, starsieve over tetra3rs: " + ", ".join(f"{fov:g} deg {r:.2f}" for fov, r in
                                                                   zip((10, 14, 20), ratios)) + "\n")

    cam = Camera.of_field(14.0, width_px=1024, height_px=768)
    frames = simulate_frames(sky, cam, Detection(), args.frames, seed=args.seed)
    print("| field given | C solved | Python solved | same ids |")
    print("|---|---:|---:|---:|")
    for label, fov, e in (("14 deg +- 5%", 14.0, 0.05), ("14 deg +- 20%", 14.0, 0.20), ("none (10 .. 21)", mid, share)):
        g0, gt = focal_range(fov, e, 1024)
        s_cam = Camera.of_field(fov, width_px=1024, height_px=768).replace(focal_px=g0)
        res = {eng: Solver(cat, s_cam, engine=eng, patterns=gt > 0.02, focal_tolerance=(gt,),
                           verify=tier).solve_frames(frames) for eng in ("c", "python")}
        same = sum(np.array_equal(a["ids"], b["ids"]) for a, b in zip(res["c"], res["python"]))
        print(f"| {label} | {sum(r['solved'] for r in res['c'])} | {sum(r['solved'] for r in res['python'])} | "
              f"{same} of {args.frames} |")


if __name__ == "__main__":
    main()
