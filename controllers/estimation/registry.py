"""Finding an estimator by name: the built-in ones (:data:`ESTIMATORS`, ``"kalman"`` and ``"none"``)
and ``"package.module:factory"`` or ``"file.py:factory"`` references, one path for both (the contract:
:mod:`controllers.estimation.base`)."""

from __future__ import annotations

from collections.abc import Callable

from controllers.config import import_reference
from controllers.errors import ConfigError
from controllers.estimation.base import Estimator, EstimatorContext, RawProjection
from controllers.estimation.kalman import KalmanEstimator

__all__ = ["DEFAULT_ESTIMATOR", "ESTIMATORS", "make_estimator", "resolve_estimator"]

# The estimator used when none is named: the raw projection. The Kalman estimator is tuned for a
# delay of one tick; at two ticks it destabilises smc-sat and smc-torque under a 20-25 % model error
# and makes the paper's laws track worse even with the nominal model (docs/estimation.md, "Limits"),
# so a scenario asks for it (``[estimator] kind = "kalman"``).
DEFAULT_ESTIMATOR = "none"
ESTIMATORS: dict[str, Callable[[EstimatorContext], Estimator]] = {"kalman": KalmanEstimator, "none": RawProjection}
_EXPECTED = f"expected one of {sorted(ESTIMATORS)} or 'package.module:factory'"


def resolve_estimator(spec: str) -> Callable[[EstimatorContext], Estimator]:
    """The estimator factory that ``spec`` names, without making anything.

    Args:
        spec: a built-in name (:data:`ESTIMATORS`), ``"package.module:factory"`` or
            ``"file.py:factory"``.

    Returns:
        The factory, a callable taking an :class:`~controllers.estimation.base.EstimatorContext`.

    Raises:
        ConfigError: one line naming the spec and what was expected, when it names nothing.
    """
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"estimator.kind = {spec!r}: {_EXPECTED}")
    if spec in ESTIMATORS:
        return ESTIMATORS[spec]
    if ":" not in spec:
        raise ConfigError(f"estimator.kind = {spec!r}: {_EXPECTED}")
    return import_reference(spec, label=f"estimator.kind = {spec!r}", kind="estimator factory")


def make_estimator(spec: str, context: EstimatorContext) -> Estimator:
    """The estimator ``spec`` names, made for ``context``.

    Args:
        spec: as for :func:`resolve_estimator`.
        context: what the estimator learns once (model, control step, delay, noise, projection,
            options).

    Returns:
        The estimator (it has ``update(meas, tau_prev)`` and ``reset()``).

    Raises:
        ConfigError: ``spec`` names nothing, an option is refused, or the factory's result lacks
            ``update`` or ``reset``.
    """
    est = resolve_estimator(spec)(context)
    for method in ("update", "reset"):
        if not callable(getattr(est, method, None)):
            raise ConfigError(f"estimator.kind = {spec!r}: its factory returned {est!r}, which has no {method}()")
    return est
