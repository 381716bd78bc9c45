"""Watching a closed-loop run live in MuJoCo's passive viewer (``cooparm view``).

:func:`watch` runs the scenario's closed loop exactly as :func:`cooparm_mj.closedloop.run.simulate`
does (same plant, settle, observer and controller; the loop's ``on_start``/``on_tick`` hooks) and
shows it in ``mujoco.viewer.launch_passive``: after each control tick the viewer is synced at about
60 frames per second of wall time, and the loop waits so that simulated time runs at ``speed`` x
real time (``speed < 1`` slows it down; when the plant cannot keep up, it runs as fast as it can).
The reference beam pose is drawn over the plant (:mod:`cooparm_mj.closedloop.scene`), and so is the
deflection magnified ``magnify`` times. Closing the window ends the run.

The viewer is a parameter (``launch``, default ``mujoco.viewer.launch_passive``) so that tests and
other front ends can supply their own. With no display (Linux without ``DISPLAY`` or
``WAYLAND_DISPLAY``) :func:`watch` refuses in one line before any work. MuJoCo's own log is routed
to the console instead of ``MUJOCO_LOG.TXT`` in the working directory (``mujoco.MjLogConfig``).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import mujoco

from controllers.errors import ConfigError
from cooparm_mj.closedloop.interrupt import StopRequest
from cooparm_mj.closedloop.loop import run_closed_loop
from cooparm_mj.closedloop.scenario import Scenario
from cooparm_mj.closedloop.scene import draw_overlay

__all__ = ["display_unavailable", "route_mujoco_log", "watch", "Watched"]

FRAME_PERIOD = 1.0 / 60.0  # s of wall time between viewer syncs
CAMERA = "workspace"  # the named camera the viewer starts on (models/arms.xml)


class Watched(NamedTuple):
    """How a watched run ended: the loop's ``status`` ("ok", "torque_saturated", "diverged") or
    "closed" (window closed first), why, the last simulated tick (s), viewer frames shown, wall s."""

    status: str
    reason: str
    sim_time_s: float
    frames: int
    wall_time_s: float


def display_unavailable() -> str:
    """Why no window can be opened here, or '' (only Linux and other X/Wayland systems can tell)."""
    if sys.platform.startswith(("linux", "freebsd")) and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        return "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    return ""


def route_mujoco_log(logfile: str | None = None) -> None:
    """Send MuJoCo's warnings and errors to the console, and to ``logfile`` if given, instead of
    ``MUJOCO_LOG.TXT`` in the working directory."""
    cfg = mujoco.MjLogConfig.get()
    cfg.logto_console = True
    cfg.logto_file = logfile is not None
    if logfile is not None:
        cfg.logfile = str(logfile)
    cfg.set()


def _default_launch(model, data):
    import mujoco.viewer

    return mujoco.viewer.launch_passive(model, data)


def watch(
    scenario: Scenario,
    *,
    controller: Any = None,
    seed: int = 0,
    speed: float = 1.0,
    magnify: float = 1.0,
    launch: Callable[[mujoco.MjModel, mujoco.MjData], Any] | None = None,
    clock: Callable[[], float] = time.perf_counter,
    sleep: Callable[[float], None] = time.sleep,
) -> Watched:
    """Run ``scenario`` with ``controller`` in the viewer ``launch(model, data)`` returns (a handle
    with ``is_running()``, ``sync()``, ``lock()``, ``user_scn``, ``close()``, as MuJoCo's); returns a
    :class:`Watched` (``status = "closed"`` when the window was closed before the end)."""
    if not (isinstance(speed, (int, float)) and speed > 0 and speed == speed):
        raise ConfigError(f"--speed {speed!r}: expected a positive factor of real time")
    if not (isinstance(magnify, (int, float)) and magnify >= 1):
        raise ConfigError(f"--magnify {magnify!r}: expected a factor of at least 1")
    if launch is None:
        reason = display_unavailable()
        if reason:
            raise ConfigError(f"cooparm view needs a window: {reason}; use `cooparm run --video` instead")
        launch = _default_launch
    route_mujoco_log()
    length = scenario.params.beam.length
    state: dict[str, Any] = {}

    def on_start(plant, model) -> None:
        try:
            handle = launch(plant.model, plant.data)
        except Exception as exc:  # noqa: BLE001 - GLFW/GL failures become one line
            raise ConfigError(f"cooparm view could not open MuJoCo's viewer: {exc}") from None
        cam = getattr(handle, "cam", None)
        if cam is not None:  # start on the named workspace camera; the viewer's menu switches cameras
            with handle.lock():
                cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
                cam.fixedcamid = plant.model.camera(CAMERA).id
        state.update(handle=handle, wall0=clock(), last=-1.0, t=0.0, frames=0)

    def on_tick(t, plant, meas, ref, out, q_r_d) -> None:
        handle, now = state["handle"], clock()
        state["t"] = float(t)
        if not handle.is_running():
            stop.reason = "the viewer window was closed"  # the loop ends the run at the next tick
            return
        due = state["wall0"] + t / speed
        if now < due:
            sleep(due - now)
            now = clock()
        if now - state["last"] >= FRAME_PERIOD:
            with handle.lock():
                rod = float(plant.model.flex_radius[0])
                draw_overlay(handle.user_scn, plant.view.beam_snapshot(), q_r_d, length, magnify, rod_radius=rod)
            handle.sync()
            state["last"] = now
            state["frames"] += 1

    stop = StopRequest()
    try:
        result = run_closed_loop(
            scenario, controller=controller, seed=seed, on_start=on_start, on_tick=on_tick, stop=stop
        )
        status, reason = ("closed", stop.reason) if stop.reason else (result.status, result.reason)
    finally:
        handle = state.get("handle")
        if handle is not None:
            handle.close()
    return Watched(status, reason, state["t"], state["frames"], clock() - state["wall0"])
