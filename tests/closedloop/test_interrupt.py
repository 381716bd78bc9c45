"""Fault injection, one run: nothing lost, nothing half-written.

A signal ends `cooparm run` with a whole partial run (a Rerun recording that `rerun rrd verify`
accepts, metrics with status "interrupted", the time series and figures of what ran); --out only
ever holds one whole run; a plant that blows up while it settles is a "diverged" run with its
outputs, and MuJoCo's warnings are counted, not printed."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest

from controllers.params import ConfigError
from cooparm_mj.closedloop import loop
from cooparm_mj.closedloop.run import run_scenario
from cooparm_mj.closedloop.scenario import load_scenario, with_overrides

RERUN = Path(sys.executable).parent / "rerun"
FILES = {"config.toml", "metrics.json", "timeseries.npz", "run.rrd", "tracking.png", "flex_rates.png"}


def _verify(rrd: Path) -> None:
    if not RERUN.exists():
        pytest.skip("the rerun command is not installed beside this Python")
    res = subprocess.run([str(RERUN), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_ends_the_run_with_a_whole_partial_run(sig, tmp_path):
    out = tmp_path / "run"
    args = [sys.executable, "-m", "cooparm_mj.cli", "run", "--scenario", "point-to-point", "--duration", "4"]
    proc = subprocess.Popen([*args, "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        # the recording is opened once the plant has settled, in the folder the run is staged in
        while not list(tmp_path.glob(".run.partial-*/run.rrd")):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.05)
        time.sleep(0.5)
        assert not out.exists()  # nothing at --out until the run ends
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 128 + sig, stderr  # the shell's convention for a process ended by a signal
    assert "Traceback" not in stderr
    assert {p.name for p in out.iterdir()} == FILES
    assert not list(tmp_path.glob(".run.*"))  # no staging folder left
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "interrupted" and f"interrupted by {signal.Signals(sig).name}" in m["reason"]
    assert 0 < m["n_ticks"] < 4001
    assert len(np.load(out / "timeseries.npz")["t"]) == m["n_ticks"]
    _verify(out / "run.rrd")


def _short():
    return with_overrides(load_scenario("point-to-point"), duration=0.05)


class _Raises:
    name = "raises"

    def compute(self, t, meas, ref):
        raise RuntimeError("the law broke")


def test_out_holds_one_whole_run(tmp_path, monkeypatch):
    """A refused run leaves the earlier run byte for byte; a new run replaces it as a whole (no file
    of the earlier one is left, e.g. its figures); a run whose law raises, or that fails before its
    loop, is written whole too."""
    out = tmp_path / "run"
    run_scenario(_short(), out, log=False, progress=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(before) == FILES - {"run.rrd"}
    with pytest.raises(ConfigError, match="controller 'nope' is unknown"):
        run_scenario(_short(), out, controller="nope", log=False)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    run_scenario(_short(), out, log=False, figures=False, seed=1, progress=False)
    assert {p.name for p in out.iterdir()} == {"config.toml", "metrics.json", "timeseries.npz"}
    assert json.loads((out / "metrics.json").read_text())["seed"] == 1
    m = run_scenario(_short(), out, controller=lambda context: _Raises(), log=False, progress=False)
    assert (
        m["status"] == "error" and m["reason"] == "controller 'raises' raised RuntimeError: the law broke (at t = 0 s)"
    )
    assert {p.name for p in out.iterdir()} == FILES - {"run.rrd"}  # its (empty) series and figures too

    def broken(params):
        raise RuntimeError("no plant today")

    monkeypatch.setattr(loop, "Plant", broken)
    with pytest.raises(RuntimeError, match="no plant today"):
        run_scenario(_short(), out, log=False, progress=False)
    assert {p.name for p in out.iterdir()} == {"config.toml", "metrics.json"}
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "error" and "RuntimeError: no plant today" in m["reason"]
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # nothing staged or set aside is left


def test_a_plant_that_diverges_while_settling_is_a_diverged_run_with_its_outputs(tmp_path, capfd):
    """E = 1e30 Pa on release 0.1.0's axially rigid rod (with the physical one the configuration is
    refused: its edge rows cannot hold that E*A at any usable step): the rod's bending stiffness
    blows the plant up in its first step. The run is "diverged" before t = 0, with every output,
    and MuJoCo's warnings are counted in the metrics, not printed (0.1.0 printed 612,132 lines,
    then a traceback)."""
    base = load_scenario("point-to-point")
    params = base.params.replace(beam={"young": 1e30}, plant={"axial": "rigid"})
    scenario = with_overrides(base, duration=0.2, params=params)
    out = tmp_path / "run"
    handler = mujoco.get_mju_user_warning()  # MuJoCo's (None) or dm_control's, if it was imported
    m = run_scenario(scenario, out, progress=False)
    printed = capfd.readouterr()
    assert m["status"] == "diverged" and "while settling" in m["reason"]
    assert -scenario.settle_time <= m["diverged_at_s"] < 0 and m["n_ticks"] == 0
    assert {p.name for p in out.iterdir()} == FILES
    on_disk = json.loads((out / "metrics.json").read_text())
    assert on_disk["mujoco_warning_count"] == sum(on_disk["mujoco_warnings"].values()) > 0
    assert any("Nan, Inf or huge value" in text for text in on_disk["mujoco_warnings"])
    assert "WARNING" not in printed.out + printed.err
    assert mujoco.get_mju_user_warning() is handler  # the handler before the run is back
    _verify(out / "run.rrd")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_second_signal_leaves_no_staging_folder(sig, tmp_path):
    """A second signal while the interrupted run is being saved: it does not wait for the save, and
    no staging folder is left; --out holds a whole run or nothing."""
    out = tmp_path / "run"
    args = [sys.executable, "-m", "cooparm_mj.cli", "run", "--scenario", "point-to-point", "--duration", "4"]
    proc = subprocess.Popen([*args, "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob(".run.partial-*/run.rrd")):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.05)
        proc.send_signal(sig)
        # the second one once the first was handled and the run is being saved
        while proc.poll() is None and not list(tmp_path.glob(".run.partial-*/config.toml")):
            assert time.monotonic() < deadline
            time.sleep(0.01)
        if proc.poll() is None:
            proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode != 0
    assert "Traceback" not in stderr, stderr
    assert not list(tmp_path.glob(".run.*")), list(tmp_path.iterdir())
    assert not out.exists() or {p.name for p in out.iterdir()} == FILES


def test_a_stop_during_the_settle_ends_it_within_a_step(monkeypatch):
    """A stop already requested: the settle takes one physics step, the run ends at its first tick
    with status "interrupted" (the reason is the stop's)."""
    from cooparm_mj.closedloop.interrupt import StopRequest
    from cooparm_mj.plant import view

    steps = []
    hold = view.hold_torque
    monkeypatch.setattr(view, "hold_torque", lambda *a, **k: steps.append(1) or hold(*a, **k))
    scenario = with_overrides(load_scenario("paper"), duration=1.0, settle_time=60.0)
    stop = StopRequest()
    stop.reason = "interrupted by SIGTERM"
    plant = view.Plant(scenario.plant_params())
    assert plant.settle(scenario.settle_time, stop=stop) is None
    assert len(steps) == 1
    assert plant.data.time == 0.0  # reset as after a whole settle
    result = loop.run_closed_loop(scenario, stop=stop)
    assert result.status == "interrupted" and len(result.signals["t"]) == 1
