"""Sky partitions to compare the seed-001 mesh with, each as locate + cell areas.

Every partition here answers two questions: which cell holds each unit
vector (:meth:`locate`, int64 ids in ``0 .. n_cells-1``) and the exact
spherical area of every cell (:meth:`areas`, steradians, summing to 4 pi).

- :class:`SeedMesh`: the octahedral lat/lon mesh of seed 001 (the C core).
- :class:`RaDecGrid`: an equal-angle RA x Dec grid (seed 001 cites 40 x 20).
- :class:`InscribedCube`: the six faces of a cube, each an N x N grid
  uniform in the gnomonic tangent plane.
- :class:`HTM`: the octahedron refined by great-circle edge midpoints
  (the Hierarchical Triangular Mesh).
- :class:`HEALPix`: through healpy (nested), when it is installed.
"""

from __future__ import annotations

import importlib.util

import numpy as np

from .geometry import unit_to_radec
from .mesh import Mesh

__all__ = ["SeedMesh", "RaDecGrid", "InscribedCube", "HTM", "HEALPix", "healpix_available"]


class SeedMesh:
    """The seed-001 mesh at ``level``: 8 * 4**(level-1) cells."""

    family = "seed mesh"

    def __init__(self, level):
        self.mesh = Mesh(level)
        self.name = f"seed L{level}"
        self.n_cells = self.mesh.n_cells

    def locate(self, xyz):
        ra, dec = unit_to_radec(xyz)
        return self.mesh.locate(ra, dec)

    def areas(self):
        return self.mesh.area(np.arange(self.n_cells))


class RaDecGrid:
    """``n_ra`` x ``n_dec`` cells of equal RA and Dec width."""

    family = "RA/Dec grid"

    def __init__(self, n_ra=40, n_dec=20):
        self.n_ra, self.n_dec = int(n_ra), int(n_dec)
        self.name = f"grid {self.n_ra}x{self.n_dec}"
        self.n_cells = self.n_ra * self.n_dec

    def locate(self, xyz):
        ra, dec = unit_to_radec(xyz)
        i = np.minimum((ra / 360.0 * self.n_ra).astype(np.int64), self.n_ra - 1)
        j = np.minimum(((dec + 90.0) / 180.0 * self.n_dec).astype(np.int64), self.n_dec - 1)
        return j * self.n_ra + i

    def areas(self):
        edges = np.radians(np.linspace(-90.0, 90.0, self.n_dec + 1))
        band = 2.0 * np.pi / self.n_ra * np.diff(np.sin(edges))
        return np.repeat(band, self.n_ra)


class InscribedCube:
    """Six cube faces, each ``n`` x ``n`` cells uniform in the tangent plane."""

    family = "inscribed cube"

    def __init__(self, n):
        self.n = int(n)
        self.name = f"cube 6x{self.n}x{self.n}"
        self.n_cells = 6 * self.n * self.n

    def locate(self, xyz):
        xyz = np.asarray(xyz, dtype=np.float64)
        axis = np.argmax(np.abs(xyz), axis=1)
        rows = np.arange(len(xyz))
        major = xyz[rows, axis]
        face = 2 * axis + (major < 0)
        u = xyz[rows, (axis + 1) % 3] / np.abs(major)
        v = xyz[rows, (axis + 2) % 3] / np.abs(major)
        i = np.clip(((u + 1.0) / 2.0 * self.n).astype(np.int64), 0, self.n - 1)
        j = np.clip(((v + 1.0) / 2.0 * self.n).astype(np.int64), 0, self.n - 1)
        return (face * self.n + j) * self.n + i

    def areas(self):
        # area of the gnomonic rectangle [x1, x2] x [y1, y2] on a unit-distance
        # face: F(x2, y2) - F(x1, y2) - F(x2, y1) + F(x1, y1), F = atan(xy / sqrt(1 + x^2 + y^2))
        t = np.linspace(-1.0, 1.0, self.n + 1)
        x, y = np.meshgrid(t, t)
        f = np.arctan(x * y / np.sqrt(1.0 + x * x + y * y))
        face = f[1:, 1:] - f[1:, :-1] - f[:-1, 1:] + f[:-1, :-1]  # [j, i]
        return np.tile(face.ravel(), 6)


def _normalise(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# the octahedron's faces, counter-clockwise seen from outside
_OCTA = np.array([
    [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 0], [-1, 0, 0], [0, 0, 1]],
    [[-1, 0, 0], [0, -1, 0], [0, 0, 1]], [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
    [[1, 0, 0], [0, 0, -1], [0, 1, 0]], [[0, 1, 0], [0, 0, -1], [-1, 0, 0]],
    [[-1, 0, 0], [0, 0, -1], [0, -1, 0]], [[0, -1, 0], [0, 0, -1], [1, 0, 0]],
], dtype=np.float64)


def _children(tri):
    """The four children of triangles (k, 3, 3), in id order 4 * parent + c."""
    v0, v1, v2 = tri[:, 0], tri[:, 1], tri[:, 2]
    w0, w1, w2 = _normalise(v1 + v2), _normalise(v0 + v2), _normalise(v0 + v1)
    kids = np.stack([np.stack([v0, w2, w1], 1), np.stack([v1, w0, w2], 1), np.stack([v2, w1, w0], 1),
                     np.stack([w0, w1, w2], 1)], axis=1)
    return kids.reshape(-1, 3, 3)


class HTM:
    """The octahedron refined ``depth`` times by great-circle edge midpoints: 8 * 4**depth trixels."""
    family = "HTM"

    def __init__(self, depth):
        self.depth = int(depth)
        self.name = f"HTM d{self.depth}"
        self.n_cells = 8 * 4 ** self.depth

    def _trixels(self):
        tri = _OCTA.copy()
        for _ in range(self.depth):
            tri = _children(tri)
        return tri

    def locate(self, xyz):
        p = np.asarray(xyz, dtype=np.float64)
        # base face: 0-3 north by RA quadrant, 4-7 south (as _OCTA lists them)
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        quad = np.select([(x > 0) & (y >= 0), (x <= 0) & (y > 0), (x < 0) & (y <= 0), (x >= 0) & (y < 0)],
                         [0, 1, 2, 3], 0)
        ids = (quad + 4 * (z < 0)).astype(np.int64)
        for normals in self._edge_normals():
            # a point is in corner child c when it is on the inner side of edge c
            side = np.einsum("ikj,ij->ik", normals[ids], p) >= 0
            child = np.where(side[:, 0], 0, np.where(side[:, 1], 1, np.where(side[:, 2], 2, 3)))
            ids = 4 * ids + child
        return ids

    def _edge_normals(self):
        """Per depth, the normals (k, 3, 3) of every trixel's three inner edges; computed once."""
        if not hasattr(self, "_normals"):
            tri, self._normals = _OCTA, []
            for _ in range(self.depth):
                v0, v1, v2 = tri[:, 0], tri[:, 1], tri[:, 2]
                w0, w1, w2 = _normalise(v1 + v2), _normalise(v0 + v2), _normalise(v0 + v1)
                self._normals.append(np.stack([np.cross(w2, w1), np.cross(w0, w2), np.cross(w1, w0)], axis=1))
                tri = _children(tri)
        return self._normals

    def areas(self):
        tri = self._trixels()
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        # spherical excess (Van Oosterom and Strackee)
        num = np.abs(np.einsum("ij,ij->i", a, np.cross(b, c)))
        den = 1.0 + np.einsum("ij,ij->i", a, b) + np.einsum("ij,ij->i", b, c) + np.einsum("ij,ij->i", c, a)
        return 2.0 * np.arctan2(num, den)


def healpix_available():
    return importlib.util.find_spec("healpy") is not None


class HEALPix:
    """HEALPix at ``nside`` (nested), through healpy: 12 * nside**2 equal-area pixels."""
    family = "HEALPix"

    def __init__(self, nside):
        import healpy

        self._hp = healpy
        self.nside = int(nside)
        self.name = f"HEALPix {self.nside}"
        self.n_cells = 12 * self.nside ** 2

    def locate(self, xyz):
        p = np.asarray(xyz, dtype=np.float64)
        return self._hp.vec2pix(self.nside, p[:, 0], p[:, 1], p[:, 2], nest=True).astype(np.int64)

    def areas(self):
        return np.full(self.n_cells, 4.0 * np.pi / self.n_cells)
