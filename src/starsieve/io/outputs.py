"""Rendering results to bytes: the catalog CSV and deterministic JSON.

Everything is rendered before anything is written; :mod:`starsieve.io.rundir`
writes the bytes, whole or not at all.
"""

from __future__ import annotations

import hashlib
import io
import json

import numpy as np

__all__ = ["catalog_csv_bytes", "json_bytes", "sha256_bytes"]

_FORMATS = {
    "id": "{:d}", "ra_deg": "{:.8f}", "dec_deg": "{:.8f}", "vmag": "{:.3f}", "bv": "{:.3f}",
    "pm_ra_mas_per_yr": "{:.3f}", "pm_dec_mas_per_yr": "{:.3f}", "parallax_mas": "{:.3f}",
    "var_flag": "{:d}", "mult_flag": "{:d}",
}


def catalog_csv_bytes(catalog):
    """The catalog as CSV (header = starsieve column names; empty cell = unknown)."""
    cols = catalog.columns()
    formats = dict(_FORMATS)
    if np.isfinite(catalog.band_mag).any():  # a catalog built for a camera: its band magnitudes too
        formats["band_mag"] = "{:.3f}"
    buf = io.StringIO()
    buf.write(",".join(formats) + "\n")
    rendered = []
    for name, fmt in formats.items():
        arr = cols[name]
        if arr.dtype.kind == "f":
            rendered.append([fmt.format(x) if np.isfinite(x) else "" for x in arr.tolist()])
        else:
            rendered.append([fmt.format(x) for x in arr.tolist()])
    for row in zip(*rendered):
        buf.write(",".join(row) + "\n")
    return buf.getvalue().encode("ascii")


def json_bytes(obj):
    """Deterministic, human-readable JSON."""
    return (json.dumps(obj, indent=2, sort_keys=False, allow_nan=False) + "\n").encode("utf-8")


def sha256_bytes(data):
    return hashlib.sha256(data).hexdigest()
