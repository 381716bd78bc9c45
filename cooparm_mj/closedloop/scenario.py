"""Closed-loop scenarios: named TOML files in ``cooparm_mj/configs/scenarios/`` (or any file), in the same
form as the parameter presets.

A scenario file has top-level keys ``preset``, ``duration`` (s), ``control_rate`` (Hz),
``controller``, ``initial_error`` (beam pose (m, m, rad) by which the plant starts away from the
reference), ``settle_time`` (s the plant is held still before t = 0 so that the beam starts at its
static sag, default 0.3), and tables:

* ``[trajectory]``: ``kind = "carry"`` (``waypoints``, ``durations``, ``dwell``), ``"quintic"``
  (``start``, ``goal``, ``duration``, ``t0``) or ``"sinusoid"`` (``centre``, ``amplitude``,
  ``frequency``, ``phase``, ``ramp``); beam poses are absolute (m, m, rad);
* ``[gains]``: the controller's gains (``controllers.laws.gains.Gains``: ``lam``, ``gamma``, ``layer_width``,
  ``kp``, ``kd``, ...); ``gamma = "design"`` designs the switching gain for the scenario's trajectory over the
  uncertainty box of ``controllers.laws.design.ScalingBox`` (+-30 % on link masses, inertias, EI, rho A
  and a payload up to 0.5 kg) the way the controller asks (``gain_design``: the paper's condition for
  its ``layer``, the torque-space law's own, or none), and ``layer_bandwidth`` (1/s) sets
  the boundary layer so that the loop inside it has its fastest pole at ``layer_bandwidth``:
  ``phi = gamma / layer_bandwidth`` for the paper's law, ``phi_i = K_i / ((layer_bandwidth - kd) nu
  m_i)`` for the torque-space law (``controllers.laws.design.TorqueDesign.layer_width``; it must
  exceed ``kd``); ``torque_layer_bandwidth`` (1/s, default ``layer_bandwidth``) sets the torque-space
  law's alone;
* ``f2_source``, ``f2_blend``: how the built-in laws handle the wrist wrench (default
  ``"regulated"``: the contract's load distribution, :mod:`controllers.laws.loads`; ``"measured"``
  with ``f2_blend`` is the paper's law), ``layer``: ``"joint"`` or ``"vector"`` boundary layer
  (:meth:`controllers.laws.surface.LawBase.boundary_layer`);
* ``[internal_force]``: the squeeze every controller's wrench helper regulates
  (:class:`controllers.laws.loads.InternalForceSpec`: ``setpoint`` (N, N, N m), ``ki`` (1/s),
  ``integral_limit``, ``feedback``); default zero internal force, integral feedback;
* ``[task]``: the task made from the trajectory (:class:`controllers.trajectory.TaskTransform`):
  ``amplitude`` (factor on the excursion about the start pose), ``speed`` (factor on the speed),
  ``start_offset`` (m, m, rad: the start pose moved within the workspace box, the excursion
  mirrored toward the box centre), ``waypoints`` (an integer >= 2: the carry's, or the quintic
  move's, path resampled at that many rest-to-rest waypoints in the same time,
  :func:`controllers.trajectory.resample_waypoints`);
* ``[observer]``: ``delay_ticks`` and per-channel noise standard deviations;
* ``[model]``: ``ModelScaling`` factors, to make the controller's model wrong on purpose;
* ``[beam]``, ``[arms]``, ``[plant]``: overrides of the preset's system parameters.

Unknown keys are errors naming the key and what was expected.
"""

from __future__ import annotations

import contextlib
import dataclasses
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from controllers import trajectory as traj_mod
from controllers.config import check_integer, check_keys, check_number, check_vector, read_toml
from controllers.laws import Gains, resolve
from controllers.laws.loads import InternalForceSpec
from controllers.laws.surface import check_options
from controllers.model.closed_chain import ModelScaling
from controllers.params import ConfigError
from cooparm_mj.plant.observer import NoiseSpec
from cooparm_mj.plant.params import PlantConfig, load_preset, substeps

__all__ = ["load_scenario", "Scenario", "scenario_from_mapping", "SCENARIOS", "with_overrides"]

SCENARIOS = ("paper", "point-to-point", "sinusoid", "soft-carry")
# Bounds on what a file or flag can ask for, checked before any work (memory and time grow with them):
MAX_TICKS = 1_000_000  # control ticks per run (every tick is kept in memory: about 1 kB each)
MAX_SETTLE_TIME = 60.0  # s the plant may be held still before t = 0
CONTROL_RATE_RANGE = (1.0, 100_000.0)  # Hz
MAX_DELAY_TICKS = 10_000  # observer delay
MAX_WAYPOINTS = 10_000  # resampled rest-to-rest waypoints (task.waypoints) or a carry's own list
_TOP_KEYS = {
    "preset",
    "duration",
    "control_rate",
    "controller",
    "initial_error",
    "trajectory",
    "gains",
    "observer",
    "model",
    "beam",
    "arms",
    "plant",
    "gravity",
    "f2_source",
    "f2_blend",
    "layer",
    "settle_time",
    "task",
    "internal_force",
}
_TASK_KEYS = {"amplitude", "speed", "start_offset", "waypoints"}
_TRAJ_KEYS = {
    "carry": {"kind", "waypoints", "durations", "dwell"},
    "quintic": {"kind", "start", "goal", "duration", "t0"},
    "sinusoid": {"kind", "centre", "amplitude", "frequency", "phase", "ramp"},
}


@dataclass(frozen=True)
class Scenario:
    """A resolved scenario: system parameters, reference trajectory and loop settings."""

    name: str
    params: PlantConfig
    trajectory_spec: dict[str, Any]
    duration: float
    control_rate: float = 1000.0
    controller: str = "smc-sat"
    initial_error: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gains: dict[str, Any] = field(default_factory=dict)
    observer: dict[str, Any] = field(default_factory=dict)
    model: dict[str, Any] = field(default_factory=dict)
    controller_options: dict[str, Any] = field(default_factory=dict)
    settle_time: float = 0.3
    task: dict[str, Any] = field(default_factory=dict)
    internal_force: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_number("scenario.duration", self.duration, "s", positive=True)
        rate = check_number("scenario.control_rate", self.control_rate, "Hz", low=CONTROL_RATE_RANGE[0],
                            high=CONTROL_RATE_RANGE[1])  # fmt: skip
        substeps(1.0 / rate, self.params.plant.timestep, what=f"control timestep (control_rate {rate:g} Hz)")
        if self.duration < 1.0 / rate or self.duration * rate > MAX_TICKS:
            raise ConfigError(
                f"scenario.duration = {self.duration!r}: expected at least one control step ({1.0 / rate:g} s) and "
                f"at most {MAX_TICKS} of them ({MAX_TICKS / rate:g} s at {rate:g} Hz)"
            )
        check_number("scenario.settle_time", self.settle_time, "s", low=0.0, high=MAX_SETTLE_TIME)
        object.__setattr__(
            self, "initial_error", check_vector("scenario.initial_error", self.initial_error, 3, "(m, m, rad)")
        )
        _check_tables(self)
        self.trajectory()  # validates the trajectory table
        resolve(self.controller)  # a name, entry point or importable reference

    @property
    def internal_force_spec(self) -> InternalForceSpec:
        """The ``[internal_force]`` table as the controller's :class:`~controllers.laws.loads.InternalForceSpec`."""
        return InternalForceSpec.from_table(self.internal_force)

    @property
    def control_dt(self) -> float:
        return 1.0 / self.control_rate

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return substeps(self.control_dt, self.params.plant.timestep)

    def trajectory(self):
        """The reference beam-pose trajectory q_r,d(t) (callable returning a ``Sample``)."""
        spec = dict(self.trajectory_spec)
        kind = spec.get("kind")
        if kind not in _TRAJ_KEYS:
            raise ConfigError(f"trajectory.kind = {kind!r}: expected one of {sorted(_TRAJ_KEYS)}")
        unknown = set(spec) - _TRAJ_KEYS[kind]
        if unknown:
            raise ConfigError(
                f"unknown key trajectory.{sorted(unknown)[0]} for kind {kind!r}; expected {sorted(_TRAJ_KEYS[kind])}"
            )
        spec.pop("kind")
        _check_trajectory(kind, spec)
        try:
            base = self._base_trajectory(kind, spec)
        except KeyError as exc:
            raise ConfigError(f"trajectory ({kind}) is missing the key {exc.args[0]!r}") from None
        except (ValueError, TypeError) as exc:
            raise ConfigError(f"trajectory ({kind}): {exc}") from None
        task = self.task
        if not any(k in task for k in ("amplitude", "speed", "start_offset")):
            return base
        try:
            return traj_mod.TaskTransform(
                base,
                amplitude=task.get("amplitude", 1.0),
                speed=task.get("speed", 1.0),
                start_offset=task.get("start_offset", (0.0, 0.0, 0.0)),
            )
        except (ValueError, TypeError) as exc:
            raise ConfigError(f"scenario {self.name!r}: {exc}") from None

    def _base_trajectory(self, kind: str, spec: dict[str, Any]):
        """The trajectory table's own trajectory, with ``task.waypoints`` applied."""
        n = self.task.get("waypoints")
        if kind == "sinusoid":
            if n is not None:
                raise ConfigError(
                    f"task.waypoints = {n!r}: applies to 'carry' and 'quintic' trajectories, not 'sinusoid'"
                )
            return traj_mod.Sinusoid(
                spec["centre"],
                spec["amplitude"],
                spec["frequency"],
                phase=spec.get("phase", 0.0),
                ramp=spec.get("ramp", 0.0),
            )
        if kind == "quintic":
            if n is None:
                return traj_mod.Quintic(spec["start"], spec["goal"], spec["duration"], t0=spec.get("t0", 0.0))
            pts, durs = traj_mod.resample_waypoints([spec["start"], spec["goal"]], [spec["duration"]], n)
            return traj_mod.carry(pts, durs, t0=spec.get("t0", 0.0))
        pts, durs = spec["waypoints"], spec["durations"]
        if n is not None:
            pts, durs = traj_mod.resample_waypoints(pts, durs, n)
        return traj_mod.carry(pts, durs, dwell=spec.get("dwell", 0.0))

    def replace(self, **changes: Any) -> Scenario:
        """A copy with fields replaced (``duration``, ``controller``, ``gains``, ``params``, ...)."""
        return dataclasses.replace(self, **changes)

    def plant_params(self) -> PlantConfig:
        """System parameters with the plant's initial beam pose = reference start - initial error."""
        q0 = self.trajectory()(0.0).q - np.asarray(self.initial_error, dtype=float)
        return self.params.replace(arms={"initial_beam_pose": tuple(float(v) for v in q0)})

    def check_reachable(self, dt: float = 0.01) -> None:
        """Raise ConfigError if the reference leaves the workspace or nears a singularity over the
        run, or if the plant's start pose (reference start - ``initial_error``) does."""
        grid = np.arange(0.0, self.duration + 0.5 * dt, dt)
        res = traj_mod.check_reachable(self.trajectory(), self.params, grid)
        if not res.ok:
            raise ConfigError(f"scenario {self.name!r}: trajectory out of reach: {res.message}")
        q0 = self.trajectory()(0.0).q - np.asarray(self.initial_error, dtype=float)
        start = traj_mod.Sample(q0, np.zeros(3), np.zeros(3))
        res = traj_mod.check_reachable(lambda t: start, self.params, [0.0])
        if not res.ok:
            raise ConfigError(
                f"scenario {self.name!r}: initial_error = {list(self.initial_error)} puts the start pose "
                f"{[round(float(v), 6) for v in q0]} out of reach: {res.message}; expected a reachable start"
            )

    def to_dict(self) -> dict[str, Any]:
        """The resolved configuration (TOML-serialisable), saved beside each run's results."""
        return {
            "name": self.name,
            "duration": self.duration,
            "control_rate": self.control_rate,
            "controller": self.controller,
            "initial_error": list(self.initial_error),
            "settle_time": self.settle_time,
            "trajectory": self.trajectory_spec,
            "gains": self.gains,
            "observer": self.observer,
            "model": self.model,
            "task": self.task,
            **self.controller_options,
            "system": self.params.to_dict(),
        }


# each key of a trajectory table: (what it is, required); a pose is (m, m, rad)
_TRAJ_FIELDS = {
    "carry": {"waypoints": ("poses", True), "durations": ("times", True), "dwell": ("time", False)},
    "quintic": {"start": ("pose", True), "goal": ("pose", True), "duration": ("time", True), "t0": ("time", False)},
    "sinusoid": {
        "centre": ("pose", True),
        "amplitude": ("pose", True),
        "frequency": ("per-axis", True),
        "phase": ("per-axis", False),
        "ramp": ("time", False),
    },
}


def _check_trajectory(kind: str, spec: dict[str, Any]) -> None:
    """Each value of a trajectory table by what it is (booleans and strings are not numbers): a pose
    is 3 finite numbers (m, m, rad), a time a finite number of s (``duration`` and each of
    ``durations`` positive, ``t0``, ``dwell``, ``ramp`` non-negative), ``frequency`` / ``phase``
    a number or 3 (Hz / rad)."""
    for key, (what, required) in _TRAJ_FIELDS[kind].items():
        name = f"trajectory.{key}"
        if key not in spec:
            if required:
                raise ConfigError(f"trajectory ({kind}) is missing the key {key!r}")
            continue
        value = spec[key]
        if what == "pose":
            check_vector(name, value, 3, "(m, m, rad)")
        elif what == "poses":
            if not isinstance(value, list) or not 2 <= len(value) <= MAX_WAYPOINTS:
                shown = f"a list of {len(value)}" if isinstance(value, list) and len(value) > 8 else repr(value)[:80]
                raise ConfigError(f"{name} = {shown}: expected a list of 2 to {MAX_WAYPOINTS} poses (m, m, rad)")
            for k, pose in enumerate(value):
                check_vector(f"{name}[{k}]", pose, 3, "(m, m, rad)")
        elif what == "times":
            if not isinstance(value, list) or not 1 <= len(value) <= MAX_WAYPOINTS:
                shown = f"a list of {len(value)}" if isinstance(value, list) and len(value) > 8 else repr(value)[:80]
                raise ConfigError(f"{name} = {shown}: expected a list of 1 to {MAX_WAYPOINTS} positive times in s")
            for k, v in enumerate(value):
                check_number(f"{name}[{k}]", v, "s", positive=True)
        elif what == "time":
            check_number(name, value, "s", positive=key == "duration", nonnegative=key != "duration")
        else:  # per-axis
            unit = "Hz" if key == "frequency" else "rad"
            if isinstance(value, list):
                check_vector(name, value, 3, unit)
            else:
                check_number(name, value, unit)


@contextlib.contextmanager
def _as_table(where: str, cls: str, table: str):
    """A ConfigError of ``cls`` (``"Gains.lam = ..."``) re-raised as the file's field
    (``"scenario 'x': gains.lam = ..."``)."""
    try:
        yield
    except ConfigError as exc:
        raise ConfigError(f"{where}: {str(exc).replace(f'{cls}.', f'{table}.', 1)}") from None


def _check_tables(s: Scenario) -> None:
    """The typed tables of a scenario, checked when it is made (before any plant is built):
    ``[gains]`` as :class:`~controllers.laws.Gains` (``gamma`` may be ``"design"``, plus
    ``layer_bandwidth``), ``[observer]`` as :class:`~cooparm_mj.plant.observer.NoiseSpec` plus
    ``delay_ticks``, ``[model]`` as :class:`~controllers.model.closed_chain.ModelScaling`, and the
    built-in laws' options."""
    where = f"scenario {s.name!r}"
    gain_keys = {f.name for f in dataclasses.fields(Gains)}
    bandwidths = ("layer_bandwidth", "torque_layer_bandwidth")
    check_keys(s.gains, gain_keys | set(bandwidths), where=where, prefix="gains.")
    trial = {k: v for k, v in s.gains.items() if k not in bandwidths}
    if isinstance(trial.get("gamma"), str):
        if trial["gamma"] != "design":
            raise ConfigError(f'{where}: gains.gamma = {trial["gamma"]!r}: expected numbers or "design"')
        trial["gamma"] = 0.0  # designed when the run starts
    with _as_table(where, "Gains", "gains"):
        Gains(**trial)
    for key in bandwidths:
        if key in s.gains:
            check_number(f"gains.{key}", s.gains[key], "1/s", positive=True)
    noise_keys = {f.name for f in dataclasses.fields(NoiseSpec)}
    check_keys(s.observer, noise_keys | {"delay_ticks"}, where=where, prefix="observer.")
    with _as_table(where, "NoiseSpec", "observer"):
        NoiseSpec(**{k: v for k, v in s.observer.items() if k != "delay_ticks"})
    if "delay_ticks" in s.observer:
        check_integer("observer.delay_ticks", s.observer["delay_ticks"], minimum=0)
        if s.observer["delay_ticks"] > MAX_DELAY_TICKS:
            raise ConfigError(
                f"observer.delay_ticks = {s.observer['delay_ticks']!r}: expected at most {MAX_DELAY_TICKS}"
            )
    check_keys(s.task, _TASK_KEYS, where=where, prefix="task.")
    for key in ("amplitude", "speed"):
        if key in s.task:
            check_number(f"task.{key}", s.task[key], "(factor)", positive=True)
    if "start_offset" in s.task:
        check_vector("task.start_offset", s.task["start_offset"], 3, "(m, m, rad)")
    if "waypoints" in s.task:
        check_integer("task.waypoints", s.task["waypoints"], minimum=2)
        if s.task["waypoints"] > MAX_WAYPOINTS:
            raise ConfigError(f"task.waypoints = {s.task['waypoints']!r}: expected at most {MAX_WAYPOINTS}")
    check_keys(s.model, {f.name for f in dataclasses.fields(ModelScaling)}, where=where, prefix="model.")
    with _as_table(where, "ModelScaling", "model"):
        ModelScaling(**s.model)
    check_options(s.controller_options, where=where)
    InternalForceSpec.from_table(s.internal_force, where=where)


def scenario_from_mapping(data: dict[str, Any], *, name: str, source: str | None = None) -> Scenario:
    """A scenario from the contents of a scenario file (module docstring).

    Args:
        data: E.g. ``tomllib.load``'s result or a dict built in code.
        name: The scenario's name.
        source: What error messages call it (default ``scenario 'NAME'``).

    Returns:
        The scenario, checked.

    Raises:
        ConfigError: Any unknown key or bad value, naming it.
    """
    source = source or f"scenario {name!r}"
    check_keys(data, _TOP_KEYS, where=source)
    params = load_preset(data.get("preset", "paper"))
    overrides = {k: data[k] for k in ("beam", "arms", "plant", "gravity") if k in data}
    if overrides:
        params = params.replace(**overrides)
    params = dataclasses.replace(params, name=name)
    if "trajectory" not in data:
        raise ConfigError(f"{source}: missing table [trajectory]")
    for key in ("gains", "observer", "model", "trajectory", "task", "internal_force"):
        if key in data and not isinstance(data[key], dict):
            raise ConfigError(f"{source}: {key} = {data[key]!r}: expected a table")
    return Scenario(
        name=name,
        params=params,
        trajectory_spec=dict(data["trajectory"]),
        duration=data.get("duration", 5.0),
        control_rate=data.get("control_rate", 1000.0),
        controller=data.get("controller", "smc-sat"),
        initial_error=data.get("initial_error", (0.0, 0.0, 0.0)),  # checked as 3 numbers, text refused
        gains=dict(data.get("gains", {})),
        observer=dict(data.get("observer", {})),
        model=dict(data.get("model", {})),
        controller_options={k: data[k] for k in ("f2_source", "f2_blend", "layer") if k in data},
        settle_time=data.get("settle_time", 0.3),
        task=dict(data.get("task", {})),
        internal_force=dict(data.get("internal_force", {})),
    )


def load_scenario(name: str | None = None, *, path: str | Path | None = None) -> Scenario:
    """A named scenario or one from a TOML file (module docstring).

    Args:
        name: One of :data:`SCENARIOS`; default ``"paper"``.
        path: A scenario file, read instead of a named scenario.

    Returns:
        The scenario, checked.

    Raises:
        ConfigError: An unknown name, a file that is missing or not TOML, or any bad key or value.
    """
    if path is not None:
        path = Path(path)
        data = read_toml(path, what="scenario file")
        return scenario_from_mapping(data, name=path.stem, source=str(path))
    name = "paper" if name is None else name
    if name not in SCENARIOS:
        raise ConfigError(f"scenario {name!r} is unknown; expected one of {list(SCENARIOS)}")
    text = resources.files("cooparm_mj.closedloop.scenarios").joinpath(f"{name}.toml").read_text()
    return scenario_from_mapping(tomllib.loads(text), name=name, source=f"scenario {name!r}")


def with_overrides(scenario: Scenario, **changes: Any) -> Scenario:
    """A copy with top-level fields replaced (``duration``, ``controller``, ``model``, ...)."""
    return scenario.replace(**changes)
