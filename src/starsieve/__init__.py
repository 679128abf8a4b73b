"""starsieve: navigation (guide) star catalogs for star sensors, and the octahedral latitude/longitude
sky mesh that finds the stars of any field fast.

The public API is what ``__all__`` lists; everything else may change.

>>> import starsieve
>>> m = starsieve.Mesh(3)
>>> m.code(m.locate(45, 35))
(0, 2, 3)
"""

import importlib

# name -> the module that defines it: each imported on first use (PEP 562), so a command imports what it runs
# and no more (a one-image solve never loads scipy, jsonschema or the screening)
_EXPORTS = {
    "Catalog": ".catalog", "propagate": ".epoch", "CatalogFormatError": ".errors", "ParameterError": ".errors",
    "StarsieveError": ".errors", "Camera": ".camera", "Detection": ".identify.simulate",
    "simulate_frames": ".identify.simulate", "SOLVERS": ".identify.solvers", "Solver": ".identify.solvers",
    "READERS": ".io.readers", "load_catalog": ".io.readers", "read_bsc5": ".io.readers", "read_csv": ".io.readers",
    "read_embedded": ".io.readers", "read_hipparcos": ".io.readers", "read_parquet": ".io.readers",
    "open_run": ".io.rundir", "METHODS": ".screening.methods", "select": ".screening.methods",
    "ScreeningResult": ".screening.pipeline", "screen": ".screening.pipeline", "Sensor": ".sensor",
    "circumscribed_radius_deg": ".sensor", "certify": ".sky.certificate", "FieldIndex": ".sky.fields",
    "Mesh": ".sky.mesh", "MeshIndex": ".sky.mesh",
}


def _package_version():
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("starsieve")
    except PackageNotFoundError:  # running from a source tree
        return "0+unknown"


def __getattr__(name):
    if name == "__version__":
        value = _package_version()
    elif name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name], __name__), name)
    else:
        raise AttributeError(f"module 'starsieve' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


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
