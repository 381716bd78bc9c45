"""What a sweep file says: ``[sweep]`` settings and the mismatch space (``[base]``, ``[ranges]``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from controllers.config import check_keys, check_number, read_toml
from controllers.laws import resolve
from controllers.params import ConfigError
from cooparm_mj.experiments.mismatch import SweepSpace, load_sweep_space

__all__ = ["DEFAULT_RANGES", "load_sweep_config", "SweepConfig"]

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
DEFAULT_RANGES = {
    "link_mass": [0.7, 1.3],
    "beam_EI": [0.7, 1.3],
    "beam_rhoA": [0.7, 1.3],
    "payload": [0.0, 0.5],
}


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
        if not (isinstance(self.samples, int) and not isinstance(self.samples, bool) and self.samples >= 1):
            raise ConfigError(f"sweep.samples = {self.samples!r}: expected an integer >= 1")
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0):
            raise ConfigError(f"sweep.seed = {self.seed!r}: expected a non-negative integer")
        for name in ("duration", "timeout_s"):
            v = getattr(self, name)
            check_number(f"sweep.{name}", v, "s", positive=True)
        if not self.controllers:
            raise ConfigError("sweep.controllers = []: expected at least one controller")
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
        timeout, so that a sweep can be extended by samples or controllers."""
        from cooparm_mj.provenance import package_version

        plant = {} if self.plant is None else {"plant": self.plant}  # absent: an earlier sweep's identity
        return {
            **plant,
            "cooparm": package_version(),
            "scenario": self.scenario,
            "scenario_file": self.scenario_file,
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
