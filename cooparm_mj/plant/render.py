"""Offscreen pictures of the plant from its named cameras (``mujoco.Renderer``, no window).

The cameras are those of ``models/arms.xml`` (:data:`cooparm_mj.plant.builder.CAMERAS`): ``workspace``
(perspective, both arms and the beam's travel), ``planar`` (head-on orthographic view of the paper's
plane) and ``beam`` (head-on orthographic close-up of the beam). The OpenGL backend is MuJoCo's
choice from ``MUJOCO_GL`` (importing :mod:`cooparm_mj` selects ``egl`` or ``osmesa`` when there is no
display); :func:`gl_unavailable` says why no context can be made, for a clean skip or a one-line error.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

from controllers.errors import ConfigError
from cooparm_mj.plant.builder import CAMERAS

__all__ = ["BEAM_RGBA", "camera_id", "gl_unavailable", "render"]

BEAM_RGBA = (0.85, 0.55, 0.2, 1.0)  # the rod's colour (cooparm_mj.plant.builder._add_flex)


def gl_unavailable() -> str:
    """Why an offscreen OpenGL context cannot be made here, or '' when it can."""
    try:
        ctx = mujoco.GLContext(16, 16)
    except Exception as exc:  # noqa: BLE001 - any failure to make a context means no rendering
        return f"no OpenGL context (MUJOCO_GL={os.environ.get('MUJOCO_GL', 'unset')}): {exc}".strip()
    ctx.free()
    return ""


def camera_id(model: mujoco.MjModel, camera: str) -> int:
    """The id of the named camera; ``ConfigError`` naming the known ones otherwise."""
    known = [model.camera(i).name for i in range(model.ncam)]
    if camera not in known:
        raise ConfigError(f"camera {camera!r} is unknown; expected one of {known or list(CAMERAS)}")
    return model.camera(camera).id


def render(
    model: mujoco.MjModel, data: mujoco.MjData, camera: str, *, height: int = 360, width: int = 640
) -> np.ndarray:
    """One RGB frame (height, width, 3) uint8 of ``data`` from the named camera."""
    cam = camera_id(model, camera)
    with mujoco.Renderer(model, height, width) as renderer:
        renderer.update_scene(data, camera=cam)
        return renderer.render().copy()
