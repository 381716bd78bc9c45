"""Object-level impedance control ``impedance``: the beam's pose behaves as a mass-spring-damper
about its reference, the internal force is a second loop (Schneider & Cannon 1992, "Object impedance
control for cooperative manipulation"; Caccavale et al. 2008 for the internal-force part).

The law works on the beam, not on the joints. With the beam's pose ``q = (p_ox, p_oy, theta)``
measured from both grasps (each arm's forward kinematics through its grasp map, eq. 4, averaged), its
rate likewise (``qd_r = R0j^-1 J_j phid_j``), and the reference ``q_d`` (with its rate and
acceleration from the joint reference through arm 1's grasp, eq. 8), the commanded object
acceleration is::

    qdd_c = qdd_d + K_d (qd_d - qd) + K_p (q_d - q)          (3,)

so that, on the model, the pose error obeys ``e_q'' + K_d e_q' + K_p e_q = 0``: a mass-spring-damper
whose mass is the beam's own (the desired inertia equals the natural one, so no external wrench
needs to be measured; the beam meets nothing but the arms). ``K_p``, ``K_d`` (1/s^2, 1/s) are the
scenario's ``kp``, ``kd`` (first three entries, one per object coordinate; the shipped scenarios set
``kp = Lambda^2``, ``kd = 2 Lambda`` as for ``ct``).

The chain turns ``qdd_c`` into joint accelerations: ``phidd_1 = W^-1 (qdd_c - k)``, ``phidd_2 = S_2
phidd_1 + sigma_2`` (:func:`controllers.laws.loads.chain_kinematics`). The second loop acts in the
three directions the chain cannot move: the joint errors' part there, ``a_int = (I - P) (K_p e + K_d
ed)`` with ``P = S (S^T M_hat S)^-1 S^T M_hat`` the ``M_hat``-orthogonal projector onto the chain's
motions, is an internal impedance that damps the plant's soft internal modes, and the contract's
load distribution sets the squeeze to the scenario's setpoint with integral feedback on the measured
internal force (:class:`controllers.laws.loads.LoadDistribution`). The torque is
``M_hat (phidd_c + a_int) + N_hat - R_hat^T f_2`` with ``f_2`` of :meth:`LoadDistribution.wrench`;
``a_int`` adds no motion on the model, only squeeze, which the integral removes in steady state.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.laws.gains import N_JOINTS
from controllers.laws.loads import LoadDistribution, chain_kinematics
from controllers.laws.surface import LawBase
from controllers.model.closed_chain import grasp_jacobian

__all__ = ["ObjectImpedance"]


class ObjectImpedance(LawBase):
    """``qdd_c = qdd_d + K_d (qd_d - qd) + K_p (q_d - q)`` on the beam, internal impedance and
    squeeze regulation in the chain's internal directions (module docstring)."""

    name = "impedance"
    gain_design = None

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        if self.loads is None:  # the law's second loop is the load distribution, whatever f2_source says
            spec, dt = kwargs.get("internal_force"), kwargs.get("control_dt", 1e-3)
            self.loads = LoadDistribution(self.model, spec, control_dt=dt)
        self.kp, self.kd = self.gains.vector("kp"), self.gains.vector("kd")

    def beam_pose(self, phi: np.ndarray, dphi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The beam's pose ``(p_ox, p_oy, theta)`` and rate (3,) measured through both grasps: the
        mean of arm 1's and arm 2's ``g_j^-1(FK_j(phi_j))`` and ``R0j^-1 J_j phid_j``."""
        m = self.model
        hl = 0.5 * m.length
        poses, rates = [], []
        grasps = ((m.arms[0], m.grasp_angle, -1.0), (m.arms[1], math.pi - m.grasp_angle, 1.0))
        for j, (arm, gamma, e) in enumerate(grasps):
            sl = slice(3 * j, 3 * j + 3)
            t = arm.terms(phi[sl], dphi[sl])
            th = float(t.pose[2] - gamma)
            q = np.array([t.pose[0] - e * hl * math.cos(th), t.pose[1] - e * hl * math.sin(th), th])
            poses.append(q)
            rates.append(np.linalg.solve(grasp_jacobian(j + 1, q, m.length), t.J @ dphi[sl]))
        q = 0.5 * (poses[0] + poses[1])
        q[2] = poses[0][2] + 0.5 * math.remainder(poses[1][2] - poses[0][2], 2.0 * math.pi)
        return q, 0.5 * (rates[0] + rates[1])

    def torque(self, meas, ref, e, de, r):
        phi, dphi = np.asarray(meas.phi, dtype=float), np.asarray(meas.dphi, dtype=float)
        q, dq = self.beam_pose(phi, dphi)
        d = chain_kinematics(self.model, np.asarray(ref.phi, dtype=float), np.asarray(ref.dphi, dtype=float))
        ddq_d = d.W @ np.asarray(ref.ddphi, dtype=float)[:3] + d.k
        e_q = d.q_r - q
        e_q[2] = math.remainder(e_q[2], 2.0 * math.pi)
        ddq_c = ddq_d + self.kd[:3] * (d.dq_r - dq) + self.kp[:3] * e_q
        ch = chain_kinematics(self.model, phi, dphi)
        ddphi1 = np.linalg.solve(ch.W, ddq_c - ch.k)
        accel = np.concatenate([ddphi1, ch.S2 @ ddphi1 + ch.sigma2])
        js = self._inverse_dynamics(meas)
        # the joint errors' part the chain cannot follow: the internal impedance
        S = np.vstack([np.eye(3), ch.S2])
        MS = js.M_hat @ S
        x = self.kp * e + self.kd * de
        accel += x - S @ np.linalg.solve(S.T @ MS, MS.T @ x)
        return self.loads.torque(meas, accel, js), np.zeros(N_JOINTS)  # the squeeze is set here
