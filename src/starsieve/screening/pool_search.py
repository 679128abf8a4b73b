"""The shallowest deeper pool that proves a catalog: what ``build --pool-mag auto`` searches.

A pool's stars (from the limit to a deeper magnitude) rank after the limit's, brightest first, so a cover drawn
from the deepest pool takes a deep star only where no brighter one serves: the faintest star it takes says how
deep the pool must be. The search tries the deepest depth first; if it proves, it tries the depth of the
faintest star taken, and if that fails, bisects between the two. The close pairs are found once, at the deepest
depth, and every try takes its steps 1 and 2 from there (:class:`~starsieve.screening.steps.DepthSteps`);
greedy-cover's lower bound is computed once, for the cover kept. A method that does not prove its stars itself
(mc, exact) has them repaired until the certificate proves ``min_stars``, the pool's stars last.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import StarsieveError
from ..sky.certificate import certify
from .methods.greedy_cover import add_lower_bound
from .memo import ScreenMemo
from .steps import DepthSteps

__all__ = ["POOL_STEP", "POOL_SPAN", "PoolSearch", "shallowest_proved_pool"]

POOL_STEP = 0.1  # the depths tried are this far apart ...
POOL_SPAN = 3.0  # ... from the limit to at most this much deeper, with no camera to give a detection limit


@dataclass
class PoolSearch:
    """What the search found: the screening ``result`` at the ``pool`` depth kept, every try (pool, stars,
    proved) in the order made, and why it stopped short of a proof (None when the pool kept proves)."""
    result: object
    pool: float
    tries: list = field(default_factory=list)
    stopped: str | None = None


def pool_depths(cat, sensor, top):
    """The depths a search tries: POOL_STEP apart from the limit to ``top`` (a detection limit; None: the
    catalog's faintest star, at most POOL_SPAN past the limit), the shallowest of each run of depths that hold
    the same stars; refused when there is none."""
    vmag = np.sort(np.asarray(cat.vmag))
    faintest = float(vmag[-1])
    reach = top if top is not None else min(faintest, sensor.mag_limit + POOL_SPAN)
    pools = [round(sensor.mag_limit + POOL_STEP * k, 3) for k in range(1, 1000)
             if sensor.mag_limit + POOL_STEP * k <= reach + 1e-9]
    if not pools:
        what = f"the detection limit {top:g}" if top is not None else f"the catalog's faintest star ({faintest:g})"
        raise StarsieveError(f"--pool-mag auto: {what} is not fainter than --mag-limit {sensor.mag_limit:g} by "
                             f"{POOL_STEP:g}: no deeper pool to draw on")
    held = np.searchsorted(vmag, pools, side="right")  # the stars each pool holds: equal counts, equal catalogs
    keep = [k for k in range(len(pools)) if k == 0 or held[k] != held[k - 1]]
    return [pools[k] for k in keep], held[keep], vmag


def shallowest_proved_pool(cat, sensor, top, run_screen, pair_policy, lower_bound_later=False, tried=None):
    """The :class:`PoolSearch` (module doc) of catalog ``cat`` for ``sensor``: ``run_screen(pool, steps, extra,
    certified_min, memo)`` screens at one depth (``memo``: the :class:`~starsieve.screening.memo.ScreenMemo` every
    try shares); ``lower_bound_later``: greedy-cover's lower bound left out of every
    try and computed once for the cover kept; ``tried(pool, stars, proved)`` is told of each try."""
    pools, held, vmag = pool_depths(cat, sensor, top)
    steps = DepthSteps(cat, max(pools[-1], sensor.mag_limit), sensor.min_sep_deg, pair_policy)
    done, tries = {}, []
    memo = ScreenMemo()

    def attempt(k):
        if k not in done:
            result = run_screen(pools[k], steps, {"lower_bound": "none"} if lower_bound_later else {},
                                sensor.min_stars, memo)
            rec = result.steps[-1].record.get("certified_min") or {}
            if rec.get("asked") == sensor.min_stars:  # the method's own certificate decided it
                proved = rec["proved"] if rec["outcome"] == "proved" else min(rec["proved"], sensor.min_stars - 1)
            else:
                proved = certify(result.catalog, sensor)["certified_min"]
            tries.append((pools[k], len(result.catalog), proved))
            if tried is not None:
                tried(pools[k], len(result.catalog), proved)
            done[k] = (result, proved >= sensor.min_stars)
        return done[k][1]

    def kept(k, stopped=None):
        result = done[k][0]
        if lower_bound_later:
            add_lower_bound(result.steps[-1].record, result.steps[-2].catalog, result.sensor, cat, memo)
        return PoolSearch(result, pools[k], tries, stopped)

    deepest = len(pools) - 1
    if not attempt(deepest):
        if top is None or held[-1] == len(vmag):
            return kept(deepest, "the catalog has no star fainter; a deeper pool adds none" if held[-1] == len(vmag)
                        else f"{POOL_SPAN:g} mag past --mag-limit, as deep as it searches without a camera")
        return kept(deepest)
    taken = np.asarray(done[deepest][0].catalog.vmag)
    need = float(taken.max()) if taken.size else sensor.mag_limit
    fail, good = int(np.searchsorted(pools, need - 1e-9)) - 1, deepest  # the depths short of its faintest star
    if fail + 1 < good:  # the depth of the faintest star taken, then bisection if it fails
        if attempt(fail + 1):
            good = fail + 1
        else:
            fail += 1
    while good - fail > 1:
        mid = (fail + good) // 2
        if attempt(mid):
            good = mid
        else:
            fail = mid
    return kept(good)
