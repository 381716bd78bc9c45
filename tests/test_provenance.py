"""Every result says where it came from: `cooparm --version`, and the provenance record in
metrics.json, summary.json and `cooparm bench --json`."""

import json
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

from cooparm_mj.provenance import DEPENDENCIES, git_commit, provenance

ROOT = Path(__file__).resolve().parents[1]


def test_version_flag_prints_the_installed_version():
    res = subprocess.run([sys.executable, "-m", "cooparm_mj.cli", "--version"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == f"cooparm {metadata.version('cooparm')}"


def test_provenance_names_the_installed_versions():
    record = provenance(extra=("ray",))
    assert record["cooparm"] == metadata.version("cooparm")
    assert set(record["dependencies"]) == {*DEPENDENCIES, "ray"}
    for name in DEPENDENCIES:  # all installed: the project depends on them
        assert record["dependencies"][name] == metadata.version(name)
    json.dumps(record)  # a plain JSON record


@pytest.mark.skipif(not (ROOT / ".git").exists(), reason="not run from a git checkout")
def test_git_commit_is_the_checkout_head():
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True)
    record = git_commit()
    assert record is not None and record["commit"] == head.stdout.strip()
    assert isinstance(record["dirty"], bool)


def test_no_checkout_no_commit(tmp_path):
    assert git_commit(tmp_path) is None


def test_bench_json_carries_provenance():
    res = subprocess.run(
        [sys.executable, "-m", "cooparm_mj.cli", "bench", "--quick", "--only", "model", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["provenance"]["cooparm"] == metadata.version("cooparm") and out["rows"]
