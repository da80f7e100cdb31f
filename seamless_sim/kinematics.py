"""Batched forward kinematics and geometric Jacobians of the Seamless arms and neck, from the DH table."""

from __future__ import annotations

import numpy as np

from seamless_sim import robot
from seamless_sim.errors import InvalidInputError, NotFoundError

__all__ = [
    "HAND_MIRROR",
    "MIRROR",
    "MIRROR_SIGN",
    "check_q",
    "dh_transform",
    "fk",
    "fk_frames",
    "fk_head",
    "fk_robot",
    "jacobian",
    "mirror_pose",
    "mirror_q",
    "rotation_error",
]

MIRROR_SIGN = robot.MIRROR_SIGN
# Mirror through the sagittal plane, written in the DH base frames: the left base is the robot frame
# turned 180 deg about z and the right base is the robot frame, so y_robot -> -y_robot reads x -> -x here.
MIRROR = np.diag([-1.0, 1.0, 1.0])
# The mirrored hand frame is left-handed; flipping its z axis makes it the right hand's (proper) frame.
HAND_MIRROR = np.diag([1.0, 1.0, -1.0])

_ALPHA = np.array([r.alpha for r in robot.DH_TABLE])
_A = np.array([r.a for r in robot.DH_TABLE])
_D = np.array([r.d for r in robot.DH_TABLE])
_OFFSET = np.array([r.theta_offset for r in robot.DH_TABLE])


def _check_arm(arm: str) -> None:
    if arm not in robot.ARMS:
        raise NotFoundError("arm", arm, robot.ARMS)


def check_q(q: np.ndarray, n: int = 6, name: str = "q") -> np.ndarray:
    """Validate joint angles: float array of shape (..., n), all finite.

    Args:
        q: Joint angles in [rad].
        n: Required size of the last axis.
        name: Argument name used in the error message.

    Returns:
        ``q`` as a float64 array.

    Raises:
        InvalidInputError: Wrong last-axis size or a non-finite entry (the message gives its index).
    """
    q = np.asarray(q, dtype=float)
    if q.ndim == 0 or q.shape[-1] != n:
        raise InvalidInputError(f"{name} must have shape (..., {n}), got {q.shape}")
    bad = ~np.isfinite(q)
    if bad.any():
        idx = tuple(int(i[0]) for i in np.nonzero(bad))
        raise InvalidInputError(f"{name} has a non-finite entry at index {idx}: {q[idx]}")
    return q


def dh_transform(alpha: np.ndarray, a: np.ndarray, theta: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Modified-DH link transform ``Rx(alpha) Dx(a) Rz(theta) Dz(d)``, broadcast over all arguments.

    Args:
        alpha: Link twist in [rad].
        a: Link length in [m].
        theta: Joint angle including offset in [rad].
        d: Link offset in [m].

    Returns:
        Array (..., 4, 4).
    """
    alpha, a, theta, d = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (alpha, a, theta, d)))
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    T = np.zeros(alpha.shape + (4, 4))
    T[..., 0, 0] = ct
    T[..., 0, 1] = -st
    T[..., 0, 3] = a
    T[..., 1, 0] = st * ca
    T[..., 1, 1] = ct * ca
    T[..., 1, 2] = -sa
    T[..., 1, 3] = -sa * d
    T[..., 2, 0] = st * sa
    T[..., 2, 1] = ct * sa
    T[..., 2, 2] = ca
    T[..., 2, 3] = ca * d
    T[..., 3, 3] = 1.0
    return T


def fk_frames(arm: str, q: np.ndarray) -> np.ndarray:
    """All DH frames of one arm: frames 1..6 and the hand, in the arm's DH base frame.

    Args:
        arm: ``"left"`` or ``"right"``.
        q: Joint angles (..., 6) in [rad], thesis convention.

    Returns:
        Array (..., 7, 4, 4); index i < 6 is frame i+1 (whose z axis is joint i+1's axis), 6 is the hand.
    """
    _check_arm(arm)
    q = check_q(q)
    theta = np.concatenate([q, np.zeros(q.shape[:-1] + (1,))], axis=-1) + _OFFSET
    links = dh_transform(_ALPHA, _A, theta, _D)  # (..., 7, 4, 4)
    out = np.empty_like(links)
    acc = links[..., 0, :, :]
    out[..., 0, :, :] = acc
    for i in range(1, links.shape[-3]):
        acc = acc @ links[..., i, :, :]
        out[..., i, :, :] = acc
    return out


def fk(arm: str, q: np.ndarray) -> np.ndarray:
    """Hand pose of one arm in its DH base frame.

    Both arms use the same DH table; the right arm's base frame is the mirror-compatible one described in
    ``seamless_sim.robot``, so ``fk("right", MIRROR_SIGN * q) == mirror_pose(fk("left", q))``.

    Args:
        arm: ``"left"`` or ``"right"``.
        q: Joint angles (..., 6) in [rad].

    Returns:
        Array (..., 4, 4): hand frame -> base frame.
    """
    return fk_frames(arm, q)[..., -1, :, :]


def fk_robot(arm: str, q: np.ndarray) -> np.ndarray:
    """Hand pose in the robot frame (x forward, y left, z up, origin on the floor).

    Args:
        arm: ``"left"`` or ``"right"``.
        q: Joint angles (..., 6) in [rad].

    Returns:
        Array (..., 4, 4): hand frame -> robot frame.
    """
    return robot.transform_base_to_robot(arm) @ fk(arm, q)


def jacobian(arm: str, q: np.ndarray) -> np.ndarray:
    """Geometric Jacobian of the hand frame origin, in the arm's DH base frame.

    Args:
        arm: ``"left"`` or ``"right"``.
        q: Joint angles (..., 6) in [rad].

    Returns:
        Array (..., 6, 6): rows 0-2 map joint rates to the hand's linear velocity in [m/s], rows 3-5 to its
        angular velocity in [rad/s] (the ``jacp``/``jacr`` pair of ``mujoco.mj_jacSite``).
    """
    frames = fk_frames(arm, q)
    z = frames[..., :6, :3, 2]  # joint axes (..., 6, 3)
    o = frames[..., :6, :3, 3]  # joint origins
    p = frames[..., 6, None, :3, 3]
    jp = np.cross(z, p - o)
    return np.concatenate([np.swapaxes(jp, -1, -2), np.swapaxes(z, -1, -2)], axis=-2)


def mirror_q(q: np.ndarray) -> np.ndarray:
    """Map joint angles of one arm to those of the mirrored pose of the other arm (``MIRROR_SIGN * q``)."""
    return check_q(q) * MIRROR_SIGN


def mirror_pose(T: np.ndarray) -> np.ndarray:
    """Mirror a hand pose through the sagittal plane, from one arm's base frame to the other's.

    Args:
        T: Poses (..., 4, 4) in one arm's DH base frame.

    Returns:
        Poses (..., 4, 4) in the other arm's base frame: ``position -> MIRROR @ position`` and
        ``R -> MIRROR @ R @ HAND_MIRROR``. The map is its own inverse.
    """
    T = np.asarray(T, dtype=float)
    out = T.copy()
    out[..., :3, :3] = MIRROR @ T[..., :3, :3] @ HAND_MIRROR
    out[..., :3, 3] = T[..., :3, 3] @ MIRROR.T
    return out


def fk_head(q_neck: np.ndarray) -> np.ndarray:
    """Pose of the head site (centre of the eyes screen) in the robot frame.

    The neck yaw joint turns about the robot's z axis on the trunk centre line; the neck roll joint (the
    thesis' name for the nodding DOF) turns about the yawed lateral axis ``robot.NECK_ROLL_HEIGHT`` above it,
    positive = nod down.

    Args:
        q_neck: (..., 2) as ``[neck_roll, neck_yaw]`` in [rad].

    Returns:
        Array (..., 4, 4): head frame (x out of the screen, z up) -> robot frame.
    """
    q_neck = check_q(q_neck, 2, "q_neck")
    roll, yaw = q_neck[..., 0], q_neck[..., 1]
    cy, sy, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(roll), np.sin(roll)
    Rz = np.zeros(q_neck.shape[:-1] + (3, 3))
    Rz[..., 0, 0], Rz[..., 0, 1], Rz[..., 1, 0], Rz[..., 1, 1], Rz[..., 2, 2] = cy, -sy, sy, cy, 1.0
    Ry = np.zeros_like(Rz)
    Ry[..., 0, 0], Ry[..., 0, 2], Ry[..., 1, 1], Ry[..., 2, 0], Ry[..., 2, 2] = cr, sr, 1.0, -sr, cr
    R = Rz @ Ry
    pivot = np.array([0.0, 0.0, robot.NECK_ROLL_HEIGHT])  # nodding axis, above the yaw joint
    T = np.zeros(q_neck.shape[:-1] + (4, 4))
    T[..., :3, :3] = R
    yaw_joint = [0.0, 0.0, robot.SHOULDER_HEIGHT + robot.NECK_OFFSET]
    T[..., :3, 3] = yaw_joint + Rz @ pivot + R @ (np.asarray(robot.HEAD_OFFSET) - pivot)
    T[..., 3, 3] = 1.0
    return T


def rotation_error(R_a: np.ndarray, R_b: np.ndarray) -> np.ndarray:
    """Geodesic angle between rotations, broadcast over leading axes.

    Args:
        R_a: Rotations (..., 3, 3).
        R_b: Rotations (..., 3, 3).

    Returns:
        Angles (...) in [rad], in [0, pi].
    """
    R = np.swapaxes(np.asarray(R_a, dtype=float), -1, -2) @ np.asarray(R_b, dtype=float)
    cos = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    # atan2 of the skew part keeps full precision for small angles, where arccos(trace) loses ~1e-8 rad.
    vee = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    return np.arctan2(np.linalg.norm(vee, axis=-1) / 2.0, cos)
