"""Properties of the state estimator (controllers.estimation), without the MuJoCo plant: the gains'
covariances, unbiasedness on a simulated linear system, the modal truncation, the tracking of the
analytic closed-chain plant with a perfect model, determinism and the errors of bad input."""

from __future__ import annotations

import numpy as np
import pytest
from support import solve_full_constrained

from controllers.errors import ConfigError
from controllers.estimation import (
    EstimatorContext,
    FlexModes,
    KalmanEstimator,
    NoiseSpec,
    ProcessNoise,
    RawProjection,
    kalman_gains,
    make_estimator,
    resolve_estimator,
)
from controllers.laws import Gains, Measurement, make_controller
from controllers.model.bspline_beam import DeflectionProjector
from controllers.model.closed_chain import ClosedChainModel, ModelScaling, grasp_jacobian
from controllers.trajectory import Quintic, beam_to_joint
from cooparm_mj.plant.params import load_preset

DT = 1e-3
PARAMS = load_preset("paper")
# the noisy carry's sensors (cooparm_mj/configs/scenarios/noisy-carry.toml)
NOISE = NoiseSpec(joint_angle=1e-5, joint_rate=1e-3, force=0.3, torque=0.03, vertex_position=5e-6, vertex_velocity=5e-4)


def _context(model, noise=NOISE, delay=1, options=None):
    v = np.linspace(-0.5 * model.length, 0.5 * model.length, 17)[1:-1]  # 15 interior samples, as the plant's
    projection = DeflectionProjector(model.beam, v).pinv
    return EstimatorContext(model, DT, delay, noise, projection, dict(options or {}))


@pytest.fixture(scope="module")
def model():
    return ClosedChainModel(PARAMS)


@pytest.fixture(scope="module")
def kalman(model):
    return KalmanEstimator(_context(model))


def test_steady_covariance_below_the_raw_measurement_channel_by_channel(kalman):
    """The steady posterior variance of every measured quantity is below the sensor's own: joint
    angle and rate (per joint), each wrench component, and each flexible coordinate and its rate
    (``H P H^T`` against the projected vertex noise ``sigma^2 P P^T``)."""
    Pj = kalman.joint_gains.posterior
    assert Pj[0, 0] < kalman.R_joint[0, 0] and Pj[1, 1] < kalman.R_joint[1, 1]
    assert kalman.force_gains.posterior[0, 0] < NOISE.force**2
    assert kalman.torque_gains.posterior[0, 0] < NOISE.torque**2
    H = kalman._Hf
    flex = np.diag(H @ kalman.flex_gains.posterior @ H.T)
    assert np.all(flex < np.diag(kalman.R_flex))


def test_startup_gains_converge_to_the_steady_gain(kalman):
    g = kalman.joint_gains
    assert 0 < len(g.startup) < 5000
    assert np.linalg.norm(g.startup[-1] - g.steady) < 0.01 * np.linalg.norm(g.steady)
    assert g.at(10**6) is g.steady


def test_kalman_gains_unbiased_with_the_predicted_covariance_on_a_simulated_linear_system():
    """A constant-acceleration joint model driven by its own process noise and measured with noise:
    over 4000 ticks x 50 runs the steady filter's error has zero mean (within 4 standard errors) and
    the variance the Riccati equation predicts (within 15 %)."""
    rng = np.random.default_rng(7)
    F = np.array([[1.0, DT, 0.5 * DT * DT], [0.0, 1.0, DT], [0.0, 0.0, 1.0]])
    Q = np.diag([1e-12, 1e-8, 4.0 * DT])
    H = np.eye(3)[:2]
    R = np.diag([1e-10, 1e-6])
    g = kalman_gains(F, H, Q, R, np.diag([1e-10, 1e-6, 1.0]))
    L = np.linalg.cholesky(Q)
    runs, ticks = 50, 4000
    x = np.zeros((runs, 3))
    xh = np.zeros((runs, 3))
    errs = []
    for k in range(ticks):
        x = x @ F.T + rng.standard_normal((runs, 3)) @ L.T
        z = x[:, :2] + rng.standard_normal((runs, 2)) * np.sqrt(np.diag(R))
        xh = xh @ F.T
        xh = xh + (z - xh[:, :2]) @ g.steady.T
        if k >= 500:
            errs.append(x - xh)
    e = np.concatenate(errs)
    se = e.std(axis=0) / np.sqrt(runs * 50)  # a few hundred independent samples per run, conservatively
    assert np.all(np.abs(e.mean(axis=0)) < 4 * se + 1e-15)
    var = e.var(axis=0)
    assert np.allclose(var, np.diag(g.posterior), rtol=0.15)


def test_modes_and_quasi_static_rest_give_the_static_deflection(model):
    """Modal truncation with the quasi-static rest is exact in statics: the kept modes at their
    static amplitude ``l . u / omega^2`` plus ``q_qs`` reproduce ``K_q q_f = -g b``."""
    modes = FlexModes(model.beam, cutoff_hz=250.0, damping=0.05)
    assert 0 < modes.count < model.n_flex
    assert np.all(modes.frequencies[: modes.count] <= 250.0)
    u = np.array([model.beam.gravity, 0.0])  # theta = 0: a_n = g
    q = modes.shapes @ (modes.load @ u / modes.omega**2) + modes.quasi_static @ u
    assert np.allclose(q, model.beam.static_deflection(0.0), rtol=1e-9, atol=1e-15)


def _analytic_plant_run(model, ticks=150):
    """The analytic closed-chain plant (paper eqs. 1-3 with both grasps, ``support.solve_full_constrained``)
    under computed torque toward a quintic move, semi-implicit Euler at 0.1 ms on the beam's
    coordinates (the arms follow by inverse kinematics). Per tick: the true state as a
    ``Measurement`` and the torque applied over the tick."""
    ctrl = make_controller("ct", model, gains=Gains(lam=20.0, gamma=0.0, kp=400.0, kd=40.0), f2_source="min-norm")
    traj = Quintic((0.0, 2.0, 0.0), (0.05, 2.02, 0.05), 0.5)
    beam, sub = model.beam, 10
    x = np.concatenate([traj(0.0).q, beam.static_deflection(0.0)])
    dx = np.zeros_like(x)
    tau = np.zeros(6)
    truth, taus = [], []
    for k in range(ticks):
        for j in range(sub + 1):
            phi, dphi = model.joint_state(x[:3], dx[:3])
            _, f1, f2 = solve_full_constrained(model, x[:3], dx[:3], x[3:], dx[3:], phi, dphi, tau)
            if j == 0:  # the sensors at the tick read the wrench under the torque held before it
                meas = Measurement(k * DT, phi, dphi, x[3:].copy(), dx[3:].copy(), f2, f1)
                tau = ctrl.compute(k * DT, meas, beam_to_joint(traj(k * DT), PARAMS, t=k * DT)).tau
                truth.append(meas)
                taus.append(tau)
                continue
            Q = np.zeros_like(x)
            Q[:3] = grasp_jacobian(1, x[:3], model.length).T @ f1 + grasp_jacobian(2, x[:3], model.length).T @ f2
            rhs = Q - beam.quadratic_velocity(x, dx) - beam.gravity_force(x) - beam.elastic_force(x)
            dx = dx + (DT / sub) * np.linalg.solve(beam.mass_matrix(x), rhs)
            x = x + (DT / sub) * dx
    return truth, taus


@pytest.mark.slow
def test_perfect_model_no_noise_tracks_the_true_state_through_the_delay():
    """Noiseless sensors one tick late and the plant's own model: the estimate at each tick is the
    true state of that tick to within a tenth of the raw (one tick old) measurement's error, joint
    angles and rates alike."""
    model = ClosedChainModel(PARAMS, ModelScaling(n_knot_intervals=4))
    truth, taus = _analytic_plant_run(model)
    est = make_estimator("kalman", _context(model, noise=NoiseSpec(), delay=1))
    e_est, e_raw = [], []
    tau = None
    for k, true in enumerate(truth):
        meas = truth[max(0, k - 1)]
        out = est.update(meas, tau)
        tau = taus[k]
        if k >= 5:
            e_est.append(np.concatenate([out.phi - true.phi, out.dphi - true.dphi]))
            e_raw.append(np.concatenate([meas.phi - true.phi, meas.dphi - true.dphi]))
    e_est, e_raw = np.abs(np.array(e_est)), np.abs(np.array(e_raw))
    assert e_raw[:, :6].max() > 1e-6 and e_raw[:, 6:].max() > 1e-4, "the move must make the delay visible"
    assert e_est[:, :6].max() < 0.1 * e_raw[:, :6].max()
    assert e_est[:, 6:].max() < 0.1 * e_raw[:, 6:].max()


def test_same_inputs_same_estimates(model):
    rng = np.random.default_rng(3)
    n = model.n_flex
    phi0, _ = model.joint_state(np.array([0.0, 2.0, 0.0]), np.zeros(3))
    seq = [
        Measurement(k * DT, phi0 + 1e-5 * rng.standard_normal(6), 1e-3 * rng.standard_normal(6),
                    1e-6 * rng.standard_normal(n), 1e-4 * rng.standard_normal(n), rng.standard_normal(3),
                    rng.standard_normal(3))
        for k in range(30)
    ]  # fmt: skip
    taus = [rng.standard_normal(6) for _ in seq]
    outs = []
    for _ in range(2):
        est = make_estimator("kalman", _context(model))
        tau, run = None, []
        for meas, t in zip(seq, taus, strict=True):
            run.append(est.update(meas, tau))
            tau = t
        outs.append(run)
    for a, b in zip(*outs, strict=True):
        for x, y in zip(a, b, strict=True):
            assert np.array_equal(x, y)


def test_raw_projection_returns_the_measurement(model):
    est = make_estimator("none", _context(model))
    meas = Measurement(0.0, np.zeros(6), np.zeros(6), np.zeros(model.n_flex), np.zeros(model.n_flex), np.zeros(3))
    assert isinstance(est, RawProjection) and est.update(meas, None) is meas


def test_bad_input_one_line_errors(model):
    with pytest.raises(ConfigError, match=r"^NoiseSpec\.force = -0\.3: expected a non-negative value in N"):
        NoiseSpec(force=-0.3)
    with pytest.raises(ConfigError, match=r"^estimator\.kind = 'kalmann': expected one of \['kalman', 'none'\]"):
        resolve_estimator("kalmann")
    with pytest.raises(ConfigError, match=r"^estimator\.accel = -1\.0: expected a non-negative value in rad/s\^2"):
        KalmanEstimator(_context(model, options={"accel": -1.0}))
    with pytest.raises(ConfigError, match=r"unknown key 'estimator\.acel'"):
        KalmanEstimator(_context(model, options={"acel": 1.0}))
    with pytest.raises(ConfigError, match=r"^estimator\.accel: the estimator 'none' takes no options"):
        RawProjection(_context(model, options={"accel": 1.0}))
    with pytest.raises(ConfigError, match=r"ProcessNoise\.flex_cutoff = 0\.7: expected a value in \[0\.0, 0\.5\]"):
        ProcessNoise(flex_cutoff=0.7)
    for message in (str(e) for e in _errors(model)):
        assert "\n" not in message


def _errors(model):
    out = []
    for call in (
        lambda: NoiseSpec(torque=-1.0),
        lambda: resolve_estimator(""),
        lambda: ProcessNoise(accel=float("nan")),
    ):
        try:
            call()
        except ConfigError as exc:
            out.append(exc)
    assert len(out) == 3
    return out
