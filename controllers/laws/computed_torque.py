"""Computed torque on the controller's model: ``tau = B_hat^-1 (phidd_d + K_d ed + K_p e - A_hat)``,
no switching (the baseline the sliding-mode laws are compared with; ``K_p = Lambda^2``,
``K_d = 2 Lambda`` in the scenarios)."""

from __future__ import annotations

import numpy as np

from controllers.laws.gains import N_JOINTS
from controllers.laws.surface import LawBase

__all__ = ["ComputedTorque"]


class ComputedTorque(LawBase):
    """``tau = B_hat^-1 (phidd_d + K_d ed + K_p e - A_hat)`` on the same model, no switching."""

    name = "ct"
    gain_design = None

    def torque(self, meas, ref, e, de, r):
        g = self.gains
        accel = np.asarray(ref.ddphi, dtype=float) + g.vector("kd") * de + g.vector("kp") * e
        return self._torque_for(meas, accel), np.zeros(N_JOINTS)
