"""Kalman gains of a linear time-invariant model, computed once: the steady-state gain from the
discrete algebraic Riccati equation and the time-varying gains that lead to it from an initial
covariance (``docs/estimation.md``, "Gains").

Model ``x+ = F x + w``, ``z = H x + v``, ``w ~ N(0, Q)``, ``v ~ N(0, R)``. With the prior
covariance ``P`` (before an update): ``K = P H^T (H P H^T + R)^-1``, posterior ``(I - K H) P``,
next prior ``F (I - K H) P F^T + Q``; the steady ``P`` solves the DARE
``P = F P F^T - F P H^T (H P H^T + R)^-1 H P F^T + Q`` (``scipy.linalg.solve_discrete_are``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg

__all__ = ["KalmanGains", "kalman_gains"]


class KalmanGains(NamedTuple):
    """``startup`` (k, nx, nz): the gains of the first k updates from ``P0``; ``steady`` (nx, nz) the
    gain from then on; ``prior`` and ``posterior`` (nx, nx) the steady covariances."""

    startup: np.ndarray
    steady: np.ndarray
    prior: np.ndarray
    posterior: np.ndarray

    def at(self, k: int) -> np.ndarray:
        """The gain of update ``k`` (0: the first)."""
        return self.startup[k] if k < len(self.startup) else self.steady


def _gain(P: np.ndarray, H: np.ndarray, R: np.ndarray) -> np.ndarray:
    S = H @ P @ H.T + R
    return np.linalg.solve(S, H @ P).T


def kalman_gains(
    F: np.ndarray,
    H: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray,
    P0: np.ndarray,
    *,
    rtol: float = 1e-3,
    max_startup: int = 5000,
) -> KalmanGains:
    """The gains of the model ``(F, H, Q, R)`` (module docstring) from the prior ``P0`` of the first
    update: time-varying until they are within ``rtol`` (relative Frobenius norm) of the steady
    gain, at most ``max_startup`` of them.

    Args:
        F: (nx, nx) transition over one tick.
        H: (nz, nx) measurement matrix.
        Q: (nx, nx) process noise covariance per tick.
        R: (nz, nz) measurement noise covariance, positive definite.
        P0: (nx, nx) prior covariance at the first update.
        rtol: Relative Frobenius distance to the steady gain at which the start-up gains end.
        max_startup: At most this many time-varying gains before the steady one.

    Returns:
        :class:`KalmanGains`.
    """
    prior = scipy.linalg.solve_discrete_are(F.T, H.T, Q, R)
    prior = 0.5 * (prior + prior.T)
    steady = _gain(prior, H, R)
    eye = np.eye(len(F))
    posterior = (eye - steady @ H) @ prior
    startup = []
    P = np.array(P0, dtype=float)
    scale = np.linalg.norm(steady)
    for _ in range(max_startup):
        K = _gain(P, H, R)
        if np.linalg.norm(K - steady) <= rtol * scale:
            break
        startup.append(K)
        P = F @ (eye - K @ H) @ P @ F.T + Q
        P = 0.5 * (P + P.T)
    shape = (len(startup), *steady.shape)
    return KalmanGains(np.array(startup).reshape(shape), steady, prior, 0.5 * (posterior + posterior.T))
