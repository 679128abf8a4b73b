"""The pinhole camera of a star sensor and the attitude convention.

Frame axes (tetra3rs's): z along the boresight, x right, y down, right-handed;
pixel origin at the image centre. A direction d in the camera frame lands at
x = f d_x / d_z, y = f d_y / d_z pixels, with the focal length
f = (W / 2) / tan(FX / 2) in pixels (square pixels: FY follows from H).

Attitude: the rotation matrix R takes ICRS vectors into the camera frame
(rows: the camera's x, y and z axes in ICRS). Roll is the position angle of
the camera's +y axis on the sky, measured from north through east, as
tetra3rs reports it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..sky.geometry import sensor_axes

__all__ = ["Camera", "attitude_matrix", "boresight_roll"]


MAX_PIXEL_DEG = 0.5  # SS_LIS_MAX_PIXEL_DEG of the C core: the coarsest pixel a search runs on
MAX_FIELD_DEG = 120.0  # SS_LIS_MAX_FIELD_DEG: the widest diagonal


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: field ``fov_x_deg`` across ``width_px`` pixels, ``height_px`` pixels high."""

    fov_x_deg: float = 15.0
    width_px: int = 1024
    height_px: int = 1024

    def __post_init__(self):
        if not (isinstance(self.fov_x_deg, (int, float)) and math.isfinite(self.fov_x_deg)
                and 0.1 <= self.fov_x_deg <= 90.0):
            raise ParameterError(f"fov_x_deg = {self.fov_x_deg!r} is out of range [0.1, 90]")
        for name in ("width_px", "height_px"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or not 16 <= v <= 65536:
                raise ParameterError(f"{name} = {v!r} is out of range [16, 65536]")

    @classmethod
    def for_field(cls, fov_x_deg, fov_y_deg, width_px=1024, height_px=None):
        """The camera of an FX x FY field on ``width_px`` pixels (height from the aspect, unless given)."""
        for name, v in (("fov_x_deg", fov_x_deg), ("fov_y_deg", fov_y_deg)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.1 <= v <= 90.0):
                raise ParameterError(f"{name} = {v!r} is out of range [0.1, 90]")
        if height_px is None:
            ratio = math.tan(math.radians(fov_y_deg) / 2) / math.tan(math.radians(fov_x_deg) / 2)
            height_px = int(round(width_px * ratio))
        return cls(float(fov_x_deg), int(width_px), int(height_px))

    def check_search_range(self, tolerance_px):
        """Refuse a camera the lost-in-space search cannot run on (the C core's bound, ss_identify_lis): a pixel
        coarser than MAX_PIXEL_DEG, a diagonal wider than MAX_FIELD_DEG, or an angle tolerance of more than
        1 deg; past them every pair window holds most pairs, work without a use."""
        pixel = math.degrees(math.atan(1.0 / self.focal_px))
        field = 2.0 * math.degrees(math.atan(math.hypot(self.width_px, self.height_px) / 2.0 / self.focal_px))
        tol = math.degrees(tolerance_px / self.focal_px)
        for what, value, most in (("a pixel", pixel, MAX_PIXEL_DEG), ("the diagonal", field, MAX_FIELD_DEG),
                                  ("the angle tolerance", tol, 1.0)):
            if not value <= most:
                raise ParameterError(f"camera {self.fov_x_deg:g} deg across {self.width_px} x {self.height_px} px: "
                                     f"{what} spans {value:.3g} deg, more than the {most:g} a search runs on")

    @property
    def focal_px(self):
        return (self.width_px / 2.0) / math.tan(math.radians(self.fov_x_deg) / 2.0)

    @property
    def fov_y_deg(self):
        return math.degrees(2.0 * math.atan((self.height_px / 2.0) / self.focal_px))

    @property
    def radius_deg(self):
        """Circumscribed radius: the largest angle from the boresight to a pixel."""
        return math.degrees(math.atan(math.hypot(self.width_px, self.height_px) / 2.0 / self.focal_px))

    def project(self, d_cam, focal_px=None, margin_px=0.0):
        """Pixels (x, y) of camera-frame directions (n, 3), and whether each lands on the detector
        (grown by ``margin_px`` on every side)."""
        f = self.focal_px if focal_px is None else focal_px
        z = d_cam[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            x = f * d_cam[:, 0] / z
            y = f * d_cam[:, 1] / z
        on = (z > 0) & (np.abs(x) <= self.width_px / 2.0 + margin_px) & (np.abs(y) <= self.height_px / 2.0 + margin_px)
        return x, y, on

    def directions(self, x_px, y_px, focal_px=None):
        """Unit camera-frame vectors (n, 3) of pixel positions."""
        f = self.focal_px if focal_px is None else focal_px
        d = np.stack([np.asarray(x_px, float) / f, np.asarray(y_px, float) / f, np.ones(np.size(x_px))], axis=1)
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def record(self):
        return {"fov_x_deg": self.fov_x_deg, "fov_y_deg": round(self.fov_y_deg, 6), "width_px": self.width_px,
                "height_px": self.height_px, "focal_px": round(self.focal_px, 6)}


def attitude_matrix(ra_deg, dec_deg, roll_deg):
    """R (…, 3, 3), ICRS to camera, of boresights and rolls (roll: PA of +y, north through east)."""
    b, x, y = sensor_axes(ra_deg, dec_deg, roll_deg)  # x = u, y = v: the one roll convention
    return np.stack([x, y, b], axis=-2)


def boresight_roll(R):
    """(ra_deg, dec_deg, roll_deg) of an ICRS-to-camera rotation (inverse of :func:`attitude_matrix`)."""
    R = np.asarray(R, dtype=np.float64)
    b, y = R[..., 2, :], R[..., 1, :]
    ra = np.degrees(np.arctan2(b[..., 1], b[..., 0])) % 360.0
    dec = np.degrees(np.arcsin(np.clip(b[..., 2], -1.0, 1.0)))
    a = np.radians(ra)
    east = np.stack([-np.sin(a), np.cos(a), np.zeros_like(a)], axis=-1)
    north = np.cross(b, east)
    roll = np.degrees(np.arctan2(np.sum(y * east, axis=-1), np.sum(y * north, axis=-1))) % 360.0
    return ra, dec, roll
