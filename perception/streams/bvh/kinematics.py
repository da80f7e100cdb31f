"""BVH forward kinematics, vectorised over frames, for all joints or only those a caller needs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from perception.streams.bvh.parse import _POS_AXES, _ROT_AXES, BvhSkeleton

__all__ = ["forward_kinematics", "joint_positions"]

_FRAME_BLOCK = 1 << 14  # frames per block: bounds the temporaries of one joint's rotations


def _rot(axis: int, deg: np.ndarray) -> np.ndarray:
    """Rotation matrices about a coordinate axis (right-handed, degrees), shape (F, 3, 3)."""
    a = np.deg2rad(deg)
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(deg.shape + (3, 3))
    i, j = ((1, 2), (0, 2), (0, 1))[axis]
    m[..., axis, axis] = 1.0
    m[..., i, i] = c
    m[..., j, j] = c
    if axis == 1:
        m[..., 0, 2], m[..., 2, 0] = s, -s
    else:
        m[..., i, j], m[..., j, i] = -s, s
    return m


def _closure(bvh: BvhSkeleton, joints: Sequence[int]) -> list[int]:
    """The joints and all their ancestors, in file order (parents before children)."""
    need = np.zeros(len(bvh.names), dtype=bool)
    for j in joints:
        while j >= 0 and not need[j]:
            need[j] = True
            j = bvh.parents[j]
    return [int(j) for j in np.flatnonzero(need)]


def joint_positions(
    bvh: BvhSkeleton, joints: Sequence[int], rot_joints: Sequence[int] = ()
) -> tuple[np.ndarray, np.ndarray]:
    """World positions of some joints (and world rotations of others) in every frame, in file units.

    Only the joints asked for and their ancestors are computed, a block of frames at a time, so the cost is
    proportional to frames x (those joints), whatever the size of the rest of the hierarchy.

    Args:
        bvh: The parsed file.
        joints: Joint indices whose positions are wanted.
        rot_joints: Joint indices whose world rotations are wanted.

    Returns:
        ``(pos, rot)``: shapes (F, len(joints), 3) and (F, len(rot_joints), 3, 3).
    """
    n_f = bvh.motion.shape[0]
    order = _closure(bvh, list(joints) + list(rot_joints))
    col0 = np.concatenate([[0], np.cumsum([len(c) for c in bvh.channels])])
    pos_out = np.empty((n_f, len(joints), 3))
    rot_out = np.empty((n_f, len(rot_joints), 3, 3))
    for a in range(0, max(n_f, 1), _FRAME_BLOCK):
        mo = bvh.motion[a : a + _FRAME_BLOCK]
        n = mo.shape[0]
        if n == 0:
            break
        g_pos: dict[int, np.ndarray] = {}
        g_rot: dict[int, np.ndarray | None] = {}  # None: the identity (saves work on channel-less chains)
        for j in order:
            t = np.broadcast_to(bvh.offsets[j], (n, 3))
            r = None
            chans = bvh.channels[j]
            if any(c.lower() in _POS_AXES for c in chans):
                t = np.zeros((n, 3))
            for k, c in enumerate(chans):
                v = mo[:, col0[j] + k]
                lc = c.lower()
                if lc in _POS_AXES:
                    t[:, _POS_AXES[lc]] = v
                else:
                    m = _rot(_ROT_AXES[lc], v)
                    r = m if r is None else r @ m
            p = bvh.parents[j]
            if p < 0:
                g_pos[j], g_rot[j] = np.array(t), r
            else:
                rp = g_rot[p]
                g_pos[j] = g_pos[p] + (t if rp is None else np.einsum("fij,fj->fi", rp, t))
                g_rot[j] = r if rp is None else (rp if r is None else rp @ r)
        for i, j in enumerate(joints):
            pos_out[a : a + n, i] = g_pos[j]
        for i, j in enumerate(rot_joints):
            rj = g_rot[j]
            rot_out[a : a + n, i] = np.eye(3) if rj is None else rj
    return pos_out, rot_out


def forward_kinematics(bvh: BvhSkeleton) -> tuple[np.ndarray, np.ndarray]:
    """World positions and rotations of every joint in every frame (file units).

    A joint's transform relative to its parent is a translation (its position channels if it has them,
    otherwise its ``OFFSET``) followed by the rotations in the order its ``CHANNELS`` line lists them
    (``Zrotation Xrotation Yrotation`` = R_z R_x R_y, intrinsic, degrees).

    Returns:
        ``(pos, rot)``: shapes (F, J, 3) and (F, J, 3, 3).
    """
    every = list(range(len(bvh.names)))
    return joint_positions(bvh, every, every)
