"""The named cameras show the beam: each is rendered headless (MuJoCo's offscreen renderer) and must
contain pixels of the beam's colour, where the segmentation pass says the rod is. Skipped with the
reason when no OpenGL context can be made (no EGL or OSMesa)."""

import colorsys

import mujoco
import numpy as np
import pytest
from matplotlib.colors import rgb_to_hsv

from cooparm_mj.plant.builder import CAMERAS, GRASP_KEY, build_model
from cooparm_mj.plant.render import BEAM_RGBA, gl_unavailable, render

REASON = gl_unavailable()
pytestmark = pytest.mark.skipif(bool(REASON), reason=REASON or "rendering works")
HEIGHT, WIDTH = 720, 1280  # the offscreen buffer of models/arms.xml, the video's frame


@pytest.fixture(scope="module")
def plant(paper):
    model = build_model(paper)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(GRASP_KEY).id)
    mujoco.mj_forward(model, data)
    return model, data


def _hue(rgb: np.ndarray) -> np.ndarray:
    return rgb_to_hsv(rgb.reshape(-1, 3) / 255.0)[:, 0]


def test_every_named_camera_is_in_the_model(plant):
    model, _ = plant
    assert [model.camera(i).name for i in range(model.ncam)] == list(CAMERAS)


@pytest.mark.parametrize("camera", CAMERAS)
def test_camera_shows_the_beam(plant, camera):
    model, data = plant
    img = render(model, data, camera, height=HEIGHT, width=WIDTH)
    assert img.shape == (HEIGHT, WIDTH, 3) and img.dtype == np.uint8
    with mujoco.Renderer(model, HEIGHT, WIDTH) as r:
        r.enable_segmentation_rendering()
        r.update_scene(data, camera=camera)
        seg = r.render()
    rod = seg[..., 1] == mujoco.mjtObj.mjOBJ_FLEX
    # the beam, 0.5 m long and 9 mm thick, covers at least ~100 pixels in the widest view (measured 183)
    assert rod.sum() >= 100, f"{camera}: {rod.sum()} rod pixels"
    # ... and those pixels have the beam's colour: its hue (orange, 0.08) under the lights, saturated
    beam_hue = colorsys.rgb_to_hsv(*BEAM_RGBA[:3])[0]
    hue = _hue(img[rod])
    assert np.median(np.abs(hue - beam_hue)) < 0.03, f"{camera}: median hue {np.median(hue):.3f}"
    # no other object has that colour: the beam's hue marks the beam
    others = img[~rod]
    sat = others.max(axis=-1).astype(float) - others.min(axis=-1)
    vivid = others[sat > 60]
    orange = int((np.abs(_hue(vivid) - beam_hue) < 0.03).sum()) if len(vivid) else 0
    assert orange < 0.05 * rod.sum()
