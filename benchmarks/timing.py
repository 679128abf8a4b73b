"""The timer the benchmark scripts share: best wall time of repeated calls."""

from __future__ import annotations

import time


def best_of(fn, repeat):
    """(best seconds of ``repeat`` calls of ``fn``, what the last call returned)."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out
