"""Closed-form dynamics and kinematics of a planar three-link arm (Al-Yahmadi & Hsia 2007, eq. 2).

Paper eq. (2): ``M_j(phi) phidd + N_j(phi, phid) phid + G_j(phi) = tau_j - J_j(phi)^T f_j`` where
``f_j = (f_x, f_y, m)`` (N, N, N m) is the wrench arm j applies to the beam at the gripper origin,
in the world frame; the beam pushes back with ``-f_j``.

Conventions (``controllers/params.py``): relative joint angles ``phi = (phi_1, phi_2, phi_3)``
(rad); link k's absolute angle ``a_k = phi_1 + ... + phi_k`` from +x toward +y; uniform links with
the centre of mass at mid-length and central inertia ``I_k``; gravity ``-g e_y``; the gripper frame
at the tip of link 3 with pose ``(x, y, psi)``, ``psi = a_3``.

Derivation (see ``docs/model_derivation.md``): with ``a = T phi`` (``T`` lower-triangular ones) and
``d_ki = L_i`` for ``i < k``, ``L_k / 2`` for ``i = k``, the kinetic energy is
``1/2 ad^T H(a) ad`` with ``H_ij = C_ij cos(a_i - a_j)``,
``C_ij = sum_{k >= max(i,j)} m_k d_ki d_kj + delta_ij I_i``. The Christoffel matrix in absolute
coordinates is ``N^a_ij = C_ij sin(a_i - a_j) ad_j``; as ``T`` is constant,
``M = T^T H T``, ``N = T^T N^a T`` (Christoffel symbols transform as tensors under a linear change
of coordinates), ``G = T^T (g cos(a_i) sum_{k >= i} m_k d_ki)_i``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["ArmTerms", "PlanarArm", "WorkspaceError"]


class WorkspaceError(ValueError):
    """A pose is out of an arm's reach or too close to its elbow singularity."""


class ArmTerms(NamedTuple):
    """Everything eq. (2) and the grasp kinematics need at one state.

    ``M (3, 3)`` kg m^2, ``n = N phid (3,)`` N m, ``G (3,)`` N m, ``pose = (x, y, psi) (3,)``,
    ``J (3, 3)`` (m/rad and 1), ``Jd_phid = dJ/dt phid (3,)`` (m/s^2, rad/s^2).
    """

    M: np.ndarray
    n: np.ndarray
    G: np.ndarray
    pose: np.ndarray
    J: np.ndarray
    Jd_phid: np.ndarray


def _vec(name: str, value: np.ndarray, n: int) -> np.ndarray:
    out = np.asarray(value, dtype=float)
    if out.shape != (n,):
        raise ValueError(f"{name} has shape {out.shape}, expected ({n},)")
    return out


class PlanarArm:
    """A planar 3R arm with uniform links (paper section III; lengths m, masses kg, inertias kg m^2)."""

    def __init__(
        self,
        link_lengths: tuple[float, float, float],
        link_masses: tuple[float, float, float],
        link_inertias: tuple[float, float, float],
        base: tuple[float, float],
        *,
        gravity: float = 9.81,
    ) -> None:
        self.L = _vec("link_lengths", link_lengths, 3)
        self.m = _vec("link_masses", link_masses, 3)
        self.I = _vec("link_inertias", link_inertias, 3)
        self.base = _vec("base", base, 2)
        if min(self.L.min(), self.m.min(), self.I.min()) <= 0:
            raise ValueError("link lengths, masses and inertias must be positive")
        self.gravity = float(gravity)
        L, m = self.L, self.m
        d = np.zeros((3, 3))  # d[k, i]: lever of link i's angle on link k's centre of mass
        for k in range(3):
            d[k, :k] = L[:k]
            d[k, k] = L[k] / 2.0
        self._C = np.einsum("k,ki,kj->ij", m, d, d) + np.diag(self.I)
        self._w = m @ d  # w_i = sum_k m_k d_ki
        self._T = np.tril(np.ones((3, 3)))

    # ------------------------------------------------------------------ kinematics
    def forward_kinematics(self, phi: np.ndarray) -> np.ndarray:
        """Gripper pose ``(x, y, psi)`` (m, m, rad) in the world frame, shape (3,)."""
        a = np.cumsum(_vec("phi", phi, 3))
        return np.array([self.base[0] + self.L @ np.cos(a), self.base[1] + self.L @ np.sin(a), a[2]])

    def joint_positions(self, phi: np.ndarray) -> np.ndarray:
        """Base, elbow, wrist and gripper origin, shape (4, 2) in m (for drawing)."""
        a = np.cumsum(_vec("phi", phi, 3))
        seg = self.L[:, None] * np.stack([np.cos(a), np.sin(a)], axis=1)
        return np.vstack([self.base, self.base + np.cumsum(seg, axis=0)])

    def jacobian(self, phi: np.ndarray) -> np.ndarray:
        """``J = d(x, y, psi)/d phi``, shape (3, 3): column j sums the links i >= j."""
        return self.terms(phi, np.zeros(3)).J

    def jacobian_dot(self, phi: np.ndarray, dphi: np.ndarray) -> np.ndarray:
        """``dJ/dt`` along ``dphi``, shape (3, 3)."""
        a = np.cumsum(_vec("phi", phi, 3))
        ad = np.cumsum(_vec("dphi", dphi, 3))
        Lc, Ls = self.L * np.cos(a) * ad, self.L * np.sin(a) * ad
        out = np.zeros((3, 3))
        out[0] = -np.cumsum(Lc[::-1])[::-1]
        out[1] = -np.cumsum(Ls[::-1])[::-1]
        return out

    def inverse_kinematics(self, pose: np.ndarray, *, elbow: int = 1, margin: float = 0.0) -> np.ndarray:
        """Joint angles reaching the gripper pose ``(x, y, psi)``; ``sign(phi_2) = elbow``.

        Wrist ``w = (x, y) - L_3 (cos psi, sin psi)``; ``cos phi_2 = (|w - base|^2 - L1^2 - L2^2) /
        (2 L1 L2)``; ``phi_1 = atan2(w - base) - atan2(L2 sin phi_2, L1 + L2 cos phi_2)``;
        ``phi_3 = psi - phi_1 - phi_2``. ``phi_1`` and ``phi_3`` are wrapped to (-pi, pi].
        Raises :class:`WorkspaceError` out of reach or when ``|sin phi_2| < margin``.
        """
        x, y, psi = _vec("pose", pose, 3)
        if elbow not in (1, -1):
            raise ValueError(f"elbow = {elbow!r}: expected 1 or -1")
        L1, L2, L3 = self.L
        wx = x - L3 * math.cos(psi) - self.base[0]
        wy = y - L3 * math.sin(psi) - self.base[1]
        d2 = wx * wx + wy * wy
        c2 = (d2 - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
        if abs(c2) > 1.0:
            raise WorkspaceError(
                f"gripper pose ({x:.4g}, {y:.4g}, {psi:.4g}) puts the wrist {math.sqrt(d2):.4g} m from "
                f"the base, expected between {abs(L1 - L2):.4g} and {L1 + L2:.4g} m"
            )
        s2 = elbow * math.sqrt(max(0.0, 1.0 - c2 * c2))
        if abs(s2) < margin:
            raise WorkspaceError(
                f"gripper pose ({x:.4g}, {y:.4g}, {psi:.4g}) needs |sin phi_2| = {abs(s2):.3g}, "
                f"expected >= singularity margin {margin:.3g}"
            )
        p2 = math.atan2(s2, c2)
        p1 = math.atan2(wy, wx) - math.atan2(L2 * s2, L1 + L2 * c2)
        p1 = math.remainder(p1, 2.0 * math.pi)
        p3 = math.remainder(psi - p1 - p2, 2.0 * math.pi)
        return np.array([p1, p2, p3])

    # ------------------------------------------------------------------ dynamics, eq. (2)
    def terms(self, phi: np.ndarray, dphi: np.ndarray) -> ArmTerms:
        """All state-dependent terms of eq. (2) and the gripper kinematics at ``(phi, dphi)``."""
        a = np.cumsum(_vec("phi", phi, 3))
        ad = np.cumsum(_vec("dphi", dphi, 3))
        ca, sa = np.cos(a), np.sin(a)
        Lc, Ls = self.L * ca, self.L * sa
        D = a[:, None] - a[None, :]
        CcD, CsD = self._C * np.cos(D), self._C * np.sin(D)
        T = self._T
        M = T.T @ CcD @ T
        n = T.T @ (CsD @ (ad * ad))
        G = T.T @ (self.gravity * self._w * ca)
        J = np.ones((3, 3))
        J[0] = -np.cumsum(Ls[::-1])[::-1]
        J[1] = np.cumsum(Lc[::-1])[::-1]
        pose = np.array([self.base[0] + Lc.sum(), self.base[1] + Ls.sum(), a[2]])
        Jd = np.array([-(Lc @ (ad * ad)), -(Ls @ (ad * ad)), 0.0])
        return ArmTerms(M, n, G, pose, J, Jd)

    def mass_matrix(self, phi: np.ndarray) -> np.ndarray:
        """``M_j(phi)`` of eq. (2), symmetric positive definite, shape (3, 3), kg m^2."""
        a = np.cumsum(_vec("phi", phi, 3))
        return self._T.T @ (self._C * np.cos(a[:, None] - a[None, :])) @ self._T

    def coriolis_matrix(self, phi: np.ndarray, dphi: np.ndarray) -> np.ndarray:
        """Christoffel-consistent ``N_j(phi, dphi)`` of eq. (2), shape (3, 3), so that
        ``dM/dt - 2 N`` is skew-symmetric (paper Property 2)."""
        a = np.cumsum(_vec("phi", phi, 3))
        ad = np.cumsum(_vec("dphi", dphi, 3))
        Na = self._C * np.sin(a[:, None] - a[None, :]) * ad[None, :]
        return self._T.T @ Na @ self._T

    def gravity_torque(self, phi: np.ndarray) -> np.ndarray:
        """``G_j(phi) = dV/dphi`` of eq. (2), shape (3,), N m."""
        a = np.cumsum(_vec("phi", phi, 3))
        return self._T.T @ (self.gravity * self._w * np.cos(a))

    def kinetic_energy(self, phi: np.ndarray, dphi: np.ndarray) -> float:
        """``1/2 phid^T M phid`` (J)."""
        dphi = _vec("dphi", dphi, 3)
        return 0.5 * float(dphi @ self.mass_matrix(phi) @ dphi)

    def potential_energy(self, phi: np.ndarray) -> float:
        """Gravity potential ``g sum_k m_k y_ck`` relative to the base height (J)."""
        a = np.cumsum(_vec("phi", phi, 3))
        return float(self.gravity * self._w @ np.sin(a))

    def forward_dynamics(
        self, phi: np.ndarray, dphi: np.ndarray, tau: np.ndarray, wrench: np.ndarray | None = None
    ) -> np.ndarray:
        """``phidd = M^-1 (tau - J^T f - N phid - G)`` from eq. (2), shape (3,)."""
        t = self.terms(phi, dphi)
        rhs = _vec("tau", tau, 3) - t.n - t.G
        if wrench is not None:
            rhs = rhs - t.J.T @ _vec("wrench", wrench, 3)
        return np.linalg.solve(t.M, rhs)
