"""``cooparm bench --only plant-levers``: what each lever buys in plant speed, with the fidelity held fixed.

Builds the two-arm plant step by step from release 0.1.0's (3D rod, rigid edges) to today's and
times a bare ``mj_step`` of each variant interleaved in one run (medians of rounds of 2000 steps
from qpos0 at zero torque), with each variant's clamped-clamped verification figures (sag, f1..f3
against the finite-E*A reference, stretch against F l/(E A), in % of the reference), so that a
lever that moved the physics would show. Solver levers are MuJoCo options set on the compiled
model, on today's plant.
"""

from __future__ import annotations

import statistics
import time

from cooparm_mj.bench.harness import BenchRow
from cooparm_mj.bench.rows import LEGACY_PLANT

__all__ = ["VARIANTS", "plant_lever_rows"]

PLANAR = {"axial": "physical", "planar": True}
# (row key, what it is, plant settings, solver options); a variant with solver options keeps today's plant
VARIANTS = (
    ("0.1.0", "3D rod, rigid edges, islands on", {**LEGACY_PLANT}, {"island": True}),
    ("axial-physical", "+ edges at E*A", {"axial": "physical", "planar": False}, {"island": True}),
    ("planar", "+ no y slides, no twist joints", PLANAR, {"island": True}),
    ("today", "+ island discovery off (today's plant)", PLANAR, {}),
    ("jacobian-sparse", "today's + sparse jacobian", PLANAR, {"jacobian": "sparse"}),
    ("tolerance-1e-6", "today's + solver tolerance 1e-6", PLANAR, {"tolerance": 1e-6}),
    ("iterations-1", "today's + solver iterations 1", PLANAR, {"iterations": 1}),
)
_FIDELITY = (
    ("static midspan sag [m]", "sag"),
    ("f1 [Hz]", "f1"),
    ("f2 [Hz]", "f2"),
    ("f3 [Hz]", "f3"),
    ("axial stretch at 10 N [m]", "stretch"),
)


def _model(params, options):
    """The plant of ``params`` (island discovery off, models/arms.xml) with the solver ``options``."""
    import mujoco

    from cooparm_mj.plant.builder import build_model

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


def plant_lever_rows(quick: bool = False, *, preset: str = "paper", repeat: int | None = None) -> list[BenchRow]:
    """Per variant ``plant-levers/<key>/step`` (µs per step), ``.../real_time_factor`` and
    ``.../vs_0.1.0`` (speed-up), and for each plant variant ``.../err_<quantity>`` (% of the
    reference); ``repeat`` rounds of 2000 steps (default 7; ``quick``: 1 round of 200 steps).
    ``preset``: a preset name or plant file."""
    import mujoco

    from cooparm_mj.experiments import verify
    from cooparm_mj.plant.params import load_preset

    base = load_preset(preset)
    rounds, nstep = (1, 200) if quick else (7, 2000)
    rounds = rounds if repeat is None else repeat
    built = []
    for key, _, plant, options in VARIANTS:
        params = base.replace(plant=plant)
        model = _model(params, options)
        built.append((key, params, options, model, mujoco.MjData(model)))
    walls: dict[str, list[float]] = {key: [] for key, *_ in built}
    for _ in range(rounds):
        for key, _, _, model, data in built:
            mujoco.mj_resetData(model, data)
            t0 = time.perf_counter()
            mujoco.mj_step(model, data, nstep)
            walls[key].append((time.perf_counter() - t0) / nstep)
    first = statistics.median(walls[built[0][0]])
    rows = []
    for key, params, options, _, _ in built:
        cost = statistics.median(walls[key])
        rows += [
            BenchRow(f"plant-levers/{key}/step", cost * 1e6, "us"),
            BenchRow(f"plant-levers/{key}/real_time_factor", params.plant.timestep / cost, "x"),
            BenchRow(f"plant-levers/{key}/vs_0.1.0", first / cost, "x"),
        ]
        if options.keys() <= {"island"}:  # a plant variant (a solver option leaves the physics)
            found = {r.quantity: r for r in verify.verification_rows(params) if r.case == "clamped-clamped"}
            rows += [BenchRow(f"plant-levers/{key}/err_{name}", found[q].plant_err_pct, "%") for q, name in _FIDELITY]
    return rows
