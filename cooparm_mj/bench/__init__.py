"""``cooparm bench``: benchmark groups, each a function ``rows(quick) -> list[BenchRow]``.

``plant`` (µs per ``mj_step`` and real-time factor per preset), ``model`` (one ``(A_hat, B_hat)``),
``loop`` (closed loop and Rerun logging over bare plant stepping, same run) and ``env`` (dm_control
environment steps over bare plant stepping, same run) run by default; ``law-cost`` (µs per control
tick of each built-in law, :mod:`~cooparm_mj.bench.law_cost`) and ``plant-levers`` (what each plant
lever buys in speed at fixed fidelity, :mod:`~cooparm_mj.bench.plant_levers`) on request
(``--only``). A group that takes a ``preset`` or ``repeat`` keyword gets ``cooparm bench --preset``
/ ``--repeat``. Rows are medians after a warm-up.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

from cooparm_mj.bench.env import env_rows
from cooparm_mj.bench.harness import BenchRow, median_time
from cooparm_mj.bench.law_cost import law_cost_rows
from cooparm_mj.bench.plant_levers import plant_lever_rows
from cooparm_mj.bench.rows import loop_rows, model_rows, plant_rows

__all__ = ["BENCHMARKS", "DEFAULT_GROUPS", "BenchRow", "median_time", "run_benchmarks"]

BENCHMARKS: dict[str, Callable[..., list[BenchRow]]] = {
    "plant": plant_rows,
    "model": model_rows,
    "loop": loop_rows,
    "env": env_rows,
    "law-cost": law_cost_rows,
    "plant-levers": plant_lever_rows,
}
DEFAULT_GROUPS = ("plant", "model", "loop", "env")  # what `cooparm bench` runs without --only


def run_benchmarks(
    names: list[str] | None = None, *, quick: bool = False, preset: str | None = None, repeat: int | None = None
) -> list[BenchRow]:
    """The rows of the groups ``names`` (:data:`DEFAULT_GROUPS` when None), in :data:`BENCHMARKS`
    order; ``preset`` and ``repeat`` (when given) go to the groups that take them."""
    rows: list[BenchRow] = []
    given = {k: v for k, v in (("preset", preset), ("repeat", repeat)) if v is not None}
    for name, fn in BENCHMARKS.items():
        if name in (DEFAULT_GROUPS if names is None else names):
            takes = inspect.signature(fn).parameters
            rows.extend(fn(quick, **{k: v for k, v in given.items() if k in takes}))
    return rows
