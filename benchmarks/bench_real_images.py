#!/usr/bin/env python3
"""The real camera, end to end against tetra3rs: its eight real images, then 200 images simulated through its
calibrated model. Images ESA/Gustav Pettersson, CC BY-SA 3.0 IGO (../shared/data/real_images).

    python benchmarks/bench_real_images.py [--images 200] [--repeat 5]

1. The camera calibrated from its eight images (starsieve calibrate, against Hipparcos at their epoch), and
   its catalog built for it (build --camera --pool-mag auto): the commands are printed.
2. The eight real TIFFs, each read, its stars found and solved: ``solve --images``'s path (one C call of
   ss_solve_pixels an image, the camera's lens in the core) against tetra3rs (tifffile + extract_centroids +
   solve_from_centroids with its own bundled Gaia database); the attitude against tetra3rs's, and the time
   per image of each, interleaved in one process, the best of --repeat.
3. 200 images rendered through the calibrated camera (its principal point, k1, band and noise; the sky the
   whole of Hipparcos), solved by both with the same catalog (tetra3rs's database generated from it, told the
   same camera model): availability, false identifications, time per image (read + find + solve).
4. The binding: on the stars of those images, the time of Solver.solve (C engine) past the core's own, against
   tetra3rs's solve_from_centroids past its solve_time_ms.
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

import starsieve
from starsieve.camera import read_camera
from starsieve.identify.attitude import attitude_matrix, boresight_angle_deg
from starsieve.images.pixels import PixelSolver
from starsieve.identify.solvers import Solver
from starsieve.images.read import image_files, read_image
from starsieve.images.render import ImageModel, camera_exposure, image_file_bytes, render_frames
from starsieve.images.stars import StarFinder
from starsieve.io.export.formats import gdr3_bytes
from starsieve.io.rundir import open_run

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
CALIBRATE = ["calibrate", str(DATA / "real_images"), "--catalog", str(DATA / "hip_main.dat.gz"), "--epoch", "2019.58",
             "--fov", "11.4"]
BUILD = ["build", "--catalog", str(DATA / "hip_main.dat.gz"), "--epoch", "2019.58", "--pool-mag", "auto"]


def starsieve_cli(*args):
    subprocess.run([sys.executable, "-m", "starsieve", *map(str, args)], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)


def tetra3rs_camera(tetra3rs, cam):
    """The calibrated camera as tetra3rs models it (its radial terms per pixel^2 and pixel^4)."""
    return tetra3rs.CameraModel(focal_length_px=cam.focal_px, image_width=cam.width_px, image_height=cam.height_px,
                                crpix=[cam.cx_px, cam.cy_px],
                                distortion=tetra3rs.RadialDistortion(k1=cam.k1 / cam.focal_px ** 2,
                                                                     k2=cam.k2 / cam.focal_px ** 4))


def real_image_model(cam):
    """The calibrated camera's own exposure (images.render.camera_exposure: its PSF, zero point and the noise of
    its detection limit), as `simulate --camera` renders it; a cosmic ray an image."""
    return camera_exposure(cam, ImageModel(hot_pixels=20, cosmic_rays=1.0))


def angle_deg(a, b):
    """The angle between two directions (not necessarily unit: tetra3rs's matrix is float32), well-conditioned
    at arcseconds as acos is not."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    return math.degrees(math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=int, default=200, help="simulated images of the real camera (default 200)")
    ap.add_argument("--repeat", type=int, default=5, help="timed runs of each real image (the best kept)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    import tetra3rs
    import tifffile

    tmp = tempfile.TemporaryDirectory()
    d = Path(tmp.name)
    # 1: the camera, and its catalog
    starsieve_cli(*CALIBRATE, "--out", d / "camera.json")
    starsieve_cli(*BUILD, "--camera", d / "camera.json", "--out", d / "nav")
    print("starsieve " + " ".join(CALIBRATE[:2]) + " ... --out camera.json; starsieve " + " ".join(BUILD[:1]) +
          " --catalog hipparcos --epoch 2019.58 --camera camera.json --pool-mag auto --out nav")
    cam = read_camera(d / "camera.json")
    build = open_run(d / "nav", "build")
    cat, tier = build.catalog, build.verify
    print(f"camera: focal {cam.focal_px:.2f} px, principal point ({cam.cx_px:+.2f}, {cam.cy_px:+.2f}), k1 "
          f"{cam.k1:+.4f}, band V {cam.color_term:+.3f} (B-V) to {cam.detection_limit_mag:.2f}; catalog {len(cat)} "
          f"stars, its verification tier {0 if tier is None else len(tier)}\n")
    ps = PixelSolver(cat, cam, verify=tier)  # solve --images's path: confirmed against the build's tier
    gaia = tetra3rs.SolverDatabase.generate_from_gaia(max_fov_deg=12.0, min_fov_deg=10.5)

    # 2: the eight real TIFFs
    print("| image | stars found | identified | from tetra3rs (its Gaia), arcsec | ms: starsieve / tetra3rs |")
    print("|---|---:|---:|---:|---:|")
    ours, theirs = [], []
    for p in image_files([DATA / "real_images"]):
        best_a = best_b = float("inf")
        for _ in range(args.repeat):  # interleaved: a change in the machine's load touches both
            t = time.perf_counter()
            r = ps.solve(read_image(p, checksum=False).pixels)
            best_a = min(best_a, time.perf_counter() - t)
            t = time.perf_counter()
            ref = gaia.solve_from_centroids(tetra3rs.extract_centroids(tifffile.imread(p), max_centroids=50).centroids,
                                            fov_estimate_deg=11.4, image_width=1024, image_height=768)
            best_b = min(best_b, time.perf_counter() - t)
        # a calibrated attitude is the principal axis's; tetra3rs's is the image centre's: compared on the
        # centre's direction, through the camera
        centre = r["R"].T @ cam.directions(np.array([0.0]), np.array([0.0]))[0] if r["solved"] else None
        diff = 3600.0 * angle_deg(centre, np.asarray(ref.rotation_matrix_icrs_to_camera, float)[2]) \
            if r["solved"] and ref else float("nan")
        ours.append(best_a)
        theirs.append(best_b)
        print(f"| {p.name.split('_', 1)[1].rsplit('_', 1)[0]} | {len(r['stars'])} | {r['matches']} | {diff:.1f} | "
              f"{1e3 * best_a:.2f} / {1e3 * best_b:.2f} |")
    print(f"\nreal images: median time per image {1e3 * np.median(ours):.2f} ms against tetra3rs's "
          f"{1e3 * np.median(theirs):.2f} ms (ratio {np.median(ours) / np.median(theirs):.2f})\n")

    # 3: 200 images of the camera, the same catalog for both
    sky = starsieve.propagate(starsieve.load_catalog(str(DATA / "hip_main.dat.gz")), 2019.58)
    sim = d / "sim"
    sim.mkdir()
    truth = []
    for k, fr in enumerate(render_frames(sky, cam, real_image_model(cam), args.images, seed=args.seed)):
        (sim / f"f{k:04d}.tif").write_bytes(image_file_bytes(fr.pixels))
        truth.append(attitude_matrix(fr.ra_deg, fr.dec_deg, fr.roll_deg))
    with open(d / "cat.bin", "wb") as f:
        f.write(gdr3_bytes(cat))
    db = tetra3rs.SolverDatabase.generate_from_gaia(catalog_path=str(d / "cat.bin"), max_fov_deg=cam.fov_x_deg,
                                                    epoch_proper_motion_year=None,
                                                    star_max_magnitude=float(np.max(cat.sensor_mag)) + 0.01)
    t3cam = tetra3rs_camera(tetra3rs, cam)
    paths = sorted(sim.glob("*.tif"))
    rows = {"starsieve (ss_solve_pixels)": [], "tetra3rs (extract + solve, same catalog)": []}
    for p, R_true in zip(paths, truth):
        t = time.perf_counter()
        r = ps.solve(read_image(p, checksum=False).pixels)
        dt = time.perf_counter() - t
        ok = r["solved"] and boresight_angle_deg(r["R"], R_true) < 0.05
        rows["starsieve (ss_solve_pixels)"].append((r["solved"], ok, dt))
        t = time.perf_counter()
        ref = db.solve_from_centroids(tetra3rs.extract_centroids(tifffile.imread(p), max_centroids=50).centroids,
                                      camera_model=t3cam)
        dt = time.perf_counter() - t
        solved = bool(ref)
        ok = solved and boresight_angle_deg(np.asarray(ref.rotation_matrix_icrs_to_camera, float), R_true) < 0.05
        rows["tetra3rs (extract + solve, same catalog)"].append((solved, ok, dt))
    print(f"{args.images} images simulated through the calibrated camera, the sky all of Hipparcos:\n")
    print("| solver | available | false | ms an image (median) |")
    print("|---|---:|---:|---:|")
    med = {}
    for name, res in rows.items():
        solved = sum(s for s, _, _ in res)
        good = sum(o for _, o, _ in res)
        med[name] = float(np.median([t for _, _, t in res]))
        print(f"| {name} | {100 * good / len(res):.1f}% | {solved - good} | {1e3 * med[name]:.2f} |")
    a, b = med.values()
    print(f"\nsimulated: time per image ratio {a / b:.2f}\n")

    # 4: the binding, on the stars of those images: each call's time past its own compiled code's
    solver = Solver(cat, cam, engine="c", centroid_noise_px=max(cam.centroid_noise_px, 0.1))
    finder = StarFinder()
    stars = [finder.find(read_image(p, checksum=False)) for p in paths[:100]]
    whole, inner, t3, t3_inner = [], [], [], []
    for _ in range(3):
        for st in stars:
            t = time.perf_counter()
            r = solver.solve(st.x, st.y, st.mag)
            whole.append(time.perf_counter() - t)
            inner.append(r["seconds"])
            cen = np.column_stack([st.x, st.y, st.flux])
            t = time.perf_counter()
            ref = db.solve_from_centroids(cen, camera_model=t3cam)
            t3.append(time.perf_counter() - t)
            t3_inner.append(1e-3 * float(ref.solve_time_ms or 0.0))
    ours, theirs = 1e6 * np.median(np.subtract(whole, inner)), 1e6 * np.median(np.subtract(t3, t3_inner))
    print(f"binding: Solver.solve {1e3 * np.median(whole):.3f} ms a frame, the core's part {1e3 * np.median(inner):.3f} "
          f"ms; tetra3rs solve_from_centroids {1e3 * np.median(t3):.3f} ms, its Rust {1e3 * np.median(t3_inner):.3f} ms")
    print(f"binding overhead (the call's time past its compiled code's, median): starsieve {ours:.1f} us, tetra3rs "
          f"{theirs:.1f} us (ratio {ours / theirs:.2f})")


if __name__ == "__main__":
    main()
