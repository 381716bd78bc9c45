"""Property tests of the closed-form planar three-link arm (controllers.model.arm, paper eq. 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controllers.model.arm import PlanarArm, WorkspaceError
from cooparm_mj.plant.params import load_preset

P = load_preset("paper")


def _arm(j: int = 0, **kw) -> PlanarArm:
    a = P.arms
    args = dict(link_lengths=(1.0, 0.8, 0.5), link_masses=(3.0, 2.0, 1.0), link_inertias=(0.25, 0.1, 0.05))
    if j >= 0:  # the paper's arms
        args = dict(link_lengths=a.link_lengths, link_masses=a.link_masses, link_inertias=a.link_inertias)
    args.update(kw)
    return PlanarArm(**args, base=a.base_positions[max(j, 0)], gravity=P.gravity)


ARMS = [_arm(0), _arm(1), _arm(-1)]  # paper arms and an unequal-link arm (catches index mix-ups)


def _state(rng):
    return rng.uniform(-math.pi, math.pi, 3), rng.uniform(-2, 2, 3)


def _com_kinetic_energy(arm: PlanarArm, phi, dphi) -> float:
    """Independent kinetic energy from the link centre-of-mass velocities and absolute rates."""
    a, ad = np.cumsum(phi), np.cumsum(dphi)
    v = np.zeros(2)
    T = 0.0
    for k in range(3):
        n_k = np.array([-math.sin(a[k]), math.cos(a[k])])
        vc = v + 0.5 * arm.L[k] * ad[k] * n_k
        T += 0.5 * arm.m[k] * vc @ vc + 0.5 * arm.I[k] * ad[k] ** 2
        v = v + arm.L[k] * ad[k] * n_k
    return T


@pytest.mark.parametrize("arm", ARMS)
def test_mass_matrix_spd_and_matches_com_energy(arm):
    rng = np.random.default_rng(0)
    for _ in range(20):
        phi, dphi = _state(rng)
        M = arm.mass_matrix(phi)
        assert np.allclose(M, M.T, rtol=0, atol=1e-14)
        assert np.linalg.eigvalsh(M).min() > 0
        assert 0.5 * dphi @ M @ dphi == pytest.approx(_com_kinetic_energy(arm, phi, dphi), rel=1e-12)
        assert np.allclose(arm.terms(phi, dphi).M, M, rtol=1e-14)


@pytest.mark.parametrize("arm", ARMS)
def test_property2_christoffel_coriolis(arm):
    """Mdot - 2N skew-symmetric (Mdot by central differences along phid) and
    N phid = Mdot phid - 1/2 d(phid^T M phid)/dphi (the Lagrangian's velocity terms)."""
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(20):
        phi, dphi = _state(rng)
        Md = (arm.mass_matrix(phi + h * dphi) - arm.mass_matrix(phi - h * dphi)) / (2 * h)
        N = arm.coriolis_matrix(phi, dphi)
        S = Md - 2 * N
        # central differences of a trigonometric M: truncation ~ h^2 |M'''| |dphi|^3 ~ 1e-11, round-off
        # ~ eps |M| / h ~ 1e-9 with |M| ~ 20 kg m^2; tolerance 1e-7 relative to |N| ~ 10-100.
        tol = 1e-7 * (np.max(np.abs(N)) + 1)
        assert np.max(np.abs(S + S.T)) < tol
        grad = np.array(
            [
                (dphi @ arm.mass_matrix(phi + h * e) @ dphi - dphi @ arm.mass_matrix(phi - h * e) @ dphi) / (2 * h)
                for e in np.eye(3)
            ]
        )
        assert np.allclose(N @ dphi, Md @ dphi - 0.5 * grad, rtol=0, atol=tol)
        assert np.allclose(arm.terms(phi, dphi).n, N @ dphi, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("arm", ARMS)
def test_gravity_is_potential_gradient(arm):
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(10):
        phi, _ = _state(rng)
        grad = np.array(
            [(arm.potential_energy(phi + h * e) - arm.potential_energy(phi - h * e)) / (2 * h) for e in np.eye(3)]
        )
        assert np.allclose(arm.gravity_torque(phi), grad, rtol=0, atol=1e-7)


@pytest.mark.parametrize("arm", ARMS)
def test_kinematics_match_finite_differences(arm):
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(10):
        phi, dphi = _state(rng)
        pose = arm.forward_kinematics(phi)
        assert np.allclose(arm.joint_positions(phi)[-1], pose[:2], atol=1e-14)
        assert pose[2] == pytest.approx(phi.sum())
        J_fd = np.column_stack(
            [(arm.forward_kinematics(phi + h * e) - arm.forward_kinematics(phi - h * e)) / (2 * h) for e in np.eye(3)]
        )
        J = arm.jacobian(phi)
        assert np.allclose(J, J_fd, atol=1e-8)  # truncation h^2 |x'''| ~ 1e-12, round-off ~ 1e-10
        Jd_fd = (arm.jacobian(phi + h * dphi) - arm.jacobian(phi - h * dphi)) / (2 * h)
        Jd = arm.jacobian_dot(phi, dphi)
        assert np.allclose(Jd, Jd_fd, atol=1e-8)
        t = arm.terms(phi, dphi)  # the scalar hot-path form agrees with the array forms
        assert np.allclose(t.Jd_phid, Jd @ dphi, atol=1e-12)
        assert np.allclose(t.J, J, atol=1e-14) and np.allclose(t.pose, pose, atol=1e-14)
        assert np.allclose(t.G, arm.gravity_torque(phi), atol=1e-12)
        links = np.diff(arm.joint_positions(phi), axis=0)
        assert np.allclose(np.hypot(*links.T), arm.L)


@pytest.mark.parametrize("arm", ARMS)
@pytest.mark.parametrize("elbow", [1, -1])
def test_inverse_kinematics_round_trip(arm, elbow):
    rng = np.random.default_rng(4)
    done = 0
    while done < 20:
        phi = rng.uniform(-math.pi, math.pi, 3)
        phi[1] = elbow * rng.uniform(0.3, math.pi - 0.3)
        pose = arm.forward_kinematics(phi)
        back = arm.inverse_kinematics(pose, elbow=elbow, margin=0.2)
        assert np.allclose(arm.forward_kinematics(back), pose, atol=1e-12)
        assert np.allclose(np.remainder(back - phi + math.pi, 2 * math.pi) - math.pi, 0, atol=1e-9)
        done += 1


def test_inverse_kinematics_errors():
    arm = ARMS[0]
    with pytest.raises(WorkspaceError, match="from the base"):
        arm.inverse_kinematics([5.0, 5.0, 0.0])
    # wrist exactly at full stretch: sin phi_2 = 0
    pose = arm.forward_kinematics([0.3, 0.0, 0.2])
    with pytest.raises(WorkspaceError, match="singularity margin"):
        arm.inverse_kinematics(pose, margin=0.2)
    with pytest.raises(ValueError, match=r"pose has shape \(2,\), expected \(3,\)"):
        arm.inverse_kinematics([1.0, 1.0])


@pytest.mark.parametrize("arm", ARMS)
def test_free_arm_conserves_energy(arm):
    """tau = 0, no damping: relative energy drift < 1e-6 over 1 s (DOP853, rtol 1e-11). Normalised
    by the largest kinetic energy, as the potential has an arbitrary zero."""
    rng = np.random.default_rng(5)
    phi0, dphi0 = _state(rng)

    def rhs(_t, y):
        return np.concatenate([y[3:], arm.forward_dynamics(y[:3], y[3:], np.zeros(3))])

    sol = solve_ivp(
        rhs,
        (0, 1),
        np.concatenate([phi0, dphi0]),
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
        t_eval=np.linspace(0, 1, 51),
    )
    assert sol.success
    T = np.array([arm.kinetic_energy(y[:3], y[3:]) for y in sol.y.T])
    E = T + np.array([arm.potential_energy(y[:3]) for y in sol.y.T])
    assert np.max(np.abs(E - E[0])) / T.max() < 1e-6


def test_wrench_enters_through_jacobian_transpose():
    """Power balance: the reaction -f does work -f . (J phid) on the arm."""
    arm = ARMS[2]
    rng = np.random.default_rng(6)
    phi, dphi = _state(rng)
    f = rng.standard_normal(3)
    a0 = arm.forward_dynamics(phi, dphi, np.zeros(3))
    a1 = arm.forward_dynamics(phi, dphi, np.zeros(3), wrench=f)
    M = arm.mass_matrix(phi)
    assert dphi @ M @ (a1 - a0) == pytest.approx(-f @ arm.jacobian(phi) @ dphi, rel=1e-10)
