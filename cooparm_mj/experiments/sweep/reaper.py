"""A guard for the Ray cluster a sweep starts itself: when the sweep's process dies without stopping
it (SIGKILL), nothing of the cluster is left.

Ray ties its GCS, raylet and workers to the process that started them, but not the dashboard agent
and the runtime-environment agent, which outlive a killed sweep. The guard is a small process
(``python -m cooparm_mj.experiments.sweep.reaper PID WORK_DIR``) that the sweep starts with a pipe
on its stdin once the cluster is up. Every 0.2 s it records the processes under ``PID`` (from
``/proc``: Linux only; elsewhere it only waits); when the pipe closes without the word ``stop``
(the sweep died), it kills each recorded process that is still the same process (same start time)
and removes ``WORK_DIR``, the sweep's folder of runs in progress. After a normal end the sweep
writes ``stop`` and the guard exits without touching anything.
"""

from __future__ import annotations

import os
import select
import shutil
import signal
import sys
from pathlib import Path

__all__ = ["descendants", "main"]


def _stat(pid: int) -> tuple[int, str] | None:
    """``(parent pid, start time)`` of ``pid`` from ``/proc/PID/stat``, or None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2 :].split()  # after "pid (name) ": state, ppid, ..., starttime
    return int(fields[1]), fields[19]


def descendants(root: int) -> dict[int, str]:
    """The processes under ``root`` now, as pid -> start time (empty without ``/proc``)."""
    if not os.path.isdir("/proc"):
        return {}
    children: dict[int, list[tuple[int, str]]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit() and (st := _stat(int(entry))) is not None:
            children.setdefault(st[0], []).append((int(entry), st[1]))
    out: dict[int, str] = {}
    todo = [root]
    while todo:
        for pid, start in children.get(todo.pop(), []):
            if pid not in out:
                out[pid] = start
                todo.append(pid)
    return out


def main(argv: list[str]) -> int:
    root, work = int(argv[0]), (argv[1] if len(argv) > 1 and argv[1] else None)
    known: dict[int, str] = {}
    while True:
        known.update(descendants(root))
        known.pop(os.getpid(), None)
        ready, _, _ = select.select([sys.stdin], [], [], 0.2)
        if ready:
            line = sys.stdin.readline()
            if line.strip() == "stop":
                return 0
            if line == "":  # the sweep's end of the pipe closed: it died
                break
    for pid, start in known.items():
        st = _stat(pid)
        if st is not None and st[1] == start:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
    if work is not None:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the sweep's; the guard waits for its end
    sys.exit(main(sys.argv[1:]))
