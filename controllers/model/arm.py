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

from controllers.errors import WorkspaceError

__all__ = ["ArmTerms", "PlanarArm", "WorkspaceError"]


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


def check_vector(name: str, value: np.ndarray, n: int) -> np.ndarray:
    """``value`` as a float array of shape (n,), else ValueError "name has shape (m,), expected (n,)"."""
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
        self.L = check_vector("link_lengths", link_lengths, 3)
        self.m = check_vector("link_masses", link_masses, 3)
        self.I = check_vector("link_inertias", link_inertias, 3)
        self.base = check_vector("base", base, 2)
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
        self._Cl, self._Ll, self._wl = self._C.tolist(), self.L.tolist(), self._w.tolist()
        self._bx, self._by = float(self.base[0]), float(self.base[1])

    # ------------------------------------------------------------------ kinematics
    def forward_kinematics(self, phi: np.ndarray) -> np.ndarray:
        """Gripper pose ``(x, y, psi)`` (m, m, rad) in the world frame, shape (3,)."""
        a = np.cumsum(check_vector("phi", phi, 3))
        return np.array([self.base[0] + self.L @ np.cos(a), self.base[1] + self.L @ np.sin(a), a[2]])

    def joint_positions(self, phi: np.ndarray) -> np.ndarray:
        """Base, elbow, wrist and gripper origin, shape (4, 2) in m (for drawing)."""
        a = np.cumsum(check_vector("phi", phi, 3))
        seg = self.L[:, None] * np.stack([np.cos(a), np.sin(a)], axis=1)
        return np.vstack([self.base, self.base + np.cumsum(seg, axis=0)])

    def jacobian(self, phi: np.ndarray) -> np.ndarray:
        """``J = d(x, y, psi)/d phi``, shape (3, 3): column j sums the links i >= j."""
        a = np.cumsum(check_vector("phi", phi, 3))
        J = np.ones((3, 3))
        J[0] = -np.cumsum((self.L * np.sin(a))[::-1])[::-1]
        J[1] = np.cumsum((self.L * np.cos(a))[::-1])[::-1]
        return J

    def jacobian_dot(self, phi: np.ndarray, dphi: np.ndarray) -> np.ndarray:
        """``dJ/dt`` along ``dphi``, shape (3, 3)."""
        a = np.cumsum(check_vector("phi", phi, 3))
        ad = np.cumsum(check_vector("dphi", dphi, 3))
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
        x, y, psi = check_vector("pose", pose, 3)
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
        """All state-dependent terms of eq. (2) and the gripper kinematics at ``(phi, dphi)``.

        The same formulas as :meth:`mass_matrix`, :meth:`coriolis_matrix`, :meth:`gravity_torque`,
        :meth:`jacobian`, :meth:`jacobian_dot`, which the tests compare against this method.
        """
        p = check_vector("phi", phi, 3).tolist()
        d = check_vector("dphi", dphi, 3).tolist()
        M, n, G, pose, J, Jd = self.scalar_terms(p, d)
        return ArmTerms(np.array(M), np.array(n), np.array(G), np.array(pose), np.array(J), np.array(Jd))

    def scalar_terms(self, phi: list[float], dphi: list[float]) -> tuple:
        """:meth:`terms` as nested tuples of Python floats (``M``, ``n``, ``G``, ``pose``, ``J``,
        ``Jd_phid``), from lists of three floats: the control tick's hot path, where a 3-link arm is
        too small for numpy's per-call cost to pay off. No input check."""
        p1, p2, p3 = phi
        d1, d2, d3 = dphi
        a1, a2, a3 = p1, p1 + p2, p1 + p2 + p3
        w1, w2, w3 = d1, d1 + d2, d1 + d2 + d3  # absolute rates
        c1, c2, c3 = math.cos(a1), math.cos(a2), math.cos(a3)
        s1, s2, s3 = math.sin(a1), math.sin(a2), math.sin(a3)
        C, L, g, w = self._Cl, self._Ll, self.gravity, self._wl
        # cos / sin of (a_i - a_j), i < j
        k12, k13, k23 = c1 * c2 + s1 * s2, c1 * c3 + s1 * s3, c2 * c3 + s2 * s3
        z12, z13, z23 = s1 * c2 - c1 * s2, s1 * c3 - c1 * s3, s2 * c3 - c2 * s3
        H11, H22, H33 = C[0][0], C[1][1], C[2][2]
        H12, H13, H23 = C[0][1] * k12, C[0][2] * k13, C[1][2] * k23
        # M = T^T H T: M_ij = sum_{k >= i, l >= j} H_kl
        M33 = H33
        M23 = H23 + H33
        M22 = H22 + 2.0 * H23 + H33
        M13 = H13 + H23 + H33
        M12 = H12 + H13 + H22 + 2.0 * H23 + H33
        M11 = H11 + 2.0 * (H12 + H13 + H23) + H22 + H33
        # velocity products in absolute coordinates: v_i = sum_j C_ij sin(a_i - a_j) w_j^2
        q1, q2, q3 = w1 * w1, w2 * w2, w3 * w3
        v1 = C[0][1] * z12 * q2 + C[0][2] * z13 * q3
        v2 = -C[0][1] * z12 * q1 + C[1][2] * z23 * q3
        v3 = -C[0][2] * z13 * q1 - C[1][2] * z23 * q2
        G3 = g * w[2] * c3
        G2 = G3 + g * w[1] * c2
        G1 = G2 + g * w[0] * c1
        Lc1, Lc2, Lc3 = L[0] * c1, L[1] * c2, L[2] * c3
        Ls1, Ls2, Ls3 = L[0] * s1, L[1] * s2, L[2] * s3
        M = ((M11, M12, M13), (M12, M22, M23), (M13, M23, M33))
        n = (v1 + v2 + v3, v2 + v3, v3)
        G = (G1, G2, G3)
        pose = (self._bx + Lc1 + Lc2 + Lc3, self._by + Ls1 + Ls2 + Ls3, a3)
        J = (
            (-(Ls1 + Ls2 + Ls3), -(Ls2 + Ls3), -Ls3),
            (Lc1 + Lc2 + Lc3, Lc2 + Lc3, Lc3),
            (1.0, 1.0, 1.0),
        )
        Jd = (-(Lc1 * q1 + Lc2 * q2 + Lc3 * q3), -(Ls1 * q1 + Ls2 * q2 + Ls3 * q3), 0.0)
        return M, n, G, pose, J, Jd

    def mass_matrix(self, phi: np.ndarray) -> np.ndarray:
        """``M_j(phi)`` of eq. (2), symmetric positive definite, shape (3, 3), kg m^2."""
        a = np.cumsum(check_vector("phi", phi, 3))
        return self._T.T @ (self._C * np.cos(a[:, None] - a[None, :])) @ self._T

    def coriolis_matrix(self, phi: np.ndarray, dphi: np.ndarray) -> np.ndarray:
        """Christoffel-consistent ``N_j(phi, dphi)`` of eq. (2), shape (3, 3), so that
        ``dM/dt - 2 N`` is skew-symmetric (paper Property 2)."""
        a = np.cumsum(check_vector("phi", phi, 3))
        ad = np.cumsum(check_vector("dphi", dphi, 3))
        Na = self._C * np.sin(a[:, None] - a[None, :]) * ad[None, :]
        return self._T.T @ Na @ self._T

    def gravity_torque(self, phi: np.ndarray) -> np.ndarray:
        """``G_j(phi) = dV/dphi`` of eq. (2), shape (3,), N m."""
        a = np.cumsum(check_vector("phi", phi, 3))
        return self._T.T @ (self.gravity * self._w * np.cos(a))

    def kinetic_energy(self, phi: np.ndarray, dphi: np.ndarray) -> float:
        """``1/2 phid^T M phid`` (J)."""
        dphi = check_vector("dphi", dphi, 3)
        return 0.5 * float(dphi @ self.mass_matrix(phi) @ dphi)

    def potential_energy(self, phi: np.ndarray) -> float:
        """Gravity potential ``g sum_k m_k y_ck`` relative to the base height (J)."""
        a = np.cumsum(check_vector("phi", phi, 3))
        return float(self.gravity * self._w @ np.sin(a))

    def forward_dynamics(
        self, phi: np.ndarray, dphi: np.ndarray, tau: np.ndarray, wrench: np.ndarray | None = None
    ) -> np.ndarray:
        """``phidd = M^-1 (tau - J^T f - N phid - G)`` from eq. (2), shape (3,)."""
        t = self.terms(phi, dphi)
        rhs = check_vector("tau", tau, 3) - t.n - t.G
        if wrench is not None:
            rhs = rhs - t.J.T @ check_vector("wrench", wrench, 3)
        return np.linalg.solve(t.M, rhs)
