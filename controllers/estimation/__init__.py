"""State estimation for the controllers: what the controller's model and the sensors' noise figures
together say about the state (``docs/estimation.md``).

* :class:`NoiseSpec`, :class:`ProcessNoise`: the sensors' and the model's error figures;
* :class:`EstimatorContext`, :class:`Estimator`: the contract (``update(meas, tau_prev)``);
* :class:`KalmanEstimator` (``"kalman"``), :class:`RawProjection` (``"none"``): the built-in ones,
  found by :func:`make_estimator` / :func:`resolve_estimator` as a user's ``"package.module:factory"`` is;
* :func:`kalman_gains`, :class:`FlexModes`: the pieces they are made of.
"""

from controllers.estimation.base import Estimator, EstimatorContext, RawProjection
from controllers.estimation.flex import FlexModes
from controllers.estimation.gains import KalmanGains, kalman_gains
from controllers.estimation.kalman import KalmanEstimator
from controllers.estimation.noise import NoiseSpec, ProcessNoise
from controllers.estimation.registry import DEFAULT_ESTIMATOR, ESTIMATORS, make_estimator, resolve_estimator

__all__ = [
    "DEFAULT_ESTIMATOR",
    "ESTIMATORS",
    "Estimator",
    "EstimatorContext",
    "FlexModes",
    "KalmanEstimator",
    "KalmanGains",
    "NoiseSpec",
    "ProcessNoise",
    "RawProjection",
    "kalman_gains",
    "make_estimator",
    "resolve_estimator",
]
