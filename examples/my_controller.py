"""A controller of your own, in its own file outside the package, run through every entry point:

    cooparm run --controller examples/my_controller.py:make --duration 1 --out runs/my-controller
    cooparm sweep --controllers smc-sat,examples/my_controller.py:make --samples 2 --duration 0.5 --workers 2
    python examples/episode.py            # one dm_control episode of the `track` task

The contract (``controllers.laws.contract``): a factory takes the ``ControlContext`` (the
controller's own model, the scenario's gains, the control step, the torque limits, the options) and
returns an object with a ``name`` and ``compute(t, meas, ref)``, which may return just the six joint
torques (N m). The loop saturates them to the motors' limits.

This one is a decentralised PD on the joint errors, each joint's gains scaled by its own inertia
(the diagonal of the model's ``M_hat``, not the whole matrix as ``ct``), plus the torque the
controller's own model needs for the reference's acceleration at the measured state (arms and beam:
inertia, velocity terms, gravity); no sliding surface::

    tau = diag(M_hat) (k_p e + k_d ed) + (M_hat phidd_d + N_hat - R_hat^T f2)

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
        inertia = np.diag(self.model.inverse_dynamics(meas.phi, meas.dphi, meas.q_f, meas.dq_f).M_hat)
        feedforward = self.loads.torque(meas, ref.ddphi)  # M_hat phidd_d + N_hat - R_hat^T f2, f2 from the helper
        return inertia * (self.kp * e + self.kd * de) + feedforward


def make(context: ControlContext) -> FeedforwardPD:
    """The factory that ``examples/my_controller.py:make`` names."""
    return FeedforwardPD(context)
