"""Where each law meets its bound over workspace x mismatch: the sweep's bound map.

The swept parameters split into the *task* (``task_*`` of :mod:`cooparm_mj.experiments.mismatch`:
start pose in the workspace box, amplitude, speed, waypoints) and the *mismatch* (everything else).
For every (task parameter, mismatch parameter) pair the map counts, per controller, the runs and the
runs that meet their bound in ``bins x bins`` equal cells of the two ranges, and the runs where the
law had no gain (``no_gain``: the design's condition fails for that task) and the failed tasks.
``map.json`` holds it; ``bound_map.png`` shows, per controller, each run at its (task, mismatch)
point of the first pair (met, missed, no gain or failed).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cooparm_mj.files import atomic_write, dumps_strict

__all__ = ["OUTCOMES", "bound_map", "format_map", "outcome", "plot_map", "write_map"]

OUTCOMES = ("meets", "misses", "no_gain", "failed")
_PRIMARY_TASK = ("task_start_theta", "task_start_x", "task_start_y", "task_amplitude", "task_speed", "task_waypoints")
_PRIMARY_MISMATCH = ("link_mass", "payload", "beam_EI", "beam_rhoA")


def outcome(row: dict[str, Any]) -> str:
    """``meets``, ``misses`` (the run ran and missed its bound), ``no_gain`` or ``failed``."""
    if row["status"] in ("no_gain", "failed", "unreachable"):
        return "failed" if row["status"] == "unreachable" else row["status"]
    return "meets" if row.get("meets_bound") else "misses"


def _pairs(ranges: dict[str, tuple[float, float]]) -> list[tuple[str, str]]:
    task = [n for n in _PRIMARY_TASK if n in ranges and ranges[n][1] > ranges[n][0]]
    task += sorted(n for n in ranges if n.startswith("task_") and n not in task and ranges[n][1] > ranges[n][0])
    mism = [n for n in _PRIMARY_MISMATCH if n in ranges and ranges[n][1] > ranges[n][0]]
    mism += sorted(n for n in ranges if not n.startswith("task_") and n not in mism and ranges[n][1] > ranges[n][0])
    return [(t, m) for t in task for m in mism]


def bound_map(rows: list[dict[str, Any]], ranges: dict[str, tuple[float, float]], bins: int = 3) -> dict[str, Any]:
    """``{"pairs": [[task, mismatch], ...], "bins": bins, "controllers": {ctrl: {"outcomes": {...},
    "cells": {"task|mismatch": {"edges": [[...], [...]], "runs": [[...]], "meets": [[...]],
    "no_gain": [[...]]}}}}}`` (module docstring); rows index cells as ``[task bin][mismatch bin]``."""
    pairs = _pairs(ranges)
    out: dict[str, Any] = {"pairs": [list(p) for p in pairs], "bins": bins, "controllers": {}}
    by: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by.setdefault(r["controller"], []).append(r)
    for ctrl, rs in sorted(by.items()):
        kinds = [outcome(r) for r in rs]
        entry: dict[str, Any] = {"outcomes": {k: kinds.count(k) for k in OUTCOMES}, "cells": {}}
        for t, m in pairs:
            et = np.linspace(*ranges[t], bins + 1)
            em = np.linspace(*ranges[m], bins + 1)
            x = np.array([float(r["params"].get(t, np.nan)) for r in rs])
            y = np.array([float(r["params"].get(m, np.nan)) for r in rs])
            cells = {}
            for name, sel in (
                ("runs", np.ones(len(rs), bool)),
                ("meets", np.array([k == "meets" for k in kinds])),
                ("no_gain", np.array([k == "no_gain" for k in kinds])),
            ):
                h, _, _ = np.histogram2d(x[sel], y[sel], bins=[et, em])
                cells[name] = h.astype(int).tolist()
            cells["edges"] = [et.tolist(), em.tolist()]
            entry["cells"][f"{t}|{m}"] = cells
        out["controllers"][ctrl] = entry
    return out


def format_map(m: dict[str, Any]) -> str:
    """The first pair's cells as text: per controller, met/runs (and no-gain runs) per cell."""
    if not m["pairs"]:
        return "no task and mismatch parameter both vary: no map"
    t, mm = m["pairs"][0]
    lines = [f"bound map: {t} (rows, low to high) x {mm} (columns, low to high): met/runs [no gain]"]
    for ctrl, entry in m["controllers"].items():
        c = entry["cells"][f"{t}|{mm}"]
        o = entry["outcomes"]
        lines.append(
            f"  {ctrl}: meets {o['meets']}, misses {o['misses']}, no gain {o['no_gain']}, failed {o['failed']}"
        )
        for i in range(m["bins"]):
            cells = [
                f"{c['meets'][i][j]}/{c['runs'][i][j]}" + (f" [{c['no_gain'][i][j]}]" if c["no_gain"][i][j] else "")
                for j in range(m["bins"])
            ]
            lines.append("    " + "  ".join(f"{s:>10}" for s in cells))
    return "\n".join(lines)


def plot_map(rows: list[dict[str, Any]], m: dict[str, Any], path: Path) -> Path | None:
    """Per controller, every run at its (task, mismatch) point of the first pair, marked by outcome."""
    if not m["pairs"]:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, mm = m["pairs"][0]
    ctrls = list(m["controllers"])
    fig, axes = plt.subplots(1, len(ctrls), figsize=(4.2 * len(ctrls), 3.8), sharey=True, squeeze=False)
    style = {
        "meets": dict(marker="o", color="tab:green", label="meets its bound"),
        "misses": dict(marker="x", color="tab:red", label="misses its bound"),
        "no_gain": dict(marker="s", color="0.55", label="no gain (design fails)"),
        "failed": dict(marker="^", color="k", label="failed"),
    }
    for ax, ctrl in zip(axes[0], ctrls, strict=True):
        rs = [r for r in rows if r["controller"] == ctrl]
        for kind, st in style.items():
            sel = [r for r in rs if outcome(r) == kind]
            if sel:
                x = [float(r["params"].get(t, np.nan)) for r in sel]
                y = [float(r["params"].get(mm, np.nan)) for r in sel]
                ax.scatter(x, y, s=18, linewidths=1.0, **{**st, "label": f"{st['label']} ({len(sel)})"})
        ax.set_title(ctrl)
        ax.set_xlabel(t)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0][0].set_ylabel(mm)
    fig.suptitle(f"where each law meets its bound: {t} x {mm}", fontsize=10)
    fig.tight_layout()
    try:
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=120, format="png"), what="the bound map")
    finally:
        plt.close(fig)
    return path


def write_map(
    rows: list[dict[str, Any]], ranges: dict[str, tuple[float, float]], out_dir: Path, *, plots: bool = True
) -> dict[str, Any]:
    """``map.json`` (and ``bound_map.png`` with ``plots``) in ``out_dir``; returns the map."""
    m = bound_map(rows, ranges)
    atomic_write(Path(out_dir) / "map.json", dumps_strict(m, indent=1), what="the bound map")
    if plots:
        plot_map(rows, m, Path(out_dir) / "bound_map.png")
    return m
