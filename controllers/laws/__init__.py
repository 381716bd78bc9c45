"""Control laws and the contract they follow.

A controller is made by a factory from a :class:`ControlContext` and called each control tick as
``compute(t, meas, ref)`` (:mod:`controllers.laws.contract`); the registry finds it by name,
``"package.module:factory"`` reference or entry point (:mod:`controllers.laws.registry`). The
built-in laws register below through the same path a user's would:

* ``smc``, ``smc-sat``: the paper's sliding-mode law, pure switching and with a boundary layer
  (:mod:`controllers.laws.smc`), on the shared surface of :mod:`controllers.laws.surface`;
* ``smc-torque``: the torque-space sliding-mode law (Slotine & Sastry / Slotine & Li), whose
  switching gain exists for any bounded uncertainty (:mod:`controllers.laws.smc_torque`);
* ``ct``: computed torque on the same model (:mod:`controllers.laws.computed_torque`);
* ``pd``: PD with gravity compensation, no beam model (:mod:`controllers.laws.pd`);
* ``impedance``: object-level impedance, the beam's pose as a mass-spring-damper about its
  reference, the internal force as a second loop (:mod:`controllers.laws.impedance`);
* ``smc-paper``: the paper's law exactly as printed, ``smc-sat`` with the sensed wrench ``f_2`` and
  no load distribution (``f2_source = "measured"``, ``f2_blend = 0``), for the paper's comparison.

Every built-in law takes its wrench from the contract's load distribution
(:mod:`controllers.laws.loads`), which a user's law uses the same way.

The switching-gain design over an uncertainty box is :mod:`controllers.laws.design`.
"""

from controllers.laws.computed_torque import ComputedTorque
from controllers.laws.contract import ControlContext, Controller, ControllerFactory, ControlOutput, Measurement
from controllers.laws.gains import Gains
from controllers.laws.impedance import ObjectImpedance
from controllers.laws.loads import InternalForceSpec, LoadDistribution
from controllers.laws.pd import PDGravity
from controllers.laws.registry import available, gain_design_of, make, make_controller, register, resolve
from controllers.laws.smc import SlidingMode, SlidingModePaper, SlidingModeSat
from controllers.laws.smc_torque import SlidingModeTorque
from controllers.laws.surface import LawBase, sliding_condition_held

BUILTIN = (SlidingMode, SlidingModeSat, SlidingModePaper, SlidingModeTorque, ComputedTorque, PDGravity, ObjectImpedance)
for _law in BUILTIN:
    register(_law.name, _law.from_context)

__all__ = [
    "BUILTIN",
    "ComputedTorque",
    "ControlContext",
    "ControlOutput",
    "Controller",
    "ControllerFactory",
    "Gains",
    "InternalForceSpec",
    "LawBase",
    "LoadDistribution",
    "Measurement",
    "ObjectImpedance",
    "PDGravity",
    "SlidingMode",
    "SlidingModePaper",
    "SlidingModeSat",
    "SlidingModeTorque",
    "available",
    "gain_design_of",
    "make",
    "make_controller",
    "register",
    "resolve",
    "sliding_condition_held",
]
