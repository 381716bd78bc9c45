"""The model-based state estimator: steady-state Kalman filters on the joint states and the beam's
vibration modes, sharing one prediction by the controller's model, and on the wrist wrenches
(derivation, frames and choices: ``docs/estimation.md``).

Per tick (``update(meas, tau_prev)``), with the measurement ``D = delay_ticks`` ticks old:

1. **Predict** the estimate at the measurement's tick from the previous one over one tick with the
   torque that was applied then (:meth:`KalmanEstimator._step`): the model's closed-chain
   acceleration ``phidd_m = A_0 + B tau + G f_2`` with the wrench ``f_2`` that keeps the chain closed
   (``R_hat phidd = c``, Gauss's principle on paper eq. 9), plus the estimated acceleration error
   ``d``; the floating frame's acceleration from it drives the beam's modes.
2. **Correct** with the measurement: joints ``(phi, phid, d)`` per joint from ``(phi, phid)``,
   modes ``(eta, etad, delta)`` from ``(q_f, qd_f)``, wrenches ``f_j`` (random walks) from ``f_j``.
3. **Forecast** ``D`` ticks to now with the torques applied since (the first of those steps is the
   next tick's prediction, so a one-tick delay costs one model evaluation per tick).

The output is a :class:`~controllers.laws.contract.Measurement` of the same fields at the current
tick: ``phi``, ``dphi`` (6,), ``q_f = S eta + q_qs``, ``dq_f = S etad`` (n,), ``f_1``, ``f_2`` (3,).
The wrenches are filtered, not predicted by the model: ``docs/estimation.md``, "Wrenches", says why.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from controllers.config import check_keys
from controllers.errors import ConfigError
from controllers.estimation.base import EstimatorContext
from controllers.estimation.flex import FlexModes
from controllers.estimation.gains import KalmanGains, kalman_gains
from controllers.estimation.noise import NoiseSpec, ProcessNoise
from controllers.laws.contract import Measurement
from controllers.model.closed_chain import inv3_sym, solve3

__all__ = ["FLOOR", "KalmanEstimator"]

# Standard deviations put in place of a zero noise figure, so that every measurement covariance is
# positive definite (the filter then follows a noiseless channel to within these).
FLOOR = NoiseSpec(
    joint_angle=1e-9, joint_rate=1e-7, force=1e-5, torque=1e-6, vertex_position=1e-10, vertex_velocity=1e-8
)
# Initial standard deviations of the states that no sensor measures directly (the first updates
# then use the time-varying gains from these, KalmanGains.startup).
_D0 = 10.0  # rad/s^2: joint acceleration error
_DELTA0 = 5e-5  # m: modal static offset (the paper beam sags 30 um)
_FLEX_SCALE = 1e-6  # m: the beam's states are scaled to um for the Riccati equation


class _State(NamedTuple):
    """One estimate: ``xj`` (3, 6) rows ``phi``, ``phid``, ``d``; ``xf`` (3r,) ``(eta, etad, delta)``;
    ``f`` (2, 3) the wrenches of arms 1 and 2; ``u`` (2,) the frame's ``(a_n, alpha)`` over the tick
    that led here."""

    xj: np.ndarray
    xf: np.ndarray
    f: np.ndarray
    u: np.ndarray


def _floored(noise: NoiseSpec) -> NoiseSpec:
    return NoiseSpec(**{k: max(getattr(noise, k), getattr(FLOOR, k)) for k in FLOOR.__dataclass_fields__})


class KalmanEstimator:
    """The estimator of the module docstring, made from an
    :class:`~controllers.estimation.base.EstimatorContext`; its ``options`` are
    :class:`~controllers.estimation.noise.ProcessNoise` fields.

    Attributes: ``process`` (the :class:`ProcessNoise` used), ``modes`` (:class:`FlexModes`),
    ``joint_gains``, ``force_gains``, ``torque_gains``, ``flex_gains`` (:class:`KalmanGains`;
    ``flex_gains`` is None without kept modes), ``R_joint`` (2, 2) and ``R_flex`` (2n, 2n) the
    measurement covariances they were designed for.
    """

    name = "kalman"

    def __init__(self, context: EstimatorContext) -> None:
        opts = dict(context.options)
        check_keys(opts, ProcessNoise.keys(), where="estimator", prefix="estimator.")
        try:
            self.process = pn = ProcessNoise(**opts)
        except ConfigError as exc:
            raise ConfigError(str(exc).replace("ProcessNoise.", "estimator.", 1)) from None
        if not isinstance(context.noise, NoiseSpec):
            raise ConfigError(f"noise = {context.noise!r}: expected a NoiseSpec")
        self.model = model = context.model
        self.dt = dt = float(context.control_dt)
        self.delay = int(context.delay_ticks)
        nz = _floored(context.noise)
        n = model.n_flex
        projection = np.asarray(context.projection, dtype=float)
        if projection.ndim != 2 or projection.shape[0] != n:
            raise ConfigError(
                f"projection has shape {projection.shape}: expected ({n}, m) for {n} flexible coordinates"
            )
        # joints, per joint: x = (phi, phid, d), z = (phi, phid)
        F = np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        Bu = np.array([0.5 * dt * dt, dt, 0.0])
        Q = pn.accel**2 * np.outer(Bu, Bu) + np.diag([0.0, 0.0, pn.accel_drift**2 * dt])
        H = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        self.R_joint = np.diag([nz.joint_angle**2, nz.joint_rate**2])
        P0 = np.diag([nz.joint_angle**2, nz.joint_rate**2, _D0**2])
        self.joint_gains = kalman_gains(F, H, Q, self.R_joint, P0)
        # wrenches, per component: a random walk, z = f (the first estimate is the first sample)
        one = np.ones((1, 1))
        self.force_gains = kalman_gains(one, one, one * pn.force_drift**2 * dt, one * nz.force**2, one * nz.force**2)
        self.torque_gains = kalman_gains(
            one, one, one * pn.torque_drift**2 * dt, one * nz.torque**2, one * nz.torque**2
        )
        # the beam: kept modes (eta, etad, delta), z = (q_f - q_qs, qd_f)
        self.modes = modes = FlexModes(model.beam, cutoff_hz=pn.flex_cutoff / dt, damping=pn.flex_damping)
        r = modes.count
        self._r, self._n = r, n
        self._z = np.zeros(2 * n)  # work array: the beam's innovation
        C = projection @ projection.T  # q_f covariance per unit vertex variance, (n, n)
        self.R_flex = np.block(
            [[nz.vertex_position**2 * C, np.zeros((n, n))], [np.zeros((n, n)), nz.vertex_velocity**2 * C]]
        )
        if r:
            self._Ff, Gf = modes.discretise(dt)
            self._GL = Gf @ modes.load  # (3r, 2): state change per unit (a_n, alpha)
            Qf = self._GL @ np.diag([pn.flex_accel**2, pn.accel**2]) @ self._GL.T
            Qf[2 * r :, 2 * r :] += np.eye(r) * pn.flex_drift**2 * dt
            Hf = np.zeros((2 * n, 3 * r))
            Hf[:n, :r] = modes.shapes
            Hf[n:, r : 2 * r] = modes.shapes
            self._Hf = Hf
            P0f = np.diag(np.concatenate([np.full(r, _DELTA0**2), np.full(r, (_DELTA0 * 2 * math.pi * 100) ** 2),
                                          np.full(r, _DELTA0**2)]))  # fmt: skip
            s2 = _FLEX_SCALE**2
            g = kalman_gains(self._Ff, Hf, Qf / s2, self.R_flex / s2, P0f / s2)
            self.flex_gains = KalmanGains(g.startup, g.steady, g.prior * s2, g.posterior * s2)
        else:
            self.flex_gains = None
        self._shapes = modes.shapes
        self._qs = modes.quasi_static
        self._pinv_shapes = np.linalg.pinv(modes.shapes) if r else np.zeros((0, n))
        # (q_f, qd_f) = Sx (eta, etad, delta, a_n, alpha), (2n, 3r + 2)
        self._Sx = np.zeros((2 * n, 3 * r + 2))
        self._Sx[:n, :r] = modes.shapes
        self._Sx[n:, r : 2 * r] = modes.shapes
        self._Sx[:n, 3 * r :] = modes.quasi_static
        self._xu = np.zeros(3 * r + 2)
        # the step's transition: d reaches phi and phid through the model's acceleration (where the
        # closure projects it), not through F's third column
        self._Fj, self._Bj = np.array([[1.0, dt, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), Bu[:, None]
        arms = model.arms
        self._arm1, self._arm2 = arms[0], arms[1]
        self._B = np.zeros((6, 6))  # work array: the block-diagonal B = M_hat^-1
        self.reset()

    # ------------------------------------------------------------------ the model's prediction
    def _model(self, phi, dphi, q_f, dq_f, tau, d):
        """The model's closed-chain response to ``tau`` (6,) N m at a state, with the estimated
        acceleration error ``d`` (6,) rad/s^2: joint accelerations ``a`` (6,) rad/s^2 and the
        floating frame's ``u = (a_n, alpha)`` (m/s^2, rad/s^2).

        ``phidd = A_0 + B tau + d + G f_2`` (paper eq. 9) with the wrench ``f_2`` that keeps the chain
        closed (so that ``d`` moves the estimate only along motions the chain can make),
        ``R_hat phidd = c`` (Gauss's principle), ``c = Jd_2 phid_2 - S Jd_1 phid_1 + thetad^2 l (cos,
        sin, 0)``, ``S = [[1, 0, -l sin], [0, 1, l cos], [0, 0, 1]]`` (gripper 2 moves with gripper 1
        as one rigid beam; ``R_hat = [S J_1, -J_2]``)."""
        model = self.model
        M, N, RT = model.inverse_dynamics(phi, dphi, q_f, dq_f)
        B = self._B
        B[:3, :3] = inv3_sym(M[:3, :3])
        B[3:, 3:] = inv3_sym(M[3:, 3:])
        a0 = B @ (tau - N)
        a0 += d
        G = B @ RT  # (6, 3)
        Rh = RT.T
        p, dp = phi.tolist(), dphi.tolist()
        _, _, _, pose1, J1, Jd1 = self._arm1.scalar_terms(p[:3], dp[:3])
        Jd2 = self._arm2.scalar_terms(p[3:], dp[3:])[5]
        th = pose1[2] - model.grasp_angle
        c, s, L = math.cos(th), math.sin(th), model.length
        thd2 = (dp[0] + dp[1] + dp[2]) ** 2
        r0, r1, r2 = (Rh @ a0).tolist()
        cvec = (
            Jd2[0] - Jd1[0] + L * s * Jd1[2] + thd2 * L * c - r0,
            Jd2[1] - Jd1[1] - L * c * Jd1[2] + thd2 * L * s - r1,
            Jd2[2] - Jd1[2] - r2,
        )
        RG = (Rh @ G).tolist()
        f2 = solve3(RG, cvec)
        a = a0 + G @ f2

        a1 = a[:3].tolist()
        (j00, j01, j02), (j10, j11, j12), _ = J1
        gx = j00 * a1[0] + j01 * a1[1] + j02 * a1[2] + Jd1[0]  # gripper 1's acceleration
        gy = j10 * a1[0] + j11 * a1[1] + j12 * a1[2] + Jd1[1]
        alpha = a1[0] + a1[1] + a1[2]
        u = np.array([-s * gx + c * gy + 0.5 * L * alpha + model.beam.gravity * c, alpha])
        return a, u

    def _flex(self, st: _State) -> tuple[np.ndarray, np.ndarray]:
        """``q_f = S eta + q_qs(u)``, ``qd_f = S etad`` (n,) each, as one product."""
        self._xu[: 3 * self._r] = st.xf
        self._xu[3 * self._r :] = st.u
        q = self._Sx @ self._xu
        return q[: self._n], q[self._n :]

    def _step(self, st: _State, tau: np.ndarray) -> _State:
        """The estimate one tick later with ``tau`` held over the tick (step 1 of the module docstring):
        ``phi+ = phi + dt phid + dt^2/2 phidd_m``, ``phid+ = phid + dt phidd_m``, ``d+ = d`` per joint
        (``phidd_m`` includes ``d``), the modes by their exact discretisation with the frame's
        acceleration held."""
        xj = st.xj
        q_f, dq_f = self._flex(st)
        a, u = self._model(xj[0], xj[1], q_f, dq_f, tau, xj[2])
        xj = self._Fj @ xj
        xj += self._Bj * a
        xf = self._Ff @ st.xf + self._GL @ u if self._r else st.xf
        return _State(xj, xf, st.f, u)

    # ------------------------------------------------------------------ the filter
    def _initial(self, meas: Measurement) -> _State:
        """The first estimate: the measurement itself, no acceleration error, the modes at their
        static rest under gravity."""
        phi, dphi = np.array(meas.phi, dtype=float), np.array(meas.dphi, dtype=float)
        th = self.model.beam_state(phi, dphi).q_r[2]
        u = np.array([self.model.beam.gravity * math.cos(th), 0.0])
        r = self._r
        xf = np.zeros(3 * r)
        if r:
            eta = self._pinv_shapes @ (np.asarray(meas.q_f) - self._qs @ u)
            xf[:r] = eta
            xf[r : 2 * r] = self._pinv_shapes @ np.asarray(meas.dq_f)
            xf[2 * r :] = eta - (self.modes.load @ u) / self.modes.omega**2
        f = np.zeros((2, 3))
        f[1] = meas.f2
        if meas.f1 is not None:
            f[0] = meas.f1
        return _State(np.stack([phi, dphi, np.zeros(6)]), xf, f, u)

    def _correct(self, st: _State, meas: Measurement) -> _State:
        """Step 2 of the module docstring, with the gains of update number ``self.updates``."""
        k = self.updates
        innov = np.empty((2, 6))
        np.subtract(meas.phi, st.xj[0], out=innov[0])
        np.subtract(meas.dphi, st.xj[1], out=innov[1])
        xj = st.xj + self.joint_gains.at(k) @ innov
        gain = self._wrench_gain(k)
        f = st.f.copy()
        f[1] += gain * (meas.f2 - f[1])
        if meas.f1 is not None:
            f[0] += gain * (meas.f1 - f[0])
        xf = st.xf
        if self._r:
            z = self._z
            np.subtract(meas.q_f, self._qs @ st.u, out=z[: self._n])
            z[self._n :] = meas.dq_f
            z -= self._Hf @ xf
            xf = xf + self.flex_gains.at(k) @ z
        self.updates += 1
        return _State(xj, xf, f, st.u)

    def _wrench_gain(self, k: int) -> np.ndarray:
        kf, kt = float(self.force_gains.at(k)[0, 0]), float(self.torque_gains.at(k)[0, 0])
        return np.array([kf, kf, kt])

    def reset(self) -> None:
        """Forget the estimate (a new run or episode)."""
        self._tick = 0
        self._post: _State | None = None
        self._post_tick = 0
        self._torques: dict[int, np.ndarray] = {}
        self._cache: tuple[int, _State] | None = None
        self.updates = 0

    def _step_from(self, st: _State, tick: int) -> _State:
        """``st`` (at ``tick``) one tick on with the torque applied at ``tick``; the step from the
        posterior is kept, as the next tick's prediction starts with the same one."""
        if st is self._post and self._cache is not None and self._cache[0] == tick:
            return self._cache[1]
        tau = self._torques.get(tick)
        out = self._step(st, np.zeros(6) if tau is None else tau)
        if st is self._post:
            self._cache = (tick, out)
        return out

    def update(self, meas: Measurement, tau_prev: np.ndarray | None) -> Measurement:
        """One tick (module docstring).

        Args:
            meas: the observer's measurement, ``delay_ticks`` old (before the observer's buffer has
                filled, its oldest sample).
            tau_prev: the torque (6,) N m applied over the previous tick; None at the first tick.

        Returns:
            The estimate at the current tick: a ``Measurement`` of the same fields, ``f1`` None
            when ``meas.f1`` is.
        """
        k = self._tick
        self._tick += 1
        if tau_prev is not None and k > 0:
            self._torques[k - 1] = np.array(tau_prev, dtype=float)
            self._torques.pop(k - 2 - self.delay, None)
        m = max(0, k - self.delay)  # the tick the measurement was taken at
        if self._post is None:
            self._post, self._post_tick = self._initial(meas), m
        while self._post_tick < m:
            prior = self._step_from(self._post, self._post_tick)
            self._post_tick += 1
            self._cache = None
            self._post = self._correct(prior, meas) if self._post_tick == m else prior
        st = self._post
        for tick in range(self._post_tick, k):
            st = self._step_from(st, tick)
        q_f, dq_f = self._flex(st)
        f1 = None if meas.f1 is None else st.f[0]
        return Measurement(meas.t + (k - m) * self.dt, st.xj[0], st.xj[1], q_f, dq_f, st.f[1], f1)
