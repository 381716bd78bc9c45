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

Where a step's time goes (``env/{preset}/us/{part}``, µs per control step, medians over repeats):
the same window replays ``control.Environment.step``'s calls one by one with a clock between them
(``action``: ``before_step``, the action check and the torques; ``physics``: the sub-steps and the
warning check; ``readout``: the plant's per-state snapshot, :meth:`Physics.beam_snapshot`, which the
reward would otherwise build; ``reward``; ``observation``: the observer, the estimator and the
dictionary; ``termination``; ``rest``: ``after_step`` and the ``TimeStep``), beside ``bare``, the
same sub-steps of bare ``mj_step``. ``physics`` exceeds ``bare`` by what the Python in between costs
the plant (its code and data evicted from the caches) and by the warning check. The clocks add about
0.1 µs per part.
"""

from __future__ import annotations

import statistics
import time

import dm_env
import mujoco
import numpy as np

from cooparm_mj.bench.harness import BenchRow
from cooparm_mj.plant.builder import holding_torques
from cooparm_mj.plant.params import load_preset
from cooparm_mj.suite import load

__all__ = ["env_rows", "env_step_costs", "env_step_parts", "PARTS", "PRESETS"]

PRESETS = ("fast", "paper")
WINDOW = {"fast": 1.0, "paper": 0.3}  # s of simulated time timed per repeat
SMALL_BOX = (0.05, 0.05, 0.05)  # m, m, rad: references near the held beam (the cost is the same)
PARTS = ("action", "physics", "readout", "reward", "observation", "termination", "rest", "bare")


def env_step_costs(preset: str, *, repeats: int = 7) -> tuple[float, float, float]:
    """Median seconds per control step of the ``track`` environment and of bare ``mj_step`` with the
    same sub-steps and torques, and the median of their per-repeat ratio (module docstring)."""
    env, nsub, nstep = _bench_env(preset)
    physics = env.physics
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


def _bench_env(preset: str):
    """The benchmark's environment, its sub-steps per control step and its number of timed steps."""
    env = load("track", preset=preset, task_kwargs={"random": 0, "box": SMALL_BOX})
    nsub = int(round(env.control_timestep() / env.physics.timestep()))
    return env, nsub, int(round(WINDOW[preset] / env.control_timestep()))


def env_step_parts(preset: str, *, repeats: int = 7) -> dict[str, float]:
    """Median µs per control step of each part of :data:`PARTS` (module docstring), ``track`` as
    in :func:`env_step_costs`."""
    env, nsub, nstep = _bench_env(preset)
    physics, task = env.physics, env.task
    model = physics.model.ptr
    data = mujoco.MjData(model)
    limits = physics.torque_limits()
    clock = time.perf_counter

    def repeat() -> list[float]:
        env.reset()
        data.qpos[:], data.qvel[:], data.time = physics.data.qpos, physics.data.qvel, physics.data.time
        action = np.clip(holding_torques(model, data) / limits, -1.0, 1.0)
        acc = [0.0] * 7
        for _ in range(nstep):  # control.Environment.step, call by call
            t0 = clock()
            task.before_step(action, physics)
            t1 = clock()
            physics.step(nsub)
            t2 = clock()
            physics.beam_snapshot()
            t3 = clock()
            reward = task.get_reward(physics)
            t4 = clock()
            observation = task.get_observation(physics)
            t5 = clock()
            discount = task.get_termination(physics)
            t6 = clock()
            task.after_step(physics)
            dm_env.TimeStep(dm_env.StepType.MID, reward, 1.0, observation)
            t7 = clock()
            for k, dt in enumerate((t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4, t6 - t5, t7 - t6)):
                acc[k] += dt
        if discount is not None:
            raise RuntimeError(f"env bench: the held beam was lost ({task.termination_reason})")
        data.ctrl[:] = action * limits
        t0 = clock()
        for _ in range(nstep):
            mujoco.mj_step(model, data, nsub)
        acc.append(clock() - t0)
        return [1e6 * a / nstep for a in acc]

    repeat()  # warm-up
    runs = [repeat() for _ in range(repeats)]
    return {part: statistics.median(run[k] for run in runs) for k, part in enumerate(PARTS)}


def env_rows(quick: bool = False) -> list[BenchRow]:
    """``env/{preset}/steps_per_s``, ``env/{preset}/bare_steps_per_s``, ``env/{preset}/overhead``
    (per cent over bare stepping) and ``env/{preset}/us/{part}`` (:func:`env_step_parts`) for the
    fast and paper presets."""
    rows = []
    for preset in PRESETS:
        env_cost, bare_cost, ratio = env_step_costs(preset, repeats=3 if quick else 9)
        rows.append(BenchRow(f"env/{preset}/control_timestep", load_preset(preset).plant.control_timestep, "s"))
        rows.append(BenchRow(f"env/{preset}/steps_per_s", 1.0 / env_cost, "1/s"))
        rows.append(BenchRow(f"env/{preset}/bare_steps_per_s", 1.0 / bare_cost, "1/s"))
        rows.append(BenchRow(f"env/{preset}/overhead", 100.0 * (ratio - 1.0), "%"))
        for part, us in env_step_parts(preset, repeats=3 if quick else 9).items():
            rows.append(BenchRow(f"env/{preset}/us/{part}", us, "us"))
    return rows
