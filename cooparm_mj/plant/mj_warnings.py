"""MuJoCo's warnings counted instead of printed.

MuJoCo reports a warning (an unstable state, a non-convex line search, ...) through
``mju_user_warning``; by default it prints one line per occurrence, so a run whose plant blows up
prints hundreds of thousands of lines. :func:`counting` installs a handler through the public
``mujoco.set_mju_user_warning`` that counts each message instead (the text before its
``Time = ...``), and restores the previous handler on exit. The handler is per process, like
MuJoCo's. ``mjData.warning`` keeps MuJoCo's own per-kind counters beside it (``Plant.warnings``).
"""

from __future__ import annotations

import contextlib
import threading
from collections import Counter
from collections.abc import Iterator

import mujoco

__all__ = ["WarningCount", "counting"]


class WarningCount:
    """Warnings seen while :func:`counting` was active: ``by_message`` (text -> count), ``total``."""

    def __init__(self) -> None:
        self.by_message: Counter[str] = Counter()
        self._lock = threading.Lock()

    def add(self, message: str) -> None:
        text = message.split(" Time = ")[0].strip()
        with self._lock:
            self.by_message[text] += 1

    @property
    def total(self) -> int:
        return sum(self.by_message.values())

    def summary(self) -> dict[str, int]:
        """The messages, most frequent first."""
        return dict(self.by_message.most_common())


@contextlib.contextmanager
def counting() -> Iterator[WarningCount]:
    """Count MuJoCo's warnings (module docstring) while the block runs."""
    count = WarningCount()
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(count.add)
    try:
        yield count
    finally:
        mujoco.set_mju_user_warning(previous)
