"""Step 1: keep the stars at or brighter than the limiting magnitude."""

from __future__ import annotations

import numpy as np

from .result import StepResult


def magnitude_limit(catalog, mag_limit):
    """Stars with V <= ``mag_limit``, brightest first (ties by id)."""
    kept = catalog.take(np.flatnonzero(catalog.vmag <= mag_limit)).sorted_by_magnitude()
    return StepResult("magnitude_limit", kept, {"mag_limit": float(mag_limit), "input": len(catalog),
                                                "kept": len(kept)})
