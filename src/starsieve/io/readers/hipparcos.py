"""Reader of the Hipparcos main catalogue, CDS I/239 ``hip_main.dat``."""

from __future__ import annotations

import gzip
import zlib

import numpy as np

from ...catalog import Catalog
from ...errors import CatalogFormatError
from ._text import open_text, sha256_of

__all__ = ["read_hipparcos", "HIPPARCOS_EPOCH_YR"]

HIPPARCOS_EPOCH_YR = 1991.25
N_FIELDS = 78  # H0 (the letter H) .. H77
# field index -> name used in messages (the catalogue's labels)
_F = {1: "HIP", 5: "Vmag", 6: "VarFlag", 8: "RAdeg", 9: "DEdeg", 11: "Plx", 12: "pmRA", 13: "pmDE",
      37: "B-V", 59: "MultFlag"}


def _num(text, path, lineno, k, blank=np.nan):
    s = text.strip()
    if not s:
        return blank
    try:
        return float(s)
    except ValueError:
        raise CatalogFormatError(path, lineno, f"H{k} ({_F[k]})", s, "not a number") from None


def read_hipparcos(path):
    """Read ``hip_main.dat`` (plain or gzip) into a Catalog at epoch J1991.25.

    Entries without an astrometric solution (blank H8/H9; 263 in the
    catalogue) or without a V magnitude (blank H5; one entry) are documented
    gaps: they are skipped and counted in ``Catalog.notes``. Anything else
    that does not parse raises :class:`CatalogFormatError` naming line, field
    and value.
    """
    cols = {k: [] for k in ("id", "vmag", "var", "ra", "dec", "plx", "pmra", "pmde", "bv", "mult")}
    rows = []
    no_astrometry, no_vmag = [], []
    try:
        with open_text(path) as f:
            for lineno, line in enumerate(f, start=1):
                if not line.strip():
                    continue
                h = line.rstrip("\r\n").split("|")
                if len(h) != N_FIELDS or h[0] != "H":
                    raise CatalogFormatError(path, lineno, "record", line[:40],
                                             f"expected {N_FIELDS} '|'-separated fields starting with 'H', "
                                             f"found {len(h)}")
                hip = _num(h[1], path, lineno, 1)
                if not np.isfinite(hip) or hip != int(hip):
                    raise CatalogFormatError(path, lineno, "H1 (HIP)", h[1].strip(), "not an integer")
                if not h[8].strip() or not h[9].strip():
                    no_astrometry.append(int(hip))
                    continue
                vmag = _num(h[5], path, lineno, 5)
                if not np.isfinite(vmag):
                    no_vmag.append(int(hip))
                    continue
                cols["id"].append(int(hip))
                cols["vmag"].append(vmag)
                cols["ra"].append(_num(h[8], path, lineno, 8))
                cols["dec"].append(_num(h[9], path, lineno, 9))
                cols["plx"].append(_num(h[11], path, lineno, 11))
                cols["pmra"].append(_num(h[12], path, lineno, 12))
                cols["pmde"].append(_num(h[13], path, lineno, 13))
                cols["bv"].append(_num(h[37], path, lineno, 37))
                cols["var"].append(int(_num(h[6], path, lineno, 6, blank=0.0)))
                cols["mult"].append(1 if h[59].strip() else 0)
                rows.append(lineno)
    except (OSError, EOFError, zlib.error, gzip.BadGzipFile) as exc:
        raise CatalogFormatError(path, None, "file", "", f"cannot be read: {exc}") from None
    notes = []
    if no_astrometry:
        notes.append({"kind": "no_astrometry", "count": len(no_astrometry),
                      "message": f"{len(no_astrometry)} entries without an astrometric solution (blank RAdeg/DEdeg) "
                                 "were skipped", "ids": no_astrometry})
    if no_vmag:
        notes.append({"kind": "no_vmag", "count": len(no_vmag),
                      "message": f"{len(no_vmag)} entries without a V magnitude were skipped", "ids": no_vmag})
    return Catalog.from_columns(
        path, rows=rows, id=cols["id"], ra_deg=cols["ra"], dec_deg=cols["dec"], vmag=cols["vmag"], bv=cols["bv"],
        pm_ra_mas_per_yr=cols["pmra"], pm_dec_mas_per_yr=cols["pmde"], parallax_mas=cols["plx"],
        var_flag=cols["var"], mult_flag=cols["mult"], epoch_yr=HIPPARCOS_EPOCH_YR,
        source=f"Hipparcos main catalogue (ESA 1997, CDS I/239): {path}", source_sha256=sha256_of(path),
        notes=tuple(notes),
    )
