#!/usr/bin/env python3
"""Cost per control tick of each built-in law: the median wall time of ``compute(t, meas, ref)``
(the controller's whole tick: model, wrench, switching, limits) at random states near the paper
scenario's reference, after a warm-up, in this process.

    python scripts/law_cost.py [--n 3000] [--repeats 5]

Prints one row per law: median and interquartile range of the per-call times (µs) pooled over
``--repeats`` interleaved passes. Not a test: timings depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from controllers.laws import Measurement, make_controller
from controllers.model.closed_chain import ClosedChainModel
from controllers.trajectory import beam_to_joint
from cooparm_mj.closedloop.loop import resolve_gains
from cooparm_mj.closedloop.scenario import load_scenario

LAWS = ("smc", "smc-sat", "smc-torque", "ct", "pd")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=3000, help="states per pass")
    ap.add_argument("--repeats", type=int, default=5, help="interleaved passes over the laws")
    args = ap.parse_args()
    scenario = load_scenario("paper")
    model = ClosedChainModel(scenario.params)
    opts = dict(scenario.controller_options)
    laws = {name: make_controller(name, model, gains=resolve_gains(scenario, model, name), **opts) for name in LAWS}
    rng = np.random.default_rng(0)
    traj = scenario.trajectory()
    sag = model.beam.static_deflection()
    states = []
    for t in rng.uniform(0.0, scenario.duration, args.n):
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
        for t, meas, ref in states[:200]:
            law.compute(t, meas, ref)
    times = {name: [] for name in laws}
    clock = time.perf_counter
    for _ in range(args.repeats):
        for name, law in laws.items():
            for t, meas, ref in states:
                t0 = clock()
                law.compute(t, meas, ref)
                times[name].append(clock() - t0)
    print(f"{'law':<12} {'median [us]':>12} {'IQR [us]':>16}")
    for name, v in times.items():
        q1, q2, q3 = np.quantile(np.array(v) * 1e6, [0.25, 0.5, 0.75])
        print(f"{name:<12} {q2:>12.1f} {q1:>7.1f} - {q3:<7.1f}")


if __name__ == "__main__":
    main()
