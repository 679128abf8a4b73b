"""What every text reader shares: opening plain or gzip files safely, bounded lines, numbers that
must be finite and integers that must fit, and checksums.

Policy (the same in every reader): a blank optional field is unknown; a value
that does not parse, or that reads as NaN or infinity, is an error naming the
file, line, field and value. Numbers are written as numbers are in catalogs:
Python's digit separators (``1_000``) are not accepted. A UTF-8 byte-order mark
at the start of a file is skipped, not read as part of the first field.
"""

from __future__ import annotations

import csv
import gzip
import hashlib
import io
import math
import os
import stat
import zlib
from pathlib import Path

import numpy as np

from ...errors import CatalogFormatError, StarsieveError

__all__ = ["sha256_of", "open_text", "lines", "csv_table", "parse_number", "parse_int", "parse_column",
           "check_regular_file", "MAX_LINE", "MAX_ID"]

MAX_LINE = 1 << 16  # no catalog format here has a line near this long
MAX_ID = 2 ** 63 - 1  # ids are stored as int64


def check_regular_file(path, what="a catalog file"):
    """Refuse what is not a regular file (a directory, FIFO or device such as /dev/zero) before reading; the
    message asks for ``what`` the command reads."""
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise StarsieveError(f"{path}: no such file") from None
    except OSError as exc:
        raise StarsieveError(f"{path}: cannot read: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise StarsieveError(f"{path}: is {kind}; give {what}")
    return path


def sha256_of(path):
    """Hex SHA-256 of a file's bytes as stored (compressed if it is)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


BOM = b"\xef\xbb\xbf"


def open_text(path):
    """Open ``path`` for reading text, decompressing gzip by its magic bytes; a UTF-8 byte-order mark is
    skipped."""
    path = check_regular_file(path)
    try:
        with open(path, "rb") as f:
            magic = f.read(2)
        raw = gzip.open(path, "rb") if magic == b"\x1f\x8b" else open(path, "rb")
        try:
            head = raw.read(len(BOM))
        except (OSError, EOFError, zlib.error) as exc:
            raw.close()
            raise CatalogFormatError(path, None, "file", "", f"cannot be read: {exc}") from None
        if head != BOM:
            raw.seek(0)
    except OSError as exc:
        raise StarsieveError(f"{path}: cannot read: {exc.strerror}") from None
    return io.TextIOWrapper(raw, encoding="latin-1", newline="")


def lines(f, path):
    """(line number, line) of an open text file; a line longer than :data:`MAX_LINE` is an error."""
    lineno = 0
    while True:
        try:
            line = f.readline(MAX_LINE + 1)
        except (OSError, EOFError, zlib.error) as exc:  # a damaged or truncated gzip stream
            raise CatalogFormatError(path, None, "file", "", f"cannot be read: {exc}") from None
        if not line:
            return
        lineno += 1
        if len(line) > MAX_LINE:
            raise CatalogFormatError(path, lineno, "record", line[:20] + "...",
                                     f"line is longer than {MAX_LINE} characters; not a catalog file")
        yield lineno, line


def csv_table(f, path, empty, check_header=None):
    """(header, records, line numbers) of CSV text: a header line, then rows of as many fields each (blank lines
    skipped); ``empty`` says what an empty file lacks; ``check_header(header)``, if given, runs before any row is
    read (a header that names nothing wanted is refused without reading the file). The one CSV reader of
    catalogs and frame files."""
    reader = csv.reader(line for _, line in lines(f, path))
    try:
        header = [h.strip() for h in next(reader, [])]
        if not header or header == [""]:
            raise CatalogFormatError(path, 1, "header", "", f"the file is empty: {empty}")
        if check_header is not None:
            check_header(header)
        records, rows = [], []
        for row in reader:
            if not row or (len(row) == 1 and not row[0].strip()):
                continue
            if len(row) != len(header):
                raise CatalogFormatError(path, reader.line_num, "record", ",".join(row)[:40],
                                         f"has {len(row)} fields, the header has {len(header)}")
            records.append(row)
            rows.append(reader.line_num)
    except csv.Error as exc:
        raise CatalogFormatError(path, reader.line_num, "record", "", f"not CSV ({exc})") from None
    return header, records, rows


def parse_number(text, path, line, field, blank=None, unit="line"):
    """``text`` as a finite float; ``blank`` (if not None) for an empty field, else an error."""
    s = text.strip()
    if not s:
        if blank is None:
            raise CatalogFormatError(path, line, field, s, "required value is missing", unit=unit)
        return blank
    try:
        if "_" in s:
            raise ValueError(s)
        x = float(s)
    except ValueError:
        raise CatalogFormatError(path, line, field, s, "not a number", unit=unit) from None
    if not math.isfinite(x):
        raise CatalogFormatError(path, line, field, s, "not a finite number", unit=unit)
    return x


def parse_int(text, path, line, field, lo=0, hi=MAX_ID, unit="line"):
    """``text`` as an integer in [lo, hi] (digits, or a float with no fraction such as '12.0')."""
    s = text.strip()
    if "_" in s:
        raise CatalogFormatError(path, line, field, s, "not an integer", unit=unit)
    try:
        v = int(s)
    except ValueError:
        try:
            x = float(s)
        except ValueError:
            raise CatalogFormatError(path, line, field, s, "not an integer", unit=unit) from None
        if not math.isfinite(x) or x != int(x):
            raise CatalogFormatError(path, line, field, s, "not an integer", unit=unit) from None
        v = int(x)
    if not lo <= v <= hi:
        raise CatalogFormatError(path, line, field, s, f"out of range [{lo}, {hi}]", unit=unit)
    return v


def _column_fast(values, dtype, fill, required, lo, hi):
    """The column converted by numpy, which accepts what ``float``/``int`` do; None if any value is
    blank where it must not be, does not parse, is not finite or is out of range."""
    kind = np.float64 if dtype == np.float64 else np.int64
    if any("_" in s for s in values):  # numpy reads 1_0 as 10: the slow path names it
        return None
    try:  # a blank does not parse: look for blanks only then
        got, blank = np.array(values, dtype=kind), None
    except (ValueError, OverflowError):
        blank = np.fromiter((not s or s.isspace() for s in values), bool, len(values))
        if required or not blank.any():
            return None
        try:
            got = np.array([s for s, b in zip(values, blank) if not b], dtype=kind)
        except (ValueError, OverflowError):
            return None
    if kind == np.float64 and not np.isfinite(got).all():
        return None
    if lo is not None and got.size and (got.min() < lo or got.max() > hi):
        return None
    if blank is None:
        return got.astype(dtype, copy=False)
    out = np.full(len(values), fill, dtype=dtype)
    out[~blank] = got
    return out


def parse_column(values, path, lines_of, field, dtype=np.float64, required=True, fill=None, lo=None, hi=None):
    """A column of text values (``lines_of[i]`` the line of ``values[i]``) as an array of ``dtype``.

    Floats must be finite, integers in [lo, hi]; a blank is ``fill`` where not
    ``required`` (NaN for floats). The whole column goes through numpy; only
    when some value does not pass does each go through :func:`parse_number` or
    :func:`parse_int`, which name the first bad one's line, field and value.
    """
    floats = np.dtype(dtype) == np.float64
    fill = (np.nan if floats else 0) if fill is None else fill
    if not floats:
        lo, hi = (0 if lo is None else lo), (MAX_ID if hi is None else hi)
    fast = _column_fast(values, dtype, fill, required, lo if not floats else None, hi)
    if fast is not None:
        return fast
    if floats:
        blank = None if required else fill
        return np.array([parse_number(s, path, lines_of[i], field, blank=blank) for i, s in enumerate(values)],
                        dtype=np.float64)
    return np.array([parse_int(s, path, lines_of[i], field, lo, hi) if s.strip() or required else fill
                     for i, s in enumerate(values)], dtype=dtype)
