"""``cooparm export-mjcf``: the complete compiled plant as one MJCF file."""

from __future__ import annotations

import argparse
from pathlib import Path

from cooparm_mj.cli.common import add_config_args, params_from_args

__all__ = ["add_parser", "cmd_export"]


def cmd_export(args: argparse.Namespace) -> int:
    from cooparm_mj.plant.builder import export_mjcf

    params = params_from_args(args)
    export_mjcf(params, args.out)
    print(f"wrote {args.out}")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("export-mjcf", help="write the complete plant model as MJCF")
    add_config_args(p)
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=cmd_export)
