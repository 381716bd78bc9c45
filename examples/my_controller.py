"""A controller of your own, in its own file outside the package, run through every entry point:

    cooparm run --controller examples/my_controller.py:make --duration 1 --out runs/my-controller
    cooparm sweep --controllers smc-sat,examples/my_controller.py:make --samples 2 --duration 0.5 --workers 2
    python examples/episode.py            # one dm_control episode of the `track` task

The contract (``controllers.laws.contract``): a factory takes the ``ControlContext`` (the
controller's own model, the scenario's gains, the control step, the torque limits, the options) and
returns an object with a ``name`` and ``compute(t, meas, ref)``, which may return just the six joint
torques (N m). The loop saturates them to the motors' limits.

This one is a decentralised PD on the joint errors plus the torque the controller's own model
needs for the reference's acceleration at the measured state (arms and beam: inertia, velocity
terms, gravity); no sliding surface::

    tau = m (2 k_p e + k_d ed) + (M_hat phidd_d + N_hat - R_hat^T f2),   m_j = 1 / (M_hat^-1)_jj

Each joint's gains are scaled by the inertia that joint feels when the others move freely, ``m_j``
(not by the whole ``M_hat`` as ``ct``), and the stiffness is twice the scenario's (damping ratio
0.71 instead of 1). With the diagonal of ``M_hat`` itself the coupled arms' fastest direction would
get several times the scenario's damping: with two ticks of delay and no noise that version saturated
in 57 % of its ticks (the first 1.5 s of the paper scenario).

Two arms on one beam leave three torque directions that only squeeze it, so the wrench ``f2`` that
arm 2 should apply is a choice: the contract's wrench helper (``context.load_distribution()``)
makes it. ``loads.torque(meas, accel)`` is ``M_hat accel + N_hat - R_hat^T f2`` with ``f2`` arm 2's
share of the beam's load at the scenario's internal-force setpoint, corrected by integral feedback
on the squeeze the two wrist sensors measure; that feedback also takes out what the PD term pushes
into the squeeze. (Feeding back the sensed ``meas.f2`` instead lets the squeeze build up until the
wrists saturate.)
"""

from __future__ import annotations

import numpy as np

from controllers.laws import ControlContext, Measurement


class FeedforwardPD:
    name = "feedforward-pd"

    def __init__(self, context: ControlContext) -> None:
        self.model = context.model
        self.loads = context.load_distribution()  # the wrench helper: load split and squeeze feedback
        # the scenario's kp, kd are the computed-torque gains (1/s^2, 1/s); times a joint inertia
        # (kg m^2) they become N m/rad and N m s/rad
        self.kp, self.kd = context.gains.vector("kp"), context.gains.vector("kd")

    def compute(self, t: float, meas: Measurement, ref) -> np.ndarray:
        e = ref.phi - meas.phi
        de = ref.dphi - meas.dphi
        inertia = 1.0 / np.diag(self.model.estimate_affine(meas.phi, meas.dphi, meas.q_f, meas.dq_f).B)
        feedforward = self.loads.torque(meas, ref.ddphi)  # M_hat phidd_d + N_hat - R_hat^T f2, f2 from the helper
        return inertia * (2.0 * self.kp * e + self.kd * de) + feedforward


def make(context: ControlContext) -> FeedforwardPD:
    """The factory that ``examples/my_controller.py:make`` names."""
    return FeedforwardPD(context)
