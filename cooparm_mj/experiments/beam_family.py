"""A seeded family of slender beams for checking the plant beyond Table I (``cooparm verify --family``).

Each beam is drawn independently: a material from :data:`MATERIALS` (aluminium, steel, carbon fibre,
glass fibre and two polymers), a length ``l`` log-uniform in ``LENGTH`` and a slenderness ``l / t``
log-uniform in ``SLENDERNESS``, and a width ``w = t`` times a factor uniform in ``ASPECT`` (the width
does not enter in-plane bending, which depends on ``I / A = t^2 / 12``). A draw is kept when

* its linear clamped–clamped sag over thickness is at most ``SAG_OVER_THICKNESS_MAX`` (0.5), and
* the plant's time step resolves its third clamped–clamped mode: ``omega_3 dt <= OMEGA_DT_MAX``. The
  discrete integrator lowers a mode's frequency by about ``(omega dt)^2 / 5`` (measured:
  docs/physics.md, Time integration), so a mode the step cannot resolve fails its tolerance whatever
  the beam model does; 0.4 keeps that part of the f3 error under 3.5 % of the 6 % tolerance (the
  paper beam has 0.357 at 1e-4 s). A stiffer beam needs a smaller ``plant.timestep``.

Everything else (segments, time step, gravity, arms) is the base configuration's, by default the
paper preset, so the family is checked at the paper preset's resolution and step.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from controllers.config import check_integer
from controllers.errors import ConfigError
from cooparm_mj.experiments.verify import BETA_L, exact_static
from cooparm_mj.plant.params import PlantConfig, load_preset

__all__ = ["beam_family", "LENGTH", "Material", "MATERIALS", "OMEGA_DT_MAX", "SAG_OVER_THICKNESS_MAX", "SLENDERNESS"]


class Material(NamedTuple):
    name: str
    young: float  # Pa
    density: float  # kg/m^3
    poisson: float


# typical handbook values (room temperature)
MATERIALS = (
    Material("aluminium", 7.0e10, 2700.0, 0.33),
    Material("steel", 2.1e11, 7850.0, 0.29),
    Material("carbon fibre", 1.35e11, 1600.0, 0.30),  # unidirectional CFRP along the fibres
    Material("glass fibre", 4.0e10, 1900.0, 0.25),  # unidirectional GFRP
    Material("PMMA", 3.2e9, 1190.0, 0.37),
    Material("nylon 6", 2.7e9, 1140.0, 0.39),
)
LENGTH = (0.3, 2.0)  # m
SLENDERNESS = (50.0, 500.0)  # l / t
ASPECT = (3.0, 15.0)  # w / t
SAG_OVER_THICKNESS_MAX = 0.5
OMEGA_DT_MAX = 0.4
_MAX_DRAWS = 100_000
MAX_BEAMS = 1_000  # a family larger than this is refused before any draw (each beam is a verification run)


def _loguniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(math.exp(rng.uniform(math.log(bounds[0]), math.log(bounds[1]))))


def beam_family(n: int, seed: int = 0, base: PlantConfig | None = None) -> list[PlantConfig]:
    """``n`` beams drawn with ``seed`` (module docstring) on ``base`` (default: the paper preset),
    each named ``family-{seed}-{k}-{material}``."""
    check_integer("family size", n, minimum=1)
    if n > MAX_BEAMS:
        raise ConfigError(f"family size {n!r}: expected at most {MAX_BEAMS} beams")
    base = base or load_preset("paper")
    rng = np.random.default_rng(seed)
    out: list[PlantConfig] = []
    for _ in range(_MAX_DRAWS):
        if len(out) == n:
            return out
        mat = MATERIALS[rng.integers(len(MATERIALS))]
        length = _loguniform(rng, LENGTH)
        thickness = length / _loguniform(rng, SLENDERNESS)
        width = thickness * float(rng.uniform(*ASPECT))
        beam = dataclasses.replace(
            base.beam,
            length=length,
            width=width,
            thickness=thickness,
            young=mat.young,
            density=mat.density,
            poisson=mat.poisson,
        )
        params = dataclasses.replace(base, beam=beam, name=f"family-{seed}-{len(out)}-{mat.name.replace(' ', '-')}")
        if exact_static(params, "clamped-clamped") / thickness > SAG_OVER_THICKNESS_MAX:
            continue
        omega3 = BETA_L["clamped-clamped"][2] ** 2 / length**2 * math.sqrt(beam.EI / beam.rho_A)
        if omega3 * base.plant.timestep > OMEGA_DT_MAX:
            continue
        out.append(params)
    raise RuntimeError(f"only {len(out)} of {n} beams in {_MAX_DRAWS} draws")  # pragma: no cover - the box is wide
