"""starsieve: navigation star catalogs for star sensors (screening of seed 000)
and the octahedral latitude/longitude sky partition (seed 001)."""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("starsieve")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"

from .catalog import Catalog
from .epoch import propagate
from .errors import CatalogFormatError, ParameterError, StarsieveError
from .io.readers import load_catalog, read_bsc5, read_csv, read_embedded, read_hipparcos, read_parquet
from .sensor import Sensor, circumscribed_radius_deg

__all__ = [
    "__version__",
    "Catalog",
    "CatalogFormatError",
    "ParameterError",
    "Sensor",
    "StarsieveError",
    "circumscribed_radius_deg",
    "load_catalog",
    "propagate",
    "read_bsc5",
    "read_csv",
    "read_embedded",
    "read_hipparcos",
    "read_parquet",
]
