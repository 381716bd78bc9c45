"""dm_control environments of the cooparm plant, laid out like a dm_control suite domain.

``load("track", preset="fast", task_kwargs={"random": 0})`` returns a ``dm_control.rl.control.Environment``
whose physics is the compiled ``cooparm_mj.plant.builder.build_model(params)`` of the preset. Tasks (see
:mod:`cooparm_mj.suite.tasks`): ``track`` (follow a random reference trajectory), ``carry`` (move to a
random goal and stop), ``hold`` (stay still against random pushes).

``task_kwargs`` go to the task factory: ``random`` (seed), ``time_limit`` (s), ``control_timestep``
(s, an integer multiple of the preset's physics step; default the preset's ``plant.control_timestep``:
1 ms for ``paper`` and ``soft``, 20 ms for ``fast``, whose coarse plant is for learning), the observer's ``noise`` and
``delay_ticks``, ``model_scaling``, and each task's own options. ``environment_kwargs`` go to
``control.Environment`` (e.g. ``flat_observation=True``).

Rendering: ``env.physics.render()`` needs an OpenGL backend. When ``MUJOCO_GL`` is unset and there is
no display, importing this package selects a headless one (``egl``, else ``osmesa``) if its library
is installed, before dm_control picks one.
"""

from __future__ import annotations

import ctypes.util
import os
from typing import Any


def _select_headless_gl() -> None:
    """Set ``MUJOCO_GL`` to a headless backend when it is unset and there is no display; dm_control
    would otherwise pick GLFW, which cannot open a context without one."""
    if "MUJOCO_GL" in os.environ or os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return
    for backend, library in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(library):
            os.environ["MUJOCO_GL"] = backend
            return


_select_headless_gl()

from dm_control.rl import control  # noqa: E402 - after the GL backend is chosen

from cooparm_mj.suite import cooparm  # noqa: E402

TASKS: tuple[str, ...] = tuple(cooparm.SUITE)
ALL_TASKS: tuple[tuple[str, str], ...] = tuple(("cooparm", name) for name in TASKS)

__all__ = ["ALL_TASKS", "TASKS", "load"]


def load(
    task_name: str,
    *,
    preset: str = "paper",
    task_kwargs: dict[str, Any] | None = None,
    environment_kwargs: dict[str, Any] | None = None,
) -> control.Environment:
    """The environment of task ``task_name`` on preset ``preset``.

    Args:
        task_name: One of :data:`TASKS`.
        preset: One of ``cooparm_mj.plant.params.PRESETS``.
        task_kwargs: Keyword arguments of the task factory (module docstring), e.g. ``random``,
            ``time_limit``, ``control_timestep``.
        environment_kwargs: Keyword arguments of ``control.Environment`` (e.g. ``flat_observation``).

    Returns:
        The dm_control environment.

    Raises:
        ValueError: An unknown task or preset, naming the known ones, or ``preset`` in ``task_kwargs``.
    """
    if task_name not in cooparm.SUITE:
        raise ValueError(f"task {task_name!r} is unknown; expected one of {list(TASKS)}")
    cooparm.get_params(preset)  # validates the name before anything is built
    kwargs = dict(task_kwargs or {})
    if "preset" in kwargs:
        raise ValueError("task_kwargs must not contain 'preset': pass it as load(..., preset=...)")
    return cooparm.SUITE[task_name](preset=preset, environment_kwargs=environment_kwargs, **kwargs)
