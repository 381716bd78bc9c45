"""Benchmark rows of the dm_control environment: environment steps per second and their cost over
bare plant stepping.

Both runs start from ``qpos0`` with zero torque, so they compute the same trajectory: the bare run
is ``mujoco.mj_step(model, data, n_sub_steps)`` per control step on its own copy of the same compiled
model; the environment run is ``env.step(zeros)`` of ``track`` (observer, observation, reward and
action check included). The two alternate, ``repeats`` times each, in the same process; the rows are
medians. Overhead = env time / bare time - 1. Each preset runs at its own control step
(``plant.control_timestep``: 1 ms = 10 physics steps at ``paper``, 20 ms = 20 physics steps at
``fast``), reported as ``env/{preset}/control_timestep``.
"""

from __future__ import annotations

import statistics
import time

import mujoco
import numpy as np

from cooparm_mj.bench.harness import BenchRow
from cooparm_mj.plant.builder import build_model
from cooparm_mj.plant.params import load_preset
from cooparm_mj.suite import load

__all__ = ["env_rows", "env_step_costs", "PRESETS"]

PRESETS = ("fast", "paper")


def env_step_costs(preset: str, *, nstep: int = 200, repeats: int = 7) -> tuple[float, float]:
    """Median seconds per control step of the ``track`` environment and of bare ``mj_step`` with
    the same number of sub-steps, measured alternately."""
    env = load("track", preset=preset, task_kwargs={"random": 0, "time_limit": 10.0 * nstep})
    nsub = int(round(env.control_timestep() / env.physics.timestep()))
    model = build_model(env.physics.params)
    data = mujoco.MjData(model)
    zeros = np.zeros(6)

    def run_env() -> float:
        env.reset()
        t0 = time.perf_counter()
        for _ in range(nstep):
            env.step(zeros)
        return time.perf_counter() - t0

    def run_bare() -> float:
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)
        t0 = time.perf_counter()
        for _ in range(nstep):
            mujoco.mj_step(model, data, nsub)
        return time.perf_counter() - t0

    run_env(), run_bare()  # warm-up
    t_env, t_bare = [], []
    for _ in range(repeats):
        t_env.append(run_env())
        t_bare.append(run_bare())
    return statistics.median(t_env) / nstep, statistics.median(t_bare) / nstep


def env_rows(quick: bool = False) -> list[BenchRow]:
    """``env/{preset}/steps_per_s``, ``env/{preset}/bare_steps_per_s`` and ``env/{preset}/overhead``
    (per cent over bare stepping) for the fast and paper presets."""
    rows = []
    for preset in PRESETS:
        env_cost, bare_cost = env_step_costs(preset, nstep=100 if quick else 300, repeats=3 if quick else 7)
        rows.append(BenchRow(f"env/{preset}/control_timestep", load_preset(preset).plant.control_timestep, "s"))
        rows.append(BenchRow(f"env/{preset}/steps_per_s", 1.0 / env_cost, "1/s"))
        rows.append(BenchRow(f"env/{preset}/bare_steps_per_s", 1.0 / bare_cost, "1/s"))
        rows.append(BenchRow(f"env/{preset}/overhead", 100.0 * (env_cost / bare_cost - 1.0), "%"))
    return rows
