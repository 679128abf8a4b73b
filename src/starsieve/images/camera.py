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
from ..identify.distortion import distort, undistort
from ..io.readers._text import check_regular_file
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


def _finite(path, doc, key, lo, hi):
    v = doc.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
        raise StarsieveError(f"{path}: {key} = {v!r} is not a number in [{lo:g}, {hi:g}]")
    return float(v)


def read_camera(path):
    """A :class:`CameraModel` from a camera.json (see the module doc); a bad file is one error naming it and
    the field."""
    path = check_regular_file(path)
    data = path.read_bytes()[: MAX_BYTES + 1]
    if len(data) > MAX_BYTES:
        raise StarsieveError(f"{path}: more than {MAX_BYTES} bytes; not a camera file")

    def no_constant(name):
        raise StarsieveError(f"{path}: {name} is not a number a camera file may hold")

    try:
        doc = json.loads(data.decode("utf-8"), parse_constant=no_constant)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise StarsieveError(f"{path}: not JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise StarsieveError(f"{path}: not a starsieve camera file (format {str(doc.get('format'))[:40]!r})"
                             if isinstance(doc, dict) else f"{path}: not a starsieve camera file")
    if doc.get("version") != VERSION:
        raise StarsieveError(f"{path}: camera file version {doc.get('version')!r}; this starsieve reads {VERSION}")
    w = int(_finite(path, doc, "width_px", 16, 65536))
    h = int(_finite(path, doc, "height_px", 16, 65536))
    f = _finite(path, doc, "focal_px", 1.0, 1e7)
    pp = doc.get("principal_point_px")
    if not (isinstance(pp, list) and len(pp) == 2):
        raise StarsieveError(f"{path}: principal_point_px = {pp!r} is not [cx, cy]")
    cx, cy = (_finite(path, {"principal_point_px": v}, "principal_point_px", -w, w) for v in pp)
    k1, k2 = _finite(path, doc, "k1", -1.0, 1.0), _finite(path, doc, "k2", -10.0, 10.0)
    band = doc.get("band")
    if not isinstance(band, dict):
        raise StarsieveError(f"{path}: band = {band!r} is not an object")
    zp, c = _finite(path, band, "zero_point", -100.0, 100.0), _finite(path, band, "color_term", -5.0, 5.0)
    lim = _finite(path, doc, "detection_limit_mag", -2.0, 30.0)
    width = _finite(path, doc, "detection_width_mag", 0.0, 5.0)
    noise = _finite(path, doc, "centroid_noise_px", 0.0, 50.0)
    Camera(2.0 * math.degrees(math.atan(w / 2.0 / f)), w, h)  # the field a pinhole of it spans, checked
    sigma = doc.get("sigma", {})
    return CameraModel(w, h, f, cx, cy, k1, k2, sigma if isinstance(sigma, dict) else {}, zp, c,
                       {k: v for k, v in band.items() if k not in ("zero_point", "color_term")}, lim, width, noise,
                       doc.get("images", []), doc.get("catalog", {}), doc.get("fit", {}),
                       doc.get("calibration", {}) if isinstance(doc.get("calibration", {}), dict) else {})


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
