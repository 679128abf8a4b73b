"""Selection methods side by side on one base catalog and sensor.

Every method chooses from the same base (steps 1-2 of seed 000). For each:
stars; stars per field in the circumscribed circle and in the true rectangle
at random roll (min, mean, sd, coefficient of variation, P(count >= k));
the fewest stars the true field holds anywhere (deterministic search, an
upper bound on the minimum) and the certified minimum (a proved lower bound,
:mod:`starsieve.sky.certificate`); pair-database entries and bytes; and
the time the method took. Also the convergence of the Monte Carlo union on
the exact set.
"""

from __future__ import annotations

import time

import numpy as np

from ..screening.methods import METHODS, select
from ..seeding import rngs_for
from ..screening.steps import close_pairs, isolation, magnitude_limit
from ..sky.certificate import certify
from ..sky.geometry import random_boresights
from .record import stats_boresights
from .visibility import field_counts, pair_database, summarize_counts, worst_true_field

__all__ = ["compare_methods", "convergence", "base_catalog"]


def base_catalog(catalog, sensor, pair_policy="fainter-of-pair", isolation_arcmin=None, isolation_mag=None):
    """Steps 1-2 (and the isolation step if asked): the catalog every method chooses from."""
    base = close_pairs(magnitude_limit(catalog, sensor.mag_limit).catalog, sensor.min_sep_deg, pair_policy).catalog
    if isolation_arcmin:
        mag = isolation_mag if isolation_mag is not None else sensor.mag_limit + 1.0
        base = isolation(base, catalog, isolation_arcmin, mag).catalog
    return base


def _summary(counts, sensor):
    s = summarize_counts(counts, max(sensor.stars_per_fov, sensor.min_stars), sensor.min_stars)
    return {k: s[k] for k in ("min", "max", "mean", "sd", "cv", "p_at_least")}


def evaluate(name, step, seconds, sensor, ra, dec, roll, search, base_rect, progress=None):
    """The comparison row of one method's catalog; ``base_rect`` are the base catalog's true-field counts."""
    cat = step.catalog
    counts = field_counts(cat, sensor, ra, dec, roll, shapes=("circumscribed", "rectangle"))
    # where the base itself holds fewer than min_stars no method can do better: the
    # shortfall counts the fields below min(min_stars, what the base holds)
    shortfall = np.mean(counts["rectangle"] < np.minimum(sensor.min_stars, base_rect))
    rounds = search.get("rounds", 4)
    tick = (lambda done, total=rounds + 1, stage=f"{name}: worst-attitude search": progress(done, total, stage)) \
        if progress else None
    fewest, worst = worst_true_field(cat, sensor, progress=tick, **search)
    cert = certify(cat, sensor)
    pdb = pair_database(cat, sensor)
    return {"method": name, "stars": len(cat), "seconds": round(seconds, 3), "record": step.record,
            "circumscribed": _summary(counts["circumscribed"], sensor),
            "rectangle": _summary(counts["rectangle"], sensor),
            "true_field_shortfall": round(float(shortfall), 6),
            "true_field_fewest": fewest, "true_field_worst": worst[:5], "certified_min": cert["certified_min"],
            "pair_database": {"entries": pdb["entries"], "bytes": pdb["bytes"]}}


def convergence(base, sensor, exact_ids, samples=(10**3, 10**4, 10**5, 10**6, 10**7), seed=0, progress=None):
    """Size of the Monte Carlo union at each M, and whether it lies inside the exact set."""
    rows = []
    exact = set(int(i) for i in exact_ids)
    for m in samples:
        ra, dec = random_boresights(rngs_for(seed)[0], int(m))
        t = time.perf_counter()
        mc = select("mc", base, sensor, ra, dec).catalog
        ids = set(int(i) for i in mc.id)
        rows.append({"samples": int(m), "stars": len(mc), "seconds": round(time.perf_counter() - t, 3),
                     "subset_of_exact": ids <= exact, "missing_from_exact": len(exact - ids)})
        if progress:
            progress(1, len(samples), "convergence of mc on exact")
    return rows


def compare_methods(catalog, sensor, methods=METHODS, samples=100_000, seed=0, stats_samples=100_000,
                    pair_policy="fainter-of-pair", search=None, extra=(("greedy-cover", {"min_stars": 5,
                                                                                         "shape": "inscribed"}),),
                    convergence_samples=(10**3, 10**4, 10**5, 10**6, 10**7), progress=None, isolation_arcmin=None,
                    isolation_mag=None):
    """The side-by-side comparison as a JSON-ready dict; ``progress(done, total, stage)`` per stage."""
    search = dict(search or {"grid_deg": 1.0, "roll_step_deg": 7.5})
    base = base_catalog(catalog, sensor, pair_policy, isolation_arcmin, isolation_mag)
    ra_b, dec_b = random_boresights(rngs_for(seed)[0], int(samples))
    ra, dec, roll = stats_boresights(seed, stats_samples)
    base_rect = field_counts(base, sensor, ra, dec, roll, shapes=("rectangle",))["rectangle"]
    rows, exact_ids = [], None
    runs = [(m, m, {}) for m in methods]
    runs += [(f"{m} ({', '.join(f'{k}={v}' for k, v in opts.items())})", m, opts) for m, opts in extra
             if m in methods]
    for label, method, opts in runs:
        t = time.perf_counter()
        step = select(method, base, sensor, ra_b, dec_b, progress=progress, **opts)
        seconds = time.perf_counter() - t
        if method == "exact":
            exact_ids = step.catalog.id
        rows.append(evaluate(label, step, seconds, sensor, ra, dec, roll, search, base_rect, progress))
    out = {"parameters": {"samples": int(samples), "seed": seed, "stats_samples": int(stats_samples),
                          "pair_policy": pair_policy, "base_stars": len(base), "true_field_search": search,
                          "methods": [r["method"] for r in rows]},
           "rows": rows}
    if exact_ids is not None and convergence_samples:
        out["convergence"] = convergence(base, sensor, exact_ids, convergence_samples, seed, progress)
        out["exact_stars"] = len(exact_ids)
    return out



