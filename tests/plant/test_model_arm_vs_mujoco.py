"""The analytic arm (controllers.model.arm) against MuJoCo's own dynamics of the same arm: mass matrix
(mj_fullM), bias forces (mj_rne with the actual velocities: Coriolis, centrifugal and gravity) and the
jaw-face Jacobian (mj_jacSite). The two are independent derivations of the same rigid bodies, so they
must agree to round-off; 1e-9 relative leaves room for MuJoCo's quaternion kinematics."""

import mujoco
import numpy as np
import pytest

from controllers.model.arm import PlanarArm
from cooparm_mj.plant.builder import ARMS, _configure_arms, arms_spec
from cooparm_mj.plant.geometry import closed_chain_ik


@pytest.fixture(scope="module")
def arms_model(paper):
    """models/arms.xml configured to the paper preset, grippers without mass (no beam)."""
    spec = arms_spec()
    _configure_arms(spec, paper, closed_chain_ik(paper, paper.arms.initial_beam_pose))
    for arm in ARMS:
        body = spec.body(f"{arm}/gripper")
        body.mass = 0.0
        body.inertia = [0.0, 0.0, 0.0]
    return spec.compile()


@pytest.mark.parametrize("j", [0, 1])
def test_arm_dynamics_and_jacobian_match_mujoco(paper, arms_model, rng, j):
    m = arms_model
    d = mujoco.MjData(m)
    a = paper.arms
    arm = PlanarArm(a.link_lengths, a.link_masses, a.link_inertias, a.base_positions[j], gravity=paper.gravity)
    dofs = np.array([m.joint(f"{ARMS[j]}/j{k}").dofadr[0] for k in (1, 2, 3)])
    qadr = np.array([m.joint(f"{ARMS[j]}/j{k}").qposadr[0] for k in (1, 2, 3)])
    site = m.site(f"{ARMS[j]}/grasp").id
    M = np.zeros((m.nv, m.nv))
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for _ in range(20):
        phi, dphi = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-3.0, 3.0, 3)
        d.qpos[qadr], d.qvel[dofs] = phi, dphi
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        np.testing.assert_allclose(arm.mass_matrix(phi), M[np.ix_(dofs, dofs)], rtol=1e-9, atol=1e-9)
        bias = arm.coriolis_matrix(phi, dphi) @ dphi + arm.gravity_torque(phi)
        np.testing.assert_allclose(bias, d.qfrc_bias[dofs], rtol=1e-9, atol=1e-8)
        mujoco.mj_jacSite(m, d, jacp, jacr, site)
        J = np.stack([jacp[0, dofs], jacp[2, dofs], -jacr[1, dofs]])
        np.testing.assert_allclose(arm.jacobian(phi), J, atol=1e-12)
