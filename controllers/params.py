"""Physical parameters of the two-arm / flexible-beam system, shared by the plant and the model.

Everything is SI (m, kg, s, N, Pa, rad). The dataclasses are frozen and validate themselves, so a
value that reaches the plant builder or the analytic model has already been checked. This module
imports only the standard library and numpy: both ``cooparm_mj`` (the MuJoCo plant) and
``controllers`` (the analytic model) build from it, each keeping its own copy.

Conventions (used by both sides):

* The paper's plane (x, y) is MuJoCo's (x, z); gravity acts along -y with magnitude ``plant.gravity``.
* Arm j (j = 1, 2) has its base at ``arms.base_positions[j-1]``; joint angles are relative, link k's
  absolute angle is ``phi_j1 + ... + phi_jk`` measured from +x toward +y; each link is uniform with
  its centre of mass at mid-length and central inertia ``link_inertias[k]``.
* The gripper frame sits at the tip of link 3 with orientation ``psi_j = phi_j1 + phi_j2 + phi_j3``.
  Its origin is the jaw face, which is the beam end: grasp 1 holds the end at ``v = -l/2``, grasp 2
  the end at ``v = +l/2``.
* Beam pose ``q_r = (p_ox, p_oy, theta)``: centre of the chord between the two jaw faces and the
  chord's angle. Clamped grasps: ``psi_1 = theta + grasp_angle`` and
  ``psi_2 = theta + pi - grasp_angle``; with the default ``grasp_angle = pi/2`` both last links
  stand perpendicular to the beam, holding it from below.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from controllers.errors import ConfigError

__all__ = [
    "ArmParams",
    "BeamParams",
    "ConfigError",
    "PlantParams",
    "PRESETS",
    "SystemParams",
    "load_config",
    "load_preset",
]


def _positive(name: str, value: float, unit: str) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ConfigError(f"{name} = {value!r}: expected a finite number in {unit}")
    if value <= 0:
        raise ConfigError(f"{name} = {value!r}: expected a positive value in {unit}")


def _vector(name: str, value: Any, n: int, unit: str, *, positive: bool = False) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except TypeError:
        raise ConfigError(f"{name} = {value!r}: expected a list of {n} numbers in {unit}") from None
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise ConfigError(f"{name} = {value!r}: expected a list of {n} finite numbers in {unit}")
    if positive and min(out) <= 0:
        raise ConfigError(f"{name} = {list(out)!r}: expected {n} positive values in {unit}")
    return out


@dataclass(frozen=True)
class BeamParams:
    """Uniform rectangular beam bending about its weak axis (paper Table I, density corrected).

    ``width`` is the section size in the out-of-plane direction, ``thickness`` the in-plane size,
    so the bending stiffness is ``EI = young * width * thickness**3 / 12``.
    """

    length: float = 0.5  # m, Table I
    width: float = 0.030  # m, from A = 1.5e-4 m^2 and I = 3.125e-10 m^4
    thickness: float = 0.005  # m, idem
    young: float = 7.1e10  # Pa, Table I (aluminium)
    density: float = 2712.0  # kg/m^3, m0 / (A l); Table I's 26600 is a typo (docs/physics.md)
    poisson: float = 0.33  # aluminium; only torsion (out of plane) depends on it

    def __post_init__(self) -> None:
        _positive("beam.length", self.length, "m")
        _positive("beam.width", self.width, "m")
        _positive("beam.thickness", self.thickness, "m")
        _positive("beam.young", self.young, "Pa")
        _positive("beam.density", self.density, "kg/m^3")
        p = self.poisson
        if not isinstance(p, (int, float)) or isinstance(p, bool) or not (0.0 <= p < 0.5):
            raise ConfigError(f"beam.poisson = {p!r}: expected a Poisson ratio in [0, 0.5)")

    @property
    def area(self) -> float:
        """Cross-section area A, m^2."""
        return self.width * self.thickness

    @property
    def second_moment(self) -> float:
        """Second moment of area about the in-plane bending axis, I = w h^3 / 12, m^4."""
        return self.width * self.thickness**3 / 12.0

    @property
    def EI(self) -> float:  # noqa: N802 - the symbol of beam theory
        """Bending stiffness, N m^2."""
        return self.young * self.second_moment

    @property
    def rho_A(self) -> float:  # noqa: N802
        """Mass per unit length, kg/m."""
        return self.density * self.area

    @property
    def mass(self) -> float:
        """Beam mass m0 = rho A l, kg."""
        return self.rho_A * self.length


@dataclass(frozen=True)
class ArmParams:
    """Two identical planar three-link arms (paper section III: links of 1 m and 3 kg).

    Link inertias, base placement, grasp geometry, torque limits and the initial pose are project
    choices: the paper gives none of them. See the module docstring for the conventions.
    """

    link_lengths: tuple[float, float, float] = (1.0, 1.0, 1.0)  # m, paper section III
    link_masses: tuple[float, float, float] = (3.0, 3.0, 3.0)  # kg, paper section III
    link_inertias: tuple[float, float, float] = (0.25, 0.25, 0.25)  # kg m^2, m L^2 / 12 (choice)
    base_positions: tuple[tuple[float, float], tuple[float, float]] = ((-0.75, 0.0), (0.75, 0.0))
    torque_limits: tuple[float, float, float] = (400.0, 250.0, 120.0)  # N m, project choice
    grasp_angle: float = math.pi / 2  # rad, beam axis to gripper axis at grasp 1 (choice)
    elbow: tuple[int, int] = (-1, 1)  # sign of phi_j2 for the IK branch of each arm
    initial_beam_pose: tuple[float, float, float] = (0.0, 2.0, 0.0)  # (m, m, rad)
    singularity_margin: float = 0.2  # smallest |sin phi_j2| accepted by the inverse kinematics

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "link_lengths", _vector("arms.link_lengths", self.link_lengths, 3, "m", positive=True))
        set_(self, "link_masses", _vector("arms.link_masses", self.link_masses, 3, "kg", positive=True))
        set_(
            self,
            "link_inertias",
            _vector("arms.link_inertias", self.link_inertias, 3, "kg m^2", positive=True),
        )
        set_(
            self,
            "torque_limits",
            _vector("arms.torque_limits", self.torque_limits, 3, "N m", positive=True),
        )
        try:
            bases = tuple(_vector("arms.base_positions[]", b, 2, "m") for b in self.base_positions)
        except TypeError:
            bases = ()
        if len(bases) != 2:
            raise ConfigError(f"arms.base_positions = {self.base_positions!r}: expected two [x, y] pairs in m")
        set_(self, "base_positions", bases)
        set_(self, "initial_beam_pose", _vector("arms.initial_beam_pose", self.initial_beam_pose, 3, "(m, m, rad)"))
        g = self.grasp_angle
        if not isinstance(g, (int, float)) or not (0.0 <= g <= math.pi):
            raise ConfigError(f"arms.grasp_angle = {g!r}: expected an angle in [0, pi] rad")
        elbow = tuple(self.elbow) if not isinstance(self.elbow, (int, float)) else ()
        if len(elbow) != 2 or any(e not in (1, -1) for e in elbow):
            raise ConfigError(f"arms.elbow = {self.elbow!r}: expected two signs, each 1 or -1")
        set_(self, "elbow", tuple(int(e) for e in elbow))
        m = self.singularity_margin
        if not isinstance(m, (int, float)) or not (0.0 <= m < 1.0):
            raise ConfigError(f"arms.singularity_margin = {m!r}: expected a value of |sin phi2| in [0, 1)")


@dataclass(frozen=True)
class PlantParams:
    """Settings of the MuJoCo discretisation and of the world (not read by the analytic model
    except ``gravity``)."""

    segments: int = 16  # rod edges; two are clamped inside the grippers
    timestep: float = 1e-4  # s, physics step (discrete integrator; see docs/physics.md, Time integration)
    control_timestep: float = 1e-3  # s, default control step of the dm_control environment (a multiple of timestep)
    gravity: float = 9.81  # m/s^2, along -y (paper plane) = -z (MuJoCo)
    edge_solref: tuple[float, float] = (2e-4, 1.0)  # inextensibility: 2 x timestep (refsafe limit)
    edge_solimp: tuple[float, float, float, float, float] = (0.9999, 0.999999, 0.001, 0.5, 2.0)
    beam_damping: float = 0.0  # s, Rayleigh coefficient of the rod (0: only numerical damping)
    joint_damping: float = 0.0  # N m s/rad on every arm joint (viscous friction)
    joint_frictionloss: float = 0.0  # N m on every arm joint (Coulomb friction)
    payload_mass: float = 0.0  # kg, a point mass at the beam centre that the model need not know

    def __post_init__(self) -> None:
        s = self.segments
        if not isinstance(s, int) or isinstance(s, bool) or s < 4:
            raise ConfigError(
                f"plant.segments = {s!r}: expected an integer >= 4 (two edges are clamped and at least two must bend)"
            )
        _positive("plant.timestep", self.timestep, "s")
        _positive("plant.control_timestep", self.control_timestep, "s")
        if not isinstance(self.gravity, (int, float)) or not math.isfinite(self.gravity) or self.gravity < 0:
            raise ConfigError(f"plant.gravity = {self.gravity!r}: expected a non-negative number in m/s^2")
        object.__setattr__(
            self, "edge_solref", _vector("plant.edge_solref", self.edge_solref, 2, "(s, 1)", positive=True)
        )
        object.__setattr__(self, "edge_solimp", _vector("plant.edge_solimp", self.edge_solimp, 5, "(1)"))
        for name in ("beam_damping", "joint_damping", "joint_frictionloss", "payload_mass"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ConfigError(f"plant.{name} = {v!r}: expected a non-negative number")


@dataclass(frozen=True)
class SystemParams:
    """The whole system: ``beam``, ``arms`` and ``plant`` sections of a configuration file."""

    beam: BeamParams = field(default_factory=BeamParams)
    arms: ArmParams = field(default_factory=ArmParams)
    plant: PlantParams = field(default_factory=PlantParams)
    name: str = "paper"

    def replace(self, **sections: Mapping[str, Any]) -> SystemParams:
        """A copy with fields of the named sections replaced: ``p.replace(beam={"young": 2e11})``."""
        return _apply(self, dict(sections), source="override")

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict of every field (TOML-serialisable)."""
        out: dict[str, Any] = {"name": self.name}
        for sec in ("beam", "arms", "plant"):
            out[sec] = _plain(dataclasses.asdict(getattr(self, sec)))
        return out


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


_SECTIONS = {"beam": BeamParams, "arms": ArmParams, "plant": PlantParams}


def _apply(base: SystemParams, data: dict[str, Any], *, source: str) -> SystemParams:
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if key not in _SECTIONS:
            raise ConfigError(
                f"{source}: unknown section or key {key!r}; expected one of {sorted(['preset', *_SECTIONS])}"
            )
        if not isinstance(value, Mapping):
            raise ConfigError(f"{source}: [{key}] = {value!r}: expected a table")
        cls = _SECTIONS[key]
        names = {f.name for f in dataclasses.fields(cls)}
        for k in value:
            if k not in names:
                raise ConfigError(f"{source}: unknown key {key}.{k}; expected one of {sorted(names)}")
        current = getattr(base, key)
        try:
            kwargs[key] = dataclasses.replace(current, **dict(value))
        except TypeError as exc:  # e.g. a wrong type inside a nested list
            raise ConfigError(f"{source}: [{key}]: {exc}") from None
    return dataclasses.replace(base, **kwargs)


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"config file {str(path)!r} does not exist") from None
    except OSError as exc:
        raise ConfigError(f"config file {str(path)!r} cannot be read: {exc.strerror}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {str(path)!r} is not valid TOML: {exc}") from None


PRESETS = ("paper", "soft", "fast")


def load_preset(name: str) -> SystemParams:
    """The named preset: ``paper`` (Table I, accurate plant), ``soft`` (a 3-10 Hz beam) or ``fast``
    (coarse plant for learning). Presets are TOML files in ``controllers/presets/``."""
    if name not in PRESETS:
        raise ConfigError(f"preset {name!r} is unknown; expected one of {list(PRESETS)}")
    text = resources.files("controllers.presets").joinpath(f"{name}.toml").read_text()
    data = tomllib.loads(text)
    data.pop("preset", None)
    return _apply(SystemParams(name=name), data, source=f"preset {name!r}")


def load_config(path: str | Path | None = None, *, preset: str | None = None) -> SystemParams:
    """Parameters from a TOML file laid over a preset.

    The file may name its base with a top-level ``preset = "soft"`` (default ``paper``); the
    ``preset`` argument, when given, overrides it. Every other top-level key must be one of the
    sections ``[beam]``, ``[arms]``, ``[plant]``, and every key in them a field of that section.
    """
    if path is None:
        return load_preset(preset or "paper")
    path = Path(path)
    data = _read_toml(path)
    base_name = preset or data.pop("preset", "paper")
    data.pop("preset", None)
    base = load_preset(base_name)
    params = _apply(base, data, source=str(path))
    return dataclasses.replace(params, name=path.stem)
