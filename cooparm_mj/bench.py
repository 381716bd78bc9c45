"""Benchmark harness: medians over repeated runs after a warm-up, one row per measured figure.

Rows are ``{"name", "value", "unit"}``. Other subsystems add their rows through ``BENCHMARKS``:
each entry is a function returning a list of rows.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import NamedTuple

import mujoco

from controllers.params import PRESETS, load_preset
from cooparm_mj.plant import build_model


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


def plant_step_cost(preset: str, *, nstep: int = 2000, repeats: int = 7) -> float:
    """Median seconds per ``mj_step`` of the bare two-arm plant (zero torque, from qpos0)."""
    model = build_model(load_preset(preset))
    data = mujoco.MjData(model)

    def run() -> None:
        mujoco.mj_resetData(model, data)
        mujoco.mj_step(model, data, nstep)

    return median_time(run, repeats=repeats) / nstep


def plant_rows(quick: bool = False) -> list[BenchRow]:
    rows = []
    for preset in PRESETS:
        dt = load_preset(preset).plant.timestep
        cost = plant_step_cost(preset, nstep=500 if quick else 2000, repeats=3 if quick else 7)
        rows.append(BenchRow(f"plant/{preset}/step", cost * 1e6, "us"))
        rows.append(BenchRow(f"plant/{preset}/real_time_factor", dt / cost, "x"))
    return rows


def model_rows(quick: bool = False) -> list[BenchRow]:
    """``model/estimate``: median wall time of one ``ClosedChainModel.estimate`` (paper preset) at a new
    random state, via ``controllers.closed_chain.bench_estimate``."""
    from controllers.closed_chain import bench_estimate

    cost = bench_estimate(load_preset("paper"), n=300 if quick else 2000)
    return [BenchRow("model/estimate", cost * 1e6, "us")]


BENCHMARKS: dict[str, Callable[[bool], list[BenchRow]]] = {"plant": plant_rows, "model": model_rows}


def run_benchmarks(names: list[str] | None = None, *, quick: bool = False) -> list[BenchRow]:
    rows: list[BenchRow] = []
    for name, fn in BENCHMARKS.items():
        if names is None or name in names:
            rows.extend(fn(quick))
    return rows
