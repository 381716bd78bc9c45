"""The internal force of two grasp wrenches (controllers.model.internal_force) and the load
distribution that regulates it for any controller (controllers.laws.loads), against the full
constrained system of the closed chain."""

from __future__ import annotations

import numpy as np
import pytest
from support import solve_full_constrained

from controllers.errors import ConfigError
from controllers.laws import Measurement
from controllers.laws.loads import InternalForceSpec, LoadDistribution
from controllers.model.closed_chain import ClosedChainModel, grasp_jacobian
from controllers.model.internal_force import internal_force, object_wrench, split_wrench, wrench_split
from cooparm_mj.plant.params import load_preset

PARAMS = load_preset("paper")
MODEL = ClosedChainModel(PARAMS)
L = MODEL.length


def _state(rng):
    q_r = np.asarray(PARAMS.arms.initial_beam_pose) + np.array([0.1, 0.1, 0.2]) * rng.uniform(-1, 1, 3)
    dq_r = np.array([0.3, 0.3, 0.6]) * rng.standard_normal(3)
    sag = MODEL.beam.static_deflection()
    q_f = sag * (1 + 0.3 * rng.standard_normal(MODEL.n_flex))
    dq_f = 10 * np.max(np.abs(sag)) * rng.standard_normal(MODEL.n_flex)
    phi, dphi = MODEL.joint_state(q_r, dq_r)
    return q_r, dq_r, q_f, dq_f, phi, dphi


def test_split_inverts_the_decomposition(rng):
    """(f1, f2) -> (w, f_int) -> (f1, f2) is the identity, for a batch of ticks at once."""
    f1, f2 = rng.standard_normal((50, 3)) * 20, rng.standard_normal((50, 3)) * 20
    theta = rng.uniform(-np.pi, np.pi, 50)
    w, f_int = wrench_split(f1, f2, theta, L)
    g1, g2 = split_wrench(w, f_int, theta, L)
    assert np.allclose(g1, f1, atol=1e-12) and np.allclose(g2, f2, atol=1e-12)
    assert np.allclose(object_wrench(f1, f2, theta, L), w) and np.allclose(internal_force(f1, f2, theta, L), f_int)


def test_object_wrench_is_the_grasp_map_and_internal_pairs_do_not_move_the_beam(rng):
    """w = R01^T f1 + R02^T f2 (paper eq. 7); a pair made from w = 0 has that internal force and
    no object wrench; f_int = 0 gives each grasp half the net force."""
    for _ in range(10):
        q_r = np.array([0.0, 2.0, rng.uniform(-1, 1)])
        f1, f2 = rng.standard_normal(3) * 10, rng.standard_normal(3) * 10
        grasp_map = grasp_jacobian(1, q_r, L).T @ f1 + grasp_jacobian(2, q_r, L).T @ f2
        assert np.allclose(object_wrench(f1, f2, q_r[2], L), grasp_map, atol=1e-12)
        f_int = rng.standard_normal(3) * 10
        g1, g2 = split_wrench(np.zeros(3), f_int, q_r[2], L)
        assert np.allclose(grasp_jacobian(1, q_r, L).T @ g1 + grasp_jacobian(2, q_r, L).T @ g2, 0, atol=1e-12)
        assert np.allclose(internal_force(g1, g2, q_r[2], L), f_int, atol=1e-12)
        h1, h2 = split_wrench(grasp_map, np.zeros(3), q_r[2], L)
        assert np.allclose(h1[:2], h2[:2]) and np.allclose(h1[:2] + h2[:2], grasp_map[:2])


def test_tension_is_positive_when_the_arms_pull_the_beam_apart():
    """Arm 1 at -l/2 pulls along -x, arm 2 at +l/2 along +x (horizontal beam): T > 0, S = M = 0."""
    T, S, M = internal_force([-7.0, 0.0, 0.0], [7.0, 0.0, 0.0], 0.0, L)
    assert (T, S, M) == (7.0, 0.0, 0.0)


def test_prediction_is_the_full_constrained_solve(rng):
    """The wrenches and accelerations the load distribution predicts for a torque equal those of a
    direct solve of the full constrained system (exact linear algebra: 1e-8 relative)."""
    loads = LoadDistribution(MODEL)
    for _ in range(8):
        q_r, dq_r, q_f, dq_f, phi, dphi = _state(rng)
        tau = rng.uniform(-1, 1, 6) * np.tile(PARAMS.arms.torque_limits, 2)
        phidd, f1, f2 = solve_full_constrained(MODEL, q_r, dq_r, q_f, dq_f, phi, dphi, tau)
        pred = loads.predict(Measurement(0.0, phi, dphi, q_f, dq_f, f2), tau)
        scale = max(np.linalg.norm(f1), np.linalg.norm(f2))
        assert np.linalg.norm(pred.f1 - f1) <= 1e-8 * scale and np.linalg.norm(pred.f2 - f2) <= 1e-8 * scale
        assert np.linalg.norm(pred.ddphi - phidd) <= 1e-8 * np.linalg.norm(phidd)


def _meas(rng, f1=None):
    q_r, dq_r, q_f, dq_f, phi, dphi = _state(rng)
    return Measurement(0.0, phi, dphi, q_f, dq_f, np.zeros(3), f1)


@pytest.mark.parametrize("setpoint", [(0.0, 0.0, 0.0), (5.0, -2.0, 0.3)])
def test_computed_torque_with_load_distribution_moves_as_asked_and_squeezes_the_setpoint(setpoint, rng):
    """torque(meas, a) for an acceleration the chain can make gives that acceleration on the model,
    the object wrench of the motion and the setpoint as its internal force (no f1: no feedback)."""
    loads = LoadDistribution(MODEL, InternalForceSpec(setpoint=setpoint))
    for _ in range(5):
        meas = _meas(rng)
        a = loads.predict(meas, rng.standard_normal(6) * 50).ddphi  # an acceleration of the chain
        pred = loads.predict(meas, loads.torque(meas, a))
        assert np.allclose(pred.ddphi, a, rtol=1e-9, atol=1e-8)
        assert np.allclose(pred.internal, setpoint, atol=1e-7)


def test_the_off_chain_part_of_an_acceleration_keeps_its_own_squeeze(rng):
    """For any acceleration the motion is the chain's part of it, whatever the setpoint, and the
    setpoint shifts the squeeze one to one: the part the chain cannot follow adds the same squeeze
    under every setpoint (the law's internal feedback is kept)."""
    a_sp, b_sp = (0.0, 0.0, 0.0), (3.0, 1.0, -0.2)
    loads_a = LoadDistribution(MODEL, InternalForceSpec(setpoint=a_sp))
    loads_b = LoadDistribution(MODEL, InternalForceSpec(setpoint=b_sp))
    for _ in range(5):
        meas = _meas(rng)
        accel = rng.standard_normal(6) * 20
        pa, pb = loads_a.predict(meas, loads_a.torque(meas, accel)), loads_b.predict(meas, loads_b.torque(meas, accel))
        assert np.allclose(pa.ddphi, pb.ddphi, rtol=1e-9, atol=1e-8)
        assert np.allclose(pa.object, pb.object, rtol=1e-9, atol=1e-7)
        assert np.allclose(pb.internal - pa.internal, np.subtract(b_sp, a_sp), atol=1e-7)


def test_regulate_shifts_the_squeeze_by_the_integral_and_keeps_the_motion(rng):
    """regulate(meas, tau) adds to any torque exactly the integral's internal force, nothing else."""
    loads = LoadDistribution(MODEL)
    loads.integral[:] = (4.0, -1.5, 0.25)
    for _ in range(5):
        meas = _meas(rng)
        tau = rng.uniform(-1, 1, 6) * np.tile(PARAMS.arms.torque_limits, 2)
        before, after = loads.predict(meas, tau), loads.predict(meas, loads.regulate(meas, tau))
        assert np.allclose(after.ddphi, before.ddphi, rtol=1e-9, atol=1e-9)
        assert np.allclose(after.object, before.object, rtol=1e-9, atol=1e-7)
        assert np.allclose(after.internal - before.internal, loads.integral, atol=1e-7)


def test_feedback_integrates_the_measured_error_once_per_tick(rng):
    """A measured squeeze above the setpoint lowers the command by ki dt (error) per new sample
    time, not per call; the integral stops at its limit; reset() clears it."""
    spec = InternalForceSpec(setpoint=(2.0, 0.0, 0.0), ki=50.0, leak=0.0, integral_limit=0.5)
    loads = LoadDistribution(MODEL, spec, control_dt=1e-3)
    q_r, dq_r, q_f, dq_f, phi, dphi = _state(rng)
    f1, f2 = split_wrench(np.zeros(3), [12.0, 0.0, 0.0], q_r[2], L)  # 10 N more tension than asked
    meas = Measurement(0.0, phi, dphi, q_f, dq_f, f2, f1)
    assert np.allclose(loads.measured(meas), [12.0, 0.0, 0.0], atol=1e-9)
    first = loads.command(meas)
    assert np.allclose(first, [2.0 - 50.0 * 1e-3 * 10.0, 0.0, 0.0], atol=1e-9)
    assert np.array_equal(loads.command(meas), first)  # same sample time: no second step
    for k in range(1, 100):
        loads.command(meas._replace(t=k * 1e-3))
    assert np.allclose(loads.command(meas._replace(t=1.0)), [1.5, 0.0, 0.0])  # clamped at -0.5
    loads.reset()
    assert np.allclose(loads.integral, 0.0)


def test_the_leak_bounds_the_integral_of_a_persistent_error(rng):
    """With an error that does not go away the leaky integral settles at ki e / leak, the discrete
    recursion's fixed point (not at its limit, as a pure integral would)."""
    loads = LoadDistribution(MODEL, InternalForceSpec(ki=30.0, leak=2.0, integral_limit=1e3), control_dt=1e-3)
    q_r, dq_r, q_f, dq_f, phi, dphi = _state(rng)
    f1, f2 = split_wrench(np.zeros(3), [1.0, -0.5, 0.1], q_r[2], L)
    meas = Measurement(0.0, phi, dphi, q_f, dq_f, f2, f1)
    for k in range(20000):  # 20 s, ten time constants of the leak
        loads.command(meas._replace(t=k * 1e-3))
    assert np.allclose(loads.integral, -30.0 / 2.0 * np.array([1.0, -0.5, 0.1]), rtol=1e-6)


@pytest.mark.parametrize(
    "table, message",
    [
        ({"setpoint": [1.0, 2.0]}, "internal_force.setpoint = [1.0, 2.0]: expected a list of 3 finite numbers"),
        ({"ki": -1.0}, "internal_force.ki = -1.0: expected"),
        ({"leak": float("nan")}, "internal_force.leak = nan: expected"),
        ({"feedback": "no"}, "internal_force.feedback = 'no': expected true or false"),
        ({"gain": 1.0}, "unknown key 'internal_force.gain'"),
    ],
)
def test_bad_specs_name_the_field(table, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]").replace(".", r"\.")):
        InternalForceSpec.from_table(table, where="scenario 'x'")
