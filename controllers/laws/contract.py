"""The controller contract: what a control law is given, once and at every tick, and what it returns.

A controller is made by a *factory*, any callable ``factory(context) -> controller`` that takes a
:class:`ControlContext` (the controller's own model, the scenario's gains, the control step and the
torque limits, and the scenario's controller options). A class whose constructor takes the context
is a factory; so is a function. The controller it returns has

* ``name`` (str): how runs and tables name it;
* ``compute(t, meas, ref)``: called once per control tick with the time ``t`` (s), the
  :class:`Measurement` the observer made and the reference ``ref`` (a
  :class:`controllers.trajectory.JointSample`: ``phi``, ``dphi``, ``ddphi``, each (6,)); it returns a
  :class:`ControlOutput`, or just the six joint torques (N m) as an array, which
  :func:`as_output` turns into one;
* optionally ``layer_width`` ((6,) rad/s): the boundary layer within which the sliding condition
  is not required (the loop's record of ``r_i rdot_i < 0``; zeros when absent).

The loop saturates every torque to the plant's limits (and records the ticks where it did): a
controller may, but need not, saturate its own.

**The squeeze.** Six torques move the beam's three rigid-body coordinates; the other three
directions squeeze it (:mod:`controllers.model.internal_force`). The context's
:meth:`ControlContext.load_distribution` makes the wrench helper
(:class:`controllers.laws.loads.LoadDistribution`) that any controller can use:
``loads.torque(meas, accel)`` is computed torque ``M_hat accel + N_hat - R_hat^T f_2`` with ``f_2 =
loads.wrench(meas, accel)``, arm 2's share of the beam's load at the scenario's internal-force
setpoint, corrected by integral feedback on the squeeze both wrist sensors measure
(``Measurement.f1``, ``f2``); ``loads.regulate(meas, tau)`` adds that feedback to a torque computed
by other means. Use one of them per tick. The built-in laws use it (their default option
``f2_source = "regulated"``).

Controllers are found by name through
:mod:`controllers.laws.registry`: the built-in laws register there exactly as a user's do.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

from controllers.laws.gains import N_JOINTS, Gains
from controllers.laws.loads import InternalForceSpec, LoadDistribution
from controllers.model.closed_chain import ClosedChainModel

__all__ = [
    "ControlContext",
    "ControlOutput",
    "Controller",
    "ControllerFactory",
    "Measurement",
    "as_output",
]


class Measurement(NamedTuple):
    """What a controller is given each tick (the observer in ``cooparm_mj`` produces it): sample time
    ``t`` (s), ``phi``, ``dphi`` (6,) rad and rad/s, ``q_f``, ``dq_f`` (n,) m and m/s (the model's
    flexible coordinates), ``f2`` (3,) N, N, N m (the wrench arm 2 applies to the beam, world frame)
    and ``f1`` (3,) the same for arm 1 (both wrists carry a force/torque sensor; None where a
    measurement has no arm-1 sensor, as the paper's law needs only ``f2``)."""

    t: float
    phi: np.ndarray
    dphi: np.ndarray
    q_f: np.ndarray
    dq_f: np.ndarray
    f2: np.ndarray
    f1: np.ndarray | None = None


class ControlOutput(NamedTuple):
    """One control tick. ``tau`` (6,) the torque to apply, N m; ``tau_unsat`` (6,) before the
    controller's own limits (equal to ``tau`` when it applies none); ``r`` (6,) sliding variable
    ``Lambda e + ed``, rad/s; ``saturated`` True when the controller clipped any joint; ``e``, ``de``
    (6,) tracking error and its rate; ``switching`` (6,) the law's switching term (zeros if none)."""

    tau: np.ndarray
    tau_unsat: np.ndarray
    r: np.ndarray
    saturated: bool
    e: np.ndarray
    de: np.ndarray
    switching: np.ndarray


class ControlContext(NamedTuple):
    """What a controller learns once, when it is made. ``model``: its own analytic model (possibly
    wrong on purpose); ``gains``: the scenario's resolved :class:`~controllers.laws.gains.Gains`;
    ``control_dt``: the control step, s; ``torque_limits`` (6,) N m, the plant's; ``options``: the
    scenario's controller options (``f2_source``, ``f2_blend``, ``layer`` for the built-in laws;
    a user's controller may read its own); ``internal_force``: the scenario's
    :class:`~controllers.laws.loads.InternalForceSpec` (setpoint and feedback of the squeeze)."""

    model: ClosedChainModel
    gains: Gains
    control_dt: float
    torque_limits: np.ndarray
    options: Mapping[str, Any]
    internal_force: InternalForceSpec = InternalForceSpec()

    def load_distribution(self) -> LoadDistribution:
        """A new wrench helper for one controller (it holds the squeeze error's integral): the
        context's model, internal-force spec and control step
        (:class:`~controllers.laws.loads.LoadDistribution`)."""
        return LoadDistribution(self.model, self.internal_force, control_dt=self.control_dt)


@runtime_checkable
class Controller(Protocol):
    """What the loop calls (module docstring)."""

    name: str

    def compute(self, t: float, meas: Measurement, ref: Any) -> ControlOutput | np.ndarray: ...


ControllerFactory = Callable[[ControlContext], Controller]


def as_output(out: ControlOutput | np.ndarray, meas: Measurement, ref: Any, lam: np.ndarray) -> ControlOutput:
    """``out`` as a :class:`ControlOutput`: a bare torque (6,) gets the error, its rate and ``r =
    Lambda e + ed`` with the scenario's ``lam``, no switching term and no saturation of its own."""
    if isinstance(out, ControlOutput):
        return out
    tau = np.asarray(out, dtype=float)
    if tau.shape != (N_JOINTS,):
        raise ValueError(f"controller returned a torque of shape {tau.shape}: expected ({N_JOINTS},) N m")
    e = np.subtract(ref.phi, meas.phi, dtype=float)
    de = np.subtract(ref.dphi, meas.dphi, dtype=float)
    return ControlOutput(tau, tau, lam * e + de, False, e, de, np.zeros(N_JOINTS))
