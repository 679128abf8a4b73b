"""Stars found in an image: by the C core's finder (``engine='c'``, the default: ss_find.c, what flight
software runs), or by sep, the Source Extractor library (Barbary 2016; Bertin & Arnouts 1996), kept beside it
as the ground reference (``engine='sep'``), as the Python matcher is beside the C one.

Both take the same settings and the same steps; the core's are in ss_find.c's opening comment (a mesh
background clipped at 3 sigma, the same hot-pixel test, the 3 x 3 matched filter, 8-connected groups, the
same width and elongation tests, Source Extractor's windowed centroid; the core's window is the frame's PSF,
sep's each object's). ``benchmarks/bench_images.py`` says which is more accurate and faster on 1,000
simulated images, beside tetra3rs's extract_centroids and photutils' DAOStarFinder: the C finder.

The steps of the sep engine (2 and 3 are Source Extractor's own):

1. a background map (meshes of ``background_box`` pixels, median-filtered), subtracted, and its global RMS
   (the RMS map found three times the detections on the real images, most in the sky's gradients); hot
   pixels (5 RMS up, all eight neighbours under a quarter of it: no PSF is that sharp) set to their
   neighbours' median, so that one beside a star does not drag its centroid;
2. detection: pixels ``threshold_sigma`` RMS above it, after sep's 3 x 3 matched filter, in groups of at
   least ``min_pixels``, deblended (32 thresholds, contrast 0.005);
3. centroids: the windowed position (``sep.winpos``, a Gaussian window of the object's size), which is the
   least noisy;
4. rejected: cosmic rays and what is left of hot pixels, whose light is in one pixel or a line of them:
   the object's width (the standard deviation across its minor axis, of its pixels above the threshold,
   unfiltered) under ``min_width_px``, or its length over ``max_elongation`` times its width (a trail);
5. kept but flagged: saturated stars (a pixel at the file type's largest value, or ``saturation``);
6. brightest first (flux, then position), at most ``max_stars``, in the frame convention: origin at the image
   centre, x right, y down; ``mag`` = -2.5 log10(flux), an instrument magnitude.
"""

from __future__ import annotations

import dataclasses
import importlib.util
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _core
from ..errors import StarsieveError, check_fields
from .psf import psf_sigma_px
from .read import read_image

__all__ = ["FoundStars", "StarFinder", "find_stars", "find_in_files", "ImageInfo", "STAR_RECORD", "ENGINES"]

#: ss_star of the C core (its fields in order: 32 bytes a star)
STAR_RECORD = np.dtype([("x", "f8"), ("y", "f8"), ("flux", "f8"), ("pixels", "i4"), ("saturated", "i4")])
ENGINES = ("c", "sep")


@dataclass(frozen=True)
class FoundStars:
    """Stars of one image, brightest first: x, y (pixels, origin at the centre, x right, y down), flux (ADU
    above the background), mag (-2.5 log10 flux), saturated (bool), and the image's background level and
    RMS, and how many detections were rejected as hot pixels or cosmic rays."""
    x: np.ndarray
    y: np.ndarray
    flux: np.ndarray
    mag: np.ndarray
    saturated: np.ndarray
    background: float
    background_rms: float
    rejected: int

    def __len__(self):
        return int(self.x.size)


@dataclass(frozen=True)
class StarFinder:
    """The star finder's settings (see the module doc)."""
    threshold_sigma: float = 3.0
    min_pixels: int = 3
    background_box: int = 64
    min_width_px: float = 0.3  # the narrowest group of real extent: three pixels in an L read 0.33
    max_elongation: float = 4.0
    max_stars: int = 50
    saturation: float | None = None
    engine: str = "c"

    def __post_init__(self):
        check_fields(self, (("threshold_sigma", 1.0, 1000.0), ("min_pixels", 1, 10000), ("background_box", 8, 4096),
                            ("min_width_px", 0.0, 10.0), ("max_elongation", 1.0, 1000.0), ("max_stars", 4, 4096)))
        if self.engine not in ENGINES:
            raise StarsieveError(f"engine = {self.engine!r} is not one of {', '.join(ENGINES)}")
        if self.engine == "sep" and importlib.util.find_spec("sep") is None:
            raise StarsieveError("StarFinder(engine='sep') needs sep: pip install 'starsieve[images]'")
        if self.saturation is not None:
            check_fields(self, (("saturation", 1e-9, 1e30),))

    def core_params(self):
        """The settings as the C core's ss_find_params (bytes, by name)."""
        return _core.find_params(threshold_sigma=float(self.threshold_sigma), min_pixels=int(self.min_pixels),
                                 background_box=int(self.background_box), min_width_px=float(self.min_width_px),
                                 max_elongation=float(self.max_elongation), max_stars=int(self.max_stars),
                                 saturation=float(self.saturation or 0.0))

    def find(self, image):
        """The stars of an :class:`~starsieve.images.read.Image` (or a 2-D array) as :class:`FoundStars`."""
        if self.engine == "c":
            return self._find_c(image)
        return self._find_sep(image)

    def _find_c(self, image):
        pixels = getattr(image, "pixels", image)
        pixels = np.asarray(pixels)
        if pixels.ndim != 2:
            raise StarsieveError(f"an image is a 2-D array, not one of shape {pixels.shape}")
        if pixels.dtype not in (np.uint8, np.uint16):
            pixels = np.ascontiguousarray(pixels, dtype=np.float64)
            if not np.isfinite(pixels).all():
                raise StarsieveError(f"{getattr(image, 'path', 'image')}: pixels that are not finite numbers")
        else:
            pixels = np.ascontiguousarray(pixels)
        h, w = pixels.shape
        if min(h, w) < 16:
            raise StarsieveError(f"{getattr(image, 'path', 'image')}: {w} x {h} pixels is smaller than 16 x 16")
        saturation = self.saturation if self.saturation is not None else getattr(image, "saturation", None)
        params = self.core_params() if saturation == self.saturation else \
            dataclasses.replace(self, saturation=saturation).core_params()
        work = np.empty(_core.find_work_size(w, h, params), np.int64)
        stars = np.empty(self.max_stars, STAR_RECORD)
        try:
            r = _core.find_stars(pixels, params, stars, work)
            n, rejected, background, rms = r["found"], r["rejected"], r["background"], r["background_rms"]
        except _core.CoreError:
            why = ("a star's light is past what a double holds: scale the image down" if pixels.dtype == np.float64
                   and not np.isfinite(float(pixels.max()) * pixels.size / 2.0 + 0.0) else
                   "the background has no noise: not a camera's image")
            raise StarsieveError(f"{getattr(image, 'path', 'image')}: {why}") from None
        st = stars[:n]
        flux = st["flux"].copy()
        return FoundStars(st["x"].copy(), st["y"].copy(), flux, -2.5 * np.log10(flux), st["saturated"].astype(bool),
                          float(background), float(rms), int(rejected))

    def _find_sep(self, image):
        import sep

        raw = np.ascontiguousarray(getattr(image, "pixels", image), dtype=np.float64)
        if raw.ndim != 2:
            raise StarsieveError(f"an image is a 2-D array, not one of shape {raw.shape}")
        if not np.isfinite(raw).all():
            raise StarsieveError(f"{getattr(image, 'path', 'image')}: pixels that are not finite numbers")
        saturation = self.saturation if self.saturation is not None else getattr(image, "saturation", None)
        # sep works in floats: the frame is read into [-1, 1] first, as the C finder reads a double frame (the
        # same stars in the frame times any factor, plus any offset), and its numbers given back in its units
        lo, hi = float(raw.min()), float(raw.max())
        off, scale = 0.5 * lo + 0.5 * hi, (0.5 * hi - 0.5 * lo) or 1.0
        pixels = (raw - off) / scale
        h, w = pixels.shape
        box = int(min(self.background_box, max(8, min(h, w) // 4)))
        bkg = sep.Background(pixels, bw=box, bh=box, fw=3, fh=3)
        rms = float(bkg.globalrms)
        if not rms > 0.0:
            raise StarsieveError(f"{getattr(image, 'path', 'image')}: the background has no noise (RMS {rms * scale:g}): "
                                 "not a camera's image")
        sub = pixels - bkg.back()
        sub, hot = _repair_hot_pixels(sub, rms)
        sep.set_extract_pixstack(max(300_000, h * w // 16))
        sep.set_sub_object_limit(4096)
        try:
            obj = sep.extract(sub, self.threshold_sigma, err=rms, minarea=int(self.min_pixels),
                              deblend_nthresh=32, deblend_cont=0.005, clean=True)
        except Exception as exc:  # sep's buffers: an image of noise spikes everywhere
            raise StarsieveError(f"{getattr(image, 'path', 'image')}: star finding failed: {exc}") from None
        if obj.size == 0:
            return _empty(bkg, 0, off, scale)
        # brightest first (equal fluxes by position, so the order never depends on sep's); hot pixels and cosmic
        # rays (a pixel wide, or a streak) rejected on the way, until max_stars are kept
        obj = obj[obj["flux"] > 0]
        obj = obj[np.lexsort((obj["x"], obj["y"], -obj["flux"].astype(np.float64)))]
        keep, rejected = [], hot
        for k in range(obj.size):
            major, minor = _width(sub, obj[k], self.threshold_sigma * rms)
            if minor < self.min_width_px or major > self.max_elongation * max(minor, 1e-6):
                rejected += 1
                continue
            keep.append(k)
            if len(keep) == self.max_stars:
                break
        obj = obj[np.asarray(keep, np.int64)]
        if obj.size == 0:
            return _empty(bkg, rejected, off, scale)
        flux = obj["flux"].astype(np.float64) * scale
        # windowed centroids, the window from each object's half-light size (sep's own recipe)
        r_half, _ = sep.flux_radius(sub, obj["x"], obj["y"], 6.0 * obj["a"], 0.5, subpix=5)
        sig = np.clip(2.0 / 2.35 * r_half, 0.5, 20.0)
        xw, yw, flag = sep.winpos(sub, obj["x"], obj["y"], sig)
        bad = (flag != 0) | ~np.isfinite(xw) | ~np.isfinite(yw) | (np.hypot(xw - obj["x"], yw - obj["y"]) > 2.0)
        xw = np.where(bad, obj["x"], xw)
        yw = np.where(bad, obj["y"], yw)
        if saturation is not None:
            x0, x1, y0, y1 = obj["xmin"], obj["xmax"], obj["ymin"], obj["ymax"]
            full = (0.98 * saturation - off) / scale  # 98% of saturation, read as the frame is
            saturated = np.array([pixels[p:q + 1, r:s + 1].max() >= full
                                  for p, q, r, s in zip(y0, y1, x0, x1)], bool)
        else:
            saturated = np.zeros(obj.size, bool)
        x = xw - (w - 1) / 2.0
        y = yw - (h - 1) / 2.0
        return FoundStars(x, y, flux, -2.5 * np.log10(flux), saturated, float(bkg.globalback) * scale + off,
                          rms * scale, rejected)


HOT_SIGMA = 5.0  # a hot pixel: this many background RMS above the background ...
HOT_RATIO = 0.25  # ... and its brightest neighbour under this share of it (a PSF of sigma 0.5 px gives 0.4)


def _repair_hot_pixels(sub, rms):
    """(image, count): every pixel far brighter than all eight of its neighbours (a hot pixel or a one-pixel
    hit: no PSF puts so little light next to its peak) set to its neighbours' median, before detection, so
    that one beside a star does not drag the star's centroid. Only the pixels HOT_SIGMA above the
    background are looked at."""
    h, w = sub.shape
    r, c = np.nonzero(sub > HOT_SIGMA * rms)
    if r.size == 0:
        return sub, 0
    rr = np.clip(r[:, None] + np.array([-1, -1, -1, 0, 0, 1, 1, 1]), 0, h - 1)
    cc = np.clip(c[:, None] + np.array([-1, 0, 1, -1, 1, -1, 0, 1]), 0, w - 1)
    ring = sub[rr, cc]
    hot = ring.max(axis=1) < HOT_RATIO * sub[r, c]
    n = int(hot.sum())
    if n == 0:
        return sub, 0
    out = sub.copy()
    out[r[hot], c[hot]] = np.median(ring[hot], axis=1)
    return out, n


def _width(sub, ob, level):
    """Standard deviations (pixels) along the major and minor axes of one object's pixels above ``level`` in
    its box, weighted by their values: sep's own moments are floored at 1/sqrt(2) px, which hides a hot pixel
    or a streak one pixel wide."""
    y0, y1, x0, x1 = int(ob["ymin"]), int(ob["ymax"]), int(ob["xmin"]), int(ob["xmax"])
    box = sub[y0:y1 + 1, x0:x1 + 1]
    wgt = np.where(box > level, box, 0.0)
    total = wgt.sum()
    if total <= 0:
        return 0.0, 0.0
    r = np.arange(y0, y1 + 1, dtype=np.float64)[:, None]
    c = np.arange(x0, x1 + 1, dtype=np.float64)[None, :]
    mr, mc = (wgt * r).sum() / total, (wgt * c).sum() / total
    crr = (wgt * (r - mr) ** 2).sum() / total
    ccc = (wgt * (c - mc) ** 2).sum() / total
    crc = (wgt * (r - mr) * (c - mc)).sum() / total
    half, root = (crr + ccc) / 2.0, float(np.sqrt(((crr - ccc) / 2.0) ** 2 + crc ** 2))
    return float(np.sqrt(half + root)), float(np.sqrt(max(half - root, 0.0)))


def _empty(bkg, rejected=0, off=0.0, scale=1.0):
    z = np.zeros(0)
    return FoundStars(z, z, z, z, np.zeros(0, bool), float(bkg.globalback) * scale + off,
                      float(bkg.globalrms) * scale, rejected)


def find_stars(image, **settings):
    """:meth:`StarFinder.find` with ``settings``."""
    return StarFinder(**settings).find(image)


def find_in_files(paths, finder, progress=None, first=None, checksum=True, psf=False):
    """(images, found): every image of ``paths`` read (:func:`~starsieve.images.read.read_image`; ``first``
    the first of them if it is read already) and its stars (:class:`FoundStars`) by ``finder``; the images
    must share one size (one camera). ``psf``: each :class:`ImageInfo` also holds its PSF's width
    (:func:`~starsieve.images.psf.psf_sigma_px`)."""
    images, found = [], []
    for k, p in enumerate(paths):
        im = first if k == 0 and first is not None else read_image(p, checksum=checksum)
        if images and (im.width, im.height) != (images[0].width, images[0].height):
            raise StarsieveError(f"{p}: {im.width} x {im.height} pixels, but {images[0].path} is "
                                 f"{images[0].width} x {images[0].height}: give the images of one camera")
        found.append(finder.find(im))
        images.append(ImageInfo.of(im, psf_sigma_px(im.pixels, found[-1]) if psf else None))
        if progress:
            progress(1, len(paths), "images: stars")
    return images, found


@dataclass(frozen=True)
class ImageInfo:
    """What a run keeps of an image once its stars are found: path, size, checksum (None if not asked) and
    its PSF's sigma in pixels (None if not asked or not measured)."""
    path: str
    width: int
    height: int
    sha256: str | None
    psf_sigma_px: float | None = None

    @classmethod
    def of(cls, image, psf_sigma_px=None):
        return cls(image.path, image.width, image.height, image.sha256, psf_sigma_px)

    def record(self):
        return {"image": Path(self.path).name, "width_px": self.width, "height_px": self.height,
                "sha256": self.sha256}
