"""The JSON record of a run: parameters, inputs, versions, and per-step statistics."""

from __future__ import annotations

import platform

import numpy as np

from ..sky.geometry import random_boresights
from ..screening.pipeline import rngs_for
from .statistics import field_counts, pair_database, stars_around, summarize_counts

__all__ = ["versions", "catalog_statistics", "build_report", "stats_boresights"]


def versions():
    """Versions of starsieve and the libraries whose results it depends on."""
    import erfa
    import scipy

    from .. import __version__

    return {"starsieve": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "pyerfa": erfa.__version__}


def stats_boresights(seed, n):
    """Boresights and rolls for statistics, independent of the build samples of the same seed."""
    _, rng_stats, rng_roll = rngs_for(seed)
    ra, dec = random_boresights(rng_stats, int(n))
    return ra, dec, rng_roll.random(int(n)) * 360.0


def catalog_statistics(catalog, sensor, ra, dec, roll, boresight):
    """Per-shape summaries, the stars around ``boresight`` and the pair database of one catalog."""
    counts = field_counts(catalog, sensor, ra, dec, roll)
    around = stars_around(catalog, sensor, *boresight)
    return {
        "stars": len(catalog),
        "fov": {shape: summarize_counts(c, sensor.stars_per_fov, sensor.min_stars) for shape, c in counts.items()},
        "around": {k: int(v.size) for k, v in around.items()},
        "pair_database": pair_database(catalog, sensor),
    }


def input_record(catalog):
    return {"source": catalog.source, "sha256": catalog.source_sha256, "stars": len(catalog),
            "epoch_yr": catalog.epoch_yr,
            "notes": [{k: v for k, v in n.items() if k != "ids"} for n in catalog.notes]}


def sensor_record(sensor):
    return {"fov": sensor.fov_label(), "shape": sensor.shape, "fov_x_deg": sensor.fov_x_deg,
            "fov_y_deg": sensor.fov_y_deg, "circumscribed_radius_deg": round(sensor.circumscribed_radius_deg, 6),
            "inscribed_radius_deg": sensor.inscribed_radius_deg, "diagonal_deg": round(sensor.diagonal_deg, 6),
            "mag_limit": sensor.mag_limit, "min_sep_deg": sensor.min_sep_deg,
            "stars_per_fov": sensor.stars_per_fov, "min_stars": sensor.min_stars}


def build_report(result, source_catalog, parameters, stats_samples, boresight, progress=None):
    """The report of a screening run (JSON-ready dict)."""
    ra, dec, roll = stats_boresights(parameters["seed"], stats_samples)
    steps = []
    for st in result.steps:
        s = catalog_statistics(st.catalog, result.sensor, ra, dec, roll, boresight)
        steps.append({"name": st.name, "stars": s["stars"], "record": st.record, "fov": s["fov"],
                      "around": s["around"], "pair_database": s["pair_database"]})
        if progress is not None:
            progress(1)
    return {
        "parameters": dict(parameters, stats_samples=int(stats_samples), boresight_deg=list(boresight)),
        "versions": versions(),
        "input": input_record(source_catalog),
        "sensor": sensor_record(result.sensor),
        "rounds": result.rounds,
        "steps": steps,
    }
