"""starsieve: navigation (guide) star catalogs for star sensors, and the octahedral latitude/longitude
sky mesh that finds the stars of any field fast.

The public API is what ``__all__`` lists; everything else may change.

>>> import starsieve
>>> m = starsieve.Mesh(3)
>>> m.code(m.locate(45, 35))
(0, 2, 3)
"""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

try:
    __version__ = _version("starsieve")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"

from .catalog import Catalog
from .epoch import propagate
from .errors import CatalogFormatError, ParameterError, StarsieveError
from .camera import Camera
from .identify.simulate import Detection, simulate_frames
from .identify.solvers import SOLVERS, Solver
from .io.readers import READERS, load_catalog, read_bsc5, read_csv, read_embedded, read_hipparcos, read_parquet
from .io.rundir import open_run
from .screening.methods import METHODS, select
from .screening.pipeline import ScreeningResult, screen
from .sensor import Sensor, circumscribed_radius_deg
from .sky.certificate import certify
from .sky.fields import FieldIndex
from .sky.mesh import Mesh, MeshIndex

__all__ = [
    "__version__",
    "Camera",
    "Catalog",
    "CatalogFormatError",
    "Detection",
    "FieldIndex",
    "METHODS",
    "Mesh",
    "MeshIndex",
    "ParameterError",
    "READERS",
    "SOLVERS",
    "ScreeningResult",
    "Sensor",
    "Solver",
    "StarsieveError",
    "certify",
    "circumscribed_radius_deg",
    "load_catalog",
    "open_run",
    "propagate",
    "read_bsc5",
    "read_csv",
    "read_embedded",
    "read_hipparcos",
    "read_parquet",
    "screen",
    "select",
    "simulate_frames",
]
