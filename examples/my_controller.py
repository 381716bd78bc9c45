"""A controller of your own, in its own file outside the package, run through every entry point:

    cooparm run --controller examples/my_controller.py:make --duration 1 --out runs/my-controller
    cooparm sweep --controllers smc-sat,examples/my_controller.py:make --samples 2 --duration 0.5 --workers 2
    python examples/episode.py            # one dm_control episode of the `track` task

The contract (``controllers.laws.contract``): a factory takes the ``ControlContext`` (the
controller's own model, the scenario's gains, the control step, the torque limits, the options) and
returns an object with a ``name`` and ``compute(t, meas, ref)``, which may return just the six joint
torques (N m). The loop saturates them to the motors' limits.

This one is PD on the joint errors plus the static load the controller's own model predicts at the
measured pose (arms and beam under gravity, with the sensed wrist wrench): no feedforward of the
reference's acceleration, no sliding surface::

    tau = K_p e + K_d ed + (N_hat - R_hat^T f2) at (phi, dphi = 0, q_f, dq_f = 0)
"""

from __future__ import annotations

import numpy as np

from controllers.laws import ControlContext, Measurement


class ModelGravityPD:
    name = "model-gravity-pd"

    def __init__(self, context: ControlContext) -> None:
        self.model = context.model
        # the scenario's kp, kd are the computed-torque gains (1/s^2, 1/s): scaled by a joint inertia
        # of the arms' order (kg m^2) they become N m/rad and N m s/rad
        inertia = 3.0
        self.kp = inertia * context.gains.vector("kp")
        self.kd = inertia * context.gains.vector("kd")

    def compute(self, t: float, meas: Measurement, ref) -> np.ndarray:
        e = ref.phi - meas.phi
        de = ref.dphi - meas.dphi
        still = np.zeros_like(meas.dphi)
        js = self.model.inverse_dynamics(meas.phi, still, meas.q_f, np.zeros_like(meas.dq_f))
        load = js.N_hat - js.R_hat_T @ meas.f2
        return self.kp * e + self.kd * de + load


def make(context: ControlContext) -> ModelGravityPD:
    """The factory that ``examples/my_controller.py:make`` names."""
    return ModelGravityPD(context)
