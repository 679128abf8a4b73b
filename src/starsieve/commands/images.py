"""``starsieve centroids``: the stars of night-sky images, as the frames CSV every solver reads; and what
``solve --images`` shares with it."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ..errors import StarsieveError
from ..numbers import parse_float
from ..images.read import image_files, read_image
from ..camera import camera_json_bytes
from ..images.stars import StarFinder, find_in_files
from ..identify.options import MIN_MATCH_STARS
from ..io.rundir import check_output_file, write_file
from .cameras import camera_fov, check_fov_height
from .common import Progress, catalog_inputs, counted, load_catalog_args

__all__ = ["cmd_centroids", "cmd_calibrate", "finder_from", "centroids_of_images", "parse_fov_error"]


def finder_from(args):
    return StarFinder(threshold_sigma=args.threshold, max_stars=args.max_stars, min_pixels=args.min_pixels)


MIN_FOV_ERROR = 0.001  # a field known better than this is known: the matcher's own tolerance covers it


def parse_fov_error(text):
    """'5%' -> 0.05, '0.05' -> 0.05: the relative error of the field (and so of the focal length), in
    [0.1%, 50%]."""
    s = str(text).strip()  # around the value, as --fov's; inside it, none ('5 %' is refused)
    try:
        value = parse_float(s[:-1]) / 100.0 if s.endswith("%") else parse_float(s)
    except ValueError:
        raise StarsieveError(f"--fov-error {text!r} is not a share such as 5% or 0.05") from None
    if not (math.isfinite(value) and MIN_FOV_ERROR <= value <= 0.5):
        raise StarsieveError(f"--fov-error {text!r} is out of range [0.1%, 50%]: a field known better than 0.1% is "
                             "known (leave the option out), and beyond 50% it is not known at all")
    return value


def centroids_of_images(paths, finder, first=None):
    """(images, found, centroids): the image files ``paths`` (from :func:`~starsieve.images.read.image_files`),
    their stars, and the stars as :class:`~starsieve.identify.frames.Centroids` (frame k: the k-th image);
    ``first``: the first image, already read."""
    from ..identify.frames import Centroids

    with Progress() as progress:
        images, found = find_in_files(paths, finder, progress, first=first)
    counts = np.array([len(f) for f in found], np.int64)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    cat = (lambda name: np.concatenate([getattr(f, name) for f in found]) if counts.sum() else np.zeros(0))
    cent = Centroids(offsets, cat("x"), cat("y"), cat("mag"), np.arange(len(found), dtype=np.int64))
    return images, found, cent


def cmd_centroids(args):
    paths = image_files(args.images)  # every image a folder holds is an input: no output may replace one
    out = check_output_file(args.out, inputs=paths)
    finder = finder_from(args)
    images, found, _ = centroids_of_images(paths, finder)
    names = [Path(im.path).name for im in images]
    for im, st, name in zip(images, found, names):
        print(f"{name}: {im.width} x {im.height} px, {counted(len(st), 'star')} ({int(st.saturated.sum())} "
              f"saturated; {counted(st.rejected, 'hot pixel or cosmic ray', 'hot pixels or cosmic rays')} left out), "
              f"background {st.background:.1f} +- {st.background_rms:.1f}")
    if not any(len(st) for st in found):
        raise StarsieveError(f"no stars found in {counted(len(images), 'image')} at {finder.threshold_sigma:g} sigma")
    few = [name for st, name in zip(found, names) if len(st) < MIN_MATCH_STARS]
    if few:  # written, as found: but no solve can use them, and a screenshot finds a star or two
        print(f"starsieve: note: {counted(len(few), 'image')} ({', '.join(few[:3])}{', ...' if len(few) > 3 else ''}) "
              f"held fewer than the {MIN_MATCH_STARS} stars a solve needs: is it a night-sky image?", file=sys.stderr)
    from ..identify.frames import found_csv_bytes

    write_file(out, found_csv_bytes(found, names))
    print(f"wrote {out} ({counted(len(images), 'frame')}, {counted(sum(len(s) for s in found), 'star')})")
    return 0


def cmd_calibrate(args):
    from ..evaluation.record import versions  # the calibration's modules, when it runs (solve imports finder_from)
    from ..images.calibrate import BLIND_FOV_DEG, calibrate

    paths = image_files(args.images)
    out = check_output_file(args.out, inputs=[*paths, *catalog_inputs(args.catalog)])
    fov_x, fov_y = camera_fov(args.fov) if args.fov else (None, None)
    if fov_y is not None:  # both numbers used: FY checked against the images' size, before any work
        first = read_image(paths[0], checksum=False)
        check_fov_height(args.fov, fov_x, fov_y, first.width, first.height, f"the images ({first.path}) are")
    if fov_x is None and args.fov_error is not None:
        raise StarsieveError("--fov-error needs --fov: with no field given every field of "
                             f"{BLIND_FOV_DEG[0]:g} to {BLIND_FOV_DEG[1]:g} deg across is searched")
    error = parse_fov_error(args.fov_error) if args.fov_error is not None else 0.05
    if fov_x is None:
        print(f"starsieve: note: no field given: searching every field of {BLIND_FOV_DEG[0]:g} to "
              f"{BLIND_FOV_DEG[1]:g} deg across", file=sys.stderr)
    source, sky = load_catalog_args(args)
    terms = {"none": (), "k1": ("k1",), "k1k2": ("k1", "k2")}[args.distortion]
    with Progress() as progress:
        cal = calibrate(paths, sky, fov_x, error, solve_mag=args.solve_mag, max_stars=args.max_stars,
                        terms=terms, progress=progress)
    m = cal.model
    s, fit, b = m.calibration["sigma"], m.calibration["fit"], m.calibration["band"]
    for im in m.calibration["images"]:
        print(f"{im['image']}: RA {im['ra_deg']:.4f} Dec {im['dec_deg']:+.4f} roll {im['roll_deg']:.3f}, "
              f"{im['matches']} stars, RMS per axis {im['rms_px']:.3f} px")
    for u in cal.unsolved:
        print(f"{u['image']}: not solved ({u['reason']}); left out")
    pp = (f"principal point ({m.cx_px:+.2f} +- {s['cx_px']:.2f}, {m.cy_px:+.2f} +- {s['cy_px']:.2f}) px"
          if fit.get("principal_point_fitted", True) else "principal point kept at the image centre (see the note)")
    print(f"focal length {m.focal_px:.2f} +- {s['focal_px']:.2f} px (field {m.fov_x_deg:.4f} x {m.fov_y_deg:.4f} deg); "
          f"{pp}")
    dist = ", ".join(f"{t} {getattr(m, t):+.4f} +- {s[t]:.4f}" for t in terms) or "none fitted"
    print(f"distortion: {dist}; RMS per axis {fit['rms_pinhole_px']:.3f} px pinhole, "
          f"{fit['rms_px']:.3f} px fitted ({fit['matches']} stars in {fit['images']} images)")
    print(f"band: instrument mag = {m.zero_point:.3f} (+- {b['sigma_zero_point']:.3f}) + V "
          f"{m.color_term:+.3f} (+- {b['sigma_color_term']:.3f}) (B-V); RMS {b['rms_mag']:.3f} mag over "
          f"{b['stars']} stars ({b['stars_without_color']} without a colour took the mean, {b['stars_clipped']} clipped)")
    print(f"detection: half the stars of band magnitude {m.detection_limit_mag:.2f} found (width "
          f"{m.detection_width_mag:.2f} mag); centroid noise {m.centroid_noise_px:.3f} px")
    if "principal_point_note" in fit:
        print(f"starsieve: note: {fit['principal_point_note']}", file=sys.stderr)
    if "detection_limit_note" in b:
        print(f"starsieve: note: {b['detection_limit_note']}", file=sys.stderr)
    write_file(out, camera_json_bytes(m, versions()))
    print(f"wrote {out}")
    return 0

