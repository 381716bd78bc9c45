"""Evaluate the project's controllers (and the zero-torque baseline) on every cooparm dm_control task.

    python scripts/evaluate_policies.py --preset paper --episodes 3 --seed 0

Prints one row per (task, policy): mean return (sum of per-step rewards in [0, 1]), mean normalised
return (return / steps), and the RMS and maximum jaw-face error to the task's reference (mm).
The logic is ``cooparm_mj.suite.policies.evaluate``.
"""

from __future__ import annotations

import argparse
import sys

from controllers.laws import resolve
from controllers.params import ConfigError
from cooparm_mj import suite
from cooparm_mj.plant.params import PRESETS
from cooparm_mj.suite import policies


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper", choices=PRESETS)
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=None, help="episode length, s (task default: 2 s)")
    ap.add_argument(
        "--control-timestep",
        type=float,
        default=None,
        help="s (default: the preset's, 1 ms at paper and soft, 20 ms at fast; the controllers are designed for 1 ms)",
    )
    ap.add_argument("--tasks", nargs="+", default=list(suite.TASKS), choices=suite.TASKS)
    ap.add_argument(
        "--policies",
        nargs="+",
        default=list(policies.BASELINE_POLICIES),
        help="'zero', controller names or package.module:factory references (default: %(default)s)",
    )
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error(f"--episodes {args.episodes}: expected at least 1")
    names = args.policies
    for name in names:
        if name != "zero":
            try:
                resolve(name)
            except ConfigError as exc:
                ap.error(str(exc))
    kwargs = {} if args.time_limit is None else {"time_limit": args.time_limit}
    if args.control_timestep is not None:
        kwargs["control_timestep"] = args.control_timestep
    print(f"preset {args.preset}, {args.episodes} episodes per row, seed {args.seed}")
    header = f"{'task':<6} {'policy':<8} {'return':>9} {'return/step':>11} {'rms err mm':>10} {'max err mm':>10}"
    print(header)
    print("-" * len(header))
    for task in args.tasks:
        for name in names:
            r = policies.evaluate(
                task, name, preset=args.preset, episodes=args.episodes, seed=args.seed, task_kwargs=kwargs
            )
            print(
                f"{task:<6} {name:<8} {r['return']:9.1f} {r['mean_reward']:11.3f} "
                f"{1e3 * r['rms_error']:10.2f} {1e3 * r['max_error']:10.2f}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
