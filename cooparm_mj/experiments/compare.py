"""Two laws compared where both have a gain (``cooparm compare``): paired runs of a sweep table
(``runs.jsonl``) or of an evaluation (``evaluation.json``), same task, same mismatch, same seed.

Over the pairs where both laws ran (neither ``no_gain`` nor failed): how many, the medians of
position RMS error (mm) and torque total variation (N m/s) of each, in how many pairs ``a`` is at
least as good as ``b`` on each, and the median and range of the ratio ``a / b``; for an evaluation,
the same per case. ``b``'s runs may come from another file of the same benchmark (e.g. one
evaluation of ``smc-sat`` against several of ``smc-torque``, each with its own settings).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from controllers.errors import ConfigError

__all__ = ["METRICS", "compare_lines", "paired_runs"]

RAN = ("ok", "torque_saturated")
# (metrics key, unit, scale) of the compared figures
METRICS = (("rms_position_error_m", "mm", 1e3), ("chattering_Nm_per_s", "N m/s", 1.0))


def paired_runs(path: Path, law: str) -> dict[Any, dict[str, Any]]:
    """The runs of ``law`` in ``path`` keyed so that the other law's same run has the same key:
    ``(pose, case, seed)`` of an evaluation, the sample index of a sweep table.

    Raises:
        ConfigError: a file that is missing or not such a results file, or a law it does not hold.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"results file {str(path)!r} cannot be read: {exc.strerror or exc}") from None
    try:
        if path.suffix == ".json":
            controllers = json.loads(text)["controllers"]
            if law not in controllers:
                raise ConfigError(f"{path}: law {law!r} is not in it; expected one of {sorted(controllers)}")
            return {(r["pose"], r["case"], r["seed"]): r for r in controllers[law]["runs"]}
        out = {}
        for line in text.splitlines():
            r = json.loads(line)
            if r["controller"] == law:
                out[r["index"]] = {**r.get("metrics", {}), "status": r["status"]}
        return out
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ConfigError(
            f"results file {str(path)!r}: not an evaluation.json or a sweep's runs.jsonl ({type(exc).__name__}: {exc})"
        ) from None


def _compare(keys: list, ra: dict, rb: dict, name_a: str, name_b: str, indent: str = "") -> list[str]:
    lines = []
    for metric, unit, scale in METRICS:
        if not keys:
            continue
        a = np.array([ra[k][metric] for k in keys], dtype=float) * scale
        b = np.array([rb[k][metric] for k in keys], dtype=float) * scale
        lines.append(
            f"{indent}{metric.removesuffix('_m').removesuffix('_Nm_per_s')} [{unit}]: median {name_a} "
            f"{np.median(a):.4g}, {name_b} {np.median(b):.4g}; {name_a} <= {name_b} in {int(np.sum(a <= b))} of "
            f"{len(keys)} pairs; median ratio {np.median(a / b):.3g}, range {np.min(a / b):.3g} to {np.max(a / b):.3g}"
        )
    return lines


def compare_lines(results: Path, *, a: str, b: str, b_results: Path | None = None) -> list[str]:
    """The comparison of the module docstring as lines of text."""
    ra, rb = paired_runs(results, a), paired_runs(b_results or results, b)
    keys = sorted(k for k in ra.keys() & rb.keys() if ra[k]["status"] in RAN and rb[k]["status"] in RAN)
    lines = [f"{len(keys)} pairs where both ran ({len(ra)} runs of {a}, {len(rb)} of {b})"]
    lines += _compare(keys, ra, rb, a, b)
    if Path(results).suffix == ".json":  # an evaluation: the same per case
        for case in sorted({k[1] for k in keys}):
            lines.append(f"case {case}:")
            lines += _compare([k for k in keys if k[1] == case], ra, rb, a, b, indent="  ")
    return lines
