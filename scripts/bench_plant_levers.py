"""What each lever buys in plant speed at the paper preset, with the fidelity held fixed.

Builds the two-arm plant step by step from release 0.1.0's (3D rod, rigid edges) to today's and
times a bare ``mj_step`` of each variant interleaved in one run (medians of ``--repeat`` rounds of
2000 steps from qpos0 at zero torque), with each variant's clamped-clamped verification figures
(sag, f1..f3 against the finite-E*A reference, stretch against F l/(E A)), so that a lever that
moved the physics would show. Solver levers are MuJoCo options set on the compiled model.

    python scripts/bench_plant_levers.py [--repeat 7] [--preset paper]
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco

from cooparm_mj.bench.rows import LEGACY_PLANT
from cooparm_mj.experiments import verify
from cooparm_mj.plant.builder import build_model
from cooparm_mj.plant.params import load_preset

PLANAR = {"axial": "physical", "planar": True}
VARIANTS = (
    ("0.1.0: 3D rod, rigid edges, islands on", {**LEGACY_PLANT}, {"island": True}),
    ("+ edges at E*A (axial physical)", {"axial": "physical", "planar": False}, {"island": True}),
    ("+ planar: no y slides, no twist joints", PLANAR, {"island": True}),
    ("+ island discovery off (today's plant)", PLANAR, {}),
    ("  + jacobian sparse", PLANAR, {"jacobian": "sparse"}),
    ("  + solver tolerance 1e-6", PLANAR, {"tolerance": 1e-6}),
    ("  + solver iterations 1", PLANAR, {"iterations": 1}),
)


def _model(params, options):
    """The plant of ``params`` (island discovery off, models/arms.xml) with the solver ``options``."""
    model = build_model(params)
    if options.get("island"):
        model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    if "jacobian" in options:
        model.opt.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE
    if "tolerance" in options:
        model.opt.tolerance = options["tolerance"]
    if "iterations" in options:
        model.opt.iterations = options["iterations"]
    return model


def _fidelity(params) -> str:
    rows = {r.quantity: r for r in verify.verification_rows(params) if r.case == "clamped-clamped"}
    keys = ("static midspan sag [m]", "f1 [Hz]", "f2 [Hz]", "f3 [Hz]", "axial stretch at 10 N [m]")
    return "  ".join(f"{rows[k].plant_err_pct:+.3f}" for k in keys)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--preset", default="paper")
    args = ap.parse_args()
    base = load_preset(args.preset)
    built = []
    for label, plant, options in VARIANTS:
        params = base.replace(plant=plant)
        model = _model(params, options)
        built.append((label, params, model, mujoco.MjData(model)))
    walls = {label: [] for label, *_ in built}
    nstep = 2000
    for _ in range(args.repeat):
        for label, _, model, data in built:
            mujoco.mj_resetData(model, data)
            t0 = time.perf_counter()
            mujoco.mj_step(model, data, nstep)
            walls[label].append((time.perf_counter() - t0) / nstep)
    first = statistics.median(walls[built[0][0]])
    dt = base.plant.timestep
    print(f"preset {args.preset}, medians of {args.repeat} interleaved rounds of {nstep} steps")
    head = f"{'variant':<42}{'nv':>4}{'us/step':>9}{'real time':>10}{'vs 0.1.0':>9}"
    print(head + "   plant error % (sag f1 f2 f3 stretch)")
    for label, params, model, _ in built:
        cost = statistics.median(walls[label])
        fid = _fidelity(params) if not label.startswith("  +") else "(solver option on today's plant)"
        print(f"{label:<42}{model.nv:>4}{cost * 1e6:>9.1f}{dt / cost:>9.2f}x{first / cost:>8.2f}x   {fid}")


if __name__ == "__main__":
    main()
