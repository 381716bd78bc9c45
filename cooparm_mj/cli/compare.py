"""``cooparm compare``: two laws on the same runs of a sweep or an evaluation
(:mod:`cooparm_mj.experiments.compare`)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_parser", "cmd_compare"]


def cmd_compare(args: argparse.Namespace) -> int:
    from cooparm_mj.experiments.compare import compare_lines

    for line in compare_lines(args.results, a=args.a, b=args.b, b_results=args.b_results):
        print(line)
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("compare", help="two laws on the same runs of a sweep (runs.jsonl) or evaluation (.json)")
    p.add_argument("results", type=Path, help="a sweep's runs.jsonl or an evaluation.json")
    p.add_argument("--a", default="smc-torque", help="the first law (default smc-torque)")
    p.add_argument("--b", default="smc-sat", help="the second law (default smc-sat)")
    p.add_argument("--b-results", type=Path, metavar="FILE", help="read b's runs from this file (default: RESULTS)")
    p.set_defaults(func=cmd_compare)
