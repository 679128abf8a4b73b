"""Writing results: the catalog CSV and JSON reports, all-or-nothing.

Files are rendered to bytes first and then written next to their final
names and renamed into place, so a failed run never leaves a half-written
output behind.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["catalog_csv_bytes", "json_bytes", "write_files", "sha256_bytes"]

_FORMATS = {
    "id": "{:d}", "ra_deg": "{:.8f}", "dec_deg": "{:.8f}", "vmag": "{:.3f}", "bv": "{:.3f}",
    "pm_ra_mas_per_yr": "{:.3f}", "pm_dec_mas_per_yr": "{:.3f}", "parallax_mas": "{:.3f}",
    "var_flag": "{:d}", "mult_flag": "{:d}",
}


def catalog_csv_bytes(catalog):
    """The catalog as CSV (header = starsieve column names; empty cell = unknown)."""
    cols = catalog.columns()
    buf = io.StringIO()
    buf.write(",".join(_FORMATS) + "\n")
    rendered = []
    for name, fmt in _FORMATS.items():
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


def write_files(directory, files):
    """Write ``files`` (name -> bytes) into ``directory`` atomically per file.

    Everything is rendered before this is called; each file goes to a
    temporary name in the same directory and is renamed over its final name.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    umask = os.umask(0)
    os.umask(umask)
    temps = []
    try:
        for name, data in files.items():
            fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=directory)
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            os.chmod(tmp, 0o666 & ~umask)  # as open() would have made it, not mkstemp's 0600
            temps.append((tmp, directory / name))
        for tmp, final in temps:
            os.replace(tmp, final)
    finally:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
