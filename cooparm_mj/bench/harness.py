"""Benchmark harness: medians over repeated runs after a warm-up, one row per measured figure.

Rows are ``{"name", "value", "unit"}``. The groups of rows live in their own modules
(:mod:`cooparm_mj.bench.rows`, :mod:`cooparm_mj.bench.env`) and are collected in
:data:`cooparm_mj.bench.BENCHMARKS`; this module is what they share.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import NamedTuple

__all__ = ["BenchRow", "median_time"]


class BenchRow(NamedTuple):
    name: str
    value: float
    unit: str

    def as_dict(self) -> dict:
        return self._asdict()


def median_time(fn: Callable[[], None], *, repeats: int = 7, warmup: int = 1) -> float:
    """Median wall time (s) of ``fn()`` over ``repeats`` calls after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)
