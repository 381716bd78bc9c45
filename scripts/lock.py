#!/usr/bin/env python3
"""The lock file and the declared version ranges, each checked by the test suite in a fresh venv.

    python3 scripts/lock.py upgrade [PYTEST ARGS]   # newest versions pyproject.toml allows -> requirements.lock
    python3 scripts/lock.py oldest [PYTEST ARGS]    # the lowest versions pyproject.toml declares, tested

``upgrade`` is the one deliberate step that moves the project to new releases: it installs the
project with every extra into a new virtual environment, resolving the newest versions that
``pyproject.toml``'s ranges allow (no lock), runs the test suite there, and only if it passes writes
``requirements.lock``: every installed distribution (transitive ones and the build backend
included, pip itself excepted) at its exact version, with a header saying when, on which Python and
platform, and what the tests gave. Commit the new lock with the README's re-measured figures.

``oldest`` checks that the lower bounds in ``pyproject.toml`` are true: every direct dependency is
constrained to the version its ``>=`` bound names (transitive ones resolve as pip chooses), and the
test suite runs on that set. CI runs it. Both use only pip and venv.
"""

from __future__ import annotations

import datetime
import os
import platform
import re
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

from quickstart import LOCK, ROOT, make_venv, pip_install, test_args

# not "learn": its torch, resolved by pip without the lock (the lower-bounds leg), is the CUDA build
# with gigabytes of NVIDIA libraries; the lock pins the CPU build, which the test command installs
EXTRAS = "dev,ray,rl,video"


def lower_bounds(pyproject: Path = ROOT / "pyproject.toml") -> list[str]:
    """``name==X`` for every dependency (extras included) declared as ``name>=X``."""
    project = tomllib.loads(pyproject.read_text())["project"]
    declared = [*project["dependencies"], *(d for ds in project["optional-dependencies"].values() for d in ds)]
    pins = []
    for dep in declared:
        m = re.fullmatch(r"([A-Za-z0-9_.\-]+)\s*>=\s*([^,;\s]+)", dep)
        if m is None:
            raise SystemExit(f"pyproject.toml: dependency {dep!r}: expected the form 'name>=version'")
        pins.append(f"{m.group(1)}=={m.group(2)}")
    return pins


def _tests(python: Path, pytest_args: list[str]) -> tuple[int, str]:
    """Run the suite with ``python`` as ``quickstart.py test`` does (on every core, the slowest
    tests listed, unless ``pytest_args`` say otherwise); returns the exit status and pytest's closing
    line."""
    proc = subprocess.run(
        [str(python), "-m", "pytest", "-q", "-p", "no:cacheprovider", *test_args(pytest_args)],
        cwd=ROOT,
        env={**os.environ, "MPLBACKEND": "Agg"},
        capture_output=True,
        text=True,
    )
    sys.stdout.write(proc.stdout[-3000:])
    sys.stderr.write(proc.stderr[-3000:])
    lines = [ln for ln in proc.stdout.splitlines() if ln.strip()]
    return proc.returncode, (lines[-1].strip("= ") if lines else "no output")


def build_requires(pyproject: Path = ROOT / "pyproject.toml") -> list[str]:
    """The build backend's requirements (``[build-system] requires``)."""
    return tomllib.loads(pyproject.read_text())["build-system"]["requires"]


def upgrade(pytest_args: list[str]) -> int:
    with tempfile.TemporaryDirectory(prefix="cooparm-lock-") as tmp:
        python = make_venv(Path(tmp) / "venv")
        # the build backend too, at the newest version its range allows: the lock pins it for builds
        pip_install(python, "--upgrade", *build_requires(), lock=None)
        pip_install(python, "-e", f"{ROOT}[{EXTRAS}]", lock=None)
        status, result = _tests(python, pytest_args)
        if status != 0:
            print(f"lock.py upgrade: the tests failed on the newest versions ({result}); lock left as it was")
            return status
        frozen = subprocess.run(
            [str(python), "-m", "pip", "freeze", "--all", "--exclude-editable", "--disable-pip-version-check"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.splitlines()
    pins = sorted((ln for ln in frozen if ln and not ln.lower().startswith("pip==")), key=str.lower)
    header = [
        "# requirements.lock: the exact versions the test suite passed with (constraints file).",
        "# Regenerate with `python3 scripts/lock.py upgrade`; do not edit by hand.",
        f"# Generated {datetime.date.today().isoformat()} on Python {platform.python_version()}, "
        f"{platform.system()} {platform.machine()}; extras {EXTRAS}; tests: {result}.",
    ]
    LOCK.write_text("\n".join([*header, *pins]) + "\n")
    print(f"wrote {LOCK} ({len(pins)} distributions); tests: {result}")
    return 0


def oldest(pytest_args: list[str]) -> int:
    with tempfile.TemporaryDirectory(prefix="cooparm-oldest-") as tmp:
        pins = Path(tmp) / "lower-bounds.txt"
        pins.write_text("\n".join(lower_bounds()) + "\n")
        print("lower bounds:", ", ".join(lower_bounds()), flush=True)
        python = make_venv(Path(tmp) / "venv")
        pip_install(python, "-e", f"{ROOT}[{EXTRAS}]", lock=pins)
        status, result = _tests(python, pytest_args)
    print(f"lock.py oldest: {result}")
    return status


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in ("upgrade", "oldest"):
        print(__doc__)
        return 2
    return (upgrade if argv[0] == "upgrade" else oldest)(argv[1:])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
