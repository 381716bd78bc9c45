"""``cooparm view``: a scenario's closed loop live in MuJoCo's passive viewer."""

from __future__ import annotations

import argparse

from controllers.config import check_integer
from controllers.laws import resolve
from cooparm_mj.cli.common import CONTROLLER_HELP, add_scenario_args, scenario_from_args
from cooparm_mj.closedloop.viewer import watch

__all__ = ["add_parser", "cmd_view"]


def cmd_view(args: argparse.Namespace, *, launch=None) -> int:
    """``launch``: the viewer (default MuJoCo's ``launch_passive``), for tests and other front ends."""
    if args.controller is not None:
        resolve(args.controller)
    check_integer("--seed", args.seed, minimum=0)
    scenario = scenario_from_args(args)
    w = watch(
        scenario, controller=args.controller, seed=args.seed, speed=args.speed, magnify=args.magnify, launch=launch
    )
    print(f"{w.status}: {w.sim_time_s:.3f} s simulated in {w.wall_time_s:.1f} s, {w.frames} frames" +
          (f" ({w.reason})" if w.reason else ""))  # fmt: skip
    return 0 if w.status in ("ok", "torque_saturated", "closed") else 1


def add_parser(sub) -> None:
    p = sub.add_parser("view", help="watch a scenario's closed loop live in MuJoCo's viewer (needs a display)")
    add_scenario_args(p)
    p.add_argument("--controller", help=CONTROLLER_HELP)
    p.add_argument("--duration", type=float, help="simulated time, s (default: the scenario's)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--speed", type=float, default=1.0, help="simulated s per wall s (0.1: ten times slower)")
    p.add_argument("--magnify", type=float, default=1.0, help="draw the deflection magnified this many times")
    p.set_defaults(func=cmd_view)
