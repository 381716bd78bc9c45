#!/usr/bin/env python3
"""Controller x mismatch table on a scenario (default: the paper scenario), logging off.

    python scripts/mismatch_table.py [--scenario paper] [--duration S] [--cases configs/mismatch_table.toml]
                                     [--controllers smc-sat,ct,smc] [--workers 2] [--json FILE]

The cases are a mismatch-cases file (``cooparm_mj.experiments.mismatch.load_cases``; default
``configs/mismatch_table.toml``: the model's link masses and inertias x1.3 / x0.7, its EI and rho A
x1.3 / x0.7, an unmodelled 0.5 kg payload at the beam centre, and all of them at once). The
switching gain of each law is designed once on the nominal model (``ct`` runs with ``smc-sat``'s
gains, whose Lambda, K_p, K_d and layer it shares), then each case makes the model wrong
(``cooparm_mj.experiments.judge.run_case``); the runs go to the sweep's local backend. Prints RMS /
max tracking errors after the reaching phase, peak torque, saturation and chattering per pair.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from cooparm_mj.closedloop.scenario import load_scenario
from cooparm_mj.experiments.judge import designed_gains, run_case
from cooparm_mj.experiments.mismatch import load_cases
from cooparm_mj.experiments.sweep import run_local

ROOT = Path(__file__).resolve().parent.parent


def one(task: dict) -> dict:
    """One (controller, case) run of the scenario with the designed gains; a row with its metrics."""
    scenario = load_scenario(task["scenario"]).replace(duration=task["duration"], gains=task["gains"])
    case = load_cases(task["cases_file"])[task["case"]]
    with tempfile.TemporaryDirectory() as tmp:
        metrics = run_case(scenario, case, Path(tmp), controller=task["controller"])
    return {**task, "metrics": metrics}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--duration", type=float)
    ap.add_argument("--cases", type=Path, default=ROOT / "configs" / "mismatch_table.toml")
    ap.add_argument("--controllers", default="smc-sat,ct,smc")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    scenario = load_scenario(args.scenario)
    duration = args.duration or scenario.duration
    controllers = args.controllers.split(",")
    # each law's own design (the paper's for its layer, the torque-space law's; ct and pd get the
    # paper's, whose lam, kp, kd and layer they share): once, on the nominal model
    nominal = scenario.replace(duration=duration)
    gains = {c: designed_gains(nominal, c if c not in ("ct", "pd") else None) for c in controllers}
    cases = list(load_cases(args.cases))
    tasks = [
        {
            "index": i,
            "controller": c,
            "case": k,
            "scenario": args.scenario,
            "duration": duration,
            "gains": gains[c],
            "cases_file": str(args.cases),
            "seed": 0,
            "params": {},
        }  # fmt: skip
        for i, (c, k) in enumerate((c, k) for c in controllers for k in cases)
    ]
    rows: dict[int, dict] = {}
    run_local(tasks, workers=args.workers, timeout=3600.0, emit=lambda row: rows.__setitem__(row["index"], row),
              task_fn=one)  # fmt: skip
    hdr = (
        f"{'controller':<9} {'mismatch':<16} {'status':<17} {'pos RMS mm':>10} {'pos max mm':>10} "
        f"{'th RMS deg':>10} {'th max deg':>10} {'|tau| max':>9} {'sat %':>6} {'TV Nm/s':>9} "
        f"{'defl pk um':>10} {'defl 1s um':>10}"
    )
    print(hdr)
    results = []
    for i in sorted(rows):
        row = rows[i]
        m = row.get("metrics") or {"status": f"failed: {row.get('reason', '')}"}
        results.append({"controller": row["controller"], "case": row["case"], **m})
        f = lambda k, s=1.0, m=m: f"{m[k] * s:.4g}" if m.get(k) is not None else "-"  # noqa: E731
        print(
            f"{row['controller']:<9} {row['case']:<16} {m['status']:<17} {f('rms_position_error_m', 1e3):>10} "
            f"{f('max_position_error_m', 1e3):>10} {f('rms_theta_error_rad', 57.2958):>10} "
            f"{f('max_theta_error_rad', 57.2958):>10} {f('max_abs_torque_Nm'):>9} "
            f"{f('saturated_fraction', 100):>6} {f('chattering_Nm_per_s'):>9} "
            f"{f('peak_deflection_m', 1e6):>10} {f('rms_deflection_last_1s_m', 1e6):>10}"
        )
    if args.json:
        args.json.write_text(json.dumps(results, indent=1, default=float))


if __name__ == "__main__":
    main()
