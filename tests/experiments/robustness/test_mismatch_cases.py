"""Robustness of the controllers to model mismatch: every named case of
``cooparm_mj/experiments/mismatch_cases.toml`` x controller, on 1 s of the point-to-point scenario (the move's
fastest part) in the MuJoCo plant, logging off.

What theory promises (``cooparm_mj/experiments/judge.py``): with Gamma designed for the uncertainty box
(``controllers.laws.design.design_gamma`` over ``ScalingBox()``), the boundary-layer law reaches its layer
and stays, so after reaching ``|e_i| <= Phi_i / Lambda_i`` in every joint, and the beam pose stays
within the bounds that implies through arm 1's grasp map. Cases outside the box but with bounded
disturbances (friction, noise and delay, a push) must still meet the pose bound; a case far outside
(``expect = "exceed"``) must miss it and *say so* (status and ``meets_bound``/``bound_reason`` in the
metrics). Computed torque has no robustness margin: only the honesty of its verdict is tested, and that
the sliding-mode law tracks better on the same case.

A representative subset is fast; the rest carries ``slow`` (CI runs both). All carry ``robustness``.
"""

from __future__ import annotations

import functools
import tempfile

import pytest

from cooparm_mj.closedloop.scenario import load_scenario, with_overrides
from cooparm_mj.experiments.judge import designed_gains, inside_box, run_case
from cooparm_mj.experiments.mismatch import load_cases

pytestmark = pytest.mark.robustness

DURATION = 1.0  # s of the 1.5 s point-to-point move
CASES = load_cases()
FAST = {
    ("nominal", "smc-sat"),
    ("combined-box-corner", "smc-sat"),
    ("beyond-box", "smc-sat"),
    ("nominal", "ct"),
}
CONTROLLERS = ("smc-sat", "ct")


@functools.cache
def scenario():
    base = with_overrides(load_scenario("point-to-point"), duration=DURATION)
    return with_overrides(base, gains=designed_gains(base))


@functools.cache
def result(case: str, controller: str) -> dict:
    with tempfile.TemporaryDirectory() as out:
        return run_case(scenario(), CASES[case], out, controller=controller, seed=0)


def _params():
    for case in CASES:
        for ctrl in CONTROLLERS:
            marks = [] if (case, ctrl) in FAST else [pytest.mark.slow]
            yield pytest.param(case, ctrl, id=f"{case}-{ctrl}", marks=marks)


def _verdict_is_honest(m: dict) -> None:
    ok_status = m["status"] in ("ok", "torque_saturated")
    within = (
        m["rms_position_error_m"] is not None
        and m["rms_position_error_m"] <= m["bound_position_m"]
        and m["rms_theta_error_rad"] <= m["bound_theta_rad"]
    )
    assert m["meets_bound"] == (ok_status and within)
    assert bool(m["bound_reason"]) == (not m["meets_bound"])
    assert m["status"] != "error", m.get("reason")


@pytest.mark.parametrize("case,controller", list(_params()))
def test_case(case, controller):
    m = result(case, controller)
    _verdict_is_honest(m)
    spec = CASES[case]
    if controller != "smc-sat":
        return
    if spec.expect == "exceed":
        assert not m["meets_bound"], f"{case}: expected to exceed the bound, got {m}"
        return
    assert m["meets_bound"], m["bound_reason"]
    if inside_box(spec):
        assert m["reached"], "the boundary layer must be reached and kept inside the design box"
        assert m["joint_bound_held"], (m["max_joint_error_after_reaching_rad"], m["bound_joint_rad"])


@pytest.mark.slow
@pytest.mark.parametrize("case", [c for c in CASES if CASES[c].expect == "meet"])
def test_sliding_mode_beats_computed_torque(case):
    smc, ct = result(case, "smc-sat"), result(case, "ct")
    assert smc["rms_position_error_m"] < ct["rms_position_error_m"]
    assert smc["rms_theta_error_rad"] < ct["rms_theta_error_rad"]


def test_beyond_box_reports_why():
    m = result("beyond-box", "smc-sat")
    assert m["status"] == "diverged" or m["bound_reason"]
    assert "bound" in m["bound_reason"] or "status" in m["bound_reason"]
