"""The cooparm domain: two planar three-link arms rigidly grasping a flexible beam, as dm_control tasks.

Reads top to bottom like a dm_control suite domain: constants with units, the model loader, the task
factories, the ``Physics`` subclass with one-line named accessors (all of them delegate to the plant's
own :class:`cooparm_mj.plant.view.PlantView` over the raw ``mujoco`` structs), and, in
:mod:`cooparm_mj.suite.tasks`, the ``Task`` subclasses.

The model is the compiled ``cooparm_mj.plant.builder.build_model(params)`` handed to dm_control as it is
(``wrapper.MjModel(mujoco.MjModel)`` then ``Physics.from_model``): no MJCF round trip, which would keep
only 6 significant digits (``MjSpec.to_xml``).
"""

from __future__ import annotations

import inspect
import logging
from typing import Any

import mujoco
import numpy as np
from dm_control.mujoco import Physics as _MjPhysics
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_control.utils import containers

from controllers.params import ConfigError
from cooparm_mj.plant.builder import build_model
from cooparm_mj.plant.params import PlantConfig, load_preset, preset_names, substeps
from cooparm_mj.plant.view import BeamSnapshot, ChordFrame, PlantView
from cooparm_mj.suite import tasks as _tasks

__all__ = ["DEFAULT_TIME_LIMIT", "get_model", "get_params", "n_sub_steps", "Physics", "register_task", "SUITE"]

# s of simulated time per episode, per task (register_task fills it)
DEFAULT_TIME_LIMIT: dict[str, float] = {}

SUITE = containers.TaggedTasks()


# ------------------------------------------------------------------------------------- model
def get_params(preset: str) -> PlantConfig:
    """The parameters of the preset ``preset`` (a name of :func:`~cooparm_mj.plant.params.preset_names`
    or a plant file); an unknown name is a ``ValueError`` naming the known ones."""
    try:
        return load_preset(preset)
    except ConfigError as exc:
        if isinstance(preset, str) and preset in preset_names():
            raise
        raise ValueError(f"preset {preset!r} is unknown; expected one of {preset_names()} or a plant file") from exc


def get_model(params: PlantConfig) -> wrapper.MjModel:
    """The compiled plant for ``params`` wrapped for dm_control (``Physics.from_model``)."""
    return wrapper.MjModel(build_model(params))


def n_sub_steps(params: PlantConfig, control_timestep: float) -> int:
    """Physics steps per control step; ``ValueError`` unless ``control_timestep`` is a positive
    integer multiple of the preset's physics step (relative tolerance 1e-9)."""
    return substeps(control_timestep, params.plant.timestep)


def _environment(
    task_cls: Any,
    name: str,
    *,
    preset: str,
    time_limit: float | None,
    control_timestep: float | None,
    task_kwargs: dict[str, Any],
    environment_kwargs: dict[str, Any],
) -> control.Environment:
    params = get_params(preset)
    if control_timestep is None:  # the preset's: 1 ms (paper, soft), 20 ms (fast)
        control_timestep = params.plant.control_timestep
    nsub = n_sub_steps(params, control_timestep)
    limit = DEFAULT_TIME_LIMIT[name] if time_limit is None else time_limit
    _check_keywords(f"task_kwargs of {name!r}", task_kwargs, _keywords(task_cls, _tasks.CoopArmTask))
    _check_keywords(
        "environment_kwargs",
        environment_kwargs,
        (_keywords(control.Environment, control.Environment) or set()) - {"physics", "task"},
    )
    physics = Physics.from_params(params)
    task = task_cls(control_timestep=nsub * params.plant.timestep, time_limit=limit, **task_kwargs)
    # The task ends the episode after an exact number of control steps (get_termination), so the
    # Environment's float time limit is not used. legacy_step=False: plain mj_step, so that every
    # sensor and accessor after a step describes one and the same state (the project loop's stepping).
    for key in ("legacy_step", "n_sub_steps", "control_timestep", "time_limit"):
        if key in environment_kwargs:
            raise ValueError(
                f"environment_kwargs[{key!r}] is set by the task (pass time_limit and control_timestep "
                "in task_kwargs; legacy_step is always False)"
            )
    task.flat_observation = bool(environment_kwargs.get("flat_observation", False))
    return control.Environment(physics, task, n_sub_steps=nsub, legacy_step=False, **environment_kwargs)


def _keywords(factory: Any, base: type) -> set[str] | None:
    """The keyword arguments ``factory(...)`` accepts: a class's ``__init__``'s and, through
    ``**kwargs``, its bases' down to ``base``; a function's own. None when that cannot be told (a
    ``**kwargs`` that goes somewhere else than ``base``): then any keyword is the factory's to judge."""
    names: set[str] = set()
    chain = factory.__mro__ if isinstance(factory, type) else (None,)
    for klass in chain:
        if klass is not None and "__init__" not in vars(klass):
            continue
        try:
            params = inspect.signature(factory if klass is None else vars(klass)["__init__"]).parameters.values()
        except (TypeError, ValueError):  # a callable without a signature
            return None
        names |= {p.name for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD) and p.name != "self"}
        if klass is base or not any(p.kind is p.VAR_KEYWORD for p in params):
            return names
    return None


def _check_keywords(what: str, given: dict[str, Any], allowed: set[str] | None) -> None:
    """ConfigError naming the first key of ``given`` not in ``allowed`` (instead of a bare TypeError);
    ``allowed`` None: no check."""
    unknown = [] if allowed is None else sorted(set(given) - allowed)
    if unknown:
        raise ConfigError(f"{what}: unknown key {unknown[0]!r}; expected one of {sorted(allowed or ())}")


def register_task(
    name: str, task_factory: Any = None, *, time_limit: float = 2.0, tags: tuple[str, ...] = ("benchmarking",)
) -> Any:
    """Add the task ``name`` to :data:`SUITE`, the path the built-in tasks take (``track``, ``carry``,
    ``hold``); usable as a decorator on a :class:`~cooparm_mj.suite.tasks.CoopArmTask` subclass::

        @register_task("lift", time_limit=3.0)
        class Lift(CoopArmTask): ...

    Args:
        name: the task's name (``cooparm_mj.suite.load(name, ...)``); a name taken is a ``ValueError``.
        task_factory: a callable taking ``control_timestep`` (s), ``time_limit`` (s), ``random`` and
            the task's own keyword options, returning a dm_control ``Task`` (a ``CoopArmTask``
            subclass is one); None to return a decorator.
        time_limit: default episode length, s.
        tags: dm_control suite tags of the environment factory.

    Returns:
        ``task_factory`` (so that the decorator leaves the class as it was).
    """
    if task_factory is None:
        return lambda factory: register_task(name, factory, time_limit=time_limit, tags=tags)
    if not (isinstance(name, str) and name):
        raise ValueError(f"task name {name!r}: expected a non-empty string")
    if name in SUITE:
        raise ValueError(f"task {name!r} is registered already; expected a new name")
    if not callable(task_factory):
        raise ValueError(f"task {name!r}: factory {task_factory!r} is not callable")
    if not (isinstance(time_limit, (int, float)) and time_limit > 0):
        raise ValueError(f"task {name!r}: time_limit = {time_limit!r}: expected a positive number of s")

    def factory(
        *,
        preset: str = "paper",
        time_limit: float | None = None,
        control_timestep: float | None = None,
        random: Any = None,
        environment_kwargs: dict[str, Any] | None = None,
        **task_kwargs: Any,
    ) -> control.Environment:
        return _environment(
            task_factory,
            name,
            preset=preset,
            time_limit=time_limit,
            control_timestep=control_timestep,
            task_kwargs={"random": random, **task_kwargs},
            environment_kwargs=environment_kwargs or {},
        )

    # dm_control's suite registry keys factories by __name__
    factory.__name__ = factory.__qualname__ = name
    factory.__doc__ = task_factory.__doc__
    DEFAULT_TIME_LIMIT[name] = float(time_limit)
    SUITE.add(*tags)(factory)
    return task_factory


register_task("track", _tasks.Track)  # follow a reference beam trajectory drawn per episode
register_task("carry", _tasks.Carry)  # move the beam to a random goal pose and stop it there
register_task("hold", _tasks.Hold)  # keep the beam still against random pushes


# ----------------------------------------------------------------------------------- physics
class _SnapshotView(PlantView):
    """A :class:`PlantView` that computes the beam snapshot (grasps, chord frame, deflections, wrist
    wrenches, grasp violation) once per physics state, however many readers ask (the observer, the
    observation, the reward, the termination). The owning :class:`Physics` bumps ``stamp`` whenever
    the state can have changed (step, forward, reset). The snapshot's arrays are shared: callers
    must not modify them."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, params: PlantConfig) -> None:
        super().__init__(model, data, params)
        self.stamp = 0
        self._snap: tuple[int, BeamSnapshot] | None = None

    def beam_snapshot(self) -> BeamSnapshot:
        hit = self._snap
        if hit is None or hit[0] != self.stamp:
            hit = self._snap = (self.stamp, super().beam_snapshot())
        return hit[1]


class Physics(_MjPhysics):
    """dm_control physics of the cooparm plant. Every accessor delegates to ``self.view``, a
    :class:`cooparm_mj.plant.view.PlantView` over ``self.model.ptr`` / ``self.data.ptr``; nothing here
    re-slices ``qpos``. Units SI, the paper's plane (see :mod:`cooparm_mj.plant.view`)."""

    params: PlantConfig

    @classmethod
    def from_params(cls, params: PlantConfig) -> Physics:
        """A new physics of the plant built from ``params``."""
        model = get_model(params)
        physics = cls.__new__(cls)
        physics.params = params
        physics._warnings_cause_exception = True
        physics._reload_from_data(wrapper.MjData(model))
        return physics

    def _reload_from_data(self, data: wrapper.MjData) -> None:
        if not hasattr(self, "params"):
            raise ConfigError("cooparm Physics needs its PlantConfig: build it with Physics.from_params")
        self._view = _SnapshotView(data.model.ptr, data.ptr, self.params)
        self._warning_counts = data.ptr.warning.number  # MuJoCo's per-kind warning counters (a view)
        self._opt = data.model.ptr.opt  # the model's options (a view: a changed timestep shows)
        self._sensed_time = float(data.time)
        super()._reload_from_data(data)

    def copy(self, share_model: bool = False) -> Physics:
        """A copy with its own ``mjData`` (and ``mjModel`` unless ``share_model``)."""
        out = type(self).__new__(type(self))
        out.params = self.params
        out._warnings_cause_exception = True
        out._reload_from_data(self.data._make_copy(share_model=share_model))
        return out

    def __getstate__(self) -> tuple[PlantConfig, wrapper.MjData]:
        return self.params, self.data

    def __setstate__(self, state: tuple[PlantConfig, wrapper.MjData]) -> None:
        self.params = state[0]
        super().__setstate__(state[1])

    # -- state changes: invalidate the view's per-state cache ---------------------------------
    def step(self, nstep: int = 1) -> None:
        """``mj_step`` ``nstep`` times, then dm_control's invalid-state check (a new MuJoCo warning
        raises ``PhysicsError``, or is logged inside ``suppress_physics_errors``), done with a
        list comparison instead of dm_control's context manager (which costs a third of a
        fast-preset physics step)."""
        view = self._view
        counts = self._warning_counts
        before = counts.tolist()
        mujoco.mj_step(view.model, view.data, nstep)
        view.stamp += 1
        self._sensed_time = view.data.time - self._opt.timestep
        if counts.tolist() != before:  # the counts only grow: a change is a new warning
            new = counts > np.array(before)
            names = ", ".join(mujoco.mjtWarning(k).name for k in np.flatnonzero(new))
            message = f"Physics state is invalid. Warning(s) raised: {names}"
            if self._warnings_cause_exception:
                raise control.PhysicsError(message)
            logging.warning(message)

    def forward(self) -> None:
        super().forward()
        self._view.stamp += 1
        self._sensed_time = self._view.data.time

    def reset(self, keyframe_id: int | None = None) -> None:
        super().reset(keyframe_id)
        self._view.stamp += 1
        self._sensed_time = self._view.data.time

    def sensed_time(self) -> float:
        """Time (s) of the state that the sensors and accessors describe: after ``mj_step`` they were
        computed at the start of the last physics step, one ``timestep`` before ``time()``."""
        return self._sensed_time

    # -- named accessors ----------------------------------------------------------------------
    @property
    def view(self) -> PlantView:
        """The plant's accessor layer over this physics' ``mjModel``/``mjData``."""
        return self._view

    def joint_angles(self) -> np.ndarray:
        """Encoder angles phi (6,), rad."""
        return self._view.joint_angles()

    def joint_velocities(self) -> np.ndarray:
        """Encoder rates (6,), rad/s."""
        return self._view.joint_velocities()

    def beam_snapshot(self) -> BeamSnapshot:
        """Grasp poses and twists, chord frame, deflections and their rates (computed once per state;
        do not modify the arrays)."""
        return self._view.beam_snapshot()

    def chord_frame(self) -> ChordFrame:
        """Chord pose (p_ox, p_oy, theta) in (m, m, rad) and its rate (m/s, m/s, rad/s)."""
        return self._view.beam_snapshot().frame

    def beam_pose(self) -> np.ndarray:
        """Chord pose (p_ox, p_oy, theta), (m, m, rad)."""
        return self._view.beam_snapshot().frame.pose.copy()

    def beam_velocity(self) -> np.ndarray:
        """Chord pose rate (m/s, m/s, rad/s)."""
        return self._view.beam_snapshot().frame.velocity.copy()

    def wrist_wrenches(self) -> np.ndarray:
        """Wrench (f_x, f_y, m) each arm applies to the beam at its jaw face, (2, 3), N and N m."""
        return self._view.wrist_wrenches()

    def deflection_rates(self) -> np.ndarray:
        """Rates of the free vertices' deflections normal to the chord, (nfree,), m/s."""
        return self._view.beam_snapshot().dw.copy()

    def torque_limits(self) -> np.ndarray:
        """Torque limit of each of the six motors (arm 1 then arm 2), N m."""
        return np.tile(self.params.arms.torque_limits, 2)

    def set_torques(self, tau: np.ndarray) -> None:
        """Motor torques (6,), N m (MuJoCo clamps them to the limits)."""
        self._view.set_torques(tau)

    def free_vertices(self) -> np.ndarray:
        """Indices of the rod's free (unclamped) vertices, the bodies ``beam/v{i}``."""
        return self._view.layout.free_vertices

    def push_vertex(self, vertex: int, force: np.ndarray) -> None:
        """Apply the in-plane force ``(f_x, f_y)`` (N, world frame) to free vertex ``vertex`` until
        changed (``xfrc_applied`` of body ``beam/v{vertex}``; zero clears it)."""
        body = self.model.ptr.body(f"beam/v{int(vertex)}").id
        self.data.ptr.xfrc_applied[body, :] = 0.0
        self.data.ptr.xfrc_applied[body, [0, 2]] = force

    def clear_pushes(self) -> None:
        """Remove every applied external force."""
        self.data.ptr.xfrc_applied[:] = 0.0
