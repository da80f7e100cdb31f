"""BVH forward kinematics, vectorised over frames, for all joints or only those a caller needs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from perception.streams.bvh.parse import _POS_AXES, _ROT_AXES, BvhSkeleton

__all__ = ["forward_kinematics", "joint_positions"]

_FRAME_BLOCK = 1 << 14  # frames per block: bounds the temporaries of one joint's rotations


def _turn(r: np.ndarray, axis: int, deg: np.ndarray) -> None:
    """``r <- r @ R_axis(deg)`` in place, for rotations stored axis-first: ``r[i, k]`` is an (F,) array."""
    a = np.deg2rad(deg)
    c, s = np.cos(a), np.sin(a)
    i, j = ((1, 2), (2, 0), (0, 1))[axis]  # R_axis turns column i toward column j
    ci, cj = r[:, i].copy(), r[:, j]
    r[:, i] = ci * c + cj * s
    r[:, j] = cj * c - ci * s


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
    col0 = np.concatenate([[0], np.cumsum([len(c) for c in bvh.channels])]).astype(int)
    pos_out = np.empty((n_f, len(joints), 3))
    rot_out = np.empty((n_f, len(rot_joints), 3, 3))
    eye = np.eye(3)[:, :, None]
    for a in range(0, n_f, _FRAME_BLOCK):
        mo = bvh.motion[a : a + _FRAME_BLOCK]
        n = mo.shape[0]
        # Axis-first (3, n) positions and (3, 3, n) rotations: 3 x 3 products become whole-array operations.
        g_pos: dict[int, np.ndarray] = {}
        g_rot: dict[int, np.ndarray] = {}
        for j in order:
            p = bvh.parents[j]
            chans = [c.lower() for c in bvh.channels[j]]
            cols = {c: mo[:, col0[j] + k] for k, c in enumerate(chans)}
            if any(c in _POS_AXES for c in chans):
                t = np.zeros((3, n))
                for c, ax in _POS_AXES.items():
                    if c in cols:
                        t[ax] = cols[c]
            else:
                t = np.broadcast_to(bvh.offsets[j][:, None], (3, n))
            if p < 0:
                g_pos[j] = np.array(t)
                r = np.broadcast_to(eye, (3, 3, n)).copy()
            else:
                rp = g_rot[p]
                g_pos[j] = g_pos[p] + rp[:, 0] * t[0] + rp[:, 1] * t[1] + rp[:, 2] * t[2]
                r = rp.copy()
            for c in chans:
                if c in _ROT_AXES:
                    _turn(r, _ROT_AXES[c], cols[c])
            g_rot[j] = r
        for i, j in enumerate(joints):
            pos_out[a : a + n, i] = g_pos[j].T
        for i, j in enumerate(rot_joints):
            rot_out[a : a + n, i] = g_rot[j].transpose(2, 0, 1)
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
