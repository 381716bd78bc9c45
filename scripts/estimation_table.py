#!/usr/bin/env python3
"""The estimator's table (docs/estimation.md, "Results"): per law, torque total variation and
position RMS noise-free (raw projection), noisy (raw projection) and noisy (Kalman estimator), and
the estimator's median cost per tick.

    python scripts/estimation_table.py [--scenario noisy-carry] [--laws smc,smc-sat,smc-torque,ct,pd]
        [--set accel=0.05 ...]
"""

from __future__ import annotations

import argparse

from cooparm_mj.closedloop.scenario import load_scenario
from cooparm_mj.experiments.estimation import estimation_rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="noisy-carry", help="a named scenario or a scenario TOML file")
    ap.add_argument("--laws", default="smc,smc-sat,smc-torque,ct,pd")
    ap.add_argument("--duration", type=float, help="simulated time, s (default: the scenario's)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="an estimator option (ProcessNoise field)"
    )
    args = ap.parse_args()
    options = {k: float(v) for k, v in (item.split("=", 1) for item in args.set)} or None
    if args.scenario.endswith(".toml"):
        scenario = load_scenario(path=args.scenario)
    else:
        scenario = load_scenario(args.scenario)
    if args.duration is not None:
        scenario = scenario.replace(duration=args.duration)
    print(
        "| law | TV noise-free | TV raw | TV estimated | raw / estimated | pos RMS noise-free (mm) "
        "| pos RMS raw (mm) | pos RMS estimated (mm) | estimated / noise-free | status (free, raw, est) | cost (us) |"
    )
    print("|---" * 11 + "|")
    for row in estimation_rows(scenario, args.laws.split(","), seed=args.seed, options=options):
        tv, pos = row.tv, row.position_rms
        print(
            f"| {row.law} | {tv[0]:.4g} | {tv[1]:.4g} | {tv[2]:.4g} | {tv[1] / tv[2]:.3g} | {pos[0] * 1e3:.4g} "
            f"| {pos[1] * 1e3:.4g} | {pos[2] * 1e3:.4g} | {pos[2] / pos[0]:.3g} | {', '.join(row.status)} "
            f"| {row.cost_s * 1e6:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
