"""The ``cooparm`` command line: ``run``, ``view``, ``sweep``, ``evaluate``, ``verify``, ``mismatch``, ``compare``,
``evaluate-env``, ``bench``, ``export-mjcf``.

One module per subcommand (``add_parser(sub)`` and its ``cmd_*``), the top layer of the package:
each calls the library (``cooparm_mj.closedloop``, ``cooparm_mj.experiments``, ``cooparm_mj.bench``).
Bad input (a :class:`~controllers.errors.CooparmError`) prints one line ``cooparm: error: ...`` and
exits with status 2; so does an ``OSError`` the machine raises (a full disk, a name too long), with
the path it names.
"""

from __future__ import annotations

import argparse
import sys

from controllers.errors import CooparmError
from cooparm_mj.cli import bench, compare, evaluate, evaluate_env, export, mismatch, run, sweep, verify, view
from cooparm_mj.provenance import package_version

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cooparm",
        description="Two planar three-link arms carrying a flexible beam under sliding-mode control, in MuJoCo.",
    )
    parser.add_argument("--version", action="version", version=f"cooparm {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    for module in (verify, bench, export, run, view, sweep, evaluate, mismatch, compare, evaluate_env):
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CooparmError as exc:
        print(f"cooparm: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the machine's refusal (a full disk, a name too long): one line, not a traceback
        where = f"{str(exc.filename)!r}: " if exc.filename is not None else ""
        print(f"cooparm: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # a second Ctrl-C during a run, or one during a sweep
        print("cooparm: interrupted", file=sys.stderr)
        return 130
