"""The estimator contract: what an estimator is given once (:class:`EstimatorContext`) and at every
tick (``docs/estimation.md``).

An estimator factory is any callable ``factory(context) -> estimator``; the estimator has

* ``name`` (str);
* ``update(meas, tau_prev)``: called once per control tick with the observer's
  :class:`~controllers.laws.contract.Measurement` (``delay_ticks`` old, noisy) and the torque (6,) N m
  applied over the previous tick (None at the first tick); it returns a ``Measurement`` of the same
  fields, estimated at the current tick, which the controller receives instead;
* ``reset()``: forget everything (a new episode).

The built-in estimators and the look-up of a spec by name: :mod:`controllers.estimation.registry`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

from controllers.errors import ConfigError
from controllers.estimation.noise import NoiseSpec
from controllers.laws.contract import Measurement
from controllers.model.closed_chain import ClosedChainModel

__all__ = ["Estimator", "EstimatorContext", "RawProjection"]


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
        """The measurement as it is.

        Args:
            meas: the observer's measurement.
            tau_prev: the torque applied over the previous tick (unused).

        Returns:
            ``meas`` itself.
        """
        return meas

    def reset(self) -> None:
        pass
