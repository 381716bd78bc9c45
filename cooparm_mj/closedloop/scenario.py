"""Closed-loop scenarios: the TOML files in ``cooparm_mj/configs/scenarios/`` (each the scenario of its
file name, found by discovery: :func:`scenario_names`) or any scenario file.

A scenario file has top-level keys ``preset`` (a preset name or a plant file) or ``plant`` (a plant
file, relative to the scenario file; giving both is an error), ``duration`` (s), ``control_rate`` (Hz),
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
* ``[estimator]``: ``kind`` (``"kalman"``, ``"none"`` or ``"package.module:factory"``,
  :mod:`controllers.estimation`; default ``"none"``, the raw projection) and the estimator's
  options (for ``"kalman"`` the :class:`~controllers.estimation.ProcessNoise` fields,
  ``docs/estimation.md``);
* ``[model]``: ``ModelScaling`` factors, to make the controller's model wrong on purpose;
* ``[beam]``, ``[arms]``, ``[plant]``: overrides of the preset's (or plant file's) system parameters
  (a ``[plant]`` table; the string ``plant = "my_beam.toml"`` names the plant file itself).

A user's own beam: a plant file ``my_beam.toml`` (checked with ``cooparm verify --plant
my_beam.toml``) and a scenario with ``plant = "my_beam.toml"`` (``cooparm run --scenario
my_scenario.toml``); ``load_scenario(name, plant=...)`` (``--plant FILE``) puts any scenario on it.

Unknown keys are errors naming the key and what was expected.
"""

from __future__ import annotations

import contextlib
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from controllers import trajectory as traj_mod
from controllers.config import check_integer, check_keys, check_number, check_vector, read_toml
from controllers.estimation import DEFAULT_ESTIMATOR, NoiseSpec, ProcessNoise, resolve_estimator
from controllers.laws import Gains, resolve
from controllers.laws.loads import InternalForceSpec
from controllers.laws.surface import check_options
from controllers.model.closed_chain import ModelScaling
from controllers.params import ConfigError
from cooparm_mj import configs
from cooparm_mj.plant.params import PlantConfig, load_config, load_preset, names_a_file, substeps

__all__ = ["load_scenario", "Scenario", "scenario_from_mapping", "scenario_names", "with_overrides"]

# Bounds on what a file or flag can ask for, checked before any work (memory and time grow with them):
MAX_TICKS = 1_000_000  # control ticks per run (every tick is kept in memory: about 1 kB each)
MAX_SETTLE_TIME = 60.0  # s the plant may be held still before t = 0
CONTROL_RATE_RANGE = (1.0, 100_000.0)  # Hz
MAX_DELAY_TICKS = 10_000  # observer delay
MAX_WAYPOINTS = 10_000  # resampled rest-to-rest waypoints (task.waypoints) or a carry's own list
_TOP_KEYS = configs.PLANT_KEYS | configs.SCENARIO_KEYS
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
    estimator: dict[str, Any] = field(default_factory=dict)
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
    def noise(self) -> NoiseSpec:
        """The observer's noise figures (``[observer]`` without ``delay_ticks``)."""
        return NoiseSpec(**{k: v for k, v in self.observer.items() if k != "delay_ticks"})

    @property
    def delay_ticks(self) -> int:
        return int(self.observer.get("delay_ticks", 0))

    @property
    def estimator_kind(self) -> str:
        """``[estimator] kind``, default ``"none"`` (the raw projection,
        :data:`controllers.estimation.DEFAULT_ESTIMATOR`: the Kalman estimator is asked for)."""
        return self.estimator.get("kind", DEFAULT_ESTIMATOR)

    @property
    def estimator_options(self) -> dict[str, Any]:
        """``[estimator]`` without ``kind``: the estimator's own options."""
        return {k: v for k, v in self.estimator.items() if k != "kind"}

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

    def with_estimator(self, kind: str) -> Scenario:
        """A copy with another state estimator.

        Args:
            kind: ``"kalman"``, ``"none"`` (drops the options, which only an estimator takes) or
                ``"package.module:factory"``.

        Returns:
            The scenario with ``[estimator] kind = kind``.

        Raises:
            ConfigError: ``kind`` names no estimator.
        """
        table = {"kind": kind} if kind == "none" else {**self.estimator, "kind": kind}
        return self.replace(estimator=table)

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
            "estimator": {"kind": self.estimator_kind, **self.estimator_options},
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
    try:
        resolve_estimator(s.estimator_kind)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    if s.estimator_kind == "kalman":
        check_keys(s.estimator, ProcessNoise.keys() | {"kind"}, where=where, prefix="estimator.")
        with _as_table(where, "ProcessNoise", "estimator"):
            ProcessNoise(**s.estimator_options)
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


def _plant_of(data: dict[str, Any], *, source: str, folder: Path | None, plant: str | Path | None) -> PlantConfig:
    """The system parameters a scenario starts from: ``plant`` (a plant file or preset name from the
    caller, relative to the working directory) or else the file's ``plant`` file or its ``preset``
    (a name or a plant file); the file's paths relative to ``folder`` (the scenario file's, None: the
    working directory)."""
    if plant is not None:
        return load_preset(plant)
    if isinstance(data.get("plant"), str) and "preset" in data:
        raise ConfigError(
            f"{source}: preset = {data['preset']!r} and plant = {data['plant']!r}: expected one of them, not both"
        )

    def beside(name: str) -> Path:
        return Path(name) if folder is None else folder / name

    if isinstance(data.get("plant"), str):
        if not data["plant"].endswith(".toml"):
            raise ConfigError(f"{source}: plant = {data['plant']!r}: expected the path of a plant file (.toml)")
        return load_config(beside(data["plant"]))
    preset = data.get("preset", "paper")
    if isinstance(preset, str) and names_a_file(preset):
        return load_config(beside(preset))
    return load_preset(preset)


def scenario_from_mapping(
    data: dict[str, Any],
    *,
    name: str,
    source: str | None = None,
    folder: str | Path | None = None,
    plant: str | Path | None = None,
) -> Scenario:
    """A scenario from the contents of a scenario file (module docstring).

    Args:
        data: E.g. ``tomllib.load``'s result or a dict built in code.
        name: The scenario's name.
        source: What error messages call it (default ``scenario 'NAME'``).
        folder: Where its ``plant = "file.toml"`` path starts (default: the working directory).
        plant: A plant file or preset name that replaces the file's ``preset`` / ``plant``.

    Returns:
        The scenario, checked.

    Raises:
        ConfigError: Any unknown key or bad value, naming it, ``preset`` and ``plant`` both given,
            or a plant file's contents (the message names ``--plant``).
    """
    source = source or f"scenario {name!r}"
    check_keys(data, _TOP_KEYS, where=source)
    if "trajectory" not in data and configs.file_kind(data) == "plant":
        raise ConfigError(f"{source} is a plant file, not a scenario (no [trajectory]); pass it as --plant FILE")
    params = _plant_of(data, source=source, folder=None if folder is None else Path(folder), plant=plant)
    # [beam], [arms], [plant] tables lie over it (a ``plant`` string is the plant file itself)
    overrides = {k: data[k] for k in ("beam", "arms", "plant", "gravity") if k in data}
    if isinstance(overrides.get("plant"), str):
        del overrides["plant"]
    if overrides:
        params = params.replace(**overrides)
    params = dataclasses.replace(params, name=name)
    if "trajectory" not in data:
        raise ConfigError(f"{source}: missing table [trajectory]")
    for key in ("gains", "observer", "estimator", "model", "trajectory", "task", "internal_force"):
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
        estimator=dict(data.get("estimator", {})),
        model=dict(data.get("model", {})),
        controller_options={k: data[k] for k in ("f2_source", "f2_blend", "layer") if k in data},
        settle_time=data.get("settle_time", 0.3),
        task=dict(data.get("task", {})),
        internal_force=dict(data.get("internal_force", {})),
    )


def scenario_names() -> list[str]:
    """The named scenarios.

    Returns:
        The file names (without ``.toml``) of every TOML file in ``cooparm_mj/configs/scenarios/``.
    """
    return configs.names("scenarios")


def load_scenario(
    name: str | Path | None = None, *, path: str | Path | None = None, plant: str | Path | None = None
) -> Scenario:
    """A scenario by name (:func:`scenario_names`) or from a scenario file.

    Args:
        name: A scenario name or the path of a scenario file (a ``.toml`` name, a path with a
            separator, or an existing file); default ``paper``.
        path: The path of a scenario file (the older spelling of a file ``name``).
        plant: A plant file (or preset name) that replaces the scenario's ``preset`` / ``plant``.

    Returns:
        The scenario, checked.

    Raises:
        ConfigError: An unknown name (listing the known ones), a bad file, or a plant file given
            where the scenario goes (the message names ``--plant``).
    """
    if path is None and name is not None and names_a_file(name):
        name, path = None, name
    if path is not None:
        path = Path(path)
        data = read_toml(path, what="scenario file")
        stem, source, folder = path.stem, str(path), path.parent
    else:
        stem = "paper" if name is None else name  # '' is unknown, not the paper
        if stem not in scenario_names():
            raise ConfigError(
                f"scenario {stem!r} is unknown; expected one of {scenario_names()} or a scenario file (.toml)"
            )
        data = configs.read("scenarios", stem)
        source, folder = f"scenario {stem!r}", None
    return scenario_from_mapping(data, name=stem, source=source, folder=folder, plant=plant)


def with_overrides(scenario: Scenario, **changes: Any) -> Scenario:
    """A copy with top-level fields replaced (``duration``, ``controller``, ``model``, ...)."""
    return scenario.replace(**changes)
