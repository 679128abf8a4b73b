"""The JSON record of a build: parameters, inputs, versions, and everything the report shows.

Every number a reader or the report needs is computed here, once, at build
time: per-step statistics in three field shapes (with their histograms), the
stars around the Table 2 boresight, the coverage map, a sample of the build's
boresights and a quick partition comparison. The report only draws them.
"""

from __future__ import annotations

import functools
import json
import math
import platform
from importlib.resources import files

import numpy as np

from .. import __version__
from ..seeding import rngs_for
from ..sky.certificate import certify as prove
from ..sky.certificate import shortfall
from ..sky.fields import FieldIndex
from ..sky.mesh import Mesh
from ..sky.geometry import radec_to_unit, random_boresights
from .mesh_compare import compare_partitions
from .visibility import coverage, field_counts, pair_database, stars_around, summarize_counts

__all__ = ["versions", "catalog_statistics", "build_record", "stats_boresights", "input_record", "sensor_record",
           "BORESIGHTS_SHOWN", "PARTITION_LEVELS", "PARTITION_FIELDS"]

BORESIGHTS_SHOWN = 5000  # of the build's boresights, kept for the map of seed 000 fig. 2
PARTITION_LEVELS = (3, 4, 5)
PARTITION_FIELDS = 500  # random fields of the quick partition table (``starsieve mesh compare`` gives the full one)
SHIPPED_PARTITIONS = "partitions_seed0.json"


def versions():
    """Versions of starsieve and the libraries whose results it depends on."""
    import erfa
    import scipy

    return {"starsieve": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "pyerfa": erfa.__version__}


def stats_boresights(seed, n):
    """Boresights and rolls for statistics, independent of the build samples of the same seed."""
    _, rng_stats, rng_roll = rngs_for(seed)
    ra, dec = random_boresights(rng_stats, int(n))
    return ra, dec, rng_roll.random(int(n)) * 360.0


def _near(catalog, sensor, ra_deg, dec_deg, in_circle, factor=1.2):
    """Stars within ``factor`` times the circumscribed radius of a boresight, each with whether it is one of
    the circle's (``in_circle``: their indices, from :func:`stars_around`): [[ra, dec, V, 1 or 0], ...]."""
    b = radec_to_unit(ra_deg, dec_deg)
    near = np.flatnonzero(catalog.unit_vectors() @ b >= math.cos(math.radians(sensor.circumscribed_radius_deg * factor)))
    inside = np.isin(near, in_circle)
    return [[round(float(catalog.ra_deg[k]), 6), round(float(catalog.dec_deg[k]), 6), round(float(catalog.vmag[k]), 3),
             int(i)] for k, i in zip(near, inside)]


def catalog_statistics(catalog, sensor, ra, dec, roll, boresight, index=None):
    """Per-shape summaries, the stars around ``boresight`` and the pair database of one catalog
    (``index``: a :class:`~starsieve.sky.fields.FieldIndex` over it, or None)."""
    counts = field_counts(catalog, sensor, ra, dec, roll, index=index)
    k_max = max(sensor.stars_per_fov, sensor.min_stars)
    around = stars_around(catalog, sensor, *boresight)
    return {
        "stars": len(catalog),
        "fov": {shape: summarize_counts(c, k_max, sensor.min_stars) for shape, c in counts.items()},
        "around": {k: int(v.size) for k, v in around.items()},
        "around_stars": _near(catalog, sensor, *boresight, around["circumscribed"]),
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


def partition_table(seed):
    """The quick partition table of a build (JSON text), computed."""
    return json.dumps(compare_partitions(levels=list(PARTITION_LEVELS), boresights=PARTITION_FIELDS, seed=seed,
                                         with_healpix=False))


@functools.lru_cache(maxsize=4)
def _partitions(seed):
    """The quick partition table: it depends on the seed alone, so one process computes it once a seed, and
    the default seed's ships with the package (``data/partitions_seed0.json``, written by
    ``scripts/update_golden.py`` and checked against :func:`partition_table` by the tests)."""
    if seed == 0:
        shipped = files("starsieve.data").joinpath(SHIPPED_PARTITIONS)
        if shipped.is_file():
            return shipped.read_text()
    return partition_table(seed)


MESH_FIGURE_LEVEL = 3  # the level of the report's mesh figures unless it asks for another


def mesh_geometry(level=MESH_FIGURE_LEVEL):
    """The mesh the report draws (seed 001 figs. 2, 3, 5 and 7): every cell's corners in the RA/Dec plane and
    its code, JSON-ready; stored in a build's record at the default level."""
    m = Mesh(level)
    ids = np.arange(m.n_cells)
    ra, dec = m.vertices(ids)
    octant, lat, lon = m.code(ids)
    return {"level": int(level), "ra_deg": np.round(ra, 9).tolist(), "dec_deg": np.round(dec, 9).tolist(),
            "codes": np.stack([octant, lat, lon], axis=1).tolist()}


def is_paper_case(record):
    """Whether a build's record is the screening paper's case (15x15 deg, N_B 15, V <= 5.6, 1 deg pairs, no
    isolation step and no deeper pool): then its tables carry the paper's figures beside its own."""
    s, p = record["sensor"], record["parameters"]
    return (s["fov"] == "15x15" and s["stars_per_fov"] == 15 and abs(s["mag_limit"] - 5.6) < 1e-9
            and s["min_sep_deg"] == 1.0 and p.get("pool_mag") is None and not p.get("isolation_arcmin"))


def build_record(result, source_catalog, parameters, stats_samples, boresight, progress=None, certify=False, sky=None):
    """The record of a screening run (JSON-ready dict); ``progress(done, total, stage)`` per stage.

    ``certify`` adds the certificate of the true field (:func:`starsieve.sky.certificate.certify`). A proof
    that falls short (the certificate's, or a method's ``certified_min``) gets its ``shortfall``: the worst
    attitude and what the catalog and ``sky`` (the source at the build's epoch, to the deepest magnitude
    the build drew on) hold there."""
    stages = len(result.steps) + 2
    tick = (lambda: progress(1, stages, "statistics")) if progress else (lambda: None)
    ra, dec, roll = stats_boresights(parameters["seed"], stats_samples)
    steps = []
    for st in result.steps:
        index = FieldIndex(st.catalog.ra_deg, st.catalog.dec_deg, radius_deg=result.sensor.circumscribed_radius_deg)
        s = catalog_statistics(st.catalog, result.sensor, ra, dec, roll, boresight, index)
        steps.append({"name": st.name, "stars": s["stars"], "record": st.record, **{k: s[k] for k in s if k != "stars"}})
        tick()
    cov = coverage(result.catalog, result.sensor, index=index)  # the last step's stars: the catalog's
    tick()
    parts = json.loads(_partitions(parameters["seed"]))
    tick()
    bra, bdec = result.boresights
    shown = min(len(bra), BORESIGHTS_SHOWN)
    extra = {}
    if certify:
        extra["certificate"] = prove(result.catalog, result.sensor)
    if sky is not None:
        deepest = max(result.sensor.mag_limit, parameters.get("pool_mag") or -math.inf)
        for st in steps:
            cm = st["record"].get("certified_min")
            if cm:
                cert = {"passes": cm["passes"], "outcome": cm.get("outcome"), "worst": cm["worst"],
                        "certified_min": cm["proved"], "min_stars": cm["asked"]}
                cm["shortfall"] = shortfall(cert, result.catalog, sky, result.sensor, deepest)
        if certify:
            extra["certificate"]["shortfall"] = shortfall(extra["certificate"], result.catalog, sky, result.sensor,
                                                          deepest)
    return {
        "parameters": dict(parameters, stats_samples=int(stats_samples), boresight_deg=list(boresight)),
        "versions": versions(),
        "input": input_record(source_catalog),
        "sensor": sensor_record(result.sensor),
        "rounds": result.rounds,
        "steps": steps,
        "coverage": cov,
        "partitions": parts,
        "boresights": {"total": int(len(bra)), "ra_deg": np.round(bra[:shown], 3).tolist(),
                       "dec_deg": np.round(bdec[:shown], 3).tolist()},
        "mesh": mesh_geometry(),
        **extra,
    }
