#!/usr/bin/env python3
"""Set everything up in ./.venv (only python3 needed), then run the main job or the tests.

    python3 scripts/quickstart.py run [--out DIR]   # the main job: the paper scenario (cooparm run)
    python3 scripts/quickstart.py test [PYTEST ARGS] # the whole test suite

Set-up is idempotent: the virtual environment is created once, and the project (with its test
extras) is installed into it from pyproject.toml each time, which is quick when nothing changed.
"""

from __future__ import annotations

import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")


def setup(extras: str = "dev") -> None:
    if not (BIN / "python").exists():
        print(f"creating {VENV}", flush=True)
        venv.EnvBuilder(with_pip=True).create(VENV)
    subprocess.run(
        [
            str(BIN / "python"),
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "-e",
            f"{ROOT}[{extras}]",
        ],
        check=True,
    )


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in ("run", "test"):
        print(__doc__)
        return 2
    # the tests also exercise the optional Ray backend of `cooparm sweep`
    setup("dev,ray" if argv[0] == "test" else "dev")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    if argv[0] == "test":
        return subprocess.call([str(BIN / "python"), "-m", "pytest", *argv[1:]], cwd=ROOT, env=env)
    out = "runs/paper"
    rest = argv[1:]
    if "--out" in rest:
        i = rest.index("--out")
        out = rest[i + 1]
        rest = rest[:i] + rest[i + 2 :]
    return subprocess.call([str(BIN / "cooparm"), "run", "--out", out, *rest], cwd=ROOT, env=env)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
