"""The attitude convention, attitude from matched directions, and how far apart two attitudes are.

Attitude: the rotation matrix R takes ICRS vectors into the camera frame (rows: the camera's x, y and z
axes in ICRS; z the principal axis). Roll is the position angle of the camera's +y axis on the sky,
measured from north through east, as tetra3rs reports it (docs/conventions.md).
"""

from __future__ import annotations

import numpy as np

from ..sky.geometry import sensor_axes

__all__ = ["attitude_matrix", "boresight_roll", "wahba_svd", "rotation_angle_deg", "boresight_angle_deg"]


def attitude_matrix(ra_deg, dec_deg, roll_deg):
    """R (..., 3, 3), ICRS to camera, of boresights and rolls (roll: PA of +y, north through east)."""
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


def wahba_svd(body, reference, weights=None):
    """The rotation R minimising sum w |b - R r|^2 (Wahba's problem, by SVD; Markley 1988).

    ``body`` (n, 3) are camera-frame unit vectors, ``reference`` (n, 3) their
    ICRS catalog directions; R takes ICRS into the camera frame. n >= 2.
    """
    w = np.ones(len(body)) if weights is None else np.asarray(weights, float)
    B = (body * w[:, None]).T @ reference
    U, _, Vt = np.linalg.svd(B)
    d = np.linalg.det(U) * np.linalg.det(Vt)
    return U @ np.diag([1.0, 1.0, d]) @ Vt


def rotation_angle_deg(R1, R2):
    """The angle (deg) of the rotation between two attitudes: the whole attitude error, roll included.

    From |R1 - R2|_F = 2 sqrt(2) sin(angle / 2), which keeps its precision for small angles (the trace
    form loses it, and reads a slightly non-orthogonal matrix as no rotation at all)."""
    diff = np.linalg.norm(np.asarray(R1, float) - np.asarray(R2, float), axis=(-2, -1))
    return np.degrees(2.0 * np.arcsin(np.clip(diff / (2.0 * np.sqrt(2.0)), 0.0, 1.0)))


def boresight_angle_deg(R1, R2):
    """The angle (deg) between the boresights (the camera z axes) of two attitudes.

    atan2(|a x b|, a . b) of the normalised axes: exact for small angles, and a matrix given in single
    precision (as tetra3rs's is) does not read as no error at all."""
    a = np.asarray(R1, dtype=np.float64)[..., 2, :]
    b = np.asarray(R2, dtype=np.float64)[..., 2, :]
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1)))
