"""Reader of the Yale Bright Star Catalogue (BSC5) in xplanet's layout.

One star per line: ``Dec(deg) RA(hours) Vmag "Name" HR HD SAO``; lines
starting with '#' and blank lines are comments. Positions are J2000 at epoch
2000; the file carries no proper motions.
"""

from __future__ import annotations

import re

from ...catalog import Catalog
from ...errors import CatalogFormatError
from ._text import lines, open_text, parse_int, parse_number, sha256_of

__all__ = ["read_bsc5"]

_LINE = re.compile(r'^\s*(\S+)\s+(\S+)\s+(\S+)\s+"([^"]*)"\s*(.*)$')
_FIELDS = ("Dec", "RA", "Vmag")


def read_bsc5(path):
    """Read a BSC5 xplanet-layout file into a Catalog (id = HR number)."""
    ids, ra, dec, vmag, rows = [], [], [], [], []
    with open_text(path) as f:
        for lineno, line in lines(f, path):
            s = line.strip()
            if not s or s.startswith("#"):
                continue
            m = _LINE.match(line)
            if not m:
                raise CatalogFormatError(path, lineno, "record", s[:40],
                                         'expected: Dec(deg) RA(hours) Vmag "Name" HR HD SAO')
            vals = [parse_number(m.group(k + 1), path, lineno, f"{k + 1} ({name})")
                    for k, name in enumerate(_FIELDS)]
            rest = m.group(5).split()
            hr = parse_int(rest[0], path, lineno, "5 (HR)", lo=1) if rest else len(ids) + 1
            if not 0.0 <= vals[1] < 24.0:
                raise CatalogFormatError(path, lineno, "2 (RA)", m.group(2), "RA must lie in [0, 24) hours")
            ids.append(hr)
            dec.append(vals[0])
            ra.append(vals[1] * 15.0)
            vmag.append(vals[2])
            rows.append(lineno)
    return Catalog.from_columns(path, rows=rows, id=ids, ra_deg=ra, dec_deg=dec, vmag=vmag, epoch_yr=2000.0,
                                source=f"Bright Star Catalogue, 5th ed. (xplanet layout): {path}",
                                source_sha256=sha256_of(path))
