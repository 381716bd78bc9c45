#!/usr/bin/env python3
"""Controller x mismatch table on a scenario (default: the paper scenario), logging off.

    python scripts/mismatch_table.py [--scenario paper] [--duration S] [--workers 2] [--json FILE]

Mismatch cases: the model's link masses and inertias x1.3 / x0.7, its EI and rho A x1.3 / x0.7,
an unmodelled 0.5 kg payload at the beam centre (in the plant only), and all of them at once
(masses x1.3, EI and rho A x0.7, payload). Prints RMS / max tracking errors after the reaching
phase, peak torque, saturation and chattering for each pair. The switching gain is designed once on
the nominal model (the scenario's ``gamma = "design"``), then the model is made wrong.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

CASES = {
    "nominal": ({}, 0.0),
    "masses x1.3": ({"link_mass": 1.3, "link_inertia": 1.3}, 0.0),
    "masses x0.7": ({"link_mass": 0.7, "link_inertia": 0.7}, 0.0),
    "EI, rhoA x1.3": ({"beam_EI": 1.3, "beam_rhoA": 1.3}, 0.0),
    "EI, rhoA x0.7": ({"beam_EI": 0.7, "beam_rhoA": 0.7}, 0.0),
    "payload 0.5 kg": ({}, 0.5),
    "all at once": ({"link_mass": 1.3, "link_inertia": 1.3, "beam_EI": 0.7, "beam_rhoA": 0.7}, 0.5),
}


def one(job):
    scenario_name, duration, controller, case = job
    from cooparm_mj.closedloop.run import run_scenario
    from cooparm_mj.closedloop.scenario import load_scenario
    from cooparm_mj.experiments.judge import designed_gains

    model, payload = CASES[case]
    s = load_scenario(scenario_name)
    s = dataclasses.replace(s, duration=duration or s.duration)
    # the switching gain is designed once, on the nominal model; then the model is made wrong
    s = dataclasses.replace(
        s, gains=designed_gains(s), model=model, params=s.params.replace(plant={"payload_mass": payload})
    )
    with tempfile.TemporaryDirectory() as tmp:
        m = run_scenario(s, Path(tmp), controller=controller, log=False, figures=False, progress=False)
    return controller, case, m


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--duration", type=float)
    ap.add_argument("--controllers", default="smc-sat,ct,smc")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    jobs = [(args.scenario, args.duration, c, case) for c in args.controllers.split(",") for case in CASES]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(one, jobs))
    hdr = (
        f"{'controller':<9} {'mismatch':<16} {'status':<17} {'pos RMS mm':>10} {'pos max mm':>10} "
        f"{'th RMS deg':>10} {'th max deg':>10} {'|tau| max':>9} {'sat %':>6} {'TV Nm/s':>9} "
        f"{'defl pk um':>10} {'defl 1s um':>10}"
    )
    print(hdr)
    for c, case, m in results:
        f = lambda k, s=1.0, m=m: f"{m[k] * s:.4g}" if m.get(k) is not None else "-"  # noqa: E731
        print(
            f"{c:<9} {case:<16} {m['status']:<17} {f('rms_position_error_m', 1e3):>10} "
            f"{f('max_position_error_m', 1e3):>10} {f('rms_theta_error_rad', 57.2958):>10} "
            f"{f('max_theta_error_rad', 57.2958):>10} {f('max_abs_torque_Nm'):>9} "
            f"{f('saturated_fraction', 100):>6} {f('chattering_Nm_per_s'):>9} "
            f"{f('peak_deflection_m', 1e6):>10} {f('rms_deflection_last_1s_m', 1e6):>10}"
        )
    if args.json:
        args.json.write_text(json.dumps([{"controller": c, "case": k, **m} for c, k, m in results], indent=1))


if __name__ == "__main__":
    main()
