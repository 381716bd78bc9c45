"""``cooparm evaluate``: controllers scored on the versioned benchmark set (see
:mod:`cooparm_mj.experiments.evaluate`)."""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from controllers.config import check_integer
from controllers.errors import ConfigError
from controllers.laws import resolve
from cooparm_mj.experiments.evaluate import evaluate, load_benchmark

__all__ = ["add_parser", "cmd_evaluate"]


def _terminate(signum, frame) -> None:
    """SIGTERM as an exit that unwinds: the workers are stopped and their run folders removed."""
    print("cooparm: evaluate stopped by SIGTERM", file=sys.stderr)
    raise SystemExit(128 + signum)


def cmd_evaluate(args: argparse.Namespace) -> int:
    signal.signal(signal.SIGTERM, _terminate)
    controllers = args.controller or ["smc-sat"]
    for c in controllers:  # before any work
        resolve(c)
        if controllers.count(c) > 1:
            raise ConfigError(f"--controller {c!r} is given twice: expected each controller once")
    check_integer("--workers", args.workers, minimum=1)
    bench = load_benchmark(args.benchmark)
    n = len(bench.poses) * len(bench.cases) * len(bench.seeds)
    print(
        f"benchmark {bench.name} v{bench.version}: {len(bench.poses)} poses x {len(bench.cases)} cases x "
        f"{len(bench.seeds)} seeds = {n} runs per controller",
        file=sys.stderr,
    )
    count = [0]

    def show(row) -> None:
        count[0] += 1
        where = " ".join(f"{row['controller']} {row['pose']} {row['case']} seed {row['seed']}".split())  # one line
        print(f"[{count[0]}/{n * len(controllers)}] {where}: {row['status']}", file=sys.stderr, flush=True)

    record = evaluate(controllers, Path(args.out), benchmark=bench, workers=args.workers, progress=show)
    print((Path(args.out) / "evaluation.md").read_text())
    print(f"wrote {args.out}/: evaluation.json, evaluation.md")
    return 0 if all(e["verdict"] == "pass" for e in record["controllers"].values()) else 1


def add_parser(sub) -> None:
    p = sub.add_parser(
        "evaluate", help="score controllers on the versioned benchmark set (workspace x mismatch x seeds)"
    )
    p.add_argument(
        "--controller",
        action="append",
        help="a registered name (smc, smc-sat, smc-torque, ct, pd), package.module:factory or file.py:factory; "
        "repeat for several (default smc-sat)",
    )
    p.add_argument("--benchmark", type=Path, help="benchmark file (default: the project's, version 1)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--out", type=Path, default=Path("runs/evaluate"))
    p.set_defaults(func=cmd_evaluate)
