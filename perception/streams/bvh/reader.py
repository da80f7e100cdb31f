"""BVH to the 25 Kinect V2 joints: the humanoid by structure, units, derived joints, a virtual sensor."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from perception.errors import MalformedInputError, PerceptionError
from perception.streams.bvh.kinematics import joint_positions
from perception.streams.bvh.parse import BvhSkeleton, read_bvh
from perception.streams.bvh.structure import Humanoid, Limb, find_humanoid
from perception.thesis import KINECT_JOINTS

__all__ = ["NOMINAL_LEG", "NOMINAL_PATH", "NOMINAL_STATURE", "UNITS", "BvhUnitsWarning", "read_bvh_arrays"]

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254}
# Auto units: the hips-to-head path plus the hip-to-ankle path of an adult is 1.0..2.2 m; NOMINAL_PATH is that
# path of a nominal adult of NOMINAL_STATURE standing height.
_PATH_RANGE = (1.0, 2.2)
NOMINAL_PATH = 1.45  # [m]
# Scale without a unit (and height=): from the leg (hip-knee-ankle), the most constant length of real rigs
# (0.77..0.91 m in the real files of docs/body_sources_bvh.md, against 1.20..1.61 m for the path above, whose
# spine and head joints sit differently in every rig). 0.85 m is 0.5 of the nominal stature (Winter's
# segment table gives 0.49).
NOMINAL_LEG = 0.85  # [m]
NOMINAL_STATURE = 1.70  # [m]
_HEIGHT_RANGE = (0.5, 2.5)  # [m] accepted for height=


class BvhUnitsWarning(UserWarning):
    """The units of a BVH file were not m, cm, mm or inches; it was scaled to a nominal adult."""


def _path_length(bvh: BvhSkeleton, joints: list[int]) -> float:
    return float(sum(np.linalg.norm(bvh.offsets[b]) for b in joints[1:]))


def _up_chain(bvh: BvhSkeleton, child: int, ancestor: int) -> list[int]:
    out = [child]
    while out[-1] != ancestor:
        out.append(bvh.parents[out[-1]])
    return out[::-1]


def _scale(where: str, raw_len: float, raw_leg: float, units: str | float, height: float | None) -> float:
    """Factor from file units to metres (see :func:`read_bvh_arrays`); ``where`` is ``path:line``.

    ``raw_len`` (hips-to-head plus leg path) picks the unit; ``raw_leg`` (hip-knee-ankle) scales otherwise.
    """
    if raw_len <= 0 or raw_leg <= 0 or not math.isfinite(raw_len + raw_leg):
        raise MalformedInputError(f"{where}: the skeleton has no size (all spine and leg OFFSETs are zero)")
    if height is not None:
        if units != "auto":
            raise PerceptionError(
                f"give units= or height=, not both (got units={units!r}, height={height!r})"
            )
        if not (isinstance(height, (int, float)) and math.isfinite(height)):
            raise PerceptionError(f"height must be a number of metres, got {height!r}")
        if not _HEIGHT_RANGE[0] <= height <= _HEIGHT_RANGE[1]:
            raise PerceptionError(
                f"height must be in [{_HEIGHT_RANGE[0]}, {_HEIGHT_RANGE[1]}] m, got {height!r}"
            )
        return height * (NOMINAL_LEG / NOMINAL_STATURE) / raw_leg
    if isinstance(units, str):
        if units in UNITS:
            return UNITS[units]
        if units != "auto":
            raise PerceptionError(
                f"units must be 'auto', one of {', '.join(UNITS)} or a factor, got {units!r}"
            )
        for s in UNITS.values():
            if _PATH_RANGE[0] <= raw_len * s <= _PATH_RANGE[1]:
                return s
        scale = NOMINAL_LEG / raw_leg
        warnings.warn(
            f"{where}: the units are not m, cm, mm or inches (hips-to-head plus leg path {raw_len:.4g} "
            f"file units); scaled by {scale:.6g} to a nominal {NOMINAL_STATURE} m adult (hip to ankle "
            f"{NOMINAL_LEG} m); pass units= or height= to override",
            BvhUnitsWarning,
            stacklevel=3,
        )
        return scale
    if isinstance(units, bool) or not isinstance(units, (int, float)):
        raise PerceptionError(f"units must be 'auto', one of {', '.join(UNITS)} or a factor, got {units!r}")
    scale = float(units)
    if not (math.isfinite(scale) and scale > 0):
        raise PerceptionError(f"units factor must be positive, got {units!r}")
    return scale


# Proper rotations that take the file's up axis (+x, -x, +y, -y, +z, -z) to +y.
_TO_Y_UP = {
    (0, 1): np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
    (0, -1): np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
    (1, 1): np.eye(3),
    (1, -1): np.diag([1.0, -1.0, -1.0]),
    (2, 1): np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
    (2, -1): np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
}


def _mean_dir(v: np.ndarray) -> np.ndarray:
    return (v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)).mean(axis=0)


def _up_rotation(where: str, head: np.ndarray, pelvis: np.ndarray, ankles: np.ndarray) -> np.ndarray:
    """Rotation to y up: the file axis along which the head is above the pelvis and the pelvis the ankles.

    Both directions are averaged over the clip. Most BVH files are y up; exports from z-up tools are z up.
    The body must be upright on that axis: its spine within 60 degrees of it and its legs within 75 degrees
    (a seated actor leaning back passes); a four-legged rig with human joint names, or an actor lying down
    all through the clip, is refused: no sensor placement would show it as the Kinect does.
    """
    spine = _mean_dir(head - pelvis)
    legs = _mean_dir(pelvis - ankles)
    v = spine + legs
    a = int(np.argmax(np.abs(v)))
    sign = 1 if v[a] >= 0 else -1
    cos = [sign * float(d[a]) / max(float(np.linalg.norm(d)), 1e-12) for d in (spine, legs)]
    if not (cos[0] >= 0.5 and cos[1] >= math.cos(math.radians(75.0))):
        deg = [math.degrees(math.acos(max(-1.0, min(1.0, c)))) for c in cos]
        axis = ("+" if sign > 0 else "-") + "xyz"[a]
        raise MalformedInputError(
            f"{where}: the body is not upright: on average its spine is {deg[0]:.0f} degrees and its legs "
            f"{deg[1]:.0f} degrees from the up axis ({axis}; at most 60 and 75): "
            "a four-legged rig, or an actor lying down throughout?"
        )
    return _TO_Y_UP[(a, sign)]


def _left_right(
    where: str, body: Humanoid, pos: dict[int, np.ndarray], toe: dict[int, np.ndarray]
) -> tuple[tuple[Limb, Limb], tuple[Limb, Limb]]:
    """(left arm, right arm), (left leg, right leg): by the names, else by the pose (feet point forward)."""
    left_dir: list[np.ndarray] = []

    def leftward() -> np.ndarray:
        if not left_dir:
            up = (pos[body.head] - pos[body.pelvis]).mean(axis=0)
            up /= max(float(np.linalg.norm(up)), 1e-300)
            fwd = sum(toe[leg.lower] - pos[leg.lower] for leg in body.legs).mean(axis=0)
            fwd = fwd - up * (fwd @ up)
            v = np.cross(up, fwd)
            if not np.linalg.norm(v) > 0:
                raise MalformedInputError(
                    f"{where}: cannot tell left from right: the names do not say and the feet point nowhere"
                )
            left_dir.append(v)
        return left_dir[0]

    def order(x: Limb, y: Limb) -> tuple[Limb, Limb]:
        if x.side * y.side == -1:
            return (x, y) if x.side > 0 else (y, x)
        s = float(((pos[x.upper] - pos[y.upper]) @ leftward()).mean())
        if s == 0.0:
            raise MalformedInputError(
                f"{where}: cannot tell left from right: the limbs lie on top of each other"
            )
        return (x, y) if s > 0 else (y, x)

    return order(*body.arms), order(*body.legs)


def _check_sensor(sensor_distance: float, sensor_height: float) -> None:
    """Refuse a virtual sensor placed out of range."""
    if not (math.isfinite(sensor_distance) and 0.5 <= sensor_distance <= 10.0):
        raise PerceptionError(f"sensor_distance must be in [0.5, 10] m, got {sensor_distance!r}")
    if not (math.isfinite(sensor_height) and 0.0 <= sensor_height <= 3.0):
        raise PerceptionError(f"sensor_height must be in [0, 3] m, got {sensor_height!r}")


def _rest_lengths(bvh: BvhSkeleton, body: Humanoid) -> tuple[float, float]:
    """(hips-to-head plus first leg path, mean leg length) of the rest pose, in file units."""
    leg0 = body.legs[0]
    raw_len = _path_length(bvh, _up_chain(bvh, body.head, body.pelvis)) + _path_length(
        bvh, _up_chain(bvh, leg0.lower, leg0.upper)
    )
    raw_leg = 0.5 * sum(_path_length(bvh, _up_chain(bvh, g.lower, g.upper)) for g in body.legs)
    return raw_len, raw_leg


def _used_joints(body: Humanoid) -> list[int]:
    """The file joints that the Kinect skeleton is built from (and nothing else), sorted."""
    want = {body.pelvis, body.neck, body.head, *body.spine}
    for limb in (*body.arms, *body.legs):
        want |= {limb.upper, limb.middle, limb.lower}
        if limb.end is not None:
            want.add(limb.end)
    want |= {j for j in (*body.middle, *body.thumb) if j is not None}
    return sorted(want)


def _toes(
    bvh: BvhSkeleton,
    body: Humanoid,
    pos: dict[int, np.ndarray],
    ankle_rot: dict[int, np.ndarray],
    scale: float,
    body_scale: float,
) -> dict[int, np.ndarray]:
    """Toe position per ankle: the toe joint, else the End Site, else along the ankle's z axis."""
    toe: dict[int, np.ndarray] = {}
    for leg in body.legs:
        if leg.end is not None:
            toe[leg.lower] = pos[leg.end]
        elif leg.lower in bvh.end_sites:
            tip = bvh.end_sites[leg.lower] * scale
            toe[leg.lower] = pos[leg.lower] + np.einsum("fij,j->fi", ankle_rot[leg.lower], tip)
        else:  # the ankle's own z axis, which BVH rigs point forward
            toe[leg.lower] = pos[leg.lower] + 0.12 * body_scale * ankle_rot[leg.lower][:, :, 2]
    return toe


def _spine_mid(spine: np.ndarray) -> np.ndarray:
    """SpineMid: halfway along the spine chain ``(F, S, 3)`` by length, per frame."""
    if spine.shape[1] == 1:
        return spine[:, 0]
    n_f = spine.shape[0]
    seg = np.linalg.norm(np.diff(spine, axis=1), axis=-1)  # (F, S - 1)
    cum = np.concatenate([np.zeros((n_f, 1)), np.cumsum(seg, axis=1)], axis=1)
    half = cum[:, -1:] / 2.0
    s_i = np.clip((cum < half).sum(axis=1) - 1, 0, spine.shape[1] - 2)
    rows = np.arange(n_f)
    lo, hi = spine[rows, s_i], spine[rows, s_i + 1]
    w = ((half[:, 0] - cum[rows, s_i]) / np.maximum(seg[rows, s_i], 1e-12))[:, None]
    return lo + w * (hi - lo)


def _hand_joints(
    out: np.ndarray,
    k: dict[str, int],
    side: str,
    arm: Limb,
    fingers: tuple[int | None, int | None],
    pos: dict[int, np.ndarray],
    body_scale: float,
) -> None:
    """Fill Hand, HandTip and Thumb of one side: from the finger joints, else along the forearm."""
    wrist, elbow = pos[arm.lower], pos[arm.middle]
    fore = wrist - elbow
    fore /= np.maximum(np.linalg.norm(fore, axis=-1, keepdims=True), 1e-12)
    mid_j, thumb_j = fingers
    if mid_j is not None:
        mid = pos[mid_j]
        out[:, k[f"Hand{side}"]] = 0.5 * (wrist + mid)
        out[:, k[f"HandTip{side}"]] = mid + (mid - wrist)
    else:
        out[:, k[f"Hand{side}"]] = wrist + 0.08 * body_scale * fore
        out[:, k[f"HandTip{side}"]] = wrist + 0.16 * body_scale * fore
    if thumb_j is not None:
        out[:, k[f"Thumb{side}"]] = pos[thumb_j]
    else:
        # Off the palm toward the body's front: the hand's own x axis is scheme-dependent, so use the
        # forearm and the world up.
        side_v = np.cross(fore, np.array([0.0, 1.0, 0.0]))
        side_v /= np.maximum(np.linalg.norm(side_v, axis=-1, keepdims=True), 1e-12)
        out[:, k[f"Thumb{side}"]] = out[:, k[f"Hand{side}"]] + 0.05 * body_scale * side_v


def _kinect_joints(
    body: Humanoid,
    pos: dict[int, np.ndarray],
    toe: dict[int, np.ndarray],
    arms: tuple[Limb, Limb],
    legs: tuple[Limb, Limb],
    body_scale: float,
) -> np.ndarray:
    """The 25 Kinect joints (F, 25, 3) in the y-up world: file joints where they match, the rest derived."""
    n_f = pos[body.pelvis].shape[0]
    fingers = {
        id(limb): (mid, th) for limb, mid, th in zip(body.arms, body.middle, body.thumb, strict=True)
    }  # fmt: skip
    k = {n: i for i, n in enumerate(KINECT_JOINTS)}
    out = np.zeros((n_f, len(KINECT_JOINTS), 3))
    sides = (("Left", arms[0], legs[0]), ("Right", arms[1], legs[1]))
    for side, arm, leg in sides:
        out[:, k[f"Shoulder{side}"]] = pos[arm.upper]
        out[:, k[f"Elbow{side}"]] = pos[arm.middle]
        out[:, k[f"Wrist{side}"]] = pos[arm.lower]
        out[:, k[f"Hip{side}"]] = pos[leg.upper]
        out[:, k[f"Knee{side}"]] = pos[leg.middle]
        out[:, k[f"Ankle{side}"]] = pos[leg.lower]
    out[:, k["SpineBase"]] = pos[body.pelvis]
    # SpineMid halfway along the spine chain (by length), SpineShoulder at the neck base.
    out[:, k["SpineMid"]] = _spine_mid(np.stack([pos[j] for j in body.spine], axis=1))
    neck, head = pos[body.neck], pos[body.head]
    out[:, k["SpineShoulder"]] = neck
    out[:, k["Neck"]] = 0.5 * (neck + head)
    up = head - neck
    up /= np.maximum(np.linalg.norm(up, axis=-1, keepdims=True), 1e-12)
    out[:, k["Head"]] = head + 0.09 * body_scale * up
    for side, arm, leg in sides:
        _hand_joints(out, k, side, arm, fingers[id(arm)], pos, body_scale)
        out[:, k[f"Foot{side}"]] = pos[leg.end] if leg.end is not None else toe[leg.lower]
    return out


def _sensor_view(
    where: str,
    out: np.ndarray,
    hips: tuple[np.ndarray, np.ndarray],
    pelvis: np.ndarray,
    sensor_distance: float,
    sensor_height: float,
) -> np.ndarray:
    """The joints ``out`` in the camera frame of a sensor in front of the actor (facing from the hips)."""
    k = {n: i for i, n in enumerate(KINECT_JOINTS)}
    left = hips[0] - hips[1]
    left[:, 1] = 0.0
    world_up = np.array([0.0, 1.0, 0.0])
    fwd = np.cross(left, world_up).mean(axis=0)
    if np.linalg.norm(fwd) < 1e-9:
        raise MalformedInputError(f"{where}: cannot tell which way the actor faces (hips collapsed)")
    fwd /= np.linalg.norm(fwd)
    z_cam = -fwd  # from the sensor toward the actor
    x_cam = np.cross(world_up, z_cam)  # the person's right
    rot = np.stack([x_cam, world_up, z_cam])  # rows: camera axes in the world
    floor = float(min(out[:, k[j], 1].min() for j in ("FootLeft", "FootRight", "AnkleLeft", "AnkleRight")))
    centre = pelvis.mean(axis=0)
    cam = np.array([centre[0], floor + sensor_height, centre[2]]) + fwd * sensor_distance
    return (out - cam) @ rot.T


def read_bvh_arrays(
    path: str | Path,
    *,
    units: str | float = "auto",
    height: float | None = None,
    sensor_distance: float = 2.5,
    sensor_height: float = 0.8,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a BVH file as Kinect joints seen by a virtual sensor in front of the actor.

    Args:
        path: The ``.bvh`` file.
        units: ``"auto"``, ``"m"``, ``"cm"``, ``"mm"``, ``"inch"`` or a factor to metres. ``"auto"`` picks the
            unit in which the body is adult-sized, else scales it to a nominal adult with a
            :class:`BvhUnitsWarning`.
        height: The actor's standing height [m], instead of ``units``: the skeleton is scaled to it.
        sensor_distance: Sensor to the actor's mean position, horizontally [m].
        sensor_height: Sensor above the floor (the lowest foot position) [m].

    Returns:
        ``(t, xyz, tracked)``: frame times (F,) [s], joints (F, 25, 3) [m] in the camera frame, all tracked.

    Raises:
        MalformedInputError: A malformed file (``path:line``, channel), a limit exceeded, not a regular file,
            or a hierarchy with no humanoid structure (what is missing and what the file has).
        PerceptionError: Bad ``units``, ``height`` or sensor placement.
    """
    path = Path(path)
    _check_sensor(sensor_distance, sensor_height)
    found: list[Humanoid] = []
    bvh = read_bvh(path, on_hierarchy=lambda b: found.append(find_humanoid(b, path)))  # before any frame
    body = found[0]
    if bvh.motion.shape[0] == 0:
        raise MalformedInputError(f"{path}:{bvh.motion_line}: no frames")
    # Scale from the rest pose (names decided below do not change these lengths).
    raw_len, raw_leg = _rest_lengths(bvh, body)
    where = f"{path}:{bvh.lines[0]}"  # the ROOT line, for errors about the whole skeleton
    scale = _scale(where, raw_len, raw_leg, units, height)
    # Positions of the joints the Kinect skeleton uses (and nothing else).
    joints = _used_joints(body)
    ankles = [leg.lower for leg in body.legs]
    pos_a, rot_a = joint_positions(bvh, joints, ankles)
    n_f = bvh.motion.shape[0]
    bvh.motion = np.zeros((0, bvh.motion.shape[1]))  # not needed any more: free it before the outputs grow
    pos_a *= scale
    ankle_mid = 0.5 * sum(pos_a[:, joints.index(g.lower)] for g in body.legs)
    up_rot = _up_rotation(
        where, pos_a[:, joints.index(body.head)], pos_a[:, joints.index(body.pelvis)], ankle_mid
    )
    pos_a = pos_a @ up_rot.T
    rot_a = np.einsum("ij,fajk->faik", up_rot, rot_a)
    pos = {j: pos_a[:, i] for i, j in enumerate(joints)}
    ankle_rot = {j: rot_a[:, i] for i, j in enumerate(ankles)}
    body_scale = (raw_leg * scale) / NOMINAL_LEG
    toe = _toes(bvh, body, pos, ankle_rot, scale, body_scale)
    arms, legs = _left_right(where, body, pos, toe)
    out = _kinect_joints(body, pos, toe, arms, legs, body_scale)
    # Virtual sensor in front of the actor.
    hips = (pos[legs[0].upper], pos[legs[1].upper])
    xyz = _sensor_view(where, out, hips, pos[body.pelvis], sensor_distance, sensor_height)
    t = np.arange(n_f) * bvh.frame_time
    return t, xyz, np.ones((n_f, len(KINECT_JOINTS)), dtype=bool)
