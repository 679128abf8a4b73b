#!/usr/bin/env python3
"""Pixels to attitude on simulated images of the default sensor, and the matcher on noise nobody measured.

    python benchmarks/bench_images.py [--images 1000] [--frames 1000] [--seed 0]

1. Star finding: ``--images`` 16-bit images of the default sensor (15 x 15 deg, 1024 x 1024 px, the
   image model of ``starsieve simulate --images``) from the embedded Hipparcos catalog. Each finder on the
   same pixels: starsieve's C finder (ss_find_stars, the default), sep (the ground reference beside it),
   tetra3rs's extract_centroids and, on the first ``--photutils-images``, photutils (DAOStarFinder on a
   Background2D-subtracted image). Centroid error against the truth (RMS per axis, px) over every star of
   V < 6 each finds, and over the stars both the C finder and sep find; the true stars found within 1.5 px,
   the detections that are no star, and the time per image.
2. End to end on the same images, the recommended catalog (greedy-cover, 6 of the 10 brightest
   detections, certified 4, pool 6.0): built-in matcher (C engine, noise not told) and tetra3rs on the
   same centroids, focal length known; then images whose true focal length is 3% long, solved with the
   field known to 5% (tetra3rs: fov_max_error the same 5%).
3. Unknown noise: ``--frames`` centroid frames at 0.3, 0.6, 1.0 and 1.5 px, the built-in matcher at its
   defaults (nothing told) against tetra3rs at its defaults, on the same frames.
4. Time per image, read + find + solve (solve --images: ss_solve_pixels), against tetra3rs's extract_centroids + solve_from_centroids, on
   the same image files, in the same run (median of ``--timed`` images).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import os
import tempfile
import time

import numpy as np

import starsieve
from starsieve.camera import Camera
from starsieve.identify.score import score
from starsieve.identify.simulate import Detection, simulate_frames
from starsieve.images.pixels import PixelSolver
from starsieve.identify.solvers import Solver
from starsieve.images.read import read_image
from starsieve.images.render import ImageModel, image_file_bytes, render_frames
from starsieve.images.stars import StarFinder
from starsieve.images.truth import frames_with_truth
from starsieve.screening.pipeline import screen

RECOMMENDED = {"objective": "detections", "min_stars": 6, "detections": 10, "certified_min": 4}


class _PhotutilsFinder:
    """photutils' DAOStarFinder on the image less its Background2D: the alternative to sep, brightest first in
    the frame convention."""

    def __init__(self, max_stars=50, threshold_sigma=5.0, fwhm=2.35):
        self.max_stars, self.threshold, self.fwhm = max_stars, threshold_sigma, fwhm

    def find(self, pixels):
        import photutils
        from photutils.background import Background2D, MedianBackground

        photutils.future_column_names = True  # x_centroid, y_centroid: the names of photutils 3
        from photutils.detection import DAOStarFinder

        bkg = Background2D(pixels, 64, filter_size=3, bkg_estimator=MedianBackground())
        sub = pixels - bkg.background
        tab = DAOStarFinder(fwhm=self.fwhm, threshold=self.threshold * bkg.background_rms_median)(sub)
        h, w = pixels.shape
        if tab is None:
            return np.zeros(0), np.zeros(0)
        o = np.argsort(-np.asarray(tab["flux"]))[: self.max_stars]
        xc, yc = ("x_centroid", "y_centroid") if "x_centroid" in tab.colnames else ("xcentroid", "ycentroid")
        return np.asarray(tab[xc])[o] - (w - 1) / 2.0, np.asarray(tab[yc])[o] - (h - 1) / 2.0


class _Found:
    def __init__(self, x, y):
        self.x, self.y, self.mag = x, y, np.arange(x.size, dtype=float)


class _Tetra3rsFinder:
    """tetra3rs's extract_centroids at its defaults (its 50 brightest, as the solver is given), frame convention."""

    def find(self, pixels):
        import tetra3rs

        c = tetra3rs.extract_centroids(pixels, max_centroids=50).centroids
        return np.array([p.x for p in c], float), np.array([p.y for p in c], float)


def matched(x, y, truth, match_px=1.5, brighter_than=6.0):
    """{true star's row: (dx, dy)} for the found stars within ``match_px`` of a true star of V below
    ``brighter_than``, and the number of detections within ``match_px`` of no true star at all."""
    tx, ty, v = np.asarray(truth.x, float), np.asarray(truth.y, float), np.asarray(truth.vmag, float)
    out = {}
    if x.size and tx.size:
        d2 = (x[:, None] - tx[None, :]) ** 2 + (y[:, None] - ty[None, :]) ** 2
        k = np.argmin(d2, axis=1)
        near = d2[np.arange(x.size), k] <= match_px ** 2
        for i in np.flatnonzero(near & (v[k] < brighter_than)):
            out.setdefault(int(k[i]), (float(x[i] - tx[k[i]]), float(y[i] - ty[k[i]])))
        return out, int(np.count_nonzero(~near))
    return out, int(x.size)


def finder_table(sky, camera, n_images, n_photutils, seed):
    """Part 1: every finder on the same images; the table's rows printed."""
    finders = {"starsieve C (ss_find_stars)": StarFinder(), "sep (StarFinder engine='sep')": StarFinder(engine="sep")}
    if importlib.util.find_spec("tetra3rs"):
        finders["tetra3rs extract_centroids"] = _Tetra3rsFinder()
    if importlib.util.find_spec("photutils"):
        finders["photutils DAOStarFinder"] = _PhotutilsFinder()
    hits = {name: [] for name in finders}
    false = dict.fromkeys(finders, 0)
    secs = {name: [] for name in finders}
    images = dict.fromkeys(finders, 0)
    for k, fr in enumerate(render_frames(sky, camera, ImageModel(), n_images, seed=seed)):
        for name, finder in finders.items():
            if name.startswith("photutils") and k >= n_photutils:
                continue
            pix = fr.pixels if not name.startswith("photutils") else fr.pixels.astype(np.float64)
            t = time.perf_counter()
            got = finder.find(pix)
            secs[name].append(time.perf_counter() - t)
            x, y = (got.x, got.y) if hasattr(got, "x") else got
            h, f = matched(np.asarray(x, float), np.asarray(y, float), fr)
            hits[name].append(h)
            false[name] += f
            images[name] += 1
    c_name, sep_name = list(finders)[:2]
    common = [set(a) & set(b) for a, b in zip(hits[c_name], hits[sep_name])]
    print(f"\nstar finding on {n_images} images of {camera.width_px} x {camera.height_px} px (true stars of V < 6; "
          "RMS per axis):")
    print("| finder | images | stars of V < 6 found | RMS px | RMS px, stars C and sep both find | not a star | "
          "ms an image |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name in finders:
        d = np.array([v for h in hits[name] for v in h.values()]).reshape(-1, 2)
        both = "-"
        if name in (c_name, sep_name):
            dc = np.array([h[i] for h, c in zip(hits[name], common) for i in c]).reshape(-1, 2)
            both = f"{np.sqrt(np.mean(dc ** 2)):.4f} ({len(dc)})"
        print(f"| {name} | {images[name]} | {len(d)} | {np.sqrt(np.mean(d ** 2)):.4f} | {both} | {false[name]} | "
              f"{1e3 * np.median(secs[name]):.2f} |", flush=True)


def tetra3rs_solver(catalog, camera, fov_error=None):
    """tetra3rs's solve, searching ``fov_error`` of the field around it (the built-in matcher's margin)."""
    margin = {"fov_max_error_deg": fov_error * camera.fov_x_deg} if fov_error else {}
    return Solver(catalog, camera, "tetra3rs", **margin).solve


def solve_all(solve, frames):
    out = []
    for k in range(len(frames)):
        sl = slice(int(frames.offsets[k]), int(frames.offsets[k + 1]))
        out.append(solve(frames.x[sl], frames.y[sl], frames.mag[sl]))
    return out


def focal_summary(results, f_true):
    f = np.array([r["focal_px"] for r in results if r["solved"] and r.get("focal_px")])
    if not f.size:
        return "-"
    return f"{100 * np.median(np.abs(f / f_true - 1)):.3f}% / {100 * np.max(np.abs(f / f_true - 1)):.3f}%"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=int, default=1000)
    ap.add_argument("--photutils-images", type=int, default=100)
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--timed", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--samples", type=int, default=100_000)
    args = ap.parse_args()
    have_t3 = importlib.util.find_spec("tetra3rs") is not None

    sky = starsieve.propagate(starsieve.read_embedded(), 2000.0)
    camera, sensor = Camera(), starsieve.Sensor()
    t = time.perf_counter()
    nav = screen(sky, sensor, samples=args.samples, seed=args.seed, method="greedy-cover",
                 method_options=dict(RECOMMENDED), pool_mag=6.0).catalog
    print(f"recommended catalog: {len(nav)} stars ({time.perf_counter() - t:.1f} s)")

    # 1: the finders
    finder_table(sky, camera, args.images, args.photutils_images, args.seed)

    # 2: images, known focal length and 3% long, the stars found by the default finder
    finder = StarFinder()
    rows = {}
    for label, focal_error in (("focal known", 0.0), ("focal 3% long, field known to 5%", 0.03)):
        taken = camera.replace(focal_px=camera.focal_px * (1.0 + focal_error))  # the camera the images are taken with
        found, truths = [], []
        for fr in render_frames(sky, taken, ImageModel(), args.images, seed=args.seed):
            found.append(finder.find(fr.pixels))
            truths.append(dataclasses.replace(fr, pixels=None))  # the truth, not a gigabyte of pixels
        frames = frames_with_truth(found, truths, taken)
        f_true = camera.focal_px * (1.0 + focal_error)
        opts = {} if focal_error == 0.0 else {"focal_tolerance": (0.05,)}
        res = {"builtin (C)": solve_all(Solver(nav, camera, engine="c", **opts).solve, frames)}
        if have_t3:
            res["tetra3rs"] = solve_all(tetra3rs_solver(nav, camera, 0.05 if focal_error else None), frames)
        rows[label] = {name: (score(frames, r, nav.id), focal_summary(r, f_true)) for name, r in res.items()}
    print(f"\nend to end on {args.images} images ({len(nav)}-star catalog):")
    print("| images | solver | available | false | unsolved | median ms | focal error median / max |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for label, by in rows.items():
        for name, (sc, foc) in by.items():
            print(f"| {label} | {name} | {100 * sc['availability']:.2f}% | {sc['false']} | {sc['unsolved']} | "
                  f"{sc['ms_per_frame']['median']} | {foc} |")

    # 3: unknown noise
    print(f"\nunknown centroid noise, {args.frames} frames a point, nothing told (built-in: its noise ladder; "
          "tetra3rs: its defaults):")
    noises = (0.3, 0.6, 1.0, 1.5)
    print("| solver | " + " | ".join(f"{s} px" for s in noises) + " | failed-frame ms, median / max |")
    print("|---|" + "---:|" * (len(noises) + 1))
    solvers = {"builtin (C)": Solver(nav, camera, engine="c").solve}
    if have_t3:
        solvers["tetra3rs"] = Solver(nav, camera, "tetra3rs").solve
    for name, solve in solvers.items():
        cells, failed = [], []
        for s in noises:
            frames = simulate_frames(sky, camera.replace(centroid_noise_px=s), Detection(), args.frames, seed=args.seed)
            r = solve_all(solve, frames)
            sc = score(frames, r, nav.id)
            failed += [x["seconds"] for x in r if not x["solved"]]
            cells.append(f"{100 * sc['availability']:.2f}% / {sc['false']}")
        fail = f"{1e3 * np.median(failed):.1f} / {1e3 * np.max(failed):.1f}" if failed else "-"
        print(f"| {name} | " + " | ".join(cells) + f" | {fail} |", flush=True)

    # 4: time per image, from the file: solve --images's path (one C call an image) against tetra3rs's
    if have_t3:
        import tetra3rs
        import tifffile

        db = Solver(nav, camera, "tetra3rs").backend.db
        ps = PixelSolver(nav, camera)
        ours, theirs = [], []
        with tempfile.TemporaryDirectory() as tmp:
            paths = []
            for k, fr in enumerate(render_frames(sky, camera, ImageModel(), args.timed, seed=args.seed + 1)):
                p = os.path.join(tmp, f"f{k}.tif")
                with open(p, "wb") as f:
                    f.write(image_file_bytes(fr.pixels))
                paths.append(p)
            for p in paths:
                t = time.perf_counter()
                ps.solve(read_image(p, checksum=False).pixels)
                ours.append(time.perf_counter() - t)
                t = time.perf_counter()
                ex = tetra3rs.extract_centroids(tifffile.imread(p), max_centroids=50)
                db.solve_from_centroids(ex.centroids, fov_estimate_deg=camera.fov_x_deg, image_width=camera.width_px,
                                        image_height=camera.height_px)
                theirs.append(time.perf_counter() - t)
        a, b = np.median(ours) * 1e3, np.median(theirs) * 1e3
        print(f"\ntime per image (read, find stars, solve), median of {args.timed}: starsieve (ss_solve_pixels) "
              f"{a:.2f} ms, tetra3rs (tifffile + extract_centroids + solve_from_centroids) {b:.2f} ms; ratio "
              f"{a / b:.2f}")


if __name__ == "__main__":
    main()
