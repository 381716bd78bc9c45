"""What the state estimator buys on a noisy scenario (``docs/estimation.md``, "Results"): for each
law, the same run noise-free with the raw projection, noisy with the raw projection and noisy with
the estimator, and the estimator's cost per tick.

Figures: the torque total variation (TV, ``chattering_Nm_per_s`` of
:mod:`cooparm_mj.closedloop.report`) and the position RMS over the whole run (the plant's chord
frame against the reference, from t = 0: the same window for the three runs, whereas the metrics'
"after reaching" window depends on the noise).
"""

from __future__ import annotations

import time
from typing import Any, NamedTuple

import numpy as np

from controllers.estimation import EstimatorContext, KalmanEstimator
from cooparm_mj.closedloop.run import simulate
from cooparm_mj.closedloop.scenario import Scenario

__all__ = ["EstimationRow", "estimation_rows", "timed_kalman", "TIMES"]

TIMES: list[float] = []  # s per update of the last timed_kalman estimators made in this process


class _Timed:
    """A :class:`KalmanEstimator` whose ``update`` calls are timed into :data:`TIMES`."""

    name = "kalman"

    def __init__(self, context: EstimatorContext) -> None:
        self.inner = KalmanEstimator(context)

    def update(self, meas, tau_prev):
        t0 = time.perf_counter()
        out = self.inner.update(meas, tau_prev)
        TIMES.append(time.perf_counter() - t0)
        return out

    def reset(self) -> None:
        self.inner.reset()


def timed_kalman(context: EstimatorContext) -> _Timed:
    """An estimator factory (``"cooparm_mj.experiments.estimation:timed_kalman"``): the Kalman
    estimator, each update timed into :data:`TIMES`.

    Args:
        context: the estimator's context.

    Returns:
        The timed estimator.
    """
    return _Timed(context)


class EstimationRow(NamedTuple):
    """One law: status, TV (N m/s) and position RMS (m) of the noise-free raw, noisy raw and noisy
    estimated runs, and the estimator's median cost per tick (s)."""

    law: str
    status: tuple[str, str, str]
    tv: tuple[float, float, float]
    position_rms: tuple[float, float, float]
    cost_s: float


def _position_rms(run) -> float:
    s = run.result.signals
    err = s["q_r_d"][:, :2] - s["q_r"][:, :2]
    return float(np.sqrt(np.mean(np.sum(err**2, axis=1))))


def estimation_rows(scenario: Scenario, laws: list[str], *, seed: int = 0, options: dict[str, Any] | None = None):
    """The three runs per law of the module docstring, measured one law after the other.

    Args:
        scenario: a noisy scenario (its ``[observer]`` noise is what the raw and estimated runs see).
        laws: controller specs.
        seed: the observer's noise seed.
        options: the estimator's options (default the scenario's ``[estimator]`` options).

    Returns:
        A generator of :class:`EstimationRow`, one per law, yielded as each is measured.
    """
    opts = scenario.estimator_options if options is None else dict(options)
    clean = scenario.replace(observer={"delay_ticks": scenario.delay_ticks}, estimator={"kind": "none"})
    raw = scenario.replace(estimator={"kind": "none"})
    est = scenario.replace(estimator={"kind": "cooparm_mj.experiments.estimation:timed_kalman", **opts})
    for law in laws:
        runs = []
        for sc in (clean, raw, est):
            TIMES.clear()
            runs.append(simulate(sc, controller=law, seed=seed))
        cost = float(np.median(TIMES)) if TIMES else float("nan")
        yield EstimationRow(
            law,
            tuple(r.metrics["status"] for r in runs),
            tuple(float(r.metrics["chattering_Nm_per_s"]) for r in runs),
            tuple(_position_rms(r) for r in runs),
            cost,
        )
