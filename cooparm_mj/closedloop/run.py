"""Running a scenario: :func:`simulate` in memory, :func:`run_scenario` into a folder.

``simulate(scenario, controller=...)`` runs the closed loop and returns a :class:`Run` with the raw
signals (``run.result``) and the metrics (``run.metrics``); it writes nothing unless asked for a
Rerun recording (``recording="run.rrd"``, logged while it runs). ``run.save(out_dir)`` writes
``metrics.json``, ``timeseries.npz`` (raw per-tick signals), ``config.toml`` (the resolved
configuration) and, with ``figures``, ``tracking.png`` (the paper's Fig. 2) and ``flex_rates.png``
(Fig. 3). ``run_scenario`` is both, as ``cooparm run`` does it; a run that diverges stops within one
control tick and still writes all of them, with ``status = "diverged"`` and the time it happened.
"""

from __future__ import annotations

import dataclasses
import traceback
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import tomli_w

from controllers.laws import resolve
from controllers.params import ConfigError
from cooparm_mj.closedloop.loop import RunResult, run_closed_loop
from cooparm_mj.closedloop.report import compute_metrics, make_figures, save_timeseries, write_metrics
from cooparm_mj.closedloop.scenario import Scenario

__all__ = ["Run", "run_scenario", "simulate"]


def _writable(out_dir: Path) -> None:
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = out_dir / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(f"--out {str(out_dir)!r} cannot be written: {exc.strerror}") from None


def _toml_safe(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _toml_safe(v) for k, v in x.items() if v is not None}
    if isinstance(x, (list, tuple)):
        return [_toml_safe(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


def _config(scenario: Scenario, controller: str, seed: int) -> dict[str, Any]:
    return _toml_safe({**scenario.to_dict(), "controller": controller, "seed": seed})


class Run(NamedTuple):
    """One finished run: its ``scenario``, controller name, ``seed``, the loop's :class:`RunResult`
    (``status``, ``signals``, ...) and its ``metrics`` (:func:`cooparm_mj.closedloop.report.compute_metrics`,
    plus the gains it ran with)."""

    scenario: Scenario
    controller: str
    seed: int
    result: RunResult
    metrics: dict[str, Any]

    def save(self, out_dir: str | Path, *, figures: bool = True) -> Path:
        """Write ``config.toml``, ``metrics.json``, ``timeseries.npz`` and (``figures``) the two figures
        into ``out_dir``; returns it."""
        out_dir = Path(out_dir)
        _writable(out_dir)
        (out_dir / "config.toml").write_text(tomli_w.dumps(_config(self.scenario, self.controller, self.seed)))
        write_metrics(self.metrics, out_dir / "metrics.json")
        save_timeseries(self.result, out_dir / "timeseries.npz")
        if figures:
            make_figures(self.result, out_dir, title=f"{self.scenario.name}, {self.controller}")
        return out_dir


def simulate(
    scenario: Scenario,
    *,
    controller: Any = None,
    seed: int = 0,
    recording: str | Path | None = None,
    log_decimation: int = 20,
    progress: bool | None = False,
    plant_hook=None,
    watchers: tuple = (),
) -> Run:
    """Run ``scenario`` with ``controller`` (a name, ``"package.module:factory"`` reference or factory:
    :mod:`controllers.laws.registry`; default the scenario's) and the observer noise of ``seed``.
    ``recording``: a Rerun ``.rrd`` path to log to while running (the 3D scene every
    ``log_decimation`` control ticks). ``watchers``: more objects with the recorder's hooks
    ``start(plant, model)``, ``tick(t, plant, meas, ref, out, q_r_d)`` and ``close()`` (e.g. a
    :class:`cooparm_mj.closedloop.video.VideoRecorder`). Writes nothing else."""
    name, _ = resolve(controller if controller is not None else scenario.controller)
    hooks = list(watchers)
    if recording is not None:
        from cooparm_mj.closedloop.recording import Recorder

        hooks.insert(0, Recorder(recording, params=scenario.params, decimation=log_decimation))

    def on_start(plant, model) -> None:
        for h in hooks:
            h.start(plant, model)

    def on_tick(*args) -> None:
        for h in hooks:
            h.tick(*args)

    try:
        result = run_closed_loop(
            scenario,
            controller=controller,
            seed=seed,
            on_tick=on_tick if hooks else None,
            on_start=on_start if hooks else None,
            progress=progress,
            plant_hook=plant_hook,
        )
    finally:
        for h in hooks:
            h.close()
    # the scenario's boundary layer is the yardstick of the reaching phase for every law
    metrics = compute_metrics(result, scenario=scenario.name, seed=seed, phi_layer=result.gains.vector("layer_width"))
    metrics["gains"] = {k: list(v) for k, v in dataclasses.asdict(result.gains).items()}
    return Run(scenario, name, seed, result, metrics)


def run_scenario(
    scenario: Scenario,
    out_dir: Path,
    *,
    controller: Any = None,
    seed: int = 0,
    log: bool = True,
    log_decimation: int = 20,
    figures: bool = True,
    progress: bool | None = None,
    plant_hook=None,
    watchers: tuple = (),
) -> dict[str, Any]:
    """Run ``scenario`` and write its results in ``out_dir`` (``run.rrd`` when ``log``); returns the
    metrics. A run that raises still leaves ``metrics.json`` with ``status = "error"`` and why."""
    out_dir = Path(out_dir)
    _writable(out_dir)
    name, _ = resolve(controller if controller is not None else scenario.controller)
    try:
        run = simulate(
            scenario,
            controller=controller,
            seed=seed,
            recording=out_dir / "run.rrd" if log else None,
            log_decimation=log_decimation,
            progress=progress,
            plant_hook=plant_hook,
            watchers=watchers,
        )
    except ConfigError:
        raise
    except Exception as exc:  # keep what the run produced; report the failure in metrics.json
        (out_dir / "config.toml").write_text(tomli_w.dumps(_config(scenario, name, seed)))
        metrics = {
            "status": "error",
            "reason": f"{type(exc).__name__}: {exc}",
            "scenario": scenario.name,
            "controller": name,
            "seed": seed,
            "traceback": traceback.format_exc(),
        }
        write_metrics(metrics, out_dir / "metrics.json")
        raise
    run.save(out_dir, figures=figures)
    return run.metrics
