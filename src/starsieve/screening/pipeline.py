"""The seed-000 screening pipeline and its check loop.

Steps: magnitude limit -> close pairs -> brightest N_B per circumscribed
field over M random boresights. Check: every sampled field must hold at least
``min_stars`` stars of the result; while one does not, the limiting magnitude
is raised by ``mag_step`` and the steps run again on the same boresights.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import StarsieveError
from ..seeding import rngs_for
from ..sky.fields import field_counts
from ..sky.geometry import random_boresights
from .methods import select
from .methods.greedy_cover import certified_step
from .steps import close_pairs, isolation, magnitude_limit

__all__ = ["ScreeningResult", "screen"]


@dataclass
class ScreeningResult:
    """The steps of the final round, every round's record, and the boresights used."""
    steps: list
    rounds: list
    sensor: object
    boresights: tuple = field(repr=False)

    @property
    def catalog(self):
        """The navigation catalog (the last step's stars)."""
        return self.steps[-1].catalog


def _check(step3, sensor, ra, dec):
    """(fewest stars of the result in a sampled field, fields below ``min_stars``).

    Step 3's record settles both when min_stars <= N and some field holds
    fewer than N stars (see :func:`steps.brightest_per_fov`); otherwise the
    result is counted field by field.
    """
    rec = step3.record
    if "fewest_in_field_up_to_n" in rec and sensor.min_stars <= sensor.stars_per_fov \
            and rec["fewest_in_field_up_to_n"] < sensor.stars_per_fov:
        return rec["fewest_in_field_up_to_n"], rec["fields_below_min_stars"]
    counts = field_counts(step3.catalog, sensor, ra, dec, shape="circumscribed")
    return int(counts.min()), int(np.count_nonzero(counts < sensor.min_stars))


def screen(catalog, sensor, samples=100_000, seed=0, pair_policy="fainter-of-pair", mag_step=0.1,
           max_rounds=50, progress=None, method="mc", method_options=None, isolation_arcmin=None,
           isolation_mag=None, pool_mag=None, depth_steps=None, certified_min=None, memo=None):
    """Run the screening with the check loop; returns a :class:`ScreeningResult`.

    ``catalog`` must already be at the wanted epoch. ``progress`` is an
    optional callable ``progress(done, total, stage)``. ``method`` picks
    step 3 (:data:`starsieve.screening.methods.METHODS`; ``mc`` is the
    paper's) with ``method_options``; the check always runs on the M sampled
    boresights. ``isolation_arcmin`` adds :func:`~starsieve.screening.steps.isolation`
    after the close pairs (neighbours to ``isolation_mag``, default the limit + 1,
    taken from ``catalog`` itself: pass the full source). ``pool_mag`` adds a
    deeper pool: stars from the limit to ``pool_mag`` go through the close-pair
    and isolation steps with the rest, and the method (mc, exact, greedy-cover)
    takes them only where a field falls short. ``depth_steps``: a
    :class:`~starsieve.screening.steps.DepthSteps` of ``catalog`` at least as deep as every round's, with
    the sensor's close-pair distance and ``pair_policy``, gives steps 1 and 2 without running them again.
    ``certified_min``: step 3's stars are then repaired until the certificate proves that many in the true
    field at every attitude (:func:`~starsieve.screening.methods.greedy_cover.certified_step`), unless the
    method proved them itself. ``memo``: a search's :class:`~starsieve.screening.memo.ScreenMemo`, the work its
    tries share. Raises :class:`StarsieveError` for an empty catalog, or if no limit up to ``max_rounds`` steps above ``sensor.mag_limit`` (or the
    catalog's faintest star) satisfies the check.
    """
    if not isinstance(samples, (int, np.integer)) or isinstance(samples, bool) or samples < 1:
        raise StarsieveError(f"samples = {samples!r} must be a positive integer")
    if not (isinstance(mag_step, (int, float)) and 0.0 < mag_step <= 5.0):
        raise StarsieveError(f"mag_step = {mag_step!r} is out of range (0, 5]")
    if len(catalog) == 0:
        raise StarsieveError(f"{catalog.source or 'the catalog'}: no stars to screen")
    if isolation_arcmin is not None and not (isinstance(isolation_arcmin, (int, float)) and
                                             0.0 < isolation_arcmin <= 60.0):
        raise StarsieveError(f"isolation_arcmin = {isolation_arcmin!r} is out of range (0, 60]")
    if pool_mag is not None and not (isinstance(pool_mag, (int, float)) and math.isfinite(pool_mag) and
                                     sensor.mag_limit < pool_mag <= 30.0):
        raise StarsieveError(f"pool_mag = {pool_mag!r} must lie above mag_limit = {sensor.mag_limit} (and <= 30)")
    if sensor.mag_limit < float(np.min(catalog.vmag)):
        raise StarsieveError(f"mag_limit = {sensor.mag_limit} keeps no star: the brightest star of the catalog has "
                             f"V = {float(np.min(catalog.vmag)):.2f}")
    rng_build, _, _ = rngs_for(seed)
    ra, dec = random_boresights(rng_build, int(samples))
    rounds = []
    faintest = float(np.max(catalog.vmag))
    for k in range(max_rounds):
        s = sensor.with_mag_limit(round(sensor.mag_limit + k * mag_step, 6))
        tick = progress
        if progress is not None and k:
            tick = (lambda done, total, stage, k=k: progress(done, total, f"round {k + 1}: {stage}"))
        deepest = max(s.mag_limit, pool_mag) if pool_mag is not None else s.mag_limit
        if depth_steps is not None and deepest <= depth_steps.depth:
            if (depth_steps.min_sep_deg, depth_steps.policy) != (s.min_sep_deg, pair_policy):
                raise StarsieveError("depth_steps were made for another close-pair distance or policy")
            steps = depth_steps.steps(deepest)
        else:
            steps = [magnitude_limit(catalog, deepest)]
            steps.append(close_pairs(steps[-1].catalog, s.min_sep_deg, pair_policy))
        if isolation_arcmin:
            mag = isolation_mag if isolation_mag is not None else deepest + 1.0
            steps.append(isolation(steps[-1].catalog, catalog, isolation_arcmin, mag))
        base = steps[-1].catalog
        pool = np.asarray(base.vmag) > s.mag_limit if pool_mag is not None else None
        steps.append(select(method, base, s, ra, dec, progress=tick, pool=pool, source=catalog, memo=memo,
                            **(method_options or {})))
        if certified_min and "certified_min" not in steps[-1].record:
            steps[-1] = certified_step(steps[-1], base, s, certified_min, pool, progress=tick, memo=memo)
        fewest, deficient = _check(steps[-1], s, ra, dec)
        rounds.append({"round": k + 1, "mag_limit": s.mag_limit, "stars": [len(st.catalog) for st in steps],
                       "fewest_in_sampled_field": fewest, "fields_below_min_stars": deficient})
        if deficient == 0:
            return ScreeningResult(steps, rounds, s, (ra, dec))
        if s.mag_limit >= faintest:
            raise StarsieveError(
                f"even with every star of the catalog (V <= {faintest:.2f}, {len(catalog)} stars) a sampled "
                f"{sensor.fov_label()} deg field holds only {fewest} stars after the close-pair step, and the "
                f"matcher needs {sensor.min_stars}: use a deeper catalog, a larger field or a smaller --min-stars")
    raise StarsieveError(
        f"no limiting magnitude from {sensor.mag_limit} to {rounds[-1]['mag_limit']} ({max_rounds} rounds of "
        f"{mag_step}) gives every sampled field {sensor.min_stars} stars (fewest: "
        f"{rounds[-1]['fewest_in_sampled_field']}); raise --mag-limit or --mag-step")
