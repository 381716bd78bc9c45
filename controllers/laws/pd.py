"""PD with gravity compensation and no beam model: ``tau = K_p e + K_d ed + G_arm(phi) + J^T f_share``.

``G_arm`` is the gravity torque of the arms' own links; with ``beam_share=True`` (default) each grasp
also carries a static share of the beam weight, ``f_share = (0, m_beam g / 2, 0)`` (vertical force,
no moment). That is the symmetric solution of the beam's static balance at any pose (the moments of
the two end forces about the beam centre cancel), it needs only the beam mass, and it leaves the
beam's statically indeterminate internal wrench at zero. What the joint PD adds to the squeeze on
the plant, the contract's squeeze feedback removes (``f2_source = "regulated"``, the default:
:meth:`controllers.laws.loads.LoadDistribution.regulate`, which uses the model only for the grasp
geometry); ``f2_source = "measured"`` is the plain law.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from controllers.laws.gains import N_JOINTS, Gains
from controllers.laws.surface import LawBase
from controllers.model.closed_chain import ClosedChainModel

__all__ = ["PDGravity"]


class PDGravity(LawBase):
    """``tau = K_p e + K_d ed + G_arm(phi) + J^T (0, m_beam g / 2, 0)`` per arm (module docstring)."""

    name = "pd"
    gain_design = None
    distributes_load = False  # its torque is not computed torque: compute() adds the squeeze feedback

    def __init__(self, model: ClosedChainModel, *, gains: Gains, beam_share: bool = True, **kw: Any) -> None:
        super().__init__(model, gains=gains, **kw)
        self.beam_share = bool(beam_share)
        self._f_share = np.array([0.0, 0.5 * model.beam.integrals.mass * model.beam.gravity, 0.0])

    def torque(self, meas, ref, e, de, r):
        g = self.gains
        phi = np.asarray(meas.phi, dtype=float)
        tau = g.vector("kp") * e + g.vector("kd") * de
        for j, arm in enumerate(self.model.arms):
            pj = phi[3 * j : 3 * j + 3]
            tau[3 * j : 3 * j + 3] += arm.gravity_torque(pj)
            if self.beam_share:
                tau[3 * j : 3 * j + 3] += arm.jacobian(pj).T @ self._f_share
        return tau, np.zeros(N_JOINTS)
