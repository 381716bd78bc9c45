"""The gain designs per layer (controllers.laws.design) and the torque-space law smc-torque
(controllers.laws.smc_torque): where the paper's condition has no gain, the error names the pose,
the quantity and the remedy; the torque-space design exists there, and the law's error dynamics are
the ones its bound is derived from (docs/model_derivation.md, section 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.errors import ConfigError, DesignError
from controllers.laws import Gains, Measurement, make_controller
from controllers.laws.design import ScalingBox, design_gamma, design_torque_gain, designed_gains
from controllers.model.closed_chain import ClosedChainModel, ModelScaling
from controllers.trajectory import Quintic, TaskTransform, beam_to_joint
from cooparm_mj.plant.params import load_preset

PARAMS = load_preset("paper")
MODEL = ClosedChainModel(PARAMS, ModelScaling(n_knot_intervals=4))
CENTRE = Quintic((0.0, 2.0, 0.0), (0.15, 2.1, 0.2), 1.0)
# a corner of the workspace box (x, y -0.3 m, theta -30 deg) where C = B B_hat^-1 is indefinite
CORNER = TaskTransform(CENTRE, start_offset=(-0.3, -0.3, -math.radians(30)))
GRID = np.linspace(0.0, 1.0, 3)
KW = dict(n_models=2, seed=3, lam=80.0)


def test_vector_layer_uses_the_papers_scalar_condition():
    """layer 'vector': Gamma = margin E+/C- on every joint (the paper's condition), not the per-joint one."""
    d = design_gamma(MODEL, CENTRE, GRID, layer="vector", **KW)
    j = design_gamma(MODEL, CENTRE, GRID, layer="joint", **KW)
    assert d.layer == "vector" and d.C_minus > 0
    assert np.allclose(d.gamma, 1.5 * d.E_plus / d.C_minus)
    assert np.array_equal(d.d_plus, j.d_plus) and d.C_minus == j.C_minus  # same samples, same numbers


def test_no_paper_gain_names_the_pose_the_quantity_and_the_remedy():
    with pytest.raises(DesignError) as exc:
        design_gamma(MODEL, CORNER, GRID, layer="vector", **KW)
    msg = str(exc.value)
    assert "\n" not in msg
    c_minus = float(msg.split("C- = ")[1].split(" ")[0])
    assert c_minus <= 0
    for part in ("t = ", "beam pose (x, y, theta) = (-0.300 m, 1.700 m, -0.524 rad)", "link_mass x", "smc-torque"):
        assert part in msg
    with pytest.raises(DesignError, match=r"layer 'joint': spectral radius \S+ .*expected < 1.*t = .*smc-torque"):
        design_gamma(MODEL, CORNER, GRID, layer="joint", **KW)


def test_torque_space_gain_exists_where_the_papers_does_not():
    td = design_torque_gain(MODEL, CORNER, GRID, **KW)
    assert np.all(td.delta_plus > 0) and np.allclose(td.gamma, 1.5 * td.delta_plus)
    assert 0 < td.ratio_min <= 1.0 / 0.7 and td.M_eig_min > 0 and td.mdot_max > 0
    b = td.bound(td.layer_width(300.0, 160.0), 80.0, 160.0)
    assert b.beta > 0 and np.all(np.isfinite(b.joint)) and np.all(b.joint > 0)
    # the bound is monotone in what it is made of: a wider layer, a weaker damping -> a wider bound
    assert np.all(td.bound(2 * td.layer_width(300.0, 160.0), 80.0, 160.0).joint > b.joint)
    assert np.all(td.bound(td.layer_width(300.0, 160.0), 80.0, 100.0).joint > b.joint)
    with pytest.raises(DesignError, match=r"decay rate beta = .* expected > 0; raise gains.kd"):
        td.bound(td.layer_width(300.0, 160.0), 80.0, 1e-3)
    with pytest.raises(DesignError, match=r"gamma\[0\] = K = .* <= delta\+"):
        td._replace(gamma=0.5 * td.delta_plus).bound(td.layer_width(300.0, 160.0), 80.0, 160.0)
    # the same narrower box gives a smaller gain
    narrow = ScalingBox((0.9, 1.1), (0.9, 1.1), (0.9, 1.1), (0.9, 1.1), payload_mass=(0.0, 0.1))
    assert np.all(design_torque_gain(MODEL, CORNER, GRID, box=narrow, **KW).gamma < td.gamma)


def test_layer_loop_is_no_faster_than_the_bandwidth():
    """The layer of the torque-space law (TorqueDesign.layer_width, docs/sliding_mode.md section 2):
    inside it the feedback is (kd M_hat + G) r with G = diag(K / Phi), and at every sampled state of
    the nominal model the loop's fastest pole, lambda_max(M_hat^-1 (kd M_hat + G)), is at most the
    bandwidth, equal to it (to the eigen-solver's precision) at the worst state; G <= (b - kd) M_hat
    in the Loewner order, so no direction feeds back more torque than smc-sat's layer b M_hat r."""
    from controllers.laws.design import design_states

    td = design_torque_gain(MODEL, CENTRE, GRID, **KW)
    assert 0 < td.layer_ratio <= 1.0
    for b, kd in ((300.0, 160.0), (500.0, 40.0)):
        G = np.diag(td.gamma / td.layer_width(b, kd))
        assert np.allclose(np.diag(G), (b - kd) * td.layer_ratio * td.inertia_scale)
        fastest = []
        for st in design_states(MODEL, CENTRE, GRID, n_models=2, seed=3):
            M = MODEL.inverse_dynamics(st.js.phi, st.js.dphi, st.q_f, st.dq_f).M_hat
            fastest.append(np.linalg.eigvals(np.linalg.solve(M, kd * M + G)).real.max())
            assert np.linalg.eigvalsh((b - kd) * M - G)[0] >= -1e-9 * b * np.abs(M).max()
        assert max(fastest) == pytest.approx(b, rel=1e-9)
    # the old rule Phi_i = K_i / (b m_i) put the fastest pole well above b (the 2-tick delay's trouble)
    st = next(design_states(MODEL, CENTRE, GRID))
    M = MODEL.inverse_dynamics(st.js.phi, st.js.dphi, st.q_f, st.dq_f).M_hat
    assert np.linalg.eigvals(np.linalg.solve(M, 300.0 * np.diag(td.inertia_scale))).real.max() > 1.5 * 300.0
    with pytest.raises(ConfigError, match=r"gains.layer_bandwidth = 160 1/s: expected > gains.kd = 160 1/s"):
        td.layer_width(160.0, 160.0)


def test_dissipation_lemma_of_the_bound():
    """Per joint, |r| delta - K |r| min(1, |r| / Phi) <= Phi delta^2 / (4 K) for K > delta (the c_i of
    TorqueDesign.bound), over a dense grid of |r| (equality at |r| = Phi delta / (2 K))."""
    delta, K, phi = 3.0, 4.5, 0.02
    x = np.linspace(0.0, 10 * phi, 200001)
    g = x * delta - K * x * np.minimum(1.0, x / phi)
    assert g.max() <= phi * delta**2 / (4 * K) * (1 + 1e-12)
    assert g.max() == pytest.approx(phi * delta**2 / (4 * K), rel=1e-6)


def test_designed_gains_for_each_kind():
    cfg = {"lam": 80.0, "gamma": "design", "layer_bandwidth": 300.0, "kd": 160.0}
    t = designed_gains("torque", MODEL, CORNER, GRID, cfg)
    assert t.info["kind"] == "torque" and t.info["beta"] > 0 and np.all(t.joint_bound > 0)
    assert np.all(np.array(t.gains.gamma) > np.array(t.info["delta_plus_Nm"]))
    with pytest.raises(DesignError):
        designed_gains("paper", MODEL, CORNER, GRID, cfg, layer="vector")
    none = designed_gains(None, MODEL, CORNER, GRID, cfg)  # ct, pd: nothing to design
    assert none.gains.gamma == Gains().gamma
    p = designed_gains("paper", MODEL, CENTRE, GRID, cfg, layer="vector")
    assert np.allclose(p.joint_bound, np.array(p.gains.layer_width) / 80.0)


def test_designed_torque_layer_follows_the_derivation_and_honours_the_user():
    """``layer_bandwidth`` b: the designed layer is Phi_i = K_i / ((b - kd) layer_ratio m_i), for the
    scenarios' b and for any other b the user gives; without it a user's layer_width is kept; b <=
    kd is refused in one line naming the field."""
    cfg = {"lam": 80.0, "gamma": "design", "layer_bandwidth": 300.0, "kd": 160.0}
    td = design_torque_gain(MODEL, CENTRE, GRID, lam=80.0)
    for b in (300.0, 450.0):
        d = designed_gains("torque", MODEL, CENTRE, GRID, {**cfg, "layer_bandwidth": b})
        want = td.gamma / ((b - 160.0) * td.layer_ratio * td.inertia_scale)
        assert np.allclose(d.gains.layer_width, want, rtol=1e-12)
        assert d.info["layer_ratio"] == pytest.approx(td.layer_ratio, rel=1e-12)
    # a wider layer (a lower b) widens the guaranteed bound: c = sum Phi_i delta_i^2 / (4 K_i)
    wide = designed_gains("torque", MODEL, CENTRE, GRID, {**cfg, "layer_bandwidth": 250.0})
    assert np.all(wide.joint_bound > d.joint_bound)  # d: b = 450
    own = {k: v for k, v in cfg.items() if k != "layer_bandwidth"} | {"layer_width": 0.3}
    assert designed_gains("torque", MODEL, CENTRE, GRID, own).gains.layer_width == (0.3,) * 6
    with pytest.raises(ConfigError, match=r"^gains.layer_bandwidth = 100 1/s: expected > gains.kd = 160 1/s"):
        designed_gains("torque", MODEL, CENTRE, GRID, {**cfg, "layer_bandwidth": 100.0})


def test_torque_layer_bandwidth_sets_the_torque_space_law_alone():
    """``torque_layer_bandwidth`` b_t replaces ``layer_bandwidth`` for the torque-space law only: its
    layer is Phi_i = K_i / ((b_t - kd) layer_ratio m_i), while the paper's law keeps Gamma / b and
    the laws without a switching gain ignore it; b_t <= kd is refused in one line naming that key."""
    cfg = {"lam": 80.0, "gamma": "design", "layer_bandwidth": 300.0, "kd": 160.0}
    td = design_torque_gain(MODEL, CENTRE, GRID, lam=80.0)
    d = designed_gains("torque", MODEL, CENTRE, GRID, {**cfg, "torque_layer_bandwidth": 420.0})
    want = td.gamma / ((420.0 - 160.0) * td.layer_ratio * td.inertia_scale)
    assert np.allclose(d.gains.layer_width, want, rtol=1e-12)
    shared = designed_gains("torque", MODEL, CENTRE, GRID, cfg)
    # (300 - 160) / (420 - 160): the layer narrows by the ratio of the switching bandwidths
    assert np.allclose(np.array(d.gains.layer_width) / np.array(shared.gains.layer_width), 140.0 / 260.0)
    paper = designed_gains("paper", MODEL, CENTRE, GRID, {**cfg, "torque_layer_bandwidth": 420.0}, layer="vector")
    alone = designed_gains("paper", MODEL, CENTRE, GRID, cfg, layer="vector")
    assert paper.gains == alone.gains
    assert np.allclose(paper.gains.layer_width, np.array(paper.gains.gamma) / 300.0, rtol=1e-12)
    ct = designed_gains(None, MODEL, CENTRE, GRID, {**cfg, "torque_layer_bandwidth": 420.0})
    assert ct.gains == designed_gains(None, MODEL, CENTRE, GRID, cfg).gains
    with pytest.raises(ConfigError, match=r"^gains.torque_layer_bandwidth = 150 1/s: expected > gains.kd = 160 1/s"):
        designed_gains("torque", MODEL, CENTRE, GRID, {**cfg, "torque_layer_bandwidth": 150.0})


def test_torque_law_error_dynamics():
    """With a true model as the plant and the wrench f_2 exogenous (as in the design), the law gives
    M rdot = Delta - k_d M_hat r - K sat(r / Phi) exactly, Delta = (M - M_hat) a + (N - N_hat) -
    (R^T - R_hat^T) f_2 with a = phidd_d + Lambda ed: the identity the bound is derived from."""
    truth = ClosedChainModel(PARAMS, ModelScaling(n_knot_intervals=4, link_mass=1.2, payload_mass=0.3))
    rng = np.random.default_rng(5)
    ref = beam_to_joint(CENTRE(0.4), PARAMS)
    sag = MODEL.beam.static_deflection()
    meas = Measurement(
        0.4,
        ref.phi + 1e-3 * rng.standard_normal(6),
        ref.dphi + 1e-2 * rng.standard_normal(6),
        sag,
        0 * sag,
        rng.standard_normal(3),
    )
    gains = Gains(lam=80.0, gamma=(40.0, 30.0, 10.0, 20.0, 15.0, 5.0), layer_width=0.05, kd=160.0)
    # the derivation takes the wrench the law uses as the one the plant applies: the sensed one
    law = make_controller("smc-torque", MODEL, gains=gains, torque_limits=1e9, f2_source="measured")
    out = law.compute(0.4, meas, ref)
    T = truth.inverse_dynamics(meas.phi, meas.dphi, meas.q_f, meas.dq_f)
    E = MODEL.inverse_dynamics(meas.phi, meas.dphi, meas.q_f, meas.dq_f)
    phidd = np.linalg.solve(T.M_hat, out.tau + T.R_hat_T @ meas.f2 - T.N_hat)
    lam = gains.vector("lam")
    rdot = lam * out.de + ref.ddphi - phidd
    a = ref.ddphi + lam * out.de
    delta = (T.M_hat - E.M_hat) @ a + (T.N_hat - E.N_hat) - (T.R_hat_T - E.R_hat_T) @ meas.f2
    s = np.clip(out.r / gains.vector("layer_width"), -1, 1)
    rhs = delta - 160.0 * E.M_hat @ out.r - gains.vector("gamma") * s
    assert np.allclose(T.M_hat @ rdot, rhs, rtol=1e-9, atol=1e-9 * np.abs(rhs).max())


def test_torque_gain_exists_at_every_corner_and_the_centre_of_the_workspace_box():
    """The paper's carry started at each corner and the centre of the box (x, y +-0.3 m, theta
    +-30 deg), full model and default design box: the torque-space design and its bound exist at
    all nine, while the paper's vector condition fails at the corners with theta = -30 deg."""
    from cooparm_mj.closedloop.scenario import load_scenario

    scenario = load_scenario("paper")
    model = ClosedChainModel(scenario.params)
    cfg = {"lam": 80.0, "gamma": "design", "layer_bandwidth": 300.0, "kd": 160.0}
    grid = np.arange(0.0, 1.5, 0.25)
    th = math.radians(30)
    failed_paper = []
    for off in [(0.0, 0.0, 0.0)] + [(x, y, t) for x in (-0.3, 0.3) for y in (-0.3, 0.3) for t in (-th, th)]:
        traj = TaskTransform(scenario.trajectory(), start_offset=off)
        d = designed_gains("torque", model, traj, grid, cfg, box=ScalingBox())
        assert d.info["beta"] > 0 and np.all(np.isfinite(d.joint_bound)) and np.all(d.joint_bound < 0.05)
        try:
            designed_gains("paper", model, traj, grid, cfg, layer="vector")
        except DesignError:
            failed_paper.append(off)
    assert sorted(failed_paper) == sorted((x, y, -th) for x in (-0.3, 0.3) for y in (-0.3, 0.3))
