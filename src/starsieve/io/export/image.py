"""The on-board catalog image: writer and decoder (format in docs/image_format.md).

The C core reads the image in place (``ss_image_open`` and the queries in
core/src/ss_image.c); this module writes it from a navigation catalog and
decodes it again for tests and ground tools. Little-endian throughout.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

from ... import _core
from ...errors import StarsieveError

__all__ = ["MAGIC", "VERSION", "HEADER_SIZE", "RECORD_SIZE", "VECTOR_SCALE", "image_bytes", "decode_image",
           "check_image", "image_queries"]

MAGIC = b"SSNAVIMG"
VERSION = 1
HEADER_SIZE = 160
RECORD_SIZE = 16
VECTOR_SCALE = 2 ** 30
_HEADER = struct.Struct("<8sHHIIIIHHIIII d fffff HH 32s 32s 16x")
_RECORD = np.dtype([("x", "<i4"), ("y", "<i4"), ("z", "<i4"), ("mag_milli", "<i2"), ("flags", "<u2")])
assert _HEADER.size == HEADER_SIZE and _RECORD.itemsize == RECORD_SIZE


def _align8(n):
    return (n + 7) // 8 * 8


def _ascii_name(name):
    """The source name as the header holds it: printable ASCII (others become '?'), NUL-padded to 32 bytes."""
    raw = bytes(c if 0x20 <= c <= 0x7E else 0x3F for c in str(name).encode("ascii", "replace")[:32])
    return raw.ljust(32, b"\0")


def image_bytes(catalog, sensor, level, source_sha256="", source_name=""):
    """The image of a navigation catalog for ``sensor`` on the mesh at ``level``.

    Positions are those of ``catalog`` (already at its epoch); each unit
    vector is stored as int32 components scaled by 2^30 (0.2 mas), the
    magnitude in millimagnitudes, the catalog id in a table of its own.
    Records are grouped by cell and sorted by (V, id) inside a cell.
    """
    n = len(catalog)
    xyz = catalog.unit_vectors()
    q = np.rint(xyz * VECTOR_SCALE).astype(np.int64)
    decoded = np.ascontiguousarray(q / VECTOR_SCALE)
    cells = np.empty(n, np.int64)
    _core.locate_vec(level, decoded, cells)  # the cell the reader will find for the stored vector
    mag = np.rint(catalog.vmag * 1000.0)
    if n and (not np.all(np.isfinite(mag)) or mag.min() < -32768 or mag.max() > 32767):
        raise StarsieveError("a magnitude outside [-32.768, 32.767] cannot be stored in the image")
    order = np.lexsort((catalog.id, catalog.vmag, cells))
    rec = np.zeros(n, _RECORD)
    rec["x"], rec["y"], rec["z"] = q[order, 0], q[order, 1], q[order, 2]
    rec["mag_milli"] = mag[order]
    rec["flags"] = (catalog.var_flag[order] != 0) * 1 + (catalog.mult_flag[order] != 0) * 2
    n_cells = 8 * 4 ** (level - 1)
    start = np.zeros(n_cells + 1, "<u4")
    np.cumsum(np.bincount(cells, minlength=n_cells), out=start[1:])
    off_cells = HEADER_SIZE
    off_stars = _align8(off_cells + 4 * (n_cells + 1))
    off_ids = _align8(off_stars + RECORD_SIZE * n)
    size = off_ids + 8 * n + 4
    digest = bytes.fromhex(source_sha256) if source_sha256 else b""
    header = _HEADER.pack(MAGIC, VERSION, 0xFEFF, HEADER_SIZE, size, n, n_cells, level, RECORD_SIZE, off_cells,
                          off_stars, off_ids, 0, float(catalog.epoch_yr), sensor.fov_x_deg, sensor.fov_y_deg,
                          sensor.mag_limit, sensor.min_sep_deg, sensor.circumscribed_radius_deg,
                          sensor.stars_per_fov, sensor.min_stars, digest.ljust(32, b"\0")[:32],
                          _ascii_name(source_name))
    body = bytearray(size - 4)
    body[:HEADER_SIZE] = header
    body[off_cells:off_cells + 4 * (n_cells + 1)] = start.tobytes()
    body[off_stars:off_stars + RECORD_SIZE * n] = rec.tobytes()
    body[off_ids:off_ids + 8 * n] = catalog.id[order].astype("<u8").tobytes()
    return bytes(body) + struct.pack("<I", zlib.crc32(body))


def check_image(data):
    """Run the C reader on ``data``: (status, message, header dict or None)."""
    return _core.image_open(bytes(data))


def decode_image(data):
    """Header dict and arrays of an image the C reader accepts.

    Returns (header, arrays) with arrays ``cell_start``, ``xyz`` (decoded
    vectors), ``vmag``, ``flags`` and ``id``, in record order. Raises
    :class:`StarsieveError` with the reader's reason for a bad image.
    """
    status, message, header = check_image(data)
    if status != 0:
        raise StarsieveError(f"bad catalog image: {message} (status {status})")
    f = _HEADER.unpack_from(data, 0)
    n, n_cells, off_cells, off_stars, off_ids = f[5], f[6], f[9], f[10], f[11]
    rec = np.frombuffer(data, _RECORD, n, off_stars)
    arrays = {
        "cell_start": np.frombuffer(data, "<u4", n_cells + 1, off_cells).astype(np.int64),
        "xyz": np.stack([rec["x"], rec["y"], rec["z"]], axis=1) / VECTOR_SCALE,
        "vmag": rec["mag_milli"] / 1000.0,
        "flags": rec["flags"].astype(np.int64),
        "id": np.frombuffer(data, "<u8", n, off_ids).astype(np.int64),
    }
    header = dict(header, source_sha256=header["source_sha256"].hex(),
                  source_name=header["source_name"].decode("ascii", "backslashreplace"),
                  bytes_per_star=round((len(data) - HEADER_SIZE - 4) / max(n, 1), 2))
    return header, arrays


def image_queries(data, ra_deg, dec_deg, radius_deg, n_brightest=0):
    """The C core's queries on an image: (offsets, record indices) per centre.

    ``n_brightest`` = 0 lists every record in each cap (ascending); n > 0
    gives the n brightest, brightest first.
    """
    ra = np.ascontiguousarray(ra_deg, dtype=np.float64)
    dec = np.ascontiguousarray(dec_deg, dtype=np.float64)
    offsets = np.empty(ra.size + 1, np.int64)
    n = _HEADER.unpack_from(data, 0)[5]
    if n_brightest:
        cap = ra.size * int(n_brightest) + 1
    else:  # twice the mean cone, grown if a batch does not fit
        cap = int(ra.size * (n * (1 - np.cos(np.radians(radius_deg))) + 16)) + 1
    while True:
        out = np.empty(cap, np.int64)
        try:
            used = _core.image_query(bytes(data), ra, dec, float(radius_deg), int(n_brightest), offsets, out)
            return offsets, out[:used]
        except _core.CoreError as exc:
            if "too small" not in str(exc) or n_brightest:
                raise
            cap *= 2
