"""The torque-space sliding-mode law ``smc-torque`` (Slotine & Sastry 1983; Slotine & Li, *Applied
Nonlinear Control*, section 9.2), beside the paper's ``smc`` / ``smc-sat``.

With the reduced closed-chain dynamics ``M phidd + N = tau + R^T f_2`` (paper eq. 9; ``M`` the
block-diagonal reduced inertia, :meth:`controllers.model.closed_chain.ClosedChainModel.inverse_dynamics`),
``e = phi_d - phi``, ``r = Lambda e + ed`` and the reference acceleration ``a = phidd_d + Lambda ed``::

    tau = M_hat (a + k_d r) + N_hat - R_hat^T f_2 + K sat(r / Phi)          (elementwise sat)

so that ``M rd = Delta - k_d M_hat r - K sat(r / Phi)`` with the torque-space model error
``Delta = (M - M_hat) a + (N - N_hat) - (R^T - R_hat^T) f_2``. The paper's law puts its switching
term through ``M_hat`` in acceleration space (``M_hat Gamma s``), and its sliding condition then
needs ``C = M^-1 M_hat`` to be positive definite (or an M-matrix, per joint); here the gain acts on
``M rd`` directly and the Lyapunov function ``V = 1/2 r^T M r`` (``M`` the true reduced inertia)
takes the coupling out: ``dV/dt = r^T (Delta - K s) - k_d r^T M_hat r + 1/2 r^T Mdot r``. With
elementwise bounds ``|Delta_i| <= delta_i`` and ``K_i > delta_i``, each joint's switching term
leaves at most ``c_i = Phi_i delta_i^2 / (4 K_i)``; the damping (Slotine & Li's ``K_D s``, here
``K_D = k_d M_hat``) and ``||Mdot|| <= mu`` give ``dV/dt <= sum c_i - beta V`` with
``beta = 2 k_d lambda_min(M_hat, M) - mu / lambda_min(M)``: ``V`` ends below ``sum c_i / beta``
exponentially, and ``K = 1.5 delta`` exists for any bounded uncertainty.
The design and the guaranteed bound are :func:`controllers.laws.design.design_torque_gain` and
:meth:`~controllers.laws.design.TorqueDesign.bound`; the derivation is ``docs/sliding_mode.md``, § 2.

Gains: ``gamma`` holds ``K`` (N m, not rad/s^2 as for the paper's law), ``layer_width`` ``Phi``
(rad/s) and ``kd`` the damping ``k_d`` (1/s, in acceleration space through ``M_hat`` as for ``ct``;
the scenarios' ``kd = 2 Lambda = 160 1/s``). A scenario's ``torque_layer_bandwidth`` ``b``
(default its ``layer_bandwidth``, the paper law's layer pole) sets the layer so that the loop
inside it (damping and switching together) is no faster than ``b``: ``Phi_i = K_i / ((b - k_d) nu
m_i)`` (:meth:`controllers.laws.design.TorqueDesign.layer_width`, ``docs/sliding_mode.md`` § 2).
The shipped scenarios set ``b = 420 1/s``, 1.4 x ``smc-sat``'s 300 1/s: the measured point of the
trade-off between position error and torque total variation at which, over ``cooparm evaluate``'s
benchmark v1, this law's median ratios to ``smc-sat`` are 0.92 and 0.977 (1.10 and 0.975 at
300 1/s), every run within its bound; a measured point of that benchmark, not a derived optimum.
The wrench ``f_2`` is the paper's (sensed, with ``f2_blend``) or the least-norm one, as for the
other laws. ``layer``: the guarantee is derived
for the elementwise layer, which this law always uses; a scenario's ``layer = "vector"`` (meant for
the paper's law) is accepted and does not change it.
"""

from __future__ import annotations

import numpy as np

from controllers.laws.surface import LawBase

__all__ = ["SlidingModeTorque"]


class SlidingModeTorque(LawBase):
    """``tau = M_hat (phidd_d + Lambda ed + k_d r) + N_hat - R_hat^T f_2 + K sat(r / Phi)`` (module docstring)."""

    name = "smc-torque"
    gain_design = "torque"

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.layer_width = self.phi_b  # the layer of the law (its guarantee is a box around it)
        self.kd = self.gains.vector("kd")

    def torque(self, meas, ref, e, de, r):
        s = np.clip(r / self.phi_b, -1.0, 1.0)
        accel = self.lam * de
        accel += ref.ddphi
        accel += self.kd * r  # the damping K_D r, K_D = kd M_hat (symmetric positive definite)
        tau = self._torque_for(meas, accel)
        tau += self.gamma * s
        return tau, s
