"""`cooparm run`: what it writes, determinism, divergence handling and bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

from controllers.params import ConfigError
from cooparm_mj.closedloop.run import run_scenario
from cooparm_mj.closedloop.scenario import load_scenario, with_overrides

EXPECTED_ENTITIES = {
    "/world/arms/arm1",
    "/world/arms/arm2",
    "/world/beam/plant",
    "/world/beam/model",
    "/world/beam/reference",
    "/legend",
    "/magnified/plant",
    "/magnified/model",
    "/series/position/p_ox",
    "/series/position/p_ox_ref",
    "/series/angle/theta",
    "/series/angle/theta_ref",
    "/series/error/position/p_oy",
    "/series/error/angle/theta",
    *(f"/series/q_f/{k}" for k in range(1, 12)),  # every flexible coordinate (n = 11)
    *(f"/series/dq_f/{k}" for k in range(1, 12)),
    *(f"/series/tau/{j}/{a}" for j in ("shoulder", "elbow", "wrist") for a in ("arm1", "arm2", "upper_limit")),
    "/series/r/arm1/shoulder",
    "/series/r/arm2/wrist",
    "/series/f2/force/fx",
    "/series/f2/moment/m",
}


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    scenario = with_overrides(load_scenario("paper"), duration=0.3)
    metrics = run_scenario(scenario, out, seed=3, progress=False)
    return out, metrics


def test_run_writes_every_artefact(short_run):
    out, _ = short_run
    for name in ("run.rrd", "metrics.json", "tracking.png", "flex_rates.png", "timeseries.npz", "config.toml"):
        assert (out / name).stat().st_size > 0, name


def test_recording_holds_the_expected_entities(short_run):
    import rerun.chunk as chunk

    out, _ = short_run
    paths = set(chunk.RrdReader(str(out / "run.rrd")).store().schema().entity_paths())
    assert EXPECTED_ENTITIES <= paths, EXPECTED_ENTITIES - paths


def test_recording_holds_one_row_per_decimated_tick(short_run):
    """The buffered columns reach the file: every series has one row per 5th tick and every 3D
    entity one per 20th (the default decimations), counted over the recording's temporal chunks."""
    import rerun.chunk as chunk

    out, metrics = short_run
    rows: dict[str, int] = {}
    for c in chunk.RrdReader(str(out / "run.rrd")).store().stream():
        if not c.is_static:
            rows[c.entity_path] = rows.get(c.entity_path, 0) + c.num_rows
    n = metrics["n_ticks"]
    for path in EXPECTED_ENTITIES - {"/legend"}:
        if path.endswith("_limit"):
            want = 2  # a horizontal line: the limit at the first and the last tick
        else:
            want = -(-n // 5) if path.startswith("/series") else -(-n // 20)
        assert rows.get(path) == want, (path, rows.get(path), want)


def test_metrics_agree_with_the_timeseries(short_run):
    out, metrics = short_run
    on_disk = json.loads((out / "metrics.json").read_text())
    assert on_disk["status"] in ("ok", "torque_saturated")
    ts = np.load(out / "timeseries.npz")
    assert on_disk["n_ticks"] == len(ts["t"])
    assert on_disk["max_abs_torque_Nm"] == pytest.approx(np.max(np.abs(ts["tau"])))
    assert on_disk["peak_deflection_m"] == pytest.approx(np.max(ts["max_deflection"]))
    k0 = int(round(on_disk["reaching_time_s"] / 1e-3)) if on_disk["reached"] else len(ts["t"]) // 2
    err = np.linalg.norm((ts["q_r_d"] - ts["q_r"])[k0:, :2], axis=1)
    assert on_disk["rms_position_error_m"] == pytest.approx(np.sqrt(np.mean(err**2)), rel=1e-9)
    tv = np.sum(np.abs(np.diff(ts["tau"], axis=0))) / (ts["t"][-1] - ts["t"][0])
    assert on_disk["chattering_Nm_per_s"] == pytest.approx(tv, rel=1e-9)


def test_same_seed_gives_identical_metrics(tmp_path):
    scenario = with_overrides(load_scenario("paper"), duration=0.1, observer={"joint_angle": 1e-5})
    a = run_scenario(scenario, tmp_path / "a", seed=5, log=False, figures=False, progress=False)
    b = run_scenario(scenario, tmp_path / "b", seed=5, log=False, figures=False, progress=False)
    c = run_scenario(scenario, tmp_path / "c", seed=6, log=False, figures=False, progress=False)
    drop = ("wall_time_s", "real_time_factor")
    strip = lambda m: {k: v for k, v in m.items() if k not in drop}  # noqa: E731
    assert strip(a) == strip(b)
    assert strip(a)["rms_position_error_m"] != strip(c)["rms_position_error_m"]


def test_a_diverging_run_stops_and_keeps_its_recording(tmp_path):
    """Lambda * dt = 5 with torque limits out of the way makes the discrete loop unstable: the run
    must stop within a tick of the divergence and still leave metrics (status "diverged", with the
    time) and a readable recording."""
    base = load_scenario("paper")
    scenario = with_overrides(
        base,
        duration=1.0,
        gains={"lam": 5000.0, "gamma": 0.0, "layer_width": 1.0},
        params=base.params.replace(arms={"torque_limits": [1e9, 1e9, 1e9]}),
    )
    m = run_scenario(scenario, tmp_path, seed=0, progress=False)
    assert m["status"] == "diverged"
    assert 0.0 <= m["diverged_at_s"] < 1.0
    assert m["n_ticks"] == int(round(m["diverged_at_s"] / 1e-3)) + 1
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["status"] == "diverged" and on_disk["reason"]
    import rerun.chunk as chunk

    paths = set(chunk.RrdReader(str(tmp_path / "run.rrd")).store().schema().entity_paths())
    assert {"/world/beam/plant", "/series/position/p_ox"} <= paths


def cooparm(*args):
    return subprocess.run([sys.executable, "-m", "cooparm_mj.cli", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--scenario", "nope"], "scenario 'nope'"),
        (["--controller", "lqr", "--duration", "0.01"], "controller 'lqr'"),
        (["--duration", "-1"], "--duration"),
    ],
)
def test_bad_run_arguments_are_one_line_and_status_2(args, needle, tmp_path):
    res = cooparm("run", "--out", str(tmp_path), "--no-log", *args)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0]


def test_control_rate_must_divide_the_physics_step(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        'preset = "paper"\ncontrol_rate = 1500.0\n[trajectory]\nkind = "quintic"\n'
        "start = [0.0, 2.0, 0.0]\ngoal = [0.1, 2.0, 0.0]\nduration = 1.0\n"
    )
    res = cooparm("run", "--scenario", str(path), "--out", str(tmp_path / "o"), "--no-log")
    assert res.returncode == 2 and "not a multiple of the physics timestep" in res.stderr


def test_trajectory_out_of_reach_is_refused(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        'preset = "paper"\n[trajectory]\nkind = "quintic"\nstart = [0.0, 2.0, 0.0]\n'
        "goal = [0.0, 3.5, 0.0]\nduration = 1.0\n"
    )
    res = cooparm("run", "--scenario", str(path), "--out", str(tmp_path / "o"), "--no-log")
    assert res.returncode == 2 and "out of reach" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_unwritable_output_folder_is_refused(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ConfigError, match="cannot be written"):
        run_scenario(with_overrides(load_scenario("paper"), duration=0.01), blocker / "sub", log=False)


def test_recording_uses_the_loops_model_with_another_basis(tmp_path):
    """`cooparm run` with logging on and a model basis other than the default (8 knot intervals: 7
    flexible coordinates instead of 11): the recorder draws the model's beam with the loop's own
    model, so the run completes and records the model's shape."""
    path = tmp_path / "s.toml"
    from cooparm_mj import configs

    paper = configs.shipped("scenarios", "paper.toml").read_text()
    path.write_text(paper.replace("duration = 6.0", "duration = 0.1") + "\n[model]\nn_knot_intervals = 8\n")
    res = cooparm("run", "--scenario", str(path), "--out", str(tmp_path / "out"))
    assert res.returncode == 0, res.stderr
    import rerun.chunk as chunk

    paths = set(chunk.RrdReader(str(tmp_path / "out" / "run.rrd")).store().schema().entity_paths())
    assert {"/world/beam/model", "/magnified/model", "/series/q_f/3"} <= paths
    ts = np.load(tmp_path / "out" / "timeseries.npz")
    assert ts["q_f"].shape[1] == 7


def test_a_video_runs_folder_can_be_run_into_again(tmp_path):
    """``run.mp4`` is a file of a run (``--video``): its folder is an earlier run's, replaced whole."""
    from cooparm_mj.closedloop.run import RUN_FILES, check_out

    out = tmp_path / "run"
    out.mkdir()
    for name in RUN_FILES:
        (out / name).write_bytes(b"")
    assert "run.mp4" in RUN_FILES
    check_out(out)
