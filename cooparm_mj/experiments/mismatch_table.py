"""The controller x mismatch table (``cooparm mismatch``): each law on a scenario under each named
mismatch case, logging off.

The switching gain of each law is designed once on the nominal model (a law that declares no gain
design, ``ct`` or ``pd``, runs with the scenario's own law's gains, whose Lambda, K_p, K_d and layer
it shares), then each case makes the model wrong (:func:`cooparm_mj.experiments.judge.run_case`);
the runs go to the sweep's local backend. The default cases are the shipped
``cooparm_mj/configs/experiments/mismatch_table.toml`` (the model's link masses and inertias x1.3 /
x0.7, its EI and rho A x1.3 / x0.7, an unmodelled 0.5 kg payload at the beam centre, and all of
them at once). Per pair: RMS / max tracking errors after the reaching phase (mm, deg), peak torque,
saturation, torque variation and deflection (µm).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

from controllers.laws import gain_design_of
from controllers.laws.registry import canonical, display_name

__all__ = ["COLUMNS", "DEFAULT_CASES", "format_table", "mismatch_table", "run_pair"]

DEFAULT_CASES = "mismatch_table"  # cooparm_mj/configs/experiments/mismatch_table.toml
DEG = 180.0 / math.pi
# (metrics key, column title with its unit, scale)
COLUMNS = (
    ("rms_position_error_m", "pos RMS mm", 1e3),
    ("max_position_error_m", "pos max mm", 1e3),
    ("rms_theta_error_rad", "th RMS deg", DEG),
    ("max_theta_error_rad", "th max deg", DEG),
    ("max_abs_torque_Nm", "|tau| max N m", 1.0),
    ("saturated_fraction", "sat %", 100.0),
    ("chattering_Nm_per_s", "TV N m/s", 1.0),
    ("peak_deflection_m", "defl pk um", 1e6),
    ("rms_deflection_last_1s_m", "defl 1s um", 1e6),
)


def run_pair(task: dict[str, Any]) -> dict[str, Any]:
    """One (controller, case) run of the scenario with the designed gains (a worker's task): the
    task with its ``metrics``."""
    from cooparm_mj.closedloop.scenario import load_scenario
    from cooparm_mj.experiments.judge import run_case
    from cooparm_mj.experiments.mismatch import load_cases

    scenario = load_scenario(task["scenario"], plant=task["plant"])
    scenario = scenario.replace(duration=task["duration"], gains=task["gains"])
    case = load_cases(task["cases_file"])[task["case"]]
    with tempfile.TemporaryDirectory() as tmp:
        metrics = run_case(scenario, case, Path(tmp), controller=task["controller_ref"])
    return {**task, "metrics": metrics}


def mismatch_table(
    scenario: str | Path = "paper",
    *,
    controllers: list[str],
    cases: str | Path = DEFAULT_CASES,
    plant: str | Path | None = None,
    duration: float | None = None,
    workers: int = 2,
    progress=None,
) -> list[dict[str, Any]]:
    """Every (controller, case) pair's row (``controller``, ``case`` and the judged metrics, or a
    ``status`` that says why it failed), controllers outer.

    Args:
        scenario: a scenario name or file.
        controllers: names or references (``file.py:factory``).
        cases: a cases file or the name of a shipped one (default ``mismatch_table``).
        plant: a plant file the scenario is put on.
        duration: simulated s per run (default the scenario's).
        workers: worker processes.
        progress: called with each finished row.

    Raises:
        ConfigError: a bad scenario, plant, case file or controller, before any run.
    """
    from controllers.laws import resolve
    from cooparm_mj.closedloop.scenario import load_scenario
    from cooparm_mj.experiments.judge import designed_gains
    from cooparm_mj.experiments.mismatch import load_cases
    from cooparm_mj.experiments.sweep import run_local
    from cooparm_mj.plant.params import names_a_file

    for c in controllers:
        resolve(c)
    base = load_scenario(scenario, plant=plant)
    nominal = base.replace(duration=duration or base.duration)
    # each law's own design, once, on the nominal model; a law without one gets the scenario's law's
    gains = {c: designed_gains(nominal, c if gain_design_of(c) is not None else None) for c in controllers}
    where = lambda p: str(Path(p).resolve()) if p is not None and names_a_file(p) else p  # noqa: E731
    names = list(load_cases(cases))
    tasks = [
        {
            "index": i,
            "controller": c,
            "controller_ref": canonical(c),
            "case": k,
            "scenario": where(scenario),
            "plant": where(plant),
            "duration": nominal.duration,
            "gains": gains[c],
            "cases_file": where(cases),
            "seed": 0,
            "params": {},
        }  # fmt: skip
        for i, (c, k) in enumerate((c, k) for c in controllers for k in names)
    ]
    rows: dict[int, dict[str, Any]] = {}

    def emit(row: dict[str, Any]) -> None:
        rows[row["index"]] = row
        if progress is not None:
            progress(row)

    run_local(tasks, workers=workers, timeout=3600.0, emit=emit, task_fn=run_pair)
    out = []
    for i in sorted(rows):
        row = rows[i]
        m = row.get("metrics") or {"status": f"failed: {row.get('reason', '')}"}
        out.append({"controller": tasks[i]["controller"], "case": tasks[i]["case"], **m})
    return out


def format_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a fixed-width table, units in the column titles."""
    labels = [display_name(r["controller"]) for r in rows]
    w = max([10, *(len(x) for x in labels)])
    wc = max([16, *(len(r["case"]) for r in rows)])
    lines = [f"{'controller':<{w}} {'mismatch':<{wc}} {'status':<17}" + "".join(f" {t:>13}" for _, t, _ in COLUMNS)]
    for label, r in zip(labels, rows, strict=True):
        cells = "".join(f" {'-' if r.get(k) is None else f'{r[k] * s:.4g}':>13}" for k, _, s in COLUMNS)
        lines.append(f"{label:<{w}} {r['case']:<{wc}} {r['status']:<17}{cells}")
    return "\n".join(lines)
