"""Timing helpers shared by the benchmark scripts (medians of repeats, single thread)."""
from __future__ import annotations

import statistics
import time
from typing import Any, Callable

__all__ = ["median_time", "median_time_and_result"]


def median_time_and_result(fn: Callable[[], Any], repeats: int = 5) -> tuple[float, Any]:
    """Median wall time of ``repeats`` calls of ``fn`` [s] and the last result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def median_time(fn: Callable[[], Any], repeats: int = 5) -> float:
    """Median wall time of ``repeats`` calls of ``fn`` [s]."""
    return median_time_and_result(fn, repeats)[0]
