#!/usr/bin/env python3
"""Two laws compared where both have a gain: paired runs of a sweep table (``runs.jsonl``) or of an
evaluation (``evaluation.json``), same task, same mismatch, same seed.

    python scripts/compare_laws.py RESULTS [--a smc-torque] [--b smc-sat] [--b-results OTHER]

Over the pairs where both laws ran (neither ``no_gain`` nor failed): how many, the medians of
position RMS error and torque total variation of each, in how many pairs ``a`` is at least as
good as ``b`` on each, and the median and range of the ratio ``a / b``; for an evaluation, the
same per case. ``--b-results`` reads ``b``'s runs from another file of the same benchmark (e.g. one
evaluation of ``smc-sat`` against several of ``smc-torque``, each with its own settings).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def _rows(path: Path, law: str) -> dict:
    if path.suffix == ".json":
        runs = json.loads(path.read_text())["controllers"][law]["runs"]
        return {(r["pose"], r["case"], r["seed"]): r for r in runs}
    out = {}
    for line in path.read_text().splitlines():
        r = json.loads(line)
        if r["controller"] == law:
            out[r["index"]] = {**r.get("metrics", {}), "status": r["status"]}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, help="runs.jsonl of a sweep or evaluation.json")
    ap.add_argument("--a", default="smc-torque")
    ap.add_argument("--b", default="smc-sat")
    ap.add_argument("--b-results", type=Path, help="read b's runs from this file (default: RESULTS)")
    args = ap.parse_args()
    ra, rb = _rows(args.results, args.a), _rows(args.b_results or args.results, args.b)
    ran = ("ok", "torque_saturated")
    keys = sorted(k for k in ra.keys() & rb.keys() if ra[k]["status"] in ran and rb[k]["status"] in ran)
    print(f"{len(keys)} pairs where both ran ({len(ra)} runs of {args.a}, {len(rb)} of {args.b})")
    _compare(keys, ra, rb, args.a, args.b)
    if args.results.suffix == ".json":  # an evaluation: the same per case
        for case in sorted({k[1] for k in keys}):
            print(f"case {case}:")
            _compare([k for k in keys if k[1] == case], ra, rb, args.a, args.b, indent="  ")


def _compare(keys: list, ra: dict, rb: dict, name_a: str, name_b: str, indent: str = "") -> None:
    for metric, unit, scale in (("rms_position_error_m", "mm", 1e3), ("chattering_Nm_per_s", "N m/s", 1.0)):
        if not len(keys):
            continue
        a = np.array([ra[k][metric] for k in keys], dtype=float) * scale
        b = np.array([rb[k][metric] for k in keys], dtype=float) * scale
        print(
            f"{indent}{metric}: median {name_a} {np.median(a):.4g} {unit}, {name_b} {np.median(b):.4g} {unit}; "
            f"{name_a} <= {name_b} in {int(np.sum(a <= b))} of {len(keys)} pairs; "
            f"median ratio {np.median(a / b):.3g}, range {np.min(a / b):.3g} to {np.max(a / b):.3g}"
        )


if __name__ == "__main__":
    main()
