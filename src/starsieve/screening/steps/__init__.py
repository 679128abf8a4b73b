"""The screening steps of seed 000, one module each.

Every step takes a :class:`~starsieve.catalog.Catalog` and returns a
:class:`StepResult`: the stars it kept and a record of what it did.
"""

from __future__ import annotations

from .brightest_per_fov import brightest_per_fov
from .close_pairs import PAIR_POLICIES, DepthSteps, close_pairs
from .isolation import isolation
from .magnitude_limit import magnitude_limit
from .result import StepResult

__all__ = ["StepResult", "magnitude_limit", "close_pairs", "DepthSteps", "PAIR_POLICIES", "isolation", "brightest_per_fov"]
