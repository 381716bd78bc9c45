"""The MuJoCo plant: its configuration and presets (:mod:`~cooparm_mj.plant.params`), the builder
(:mod:`~cooparm_mj.plant.builder`: ``models/arms.xml`` plus the rod), the accessors
(:mod:`~cooparm_mj.plant.view`: nothing else slices ``qpos``/``sensordata``), the plane geometry and
the observer (what a controller may know)."""

from cooparm_mj.plant.builder import build_model, build_spec, export_mjcf
from cooparm_mj.plant.observer import NoiseSpec, Observer
from cooparm_mj.plant.params import (
    PlantConfig,
    PlantParams,
    load_config,
    load_preset,
    preset_names,
    register_preset,
)
from cooparm_mj.plant.view import Plant, PlantView

__all__ = [
    "NoiseSpec",
    "Observer",
    "Plant",
    "PlantConfig",
    "PlantParams",
    "PlantView",
    "build_model",
    "build_spec",
    "export_mjcf",
    "load_config",
    "load_preset",
    "preset_names",
    "register_preset",
]
