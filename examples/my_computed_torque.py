"""Computed torque written from the controller contract alone, with the contract's wrench helper:

    cooparm run --controller examples/my_computed_torque.py:make --out runs/my-ct

The contract gives the controller its own model (``context.model``) and the wrench helper
(``context.load_distribution()``). The model's joint-space dynamics are ``M_hat phidd + N_hat =
tau + R_hat^T f2`` (paper eq. 9), so the torque for a joint acceleration ``a`` is ``M_hat a +
N_hat - R_hat^T f2``. Any ``f2`` gives the same motion on the model: it only sets how hard the two
arms squeeze the beam. ``loads.torque(meas, a)`` picks it (arm 2's share of the beam's load at the
scenario's internal-force setpoint, with integral feedback on the squeeze the wrist sensors measure)::

    a   = phidd_d + K_d ed + K_p e
    tau = M_hat a + N_hat - R_hat^T f2,   f2 = loads.wrench(meas, a)

Putting the sensed ``meas.f2`` in its place is the paper's choice: on the plant the squeeze then
builds up tick by tick until the torques saturate.
"""

from __future__ import annotations

import numpy as np

from controllers.laws import ControlContext, Measurement


class MyComputedTorque:
    name = "my-computed-torque"

    def __init__(self, context: ControlContext) -> None:
        self.loads = context.load_distribution()
        self.kp, self.kd = context.gains.vector("kp"), context.gains.vector("kd")

    def compute(self, t: float, meas: Measurement, ref) -> np.ndarray:
        accel = ref.ddphi + self.kd * (ref.dphi - meas.dphi) + self.kp * (ref.phi - meas.phi)
        return self.loads.torque(meas, accel)


def make(context: ControlContext) -> MyComputedTorque:
    """The factory that ``examples/my_computed_torque.py:make`` names."""
    return MyComputedTorque(context)
