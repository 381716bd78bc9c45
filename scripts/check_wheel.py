#!/usr/bin/env python3
"""Build the wheel, install it into a clean venv outside the checkout, and use it from elsewhere.

    python3 scripts/check_wheel.py [--keep DIR]

Checks, each a failure with a one-line reason: the wheel carries the MJCF sources (``cooparm_mj/models``),
the presets and the scenarios; installed at the locked versions into a new venv, ``cooparm`` imports
from that venv (not from this checkout) and, run from an empty directory, ``cooparm --version``
names the wheel's version, ``cooparm verify`` exits 0 and a 0.5 s ``cooparm run`` of the paper
scenario writes every artefact with a status of a run that went to its end ("ok", or
"torque_saturated": the paper scenario's designed gain clips the shoulders on its first ticks).
CI runs this after the tests.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from quickstart import LOCK, ROOT, bin_dir, make_venv, pip_install

REQUIRED = (
    "cooparm_mj/models/arms.xml",
    "cooparm_mj/models/cooparm_paper.xml",
    "cooparm_mj/configs/plants/paper.toml",
    "cooparm_mj/configs/plants/steel_beam.toml",
    "cooparm_mj/configs/scenarios/paper.toml",
    "cooparm_mj/configs/experiments/mismatch_cases.toml",
    "cooparm_mj/configs/experiments/mismatch_table.toml",
    "cooparm_mj/configs/experiments/benchmark_v1.toml",
    "cooparm_mj/configs/experiments/sweep_workspace.toml",
)
ARTEFACTS = ("run.rrd", "metrics.json", "timeseries.npz", "config.toml", "tracking.png", "flex_rates.png")


def check(ok: bool, what: str) -> None:
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        raise SystemExit(1)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep", type=Path, help="work in DIR and keep it (default: a temporary folder)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="cooparm-wheel-") as tmp:
        work = args.keep or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        dist = work / "dist"
        env = {**os.environ, "PIP_CONSTRAINT": str(LOCK)}
        subprocess.run(
            [sys.executable, "-m", "pip", "wheel", "--quiet", "--disable-pip-version-check", "--no-deps"]
            + ["-w", str(dist), str(ROOT)],
            check=True,
            env=env,
        )
        (wheel,) = dist.glob("cooparm-*.whl")
        names = set(zipfile.ZipFile(wheel).namelist())
        missing = [n for n in REQUIRED if n not in names]
        check(not missing, f"{wheel.name} carries the MJCF, presets and scenarios {missing or ''}")
        python = make_venv(work / "venv")
        pip_install(python, str(wheel))
        elsewhere = work / "elsewhere"
        elsewhere.mkdir(exist_ok=True)
        cooparm = str(bin_dir(work / "venv") / "cooparm")

        def run(*cmd: str) -> subprocess.CompletedProcess:
            clean = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PIP_CONSTRAINT")}
            clean["MPLBACKEND"] = "Agg"
            return subprocess.run(cmd, cwd=elsewhere, capture_output=True, text=True, env=clean)

        where = run(str(python), "-c", "import cooparm_mj; print(cooparm_mj.__file__)").stdout.strip()
        check(where.startswith(str(work / "venv")), f"cooparm_mj imports from the venv ({where})")
        version = wheel.name.split("-")[1]
        res = run(cooparm, "--version")
        check(res.stdout.strip() == f"cooparm {version}", f"cooparm --version: {res.stdout.strip()!r}")
        res = run(cooparm, "verify")
        check(res.returncode == 0, f"cooparm verify exits 0 (status {res.returncode}) {res.stderr.strip()[-300:]}")
        res = run(cooparm, "run", "--duration", "0.5", "--out", "run")
        check(res.returncode == 0, f"cooparm run --duration 0.5 exits 0 (status {res.returncode}) {res.stderr[-300:]}")
        made = [a for a in ARTEFACTS if not (elsewhere / "run" / a).exists()]
        check(not made, f"the run wrote {', '.join(ARTEFACTS)} {made or ''}")
        metrics = json.loads((elsewhere / "run" / "metrics.json").read_text())
        check(metrics["status"] in ("ok", "torque_saturated"), f"the run's status is {metrics['status']!r}")
        check(metrics["provenance"]["cooparm"] == version, "metrics.json records the wheel's version")
    print("wheel check passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
