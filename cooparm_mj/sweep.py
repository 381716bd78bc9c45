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
import socket
import sys
import tempfile
import time
import tomllib
from collections import deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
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
        return failed_row(task, f"{type(exc).__name__}: {exc}".splitlines()[0])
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


def _kill_pool(pool: ProcessPoolExecutor) -> None:
    """Kill the pool's worker processes (Python < 3.14 has no public API: ``_processes``) and drop it."""
    for proc in list(getattr(pool, "_processes", {}).values()):
        proc.kill()
    pool.shutdown(wait=False, cancel_futures=True)


def run_local(tasks, *, workers: int, timeout: float, emit: Emit, task_fn=run_task) -> None:
    """Tasks on a spawn-context process pool, at most ``workers`` in flight (so each is running and
    its timeout counts from submission)."""
    ctx = mp.get_context("spawn")
    pending, suspects = deque(tasks), deque()
    inflight: dict[Any, tuple[dict[str, Any], float, bool]] = {}
    pool = None
    try:
        while pending or suspects or inflight:
            if pool is None:
                pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
            if suspects:  # re-run the tasks that were in flight when a worker died, one at a time
                if not inflight:
                    t = suspects.popleft()
                    inflight[pool.submit(task_fn, t)] = (t, time.monotonic(), True)
            else:
                while pending and len(inflight) < workers:
                    t = pending.popleft()
                    inflight[pool.submit(task_fn, t)] = (t, time.monotonic(), False)
            done, _ = wait(list(inflight), timeout=0.1, return_when=FIRST_COMPLETED)
            broken = False
            for fut in done:
                t, _, alone = inflight.pop(fut)
                try:
                    emit(fut.result())
                except BrokenProcessPool:
                    broken = True
                    inflight[fut] = (t, 0.0, alone)  # handled below with the rest of the pool
                except Exception as exc:
                    emit(failed_row(t, f"{type(exc).__name__}: {exc}".splitlines()[0]))
            if broken:
                lost = list(inflight.values())
                inflight.clear()
                if len(lost) == 1:
                    emit(failed_row(lost[0][0], "worker process died (killed or crashed)"))
                else:
                    suspects.extend(t for t, _, _ in lost)
                _kill_pool(pool)
                pool = None
                continue
            now = time.monotonic()
            late = [f for f, (_, t0, _) in inflight.items() if now - t0 > timeout]
            if late:
                for f in late:
                    emit(failed_row(inflight.pop(f)[0], f"timeout: no result after {timeout:g} s"))
                for t, _, alone in inflight.values():  # innocent: run again
                    (suspects if alone else pending).appendleft(t)
                inflight.clear()
                _kill_pool(pool)
                pool = None
    finally:
        if pool is not None:
            _kill_pool(pool) if inflight else pool.shutdown(wait=True)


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
    at. Ray's usage statistics are off unless the user turned them on, and the node is given the
    loopback address (which Ray 2.60 replaces with the machine's own address); two of the start's
    waits are shortened (:func:`_quick_local_start`)."""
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
    with _quick_local_start():
        _init_local(ray, workers)
    return "started"


def _init_local(ray, workers: int) -> None:
    ray.init(
        address="local",
        num_cpus=workers,
        _node_ip_address="127.0.0.1",
        include_dashboard=False,
        log_to_driver=False,
        _system_config={
            # Connecting to a local socket (e.g. the raylet to its object store) is retried every 1 s
            # by default; the first attempt races the socket's creation and lost in about 4 of 10
            # starts here, costing the start a whole second. Retry every 50 ms, within the same 10 s.
            "raylet_client_connect_timeout_milliseconds": 50,
            "raylet_client_num_connect_attempts": 200,
            # No task events: they only feed the dashboard and the state API (off / unused here), and
            # flushing them made the driver's disconnect take 0.25 s instead of 0.01 s.
            "task_events_report_interval_ms": 0,
        },
    )


@contextmanager
def _quick_local_start():
    """Two waits that ``ray.init`` makes when it starts a local cluster, shortened while it runs
    (both through Ray's private modules; if those ever move, the start is the plain, slower one).

    - Ray checks that the raylet has registered with the GCS by one call that, if it has not yet,
      sleeps a whole second before it asks again; the raylet registers about 0.45 s after it
      starts (once its Python agents are up), so the start always lost about 0.5 s. Here the GCS is
      asked every 20 ms first (up to the same 30 s), and Ray's call then finds the node at once.
    - Ray starts the dashboard's API server even with ``include_dashboard=False``, with only its
      usage-statistics module, and waits about 0.4 s for it to come up before it starts the raylet.
      With the dashboard off and usage statistics off (the sweep's default), that process has
      nothing to do, so it is not started. If the user turned usage statistics on, it is.

    Measured here: ``ray.init`` of a local cluster from 1.84 s to 1.05 s (medians of 3 starts)."""
    import os

    try:
        from ray._private import node as ray_node
        from ray._private import services
        from ray._raylet import GcsClient, NodeID
        from ray.core.generated.gcs_pb2 import GcsNodeInfo
        from ray.core.generated.gcs_service_pb2 import GetAllNodeInfoRequest
    except ImportError:
        yield
        return
    get_node, start_api_server = services.get_node, ray_node.Node.start_api_server

    def polled_get_node(gcs_address, node_id):
        try:
            client = GcsClient(address=gcs_address)
            only = [GetAllNodeInfoRequest.NodeSelector(node_id=NodeID.from_hex(node_id).binary())]
            deadline = time.monotonic() + 30.0
            while time.monotonic() < deadline and not client.get_all_node_info(
                timeout=1, node_selectors=only, state_filter=GcsNodeInfo.GcsNodeState.ALIVE
            ):
                time.sleep(0.02)
        except Exception:  # any doubt: Ray's own call below waits and reports as it always did
            pass
        return get_node(gcs_address, node_id)

    def no_api_server(self, *, include_dashboard, raise_on_failure):
        if include_dashboard or os.environ.get("RAY_USAGE_STATS_ENABLED") != "0":
            return start_api_server(self, include_dashboard=include_dashboard, raise_on_failure=raise_on_failure)
        return None

    services.get_node, ray_node.Node.start_api_server = polled_get_node, no_api_server
    try:
        yield
    finally:
        services.get_node, ray_node.Node.start_api_server = get_node, start_api_server


def _join_reason(exc: BaseException) -> str:
    """Why ``ray.init(address=...)`` failed, in one line (Ray chains a multi-line traceback)."""
    text = "\n".join(str(e) for e in (exc, exc.__cause__, exc.__context__) if e is not None)
    if "AuthenticationError" in text or "InvalidAuthToken" in text:
        return (
            "it requires token authentication: set RAY_AUTH_MODE=token, with its token in "
            "~/.ray/auth_token or RAY_AUTH_TOKEN"
        )
    return f"{type(exc).__name__}: {exc}".strip().splitlines()[0]


def _stop_ray(how: str | None) -> None:
    """Undo :func:`_start_ray`: disconnect, and if it started the cluster, stop all the cluster's
    processes and wait for them to exit.

    ``ray.shutdown()`` stops the processes one after the other, each with SIGTERM and up to 1 s of
    grace. The autoscaler monitor uses all of it: on SIGTERM it tries to report to the GCS that was
    stopped just before it. A one-machine cluster has nothing to autoscale, so the monitor is killed
    first (through Ray's private process table; if that ever moves, the shutdown is the plain,
    slower one). This takes the shutdown from about 1.05 s to 0.06 s here."""
    import ray

    if how is None:
        return
    if how == "started":
        try:
            from ray._private import ray_constants
            from ray._private import worker as ray_worker

            node = ray_worker._global_node
            for info in node.all_processes.get(ray_constants.PROCESS_TYPE_MONITOR, []) if node else []:
                info.process.kill()
                info.process.wait(timeout=10)
        except Exception:  # only an optimisation: ray.shutdown() below stops it anyway
            pass
        try:
            ray.shutdown(wait_for_processes=True)
            return
        except TypeError:  # a Ray without wait_for_processes
            pass
    ray.shutdown()


def _ray_reason(exc: Exception) -> str:
    """One line for a Ray task that failed: what the task raised (a ``RayTaskError`` wraps it in a
    first line that only names the task, pid and address), or Ray's own error, e.g. a dead worker."""
    cause = getattr(exc, "cause", None)
    if isinstance(cause, BaseException):
        exc = cause
    return f"{type(exc).__name__}: {exc}".strip().splitlines()[0]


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
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=1))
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
