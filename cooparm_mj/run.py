"""``cooparm run``: one closed-loop run of a scenario, leaving in ``--out``:

``run.rrd`` (Rerun recording, unless ``--no-log``), ``metrics.json``, ``tracking.png`` (the paper's
Fig. 2), ``flex_rates.png`` (Fig. 3), ``timeseries.npz`` (raw per-tick signals) and
``config.toml`` (the resolved configuration). A run that diverges stops within one control tick
and still writes all of them, with ``status = "diverged"`` and the time it happened.
"""

from __future__ import annotations

import argparse
import dataclasses
import traceback
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from controllers.params import ConfigError
from cooparm_mj.loop import RunResult, run_closed_loop
from cooparm_mj.report import compute_metrics, make_figures, save_timeseries, write_metrics
from cooparm_mj.scenario import SCENARIOS, Scenario, load_scenario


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
        from cooparm_mj.recording import Recorder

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


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    if args.scenario and args.config:
        raise ConfigError("give --scenario or --config, not both")
    scenario = load_scenario(args.scenario, path=args.config)
    if args.duration is not None:
        if not args.duration > 0:
            raise ConfigError(f"--duration {args.duration!r}: expected a positive time in s")
        scenario = dataclasses.replace(scenario, duration=args.duration)
    return scenario


def cmd_run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    m = run_scenario(
        scenario,
        Path(args.out),
        controller=args.controller,
        seed=args.seed,
        log=not args.no_log,
        log_decimation=args.log_decimation,
    )
    keys = (
        "status",
        "controller",
        "scenario",
        "reaching_time_s",
        "rms_position_error_m",
        "rms_theta_error_rad",
        "peak_deflection_m",
        "max_abs_torque_Nm",
        "chattering_Nm_per_s",
        "sliding_condition_fraction",
        "real_time_factor",
    )
    for k in keys:
        print(f"{k:<28} {m.get(k)}")
    print(
        f"wrote {args.out}/: metrics.json, timeseries.npz, config.toml"
        + (", run.rrd" if not args.no_log else "")
        + ", tracking.png, flex_rates.png"
    )
    return 0 if m["status"] in ("ok", "torque_saturated") else 1


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="one closed-loop run of a scenario (Rerun recording, metrics, figures)")
    p.add_argument("--scenario", help=f"named scenario: {', '.join(SCENARIOS)} (default paper)")
    p.add_argument("--config", type=Path, help="scenario TOML file")
    p.add_argument("--controller", help="smc, smc-sat, ct or pd (default: the scenario's)")
    p.add_argument("--duration", type=float, help="simulated time, s (default: the scenario's)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("runs/paper"))
    p.add_argument("--no-log", action="store_true", help="no Rerun recording")
    p.add_argument("--log-decimation", type=int, default=20, help="log the 3D scene every K control ticks")
    p.set_defaults(func=cmd_run)
