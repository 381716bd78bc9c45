"""The local backend: tasks on spawned worker processes of this machine."""

from __future__ import annotations

import multiprocessing as mp
import multiprocessing.connection as mp_connection
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from cooparm_mj.experiments.sweep.tasks import RUN_PREFIX, _exc_line, failed_row, run_task

__all__ = ["run_local", "START_TIMEOUT_S"]

Emit = Callable[[dict[str, Any]], None]
# s a worker may take to start a task handed to it (at least; ``timeout`` if longer): a new process's
# start-up, its imports, took 3-5 s on a 2-core machine at load average 2.5-3.4, and is not the task's time
START_TIMEOUT_S = 120.0


def _remove_own_runs(work_dir: str | None) -> None:
    """Remove this process's run folders under the sweep's ``work_dir`` (and the folder itself
    when that leaves it empty)."""
    import os
    import shutil
    from pathlib import Path

    if work_dir is None:
        return
    own = f"{RUN_PREFIX}{os.getpid()}-*"
    for pattern in (own, f".{own}"):  # the run's folder, and the one it is being saved into
        try:  # another worker may remove work_dir meanwhile (once its own runs are gone)
            folders = list(Path(work_dir).glob(pattern))
        except OSError:
            folders = []
        for folder in folders:
            shutil.rmtree(folder, ignore_errors=True)
    try:
        os.rmdir(work_dir)
    except OSError:
        pass  # another worker's run is still there, or it is gone already


def _serve(conn, task_fn: Callable[[dict[str, Any]], dict[str, Any]], parent: int) -> None:
    """A worker process: run the tasks that arrive on ``conn`` one at a time, sending ``("started",
    None)`` on receipt of each (its timeout counts from there) and then ``("row", row)`` or
    ``("error", reason)``, until ``None`` arrives or the sweep's process is gone
    (then it removes its run's folder and exits at once, even in the middle of a task, so that
    nothing of it outlives its sweep). Ctrl-C is the sweep's to handle: a worker ignores SIGINT (the
    terminal sends it to the whole process group) and is stopped by the sweep."""
    import os
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    current: dict[str, Any] = {}

    def watch_parent() -> None:
        while os.getppid() == parent:
            time.sleep(0.2)
        _remove_own_runs(current.get("work_dir"))
        os._exit(1)

    threading.Thread(target=watch_parent, daemon=True).start()
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):  # the sweep closed the pipe, or died (connection reset)
            _remove_own_runs(current.get("work_dir"))
            return
        if task is None:
            return
        current["work_dir"] = task.get("work_dir")
        try:
            conn.send(("started", None))
        except OSError:  # the sweep is gone (killed): nothing of this task was made yet
            return
        try:
            reply = ("row", task_fn(task))
        except Exception as exc:  # the row says why; the worker goes on
            reply = ("error", _exc_line(exc))
        try:
            conn.send(reply)
        except OSError:  # the sweep is gone (killed): leave nothing behind, quietly
            _remove_own_runs(current.get("work_dir"))
            return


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
        self.handed = 0.0  # when the task was handed over (monotonic s)
        self.started: float | None = None  # when the worker said it started it, or None before

    def submit(self, task: dict[str, Any]) -> None:
        self.task, self.handed, self.started = task, time.monotonic(), None
        self.conn.send(task)

    def overdue(self, now: float, timeout: float) -> str | None:
        """Why the task has run out of time, or None: ``timeout`` s since the worker started it, or,
        for a worker that never starts it (e.g. stuck in its own start-up), ``START_TIMEOUT_S`` (or
        ``timeout`` if longer) since its hand-over."""
        if self.started is not None:
            return f"timeout: no result after {timeout:g} s" if now - self.started > timeout else None
        start_timeout = max(timeout, START_TIMEOUT_S)
        if now - self.handed > start_timeout:
            return f"timeout: the worker did not start the task within {start_timeout:g} s"
        return None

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
    timeout counts from its start: the worker says when it receives the task, so a new process's
    start-up (its imports, seconds on a loaded machine) is not the task's time. A task that raises
    costs one failed row; a task whose process dies, or that runs past ``timeout``, costs one failed
    row and that process (a new one takes its place), as does one whose worker has not started it
    :data:`START_TIMEOUT_S` (or ``timeout`` if longer) after its hand-over. Uses only
    ``multiprocessing``'s public API."""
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
                if kind == "started":  # the task runs from now; a death is seen at the next recv
                    w.started = time.monotonic()
                    continue
                busy.pop(w.conn)
                if w.proc.is_alive():
                    idle.append(w)
                else:  # answered, then died
                    w.stop(kill=True)
                emit(value if kind == "row" else failed_row(task, value))
            now = time.monotonic()
            for conn, w in list(busy.items()):
                reason = w.overdue(now, timeout)
                if reason is not None:
                    busy.pop(conn)
                    w.stop(kill=True)
                    emit(failed_row(w.task, reason))
    finally:
        for w in busy.values():
            w.stop(kill=True)
        for w in idle:
            w.stop(kill=False)
