"""Where a result came from: the package version, the git commit of the source tree when there is
one, and the versions of the dependencies that shape the numbers.

Every ``metrics.json`` (``cooparm run``), sweep ``summary.json`` and ``cooparm bench --json`` carries
``provenance()`` under the key ``"provenance"``.
"""

from __future__ import annotations

import functools
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["DEPENDENCIES", "git_commit", "package_version", "provenance"]

# the distributions whose versions a result records (ray only where a sweep used it)
DEPENDENCIES = ("mujoco", "dm-control", "rerun-sdk", "numpy", "scipy")

_SOURCE_ROOT = Path(__file__).resolve().parent.parent


def package_version() -> str:
    """The installed cooparm distribution's version (``pyproject.toml``)."""
    try:
        return metadata.version("cooparm")
    except metadata.PackageNotFoundError:  # imported from a source tree that was never installed
        return "unknown"


def _dist_version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


@functools.cache
def git_commit(root: Path = _SOURCE_ROOT) -> dict[str, Any] | None:
    """``{"commit": sha, "dirty": bool}`` of the git checkout the package is imported from, or
    ``None`` when it is not one (an installed wheel) or git is not available."""
    if not (root / ".git").exists():
        return None
    try:
        sha = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": sha, "dirty": bool(status.strip())}


def provenance(*, extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """The record a result carries: ``cooparm`` (version), ``git`` (:func:`git_commit`, or None),
    ``python``, ``platform`` and ``dependencies`` (name -> version for :data:`DEPENDENCIES` and
    ``extra``; None for one that is not installed)."""
    return {
        "cooparm": package_version(),
        "git": git_commit(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "dependencies": {name: _dist_version(name) for name in (*DEPENDENCIES, *extra)},
    }
