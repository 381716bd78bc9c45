"""The overlay leaves the plant's beam visible: on every named camera, with the reference drawn on
the beam's own pose (perfect tracking, where it would cover the rod most) and with the magnified
beam, the frame still shows rod-coloured pixels where the segmentation pass says the rod is.
Skipped with the reason when no OpenGL context can be made."""

import colorsys

import mujoco
import numpy as np
import pytest
from matplotlib.colors import rgb_to_hsv

from cooparm_mj.closedloop.scene import REFERENCE_RGBA, draw_overlay
from cooparm_mj.plant.builder import CAMERAS, GRASP_KEY
from cooparm_mj.plant.render import BEAM_RGBA, gl_unavailable
from cooparm_mj.plant.view import Plant

REASON = gl_unavailable()
pytestmark = pytest.mark.skipif(bool(REASON), reason=REASON or "rendering works")
HEIGHT, WIDTH = 720, 1280  # the video's frame


def _frame(plant: Plant, camera: str, *, overlay: bool = True, offset: float = 0.0) -> np.ndarray:
    """The frame, with the overlay's reference on the beam's own pose moved ``offset`` m up."""
    snap = plant.view.beam_snapshot()
    with mujoco.Renderer(plant.model, HEIGHT, WIDTH) as r:
        r.update_scene(plant.data, camera=camera)
        if overlay:
            ref = np.asarray(snap.frame.pose, dtype=float) + [0.0, offset, 0.0]
            rod = float(plant.model.flex_radius[0])
            draw_overlay(r.scene, snap, ref, plant.params.beam.length, append=True, rod_radius=rod)
        return r.render().copy()


def _rod(plant: Plant, camera: str) -> np.ndarray:
    """Where the rod is in the frame (the segmentation pass, of the plant alone: the overlay's
    geoms carry no segmentation id)."""
    with mujoco.Renderer(plant.model, HEIGHT, WIDTH) as r:
        r.enable_segmentation_rendering()
        r.update_scene(plant.data, camera=camera)
        return r.render()[..., 1] == mujoco.mjtObj.mjOBJ_FLEX


def _hue_near(pixels: np.ndarray, rgba) -> np.ndarray:
    """Which pixels (n, 3) uint8 are vivid and of the hue of ``rgba``."""
    hsv = rgb_to_hsv(pixels.reshape(-1, 3) / 255.0)
    return (np.abs(hsv[:, 0] - colorsys.rgb_to_hsv(*rgba[:3])[0]) < 0.03) & (hsv[:, 1] > 0.3)


@pytest.fixture(scope="module")
def plant(paper):
    p = Plant(paper)
    mujoco.mj_resetDataKeyframe(p.model, p.data, p.model.key(GRASP_KEY).id)
    mujoco.mj_forward(p.model, p.data)
    return p


@pytest.mark.parametrize("camera", CAMERAS)
def test_the_rod_shows_through_the_reference(plant, camera):
    """With the reference on the rod, the rod's pixels keep its colour as they do with no overlay."""
    rod = _rod(plant, camera)
    assert rod.sum() >= 100, f"{camera}: the segmentation finds only {rod.sum()} rod pixels"
    bare = _hue_near(_frame(plant, camera, overlay=False)[rod], BEAM_RGBA).sum()
    shown = _hue_near(_frame(plant, camera)[rod], BEAM_RGBA).sum()
    assert bare > 0.5 * rod.sum()
    assert shown >= 0.6 * bare, f"{camera}: {shown} rod-coloured pixels under the overlay, {bare} without"


@pytest.mark.parametrize("camera", CAMERAS)
@pytest.mark.parametrize("offset", [0.0, 0.02])
def test_the_reference_is_seen(plant, camera, offset):
    """The reference on the rod (a rim around it) or 2 cm off it (a line beside it) is drawn in its green."""
    assert _hue_near(_frame(plant, camera, offset=offset), REFERENCE_RGBA).sum() > 50


def test_the_middle_of_the_beam_is_rod_coloured_on_the_head_on_cameras(plant):
    """The frame's rod-coloured pixels, counted in the middle third of the beam's span on the
    ``planar`` and ``beam`` cameras, where the reference lies on the rod."""
    for camera in ("planar", "beam"):
        cols = np.flatnonzero(np.any(_rod(plant, camera), axis=0))
        img = _frame(plant, camera)
        lo, hi = cols.min() + (cols.max() - cols.min()) // 3, cols.max() - (cols.max() - cols.min()) // 3
        middle = img[:, lo:hi].reshape(-1, 3)
        assert _hue_near(middle, BEAM_RGBA).sum() > 0.5 * (hi - lo), camera
