"""The on-board database, as the C core reads it and the Python matcher searches it: the records' unit vectors
stored as 2^30-scaled integers, every pair of records between two angles keyed by their exact integer dot
product with its integer k-vector (Mortari's range search), and the fewest stars an image may hold. The image
writer (io/export/image.py) lays these out (docs/image_format.md); the matcher (identify/matcher.py) and the
verification tier (screening/verification_tier.py) take them from here."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .sky.geometry import chord_for_angle

__all__ = ["VECTOR_SCALE", "KEY_SCALE", "MIN_STARS", "PAIRS_PER_BIN", "PairTable", "angle_key", "pair_section_size",
           "FLIGHT_FILE"]

VECTOR_SCALE = 2 ** 30  # a record's unit vector, each component times this, rounded: 0.2 mas
KEY_SCALE = 2 ** 60  # a pair's key: the exact integer dot product of its two records' 2^30-scaled vectors
PAIRS_PER_BIN = 16  # the k-vector's bins hold this many pairs on average
MIN_STARS = 4  # the reader refuses fewer: no pattern can be made
FLIGHT_FILE = "flight.img"  # the flight image a build made for a range of cameras (--fov-max) writes beside its catalog


def _align8(n):
    return (n + 7) // 8 * 8


def _key_range(d_min_deg, d_max_deg):
    """(key_min, key_max): the keys 2^60 cos(angle) of a pair section's angle range, outward-rounded."""
    return (int(np.floor(np.cos(np.radians(d_max_deg)) * KEY_SCALE)),
            int(np.ceil(np.cos(np.radians(d_min_deg)) * KEY_SCALE)))


def _kvector_shape(n_pairs, key_min, key_max):
    """(width, bins) of the k-vector over ``n_pairs`` keys in [key_min, key_max]: about PAIRS_PER_BIN pairs a
    bin, bins x width covering every key."""
    bins = max(1, n_pairs // PAIRS_PER_BIN)
    width = max(1, -(-(key_max - key_min + 1) // bins))
    return width, (key_max - key_min) // width + 1


def _pairs(q, d_min_deg, d_max_deg):
    """(i, j, key, key_min, key_max) of every record pair with angle in [d_min, d_max], by key descending
    (angle ascending), ties by (i, j); keys are the exact int64 dot products of the records."""
    from scipy.spatial import cKDTree

    key_min, key_max = _key_range(d_min_deg, d_max_deg)
    v = q / VECTOR_SCALE
    pairs = cKDTree(v).query_pairs(chord_for_angle(min(d_max_deg * 1.001 + 1e-6, 180.0)), output_type="ndarray")
    pairs = np.sort(pairs, axis=1).astype(np.int64) if len(pairs) else np.zeros((0, 2), np.int64)
    key = (q[pairs[:, 0]] * q[pairs[:, 1]]).sum(axis=1)  # < 3 * 2^60: exact in int64
    keep = (key >= key_min) & (key <= key_max)
    i, j, key = pairs[keep, 0], pairs[keep, 1], key[keep]
    order = np.lexsort((j, i, -key))
    return i[order], j[order], key[order], key_min, key_max


@dataclass(frozen=True)
class PairTable:
    """Every pair of records between two angles, by key (the exact integer dot product of the records' stored
    vectors) descending, and its integer k-vector: the one pair database of the image's pair section and of
    the Python matcher (``identify.matcher.PairCatalog``). Bin b holds the keys with (key_max - key) // width
    = b; ``kvec[b]`` is the first pair of bin b or after it."""

    i: np.ndarray
    j: np.ndarray
    key: np.ndarray
    key_min: int
    key_max: int
    width: int
    bins: int
    kvec: np.ndarray

    @classmethod
    def of(cls, q, d_min_deg, d_max_deg):
        """The table of records ``q`` (int, n x 3, the stored 2^30-scaled vectors)."""
        i, j, key, key_min, key_max = _pairs(q, d_min_deg, d_max_deg)
        width, bins = _kvector_shape(int(i.size), key_min, key_max)
        kvec = np.searchsorted((key_max - key) // width, np.arange(bins + 1), side="left")
        return cls(i, j, key, key_min, key_max, width, bins, kvec)

    def window(self, lo_deg, hi_deg):
        """The pairs [first, last) the k-vector gives for angles in [lo, hi] (0 <= lo <= hi <= 180): a superset
        of them in angle order, as the C core's ss_image_pair_range gives it."""
        k_hi = self.key_max if lo_deg <= 0.0 else min(self.key_max, angle_key(lo_deg, up=True) + 1)
        k_lo = self.key_min if hi_deg >= 180.0 else max(self.key_min, angle_key(hi_deg, up=False) - 1)
        if k_lo > k_hi:
            return 0, 0
        return int(self.kvec[(self.key_max - k_hi) // self.width]), int(self.kvec[(self.key_max - k_lo) // self.width + 1])


def angle_key(deg, up):
    """The key 2^60 cos(angle), rounded up or down (as ss_image_pair_range's angle_key)."""
    k = math.cos(math.radians(deg)) * KEY_SCALE
    return int(math.ceil(k) if up else math.floor(k))


def pair_section_size(n_stars, n_pairs, d_min_deg, d_max_deg):
    """Bytes of the pair section (its pair table, the padding, its k-vector) that ``pair_section_bytes`` writes
    for ``n_pairs`` pairs of ``n_stars`` records between those angles: the flight size of a pair database, the
    one figure every report gives (``evaluation.visibility.pair_database``)."""
    _, bins = _kvector_shape(n_pairs, *_key_range(d_min_deg, d_max_deg))
    rec = 4 if n_stars <= 65536 else 8
    return _align8(rec * n_pairs) + 4 * (bins + 1)


