"""The two grasp wrenches split into the wrench that moves the beam and the internal force that squeezes it.

Arm ``j`` applies ``f_j = (f_x, f_y, m)`` (N, N, N m, world frame) to the beam at its jaw face,
``x_j = p_o + R(theta) (e_j l/2, 0)`` with ``e_1 = -1``, ``e_2 = +1`` (paper eq. 4). In the beam's
chord frame (x along the chord, angle ``theta``) the forces are ``(a_j, s_j) = R(theta)^T (f_x, f_y)``
(axial and transverse components).

* The **object wrench** ``w = R01^T f_1 + R02^T f_2`` (3,) (N, N, N m; world frame, moment about the
  beam centre ``p_o``) is what moves the beam's rigid-body coordinates (paper eq. 7:
  ``M0 qdd_r + h0 = w``).
* The **internal force** ``f_int = (T, S, M)`` (N, N, N m; beam frame) is the part that does not::

      T = (a_2 - a_1) / 2     axial force, positive when the beam is pulled apart (tension)
      S = (s_2 - s_1) / 2     shear force of the antisymmetric shear pair
      M = (m_2 - m_1) / 2     bending moment of the end-moment pair, positive sagging (EI curvature)

  A pair with ``w = 0`` is exactly ``a_2 = -a_1 = T``, ``s_2 = -s_1 = S``, ``m_1 = -M - l S / 2``,
  ``m_2 = M - l S / 2``: three free numbers for the 6 - 3 = 3 directions the closed chain leaves to
  the torques. Setting ``f_int = 0`` shares ``w`` equally between the grasps in the beam frame
  (each carries ``w / 2``), the symmetric load distribution of Uchiyama and Dauchez (1988) for two
  arms holding one object; ``(w, f_int)`` and ``(f_1, f_2)`` determine each other one to one
  (:func:`split_wrench` inverts :func:`object_wrench` and :func:`internal_force`).

Every function takes arrays whose last axis holds the three components, so a whole run's wrenches
(ticks along axis 0) go through one call. Derivation: ``docs/internal_force.md``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["WrenchSplit", "internal_force", "object_wrench", "split_wrench", "wrench_split"]


class WrenchSplit(NamedTuple):
    """``object`` (..., 3) the object wrench (world, about the beam centre); ``internal`` (..., 3)
    ``(T, S, M)`` in the beam frame (module docstring)."""

    object: np.ndarray
    internal: np.ndarray


def _in_beam(f: np.ndarray, c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axial and transverse components of the force part of ``f`` (..., 3) in the chord frame."""
    return c * f[..., 0] + s * f[..., 1], -s * f[..., 0] + c * f[..., 1]


def wrench_split(f1, f2, theta, length: float) -> WrenchSplit:
    """The object wrench and the internal force of the grasp wrenches ``f1``, ``f2`` (..., 3) (N, N,
    N m, world frame) on a beam of ``length`` (m) whose chord is at ``theta`` (rad, scalar or (...)).

    Args:
        f1: the wrench arm 1 applies to the beam at its jaw face (``-l/2``), world frame.
        f2: the wrench arm 2 applies at ``+l/2``, world frame.
        theta: the chord angle, rad.
        length: the distance between the jaw faces, m.

    Returns:
        :class:`WrenchSplit` with ``object = R01^T f1 + R02^T f2`` and ``internal = (T, S, M)``.
    """
    f1, f2 = np.asarray(f1, dtype=float), np.asarray(f2, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    a1, s1 = _in_beam(f1, c, s)
    a2, s2 = _in_beam(f2, c, s)
    hl = 0.5 * length
    # moment about the centre: r_j x f_j with r_j = e_j hl (c, s) is e_j hl s_j
    w = np.stack([f1[..., 0] + f2[..., 0], f1[..., 1] + f2[..., 1], f1[..., 2] + f2[..., 2] + hl * (s2 - s1)], axis=-1)
    internal = np.stack([0.5 * (a2 - a1), 0.5 * (s2 - s1), 0.5 * (f2[..., 2] - f1[..., 2])], axis=-1)
    return WrenchSplit(w, internal)


def object_wrench(f1, f2, theta, length: float) -> np.ndarray:
    """``w = R01^T f1 + R02^T f2`` (..., 3): the net wrench on the beam about its centre (world
    frame; see :func:`wrench_split`)."""
    return wrench_split(f1, f2, theta, length).object


def internal_force(f1, f2, theta, length: float) -> np.ndarray:
    """``(T, S, M)`` (..., 3) (N, N, N m): the internal force of the grasp wrenches in the beam frame
    (module docstring; see :func:`wrench_split`)."""
    return wrench_split(f1, f2, theta, length).internal


def split_wrench(w, f_int, theta, length: float) -> tuple[np.ndarray, np.ndarray]:
    """The grasp wrenches ``(f1, f2)`` (..., 3) (world frame) that exert the object wrench ``w``
    (world, about the beam centre) with the internal force ``f_int = (T, S, M)`` (beam frame): the
    inverse of :func:`wrench_split`. With ``f_int = 0`` each grasp carries ``w / 2`` in the beam
    frame (the symmetric load distribution)."""
    w, f_int = np.asarray(w, dtype=float), np.asarray(f_int, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    hl = 0.5 * length
    wa, ws = _in_beam(w, c, s)  # the net force in the beam frame
    T, S, M = f_int[..., 0], f_int[..., 1], f_int[..., 2]
    a1, a2 = 0.5 * wa - T, 0.5 * wa + T
    s1, s2 = 0.5 * ws - S, 0.5 * ws + S
    # m_1 + m_2 = w_m - hl (s_2 - s_1) = w_m - l S,  m_2 - m_1 = 2 M
    msum = w[..., 2] - 2.0 * hl * S
    m1, m2 = 0.5 * msum - M, 0.5 * msum + M
    f1 = np.stack([c * a1 - s * s1, s * a1 + c * s1, m1], axis=-1)
    f2 = np.stack([c * a2 - s * s2, s * a2 + c * s2, m2], axis=-1)
    return f1, f2
