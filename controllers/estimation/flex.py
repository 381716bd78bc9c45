"""The model's flexible coordinates as a few vibration modes plus a quasi-static rest
(``docs/estimation.md``, "Beam").

The flexible rows of paper eq. (1), with the grasps clamped and the velocity terms dropped
(``thetad^2 Phi q_f`` is 1e-6 of ``K_q q_f`` at the carries' rates)::

    M_ff qdd_f + K_q q_f = -(b a_n + c alpha),   a_n = -sin(theta) pdd_ox + cos(theta) pdd_oy + g cos(theta)

``a_n`` (m/s^2) is the floating frame's acceleration normal to the chord plus gravity's normal
component, ``alpha = thetadd`` (rad/s^2), ``b_i = int mu B_i``, ``c_i = int mu v B_i``
(:class:`~controllers.model.bspline_beam.BeamIntegrals`). With the modes ``K_q V = M_ff V Omega^2``
(``V^T M_ff V = I``) scaled to a unit peak deflection, ``s_k = V_k / p_k``, ``q_f = S eta``::

    etadd_k + 2 zeta omega_k etad_k + omega_k^2 (eta_k - delta_k) = l_k . (a_n, alpha),   l_k = -p_k V_k^T [b, c]

``delta_k`` (m) is the mode's static offset that the model's error leaves (a random walk in the
filter). Modes with ``omega_k / 2 pi`` above the cut-off are quasi-static:
``q_qs = -V_h Omega_h^-2 V_h^T [b, c] (a_n, alpha)``, shape (n,).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from controllers.model.bspline_beam import BSplineBeam

__all__ = ["FlexModes"]


class FlexModes:
    """Modal truncation of ``beam``'s clamped-clamped flexible coordinates.

    Args:
        beam: the model's beam.
        cutoff_hz: modes at or below this frequency (Hz) are kept as dynamic states.
        damping: modal damping ratio ``zeta`` of the kept modes.

    Attributes: ``shapes`` (n, r) unit-peak mode shapes in ``q_f``; ``omega`` (r,) rad/s; ``load``
    (r, 2) the modal acceleration per unit ``(a_n, alpha)``; ``quasi_static`` (n, 2) ``q_qs`` per
    unit ``(a_n, alpha)``; ``frequencies`` (n,) Hz, all modes.
    """

    def __init__(self, beam: BSplineBeam, *, cutoff_hz: float, damping: float) -> None:
        I = beam.integrals
        w2, V = scipy.linalg.eigh(I.K, I.Phi)  # V^T Phi V = I
        w2 = np.maximum(w2, 0.0)
        omega = np.sqrt(w2)
        v = np.linspace(-0.5 * beam.length, 0.5 * beam.length, 401)
        peak = np.max(np.abs(beam.basis(v) @ V), axis=0)  # (n,) m of deflection per unit mass-normalised coordinate
        keep = omega / (2.0 * math.pi) <= cutoff_hz
        bc = np.column_stack([I.b, I.c])  # (n, 2)
        self.frequencies = omega / (2.0 * math.pi)
        self.shapes = V[:, keep] / peak[keep]
        self.omega = omega[keep]
        self.load = -(peak[keep, None] * (V[:, keep].T @ bc))
        Vh = V[:, ~keep]
        self.quasi_static = -(Vh / w2[~keep]) @ (Vh.T @ bc)
        self.damping = float(damping)

    @property
    def count(self) -> int:
        """Number of kept (dynamic) modes ``r``."""
        return len(self.omega)

    def discretise(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(F, G)`` of the kept modes over one step ``dt`` (s) with the modal forcing held:
        ``x+ = F x + G f``, state ``x = (eta, etad, delta)`` (3r,), forcing ``f = load (a_n, alpha)``
        (r,); exact (matrix exponential of the continuous system)."""
        r = self.count
        A = np.zeros((3 * r, 3 * r))
        B = np.zeros((3 * r, r))
        eye = np.eye(r)
        w2 = np.diag(self.omega**2)
        A[:r, r : 2 * r] = eye
        A[r : 2 * r, :r] = -w2
        A[r : 2 * r, r : 2 * r] = -2.0 * self.damping * np.diag(self.omega)
        A[r : 2 * r, 2 * r :] = w2
        B[r : 2 * r] = eye
        aug = np.zeros((4 * r, 4 * r))
        aug[: 3 * r, : 3 * r] = A
        aug[: 3 * r, 3 * r :] = B
        E = scipy.linalg.expm(aug * dt)
        return E[: 3 * r, : 3 * r], E[: 3 * r, 3 * r :]
