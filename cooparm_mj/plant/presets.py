"""The named presets, where a reader looks for them: every plant file in
``cooparm_mj/configs/plants/`` is the preset of its file name (found by discovery), and
:func:`register_preset` adds one (a plant file or a :class:`~cooparm_mj.plant.params.PlantConfig`)
the same way; a plant file's path goes wherever a preset name does (:func:`load_preset`).

The functions live beside the plant-file loader in :mod:`cooparm_mj.plant.params` (a preset is a
plant file, read by the same code); this module is their door by name.
"""

from cooparm_mj.plant.params import DEFAULT_BASE, load_preset, names_a_file, preset_names, register_preset

__all__ = ["DEFAULT_BASE", "load_preset", "names_a_file", "preset_names", "register_preset"]
