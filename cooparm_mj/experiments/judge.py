"""Running a scenario under a mismatch case and judging it against the sliding-mode bound.

Gains. :func:`designed_gains` resolves the scenario's own ``[gains]`` once on the nominal model: the
switching gain designed for the uncertainty box :class:`controllers.laws.design.ScalingBox` (default: +-30 %
link masses, inertias, EI, rho A; an unmodelled payload of 0 to 0.5 kg) with
:func:`controllers.laws.design.design_gamma` along the scenario's reference, ``Gamma = 1.5 C~^-1 d+``, and the
boundary layer ``Phi = Gamma / layer_bandwidth`` (the scenarios use 300 1/s and ``Lambda = 80 1/s``).

The gains can also be designed per task and per law (``run_case(design=True)``, what sweeps with
``gains = "designed"`` and ``cooparm evaluate`` do): the paper's law for its layer, the torque-space
law ``smc-torque`` its own (:func:`controllers.laws.design.designed_gains`).

Bound (Slotine & Li, section 7.2, and ``controllers.laws.gains.Gains.error_bound``): once every sliding
variable stays in its layer, ``|r_i| <= Phi_i``, the joint error obeys ``|e_i| <= Phi_i / Lambda_i``.
The torque-space law's bound is ``r_bar_i / Lambda_i`` from its Lyapunov level set
(``docs/sliding_mode.md``); a law without a guarantee of its own is judged against that one.
The beam pose follows from arm 1 through the grasp map (paper eq. 8, ``qd_r = W phid_1``,
``W = R01^-1 J_1``), so to first order ``|dq_r,k| <= sum_i |W_ki| Phi_i / Lambda_i``; the maximum over
the reference gives ``bound_position_m`` (the norm of the x and y rows) and ``bound_theta_rad``.
A run *meets its bound* when its status is ``ok`` or ``torque_saturated`` and the RMS position and
theta errors (``cooparm_mj.closedloop.report``) are at most these bounds; :func:`judge` adds that verdict and
its reason to the metrics, and the joint-space check ``max |e_i| <= Phi_i / Lambda_i`` after reaching.

Plant-side effects (friction, payload, push) reach the plant through the loop's ``plant_hook``
(:class:`~cooparm_mj.experiments.mismatch.PlantHook`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from controllers.errors import CooparmError, DesignError
from controllers.laws import Gains, gain_design_of
from controllers.laws.design import ScalingBox
from controllers.model.closed_chain import ClosedChainModel, grasp_jacobian
from controllers.trajectory import beam_to_joint
from cooparm_mj.closedloop.loop import design_gains
from cooparm_mj.closedloop.scenario import Scenario, with_overrides
from cooparm_mj.experiments.mismatch import MismatchCase, apply, apply_task, plant_hook

YARDSTICK = "smc-torque"  # whose bound a law without a guarantee of its own is judged against

__all__ = [
    "YARDSTICK",
    "design_case",
    "designed_gains",
    "inside_box",
    "judge",
    "run_case",
    "tracking_bounds",
]


def designed_gains(scenario: Scenario, controller: str | None = None) -> dict:
    """The scenario's ``[gains]`` with the switching gain designed once on the nominal model.

    As plain numbers (``gamma = "design"``, ``layer_bandwidth``: see
    ``cooparm_mj.closedloop.scenario``), so that every mismatch case runs the same controller.

    Args:
        scenario: Whose gains and trajectory to design for.
        controller: The law to design for; default the scenario's.

    Returns:
        The ``[gains]`` table with numbers only.

    Raises:
        ConfigError: The design has no gain for this law at some pose of the trajectory.
    """
    return design_case(scenario, controller)["gains"]


def design_case(scenario: Scenario, controller: str | None = None) -> dict[str, Any]:
    """The law's design on the nominal model (:func:`cooparm_mj.closedloop.loop.design_gains`) as plain
    numbers: ``gains`` (a ``[gains]`` table), ``bound_joint_rad`` (6,) the law's guaranteed joint
    bound, ``design`` the design's numbers. Raises ``ConfigError`` when no gain exists."""
    d = design_gains(scenario, ClosedChainModel(scenario.params), controller)
    gains = {k: [float(x) for x in v] for k, v in dataclasses.asdict(d.gains).items()}
    beta = d.info.get("beta")
    return {
        "gains": gains,
        "bound_joint_rad": [float(x) for x in d.joint_bound],
        "bound_transient_s": 5.0 / beta if beta else 0.0,
        "design": d.info,
    }


def tracking_bounds(scenario: Scenario, joint_bound: Any | None = None, transient_s: float = 0.0) -> dict[str, Any]:
    """The joint bound of the scenario's gains and the beam-pose bounds it implies (module docstring).

    Args:
        scenario: Whose gains give ``Phi / Lambda``.
        joint_bound: (6,) rad, the law's own bound instead (the torque-space law's).
        transient_s: How long after reaching the joint check waits, s (the torque-space law's level set
            is approached exponentially at its rate beta: five time constants, ``5 / beta``).

    Returns:
        The joint bound (6,) rad and the position and angle bounds at the beam.
    """
    e_bound = Gains(**scenario.gains).error_bound() if joint_bound is None else np.asarray(joint_bound, dtype=float)
    arm1 = ClosedChainModel(scenario.params).arms[0]
    reference = scenario.trajectory()
    length = scenario.params.beam.length
    worst = np.zeros(3)
    for t in np.linspace(0.0, scenario.duration, max(2, int(scenario.duration / 0.05) + 1)):
        s = reference(float(t))
        phi1 = beam_to_joint(s, scenario.params, t=float(t)).phi[:3]
        W = np.linalg.solve(grasp_jacobian(1, s.q, length), arm1.jacobian(phi1))
        worst = np.maximum(worst, np.abs(W) @ e_bound[:3])
    return {
        "bound_joint_rad": [float(x) for x in e_bound],
        "bound_position_m": float(np.hypot(worst[0], worst[1])),
        "bound_theta_rad": float(worst[2]),
        "bound_transient_s": float(transient_s),
    }


def judge(metrics: dict[str, Any], bounds: dict[str, Any], *, timeseries: Path | None = None) -> dict[str, Any]:
    """A run's metrics judged against its bounds.

    Args:
        metrics: The run's metrics.
        bounds: :func:`tracking_bounds`'s result.
        timeseries: The run's ``timeseries.npz``, for the joint check after reaching.

    Returns:
        ``metrics`` plus the bounds, ``meets_bound`` (bool) and ``bound_reason`` (why not, or "").
    """
    out = {**metrics, **bounds}
    status = metrics.get("status")
    why = []
    if status not in ("ok", "torque_saturated"):
        why.append(f"status {status}: {metrics.get('reason', '')}")
    for key, bkey in (
        ("rms_position_error_m", "bound_position_m"),
        ("rms_theta_error_rad", "bound_theta_rad"),
    ):
        v = metrics.get(key)
        if v is None or not v <= bounds[bkey]:
            why.append(f"{key} {v if v is None else f'{v:.3g}'} > {bkey} {bounds[bkey]:.3g}")
    out["meets_bound"] = not why
    out["bound_reason"] = "; ".join(why)
    ts = np.load(timeseries) if timeseries is not None and Path(timeseries).exists() else None
    k0 = None
    if ts is not None and metrics.get("reached"):
        k0 = int(np.searchsorted(ts["t"], metrics["reaching_time_s"] + bounds.get("bound_transient_s", 0.0) - 1e-9))
    if k0 is not None and k0 < len(ts["t"]):
        e_max = np.max(np.abs(ts["e"][k0:]), axis=0)
        out["max_joint_error_after_reaching_rad"] = [float(x) for x in e_max]
        out["joint_bound_held"] = bool(np.all(e_max <= np.asarray(bounds["bound_joint_rad"]) * (1 + 1e-9)))
    else:  # never reached, or the run ended inside the transient: nothing after it to check
        out["joint_bound_held"] = False
    return out


def run_case(
    scenario: Scenario,
    case: MismatchCase,
    out_dir: Path,
    *,
    controller: str,
    seed: int = 0,
    duration: float | None = None,
    design: bool = False,
) -> dict[str, Any]:
    """Run ``scenario`` under ``case`` (logging and figures off) and judge it.

    A law with no guarantee of its own (``gain_design = None``: ``ct``, ``pd``) is judged against the
    torque-space law's bound for the same task (``YARDSTICK``), the sliding-mode bound that exists for
    every task, whenever the gains are designed (``design``, or the scenario's ``gamma = "design"``);
    with a ``[gains]`` table of plain numbers, against those gains' ``Phi / Lambda``. ``bound_from``
    names the law whose bound it is.

    Args:
        scenario: The scenario the case changes.
        case: The mismatch case.
        out_dir: The run's folder.
        controller: A controller spec.
        seed: Seed of the observer's noise.
        duration: Simulated time, s; default the scenario's.
        design: Design the law's gains for this case's task (:func:`apply_task`) on the nominal model
            first (:func:`design_case`). Where no gain exists the run is not made: the result has
            ``status = "no_gain"``, ``meets_bound`` False and the design's one-line reason
            (``"unreachable"`` when the task leaves the workspace).

    Returns:
        The metrics of :func:`cooparm_mj.closedloop.run.run_scenario` plus the case's name, ``expect``
        and the verdict of :func:`judge`.
    """
    from cooparm_mj.closedloop.run import run_scenario

    if duration is not None:
        scenario = with_overrides(scenario, duration=duration)
    joint_bound, transient, bound_from, design_info = None, 0.0, controller, None
    if design:
        task = apply_task(scenario, case)
        try:
            task.check_reachable()
            designed = design_case(task, controller)
            if gain_design_of(controller) is None:
                yard = design_case(task, YARDSTICK)
                designed.update(bound_joint_rad=yard["bound_joint_rad"], bound_transient_s=yard["bound_transient_s"])
                bound_from = YARDSTICK
        except CooparmError as exc:  # no gain (DesignError), or the task is out of reach
            return {
                "status": "no_gain" if isinstance(exc, DesignError) else "unreachable",
                "reason": str(exc),
                "meets_bound": False,
                "bound_reason": str(exc),
                "joint_bound_held": False,
                "controller": controller,
                "case": case.name,
                "expect": case.expect,
            }
        scenario = with_overrides(scenario, gains=designed["gains"])
        joint_bound, transient = designed["bound_joint_rad"], designed["bound_transient_s"]
        design_info = designed["design"]
    elif gain_design_of(controller) is not None:  # the law's own bound with the gains it runs with
        designed = design_case(apply_task(scenario, case), controller)
        joint_bound, transient = designed["bound_joint_rad"], designed["bound_transient_s"]
    elif not _plain_gains(scenario.gains):  # no bound of its own, and the scenario's gains are designed:
        yard = design_case(apply_task(scenario, case), YARDSTICK)  # the yardstick's, as with design
        joint_bound, transient, bound_from = yard["bound_joint_rad"], yard["bound_transient_s"], YARDSTICK
    mismatched = apply(scenario, case)
    hook = plant_hook(case)
    metrics = run_scenario(
        mismatched,
        out_dir,
        plant_hook=hook,
        controller=controller,
        seed=seed,
        log=False,
        figures=False,
        progress=False,
    )
    out = judge(
        metrics,
        tracking_bounds(apply_task(scenario, case), joint_bound, transient),
        timeseries=Path(out_dir) / "timeseries.npz",
    )
    out.update(case=case.name, expect=case.expect, bound_from=bound_from)
    if design_info is not None:
        out["design"] = design_info
    return out


def _plain_gains(gains: dict) -> bool:
    """Whether a ``[gains]`` table is :class:`Gains` in numbers (no ``gamma = "design"``, no layer
    bandwidths left to resolve), so that its ``Phi / Lambda`` is a bound as it stands."""
    fields = {f.name for f in dataclasses.fields(Gains)}
    return set(gains) <= fields and not any(isinstance(v, str) for v in gains.values())


def inside_box(case: MismatchCase, box: ScalingBox | None = None) -> bool:
    """Whether ``case`` lies in the design box: only the box's factors and the unmodelled payload are
    set, each within its range. (The box samples true plants ``s * nominal`` against the nominal
    model; a case sets the model to ``f * nominal`` against the nominal plant: the same relative
    error to first order in ``f - 1``.)"""
    box = ScalingBox() if box is None else box
    ranges = {**box.ranges(), "payload": box.payload_mass}
    ranges.pop("payload_mass")
    for name, value in case.values.items():
        if name == "n_knot_intervals" or name == "degree":
            continue  # the basis is the model's own resolution, not an uncertain parameter
        if name not in ranges or not ranges[name][0] <= value <= ranges[name][1]:
            return False
    return True
