"""``cooparm export-mjcf``: the complete compiled plant as one MJCF file."""

from __future__ import annotations

import argparse
from pathlib import Path

from controllers.errors import ConfigError
from cooparm_mj.cli.common import add_plant_args, params_from_args

__all__ = ["add_parser", "cmd_export"]


def _check_target(out: Path) -> None:
    """ConfigError unless ``out`` can be a file: not a folder, in an existing folder."""
    if out.is_dir():
        raise ConfigError(f"--out {str(out)!r} is a folder: expected the path of an MJCF file")
    if not out.absolute().parent.is_dir():
        raise ConfigError(f"--out {str(out)!r}: the folder {str(out.absolute().parent)!r} does not exist")


def cmd_export(args: argparse.Namespace) -> int:
    from cooparm_mj.plant.builder import export_mjcf

    params = params_from_args(args)
    _check_target(args.out)
    try:
        export_mjcf(params, args.out)
    except OSError as exc:
        raise ConfigError(f"--out {str(args.out)!r} cannot be written: {exc.strerror or exc}") from None
    print(f"wrote {args.out}")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("export-mjcf", help="write the complete plant model as MJCF")
    add_plant_args(p, scenario=True)
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=cmd_export)
