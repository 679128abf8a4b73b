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
from ...sky.geometry import unit_to_radec
from ...sky.mesh import MeshIndex
from ...sky.mesh import n_cells as mesh_n_cells
from ...onboard import MIN_STARS, VECTOR_SCALE, PairTable, pair_section_size

__all__ = ["MAGIC", "VERSION", "HEADER_SIZE", "HEADER_SIZE_V2", "HEADER_SIZE_V3", "RECORD_SIZE", "image_bytes", "decode_image", "check_image", "image_queries", "pair_section_bytes",
           "cap_section_bytes"]

MAGIC = b"SSNAVIMG"
VERSION = 1  # without a pair section; VERSION_PAIRS with one
VERSION_PAIRS = 2
VERSION_CAPS = 3  # version 2 with a cell-cap section
HEADER_SIZE = 160
HEADER_SIZE_V2 = 224
HEADER_SIZE_V3 = 288
RECORD_SIZE = 16
_HEADER = struct.Struct("<8sHHIIIIHHIIII d fffff HH 32s 32s 16x")
_RECORD = np.dtype([("x", "<i4"), ("y", "<i4"), ("z", "<i4"), ("mag_milli", "<i2"), ("flags", "<u2")])
_PAIR_HEADER = struct.Struct("<IIHHII ff I qqq 8x")
_CAP_HEADER = struct.Struct("<IIII HH f 40x")
assert _HEADER.size == HEADER_SIZE and _RECORD.itemsize == RECORD_SIZE
assert HEADER_SIZE + _PAIR_HEADER.size == HEADER_SIZE_V2 and HEADER_SIZE_V2 + _CAP_HEADER.size == HEADER_SIZE_V3


def _align8(n):
    return (n + 7) // 8 * 8


def _ascii_name(name):
    """The source name as the header holds it: printable ASCII (others become '?'), NUL-padded to 32 bytes."""
    raw = bytes(c if 0x20 <= c <= 0x7E else 0x3F for c in str(name).encode("ascii", "replace")[:32])
    return raw.ljust(32, b"\0")


def image_size(n_stars, level, pairs=None, n_pairs=0):
    """Bytes of the image ``image_bytes`` writes for ``n_stars`` records at ``level``, with the pair section of
    ``n_pairs`` pairs over ``pairs`` = (d_min, d_max) when given (no cell caps): its size known without
    writing it."""
    head = HEADER_SIZE if pairs is None else HEADER_SIZE_V2
    body = _align8(head + 4 * (mesh_n_cells(level) + 1)) + (RECORD_SIZE + 8) * n_stars
    return body + (0 if pairs is None else pair_section_size(n_stars, n_pairs, *pairs)) + 4


def pair_section_bytes(q, n, d_min_deg, d_max_deg, offset):
    """(header fields, table bytes) of the pair section for records ``q`` (int, n x 3), its tables
    starting at ``offset`` (8-aligned): pairs (u16 i, u16 j when n <= 65536, else u32) then the k-vector."""
    t = PairTable.of(q, d_min_deg, d_max_deg)
    i, j, key_min, key_max, width, bins = t.i, t.j, t.key_min, t.key_max, t.width, t.bins
    n_pairs = int(i.size)
    rec = 4 if n <= 65536 else 8
    table = np.empty((n_pairs, 2), "<u2" if rec == 4 else "<u4")
    table[:, 0], table[:, 1] = i, j
    kvec = t.kvec.astype("<u4")
    off_k = _align8(offset + rec * n_pairs)
    body = bytearray(off_k - offset + 4 * (bins + 1))
    body[:rec * n_pairs] = table.tobytes()
    body[off_k - offset:] = kvec.tobytes()
    fields = _PAIR_HEADER.pack(offset, n_pairs, rec, 0, off_k, bins, d_min_deg, d_max_deg, 0, key_min, key_max,
                               width)
    return fields, bytes(body)


def cap_section_bytes(decoded, radius_deg, level, offset):
    """(header fields, table bytes) of the cell-cap section for records ``decoded`` (unit vectors, record
    order), its tables starting at ``offset`` (8-aligned): for every cell of ``level`` the records
    within ``radius_deg`` plus the cell's radius of its centre, ascending (u16 when there are at most
    65,536 records, else u32), after the offsets of the lists."""
    n = len(decoded)
    n_cells = mesh_n_cells(level)
    start = np.zeros(n_cells + 1, np.int64)
    entries = np.zeros(0, np.int64)
    if n:
        ra, dec = unit_to_radec(decoded)
        index = MeshIndex(ra, dec, radius_deg=radius_deg)
        if index.prepare_caps(radius_deg, level=level) is None:
            raise StarsieveError(f"cell caps at level {level} for {radius_deg} deg do not fit")
        start, star = index.caps.start, index.caps.star
        owner = np.repeat(np.arange(n_cells), np.diff(start))
        entries = star[np.lexsort((star, owner))].astype(np.int64)  # each list ascending
    rec = 2 if n <= 65536 else 4
    off_entries = _align8(offset + 4 * (n_cells + 1))
    body = bytearray(off_entries - offset + rec * entries.size)
    body[:4 * (n_cells + 1)] = start.astype("<u4").tobytes()
    body[off_entries - offset:] = entries.astype("<u2" if rec == 2 else "<u4").tobytes()
    fields = _CAP_HEADER.pack(offset, off_entries, n_cells, int(entries.size), level, rec, radius_deg)
    return fields, bytes(body)


def image_bytes(catalog, sensor, level, source_sha256="", source_name="", pairs=None, caps=None):
    """The image of a navigation catalog for ``sensor`` on the mesh at ``level``.

    Positions are those of ``catalog`` (already at its epoch); each unit
    vector is stored as int32 components scaled by 2^30 (0.2 mas), the
    magnitude in millimagnitudes, the catalog id in a table of its own.
    Records are grouped by cell and sorted by (V, id) inside a cell.
    ``pairs`` = (d_min_deg, d_max_deg) writes format version 2 with the pair
    section: every pair of records that far apart, by angle, with its
    k-vector; None writes version 1. ``caps`` = a mesh level adds the cell-cap
    section (version 3, with ``pairs``): per cell of that level the records a
    cone of the field's circumscribed radius (as the header stores it) centred
    in it can hold.
    """
    if caps is not None and pairs is None:
        raise StarsieveError("the cell-cap section comes with the pair section (format version 3): give pairs too")
    n = len(catalog)
    if n < MIN_STARS:
        raise StarsieveError(f"an image needs {MIN_STARS} stars at least (a pattern's worth); this catalog has {n}")
    ids, counts = np.unique(catalog.id, return_counts=True)
    if (counts > 1).any():
        raise StarsieveError(f"an image names each star once; id {int(ids[counts > 1][0])} is "
                             f"{int(counts.max())} entries of this catalog")
    xyz = catalog.unit_vectors()
    q = np.rint(xyz * VECTOR_SCALE).astype(np.int64)
    decoded = np.ascontiguousarray(q / VECTOR_SCALE)
    cells = np.empty(n, np.int64)
    _core.locate_vec(level, decoded, cells)  # the cell the reader will find for the stored vector
    mag = np.rint(catalog.sensor_mag * 1000.0)
    if n and (not np.all(np.isfinite(mag)) or mag.min() < -32768 or mag.max() > 32767):
        raise StarsieveError("a magnitude outside [-32.768, 32.767] cannot be stored in the image")
    order = np.lexsort((catalog.id, mag, cells))  # by the magnitude as stored (the reader checks this order)
    rec = np.zeros(n, _RECORD)
    rec["x"], rec["y"], rec["z"] = q[order, 0], q[order, 1], q[order, 2]
    rec["mag_milli"] = mag[order]
    rec["flags"] = (catalog.var_flag[order] != 0) * 1 + (catalog.mult_flag[order] != 0) * 2
    n_cells = mesh_n_cells(level)
    start = np.zeros(n_cells + 1, "<u4")
    np.cumsum(np.bincount(cells, minlength=n_cells), out=start[1:])
    head = HEADER_SIZE if pairs is None else (HEADER_SIZE_V2 if caps is None else HEADER_SIZE_V3)
    off_cells = head
    off_stars = _align8(off_cells + 4 * (n_cells + 1))
    off_ids = _align8(off_stars + RECORD_SIZE * n)
    size = off_ids + 8 * n + 4
    section = b""
    if pairs is not None:
        d_min, d_max = (float(x) for x in pairs)
        if not (0.0 <= d_min < d_max <= 180.0) or not np.float32(d_min) < np.float32(d_max) or d_max < 1e-6:
            raise StarsieveError(f"pairs = ({d_min:g}, {d_max:g}): need 0 <= d_min < d_max <= 180 deg, d_max at "
                                 "least 1e-6 deg and the two apart in single precision (the header's)")
        pair_fields, section = pair_section_bytes(q[order], n, d_min, d_max, _align8(off_ids + 8 * n))
        size = _align8(off_ids + 8 * n) + len(section) + 4
    if caps is not None:
        at_caps = _align8(size - 4)
        radius = float(np.float32(sensor.circumscribed_radius_deg))  # the query radius the header holds
        cap_fields, cap_section = cap_section_bytes(decoded[order], radius, int(caps), at_caps)
        size = at_caps + len(cap_section) + 4
    if size >= 1 << 32:
        raise StarsieveError(f"the image would take {size} bytes, more than its u32 size field can say")
    digest = bytes.fromhex(source_sha256) if source_sha256 else b""
    version = VERSION if pairs is None else (VERSION_PAIRS if caps is None else VERSION_CAPS)
    header = _HEADER.pack(MAGIC, version, 0xFEFF, head, size, n, n_cells, level, RECORD_SIZE, off_cells,
                          off_stars, off_ids, 0, float(catalog.epoch_yr), sensor.fov_x_deg, sensor.fov_y_deg,
                          sensor.mag_limit, sensor.min_sep_deg, sensor.circumscribed_radius_deg,
                          sensor.stars_per_fov, sensor.min_stars, digest.ljust(32, b"\0")[:32],
                          _ascii_name(source_name))
    body = bytearray(size - 4)
    body[:HEADER_SIZE] = header
    if pairs is not None:
        body[HEADER_SIZE:HEADER_SIZE_V2] = pair_fields
        at = _align8(off_ids + 8 * n)
        body[at:at + len(section)] = section
    if caps is not None:
        body[HEADER_SIZE_V2:HEADER_SIZE_V3] = cap_fields
        body[at_caps:at_caps + len(cap_section)] = cap_section
    body[off_cells:off_cells + 4 * (n_cells + 1)] = start.tobytes()
    body[off_stars:off_stars + RECORD_SIZE * n] = rec.tobytes()
    body[off_ids:off_ids + 8 * n] = catalog.id[order].astype("<u8").tobytes()
    data = bytes(body) + struct.pack("<I", zlib.crc32(body))
    status, message, _ = check_image(data)  # what the reader would refuse is never written
    if status != 0:
        raise StarsieveError(f"this catalog makes an image the C reader refuses: {message}")
    return data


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
    if f[1] >= VERSION_PAIRS:
        p = _PAIR_HEADER.unpack_from(data, HEADER_SIZE)
        off_pairs, n_pairs, rec_size, off_k, bins = p[0], p[1], p[2], p[4], p[5]
        table = np.frombuffer(data, "<u2" if rec_size == 4 else "<u4", 2 * n_pairs, off_pairs).reshape(-1, 2)
        arrays["pairs"] = table.astype(np.int64)
        arrays["kvector"] = np.frombuffer(data, "<u4", bins + 1, off_k).astype(np.int64)
    if f[1] >= VERSION_CAPS:
        off_start, off_entries, n_cap_cells, entries, _, rec_size, _ = _CAP_HEADER.unpack_from(data, HEADER_SIZE_V2)
        arrays["cap_start"] = np.frombuffer(data, "<u4", n_cap_cells + 1, off_start).astype(np.int64)
        arrays["cap_entries"] = np.frombuffer(data, "<u2" if rec_size == 2 else "<u4", entries,
                                              off_entries).astype(np.int64)
    header = dict(header, source_sha256=header["source_sha256"].hex(),
                  source_name=header["source_name"].decode("ascii", "backslashreplace"),
                  bytes_per_star=round((len(data) - HEADER_SIZE - 4) / max(n, 1), 2))
    return header, arrays


def image_queries(data, ra_deg, dec_deg, radius_deg, n_brightest=0, caps=False):
    """The C core's queries on an image: (offsets, record indices) per centre.

    ``n_brightest`` = 0 lists every record in each cap (ascending); n > 0
    gives the n brightest, brightest first. ``caps`` lists through a version-3
    image's cell caps (``ss_image_caps_cone``) instead of the mesh.
    """
    if caps and n_brightest:
        raise StarsieveError("the cell caps list cones; ask the mesh for the brightest")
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
            used = _core.image_query(bytes(data), ra, dec, float(radius_deg), -1 if caps else int(n_brightest),
                                     offsets, out)
            return offsets, out[:used]
        except _core.CoreError as exc:
            if "too small" not in str(exc) or n_brightest:
                what = "an image without a cell-cap section, or a radius past its" if caps else "the query"
                raise StarsieveError(f"image query at radius {radius_deg!r}: {exc} ({what})") from None
            cap *= 2
