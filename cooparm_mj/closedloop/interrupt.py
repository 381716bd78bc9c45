"""Ending a run cleanly on SIGINT or SIGTERM.

:func:`stop_on_signals` installs handlers that only *record* the first SIGINT (Ctrl-C) or SIGTERM;
the closed loop (``run_closed_loop(stop=...)``) reads the record once per control tick and ends the
run there with status ``"interrupted"``, so that what ran is saved whole: the Rerun recording is
closed with its footer, ``metrics.json``, ``timeseries.npz`` and the figures are written. A second
signal does not wait: Ctrl-C raises ``KeyboardInterrupt`` and SIGTERM raises ``SystemExit(128 +
15)``, both exceptions, so that every ``finally`` runs on the way out and no staging or temporary
folder is left (a bare SIGTERM would end the process without them). A signal the process ignores
stays ignored. Signal
handlers exist only in the main thread: elsewhere the block runs without them.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["StopRequest", "stop_on_signals"]


class StopRequest:
    """``reason``: "" until a signal arrived, then e.g. ``"interrupted by SIGTERM"``; ``signum``."""

    def __init__(self) -> None:
        self.reason = ""
        self.signum: int | None = None


@contextlib.contextmanager
def stop_on_signals(signals=(signal.SIGINT, signal.SIGTERM)) -> Iterator[StopRequest]:
    """A :class:`StopRequest` that the first of ``signals`` fills in while the block runs (module
    docstring); the previous handlers are restored on exit."""
    stop = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    # a signal this process was told to ignore (nohup, a background job) stays ignored
    previous = {s: h for s in signals if (h := signal.getsignal(s)) is not signal.SIG_IGN}

    def restore() -> None:
        for s, handler in previous.items():
            signal.signal(s, handler)

    def again(signum, frame) -> None:
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise SystemExit(128 + signum)

    def record(signum, frame) -> None:
        if not stop.reason:
            stop.signum = signum
            stop.reason = f"interrupted by {signal.Signals(signum).name}"
        for s in previous:
            signal.signal(s, again)

    for s in previous:
        signal.signal(s, record)
    try:
        yield stop
    finally:
        restore()
