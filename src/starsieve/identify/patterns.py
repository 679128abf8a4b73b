"""Four-star patterns keyed by their shape: the search that needs no scale.

A pattern is four navigation stars; its **key** is its shape alone: the six angles between its stars sorted,
the five smaller over the largest, each ratio in one of ``PATTERN_BINS`` bins, so a camera of any focal
length sees the same key (as tetra3 and astrometry.net key theirs). The **database** (:class:`PatternTable`,
built in memory when a solve starts and handed to the C core as ss_patterns; not yet in the flight image)
holds, for every field from ``fov_min_deg`` to ``fov_max_deg`` across, the patterns a camera of that field
is sure to see whole: at each scale (the fields ``SCALE_STEP`` apart from the narrowest to the widest) a
disk of radius ``DISK_FILL`` times the field's inscribed radius is centred on every point of a lattice
``LATTICE_SPACING`` disk radii apart, and every four of the disk's ``DISK_STARS`` brightest stars are a
pattern. The patterns sit in an open-addressing table of 2^bits slots (the fewest at most MAX_LOAD full), each
at or after its home slot (the key times 2^64 / phi, its top bits) with no empty slot between: the same
probe finds it in Python and in the C core.

The **query** (``identify.pattern_search``, ss_lis.c's pattern pass) takes every four of a frame's
brightest centroids, the interval each sorted ratio can take over the pass's focal range (the angles at its
two ends and middle) and the centroid noise, the bins of those intervals, and the table's patterns of those
keys: candidates whatever the scale, each checked for its shape, its correspondence, its handedness and its
scale before it is verified.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from .. import _core
from ..errors import StarsieveError
from ..sky.geometry import lattice_for_spacing, unit_to_radec

__all__ = ["EDGES", "PATTERN_BINS", "PatternTable", "pattern_scales", "home_slot", "pattern_key"]

PATTERN_BINS = 50  # bins of each ratio: 50^5 keys, below 2^32
DISK_STARS = 6  # the brightest stars of a disk its patterns are drawn from: C(6, 4) = 15 patterns a disk
DISK_FILL = _core.PAT_DISK_FILL  # a disk's radius over the field's inscribed radius (SS_PAT_DISK_FILL, 0.8: the
# flight image's reader bounds a table's patterns by it)
LATTICE_SPACING = 0.3  # the lattice's spacing over the disk's radius: a camera's centre is near a disk's
SCALE_STEP = 1.35  # one scale's field over the one before
EMPTY_KEY = 0xFFFFFFFF
HASH_MULT = 0x9E3779B97F4A7C15  # 2^64 / phi
_MASK64 = (1 << 64) - 1
_COMBOS = {m: np.array(list(combinations(range(m), 4)), np.int64) for m in range(4, DISK_STARS + 1)}


def pattern_scales(fov_min_deg, fov_max_deg):
    """The fields (deg across) the database is built at: from the narrowest, SCALE_STEP apart, and the widest."""
    out, s = [], float(fov_min_deg)
    while s < fov_max_deg * (1.0 - 1e-9):
        out.append(s)
        s *= SCALE_STEP
    out.append(float(fov_max_deg))
    return out


def pattern_key(bins):
    """The key of five ratio bins (b1 .. b5, the smallest ratio first): sum b_k B^k."""
    key = 0
    for k, b in enumerate(bins):
        key += int(b) * PATTERN_BINS ** k
    return key


#: The most of its slots a table fills: the fewest slots that stay under this (between 43% and 85% full).
#: The keys' multiplicative hash spreads them so that at 80% the longest run from a home slot is 40 slots on
#: the WIDE build's 421,935 patterns (24 at 40%): a lookup stays a few cache lines, and the flight image's
#: table is half what a table of twice the patterns' slots took (10.5 MB, not 21).
MAX_LOAD = 0.85


def home_slot(key, bits):
    """A key's home slot in a table of 2^bits slots: the top bits of key x 2^64 / phi (mod 2^64)."""
    return ((int(key) * HASH_MULT) & _MASK64) >> (64 - bits)


def _home_slots(keys, bits):
    k = np.asarray(keys, np.uint64)
    with np.errstate(over="ignore"):
        return ((k * np.uint64(HASH_MULT)) >> np.uint64(64 - bits)).astype(np.int64)


def sorted_ratios(angles):
    """(ratios, largest): the five smaller of six angles (rows) over the largest, ascending, and the largest."""
    a = np.sort(np.asarray(angles, float), axis=-1)
    return a[..., :5] / a[..., 5:6], a[..., 5]


def ratio_bins(ratios):
    return np.minimum(np.floor(ratios * PATTERN_BINS), PATTERN_BINS - 1).astype(np.int64)


EDGES = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))


def pattern_angles(xyz, quads):
    """The six angles (radians) of each pattern (rows of four star indices into ``xyz``), in EDGES order."""
    out = np.empty((len(quads), 6))
    for e, (a, b) in enumerate(EDGES):
        out[:, e] = np.arccos(np.clip(np.einsum("ij,ij->i", xyz[quads[:, a]], xyz[quads[:, b]]), -1.0, 1.0))
    return out


@dataclass(frozen=True)
class PatternTable:
    """The pattern database of records ``xyz`` (the image's decoded vectors, record order): ``stars`` (slots x
    4, ascending record indices, -1 where empty), ``keys`` (slots, EMPTY_KEY where empty), 2^``bits`` slots,
    the field range it serves, the largest angle of any pattern and the longest probe run."""

    stars: np.ndarray
    keys: np.ndarray
    bits: int
    patterns: int
    fov_min_deg: float
    fov_max_deg: float
    max_edge_deg: float
    longest_run: int
    ids: np.ndarray | None = None  # the records' catalog ids, when built from an image (of_image)

    @classmethod
    def of(cls, xyz, mag, fov_min_deg, fov_max_deg, aspect):
        """The database of stars ``xyz`` (unit vectors) of magnitudes ``mag``, for fields ``fov_min_deg`` ..
        ``fov_max_deg`` across whose height is ``aspect`` times their width."""
        from ..sky.mesh import MeshIndex

        if not (0.1 <= fov_min_deg <= fov_max_deg <= 90.0) or not 0.05 <= aspect <= 20.0:
            raise StarsieveError(f"patterns for fields {fov_min_deg:g} .. {fov_max_deg:g} deg (aspect {aspect:g}): "
                                 "need 0.1 <= the narrowest <= the widest <= 90 deg")
        xyz = np.ascontiguousarray(xyz, float)
        mag = np.asarray(mag, float)
        ra, dec = unit_to_radec(xyz)
        index = MeshIndex(ra, dec, radius_deg=DISK_FILL * 0.5 * fov_max_deg * min(1.0, aspect))
        quads = []
        for s in pattern_scales(fov_min_deg, fov_max_deg):
            rho = DISK_FILL * 0.5 * s * min(1.0, aspect)
            cra, cdec = lattice_for_spacing(LATTICE_SPACING * rho)
            offsets, idx = index.cone_batch(cra, cdec, rho)
            owner = np.repeat(np.arange(cra.size), np.diff(offsets))
            order = np.lexsort((idx, mag[idx], owner))  # each disk's stars brightest first (ties by record)
            idx, owner = idx[order], owner[order]
            rank = np.arange(idx.size) - np.repeat(offsets[:-1], np.diff(offsets))
            count = np.minimum(np.diff(offsets), DISK_STARS)
            top = np.full((cra.size, DISK_STARS), -1, np.int64)
            keep = rank < DISK_STARS
            top[owner[keep], rank[keep]] = idx[keep]
            for m, combos in _COMBOS.items():
                disks = np.flatnonzero(count == m)
                if disks.size:
                    quads.append(top[disks][:, combos].reshape(-1, 4))
        if not quads:
            raise StarsieveError(f"no field of {fov_min_deg:g} .. {fov_max_deg:g} deg holds four stars of this "
                                 "catalog: no pattern to search")
        quads = np.unique(np.sort(np.concatenate(quads), axis=1), axis=0)
        ratios, largest = sorted_ratios(pattern_angles(xyz, quads))
        keys = (ratio_bins(ratios) * (PATTERN_BINS ** np.arange(5))).sum(axis=1)
        n = len(quads)
        bits = max(4, int(math.ceil(math.log2(n / MAX_LOAD))))
        slots = 1 << bits
        order = np.lexsort((quads[:, 3], quads[:, 2], quads[:, 1], quads[:, 0], keys))  # by key, then stars
        quads, keys = quads[order], keys[order]
        home = _home_slots(keys, bits)
        by_home = np.argsort(home, kind="stable")  # placed in home order: each at its home or after the last
        pos = np.maximum.accumulate(home[by_home] - np.arange(n)) + np.arange(n)
        place = np.empty(n, np.int64)
        place[by_home] = pos
        table_stars = np.full((slots, 4), -1, np.int64)
        table_keys = np.full(slots, EMPTY_KEY, np.int64)
        inside = place < slots
        table_stars[place[inside]] = quads[inside]
        table_keys[place[inside]] = keys[inside]
        free = 0
        for k in np.flatnonzero(~inside)[np.argsort(place[~inside], kind="stable")]:  # past the end: wrap round
            while table_keys[free] != EMPTY_KEY:
                free += 1
            table_stars[free], table_keys[free], place[k] = quads[k], keys[k], free
            free += 1
        run = int(((place - home) % slots).max())
        return cls(table_stars, table_keys, bits, n, float(fov_min_deg), float(fov_max_deg),
                   float(np.degrees(largest.max())), run)

    @classmethod
    def of_image(cls, image, fov_min_deg, fov_max_deg, aspect):
        """The database of a catalog image's records (their decoded vectors and magnitudes, record order: the
        indices the C core reads), with the records' ids."""
        from dataclasses import replace

        from ..io.export.image import decode_image

        arrays = decode_image(image)[1]
        return replace(cls.of(arrays["xyz"], arrays["vmag"], fov_min_deg, fov_max_deg, aspect), ids=arrays["id"])

    @property
    def core_bytes(self):
        """The table's size as the C core holds it: 20 bytes a slot (a key and four records)."""
        return 20 << self.bits

    def table_bytes(self, order="="):
        """The 2^bits uint32 keys then the 4 x 2^bits uint32 records (an empty slot's: EMPTY_KEY), in byte
        ``order`` (numpy's: '=' native, '<' little-endian, the flight image's)."""
        keys = self.keys.astype(order + "u4")
        stars = np.where(self.stars < 0, EMPTY_KEY, self.stars).astype(order + "u4")
        return keys.tobytes() + stars.tobytes()

    def core_table(self):
        """The table as the C core takes it (ss_patterns, through the binding's image_handle): (its bytes in
        native order, bits, longest run, patterns, field range)."""
        return (self.table_bytes(), self.bits, self.longest_run, self.patterns, self.fov_min_deg, self.fov_max_deg)

    def lookup(self, key):
        """Slots holding ``key``, in probe order (from its home to the first empty slot)."""
        out = []
        mask = (1 << self.bits) - 1
        h = home_slot(key, self.bits)
        while self.keys[h] != EMPTY_KEY:
            if self.keys[h] == key:
                out.append(h)
            h = (h + 1) & mask
        return out
