"""``cooparm bench --only law-cost``: the cost per control tick of each built-in law.

The median wall time of ``compute(t, meas, ref)`` (the controller's whole tick: model, wrench,
switching, limits) at random states near the paper scenario's reference, after a warm-up, in this
process; per law the median and the interquartile range of the per-call times pooled over
interleaved passes. Timings depend on the machine and its load.
"""

from __future__ import annotations

import time

import numpy as np

from cooparm_mj.bench.harness import BenchRow

__all__ = ["LAWS", "law_cost_rows"]

LAWS = ("smc", "smc-sat", "smc-torque", "ct", "pd")


def law_cost_rows(quick: bool = False, *, repeat: int | None = None) -> list[BenchRow]:
    """``law-cost/<law>/median`` and ``law-cost/<law>/iqr`` (µs per tick): 3000 states x ``repeat``
    interleaved passes (default 5; ``quick``: 200 states x 1)."""
    from controllers.laws import Measurement, make_controller
    from controllers.model.closed_chain import ClosedChainModel
    from controllers.trajectory import beam_to_joint
    from cooparm_mj.closedloop.loop import resolve_gains
    from cooparm_mj.closedloop.scenario import load_scenario

    n, repeats = (200, 1) if quick else (3000, 5)
    repeats = repeats if repeat is None else repeat
    scenario = load_scenario("paper")
    model = ClosedChainModel(scenario.params)
    opts = dict(scenario.controller_options)
    laws = {name: make_controller(name, model, gains=resolve_gains(scenario, model, name), **opts) for name in LAWS}
    rng = np.random.default_rng(0)
    traj = scenario.trajectory()
    sag = model.beam.static_deflection()
    states = []
    for t in rng.uniform(0.0, scenario.duration, n):
        ref = beam_to_joint(traj(float(t)), scenario.params)
        meas = Measurement(
            float(t),
            ref.phi + 1e-3 * rng.standard_normal(6),
            ref.dphi + 1e-2 * rng.standard_normal(6),
            sag * (1 + 0.1 * rng.standard_normal(model.n_flex)),
            1e-3 * rng.standard_normal(model.n_flex),
            np.array([0.0, 50.0, 0.0]) + rng.standard_normal(3),
        )
        states.append((float(t), meas, ref))
    for law in laws.values():  # warm-up
        for t, meas, ref in states[: min(200, n)]:
            law.compute(t, meas, ref)
    times: dict[str, list[float]] = {name: [] for name in laws}
    clock = time.perf_counter
    for _ in range(repeats):
        for name, law in laws.items():
            for t, meas, ref in states:
                t0 = clock()
                law.compute(t, meas, ref)
                times[name].append(clock() - t0)
    rows = []
    for name, v in times.items():
        q1, q2, q3 = np.quantile(np.array(v) * 1e6, [0.25, 0.5, 0.75])
        rows += [
            BenchRow(f"law-cost/{name}/median", float(q2), "us"),
            BenchRow(f"law-cost/{name}/iqr", float(q3 - q1), "us"),
        ]
    return rows
