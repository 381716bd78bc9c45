"""Desired beam-pose trajectories q_r,d(t) and their joint-space images phi_d(t) for both arms.

A trajectory is any callable ``traj(t) -> Sample(q, dq, ddq)`` with arrays of shape (3,) for the
beam pose ``q_r = (p_ox, p_oy, theta)`` (m, m, rad) and its first two time derivatives. All the
primitives here are at least C^2 in time, which the sliding-mode law needs (it feeds forward
``phidd_d``, paper section II, eq. 10).

Joint references (paper eq. 8 for each grasp j, clamped beam so ``x_j = g_j(q_r)``):
``phi_j = IK_j(g_j(q_r))``, ``phid_j = J_j^-1 R0j qd_r``,
``phidd_j = J_j^-1 (R0j qdd_r + Rd0j qd_r - Jd_j phid_j)``.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from controllers.model.arm import PlanarArm, WorkspaceError, planar_arm
from controllers.model.closed_chain import chain_inverse_kinematics, grasp_jacobian, grasp_jacobian_dot
from controllers.params import SystemParams

__all__ = [
    "JointSample",
    "PiecewiseTrajectory",
    "Quintic",
    "Reachability",
    "Sample",
    "Sinusoid",
    "TaskTransform",
    "beam_to_joint",
    "beam_to_joint_table",
    "carry",
    "check_reachable",
    "resample_waypoints",
]


class Sample(NamedTuple):
    """Beam pose, rate and acceleration at one time, each (3,)."""

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


class JointSample(NamedTuple):
    """Joint angles, rates and accelerations of both arms ``(phi_1, phi_2)``, each (6,)."""

    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray


Trajectory = Callable[[float], Sample]


def _min_jerk(u: float) -> tuple[float, float, float]:
    """``s(u) = 10u^3 - 15u^4 + 6u^5`` on [0, 1] (clamped outside) and its two derivatives in u."""
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0, 0.0
    u2 = u * u
    return (
        u2 * u * (10.0 - 15.0 * u + 6.0 * u2),
        30.0 * u2 * (1.0 - u) ** 2,
        60.0 * u * (1.0 - u) * (1.0 - 2.0 * u),
    )


def _vec3(name: str, v: Sequence[float] | np.ndarray) -> np.ndarray:
    out = np.asarray(v, dtype=float)
    if out.shape != (3,) or not np.all(np.isfinite(out)):
        raise ValueError(f"{name} = {v!r}: expected 3 finite numbers (m, m, rad)")
    return out


class Quintic:
    """Rest-to-rest minimum-jerk move ``q0 -> q1`` over ``[t0, t0 + duration]``; holds outside.

    ``q(t) = q0 + (q1 - q0) s(u)``, ``u = (t - t0)/T``, ``s = 10u^3 - 15u^4 + 6u^5``: velocity and
    acceleration vanish at both ends, so pieces join with continuous q, qd, qdd.
    """

    def __init__(self, q0: Sequence[float], q1: Sequence[float], duration: float, *, t0: float = 0.0) -> None:
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration = {duration!r}: expected a positive time in s")
        self.q0, self.q1 = _vec3("q0", q0), _vec3("q1", q1)
        self.t0, self.duration = float(t0), float(duration)
        self._q0, self._d = self.q0.tolist(), (self.q1 - self.q0).tolist()

    def __call__(self, t: float) -> Sample:
        T = self.duration
        s, ds, dds = _min_jerk((t - self.t0) / T)
        ds, dds = ds / T, dds / (T * T)
        q0, d = self._q0, self._d  # scalar arithmetic: three components are too few for numpy
        return Sample(
            np.array([q0[0] + d[0] * s, q0[1] + d[1] * s, q0[2] + d[2] * s]),
            np.array([d[0] * ds, d[1] * ds, d[2] * ds]),
            np.array([d[0] * dds, d[1] * dds, d[2] * dds]),
        )


class Sinusoid:
    """``q(t) = centre + r(t) amplitude sin(2 pi f (t - t0) + phase)`` per component.

    ``r(t)`` is a minimum-jerk ramp from 0 at ``t0`` to 1 at ``t0 + ramp`` (``ramp = 0``: no ramp,
    ``r = 1``), so a ramped sinusoid starts from rest and stays C^2. ``frequency`` in Hz.
    """

    def __init__(
        self,
        centre: Sequence[float],
        amplitude: Sequence[float],
        frequency: Sequence[float] | float,
        *,
        phase: Sequence[float] | float = 0.0,
        t0: float = 0.0,
        ramp: float = 0.0,
    ) -> None:
        self.centre, self.amplitude = _vec3("centre", centre), _vec3("amplitude", amplitude)
        self.omega = 2.0 * math.pi * np.broadcast_to(np.asarray(frequency, dtype=float), (3,)).copy()
        self.phase = np.broadcast_to(np.asarray(phase, dtype=float), (3,)).copy()
        if not (math.isfinite(ramp) and ramp >= 0):
            raise ValueError(f"ramp = {ramp!r}: expected a non-negative time in s")
        self.t0, self.ramp = float(t0), float(ramp)
        self._components = list(
            zip(self.centre.tolist(), self.amplitude.tolist(), self.omega.tolist(), self.phase.tolist(), strict=True)
        )

    def __call__(self, t: float) -> Sample:
        tau = t - self.t0
        if self.ramp > 0:
            r, dr, ddr = _min_jerk(tau / self.ramp)
            dr, ddr = dr / self.ramp, ddr / self.ramp**2
        else:
            r, dr, ddr = 1.0, 0.0, 0.0
        q, dq, ddq = [], [], []
        for c, a, w, ph in self._components:  # scalar arithmetic: three components
            sn, cs = math.sin(w * tau + ph), math.cos(w * tau + ph)
            y, dy, ddy = a * sn, a * w * cs, -a * w * w * sn
            q.append(c + r * y)
            dq.append(dr * y + r * dy)
            ddq.append(ddr * y + 2.0 * dr * dy + r * ddy)
        return Sample(np.array(q), np.array(dq), np.array(ddq))


class PiecewiseTrajectory:
    """Piece k is used on ``[starts[k], starts[k+1])``; the last piece from its start onward.

    Checked at construction: at each switch time the neighbouring pieces agree in q, qd and qdd
    (absolute tolerance ``tol``), so the sequence is C^2.
    """

    def __init__(self, pieces: Sequence[Trajectory], starts: Sequence[float], *, tol: float = 1e-9) -> None:
        if len(pieces) == 0 or len(pieces) != len(starts):
            raise ValueError(f"got {len(pieces)} pieces and {len(starts)} start times: expected equal, >= 1")
        starts = [float(s) for s in starts]
        if any(b <= a for a, b in zip(starts, starts[1:], strict=False)):
            raise ValueError(f"start times {starts} must increase strictly")
        for k in range(1, len(pieces)):
            t = starts[k]
            a, b = pieces[k - 1](t), pieces[k](t)
            for name, x, y in zip(("q", "dq", "ddq"), a, b, strict=True):
                err = float(np.max(np.abs(x - y)))
                if err > tol:
                    raise ValueError(
                        f"pieces {k - 1} and {k} differ in {name} by {err:.3g} at t = {t:.6g} s, "
                        f"expected <= {tol:g} (the sequence must be C^2)"
                    )
        self.pieces, self.starts = list(pieces), starts

    def __call__(self, t: float) -> Sample:
        k = bisect.bisect_right(self.starts, t) - 1
        return self.pieces[max(k, 0)](t)


def carry(
    waypoints: Sequence[Sequence[float]], durations: Sequence[float], *, t0: float = 0.0, dwell: float = 0.0
) -> PiecewiseTrajectory:
    """Multi-waypoint carry: rest-to-rest quintics between consecutive beam poses.

    Args:
        waypoints: Beam poses (m, m, rad), at least two.
        durations: Seconds each move takes, one per pair of consecutive waypoints.
        t0: Start time, s.
        dwell: Rest at every intermediate waypoint, s.

    Returns:
        The trajectory: callable at a time t (s), giving a :class:`Sample`.
    """
    if len(waypoints) < 2 or len(durations) != len(waypoints) - 1:
        raise ValueError(f"got {len(waypoints)} waypoints and {len(durations)} durations: expected n >= 2 and n - 1")
    pieces, starts, t = [], [], float(t0)
    for k, T in enumerate(durations):
        pieces.append(Quintic(waypoints[k], waypoints[k + 1], T, t0=t))
        starts.append(t)
        t += T + dwell
    return PiecewiseTrajectory(pieces, starts)


def resample_waypoints(
    waypoints: Sequence[Sequence[float]], durations: Sequence[float], n: int
) -> tuple[list[list[float]], list[float]]:
    """The tour ``waypoints`` (legs of ``durations`` s) as ``n >= 2`` waypoints with the same total time:
    the poses the piecewise-linear tour passes at times ``k T / (n - 1)``, legs of ``T / (n - 1)``
    each. The carry through them stops at each (rest to rest), so more waypoints on the same path and
    time mean more starts and stops; fewer cut the tour's corners."""
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 2):
        raise ValueError(f"waypoints = {n!r}: expected an integer >= 2")
    pts = np.asarray(waypoints, dtype=float)
    knots = np.concatenate([[0.0], np.cumsum(np.asarray(durations, dtype=float))])
    T = float(knots[-1])
    times = np.linspace(0.0, T, n)
    out = [[float(np.interp(t, knots, pts[:, i])) for i in range(3)] for t in times]
    return out, [T / (n - 1)] * (n - 1)


class TaskTransform:
    """A task made from a trajectory ``base``: its excursion about its start pose ``q0 = base(0).q``
    scaled by ``amplitude``, played ``speed`` times faster, from the start pose ``q0 + start_offset``::

        q(t) = q0 + start_offset + amplitude S (base(speed t).q - q0)

    with ``S = diag(sign)`` (:attr:`sign`): on each axis the start is offset on, the excursion is
    mirrored (``sign_k = -1``) when its mean over the base's first 60 s points the same way as the
    offset, so that a task started near a corner of the workspace box moves into the box rather than
    out of it. ``qd``, ``qdd`` follow (``speed``, ``speed^2``); C^2 when ``base`` is."""

    def __init__(self, base: Trajectory, *, amplitude: float = 1.0, speed: float = 1.0, start_offset=(0, 0, 0)) -> None:
        for name, v in (("amplitude", amplitude), ("speed", speed)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"task.{name} = {v!r}: expected a positive factor")
        self.base, self.amplitude, self.speed = base, float(amplitude), float(speed)
        self.offset = _vec3("task.start_offset", start_offset)
        self.q0 = np.asarray(base(0.0).q, dtype=float)
        # the excursion's mean direction over the tour (sampled), mirrored where it points outward
        probe = np.array([base(float(t)).q for t in np.linspace(0.0, 60.0, 601)]) - self.q0
        mean = probe.mean(axis=0)
        self.sign = np.ones(3)
        for k in range(3):
            if self.offset[k] != 0.0 and mean[k] != 0.0 and np.sign(mean[k]) == np.sign(self.offset[k]):
                self.sign[k] = -1.0
        self._gain = self.amplitude * self.sign

    def __call__(self, t: float) -> Sample:
        s = self.base(self.speed * t)
        g, v = self._gain, self.speed
        return Sample(self.q0 + self.offset + g * (s.q - self.q0), g * v * s.dq, g * v * v * s.ddq)


@lru_cache(maxsize=16)
def arms_of(params: SystemParams) -> tuple[PlanarArm, PlanarArm]:
    """The two nominal arms of ``params`` (cached per parameter set)."""
    a = params.arms
    return tuple(planar_arm(a, j, params.gravity) for j in range(2))


def beam_to_joint(sample: Sample, params: SystemParams, *, t: float | None = None) -> JointSample:
    """Joint references of both arms for one beam-pose sample (nominal parameters, paper eq. 8).

    Args:
        sample: Beam pose, rate and acceleration.
        params: The system whose arms hold the beam.
        t: The sample's time, s, named in the error when given.

    Returns:
        The joint-space sample ``phi``, ``dphi``, ``ddphi``, each (6,).

    Raises:
        WorkspaceError: Naming the time and the arm, when a grasp pose is out of reach or
            ``|sin phi_j2| < params.arms.singularity_margin``.
    """
    q, dq, ddq = (np.asarray(x, dtype=float) for x in sample)
    a, length, arms = params.arms, params.beam.length, arms_of(params)
    try:
        phi = chain_inverse_kinematics(
            arms, q, length=length, grasp_angle=a.grasp_angle, elbow=a.elbow, margin=a.singularity_margin
        )
    except WorkspaceError as exc:
        when = "" if t is None else f"at t = {t:.6g} s, "
        raise WorkspaceError(f"{when}{exc}") from None
    dphi, ddphi = np.zeros(6), np.zeros(6)
    for j in (1, 2):
        arm, sl = arms[j - 1], slice(3 * j - 3, 3 * j)
        pj = phi[sl]
        R, Rd = grasp_jacobian(j, q, length), grasp_jacobian_dot(j, q, dq, length)
        J = arm.jacobian(pj)
        dpj = np.linalg.solve(J, R @ dq)
        ddpj = np.linalg.solve(J, R @ ddq + Rd @ dq - arm.jacobian_dot(pj, dpj) @ dpj)
        dphi[sl], ddphi[sl] = dpj, ddpj
    return JointSample(phi, dphi, ddphi)


def _each(fn, *columns: np.ndarray) -> np.ndarray:
    """``fn`` (a ``math`` function) applied to each element: the scalar path's own library call, so
    that the table matches :func:`beam_to_joint` bit for bit whatever numpy's vector routines do."""
    return np.array(list(map(fn, *(c.tolist() for c in columns))), dtype=float)  # 1-D columns


def _stack_jacobian(L: np.ndarray, a: np.ndarray, ad: np.ndarray | None = None) -> np.ndarray:
    """:meth:`PlanarArm.jacobian` (``ad`` None) or :meth:`PlanarArm.jacobian_dot` of each row of the
    absolute angles ``a`` (N, 3) and rates ``ad``: the same operations (numpy's sine and cosine, as
    there) on stacks, (N, 3, 3)."""
    cos, sin = np.cos(a), np.sin(a)
    if ad is None:
        out = np.ones((len(a), 3, 3))
        out[:, 0] = -np.cumsum((L * sin)[:, ::-1], axis=1)[:, ::-1]
        out[:, 1] = np.cumsum((L * cos)[:, ::-1], axis=1)[:, ::-1]
        return out
    out = np.zeros((len(a), 3, 3))
    out[:, 0] = -np.cumsum((L * cos * ad)[:, ::-1], axis=1)[:, ::-1]
    out[:, 1] = -np.cumsum((L * sin * ad)[:, ::-1], axis=1)[:, ::-1]
    return out


def beam_to_joint_table(
    samples: Sequence[Sample], params: SystemParams, times: Sequence[float] | None = None
) -> JointSample:
    """:func:`beam_to_joint` of every sample at once: ``phi``, ``dphi``, ``ddphi`` each (N, 6), row
    k the joint sample of ``samples[k]`` (at ``times[k]``, s, named in an error).

    Equal bit for bit to calling :func:`beam_to_joint` on each sample (tested): the same elementary
    operations in the same order, on stacks (each 3x3 solve and matrix-vector product is the same
    LAPACK/BLAS call per row, the transcendental functions are ``math``'s), so a run's references
    do not depend on whether they were tabulated. The kinematics are the arms' own
    (:meth:`~controllers.model.arm.PlanarArm.jacobian`, ``jacobian_dot``,
    ``inverse_kinematics``) written on stacks.

    Raises:
        WorkspaceError: As :func:`beam_to_joint` at the first sample out of reach.
    """
    n = len(samples)
    if n == 0:
        return JointSample(np.zeros((0, 6)), np.zeros((0, 6)), np.zeros((0, 6)))
    Q = np.array([np.asarray(s[0], dtype=float) for s in samples]).reshape(n, 3)
    dQ = np.array([np.asarray(s[1], dtype=float) for s in samples]).reshape(n, 3)
    ddQ = np.array([np.asarray(s[2], dtype=float) for s in samples]).reshape(n, 3)
    a, length, arms = params.arms, params.beam.length, arms_of(params)
    px, py, th = Q[:, 0], Q[:, 1], Q[:, 2]
    cth, sth = _each(math.cos, th), _each(math.sin, th)
    phi, dphi, ddphi = np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
    bad = np.zeros(n, dtype=bool)
    for j in (1, 2):
        arm, sl, e = arms[j - 1], slice(3 * j - 3, 3 * j), -1.0 if j == 1 else 1.0
        # grasp_pose, then PlanarArm.inverse_kinematics (same expressions, same order)
        hl = 0.5 * e * length
        gamma = a.grasp_angle if j == 1 else math.pi - a.grasp_angle
        x, y, psi = px + hl * cth, py + hl * sth, th + gamma
        L1, L2, L3 = arm.L
        wx = x - L3 * _each(math.cos, psi) - arm.base[0]
        wy = y - L3 * _each(math.sin, psi) - arm.base[1]
        d2 = wx * wx + wy * wy
        c2 = (d2 - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
        reach = np.abs(c2) <= 1.0
        s2 = a.elbow[j - 1] * _each(math.sqrt, np.maximum(0.0, 1.0 - np.where(reach, c2, 0.0) ** 2))
        bad |= ~reach | (np.abs(s2) < a.singularity_margin)
        p2 = _each(math.atan2, s2, c2)
        p1 = _each(math.atan2, wy, wx) - _each(math.atan2, L2 * s2, L1 + L2 * c2)
        p1 = _each(math.remainder, p1, np.full(n, 2.0 * math.pi))
        p3 = _each(math.remainder, psi - p1 - p2, np.full(n, 2.0 * math.pi))
        pj = np.stack([p1, p2, p3], axis=1)
        # the rates, as beam_to_joint
        R = np.zeros((n, 3, 3))
        R[:, 0, 0] = R[:, 1, 1] = R[:, 2, 2] = 1.0
        R[:, 0, 2], R[:, 1, 2] = -hl * sth, hl * cth
        Rd = np.zeros((n, 3, 3))
        Rd[:, 0, 2], Rd[:, 1, 2] = -hl * cth * dQ[:, 2], -hl * sth * dQ[:, 2]
        ang = np.cumsum(pj, axis=1)
        J = _stack_jacobian(arm.L, ang)
        dpj = np.linalg.solve(J, np.matmul(R, dQ[:, :, None]))[:, :, 0]
        Jd = _stack_jacobian(arm.L, ang, np.cumsum(dpj, axis=1))
        rhs = np.matmul(R, ddQ[:, :, None]) + np.matmul(Rd, dQ[:, :, None]) - np.matmul(Jd, dpj[:, :, None])
        phi[:, sl], dphi[:, sl], ddphi[:, sl] = pj, dpj, np.linalg.solve(J, rhs)[:, :, 0]
    if bad.any():  # the scalar path names the first failure (its time and arm)
        k = int(np.argmax(bad))
        beam_to_joint(samples[k], params, t=None if times is None else float(times[k]))
    return JointSample(phi, dphi, ddphi)


class Reachability(NamedTuple):
    """``ok``; ``message`` (empty when ok); ``t_fail`` first failing time (s) or None;
    ``min_abs_sin_phi2`` (2,) smallest ``|sin phi_j2|`` over the reachable samples of each arm."""

    ok: bool
    message: str
    t_fail: float | None
    min_abs_sin_phi2: np.ndarray


def check_reachable(traj: Trajectory, params: SystemParams, t_grid: Sequence[float]) -> Reachability:
    """Map every sample of ``traj`` on ``t_grid`` to joint space; report the first failure.

    The grid is mapped at once (:func:`beam_to_joint_table`, the same joint values as sample by
    sample); where a sample is out of reach, sample by sample up to it, for its message and the
    smallest ``|sin phi_j2|`` before it."""
    times = [float(t) for t in t_grid]
    if times:
        try:
            table = beam_to_joint_table([traj(t) for t in times], params, times=times)
        except WorkspaceError:
            pass  # the scalar loop below finds it and names it
        else:
            worst = np.minimum(np.array([1.0, 1.0]), np.abs(np.sin(table.phi[:, [1, 4]])).min(axis=0))
            return Reachability(True, "", None, worst)
    worst = np.array([1.0, 1.0])
    for t in t_grid:
        try:
            js = beam_to_joint(traj(float(t)), params, t=float(t))
        except WorkspaceError as exc:
            return Reachability(False, str(exc), float(t), worst)
        worst = np.minimum(worst, np.abs(np.sin(js.phi[[1, 4]])))
    return Reachability(True, "", None, worst)
