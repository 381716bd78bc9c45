"""``cooparm run``: one closed-loop run of a scenario into ``--out``.

The printed summary says first whether the run met its tracking bound (the bound of the law's gain
design; a law without one has none to meet), then where the torque limits bit (ticks, time window,
joints), then the figures in mm and degrees.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from controllers.config import check_integer
from controllers.laws import resolve
from cooparm_mj.cli.common import CONTROLLER_HELP, add_scenario_args, scenario_from_args
from cooparm_mj.closedloop.interrupt import stop_on_signals
from cooparm_mj.closedloop.run import run_scenario

__all__ = ["add_parser", "cmd_run", "summary_lines"]

DEG = 180.0 / math.pi
# (metrics key, label, scale, unit) of the figures printed after the verdict lines
_FIGURES = (
    ("reaching_time_s", "reaching time", 1.0, "s"),
    ("rms_position_error_m", "position error RMS", 1e3, "mm"),
    ("rms_theta_error_rad", "theta error RMS", DEG, "deg"),
    ("peak_deflection_m", "peak deflection", 1e3, "mm"),
    ("max_abs_torque_Nm", "largest |torque|", 1.0, "N m"),
    ("chattering_Nm_per_s", "torque variation", 1.0, "N m/s"),
    ("internal_force_rms_N", "internal force RMS error", 1.0, "N"),
    ("real_time_factor", "real-time factor", 1.0, "x"),
)


def _number(value, scale: float, unit: str) -> str:
    return "-" if value is None else f"{value * scale:.4g} {unit}"


def _bound_line(verdict: dict | None, controller: str) -> str:
    if verdict is None:
        return f"tracking bound: none ({controller} declares no gain design, so it has no guaranteed bound)"
    if "error" in verdict:
        return f"tracking bound: not computed ({verdict['error']})"
    pos, th = verdict["rms_position_error_m"], verdict["rms_theta_error_rad"]
    detail = (
        f"position RMS {_number(pos, 1e3, 'mm')} (bound {verdict['bound_position_m'] * 1e3:.4g} mm), "
        f"theta RMS {_number(th, DEG, 'deg')} (bound {verdict['bound_theta_rad'] * DEG:.4g} deg)"
    )
    if verdict["meets_bound"]:
        return f"tracking bound: MET, {detail}"
    return f"tracking bound: MISSED, {detail}: {verdict['bound_reason']}"


def _saturation_line(m: dict) -> str:
    ticks = m.get("saturated_ticks", 0)
    if not ticks:
        return "torque limits: never reached"
    first, last = m["saturated_window_s"]
    share = 100.0 * ticks / max(1, m.get("n_ticks", ticks))
    return (
        f"torque limits: reached at {ticks} ticks ({share:.3g} % of the run) between t = {first:.3f} s and "
        f"{last:.3f} s, on {', '.join(m['saturated_joints'])}"
    )


def summary_lines(m: dict, verdict: dict | None) -> list[str]:
    """The run's summary: the bound's verdict, the saturation, the status, then the figures."""
    status = m.get("status")
    if status in ("ok", "torque_saturated"):
        first = _bound_line(verdict, m.get("controller", "the law"))
    else:
        first = f"tracking bound: not judged (the run ended {status}: {m.get('reason')})"
    lines = [first, _saturation_line(m)]
    lines.append(
        f"status: {status}" + (f" ({m.get('reason')})" if status in ("diverged", "interrupted", "error") else "")
    )
    lines.append(
        f"controller {m.get('controller')}, scenario {m.get('scenario')}, estimator {m.get('estimator', 'none')}"
    )
    width = max(len(label) for _, label, *_ in _FIGURES)
    for key, label, scale, unit in _FIGURES:
        lines.append(f"  {label:<{width}}  {_number(m.get(key), scale, unit)}")
    frac = m.get("sliding_condition_fraction")
    outside = m.get("sliding_ticks_outside_layer")
    shown = (
        "n/a (no tick outside the boundary layer)"
        if frac is None
        else f"r r' < 0 at {100.0 * frac:.3g} % of the {outside} ticks outside the boundary layer"
    )
    lines.append(f"  {'sliding condition':<{width}}  {shown}")
    return lines


def _verdict(scenario, m: dict, controller: str | None) -> dict | None:
    """The run judged against its law's own bound (None: the law declares no gain design)."""
    from controllers.errors import CooparmError
    from controllers.laws import gain_design_of
    from cooparm_mj.experiments.judge import design_case, judge, tracking_bounds

    spec = controller if controller is not None else scenario.controller
    if gain_design_of(spec) is None or "gains" not in m:
        return None
    ran = scenario.replace(gains=m["gains"])  # the gains the run had, as numbers: nothing to redesign
    try:
        d = design_case(ran, spec)
    except CooparmError as exc:
        return {"error": str(exc)}
    return judge(m, tracking_bounds(ran, d["bound_joint_rad"], d["bound_transient_s"]))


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
    verdict = _verdict(scenario, m, args.controller) if m["status"] in ("ok", "torque_saturated") else None
    for line in summary_lines(m, verdict):
        print(line)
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
    p = sub.add_parser(
        "run",
        help="one closed-loop run of a scenario (Rerun recording, metrics, figures)",
        description="One closed-loop run of a scenario. Examples: cooparm run --scenario soft-carry; "
        'cooparm run --scenario my_scenario.toml (with plant = "my_beam.toml" in it); '
        "cooparm run --controller my_law.py:make",
    )
    add_scenario_args(p)
    p.add_argument("--controller", help=CONTROLLER_HELP)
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
    p.add_argument(
        "--video",
        action="store_true",
        help="also write run.mp4 (needs the extra video: python3 scripts/quickstart.py run --extras video ...)",
    )
    p.add_argument("--camera", default="planar", help="the video's named camera: planar, workspace, beam")
    p.add_argument("--magnify", type=float, default=1.0, help="draw the beam's deflection magnified in the video")
    p.set_defaults(func=cmd_run)
