"""Statistics of a catalog as a sensor sees it. They read results, never change them.

Stars per field are counted over boresights independent of those used to
build the catalog, in three shapes: the circumscribed circle, the inscribed
circle and the true Fx x Fy rectangle at a uniformly random roll.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .fields import FieldIndex
from ..sky.geometry import chord_for_angle, in_rectangle, sensor_axes

__all__ = ["field_counts", "summarize_counts", "stars_around", "pair_database", "PERCENTILES", "W_THRESHOLD"]

PERCENTILES = (1, 5, 25, 50, 75, 95, 99)
W_THRESHOLD = 31  # seed 000's W: share of fields with fewer than 31 stars
CHUNK = 65536


def field_counts(catalog, sensor, ra_deg, dec_deg, roll_deg):
    """Stars per field for each attitude: dict shape -> int64 counts.

    Shapes: 'circumscribed', 'inscribed', 'rectangle' (for a circular sensor
    the rectangle is its circle).
    """
    index = FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=sensor.circumscribed_radius_deg)
    xyz = catalog.unit_vectors()
    out = {"circumscribed": [], "inscribed": [], "rectangle": []}
    for lo in range(0, len(ra_deg), CHUNK):
        sl = slice(lo, min(lo + CHUNK, len(ra_deg)))
        offsets, idx = index.cone_batch(ra_deg[sl], dec_deg[sl], sensor.circumscribed_radius_deg)
        counts = np.diff(offsets)
        out["circumscribed"].append(counts)
        out["inscribed"].append(index.count_batch(ra_deg[sl], dec_deg[sl], sensor.inscribed_radius_deg))
        if sensor.shape == "circle":
            out["rectangle"].append(counts)
            continue
        b, u, v = sensor_axes(ra_deg[sl], dec_deg[sl], roll_deg[sl])
        owner = np.repeat(np.arange(counts.size), counts)
        inside = in_rectangle(xyz[idx], b[owner], u[owner], v[owner], sensor.fov_x_deg / 2, sensor.fov_y_deg / 2)
        out["rectangle"].append(np.bincount(owner[inside], minlength=counts.size))
    return {k: np.concatenate(v) if v else np.zeros(0, np.int64) for k, v in out.items()}


def summarize_counts(counts, k_max, min_stars=None):
    """min, max, mode, mean, sd, percentiles, share below 31 and P(count >= k), k = 1..k_max."""
    counts = np.asarray(counts, dtype=np.int64)
    hist = np.bincount(counts)
    n = counts.size
    summary = {
        "fields": int(n),
        "min": int(counts.min()),
        "max": int(counts.max()),
        "mode": int(np.argmax(hist)),
        "mean": round(float(counts.mean()), 4),
        "sd": round(float(counts.std()), 4),
        "percentiles": {str(p): float(np.percentile(counts, p)) for p in PERCENTILES},
        "share_below_31": round(float(np.count_nonzero(counts < W_THRESHOLD) / n), 6),
        "p_at_least": {str(k): round(float(np.count_nonzero(counts >= k) / n), 6) for k in range(1, k_max + 1)},
    }
    if min_stars is not None:
        summary["p_at_least_min_stars"] = round(float(np.count_nonzero(counts >= min_stars) / n), 6)
    return summary


def stars_around(catalog, sensor, ra_deg, dec_deg, roll_deg=0.0):
    """Stars of one field (seed 000 Table 2): indices in the circumscribed circle and the rectangle."""
    index = FieldIndex(catalog.ra_deg, catalog.dec_deg)
    _, circ = index.cone_batch([ra_deg], [dec_deg], sensor.circumscribed_radius_deg)
    b, u, v = sensor_axes(np.array([ra_deg]), np.array([dec_deg]), np.array([roll_deg]))
    xyz = catalog.unit_vectors()[circ]
    n = circ.size
    if sensor.shape == "circle":
        rect = circ
    else:
        rect = circ[in_rectangle(xyz, np.repeat(b, n, 0), np.repeat(u, n, 0), np.repeat(v, n, 0),
                                 sensor.fov_x_deg / 2, sensor.fov_y_deg / 2)]
    return {"circumscribed": circ, "rectangle": rect}


def pair_database(catalog, sensor, bytes_per_angle=4):
    """Entries of a pair (k-vector) database: star pairs closer than the field's diagonal.

    Each entry holds two star indices (2 bytes each up to 65535 stars, else 4)
    and the angle (``bytes_per_angle``). Returns entries, bytes per entry, bytes.
    """
    n = len(catalog)
    if n < 2:
        entries = 0
    else:
        tree = cKDTree(catalog.unit_vectors())
        entries = int((tree.count_neighbors(tree, chord_for_angle(sensor.diagonal_deg)) - n) // 2)
    per = 2 * (2 if n <= 65535 else 4) + bytes_per_angle
    return {"radius_deg": sensor.diagonal_deg, "entries": entries, "bytes_per_entry": per, "bytes": entries * per}
