"""``cooparm evaluate-env``: the project's controllers (and the zero-torque baseline) on every
cooparm dm_control task (:func:`cooparm_mj.suite.policies.evaluate`).

One row per (task, policy): mean return (sum of per-step rewards in [0, 1]), mean normalised return
(return / steps), and the RMS and maximum jaw-face error to the task's reference (mm).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from controllers.config import check_integer, check_number
from controllers.errors import ConfigError
from controllers.laws import resolve
from cooparm_mj.cli.common import add_progress_arg, progress_bar

__all__ = ["add_parser", "cmd_evaluate_env"]


def _names(values: list[str] | None) -> list[str]:
    """``--tasks a b`` or ``--tasks a,b`` (or both) as one list."""
    return [n for v in values or () for n in v.split(",") if n]


def cmd_evaluate_env(args: argparse.Namespace) -> int:
    from cooparm_mj.suite import cooparm as domain
    from cooparm_mj.suite import policies

    check_integer("--episodes", args.episodes, minimum=1)
    check_integer("--seed", args.seed, minimum=0)
    if args.plant is not None and args.preset is not None:
        raise ConfigError("give --plant FILE or --preset NAME, not both")
    preset = str(args.plant) if args.plant is not None else args.preset or "paper"
    try:
        domain.get_params(preset)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    tasks = _names(args.tasks) or list(domain.SUITE)
    unknown = [t for t in tasks if t not in domain.SUITE]
    if unknown:
        raise ConfigError(f"--tasks: task {unknown[0]!r} is unknown; expected some of {list(domain.SUITE)}")
    names = _names(args.policies) or list(policies.BASELINE_POLICIES)
    for name in names:
        if name != "zero":
            resolve(name)
    kwargs = {}
    if args.time_limit is not None:
        kwargs["time_limit"] = check_number("--time-limit", args.time_limit, "s", positive=True)
    if args.control_timestep is not None:
        kwargs["control_timestep"] = check_number("--control-timestep", args.control_timestep, "s", positive=True)
    print(f"preset {preset}, {args.episodes} episodes per row, seed {args.seed}")
    print(policies.TABLE_HEADER)
    print("-" * len(policies.TABLE_HEADER))
    bar = progress_bar(args, len(tasks) * len(names), unit="row", desc="evaluate-env")
    try:
        for task in tasks:
            for name in names:
                r = policies.evaluate(
                    task, name, preset=preset, episodes=args.episodes, seed=args.seed, task_kwargs=kwargs
                )
                line = policies.format_row(task, name, r)
                print(line, flush=True) if bar is None else bar.write(line)
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("evaluate-env", help="the controllers as policies on the dm_control tasks (returns, errors)")
    p.add_argument("--preset", metavar="NAME", help="preset of the environments (default paper)")
    p.add_argument("--plant", type=Path, metavar="FILE", help="a plant file instead of a preset")
    p.add_argument("--episodes", type=int, default=3, help="episodes per row (default 3)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--time-limit", type=float, help="episode length, s (task default: 2 s)")
    p.add_argument(
        "--control-timestep",
        type=float,
        help="s (default: the preset's, 1 ms at paper and soft, 20 ms at fast; the controllers are designed for 1 ms)",
    )
    p.add_argument("--tasks", nargs="+", help="tasks, space- or comma-separated (default: every registered one)")
    p.add_argument(
        "--policies",
        nargs="+",
        help="'zero', controller names or references, space- or comma-separated (default: zero smc-sat ct pd)",
    )
    add_progress_arg(p)
    p.set_defaults(func=cmd_evaluate_env)
