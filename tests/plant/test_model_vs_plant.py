"""The analytic model (controllers/) against the MuJoCo plant (cooparm_mj/), through the observer.

(a) Accelerations, paper preset. The plant is held by a joint PD plus MuJoCo's bias force and kicked
by random +-5 N m torques for 10 ms between samples; at each of 50 states a random torque
tau = tau_hold + U(+-50 N m) is applied and the plant's joint acceleration (qvel after one mj_step -
qvel before) / h (= mjData.qacc under the discrete integrator, checked to 1e-13) is compared with
A + B tau from ClosedChainModel.estimate fed by the noiseless Observer, whose phi, dphi, q_f, dq_f and
f2 come from the forward pass of the same state with ctrl = tau. Measured (MuJoCo 4.0.1, seed 0):
relative error median 1.44 %, 95th percentile 4.7 %, max 5.3 %; arm 2 alone (its equation needs only
the measured f2) 0.03 % median. The 2 % requirement holds for the median, not for every sample. The
error is arm 1's, i.e. in the model's f1 = R01^-T (M0 qdd_r + h0 - R02^T f2): the model clamps both
grippers to the chord (eps = eps' = 0 at both ends) and derives the beam frame from arm 1, while the
plant's grippers turn relative to the chord (delta ~ 4e-4 rad after the kicks, 4e-3 rad after 50 N m
kicks, where the median error is 9 %); the error grows with delta. With the plain least-squares fit
(Observer(end_slopes=False)) the end slopes become spurious high-mode content and the median error is
20 % (160 % with 50 N m kicks).

(b) Motion, soft preset (gravity 0, f1 = 8.4 Hz). A joint PD + bias + M(phi) phidd_d feed-forward
carries the beam 0.1 m across its axis in 1 s (quintic); the model's flexible equation (paper eq. 5)
is integrated over 2 s driven by the plant's chord motion q_r(t), and its q_f compared with the
observer's. Without the feed-forward the arms' tracking lag squeezes the beam (0.66 N, 37 % of its
clamped-clamped buckling load 4 pi^2 EI / l^2 = 1.8 N), which the linear model does not describe
(42 % error). The plant runs at h = 1e-4 s instead of the preset's 5e-4 s: the discrete integrator's
numerical damping (zeta1 = omega1 h / 2 = 0.013 at 5e-4 s) decays the residual vibration after the move,
which the undamped model keeps. Measured RMS(q_f,model - q_f,plant) / RMS(q_f,plant) over 2 s: 7.0 % at
h = 1e-4 (2.7 % over the first 1 s), 10.5 % at 2e-4, 19.4 % at the preset's 5e-4 (6.6 % over 1 s).
"""

import math

import mujoco
import numpy as np
import pytest

from controllers.model.closed_chain import ClosedChainModel
from controllers.trajectory import Quintic, beam_to_joint
from cooparm_mj.plant.observer import NoiseSpec, Observer
from cooparm_mj.plant.params import load_preset
from cooparm_mj.plant.view import Plant, hold_torque


def _hold_torque(plant: Plant, kp: float = 4000.0, kd: float = 400.0) -> np.ndarray:
    m, d, lay = plant.model, plant.data, plant.view.layout
    q, dq = d.qpos[lay.qpos_arm], d.qvel[lay.dof_arm]
    return kp * (m.qpos0[lay.qpos_arm] - q) - kd * dq + d.qfrc_bias[lay.dof_arm]


def _accel_errors(
    params, *, nsamples: int = 50, kick: float = 5.0, seed: int = 0, end_slopes: bool = True, window: int = 1
):
    """Relative error of the model's joint accelerations A + B tau against the plant's, the plant's
    measured as the mean acceleration over ``window`` physics steps at constant torque."""
    plant = Plant(params)
    m, d = plant.model, plant.data
    dof = plant.view.layout.dof_arm
    model = ClosedChainModel(params)
    obs = Observer(plant.view, model, end_slopes=end_slopes)
    rng = np.random.default_rng(seed)
    h = m.opt.timestep

    def hold(nstep: int, amp: float) -> None:
        extra = rng.uniform(-amp, amp, 6)
        for _ in range(nstep):
            plant.step(_hold_torque(plant) + extra)

    hold(3000, 0.0)
    errs = []
    for _ in range(nsamples):
        hold(100, kick)
        mujoco.mj_forward(m, d)
        tau = _hold_torque(plant) + rng.uniform(-50.0, 50.0, 6)
        d.ctrl[:] = tau
        mujoco.mj_forward(m, d)  # sensors (f2 included) at state k with ctrl = tau
        meas = obs.sample()
        v0 = d.qvel[dof].copy()
        mujoco.mj_step(m, d, window)
        acc_plant = (d.qvel[dof] - v0) / (h * window)
        A, B = model.estimate(meas.phi, meas.dphi, meas.q_f, meas.dq_f, meas.f2)
        acc_model = A + B @ d.actuator_force
        errs.append(np.linalg.norm(acc_model - acc_plant) / np.linalg.norm(acc_plant))
    return np.array(errs)


def test_model_predicts_plant_accelerations(paper):
    """One physics step of the plant with axially rigid edges (the model's own idealisation: the
    closed chain of two arms and an inextensible beam) against the model. The physical plant
    (beam at its E*A) adds a fast axial mode, the arms on the beam's axial spring, that the model
    leaves out by design: under these random torque kicks its one-step error is 3.8 % median and its
    mean acceleration over 1 ms 33 % (measured), while the paper scenario's tracking error moves by
    0.2 % (README, The paper scenario)."""
    errs = _accel_errors(paper.replace(plant={"axial": "rigid"}))
    med, p95 = np.median(errs), np.percentile(errs, 95)
    print(f"relative error: median {med:.4f}, p95 {p95:.4f}, max {errs.max():.4f}")
    assert np.median(errs) < 0.02, errs
    assert errs.max() < 0.10, errs  # see the module docstring: arm 1 through the clamped-to-chord model


def _carry(params, *, duration: float = 2.0):
    """Plant chord pose q_r, rate, observer q_f at every physics step of a 0.1 m transverse carry."""
    plant = Plant(params)
    m, d, view = plant.model, plant.data, plant.view
    dof = view.layout.dof_arm
    model = ClosedChainModel(params)
    obs = Observer(view, model)
    q0 = np.array(params.arms.initial_beam_pose)
    traj = Quintic(q0, q0 + [0.0, 0.1, 0.0], 1.0)
    h = m.opt.timestep
    n = int(round(duration / h))
    qr, dqr, qf = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, model.n_flex))
    vec, ff = np.zeros(m.nv), np.zeros(m.nv)
    for k in range(n):
        js = beam_to_joint(traj(k * h), params)
        vec[dof] = js.ddphi
        mujoco.mj_mulM(m, d, ff, vec)
        d.ctrl[:] = ff[dof] + hold_torque(m, d, js.phi, js.dphi)
        mujoco.mj_forward(m, d)
        frame = view.chord_frame()
        qr[k], dqr[k], qf[k] = frame.pose, frame.velocity, obs.sample().q_f
        mujoco.mj_step(m, d)
    return model, h, qr, dqr, qf


def _integrate_flexible(model: ClosedChainModel, h: float, qr, dqr, q0):
    """Paper eq. (5), qdd_f = -M_ff^-1 (M_rf^T qdd_r + h_f + c_f + K_q q_f), driven by the plant's
    q_r(t) (qdd_r by central differences of its rate), RK4 with the drive held linear over a step."""
    beam = model.beam
    I = beam.integrals
    ddqr = np.gradient(dqr, h, axis=0)
    n = len(qr)

    def drive(k: int, frac: float):
        k1 = min(k + 1, n - 1)
        lerp = lambda x: x[k] * (1 - frac) + x[k1] * frac  # noqa: E731
        return lerp(ddqr), lerp(qr[:, 2]), lerp(dqr[:, 2])

    def acc(k, frac, q):
        a, th, thd = drive(k, frac)
        e_y = np.array([-math.sin(th), math.cos(th)])
        rhs = I.b * (e_y @ a[:2]) + I.c * a[2]  # M_rf^T qdd_r
        rhs += -(thd**2) * (I.Phi @ q) + beam.gravity * math.cos(th) * I.b + I.K @ q  # h_f + c_f + K_q q_f
        return -beam.solve_Mff(rhs)

    q, dq = np.array(q0, dtype=float), np.zeros_like(q0)
    out = np.empty((n, len(q)))
    out[0] = q
    for k in range(n - 1):
        a1 = acc(k, 0.0, q)
        a2 = acc(k, 0.5, q + 0.5 * h * dq)
        a3 = acc(k, 0.5, q + 0.5 * h * dq + 0.25 * h * h * a1)
        a4 = acc(k, 1.0, q + h * dq + 0.5 * h * h * a2)
        q = q + h * dq + h * h / 6.0 * (a1 + a2 + a3)
        dq = dq + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        out[k + 1] = q
    return out


@pytest.mark.slow
def test_model_and_plant_beams_agree_in_motion():
    params = load_preset("soft").replace(plant={"timestep": 1e-4})
    model, h, qr, dqr, qf_plant = _carry(params)
    qf_model = _integrate_flexible(model, h, qr, dqr, qf_plant[0])
    rms = lambda x: float(np.sqrt(np.mean(x**2)))  # noqa: E731
    rel = rms(qf_model - qf_plant) / rms(qf_plant)
    print(f"RMS(q_f model - plant) / RMS(q_f plant) over 2 s: {rel:.4f}")
    assert np.max(np.abs(qf_plant @ model.beam.basis([0.0])[0])) > 1e-4  # the beam does bend
    assert rel < 0.10


# ---------------------------------------------------------------------- observer properties
def test_observer_rejects_bad_noise_and_delay(paper):
    plant = Plant(paper)
    model = ClosedChainModel(paper)
    with pytest.raises(ValueError, match="delay_ticks"):
        Observer(plant.view, model, delay_ticks=-1)
    with pytest.raises(ValueError, match="NoiseSpec.force"):
        NoiseSpec(force=-0.1)


def test_observer_delay_returns_the_sample_k_ticks_old(paper):
    plant = Plant(paper)
    obs = Observer(plant.view, ClosedChainModel(paper).beam, delay_ticks=3)
    times = []
    for _ in range(6):
        times.append(obs.measure().t)
        plant.step(_hold_torque(plant))
    h = paper.plant.timestep
    np.testing.assert_allclose(times, [0.0, 0.0, 0.0, 0.0, h, 2 * h], atol=1e-12)


def test_observer_noise_is_seeded(paper):
    plant = Plant(paper)
    model = ClosedChainModel(paper)
    noise = NoiseSpec(
        joint_angle=1e-3, joint_rate=1e-2, force=0.1, torque=0.01, vertex_position=1e-6, vertex_velocity=1e-4
    )
    a, b, c = (Observer(plant.view, model, noise=noise, seed=s).measure() for s in (1, 1, 2))
    clean = Observer(plant.view, model).measure()
    for x, y, z, w in zip(a[1:], b[1:], c[1:], clean[1:], strict=True):
        np.testing.assert_array_equal(x, y)
        assert np.max(np.abs(x - z)) > 0 and np.max(np.abs(x - w)) > 0


def test_observer_recovers_a_deflection_in_the_model_basis(paper):
    """A plant whose free vertices lie on eps = B q_f (chord frame) gives back q_f."""
    plant = Plant(paper)
    model = ClosedChainModel(paper)
    obs = Observer(plant.view, model)
    q_f = 1e-5 * np.random.default_rng(3).standard_normal(model.n_flex)
    eps = model.beam.basis(obs.v) @ q_f
    lay = plant.view.layout
    for i, e in zip(lay.free_vertices, eps, strict=True):
        plant.data.qpos[plant.model.joint(f"beam/v{i}_z").qposadr[0]] = e  # theta = 0: normal is +z
    mujoco.mj_forward(plant.model, plant.data)
    np.testing.assert_allclose(obs.measure().q_f, q_f, atol=1e-12)
