"""The state estimator in the closed loop and in the dm_control tasks: on a short noisy carry the
estimator cuts the torque variation by far more than a tolerance could blur, the same seed gives
the same run, metrics name the estimator, and the default is the raw projection."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.estimation import KalmanEstimator, RawProjection
from cooparm_mj.closedloop.run import simulate
from cooparm_mj.closedloop.scenario import load_scenario


@pytest.fixture(scope="module")
def noisy():
    return load_scenario("noisy-carry").replace(duration=1.0, controller="smc-sat")


@pytest.fixture(scope="module")
def runs(noisy):
    return {kind: simulate(noisy.with_estimator(kind)) for kind in ("none", "kalman")}


def test_the_noisy_carry_asks_for_the_estimator_and_the_default_is_the_raw_projection(noisy):
    assert noisy.estimator_kind == "kalman"
    assert noisy.replace(estimator={}).estimator_kind == "none"
    assert load_scenario("paper").estimator_kind == "none"


@pytest.mark.slow
def test_estimator_cuts_torque_variation_and_keeps_tracking(runs):
    """1 s of the noisy carry with smc-sat (measured on the full 4 s: TV 1.37e5 raw, 8.5e3 with the
    estimator, 16x; position RMS 0.23 -> 0.09 mm). The test asks for 5x, a third of the measured
    factor, so that another seed or platform cannot fail it by chance, and for position RMS no worse
    than with the raw projection."""
    raw, est = runs["none"].metrics, runs["kalman"].metrics
    assert raw["status"] == est["status"] == "ok"
    assert est["chattering_Nm_per_s"] * 5 < raw["chattering_Nm_per_s"]
    assert est["rms_position_error_m"] <= raw["rms_position_error_m"]
    assert raw["estimator"] == "none" and est["estimator"] == "kalman"


@pytest.mark.slow
def test_same_seed_same_estimated_run(noisy):
    short = noisy.replace(duration=0.2)
    a, b = simulate(short, seed=3).result.signals, simulate(short, seed=3).result.signals
    for key in ("tau", "phi", "q_f", "dq_f", "f2"):
        assert np.array_equal(a[key], b[key]), key
    c = simulate(short, seed=4).result.signals
    assert not np.array_equal(a["tau"], c["tau"])


def test_dm_control_task_uses_the_same_estimator():
    from cooparm_mj.suite import load

    noise = {"joint_angle": 1e-5, "joint_rate": 1e-3}
    kwargs = {"random": 0, "noise": noise, "delay_ticks": 1, "time_limit": 0.2, "estimator": "kalman"}
    env = load("hold", preset="fast", task_kwargs=kwargs)
    env.reset()
    assert isinstance(env.task.estimator, KalmanEstimator)
    for _ in range(3):
        env.step(np.zeros(6))
    assert env.task.estimator.updates >= 2
    quiet = load("hold", preset="fast", task_kwargs={"random": 0, "noise": noise, "time_limit": 0.2})
    ts = quiet.reset()
    assert isinstance(quiet.task.estimator, RawProjection)
    assert np.array_equal(ts.observation["joint_angles"], quiet.task.measurement.phi)


def test_evaluate_hands_its_estimator_to_every_run():
    from cooparm_mj.experiments.evaluate import _tasks, load_benchmark, run_benchmark_task

    tasks = _tasks(load_benchmark(), "ct", "kalman")
    assert {t["estimator"] for t in tasks} == {"kalman"}
    row = run_benchmark_task({**tasks[0], "estimator": "no-such-estimator"})
    assert row["status"] == "failed" and "estimator.kind = 'no-such-estimator'" in row["reason"]
