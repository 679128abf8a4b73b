"""Brightest-first greedy multicover of the true field, with an LP lower bound.

The fields to cover are attitudes on a grid: a Fibonacci lattice of
boresights ``tolerance_deg`` apart times rolls every ``roll_step_deg`` (for
``shape='rectangle'``, the true field) or the lattice alone (``'inscribed'``:
the inscribed circle, which every roll contains). Each field needs
min(k, stars it holds) stars. Going brightest first, a star is kept when
some field it lies in still needs one. The LP relaxation of the same covering
problem (minimise the number of stars, 0 <= x <= 1, solved by scipy's HiGHS interior point)
bounds the optimum from below, so the gap of the greedy result is known.
"""

from __future__ import annotations

import numpy as np

from ..steps.result import StepResult
from ...sky.fields import field_members, roll_span
from ...sky.geometry import lattice_for_spacing

__all__ = ["covering_fields", "greedy_cover", "lp_lower_bound", "greedy_cover_selection"]


def covering_fields(catalog, sensor, tolerance_deg=2.0, roll_step_deg=15.0, shape="rectangle"):
    """(field, star) incidence of the grid of fields: (owner, star, n_fields)."""
    ra, dec = lattice_for_spacing(tolerance_deg)
    if shape == "rectangle" and sensor.shape != "circle":
        rolls = np.arange(0.0, roll_span(sensor), roll_step_deg)
        ra, dec, roll = np.repeat(ra, rolls.size), np.repeat(dec, rolls.size), np.tile(rolls, ra.size)
    else:
        roll = np.zeros(ra.size)
    owner, star = field_members(catalog, sensor, ra, dec, roll, shape=shape)
    return owner, star, ra.size


def greedy_cover(owner, star, n_fields, n_stars, rank, k):
    """Brightest-first greedy: mask of kept stars so every field holds min(k, its stars)."""
    need = np.minimum(np.bincount(owner, minlength=n_fields), k)
    by_star = np.argsort(star, kind="stable")
    starts = np.searchsorted(star[by_star], np.arange(n_stars + 1))
    fields_of = owner[by_star]
    kept = np.zeros(n_stars, dtype=bool)
    for s in np.argsort(rank, kind="stable"):
        f = fields_of[starts[s]:starts[s + 1]]
        if f.size and (need[f] > 0).any():
            kept[s] = True
            need[f] -= 1
    return kept


def lp_lower_bound(owner, star, n_fields, n_stars, k):
    """Optimum of the LP relaxation (a lower bound on the fewest stars covering every field k-fold)."""
    from scipy.optimize import linprog
    from scipy.sparse import csr_matrix

    need = np.minimum(np.bincount(owner, minlength=n_fields), k).astype(float)
    rows = need > 0
    a = csr_matrix((np.ones(owner.size), (owner, star)), shape=(n_fields, n_stars))[rows]
    res = linprog(np.ones(n_stars), A_ub=-a, b_ub=-need[rows], bounds=(0, 1), method="highs-ipm")
    if res.status != 0:
        return None
    return float(res.fun)


def greedy_cover_selection(catalog, sensor, min_stars=None, tolerance_deg=2.0, roll_step_deg=15.0,
                           shape="rectangle", lower_bound=True, progress=None):
    """Greedy multicover of the grid of fields (see module doc), with the LP bound in the record.

    ``progress(done, total, stage)`` is told each of the three stages: fields, cover, LP bound.
    """
    k = min_stars or sensor.min_stars
    tick = (lambda: progress(1, 3, "greedy cover: fields, cover, LP bound")) if progress else (lambda: None)
    owner, star, n_fields = covering_fields(catalog, sensor, tolerance_deg, roll_step_deg, shape)
    tick()
    rank = np.empty(len(catalog), np.int64)
    rank[np.lexsort((np.arange(len(catalog)), catalog.vmag))] = np.arange(len(catalog))
    kept_mask = greedy_cover(owner, star, n_fields, len(catalog), rank, k)
    kept = catalog.take(np.flatnonzero(kept_mask))
    tick()
    record = {"min_stars": k, "shape": shape, "tolerance_deg": tolerance_deg,
              "roll_step_deg": roll_step_deg if shape == "rectangle" else None, "fields": int(n_fields),
              "input": len(catalog), "kept": len(kept)}
    if lower_bound:
        lb = lp_lower_bound(owner, star, n_fields, len(catalog), k)
        record["lp_lower_bound"] = None if lb is None else round(lb, 3)
        record["gap_to_lp"] = None if lb is None else round(len(kept) / lb - 1.0, 4)
    tick()
    return StepResult("greedy_cover", kept, record)
