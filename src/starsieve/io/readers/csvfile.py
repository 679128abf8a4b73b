"""Reader of CSV catalogs with a column mapping.

The first row is a header. ``columns`` maps starsieve's column names
(:data:`starsieve.catalog.COLUMNS`) to the file's header names; names not
mapped are looked up as themselves, so the ``catalog.csv`` that ``starsieve
build`` writes reads back without a mapping. Empty cells of optional columns
are unknown values (NaN, or 0 for flags); required columns (RA, Dec, V) must
be filled.
"""

from __future__ import annotations

import csv

import numpy as np

from ...catalog import COLUMNS, REQUIRED, Catalog
from ...errors import CatalogFormatError, StarsieveError
from ._text import open_text, sha256_of

__all__ = ["read_csv", "parse_column_mapping"]

_RA_UNITS = {"deg": 1.0, "hours": 15.0}


def parse_column_mapping(text):
    """'ra_deg=RA,dec_deg=DE' -> {'ra_deg': 'RA', 'dec_deg': 'DE'}."""
    mapping = {}
    for item in filter(None, (t.strip() for t in (text or "").split(","))):
        ours, sep, theirs = item.partition("=")
        if not sep or ours not in COLUMNS or not theirs:
            raise StarsieveError(f"column mapping {item!r} is not NAME=HEADER with NAME one of {', '.join(COLUMNS)}")
        mapping[ours] = theirs
    return mapping


def _convert(values, path, rows, header, name, required):
    dtype, fill = COLUMNS[name]
    out = np.empty(len(values), dtype=np.float64)
    for i, s in enumerate(values):
        s = s.strip()
        if not s:
            if required:
                raise CatalogFormatError(path, rows[i], header, s, "required value is missing")
            out[i] = np.nan if dtype == np.float64 else fill
            continue
        try:
            out[i] = float(s)
        except ValueError:
            raise CatalogFormatError(path, rows[i], header, s, "not a number") from None
        if dtype != np.float64 and out[i] != int(out[i]):
            raise CatalogFormatError(path, rows[i], header, s, "not an integer")
    return out


def read_csv(path, columns=None, ra_unit="deg", epoch_yr=2000.0, source=None):
    """Read a CSV catalog.

    ``ra_unit`` is 'deg' or 'hours' (Dec is always degrees). ``epoch_yr`` is
    the Julian epoch of the positions. Raises :class:`CatalogFormatError`
    naming line, column and value for any value that does not parse.
    """
    if ra_unit not in _RA_UNITS:
        raise StarsieveError(f"ra_unit = {ra_unit!r} is not one of {', '.join(_RA_UNITS)}")
    mapping = dict(columns or {})
    with open_text(path) as f:
        reader = csv.reader(f)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise CatalogFormatError(path, 1, "header", "", "file is empty") from None
        records, rows = [], []
        for row in reader:
            if not row or (len(row) == 1 and not row[0].strip()):
                continue
            if len(row) != len(header):
                raise CatalogFormatError(path, reader.line_num, "record", ",".join(row)[:40],
                                         f"has {len(row)} fields, the header has {len(header)}")
            records.append(row)
            rows.append(reader.line_num)
    where = {name: header.index(mapping.get(name, name)) for name in COLUMNS if mapping.get(name, name) in header}
    for name, theirs in mapping.items():
        if theirs not in header:
            raise CatalogFormatError(path, 1, "header", theirs, f"column for {name} not found in the header")
    for name in REQUIRED:
        if name not in where:
            raise CatalogFormatError(path, 1, "header", ",".join(header)[:60],
                                     f"no column for {name}; map one with {name}=HEADER")
    data = {}
    for name, j in where.items():
        values = [r[j] for r in records]
        data[name] = _convert(values, path, rows, header[j], name, name in REQUIRED or name == "id")
    if "ra_deg" in data:
        data["ra_deg"] = data["ra_deg"] * _RA_UNITS[ra_unit]
    return Catalog.from_columns(path, rows=rows, epoch_yr=float(epoch_yr), source=source or f"CSV: {path}",
                                source_sha256=sha256_of(path), **data)
