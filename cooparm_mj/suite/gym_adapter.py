"""The cooparm tasks as Gymnasium environments (optional extra ``cooparm[rl]``), through Shimmy.

``make("track", preset="fast")`` returns a ``gymnasium.Env``: Shimmy's ``DmControlCompatibilityV0``
over :func:`cooparm_mj.suite.load`, flattened (``gymnasium.wrappers.FlattenObservation``, the form
stable-baselines3's MLP policies take; ``flatten=False`` keeps the ``Dict`` space). What Shimmy
maps: a dm_env ``LAST`` step with discount 0 (the beam was lost, :mod:`cooparm_mj.suite.tasks`) is
``terminated``, one with discount 1 (the time limit) is ``truncated``; ``reset(seed=s)`` seeds the
task's ``numpy.random.RandomState`` (start offset, reference or goal, pushes), and reset without a
seed continues its stream. ``render_mode="rgb_array"`` renders ``physics.render`` from the named camera
``camera`` (default ``planar``; MuJoCo offscreen, EGL or OSMesa headless). The observation is
float64, the action the six torques over their limits in [-1, 1]. ``step()`` before ``reset()``
raises Gymnasium's ``ResetNeeded`` (``OrderEnforcing``), as an environment from ``gymnasium.make`` does.

Shimmy's module imports ``imageio`` (for its viewer) without declaring it, so the extra ``rl``
installs it too. Registered Gymnasium ids (on importing this module): ``cooparm/{task}-{preset}-v0``
for every task and preset, e.g. ``gymnasium.make("cooparm/track-fast-v0")``.
"""

from __future__ import annotations

from typing import Any

import gymnasium
from gymnasium.wrappers import FlattenObservation, OrderEnforcing
from shimmy import DmControlCompatibilityV0

from cooparm_mj.plant.params import preset_names
from cooparm_mj.suite import TASKS, load

__all__ = ["env_id", "make"]


def make(
    task: str,
    *,
    preset: str = "fast",
    task_kwargs: dict[str, Any] | None = None,
    flatten: bool = True,
    render_mode: str | None = None,
    camera: str = "planar",
    height: int = 360,
    width: int = 640,
) -> gymnasium.Env:
    """The Gymnasium environment of ``task`` on ``preset`` (module docstring); ``task_kwargs`` as
    :func:`cooparm_mj.suite.load`'s; ``render()`` frames (``render_mode="rgb_array"``) are
    ``height`` x ``width`` from the named ``camera`` of ``models/arms.xml``."""
    dm_env = load(task, preset=preset, task_kwargs=task_kwargs)
    render_kwargs = {"camera_id": camera, "height": height, "width": width}
    env = DmControlCompatibilityV0(dm_env, render_mode=render_mode, render_kwargs=render_kwargs)
    # step() before reset() raises gymnasium.error.ResetNeeded, as gymnasium.make's environments do
    env = OrderEnforcing(env)
    return FlattenObservation(env) if flatten else env


def env_id(task: str, preset: str) -> str:
    """The registered Gymnasium id of ``task`` on ``preset``."""
    return f"cooparm/{task}-{preset}-v0"


for _task in TASKS:
    for _preset in preset_names():
        if env_id(_task, _preset) not in gymnasium.registry:
            gymnasium.register(
                env_id(_task, _preset), entry_point=make, kwargs={"task": _task, "preset": _preset},
                disable_env_checker=True,
            )  # fmt: skip
