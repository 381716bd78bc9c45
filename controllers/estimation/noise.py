"""What the estimator assumes about its errors: the sensors' noise (:class:`NoiseSpec`, the same
figures the plant's observer draws its noise from) and the model's (:class:`ProcessNoise`).

Both are standard deviations in SI units. The sensor figures are per sample; the process figures
are per tick (white parts) or per square root of a second (random walks), as each field says.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from controllers.config import check_number

__all__ = ["NoiseSpec", "ProcessNoise"]


@dataclass(frozen=True)
class NoiseSpec:
    """Standard deviations of Gaussian sensor noise, per channel (0: noiseless channel).

    ``joint_angle`` rad, ``joint_rate`` rad/s, ``force`` N (f_x, f_y of each wrist wrench),
    ``torque`` N m (its moment), ``vertex_position`` m and ``vertex_velocity`` m/s (beam-shape
    sensor, normal to the chord).
    """

    joint_angle: float = 0.0
    joint_rate: float = 0.0
    force: float = 0.0
    torque: float = 0.0
    vertex_position: float = 0.0
    vertex_velocity: float = 0.0

    def __post_init__(self) -> None:
        units = {
            "joint_angle": "rad",
            "joint_rate": "rad/s",
            "force": "N",
            "torque": "N m",
            "vertex_position": "m",
            "vertex_velocity": "m/s",
        }
        for name, unit in units.items():
            v = getattr(self, name)
            check_number(f"NoiseSpec.{name}", v, f"{unit} (a standard deviation)", nonnegative=True)

    @property
    def is_zero(self) -> bool:
        return not any(
            (self.joint_angle, self.joint_rate, self.force, self.torque, self.vertex_position, self.vertex_velocity)
        )


@dataclass(frozen=True)
class ProcessNoise:
    """How wrong the estimator takes its model to be (``docs/estimation.md``, "Process noise").

    Joints, per joint: the model's predicted acceleration ``A_hat + B_hat tau`` misses the plant's by
    a slowly varying part ``d`` (a random walk of intensity ``accel_drift``, rad/s^2 per sqrt(s))
    and a white part of ``accel`` (rad/s^2 per tick).

    Wrist wrenches, per component: a random walk of intensity ``force_drift`` (N per sqrt(s)) and
    ``torque_drift`` (N m per sqrt(s)).

    Beam, per retained mode: a static offset (the model's stiffness and gravity load are wrong) that
    drifts by ``flex_drift`` (m of peak deflection per sqrt(s)), a white transverse acceleration
    error of the floating frame ``flex_accel`` (m/s^2 per tick), and the modal damping ratio
    ``flex_damping`` (the model has none; the plant's integrator adds some). Modes above
    ``flex_cutoff`` (a fraction of the control rate) are taken as quasi-static.
    """

    accel: float = 0.05
    accel_drift: float = 2.0
    force_drift: float = 2.0
    torque_drift: float = 0.2
    flex_drift: float = 2e-5
    flex_accel: float = 0.5
    flex_damping: float = 0.05
    flex_cutoff: float = 0.25

    def __post_init__(self) -> None:
        units = {
            "accel": "rad/s^2",
            "accel_drift": "rad/s^2 per sqrt(s)",
            "force_drift": "N per sqrt(s)",
            "torque_drift": "N m per sqrt(s)",
            "flex_drift": "m per sqrt(s)",
            "flex_accel": "m/s^2",
            "flex_damping": "(damping ratio)",
            "flex_cutoff": "(fraction of the control rate)",
        }
        for name, unit in units.items():
            check_number(f"ProcessNoise.{name}", getattr(self, name), unit, nonnegative=True)
        check_number("ProcessNoise.flex_cutoff", self.flex_cutoff, "(fraction of the control rate)", low=0.0, high=0.5)

    @classmethod
    def keys(cls) -> set[str]:
        return {f.name for f in fields(cls)}
