"""Joint indices, limits and frames the gesture modules share (``robot.JOINT_NAMES`` order)."""

from __future__ import annotations

import numpy as np

from seamless_sim import robot

__all__ = [
    "GRIP",
    "JOINT_INDEX",
    "JOINT_LOWER",
    "JOINT_UPPER",
    "LEFT",
    "NECK",
    "N_JOINTS",
    "RIGHT",
    "T_ROBOT_TO_BASE",
    "to_base",
]

JOINT_INDEX = {n: i for i, n in enumerate(robot.JOINT_NAMES)}
NECK = np.array([JOINT_INDEX["neck_roll"], JOINT_INDEX["neck_yaw"]])
LEFT = np.array([JOINT_INDEX[n] for n in robot.arm_joint_names("left")])
RIGHT = np.array([JOINT_INDEX[n] for n in robot.arm_joint_names("right")])
GRIP = np.array([JOINT_INDEX["left_grip"], JOINT_INDEX["right_grip"]])
N_JOINTS = len(robot.JOINT_NAMES)
JOINT_LOWER = np.array([j.lower for j in robot.JOINTS])
JOINT_UPPER = np.array([j.upper for j in robot.JOINTS])
T_ROBOT_TO_BASE = {arm: np.linalg.inv(robot.transform_base_to_robot(arm)) for arm in robot.ARMS}


def to_base(arm: str, pos_robot: np.ndarray) -> np.ndarray:
    """Robot-frame positions (..., 3) -> the arm's DH base frame (``ik.solve``'s frame)."""
    T = T_ROBOT_TO_BASE[arm]
    return np.asarray(pos_robot, dtype=float) @ T[:3, :3].T + T[:3, 3]
