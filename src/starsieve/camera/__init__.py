"""The camera: one model from pixels to directions and back, its band and what it detects, and its file.

model.py  :class:`Camera` (detector, focal length, principal point, k1/k2, band, detection limit, centroid
          noise), the field <-> focal-length conversion (:func:`field_deg`, :func:`focal_px`), the lens
band.py   a catalog in a camera's band (its photometric system checked)
match.py  the one gated one-to-one match of centroids to projected stars, and the one RMS (per axis)
file.py   camera.json, read and written
"""

from .band import band_of, in_band, out_of_band, photometric_system
from .file import camera_document, camera_json_bytes, read_camera
from .match import match, one_to_one, rms_px
from .model import Camera, distort, field_deg, fields_as_share, focal_px, focal_range, undistort, widest_field_deg

__all__ = ["Camera", "field_deg", "fields_as_share", "focal_px", "focal_range", "widest_field_deg", "distort", "undistort", "match", "one_to_one", "rms_px",
           "read_camera", "camera_json_bytes", "camera_document", "in_band", "out_of_band", "band_of",
           "photometric_system"]
