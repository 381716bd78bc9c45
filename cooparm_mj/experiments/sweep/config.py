"""What a sweep file says: ``[sweep]`` settings and the mismatch space (``[base]``, ``[ranges]``)."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from controllers.config import check_keys, check_number, read_toml
from controllers.laws import resolve
from controllers.params import ConfigError
from cooparm_mj.experiments.mismatch import SweepSpace, load_sweep_space

__all__ = ["DEFAULT_RANGES", "load_sweep_config", "scenario_digest", "SweepConfig"]

_SWEEP_KEYS = {
    "scenario",
    "scenario_file",
    "plant",
    "duration",
    "seed",
    "samples",
    "controllers",
    "gains",
    "timeout_s",
}
MAX_SAMPLES = 100_000  # a sweep's tasks are made up front: more is not a sweep this tool runs
MAX_TIMEOUT_S = 86_400.0  # s per run
DEFAULT_RANGES = {
    "link_mass": [0.7, 1.3],
    "beam_EI": [0.7, 1.3],
    "beam_rhoA": [0.7, 1.3],
    "payload": [0.0, 0.5],
}


def scenario_digest(scenario: str | None, scenario_file: str | None, plant: str | None = None) -> str:
    """SHA-256 (32 hex digits) of the resolved scenario (its ``to_dict()``: every table, whatever
    file or preset it came from) that ``scenario`` / ``scenario_file`` name, on ``plant`` (a plant
    file that replaces the scenario's, as the sweep's runs are) when given: a sweep's identity holds
    it, and each task checks that it runs the same (a file edited under a sweep is refused)."""
    from cooparm_mj.closedloop.scenario import load_scenario

    return digest_of(load_scenario(scenario, path=scenario_file, plant=plant))


def digest_of(scenario: Any) -> str:
    """:func:`scenario_digest` of a loaded :class:`~cooparm_mj.closedloop.scenario.Scenario`."""
    text = json.dumps(scenario.to_dict(), sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:32]


@dataclass(frozen=True)
class SweepConfig:
    space: SweepSpace
    scenario: str = "point-to-point"
    scenario_file: str | None = None
    plant: str | None = None  # a plant file (absolute path) every run's scenario is put on
    duration: float = 1.0
    seed: int = 0
    samples: int = 16
    controllers: tuple[str, ...] = ("smc-sat", "ct")
    gains: str = "designed"
    timeout_s: float = 600.0
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not (
            isinstance(self.samples, int) and not isinstance(self.samples, bool) and 1 <= self.samples <= MAX_SAMPLES
        ):
            raise ConfigError(f"sweep.samples = {self.samples!r}: expected an integer from 1 to {MAX_SAMPLES}")
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0):
            raise ConfigError(f"sweep.seed = {self.seed!r}: expected a non-negative integer")
        for name in ("duration", "timeout_s"):
            v = getattr(self, name)
            check_number(f"sweep.{name}", v, "s", positive=True)
        if self.timeout_s > MAX_TIMEOUT_S:
            raise ConfigError(f"sweep.timeout_s = {self.timeout_s!r}: expected at most {MAX_TIMEOUT_S:g} s")
        if not self.controllers:
            raise ConfigError("sweep.controllers = []: expected at least one controller")
        repeated = sorted({c for c in self.controllers if list(self.controllers).count(c) > 1}, key=str)
        if repeated:
            raise ConfigError(f"sweep.controllers: {repeated[0]!r} is listed twice: expected each controller once")
        for c in self.controllers:
            if not isinstance(c, str):
                raise ConfigError(f"sweep.controllers: {c!r}: expected a name or 'package.module:factory'")
            try:  # a name, entry point or importable reference: each worker imports it the same way
                resolve(c)
            except ConfigError as exc:
                raise ConfigError(f"sweep.controllers: {exc}") from None
        if self.plant is not None and not isinstance(self.plant, str):
            raise ConfigError(f"sweep.plant = {self.plant!r}: expected the path of a plant file")
        if self.gains not in ("designed", "scenario"):
            raise ConfigError(f"sweep.gains = {self.gains!r}: expected 'designed' or 'scenario'")

    def identity(self) -> dict[str, Any]:
        """What determines the rows (stored in ``sweep.json``, hashed into each row's ``sweep``;
        ``--resume`` must match it): everything but the number of samples, the controllers and the
        timeout, so that a sweep can be extended by samples or controllers. The scenario counts by
        its resolved contents (:func:`scenario_digest`), the code by its version and, in a git
        checkout, its commit."""
        from cooparm_mj.provenance import git_commit, package_version

        plant = {} if self.plant is None else {"plant": self.plant}  # absent: an earlier sweep's identity
        git = git_commit()
        return {
            **plant,
            "cooparm": package_version(),
            "commit": git["commit"] if git else None,
            "scenario": self.scenario,
            "scenario_file": self.scenario_file,
            "scenario_sha256": scenario_digest(self.scenario, self.scenario_file, self.plant),
            "duration": self.duration,
            "seed": self.seed,
            "gains": self.gains,
            "base": dict(self.space.base.values),
            "ranges": {k: list(v) for k, v in self.space.ranges.items()},
        }


def load_sweep_config(path: str | Path | None = None, **overrides: Any) -> SweepConfig:
    """A :class:`SweepConfig` from a sweep file, a shipped one, or the defaults.

    Args:
        path: The sweep file, or the name of a shipped one (``cooparm_mj/configs/experiments/``:
            ``sweep_wide``, ``sweep_workspace``); None for the defaults (the sliding-mode design box).
        **overrides: ``SweepConfig`` fields to replace; ``None`` values are ignored.

    Returns:
        The sweep's configuration, checked.

    Raises:
        ConfigError: A file that is missing or not TOML, or a bad key or value, naming it.
    """
    from cooparm_mj import configs
    from cooparm_mj.plant.params import names_a_file

    data: dict[str, Any] = {}
    source = "sweep defaults"
    if path is not None and not names_a_file(path) and str(path) in configs.names("experiments"):
        source, data = f"{path}.toml", configs.read("experiments", str(path))
    elif path is not None:
        source = str(path)
        data = read_toml(path, what="sweep file")
    check_keys(data, ("sweep", "base", "ranges"), where=source)
    if not isinstance(data.get("sweep", {}), dict):
        raise ConfigError(f"{source}: sweep = {data['sweep']!r}: expected a table [sweep]")
    top = dict(data.get("sweep", {}))
    check_keys(top, _SWEEP_KEYS, where=source, prefix="sweep.")
    if isinstance(top.get("plant"), str):  # a plant file named in the sweep file: relative to it
        top["plant"] = str((Path(source).parent / top["plant"]).resolve())
    top.update({k: v for k, v in overrides.items() if v is not None})
    if "controllers" in top:
        if not isinstance(top["controllers"], (list, tuple)):
            raise ConfigError(f"{source}: sweep.controllers = {top['controllers']!r}: expected a list of controllers")
        top["controllers"] = tuple(top["controllers"])
    if "ranges" not in data and "base" not in data:
        data = {**data, "ranges": DEFAULT_RANGES}
    space = load_sweep_space(data, source=source)
    return SweepConfig(space=space, **top)
