"""One way to write and read the project's result files: atomically, as strict JSON.

* :func:`atomic_write` writes a file the way pip installs and SQLite commits: into a temporary file
  in the same folder, flushed and ``fsync``'ed, then renamed onto the target (and the folder
  ``fsync``'ed), so the target holds either its earlier contents or the new ones, never half of
  them. A full disk, a path that is too long or a folder that cannot be written is a one-line
  :class:`~controllers.errors.ConfigError` naming the path, and the earlier file is left as it was.
* :func:`dumps_strict` writes strict JSON (RFC 8259): non-finite numbers become ``null``, numpy
  scalars Python numbers; :func:`loads_strict` refuses the ``NaN`` / ``Infinity`` tokens that
  Python's ``json`` accepts, and nesting deeper than :data:`MAX_JSON_DEPTH`.
* :func:`markdown_cell` escapes text for one cell of a Markdown table (pipes, newlines, HTML).
* :func:`check_regular_file` refuses an input that is not a regular file (a FIFO, a device such as
  ``/dev/zero``, a folder) or larger than a bound, before it is opened for reading.
"""

from __future__ import annotations

import json
import math
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from controllers.errors import ConfigError

__all__ = [
    "atomic_write",
    "check_regular_file",
    "dumps_strict",
    "loads_strict",
    "markdown_cell",
    "MAX_INPUT_BYTES",
    "MAX_JSON_DEPTH",
    "strict",
]

MAX_INPUT_BYTES = 64 * 2**20  # an input file (TOML, a table line's file) larger than this is refused
MAX_JSON_DEPTH = 64  # the project's own files nest a few levels; deeper is not a file it wrote


def _os_reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def atomic_write(path: str | Path, data: bytes | str | Callable[[Path], None], *, what: str = "file") -> Path:
    """Write ``data`` (bytes, text as UTF-8, or a function that writes a given temporary path, e.g.
    ``fig.savefig``) to ``path`` atomically (module docstring); returns ``path``. A link is followed
    (the file it names is replaced); a character device such as ``/dev/null`` is written to, never
    replaced; any other file that is not a regular file is refused.

    Raises:
        ConfigError: the file cannot be written (full disk, too long a name, no permission): one
            line naming ``what`` and ``path``; ``path`` keeps its earlier contents, no temporary
            file is left.
    """
    path = Path(path)
    if path.is_symlink():  # the file it points to is replaced, not the link
        path = path.resolve()
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        raise ConfigError(f"{what} {str(path)!r} cannot be written: {_os_reason(exc)}") from None
    if mode is not None and not stat.S_ISREG(mode):
        if not stat.S_ISCHR(mode):  # a folder, a FIFO (would block), a socket
            raise ConfigError(f"{what} {str(path)!r} is not a regular file: expected a file path")
        try:  # a character device (/dev/null, /dev/full) is written as it is, never replaced
            if callable(data):
                data(path)
            else:
                with open(path, "wb") as f:
                    f.write(data.encode("utf-8") if isinstance(data, str) else data)
        except OSError as exc:
            raise ConfigError(f"{what} {str(path)!r} cannot be written: {_os_reason(exc)}") from None
        return path
    folder = path.absolute().parent
    try:
        fd, tmp_name = tempfile.mkstemp(dir=folder, prefix=f".{path.name[:40]}.", suffix=".tmp")
    except OSError as exc:
        raise ConfigError(f"{what} {str(path)!r} cannot be written: {_os_reason(exc)}") from None
    tmp = Path(tmp_name)
    try:
        if callable(data):
            os.close(fd)
            data(tmp)
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
        else:
            with os.fdopen(fd, "wb") as f:
                f.write(data.encode("utf-8") if isinstance(data, str) else data)
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise ConfigError(f"{what} {str(path)!r} cannot be written: {_os_reason(exc)}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    try:  # the rename itself is durable once the folder is
        dir_fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError:
        pass  # a file system that cannot fsync a folder: the rename is still atomic
    return path


def strict(x: Any) -> Any:
    """``x`` with every non-finite float as None, numpy scalars and arrays as Python numbers and
    lists, tuples as lists: what strict JSON can hold."""
    if isinstance(x, dict):
        return {str(k): strict(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [strict(v) for v in x]
    if isinstance(x, np.ndarray):
        return strict(x.tolist())
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def dumps_strict(x: Any, **kwargs: Any) -> str:
    """``x`` as strict JSON (:func:`strict`, then ``allow_nan=False``)."""
    return json.dumps(strict(x), allow_nan=False, **kwargs)


def _refuse_constant(token: str) -> Any:
    raise ValueError(f"{token} is not JSON (strict JSON has no non-finite numbers)")


def _depth(x: Any, limit: int) -> int:
    """The nesting depth of ``x``, counted up to ``limit + 1``."""
    todo, deepest = [(x, 1)], 0
    while todo:
        item, d = todo.pop()
        if isinstance(item, (dict, list)):
            deepest = max(deepest, d)
            if deepest > limit:
                return deepest
            todo.extend((v, d + 1) for v in (item.values() if isinstance(item, dict) else item))
    return deepest


def loads_strict(text: str | bytes, *, what: str = "JSON") -> Any:
    """Strict JSON: ``NaN``, ``Infinity`` and nesting beyond :data:`MAX_JSON_DEPTH` refused.

    Raises:
        ValueError: with one line saying what is wrong (``json.JSONDecodeError`` for syntax).
    """
    opened = 0
    for ch in text if isinstance(text, str) else text.decode("utf-8", errors="replace"):
        if ch in "[{":
            opened += 1
            if opened > MAX_JSON_DEPTH:  # a cheap upper bound before the parser recurses
                break
    try:
        value = json.loads(text, parse_constant=_refuse_constant)
    except RecursionError:
        raise ValueError(f"{what} nests deeper than {MAX_JSON_DEPTH} levels") from None
    if opened > MAX_JSON_DEPTH and _depth(value, MAX_JSON_DEPTH) > MAX_JSON_DEPTH:
        raise ValueError(f"{what} nests deeper than {MAX_JSON_DEPTH} levels")
    return value


def markdown_cell(value: Any) -> str:
    """``value`` as the text of one Markdown table cell: ``|`` and ``\\`` escaped, line breaks as
    spaces, ``<``, ``>`` and ``&`` as HTML entities, so no value can end its cell, row or table."""
    text = str(value)
    text = text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    text = text.replace("\\", "\\\\").replace("|", "\\|").replace("`", "\\`")
    return " ".join(text.split()) if any(c in text for c in "\r\n\t\v\f\x85\u2028\u2029") else text


def check_regular_file(path: str | Path, *, what: str = "file", max_bytes: int = MAX_INPUT_BYTES) -> Path:
    """``path`` if it is a regular file of at most ``max_bytes``, checked without opening it (a
    FIFO would block an ``open``); else a one-line ConfigError naming it.

    Raises:
        ConfigError: missing, not a regular file (FIFO, device, folder, socket) or too large.
    """
    path = Path(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise ConfigError(f"{what} {str(path)!r} does not exist") from None
    except OSError as exc:
        raise ConfigError(f"{what} {str(path)!r} cannot be read: {_os_reason(exc)}") from None
    if stat.S_ISDIR(st.st_mode):
        raise ConfigError(f"{what} {str(path)!r} is a directory: expected a regular file")
    if not stat.S_ISREG(st.st_mode):
        kind = "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device or socket"
        raise ConfigError(f"{what} {str(path)!r} is {kind}: expected a regular file")
    if st.st_size > max_bytes:
        raise ConfigError(f"{what} {str(path)!r} holds {st.st_size} bytes: expected at most {max_bytes}")
    return path
