"""The estimator contract: what an estimator is given once (:class:`EstimatorContext`) and at every
tick, and how one is found by name (``docs/estimation.md``).

An estimator factory is any callable ``factory(context) -> estimator``; the estimator has

* ``name`` (str);
* ``update(meas, tau_prev)``: called once per control tick with the observer's
  :class:`~controllers.laws.contract.Measurement` (``delay_ticks`` old, noisy) and the torque (6,) N m
  applied over the previous tick (None at the first tick); it returns a ``Measurement`` of the same
  fields, estimated at the current tick, which the controller receives instead;
* ``reset()``: forget everything (a new episode).

A spec is a built-in name (``"kalman"``, ``"none"``: :data:`ESTIMATORS`) or an importable
reference ``"package.module:factory"``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

from controllers.errors import ConfigError
from controllers.estimation.noise import NoiseSpec
from controllers.laws.contract import Measurement
from controllers.model.closed_chain import ClosedChainModel

__all__ = ["DEFAULT_ESTIMATOR", "ESTIMATORS", "Estimator", "EstimatorContext", "RawProjection", "make_estimator", "resolve_estimator"]


class EstimatorContext(NamedTuple):
    """What an estimator learns once. ``model``: the controller's model; ``control_dt`` (s);
    ``delay_ticks``: how old each measurement is, in ticks; ``noise``: the sensors' standard deviations;
    ``projection`` (n, m): the observer's map from the m beam-vertex deflections to ``q_f``
    (``q_f = projection @ w``), so that vertex noise of std ``sigma`` gives ``q_f`` the covariance
    ``sigma^2 projection projection^T``; ``options``: the scenario's ``[estimator]`` table without
    ``kind``."""

    model: ClosedChainModel
    control_dt: float
    delay_ticks: int
    noise: NoiseSpec
    projection: np.ndarray
    options: Mapping[str, Any]


@runtime_checkable
class Estimator(Protocol):
    """What the loop calls (module docstring)."""

    name: str

    def update(self, meas: Measurement, tau_prev: np.ndarray | None) -> Measurement: ...

    def reset(self) -> None: ...


class RawProjection:
    """No estimation: the observer's measurement as it is (delayed, noisy, ``q_f`` the raw
    least-squares projection). Takes no options."""

    name = "none"

    def __init__(self, context: EstimatorContext) -> None:
        if context.options:
            key = sorted(context.options)[0]
            raise ConfigError(f"estimator.{key}: the estimator 'none' takes no options; expected only 'kind'")

    def update(self, meas: Measurement, tau_prev: np.ndarray | None) -> Measurement:
        return meas

    def reset(self) -> None:
        pass


def _kalman(context: EstimatorContext) -> Estimator:
    from controllers.estimation.kalman import KalmanEstimator

    return KalmanEstimator(context)


ESTIMATORS: dict[str, Callable[[EstimatorContext], Estimator]] = {"kalman": _kalman, "none": RawProjection}


# The estimator used when none is named: the raw projection. The Kalman estimator is tuned for a
# delay of at most one tick; with the benchmark's two ticks it destabilises the boundary-layer laws
# (docs/estimation.md, "Limits"), so a scenario asks for it (``[estimator] kind = "kalman"``).
DEFAULT_ESTIMATOR = "none"


def resolve_estimator(spec: str) -> Callable[[EstimatorContext], Estimator]:
    """The factory ``spec`` names (module docstring); a one-line ConfigError naming the spec and what
    was expected when it names nothing."""
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"estimator.kind = {spec!r}: expected one of {sorted(ESTIMATORS)} or 'package.module:factory'")
    if spec in ESTIMATORS:
        return ESTIMATORS[spec]
    module_name, sep, attr = spec.rpartition(":")
    if not sep or not module_name or not attr:
        raise ConfigError(f"estimator.kind = {spec!r}: expected one of {sorted(ESTIMATORS)} or 'package.module:factory'")
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise ConfigError(f"estimator.kind = {spec!r}: cannot import module {module_name!r} ({exc})") from None
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ConfigError(f"estimator.kind = {spec!r}: module {module_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise ConfigError(f"estimator.kind = {spec!r}: {attr!r} is not callable; expected an estimator factory")
    return obj


def make_estimator(spec: str, context: EstimatorContext) -> Estimator:
    """The estimator ``spec`` names, made for ``context``; it must have ``update`` and ``reset``."""
    est = resolve_estimator(spec)(context)
    for method in ("update", "reset"):
        if not callable(getattr(est, method, None)):
            raise ConfigError(f"estimator.kind = {spec!r}: its factory returned {est!r}, which has no {method}()")
    return est
