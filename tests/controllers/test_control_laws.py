"""Unit properties of controllers.laws (the laws, gains, registry, saturation) and controllers.laws.design."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.laws import BUILTIN, Gains, Measurement, make_controller, sliding_condition_held
from controllers.laws.design import ScalingBox, design_gamma
from controllers.model.closed_chain import ClosedChainModel, ModelScaling, min_norm_wrench
from controllers.trajectory import JointSample, Quintic, beam_to_joint
from cooparm_mj.plant.params import load_preset

PARAMS = load_preset("paper")
MODEL = ClosedChainModel(PARAMS, ModelScaling(n_knot_intervals=4))
TRAJ = Quintic((0.0, 2.0, 0.0), (0.2, 2.1, 0.2), 1.0)


def _meas(rng, *, offset=0.01):
    ref = beam_to_joint(TRAJ(0.4), PARAMS)
    sag = MODEL.beam.static_deflection()
    m = Measurement(
        0.4,
        ref.phi + offset * rng.standard_normal(6),
        ref.dphi + offset * rng.standard_normal(6),
        sag,
        0.0 * sag,
        rng.standard_normal(3),
    )
    return m, ref


def test_unknown_name_lists_known_names():
    with pytest.raises(
        ValueError,
        match=r"controller 'lqr' is unknown; expected one of "
        r"\['ct', 'impedance', 'pd', 'smc', 'smc-paper', 'smc-sat', 'smc-torque'\]",
    ):
        make_controller("lqr", MODEL, gains=Gains())


@pytest.mark.parametrize(
    "field, value",
    [
        ("lam", 0.0),
        ("lam", [1.0, 2.0]),
        ("gamma", -1.0),
        ("layer_width", float("nan")),
        ("kp", "big"),
        ("kd", np.ones((6, 1))),
    ],
)
def test_bad_gains_raise_one_line_value_error(field, value):
    with pytest.raises(ValueError, match=rf"^Gains\.{field} = .*expected") as info:
        Gains(**{field: value})
    assert "\n" not in str(info.value)


def test_gains_broadcast_and_bound():
    g = Gains(lam=[10, 20, 30, 10, 20, 30], layer_width=0.3)
    assert g.layer_width == (0.3,) * 6
    assert np.allclose(g.error_bound(), [0.03, 0.015, 0.01, 0.03, 0.015, 0.01])


@pytest.mark.parametrize("name", sorted(law.name for law in BUILTIN))
def test_every_law_returns_a_control_output(name, rng):
    m, ref = _meas(rng)
    out = make_controller(name, MODEL, gains=Gains()).compute(0.4, m, ref)
    assert out.tau.shape == out.tau_unsat.shape == out.r.shape == (6,)
    assert np.allclose(out.r, 20.0 * (ref.phi - m.phi) + (ref.dphi - m.dphi))


@pytest.mark.parametrize(
    "name, f2_source, blend",
    [("smc", "measured", 0.0), ("smc-sat", "measured", 0.0), ("smc-sat", "measured", 0.3), ("ct", "min-norm", 0.0)],
)
def test_model_based_laws_command_their_acceleration(name, f2_source, blend, rng):
    """A_hat(f_2) + B_hat tau equals the commanded acceleration (the laws invert the model exactly),
    with f_2 the wrench the law is documented to use: sensed, least-norm, or blended between them."""
    m, ref = _meas(rng)
    g = Gains(gamma=5.0, layer_width=0.2)
    ctrl = make_controller(name, MODEL, gains=g, f2_source=f2_source, f2_blend=blend)
    out = ctrl.compute(0.4, m, ref)
    if name == "ct":
        accel = ref.ddphi + 40.0 * out.de + 400.0 * out.e
    else:
        s = np.sign(out.r) if name == "smc" else np.clip(out.r / 0.2, -1, 1)
        accel = ref.ddphi + 20.0 * out.de + 5.0 * s
    f2_ln = min_norm_wrench(MODEL, m.phi, m.dphi, m.q_f, m.dq_f, accel)
    f2 = f2_ln if f2_source == "min-norm" else m.f2 + blend * (f2_ln - m.f2)
    A, B = MODEL.estimate(m.phi, m.dphi, m.q_f, m.dq_f, f2)
    assert np.allclose(A + B @ out.tau_unsat, accel, rtol=1e-9, atol=1e-9)
    # model_terms reports the same A_hat, B_hat as the torque used
    A_law, B_law = ctrl.model_terms(m, accel)
    assert np.allclose(A_law, A, rtol=1e-9, atol=1e-9) and np.allclose(B_law, B)


def test_min_norm_wrench_minimises_the_torque(rng):
    m, ref = _meas(rng)
    f2 = min_norm_wrench(MODEL, m.phi, m.dphi, m.q_f, m.dq_f, ref.ddphi)
    js = MODEL.joint_space(m.phi, m.dphi, m.q_f, m.dq_f)
    tau = js.M_hat @ ref.ddphi + js.N_hat - js.R_hat_T @ f2
    assert np.allclose(js.R_hat_T.T @ tau, 0.0, atol=1e-9 * np.linalg.norm(tau))  # normal equations


def test_pd_gravity_holds_the_arms_and_half_the_beam(rng):
    ref = beam_to_joint(TRAJ(0.0), PARAMS)
    sag = MODEL.beam.static_deflection()
    m = Measurement(0.0, ref.phi, ref.dphi, sag, 0 * sag, np.zeros(3))
    tau = make_controller("pd", MODEL, gains=Gains(), beam_share=False).compute(0.0, m, ref).tau
    G = np.concatenate([MODEL.arms[0].gravity_torque(ref.phi[:3]), MODEL.arms[1].gravity_torque(ref.phi[3:])])
    assert np.allclose(tau, G)
    tau_b = make_controller("pd", MODEL, gains=Gains()).compute(0.0, m, ref).tau
    # the two shares lift the whole beam: total vertical force m g from both grasps
    share = 0.5 * MODEL.beam.integrals.mass * MODEL.beam.gravity
    J1 = MODEL.arms[0].jacobian(ref.phi[:3])
    assert np.allclose(tau_b[:3] - G[:3], J1.T @ [0.0, share, 0.0])


def test_torque_saturation_is_applied_and_reported(rng):
    m, ref = _meas(rng, offset=0.2)
    ctrl = make_controller("smc", MODEL, gains=Gains(gamma=1e4), torque_limits=[50, 40, 30, 50, 40, 30])
    out = ctrl.compute(0.4, m, ref)
    assert out.saturated
    assert np.all(np.abs(out.tau) <= ctrl.torque_limits)
    assert np.array_equal(out.tau, np.clip(out.tau_unsat, -ctrl.torque_limits, ctrl.torque_limits))
    small = make_controller("ct", MODEL, gains=Gains()).compute(0.4, *_meas(rng, offset=0.0)[:1], ref)
    assert not small.saturated and np.array_equal(small.tau, small.tau_unsat)


def test_default_limits_come_from_params():
    ctrl = make_controller("pd", MODEL, gains=Gains())
    assert np.array_equal(ctrl.torque_limits, np.tile(PARAMS.arms.torque_limits, 2))


def test_sliding_condition_held():
    phi = np.full(6, 0.1)
    r = np.array([0.5, -0.5, 0.05, 0, 0, 0])
    assert sliding_condition_held(r, -r, phi)
    assert not sliding_condition_held(r, r, phi)
    assert sliding_condition_held(0.5 * phi, 0.5 * phi, phi)  # inside the layer: nothing to check
    assert not sliding_condition_held(r, np.array([-1, 0.0, 0, 0, 0, 0]), phi)  # r_2 rd_2 = 0


def test_gain_design_is_deterministic_and_sufficient():
    """Same seed, same design; Gamma satisfies C~ Gamma >= margin d+ (per-component condition), and
    the reported C- (least eigenvalue of sym C) is below every sampled smallest singular value."""
    kw = dict(n_models=3, seed=7)
    a = design_gamma(MODEL, TRAJ, np.linspace(0, 1, 5), **kw)
    b = design_gamma(MODEL, TRAJ, np.linspace(0, 1, 5), **kw)
    assert np.array_equal(a.gamma, b.gamma) and a.E_plus == b.E_plus
    assert a.n_samples == (2**5 + 3) * 5  # corners of the 5 ranges + random models, times states
    assert np.all(a.C_tilde @ a.gamma >= a.margin * a.d_plus * (1 - 1e-12))
    assert np.all(a.gamma > 0) and 0 < a.C_minus < 1 and a.E_plus >= np.max(a.d_plus)
    assert a.gamma_vector == pytest.approx(1.5 * a.E_plus / a.C_minus)
    narrow = design_gamma(
        MODEL,
        TRAJ,
        np.linspace(0, 1, 5),
        box=ScalingBox(
            link_mass=(0.95, 1.05),
            link_inertia=(0.95, 1.05),
            beam_EI=(0.95, 1.05),
            beam_rhoA=(0.95, 1.05),
            payload_mass=(0.0, 0.05),
        ),
        **kw,
    )
    assert np.all(narrow.gamma < a.gamma)


def test_gain_design_rejects_bad_margin():
    with pytest.raises(ValueError, match=r"margin = 0.5: expected"):
        design_gamma(MODEL, TRAJ, [0.0], margin=0.5)


def test_bad_box_is_rejected():
    with pytest.raises(ValueError, match=r"ScalingBox.beam_EI = .*expected"):
        ScalingBox(beam_EI=(1.2, 0.8))


def test_joint_sample_is_the_reference_type():
    assert isinstance(beam_to_joint(TRAJ(0.0), PARAMS), JointSample)
