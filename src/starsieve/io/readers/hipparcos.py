"""Reader of the Hipparcos main catalogue, CDS I/239 ``hip_main.dat``."""

from __future__ import annotations

import gzip
import zlib

import numpy as np

from ...catalog import Catalog
from ...errors import CatalogFormatError
from ._text import check_regular_file, lines, open_text, parse_column, parse_int, sha256_of

__all__ = ["read_hipparcos", "HIPPARCOS_EPOCH_YR"]

HIPPARCOS_EPOCH_YR = 1991.25
N_FIELDS = 78  # H0 (the letter H) .. H77
RECORD = 450  # bytes of a record as CDS distributes the file
_MAX_FIXED = 1 << 28  # bytes read at once by the fixed-width path (the catalogue: 53 MB)
# field index -> name used in messages (the catalogue's labels) of the fields read as numbers
_F = {1: "HIP", 5: "Vmag", 8: "RAdeg", 9: "DEdeg", 11: "Plx", 12: "pmRA", 13: "pmDE", 37: "B-V"}


def read_hipparcos(path):
    """Read ``hip_main.dat`` (plain or gzip) into a Catalog at epoch J1991.25.

    Entries without an astrometric solution (blank H8/H9; 263 in the
    catalogue) or without a V magnitude (blank H5; one entry) are documented
    gaps: they are skipped and counted in ``Catalog.notes``. Anything else
    that does not parse, or reads as NaN or infinity, raises
    :class:`CatalogFormatError` naming line, field and value.
    """
    fast = _read_fixed_width(path)
    if fast is not None:
        return fast
    return _read_lines(path)


def _catalog(path, rows, columns, var, mult, no_astrometry, no_vmag):
    notes = []
    if no_astrometry:
        notes.append({"kind": "no_astrometry", "count": len(no_astrometry),
                      "message": f"{len(no_astrometry)} entries without an astrometric solution (blank RAdeg/DEdeg) "
                                 "were skipped", "ids": no_astrometry})
    if no_vmag:
        notes.append({"kind": "no_vmag", "count": len(no_vmag),
                      "message": f"{len(no_vmag)} entries without a V magnitude were skipped", "ids": no_vmag})
    return Catalog.from_columns(
        path, rows=rows, **columns, var_flag=var, mult_flag=mult, epoch_yr=HIPPARCOS_EPOCH_YR,
        source=f"Hipparcos main catalogue (ESA 1997, CDS I/239): {path}", source_sha256=sha256_of(path),
        notes=tuple(notes),
    )


def _read_fixed_width(path):
    """The catalogue as CDS writes it, every record 450 bytes with its separators in the same columns,
    read a column at a time; None when the file is not that, or when any value would need the line
    reader's verdict (which then names it)."""
    try:
        check_regular_file(path)
        with open(path, "rb") as f:
            data = f.read(_MAX_FIXED)
        if data[:2] == b"\x1f\x8b":
            data = gzip.decompress(data)  # whole, in one call: no line reader's chunks
    except (OSError, EOFError, zlib.error, gzip.BadGzipFile):
        return None
    if not data or len(data) >= _MAX_FIXED or len(data) % (RECORD + 1):
        return None
    a = np.frombuffer(data, np.uint8).reshape(-1, RECORD + 1)
    bar = np.flatnonzero(a[0] == ord("|"))
    # every record: 'H' first, a newline last, and its separators where the first record has them and
    # nowhere else (as many in the file as those columns hold)
    if a[0, 0] != ord("H") or bar.size != N_FIELDS - 1 or (a[:, RECORD] != ord("\n")).any() \
            or (a[:, 0] != ord("H")).any() or np.count_nonzero(a == ord("|")) != a.shape[0] * bar.size \
            or (a[:, bar] != ord("|")).any():
        return None
    edges = np.concatenate([[-1], bar, [RECORD]])

    def field(k):
        return a[:, edges[k] + 1:edges[k + 1]]

    def blank(k):
        return (field(k) == ord(" ")).all(axis=1)

    def numbers(k, rows, dtype=np.float64, required=True):
        text = np.ascontiguousarray(field(k)[rows]).view(f"S{edges[k + 1] - edges[k] - 1}").ravel()
        out = np.full(text.size, np.nan if dtype == np.float64 else 0, dtype)
        empty = blank(k)[rows]
        if empty.any() and required:
            raise _Slow
        try:
            got = text[~empty].astype(dtype)
        except (ValueError, OverflowError):
            raise _Slow from None
        if dtype == np.float64 and not np.isfinite(got).all():
            raise _Slow
        out[~empty] = got
        return out

    try:
        no_astro = blank(8) | blank(9)
        no_v = ~no_astro & blank(5)
        keep = ~no_astro & ~no_v
        var = field(6)
        if var.shape[1] != 1 or not np.isin(var[keep, 0], np.frombuffer(b" 123", np.uint8)).all():
            raise _Slow
        hip = numbers(1, np.arange(len(a)), np.int64)
        if (hip < 1).any():
            raise _Slow
        columns = {"id": hip[keep], "ra_deg": numbers(8, keep), "dec_deg": numbers(9, keep),
                   "vmag": numbers(5, keep), "bv": numbers(37, keep, required=False),
                   "pm_ra_mas_per_yr": numbers(12, keep, required=False),
                   "pm_dec_mas_per_yr": numbers(13, keep, required=False),
                   "parallax_mas": numbers(11, keep, required=False)}
    except _Slow:
        return None
    var_flag = np.where(var[keep, 0] == ord(" "), 0, var[keep, 0].astype(np.int64) - ord("0"))
    mult = (~blank(59)[keep]).astype(np.int64)
    rows = (np.flatnonzero(keep) + 1).tolist()
    return _catalog(path, rows, columns, var_flag, mult, hip[no_astro].tolist(), hip[no_v].tolist())


class _Slow(Exception):
    """A value the fixed-width path leaves to the line reader."""


def _read_lines(path):
    """The catalogue line by line: any layout of its 78 fields, and an error naming the line, field and
    value of anything that does not parse."""
    raw = {k: [] for k in _F}  # kept entries' text by field index; converted a column at a time
    var, mult, rows = [], [], []
    no_astrometry, no_vmag = [], []
    try:
        with open_text(path) as f:
            for lineno, line in lines(f, path):
                if not line.strip():
                    continue
                h = line.rstrip("\r\n").split("|")
                if len(h) != N_FIELDS or h[0] != "H":
                    raise CatalogFormatError(path, lineno, "record", line[:40],
                                             f"expected {N_FIELDS} '|'-separated fields starting with 'H', "
                                             f"found {len(h)}")
                if not h[8].strip() or not h[9].strip():
                    no_astrometry.append(parse_int(h[1], path, lineno, "H1 (HIP)", lo=1))
                    continue
                if not h[5].strip():
                    no_vmag.append(parse_int(h[1], path, lineno, "H1 (HIP)", lo=1))
                    continue
                v = h[6].strip()
                if v not in ("", "1", "2", "3"):
                    raise CatalogFormatError(path, lineno, "H6 (VarFlag)", v, "must be blank, 1, 2 or 3")
                for k, col in raw.items():
                    col.append(h[k])
                var.append(int(v or 0))
                mult.append(1 if h[59].strip() else 0)
                rows.append(lineno)
    except (OSError, EOFError, zlib.error, gzip.BadGzipFile) as exc:
        raise CatalogFormatError(path, None, "file", "", f"cannot be read: {exc}") from None

    def col(k, **kw):
        return parse_column(raw[k], path, rows, f"H{k} ({_F[k]})", **kw)

    columns = {"id": col(1, dtype=np.int64, lo=1), "ra_deg": col(8), "dec_deg": col(9), "vmag": col(5),
               "bv": col(37, required=False), "pm_ra_mas_per_yr": col(12, required=False),
               "pm_dec_mas_per_yr": col(13, required=False), "parallax_mas": col(11, required=False)}
    return _catalog(path, rows, columns, var, mult, no_astrometry, no_vmag)
