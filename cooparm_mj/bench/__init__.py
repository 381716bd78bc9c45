"""``cooparm bench``: benchmark groups, each a function ``rows(quick) -> list[BenchRow]``.

``plant`` (µs per ``mj_step`` and real-time factor per preset), ``model`` (one ``(A_hat, B_hat)``),
``loop`` (closed loop and Rerun logging over bare plant stepping, same run) and ``env`` (dm_control
environment steps over bare plant stepping, same run). Rows are medians after a warm-up.
"""

from __future__ import annotations

from collections.abc import Callable

from cooparm_mj.bench.env import env_rows
from cooparm_mj.bench.harness import BenchRow, median_time
from cooparm_mj.bench.rows import loop_rows, model_rows, plant_rows

__all__ = ["BENCHMARKS", "BenchRow", "median_time", "run_benchmarks"]

BENCHMARKS: dict[str, Callable[[bool], list[BenchRow]]] = {
    "plant": plant_rows,
    "model": model_rows,
    "loop": loop_rows,
    "env": env_rows,
}


def run_benchmarks(names: list[str] | None = None, *, quick: bool = False) -> list[BenchRow]:
    """The rows of the groups ``names`` (all when None), in :data:`BENCHMARKS` order."""
    rows: list[BenchRow] = []
    for name, fn in BENCHMARKS.items():
        if names is None or name in names:
            rows.extend(fn(quick))
    return rows
