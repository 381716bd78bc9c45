"""The paper's sliding-mode laws (Al-Yahmadi & Hsia 2007, section II) on the shared surface.

Plant in joint space (paper eq. 9): ``phidd = A + B tau`` with ``(A, B)`` of
:meth:`controllers.model.closed_chain.ClosedChainModel.estimate`; the law only knows the estimates
``(A_hat, B_hat)`` of its own model. ``e = phi_d - phi``, ``r = Lambda e + ed`` (paper eq. 10).

* ``smc``     ``tau = B_hat^-1 (tau_eq + Gamma sign(r))``, ``tau_eq = phidd_d + Lambda ed - A_hat``.
* ``smc-sat`` the same with the boundary layer ``sat(r / Phi)`` in place of ``sign(r)``: inside
  the layer the switching term is the linear feedback ``Gamma_i r_i / Phi_i``.
* ``smc-paper`` ``smc-sat`` fed the sensed wrench, as the paper prints it (no load distribution).
"""

from __future__ import annotations

import numpy as np

from controllers.laws.surface import LawBase

__all__ = ["SlidingMode", "SlidingModePaper", "SlidingModeSat"]


class SlidingMode(LawBase):
    """Paper section II: ``tau = B_hat^-1 (phidd_d + Lambda ed - A_hat + Gamma s(r))``, ``s = sign``."""

    name = "smc"

    def switch(self, r: np.ndarray) -> np.ndarray:
        """``sign(r)`` elementwise (``layer="joint"``: the paper), or with ``layer="vector"`` the
        unit vector ``x / max|x_i|``, ``x = r / Phi`` (pure switching: no linear region; it keeps
        ``Gamma s`` parallel to ``r`` like the vector boundary layer, see
        :meth:`controllers.laws.surface.LawBase.boundary_layer`)."""
        if self.layer == "vector":
            x = r / self.phi_b
            peak = float(np.max(np.abs(x)))
            return x / peak if peak > 0 else np.zeros_like(x)
        return np.sign(r)

    def torque(self, meas, ref, e, de, r):
        s = self.switch(r)
        accel = self.lam * de
        accel += ref.ddphi
        accel += self.gamma * s
        return self._torque_for(meas, accel), s


class SlidingModeSat(SlidingMode):
    """:class:`SlidingMode` with the boundary layer ``s(r) = sat(r / Phi)`` elementwise."""

    name = "smc-sat"

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.layer_width = self.phi_b  # outside it the sliding condition must hold

    def switch(self, r: np.ndarray) -> np.ndarray:
        return self.boundary_layer(r)


class SlidingModePaper(SlidingModeSat):
    """The paper's law as printed (section II): :class:`SlidingModeSat` with ``A_hat`` built from the
    sensed wrench ``f_2`` and no load distribution (``f2_source = "measured"``, ``f2_blend = 0``
    unless a scenario sets them). Kept for the paper's comparison: on the plant the squeeze that the
    sensed wrench leaves uncontrolled builds up until the torques saturate."""

    name = "smc-paper"

    def __init__(self, *args, f2_source: str = "measured", **kwargs) -> None:
        super().__init__(*args, f2_source=f2_source, **kwargs)
