"""Reader of CSV catalogs with a column mapping.

The first row is a header. ``columns`` maps starsieve's column names
(:data:`starsieve.catalog.COLUMNS`) to the file's header names; names not
mapped are looked up as themselves, so the ``catalog.csv`` that ``starsieve
build`` writes reads back without a mapping. Empty cells of optional columns
are unknown values (NaN, or 0 for flags); required columns (RA, Dec, V) must
be filled. A CSV file does not say the epoch of its positions: the caller
gives it (``epoch_yr``, the CLI's ``--source-epoch``).
"""

from __future__ import annotations

import hashlib
import io

import numpy as np

from ...catalog import COLUMNS, REQUIRED, Catalog
from ...errors import CatalogFormatError, StarsieveError
from ._text import MAX_ID, csv_table, open_text, parse_column, sha256_of

__all__ = ["read_csv", "read_csv_bytes", "parse_column_mapping"]

_RA_UNITS = {"deg": 1.0, "hours": 15.0}
_INT_RANGE = {"id": (0, MAX_ID), "var_flag": (0, 3), "mult_flag": (0, 1)}


def parse_column_mapping(text):
    """'ra_deg=RA,dec_deg=DE' -> {'ra_deg': 'RA', 'dec_deg': 'DE'}."""
    mapping = {}
    for item in filter(None, (t.strip() for t in (text or "").split(","))):
        ours, sep, theirs = item.partition("=")
        if not sep or ours not in COLUMNS or not theirs:
            raise StarsieveError(f"--columns: {item!r} is not NAME=HEADER with NAME one of {', '.join(COLUMNS)}")
        mapping[ours] = theirs
    return mapping


def _convert(values, path, rows, header, name, required):
    dtype, fill = COLUMNS[name]
    lo, hi = _INT_RANGE.get(name, (None, None))
    return parse_column(values, path, rows, header, dtype, required, None if dtype == np.float64 else fill, lo, hi)


def _read(f, path, columns, ra_unit, epoch_yr, source, sha256):
    if ra_unit not in _RA_UNITS:
        raise StarsieveError(f"ra_unit = {ra_unit!r} is not one of {', '.join(_RA_UNITS)}")
    if epoch_yr is None:
        raise StarsieveError(f"{path}: a CSV file does not give the epoch of its positions; say it with "
                             "--source-epoch (Julian years, e.g. 2000.0 or 1991.25)")
    mapping = dict(columns or {})

    def columns_of(header):
        """{name: column} of the header, refused (before any row is read) when it lacks a column asked for."""
        for name, theirs in mapping.items():
            if theirs not in header:
                raise CatalogFormatError(path, 1, "header", theirs,
                                         f"no column {theirs!r} for {name}; the header has: {', '.join(header)[:80]}")
        found = {name: header.index(mapping.get(name, name)) for name in COLUMNS if mapping.get(name, name) in header}
        for name in REQUIRED:
            if name not in found:
                raise CatalogFormatError(path, 1, "header", ",".join(header)[:60],
                                         f"no column for {name}; name one with --columns {name}=HEADER")
        return found

    header, records, rows = csv_table(f, path, "no header, no stars", check_header=columns_of)
    where = columns_of(header)
    data = {}
    fields = list(zip(*records)) if records else [()] * len(header)
    for name, j in where.items():
        data[name] = _convert(list(fields[j]), path, rows, header[j], name, name in REQUIRED or name == "id")
    if "ra_deg" in data:
        data["ra_deg"] = data["ra_deg"] * _RA_UNITS[ra_unit]
    return Catalog.from_columns(path, rows=rows, epoch_yr=float(epoch_yr), source=source or f"CSV: {path}",
                                source_sha256=sha256, **data)


def read_csv(path, columns=None, ra_unit="deg", epoch_yr=None, source=None):
    """Read a CSV catalog whose positions are at Julian epoch ``epoch_yr`` (required).

    ``ra_unit`` is 'deg' or 'hours' (Dec is always degrees). Raises
    :class:`CatalogFormatError` naming line, column and value for any value
    that does not parse or is not finite, :class:`StarsieveError` without an epoch.
    """
    with open_text(path) as f:
        return _read(f, path, columns, ra_unit, epoch_yr, source, sha256_of(path))


def read_csv_bytes(data, path, epoch_yr, source=None):
    """Read CSV held in memory (``path`` names it in messages), e.g. a verified build's catalog.csv."""
    f = io.StringIO(data.decode("latin-1"), newline="")
    return _read(f, path, None, "deg", epoch_yr, source or f"CSV: {path}", hashlib.sha256(data).hexdigest())
