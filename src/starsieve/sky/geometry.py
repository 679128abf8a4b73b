"""Spherical geometry shared by the screening steps and the statistics.

Angles cross these functions in degrees unless the name says ``rad``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "MAX_ABS_RA_DEG",
    "radec_to_unit",
    "unit_to_radec",
    "random_boresights",
    "angular_separation_deg",
    "chord_for_angle",
    "in_rectangle",
    "sensor_axes",
    "fibonacci_lattice",
    "lattice_for_spacing",
]


#: SS_MAX_ABS_RA_DEG of the core: an RA past it is refused as NaN is (reduced modulo 360 it keeps no digit of
#: the angle meant: 1e300 deg is "RA 0" as much as anything)
MAX_ABS_RA_DEG = 1.0e9


def radec_to_unit(ra_deg, dec_deg):
    """Unit vectors, shape (..., 3), of RA/Dec in degrees."""
    ra = np.radians(np.asarray(ra_deg, dtype=np.float64))
    dec = np.radians(np.asarray(dec_deg, dtype=np.float64))
    cd = np.cos(dec)
    return np.stack([cd * np.cos(ra), cd * np.sin(ra), np.sin(dec)], axis=-1)


def unit_to_radec(xyz):
    """(ra_deg in [0, 360), dec_deg) of vectors of shape (..., 3); need not be unit."""
    xyz = np.asarray(xyz, dtype=np.float64)
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    ra = np.degrees(np.arctan2(y, x)) % 360.0
    ra = np.where(ra >= 360.0, 0.0, ra)  # -tiny % 360 rounds to 360.0
    dec = np.degrees(np.arctan2(z, np.hypot(x, y)))
    return ra, dec


def random_boresights(rng, m):
    """M boresights uniform on the sphere (seed 000, eq. 1-2).

    alpha ~ U[0, 2 pi), delta = arcsin(beta) with beta ~ U[-1, 1]. Returns
    (ra_deg, dec_deg), each of shape (m,). ``rng`` is a numpy Generator.
    Draws come in (alpha, beta) pairs, so the first k of m boresights are the
    k boresights of the same seed: a larger M extends a smaller one.
    """
    u = rng.random((int(m), 2))
    return u[:, 0] * 360.0, np.degrees(np.arcsin(u[:, 1] * 2.0 - 1.0))


def angular_separation_deg(ra1, dec1, ra2, dec2):
    """Great-circle separation in degrees (Vincenty form, stable at all angles)."""
    ra1, dec1, ra2, dec2 = (np.radians(np.asarray(a, dtype=np.float64)) for a in (ra1, dec1, ra2, dec2))
    dra = ra2 - ra1
    s1, c1, s2, c2 = np.sin(dec1), np.cos(dec1), np.sin(dec2), np.cos(dec2)
    num = np.hypot(c2 * np.sin(dra), c1 * s2 - s1 * c2 * np.cos(dra))
    den = s1 * s2 + c1 * c2 * np.cos(dra)
    return np.degrees(np.arctan2(num, den))


def chord_for_angle(angle_deg):
    """Euclidean chord between unit vectors separated by ``angle_deg``."""
    return 2.0 * np.sin(np.radians(angle_deg) / 2.0)


def sensor_axes(ra_deg, dec_deg, roll_deg):
    """Boresight b and detector axes (u, v) = the camera's (x, y) for each attitude, each (m, 3).

    The one roll convention of starsieve (docs/conventions.md), the camera's and tetra3rs's: at roll 0, u
    points east and v north; the roll is the position angle of v, from north through east. At a pole,
    where east is undefined, +y (RA 90) stands in.
    """
    a = np.radians(np.asarray(ra_deg, dtype=np.float64))
    d = np.radians(np.asarray(dec_deg, dtype=np.float64))
    r = np.radians(np.asarray(roll_deg, dtype=np.float64))
    b = np.stack([np.cos(d) * np.cos(a), np.cos(d) * np.sin(a), np.sin(d)], axis=-1)
    east = np.stack([-np.sin(a), np.cos(a), np.zeros_like(a)], axis=-1)
    north = np.cross(b, east)
    cr, sr = np.cos(r)[..., None], np.sin(r)[..., None]
    u = cr * east - sr * north
    v = sr * east + cr * north
    return b, u, v


def in_rectangle(star_xyz, b, u, v, half_x_deg, half_y_deg, margin=0.0):
    """Whether stars fall inside a gnomonic Fx x Fy field: the one test of the true field (the C core's
    ss_rect_inside is the same test).

    ``star_xyz`` (k, 3) and attitude vectors (k, 3, or (3,) for one attitude) are paired row by row (one star,
    one attitude). A star is inside when it lies in front of the sensor and its tangent-plane coordinates
    satisfy |x| <= tan(Fx/2), |y| <= tan(Fy/2). With a ``margin`` (a chord, > 0) the field is shrunk: every
    edge's half-space n . p <= -margin, the certificate's field inside every attitude of a cell.
    """
    def dots(a):
        return star_xyz @ a if np.ndim(a) == 1 else np.einsum("ij,ij->i", star_xyz, a)

    w, x, y = dots(b), dots(u), dots(v)
    if margin > 0.0:
        hx, hy = np.radians(half_x_deg), np.radians(half_y_deg)
        return (np.abs(x) * np.cos(hx) - w * np.sin(hx) <= -margin) & \
            (np.abs(y) * np.cos(hy) - w * np.sin(hy) <= -margin)
    tx, ty = np.tan(np.radians(half_x_deg)), np.tan(np.radians(half_y_deg))
    return (w > 0.0) & (np.abs(x) <= tx * w) & (np.abs(y) <= ty * w)


def fibonacci_lattice(n):
    """n nearly uniform directions: (ra_deg, dec_deg)."""
    k = np.arange(n) + 0.5
    dec = np.degrees(np.arcsin(1.0 - 2.0 * k / n))
    ra = (k * 180.0 * (3.0 - math.sqrt(5.0))) % 360.0
    return ra, dec


def lattice_for_spacing(spacing_deg):
    """A Fibonacci lattice whose points are about ``spacing_deg`` apart."""
    return fibonacci_lattice(max(1, int(round(41252.96 / spacing_deg ** 2))))
