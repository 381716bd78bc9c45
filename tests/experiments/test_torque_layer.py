"""The torque-space law's boundary layer in closed loop (controllers.laws.design.TorqueDesign.layer_width,
docs/sliding_mode.md section 2): with its loop no faster than the scenario's torque_layer_bandwidth, the
designed bound is met at the design box's corner and under the benchmark's two-tick measurement
delay, and that delay costs no limit cycle."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.laws.design import design_torque_gain
from controllers.model.closed_chain import ClosedChainModel
from cooparm_mj.closedloop.scenario import load_scenario
from cooparm_mj.experiments.evaluate import load_benchmark
from cooparm_mj.experiments.judge import design_case, run_case
from cooparm_mj.experiments.mismatch import MismatchCase

DURATION = 1.0  # s of the paper's carry; reaching takes about 0.1 s


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """smc-torque with designed gains on the benchmark's centre pose: nominal, the design box's
    corner case of the benchmark, and the nominal model with only its two-tick delay."""
    scenario = load_scenario("paper")
    corner = dict(load_benchmark().cases["box-corner"].values)
    cases = {"nominal": {}, "box-corner": corner, "delay": {"delay_ticks": 2}}
    out = {}
    for name, values in cases.items():
        case = MismatchCase(name, values)
        out[name] = run_case(
            scenario, case, tmp_path_factory.mktemp(name), controller="smc-torque", duration=DURATION, design=True
        )
    return out


def test_design_layer_is_the_derived_one():
    """What a run designs from the paper scenario's torque_layer_bandwidth b = 420 1/s (its own, apart
    from smc-sat's layer_bandwidth 300 1/s) and kd = 160 1/s: the layer's torque gains K_i / Phi_i =
    (b - kd) nu m_i (nu < 1: M_hat is not diagonal)."""
    scenario = load_scenario("paper").replace(duration=DURATION)
    assert scenario.gains["torque_layer_bandwidth"] == 420.0 and scenario.gains["kd"] == 160.0
    assert scenario.gains["layer_bandwidth"] == 300.0
    d = design_case(scenario, "smc-torque")
    td = design_torque_gain(
        ClosedChainModel(scenario.params), scenario.trajectory(), np.arange(0.0, DURATION, 0.25), lam=80.0
    )
    nu = d["design"]["layer_ratio"]
    assert 0 < nu < 1 and nu == pytest.approx(td.layer_ratio, rel=1e-12)
    g = np.array(d["gains"]["gamma"]) / np.array(d["gains"]["layer_width"])
    assert np.allclose(g, (420.0 - 160.0) * nu * td.inertia_scale, rtol=1e-9)
    sat = design_case(scenario, "smc-sat")["gains"]  # the paper's law keeps Phi = Gamma / 300 1/s
    assert np.allclose(np.array(sat["gamma"]) / np.array(sat["layer_width"]), 300.0, rtol=1e-12)


@pytest.mark.parametrize("name", ["nominal", "box-corner", "delay"])
def test_designed_bound_is_met_in_closed_loop(runs, name):
    """Inside the design box (and with the delay, outside the design's exact sensing) the run meets
    its guaranteed pose bound, and its joint errors stay within r_bar / Lambda once the level set
    is reached (5 / beta after reaching)."""
    m = runs[name]
    assert m["status"] in ("ok", "torque_saturated"), m["reason"]
    assert m["meets_bound"], m["bound_reason"]
    assert m["joint_bound_held"], m.get("max_joint_error_after_reaching_rad")


def test_two_tick_delay_costs_no_limit_cycle(runs):
    """With the loop's fastest pole at b = 420 1/s, 2.5 ms of delay (two ticks and half a tick of
    hold) take 1.05 rad of the pi/2 phase margin: the delayed loop reacts to the same initial error
    with at most a damped overshoot. The earlier layer (fastest pole 800 1/s, 2.0 rad) went into
    a limit cycle with a torque total variation about 100 times the undelayed run's; a stable loop
    stays within a small multiple (measured: 2.3; 1.6 with the pole at 300 1/s)."""
    nominal, delay = runs["nominal"]["chattering_Nm_per_s"], runs["delay"]["chattering_Nm_per_s"]
    assert delay < 3.0 * nominal
