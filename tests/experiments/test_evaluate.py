"""``cooparm evaluate`` on a tiny benchmark set: one row per pose x case x seed, no-gain cases said
per case instead of crashing, verdicts that agree with the rows, provenance and the set's identity,
a user's controller by file reference, bad input in one line."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from controllers.laws.registry import display_name
from cooparm_mj.cli import main
from cooparm_mj.experiments.evaluate import load_benchmark

ROOT = Path(__file__).resolve().parents[2]
TINY = """\
[benchmark]
name = "tiny"
version = "test"
scenario = "paper"
duration = 0.05
seeds = [0]
[pose]
centre = [0.0, 0.0, 0.0]
corner = [-0.3, -0.3, -0.5236]
[case.nominal]
"""
USER = f"{ROOT / 'examples' / 'my_controller.py'}:make"


@pytest.fixture(scope="module")
def evaluated(tmp_path_factory):
    d = tmp_path_factory.mktemp("evaluate")
    bench = d / "tiny.toml"
    bench.write_text(TINY)
    out = d / "out"
    argv = ["evaluate", "--benchmark", str(bench), "--out", str(out), "--workers", "2"]
    for c in ("smc-sat", "smc-torque", USER):
        argv += ["--controller", c]
    rc = main(argv)
    return rc, bench, json.loads((out / "evaluation.json").read_text()), (out / "evaluation.md").read_text()


def test_every_run_accounted_for_and_verdicts_agree(evaluated):
    rc, bench, record, md = evaluated
    assert record["benchmark"]["sha256"] == hashlib.sha256(bench.read_bytes()).hexdigest()
    assert record["benchmark"]["version"] == "test" and record["provenance"]["dependencies"]["mujoco"]
    for ctrl, entry in record["controllers"].items():
        rows = entry["runs"]
        assert sorted((r["pose"], r["case"], r["seed"]) for r in rows) == [
            ("centre", "nominal", 0),
            ("corner", "nominal", 0),
        ]
        met = sum(r["meets_bound"] for r in rows)
        assert entry["all"]["runs"] == 2 and entry["all"]["meets_bound"] == met
        assert (entry["verdict"] == "pass") == (met == 2)
        assert f"| {display_name(ctrl)} | {met} / 2 |" in md  # a reference by its factory's name
        assert f"## {ctrl}" in md  # and in full above its own tables
    # where C = B B_hat^-1 is indefinite the paper's law has no gain: said per case, with the reason
    sat = {r["pose"]: r for r in record["controllers"]["smc-sat"]["runs"]}
    assert sat["corner"]["status"] == "no_gain" and not sat["corner"]["meets_bound"]
    assert "C- = -" in sat["corner"]["reason"] and "beam pose" in sat["corner"]["reason"]
    assert sat["centre"]["status"] in ("ok", "torque_saturated")
    assert "No gain:\n- corner: no switching gain for layer 'vector'" in md
    # the torque-space law has a gain at both poses, and its own bound
    for r in record["controllers"]["smc-torque"]["runs"]:
        assert r["status"] in ("ok", "torque_saturated") and r["bound_from"].endswith("smc-torque")
        assert r["design"]["kind"] == "torque" and r["design"]["beta"] > 0
    # a user's law without a guarantee of its own is judged against the torque-space law's bound
    assert all(r["bound_from"] == "smc-torque" for r in record["controllers"][USER]["runs"])
    assert rc == (0 if all(e["verdict"] == "pass" for e in record["controllers"].values()) else 1) == 1


def test_default_benchmark_is_versioned_and_covers_the_workspace_box():
    b = load_benchmark()
    assert b.version == "1" and len(b.sha256) == 64
    offsets = set(b.poses.values())
    corners = {(sx * 0.3, sy * 0.3, st * 0.5236) for sx in (-1, 1) for sy in (-1, 1) for st in (-1, 1)}
    assert corners | {(0.0, 0.0, 0.0)} == offsets and "nominal" in b.cases


def test_bad_input_is_one_line(tmp_path, capsys):
    assert main(["evaluate", "--controller", "lqr", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("cooparm: error: controller 'lqr' is unknown") and "\n" not in err
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.replace("seeds = [0]", "seeds = [-1]"))
    assert main(["evaluate", "--benchmark", str(bad), "--out", str(tmp_path)]) == 2
    assert "benchmark.seeds = [-1]: expected a non-empty list" in capsys.readouterr().err


@pytest.mark.parametrize(
    "edit, needle",
    [
        (('scenario = "paper"', 'scenario = "nope"'), "scenario 'nope' is unknown"),
        (("seeds = [0]", "seeds = [0, 0]"), "expected each seed once"),
        (("duration = 0.05", "duration = 1e-200"), "scenario.duration = 1e-200"),
    ],
)
def test_a_benchmark_that_cannot_run_is_refused_before_any_task(edit, needle, tmp_path, capsys, monkeypatch):
    from cooparm_mj.experiments.sweep import local

    monkeypatch.setattr(local, "run_local", lambda *a, **k: pytest.fail("a task ran"))
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.replace(*edit))
    assert main(["evaluate", "--benchmark", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err
    assert not (tmp_path / "out").exists()


def test_a_controller_given_twice_is_refused(tmp_path, capsys):
    assert main(["evaluate", "--controller", "ct", "--controller", "ct", "--out", str(tmp_path / "o")]) == 2
    assert "--controller 'ct' is given twice" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_sigterm_stops_evaluate_and_leaves_no_run_folder(tmp_path):
    """SIGTERM once a run has started: status 143, one line, and no run folder anywhere (the runs'
    folders live under --out, not in the system's temporary folder)."""
    import signal
    import subprocess
    import sys
    import time

    bench = tmp_path / "long.toml"
    bench.write_text(TINY.replace("duration = 0.05", "duration = 3.0").replace("seeds = [0]", "seeds = [0, 1]"))
    out = tmp_path / "out"
    args = [sys.executable, "-m", "cooparm_mj.cli", "evaluate", "--benchmark", str(bench), "--out", str(out)]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300
        while not list(out.glob(".runs-in-progress/cooparm-sweep-*")):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err
    deadline = time.monotonic() + 60  # the workers notice their parent is gone and clean up
    while list(out.glob(".runs-in-progress")) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not (out / ".runs-in-progress").exists()
