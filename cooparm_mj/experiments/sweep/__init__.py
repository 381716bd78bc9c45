"""``cooparm sweep``: Monte Carlo robustness sweeps over the mismatch space, on one machine or a Ray cluster.

A sweep file (TOML) has a ``[sweep]`` table and the space of :mod:`cooparm_mj.experiments.mismatch`::

    [sweep]
    scenario = "point-to-point"   # a named scenario, or scenario_file = "path.toml" (relative to this file)
    plant = "my_beam.toml"        # optional: every run on this plant file (relative to this file)
    duration = 1.0                # s simulated per run
    seed = 0                      # sample i draws from SeedSequence(seed).spawn(...)[i]
    samples = 32
    controllers = ["smc-sat", "ct"]
    gains = "designed"            # each task's gains designed for its own task and law over the
                                  # default box, or "scenario" (the scenario's own gains)
    timeout_s = 600.0             # per run
    [base]                        # fixed mismatch parameters of every sample (optional)
    [ranges]                      # uniform ranges
    link_mass = [0.7, 1.3]

Without a file the space is the sliding-mode design box (link mass, EI, rho A +-30 %, payload 0 to 0.5 kg).
The space may vary the task as well (``task_amplitude``, ``task_speed``, ``task_start_x``, ``task_start_y``,
``task_start_theta``, ``task_waypoints``: :mod:`cooparm_mj.experiments.mismatch`); with ``gains = "designed"``
each run's gains are designed for its task. ``map.json`` / ``bound_map.png`` map where each law meets its
bound over workspace x mismatch (:mod:`cooparm_mj.experiments.sweep.maps`).
Every (sample, controller) is one task that re-imports the project and builds its own plant in a
worker: a spawn-context process pool (``--backend local``) or Ray tasks (``--backend ray``, joining
``--address`` or starting a local cluster); same seeds give the same rows on either. Rows go to
``DIR/runs.jsonl`` as they finish (:mod:`cooparm_mj.experiments.sweep.table`); ``--resume`` skips the keys already
there. A task that raises, whose worker dies, or that runs past ``timeout_s`` costs one row with
``status = "failed"`` and the reason; the sweep goes on (a dead worker breaks a process pool: the pool
is rebuilt, and the tasks that were in flight with it are re-run one at a time to find the culprit).
At the end: ``summary.json`` (per controller: success rate, i.e. runs that meet their bound, error
quantiles, and where they miss: met/runs in five slices of each swept parameter's range and the
extent of the misses), ``error_vs_<parameter>.png``, and the summary on stdout.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from controllers.config import check_integer
from controllers.params import ConfigError
from cooparm_mj.experiments.sweep import table as sweep_table
from cooparm_mj.experiments.sweep.config import DEFAULT_RANGES, SweepConfig, load_sweep_config
from cooparm_mj.experiments.sweep.local import run_local
from cooparm_mj.experiments.sweep.ray_backend import check_ray_address, run_ray
from cooparm_mj.experiments.sweep.tasks import RUN_PREFIX, _scenario, failed_row, make_tasks, run_task
from cooparm_mj.files import atomic_write, check_regular_file, dumps_strict, loads_strict

MAX_WORKERS = 256  # processes (or Ray tasks in flight) a sweep may start
WORK_DIR = ".runs-in-progress"  # under the sweep's folder: each run's own folder while it runs

__all__ = [
    "DEFAULT_RANGES",
    "SweepConfig",
    "failed_row",
    "load_sweep_config",
    "make_tasks",
    "run_local",
    "run_ray",
    "run_sweep",
    "run_task",
]


def _check_backend(backend: str, workers: int, address: str | None) -> None:
    """ConfigError for a backend, worker count or Ray address that cannot work (before any run)."""
    if backend not in ("local", "ray"):
        raise ConfigError(f"--backend {backend!r}: expected 'local' or 'ray'")
    check_integer("--workers", workers, minimum=1)
    if workers > MAX_WORKERS:
        raise ConfigError(f"--workers = {workers!r}: expected at most {MAX_WORKERS} (one process each)")
    if address is not None and backend != "ray":
        raise ConfigError(f"--address {address!r}: only with --backend ray")
    if backend == "ray":
        import importlib.util

        if importlib.util.find_spec("ray") is None:  # not imported here: see ray_backend.LOOPBACK_ENV
            raise ConfigError("--backend ray: the package 'ray' is not installed (pip install 'cooparm[ray]')")
        if address is not None:  # "" is not "start one": it is refused like any address that names no cluster
            check_ray_address(address)


def _differs(theirs: Any, ours: dict[str, Any]) -> str:
    """The first field in which a recorded identity differs from this sweep's, for a message."""
    if not isinstance(theirs, dict):
        return f"it holds {json.dumps(theirs)[:40]}"
    for name in sorted(set(theirs) | set(ours)):
        if theirs.get(name) != ours.get(name):
            return f"{name} {json.dumps(theirs.get(name))} there, {json.dumps(ours.get(name))} here"
    return ""


def _open_table(config: SweepConfig, out_dir: Path, *, resume: bool) -> list[dict[str, Any]]:
    """Make ``out_dir``, check that a table already there is this sweep's (every row, and
    ``sweep.json``) and that ``resume`` was asked for, record the sweep's identity in
    ``sweep.json``; returns the rows already done, duplicates dropped with a warning."""
    table, meta = out_dir / sweep_table.TABLE, out_dir / "sweep.json"
    identity = config.identity()
    if table.exists() and not resume and sweep_table.read_rows(table):
        raise ConfigError(f"--out {str(out_dir)!r} already holds a sweep table: expected --resume or a new folder")
    if resume and meta.exists():
        check_regular_file(meta, what="--resume: the sweep's record", max_bytes=2**20)
        try:
            recorded = loads_strict(meta.read_bytes(), what=str(meta))
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise ConfigError(f"--resume: {str(meta)!r} cannot be read ({exc})") from None
        if recorded != identity:
            raise ConfigError(
                f"--resume: {str(meta)!r} describes another sweep ({_differs(recorded, identity)}); "
                "expected the same configuration"
            )
    done_rows = sweep_table.read_table(table, sweep=sweep_table.sweep_id(identity)) if resume else []
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {str(out_dir)!r} cannot be written: {exc.strerror}") from None
    atomic_write(meta, dumps_strict(identity, indent=1), what="--out: the sweep's record")
    return done_rows


def _clear_work(work: Path) -> None:
    """Remove what a killed sweep left in ``work`` (its runs' folders, named ``RUN_PREFIX...``, and
    their hidden staging folders ``.RUN_PREFIX...``) and ``work`` itself when that leaves it empty;
    anything else there is the user's and stays (a ConfigError if ``work`` is not a folder)."""
    if not os.path.lexists(work):
        return
    if work.is_symlink() or not work.is_dir():
        raise ConfigError(
            f"--out: {str(work)!r} is not a folder a sweep made (it is a file or a link): expected it absent"
        )
    for entry in work.iterdir():  # a run's folder, or the hidden one it is being saved into
        if entry.name.lstrip(".").startswith(RUN_PREFIX) and entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
    try:
        work.rmdir()
    except OSError:  # the user's files are there: left as they are
        pass


def _sweep_gains(config: SweepConfig) -> str | None:
    """How every task gets its gains: ``"designed"`` (each task designs its controller's gains for its
    own task on the nominal model, :func:`cooparm_mj.experiments.judge.run_case` with ``design``; where
    no gain exists the row says ``no_gain``), or None to let each run use its scenario's own."""
    return "designed" if config.gains == "designed" else None


def _progress_printer(total: int) -> Callable[[dict[str, Any]], None]:
    count = [0]

    def show(row: dict[str, Any]) -> None:
        count[0] += 1
        failed = f" ({row['reason']})" if row["status"] == "failed" else ""
        print(f"[{count[0]}/{total}] sample {row['index']} {row['controller']}: {row['status']}{failed}",
              file=sys.stderr, flush=True)  # fmt: skip

    return show


def run_sweep(
    config: SweepConfig,
    out_dir: Path,
    *,
    backend: str = "local",
    workers: int = 2,
    resume: bool = False,
    address: str | None = None,
    task_fn: Callable[[dict[str, Any]], dict[str, Any]] = run_task,
    plots: bool = True,
    progress: bool | Callable[[dict[str, Any]], None] = False,
) -> dict[str, Any]:
    """Run (or resume) the sweep into ``out_dir``.

    Args:
        config: The sweep.
        out_dir: The sweep's folder: ``runs.jsonl``, ``summary.json``, ``sweep.json``, figures.
        backend: ``"local"`` (a process pool) or ``"ray"``.
        workers: Parallel runs.
        resume: Skip the runs already in ``out_dir/runs.jsonl`` (of the same sweep only).
        address: A Ray cluster to join (``host:port``); default: start a local one on loopback.
        task_fn: The function that makes one run from its row.
        plots: Write the figures.
        progress: True prints a line per finished run on stderr; a callable is called with each
            finished row instead (e.g. to advance a progress bar).

    Returns:
        The summary, as written to ``summary.json``.

    Raises:
        ConfigError: Before any run starts, for bad input or a table of another sweep.
    """
    _check_backend(backend, workers, address)
    out_dir = Path(out_dir)
    _scenario({"scenario": config.scenario, "scenario_file": config.scenario_file, "plant": config.plant,
               "duration": config.duration, "gains": None})  # fmt: skip
    gains = _sweep_gains(config)  # the scenario and the gains, refused before anything is written
    done_rows = _open_table(config, out_dir, resume=resume)
    sid = sweep_table.sweep_id(config.identity())
    have = {sweep_table.key(r) for r in done_rows}
    # the runs' own folders live under the sweep's (not the system's temporary folder), so that
    # nothing of a killed sweep is left elsewhere; a joined Ray cluster may be on other machines
    work = out_dir / WORK_DIR
    _clear_work(work)  # what a sweep that was killed left there, and only that
    work_dir = str(work.absolute()) if backend == "local" or not address else None
    tasks = [{**t, "work_dir": work_dir} for t in make_tasks(config, gains) if sweep_table.key(t) not in have]
    writer = sweep_table.TableWriter(out_dir / sweep_table.TABLE)
    show = progress if callable(progress) else _progress_printer(len(tasks)) if progress else None

    def emit(row: dict[str, Any]) -> None:
        writer.write({"sweep": sid, **row})
        if show is not None:
            show(row)

    try:
        if backend == "local":
            run_local(tasks, workers=workers, timeout=config.timeout_s, emit=emit, task_fn=task_fn)
        else:
            run_ray(tasks, workers=workers, timeout=config.timeout_s, emit=emit, task_fn=task_fn, address=address)
    finally:
        writer.close()
        _clear_work(work)
    return _summarise(config, out_dir, backend=backend, plots=plots)


def _summarise(config: SweepConfig, out_dir: Path, *, backend: str, plots: bool) -> dict[str, Any]:
    """``summary.json`` (with the provenance) and the error figures, from the rows of exactly this
    sweep: its identity, its samples and its controllers (a table may hold more of the same sweep)."""
    from cooparm_mj.provenance import provenance

    wanted = {(i, c) for i in range(config.samples) for c in config.controllers}
    table = sweep_table.read_table(out_dir / sweep_table.TABLE, sweep=sweep_table.sweep_id(config.identity()),
                                   warn=None)  # fmt: skip
    rows = sorted((r for r in table if sweep_table.key(r) in wanted), key=sweep_table.key)
    summary = sweep_table.summarise(rows, ranges=dict(config.space.ranges))
    record = {
        "provenance": provenance(extra=("ray",)),
        "backend": backend,
        "sweep": {
            **config.identity(),
            "id": sweep_table.sweep_id(config.identity()),
            "samples": config.samples,
            "controllers": list(config.controllers),
        },
        "controllers": summary,
    }
    atomic_write(out_dir / "summary.json", dumps_strict(record, indent=1), what="the sweep's summary")
    if plots:
        sweep_table.plot_errors(rows, list(config.space.ranges), out_dir)
    from cooparm_mj.experiments.sweep.maps import write_map

    write_map(rows, dict(config.space.ranges), out_dir, plots=plots)
    return summary
