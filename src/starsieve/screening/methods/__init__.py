"""Ways to choose the navigation stars from the screened base catalog (steps 1-2).

``mc`` is seed 000's step 3; the others are its alternatives, compared side
by side by :mod:`starsieve.evaluation.compare`:

``magnitude``     the base catalog itself (limit and close pairs only)
``mc``            N_B brightest per circumscribed field over M random boresights
``exact``         the limit of ``mc`` as M grows, computed without sampling
``lattice``       N_B brightest per field over a fixed lattice of centres
``equal-area``    the n brightest per HEALPix cell
``greedy-cover``  brightest-first greedy multicover of the true field (LP bound)
"""

from __future__ import annotations

from ...errors import ParameterError
from ..steps.brightest_per_fov import brightest_per_fov
from ..steps.result import StepResult

__all__ = ["METHODS", "select"]

METHODS = ("magnitude", "mc", "exact", "lattice", "equal-area", "greedy-cover")


def select(method, base, sensor, ra_deg=None, dec_deg=None, progress=None, **options):
    """Step 3 by ``method`` on the base catalog; ``ra_deg``/``dec_deg`` are mc's boresights."""
    if method == "mc":
        return brightest_per_fov(base, sensor, ra_deg, dec_deg, progress=progress)
    if method == "magnitude":
        return StepResult("magnitude_only", base, {"input": len(base), "kept": len(base)})
    if method == "exact":
        from .exact import exact_selection

        return exact_selection(base, sensor)
    if method == "lattice":
        from .lattice import lattice_selection

        return lattice_selection(base, sensor, **options)
    if method == "equal-area":
        from .equal_area import equal_area_selection

        return equal_area_selection(base, sensor, **options)
    if method == "greedy-cover":
        from .greedy_cover import greedy_cover_selection

        return greedy_cover_selection(base, sensor, **options)
    raise ParameterError(f"method = {method!r} is not one of {', '.join(METHODS)}")
