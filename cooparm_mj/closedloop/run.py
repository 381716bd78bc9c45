"""``cooparm run``: one closed-loop run of a scenario, leaving in ``--out``:

``run.rrd`` (Rerun recording, unless ``--no-log``), ``metrics.json``, ``tracking.png`` (the paper's
Fig. 2), ``flex_rates.png`` (Fig. 3), ``timeseries.npz`` (raw per-tick signals) and
``config.toml`` (the resolved configuration). A run that diverges stops within one control tick
and still writes all of them, with ``status = "diverged"`` and the time it happened.
"""

from __future__ import annotations

import dataclasses
import traceback
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from controllers.params import ConfigError
from cooparm_mj.closedloop.loop import RunResult, run_closed_loop
from cooparm_mj.closedloop.report import compute_metrics, make_figures, save_timeseries, write_metrics
from cooparm_mj.closedloop.scenario import Scenario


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


def run_scenario(
    scenario: Scenario,
    out_dir: Path,
    *,
    controller: str | None = None,
    seed: int = 0,
    log: bool = True,
    log_decimation: int = 20,
    figures: bool = True,
    progress: bool | None = None,
    plant_hook=None,
) -> dict[str, Any]:
    """Run ``scenario`` and write its results in ``out_dir``; returns the metrics."""
    out_dir = Path(out_dir)
    _writable(out_dir)
    config = scenario.to_dict()
    config["controller"] = controller or scenario.controller
    config["seed"] = seed
    (out_dir / "config.toml").write_text(tomli_w.dumps(_toml_safe(config)))
    recorder = on_tick = on_start = None
    if log:
        from cooparm_mj.closedloop.recording import Recorder

        recorder = Recorder(out_dir / "run.rrd", params=scenario.params, decimation=log_decimation)
        on_tick, on_start = recorder.tick, recorder.start

    result: RunResult | None = None
    try:
        result = run_closed_loop(
            scenario,
            controller=controller,
            seed=seed,
            on_tick=on_tick,
            on_start=on_start,
            progress=progress,
            plant_hook=plant_hook,
        )
    except ConfigError:
        raise
    except Exception as exc:  # keep what the run produced; report the failure in metrics.json
        metrics = {
            "status": "error",
            "reason": f"{type(exc).__name__}: {exc}",
            "scenario": scenario.name,
            "controller": controller or scenario.controller,
            "seed": seed,
            "traceback": traceback.format_exc(),
        }
        write_metrics(metrics, out_dir / "metrics.json")
        raise
    finally:
        if recorder is not None:
            recorder.close()
    # the scenario's boundary layer is the yardstick of the reaching phase for every law
    metrics = compute_metrics(result, scenario=scenario.name, seed=seed, phi_layer=result.gains.vector("phi"))
    metrics["gains"] = {k: list(v) for k, v in dataclasses.asdict(result.gains).items()}
    write_metrics(metrics, out_dir / "metrics.json")
    save_timeseries(result, out_dir / "timeseries.npz")
    if figures:
        make_figures(result, out_dir, title=f"{scenario.name}, {result.controller}")
    return metrics
