"""``cooparm bench``: benchmarks (medians after warm-up), see :mod:`cooparm_mj.bench`."""

from __future__ import annotations

import argparse
import json

from controllers.config import check_integer
from controllers.errors import ConfigError

__all__ = ["add_parser", "cmd_bench"]


def cmd_bench(args: argparse.Namespace) -> int:
    from cooparm_mj import bench

    only = None
    if args.only is not None:
        only = args.only.split(",")
        unknown = [g for g in only if g not in bench.BENCHMARKS]
        if unknown:
            raise ConfigError(
                f"--only {args.only!r}: unknown group {unknown[0]!r}; expected one of {list(bench.BENCHMARKS)}"
            )
    if args.repeat is not None:
        check_integer("--repeat", args.repeat, minimum=1)
    rows = bench.run_benchmarks(only, quick=args.quick, preset=args.preset, repeat=args.repeat)
    if args.json:
        from cooparm_mj.provenance import provenance

        print(json.dumps({"provenance": provenance(), "rows": [r.as_dict() for r in rows]}, indent=1))
    else:
        for r in rows:
            print(f"{r.name:<45} {r.value:>12.4g} {r.unit}")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks: medians after warm-up")
    p.add_argument("--json", action="store_true")
    p.add_argument(
        "--only",
        help="comma-separated benchmark groups: plant, model, loop, env (the default set), law-cost, plant-levers",
    )
    p.add_argument("--preset", metavar="NAME|FILE", help="preset or plant file of plant-levers (default paper)")
    p.add_argument("--repeat", type=int, metavar="N", help="rounds of law-cost and plant-levers (default 5 and 7)")
    p.add_argument("--quick", action="store_true", help="fewer repeats (for smoke tests)")
    p.set_defaults(func=cmd_bench)
