"""The timers the benchmark scripts share: best wall time of repeated calls."""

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


def best_over(fn, min_time):
    """(best seconds of repeated calls of ``fn``, what the last returned): at least three calls (the
    first touches fresh pages), over at least ``min_time`` s (the machine is shared and noisy)."""
    best, total, out, runs = float("inf"), 0.0, None, 0
    while total < min_time or runs < 3:
        runs += 1
        t = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t
        best, total = min(best, dt), total + dt
    return best, out
