"""The internal force in closed loop on the MuJoCo plant: every controller that goes through the
contract's wrench helper holds the squeeze at its setpoint; the paper's sensed-wrench law does not.

Runs are the paper scenario's first second (the reaching phase and the start of the carry)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cooparm_mj.closedloop.loop import run_closed_loop
from cooparm_mj.closedloop.report import compute_metrics
from cooparm_mj.closedloop.scenario import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SQUEEZE_BOUND_N = 5.0  # the bound the project holds every law to (RMS after reaching)


def _run(controller: str, **changes):
    scenario = load_scenario("paper").replace(duration=1.0, **changes)
    result = run_closed_loop(scenario, controller=controller)
    metrics = compute_metrics(result, scenario="paper", seed=0, phi_layer=result.gains.vector("layer_width"))
    return result, metrics


@pytest.fixture(scope="module")
def ct():
    return _run("ct")


def test_a_users_computed_torque_through_the_helper_is_the_built_in_one(ct):
    """Computed torque written from the contract with loads.torque() runs as the built-in ct: same
    torques to round-off, status ok, squeeze far inside the bound."""
    result, metrics = ct
    mine, mine_metrics = _run(f"{EXAMPLES / 'my_computed_torque.py'}:make")
    assert result.status == mine.status == "ok"
    assert np.allclose(mine.signals["tau"], result.signals["tau"], rtol=1e-9, atol=1e-9)
    assert metrics["internal_force_rms_N"] < SQUEEZE_BOUND_N
    assert mine_metrics["internal_force_rms_N"] == pytest.approx(metrics["internal_force_rms_N"], rel=1e-6)


def test_the_example_controller_runs_without_saturating_and_holds_the_squeeze(ct):
    """examples/my_controller.py (decentralised PD with the model's feedforward through the helper):
    at most 0.5 % of its ticks saturated, position RMS within twice ct's, squeeze inside the bound."""
    _, ct_metrics = ct
    result, metrics = _run(f"{EXAMPLES / 'my_controller.py'}:make")
    assert result.status in ("ok", "torque_saturated")
    assert metrics["saturated_fraction"] <= 0.005
    assert metrics["rms_position_error_m"] <= 2.0 * ct_metrics["rms_position_error_m"]
    assert metrics["internal_force_rms_N"] < SQUEEZE_BOUND_N


def test_the_sensed_wrench_lets_the_squeeze_build_up(ct):
    """smc-paper (the paper's law with the sensed f2, no load distribution) squeezes the beam far
    more than the same law through the helper (smc-sat): the failure the helper exists for."""
    _, paper = _run("smc-paper")
    _, helped = _run("smc-sat")
    assert helped["internal_force_rms_N"] < SQUEEZE_BOUND_N
    assert paper["internal_force_rms_N"] > 10.0 * helped["internal_force_rms_N"]


def test_a_preload_is_reached_in_the_stiff_directions():
    """A tension and a shear setpoint are held to 15 % after 0.5 s: the force directions, in which
    the rod answers a command (the bending moment is not: see docs/internal_force.md)."""
    setpoint = (5.0, 2.0, 0.0)
    result, metrics = _run("ct", internal_force={"setpoint": list(setpoint)})
    f_int = result.signals["f_int"][result.signals["t"] >= 0.5]
    assert result.status == "ok"
    assert np.allclose(f_int[:, :2].mean(axis=0), setpoint[:2], rtol=0.15)
    assert metrics["internal_force_setpoint"] == list(setpoint)
