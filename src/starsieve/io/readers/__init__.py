"""Catalog readers, one module per source format, and the table that picks one.

:data:`READERS` maps a format name to its reader, the file names it claims
and the options it takes; :func:`load_catalog` picks a reader from a name
('embedded', 'hipparcos', 'bsc5', 'bigsky') or a path (by its suffix) and
returns a validated :class:`~starsieve.catalog.Catalog`. Adding a format is a
module and one row here.
"""

from __future__ import annotations

import importlib
import os
from dataclasses import dataclass
from pathlib import Path

from ...errors import StarsieveError

__all__ = ["READERS", "Reader", "load_catalog", "catalog_file", "read_bsc5", "read_csv", "read_embedded", "read_hipparcos",
           "read_parquet", "NAMED_FILES"]


# The readers are imported when one reads (a command that opens a build reads no catalog file): each row
# names its module and function, and the package's names below are resolved on first use.
_FUNCTIONS = {"read_bsc5": "bsc5", "read_csv": "csvfile", "read_embedded": "embedded", "read_hipparcos": "hipparcos",
              "read_parquet": "parquet", "read_gaia_archive": "gaia", "read_gaia_binary": "gaia",
              "gaia_catalog_path": "gaia", "is_gaia_csv": "gaia"}


def __getattr__(name):
    if name in _FUNCTIONS:
        return getattr(importlib.import_module(f"{__name__}.{_FUNCTIONS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class Reader:
    """A catalog format: its reader (the name of a function of this package), the file-name endings it claims
    and the options it accepts."""

    name: str
    function: str  # callable(path, **options) -> Catalog, by name
    suffixes: tuple
    options: tuple  # of "columns", "ra_unit", "epoch_yr"
    description: str

    @property
    def read(self):
        return __getattr__(self.function)


READERS = {r.name: r for r in (
    Reader("hipparcos", "read_hipparcos", (".dat", ".dat.gz"), (), "Hipparcos hip_main.dat (CDS I/239), J1991.25"),
    Reader("gaia-binary", "read_gaia_binary", (".bin",), (),
           "Gaia DR3 in the gaia-catalog package's GDR3 binary (tetra3rs's), J2016.0, G"),
    Reader("gaia", "read_gaia_archive", (".ecsv", ".fits", ".fit"), (),
           "a Gaia DR3 archive export (CSV with source_id and phot_g_mean_mag, ECSV or FITS), J2016.0, G and BP-RP"),
    Reader("parquet", "read_parquet", (".parquet",), ("columns", "epoch_yr"),
           "Parquet with a column mapping (default: the Big Sky Tycho-2 file)"),
    Reader("csv", "read_csv", (".csv", ".csv.gz"), ("columns", "ra_unit", "epoch_yr"),
           "CSV with a header and a column mapping"),
    Reader("bsc5", "read_bsc5", (), (), "Bright Star Catalogue 5 in xplanet's layout, J2000 (any other file)"),
)}
NAMED_FILES = {"hipparcos": "hip_main.dat.gz", "bsc5": "bsc5_xplanet.txt",
               "bigsky": "bigsky.0.4.0.stars.mag11.parquet"}
_FLAGS = {"columns": "--columns", "ra_unit": "--ra-unit", "epoch_yr": "--source-epoch"}


def _resolve_named(name):
    """A named catalog's file, in $STARSIEVE_DATA or else ../shared/data."""
    base = Path(os.environ.get("STARSIEVE_DATA", Path.cwd().parent / "shared" / "data"))
    path = base / NAMED_FILES[name]
    if path.exists():
        return path
    raise StarsieveError(f"catalog {name!r}: {path} not found; set STARSIEVE_DATA to the folder holding "
                         f"{NAMED_FILES[name]} or pass its path")


def reader_for(path):
    """The :class:`Reader` of a file, by its name's ending (BSC5 text for anything else)."""
    name = Path(path).name.lower()
    if name.endswith(".csv") and __getattr__("is_gaia_csv")(path):
        return READERS["gaia"]
    for r in READERS.values():
        if r.suffixes and name.endswith(r.suffixes):
            return r
    return READERS["bsc5"]


def catalog_file(spec):
    """The file a catalog ``spec`` (see :func:`load_catalog`) reads, or None for the embedded catalog: what a
    command counts among its inputs, which no output may replace."""
    if spec is None or spec == "embedded":
        return None
    if spec == "gaia":
        return __getattr__("gaia_catalog_path")()
    if spec in NAMED_FILES:
        return _resolve_named(spec)
    return Path(spec)


def load_catalog(spec=None, columns=None, ra_unit="deg", epoch_yr=None):
    """Read a catalog by name or path.

    ``spec``: None or 'embedded' (the packaged Hipparcos V <= 8 subset),
    'hipparcos', 'bsc5', 'bigsky' (looked up in $STARSIEVE_DATA, else
    ../shared/data from the working directory), or a path (see
    :data:`READERS`). ``columns`` / ``ra_unit`` / ``epoch_yr`` (the epoch of
    the file's positions) go to the readers that take them; giving one to a
    reader that does not is an error.
    """
    given = {"columns": columns or None, "ra_unit": None if ra_unit == "deg" else ra_unit, "epoch_yr": epoch_yr}
    path = catalog_file(spec)
    if path is None:
        reader = None
    elif spec == "gaia":
        reader = READERS["gaia-binary"]
    else:
        if not path.exists():
            raise StarsieveError(f"catalog {spec!r}: no such file (or name: embedded, {', '.join(NAMED_FILES)}, gaia)")
        reader = reader_for(path)
    options = reader.options if reader else ()
    extra = [_FLAGS[k] for k, v in given.items() if v is not None and k not in options]
    if extra:
        what = f"the {reader.name} reader" if reader else "the embedded catalog"
        raise StarsieveError(f"{', '.join(extra)} does not apply to {what} (it applies to CSV and Parquet files)")
    if reader is None:
        return __getattr__("read_embedded")()
    kwargs = {k: v for k, v in given.items() if k in options and v is not None}
    return reader.read(path, **kwargs)
