"""The Ray backend: tasks on a Ray cluster, joined (``--address``) or started and stopped here."""

from __future__ import annotations

import ipaddress
import os
import socket
import subprocess
import sys
import time
from collections import deque
from typing import Any

from controllers.params import ConfigError
from cooparm_mj.experiments.sweep.local import Emit
from cooparm_mj.experiments.sweep.tasks import _exc_line, failed_row, run_task

__all__ = ["check_ray_address", "LOOPBACK_ENV", "run_ray"]

# Ray's own environment switch, read when ray is imported (the one its error messages tell macOS and
# Windows users to set): "0" keeps every process of a cluster it starts on 127.0.0.1, as Ray does by
# default on macOS and Windows. On Linux Ray otherwise replaces 127.0.0.1 (even ray.init(_node_ip_address="127.0.0.1"))
# with the machine's address, and its GCS and raylet listen on every interface.
LOOPBACK_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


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
    at, on loopback only (:data:`LOOPBACK_ENV`, set while it starts unless the user set it; when
    ``ray`` was imported before, Ray has read it already, and a warning says where the cluster
    listens), with the dashboard off and Ray's usage statistics off unless the user turned them on. Only
    ``ray.init``'s public arguments are used, so the start takes as long as Ray's own (about 1-2 s):
    for short sweeps, start a cluster once (``ray start --head``) and join it with ``--address``."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    loopback = address is None and "ray" not in sys.modules
    if loopback:  # Ray reads this once, when it is imported (module docstring)
        previous = os.environ.get(LOOPBACK_ENV)
        os.environ.setdefault(LOOPBACK_ENV, "0")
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
    try:
        ray.init(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False)
    finally:
        if loopback and previous is None:
            os.environ.pop(LOOPBACK_ENV, None)
    node = ray.util.get_node_ip_address()
    if not ipaddress.ip_address(node).is_loopback:
        print(
            f"cooparm: warning: the sweep's own Ray cluster listens on {node}, not on loopback only: Ray was "
            f"imported before the sweep started it; set {LOOPBACK_ENV}=0 before importing ray",
            file=sys.stderr,
        )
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


def _start_guard(work_dir: str | None) -> subprocess.Popen:
    """The :mod:`~cooparm_mj.experiments.sweep.reaper` of the cluster this process started."""
    args = [sys.executable, "-m", "cooparm_mj.experiments.sweep.reaper", str(os.getpid()), work_dir or ""]
    return subprocess.Popen(args, stdin=subprocess.PIPE, text=True)


def _stop_guard(guard: subprocess.Popen | None) -> None:
    if guard is None:
        return
    try:
        guard.stdin.write("stop\n")
        guard.stdin.close()
    except OSError:
        pass
    guard.wait(timeout=30)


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
    how = _start_ray(address, workers)  # before anything else imports ray (LOOPBACK_ENV)
    import ray

    # a cluster started here is also stopped if this process is killed (SIGKILL)
    guard = _start_guard(tasks[0].get("work_dir") if tasks else None) if how == "started" else None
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
        _stop_guard(guard)
