"""Gymnasium ids ``cooparm/{task}-{preset}-v0``, registered without importing the environment.

``import cooparm_mj`` registers those of the built-in tasks on every preset (when gymnasium is
installed, the extra ``rl``), so that ``gymnasium.make`` and ``gymnasium.make_vec`` find them;
:mod:`cooparm_mj.suite.gym_adapter` registers those of tasks added with ``register_task``. The entry
points, imported only when an environment is made: :func:`cooparm_mj.suite.gym_adapter.make` (one
environment) and :func:`cooparm_mj.suite.vector.make_vec` (the vector entry point: several
environments per worker process), which ``gymnasium.make_vec`` uses when its
``vectorization_mode`` is not given.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["BUILT_IN_TASKS", "env_id", "register_ids"]

BUILT_IN_TASKS = ("track", "carry", "hold")


def env_id(task: str, preset: str) -> str:
    """The registered Gymnasium id of ``task`` on ``preset``."""
    return f"cooparm/{task}-{preset}-v0"


def register_ids(tasks: Iterable[str] = BUILT_IN_TASKS) -> None:
    """Register ``cooparm/{task}-{preset}-v0`` for every task of ``tasks`` and every preset, unless
    registered already."""
    import gymnasium

    from cooparm_mj.plant.params import preset_names

    for task in tasks:
        for preset in preset_names():
            if env_id(task, preset) not in gymnasium.registry:
                gymnasium.register(
                    env_id(task, preset), entry_point="cooparm_mj.suite.gym_adapter:make",
                    vector_entry_point="cooparm_mj.suite.vector:make_vec",
                    kwargs={"task": task, "preset": preset}, disable_env_checker=True,
                )  # fmt: skip
