#!/usr/bin/env python3
"""Set everything up in ./.venv (only python3 needed), then run the main job or the tests.

    python3 scripts/quickstart.py run [--out DIR] [RUN ARGS]   # the main job: the paper scenario (cooparm run)
    python3 scripts/quickstart.py test [PYTEST ARGS]            # the whole test suite
    python3 scripts/quickstart.py docs                          # the documentation site into site/

Set-up is idempotent: the virtual environment is created once, and the project is installed into it
(editable) with the exact versions of ``requirements.lock`` each time, which is quick when nothing
changed. ``run`` installs what running needs; ``test`` adds the extras ``dev`` (pytest, ruff),
``ray`` (the tests exercise the Ray backend of ``cooparm sweep``), ``rl`` (the Gymnasium adapter's
``check_env`` test) and ``video`` (the MP4 test); ``docs`` installs the extra ``docs`` (MkDocs,
mkdocstrings) and builds the site from ``docs/`` and ``mkdocs.yml`` into ``site/`` with
``mkdocs build --strict``, so that any warning fails it. The lock also pins the build
backend (setuptools), through ``PIP_CONSTRAINT``. ``scripts/lock.py`` regenerates the lock.
"""

from __future__ import annotations

import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv"
LOCK = ROOT / "requirements.lock"


def bin_dir(env: Path) -> Path:
    return env / ("Scripts" if os.name == "nt" else "bin")


def make_venv(env: Path) -> Path:
    """Create the virtual environment ``env`` unless it exists; returns its Python."""
    python = bin_dir(env) / "python"
    if not python.exists():
        print(f"creating {env}", flush=True)
        venv.EnvBuilder(with_pip=True).create(env)
    return python


def pip_install(python: Path, *requirements: str, lock: Path | None = LOCK) -> None:
    """``pip install`` into the environment of ``python``, constrained to ``lock`` (None: the newest
    versions that pyproject.toml allows). The constraint reaches build environments too."""
    env = {**os.environ}
    if lock is not None:
        env["PIP_CONSTRAINT"] = str(lock)
    cmd = [str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", *requirements]
    subprocess.run(cmd, check=True, env=env)


def setup(extras: str = "") -> Path:
    """The project (editable, with ``extras``) in ./.venv at the locked versions; returns its bin/."""
    python = make_venv(VENV)
    pip_install(python, "-e", f"{ROOT}[{extras}]" if extras else str(ROOT))
    return bin_dir(VENV)


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in ("run", "test", "docs"):
        print(__doc__)
        return 2
    if argv[0] == "docs":
        if argv[1:]:
            print(f"quickstart.py docs: takes no arguments, got {' '.join(argv[1:])}", file=sys.stderr)
            return 2
        bindir = setup("docs")
        mkdocs = [str(bindir / "mkdocs"), "build", "--strict", "--site-dir", str(ROOT / "site")]
        return subprocess.call(mkdocs, cwd=ROOT, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    bindir = setup("dev,ray,rl,video" if argv[0] == "test" else "")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    if argv[0] == "test":
        return subprocess.call([str(bindir / "python"), "-m", "pytest", *argv[1:]], cwd=ROOT, env=env)
    out = "runs/paper"
    rest = argv[1:]
    if "--out" in rest:
        i = rest.index("--out")
        if i + 1 == len(rest):
            print("quickstart.py run: --out needs a folder", file=sys.stderr)
            return 2
        out = rest[i + 1]
        rest = rest[:i] + rest[i + 2 :]
    return subprocess.call([str(bindir / "cooparm"), "run", "--out", out, *rest], cwd=ROOT, env=env)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
