"""``cooparm view`` without a window: the viewer is replaced by a stub handle with the interface of
MuJoCo's passive viewer (passed in, not patched into mujoco), and a fake clock stands for wall time."""

import contextlib
import os

import mujoco
import numpy as np
import pytest

from cooparm_mj.cli import build_parser, main
from cooparm_mj.cli.view import cmd_view
from cooparm_mj.closedloop.scenario import load_scenario
from cooparm_mj.closedloop.scene import REFERENCE_RGBA
from cooparm_mj.closedloop.viewer import FRAME_PERIOD, route_mujoco_log, watch


class StubViewer:
    """What ``mujoco.viewer.launch_passive`` returns, minus the window: records the syncs."""

    def __init__(self, model, data, close_after=None):
        self.model, self.data = model, data
        self.user_scn = mujoco.MjvScene(model, maxgeom=100)
        self.cam = mujoco.MjvCamera()
        self.syncs, self.times, self.geoms = 0, [], []
        self.close_after, self.closed = close_after, False

    def is_running(self):
        return not self.closed and (self.close_after is None or self.syncs < self.close_after)

    def sync(self):
        self.syncs += 1
        self.times.append(float(self.data.time))
        self.geoms.append(self.user_scn.ngeom)

    @contextlib.contextmanager
    def lock(self):
        yield

    def close(self):
        self.closed = True


class FakeClock:
    """Wall time that advances only when the code sleeps (or by a fixed cost per reading)."""

    def __init__(self, cost=0.0):
        self.now, self.cost, self.slept = 0.0, cost, 0.0

    def __call__(self):
        self.now += self.cost
        return self.now

    def sleep(self, dt):
        self.now += dt
        self.slept += dt


def test_watch_runs_the_loop_paced_and_draws_the_reference():
    scenario = load_scenario("paper").replace(duration=0.2)
    viewers, clock = [], FakeClock()

    def launch(model, data):
        viewers.append(StubViewer(model, data))
        return viewers[-1]

    w = watch(scenario, speed=0.5, magnify=100.0, launch=launch, clock=clock, sleep=clock.sleep)
    (v,) = viewers
    # the paper scenario's designed gain clips the shoulders on its first ticks (README)
    assert w.status in ("ok", "torque_saturated") and w.sim_time_s == pytest.approx(0.2)
    assert v.closed  # the window is closed at the end
    assert v.cam.type == mujoco.mjtCamera.mjCAMERA_FIXED and v.model.camera(v.cam.fixedcamid).name == "workspace"
    # paced to speed x real time: 0.2 s simulated at half speed takes 0.4 s of (fake) wall time
    assert clock.now == pytest.approx(0.4, abs=2e-3)
    # one frame per 1/60 s of wall time: 0.4 s -> 24-25 frames, each a later simulated time
    assert abs(w.frames - 0.4 / FRAME_PERIOD) <= 2 and w.frames == v.syncs
    assert np.all(np.diff(v.times) > 0)
    # the reference chord (1 geom) and the magnified beam (one segment per free-vertex gap + 1)
    n_free = len([b for b in range(v.model.nbody) if v.model.body(b).name.startswith("beam/v")])
    assert set(v.geoms) == {1 + n_free + 1}
    ref = v.user_scn.geoms[0]
    assert np.allclose(ref.rgba, REFERENCE_RGBA)
    # the last frame's reference chord has the beam's length and lies at the reference pose of its
    # tick (geoms are float32)
    q = scenario.trajectory()(v.times[-1]).q
    assert ref.size[2] * 2 == pytest.approx(scenario.params.beam.length, rel=1e-6)
    assert ref.pos[[0, 2]] == pytest.approx(q[:2], abs=1e-6)


def test_watch_stops_when_the_window_closes():
    scenario = load_scenario("paper").replace(duration=1.0)
    clock = FakeClock()
    w = watch(scenario, launch=lambda m, d: StubViewer(m, d, close_after=3), clock=clock, sleep=clock.sleep)
    assert w.status == "closed" and w.frames == 3
    assert 0.0 < w.sim_time_s < 0.1


def test_cli_view_with_a_stub(capsys):
    args = build_parser().parse_args(["view", "--duration", "0.05", "--speed", "4"])
    assert cmd_view(args, launch=StubViewer) == 0
    out = capsys.readouterr().out
    assert out.startswith(("ok: 0.050 s simulated", "torque_saturated: 0.050 s simulated"))


def test_no_display_is_one_line(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", "--duration", "0.1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no display" in err and "cooparm run --video" in err


@pytest.mark.parametrize("flag, value", [("--speed", "0"), ("--magnify", "0.5")])
def test_bad_factors(flag, value, capsys):
    assert main(["view", flag, value]) == 2
    assert flag in capsys.readouterr().err


def test_mujoco_log_is_not_dropped_in_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    old = mujoco.MjLogConfig.get()
    try:
        route_mujoco_log()
        xml = "<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>"
        model = mujoco.MjModel.from_xml_string(xml)
        data = mujoco.MjData(model)
        data.qpos[0] = np.nan  # a MuJoCo warning, which by default goes to MUJOCO_LOG.TXT in the cwd
        mujoco.mj_step(model, data)
        assert data.warning[mujoco.mjtWarning.mjWARN_BADQPOS].number == 1
        assert os.listdir(tmp_path) == []
    finally:
        old.set()
