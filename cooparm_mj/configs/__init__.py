"""The shipped TOML files, one tree: ``plants/`` (the presets: one plant file each), ``scenarios/``
(the named closed-loop scenarios) and ``experiments/`` (benchmark sets, mismatch cases, sweeps).

Every file is found by discovery: a TOML file added to a folder is a preset or a scenario by its
file name (``plants/steel_beam.toml`` is the preset ``steel_beam``); no list of names is kept.
:func:`file_kind` tells a plant file from a scenario file, so that passing one where the other is
expected is a one-line error naming the flag to use.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from importlib import resources
from importlib.resources.abc import Traversable
from typing import Any

__all__ = ["KINDS", "PLANT_KEYS", "SCENARIO_KEYS", "file_kind", "names", "read", "shipped"]

KINDS = ("plants", "scenarios", "experiments")
# the top-level keys of a plant file (cooparm_mj.plant.params)
PLANT_KEYS = frozenset({"preset", "gravity", "beam", "arms", "plant"})
# the top-level keys only a scenario file has (cooparm_mj.closedloop.scenario; it may have the plant's too)
SCENARIO_KEYS = frozenset(
    {
        "duration",
        "control_rate",
        "controller",
        "initial_error",
        "trajectory",
        "gains",
        "observer",
        "estimator",
        "model",
        "f2_source",
        "f2_blend",
        "layer",
        "settle_time",
        "task",
        "internal_force",
    }
)


def shipped(kind: str, name: str | None = None) -> Traversable:
    """The folder ``kind`` (one of :data:`KINDS`) of the shipped tree, or its file ``name`` (a file
    name with its ``.toml``)."""
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r}: expected one of {list(KINDS)}")
    folder = resources.files(__name__).joinpath(kind)
    return folder if name is None else folder.joinpath(name)


def names(kind: str) -> list[str]:
    """The stems of every ``*.toml`` in the folder ``kind``, sorted."""
    return sorted(f.name.removesuffix(".toml") for f in shipped(kind).iterdir() if f.name.endswith(".toml"))


def read(kind: str, name: str) -> dict[str, Any]:
    """The contents of the shipped file ``kind/name.toml``."""
    return tomllib.loads(shipped(kind, f"{name}.toml").read_text())


def file_kind(data: Mapping[str, Any]) -> str:
    """What the contents ``data`` of a TOML file are: ``"scenario"`` when they hold a key only a
    scenario has (:data:`SCENARIO_KEYS`) or a ``plant = "file.toml"`` string (a plant file's
    ``[plant]`` is a table), ``"other"`` for a sweep, benchmark or cases file, else ``"plant"``
    (whose loader names any unknown key)."""
    keys = set(data)
    if keys & {"sweep", "benchmark", "case", "ranges"}:
        return "other"
    if isinstance(data.get("plant"), str) or keys & SCENARIO_KEYS:
        return "scenario"
    return "plant"
