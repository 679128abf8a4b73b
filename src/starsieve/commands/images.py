"""``starsieve centroids``: the stars of night-sky images, as the frames CSV every solver reads; and what
``solve --images`` shares with it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import StarsieveError
from ..identify.frames import Centroids, found_csv_bytes
from ..images.read import image_files
from ..images.stars import StarFinder, find_in_files
from ..io.rundir import check_output_file, write_file
from .common import Progress, require

__all__ = ["cmd_centroids", "finder_from", "centroids_of_images", "parse_fov_error"]


def finder_from(args):
    return StarFinder(threshold_sigma=args.threshold, max_stars=args.max_stars, min_pixels=args.min_pixels)


def parse_fov_error(text):
    """'5%' -> 0.05, '0.05' -> 0.05: the relative error of the field (and so of the focal length), in
    (0, 50%]."""
    s = str(text).strip()
    try:
        if "_" in s:
            raise ValueError(s)
        value = float(s[:-1]) / 100.0 if s.endswith("%") else float(s)
    except ValueError:
        raise StarsieveError(f"--fov-error {text!r} is not a share such as 5% or 0.05") from None
    if not (math.isfinite(value) and 0.0 < value <= 0.5):
        raise StarsieveError(f"--fov-error {text!r} is out of range (0, 50%]: an error of 0 is a known field "
                             "(leave the option out), and beyond 50% the field is not known at all")
    return value


def centroids_of_images(items, finder):
    """(images, found, centroids): the images of ``items`` (files or directories), their stars, and the
    stars as :class:`~starsieve.identify.frames.Centroids` (frame k: the k-th image)."""
    require("sep", "images", "finding stars")
    paths = image_files(items)
    with Progress() as progress:
        images, found = find_in_files(paths, finder, progress)
    counts = np.array([len(f) for f in found], np.int64)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    cat = (lambda name: np.concatenate([getattr(f, name) for f in found]) if counts.sum() else np.zeros(0))
    cent = Centroids(offsets, cat("x"), cat("y"), cat("mag"), np.arange(len(found), dtype=np.int64))
    return images, found, cent


def cmd_centroids(args):
    out = check_output_file(args.out, inputs=args.images)
    finder = finder_from(args)
    images, found, _ = centroids_of_images(args.images, finder)
    names = [Path(im.path).name for im in images]
    for im, st, name in zip(images, found, names):
        print(f"{name}: {im.width} x {im.height} px, {len(st)} stars ({int(st.saturated.sum())} saturated; "
              f"{st.rejected} hot pixels or cosmic rays left out), background {st.background:.1f} "
              f"+- {st.background_rms:.1f}")
    if not any(len(st) for st in found):
        raise StarsieveError(f"no stars found in {len(images)} image{'s' if len(images) > 1 else ''} at "
                             f"{finder.threshold_sigma:g} sigma")
    write_file(out, found_csv_bytes(found, names))
    print(f"wrote {out} ({len(images)} frames, {sum(len(s) for s in found)} stars)")
    return 0
