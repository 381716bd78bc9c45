"""Closed-loop checks of controllers.laws.smc against theory, with the analytic model itself as the plant.

Plant: the full constrained system of paper eqs. (1)-(3) (both arm equations, the beam equations and
both clamped grasps, solved for the accelerations and the grasp wrenches by
``support.solve_full_constrained_all``), built from a *true* ModelScaling; the
controller's model is the nominal one. State ``(q_r, q_f, qd_r, qd_f)`` of the true model, the arms
follow by inverse kinematics, so the grasps hold exactly. Fixed-step RK4 at 0.5 ms (2 sub-steps per
1 kHz control tick, zero-order hold). The beam basis uses 4 knot spans (3 flexible coordinates); the
reduction is exact for any basis. The plant linearised at the start oscillates at 106, 295 and 587 Hz
(nominal; the true model: 38, 232, 352 Hz): omega h = 1.84 for the highest, inside RK4's stability
limit of 2.83 on the imaginary axis. The integrator damps that mode (|R(i omega h)| = 0.83 per step;
0.996 at 0.25 ms), which carries nothing the assertions see: every asserted margin, and the largest
|f_2|, is that of 8 sub-steps (0.125 ms) to within 2e-4 relative, as is that of 4.
The wrist sensor reads f_2 under the torque held during the previous tick.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pytest
from support import solve_full_constrained_all

from controllers.laws import Gains, Measurement, make_controller, sliding_condition_held
from controllers.laws.design import design_gamma
from controllers.model.closed_chain import ClosedChainModel, ModelScaling, min_norm_wrench
from controllers.trajectory import Quintic, beam_to_joint
from cooparm_mj.plant.params import load_preset

DT, SUBSTEPS, T_END, LAM = 1e-3, 2, 1.2, 20.0
PARAMS = load_preset("paper")
BASIS = ModelScaling(n_knot_intervals=4)
# a paper-preset carry: 0.2 m right, 0.1 m up and 0.2 rad in 1 s, then hold
TRAJ = Quintic((0.0, 2.0, 0.0), (0.2, 2.1, 0.2), 1.0)
# a true model inside the default design box (+-30 % masses, inertias, EI, rho A; payload <= 0.5 kg)
TRUTH = dict(link_mass=1.2, link_inertia=0.8, beam_EI=0.8, beam_rhoA=1.3, payload_mass=0.4)


class Log(NamedTuple):
    t: np.ndarray
    e: np.ndarray
    r: np.ndarray
    r_dot: np.ndarray
    saturated: np.ndarray
    f2: np.ndarray
    held: np.ndarray


def _plant(truth: ClosedChainModel, y: np.ndarray, tau: np.ndarray):
    """``yd`` of the constrained system, plus ``phi, phid, phidd`` and the wrench ``f_2``; the beam's
    accelerations are those of the one constrained solve (its beam rows are eq. (1) under the
    solved grasp wrenches)."""
    n = truth.n_flex
    q_r, q_f, dq_r, dq_f = y[:3], y[3 : 3 + n], y[3 + n : 6 + n], y[6 + n :]
    phi, dphi = truth.joint_state(q_r, dq_r)
    phidd, xdd, _, f2 = solve_full_constrained_all(truth, q_r, dq_r, q_f, dq_f, phi, dphi, tau)
    return np.concatenate([y[3 + n :], xdd]), phi, dphi, phidd, f2


def simulate(name, gains, truth, *, q0_offset=(0.0, 0.0, 0.0), f2_source="measured", **options) -> Log:
    nominal = ClosedChainModel(PARAMS, BASIS)
    ctrl = make_controller(name, nominal, gains=gains, f2_source=f2_source, **options)
    n, h = truth.n_flex, DT / SUBSTEPS
    q0 = TRAJ(0.0).q + np.asarray(q0_offset)
    y = np.concatenate([q0, truth.beam.static_deflection(float(q0[2])), np.zeros(3 + n)])
    phi, dphi = truth.joint_state(y[:3], y[3 + n : 6 + n])
    f2 = min_norm_wrench(truth, phi, dphi, y[3 : 3 + n], y[6 + n :], np.zeros(6))  # initial squeeze
    rows = []
    for k in range(int(round(T_END / DT))):
        t = k * DT
        meas = Measurement(t, phi, dphi, y[3 : 3 + n], y[6 + n :], f2)
        ref = beam_to_joint(TRAJ(t), PARAMS, t=t)
        out = ctrl.compute(t, meas, ref)
        k1, _, _, phidd, f2_now = _plant(truth, y, out.tau)  # k1 of the tick's first sub-step
        r_dot = ctrl.lam * (ref.dphi - dphi) + ref.ddphi - phidd  # rd = Lambda ed + edd at the tick
        held = sliding_condition_held(out.r, r_dot, gains.layer_width)
        rows.append((t, out.e, out.r, r_dot, out.saturated, f2_now, held))
        for i in range(SUBSTEPS):
            k1 = k1 if i == 0 else _plant(truth, y, out.tau)[0]
            k2 = _plant(truth, y + 0.5 * h * k1, out.tau)[0]
            k3 = _plant(truth, y + 0.5 * h * k2, out.tau)[0]
            k4 = _plant(truth, y + h * k3, out.tau)[0]
            y = y + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        _, phi, dphi, _, f2 = _plant(truth, y, out.tau)
    return Log(*(np.array(c) for c in zip(*rows, strict=True)))


@pytest.fixture(scope="module")
def design():
    return design_gamma(ClosedChainModel(PARAMS, BASIS), TRAJ, np.linspace(0.0, 1.0, 11), n_models=8, seed=1)


@pytest.fixture(scope="module")
def gains(design):
    # boundary layer sized to the control rate: Gamma_i / Phi_i = 1 / (4 DT) = 250 1/s inside the layer
    return Gains(lam=LAM, gamma=design.gamma, layer_width=design.gamma * 4 * DT, kp=LAM**2, kd=2 * LAM)


@pytest.fixture(scope="module")
def mismatch_runs(gains):
    truth = ClosedChainModel(PARAMS, ModelScaling(n_knot_intervals=4, **TRUTH))
    return {name: simulate(name, gains, truth, f2_source="min-norm") for name in ("smc-sat", "ct")}


@pytest.mark.slow
def test_nominal_reaching_then_sliding(gains):
    """(a) nominal model, initial error 2 mm, 2 mm, 5 mrad of the beam pose: r_i rd_i < 0 at every tick
    for every joint outside its boundary layer; the layer, once reached, is never left; (b) then
    |e_i| <= Phi_i / Lambda_i + |e_i(t_in)| exp(-Lambda (t - t_in)) (from e' = -Lambda e + r)."""
    log = simulate("smc-sat", gains, ClosedChainModel(PARAMS, BASIS), q0_offset=(0.002, 0.002, 0.005))
    phi_b = np.array(gains.layer_width)
    assert np.any(np.abs(log.r[0]) > phi_b), "the run must start outside the layer to test reaching"
    assert log.held.all(), f"sliding condition violated at ticks {np.flatnonzero(~log.held)[:10]}"
    inside = np.all(np.abs(log.r) <= phi_b, axis=1)
    k_in = int(np.argmax(inside))
    assert inside.any() and inside[k_in:].all()
    decay = np.exp(-LAM * (log.t[k_in:] - log.t[k_in]))[:, None]
    bound = gains.error_bound() + np.abs(log.e[k_in]) * decay
    assert np.all(np.abs(log.e[k_in:]) <= bound * (1 + 1e-9))
    assert not log.saturated.any()


@pytest.mark.slow
def test_mismatch_smc_within_designed_bound_and_better_than_ct(gains, mismatch_runs):
    """(c) true model inside the design box, started on the surface: smc-sat keeps |r_i| <= Phi_i,
    so |e_i| <= Phi_i / Lambda_i throughout, and tracks better than computed torque with the same
    bandwidth (K_p = Lambda^2, K_d = 2 Lambda) on the same model."""
    smc, ct = mismatch_runs["smc-sat"], mismatch_runs["ct"]
    assert smc.held.all()
    assert np.all(np.abs(smc.r) <= np.array(gains.layer_width))
    assert np.all(np.abs(smc.e) <= gains.error_bound())
    assert np.max(np.abs(smc.e)) < 0.5 * np.max(np.abs(ct.e))
    assert not smc.saturated.any() and not ct.saturated.any()


@pytest.mark.slow
def test_measured_wrench_lets_internal_force_drift(gains, mismatch_runs):
    """The paper's law with the sensed f_2 feeds the internal wrench back with unit gain: under model
    mismatch the part of the torque error that moves nothing (the beam squeeze) accumulates tick after
    tick until the torques saturate, which the controller reports; motion tracking survives. The
    least-norm wrench (f2_source="min-norm") keeps it bounded."""
    truth = ClosedChainModel(PARAMS, ModelScaling(n_knot_intervals=4, **TRUTH))
    paper = simulate("smc-sat", gains, truth, f2_source="measured")
    least = mismatch_runs["smc-sat"]
    assert paper.saturated.mean() > 0.5 and not least.saturated.any()
    assert np.max(np.abs(paper.f2)) > 5 * np.max(np.abs(least.f2))
    assert np.all(np.abs(paper.e) <= gains.error_bound())
