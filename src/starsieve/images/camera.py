"""A calibrated camera: what ``starsieve calibrate`` finds from a camera's own night-sky images, and the
``camera.json`` file that carries it (format "starsieve camera", version 1).

Geometry: a direction whose pinhole image in focal-length units is u = (X/Z, Y/Z) lands at pixel
f u (1 + k1 r^2 + k2 r^4) + (cx, cy), r = |u|, pixels measured from the image centre, x right, y down
(the frame convention); (cx, cy) is the principal point's offset from the centre.

Brightness, in the camera's own band: a star's *band magnitude* is V + c (B-V), its instrument magnitude
-2.5 log10(flux in ADU) = zero point + band magnitude. With a camera, a build's --mag-limit and --pool-mag
are band magnitudes (like V for a star of B-V 0).

Detection: the band magnitude at which half the catalog stars in the field are found
(``detection_limit_mag``, with the width of the fall from all to none, P = Phi((limit - m) / width)), and
the centroid noise (the fit's RMS residual per axis).

camera.json (keys; every number finite):

- ``format``: "starsieve camera", ``version``: 1
- ``width_px``, ``height_px``: the detector
- ``focal_px``, ``principal_point_px`` [cx, cy], ``k1``, ``k2``, and ``sigma`` {each: its 1-sigma
  uncertainty}; ``fov_x_deg``, ``fov_y_deg`` (pinhole, from the focal length)
- ``band``: {``zero_point``, ``color_term``, ``sigma_zero_point``, ``sigma_color_term``, ``rms_mag``,
  ``stars``, ``stars_without_color`` (given the mean colour)}
- ``detection_limit_mag``, ``detection_width_mag``, ``centroid_noise_px``
- ``fit``: {``terms`` (the distortion terms fitted), ``rms_pinhole_px`` (the RMS residual per axis of the
  pinhole fit, before distortion), ``rms_px`` (after), ``matches``, ``images``, ``unsolved``}
- ``images``: per image {``image``, ``sha256``, ``ra_deg``, ``dec_deg``, ``roll_deg``, ``matches``,
  ``rms_px``}; ``catalog`` {``source``, ``sha256``, ``stars``}; ``versions``
- ``calibration``: the points the report draws: ``residuals`` {image, x, y, dx, dy} of every match,
  ``photometry`` {band_mag, inst_minus_v, bv}, ``detection`` {band_mag, found}
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import StarsieveError
from ..identify.camera import Camera
from ..identify.distortion import distort, one_to_one_out_to, undistort
from ..io.readers._text import check_regular_file
from ..io.schema import CAMERA as CAMERA_SCHEMA, load_json
from ..io.readers.gaia import GAIA_SOURCE

__all__ = ["CameraModel", "read_camera", "camera_json_bytes", "band_magnitudes", "in_band", "out_of_band",
           "photometric_system", "FORMAT", "VERSION"]

FORMAT, VERSION = "starsieve camera", 1
MAX_BYTES = 1 << 22


def band_magnitudes(vmag, bv, color_term, mean_bv):
    """Band magnitudes V + c (B-V) (G + c (BP-RP) for Gaia); a star without a colour takes ``mean_bv``."""
    bv = np.asarray(bv, float)
    return np.asarray(vmag, float) + color_term * np.where(np.isfinite(bv), bv, mean_bv)


@dataclass(frozen=True)
class CameraModel:
    """A calibrated camera (see the module doc)."""
    width_px: int
    height_px: int
    focal_px: float
    cx_px: float = 0.0
    cy_px: float = 0.0
    k1: float = 0.0
    k2: float = 0.0
    sigma: dict = field(default_factory=dict)
    zero_point: float = 0.0
    color_term: float = 0.0
    band: dict = field(default_factory=dict)
    detection_limit_mag: float = 6.0
    detection_width_mag: float = 0.2
    centroid_noise_px: float = 0.3
    images: list = field(default_factory=list)
    catalog: dict = field(default_factory=dict)
    fit: dict = field(default_factory=dict)
    calibration: dict = field(default_factory=dict)  # what the report draws of the fit (see calibrate)

    @property
    def pinhole(self):
        """The pinhole :class:`~starsieve.identify.camera.Camera` of this focal length and detector."""
        return Camera(self.fov_x_deg, int(self.width_px), int(self.height_px))

    @property
    def fov_x_deg(self):
        return 2.0 * math.degrees(math.atan(self.width_px / 2.0 / self.focal_px))

    @property
    def fov_y_deg(self):
        return 2.0 * math.degrees(math.atan(self.height_px / 2.0 / self.focal_px))

    def band_mag(self, vmag, bv, mean_bv=None):
        """Band magnitudes V + c (B-V) of stars; a star without a colour (NaN) takes ``mean_bv`` (the band
        fit's mean colour if None)."""
        fill = self.band.get("mean_bv", 0.0) if mean_bv is None else mean_bv
        return band_magnitudes(vmag, bv, self.color_term, fill)

    def project(self, u, v):
        """Pixels (origin at the image centre) of pinhole focal-plane coordinates."""
        ud, vd = distort(u, v, self.k1, self.k2)
        return self.focal_px * ud + self.cx_px, self.focal_px * vd + self.cy_px

    def to_pinhole(self, x, y):
        """Centroids (pixels) as the pinhole camera of this focal length, centred on the image, would see
        them: the principal point moved to the centre and the distortion taken out."""
        u, v = undistort((np.asarray(x, float) - self.cx_px) / self.focal_px,
                         (np.asarray(y, float) - self.cy_px) / self.focal_px, self.k1, self.k2)
        return self.focal_px * u, self.focal_px * v

    def record(self):
        s = self.sigma
        return {"format": FORMAT, "version": VERSION, "width_px": int(self.width_px), "height_px": int(self.height_px),
                "focal_px": round(self.focal_px, 4), "principal_point_px": [round(self.cx_px, 3), round(self.cy_px, 3)],
                "k1": round(self.k1, 6), "k2": round(self.k2, 6),
                "sigma": {k: round(float(v), 6) for k, v in s.items()},
                "fov_x_deg": round(self.fov_x_deg, 6), "fov_y_deg": round(self.fov_y_deg, 6),
                "band": {"zero_point": round(self.zero_point, 4), "color_term": round(self.color_term, 4),
                         **{k: v for k, v in self.band.items()}},
                "detection_limit_mag": round(self.detection_limit_mag, 3),
                "detection_width_mag": round(self.detection_width_mag, 3),
                "centroid_noise_px": round(self.centroid_noise_px, 4), "fit": self.fit, "images": self.images,
                "catalog": self.catalog, **({"calibration": self.calibration} if self.calibration else {})}


def camera_json_bytes(model, versions=None):
    doc = model.record()
    if versions:
        doc["versions"] = versions
    return (json.dumps(doc, indent=1, allow_nan=False) + "\n").encode()


def read_camera(path):
    """A :class:`CameraModel` from a camera.json (see the module doc and :data:`~starsieve.io.schema.CAMERA`);
    a bad file is one error naming it, the key and the value: its size is checked before it is read, then its
    shape, then what the shape cannot say (a principal point off the detector, a lens that folds back on
    itself before the detector's corner, calibration points of unequal counts)."""
    path = check_regular_file(path)
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise StarsieveError(f"{path}: {size} bytes, more than the {MAX_BYTES} a camera file may have")
    with open(path, "rb") as f:
        data = f.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise StarsieveError(f"{path}: grew past {MAX_BYTES} bytes while read; not a camera file")
    doc = load_json(data, path, CAMERA_SCHEMA)
    w, h, f = int(doc["width_px"]), int(doc["height_px"]), float(doc["focal_px"])
    cx, cy = (float(v) for v in doc["principal_point_px"])
    if abs(cx) > w / 2.0 or abs(cy) > h / 2.0:
        raise StarsieveError(f"{path}: principal_point_px = {doc['principal_point_px']!r} lies off the {w} x {h} "
                             "pixel detector (it is measured from the image centre)")
    k1, k2 = float(doc["k1"]), float(doc["k2"])
    corner = math.hypot(w / 2.0 + abs(cx), h / 2.0 + abs(cy)) / f
    if not one_to_one_out_to(k1, k2, corner):
        raise StarsieveError(f"{path}: k1 = {k1:g}, k2 = {k2:g}: the lens folds back before the detector's corner "
                             "(two directions would land on one pixel); not a camera's distortion")
    Camera(2.0 * math.degrees(math.atan(w / 2.0 / f)), w, h)  # the field a pinhole of it spans, checked
    band = doc["band"]
    cal = doc.get("calibration", {})
    for part, keys in (("residuals", ("image", "x", "y", "dx", "dy")), ("photometry", ("band_mag", "inst_minus_v", "bv")),
                       ("detection", ("band_mag", "found")), ("detection", ("bin_mag", "bin_share"))):
        counts = {len(cal[part][k]) for k in keys} if cal else {0}
        if len(counts) > 1:
            raise StarsieveError(f"{path}: calibration.{part}: {', '.join(keys)} hold different numbers of points")
    return CameraModel(w, h, f, cx, cy, k1, k2, dict(doc.get("sigma", {})), float(band["zero_point"]),
                       float(band["color_term"]), {k: v for k, v in band.items() if k not in ("zero_point", "color_term")},
                       float(doc["detection_limit_mag"]), float(doc["detection_width_mag"]),
                       float(doc["centroid_noise_px"]), doc.get("images", []), doc.get("catalog", {}),
                       doc.get("fit", {}), cal)


def in_band(catalog, model):
    """``catalog`` screened in a camera's band: its vmag the band magnitude V + c (B-V), its band_mag the V
    it had (swapped back by :func:`out_of_band`), so every step sorts and cuts by what the camera sees. The
    camera must have been calibrated in the catalog's photometric system; a Gaia star without BP-RP, where
    the band needs a colour, is an error (a Hipparcos star without B-V takes the mean colour)."""
    system = photometric_system(catalog)
    want = model.band.get("system", "V, B-V")
    if system != want:
        raise StarsieveError(f"the camera was calibrated in {want}, the catalog {catalog.source[:60]!r} is in "
                             f"{system}: calibrate the camera against this catalog")
    if system.startswith("G") and model.color_term != 0.0:
        bad = np.flatnonzero(~np.isfinite(catalog.bv))
        if bad.size:
            raise StarsieveError(f"{catalog.source[:80]}: star {int(catalog.id[bad[0]])} has no bp_rp, which the "
                                 f"camera's band (colour term {model.color_term:+.3f}) needs ({bad.size} such stars)")
    return catalog.replace(vmag=model.band_mag(catalog.vmag, catalog.bv), band_mag=catalog.vmag)


def photometric_system(catalog):
    return "G, BP-RP" if catalog.source.startswith(GAIA_SOURCE) else "V, B-V"


def out_of_band(catalog):
    return catalog.replace(vmag=catalog.band_mag, band_mag=catalog.vmag)
