"""Brightest-first greedy multicover of the true field, with an LP lower bound.

The fields to cover are attitudes on a grid: a Fibonacci lattice of
boresights ``tolerance_deg`` apart times rolls every ``roll_step_deg`` (for
``shape='rectangle'``, the true field) or the lattice alone (``'inscribed'``:
the inscribed circle, which every roll contains). Each field needs
min(k, stars it holds) stars. Going brightest first, a star is kept when
some field it lies in still needs one. The LP relaxation of the same covering
problem (minimise the number of stars, 0 <= x <= 1, solved by scipy's HiGHS interior point)
bounds the optimum from below, so the gap of the greedy result is known.

Two objectives: ``field`` (a field's stars) and ``detections`` (the stars of
the catalog among the field's brightest detections of the full source
catalog; a matcher that starts from the brightest centroids misses a frame
where detected stars outside the catalog crowd out the few inside it). Stars
of a deeper pool rank after all others. With ``certified_min`` the grid's
cover is then repaired until :mod:`starsieve.sky.certificate` proves that
many stars in the true field at every attitude.
"""

from __future__ import annotations

import numpy as np

from ...errors import ParameterError
from ...sky.certificate import in_shrunk_field
from ...sky.fields import FieldIndex, field_members, roll_span
from ...sky.geometry import lattice_for_spacing
from ..memo import ScreenMemo
from ..ranking import selection_rank
from ..steps.result import StepResult

__all__ = ["covering_fields", "detection_fields", "grid_incidence", "greedy_cover", "lp_lower_bound",
           "add_lower_bound", "repair_to_certificate", "certified_step", "greedy_cover_selection"]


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


LP_EXACT_FIELDS = 4000  # up to this many fields HiGHS solves the LP itself (8,000 took 17 s, 30,000 389 s) ...
DUAL_ITERATIONS = 200  # ... past it, a bound from this many steps of the LP's Lagrangian dual (10 s at 124,000)


def lp_lower_bound(owner, star, n_fields, n_stars, k, upper=None):
    """A lower bound on the fewest stars covering every field k-fold, and how it was found: (bound, method).

    Up to LP_EXACT_FIELDS fields, the optimum of the LP relaxation (minimise the stars, 0 <= x <= 1, HiGHS's
    interior point): method 'lp'. Past it, the LP's cost grows far faster than the fields, and the bound is
    the best value of its Lagrangian dual over DUAL_ITERATIONS subgradient steps: for any y >= 0 on the
    fields, sum_f need_f y_f + sum_s min(0, 1 - sum_{f of s} y_f) is at most the LP's optimum, so every
    value is a valid bound (method 'dual'; on the real camera's 8,000-field grid it reached 98.5% of the LP).
    ``upper``: a cover's size (the greedy's), the dual steps' target. None when no field needs a star or the
    LP fails."""
    need = np.minimum(np.bincount(owner, minlength=n_fields), k).astype(float)
    if not need.any():
        return None, None
    if n_fields > LP_EXACT_FIELDS:
        return _dual_bound(owner, star, n_fields, n_stars, need, upper), "dual"
    from scipy.optimize import linprog
    from scipy.sparse import csr_matrix

    rows = need > 0
    a = csr_matrix((np.ones(owner.size), (owner, star)), shape=(n_fields, n_stars))[rows]
    res = linprog(np.ones(n_stars), A_ub=-a, b_ub=-need[rows], bounds=(0, 1), method="highs-ipm")
    if res.status != 0:
        return None, None
    return float(res.fun), "lp"


def _dual_bound(owner, star, n_fields, n_stars, need, upper=None):
    """The best Lagrangian-dual value of the covering LP over DUAL_ITERATIONS subgradient steps (Polyak steps
    towards the greedy cover's size, halved after 10 steps without a better bound). Each step is two products
    with the (field, star) incidence matrix, scipy's sparse ones (2.7x faster than bincounts of gathers)."""
    from scipy.sparse import csr_matrix

    a = csr_matrix((np.ones(owner.size), (owner, star)), shape=(n_fields, n_stars))
    a_t = a.T.tocsr()
    members = np.diff(a.indptr).astype(float)
    y = 0.5 * need / np.maximum(members, 1.0)  # half of each field's need spread over its stars
    target = float(upper if upper is not None else need.sum())  # at least the optimum: a cover's size
    best, lam, stall = 0.0, 1.0, 0
    for _ in range(DUAL_ITERATIONS):
        reduced = 1.0 - a_t @ y
        x = reduced < 0.0
        value = float(need @ y + reduced[x].sum())
        if value > best + 1e-9:
            best, stall = value, 0
        else:
            stall += 1
            if stall >= 10:
                lam, stall = lam / 2.0, 0
        g = need - a @ x.astype(np.float64)
        gg = float(g @ g)
        if gg == 0.0:
            break
        y = np.maximum(0.0, y + lam * max(target - value, 0.0) / gg * g)
    return best


def detection_fields(source, catalog, sensor, detections, detect_mag, tolerance_deg=2.0, roll_step_deg=15.0):
    """(owner, star, n_fields) of the identification objective: each grid field's ``detections`` brightest
    stars of ``source`` to ``detect_mag`` (what a sensor detects first), kept where they are in ``catalog``."""
    seen = source.take(np.flatnonzero(np.asarray(source.vmag) <= detect_mag))
    owner, star, n_fields = covering_fields(seen, sensor, tolerance_deg, roll_step_deg, "rectangle")
    order = np.lexsort((star, np.asarray(seen.vmag)[star], owner))  # brightest first in each field
    owner, star = owner[order], star[order]
    place = np.arange(owner.size) - np.searchsorted(owner, owner)
    owner, star = owner[place < detections], star[place < detections]
    ids = np.asarray(catalog.id)
    by_id = np.argsort(ids, kind="stable")
    at = np.searchsorted(ids[by_id], np.asarray(seen.id)[star])
    at = np.minimum(at, ids.size - 1)
    found = ids[by_id][at] == np.asarray(seen.id)[star]
    keep = np.flatnonzero(found)
    owner, star = owner[keep], by_id[at[keep]]
    order = np.lexsort((star, owner))
    return owner[order], star[order], n_fields


def repair_to_certificate(catalog, kept, rank, sensor, k, max_rounds=30, progress=None, memo=None):
    """Add stars (first by ``rank``) until the certificate proves ``k`` in the true field at every attitude.

    Each round certifies the kept stars and, at every witness it finds (a real attitude whose true field
    holds fewer than ``k``), adds the first-ranked stars of that field until it holds ``k``: stars go only
    where an attitude shows the need. A round's stars are the last round's and more, so its certificate
    starts from the last one's cells: the cells that proved ``k`` prove it still, and only the short ones are
    bounded again (``certify(grown_from=...)``); a set the ``memo`` (:class:`~starsieve.screening.memo.ScreenMemo`,
    shared by a search's tries) certified before is not certified again. Returns (kept mask, certificate, stars
    added per round).
    """
    xyz = catalog.unit_vectors()
    index = FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=sensor.circumscribed_radius_deg)
    memo = memo or ScreenMemo()
    kept = kept.copy()
    added, last = [], [None]

    def certified():
        cert, last[0] = memo.certify(catalog.take(np.flatnonzero(kept)), sensor, k, last[0])
        return cert

    for _ in range(max_rounds):
        cert = certified()
        if progress is not None:
            progress(1, 1, f"certificate: {cert['holes']} cells short of {k}")
        if cert["outcome"] != "refuted" or (added and added[-1] == 0):
            return kept, cert, added
        holes = np.array([h[:3] for h in cert["hole_cells"]], float).reshape(-1, 3)
        offsets, near = index.cone_batch(holes[:, 0], holes[:, 1], sensor.circumscribed_radius_deg)
        n = 0
        for h, (ra, dec, roll) in enumerate(holes):  # each a witness: its cell's centre at the roll found
            cone = near[offsets[h]:offsets[h + 1]]
            inside = cone[in_shrunk_field(xyz[cone], sensor, ra, dec, roll, 0.0)]
            have = int(np.count_nonzero(kept[inside]))
            if have < k:
                cand = inside[~kept[inside]]
                cand = cand[np.lexsort((cand, rank[cand]))][:k - have]
                kept[cand] = True
                n += cand.size
        added.append(n)
    return kept, certified(), added


def grid_incidence(catalog, sensor, tolerance_deg, roll_step_deg, shape, objective, detections, detect_mag, source,
                   memo=None):
    """(owner, star, n_fields) of the grid's fields for ``objective`` (field or detections); with a ``memo``, a
    field grid made before for a catalog holding this one's stars is restricted to them, not made again."""
    if objective == "detections":
        if source is None:
            raise ParameterError("greedy-cover objective=detections needs the source catalog (the stars detected)")
        if shape != "rectangle":
            raise ParameterError("greedy-cover objective=detections covers the true field: use shape=rectangle")
        return detection_fields(source, catalog, sensor, detections, detect_mag, tolerance_deg, roll_step_deg)
    if memo is None:
        return covering_fields(catalog, sensor, tolerance_deg, roll_step_deg, shape)
    key = ("field", sensor.fov_x_deg, sensor.fov_y_deg, sensor.shape, float(tolerance_deg), float(roll_step_deg), shape)
    return memo.fields(catalog, key, lambda: covering_fields(catalog, sensor, tolerance_deg, roll_step_deg, shape))


def add_lower_bound(record, catalog, sensor, source=None, memo=None):
    """Add the lower bound (``lp_lower_bound``, ``lower_bound_method``, ``gap_to_lp``) to the record of a
    greedy cover of ``catalog`` made with ``lower_bound=False``, from the grid its record names: what a search
    that made many covers computes once, for the one it keeps."""
    owner, star, n_fields = grid_incidence(catalog, sensor, record["tolerance_deg"], record["roll_step_deg"],
                                           record["shape"], record["objective"], record.get("detections"),
                                           record.get("detect_mag"), source, memo)
    _bound_into(record, owner, star, n_fields, len(catalog), record["min_stars"], record["grid_cover"])


def _bound_into(record, owner, star, n_fields, n_stars, k, cover):
    lb, how = lp_lower_bound(owner, star, n_fields, n_stars, k, upper=cover)
    record["lp_lower_bound"] = None if lb is None else round(lb, 3)
    record["lower_bound_method"] = how
    record["gap_to_lp"] = None if not lb else round(cover / lb - 1.0, 4)


def _certified_record(k, cert, added):
    """A step record's ``certified_min``: what was asked, what the repaired stars' certificate proved."""
    return {"asked": int(k), "proved": cert["certified_min"], "passes": cert["passes"], "outcome": cert["outcome"],
            "added_per_round": added, "worst": (cert["witnesses"] or cert["worst"])[:1]}


def rows_of(base, sub):
    """Mask of the rows of ``base`` that ``sub`` (a selection from it) holds, by id and place: a catalog may
    repeat an id (bigsky has 254 such entries), and only the entry chosen is the one kept."""
    chosen = set(zip(sub.id.tolist(), sub.ra_deg.tolist(), sub.dec_deg.tolist()))
    return np.fromiter((k in chosen for k in zip(base.id.tolist(), base.ra_deg.tolist(), base.dec_deg.tolist())),
                       bool, len(base))


def certified_step(step, base, sensor, k, pool=None, progress=None, memo=None):
    """``step`` (a selection from ``base``) repaired until the certificate proves ``k`` stars in the true
    field at every attitude (:func:`repair_to_certificate`, ``pool`` stars of ``base`` ranked last), its record
    gaining ``certified_min`` as greedy-cover's: what ``--pool-mag auto`` asks of a method that does not
    prove itself."""
    kept = rows_of(base, step.catalog)
    rank = selection_rank(base, pool)
    kept, cert, added = repair_to_certificate(base, kept, rank, sensor, k, progress=progress, memo=memo)
    stale = ("fewest_in_field_up_to_n", "fields_below_min_stars")  # the method's counts, before the repair
    record = {**{key: v for key, v in step.record.items() if key not in stale},
              "certified_min": _certified_record(k, cert, added), "kept": int(kept.sum())}
    return StepResult(step.name, base.take(np.flatnonzero(kept)), record)


def greedy_cover_selection(catalog, sensor, min_stars=None, tolerance_deg=2.0, roll_step_deg=15.0,
                           shape="rectangle", objective="field", detections=10, detect_mag=None,
                           certified_min=None, pool=None, source=None, lower_bound="lp", progress=None, memo=None):
    """Greedy multicover of the grid of fields (see module doc), with the LP bound in the record.

    ``objective='detections'`` covers, instead of each field's stars, those
    among its ``detections`` brightest stars of ``source`` (to ``detect_mag``):
    a matcher that looks at the brightest detections finds ``min_stars`` of
    the catalog there. ``pool`` stars rank last (taken only where the rest
    fall short). ``certified_min`` then adds stars until the certificate
    (:mod:`starsieve.sky.certificate`) proves that many in the true field at
    every attitude. ``lower_bound``: 'lp' (or True) records the bound of :func:`lp_lower_bound`, 'none' (or
    False) does not. ``progress(done, total, stage)`` is told each stage. ``memo``: a search's
    :class:`~starsieve.screening.memo.ScreenMemo` (the grid's fields and certificates its tries share).
    """

    k = min_stars or sensor.min_stars
    lower_bound = lower_bound in (True, "lp")

    def stage(name, done):  # each stage shows as its own bar while it runs: 0 of 1, then 1 of 1
        if progress:
            progress(int(done), 1, f"greedy cover: {name}")
    stage("the grid's fields", False)
    if objective == "detections":
        detect_mag = sensor.detect_mag if detect_mag is None else detect_mag
    owner, star, n_fields = grid_incidence(catalog, sensor, tolerance_deg, roll_step_deg, shape, objective,
                                           detections, detect_mag, source, memo)
    stage("the grid's fields", True)
    stage("the cover", False)
    pool = np.zeros(len(catalog), bool) if pool is None else np.asarray(pool, bool)
    rank = selection_rank(catalog, pool)
    kept_mask = greedy_cover(owner, star, n_fields, len(catalog), rank, k)
    stage("the cover", True)
    record = {"min_stars": k, "shape": shape, "objective": objective, "tolerance_deg": tolerance_deg,
              "roll_step_deg": roll_step_deg if shape == "rectangle" else None, "fields": int(n_fields)}
    if objective == "detections":
        record.update(detections=int(detections), detect_mag=float(detect_mag))
    record["grid_cover"] = int(kept_mask.sum())
    if lower_bound:
        stage("the LP lower bound", False)
        _bound_into(record, owner, star, n_fields, len(catalog), k, int(kept_mask.sum()))
        stage("the LP lower bound", True)
    if certified_min:
        kept_mask, cert, added = repair_to_certificate(catalog, kept_mask, rank, sensor, certified_min,
                                                       progress=progress, memo=memo)
        record["certified_min"] = _certified_record(certified_min, cert, added)
    if pool.any():
        record["pool_stars"] = int(np.count_nonzero(kept_mask & pool))
    kept = catalog.take(np.flatnonzero(kept_mask))
    record.update(input=len(catalog), kept=len(kept))
    return StepResult("greedy-cover", kept, record)
