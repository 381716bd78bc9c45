#!/usr/bin/env python3
"""Set everything up in ./.venv (only python3 needed), then run the main job or the tests.

    python3 scripts/quickstart.py run [--extras a,b] [--out DIR] [RUN ARGS]   # the paper scenario (cooparm run)
    python3 scripts/quickstart.py test [PYTEST ARGS]                           # the whole test suite
    python3 scripts/quickstart.py docs                                         # the documentation site into site/

Set-up is idempotent: the virtual environment is created once, and the project is installed into it
(editable) with the exact versions of ``requirements.lock`` each time, which is quick when nothing
changed. Each step prints one line (and pip's own progress). ``run`` installs what running needs,
plus the extras ``--extras`` names (e.g. ``--extras video`` for ``cooparm run --video``), at the
locked versions; ``test`` adds the extras ``dev`` (pytest, ruff),
``ray`` (the tests exercise the Ray backend of ``cooparm sweep``), ``rl`` (the Gymnasium adapter's
``check_env`` test), ``video`` (the MP4 test) and ``learn`` (stable-baselines3: the learning
example's smoke run and the stable-baselines3 vector environment); ``test`` runs pytest on every core
(``-n auto``, pytest-xdist; ``-n 0`` runs it in one process, as with ``--pdb``)
and lists the 25 slowest tests at the end (``--durations=25``), unless PYTEST ARGS set those
themselves (docs/testing.md). ``docs`` installs the extra ``docs`` (MkDocs,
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


def pip_install(python: Path, *requirements: str, lock: Path | None = LOCK, quiet: bool = False) -> None:
    """``pip install`` into the environment of ``python``, constrained to ``lock`` (None: the newest
    versions that pyproject.toml allows). The constraint reaches build environments too. Without
    ``quiet`` pip shows what it installs (one line per package, a bar per download)."""
    env = {**os.environ}
    if lock is not None:
        env["PIP_CONSTRAINT"] = str(lock)
    flags = ["--quiet"] if quiet else ["--progress-bar", "on" if sys.stdout.isatty() else "off"]
    cmd = [str(python), "-m", "pip", "install", *flags, "--disable-pip-version-check", *requirements]
    subprocess.run(cmd, check=True, env=env)


def setup(extras: str = "") -> Path:
    """The project (editable, with ``extras``) in ./.venv at the locked versions; returns its bin/."""
    python = make_venv(VENV)
    what = f" with the extras {extras}" if extras else ""
    print(f"installing the project{what} into {VENV} at the versions of {LOCK.name}", flush=True)
    pip_install(python, "-e", f"{ROOT}[{extras}]" if extras else str(ROOT))
    print("set-up done", flush=True)
    return bin_dir(VENV)


def known_extras() -> list[str]:
    """The optional-dependency groups pyproject.toml declares."""
    import tomllib

    return sorted(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"])


def _take(rest: list[str], flag: str) -> tuple[str | None, list[str]]:
    """The value of ``flag`` in ``rest`` and ``rest`` without them (SystemExit 2 when it has none)."""
    if flag not in rest:
        return None, rest
    i = rest.index(flag)
    if i + 1 == len(rest):
        print(f"quickstart.py run: {flag} needs a value", file=sys.stderr)
        raise SystemExit(2)
    return rest[i + 1], rest[:i] + rest[i + 2 :]


def test_args(args: list[str]) -> list[str]:
    """pytest's arguments for ``quickstart.py test ARGS``: ``-n auto`` (one pytest-xdist worker per
    core) unless ``args`` choose the workers or debug (``-n``, ``--numprocesses``, or ``--pdb`` and
    ``--trace``, which xdist refuses), and ``--durations=25`` unless they set ``--durations``; then
    ``args``."""
    flags = {a.split("=", 1)[0] for a in args}
    chose_workers = bool(flags & {"-n", "--numprocesses", "--pdb", "--trace"})
    chose_workers = chose_workers or any(a.startswith("-n") and a[2:].isdigit() for a in args)
    extra = [] if chose_workers else ["-n", "auto"]
    return [*extra, *([] if "--durations" in flags else ["--durations=25"]), *args]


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
    env = {**os.environ, "MPLBACKEND": "Agg"}
    if argv[0] == "test":
        bindir = setup("dev,ray,rl,video,learn")
        args = test_args(argv[1:])
        print(f"running the tests: pytest {' '.join(args)}", flush=True)
        return subprocess.call([str(bindir / "python"), "-m", "pytest", *args], cwd=ROOT, env=env)
    extras, rest = _take(argv[1:], "--extras")
    out, rest = _take(rest, "--out")
    wanted = [e for e in (extras or "").split(",") if e]
    unknown = [e for e in wanted if e not in known_extras()]
    if unknown:
        print(f"quickstart.py run: --extras {extras!r}: unknown extra {unknown[0]!r}; expected some of "
              f"{known_extras()}", file=sys.stderr)  # fmt: skip
        return 2
    bindir = setup(",".join(wanted))
    out = out or "runs/paper"
    print(f"running: cooparm run --out {out} {' '.join(rest)}".rstrip(), flush=True)
    return subprocess.call([str(bindir / "cooparm"), "run", "--out", out, *rest], cwd=ROOT, env=env)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
