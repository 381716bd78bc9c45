"""Load distribution and internal-force regulation for any controller: the wrench helper of the contract.

Two arms on one beam have six torques for three rigid-body coordinates; the other three directions
squeeze the beam (:mod:`controllers.model.internal_force`: axial force ``T``, shear ``S`` and bending
moment ``M`` in the beam frame). A joint-space law says nothing about them, and on the plant (whose
grasps, beam and arms are not exactly the model's) its joint feedback pushes into them: the squeeze
grows until the torques saturate. :class:`LoadDistribution` closes that gap for any law, built-in
or a user's.

**Prediction.** On the controller's model (paper eq. 9, ``M_hat phidd + N_hat = tau + R_hat^T f_2``)
a torque ``tau`` gives one motion and one wrench pair. The chain's velocities are ``phid = S phid_1``
with ``S = [I; S_2]``, ``S_2 = J_2^-1 R02 W`` (arm 2 follows the beam, eq. 8), and its accelerations
``phidd = S phidd_1 + sigma``, ``sigma = [0; J_2^-1 (R02 k + Rd02 qd_r - Jd_2 phid_2)]``. Because
``S^T R_hat^T = 0`` (the wrench does no work on the chain's motions)::

    (S^T M_hat S) phidd_1 = S^T (tau - N_hat - M_hat sigma)
    f_2 = J_2^-T (tau_2 - M_2 phidd_2 - N_2 phid_2 - G_2),   f_1 = J_1^-T (tau_1 - M_1 phidd_1 - N_1 phid_1 - G_1)

(arm equations, eq. 2), and with them the object wrench ``w`` and the internal force ``f_int``.

**Distribution.** The model's motion does not depend on the squeeze: adding ``R_hat^T d`` to any torque
leaves its joint accelerations unchanged and moves arm 2's wrench by ``-d`` (and arm 1's by
``R01^-T R02^T d``), a pure change of the internal force. So computed torque
``tau = M_hat a + N_hat - R_hat^T f_2`` may take any ``f_2``: :meth:`LoadDistribution.wrench` picks
arm 2's share of the motion's object wrench ``w`` with the commanded internal force
(:func:`~controllers.model.internal_force.split_wrench`), ``w`` being the object wrench of the part of
``a`` the chain can follow. The part it cannot follow (a law's joint feedback pushing the arms
against each other) is left in the torque on purpose: on the plant, whose beam bends and whose
grasps are not the model's, the chain has soft internal modes (the grippers turning against the
beam's bending stiffness), and that feedback is what damps them. Cancelling it as well, a pure force
control of the squeeze, was measured to let those modes drift and the squeeze diverge.

**Feedback.** What the law's feedback and the model's error add to the squeeze, the feedback
removes. With both wrist sensors (``Measurement.f1``, ``f2``) the commanded internal force is the
setpoint plus the leaky integral ``dI/dt = k_i (f_int_d - f_int_measured) - leak I`` (advanced
once per new measurement time, clamped to ``+-integral_limit``). The leak bounds the integral in the
directions where the plant barely answers it: where the beam is soft (the bending moment of a
clamped beam, held by the joint feedback that keeps the grippers on their reference), a command
there mostly turns the grippers against that feedback, and a pure integral would wind up on an
error it cannot remove; with the leak it settles at ``k_i e / leak``, and in the stiff directions
the steady error is ``leak / k_i`` (3 % by default) of what the integral carries.
:meth:`~LoadDistribution.wrench` builds ``I``
into the split; :meth:`~LoadDistribution.regulate` adds it to any torque a law computed by other
means (``tau - R_hat^T g_2``, ``g_2`` arm 2's part of the internal pair with force ``I``), so a
law with no model of the wrench still holds the squeeze at its setpoint in steady state. Integral
action only: a proportional term would feed the wrist sensors' noise straight into the torque.
Derivation and measurements: ``docs/internal_force.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from controllers.config import check_number, check_vector
from controllers.errors import ConfigError
from controllers.model.closed_chain import ClosedChainModel, JointSpaceModel, grasp_jacobian, grasp_jacobian_dot
from controllers.model.internal_force import split_wrench, wrench_split

__all__ = ["ChainKinematics", "GraspPrediction", "InternalForceSpec", "LoadDistribution", "chain_kinematics"]


@dataclass(frozen=True)
class InternalForceSpec:
    """What the load distribution regulates (a scenario's ``[internal_force]`` table).

    ``setpoint`` ``(T, S, M)`` (N, N, N m; beam frame, :mod:`controllers.model.internal_force`): the
    internal force to hold, zeros for none (a preload is, e.g., ``(5, 0, 0)``: 5 N of tension);
    ``ki`` (1/s, >= 0): the integral gain of the feedback on the measured squeeze (0: model only);
    ``leak`` (1/s, >= 0): the integral's leak rate (module docstring);
    ``integral_limit`` (N, > 0): the largest correction the integral may make, per component (the
    moment's in N m);
    ``feedback`` (bool): whether the measured squeeze is fed back at all.
    """

    setpoint: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ki: float = 30.0
    leak: float = 1.0
    integral_limit: float = 100.0
    feedback: bool = True

    def __post_init__(self) -> None:
        sp = check_vector("internal_force.setpoint", self.setpoint, 3, "(N, N, N m)")
        object.__setattr__(self, "setpoint", tuple(float(x) for x in sp))
        check_number("internal_force.ki", self.ki, "1/s", nonnegative=True)
        check_number("internal_force.leak", self.leak, "1/s", nonnegative=True)
        check_number("internal_force.integral_limit", self.integral_limit, "N", positive=True)
        if not isinstance(self.feedback, bool):
            raise ConfigError(f"internal_force.feedback = {self.feedback!r}: expected true or false")

    @classmethod
    def from_table(cls, table: Any, *, where: str = "") -> InternalForceSpec:
        """The spec of a scenario's ``[internal_force]`` table (a mapping); unknown keys are errors."""
        pre = f"{where}: " if where else ""
        if table is None:
            return cls()
        if not isinstance(table, dict):
            raise ConfigError(f"{pre}internal_force = {table!r}: expected a table")
        known = {"setpoint", "ki", "leak", "integral_limit", "feedback"}
        for key in table:
            if key not in known:
                raise ConfigError(f"{pre}unknown key 'internal_force.{key}'; expected one of {sorted(known)}")
        try:
            return cls(**table)
        except ConfigError as exc:
            raise ConfigError(f"{pre}{exc}") from None


class GraspPrediction(NamedTuple):
    """The model's answer to a torque: ``f1``, ``f2`` (3,) the wrenches the arms apply to the beam
    (world frame), ``object`` (3,) the object wrench, ``internal`` (3,) ``(T, S, M)``, ``theta`` the
    chord angle (rad) they are expressed with, ``ddphi`` (6,) the joint accelerations."""

    f1: np.ndarray
    f2: np.ndarray
    object: np.ndarray
    internal: np.ndarray
    theta: float
    ddphi: np.ndarray


class ChainKinematics(NamedTuple):
    """The closed chain's kinematics at a joint state, with arm 1 as the chain's input (paper eq. 8):
    ``t1``, ``t2`` the arms' :class:`~controllers.model.arm.ArmTerms`; the beam pose ``q_r`` (3,) and
    rate ``dq_r`` (3,) from arm 1; ``W`` (3, 3) and ``k`` (3,) with ``qdd_r = W phidd_1 + k``;
    ``S2`` (3, 3) and ``sigma2`` (3,) with ``phidd_2 = S2 phidd_1 + sigma2`` (arm 2 following the beam)."""

    t1: Any
    t2: Any
    q_r: np.ndarray
    dq_r: np.ndarray
    W: np.ndarray
    k: np.ndarray
    S2: np.ndarray
    sigma2: np.ndarray

    @property
    def theta(self) -> float:
        return float(self.q_r[2])


def chain_kinematics(model: ClosedChainModel, phi: np.ndarray, dphi: np.ndarray) -> ChainKinematics:
    """:class:`ChainKinematics` of ``model`` at ``phi``, ``dphi`` (6,) rad, rad/s."""
    t1 = model.arms[0].terms(phi[:3], dphi[:3])
    t2 = model.arms[1].terms(phi[3:], dphi[3:])
    length, hl = model.length, 0.5 * model.length
    th = float(t1.pose[2] - model.grasp_angle)
    q_r = np.array([t1.pose[0] + hl * math.cos(th), t1.pose[1] + hl * math.sin(th), th])
    R01 = grasp_jacobian(1, q_r, length)
    W = np.linalg.solve(R01, t1.J)
    dq_r = W @ dphi[:3]
    k = np.linalg.solve(R01, t1.Jd_phid - grasp_jacobian_dot(1, q_r, dq_r, length) @ dq_r)
    R02 = grasp_jacobian(2, q_r, length)
    J2inv = np.linalg.inv(t2.J)
    S2 = J2inv @ R02 @ W
    sigma2 = J2inv @ (R02 @ k + grasp_jacobian_dot(2, q_r, dq_r, length) @ dq_r - t2.Jd_phid)
    return ChainKinematics(t1, t2, q_r, dq_r, W, k, S2, sigma2)


class LoadDistribution:
    """The wrench helper (module docstring): predicts the wrenches a torque produces on the model,
    moves its squeeze to the commanded internal force, and integrates the measured squeeze error.

    Args:
        model: the controller's own model.
        spec: what to regulate (default :class:`InternalForceSpec` ``()``: zero internal force).
        control_dt: the control step, s (the integral's step).

    One instance per controller: it holds the integral (:meth:`reset` clears it).
    """

    def __init__(self, model: ClosedChainModel, spec: InternalForceSpec | None = None, *, control_dt: float = 1e-3):
        if not isinstance(model, ClosedChainModel):
            raise ConfigError(f"model = {model!r}: expected a controllers.model.ClosedChainModel")
        spec = InternalForceSpec() if spec is None else spec
        if not isinstance(spec, InternalForceSpec):
            raise ConfigError(f"spec = {spec!r}: expected an InternalForceSpec")
        self.model, self.spec = model, spec
        self.control_dt = check_number("control_dt", control_dt, "s", positive=True)
        self.setpoint = np.array(spec.setpoint, dtype=float)
        self.reset()

    def reset(self) -> None:
        """Clear the integral of the squeeze error (a new run or episode)."""
        self.integral = np.zeros(3)
        self._t_last: float | None = None

    def _joint_space(self, meas: Any, js: JointSpaceModel | None) -> JointSpaceModel:
        if js is None:
            js = self.model.inverse_dynamics(meas.phi, meas.dphi, meas.q_f, meas.dq_f)
        return js

    def predict(self, meas: Any, tau: Any, js: JointSpaceModel | None = None) -> GraspPrediction:
        """What ``tau`` (6,) N m does on the model at the measured state: joint accelerations and
        the wrench pair, split into object wrench and internal force (module docstring).

        Args:
            meas: a :class:`~controllers.laws.contract.Measurement` (``phi``, ``dphi``, ``q_f``, ``dq_f``).
            tau: the six joint torques, N m.
            js: :meth:`~controllers.model.closed_chain.ClosedChainModel.inverse_dynamics` at ``meas``
                when the caller has it already.

        Returns:
            :class:`GraspPrediction`.
        """
        tau = np.asarray(tau, dtype=float)
        phi, dphi = np.asarray(meas.phi, dtype=float), np.asarray(meas.dphi, dtype=float)
        js = self._joint_space(meas, js)
        ch = chain_kinematics(self.model, phi, dphi)
        t1, t2, S2 = ch.t1, ch.t2, ch.S2
        x1 = tau[:3] - js.N_hat[:3]
        x2 = tau[3:] - js.N_hat[3:] - t2.M @ ch.sigma2
        ddphi1 = np.linalg.solve(js.M_hat[:3, :3] + S2.T @ t2.M @ S2, x1 + S2.T @ x2)
        ddphi2 = S2 @ ddphi1 + ch.sigma2
        f1 = np.linalg.solve(t1.J.T, tau[:3] - t1.M @ ddphi1 - t1.n - t1.G)
        f2 = np.linalg.solve(t2.J.T, tau[3:] - t2.M @ ddphi2 - t2.n - t2.G)
        split = wrench_split(f1, f2, ch.theta, self.model.length)
        return GraspPrediction(f1, f2, split.object, split.internal, ch.theta, np.concatenate([ddphi1, ddphi2]))

    # ------------------------------------------------------------------ measurement and command
    def measured(self, meas: Any) -> np.ndarray | None:
        """The internal force ``(T, S, M)`` of the measured wrist wrenches (``meas.f1``, ``meas.f2``)
        in the model's chord frame (from arm 1's encoders), or None without an arm-1 sensor."""
        f1 = getattr(meas, "f1", None)
        if f1 is None:
            return None
        return wrench_split(f1, meas.f2, self._theta(meas), self.model.length).internal

    def _theta(self, meas: Any) -> float:
        """The model's chord angle at the measured joint angles (arm 1's gripper, eq. 4), rad."""
        p = np.asarray(meas.phi, dtype=float)
        return float(p[0] + p[1] + p[2] - self.model.grasp_angle)

    def command(self, meas: Any) -> np.ndarray:
        """The internal force to command at this measurement: the setpoint plus the integral of the
        measured error, which advances once per new ``meas.t``."""
        spec = self.spec
        if spec.feedback and spec.ki > 0.0 and meas.t != self._t_last:
            self._t_last = meas.t
            f_meas = self.measured(meas)
            if f_meas is not None:
                self.integral *= 1.0 - spec.leak * self.control_dt
                self.integral += (spec.ki * self.control_dt) * (self.setpoint - f_meas)
                np.clip(self.integral, -spec.integral_limit, spec.integral_limit, out=self.integral)
        return self.setpoint + self.integral

    def regulate(self, meas: Any, tau: Any, js: JointSpaceModel | None = None) -> np.ndarray:
        """``tau`` (6,) with the squeeze feedback added: ``tau - R_hat^T g_2``, where ``(g_1, g_2)`` is
        the internal pair whose internal force is the integral ``I`` of the measured error (module
        docstring). On the model the result moves like ``tau`` and squeezes ``I`` more; for a law
        that computes its torque without :meth:`wrench` (a PD with gravity compensation, say) this
        is what holds the measured squeeze at its setpoint.

        Args:
            meas: the tick's :class:`~controllers.laws.contract.Measurement`.
            tau: the law's six joint torques, N m.
            js: :meth:`~controllers.model.closed_chain.ClosedChainModel.inverse_dynamics` at ``meas``,
                when the caller has it already.

        Returns:
            The torque (6,), N m.
        """
        correction = self.command(meas) - self.setpoint
        if not correction.any():
            return np.asarray(tau, dtype=float)
        js = self._joint_space(meas, js)
        _, g2 = split_wrench(np.zeros(3), correction, self._theta(meas), self.model.length)
        return np.asarray(tau, dtype=float) - js.R_hat_T @ g2

    def wrench(self, meas: Any, accel: Any, js: JointSpaceModel | None = None) -> np.ndarray:
        """The wrench ``f_2`` (3,) (N, N, N m, world frame) for ``tau = M_hat accel + N_hat - R_hat^T
        f_2``: arm 2's share of the object wrench that ``accel`` (6,) rad/s^2 asks of the beam, with
        the commanded internal force (setpoint plus the feedback's integral). The part of
        ``accel`` the chain cannot follow keeps its own push on the squeeze (module docstring).

        Args:
            meas: the tick's :class:`~controllers.laws.contract.Measurement`.
            accel: the law's joint acceleration command.
            js: :meth:`~controllers.model.closed_chain.ClosedChainModel.inverse_dynamics` at ``meas``.

        Returns:
            ``f_2`` (3,).
        """
        js = self._joint_space(meas, js)
        tau = js.M_hat @ np.asarray(accel, dtype=float)
        tau += js.N_hat
        pred = self.predict(meas, tau, js)  # with no wrench term: f_2 = what accel's off-chain part pushes
        _, f2 = split_wrench(pred.object, self.command(meas), pred.theta, self.model.length)
        return f2

    def torque(self, meas: Any, accel: Any, js: JointSpaceModel | None = None) -> np.ndarray:
        """Computed torque with load distribution: ``M_hat accel + N_hat - R_hat^T f_2``, ``f_2`` of
        :meth:`wrench` (6,) N m."""
        js = self._joint_space(meas, js)
        tau = js.M_hat @ np.asarray(accel, dtype=float)
        tau += js.N_hat
        return tau - js.R_hat_T @ self.wrench(meas, accel, js)
