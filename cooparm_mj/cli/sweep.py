"""``cooparm sweep``: a Monte Carlo robustness sweep (see :mod:`cooparm_mj.experiments.sweep`).

``--sweep FILE`` is the sweep file (the older ``--config FILE`` still works for this release);
``--scenario FILE|NAME`` and ``--plant FILE`` replace the file's scenario and put every run on a
plant file of your own. Errors are printed in mm and degrees; a controller given by a reference
(``my_law.py:make``) is shown by its factory's name.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import signal
import sys
from pathlib import Path

from controllers.errors import ConfigError
from cooparm_mj.cli.common import add_experiment_args, add_progress_arg, deprecated, progress_bar
from cooparm_mj.experiments.sweep import load_sweep_config, run_sweep
from cooparm_mj.experiments.sweep import table as sweep_table

__all__ = ["add_parser", "cmd_sweep", "written"]

# what a sweep may write into its folder, in the order it is announced
_OUTPUTS = (sweep_table.TABLE, "summary.json", "map.json", "sweep.json", "error_vs_*.png", "bound_map.png")


def _terminate(signum, frame) -> None:
    """SIGTERM as an exit that unwinds: the workers are stopped and the finished rows are on disk."""
    print("cooparm: stopped by SIGTERM; the finished runs are in the table, --resume goes on", file=sys.stderr)
    raise SystemExit(128 + signum)


def written(out: Path) -> list[str]:
    """The sweep's output files that exist in ``out`` (a glob shows as its matches' count)."""
    names = []
    for pattern in _OUTPUTS:
        found = sorted(p.name for p in Path(out).glob(pattern) if p.is_file())
        if "*" in pattern and len(found) > 2:
            names.append(f"{pattern} ({len(found)} files)")
        else:
            names.extend(found)
    return names


def _scenario_overrides(args: argparse.Namespace) -> dict:
    """``--scenario`` as the sweep's scenario (a name) or scenario file (an absolute path), ``--plant``
    as an absolute path, so that every worker finds them from any directory."""
    from cooparm_mj.closedloop.scenario import load_scenario
    from cooparm_mj.plant.params import load_config, names_a_file

    out: dict = {}
    if args.scenario is not None:
        load_scenario(args.scenario)  # a one-line error now, not one per run
        if names_a_file(args.scenario):
            out.update(scenario=Path(args.scenario).stem, scenario_file=str(Path(args.scenario).resolve()))
        else:
            out.update(scenario=args.scenario, scenario_file=None)
    if args.plant is not None:
        load_config(args.plant)
        out["plant"] = str(Path(args.plant).resolve())
    return out


def cmd_sweep(args: argparse.Namespace) -> int:
    signal.signal(signal.SIGTERM, _terminate)
    path = args.sweep
    if args.config is not None:
        if path is not None:
            raise ConfigError("give --sweep FILE (or the deprecated --config), not both")
        deprecated("--config FILE", "--sweep FILE")
        path = args.config
    config = load_sweep_config(
        path,
        samples=args.samples,
        seed=args.seed,
        duration=args.duration,
        controllers=args.controllers.split(",") if args.controllers is not None else None,
    )
    config = dataclasses.replace(config, **_scenario_overrides(args))
    bar = None if args.quiet else progress_bar(args, config.samples * len(config.controllers), desc="sweep")

    def show(row: dict) -> None:
        if row["status"] == "failed":
            line = f"sample {row['index']} {row['controller']}: failed ({row.get('reason', '')})"
            (bar.write(line, file=sys.stderr) if bar is not None else print(line, file=sys.stderr, flush=True))
        if bar is not None:
            bar.update(1)

    try:
        summary = run_sweep(
            config, args.out, backend=args.backend, workers=args.workers, resume=args.resume, address=args.address,
            progress=False if args.quiet else show,
        )  # fmt: skip
    finally:
        if bar is not None:
            bar.close()
    print(sweep_table.format_summary(summary))
    map_file = Path(args.out) / "map.json"
    if map_file.exists():
        from cooparm_mj.experiments.sweep.maps import format_map

        print(format_map(json.loads(map_file.read_text())))
    print(f"wrote {args.out}/: {', '.join(written(args.out))}")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="Monte Carlo robustness sweep over model mismatch (local pool or Ray)")
    add_experiment_args(
        p, "sweep", shipped="sweep_wide, sweep_workspace", default="the sliding-mode design box", runs="every run"
    )
    p.add_argument("--config", type=Path, help=argparse.SUPPRESS)  # deprecated: --sweep FILE
    p.add_argument("--samples", type=int, help="number of samples (default: the file's, or 16)")
    p.add_argument("--seed", type=int, help="sweep seed (default: the file's, or 0)")
    p.add_argument("--duration", type=float, help="simulated time per run, s")
    p.add_argument(
        "--controllers",
        help="comma-separated names, package.module:factory or file.py:factory references, e.g. smc-sat,ct",
    )
    p.add_argument("--backend", choices=("local", "ray"), default="local")
    p.add_argument("--workers", type=int, default=2, help="parallel runs (processes or Ray tasks)")
    p.add_argument("--out", type=Path, default=Path("runs/sweep"))
    p.add_argument("--resume", action="store_true", help="skip runs already in DIR/runs.jsonl")
    p.add_argument("--address", help="Ray cluster to join (host:port); default: start a local one")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no per-failure lines")
    add_progress_arg(p)
    p.set_defaults(func=cmd_sweep)
