"""The sweep's results table (JSON lines), its summary and its plots.

One row per run, written as soon as the run ends (``append`` + ``flush`` + ``fsync``), so a sweep that
is interrupted leaves every finished row on disk and ``--resume`` skips them. A row::

    {"sweep": "3f0c...", "index": 3, "controller": "smc-sat", "seed": ...,
     "params": {"link_mass": 1.12, ...}, "status": "torque_saturated", "meets_bound": true,
     "reason": "", "metrics": {...}, "timing": {"wall_time_s": ..., "real_time_factor": ...}}

``sweep`` is the sweep's identity (:func:`sweep_id`: a hash of everything that determines the rows,
the space, the seed, the scenario's resolved contents, the gains and the project's version and git
commit; not the number of samples or the controllers, so that a sweep can be extended), and a row's
key is ``(sweep, index, controller)``. ``checksum`` (:func:`row_checksum`) is the SHA-256 of every
other field, so a row edited by hand no longer matches it. Rows are strict JSON: a non-finite
metric is ``null``.
``status`` is the run's (``ok``, ``torque_saturated``, ``diverged``, or ``error`` when its law
raised) or ``failed`` when the task itself did not finish (exception, killed worker, timeout);
``reason`` says why. Everything but ``timing`` is
a function of the sweep's configuration and seed only.

Reading a table (:func:`read_table`) trusts nothing: each line must be a row (strict JSON: an
object with an ``index`` >= 0, a ``controller``, a known ``status``, a boolean ``meets_bound`` true
only for a run that finished ``ok`` or ``torque_saturated``, a string ``reason``, ``params`` of
numbers, ``metrics`` and ``timing`` tables, and the ``checksum`` of its fields), else a one-line
ConfigError names the line and the field; only a torn last line (no newline: the sweep was killed
while writing it) is dropped. A row of another sweep is refused; a row repeating an earlier key is ignored with a
warning that names both lines.
"""

from __future__ import annotations

import hashlib
import json
import math
import numbers
import os
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from controllers.errors import ConfigError
from cooparm_mj.files import atomic_write, check_regular_file, dumps_strict, loads_strict

__all__ = [
    "ERRORS",
    "format_summary",
    "key",
    "plot_errors",
    "QUANTILES",
    "read_rows",
    "read_table",
    "row_checksum",
    "STATUSES",
    "summarise",
    "sweep_id",
    "TABLE",
    "TableWriter",
]

TABLE = "runs.jsonl"
QUANTILES = (0.5, 0.9, 0.95, 1.0)
ERRORS = ("rms_position_error_m", "rms_theta_error_rad")
# a run's status (closedloop), a judged run that was not made (judge), or a task that did not finish
STATUSES = ("ok", "torque_saturated", "diverged", "interrupted", "error", "no_gain", "unreachable", "failed")
MEETS = ("ok", "torque_saturated")  # the statuses of a run that can meet its bound
MAX_TABLE_BYTES = 2**30  # a table larger than this is not one a sweep wrote


def key(row: dict[str, Any]) -> tuple[int, str]:
    """``(index, controller)``: a row's place within its sweep (rows sort by it)."""
    return int(row["index"]), str(row["controller"])


def sweep_id(identity: dict[str, Any]) -> str:
    """The identity of a sweep (``SweepConfig.identity()``) as 16 hex digits of its SHA-256."""
    return hashlib.sha256(json.dumps(identity, sort_keys=True, default=str).encode()).hexdigest()[:16]


def row_checksum(row: dict[str, Any]) -> str:
    """SHA-256 (32 hex digits) of ``row``'s fields but ``checksum``, as canonical strict JSON (sorted
    keys, no spaces): what :class:`TableWriter` stores in each row and :func:`read_table` checks."""
    fields = {k: v for k, v in row.items() if k != "checksum"}
    return hashlib.sha256(dumps_strict(fields, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:32]


def _warn(message: str) -> None:
    print(f"cooparm: warning: {message}", file=sys.stderr, flush=True)


def _row_problem(row: Any) -> str:
    """What is wrong with ``row`` as a row of the table, or ""."""
    if not isinstance(row, dict):
        return f"{json.dumps(row)[:60]} is not a JSON object"
    index = row.get("index")
    if not isinstance(index, numbers.Integral) or isinstance(index, bool) or index < 0:
        return f"index = {index!r} is not an integer >= 0"
    for name, kind, what in (
        ("controller", str, "a string"),
        ("status", str, "a string"),
        ("params", dict, "a table"),
        ("metrics", dict, "a table"),
    ):
        if not isinstance(row.get(name), kind) or (kind is str and not row[name]):
            return f"{name} = {row.get(name)!r} is not {what}"
    if "sweep" in row and not isinstance(row["sweep"], str):
        return f"sweep = {row['sweep']!r} is not a string"
    if row["status"] not in STATUSES:
        return f"status = {row['status']!r} is not one of {list(STATUSES)}"
    meets = row.get("meets_bound")
    if not isinstance(meets, bool):
        return f"meets_bound = {meets!r} is not true or false"
    if meets and row["status"] not in MEETS:
        return f"meets_bound = true with status {row['status']!r}: only a run that ends {' or '.join(MEETS)} can"
    if not isinstance(row.get("reason", ""), str):
        return f"reason = {row.get('reason')!r} is not a string"
    if not isinstance(row.get("timing", {}), dict):
        return f"timing = {row.get('timing')!r} is not a table"
    seed = row.get("seed")
    if seed is not None and (not isinstance(seed, numbers.Integral) or isinstance(seed, bool)):
        return f"seed = {seed!r} is not an integer"
    for name, v in row["params"].items():
        if not isinstance(v, numbers.Real) or isinstance(v, bool) or not math.isfinite(v):
            return f"params.{name} = {v!r} is not a finite number"
    if row.get("checksum") != row_checksum(row):
        got = row.get("checksum")
        return (
            "its checksum does not match its fields (the row was edited)"
            if isinstance(got, str) and got
            else "it has no checksum (a row written by hand or by an older cooparm)"
        )
    return ""


def read_table(
    path: Path, *, sweep: str | None = None, warn: Callable[[str], None] | None = _warn
) -> list[dict[str, Any]]:
    """The rows of the table ``path`` (none if it is missing), checked (module docstring): a
    malformed line, or (with ``sweep``) a row of another sweep, is a ConfigError naming its line;
    a repeated key is dropped after the first, and ``warn`` (None: silently) says so."""
    path = Path(path)
    if not os.path.lexists(path):
        return []
    check_regular_file(path, what="sweep table", max_bytes=MAX_TABLE_BYTES)
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        return []
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{str(path)!r} cannot be read as a sweep table ({exc})") from None
    lines = text.split("\n")
    torn = lines.pop()  # "" after a final newline; else a line cut short by a kill
    rows: list[dict[str, Any]] = []
    seen: dict[tuple[int, str], int] = {}
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            row = loads_strict(line, what="the line")
        except json.JSONDecodeError as exc:
            raise ConfigError(f"{str(path)!r} line {n}: not JSON ({exc.msg}): expected one row per line") from None
        except ValueError as exc:
            raise ConfigError(f"{str(path)!r} line {n}: not strict JSON ({exc}): expected one row per line") from None
        problem = _row_problem(row)
        if problem:
            raise ConfigError(f"{str(path)!r} line {n}: {problem}: expected a row of a sweep table")
        if sweep is not None and row.get("sweep") != sweep:
            theirs = row.get("sweep") or "none (a table of an older cooparm)"
            raise ConfigError(
                f"{str(path)!r} line {n} belongs to another sweep (identity {theirs}, this one {sweep}): "
                "expected a new folder, or the same space, seed, scenario, gains and cooparm version"
            )
        k = key(row)
        if k in seen:
            if warn is not None:
                warn(f"{str(path)!r} line {n} repeats sample {k[0]} / {k[1]} of line {seen[k]}: ignored")
            continue
        seen[k] = n
        rows.append(row)
    if torn.strip() and warn is not None:
        warn(f"{str(path)!r}: its last line was cut short (the sweep was stopped while writing it): ignored")
    return rows


def read_rows(path: Path) -> list[dict[str, Any]]:
    """:func:`read_table` without the identity check, silently (none if ``path`` is missing)."""
    return read_table(path, warn=None)


class TableWriter:
    """Appends rows to the table, durably: each row, as strict JSON with its :func:`row_checksum`,
    is flushed and fsync'ed before ``write`` returns."""

    def __init__(self, path: Path):
        self.path = Path(path)
        # a torn final line from a killed sweep would glue onto the next row: cut it off
        if self.path.exists():
            text = self.path.read_bytes()
            if text and not text.endswith(b"\n"):
                self.path.write_bytes(text[: text.rfind(b"\n") + 1])
        self._f = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - closed in close()

    def write(self, row: dict[str, Any]) -> None:
        fields = loads_strict(dumps_strict(row))  # what a reader will see: non-finite numbers as null
        fields["checksum"] = row_checksum(fields)
        self._f.write(dumps_strict(fields, sort_keys=True) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()


def summarise(
    rows: Iterable[dict[str, Any]], ranges: dict[str, tuple[float, float]] | None = None, bins: int = 5
) -> dict[str, Any]:
    """Per controller: runs, success rate (runs meeting their bound), failed tasks, statuses,
    quantiles (50, 90, 95, 100 %) of the RMS errors over the runs that produced them, and where in
    the sampled space the runs miss their bound: for each parameter of ``ranges`` (the sweep's
    ``[ranges]``; by default every parameter whose value varies over the rows), the runs and the runs
    meeting their bound in ``bins`` equal slices of its range, and the smallest and largest value
    at which a run misses (``None`` if none does)."""
    rows = list(rows)
    if ranges is None:
        values: dict[str, set[float]] = {}
        for r in rows:
            for name, v in r["params"].items():
                values.setdefault(name, set()).add(float(v))
        ranges = {name: (min(v), max(v)) for name, v in sorted(values.items()) if len(v) > 1}
    by: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by.setdefault(r["controller"], []).append(r)
    out: dict[str, Any] = {}
    for ctrl, rs in sorted(by.items()):
        statuses: dict[str, int] = {}
        for r in rs:
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        entry: dict[str, Any] = {
            "runs": len(rs),
            "meets_bound": sum(bool(r.get("meets_bound")) for r in rs),
            "success_rate": sum(bool(r.get("meets_bound")) for r in rs) / len(rs),
            "failed": statuses.get("failed", 0),
            "statuses": statuses,
        }
        for err in ERRORS:
            v = np.array([r["metrics"][err] for r in rs if r.get("metrics", {}).get(err) is not None], dtype=float)
            entry[err] = {f"q{int(q * 100)}": (float(np.quantile(v, q)) if len(v) else None) for q in QUANTILES}
        entry["where"] = {name: _where(rs, name, lo, hi, bins) for name, (lo, hi) in ranges.items()}
        out[ctrl] = entry
    return out


def _where(rows: list[dict[str, Any]], name: str, lo: float, hi: float, bins: int) -> dict[str, Any]:
    """Runs and runs meeting their bound per slice of ``[lo, hi]``, and the extent of the misses."""
    x = np.array([float(r["params"].get(name, np.nan)) for r in rows])
    meets = np.array([bool(r.get("meets_bound")) for r in rows])
    if hi > lo:
        edges = np.linspace(lo, hi, bins + 1)
        runs, _ = np.histogram(x, bins=edges)
        met, _ = np.histogram(x[meets], bins=edges)
    else:  # a range of one value: one slice
        edges, runs, met = np.array([lo, hi]), [int(np.sum(x == lo))], [int(np.sum(x[meets] == lo))]
    missed = x[~meets & np.isfinite(x)]
    return {
        "edges": [float(e) for e in edges],
        "runs": [int(n) for n in runs],
        "meets_bound": [int(n) for n in met],
        "miss_min": float(missed.min()) if len(missed) else None,
        "miss_max": float(missed.max()) if len(missed) else None,
    }


# the summary table's units: errors in mm and degrees, as the docs quote them
_SCALE = {ERRORS[0]: (1e3, "mm"), ERRORS[1]: (180.0 / np.pi, "deg")}


def format_summary(summary: dict[str, Any]) -> str:
    """The summary as a table: per controller (a reference shown by its factory's name) the runs,
    those that meet their bound, the rate, the failures and the RMS error quantiles in mm and deg."""
    from controllers.laws.registry import display_name

    labels = {ctrl: display_name(ctrl) for ctrl in summary}
    width = max([10, *(len(v) for v in labels.values())])
    head = [f"{title} RMS p50/p95/max [{_SCALE[err][1]}]" for err, title in zip(ERRORS, ("pos", "theta"), strict=True)]
    lines = [f"{'controller':<{width}} {'runs':>5} {'meet':>5} {'rate':>6} {'failed':>6}  {head[0]:>28}  {head[1]:>30}"]
    for ctrl, e in summary.items():

        def q(err, e=e):
            d, scale = e[err], _SCALE[err][0]
            return "/".join("-" if d[k] is None else f"{d[k] * scale:.3g}" for k in ("q50", "q95", "q100"))

        lines.append(
            f"{labels[ctrl]:<{width}} {e['runs']:>5} {e['meets_bound']:>5} {e['success_rate']:>6.2f} "
            f"{e['failed']:>6}  {q(ERRORS[0]):>28}  {q(ERRORS[1]):>30}"
        )
    where = [(ctrl, name, w) for ctrl, e in summary.items() for name, w in e.get("where", {}).items()]
    if where:
        lines.append("where runs meet their bound (met/runs in equal slices of each parameter's range):")
        for ctrl, name, w in where:
            slices = " ".join(f"{m}/{n}" for m, n in zip(w["meets_bound"], w["runs"], strict=True))
            misses = "no miss" if w["miss_min"] is None else f"misses at {w['miss_min']:.3g} to {w['miss_max']:.3g}"
            span = f"[{w['edges'][0]:.3g}, {w['edges'][-1]:.3g}]"
            lines.append(f"  {labels[ctrl]:<{width}} {name:<12} {span:<12} {slices}  ({misses})")
    return "\n".join(lines)


def plot_errors(rows: list[dict[str, Any]], parameters: Iterable[str], out_dir: Path) -> list[Path]:
    """``error_vs_<parameter>.png``: RMS position and theta errors of every run against the
    parameter, one colour per controller, hollow markers for runs that miss their bound."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    ctrls = sorted({r["controller"] for r in rows})
    for p in parameters:
        fig, axes = plt.subplots(2, 1, figsize=(6.5, 6), sharex=True)
        for c, ctrl in enumerate(ctrls):
            rs = [r for r in rows if r["controller"] == ctrl and r.get("metrics", {}).get(ERRORS[0]) is not None]
            for ax, err in zip(axes, ERRORS, strict=True):
                for meets, face in ((True, f"C{c}"), (False, "none")):
                    sel = [r for r in rs if bool(r.get("meets_bound")) == meets]
                    ax.scatter(
                        [r["params"].get(p, np.nan) for r in sel],
                        [r["metrics"][err] for r in sel],
                        s=22,
                        edgecolors=f"C{c}",
                        facecolors=face,
                        label=f"{ctrl} ({'meets' if meets else 'misses'} bound)",
                    )
        for ax, err in zip(axes, ERRORS, strict=True):
            if not any(r.get("metrics", {}).get(err) for r in rows if r.get("metrics", {}).get(err) is not None):
                ax.text(0.5, 0.5, "no run produced this error", ha="center", va="center", transform=ax.transAxes)
            else:  # a log axis needs a positive value to scale
                ax.set_yscale("log")
            ax.set_ylabel(err)
            ax.grid(alpha=0.3)
        if axes[0].get_legend_handles_labels()[0]:
            axes[0].legend(fontsize=7, loc="best")
        axes[0].set_title(f"Tracking error against {p}")
        axes[-1].set_xlabel(p)
        fig.tight_layout()
        path = out_dir / f"error_vs_{p}.png"
        try:
            atomic_write(path, lambda tmp, fig=fig: fig.savefig(tmp, dpi=110, format="png"), what="a sweep figure")
        finally:
            plt.close(fig)
        paths.append(path)
    return paths
