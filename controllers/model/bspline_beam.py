"""Floating-frame B-spline model of the clamped-clamped beam (Al-Yahmadi & Hsia 2007, eq. 1).

Frames and coordinates
----------------------
* World frame: the paper's plane (x, y), gravity ``-g e_y``.
* Floating frame: origin ``p_o`` at the centre of the chord between the two grasps, x-axis along
  the chord at angle ``theta`` (``params.py`` conventions). Rigid coordinates
  ``q_r = (p_ox, p_oy, theta)`` in (m, m, rad).
* A point of the beam at arc parameter ``v in [-l/2, l/2]`` (m) sits at
  ``r(v) = p_o + R(theta) [v, eps(v)]^T`` with the transverse deflection
  ``eps(v, t) = sum_k q_fk B_k(v)`` (m). ``B_k`` are the B-splines of degree ``p`` (default 3,
  cubic) on a clamped uniform knot vector with ``n_intervals`` spans, minus the first two and last
  two functions so that ``eps`` and ``eps'`` vanish at both ends (clamped-clamped). Flexible
  coordinates ``q_f`` (m), ``n = n_intervals + p - 4`` of them.
* Full beam coordinate vector ``x = (q_r, q_f)``, shape ``(3 + n,)``.

Energies (Euler-Bernoulli, no rotary inertia, no axial strain), with the line mass density
``mu(v) = rho A + m_p delta(v)`` (an optional point payload ``m_p`` at the centre, default 0)::

    T = 1/2 int mu |dr/dt|^2 dv,   V = 1/2 int EI eps''^2 dv + g int mu e_y . r dv

Lagrange's equations give paper eq. (1),
``M(x) xdd + h(x, xd) + c(x) + [0; K_q q_f] = Q``, with ``M = [[M_rr, M_rf], [M_rf^T, M_ff]]``.
``docs/model_derivation.md`` derives every block; the state-independent integrals
(``m = int mu``, ``s1 = int mu v``, ``J = int mu v^2``, ``b_i = int mu B_i``, ``c_i = int mu v B_i``,
``Phi_ij = int mu B_i B_j``, ``K_ij = EI int B_i'' B_j''``) are computed once by Gauss-Legendre
quadrature with ``p + 1`` points per knot span, exact for the polynomial degree ``2p + 1``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import scipy.linalg
from scipy.interpolate import BSpline

__all__ = ["BSplineBeam", "BeamIntegrals", "DeflectionProjector", "project_deflection"]


class BeamIntegrals(NamedTuple):
    """State-independent integrals of the beam over ``v in [-l/2, l/2]`` (mass-weighted by ``mu``).

    ``mass`` kg, ``s1 = int mu v`` kg m, ``J = int mu v^2`` kg m^2 (rigid rotational inertia of the
    undeformed beam about its centre), ``b (n,)`` kg, ``c (n,)`` kg m, ``Phi (n, n)`` kg (= M_ff),
    ``K (n, n)`` N/m (= K_q).
    """

    mass: float
    s1: float
    J: float
    b: np.ndarray
    c: np.ndarray
    Phi: np.ndarray
    K: np.ndarray


def _sym(a: np.ndarray) -> np.ndarray:
    return 0.5 * (a + a.T)


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


class BSplineBeam:
    """The floating-frame B-spline beam of paper eq. (1).

    Parameters are SI: ``length`` l (m), ``EI`` (N m^2), ``rho_A`` (kg/m), ``gravity`` g (m/s^2,
    along -y), ``n_intervals`` uniform knot spans, ``degree`` p of the splines (3: cubic),
    ``payload_mass`` a point mass (kg) fixed to the beam at ``v = 0`` (it moves with ``eps(0)``).
    """

    def __init__(
        self,
        length: float,
        EI: float,
        rho_A: float,
        *,
        gravity: float = 9.81,
        n_intervals: int = 12,
        degree: int = 3,
        payload_mass: float = 0.0,
    ) -> None:
        for name, val in (("length", length), ("EI", EI), ("rho_A", rho_A)):
            if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
                raise ValueError(f"beam {name} = {val!r}: expected a positive finite number")
        if not (isinstance(degree, int) and degree >= 2):
            raise ValueError(f"beam degree = {degree!r}: expected an integer >= 2 (eps'' must exist)")
        if not (isinstance(n_intervals, int) and n_intervals + degree - 4 >= 1):
            raise ValueError(
                f"beam n_intervals = {n_intervals!r}: expected an integer >= {5 - degree} so that at "
                "least one flexible coordinate remains after clamping both ends"
            )
        if not (math.isfinite(gravity) and gravity >= 0):
            raise ValueError(f"beam gravity = {gravity!r}: expected a non-negative number in m/s^2")
        if not (math.isfinite(payload_mass) and payload_mass >= 0):
            raise ValueError(f"beam payload_mass = {payload_mass!r}: expected a non-negative mass in kg")
        self.length = float(length)
        self.EI = float(EI)
        self.rho_A = float(rho_A)
        self.gravity = float(gravity)
        self.n_intervals = n_intervals
        self.degree = degree
        self.payload_mass = float(payload_mass)
        half = 0.5 * self.length
        p = degree
        interior = np.linspace(-half, half, n_intervals + 1)
        self.knots = np.concatenate([[-half] * p, interior, [half] * p])
        n_all = n_intervals + p
        # The kept basis functions: drop B_0, B_1 (value/slope at -l/2) and the last two.
        self._splines = [BSpline(self.knots, np.eye(n_all)[:, 2 : n_all - 2], p, extrapolate=False)]
        for nu in (1, 2):
            self._splines.append(self._splines[0].derivative(nu))
        self.n = n_all - 4
        self.integrals = self._integrate()
        self._Mff_chol = scipy.linalg.cho_factor(self.integrals.Phi)

    # ------------------------------------------------------------------ basis
    def basis(self, v: np.ndarray | float, nu: int = 0) -> np.ndarray:
        """``d^nu B_k / dv^nu`` at the points ``v`` (m), shape ``(len(v), n)`` (units m^-nu)."""
        v = np.atleast_1d(np.asarray(v, dtype=float))
        half = 0.5 * self.length
        if v.ndim != 1 or np.any(v < -half - 1e-12) or np.any(v > half + 1e-12):
            raise ValueError(
                f"v must be a 1-D array inside [-{half}, {half}] m; got range [{v.min():.6g}, {v.max():.6g}]"
            )
        if nu not in (0, 1, 2):
            raise ValueError(f"nu = {nu!r}: expected a derivative order 0, 1 or 2")
        return self._splines[nu](np.clip(v, -half, half))  # clipped: never NaN

    def deflection(self, v: np.ndarray | float, q_f: np.ndarray, nu: int = 0) -> np.ndarray:
        """``d^nu eps / dv^nu (v) = B^(nu)(v) q_f`` in the floating frame, shape ``(len(v),)``."""
        return self.basis(v, nu) @ self._check_qf(q_f)

    def _check_qf(self, q_f: np.ndarray, name: str = "q_f") -> np.ndarray:
        q_f = np.asarray(q_f, dtype=float)
        if q_f.shape != (self.n,):
            raise ValueError(f"{name} has shape {q_f.shape}, expected ({self.n},)")
        return q_f

    def _check_x(self, x: np.ndarray, name: str = "x") -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (3 + self.n,):
            raise ValueError(f"{name} has shape {x.shape}, expected ({3 + self.n},)")
        return x

    def _integrate(self) -> BeamIntegrals:
        p = self.degree
        xg, wg = np.polynomial.legendre.leggauss(p + 1)  # exact to degree 2p + 1
        edges = np.unique(self.knots)
        a, b = edges[:-1, None], edges[1:, None]
        v = (0.5 * (b - a) * xg + 0.5 * (a + b)).ravel()
        w = (0.5 * (b - a) * wg).ravel()
        B, B2 = self.basis(v, 0), self.basis(v, 2)
        rA, l = self.rho_A, self.length
        mp = self.payload_mass
        B0 = self.basis([0.0])[0]
        return BeamIntegrals(
            mass=rA * l + mp,
            s1=0.0,  # int rho A v over a symmetric span; the payload sits at v = 0
            J=rA * l**3 / 12.0,
            b=rA * (w @ B) + mp * B0,
            c=rA * ((w * v) @ B),
            Phi=_sym(rA * (B.T * w) @ B + mp * np.outer(B0, B0)),
            K=_sym(self.EI * (B2.T * w) @ B2),
        )

    # ------------------------------------------------------------------ eq. (1) blocks
    def mass_matrix(self, x: np.ndarray) -> np.ndarray:
        """Beam inertia ``M(x) = [[M_rr, M_rf], [M_rf^T, M_ff]]`` (paper eq. 1), shape (3+n, 3+n).

        ``M_rr = [[m I_2, R S (s1, b.q_f)], [., J + q_f^T Phi q_f]]``,
        ``M_rf = [[R e_y b^T], [c^T]]``, ``M_ff = Phi``; ``S = [[0, -1], [1, 0]]``.
        """
        x = self._check_x(x)
        theta, q = x[2], x[3:]
        I = self.integrals
        R = _rot(theta)
        S = np.array([[0.0, -1.0], [1.0, 0.0]])
        n = self.n
        M = np.zeros((3 + n, 3 + n))
        M[0, 0] = M[1, 1] = I.mass
        M[0:2, 2] = M[2, 0:2] = R @ S @ np.array([I.s1, I.b @ q])
        M[2, 2] = I.J + q @ I.Phi @ q
        M[0:2, 3:] = np.outer(R[:, 1], I.b)
        M[3:, 0:2] = M[0:2, 3:].T
        M[2, 3:] = M[3:, 2] = I.c
        M[3:, 3:] = I.Phi
        return M

    def coriolis_matrix(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        """Velocity-product matrix ``N_b = int mu L^T dL/dt`` with ``dr/dt = L(x) dx``.

        ``N_b dx = (h_r, h_f)`` and ``dM/dt = N_b + N_b^T``, so ``dM/dt - 2 N_b`` is skew-symmetric
        (paper Property 2). Shape (3+n, 3+n).
        """
        x, dx = self._check_x(x), self._check_x(dx, "dx")
        theta, q, dth, dq = x[2], x[3:], dx[2], dx[3:]
        I = self.integrals
        R = _rot(theta)
        n = self.n
        N = np.zeros((3 + n, 3 + n))
        Phiq = I.Phi @ q
        N[0:2, 2] = R @ np.array([-dth * I.s1 - I.b @ dq, -dth * (I.b @ q)])
        N[0:2, 3:] = -dth * np.outer(R[:, 0], I.b)
        N[2, 2] = Phiq @ dq
        N[2, 3:] = dth * Phiq
        N[3:, 2] = -dth * Phiq
        return N

    def quadratic_velocity(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        """``(h_r, h_f)`` of paper eq. (1), N (and N m for theta), shape (3+n,).

        ``h_p = -R (theta_d^2 s1 + 2 theta_d b.qd_f, theta_d^2 b.q_f)``,
        ``h_theta = 2 theta_d q_f^T Phi qd_f``, ``h_f = -theta_d^2 Phi q_f``.
        """
        return self.coriolis_matrix(x, dx) @ np.asarray(dx, dtype=float)

    def gravity_force(self, x: np.ndarray) -> np.ndarray:
        """``(c_r, c_f) = dV_g/dx`` of paper eq. (1), shape (3+n,).

        ``V_g = g (m p_y + s1 sin(theta) + cos(theta) b.q_f)``.
        """
        x = self._check_x(x)
        theta, q = x[2], x[3:]
        I, g = self.integrals, self.gravity
        out = np.zeros(3 + self.n)
        out[1] = g * I.mass
        out[2] = g * (I.s1 * math.cos(theta) - math.sin(theta) * (I.b @ q))
        out[3:] = g * math.cos(theta) * I.b
        return out

    def elastic_force(self, x: np.ndarray) -> np.ndarray:
        """``(0, K_q q_f)``, the bending force of paper eq. (1), shape (3+n,)."""
        x = self._check_x(x)
        out = np.zeros(3 + self.n)
        out[3:] = self.integrals.K @ x[3:]
        return out

    def kinetic_energy(self, x: np.ndarray, dx: np.ndarray) -> float:
        """``T = 1/2 dx^T M(x) dx`` (J)."""
        dx = self._check_x(dx, "dx")
        return 0.5 * float(dx @ self.mass_matrix(x) @ dx)

    def potential_energy(self, x: np.ndarray) -> float:
        """``V = 1/2 q_f^T K_q q_f + g (m p_y + s1 sin theta + cos theta b.q_f)`` (J)."""
        x = self._check_x(x)
        I, q, th = self.integrals, x[3:], x[2]
        return float(
            0.5 * q @ I.K @ q + self.gravity * (I.mass * x[1] + I.s1 * math.sin(th) + math.cos(th) * (I.b @ q))
        )

    def free_acceleration(self, x: np.ndarray, dx: np.ndarray, force: np.ndarray | None = None) -> np.ndarray:
        """``xdd = M^-1 (Q - h - c - (0, K_q q_f))`` for the unconstrained beam, shape (3+n,)."""
        rhs = -self.quadratic_velocity(x, dx) - self.gravity_force(x) - self.elastic_force(x)
        if force is not None:
            rhs = rhs + self._check_x(force, "force")
        return np.linalg.solve(self.mass_matrix(x), rhs)

    # ------------------------------------------------------------------ clamped beam analysis
    def natural_frequencies(self, count: int | None = None) -> np.ndarray:
        """Clamped-clamped natural frequencies (Hz): ``K_q phi = omega^2 M_ff phi`` solved by
        ``scipy.linalg.eigh``; ascending, shape ``(count or n,)``."""
        w2 = scipy.linalg.eigh(self.integrals.K, self.integrals.Phi, eigvals_only=True)
        f = np.sqrt(np.maximum(w2, 0.0)) / (2.0 * math.pi)
        return f if count is None else f[:count]

    def static_deflection(self, theta: float = 0.0) -> np.ndarray:
        """Static flexible coordinates under gravity with the grasps held: ``K_q q_f = -c_f``
        (``c_f = g cos(theta) b``), shape (n,) in m."""
        return -scipy.linalg.solve(self.integrals.K, self.gravity * math.cos(theta) * self.integrals.b, assume_a="pos")

    def static_sag(self) -> float:
        """Midspan sag under self-weight (m, positive downward) for ``theta = 0``: ``-eps(0)``.
        Euler-Bernoulli: ``rho A g l^4 / (384 EI)`` without payload."""
        return -float(self.deflection(0.0, self.static_deflection())[0])

    def solve_Mff(self, rhs: np.ndarray) -> np.ndarray:
        """``M_ff^-1 rhs`` through the precomputed Cholesky factor."""
        return scipy.linalg.cho_solve(self._Mff_chol, rhs)


class DeflectionProjector:
    """Least-squares projection of sampled deflections onto the clamped basis.

    Given floating-frame sample positions ``v_i`` (m, shape (m,)) and deflections ``eps_i`` (m),
    ``q_f = argmin sum_i (B(v_i) q_f - eps_i)^2`` (needs at least ``n`` distinct interior-ish samples
    for a unique answer). The map is linear, so the same projector turns deflection rates into
    ``qd_f``. The pseudo-inverse is computed once for the fixed ``v``.
    """

    def __init__(self, beam: BSplineBeam, v: np.ndarray) -> None:
        v = np.asarray(v, dtype=float)
        Bv = beam.basis(v)
        rank = np.linalg.matrix_rank(Bv)
        if rank < beam.n:
            raise ValueError(
                f"{v.size} sample positions give a basis matrix of rank {rank}, expected {beam.n}: "
                "add samples inside the span"
            )
        self.v = v
        self.pinv = np.linalg.pinv(Bv)  # (n, m)

    def __call__(self, eps: np.ndarray) -> np.ndarray:
        """``q_f`` (or ``qd_f``) from ``eps`` (or ``d eps/dt``) at the stored ``v``; shape (n,)."""
        eps = np.asarray(eps, dtype=float)
        if eps.shape != self.v.shape:
            raise ValueError(f"eps has shape {eps.shape}, expected {self.v.shape}")
        return self.pinv @ eps


def project_deflection(beam: BSplineBeam, v: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """One-shot least-squares ``q_f`` from samples ``(v_i, eps_i)``; see :class:`DeflectionProjector`."""
    return DeflectionProjector(beam, v)(eps)
