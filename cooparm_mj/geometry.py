"""Plane geometry of the closed chain as the plant builder needs it: grasp poses of a beam pose and
the inverse kinematics of each arm, in the paper's (x, y) plane (MuJoCo's x-z plane).

Conventions are those of ``controllers.params``: grasp 1 holds the beam end at v = -l/2 with
gripper angle psi_1 = theta + grasp_angle, grasp 2 the end at v = +l/2 with
psi_2 = theta + pi - grasp_angle; joint angles are relative.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.params import ConfigError, SystemParams


def grasp_poses(params: SystemParams, beam_pose) -> np.ndarray:
    """Gripper poses (x, y, psi) of both arms, shape (2, 3), for a rigid beam at
    ``beam_pose = (p_ox, p_oy, theta)`` (m, m, rad)."""
    px, py, th = (float(v) for v in beam_pose)
    half = 0.5 * params.beam.length
    a = params.arms.grasp_angle
    c, s = math.cos(th), math.sin(th)
    return np.array(
        [
            [px - half * c, py - half * s, th + a],
            [px + half * c, py + half * s, th + math.pi - a],
        ]
    )


def arm_ik(params: SystemParams, arm: int, pose, *, what: str = "grasp pose") -> np.ndarray:
    """Relative joint angles (rad, shape (3,)) putting gripper ``arm`` (0 or 1) at ``pose`` (x, y, psi).

    Raises ConfigError naming the arm and the pose when it is out of reach or closer to the elbow
    singularity than ``arms.singularity_margin`` allows.
    """
    L1, L2, L3 = params.arms.link_lengths
    bx, by = params.arms.base_positions[arm]
    x, y, psi = (float(v) for v in pose)
    wx = x - L3 * math.cos(psi) - bx
    wy = y - L3 * math.sin(psi) - by
    c2 = (wx * wx + wy * wy - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    s2_sq = 1.0 - c2 * c2
    margin = params.arms.singularity_margin
    if s2_sq < margin * margin:
        reach = "out of reach" if abs(c2) > 1 else "too close to the elbow singularity"
        raise ConfigError(
            f"{what} {[round(v, 6) for v in (x, y, psi)]} of arm {arm + 1} is {reach}: "
            f"|sin phi2| = {math.sqrt(max(s2_sq, 0.0)):.3f}, expected >= {margin}"
        )
    phi2 = params.arms.elbow[arm] * math.atan2(math.sqrt(s2_sq), c2)
    phi1 = math.atan2(wy, wx) - math.atan2(L2 * math.sin(phi2), L1 + L2 * math.cos(phi2))
    phi3 = psi - phi1 - phi2
    return np.array([phi1, phi2, phi3])


def arm_fk(params: SystemParams, arm: int, phi) -> np.ndarray:
    """Gripper pose (x, y, psi) of arm ``arm`` (0 or 1) at relative joint angles ``phi`` (3,)."""
    L = params.arms.link_lengths
    x, y = params.arms.base_positions[arm]
    a = 0.0
    for k in range(3):
        a += float(phi[k])
        x += L[k] * math.cos(a)
        y += L[k] * math.sin(a)
    return np.array([x, y, a])


def closed_chain_ik(params: SystemParams, beam_pose, *, what: str = "beam pose") -> np.ndarray:
    """Joint angles of both arms (rad, shape (6,)) holding a straight beam at ``beam_pose``."""
    poses = grasp_poses(params, beam_pose)
    return np.concatenate([arm_ik(params, j, poses[j], what=f"{what} {list(beam_pose)}: grasp") for j in range(2)])
