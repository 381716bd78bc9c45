"""The ``cooparm`` command line: ``run``, ``sweep``, ``verify``, ``bench``, ``export-mjcf``.

Bad input (a ``ConfigError``) prints one line ``cooparm: error: ...`` and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from controllers.params import PRESETS, ConfigError, SystemParams, load_config


def _params(args: argparse.Namespace) -> SystemParams:
    return load_config(args.config, preset=args.preset)


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, help="TOML file of parameters (laid over its preset)")
    p.add_argument("--preset", choices=PRESETS, help="named preset (default: paper, or the file's own)")


def _verification(params: SystemParams, convergence: bool) -> dict:
    from cooparm_mj import verify

    out = {
        "config": params.name,
        "method": verify.METHOD,
        "rows": [r.as_dict() for r in verify.extra_rows(params, verify.verification_rows(params))],
    }
    if convergence:
        out["convergence"] = verify.convergence_rows(params)
    return out


def _print_verification(params: SystemParams, result: dict) -> None:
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
    params = _params(args)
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


def cmd_bench(args: argparse.Namespace) -> int:
    from cooparm_mj import bench

    rows = bench.run_benchmarks(args.only.split(",") if args.only else None, quick=args.quick)
    if args.json:
        from cooparm_mj.provenance import provenance

        print(json.dumps({"provenance": provenance(), "rows": [r.as_dict() for r in rows]}, indent=1))
    else:
        for r in rows:
            print(f"{r.name:<45} {r.value:>12.4g} {r.unit}")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from cooparm_mj.plant import export_mjcf

    params = _params(args)
    export_mjcf(params, args.out)
    print(f"wrote {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from cooparm_mj.provenance import package_version

    parser = argparse.ArgumentParser(prog="cooparm", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"cooparm {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("verify", help="the plant's beam (and the model's) against Euler-Bernoulli theory")
    _add_config_args(p)
    p.add_argument("--json", action="store_true", help="one JSON object with a list 'rows'")
    p.add_argument("--convergence", action="store_true", help="also the error over segment counts 8, 16, 32")
    p.set_defaults(func=cmd_verify)

    p = sub.add_parser("bench", help="benchmarks: medians after warm-up")
    p.add_argument("--json", action="store_true")
    p.add_argument("--only", help="comma-separated benchmark groups")
    p.add_argument("--quick", action="store_true", help="fewer repeats (for smoke tests)")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("export-mjcf", help="write the complete plant model as MJCF")
    _add_config_args(p)
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=cmd_export)

    from cooparm_mj import run as run_mod
    from cooparm_mj import sweep as sweep_mod

    run_mod.add_parser(sub)
    sweep_mod.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ConfigError as exc:
        print(f"cooparm: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
