"""Plane geometry of the closed chain as the plant builder needs it: grasp poses of a beam pose and
the inverse kinematics of each arm, in the paper's (x, y) plane (MuJoCo's x-z plane).

The kinematics are the model's own (``controllers.model.arm``, ``controllers.model.closed_chain.grasp_pose``):
one implementation of the conventions in ``controllers.params``. The plant does not trust it blindly:
``tests/plant/test_plant.py`` checks MuJoCo's forward kinematics against it and that its inverse
kinematics closes the chain in MuJoCo to below a micrometre.
"""

from __future__ import annotations

import numpy as np

from controllers.model.arm import WorkspaceError
from controllers.model.closed_chain import chain_inverse_kinematics, grasp_pose
from controllers.params import ConfigError
from controllers.trajectory import arms_of
from cooparm_mj.plant.params import PlantConfig

__all__ = ["arm_fk", "closed_chain_ik", "grasp_poses"]


def grasp_poses(params: PlantConfig, beam_pose) -> np.ndarray:
    """Gripper poses (x, y, psi) of both arms, shape (2, 3), for a rigid beam at
    ``beam_pose = (p_ox, p_oy, theta)`` (m, m, rad)."""
    q_r = np.asarray(beam_pose, dtype=float)
    return np.stack([grasp_pose(j, q_r, params.beam.length, params.arms.grasp_angle) for j in (1, 2)])


def arm_fk(params: PlantConfig, arm: int, phi) -> np.ndarray:
    """Gripper pose (x, y, psi) of arm ``arm`` (0 or 1) at relative joint angles ``phi`` (3,)."""
    return arms_of(params)[arm].forward_kinematics(np.asarray(phi, dtype=float))


def closed_chain_ik(params: PlantConfig, beam_pose, *, what: str = "beam pose") -> np.ndarray:
    """Joint angles of both arms (rad, shape (6,)) holding a straight beam at ``beam_pose``;
    ConfigError naming ``what``, the pose and the arm when it is out of reach or closer to the
    elbow singularity than ``arms.singularity_margin`` allows."""
    a = params.arms
    try:
        return chain_inverse_kinematics(
            arms_of(params),
            np.asarray(beam_pose, dtype=float),
            length=params.beam.length,
            grasp_angle=a.grasp_angle,
            elbow=a.elbow,
            margin=a.singularity_margin,
        )
    except WorkspaceError as exc:
        raise ConfigError(f"{what} {list(beam_pose)}: {exc}") from None
