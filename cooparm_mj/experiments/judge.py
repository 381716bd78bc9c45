"""Running a scenario under a mismatch case and judging it against the sliding-mode bound.

Gains. :func:`designed_gains` resolves the scenario's own ``[gains]`` once on the nominal model: the
switching gain designed for the uncertainty box :class:`controllers.laws.design.ScalingBox` (default: +-30 %
link masses, inertias, EI, rho A; an unmodelled payload of 0 to 0.5 kg) with
:func:`controllers.laws.design.design_gamma` along the scenario's reference, ``Gamma = 1.5 C~^-1 d+``, and the
boundary layer ``Phi = Gamma / layer_bandwidth`` (the scenarios use 300 1/s and ``Lambda = 80 1/s``).

Bound (Slotine & Li, section 7.2, and ``controllers.laws.smc.Gains.error_bound``): once every sliding
variable stays in its layer, ``|r_i| <= Phi_i``, the joint error obeys ``|e_i| <= Phi_i / Lambda_i``.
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

from controllers.laws import Gains
from controllers.laws.design import ScalingBox
from controllers.model.closed_chain import ClosedChainModel, grasp_jacobian
from controllers.trajectory import beam_to_joint
from cooparm_mj.closedloop.loop import resolve_gains
from cooparm_mj.closedloop.scenario import Scenario, with_overrides
from cooparm_mj.experiments.mismatch import MismatchCase, apply, plant_hook

__all__ = [
    "designed_gains",
    "inside_box",
    "judge",
    "run_case",
    "tracking_bounds",
]


def designed_gains(scenario: Scenario) -> dict:
    """The scenario's ``[gains]`` with the switching gain designed once on the nominal model
    (``gamma = "design"``, ``layer_bandwidth``: see ``cooparm_mj.closedloop.scenario``), as plain numbers, so
    that every mismatch case runs the same controller."""
    gains = resolve_gains(scenario, ClosedChainModel(scenario.params))
    return {k: [float(x) for x in v] for k, v in dataclasses.asdict(gains).items()}


def tracking_bounds(scenario: Scenario) -> dict[str, Any]:
    """Joint bound ``Phi / Lambda`` (6,) rad and the beam-pose bounds it implies (module docstring)."""
    gains = Gains(**scenario.gains)
    e_bound = gains.error_bound()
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
    }


def judge(metrics: dict[str, Any], bounds: dict[str, Any], *, timeseries: Path | None = None) -> dict[str, Any]:
    """``metrics`` plus the bounds, ``meets_bound`` (bool) and ``bound_reason`` (why not, or "")."""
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
    if timeseries is not None and Path(timeseries).exists() and metrics.get("reached"):
        ts = np.load(timeseries)
        k0 = int(np.searchsorted(ts["t"], metrics["reaching_time_s"] - 1e-9))
        e_max = np.max(np.abs(ts["e"][k0:]), axis=0)
        out["max_joint_error_after_reaching_rad"] = [float(x) for x in e_max]
        out["joint_bound_held"] = bool(np.all(e_max <= np.asarray(bounds["bound_joint_rad"]) * (1 + 1e-9)))
    else:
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
) -> dict[str, Any]:
    """Run ``scenario`` under ``case`` (logging and figures off) and judge it: the metrics of
    :func:`cooparm_mj.closedloop.run.run_scenario` plus the case's name, ``expect`` and the verdict of :func:`judge`."""
    from cooparm_mj.closedloop.run import run_scenario

    if duration is not None:
        scenario = with_overrides(scenario, duration=duration)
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
    out = judge(metrics, tracking_bounds(scenario), timeseries=Path(out_dir) / "timeseries.npz")
    out.update(case=case.name, expect=case.expect)
    return out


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
