"""One loader for the project's TOML files and one set of checks for the numbers in them.

Every file format (parameters, presets, scenarios, mismatch cases, sweeps) is read by
:func:`read_toml` and checked for unknown keys by :func:`check_keys`; every number by
:func:`check_number` or :func:`check_vector`. Each failure is a one-line
:class:`~controllers.errors.ConfigError` naming the field, the value and what was expected.
Booleans are not numbers here, although Python counts them as integers. Plug-ins named by
reference (``"package.module:factory"``, ``"file.py:factory"``) are found by :func:`import_reference`.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
import numbers
import stat
import sys
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from controllers.errors import ConfigError

__all__ = [
    "check_integer",
    "check_keys",
    "check_number",
    "check_vector",
    "import_reference",
    "is_number",
    "MAX_TOML_BYTES",
    "read_toml",
]

MAX_TOML_BYTES = 16 * 2**20  # the project's TOML files are a few kB; a larger one is not one of them


def read_toml(path: str | Path, *, what: str = "config file") -> dict[str, Any]:
    """The contents of the TOML file ``path``; a ConfigError when it is missing, unreadable, not a
    regular file (checked before it is opened: a FIFO would block), larger than
    :data:`MAX_TOML_BYTES`, nested too deeply or not valid TOML (``what`` names the kind of file in
    the message)."""
    path = Path(path)
    try:  # a FIFO or a device (/dev/zero) would block or never end: refused before it is opened
        st = path.stat()
        if stat.S_ISREG(st.st_mode) and st.st_size > MAX_TOML_BYTES:
            raise ConfigError(f"{what} {str(path)!r} holds {st.st_size} bytes: expected at most {MAX_TOML_BYTES}")
        if not stat.S_ISREG(st.st_mode) and not stat.S_ISDIR(st.st_mode):
            raise ConfigError(f"{what} {str(path)!r} is not a regular file (a FIFO, device or socket); expected TOML")
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"{what} {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise ConfigError(f"{what} {str(path)!r} is a directory; expected a TOML file") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{what} {str(path)!r} is not a text file; expected TOML") from None
    except OSError as exc:
        raise ConfigError(f"{what} {str(path)!r} cannot be read: {exc.strerror}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{what} {str(path)!r} is not valid TOML: {exc}") from None
    except RecursionError:  # e.g. thousands of nested arrays
        raise ConfigError(f"{what} {str(path)!r} nests too deeply; expected a TOML file of tables") from None


def check_keys(table: Mapping[str, Any], allowed: Iterable[str], *, where: str, prefix: str = "") -> None:
    """ConfigError naming the first key of ``table`` not in ``allowed`` (as ``prefix`` + key)."""
    allowed = set(allowed)
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ConfigError(f"{where}: unknown key {prefix + unknown[0]!r}; expected one of {sorted(allowed)}")


def is_number(value: Any) -> bool:
    """A real number (int, float or a numpy scalar), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def check_number(
    name: str,
    value: Any,
    unit: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    low: float | None = None,
    high: float | None = None,
) -> float:
    """``value`` as a float: finite, and ``> 0`` (``positive``), ``>= 0`` (``nonnegative``), ``>=
    low`` or ``<= high`` where asked. ``unit`` names the expected unit in the message."""
    if not is_number(value) or not math.isfinite(value):
        raise ConfigError(f"{name} = {value!r}: expected a finite number in {unit}")
    if positive and value <= 0:
        raise ConfigError(f"{name} = {value!r}: expected a positive value in {unit}")
    if nonnegative and value < 0:
        raise ConfigError(f"{name} = {value!r}: expected a non-negative value in {unit}")
    if (low is not None and value < low) or (high is not None and value > high):
        raise ConfigError(f"{name} = {value!r}: expected a value in [{low}, {high}] {unit}")
    return float(value)


def check_integer(name: str, value: Any, *, minimum: int, what: str = "") -> int:
    """``value`` as an int ``>= minimum`` (not a bool, not a float); ``what`` explains the bound."""
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < minimum:
        why = f" ({what})" if what else ""
        raise ConfigError(f"{name} = {value!r}: expected an integer >= {minimum}{why}")
    return int(value)


def check_vector(name: str, value: Any, n: int, unit: str, *, positive: bool = False) -> tuple[float, ...]:
    """``value`` as a tuple of ``n`` finite floats (each ``> 0`` when ``positive``)."""
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise ConfigError(f"{name} = {value!r}: expected a list of {n} numbers in {unit}")
    items = list(value)
    if len(items) != n or not all(is_number(v) and math.isfinite(v) for v in items):
        raise ConfigError(f"{name} = {value!r}: expected a list of {n} finite numbers in {unit}")
    out = tuple(float(v) for v in items)
    if positive and min(out) <= 0:
        raise ConfigError(f"{name} = {list(out)!r}: expected {n} positive values in {unit}")
    return out


def import_reference(spec: str, *, label: str, kind: str) -> Any:
    """The callable that ``spec`` names, ``"package.module:attribute"`` (imported on demand) or
    ``"path/to/file.py:attribute"`` (a Python file, imported once per process under a name of its
    own; relative paths from the current directory): one loader for every plug-in the project finds
    by reference (controllers, estimators).

    Args:
        spec: the reference.
        label: how errors name it, e.g. ``"controller 'x:y'"``.
        kind: what it must be, e.g. ``"controller factory"``.

    Returns:
        The attribute, callable.

    Raises:
        ConfigError: one line naming ``label`` and what is wrong (no module, no attribute, not
            callable, a file that is missing or fails to import).
    """
    module_name, _, attr = spec.rpartition(":")
    if not module_name or not attr:
        raise ConfigError(f"{label}: expected 'package.module:factory' or 'file.py:factory'")
    if module_name.endswith(".py"):
        obj: Any = _load_file(label, Path(module_name))
    else:
        try:
            obj = importlib.import_module(module_name)
        except ImportError as exc:
            raise ConfigError(f"{label}: cannot import module {module_name!r} ({exc})") from None
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ConfigError(f"{label}: module {module_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise ConfigError(f"{label}: {attr!r} is not callable; expected a {kind}")
    return obj


def _load_file(label: str, path: Path) -> Any:
    """The module of the Python file ``path`` (imported once per process, under a name of its own)."""
    path = path.expanduser().resolve()
    if not path.is_file():
        raise ConfigError(f"{label}: file {str(path)!r} does not exist")
    name = f"cooparm_user_module_{abs(hash(str(path)))}"
    if name in sys.modules:
        return sys.modules[name]
    module_spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[name] = module
    try:
        module_spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[name]
        raise ConfigError(f"{label}: importing {str(path)!r} failed ({type(exc).__name__}: {exc})") from None
    return module
