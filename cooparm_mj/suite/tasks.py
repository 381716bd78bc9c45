"""Tasks of the cooparm domain: ``Track``, ``Carry`` and ``Hold`` over a shared :class:`CoopArmTask`.

Shared by every task (:class:`CoopArmTask`):

* Action: a ``BoundedArray`` of shape (6,) in [-1, 1] whose meaning the keyword ``action_space``
  chooses (:mod:`cooparm_mj.suite.actions`): by default (``"torque"``) the six motor torques (arm 1
  shoulder, elbow, wrist, then arm 2) divided by their limits ``params.arms.torque_limits``; also
  ``"torque-static"``, ``"joint-position"``, ``"chord"`` and ``"residual"`` (with ``residual_base``,
  ``residual_scale``; ``gains``). An action of another shape, outside the bounds or not finite is
  a ``ValueError`` (never a silent clip).
* Observation (``OrderedDict`` of float64 arrays): ``joint_angles`` (6,) rad and ``joint_velocities``
  (6,) rad/s, ``q_f`` and ``dq_f`` (n,) m and m/s (the beam's flexible coordinates on the model's
  B-spline basis) — these four from the :class:`cooparm_mj.plant.observer.Observer`, the same one a project
  controller uses (with its noise and delay, ticked once per control step), through the same state
  estimator (:mod:`controllers.estimation`: ``estimator``, default ``"none"``); ``beam_pose`` (3,)
  (p_ox, p_oy, theta) in (m, m, rad) and ``beam_velocity`` (3,) (m/s, m/s, rad/s) of the chord frame;
  ``wrist_wrenches`` (2, 3) (f_x, f_y, m) in (N, N, N m) that each arm applies to the beam; the task's
  target (``reference`` and ``reference_velocity`` for ``track``, at the sensed time; ``goal``
  otherwise), and
  ``time_remaining`` (1,) s. Plant quantities describe the state at the start of the last physics
  step (``mj_step`` semantics, as in the project loop): ``physics.sensed_time()``.
* Episode: the plant starts at rest with a straight beam at ``arms.initial_beam_pose`` plus an offset
  drawn from the episode's seed, U(-1, 1) x ``initial_offset`` (default :data:`INITIAL_OFFSET`: 5 mm,
  5 mm, 0.01 rad; the arms at its closed-chain pose, ``PlantView.place_beam``), so that two seeds
  differ from the first observation on; the task's reference or goal is drawn around the nominal
  pose. The episode ends after ``ceil(time_limit / control_timestep)`` control steps (discount 1), or
  earlier with discount 0 when the beam is lost (:meth:`CoopArmTask.lost`, ``task.termination_reason``
  says why): a grasp violation above :data:`LOST_GRASP` (0.1 mm, the project loop's bound), a jaw-face
  error above :data:`LOST_ERROR` (0.15 m: the track reward is below 1e-4 there) from the task's
  reference (the plan for ``carry``, the initial pose for ``hold``), or an action component at its
  bound (|a| = 1, saturated torque; in the target spaces a torque at its limit) for
  :data:`SATURATION_TIME` (0.2 s) in a row. The arms need
  torque to hold against gravity: a zero-torque or random policy loses the beam within a second.
* Rewards are in [0, 1] per step (``dm_control.utils.rewards.tolerance``, as :func:`tolerance`); the
  pose error used by all three is the jaw-face error ``e = max_j |x_j - x_j,target|`` (m), where
  ``x_{1,2} = p_o -+ R(theta) (l/2, 0)`` are the beam ends: it turns the angle error into the distance the ends are off.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import numbers
from typing import Any

import numpy as np
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from controllers.errors import ConfigError
from controllers.estimation import DEFAULT_ESTIMATOR, Estimator, make_estimator, resolve_estimator
from controllers.model.closed_chain import ClosedChainModel, ModelScaling
from controllers.trajectory import Quintic, Sample, Sinusoid, carry, check_reachable
from cooparm_mj.plant.observer import Measurement, NoiseSpec, Observer
from cooparm_mj.suite.actions import RESIDUAL_SCALE, make_action_space

__all__ = [
    "BOX",
    "Carry",
    "CARRY_ERROR",
    "CoopArmTask",
    "default_model_scaling",
    "end_speed",
    "Hold",
    "HOLD_ERROR",
    "INITIAL_OFFSET",
    "jaw_error",
    "tolerance",
    "LOST_ERROR",
    "LOST_GRASP",
    "Push",
    "REST_SPEED",
    "SATURATION_TIME",
    "Track",
    "TRACK_ERROR",
    "VIBRATION",
]

# Reward shapes: (bound, margin) of the tolerance; inside the bound the term is 1.
TRACK_ERROR = (0.005, 0.05)  # m jaw-face error; gaussian, 0.1 at 5 cm beyond the bound
CARRY_ERROR = (0.005, 0.1)  # m to the goal; long tail, 0.1 at 10 cm beyond the bound
HOLD_ERROR = (0.002, 0.02)  # m from the initial pose; gaussian, 0.1 at 2 cm beyond the bound
REST_SPEED = (0.01, 0.1)  # m/s of the faster beam end; gaussian, 0.5 at the margin
VIBRATION = (0.005, 0.05)  # m/s RMS deflection rate of the free vertices; gaussian, 0.5 at the margin
# Episode distributions: the reachable box around the initial pose (README: +-0.3 m, +-30 deg all
# reachable with |sin phi2| >= 0.67).
BOX = (0.2, 0.2, math.radians(20.0))  # m, m, rad
INITIAL_OFFSET = (0.005, 0.005, 0.01)  # m, m, rad: half-widths of the seeded start offset
# The beam is lost (the episode ends, discount 0):
LOST_GRASP = 1e-4  # m grasp violation (cooparm_mj.closedloop.loop.GRASP_BOUND)
LOST_ERROR = 0.15  # m jaw-face error from the task's reference
SATURATION_TIME = 0.2  # s an action component may stay at its bound in a row


def tolerance(x: float, bound: float, margin: float, sigmoid: str = "gaussian", value_at_margin: float = 0.1) -> float:
    """``dm_control.utils.rewards.tolerance(x, bounds=(0, bound), margin, sigmoid, value_at_margin)``
    for a scalar ``x >= 0`` and the two sigmoids the tasks use, in closed form (the same formulas;
    tested equal to it): 1 for ``x <= bound``, else ``exp(-(d s)^2 / 2)`` with ``s^2 = -2 ln v``
    (gaussian) or ``1 / ((d s)^2 + 1)`` with ``s^2 = 1/v - 1`` (long_tail), ``d = (x - bound) /
    margin``. dm_control's general version costs 10 us a call, a tenth of an environment step's budget."""
    if x <= bound:
        return 1.0
    d = (x - bound) / margin
    if sigmoid == "gaussian":
        return math.exp(d * d * math.log(value_at_margin))
    if sigmoid == "long_tail":
        return 1.0 / (d * d * (1.0 / value_at_margin - 1.0) + 1.0)
    raise ValueError(f"sigmoid {sigmoid!r}: expected 'gaussian' or 'long_tail'")


def jaw_error(pose, target, length: float) -> float:
    """``max_j |x_j(pose) - x_j(target)|`` over the two beam ends ``x = p_o -+ R(theta) (l/2, 0)``, m."""
    half = 0.5 * length
    dx = pose[0] - target[0]
    dy = pose[1] - target[1]
    ux = half * (math.cos(pose[2]) - math.cos(target[2]))
    uy = half * (math.sin(pose[2]) - math.sin(target[2]))
    return math.sqrt(max((dx - ux) ** 2 + (dy - uy) ** 2, (dx + ux) ** 2 + (dy + uy) ** 2))


def end_speed(pose: np.ndarray, velocity: np.ndarray, length: float) -> float:
    """Speed of the faster beam end, ``max_j |pd_o -+ thetad R(theta) (0, l/2)|``, m/s."""
    half = 0.5 * length * velocity[2]
    ux, uy = -half * math.sin(pose[2]), half * math.cos(pose[2])
    vx, vy = velocity[0], velocity[1]
    return math.sqrt(max((vx - ux) ** 2 + (vy - uy) ** 2, (vx + ux) ** 2 + (vy + uy) ** 2))


def default_model_scaling(n_free_vertices: int) -> ModelScaling:
    """The nominal model with a basis the plant's free vertices can determine: the project default
    of 12 knot spans (n = 11 cubic coordinates) or fewer, ``n <= n_free_vertices`` (the fast preset's
    8-segment rod has 5 free vertices, hence n = 5)."""
    degree = ModelScaling.degree
    k = min(ModelScaling.n_knot_intervals, n_free_vertices + 4 - degree)
    return ModelScaling(n_knot_intervals=k)


def _box(value: Any) -> np.ndarray:
    box = np.asarray(value, dtype=float)
    if box.shape != (3,) or not np.all(np.isfinite(box)) or np.any(box < 0):
        raise ValueError(f"box = {value!r}: expected 3 non-negative half-widths (m, m, rad)")
    return box


class CoopArmTask(base.Task):
    """Shared action, observation, episode length and observer (module docstring).

    ``control_timestep`` s (set by the loader); ``time_limit`` s of simulated time; ``random`` a seed
    or ``numpy.random.RandomState`` (episodes, observer noise); ``noise`` a
    :class:`~cooparm_mj.plant.observer.NoiseSpec` (or its fields as a dict) and ``delay_ticks`` of the
    observer; ``model_scaling`` the controller model's :class:`ModelScaling` (default:
    :func:`default_model_scaling`); ``initial_offset`` (m, m, rad) the half-widths of the seeded start
    offset (zeros: every episode starts at the nominal pose); ``terminate`` (default True) whether a
    lost beam ends the episode; ``estimator`` the state estimator between the observer and the
    measurement (``"kalman"``, ``"none"`` or ``"package.module:factory"``; default ``"none"``, as in
    the project loop) and ``estimator_options`` its options (a scenario's
    ``[estimator]`` table without ``kind``); ``action_space`` (default ``"torque"``),
    ``residual_base``, ``residual_scale`` and ``gains``: what an action means
    (:func:`cooparm_mj.suite.actions.make_action_space`).
    """

    target_keys: tuple[str, ...] = ("goal",)

    def __init__(
        self,
        *,
        control_timestep: float,
        time_limit: float,
        random: Any = None,
        noise: NoiseSpec | dict[str, float] | None = None,
        delay_ticks: int = 0,
        model_scaling: ModelScaling | dict[str, Any] | None = None,
        initial_offset: Any = INITIAL_OFFSET,
        terminate: bool = True,
        estimator: str | None = None,
        estimator_options: dict[str, Any] | None = None,
        action_space: str = "torque",
        residual_base: Any = None,
        residual_scale: float = RESIDUAL_SCALE,
        gains: Any = None,
    ) -> None:
        super().__init__(random=random)
        # what an action means (cooparm_mj.suite.actions); None for raw torque, the fast path
        space = make_action_space(action_space, residual_base=residual_base, residual_scale=residual_scale, gains=gains)
        self.action_space = space
        self._action = None if space.name == "torque" else space
        self.initial_offset = _box(initial_offset)
        if not isinstance(terminate, (bool, np.bool_)):  # bool("no") is True
            raise ConfigError(f"terminate = {terminate!r}: expected True or False")
        self.terminate = bool(terminate)
        self.termination_reason: str | None = None
        self._saturated = 0
        self._sat_steps = 1
        if not (isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0):
            raise ValueError(f"time_limit = {time_limit!r}: expected a positive time in s")
        self.control_timestep = float(control_timestep)
        self.time_limit = float(time_limit)
        self.n_steps = max(1, math.ceil(time_limit / control_timestep - 1e-9))
        self._sat_steps = max(1, math.ceil(SATURATION_TIME / control_timestep - 1e-9))
        self.noise = NoiseSpec(**noise) if isinstance(noise, dict) else noise
        if noise is not None and not isinstance(self.noise, NoiseSpec):
            raise ValueError(f"noise = {noise!r}: expected a NoiseSpec, a dict of its fields or None")
        if not isinstance(delay_ticks, numbers.Integral) or isinstance(delay_ticks, bool) or delay_ticks < 0:
            raise ValueError(f"delay_ticks = {delay_ticks!r}: expected a non-negative integer number of ticks")
        self.delay_ticks = int(delay_ticks)
        if isinstance(model_scaling, dict):
            model_scaling = ModelScaling(**model_scaling)
        self.model_scaling = model_scaling
        self.flat_observation = False  # set by the loader from environment_kwargs
        self.estimator_kind = DEFAULT_ESTIMATOR if estimator is None else estimator
        resolve_estimator(self.estimator_kind)
        self.estimator_options = dict(estimator_options or {})
        self.model: ClosedChainModel | None = None
        self.observer: Observer | None = None
        self.estimator: Estimator | None = None
        self._tau_prev: np.ndarray | None = None
        self._spec = specs.BoundedArray((6,), np.float64, -1.0, 1.0, name=self.action_space.name)
        self._limits = np.ones(6)
        self._steps = 0
        self._meas: tuple[int, Measurement] | None = None
        self._err: tuple[int, float] | None = None
        self._ref_times: list[float] = []
        self._ref_table: list[Sample] = []

    # -- what a subclass provides ---------------------------------------------------------------
    def draw_episode(self, physics) -> None:
        """Draw this episode's random quantities from ``self.random``."""

    def reference(self, t: float) -> Sample:
        """The beam-pose reference ``q_r,d(t)`` a tracking controller should follow (m, m, rad)."""
        raise NotImplementedError

    def targets(self, physics) -> dict[str, np.ndarray]:
        """The task's target observations."""
        raise NotImplementedError

    # -- episode --------------------------------------------------------------------------------
    def bind(self, physics) -> None:
        """Build the controller model and the observer for ``physics`` (once per plant)."""
        params = physics.params
        if self.model is None or self.model.params != params:
            scaling = self.model_scaling or default_model_scaling(len(physics.free_vertices()))
            self.model = ClosedChainModel(params, scaling)
            self.observer = None
        if self.observer is None or self.observer.view is not physics.view:
            self.observer = Observer(physics.view, self.model, noise=self.noise, delay_ticks=self.delay_ticks, seed=0)
            context = self.observer.estimator_context(self.model, self.control_timestep, self.estimator_options)
            self.estimator = make_estimator(self.estimator_kind, context)
        self._limits = physics.torque_limits()
        self.initial_pose = np.asarray(params.arms.initial_beam_pose, dtype=float)
        self.length = params.beam.length

    def initialize_episode(self, physics) -> None:
        """Start from ``qpos0`` at rest (the physics was just reset), draw the episode, reset the
        observer with a seed drawn from ``self.random``."""
        self.bind(physics)
        physics.clear_pushes()
        self._steps = 0
        self._meas = None
        self._err = None
        self._saturated = 0
        self.termination_reason = None
        self.start_pose = self.initial_pose + self.random.uniform(-1.0, 1.0, 3) * self.initial_offset
        if np.any(self.initial_offset > 0):
            physics.view.place_beam(self.start_pose)
            physics.forward()
        self.draw_episode(physics)
        self._tabulate_references(physics)
        self.observer.reset(seed=int(self.random.randint(2**31 - 1)))
        self.estimator.reset()
        self._tau_prev = None
        if self._action is not None:
            self._action.bind(self, physics)
        super().initialize_episode(physics)

    def _tabulate_references(self, physics) -> None:
        """The reference at the sensed time of every control step of the episode, evaluated once
        at its start: ``t_0`` now, ``t_k = t_0 + k * control_timestep - timestep`` after step ``k``
        (``mj_step`` semantics, :meth:`Physics.sensed_time`). An evaluation inside the stepping loop
        costs three times what it costs here (cold caches), so the whole table costs less than the
        evaluations it saves; a step at another time (a physics stepped by hand) evaluates anew."""
        t0, h, dt = physics.time(), physics.timestep(), self.control_timestep
        times = [t0] + [t0 + k * dt - h for k in range(1, self.n_steps + 1)]
        self._ref_times = times
        self._ref_table = [self.reference(t) for t in times]

    def current_reference(self, physics) -> Sample:
        """:meth:`reference` at the sensed time of the current state (from the episode's table)."""
        t, k = physics.sensed_time(), self._steps
        times = self._ref_times
        if k < len(times) and abs(times[k] - t) <= 1e-9:
            return self._ref_table[k]
        return self.reference(t)

    def observation_spec(self, physics) -> collections.OrderedDict:
        """Shapes of :meth:`get_observation` (float64), known before the first reset; a single
        ``observations`` vector when the environment flattens them (``flat_observation=True``)."""
        self.bind(physics)
        n = self.model.n_flex
        shapes = {
            "joint_angles": (6,), "joint_velocities": (6,), "beam_pose": (3,), "beam_velocity": (3,),
            "q_f": (n,), "dq_f": (n,), "wrist_wrenches": (2, 3),
            **{k: (3,) for k in self.target_keys}, "time_remaining": (1,),
        }  # fmt: skip
        if self.flat_observation:
            size = sum(int(np.prod(s)) for s in shapes.values())
            shapes = {control.FLAT_OBSERVATION_KEY: (size,)}
        return collections.OrderedDict((k, specs.Array(s, np.float64, name=k)) for k, s in shapes.items())

    def action_spec(self, physics) -> specs.BoundedArray:
        """Torques over limits, shape (6,), in [-1, 1]."""
        return self._spec

    def before_step(self, action, physics) -> None:
        """Check ``action`` against the spec and set the torques ``action * limits`` (N m)."""
        if type(action) is np.ndarray and action.dtype == np.float64 and action.shape == (6,):
            a = action  # what a learner passes: checked as floats, without a conversion
        else:
            try:
                raw = np.asarray(action)
                # a complex, boolean or text action is refused: converting it would drop or invent a value
                a = None if raw.dtype.kind not in "iuf" else raw.astype(np.float64)
            except (TypeError, ValueError):
                a = None
            if a is None or a.shape != (6,):
                what = f"action {action!r} is not real numbers" if a is None else f"action has shape {a.shape}"
                raise ValueError(f"{what}: {self._expected}")
        values = a.tolist()
        a0, a1, a2, a3, a4, a5 = values
        if not (  # NaN fails the comparison too
            -1.0 <= a0 <= 1.0 and -1.0 <= a1 <= 1.0 and -1.0 <= a2 <= 1.0
            and -1.0 <= a3 <= 1.0 and -1.0 <= a4 <= 1.0 and -1.0 <= a5 <= 1.0
        ):  # fmt: skip
            finite = all(math.isfinite(x) for x in values)
            what = f"action {values} is {'outside the bounds' if finite else 'not finite'}"
            raise ValueError(f"{what}: {self._expected}")
        ctrl = physics.view.ctrl
        if self._action is None:
            np.multiply(a, self._limits, out=ctrl)
        else:
            ctrl[:] = self._action.torque(a, self, physics)
            if not self._action.saturates_on_action:  # a target space: the motors' saturation counts
                values = (ctrl / self._limits).tolist()
        self._tau_prev = ctrl.copy()  # what the estimator's next update is told was applied
        self._steps += 1
        self._saturated = self._saturated + 1 if (1.0 in values or -1.0 in values) else 0

    @property
    def _expected(self) -> str:
        if self._action is not None:
            return f"expected shape (6,) with finite values in [-1.0, 1.0] (action space {self._action.name!r})"
        return (
            f"expected shape (6,) with finite values in [-1.0, 1.0] (torque / limit, limits "
            f"{self._limits.tolist()} N m)"
        )

    def lost(self, physics) -> str:
        """Why the beam is lost in this state (module docstring), or ''."""
        if self._saturated >= self._sat_steps:
            return f"an action component at its bound for {self._saturated * self.control_timestep:.3g} s"
        snap = physics.beam_snapshot()
        e = self.tracking_error(physics)
        if not e <= LOST_ERROR:  # NaN included
            return f"jaw-face error {e:.3g} m > {LOST_ERROR:g} m"
        viol = snap.grasp_violation[0]
        if viol > LOST_GRASP:
            return f"grasp violation {viol:.3g} m > {LOST_GRASP:g} m"
        return ""

    def get_termination(self, physics) -> float | None:
        """0.0 (a failure: discount 0) when the beam is lost (``termination_reason`` says why), 1.0
        (end, not a failure) after ``n_steps`` control steps; otherwise None."""
        if self.terminate:
            why = self.lost(physics)
            if why:
                self.termination_reason = why
                return 0.0
        return 1.0 if self._steps >= self.n_steps else None

    # -- observation ----------------------------------------------------------------------------
    @property
    def measurement(self) -> Measurement | None:
        """The observer's latest output (what a project controller would receive), or None before
        the first observation of the episode."""
        return None if self._meas is None else self._meas[1]

    def measure(self, physics) -> Measurement:
        """The estimator's output for the current physics state, from the observer's and the torque
        applied over the last step: ticks both once per state."""
        stamp = physics.view.stamp
        meas = self._meas
        if meas is None or meas[0] != stamp:
            raw = self.observer.measure(physics.beam_snapshot())
            meas = self._meas = (stamp, self.estimator.update(raw, self._tau_prev))
        return meas[1]

    def get_observation(self, physics) -> collections.OrderedDict:
        m = self.measure(physics)
        snap = physics.beam_snapshot()
        frame = snap.frame
        # filled key by key: OrderedDict(key=value, ...) goes through the keyword dict and costs
        # two and a half times as much
        obs = collections.OrderedDict()
        obs["joint_angles"] = m.phi
        obs["joint_velocities"] = m.dphi
        obs["beam_pose"] = frame.pose.copy()
        obs["beam_velocity"] = frame.velocity.copy()
        obs["q_f"] = m.q_f
        obs["dq_f"] = m.dq_f
        obs["wrist_wrenches"] = snap.wrenches.copy()
        obs.update(self.targets(physics))
        obs["time_remaining"] = np.array([(self.n_steps - self._steps) * self.control_timestep])
        return obs

    def tracking_error(self, physics) -> float:
        """Jaw-face error (m) of the beam to ``reference`` at the sensed time (once per state)."""
        stamp = physics.view.stamp
        err = self._err
        if err is None or err[0] != stamp:
            pose, target = physics.chord_frame().pose.tolist(), self.current_reference(physics).q.tolist()
            err = self._err = (stamp, jaw_error(pose, target, self.length))
        return err[1]


class Track(CoopArmTask):
    """Follow a reference beam trajectory drawn per episode.

    ``trajectory``: ``"sinusoid"`` (a ramped sinusoid along a random direction: position amplitude
    U(0.25, 0.75) x box, angle amplitude U(-0.75, 0.75) x box, frequency U(0.25, 0.75) Hz, ramp
    0.5 s), ``"quintic"`` (minimum-jerk carry through ``n_waypoints`` random poses uniform in
    0.75 x box, U(0.6, 1.0) s per move) or ``"mixed"`` (either, with equal probability). ``box``
    (m, m, rad) bounds every excursion from the initial pose. Both start at the initial pose at rest.

    Reward ``tolerance(e, bounds=(0, 5 mm), margin=5 cm, sigmoid="gaussian", value_at_margin=0.1)``
    with ``e`` the jaw-face error (m) to the reference at the sensed time.
    """

    target_keys = ("reference", "reference_velocity")
    KINDS = ("sinusoid", "quintic", "mixed")

    def __init__(self, *, trajectory: str = "mixed", box: Any = BOX, n_waypoints: int = 2, **kwargs: Any) -> None:
        if trajectory not in self.KINDS:
            raise ValueError(f"trajectory {trajectory!r} is unknown; expected one of {list(self.KINDS)}")
        if not (isinstance(n_waypoints, int) and n_waypoints >= 1):
            raise ValueError(f"n_waypoints = {n_waypoints!r}: expected a positive integer")
        super().__init__(**kwargs)
        self.kind, self.box, self.n_waypoints = trajectory, _box(box), n_waypoints
        self.trajectory = None
        self._last: tuple[float, Sample] | None = None

    def draw_episode(self, physics) -> None:
        rnd, q0, box = self.random, self.initial_pose, self.box
        kind = self.kind if self.kind != "mixed" else ("sinusoid", "quintic")[rnd.randint(2)]
        if kind == "sinusoid":
            direction = rnd.uniform(0.0, 2.0 * math.pi)
            a = rnd.uniform(0.25, 0.75)
            amplitude = [
                a * box[0] * math.cos(direction),
                a * box[1] * math.sin(direction),
                rnd.uniform(-0.75, 0.75) * box[2],
            ]
            self.trajectory = Sinusoid(q0, amplitude, rnd.uniform(0.25, 0.75), ramp=0.5)
        else:
            points = [q0] + [q0 + rnd.uniform(-0.75, 0.75, 3) * box for _ in range(self.n_waypoints)]
            self.trajectory = carry(points, rnd.uniform(0.6, 1.0, self.n_waypoints).tolist())
        self._last = None
        # every 50 ms: the references are smooth (<= 0.75 Hz, moves >= 0.6 s) and the box keeps |sin phi2|
        # >= 0.67 against the 0.2 refused; a finer grid made a reset cost 50 ms
        grid = np.arange(0.0, self.time_limit + 1e-9, 0.05)
        reach = check_reachable(self.trajectory, physics.params, grid)
        if not reach.ok:
            raise ValueError(
                f"track: the drawn {kind} leaves the workspace ({reach.message}); box = "
                f"{self.box.tolist()} (m, m, rad) is too large"
            )

    def reference(self, t: float) -> Sample:
        if self._last is None or self._last[0] != t:  # the observation and the reward share it
            self._last = (t, self.trajectory(t))
        return self._last[1]

    def targets(self, physics) -> dict[str, np.ndarray]:
        """The reference at the sensed time, so that ``beam_pose - reference`` is the tracking error."""
        s = self.current_reference(physics)
        return {"reference": s.q.copy(), "reference_velocity": s.dq.copy()}

    def get_reward(self, physics) -> float:
        """In [0, 1]: 1 while the jaw-face error is within 5 mm (class docstring)."""
        return tolerance(self.tracking_error(physics), TRACK_ERROR[0], TRACK_ERROR[1], "gaussian", 0.1)


def _calm(physics, length: float) -> float:
    """Product of the rest and vibration terms: the faster beam end's speed (m/s) within 1 cm/s and
    the RMS deflection rate of the free vertices (m/s) within 5 mm/s give 1; each term is 0.5 at 10x
    its bound."""
    snap = physics.beam_snapshot()
    v = end_speed(snap.frame.pose, snap.frame.velocity, length)
    w = math.sqrt(float(np.mean(snap.dw**2)))
    rest = tolerance(v, REST_SPEED[0], REST_SPEED[1], "gaussian", 0.5)
    vib = tolerance(w, VIBRATION[0], VIBRATION[1], "gaussian", 0.5)
    return rest * vib


class Carry(CoopArmTask):
    """Move the beam to a goal pose and stop it there.

    The goal is the initial pose plus U(-box, box) per component (m, m, rad); ``move_time`` (s) is
    the duration of the minimum-jerk plan ``reference(t)`` offered to tracking controllers (the
    observation holds only the goal).

    Reward ``r_goal * r_rest * r_vib``: ``r_goal = tolerance(e, (0, 5 mm), margin=10 cm,
    sigmoid="long_tail", value_at_margin=0.1)`` of the jaw-face error to the goal (m), times the
    calm terms of :func:`_calm` (end speed within 1 cm/s, RMS deflection rate within 5 mm/s).
    The reward is earned only at the goal: a controller following the plan scores about
    (time_limit - move_time) / time_limit per step (0.6 with the defaults, 2 s and 1 s).
    """

    def __init__(self, *, box: Any = BOX, move_time: float = 1.0, **kwargs: Any) -> None:
        if not (isinstance(move_time, (int, float)) and math.isfinite(move_time) and move_time > 0):
            raise ValueError(f"move_time = {move_time!r}: expected a positive time in s")
        super().__init__(**kwargs)
        self.box, self.move_time = _box(box), float(move_time)

    def draw_episode(self, physics) -> None:
        self.goal = self.initial_pose + self.random.uniform(-1.0, 1.0, 3) * self.box
        self.plan = Quintic(self.initial_pose, self.goal, self.move_time)
        reach = check_reachable(self.plan, physics.params, np.linspace(0.0, self.move_time, 21))
        if not reach.ok:
            raise ValueError(
                f"carry: the drawn goal leaves the workspace ({reach.message}); box = "
                f"{self.box.tolist()} (m, m, rad) is too large"
            )

    def reference(self, t: float) -> Sample:
        return self.plan(t)

    def targets(self, physics) -> dict[str, np.ndarray]:
        return {"goal": self.goal.copy()}

    def get_reward(self, physics) -> float:
        """In [0, 1]: 1 at rest within 5 mm of the goal, without vibration (class docstring)."""
        e = jaw_error(physics.chord_frame().pose, self.goal, self.length)
        r = tolerance(e, CARRY_ERROR[0], CARRY_ERROR[1], "long_tail", 0.1)
        return r * _calm(physics, self.length)


@dataclasses.dataclass(frozen=True)
class Push:
    """An external force on free vertex ``vertex``: ``force`` (f_x, f_y) N, world frame, held from
    ``start`` for ``duration`` s."""

    vertex: int
    force: tuple[float, float]
    start: float
    duration: float


class Hold(CoopArmTask):
    """Keep the beam still at its initial pose against random pushes.

    ``n_pushes`` pushes per episode, each on a random free vertex of the rod (``xfrc_applied``), of
    magnitude U(``push_force``) N in a random in-plane direction, held for ``push_duration`` s,
    starting at times U(0.1, 0.8) x time_limit (applied at control-step resolution).

    Reward ``r_pose * r_rest * r_vib``: ``r_pose = tolerance(e, (0, 2 mm), margin=2 cm,
    sigmoid="gaussian", value_at_margin=0.1)`` of the jaw-face error to the initial pose (m), times
    the calm terms of :func:`_calm`.
    """

    def __init__(
        self,
        *,
        n_pushes: int = 2,
        push_force: tuple[float, float] = (5.0, 20.0),
        push_duration: float = 0.05,
        **kwargs: Any,
    ) -> None:
        if not (isinstance(n_pushes, int) and n_pushes >= 0):
            raise ValueError(f"n_pushes = {n_pushes!r}: expected a non-negative integer")
        lo, hi = (float(f) for f in push_force)
        if not (0.0 <= lo <= hi and math.isfinite(hi)):
            raise ValueError(f"push_force = {push_force!r}: expected (low, high) N with 0 <= low <= high")
        if not (math.isfinite(push_duration) and push_duration > 0):
            raise ValueError(f"push_duration = {push_duration!r}: expected a positive time in s")
        super().__init__(**kwargs)
        self.n_pushes, self.push_force, self.push_duration = n_pushes, (lo, hi), float(push_duration)
        self.pushes: list[Push] = []

    def draw_episode(self, physics) -> None:
        rnd, free = self.random, physics.free_vertices()
        self.goal = self.initial_pose.copy()
        starts = np.sort(rnd.uniform(0.1, 0.8, self.n_pushes) * self.time_limit)
        self.pushes = []
        for t in starts:
            mag, ang = rnd.uniform(*self.push_force), rnd.uniform(0.0, 2.0 * math.pi)
            self.pushes.append(
                Push(
                    int(free[rnd.randint(len(free))]),
                    (mag * math.cos(ang), mag * math.sin(ang)),
                    float(t),
                    self.push_duration,
                )
            )
        self._active: frozenset[int] = frozenset()

    def before_step(self, action, physics) -> None:
        super().before_step(action, physics)
        t = physics.time()
        active = frozenset(k for k, p in enumerate(self.pushes) if p.start <= t + 1e-12 < p.start + p.duration)
        if active != self._active:
            physics.clear_pushes()
            total: dict[int, np.ndarray] = {}
            for k in active:
                p = self.pushes[k]
                total[p.vertex] = total.get(p.vertex, np.zeros(2)) + p.force
            for vertex, force in total.items():
                physics.push_vertex(vertex, force)
            self._active = active

    def reference(self, t: float) -> Sample:
        return Sample(self.goal.copy(), np.zeros(3), np.zeros(3))

    def targets(self, physics) -> dict[str, np.ndarray]:
        return {"goal": self.goal.copy()}

    def get_reward(self, physics) -> float:
        """In [0, 1]: 1 at rest within 2 mm of the initial pose, without vibration (class docstring)."""
        r = tolerance(self.tracking_error(physics), HOLD_ERROR[0], HOLD_ERROR[1], "gaussian", 0.1)  # to the goal
        return r * _calm(physics, self.length)
