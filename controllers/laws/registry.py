"""Finding a controller by name: registered names, ``"package.module:factory"`` references and the
``cooparm.controllers`` entry-point group, one path for the built-in laws and a user's.

A *spec* names a controller factory (see :mod:`controllers.laws.contract`):

* a registered name (``"smc"``, ``"smc-sat"``, ``"smc-torque"``, ``"ct"``, ``"pd"``, or one added
  with :func:`register`);
* ``"package.module:attribute"``: the attribute of an importable module, imported on demand, or
  ``"path/to/file.py:attribute"``: the attribute of a Python file (relative paths from the current
  directory). These are the forms to use for a controller of your own in ``cooparm run
  --controller``, a scenario's ``controller`` key or a sweep: spawned and Ray workers import it by
  themselves, whereas a name registered in one process is unknown in another;
* a name that an installed distribution declares in the entry-point group ``cooparm.controllers``
  (``[project.entry-points."cooparm.controllers"] my-law = "my_pkg.laws:make"``);
* in Python, the factory itself (any callable taking a ``ControlContext``).

``resolve(spec)`` checks a spec without building anything (call it before a run starts);
``make(spec, context)`` builds the controller.
"""

from __future__ import annotations

from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from controllers.config import import_reference
from controllers.errors import ConfigError, CooparmError
from controllers.laws.contract import ControlContext, Controller, ControllerFactory
from controllers.laws.design import GainDesigner, gain_design
from controllers.laws.gains import Gains, joint_vector
from controllers.model.closed_chain import ClosedChainModel

__all__ = [
    "ENTRY_POINT_GROUP",
    "available",
    "canonical",
    "display_name",
    "gain_design_of",
    "make",
    "make_controller",
    "register",
    "resolve",
]

ENTRY_POINT_GROUP = "cooparm.controllers"
_REGISTRY: dict[str, ControllerFactory] = {}


def register(name: str, factory: ControllerFactory, *, replace: bool = False) -> None:
    """Make ``factory`` known as ``name`` in this process.

    The built-in laws are registered with this function when :mod:`controllers.laws` is imported. A
    name registered here is unknown in other processes (sweep workers): give them a
    ``"package.module:factory"`` reference or an entry point instead.

    Args:
        name: A non-empty name without ``":"``.
        factory: A callable taking a :class:`~controllers.laws.contract.ControlContext`.
        replace: Redefine a name registered already.

    Raises:
        ConfigError: The name is not a non-empty string without ``":"``, the factory is not callable, or
            the name is taken and ``replace`` is False.
    """
    if not (isinstance(name, str) and name and ":" not in name):
        raise ConfigError(f"controller name {name!r}: expected a non-empty string without ':'")
    if not callable(factory):
        raise ConfigError(f"controller {name!r}: factory {factory!r} is not callable")
    if name in _REGISTRY and not replace and _REGISTRY[name] is not factory:
        raise ConfigError(f"controller {name!r} is registered already (pass replace=True to redefine it)")
    _REGISTRY[name] = factory


def _entry_points() -> dict[str, Any]:
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def available() -> list[str]:
    """The names a spec may use: registered in this process or declared by an entry point.

    Returns:
        The registered names and the entry-point names of the group ``cooparm.controllers``, sorted.
    """
    return sorted({*_REGISTRY, *_entry_points()})


def _import_reference(spec: str) -> ControllerFactory:
    return import_reference(spec, label=f"controller {spec!r}", kind="controller factory")


def resolve(spec: str | ControllerFactory) -> tuple[str, ControllerFactory]:
    """The name and factory ``spec`` names, without building anything (module docstring).

    Args:
        spec: A registered name, ``"package.module:factory"``, ``"path/to/file.py:factory"``, an
            entry-point name of the group ``cooparm.controllers``, or a factory itself.

    Returns:
        ``(name, factory)``.

    Raises:
        ConfigError: One line naming the spec and what was expected when it names nothing.
    """
    if callable(spec) and not isinstance(spec, str):
        return getattr(spec, "name", getattr(spec, "__name__", repr(spec))), spec
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"controller {spec!r}: expected a name or 'package.module:factory'")
    if ":" in spec:
        return spec, _import_reference(spec)
    if spec in _REGISTRY:
        return spec, _REGISTRY[spec]
    eps = _entry_points()
    if spec in eps:
        factory = eps[spec].load()
        if not callable(factory):
            raise ConfigError(f"controller {spec!r}: entry point {eps[spec].value!r} is not callable")
        return spec, factory
    raise ConfigError(f"controller {spec!r} is unknown; expected one of {available()} or 'package.module:factory'")


def gain_design_of(spec: str | ControllerFactory) -> GainDesigner | None:
    """How ``gamma = "design"`` is resolved for the controller ``spec`` names.

    It is the factory's (or the factory's class's) ``gain_design`` attribute: a
    :class:`~controllers.laws.design.GainDesigner` (an object with ``name`` and ``resolve(cfg,
    problem)``, e.g. a user's own), the name of a registered one (``"paper"``: the paper's
    acceleration-space design, ``"torque"``: the torque-space law's, or one added with
    :func:`~controllers.laws.design.register_gain_design`), or ``None`` (no switching gain to design:
    ``gamma`` keeps its default, and the law is judged against the torque-space law's bound). A
    factory without the attribute (a user's) is ``None``: set ``gain_design = "paper"`` on it to
    receive the paper's designed gain.

    Args:
        spec: A controller spec (:func:`resolve`).

    Returns:
        The designer, or None.

    Raises:
        ConfigError: The spec names nothing, or its ``gain_design`` is neither None, a registered
            name nor a designer.
    """
    _, factory = resolve(spec)
    owner = getattr(factory, "__self__", factory)  # a classmethod factory: its class
    return gain_design(getattr(owner, "gain_design", None), owner=f"controller {spec!r}")


def display_name(spec: str) -> str:
    """The short name a table shows for ``spec``: a registered name as it is, a reference by its
    module's last part and its factory (``"path/to/my_law.py:make"`` as ``"my_law.py:make"``,
    ``"pkg.laws:make"`` as ``"laws:make"``), so that two files' ``make`` stay apart."""
    if not (isinstance(spec, str) and ":" in spec):
        return str(spec)
    module, _, attr = spec.rpartition(":")
    last = Path(module).name if module.endswith(".py") else module.rpartition(".")[2]
    return f"{last}:{attr}"


def canonical(spec: str) -> str:
    """``spec`` as another process can resolve it from any directory: a file reference with its
    absolute path, anything else unchanged."""
    module_name, sep, attr = spec.rpartition(":")
    if sep and module_name.endswith(".py"):
        return f"{Path(module_name).expanduser().resolve()}:{attr}"
    return spec


def make(spec: str | ControllerFactory, context: ControlContext) -> Controller:
    """The controller ``spec`` names, made for ``context``.

    A factory that raises (anything but the project's own errors, which pass as they are) is a
    one-line ConfigError naming the controller: it is the user's input that cannot make one.

    Args:
        spec: A controller spec (:func:`resolve`).
        context: What the controller learns when it is made (model, gains, control step, limits).

    Returns:
        The controller; it has ``compute(t, meas, ref)`` and a ``name`` (the spec's when it had none).

    Raises:
        ConfigError: The spec names nothing, the factory raised, or it returned an object without
            ``compute``.
    """
    name, factory = resolve(spec)
    try:
        controller = factory(context)
    except CooparmError:
        raise
    except Exception as exc:
        text = str(exc).strip()
        detail = f"{type(exc).__name__}: {text.splitlines()[0] if text else ''}".rstrip(": ")
        raise ConfigError(
            f"controller {name!r}: its factory raised {detail}; expected a callable that takes a ControlContext "
            "and returns a controller"
        ) from None
    if not callable(getattr(controller, "compute", None)):
        raise ConfigError(
            f"controller {name!r}: its factory returned {controller!r}, which has no compute(t, meas, ref)"
        )
    if not isinstance(getattr(controller, "name", None), str):
        try:
            controller.name = name
        except AttributeError:
            pass
    return controller


def make_controller(
    spec: str | ControllerFactory,
    model: ClosedChainModel,
    *,
    gains: Gains,
    control_dt: float = 1e-3,
    torque_limits: Any | None = None,
    **options: Any,
) -> Controller:
    """Shorthand for :func:`make` with a context built from its parts.

    Args:
        spec: A controller spec (:func:`resolve`).
        model: The controller's own analytic model.
        gains: The resolved gains.
        control_dt: The control step, s.
        torque_limits: (6,) N m; default the model's parameters' (both arms).
        **options: The controller options (``f2_source``, ``f2_blend``, ``layer``, or a user's own).

    Returns:
        The controller, as :func:`make` returns it.

    Raises:
        ConfigError: The spec names nothing or a torque limit is not a positive number.
    """
    limits = np.tile(model.params.arms.torque_limits, 2) if torque_limits is None else torque_limits
    limits = np.asarray(joint_vector("torque_limits", limits, strict=True, owner="controller"))
    return make(spec, ControlContext(model, gains, float(control_dt), limits, dict(options)))
