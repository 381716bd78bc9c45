"""The model side of cooparm: the analytic B-spline beam, the arm dynamics, the closed-chain
reduction phi_dd = A + B tau, and the control laws with the contract they follow.

This package imports numpy and scipy only, never mujoco, dm_control or cooparm_mj: the controller's
model of the world stays independent of the plant it is tested against.

* :mod:`controllers.params`: the physical system the model knows (beam, arms, gravity);
* :mod:`controllers.model`: B-spline beam, planar arms, the closed chain (paper eqs. 1-9);
* :mod:`controllers.trajectory`: beam-pose references and their joint-space images (eq. 8);
* :mod:`controllers.laws`: the controller contract, the registry, the laws and the gain design;
* :mod:`controllers.config`, :mod:`controllers.errors`: the one TOML reader and number checks, and
  the project's errors.
"""

from controllers.errors import ConfigError, CooparmError, WorkspaceError
from controllers.laws import ControlContext, Controller, ControlOutput, Gains, Measurement, make_controller, register
from controllers.model.closed_chain import ClosedChainModel, ModelScaling
from controllers.params import ArmParams, BeamParams, SystemParams
from controllers.trajectory import JointSample, Quintic, Sample, Sinusoid, beam_to_joint, carry

__all__ = [
    "ArmParams",
    "BeamParams",
    "ClosedChainModel",
    "ConfigError",
    "ControlContext",
    "ControlOutput",
    "Controller",
    "CooparmError",
    "Gains",
    "JointSample",
    "Measurement",
    "ModelScaling",
    "Quintic",
    "Sample",
    "Sinusoid",
    "SystemParams",
    "WorkspaceError",
    "beam_to_joint",
    "carry",
    "make_controller",
    "register",
]
