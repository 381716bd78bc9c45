"""Benchmark rows of the dm_control environment: environment steps per second and their cost over
bare plant stepping.

The environment is ``track`` (its references drawn in a box of 5 cm, 5 cm, 0.05 rad, so that the held
beam stays within the termination bound) as a learner gets it: randomised start (the seeded offset of the initial
pose) and the termination checks of every step (grasp violation, jaw-face error, saturated action)
included. Each repeat resets the environment (not timed), copies its randomised start into a bare
``mujoco.MjData`` of the same compiled model, and then times ``nstep`` control steps of each, one
after the other: ``env.step(a)`` (action check, torques, physics, observer, observation, reward,
termination) against ``mj_step(model, data, n_sub_steps)`` with the same torques. The action is the
static holding torque of the start state (:func:`cooparm_mj.plant.builder.holding_torques`, over
the limits), so both compute the same trajectory and the beam is not lost within the timed window
(1 s of simulated time at ``fast``, 0.3 s at ``paper``). Overhead = env time / bare time - 1, the
median of the per-repeat ratios (interleaved, so that a busy moment of a shared machine hits both);
the step rates are medians too. Each preset runs at its own control step (``plant.control_timestep``:
1 ms = 10 physics steps at ``paper``, 20 ms = 20 physics steps at ``fast``), reported as
``env/{preset}/control_timestep``.
"""

from __future__ import annotations

import statistics
import time

import mujoco
import numpy as np

from cooparm_mj.bench.harness import BenchRow
from cooparm_mj.plant.builder import holding_torques
from cooparm_mj.plant.params import load_preset
from cooparm_mj.suite import load

__all__ = ["env_rows", "env_step_costs", "PRESETS"]

PRESETS = ("fast", "paper")
WINDOW = {"fast": 1.0, "paper": 0.3}  # s of simulated time timed per repeat
SMALL_BOX = (0.05, 0.05, 0.05)  # m, m, rad: references near the held beam (the cost is the same)


def env_step_costs(preset: str, *, repeats: int = 7) -> tuple[float, float, float]:
    """Median seconds per control step of the ``track`` environment and of bare ``mj_step`` with the
    same sub-steps and torques, and the median of their per-repeat ratio (module docstring)."""
    env = load("track", preset=preset, task_kwargs={"random": 0, "box": SMALL_BOX})
    physics = env.physics
    nsub = int(round(env.control_timestep() / physics.timestep()))
    nstep = int(round(WINDOW[preset] / env.control_timestep()))
    model = physics.model.ptr
    data = mujoco.MjData(model)
    limits = physics.torque_limits()

    def repeat() -> tuple[float, float]:
        env.reset()
        data.qpos[:], data.qvel[:], data.time = physics.data.qpos, physics.data.qvel, physics.data.time
        tau = holding_torques(model, data)
        action = np.clip(tau / limits, -1.0, 1.0)
        t0 = time.perf_counter()
        for _ in range(nstep):
            ts = env.step(action)
        t_env = time.perf_counter() - t0
        if ts.last():
            raise RuntimeError(f"env bench: the held beam was lost ({env.task.termination_reason})")
        data.ctrl[:] = action * limits
        t0 = time.perf_counter()
        for _ in range(nstep):
            mujoco.mj_step(model, data, nsub)
        return t_env / nstep, (time.perf_counter() - t0) / nstep

    repeat()  # warm-up
    pairs = [repeat() for _ in range(repeats)]
    t_env = statistics.median(p[0] for p in pairs)
    t_bare = statistics.median(p[1] for p in pairs)
    return t_env, t_bare, statistics.median(p[0] / p[1] for p in pairs)


def env_rows(quick: bool = False) -> list[BenchRow]:
    """``env/{preset}/steps_per_s``, ``env/{preset}/bare_steps_per_s`` and ``env/{preset}/overhead``
    (per cent over bare stepping) for the fast and paper presets."""
    rows = []
    for preset in PRESETS:
        env_cost, bare_cost, ratio = env_step_costs(preset, repeats=3 if quick else 9)
        rows.append(BenchRow(f"env/{preset}/control_timestep", load_preset(preset).plant.control_timestep, "s"))
        rows.append(BenchRow(f"env/{preset}/steps_per_s", 1.0 / env_cost, "1/s"))
        rows.append(BenchRow(f"env/{preset}/bare_steps_per_s", 1.0 / bare_cost, "1/s"))
        rows.append(BenchRow(f"env/{preset}/overhead", 100.0 * (ratio - 1.0), "%"))
    return rows
