"""Catalog readers, one module per source format.

:func:`load_catalog` picks a reader from a name ('embedded', 'hipparcos',
'bsc5') or a path (by its suffix and contents) and returns a validated
:class:`~starsieve.catalog.Catalog`.
"""

from __future__ import annotations

import os
from pathlib import Path

from ...errors import StarsieveError
from .bsc5 import read_bsc5
from .csvfile import read_csv
from .embedded import read_embedded
from .hipparcos import read_hipparcos
from .parquet import read_parquet

__all__ = ["load_catalog", "read_bsc5", "read_csv", "read_embedded", "read_hipparcos", "read_parquet"]

_NAMED = {"hipparcos": "hip_main.dat.gz", "bsc5": "bsc5_xplanet.txt", "bigsky": "bigsky.0.4.0.stars.mag11.parquet"}


def _resolve_named(name):
    """A named catalog's file, in $STARSIEVE_DATA or else ../shared/data."""
    base = Path(os.environ.get("STARSIEVE_DATA", Path.cwd().parent / "shared" / "data"))
    path = base / _NAMED[name]
    if path.exists():
        return path
    raise StarsieveError(f"catalog {name!r}: {path} not found; set STARSIEVE_DATA to the folder holding "
                         f"{_NAMED[name]} or pass its path")


def load_catalog(spec=None, columns=None, ra_unit="deg", epoch_yr=None):
    """Read a catalog by name or path.

    ``spec``: None or 'embedded' (the packaged Hipparcos V <= 8 subset),
    'hipparcos', 'bsc5', 'bigsky' (looked up in $STARSIEVE_DATA, else
    ../shared/data from the working directory), or a path:
    ``*.dat``/``*.dat.gz`` Hipparcos, ``*.parquet`` Parquet, ``*.csv`` CSV,
    other text files BSC5 (xplanet layout). ``columns``/``ra_unit``/``epoch_yr``
    apply to CSV and Parquet.
    """
    if spec is None or spec == "embedded":
        return read_embedded()
    if spec in _NAMED:
        path = _resolve_named(spec)
    else:
        path = Path(spec)
        if not path.exists():
            raise StarsieveError(f"catalog {spec!r}: no such file (or name: embedded, {', '.join(_NAMED)})")
    name = path.name.lower()
    if name.endswith((".dat", ".dat.gz")):
        return read_hipparcos(path)
    if name.endswith(".parquet"):
        return read_parquet(path, columns=columns, epoch_yr=epoch_yr)
    if name.endswith((".csv", ".csv.gz")):
        return read_csv(path, columns=columns, ra_unit=ra_unit, epoch_yr=2000.0 if epoch_yr is None else epoch_yr)
    return read_bsc5(path)
