"""What the viewer and the videos draw over the plant (MuJoCo user-scene geoms, no effect on physics).

In the paper's plane (MuJoCo's x-z), offset along y so that nothing flickers against the rod:

* the **reference** beam pose ``q_r,d(t)``: the chord between its two jaw faces, green, drawn 5 cm
  *behind* the plant (away from the cameras, +y) and a little wider than the rod, so that the plant's
  beam is always seen in front of it: on the head-on cameras a rod on its reference shows as the
  rod's colour with a green rim, one off its reference beside a green line;
* the plant's beam with its deflection normal to the chord **magnified** ``magnify`` times (when
  ``magnify > 1``), magenta, drawn 5 cm *in front* of the plant (toward the cameras, -y), since
  it is the point of the magnified view: ``p_o + R(theta) (s_i, magnify * w_i)`` through the free
  vertices, with ``s_i, w_i`` the plant's own chord coordinates
  (:class:`cooparm_mj.plant.view.BeamSnapshot`).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

__all__ = ["MAGNIFIED_RGBA", "REFERENCE_RGBA", "draw_overlay", "magnified_shape"]

REFERENCE_RGBA = np.array([0.1, 0.7, 0.25, 0.8], dtype=np.float32)
MAGNIFIED_RGBA = np.array([0.8, 0.1, 0.7, 0.9], dtype=np.float32)
_FRONT = -0.05  # m along y: in front of the plant, toward the cameras (the magnified beam)
_BEHIND = 0.05  # m along y: behind the plant, away from the cameras (the reference)
_RADIUS = 0.006  # m, drawn half-thickness of the overlay lines (the reference's when the rod's is not given)
_RIM = 2.0  # the reference's drawn radius over the rod's: a rim as wide as the rod's radius on each side


def _to_mj(xy: np.ndarray, y: float) -> np.ndarray:
    return np.array([xy[0], y, xy[1]], dtype=float)


def magnified_shape(snap, length: float, magnify: float) -> np.ndarray:
    """Plane points (m) of the beam from jaw face to jaw face with its deflection scaled by
    ``magnify``: (nfree + 2, 2)."""
    px, py, th = snap.frame.pose
    c, s = math.cos(th), math.sin(th)
    along = np.concatenate(([-0.5 * length], snap.s, [0.5 * length]))
    normal = np.concatenate(([0.0], magnify * snap.w, [0.0]))
    return np.stack((px + c * along - s * normal, py + s * along + c * normal), axis=1)


def _add_segment(
    scn: mujoco.MjvScene, a: np.ndarray, b: np.ndarray, rgba: np.ndarray, y: float, radius: float = _RADIUS
) -> None:
    if scn.ngeom >= scn.maxgeom:
        return
    g = scn.geoms[scn.ngeom]
    mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
    mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, _to_mj(a, y), _to_mj(b, y))
    scn.ngeom += 1


def draw_overlay(
    scn: mujoco.MjvScene,
    snap,
    ref_pose,
    length: float,
    magnify: float = 1.0,
    *,
    append: bool = False,
    rod_radius: float | None = None,
) -> None:
    """Replace the user geoms of ``scn`` (a viewer's ``user_scn``), or add to its geoms (``append``: a
    renderer's scene after ``update_scene``), by the reference chord (``ref_pose``: p_ox, p_oy, theta
    in m, m, rad) and, when ``magnify > 1``, the magnified beam of ``snap`` (module docstring).
    ``rod_radius`` (m, the model's ``flex_radius``): the reference is drawn twice as wide, so that
    it shows as a rim around a rod that lies on it (default 6 mm)."""
    if not append:
        scn.ngeom = 0
    px, py, th = (float(v) for v in ref_pose)
    half = 0.5 * length * np.array([math.cos(th), math.sin(th)])
    radius = _RADIUS if rod_radius is None else _RIM * float(rod_radius)
    _add_segment(scn, np.array([px, py]) - half, np.array([px, py]) + half, REFERENCE_RGBA, _BEHIND, radius)
    if magnify > 1.0:
        pts = magnified_shape(snap, length, magnify)
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            _add_segment(scn, a, b, MAGNIFIED_RGBA, _FRONT)
