"""Reader of the Hipparcos main catalogue, CDS I/239 ``hip_main.dat``."""

from __future__ import annotations

import gzip
import zlib

import numpy as np

from ...catalog import Catalog
from ...errors import CatalogFormatError
from ._text import lines, open_text, parse_column, parse_int, sha256_of

__all__ = ["read_hipparcos", "HIPPARCOS_EPOCH_YR"]

HIPPARCOS_EPOCH_YR = 1991.25
N_FIELDS = 78  # H0 (the letter H) .. H77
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

    notes = []
    if no_astrometry:
        notes.append({"kind": "no_astrometry", "count": len(no_astrometry),
                      "message": f"{len(no_astrometry)} entries without an astrometric solution (blank RAdeg/DEdeg) "
                                 "were skipped", "ids": no_astrometry})
    if no_vmag:
        notes.append({"kind": "no_vmag", "count": len(no_vmag),
                      "message": f"{len(no_vmag)} entries without a V magnitude were skipped", "ids": no_vmag})
    return Catalog.from_columns(
        path, rows=rows, id=col(1, dtype=np.int64, lo=1), ra_deg=col(8), dec_deg=col(9), vmag=col(5),
        bv=col(37, required=False), pm_ra_mas_per_yr=col(12, required=False), pm_dec_mas_per_yr=col(13, required=False),
        parallax_mas=col(11, required=False), var_flag=var, mult_flag=mult, epoch_yr=HIPPARCOS_EPOCH_YR,
        source=f"Hipparcos main catalogue (ESA 1997, CDS I/239): {path}", source_sha256=sha256_of(path),
        notes=tuple(notes),
    )
