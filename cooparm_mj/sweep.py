"""``cooparm sweep``: Monte Carlo robustness sweeps over the mismatch space, on one machine or a Ray cluster.

A sweep file (TOML) has a ``[sweep]`` table and the space of :mod:`cooparm_mj.mismatch`::

    [sweep]
    scenario = "point-to-point"   # a named scenario, or scenario_file = "path.toml"
    duration = 1.0                # s simulated per run
    seed = 0                      # sample i draws from SeedSequence(seed).spawn(...)[i]
    samples = 32
    controllers = ["smc-sat", "ct"]
    gains = "designed"            # Gamma designed for the default box, or "scenario" (its own gains)
    timeout_s = 600.0             # per run
    [base]                        # fixed mismatch parameters of every sample (optional)
    [ranges]                      # uniform ranges
    link_mass = [0.7, 1.3]

Without a file the space is the sliding-mode design box (link mass, EI, rho A +-30 %, payload 0 to 0.5 kg).
Every (sample, controller) is one task that re-imports the project and builds its own plant in a
worker: a spawn-context process pool (``--backend local``) or Ray tasks (``--backend ray``, joining
``--address`` or starting a local cluster); same seeds give the same rows on either. Rows go to
``DIR/runs.jsonl`` as they finish (:mod:`cooparm_mj.sweep_table`); ``--resume`` skips the keys already
there. A task that raises, whose worker dies, or that runs past ``timeout_s`` costs one row with
``status = "failed"`` and the reason; the sweep goes on (a dead worker breaks a process pool: the pool
is rebuilt, and the tasks that were in flight with it are re-run one at a time to find the culprit).
At the end: ``summary.json`` (per controller: success rate, i.e. runs that meet their bound, error
quantiles, and where they miss: met/runs in five slices of each swept parameter's range and the
extent of the misses), ``error_vs_<parameter>.png``, and the summary on stdout.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import multiprocessing.connection as mp_connection
import socket
import sys
import tempfile
import time
import tomllib
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from controllers.params import ConfigError
from cooparm_mj import sweep_table
from cooparm_mj.mismatch import MismatchCase, SweepSpace, load_sweep_space

_SWEEP_KEYS = {
    "scenario",
    "scenario_file",
    "duration",
    "seed",
    "samples",
    "controllers",
    "gains",
    "timeout_s",
}
_CONTROLLERS = ("smc", "smc-sat", "ct", "pd")
DEFAULT_RANGES = {
    "link_mass": [0.7, 1.3],
    "beam_EI": [0.7, 1.3],
    "beam_rhoA": [0.7, 1.3],
    "payload": [0.0, 0.5],
}
_TIMING = ("wall_time_s", "real_time_factor")


@dataclass(frozen=True)
class SweepConfig:
    space: SweepSpace
    scenario: str = "point-to-point"
    scenario_file: str | None = None
    duration: float = 1.0
    seed: int = 0
    samples: int = 16
    controllers: tuple[str, ...] = ("smc-sat", "ct")
    gains: str = "designed"
    timeout_s: float = 600.0
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not (isinstance(self.samples, int) and not isinstance(self.samples, bool) and self.samples >= 1):
            raise ConfigError(f"sweep.samples = {self.samples!r}: expected an integer >= 1")
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0):
            raise ConfigError(f"sweep.seed = {self.seed!r}: expected a non-negative integer")
        for name in ("duration", "timeout_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"sweep.{name} = {v!r}: expected a positive time in s")
        if not self.controllers:
            raise ConfigError("sweep.controllers = []: expected at least one controller")
        for c in self.controllers:
            if c not in _CONTROLLERS:
                raise ConfigError(
                    f"sweep.controllers: controller {c!r} is unknown; expected one of {list(_CONTROLLERS)}"
                )
        if self.gains not in ("designed", "scenario"):
            raise ConfigError(f"sweep.gains = {self.gains!r}: expected 'designed' or 'scenario'")

    def identity(self) -> dict[str, Any]:
        """What determines the rows (stored in ``sweep.json``; ``--resume`` must match it)."""
        return {
            "scenario": self.scenario,
            "scenario_file": self.scenario_file,
            "duration": self.duration,
            "seed": self.seed,
            "gains": self.gains,
            "base": dict(self.space.base.values),
            "ranges": {k: list(v) for k, v in self.space.ranges.items()},
        }


def load_sweep_config(path: Path | None = None, **overrides: Any) -> SweepConfig:
    """A :class:`SweepConfig` from a sweep file (or the defaults) with non-``None`` ``overrides``."""
    data: dict[str, Any] = {}
    source = "sweep defaults"
    if path is not None:
        source = str(path)
        try:
            data = tomllib.loads(Path(path).read_text())
        except FileNotFoundError:
            raise ConfigError(f"sweep file {source!r} does not exist") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"sweep file {source!r} is not valid TOML: {exc}") from None
    unknown = set(data) - {"sweep", "base", "ranges"}
    if unknown:
        raise ConfigError(f"{source}: unknown key {sorted(unknown)[0]!r}; expected [sweep], [base], [ranges]")
    top = dict(data.get("sweep", {}))
    bad = set(top) - _SWEEP_KEYS
    if bad:
        raise ConfigError(f"{source}: unknown key sweep.{sorted(bad)[0]}; expected one of {sorted(_SWEEP_KEYS)}")
    top.update({k: v for k, v in overrides.items() if v is not None})
    if "controllers" in top:
        top["controllers"] = tuple(top["controllers"])
    if "ranges" not in data and "base" not in data:
        data = {**data, "ranges": DEFAULT_RANGES}
    space = load_sweep_space(data, source=source)
    return SweepConfig(space=space, **top)


# ------------------------------------------------------------------ one task
def make_tasks(config: SweepConfig, gains: dict[str, Any]) -> list[dict[str, Any]]:
    """Every (sample, controller) task, in order; each a plain picklable dict."""
    tasks = []
    for i in range(config.samples):
        case, run_seed = config.space.sample(i, config.seed)
        for ctrl in config.controllers:
            tasks.append(
                {
                    "index": i,
                    "controller": ctrl,
                    "seed": run_seed,
                    "params": dict(case.values),
                    "scenario": config.scenario,
                    "scenario_file": config.scenario_file,
                    "duration": config.duration,
                    "gains": gains,
                }
            )
    return tasks


def _scenario(task: dict[str, Any]):
    from cooparm_mj.scenario import load_scenario, with_overrides

    scenario = load_scenario(task["scenario"], path=task.get("scenario_file"))
    scenario = with_overrides(scenario, duration=task["duration"])
    return with_overrides(scenario, gains=task["gains"]) if task["gains"] is not None else scenario


def _exc_line(exc: BaseException) -> str:
    """An exception in one line: its type and the first line of its message."""
    return f"{type(exc).__name__}: {exc}".strip().splitlines()[0]


def failed_row(task: dict[str, Any], reason: str) -> dict[str, Any]:
    return {
        "index": task["index"],
        "controller": task["controller"],
        "seed": task["seed"],
        "params": task["params"],
        "status": "failed",
        "meets_bound": False,
        "reason": reason,
        "metrics": {},
        "timing": {},
    }


def run_task(task: dict[str, Any]) -> dict[str, Any]:
    """Run one task in this process and return its row (a failure becomes a failed row)."""
    from cooparm_mj.mismatch_run import run_case

    try:
        case = MismatchCase(f"sample{task['index']}", task["params"])
        with tempfile.TemporaryDirectory(prefix="cooparm-sweep-") as out:
            m = run_case(_scenario(task), case, Path(out), controller=task["controller"], seed=task["seed"])
    except Exception as exc:  # the row says why; the sweep goes on
        return failed_row(task, _exc_line(exc))
    timing = {k: m.pop(k, None) for k in _TIMING}
    m.pop("gains", None)
    reason = m.get("bound_reason") or m.get("reason", "")
    return {
        "index": task["index"],
        "controller": task["controller"],
        "seed": task["seed"],
        "params": task["params"],
        "status": m["status"],
        "meets_bound": bool(m["meets_bound"]),
        "reason": reason,
        "metrics": m,
        "timing": timing,
    }


# ------------------------------------------------------------------ backends
Emit = Callable[[dict[str, Any]], None]


def _serve(conn, task_fn: Callable[[dict[str, Any]], dict[str, Any]], parent: int) -> None:
    """A worker process: run the tasks that arrive on ``conn`` one at a time and send back
    ``("row", row)`` or ``("error", reason)``, until ``None`` arrives or the sweep's process is gone
    (then it exits at once, even in the middle of a task, so that no worker outlives its sweep)."""
    import os
    import threading

    def watch_parent() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch_parent, daemon=True).start()
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        try:
            reply = ("row", task_fn(task))
        except Exception as exc:  # the row says why; the worker goes on
            reply = ("error", _exc_line(exc))
        conn.send(reply)


class _Worker:
    """One spawned process of :func:`run_local` with the pipe it takes tasks from; it runs one task
    at a time, so a death or a timeout is that task's alone."""

    def __init__(self, ctx, task_fn) -> None:
        import os

        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_serve, args=(child, task_fn, os.getpid()), daemon=True)
        self.proc.start()
        child.close()
        self.task: dict[str, Any] | None = None
        self.started = 0.0

    def submit(self, task: dict[str, Any]) -> None:
        self.task, self.started = task, time.monotonic()
        self.conn.send(task)

    def stop(self, *, kill: bool) -> None:
        if kill:
            self.proc.kill()
        else:
            try:
                self.conn.send(None)
            except OSError:
                pass
        self.proc.join(timeout=10)
        self.conn.close()


def run_local(tasks, *, workers: int, timeout: float, emit: Emit, task_fn=run_task) -> None:
    """Tasks on ``workers`` spawned processes, one task per process at a time, so that each task's
    timeout counts from its start. A task that raises costs one failed row; a task whose process
    dies, or that runs past ``timeout``, costs one failed row and that process (a new one takes its
    place). Uses only ``multiprocessing``'s public API."""
    ctx = mp.get_context("spawn")
    pending = deque(tasks)
    idle: list[_Worker] = []
    busy: dict[Any, _Worker] = {}  # the busy worker's pipe -> the worker
    try:
        while pending or busy:
            while pending and len(busy) < workers:
                w = idle.pop() if idle else _Worker(ctx, task_fn)
                w.submit(pending.popleft())
                busy[w.conn] = w
            sentinels = {w.proc.sentinel: w for w in busy.values()}
            ready = mp_connection.wait([*busy, *sentinels], timeout=0.1)
            finished = {busy[r] if r in busy else sentinels[r] for r in ready}
            for w in finished:
                task = w.task
                try:
                    kind, value = w.conn.recv()
                except (EOFError, OSError):  # the process died before it answered
                    busy.pop(w.conn)
                    w.stop(kill=True)
                    emit(failed_row(task, "worker process died (killed or crashed)"))
                    continue
                busy.pop(w.conn)
                if w.proc.is_alive():
                    idle.append(w)
                else:  # answered, then died
                    w.stop(kill=True)
                emit(value if kind == "row" else failed_row(task, value))
            now = time.monotonic()
            for conn, w in list(busy.items()):
                if now - w.started > timeout:
                    busy.pop(conn)
                    w.stop(kill=True)
                    emit(failed_row(w.task, f"timeout: no result after {timeout:g} s"))
    finally:
        for w in busy.values():
            w.stop(kill=True)
        for w in idle:
            w.stop(kill=False)


def check_ray_address(address: str) -> None:
    """ConfigError unless something listens at ``address`` (``host:port`` or ``ray://host:port``)."""
    if address == "auto":
        return
    hostport = address.split("://", 1)[-1]
    host, _, port = hostport.rpartition(":")
    if not host or not port.isdigit():
        raise ConfigError(f"--address {address!r}: expected host:port or ray://host:port")
    try:
        with socket.create_connection((host, int(port)), timeout=3.0):
            pass
    except OSError as exc:
        raise ConfigError(f"--address {address!r}: no Ray cluster reachable there ({exc.strerror or exc})") from None


def _start_ray(address: str | None, workers: int) -> str | None:
    """Connect to Ray: ``"started"`` if this call started a local cluster (which must then be
    stopped), ``"joined"`` if it connected to the one at ``address``, ``None`` if Ray was already
    initialised by the caller (left as it is).

    Without ``address`` a new local cluster is started with ``workers`` CPUs, explicitly
    (``address="local"``), never one that ``RAY_ADDRESS`` or ``/tmp/ray/ray_current_cluster`` point
    at, with the dashboard off and Ray's usage statistics off unless the user turned them on. Only
    ``ray.init``'s public arguments are used, so the start takes as long as Ray's own (about 1-2 s):
    for short sweeps, start a cluster once (``ray start --head``) and join it with ``--address``."""
    import os

    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    import ray

    if ray.is_initialized():
        return None
    if address:
        try:
            ray.init(address=address, include_dashboard=False, log_to_driver=False)
        except (ConnectionError, RuntimeError) as exc:
            raise ConfigError(
                f"--address {address!r}: could not join the Ray cluster there ({_join_reason(exc)})"
            ) from None
        return "joined"
    ray.init(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False)
    return "started"


def _join_reason(exc: BaseException) -> str:
    """Why ``ray.init(address=...)`` failed, in one line (Ray chains a multi-line traceback)."""
    text = "\n".join(str(e) for e in (exc, exc.__cause__, exc.__context__) if e is not None)
    if "AuthenticationError" in text or "InvalidAuthToken" in text:
        return (
            "it requires token authentication: set RAY_AUTH_MODE=token, with its token in "
            "~/.ray/auth_token or RAY_AUTH_TOKEN"
        )
    return _exc_line(exc)


def _stop_ray(how: str | None) -> None:
    """Undo :func:`_start_ray`: disconnect; if this sweep started the cluster, ``ray.shutdown`` also
    stops its processes, and waits for them to exit. A joined cluster, or a Ray the caller
    initialised, stays as it was."""
    import ray

    if how is not None:
        ray.shutdown(wait_for_processes=how == "started")


def _ray_reason(exc: Exception) -> str:
    """One line for a Ray task that failed: what the task raised (a ``RayTaskError`` wraps it in a
    first line that only names the task, pid and address), or Ray's own error, e.g. a dead worker."""
    cause = getattr(exc, "cause", None)
    if isinstance(cause, BaseException):
        exc = cause
    return _exc_line(exc)


def run_ray(tasks, *, workers: int, timeout: float, emit: Emit, task_fn=run_task, address: str | None = None) -> None:
    """The same tasks as Ray tasks (``num_cpus=1``, no retries), at most ``workers`` in flight, on the
    cluster at ``address`` or on a local one started (and stopped) here."""
    import ray

    how = _start_ray(address, workers)
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(task_fn)
        pending = deque(tasks)
        inflight: dict[Any, tuple[dict[str, Any], float]] = {}
        while pending or inflight:
            while pending and len(inflight) < workers:
                t = pending.popleft()
                inflight[remote.remote(t)] = (t, time.monotonic())
            ready, _ = ray.wait(list(inflight), num_returns=1, timeout=0.1)
            for ref in ready:
                t, _ = inflight.pop(ref)
                try:
                    emit(ray.get(ref))
                except Exception as exc:
                    emit(failed_row(t, _ray_reason(exc)))
            now = time.monotonic()
            for ref, (t, t0) in list(inflight.items()):
                if now - t0 > timeout:
                    ray.cancel(ref, force=True)
                    inflight.pop(ref)
                    emit(failed_row(t, f"timeout: no result after {timeout:g} s"))
    finally:
        _stop_ray(how)


# ------------------------------------------------------------------ the sweep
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
    progress: bool = False,
) -> dict[str, Any]:
    """Run (or resume) the sweep into ``out_dir``; returns the summary. Bad input raises ConfigError
    before any run starts."""
    if backend not in ("local", "ray"):
        raise ConfigError(f"--backend {backend!r}: expected 'local' or 'ray'")
    if not (isinstance(workers, int) and workers >= 1):
        raise ConfigError(f"--workers {workers!r}: expected an integer >= 1")
    if address is not None and backend != "ray":
        raise ConfigError(f"--address {address!r}: only with --backend ray")
    if backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ConfigError(
                "--backend ray: the package 'ray' is not installed (pip install 'cooparm[ray]')"
            ) from None
        if address:
            check_ray_address(address)
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {str(out_dir)!r} cannot be written: {exc.strerror}") from None
    table, meta = out_dir / sweep_table.TABLE, out_dir / "sweep.json"
    done_rows = sweep_table.read_rows(table)
    if done_rows and not resume:
        raise ConfigError(f"--out {str(out_dir)!r} already holds a sweep table: expected --resume or a new folder")
    if resume and meta.exists():
        before = json.loads(meta.read_text())
        if before != config.identity():
            raise ConfigError(f"--resume: {str(meta)!r} describes another sweep; expected the same configuration")
    meta.write_text(json.dumps(config.identity(), indent=1))
    gains = None
    if config.gains == "designed":
        from cooparm_mj.mismatch_run import designed_gains

        gains = designed_gains(
            _scenario(
                {
                    "scenario": config.scenario,
                    "scenario_file": config.scenario_file,
                    "duration": config.duration,
                    "gains": None,
                }
            )
        )
    have = {sweep_table.key(r) for r in done_rows}
    tasks = [t for t in make_tasks(config, gains) if sweep_table.key(t) not in have]
    writer = sweep_table.TableWriter(table)
    count = [0]

    def emit(row: dict[str, Any]) -> None:
        writer.write(row)
        count[0] += 1
        if progress:
            print(
                f"[{count[0]}/{len(tasks)}] sample {row['index']} {row['controller']}: {row['status']}"
                + (f" ({row['reason']})" if row["status"] == "failed" else ""),
                file=sys.stderr,
                flush=True,
            )

    try:
        if backend == "local":
            run_local(tasks, workers=workers, timeout=config.timeout_s, emit=emit, task_fn=task_fn)
        else:
            run_ray(tasks, workers=workers, timeout=config.timeout_s, emit=emit, task_fn=task_fn, address=address)
    finally:
        writer.close()
    rows = sorted(sweep_table.read_rows(table), key=sweep_table.key)
    summary = sweep_table.summarise(rows, ranges=dict(config.space.ranges))
    from cooparm_mj.provenance import provenance

    record = {"provenance": provenance(extra=("ray",)), "backend": backend, "controllers": summary}
    (out_dir / "summary.json").write_text(json.dumps(record, indent=1))
    if plots:
        sweep_table.plot_errors(rows, list(config.space.ranges), out_dir)
    return summary


def cmd_sweep(args: argparse.Namespace) -> int:
    config = load_sweep_config(
        args.config,
        samples=args.samples,
        seed=args.seed,
        duration=args.duration,
        controllers=args.controllers.split(",") if args.controllers else None,
    )
    summary = run_sweep(
        config,
        args.out,
        backend=args.backend,
        workers=args.workers,
        resume=args.resume,
        address=args.address,
        progress=not args.quiet,
    )
    print(sweep_table.format_summary(summary))
    print(f"wrote {args.out}/: {sweep_table.TABLE}, summary.json, sweep.json, error_vs_*.png")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="Monte Carlo robustness sweep over model mismatch (local pool or Ray)")
    p.add_argument("--config", type=Path, help="sweep TOML file (default: the sliding-mode design box)")
    p.add_argument("--samples", type=int, help="number of samples (default: the file's, or 16)")
    p.add_argument("--seed", type=int, help="sweep seed (default: the file's, or 0)")
    p.add_argument("--duration", type=float, help="simulated time per run, s")
    p.add_argument("--controllers", help="comma-separated, e.g. smc-sat,ct")
    p.add_argument("--backend", choices=("local", "ray"), default="local")
    p.add_argument("--workers", type=int, default=2, help="parallel runs (processes or Ray tasks)")
    p.add_argument("--out", type=Path, default=Path("runs/sweep"))
    p.add_argument("--resume", action="store_true", help="skip runs already in DIR/runs.jsonl")
    p.add_argument("--address", help="Ray cluster to join (host:port); default: start a local one")
    p.add_argument("--quiet", action="store_true", help="no per-run progress lines")
    p.set_defaults(func=cmd_sweep)


def main(argv: list[str] | None = None) -> int:
    """``python -m cooparm_mj.sweep ...`` until ``cooparm sweep`` is wired into ``cooparm_mj.cli``."""
    parser = argparse.ArgumentParser(prog="cooparm")
    add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["sweep", *(sys.argv[1:] if argv is None else argv)])
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f"cooparm: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
