"""``cooparm sweep``: a Monte Carlo robustness sweep (see :mod:`cooparm_mj.experiments.sweep`)."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from cooparm_mj.experiments.sweep import load_sweep_config, run_sweep
from cooparm_mj.experiments.sweep import table as sweep_table

__all__ = ["add_parser", "cmd_sweep"]


def _terminate(signum, frame) -> None:
    """SIGTERM as an exit that unwinds: the workers are stopped and the finished rows are on disk."""
    print("cooparm: stopped by SIGTERM; the finished runs are in the table, --resume goes on", file=sys.stderr)
    raise SystemExit(128 + signum)


def cmd_sweep(args: argparse.Namespace) -> int:
    signal.signal(signal.SIGTERM, _terminate)
    config = load_sweep_config(
        args.config,
        samples=args.samples,
        seed=args.seed,
        duration=args.duration,
        controllers=args.controllers.split(",") if args.controllers is not None else None,
    )
    summary = run_sweep(
        config,
        args.out,
        backend=args.backend,
        workers=args.workers,
        resume=args.resume,
        address=args.address,
        progress=not args.quiet,
    )
    print(sweep_table.format_summary(summary))
    map_file = Path(args.out) / "map.json"
    if map_file.exists():
        from cooparm_mj.experiments.sweep.maps import format_map

        print(format_map(json.loads(map_file.read_text())))
    print(f"wrote {args.out}/: {sweep_table.TABLE}, summary.json, map.json, sweep.json, error_vs_*.png, bound_map.png")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="Monte Carlo robustness sweep over model mismatch (local pool or Ray)")
    p.add_argument("--config", type=Path, help="sweep TOML file (default: the sliding-mode design box)")
    p.add_argument("--samples", type=int, help="number of samples (default: the file's, or 16)")
    p.add_argument("--seed", type=int, help="sweep seed (default: the file's, or 0)")
    p.add_argument("--duration", type=float, help="simulated time per run, s")
    p.add_argument("--controllers", help="comma-separated names or package.module:factory references, e.g. smc-sat,ct")
    p.add_argument("--backend", choices=("local", "ray"), default="local")
    p.add_argument("--workers", type=int, default=2, help="parallel runs (processes or Ray tasks)")
    p.add_argument("--out", type=Path, default=Path("runs/sweep"))
    p.add_argument("--resume", action="store_true", help="skip runs already in DIR/runs.jsonl")
    p.add_argument("--address", help="Ray cluster to join (host:port); default: start a local one")
    p.add_argument("--quiet", action="store_true", help="no per-run progress lines")
    p.set_defaults(func=cmd_sweep)
