"""One task of a sweep: a (sample, controller) pair as a plain picklable dict, and running it
into a row (a failure becomes a failed row that says why)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

from controllers.errors import ConfigError
from controllers.laws.registry import canonical
from cooparm_mj.experiments.mismatch import MismatchCase
from cooparm_mj.experiments.sweep.config import SweepConfig, digest_of, scenario_digest

__all__ = ["failed_row", "make_tasks", "run_task"]

_TIMING = ("wall_time_s", "real_time_factor")
RUN_PREFIX = "cooparm-sweep-"  # + the worker's pid: a run's folder, removed when it ends


def make_tasks(config: SweepConfig, gains: dict[str, Any] | str | None) -> list[dict[str, Any]]:
    """Every (sample, controller) task, in order; each a plain picklable dict. ``gains``: a
    ``[gains]`` table every task runs with, ``"designed"`` (each task designs its own), or None (the
    scenario's)."""
    tasks = []
    digest = scenario_digest(config.scenario, config.scenario_file, config.plant)
    for i in range(config.samples):
        case, run_seed = config.space.sample(i, config.seed)
        for ctrl in config.controllers:
            tasks.append(
                {
                    "index": i,
                    "controller": ctrl,
                    "controller_ref": canonical(ctrl),  # how a worker in any directory finds it
                    "seed": run_seed,
                    "params": dict(case.values),
                    "scenario": config.scenario,
                    "scenario_file": config.scenario_file,
                    "plant": config.plant,
                    "scenario_sha256": digest,
                    "duration": config.duration,
                    "gains": gains,
                }
            )
    return tasks


def _scenario(task: dict[str, Any]):
    from cooparm_mj.closedloop.scenario import load_scenario, with_overrides

    scenario = load_scenario(task["scenario"], path=task.get("scenario_file"), plant=task.get("plant"))
    expected = task.get("scenario_sha256")
    if expected is not None and digest_of(scenario) != expected:
        where = task.get("scenario_file") or f"scenario {task['scenario']!r}"
        if task.get("plant") is not None:
            where = f"{where} or plant {task['plant']}"
        raise ConfigError(f"{where} changed while the sweep ran: expected the scenario the sweep started with")
    scenario = with_overrides(scenario, duration=task["duration"])
    return with_overrides(scenario, gains=task["gains"]) if isinstance(task["gains"], dict) else scenario


def _exc_line(exc: BaseException) -> str:
    """An exception in one line: its type and the first line of its message."""
    return f"{type(exc).__name__}: {exc}".strip().splitlines()[0]


def failed_row(task: dict[str, Any], reason: str) -> dict[str, Any]:
    return {
        "index": task["index"],
        "controller": task["controller"],
        "seed": task["seed"],
        "params": task["params"],
        "status": "failed",
        "meets_bound": False,
        "reason": reason,
        "metrics": {},
        "timing": {},
    }


def run_task(task: dict[str, Any]) -> dict[str, Any]:
    """Run one task in this process and return its row (a failure becomes a failed row)."""
    from cooparm_mj.experiments.judge import run_case

    try:
        case = MismatchCase(f"sample{task['index']}", task["params"])
        work = task.get("work_dir")  # the sweep's folder for runs in progress (None: the system's)
        if work is not None:
            Path(work).mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix=f"{RUN_PREFIX}{os.getpid()}-", dir=work) as out:
            m = run_case(
                _scenario(task),
                case,
                Path(out),
                controller=task["controller_ref"],
                seed=task["seed"],
                design=task["gains"] == "designed",
            )
    except Exception as exc:  # the row says why; the sweep goes on
        return failed_row(task, _exc_line(exc))
    timing = {k: m.pop(k, None) for k in _TIMING}
    m.pop("gains", None)
    reason = m.get("bound_reason") or m.get("reason", "")
    return {
        "index": task["index"],
        "controller": task["controller"],
        "seed": task["seed"],
        "params": task["params"],
        "status": m["status"],
        "meets_bound": bool(m["meets_bound"]),
        "reason": reason,
        "metrics": m,
        "timing": timing,
    }
