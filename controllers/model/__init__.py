"""The analytic model (paper section II): B-spline beam (:mod:`~controllers.model.bspline_beam`),
planar three-link arms (:mod:`~controllers.model.arm`) and the closed chain that couples them
(:mod:`~controllers.model.closed_chain`: ``phi_dd = A + B tau``). Derived in ``docs/model_derivation.md``."""

from controllers.model.arm import PlanarArm
from controllers.model.bspline_beam import BSplineBeam
from controllers.model.closed_chain import ClosedChainModel, ModelScaling, chain_inverse_kinematics

__all__ = ["BSplineBeam", "ClosedChainModel", "ModelScaling", "PlanarArm", "chain_inverse_kinematics"]
