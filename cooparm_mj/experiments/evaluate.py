"""``cooparm evaluate``: a controller scored on a fixed, versioned benchmark set.

A benchmark set (TOML, ``cooparm_mj/configs/experiments/benchmark_v1.toml`` by default) has a ``[benchmark]``
table (``name``, ``version``, ``scenario`` or ``scenario_file``, ``duration`` s, ``seeds``), named
start poses ``[pose]`` (offsets (m, m, rad) of the task's start in the workspace box,
:class:`controllers.trajectory.TaskTransform`) and named mismatch cases ``[case.<name>]``
(:mod:`cooparm_mj.experiments.mismatch`). Every pose x case x seed is one run: the controller's gains
designed for that task on the nominal model (:func:`cooparm_mj.experiments.judge.run_case` with
``design``), then the run judged against the law's guaranteed bound (a law without one against the
torque-space law's, ``bound_from``). Where the law has no gain for a task the run is not made and its
row says ``no_gain`` with the design's reason.

Per run: status, whether it meets its bound, position and theta RMS error after reaching, the
bound, peak deflection, torque total variation (``chattering_Nm_per_s``), the largest torque, the
saturated fraction and the internal force's RMS error after reaching (``internal_force_rms_N``, N;
``internal_moment_rms_Nm``). Per controller, per case and over all: runs, bound met, no gain, failures
(a run that diverged or a task that failed), median and largest errors, largest peak deflection and
median torque total variation. The verdict: ``pass`` when every run meets its bound, else
``fail`` with the counts; ``cooparm evaluate`` exits 0 on ``pass`` for every controller, 1
otherwise (2 on bad input).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controllers.config import check_keys, check_number, check_vector, read_toml
from controllers.laws.registry import canonical, display_name, resolve
from controllers.params import ConfigError
from cooparm_mj import configs
from cooparm_mj.experiments.mismatch import case_from_mapping
from cooparm_mj.experiments.sweep.tasks import RUN_PREFIX
from cooparm_mj.files import atomic_write, dumps_strict
from cooparm_mj.files import markdown_cell as md

__all__ = ["Benchmark", "DEFAULT", "evaluate", "load_benchmark", "markdown", "run_benchmark_task"]

DEFAULT = "benchmark_v1"  # cooparm_mj/configs/experiments/benchmark_v1.toml
_KEYS = {"name", "version", "scenario", "scenario_file", "duration", "seeds"}
_COLUMNS = (
    "rms_position_error_m",
    "rms_theta_error_rad",
    "bound_position_m",
    "peak_deflection_m",
    "chattering_Nm_per_s",
    "max_abs_torque_Nm",
    "saturated_fraction",
    "internal_force_rms_N",
    "internal_moment_rms_Nm",
)


@dataclass(frozen=True)
class Benchmark:
    """A loaded benchmark set (module docstring); ``sha256`` of its file's text identifies it."""

    name: str
    version: str
    scenario: str
    scenario_file: str | None
    duration: float
    seeds: tuple[int, ...]
    poses: dict[str, tuple[float, float, float]]
    cases: dict[str, Any]
    source: str
    sha256: str
    plant: str | None = None  # a plant file (absolute path) that replaces the scenario's plant
    replaced: tuple[str, ...] = ()  # what :meth:`on` replaced: "scenario", "plant"

    def identity(self) -> dict[str, Any]:
        """What the evaluation ran: the set's name, version, file and hash, and the scenario and plant
        when they replace the set's own."""
        out = {"name": self.name, "version": self.version, "source": self.source, "sha256": self.sha256}
        if "scenario" in self.replaced:
            out.update(scenario=self.scenario, scenario_file=self.scenario_file)
        if "plant" in self.replaced:
            out["plant"] = self.plant
        return out

    def on(self, *, scenario: str | Path | None = None, plant: str | Path | None = None) -> Benchmark:
        """This set with its scenario (a name or a scenario file) and/or its plant (a plant file)
        replaced; both are recorded in :meth:`identity`."""
        from cooparm_mj.plant.params import names_a_file

        changes: dict[str, Any] = {}
        if scenario is not None:
            is_file = names_a_file(scenario)
            changes.update(
                scenario=Path(scenario).stem if is_file else str(scenario),
                scenario_file=str(Path(scenario).resolve()) if is_file else None,
            )
        if plant is not None:
            changes["plant"] = str(Path(plant).resolve())
        replaced = (*self.replaced, *(k for k in ("scenario", "plant") if k in changes and k not in self.replaced))
        return dataclasses.replace(self, **changes, replaced=replaced)


MAX_RUNS = 100_000  # runs per controller a benchmark file may ask for


def load_benchmark(path: str | Path | None = None) -> Benchmark:
    """The benchmark set of ``path``: a benchmark file or the name of a shipped one
    (``cooparm_mj/configs/experiments/``; default the project's version 1, ``benchmark_v1``)."""
    from cooparm_mj.plant.params import names_a_file

    if path is None or (not names_a_file(path) and str(path) in configs.names("experiments")):
        name = DEFAULT if path is None else str(path)
        text = configs.shipped("experiments", f"{name}.toml").read_text()
        data, source = tomllib.loads(text), f"{name}.toml"
    else:
        data, source = read_toml(path, what="benchmark file"), str(path)
        text = Path(path).read_text()
    check_keys(data, ("benchmark", "pose", "case"), where=source)
    top = data.get("benchmark")
    if not isinstance(top, dict):
        raise ConfigError(f"{source}: missing table [benchmark]")
    check_keys(top, _KEYS, where=source, prefix="benchmark.")
    for key in ("name", "version"):
        if not isinstance(top.get(key), str) or not top.get(key):
            raise ConfigError(f"{source}: benchmark.{key} = {top.get(key)!r}: expected a non-empty string")
    duration = check_number("benchmark.duration", top.get("duration", 1.5), "s", positive=True)
    seeds = top.get("seeds", [0])
    if not (
        isinstance(seeds, list)
        and seeds
        and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)
    ):
        raise ConfigError(f"{source}: benchmark.seeds = {seeds!r}: expected a non-empty list of non-negative integers")
    poses = data.get("pose", {"centre": [0.0, 0.0, 0.0]})
    if not isinstance(poses, dict) or not poses:
        raise ConfigError(f"{source}: pose = {poses!r}: expected a table of name = [x, y, theta] offsets")
    poses = {str(k): tuple(check_vector(f"pose.{k}", v, 3, "(m, m, rad)")) for k, v in poses.items()}
    raw_cases = data.get("case", {"nominal": {}})
    if not isinstance(raw_cases, dict) or not raw_cases:
        raise ConfigError(f"{source}: case = {raw_cases!r}: expected tables [case.<name>]")
    cases = {name: case_from_mapping(name, body) for name, body in raw_cases.items()}
    for name, case in cases.items():
        if any(k.startswith("task_") for k in case.values):
            raise ConfigError(f"{source}: case {name!r}: task parameters belong in [pose], not in a case")
    if len(set(seeds)) != len(seeds):
        raise ConfigError(f"{source}: benchmark.seeds = {seeds!r}: expected each seed once")
    runs = len(poses) * len(cases) * len(seeds)
    if runs > MAX_RUNS:
        raise ConfigError(f"{source}: {runs} runs per controller (poses x cases x seeds): expected at most {MAX_RUNS}")
    scenario_file = top.get("scenario_file")
    if scenario_file is not None and not isinstance(scenario_file, str):
        raise ConfigError(f"{source}: benchmark.scenario_file = {scenario_file!r}: expected a path")
    from cooparm_mj.closedloop.scenario import load_scenario, with_overrides

    try:  # the scenario is refused here, before any task runs, not as one failed row per task
        with_overrides(load_scenario(str(top.get("scenario", "paper")), path=scenario_file), duration=duration)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    return Benchmark(
        name=top["name"],
        version=top["version"],
        scenario=str(top.get("scenario", "paper")),
        scenario_file=scenario_file,
        duration=duration,
        seeds=tuple(seeds),
        poses=poses,
        cases=cases,
        source=source,
        sha256=hashlib.sha256(text.encode()).hexdigest(),
    )


def _tasks(bench: Benchmark, controller: str, estimator: str | None = None) -> list[dict[str, Any]]:
    tasks = []
    for pose, offset in bench.poses.items():
        for case_name, case in bench.cases.items():
            for seed in bench.seeds:
                tasks.append(
                    {
                        "index": len(tasks),
                        "controller": controller,
                        "controller_ref": canonical(controller),
                        "seed": int(seed),
                        "pose": pose,
                        "case": case_name,
                        "params": {
                            **dict(case.values),
                            "task_start_x": offset[0],
                            "task_start_y": offset[1],
                            "task_start_theta": offset[2],
                        },
                        "expect": case.expect,
                        "scenario": bench.scenario,
                        "scenario_file": bench.scenario_file,
                        "plant": bench.plant,
                        "duration": bench.duration,
                        "estimator": estimator,
                    }
                )
    return tasks


def _row(task: dict[str, Any], m: dict[str, Any]) -> dict[str, Any]:
    keep = {k: m.get(k) for k in ("status", "meets_bound", *_COLUMNS, "reaching_time_s", "bound_from", "design")}
    keep["reason"] = m.get("bound_reason") or m.get("reason", "")
    return {k: task[k] for k in ("index", "controller", "seed", "pose", "case", "params")} | keep


def run_benchmark_task(task: dict[str, Any]) -> dict[str, Any]:
    """One run of the benchmark in this process (a worker's task function): its row."""
    from cooparm_mj.closedloop.scenario import load_scenario
    from cooparm_mj.experiments.judge import run_case
    from cooparm_mj.experiments.mismatch import MismatchCase
    from cooparm_mj.experiments.sweep.tasks import _exc_line

    try:
        scenario = load_scenario(task["scenario"], path=task.get("scenario_file"), plant=task.get("plant"))
        if task.get("estimator") is not None:
            scenario = scenario.with_estimator(task["estimator"])
        case = MismatchCase(f"{task['pose']}/{task['case']}", task["params"], expect=task["expect"])
        work = task.get("work_dir")  # the evaluation's folder for runs in progress (None: the system's)
        if work is not None:
            Path(work).mkdir(parents=True, exist_ok=True)
        # named as a sweep's runs are, so that a worker whose parent died removes it (sweep.local)
        with tempfile.TemporaryDirectory(prefix=f"{RUN_PREFIX}{os.getpid()}-", dir=work) as out:
            m = run_case(
                scenario,
                case,
                Path(out),
                controller=task["controller_ref"],
                seed=task["seed"],
                duration=task["duration"],
                design=True,
            )
    except Exception as exc:  # the row says why; the evaluation goes on
        return _row(task, {"status": "failed", "meets_bound": False, "reason": _exc_line(exc)})
    return _row(task, m)


def _stats(rows: list[dict[str, Any]]) -> dict[str, Any]:
    ran = [r for r in rows if r["status"] not in ("no_gain", "failed", "unreachable")]

    def q(key: str, fn) -> float | None:
        v = [r[key] for r in ran if r.get(key) is not None and math.isfinite(r[key])]
        return float(fn(v)) if v else None

    return {
        "runs": len(rows),
        "meets_bound": sum(bool(r["meets_bound"]) for r in rows),
        "no_gain": sum(r["status"] == "no_gain" for r in rows),
        "failures": sum(r["status"] in ("diverged", "failed", "unreachable") for r in rows),
        "torque_saturated": sum(r["status"] == "torque_saturated" for r in rows),
        "rms_position_error_m": {"median": q("rms_position_error_m", np.median), "max": q("rms_position_error_m", max)},
        "rms_theta_error_rad": {"median": q("rms_theta_error_rad", np.median), "max": q("rms_theta_error_rad", max)},
        "peak_deflection_m": {"max": q("peak_deflection_m", max)},
        "chattering_Nm_per_s": {"median": q("chattering_Nm_per_s", np.median)},
        "internal_force_rms_N": {"median": q("internal_force_rms_N", np.median), "max": q("internal_force_rms_N", max)},
    }


def _verdict(s: dict[str, Any]) -> str:
    if s["meets_bound"] == s["runs"]:
        return "pass"
    missed = s["runs"] - s["meets_bound"] - s["no_gain"] - s["failures"]
    return (
        f"fail: bound met in {s['meets_bound']} of {s['runs']} runs "
        f"({s['no_gain']} without a gain, {s['failures']} failed, {missed} missed)"
    )


def evaluate(
    controllers: list[str],
    out_dir: Path,
    *,
    benchmark: Benchmark | None = None,
    workers: int = 2,
    progress=None,
    estimator: str | None = None,
) -> dict[str, Any]:
    """Score each of ``controllers`` on ``benchmark`` (default version 1) with ``workers`` processes;
    writes ``evaluation.json`` and ``evaluation.md`` in ``out_dir`` and returns the record.
    ``estimator``: the state estimator of every run (:mod:`controllers.estimation`; default the
    scenario's ``[estimator]``, else ``"none"``)."""
    from cooparm_mj.provenance import provenance

    bench = load_benchmark() if benchmark is None else benchmark
    for c in controllers:
        resolve(c)
        if list(controllers).count(c) > 1:  # the record is keyed by controller: a second would overwrite the first
            raise ConfigError(f"--controller {c!r} is given twice: expected each controller once")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {str(out_dir)!r} cannot be written: {exc.strerror}") from None
    record: dict[str, Any] = {
        "provenance": provenance(),
        "benchmark": bench.identity(),
        "estimator": estimator if estimator is not None else "scenario default",
        "controllers": {},
    }
    from cooparm_mj.experiments.sweep import WORK_DIR, _clear_work

    work = out_dir / WORK_DIR  # the runs' folders: under --out, removed on every way out
    _clear_work(work)
    try:
        _evaluate_all(controllers, bench, record, work, workers=workers, progress=progress, estimator=estimator)
    finally:
        _clear_work(work)
    atomic_write(out_dir / "evaluation.json", dumps_strict(record, indent=1), what="--out: the evaluation")
    atomic_write(out_dir / "evaluation.md", markdown(record), what="--out: the evaluation")
    return record


def _evaluate_all(controllers, bench, record, work: Path, *, workers: int, progress, estimator: str | None) -> None:
    from cooparm_mj.experiments.sweep.local import run_local

    for c in controllers:
        rows: list[dict[str, Any]] = []
        tasks = [{**t, "work_dir": str(work.absolute())} for t in _tasks(bench, c, estimator)]

        def emit(row: dict[str, Any], rows=rows, tasks=tasks) -> None:
            if "pose" not in row:  # a dead or timed-out worker's row: the task's own fields
                row = _row(tasks[row["index"]], {"status": "failed", "meets_bound": False, "reason": row["reason"]})
            rows.append(row)
            if progress is not None:
                progress(row)

        run_local(tasks, workers=workers, timeout=600.0, emit=emit, task_fn=run_benchmark_task)
        rows.sort(key=lambda r: r["index"])
        per_case = {name: _stats([r for r in rows if r["case"] == name]) for name in bench.cases}
        per_pose = {name: _stats([r for r in rows if r["pose"] == name]) for name in bench.poses}
        total = _stats(rows)
        record["controllers"][c] = {
            "verdict": _verdict(total),
            "all": total,
            "per_case": per_case,
            "per_pose": per_pose,
            "runs": rows,
        }


def _fmt(x: float | None, scale: float = 1.0, digits: int = 3) -> str:
    return "–" if x is None else f"{x * scale:.{digits}g}"


def _replaced_line(b: dict[str, Any]) -> list[str]:
    """What the evaluation ran on instead of the set's own scenario or plant (none: no line)."""
    parts = [f"scenario {md(b['scenario'])}"] if "scenario" in b else []
    parts += [f"plant {md(b['plant'])}"] if "plant" in b else []
    return [f"Run on {' and '.join(parts)} instead of the set's.", ""] if parts else []


def markdown(record: dict[str, Any]) -> str:
    """The evaluation as Markdown: one aggregate row per controller, then per controller a row per
    case and per pose (run-level detail is in ``evaluation.json``). Every name and reason is
    escaped (:func:`cooparm_mj.files.markdown_cell`): none can end a cell, a row or the table."""
    b = record["benchmark"]
    head = (
        "| controller | bound met | no gain | failures | pos RMS median / max [mm] | θ RMS median / max [°] "
        "| peak deflection max [µm] | torque TV median [N·m/s] | internal force RMS median / max [N] |"
        "\n|---|---|---|---|---|---|---|---|---|"
    )

    def line(label: str, s: dict[str, Any]) -> str:
        return (
            f"| {md(label)} | {s['meets_bound']} / {s['runs']} | {s['no_gain']} | {s['failures']} "
            f"| {_fmt(s['rms_position_error_m']['median'], 1e3)} / {_fmt(s['rms_position_error_m']['max'], 1e3)} "
            f"| {_fmt(s['rms_theta_error_rad']['median'], 180 / math.pi)} / "
            f"{_fmt(s['rms_theta_error_rad']['max'], 180 / math.pi)} "
            f"| {_fmt(s['peak_deflection_m']['max'], 1e6)} | {_fmt(s['chattering_Nm_per_s']['median'])} "
            f"| {_fmt(s['internal_force_rms_N']['median'])} / {_fmt(s['internal_force_rms_N']['max'])} |"
        )

    p = record["provenance"]
    git = p.get("git") or {}
    commit = f"{git.get('commit')}{' (dirty tree)' if git.get('dirty') else ''}"
    out = [
        f"# Evaluation on {md(b['name'])} v{md(b['version'])}",
        "",
        f"Benchmark {md(b['source'])} (sha256 {md(b['sha256'][:12])}), cooparm {md(p.get('cooparm'))}, "
        f"commit {md(commit)}, estimator {md(record.get('estimator', 'scenario default'))}.",
        "",
        *_replaced_line(b),
        head,
    ]
    out += [line(display_name(c), e["all"]) for c, e in record["controllers"].items()]
    out += ["", "| controller | verdict |", "|---|---|"]
    out += [f"| {md(display_name(c))} | {md(e['verdict'])} |" for c, e in record["controllers"].items()]
    for c, e in record["controllers"].items():
        out += ["", f"## {md(c)}", "", head.replace("| controller |", "| case |", 1)]
        out += [line(name, s) for name, s in e["per_case"].items()]
        out += ["", head.replace("| controller |", "| start pose |", 1)]
        out += [line(name, s) for name, s in e["per_pose"].items()]
        no_gain = [r for r in e["runs"] if r["status"] == "no_gain"]
        if no_gain:
            out += ["", "No gain:"]
            seen = set()
            for r in no_gain:
                if r["pose"] not in seen:
                    seen.add(r["pose"])
                    out.append(f"- {md(r['pose'])}: {md(r['reason'])}")
    return "\n".join(out) + "\n"
