"""Fault injection, sweeps: a table you can trust and nothing left behind.

Most tests run the sweep machinery on a synthetic task (no simulation: a row computed from the
task), so that they test the table, the resume and the summary, fast. The signal tests run the real
`cooparm sweep` in a subprocess and kill its main process (only it: its workers must notice)."""

from __future__ import annotations

import ipaddress
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from controllers.params import ConfigError
from cooparm_mj.experiments.sweep import WORK_DIR, load_sweep_config, run_sweep
from cooparm_mj.experiments.sweep import table as sweep_table

FAST = dict(samples=4, controllers=("smc-sat", "ct"), gains="scenario", duration=0.05)


def synthetic_task(task):
    """A row as a run would give it, from the task alone (deterministic, no plant)."""
    err = 1e-3 * (1 + task["index"]) * task["params"]["link_mass"]
    return {
        "index": task["index"],
        "controller": task["controller"],
        "seed": task["seed"],
        "params": task["params"],
        "status": "ok",
        "meets_bound": task["params"]["link_mass"] > 0.9,
        "reason": "",
        "metrics": {"rms_position_error_m": err, "rms_theta_error_rad": 2 * err},
        "timing": {},
    }


def failing_task(task):
    raise RuntimeError("no run today")


def _sweep(out, task_fn=synthetic_task, **overrides):
    cfg = load_sweep_config(**{**FAST, **overrides})
    return run_sweep(cfg, out, workers=2, task_fn=task_fn, plots=False, **({"resume": True} if out.exists() else {}))


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished synthetic sweep, to be copied."""
    out = tmp_path_factory.mktemp("sweep") / "s"
    _sweep(out)
    return out


def _lines(out: Path) -> list[str]:
    return (out / sweep_table.TABLE).read_text().splitlines()


def test_rows_carry_the_sweep_identity_and_version(tmp_path, monkeypatch):
    out = tmp_path / "s"
    _sweep(out)
    cfg = load_sweep_config(**FAST)
    ids = {json.loads(line)["sweep"] for line in _lines(out)}
    assert ids == {sweep_table.sweep_id(cfg.identity())}
    assert cfg.identity()["cooparm"] and json.loads((out / "sweep.json").read_text()) == cfg.identity()
    import cooparm_mj.provenance

    monkeypatch.setattr(cooparm_mj.provenance, "package_version", lambda: "9.9.9")
    assert sweep_table.sweep_id(cfg.identity()) not in ids  # another version is another sweep
    with pytest.raises(ConfigError, match='cooparm "0.2.0" there, "9.9.9" here|cooparm ".*" there, "9.9.9" here'):
        _sweep(out)


def test_resume_ignores_repeated_rows_with_a_warning(finished, tmp_path, capsys):
    out = tmp_path / "s"
    shutil.copytree(finished, out)
    lines = _lines(out)
    (out / sweep_table.TABLE).write_text("\n".join([*lines, lines[0], lines[3]]) + "\n")
    summary = _sweep(out)
    err = capsys.readouterr().err
    first = json.loads(lines[0])
    assert f"line 9 repeats sample {first['index']} / {first['controller']} of line 1: ignored" in err
    assert "line 10 repeats" in err
    assert all(e["runs"] == 4 for e in summary.values())  # counted once
    assert len(_lines(out)) == 10  # nothing was re-run


@pytest.mark.parametrize(
    "bad, needle",
    [
        ('{"foo": 1}', "line 3: index = None is not an integer >= 0"),
        ("42", "line 3: 42 is not a JSON object"),
        ("not json", "line 3: not JSON"),
        ('{"index": true, "controller": "ct", "status": "ok", "params": {}, "metrics": {}}', "line 3: index = True"),
        ('{"index": 1, "controller": "", "status": "ok", "params": {}, "metrics": {}}', "line 3: controller = ''"),
        ('{"index": 1, "controller": "ct", "status": "ok", "params": [], "metrics": {}}', "line 3: params = []"),
    ],
)
def test_a_malformed_line_is_reported_by_its_number(bad, needle, finished, tmp_path):
    out = tmp_path / "s"
    shutil.copytree(finished, out)
    lines = _lines(out)
    (out / sweep_table.TABLE).write_text("\n".join([*lines[:2], bad, *lines[2:]]) + "\n")
    with pytest.raises(ConfigError, match=re.escape(f"runs.jsonl' {needle}")):
        _sweep(out)


def test_resume_refuses_a_table_of_another_sweep(finished, tmp_path):
    """Rows of seed 0 are not a --seed 7 sweep: refused by sweep.json (naming what differs) and,
    without it, by the identity every row carries; sweep.json is not rewritten."""
    out = tmp_path / "s"
    shutil.copytree(finished, out)
    meta = (out / "sweep.json").read_text()
    with pytest.raises(ConfigError, match="describes another sweep \\(seed 0 there, 7 here\\)"):
        _sweep(out, seed=7)
    assert (out / "sweep.json").read_text() == meta
    (out / "sweep.json").unlink()
    with pytest.raises(ConfigError, match="line 1 belongs to another sweep"):
        _sweep(out, seed=7)
    with pytest.raises(ConfigError, match="already holds a sweep table: expected --resume"):
        run_sweep(load_sweep_config(**FAST), out, task_fn=synthetic_task, plots=False)


def test_the_summary_covers_exactly_the_requested_sweep(tmp_path):
    out = tmp_path / "s"
    full = _sweep(out)
    assert all(e["runs"] == 4 for e in full.values())
    assert all(e["runs"] == 2 for e in _sweep(out, samples=2).values())
    only_ct = _sweep(out, controllers=("ct",))
    assert set(only_ct) == {"ct"} and only_ct["ct"] == full["ct"]
    record = json.loads((out / "summary.json").read_text())
    assert record["sweep"]["controllers"] == ["ct"] and record["sweep"]["samples"] == 4
    more = _sweep(out, samples=6)  # extends the same sweep: only the new samples run
    assert all(e["runs"] == 6 for e in more.values()) and len(_lines(out)) == 12


def test_an_all_failed_sweep_still_writes_its_summary_and_figures(tmp_path):
    out = tmp_path / "s"
    cfg = load_sweep_config(**FAST)
    summary = run_sweep(cfg, out, workers=2, task_fn=failing_task, plots=True)
    assert all(e["failed"] == e["runs"] == 4 and e["meets_bound"] == 0 for e in summary.values())
    assert json.loads((out / "summary.json").read_text())["controllers"] == summary
    assert sorted(p.name for p in out.glob("error_vs_*.png")) == [f"error_vs_{p}.png" for p in sorted(cfg.space.ranges)]
    assert not (out / WORK_DIR).exists()


def _descendants(pid: int):
    psutil = pytest.importorskip("psutil")
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.Error:
        return []


@pytest.mark.parametrize(
    "backend, sig",
    [
        ("local", signal.SIGKILL),
        ("local", signal.SIGTERM),
        pytest.param("ray", signal.SIGKILL, marks=pytest.mark.slow),
    ],
)
def test_a_killed_sweep_leaves_no_process_or_folder_and_resumes(backend, sig, tmp_path):
    """Only the sweep's main process is signalled (not its process group): its workers and
    multiprocessing's resource tracker (or the Ray cluster it started, agents included) must go by
    themselves, with the runs' folders; --resume then completes the table, each run once."""
    psutil = pytest.importorskip("psutil")
    if backend == "ray":
        pytest.importorskip("ray")
    out = tmp_path / "s"
    args = [sys.executable, "-m", "cooparm_mj.cli", "sweep", "--samples", "3", "--duration", "0.05", "--workers", "2"]
    args += ["--controllers", "smc-sat,ct", "--backend", backend, "--out", str(out), "--quiet"]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    seen: dict[int, object] = {}
    deadline = time.monotonic() + 240
    while proc.poll() is None and time.monotonic() < deadline:
        seen.update({p.pid: p for p in _descendants(proc.pid)})
        if (out / sweep_table.TABLE).exists() and len(_lines(out)) >= 1 and (out / WORK_DIR).exists():
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep finished before it could be signalled"
    seen.update({p.pid: p for p in _descendants(proc.pid)})
    assert len(seen) >= 3, seen  # two workers and the resource tracker, or Ray's processes
    os.kill(proc.pid, sig)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == (-signal.SIGKILL if sig == signal.SIGKILL else 128 + sig), stderr
    assert "Traceback" not in stderr
    gone_by = time.monotonic() + 15
    alive = list(seen.values())
    while alive and time.monotonic() < gone_by:
        alive = [p for p in alive if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
        time.sleep(0.1)
    assert not alive, alive
    assert not (out / WORK_DIR).exists()
    done = len(_lines(out))
    assert 1 <= done < 6
    res = subprocess.run([*args, "--resume"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    keys = [sweep_table.key(json.loads(line)) for line in _lines(out)]
    assert sorted(keys) == [(i, c) for i in range(3) for c in ("ct", "smc-sat")]


@pytest.mark.slow
def test_a_ray_cluster_the_sweep_starts_listens_on_loopback_only(tmp_path):
    """Every listening socket of every process under the sweep (GCS, raylet, workers, agents) is
    bound to a loopback address, not to the machine's address or to all interfaces."""
    pytest.importorskip("ray")
    psutil = pytest.importorskip("psutil")
    args = [sys.executable, "-m", "cooparm_mj.cli", "sweep", "--backend", "ray", "--samples", "1"]
    args += ["--duration", "0.05", "--controllers", "ct", "--out", str(tmp_path / "s"), "--quiet"]
    log = tmp_path / "stderr.txt"
    with log.open("w") as stderr:
        proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=stderr)
    bound: set[str] = set()
    while proc.poll() is None:
        pids = {p.pid for p in _descendants(proc.pid)} | {proc.pid}
        try:
            bound |= {c.laddr.ip for c in psutil.net_connections("inet") if c.status == "LISTEN" and c.pid in pids}
        except psutil.Error:
            pass
        time.sleep(0.2)
    assert proc.returncode == 0, log.read_text()
    assert bound, "no listening socket was seen"
    for ip in bound:
        addr = ipaddress.ip_address(ip)
        addr = getattr(addr, "ipv4_mapped", None) or addr
        assert addr.is_loopback, bound
