"""Body-size-normalised joint features per 100 ms step, and the causal windows the body-mood network reads."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from perception.errors import MalformedInputError
from perception.lma import step_grid
from perception.streams.skeleton import JOINT_INDEX, SkeletonSequence
from perception.thesis import KINECT_JOINTS, STATE_PERIOD

__all__ = [
    "FEATURE_JOINTS",
    "N_FEATURES",
    "WINDOW_STEPS",
    "StepJoints",
    "mirror_sequence",
    "step_joints",
    "windows",
]

# Hand tips and thumbs are left out: Kinect V2 tracks them poorly and mocap maps them from the hand alone.
FEATURE_JOINTS: tuple[str, ...] = tuple(
    j for j in KINECT_JOINTS if j not in ("HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight")
)
_IDX = np.array([JOINT_INDEX[j] for j in FEATURE_JOINTS])
_ROOT = FEATURE_JOINTS.index("SpineBase")
_NECK = FEATURE_JOINTS.index("SpineShoulder")
_HEAD = FEATURE_JOINTS.index("Head")
_HIP_L = JOINT_INDEX["HipLeft"]
_HIP_R = JOINT_INDEX["HipRight"]
WINDOW_STEPS = 20  # the network sees the last 2 s (20 steps of 100 ms)
N_FEATURES = 6 * len(FEATURE_JOINTS)  # position and velocity, 3 axes each, per joint
_SWAP = np.array([JOINT_INDEX[j.replace("Left", "#").replace("Right", "Left").replace("#", "Right")]
                  for j in KINECT_JOINTS])  # fmt: skip


@dataclass(frozen=True)
class StepJoints:
    """Joint positions per 100 ms step, heading-normalised, relative to SpineBase.

    Attributes:
        t: Step start times (N,) [s] (the grid of :func:`perception.states.body_states`).
        pos: (N, J, 3) [m]: mean over the step's frames, rotated about the vertical so that the hip line
            lies along +x, SpineBase at the origin; J = len(FEATURE_JOINTS).
        size: (N,) [m] torso + neck-to-head length (SpineBase-SpineShoulder-Head), the body-size unit.
        valid: (N,) bool: the step had a frame with every feature joint tracked.
        root: (N, 3) [m] SpineBase in the camera frame (mean over the step's frames): its velocity, turned
            into the body's heading frame, is the root joint's velocity feature (walking speed and sway).
        yaw: (N,) [rad] heading of the hip line in the ground plane (circular mean over the step).
    """

    t: NDArray[np.float64]
    pos: NDArray[np.float64]
    size: NDArray[np.float64]
    valid: NDArray[np.bool_]
    root: NDArray[np.float64]
    yaw: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.t.shape[0])


def mirror_sequence(seq: SkeletonSequence) -> SkeletonSequence:
    """The recording mirrored left-right (camera x negated, Left/Right joints swapped): an augmentation."""
    xyz = np.array(seq.xyz)[:, _SWAP]
    xyz[..., 0] *= -1.0
    return SkeletonSequence(seq.t, xyz, np.asarray(seq.tracked)[:, _SWAP])


def step_joints(seq: SkeletonSequence, t0: float | None = None) -> StepJoints:
    """Per-step, heading- and position-normalised joints of a recording (sizes kept for the windows).

    Args:
        seq: The recording.
        t0: Start of step 0 [s]; None = the grid :func:`perception.states.body_states` uses.
    """
    t0, n = step_grid(seq.t, t0)
    xyz = np.asarray(seq.xyz, dtype=np.float64)
    ok = np.asarray(seq.tracked)[:, _IDX].all(axis=1)
    step = np.floor((np.asarray(seq.t) - t0) / STATE_PERIOD + 1e-6).astype(np.int64)
    keep = ok & (step >= 0) & (step < n)
    hip = xyz[:, _HIP_L] - xyz[:, _HIP_R]
    yaw = np.arctan2(hip[:, 2], hip[:, 0])  # angle of the hip line in the ground plane (x, z)
    c, s = np.cos(yaw), np.sin(yaw)
    rel = xyz[:, _IDX] - xyz[:, _IDX[_ROOT]][:, None]
    # Rotate about y by -yaw: the hip line goes to +x.
    x = c[:, None] * rel[..., 0] + s[:, None] * rel[..., 2]
    z = -s[:, None] * rel[..., 0] + c[:, None] * rel[..., 2]
    frame = np.stack([x, rel[..., 1], z], axis=-1)
    cnt = np.bincount(step[keep], minlength=n).astype(np.float64)
    pos = np.zeros((n, len(FEATURE_JOINTS), 3))
    flat = frame[keep].reshape(int(keep.sum()), -1)
    for k in range(flat.shape[1]):
        pos.reshape(n, -1)[:, k] = np.bincount(step[keep], weights=flat[:, k], minlength=n)
    valid = cnt > 0
    pos[valid] /= cnt[valid, None, None]
    root = np.zeros((n, 3))
    for k in range(3):
        root[:, k] = np.bincount(step[keep], weights=xyz[keep, _IDX[_ROOT], k], minlength=n)
    root[valid] /= cnt[valid, None]
    yaw_step = np.arctan2(np.bincount(step[keep], weights=s[keep], minlength=n),
                          np.bincount(step[keep], weights=c[keep], minlength=n))  # fmt: skip
    size = np.linalg.norm(pos[:, _NECK] - pos[:, _ROOT], axis=-1) + np.linalg.norm(
        pos[:, _HEAD] - pos[:, _NECK], axis=-1
    )
    pos[~valid] = 0.0
    size[~valid] = 0.0
    root[~valid] = 0.0
    yaw_step[~valid] = 0.0
    return StepJoints(t0 + STATE_PERIOD * np.arange(n), pos, size, valid, root, yaw_step)


def windows(sj: StepJoints, steps: NDArray[np.intp] | None = None) -> NDArray[np.float32]:
    """Causal network inputs: for each step n, the 20 steps up to n, body-size normalised.

    Invalid steps in a window are filled with the nearest earlier valid step (the first valid one before
    any); positions and step-to-step velocities are divided by the median body size of the window's valid
    steps; velocities are per second; the root joint's velocity is that of SpineBase itself, in the body's
    heading frame. A window that reaches before the recording repeats its first step.

    Args:
        sj: Per-step joints.
        steps: Which steps (indices); None = all.

    Returns:
        (len(steps), N_FEATURES, WINDOW_STEPS) float32, time last (oldest first).

    Raises:
        MalformedInputError: The recording has no valid step.
    """
    if not sj.valid.any():
        raise MalformedInputError("body-mood features: the recording has no step with every joint tracked")
    n = len(sj)
    idx_valid = np.flatnonzero(sj.valid)
    # Forward fill of invalid steps (back fill before the first valid one).
    src = np.maximum.accumulate(np.where(sj.valid, np.arange(n), -1))
    src[src < 0] = idx_valid[0]
    pos = sj.pos[src]
    size = sj.size[src]
    root = sj.root[src]
    yaw = sj.yaw[src]
    steps = np.arange(n) if steps is None else np.asarray(steps, dtype=np.intp)
    w = WINDOW_STEPS
    # Window indices k = n-w+1 .. n, clamped at 0; one extra earlier step for the first velocity.
    win = np.clip(steps[:, None] + np.arange(-w, 1)[None, :], 0, n - 1)  # (S, w + 1)
    p = pos[win]  # (S, w+1, J, 3)
    scale = np.median(size[win[:, 1:]], axis=1)  # (S,)
    scale = np.where(scale > 1e-3, scale, 1.0)
    p = p / scale[:, None, None, None]
    v = np.diff(p, axis=1) / STATE_PERIOD  # (S, w, J, 3)
    # The root (always at the origin) gets its own velocity in the heading frame of the later step.
    r = root[win] / scale[:, None, None]
    dr = np.diff(r, axis=1) / STATE_PERIOD  # (S, w, 3)
    cy, sy = np.cos(yaw[win[:, 1:]]), np.sin(yaw[win[:, 1:]])
    v[:, :, _ROOT, 0] = cy * dr[..., 0] + sy * dr[..., 2]
    v[:, :, _ROOT, 1] = dr[..., 1]
    v[:, :, _ROOT, 2] = -sy * dr[..., 0] + cy * dr[..., 2]
    feats = np.concatenate([p[:, 1:], v], axis=-1)  # (S, w, J, 6)
    return np.ascontiguousarray(feats.reshape(len(steps), w, -1).transpose(0, 2, 1)).astype(np.float32)
