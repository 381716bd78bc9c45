"""Benchmark rows of the plant, the model and the closed loop (see :mod:`cooparm_mj.bench.harness`)."""

from __future__ import annotations

import statistics
import time

import mujoco

from cooparm_mj.bench.harness import BenchRow, median_time
from cooparm_mj.plant.builder import build_model
from cooparm_mj.plant.params import PRESETS, load_preset

__all__ = ["loop_rows", "model_rows", "plant_rows", "plant_step_cost"]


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
    random state, via ``controllers.model.closed_chain.bench_estimate``."""
    from controllers.model.closed_chain import bench_estimate

    cost = bench_estimate(load_preset("paper"), n=300 if quick else 2000)
    return [BenchRow("model/estimate", cost * 1e6, "us")]


def loop_rows(quick: bool = False) -> list[BenchRow]:
    """The closed loop (plant + observer + controller, logging off) and with Rerun logging at the
    default decimation (including the final flush of the buffered columns), each against bare plant
    stepping of the same simulated time, in one run:
    the paper scenario for 1 s (0.3 s when quick), medians of 5 (3) runs."""
    import dataclasses
    import tempfile
    from pathlib import Path

    from cooparm_mj.closedloop.loop import run_closed_loop
    from cooparm_mj.closedloop.recording import Recorder
    from cooparm_mj.closedloop.scenario import load_scenario

    duration, repeats = (0.3, 3) if quick else (1.0, 5)
    scenario = dataclasses.replace(load_scenario("paper"), duration=duration)
    params = scenario.plant_params()
    model = build_model(params)
    data = mujoco.MjData(model)
    nstep = int(round(duration / params.plant.timestep))

    def bare() -> None:
        mujoco.mj_resetData(model, data)
        mujoco.mj_step(model, data, nstep)

    walls: dict[str, list[float]] = {"bare": [], "loop": [], "logged": []}
    for _ in range(repeats):  # interleaved, so that a slow spell of the machine hits all three alike
        walls["bare"].append(median_time(bare, repeats=1, warmup=0))
        walls["loop"].append(run_closed_loop(scenario, progress=False).wall_time_s)
        with tempfile.TemporaryDirectory() as tmp:
            rec = Recorder(Path(tmp) / "b.rrd", params=scenario.params)
            wall = run_closed_loop(scenario, progress=False, on_tick=rec.tick, on_start=rec.start).wall_time_s
            t0 = time.perf_counter()
            rec.close()  # the buffered columns are sent here: part of logging's cost
            walls["logged"].append(wall + time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in walls.items()}
    return [
        BenchRow("loop/paper/bare_plant_wall", med["bare"] / duration, "s/s"),
        BenchRow("loop/paper/closed_loop_wall", med["loop"] / duration, "s/s"),
        BenchRow("loop/paper/closed_loop_over_plant", med["loop"] / med["bare"], "x"),
        BenchRow("loop/paper/logged_wall", med["logged"] / duration, "s/s"),
        BenchRow("loop/paper/logging_overhead", 100.0 * (med["logged"] / med["loop"] - 1.0), "%"),
        BenchRow("loop/paper/real_time_factor", duration / med["loop"], "x"),
    ]
