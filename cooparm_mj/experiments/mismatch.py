"""Model mismatch: named cases and sampled sweeps of everything the controller's model gets wrong.

A *case* is a point in a flat space of scalar parameters (``PARAMETERS``, SI units), three kinds:

* model side: the :class:`controllers.model.closed_chain.ModelScaling` fields. A factor multiplies the
  nominal value *in the controller's model*; the plant keeps the nominal value. ``link_mass = 1.3``
  is a model that believes every link 30 % heavier than it is. ``link_mass`` also scales
  ``link_inertia`` unless that is given too (a heavier uniform link of the same length is a
  proportionally larger inertia). ``payload_mass`` (kg) is a point mass the *model* believes sits at
  the beam centre.
* plant side, unknown to the model: ``joint_viscous_friction`` (N m s/rad, added to every arm
  joint's ``damping``), ``joint_coulomb_friction`` (N m, every arm joint's ``frictionloss``),
  ``payload`` (kg at the beam centre: added to the mass of the free vertex body at v = 0, or split
  evenly between the two nearest it when the segment count is odd, so the payload moves with the
  rod's centre and bends it like a point load; a separate welded body would need a new equality
  constraint and a connect to a slide-joint vertex, which the vertex mass avoids), a push
  ``push_force_x``, ``push_force_y`` (N, the paper's plane: +y is up) applied from ``push_start``
  (s) for ``push_duration`` (s) as ``xfrc_applied`` on the same centre vertex body(ies), and
  ``torque_limit_scale`` (factor on ``arms.torque_limits``; both the actuators' ``ctrlrange`` and
  the controller's own clamp follow, as a weaker motor would).
* task (what the closed loop is asked to do, :class:`controllers.trajectory.TaskTransform`):
  ``task_amplitude`` (factor on the scenario trajectory's excursion about its start pose),
  ``task_speed`` (factor on its speed), ``task_start_x``, ``task_start_y`` (m), ``task_start_theta``
  (rad): the start pose moved within the workspace box (the excursion mirrored toward the box
  centre), and ``task_waypoints`` (the carry's or quintic move's path resampled at that many
  rest-to-rest waypoints in the same time). The controller's gains are designed for the task
  (``run_case(design=True)``, sweeps with ``gains = "designed"``).
* sensors: ``noise_<channel>`` (the :class:`cooparm_mj.plant.observer.NoiseSpec` channels, standard
  deviations in their units) and ``delay_ticks`` (control ticks).

The push is switched at control-tick resolution (``on_step`` runs once per tick, before the plant's
substeps), so a push lasts ``ceil(duration / control_dt)`` ticks.

Files: a cases file has one table per case, ``[case."mass+30"]`` with parameter keys and optionally
``expect = "meet"`` (default: the law must meet its bound) or ``"exceed"`` (outside the designed
box: the run is expected to miss the bound, and must say so) and ``description``. A sweep space is a
table of ``name = [low, high]`` uniform ranges (integers for ``delay_ticks`` / ``n_knot_intervals``
/ ``degree``), laid over a base case; sample ``i`` of a sweep with seed ``s`` draws from
``numpy.random.SeedSequence(s).spawn(n)[i]`` (which is ``SeedSequence(s, spawn_key=(i,))``, so it
does not depend on ``n``).

Bad input (an unknown name, a negative factor, ``low > high``, a non-number) raises
:class:`controllers.params.ConfigError` with one line naming the field, the value and the expectation.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from controllers.config import read_toml
from controllers.model.closed_chain import ModelScaling
from controllers.params import ConfigError
from cooparm_mj.closedloop.scenario import Scenario, with_overrides

__all__ = [
    "PARAMETERS",
    "MismatchCase",
    "PlantHook",
    "SweepSpace",
    "TASK",
    "apply",
    "apply_task",
    "load_cases",
    "load_sweep_space",
    "plant_hook",
]

# name -> (kind, lower limit, strict lower limit, unit / expectation)
_SCALE = ("link_mass", "link_inertia", "link_length", "beam_EI", "beam_rhoA", "beam_length", "gravity")
_NOISE = ("joint_angle", "joint_rate", "force", "torque", "vertex_position", "vertex_velocity")
PARAMETERS: dict[str, str] = {
    **{k: "positive scale factor of the model's value" for k in _SCALE},
    "n_knot_intervals": "integer number of B-spline knot spans of the model (>= 5 - degree)",
    "degree": "integer B-spline degree of the model (>= 2)",
    "payload_mass": "non-negative payload the model assumes at the beam centre, kg",
    "joint_viscous_friction": "non-negative viscous friction added to each arm joint, N m s/rad",
    "joint_coulomb_friction": "non-negative Coulomb friction (frictionloss) of each arm joint, N m",
    "payload": "non-negative unmodelled payload at the beam centre, kg",
    "push_force_x": "push force along the plane's x, N",
    "push_force_y": "push force along the plane's y (up), N",
    "push_start": "non-negative start time of the push, s",
    "push_duration": "non-negative duration of the push, s",
    "torque_limit_scale": "positive factor on arms.torque_limits",
    "delay_ticks": "non-negative integer sensor delay, control ticks",
    "task_amplitude": "positive factor on the trajectory's excursion about its start pose",
    "task_speed": "positive factor on the trajectory's speed",
    "task_start_x": "offset of the task's start pose along x, m",
    "task_start_y": "offset of the task's start pose along y, m",
    "task_start_theta": "offset of the task's start angle, rad",
    "task_waypoints": "integer number of waypoints (>= 2) the trajectory's path is resampled at",
    **{f"noise_{c}": f"non-negative standard deviation of the {c} sensor noise" for c in _NOISE},
}
_INTEGER = {"n_knot_intervals", "degree", "delay_ticks", "task_waypoints"}
_POSITIVE = {*_SCALE, "torque_limit_scale", "task_amplitude", "task_speed", "task_waypoints"}
_SIGNED = {"push_force_x", "push_force_y", "task_start_x", "task_start_y", "task_start_theta"}
TASK = ("task_amplitude", "task_speed", "task_start_x", "task_start_y", "task_start_theta", "task_waypoints")
_MODEL = {f.name for f in dataclasses.fields(ModelScaling)}
_DEFAULTS = {
    **{f.name: f.default for f in dataclasses.fields(ModelScaling)},
    "joint_viscous_friction": 0.0,
    "joint_coulomb_friction": 0.0,
    "payload": 0.0,
    "push_force_x": 0.0,
    "push_force_y": 0.0,
    "push_start": 0.0,
    "push_duration": 0.0,
    "torque_limit_scale": 1.0,
    "delay_ticks": 0,
    **{f"noise_{c}": 0.0 for c in _NOISE},
    "task_amplitude": 1.0,
    "task_speed": 1.0,
    "task_start_x": 0.0,
    "task_start_y": 0.0,
    "task_start_theta": 0.0,
    "task_waypoints": 0,
}
_CASE_META = {"expect", "description"}
_EXPECT = ("meet", "exceed")


def check_value(name: str, value: Any, *, where: str) -> float | int:
    """``value`` of parameter ``name`` if valid, else ``ConfigError`` naming ``where.name``."""
    if name not in PARAMETERS:
        raise ConfigError(f"unknown mismatch parameter {where}.{name}; expected one of {sorted(PARAMETERS)}")
    what = PARAMETERS[name]
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if ok and name in _INTEGER:
        ok = float(value).is_integer()
    if ok and name not in _SIGNED:
        ok = value > 0 if name in _POSITIVE else value >= 0
    if not ok:
        raise ConfigError(f"{where}.{name} = {value!r}: expected a {what}")
    return int(value) if name in _INTEGER else float(value)


@dataclass(frozen=True)
class MismatchCase:
    """One mismatch point: ``values`` maps parameter names (``PARAMETERS``) to numbers; missing
    names take their nominal value. ``expect``: ``"meet"`` or ``"exceed"`` the tracking bound."""

    name: str
    values: Mapping[str, float | int] = field(default_factory=dict)
    expect: str = "meet"
    description: str = ""

    def __post_init__(self) -> None:
        where = f"case {self.name!r}"
        object.__setattr__(self, "values", {k: check_value(k, v, where=where) for k, v in self.values.items()})
        if self.expect not in _EXPECT:
            raise ConfigError(f"{where}.expect = {self.expect!r}: expected one of {list(_EXPECT)}")
        try:
            ModelScaling(**self.model_scaling())  # cross-field checks (basis size)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None

    def get(self, name: str) -> float | int:
        return self.values.get(name, _DEFAULTS[name])

    def model_scaling(self) -> dict[str, float | int]:
        """The ``[model]`` table (``ModelScaling`` fields) of this case."""
        out = {k: v for k, v in self.values.items() if k in _MODEL}
        if "link_mass" in out and "link_inertia" not in out:
            out["link_inertia"] = out["link_mass"]
        return out

    def observer(self) -> dict[str, float | int]:
        """The ``[observer]`` entries (``NoiseSpec`` fields and ``delay_ticks``) of this case."""
        out: dict[str, float | int] = {
            k.removeprefix("noise_"): v for k, v in self.values.items() if k.startswith("noise_")
        }
        if "delay_ticks" in self.values:
            out["delay_ticks"] = self.values["delay_ticks"]
        return out

    def task(self) -> dict[str, Any]:
        """The scenario's ``[task]`` table of this case (only the task parameters it sets)."""
        v = self.values
        out: dict[str, Any] = {}
        if "task_amplitude" in v:
            out["amplitude"] = v["task_amplitude"]
        if "task_speed" in v:
            out["speed"] = v["task_speed"]
        if any(k in v for k in ("task_start_x", "task_start_y", "task_start_theta")):
            out["start_offset"] = [self.get("task_start_x"), self.get("task_start_y"), self.get("task_start_theta")]
        if "task_waypoints" in v:
            out["waypoints"] = v["task_waypoints"]
        return out

    def with_values(self, name: str, **values: float | int) -> MismatchCase:
        return MismatchCase(name, {**self.values, **values}, expect=self.expect, description=self.description)


def case_from_mapping(name: str, data: Mapping[str, Any]) -> MismatchCase:
    if not isinstance(data, Mapping):
        raise ConfigError(f"case {name!r} = {data!r}: expected a table of mismatch parameters")
    values = {k: v for k, v in data.items() if k not in _CASE_META}
    return MismatchCase(name, values, expect=data.get("expect", "meet"), description=str(data.get("description", "")))


def _read_toml(path: str | Path | None, default: str) -> tuple[dict[str, Any], str]:
    if path is None:
        return tomllib.loads(resources.files("cooparm_mj.experiments").joinpath(default).read_text()), default
    return read_toml(path, what="mismatch file"), str(path)


def load_cases(path: str | Path | None = None) -> dict[str, MismatchCase]:
    """Named cases of a mismatch-cases file.

    Args:
        path: The file; default the project's ``mismatch_cases.toml``.

    Returns:
        The cases by name, in the file's order.

    Raises:
        ConfigError: A file that is missing or not TOML, or a bad key or value, naming it.
    """
    data, source = _read_toml(path, "mismatch_cases.toml")
    unknown = set(data) - {"case"}
    if unknown:
        raise ConfigError(f"{source}: unknown key {sorted(unknown)[0]!r}; expected tables [case.<name>]")
    return {name: case_from_mapping(name, body) for name, body in data.get("case", {}).items()}


@dataclass(frozen=True)
class SweepSpace:
    """Uniform ranges ``name -> (low, high)`` laid over the ``base`` case."""

    ranges: Mapping[str, tuple[float, float]]
    base: MismatchCase = field(default_factory=lambda: MismatchCase("base"))

    def __post_init__(self) -> None:
        checked = {}
        for name, rng in self.ranges.items():
            if not (isinstance(rng, (list, tuple)) and len(rng) == 2):
                raise ConfigError(f"ranges.{name} = {rng!r}: expected [low, high]")
            lo, hi = (check_value(name, v, where="ranges") for v in rng)
            if lo > hi:
                raise ConfigError(f"ranges.{name} = {list(rng)!r}: expected low <= high")
            checked[name] = (lo, hi)
        object.__setattr__(self, "ranges", checked)
        self.sample(0, 0)  # cross-field checks at the lower corner

    def sample(self, index: int, seed: int) -> tuple[MismatchCase, int]:
        """Sample ``index`` of a sweep with ``seed``: the case and the run's own seed (noise)."""
        ss = np.random.SeedSequence(seed, spawn_key=(index,))
        run_seed = int(ss.generate_state(1)[0])
        rng = np.random.default_rng(ss)
        values = {}
        for name, (lo, hi) in self.ranges.items():
            values[name] = int(rng.integers(lo, hi + 1)) if name in _INTEGER else float(rng.uniform(lo, hi))
        return self.base.with_values(f"sample{index}", **values), run_seed


def load_sweep_space(data: Mapping[str, Any], *, source: str = "sweep") -> SweepSpace:
    """A space from the ``[ranges]`` and optional ``[base]`` tables of a sweep file."""
    base = case_from_mapping("base", data.get("base", {}))
    ranges = data.get("ranges", {})
    if not isinstance(ranges, Mapping):
        raise ConfigError(f"{source}: ranges = {ranges!r}: expected a table of [low, high]")
    return SweepSpace(dict(ranges), base)


# ------------------------------------------------------------------ applying a case
def apply_task(scenario: Scenario, case: MismatchCase) -> Scenario:
    """``scenario`` with the task parameters of ``case`` (its ``[task]`` table; nothing else)."""
    task = case.task()
    if not task:
        return scenario
    return with_overrides(scenario, task={**scenario.task, **task})


def apply(scenario: Scenario, case: MismatchCase) -> Scenario:
    """``scenario`` with the task of ``case`` (:func:`apply_task`), its model-side and sensor parts
    (``[model]``, ``[observer]``), and the plant-side parameters the model does not know: joint
    viscous and Coulomb friction, the payload at the beam centre, the torque limits. The push comes
    from :func:`plant_hook`."""
    scenario = apply_task(scenario, case)
    params = scenario.params
    scale = case.get("torque_limit_scale")
    params = params.replace(
        arms={"torque_limits": [scale * v for v in params.arms.torque_limits]},
        plant={
            "joint_damping": params.plant.joint_damping + case.get("joint_viscous_friction"),
            "joint_frictionloss": params.plant.joint_frictionloss + case.get("joint_coulomb_friction"),
            "payload_mass": params.plant.payload_mass + case.get("payload"),
        },
    )
    return with_overrides(
        scenario,
        params=params,
        model={**scenario.model, **case.model_scaling()},
        observer={**scenario.observer, **case.observer()},
    )


class PlantHook(NamedTuple):
    """Plant-side effects of a case that act while it runs: ``on_step(plant, t)``, called at every
    control tick before ``plant.step``; ``active`` is False when it does nothing. (The other
    plant-side effects are parameters of the plant: :func:`apply`.)"""

    on_step: Callable[[Any, float], None]
    active: bool


def plant_hook(case: MismatchCase) -> PlantHook:
    """The :class:`PlantHook` of ``case``: the push on the beam centre, switched per control tick
    (the other plant-side effects are parameters, see :func:`apply`)."""
    force = np.array([case.get("push_force_x"), 0.0, case.get("push_force_y")])  # plane (x, y) -> MuJoCo x, z
    t_on, t_off = case.get("push_start"), case.get("push_start") + case.get("push_duration")
    pushes = bool(np.any(force != 0)) and t_off > t_on

    def on_step(plant, t: float) -> None:
        if pushes:
            on = t_on - 1e-12 <= t < t_off - 1e-12
            plant.view.push_beam_centre(force[[0, 2]] if on else np.zeros(2))

    return PlantHook(on_step, pushes)
