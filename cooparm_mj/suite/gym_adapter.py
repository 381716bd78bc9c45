"""The cooparm tasks as Gymnasium environments (optional extra ``cooparm[rl]``), through Shimmy.

``make("track", preset="fast")`` returns a ``gymnasium.Env``: :class:`CoopArmGymEnv` (Shimmy's
``DmControlCompatibilityV0``) over :func:`cooparm_mj.suite.load`, flattened
(``gymnasium.wrappers.FlattenObservation``, the form stable-baselines3's MLP policies take;
``flatten=False`` keeps the ``Dict`` space). What Shimmy maps: a dm_env ``LAST`` step with discount 0
(the beam was lost, :mod:`cooparm_mj.suite.tasks`) is ``terminated``, one with discount 1 (the time
limit) is ``truncated``; ``reset(seed=s)`` seeds the task's ``numpy.random.RandomState`` (start
offset, reference or goal, pushes), and reset without a seed continues its stream. The observation
is float64; the action is the task's action space (:mod:`cooparm_mj.suite.actions`: ``action_space``
``"torque"`` by default, the six torques over their limits in [-1, 1]). ``action_repeat=k`` holds
each action for ``k`` environment steps (:class:`ActionRepeat`). ``step()`` before ``reset()``
raises Gymnasium's ``ResetNeeded`` (``OrderEnforcing``), as an environment from ``gymnasium.make`` does.

Rendering: ``render_mode="rgb_array"`` (or ``"depth_array"``) renders ``physics.render`` from the
named camera ``camera`` (default ``planar``; MuJoCo offscreen, EGL or OSMesa headless). Those two are
the modes the environment declares (``metadata["render_modes"]``, which Gymnasium's ``check_env``
tries one by one): Shimmy's ``human`` (a window) and ``multi_camera`` (which refuses a named camera)
are not offered. ``metadata["render_fps"]`` is the control rate, ``1 / control_timestep``.

Shimmy's module imports ``imageio`` (for its viewer) without declaring it, so the extra ``rl``
installs it too. Gymnasium ids ``cooparm/{task}-{preset}-v0`` for every built-in task and preset
are registered when ``cooparm_mj`` is imported (with gymnasium installed), and those of tasks added
with ``register_task`` when this module is: ``gymnasium.make("cooparm/track-fast-v0",
action_space="chord")``; keyword arguments of :func:`make` pass through ``gymnasium.make``.
The ids' ``vector_entry_point`` is :func:`cooparm_mj.suite.vector.make_vec` (several environments
per worker process, :mod:`cooparm_mj.gym_ids`).
"""

from __future__ import annotations

from typing import Any

import gymnasium
from gymnasium.wrappers import FlattenObservation, OrderEnforcing
from shimmy import DmControlCompatibilityV0

from cooparm_mj.gym_ids import env_id
from cooparm_mj.gym_ids import register_ids as _register_ids
from cooparm_mj.suite import cooparm, load

__all__ = ["ActionRepeat", "CoopArmGymEnv", "env_id", "make", "register_ids"]

RENDER_MODES = ("rgb_array", "depth_array")


class CoopArmGymEnv(DmControlCompatibilityV0):
    """Shimmy's compatibility environment with the render modes this environment offers (module
    docstring) and its control rate as ``render_fps``; ``dm_env`` is the dm_control environment it
    wraps (``env.unwrapped.dm_env.task``: the task, e.g. its ``n_steps``)."""

    def __init__(self, env: Any, render_mode: str | None = None, render_kwargs: dict[str, Any] | None = None):
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode = {render_mode!r}: expected None or one of {list(RENDER_MODES)}")
        super().__init__(env, render_mode=render_mode, render_kwargs=render_kwargs)
        self.dm_env = env
        self.metadata = {"render_modes": list(RENDER_MODES), "render_fps": 1.0 / env.control_timestep()}


class ActionRepeat(gymnasium.Wrapper):
    """Each agent action held for ``k`` environment steps; the reward is their mean (so that the
    return per agent step is still in [0, 1] and the return per step of the full episode is the
    environment's). An episode that ends inside the ``k`` steps ends there."""

    def __init__(self, env: gymnasium.Env, k: int) -> None:
        if not (isinstance(k, int) and not isinstance(k, bool) and k >= 1):
            raise ValueError(f"action_repeat = {k!r}: expected a positive integer number of steps")
        super().__init__(env)
        self.k = k

    def step(self, action):
        total, info = 0.0, {}
        for _ in range(self.k):
            obs, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            if terminated or truncated:
                break
        return obs, total / self.k, terminated, truncated, info


def make(
    task: str,
    *,
    preset: str = "fast",
    task_kwargs: dict[str, Any] | None = None,
    action_space: str | None = None,
    action_repeat: int = 1,
    flatten: bool = True,
    render_mode: str | None = None,
    camera: str = "planar",
    height: int = 360,
    width: int = 640,
) -> gymnasium.Env:
    """The Gymnasium environment of ``task`` on ``preset`` (module docstring); ``task_kwargs`` as
    :func:`cooparm_mj.suite.load`'s; ``render()`` frames (``render_mode="rgb_array"``) are
    ``height`` x ``width`` from the named ``camera`` of ``models/arms.xml``."""
    kwargs = dict(task_kwargs or {})
    if action_space is not None:
        if "action_space" in kwargs and kwargs["action_space"] != action_space:
            raise ValueError(f"action_space {action_space!r} differs from task_kwargs['action_space']")
        kwargs["action_space"] = action_space
    dm_env = load(task, preset=preset, task_kwargs=kwargs)
    render_kwargs = {"camera_id": camera, "height": height, "width": width}
    env = CoopArmGymEnv(dm_env, render_mode=render_mode, render_kwargs=render_kwargs)
    # step() before reset() raises gymnasium.error.ResetNeeded, as gymnasium.make's environments do
    env = OrderEnforcing(env)
    if action_repeat != 1:
        env = ActionRepeat(env, action_repeat)
    return FlattenObservation(env) if flatten else env


def register_ids(tasks: Any = None) -> None:
    """Register ``cooparm/{task}-{preset}-v0`` with Gymnasium for every task of ``tasks`` (default:
    every registered one) and every preset, unless registered already (:mod:`cooparm_mj.gym_ids`)."""
    _register_ids(tuple(cooparm.SUITE) if tasks is None else tasks)


register_ids()
