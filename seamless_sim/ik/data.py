"""IK training data: joint angles sampled within the limits, FK to hand poses, ``.npz`` storage."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from perception import io as safe_io
from perception.errors import MalformedInputError
from seamless_sim import kinematics, robot
from seamless_sim.errors import InvalidInputError

__all__ = [
    "GESTURE_WORKSPACE",
    "IKDataset",
    "Workspace",
    "load_npz",
    "rot6d",
    "sample_dataset",
    "sample_joint_angles",
    "save_npz",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Workspace:
    """Axis-aligned box of hand positions in the robot frame (x forward, y left, z up, origin on the floor).

    Attributes:
        lower: Box corner (x, y, z) with the smallest coordinates in [m].
        upper: Opposite corner in [m].
    """

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    def __post_init__(self) -> None:
        ordered = all(a < b for a, b in zip(self.lower, self.upper))
        if len(self.lower) != 3 or len(self.upper) != 3 or not ordered:
            raise InvalidInputError(
                f"workspace box needs lower < upper in x, y, z; got {self.lower}, {self.upper}"
            )

    def contains(self, p: np.ndarray) -> np.ndarray:
        """Whether positions (..., 3) in [m], robot frame, lie in the box; returns (...,) bool."""
        p = np.asarray(p, dtype=float)
        return np.all((p >= self.lower) & (p <= self.upper), axis=-1)


# Gesture workspace of the LEFT hand, robot frame (choice): in front of the chest, from 10 cm in front of the
# shoulder line to the arm's reach, from the robot's right side (the hands meet and cross in front of the
# body) to well out on its left, from waist height (shoulder line 1.20 m above the floor) to above the head.
# The right hand's box is its mirror image; the right arm reuses the left model through the mirror.
GESTURE_WORKSPACE = Workspace(lower=(0.10, -0.30, 0.80), upper=(0.65, 0.60, 1.60))


@dataclass(frozen=True)
class IKDataset:
    """Joint angles and the hand poses they give, for one arm.

    Attributes:
        q: Joint angles (n, 6) in [rad], thesis convention, within the arm's limits.
        pos: Hand positions (n, 3) in [m], in the arm's DH base frame.
        rot: Hand orientations (n, 3, 3), in the arm's DH base frame.
        arm: ``"left"`` or ``"right"``.
        seed: Seed of the generator that drew the angles (``-1`` if unknown).
        gesture_fraction: Share of samples drawn inside ``GESTURE_WORKSPACE``.
    """

    q: np.ndarray
    pos: np.ndarray
    rot: np.ndarray
    arm: str = "left"
    seed: int = -1
    gesture_fraction: float = 0.0

    def __post_init__(self) -> None:
        n = len(self.q)
        if self.q.shape != (n, 6) or self.pos.shape != (n, 3) or self.rot.shape != (n, 3, 3):
            raise InvalidInputError(
                f"IK dataset arrays disagree: q {self.q.shape}, pos {self.pos.shape}, rot {self.rot.shape}"
            )

    def __len__(self) -> int:
        return len(self.q)


def rot6d(R: np.ndarray) -> np.ndarray:
    """Continuous 6D rotation representation: the first two columns of R, concatenated.

    Args:
        R: Rotations (..., 3, 3).

    Returns:
        Array (..., 6): ``[R[:, 0], R[:, 1]]`` (Zhou et al., CVPR 2019).
    """
    R = np.asarray(R)
    return np.concatenate([R[..., :, 0], R[..., :, 1]], axis=-1)


def sample_joint_angles(
    n: int,
    rng: np.random.Generator,
    arm: str = "left",
    gesture_fraction: float = 0.5,
    workspace: Workspace = GESTURE_WORKSPACE,
) -> np.ndarray:
    """Draw joint angles uniformly within the limits, with extra samples whose hand lies in the workspace.

    ``n - round(gesture_fraction * n)`` samples are uniform in the joint box; the rest are uniform samples
    kept only when the hand lands in ``workspace`` (rejection sampling, so they are uniform in joint space
    restricted to that region). About a quarter of uniform samples land in the default box.

    Args:
        n: Number of samples.
        rng: Random generator (the only source of randomness).
        arm: ``"left"`` or ``"right"`` (the right arm's workspace is the mirror of the left box).
        gesture_fraction: Share in [0, 1] of samples drawn inside the workspace.
        workspace: Box in the robot frame, given for the LEFT hand.

    Returns:
        Joint angles (n, 6) in [rad]; the two groups are shuffled together.
    """
    if n < 0 or not 0.0 <= gesture_fraction <= 1.0:
        raise InvalidInputError(f"need n >= 0 and 0 <= gesture_fraction <= 1, got n={n}, {gesture_fraction}")
    lim = robot.arm_limits(arm)
    n_gest = int(round(gesture_fraction * n))
    parts = [rng.uniform(lim[:, 0], lim[:, 1], size=(n - n_gest, 6))]
    flip = np.array([1.0, -1.0, 1.0]) if arm == "right" else np.ones(3)
    kept = 0
    while kept < n_gest:
        batch = rng.uniform(lim[:, 0], lim[:, 1], size=(max(4 * (n_gest - kept), 1024), 6))
        p = kinematics.fk_robot(arm, batch)[:, :3, 3] * flip
        inside = batch[workspace.contains(p)][: n_gest - kept]
        if len(inside) == 0 and len(batch) > 10**6:
            raise InvalidInputError(f"workspace {workspace} is out of the arm's reach")
        parts.append(inside)
        kept += len(inside)
    q = np.concatenate(parts)
    return q[rng.permutation(n)]


def sample_dataset(
    n: int,
    rng: np.random.Generator,
    arm: str = "left",
    gesture_fraction: float = 0.5,
    seed: int = -1,
) -> IKDataset:
    """Sample joint angles (see ``sample_joint_angles``) and their hand poses by forward kinematics.

    Args:
        n: Number of samples.
        rng: Random generator.
        arm: ``"left"`` or ``"right"``.
        gesture_fraction: Share of samples whose hand lies in ``GESTURE_WORKSPACE``.
        seed: Seed behind ``rng``, stored with the data for the record.

    Returns:
        The dataset, poses in the arm's DH base frame.
    """
    q = sample_joint_angles(n, rng, arm, gesture_fraction)
    T = kinematics.fk(arm, q) if n else np.zeros((0, 4, 4))
    return IKDataset(q, T[:, :3, 3].copy(), T[:, :3, :3].copy(), arm, seed, gesture_fraction)


def save_npz(path: str | Path, data: IKDataset) -> Path:
    """Write a dataset to ``.npz`` (arrays ``q``, ``pos``, ``rot`` and scalars ``arm``, ``seed``, ...).

    Args:
        path: Output file; parent folders are created.
        data: The dataset.

    Returns:
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with safe_io.atomic_write(path, "wb") as fh:
        _savez(fh, data)
    log.info("wrote %d IK samples to %s", len(data), path)
    return path


def _savez(fh, data: IKDataset) -> None:
    np.savez_compressed(
        fh,
        q=data.q,
        pos=data.pos,
        rot=data.rot,
        arm=np.array(data.arm),
        seed=np.array(data.seed),
        gesture_fraction=np.array(data.gesture_fraction),
        limits=robot.arm_limits(data.arm),
    )


def load_npz(path: str | Path) -> IKDataset:
    """Read a dataset written by ``save_npz``.

    Raises:
        InvalidInputError: A field is missing or has the wrong shape (the message names the file and field).
    """
    path = Path(path)
    try:
        f = safe_io.load_npz(path)  # member headers checked before allocating; zip/deflate errors named
    except MalformedInputError as exc:
        raise InvalidInputError(str(exc)) from None
    for key in ("q", "pos", "rot", "arm"):
        if key not in f:
            raise InvalidInputError(f"{path}: missing field {key!r}")
    arm = str(f["arm"])
    if arm not in robot.ARMS:
        raise InvalidInputError(f"{path}: field 'arm' is {arm!r}, expected one of {robot.ARMS}")
    try:
        data = IKDataset(
            np.asarray(f["q"], float), np.asarray(f["pos"], float), np.asarray(f["rot"], float), arm,
            int(f["seed"]) if "seed" in f else -1,
            float(f["gesture_fraction"]) if "gesture_fraction" in f else math.nan,
        )
    except InvalidInputError as exc:
        raise InvalidInputError(f"{path}: {exc}") from None
    if not (np.isfinite(data.q).all() and np.isfinite(data.pos).all() and np.isfinite(data.rot).all()):
        raise InvalidInputError(f"{path}: non-finite values in the dataset")
    return data
