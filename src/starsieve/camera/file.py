"""camera.json: a camera on disk (format "starsieve camera", version 1), read and written.

Keys (every number finite; :data:`starsieve.io.schema.CAMERA` is the shape checked on reading):

- ``format``: "starsieve camera", ``version``: 1
- ``width_px``, ``height_px``: the detector
- ``focal_px``, ``principal_point_px`` [cx, cy], ``k1``, ``k2`` (:mod:`.model`), and ``sigma`` {each: its
  1-sigma uncertainty}; ``fov_x_deg``, ``fov_y_deg`` (pinhole, from the focal length)
- ``band``: {``system``, ``zero_point``, ``color_term``, ``mean_bv`` (the colour a star without one takes),
  and from a calibration ``sigma_zero_point``, ``sigma_color_term``, ``rms_mag``, ``stars``,
  ``stars_without_color``, ``stars_clipped``, ``detection_limit_note``}
- ``detection_limit_mag``, ``detection_width_mag``, ``centroid_noise_px``, and from a calibration
  ``psf_sigma_px`` (the stars' Gaussian width, which sets the close pairs it cannot tell apart)
- ``fit``: {``terms`` (the distortion terms fitted), ``rms_pinhole_px`` (the RMS residual per axis of the
  pinhole fit, before distortion), ``rms_px`` (after), ``matches``, ``images``, ``unsolved``}
- ``images``: per image {``image``, ``sha256``, ``ra_deg``, ``dec_deg``, ``roll_deg``, ``matches``,
  ``rms_px``}; ``catalog`` {``source``, ``sha256``, ``stars``}; ``versions``
- ``calibration``: the points the report draws: ``residuals`` {image, x, y, dx, dy} of every match,
  ``photometry`` {band_mag, inst_minus_v, bv}, ``detection`` {band_mag, found, bin_mag, bin_share}

A hand-written file needs only the model's keys; what a calibration adds is kept and written back.
"""

from __future__ import annotations

import json

from ..errors import StarsieveError
from ..io.readers._text import check_regular_file
from ..io.schema import CAMERA as CAMERA_SCHEMA, load_json
from .model import Camera, field_deg

__all__ = ["read_camera", "camera_document", "camera_json_bytes", "FORMAT", "VERSION", "MAX_BYTES"]

FORMAT, VERSION = "starsieve camera", 1
MAX_BYTES = 1 << 22
_BAND_MODEL = ("system", "zero_point", "color_term", "mean_bv")


def camera_document(camera):
    """The camera as camera.json holds it (module doc), without ``versions``: what a build records of the
    camera it was made for, and what its report draws."""
    doc = {"format": FORMAT, "version": VERSION, **camera.record()}
    cal = camera.calibration
    doc["band"] = {**doc["band"], **cal.get("band", {})}
    for key in ("sigma", "fit", "images", "catalog"):
        if key in cal:
            doc[key] = cal[key]
    if cal.get("points"):
        doc["calibration"] = cal["points"]
    return doc


def camera_json_bytes(camera, versions=None):
    doc = camera_document(camera)
    if versions:
        doc["versions"] = versions
    return (json.dumps(doc, indent=1, allow_nan=False) + "\n").encode()


def read_camera(path):
    """The :class:`~starsieve.camera.model.Camera` of a camera.json; a bad file is one error naming it, the key
    and the value: its size is checked before it is read, then its shape, then what the shape cannot say (a
    principal point off the detector, a lens that folds back on itself before the detector's corner,
    calibration points of unequal counts)."""
    path = check_regular_file(path, "a camera file (camera.json)")
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise StarsieveError(f"{path}: {size} bytes, more than the {MAX_BYTES} a camera file may have")
    with open(path, "rb") as f:
        data = f.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise StarsieveError(f"{path}: grew past {MAX_BYTES} bytes while read; not a camera file")
    doc = load_json(data, path, CAMERA_SCHEMA)
    w, h = int(doc["width_px"]), int(doc["height_px"])
    cx, cy = doc["principal_point_px"]
    if abs(cx) >= w / 2.0 or abs(cy) >= h / 2.0:
        raise StarsieveError(f"{path}: principal_point_px = {doc['principal_point_px']!r} lies on or off the {w} x {h} "
                             "pixel detector (it is measured from the image centre)")
    points = doc.get("calibration", {})
    for part, keys in (("residuals", ("image", "x", "y", "dx", "dy")), ("photometry", ("band_mag", "inst_minus_v", "bv")),
                       ("detection", ("band_mag", "found")), ("detection", ("bin_mag", "bin_share"))):
        counts = {len(points[part][k]) for k in keys} if points else {0}
        if len(counts) > 1:
            raise StarsieveError(f"{path}: calibration.{part}: {', '.join(keys)} hold different numbers of points")
    band = doc["band"]
    cal = {"band": {k: v for k, v in band.items() if k not in _BAND_MODEL},
           **{k: doc[k] for k in ("sigma", "fit", "images", "catalog") if k in doc},
           **({"points": points} if points else {})}
    try:
        camera = Camera(width_px=w, height_px=h, focal_px=float(doc["focal_px"]), cx_px=float(cx), cy_px=float(cy),
                      k1=float(doc["k1"]), k2=float(doc["k2"]), zero_point=float(band["zero_point"]),
                      color_term=float(band["color_term"]), system=band.get("system", "V, B-V"),
                      mean_color=float(band.get("mean_bv", 0.0)),
                      detection_limit_mag=float(doc["detection_limit_mag"]),
                      detection_width_mag=float(doc["detection_width_mag"]),
                      centroid_noise_px=float(doc["centroid_noise_px"]), psf_sigma_px=doc.get("psf_sigma_px"),
                      calibration=cal)
    except StarsieveError as exc:  # what the model refuses (a lens folding back, a field past 90 deg): named
        raise StarsieveError(f"{path}: {exc}") from None
    for key, pixels in (("fov_x_deg", w), ("fov_y_deg", h)):  # written from the focal length: they must agree
        if key in doc:
            own = field_deg(camera.focal_px, pixels)
            if abs(doc[key] - own) > 1e-6 + 1e-6 * own:
                raise StarsieveError(f"{path}: {key} = {doc[key]!r} contradicts focal_px = {camera.focal_px:g} over "
                                     f"{pixels} px, a field of {own:.6f} deg: leave {key} out, or make it agree")
    return camera
