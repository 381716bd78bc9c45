"""``cooparm verify``: the plant's beam (and the model's) against beam theory."""

from __future__ import annotations

import argparse
import json

from cooparm_mj.cli.common import add_config_args, params_from_args
from cooparm_mj.plant.params import PlantConfig

__all__ = ["add_parser", "cmd_verify"]


def _verification(params: PlantConfig, convergence: bool) -> dict:
    from cooparm_mj.experiments import verify

    out = {
        "config": params.name,
        "method": verify.METHOD,
        "rows": [r.as_dict() for r in verify.extra_rows(params, verify.verification_rows(params))],
    }
    if convergence:
        out["convergence"] = verify.convergence_rows(params)
    return out


def _print_verification(params: PlantConfig, result: dict) -> None:
    rows = result["rows"]
    print(
        f"Beam verification, config {params.name!r} (segments {params.plant.segments}, "
        f"time step {params.plant.timestep:g} s)"
    )
    print(result["method"])
    cols = [k for k in rows[0] if k not in ("case", "quantity")]
    print(f"{'case':<16} {'quantity':<30}" + "".join(f"{c:>15}" for c in cols))
    for r in rows:
        print(f"{r['case']:<16} {r['quantity']:<30}" + "".join(f"{_fmt(r[c]):>15}" for c in cols))
    conv = result.get("convergence")
    if conv:
        print("\nConvergence (clamped-clamped, time step 1e-5 s): error in %")
        keys = list(conv[0])
        print("".join(f"{k:>14}" for k in keys))
        for r in conv:
            print("".join(f"{_fmt(r[k]):>14}" for k in keys))


def cmd_verify(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    result = _verification(params, args.convergence)
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        _print_verification(params, result)
    return 0


def _fmt(x) -> str:
    if isinstance(x, str):
        return x
    if x is None or x != x:
        return "-"
    return f"{x:.5g}"


def add_parser(sub) -> None:
    p = sub.add_parser("verify", help="the plant's beam (and the model's) against Euler-Bernoulli theory")
    add_config_args(p)
    p.add_argument("--json", action="store_true", help="one JSON object with a list 'rows'")
    p.add_argument("--convergence", action="store_true", help="also the error over segment counts 8, 16, 32")
    p.set_defaults(func=cmd_verify)
