"""The sweep machinery: resume after interruption, crashing/hanging tasks, bad input, backends agree."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from controllers.params import ConfigError
from cooparm_mj.experiments.sweep import load_sweep_config, run_local, run_sweep, run_task
from cooparm_mj.experiments.sweep import local as sweep_local
from cooparm_mj.experiments.sweep import table as sweep_table

TINY = dict(samples=3, duration=0.05, controllers=("smc-sat", "ct"))
# the tests that start a Ray cluster run in one pytest-xdist worker, one cluster at a time (docs/testing.md)
RAY_GROUP = pytest.mark.xdist_group("ray")


def _rows(out):
    rows = sorted(sweep_table.read_rows(out / sweep_table.TABLE), key=sweep_table.key)
    return [{k: v for k, v in r.items() if k not in ("timing", "checksum")} for r in rows]  # the checksum covers timing


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("full")
    run_sweep(load_sweep_config(**TINY), out, workers=2, plots=False)
    return out


def test_a_sweep_writes_one_row_per_run_and_a_summary(uninterrupted):
    rows = _rows(uninterrupted)
    assert [sweep_table.key(r) for r in rows] == [(i, c) for i in range(3) for c in ("ct", "smc-sat")]
    record = json.loads((uninterrupted / "summary.json").read_text())
    summary = record["controllers"]
    assert record["provenance"]["dependencies"]["mujoco"] and "ray" in record["provenance"]["dependencies"]
    assert set(summary) == {"smc-sat", "ct"} and all(e["runs"] == 3 for e in summary.values())
    assert all(r["status"] in ("ok", "torque_saturated") for r in rows)


@pytest.mark.slow
def test_resume_after_interruption_gives_the_same_table(uninterrupted, tmp_path):
    """Interrupted after two rows and in the middle of writing the third (torn line), then resumed.
    The sweep's folder starts as a copy of the uninterrupted one (the same sweep, already run: a
    fresh run's rows equal it, test_killing_the_sweep_and_resuming_gives_the_same_table)."""
    cfg = load_sweep_config(**TINY)
    shutil.copytree(uninterrupted, tmp_path, dirs_exist_ok=True)
    table = tmp_path / sweep_table.TABLE
    lines = table.read_text().splitlines(keepends=True)
    table.write_text("".join(lines[:2]) + lines[2][:40])
    with pytest.raises(ConfigError, match="--resume"):
        run_sweep(cfg, tmp_path, workers=2, plots=False)
    run_sweep(cfg, tmp_path, workers=2, resume=True, plots=False)
    assert _rows(tmp_path) == _rows(uninterrupted)


def faulty_task(task):
    """A worker that dies (sample 1, ct), raises (sample 2, smc-sat) or hangs (sample 0, ct)."""
    i, c = task["index"], task["controller"]
    if (i, c) == (1, "ct"):
        os._exit(3)
    if (i, c) == (2, "smc-sat"):
        raise RuntimeError("boom")
    if (i, c) == (0, "ct"):
        time.sleep(120)
    return run_task(task)


class SlowToStart:
    """A task function whose worker takes ``delay`` s to start (unpickling it sleeps, as slow imports
    would); each task then returns its own row at once."""

    def __init__(self, delay):
        self.delay = delay

    def __setstate__(self, state):
        self.__dict__.update(state)
        time.sleep(self.delay)

    def __call__(self, task):
        return {**task, "status": "ok"}


def test_a_local_task_s_timeout_counts_from_its_start_not_its_worker_s(monkeypatch):
    """A worker's start-up is not its task's time (1 s to start, a timeout of 0.5 s: the row is there);
    a worker that never starts its task costs that row after START_TIMEOUT_S."""
    rows = []
    run_local([{"index": 0}], workers=1, timeout=0.5, emit=rows.append, task_fn=SlowToStart(1.0))
    assert rows == [{"index": 0, "status": "ok"}]
    monkeypatch.setattr(sweep_local, "START_TIMEOUT_S", 1.0)
    task = {"index": 1, "controller": "ct", "seed": 0, "params": {}}
    rows = []
    run_local([task], workers=1, timeout=0.5, emit=rows.append, task_fn=SlowToStart(60.0))
    reason = "timeout: the worker did not start the task within 1 s"
    assert [(r["status"], r["reason"]) for r in rows] == [("failed", reason)]


def test_the_summary_says_where_in_the_space_runs_miss_their_bound():
    """Rows that miss exactly when the model's link masses are below 0.6 (and whatever the payload):
    the miss shows up in the first slices of link_mass only, with its extent, and spreads evenly
    over the payload; a controller that never misses says so."""
    points = [(m, load) for m in (0.35, 0.45, 0.55, 0.65, 0.9, 1.2, 1.6) for load in (0.1, 1.4)]
    rows = [
        {
            "index": i,
            "controller": ctrl,
            "params": {"link_mass": m, "payload": load, "beam_EI": 1.0},
            "status": "ok",
            "meets_bound": m >= 0.6 if ctrl == "a" else True,
            "metrics": {},
        }
        for i, (m, load) in enumerate(points)
        for ctrl in ("a", "b")
    ]
    summary = sweep_table.summarise(rows, ranges={"link_mass": (0.3, 1.7), "payload": (0.0, 1.5)})
    mass, load = summary["a"]["where"]["link_mass"], summary["a"]["where"]["payload"]
    assert mass["edges"] == pytest.approx([0.3, 0.58, 0.86, 1.14, 1.42, 1.7])
    assert mass["runs"] == [6, 2, 2, 2, 2] and mass["meets_bound"] == [0, 2, 2, 2, 2]
    assert (mass["miss_min"], mass["miss_max"]) == (0.35, 0.55)
    assert load["runs"] == [7, 0, 0, 0, 7] and load["meets_bound"] == [4, 0, 0, 0, 4]
    assert summary["b"]["where"]["link_mass"]["miss_min"] is None
    # without ranges: the parameters that vary over the rows, over the range they span
    assert set(sweep_table.summarise(rows)["a"]["where"]) == {"link_mass", "payload"}
    fixed = sweep_table.summarise(rows, ranges={"beam_EI": (1.0, 1.0)})["a"]["where"]["beam_EI"]
    assert (fixed["edges"], fixed["runs"], fixed["meets_bound"]) == ([1.0, 1.0], [14], [8])
    text = sweep_table.format_summary(summary)
    assert "0/6 2/2 2/2 2/2 2/2  (misses at 0.35 to 0.55)" in text and "(no miss)" in text


@pytest.mark.parametrize("backend", ["local", pytest.param("ray", marks=[pytest.mark.slow, RAY_GROUP])])
def test_crashing_and_hanging_tasks_cost_one_row_each(backend, tmp_path, monkeypatch):
    if backend == "ray":
        pytest.importorskip("ray")
        # the cluster's workers import faulty_task from this module (a spawn pool inherits sys.path)
        path = [str(Path(__file__).resolve().parent), os.environ.get("PYTHONPATH", "")]
        monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, path)))
    # the timeout counts from the task's start in its worker (not the worker's start-up): an honest
    # TINY task took at most 2.6 s from its start on this 2-core machine, two sweeps of two workers at
    # once beside two busy processes (load average 2.5); 10 s is about 4 times that, and ends the 120 s
    # hang long before it would
    cfg = load_sweep_config(**TINY, timeout_s=10.0)
    summary = run_sweep(cfg, tmp_path, backend=backend, workers=2, task_fn=faulty_task, plots=False)
    rows = {sweep_table.key(r): r for r in _rows(tmp_path)}
    assert len(rows) == 6
    failed = {k: r["reason"] for k, r in rows.items() if r["status"] == "failed"}
    assert set(failed) == {(1, "ct"), (2, "smc-sat"), (0, "ct")}, failed
    assert "died" in failed[(1, "ct")]
    assert failed[(2, "smc-sat")] == "RuntimeError: boom"
    assert "timeout" in failed[(0, "ct")]
    assert summary["ct"]["failed"] == 2 and summary["smc-sat"]["failed"] == 1


@pytest.mark.parametrize(
    "kwargs,needle",
    [
        (dict(samples=0), "sweep.samples"),
        (dict(controllers=("lqr",)), "controller 'lqr'"),
        (dict(duration=-1.0), "sweep.duration"),
    ],
)
def test_bad_sweep_settings(kwargs, needle):
    with pytest.raises(ConfigError, match=needle):
        load_sweep_config(**kwargs)


@pytest.mark.parametrize(
    "ranges,needle",
    [
        ("masss = [0.7, 1.3]", "unknown mismatch parameter ranges.masss"),
        ("link_mass = [-0.5, 1.3]", "ranges.link_mass = -0.5: expected a positive scale factor"),
        ("beam_EI = [1.3, 0.7]", "ranges.beam_EI = [1.3, 0.7]: expected low <= high"),
    ],
)
def test_bad_sweep_file_is_one_line_and_status_2(ranges, needle, tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text(f"[sweep]\nsamples = 2\n[ranges]\n{ranges}\n")
    res = subprocess.run(
        [sys.executable, "-m", "cooparm_mj.cli", "sweep", "--sweep", str(cfg), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], lines


def test_unreachable_ray_address_fails_before_any_work(tmp_path):
    pytest.importorskip("ray")
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "cooparm_mj.cli",
            "sweep",
            "--backend",
            "ray",
            "--address",
            "127.0.0.1:9",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1 and "--address" in res.stderr
    assert not (tmp_path / "o").exists()


@RAY_GROUP  # not slow: the lower-bounds leg (-m 'not slow') starts this one Ray cluster at ray's bound
def test_ray_and_local_give_identical_rows(uninterrupted, tmp_path):
    pytest.importorskip("ray")
    run_sweep(load_sweep_config(**TINY), tmp_path, backend="ray", workers=2, plots=False)
    assert _rows(tmp_path) == _rows(uninterrupted)


@pytest.mark.slow
@RAY_GROUP
def test_a_ray_sweep_leaves_no_process_of_the_cluster_it_started(tmp_path, monkeypatch):
    """Every process under the sweep when it stops its own cluster (GCS, raylet, dashboard, agents,
    workers) has exited when run_sweep returns."""
    pytest.importorskip("ray")
    psutil = pytest.importorskip("psutil")
    from cooparm_mj.experiments.sweep import ray_backend

    before = {p.pid for p in psutil.Process().children(recursive=True)}  # e.g. multiprocessing's tracker
    seen = []
    stop = ray_backend._stop_ray

    def spy(how):
        seen.extend(p for p in psutil.Process().children(recursive=True) if p.pid not in before)
        stop(how)

    monkeypatch.setattr(ray_backend, "_stop_ray", spy)
    cfg = load_sweep_config(samples=1, duration=0.05, controllers=("smc-sat",))
    run_sweep(cfg, tmp_path, backend="ray", workers=2, plots=False)
    assert len(seen) >= 5, seen
    alive = [p for p in seen if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    assert not alive, alive


_CLUSTER = """
import sys
import ray
from cooparm_mj.experiments.sweep.ray_backend import _start_ray, _stop_ray
how = _start_ray(None, 2)
print(ray.get_runtime_context().gcs_address, flush=True)
sys.stdin.read()
_stop_ray(how)
"""


@pytest.mark.slow
@RAY_GROUP
def test_joining_a_running_cluster(uninterrupted, tmp_path):
    """`--address` of a running cluster (with token authentication): the rows equal the local pool's;
    without the token mode set, status 2 and a last line saying what to set, no traceback."""
    ray = pytest.importorskip("ray")

    env = {**os.environ, "RAY_AUTH_MODE": "token"}
    cluster = subprocess.Popen(
        [sys.executable, "-c", _CLUSTER], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env
    )
    try:
        address = cluster.stdout.readline().strip()
        assert address, "the cluster did not start"
        args = [
            sys.executable,
            "-m",
            "cooparm_mj.cli",
            "sweep",
            "--backend",
            "ray",
            "--address",
            address,
            "--quiet",
        ]
        args += ["--samples", "3", "--duration", "0.05", "--controllers", "smc-sat,ct"]
        run = dict(env=env, capture_output=True, text=True, timeout=300)
        res = subprocess.run([*args, "--out", str(tmp_path / "a")], **run)
        assert res.returncode == 0, res.stderr
        assert _rows(tmp_path / "a") == _rows(uninterrupted)
        if tuple(int(x) for x in ray.__version__.split(".")[:2]) < (2, 60):
            return  # a Ray before token authentication became the default
        env["RAY_AUTH_MODE"] = "disabled"  # Ray then retries for about 20 s before it gives up
        res = subprocess.run([*args, "--out", str(tmp_path / "b")], **run)
        last = res.stderr.strip().splitlines()[-1]  # after Ray's own log lines about the refused connection
        assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
        assert last.startswith("cooparm: error: --address") and "RAY_AUTH_MODE=token" in last, last
    finally:
        cluster.stdin.close()
        cluster.wait(timeout=60)
        cluster.stdout.close()


@pytest.mark.slow
def test_killing_the_sweep_and_resuming_gives_the_same_table(uninterrupted, tmp_path):
    """A real interruption: the `cooparm sweep` process group is killed (SIGKILL) once some rows are
    on disk, then `--resume` finishes it; the table equals the uninterrupted one."""
    import signal

    args = [
        sys.executable,
        "-m",
        "cooparm_mj.cli",
        "sweep",
        "--samples",
        "3",
        "--duration",
        "0.05",
        "--controllers",
        "smc-sat,ct",
        "--workers",
        "2",
        "--out",
        str(tmp_path),
        "--quiet",
    ]
    table = tmp_path / sweep_table.TABLE
    proc = subprocess.Popen(args, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if table.exists() and len(table.read_text().splitlines()) >= 2:
            break
        time.sleep(0.05)
    killed = proc.poll() is None
    if killed:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    assert killed, "the sweep finished before it could be interrupted"
    assert len(_rows(tmp_path)) < 6
    res = subprocess.run([*args, "--resume"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert _rows(tmp_path) == _rows(uninterrupted)
