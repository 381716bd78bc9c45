"""``cooparm mismatch``: the controller x mismatch table (:mod:`cooparm_mj.experiments.mismatch_table`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from controllers.config import check_integer, check_number
from cooparm_mj.cli.common import add_progress_arg, add_scenario_args, progress_bar, scenario_spec

__all__ = ["add_parser", "cmd_mismatch"]


def cmd_mismatch(args: argparse.Namespace) -> int:
    from cooparm_mj.experiments.mismatch import load_cases
    from cooparm_mj.experiments.mismatch_table import format_table, mismatch_table

    check_integer("--workers", args.workers, minimum=1)
    if args.duration is not None:
        check_number("--duration", args.duration, "s", positive=True)
    controllers = args.controllers.split(",")
    n = len(load_cases(args.cases)) * len(controllers)
    bar = progress_bar(args, n, desc="mismatch")
    try:
        rows = mismatch_table(
            scenario_spec(args) or "paper", controllers=controllers, cases=args.cases, plant=args.plant,
            duration=args.duration, workers=args.workers, progress=(lambda row: bar.update(1)) if bar else None,
        )  # fmt: skip
    finally:
        if bar is not None:
            bar.close()
    print(format_table(rows))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1, default=float))
        print(f"wrote {args.json}")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser(
        "mismatch",
        help="controller x model-mismatch table on a scenario (each law's gain designed once, then made wrong)",
    )
    add_scenario_args(p, old=False)
    p.add_argument("--duration", type=float, help="simulated time per run, s (default: the scenario's)")
    p.add_argument(
        "--cases",
        default="mismatch_table",
        metavar="FILE|NAME",
        help="mismatch cases: a cases file or a shipped one (mismatch_table, the default; mismatch_cases)",
    )
    p.add_argument(
        "--controllers", default="smc-sat,ct,smc", help="comma-separated names or file.py:factory references"
    )
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the rows as JSON")
    add_progress_arg(p)
    p.set_defaults(func=cmd_mismatch)
