"""An MP4 of a run from a named camera (``cooparm run --video``), with MuJoCo's offscreen renderer.

:class:`VideoRecorder` has the loop hooks of :class:`cooparm_mj.closedloop.recording.Recorder`
(``start``, ``tick``, ``close``): it renders one frame per ``1/fps`` s of simulated time, so the video
plays in real time, from a camera of ``models/arms.xml`` (``planar``: head-on orthographic, the
default; ``workspace``; ``beam``). Drawn over the plant (:mod:`cooparm_mj.closedloop.scene`): the
reference chord (green) and, with ``magnify > 1``, the beam with its deflection magnified (magenta);
a caption states the time, the camera and the magnification. Encoding is imageio's ffmpeg plugin
(``imageio-ffmpeg`` ships its own ffmpeg): H.264 in yuv420p, which every player decodes; install the
extra ``cooparm[video]``. Rendering needs an OpenGL backend (EGL or OSMesa headless).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from controllers.errors import ConfigError
from cooparm_mj.closedloop.scene import draw_overlay
from cooparm_mj.plant.builder import CAMERAS
from cooparm_mj.plant.render import gl_unavailable

__all__ = ["VideoRecorder", "video_unavailable"]

MAX_MAGNIFY = 1e6  # a drawn deflection magnified more than this leaves the frame whatever the beam


def video_unavailable() -> str:
    """Why no video can be written here (no encoder, no OpenGL), or ''."""
    try:
        import imageio  # noqa: F401
        import imageio_ffmpeg  # noqa: F401
    except ImportError as exc:
        # through the lock, as the rest of the set-up (a bare pip install would bypass it)
        return (
            f"the video encoder is not installed ({exc.name}): install it with "
            "python3 scripts/quickstart.py run --extras video ... (it installs the extra at the locked versions)"
        )
    return gl_unavailable()


class VideoRecorder:
    """MP4 of a run (module docstring): ``path``, ``camera`` (one of ``CAMERAS``), ``fps`` frames per
    simulated s, ``magnify`` (>= 1) the drawn deflection factor, ``width`` x ``height`` pixels (at
    most the model's offscreen buffer, 1280 x 720)."""

    def __init__(
        self,
        path: str | Path,
        *,
        length: float,
        camera: str = "planar",
        fps: int = 30,
        magnify: float = 1.0,
        width: int = 1280,
        height: int = 720,
    ) -> None:
        if camera not in CAMERAS:
            raise ConfigError(f"--camera {camera!r} is unknown; expected one of {list(CAMERAS)}")
        if not (isinstance(fps, int) and fps > 0):
            raise ConfigError(f"--fps {fps!r}: expected a positive integer")
        if not (isinstance(magnify, (int, float)) and not isinstance(magnify, bool) and 1 <= magnify <= MAX_MAGNIFY):
            raise ConfigError(f"--magnify {magnify!r}: expected a finite factor from 1 to {MAX_MAGNIFY:g}")
        reason = video_unavailable()
        if reason:
            raise ConfigError(f"--video: {reason}")
        self.path, self.camera, self.fps, self.magnify = Path(path), camera, fps, float(magnify)
        self.length, self.width, self.height = length, width, height
        self.frames = 0
        self._renderer = self._writer = None
        self._next = 0.0

    def start(self, plant, model) -> None:
        import imageio.v2 as imageio

        self._renderer = mujoco.Renderer(plant.model, self.height, self.width)
        self._cam = plant.model.camera(self.camera).id
        self.path.parent.mkdir(parents=True, exist_ok=True)  # the run's folder is made when it starts
        self._writer = imageio.get_writer(
            self.path, format="FFMPEG", mode="I", fps=self.fps, codec="libx264", pixelformat="yuv420p",
            macro_block_size=8, ffmpeg_log_level="error",
        )  # fmt: skip
        self._next = 0.0

    def tick(self, t, plant, meas, ref, out, q_r_d) -> None:
        if t + 1e-9 < self._next:
            return
        self._next += 1.0 / self.fps
        r = self._renderer
        r.update_scene(plant.data, camera=self._cam)
        snap, rod = plant.view.beam_snapshot(), float(plant.model.flex_radius[0])
        draw_overlay(r.scene, snap, q_r_d, self.length, self.magnify, append=True, rod_radius=rod)
        self._writer.append_data(self._caption(r.render(), t))
        self.frames += 1

    def _caption(self, frame: np.ndarray, t: float) -> np.ndarray:
        from PIL import Image, ImageDraw

        img = Image.fromarray(frame)
        text = f"t = {t:5.2f} s   camera {self.camera}   reference: green"
        if self.magnify > 1:
            text += f"   deflection x {self.magnify:g}: magenta"
        ImageDraw.Draw(img).text((12, 10), text, fill=(20, 20, 20), font_size=max(12, self.height // 36))
        return np.asarray(img)

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
