"""``cooparm run``: one closed-loop run of a scenario into ``--out``."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from controllers.config import check_integer, check_number
from controllers.laws import resolve
from controllers.params import ConfigError
from cooparm_mj.closedloop.interrupt import stop_on_signals
from cooparm_mj.closedloop.run import run_scenario
from cooparm_mj.closedloop.scenario import SCENARIOS, Scenario, load_scenario

__all__ = ["add_parser", "cmd_run", "scenario_from_args"]


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    if args.scenario and args.config:
        raise ConfigError("give --scenario or --config, not both")
    scenario = load_scenario(args.scenario, path=args.config)
    if args.duration is not None:
        check_number("--duration", args.duration, "s", positive=True)
        scenario = dataclasses.replace(scenario, duration=args.duration)
    if getattr(args, "estimator", None) is not None:
        scenario = scenario.with_estimator(args.estimator)
    return scenario


def cmd_run(args: argparse.Namespace) -> int:
    # before any work: a name, entry point or importable reference; a seed numpy accepts; a decimation
    if args.controller is not None:
        resolve(args.controller)
    check_integer("--seed", args.seed, minimum=0)
    check_integer("--log-decimation", args.log_decimation, minimum=1)
    scenario = scenario_from_args(args)
    watchers = ()
    if args.video:
        from cooparm_mj.closedloop.video import VideoRecorder

        def video(folder: Path) -> VideoRecorder:
            length = scenario.params.beam.length
            return VideoRecorder(folder / "run.mp4", length=length, camera=args.camera, magnify=args.magnify)

        watchers = (video,)
    with stop_on_signals() as stop:  # Ctrl-C or SIGTERM: the run ends at the next tick, saved whole
        m = run_scenario(
            scenario,
            Path(args.out),
            controller=args.controller,
            seed=args.seed,
            log=not args.no_log,
            log_decimation=args.log_decimation,
            stop=stop,
            watchers=watchers,
        )
    keys = (
        "status",
        "controller",
        "scenario",
        "estimator",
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
    if m.get("status") in ("diverged", "interrupted", "error"):
        print(f"{'reason':<28} {m.get('reason')}")
    if m.get("mujoco_warning_count"):
        top, count = next(iter(m["mujoco_warnings"].items()))
        print(
            f"cooparm: MuJoCo warned {m['mujoco_warning_count']} times ({len(m['mujoco_warnings'])} kinds; "
            f"most often {count} x {top!r}); all counted in metrics.json",
            file=sys.stderr,
        )
    print(
        f"wrote {args.out}/: metrics.json, timeseries.npz, config.toml"
        + (", run.rrd" if not args.no_log else "")
        + ", tracking.png, flex_rates.png"
        + (", run.mp4" if args.video else "")
    )
    if m["status"] == "interrupted" and stop.signum is not None:
        return 128 + stop.signum  # the shell's convention for a process ended by a signal
    return 0 if m["status"] in ("ok", "torque_saturated") else 1


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="one closed-loop run of a scenario (Rerun recording, metrics, figures)")
    p.add_argument("--scenario", help=f"named scenario: {', '.join(SCENARIOS)} (default paper)")
    p.add_argument("--config", type=Path, help="scenario TOML file")
    p.add_argument(
        "--controller",
        help="a registered name (smc, smc-sat, smc-torque, ct, pd) or package.module:factory (default: the scenario's)",
    )
    p.add_argument("--duration", type=float, help="simulated time, s (default: the scenario's)")
    p.add_argument(
        "--estimator",
        help="state estimator between the observer and the controller: kalman, none (the raw projection) "
        "or package.module:factory (default: the scenario's [estimator], else none)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("runs/paper"))
    p.add_argument("--no-log", action="store_true", help="no Rerun recording")
    p.add_argument("--log-decimation", type=int, default=20, help="log the 3D scene every K control ticks")
    p.add_argument("--video", action="store_true", help="also write run.mp4 (needs the extra cooparm[video])")
    p.add_argument("--camera", default="planar", help="the video's named camera: planar, workspace, beam")
    p.add_argument("--magnify", type=float, default=1.0, help="draw the beam's deflection magnified in the video")
    p.set_defaults(func=cmd_run)
