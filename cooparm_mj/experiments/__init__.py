"""Experiments on the closed loop and the plant: beam-theory verification
(:mod:`~cooparm_mj.experiments.verify`), model-mismatch cases and spaces
(:mod:`~cooparm_mj.experiments.mismatch`), runs judged against the sliding-mode bound
(:mod:`~cooparm_mj.experiments.judge`) and Monte Carlo sweeps (:mod:`~cooparm_mj.experiments.sweep`)."""

from cooparm_mj.experiments.judge import designed_gains, judge, run_case, tracking_bounds
from cooparm_mj.experiments.mismatch import MismatchCase, SweepSpace, load_cases
from cooparm_mj.experiments.sweep import SweepConfig, load_sweep_config, run_sweep

__all__ = [
    "MismatchCase",
    "SweepConfig",
    "SweepSpace",
    "designed_gains",
    "judge",
    "load_cases",
    "load_sweep_config",
    "run_case",
    "run_sweep",
    "tracking_bounds",
]
