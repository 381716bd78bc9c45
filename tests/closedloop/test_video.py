"""``cooparm run --video`` writes a playable MP4: decoded back by ffmpeg, it has one
frame per 1/30 s of simulated time at the offscreen buffer's size, showing the beam, the reference
and the magnified deflection in their colours. Skipped with the reason when the extra ``video`` or an
OpenGL backend is missing."""

import json
import re
import subprocess

import numpy as np
import pytest

from cooparm_mj.cli import main
from cooparm_mj.closedloop.scene import MAGNIFIED_RGBA, REFERENCE_RGBA
from cooparm_mj.closedloop.video import VideoRecorder, video_unavailable

REASON = video_unavailable()


def _near(frame: np.ndarray, rgba, tol: float = 40.0) -> int:
    return int((np.abs(frame.astype(float) - 255.0 * np.asarray(rgba[:3])).max(axis=-1) < tol).sum())


@pytest.mark.skipif(bool(REASON), reason=REASON or "video works")
def test_run_video_is_a_playable_mp4(tmp_path, capsys):
    import imageio_ffmpeg

    out = tmp_path / "run"
    argv = ["run", "--duration", "0.2", "--no-log", "--out", str(out)]
    argv += ["--video", "--camera", "beam", "--magnify", "500"]
    assert main(argv) == 0
    assert "run.mp4" in capsys.readouterr().out
    # the paper scenario's designed gain clips the shoulders on its first ticks (README)
    assert json.loads((out / "metrics.json").read_text())["status"] in ("ok", "torque_saturated")
    # decoded by the ffmpeg binary imageio-ffmpeg ships, through subprocess.run (imageio-ffmpeg 0.8.2's
    # own frame reader leaves two pipe objects to the garbage collector: an unraisable ResourceWarning)
    ffmpeg, mp4 = imageio_ffmpeg.get_ffmpeg_exe(), str(out / "run.mp4")
    probe = subprocess.run([ffmpeg, "-hide_banner", "-i", mp4], capture_output=True, text=True).stderr
    assert re.search(r"Video: h264 .*yuv420p.*1280x720.* 30 fps", probe), probe
    raw = subprocess.run([ffmpeg, "-v", "error", "-i", mp4, "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                         capture_output=True, check=True).stdout  # fmt: skip
    assert len(raw) % (720 * 1280 * 3) == 0
    frames = list(np.frombuffer(raw, dtype=np.uint8).reshape(-1, 720, 1280, 3))
    assert len(frames) == 7  # t = 0, 1/30, ..., 0.2 s
    last = frames[-1]
    assert last.shape == (720, 1280, 3) and last.dtype == np.uint8
    # through H.264's colour subsampling the overlay colours survive on the beam camera's close-up
    assert _near(last, REFERENCE_RGBA) > 200
    assert _near(last, MAGNIFIED_RGBA) > 200


@pytest.mark.parametrize(
    "kwargs, field", [({"camera": "top"}, "--camera"), ({"fps": 0}, "--fps"), ({"magnify": 0.5}, "--magnify")]
)
def test_bad_video_options(kwargs, field, tmp_path):
    from controllers.errors import ConfigError

    with pytest.raises(ConfigError, match=field):
        VideoRecorder(tmp_path / "x.mp4", length=0.5, **kwargs)
