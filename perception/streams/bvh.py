"""BVH motion capture mapped onto the 25 Kinect V2 joints, as a virtual Kinect in front of the actor sees it.

:func:`read_bvh_arrays` parses a BVH file (``HIERARCHY`` with ``ROOT`` / ``JOINT`` / ``End Site``,
``OFFSET`` and ``CHANNELS``; ``MOTION`` with ``Frames:``, ``Frame Time:`` and one line of channel values per
frame), runs forward kinematics and returns Kinect joints in a camera frame; :func:`perception.read_skeleton`
calls it for ``.bvh`` files.

Forward kinematics: a joint's transform relative to its parent is a translation (its position channels if it
has them, otherwise its ``OFFSET``) followed by the rotations in the order its ``CHANNELS`` line lists them
(``Zrotation Xrotation Yrotation`` = R_z R_x R_y, intrinsic, degrees). World y is up.

Joint names (case-insensitive; a namespace prefix such as ``mixamorig:`` is dropped) are looked up in
:data:`ALIASES`, which covers the CMU style (``Hips``, ``LowerBack``, ``Spine``, ``Spine1``, ``Neck``,
``Head``, ``LeftShoulder``, ``LeftArm``, ``LeftForeArm``, ``LeftHand``, ``LeftUpLeg``, ``LeftLeg``,
``LeftFoot``, ``LeftToeBase``), the Mixamo style (the same names after ``mixamorig:``) and the Bandai-Namco
style (``Hips``, ``Spine``, ``Chest``, ``Neck``, ``Head``, ``UpperArm_L``, ``LowerArm_L``, ``Hand_L``,
``UpperLeg_L``, ``LowerLeg_L``, ``Foot_L``, ``Toes_L``). Kinect joints without a BVH counterpart are derived:
SpineMid halfway along the spine chain from the hips to the neck base, SpineShoulder at the neck base, Neck
halfway to the head joint, Head 0.09 m (scaled with the skeleton) beyond the head joint along the neck, the
hand (palm centre) 0.08 m and the hand tip 0.16 m beyond the wrist along the forearm unless the file has
finger joints (middle finger; thumb), the thumb 0.05 m off the palm.

Units: ``units="auto"`` measures the leg-and-spine path (up leg, leg, foot, and hips to head; about 1.4 m in an
adult) and picks metres, centimetres, millimetres or inches by its size; or pass ``"m"``, ``"cm"``,
``"mm"``, ``"inch"`` or a scale factor to metres.

Virtual sensor: the actor's mean facing direction (from the hips' left-right axis, over the clip) and mean
position give a Kinect placed ``sensor_distance`` in front of the actor at ``sensor_height`` above the floor
(the lowest foot position of the clip), looking horizontally at the actor. Camera frame as the Kinect's: x to
the sensor's left (the person's right), y up, z away from the sensor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from perception.errors import MalformedInputError, PerceptionError
from perception.thesis import KINECT_JOINTS

__all__ = ["ALIASES", "BvhSkeleton", "forward_kinematics", "parse_bvh", "read_bvh_arrays"]

# Kinect joint (or a helper name) -> BVH names, in order of preference (lower case, namespace dropped).
ALIASES: dict[str, tuple[str, ...]] = {
    "hips": ("hips", "hip", "pelvis", "root"),
    "neck": ("neck", "neck1", "lowerneck"),
    "head": ("head",),
    "ShoulderLeft": ("leftarm", "upperarm_l", "leftupperarm", "l_upperarm", "lshoulder"),
    "ElbowLeft": ("leftforearm", "lowerarm_l", "leftlowerarm", "leftelbow", "l_forearm", "lelbow"),
    "WristLeft": ("lefthand", "hand_l", "leftwrist", "l_hand", "lwrist"),
    "ShoulderRight": ("rightarm", "upperarm_r", "rightupperarm", "r_upperarm", "rshoulder"),
    "ElbowRight": ("rightforearm", "lowerarm_r", "rightlowerarm", "rightelbow", "r_forearm", "relbow"),
    "WristRight": ("righthand", "hand_r", "rightwrist", "r_hand", "rwrist"),
    "HipLeft": ("leftupleg", "upperleg_l", "leftthigh", "lefthip", "l_thigh", "lhip"),
    "KneeLeft": ("leftleg", "lowerleg_l", "leftshin", "leftknee", "l_calf", "lknee"),
    "AnkleLeft": ("leftfoot", "foot_l", "leftankle", "l_foot", "lankle"),
    "FootLeft": ("lefttoebase", "toes_l", "lefttoe", "l_toe", "ltoe"),
    "HipRight": ("rightupleg", "upperleg_r", "rightthigh", "righthip", "r_thigh", "rhip"),
    "KneeRight": ("rightleg", "lowerleg_r", "rightshin", "rightknee", "r_calf", "rknee"),
    "AnkleRight": ("rightfoot", "foot_r", "rightankle", "r_foot", "rankle"),
    "FootRight": ("righttoebase", "toes_r", "righttoe", "r_toe", "rtoe"),
    "MiddleLeft": ("lefthandmiddle1", "leftmiddle1", "middle1_l"),
    "MiddleRight": ("righthandmiddle1", "rightmiddle1", "middle1_r"),
    "ThumbLeft": ("lefthandthumb1", "leftthumb1", "thumb1_l", "lthumb"),
    "ThumbRight": ("righthandthumb1", "rightthumb1", "thumb1_r", "rthumb"),
}
_REQUIRED = (
    "hips", "neck", "head", "ShoulderLeft", "ElbowLeft", "WristLeft", "ShoulderRight", "ElbowRight",
    "WristRight", "HipLeft", "KneeLeft", "AnkleLeft", "HipRight", "KneeRight", "AnkleRight",
)  # fmt: skip
_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254}
# Leg-and-spine path of an adult [m] (auto units): 1.0..2.2 m accepted.
_PATH_RANGE = (1.0, 2.2)
_ROT_AXES = {"xrotation": 0, "yrotation": 1, "zrotation": 2}
_POS_AXES = {"xposition": 0, "yposition": 1, "zposition": 2}


@dataclass
class BvhSkeleton:
    """A parsed BVH file.

    Attributes:
        names: Joint names in file order (End Sites are not joints).
        parents: Parent index per joint (-1 for the root).
        offsets: OFFSET per joint, shape (J, 3), file units.
        channels: Channel names per joint (e.g. ``("Xposition", ..., "Yrotation")``).
        end_sites: End Site offset per joint that has one, file units.
        frame_time: Seconds per frame.
        motion: Channel values, shape (F, C), file units and degrees.
    """

    names: list[str]
    parents: list[int]
    offsets: np.ndarray
    channels: list[tuple[str, ...]]
    end_sites: dict[int, np.ndarray] = field(default_factory=dict)
    frame_time: float = 1.0 / 30.0
    motion: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))


def parse_bvh(path: str | Path) -> BvhSkeleton:
    """Parse a BVH file.

    Raises:
        MalformedInputError: Any syntax or count error, naming ``path:line`` (and the channel for bad values).
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8", errors="strict").splitlines()
    except UnicodeDecodeError as e:
        raise MalformedInputError(f"{path}: not a text file ({e.reason} at byte {e.start})") from None
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[tuple[str, ...]] = []
    end_sites: dict[int, np.ndarray] = {}
    stack: list[int | None] = []  # joint index per open brace (None = End Site)
    pending: tuple[str, int | None] | None = None  # ("joint", idx) or ("end", parent) awaiting "{"
    end_owner = -1  # joint whose End Site block is open
    i = 0

    def err(lineno: int, msg: str) -> MalformedInputError:
        return MalformedInputError(f"{path}:{lineno}: {msg}")

    def floats(toks: list[str], lineno: int, what: str) -> list[float]:
        out = []
        for k, tok in enumerate(toks):
            try:
                v = float(tok)
            except ValueError:
                raise err(lineno, f"{what} value {k + 1}: not a number: {tok!r}") from None
            if not math.isfinite(v):
                raise err(lineno, f"{what} value {k + 1}: not finite: {tok!r}")
            out.append(v)
        return out

    # Skip blank lines before HIERARCHY.
    while i < len(lines) and not lines[i].strip():
        i += 1
    if i >= len(lines) or lines[i].strip().upper() != "HIERARCHY":
        raise err(i + 1, "expected 'HIERARCHY' (not a BVH file?)")
    i += 1
    seen_root = False
    while i < len(lines):
        lineno = i + 1
        toks = lines[i].split()
        i += 1
        if not toks:
            continue
        key = toks[0].upper()
        if key in ("ROOT", "JOINT"):
            if key == "ROOT" and (seen_root or stack):
                raise err(lineno, "a second ROOT (only one skeleton per file is supported)")
            if key == "JOINT" and not stack:
                raise err(lineno, "JOINT outside the ROOT's braces")
            if len(toks) < 2:
                raise err(lineno, f"{key} without a name")
            if key == "JOINT" and stack[-1] is None:
                raise err(lineno, "JOINT inside an End Site")
            seen_root = True
            parent = -1 if key == "ROOT" else stack[-1]
            names.append(" ".join(toks[1:]))
            parents.append(parent)  # type: ignore[arg-type]
            offsets.append([np.nan] * 3)
            channels.append(())
            pending = ("joint", len(names) - 1)
        elif key == "END":
            if not stack or stack[-1] is None:
                raise err(lineno, "End Site outside a joint")
            pending = ("end", stack[-1])
        elif key == "{":
            if pending is None:
                raise err(lineno, "'{' without a ROOT, JOINT or End Site before it")
            stack.append(pending[1] if pending[0] == "joint" else None)
            if pending[0] == "end":
                end_sites[pending[1]] = np.full(3, np.nan)  # type: ignore[index]
                stack[-1] = None
                end_owner = pending[1]
            pending = None
        elif key == "}":
            if not stack:
                raise err(lineno, "'}' without an open '{'")
            top = stack.pop()
            if top is not None and not np.isfinite(offsets[top]).all():
                raise err(lineno, f"joint {names[top]!r} has no OFFSET")
            if not stack:
                break  # the root's block is closed
        elif key == "OFFSET":
            if not stack:
                raise err(lineno, "OFFSET outside a joint")
            if len(toks) != 4:
                raise err(lineno, f"OFFSET: expected 3 values, got {len(toks) - 1}")
            vals = floats(toks[1:], lineno, "OFFSET")
            if stack[-1] is None:
                end_sites[end_owner] = np.array(vals)
            else:
                offsets[stack[-1]] = vals
        elif key == "CHANNELS":
            if not stack or stack[-1] is None:
                raise err(lineno, "CHANNELS outside a joint")
            try:
                n = int(toks[1])
            except (IndexError, ValueError):
                raise err(lineno, "CHANNELS: expected a channel count") from None
            ch = tuple(toks[2:])
            if len(ch) != n:
                raise err(lineno, f"CHANNELS: count says {n}, {len(ch)} names follow")
            for c in ch:
                if c.lower() not in _ROT_AXES and c.lower() not in _POS_AXES:
                    raise err(lineno, f"CHANNELS: unknown channel {c!r} (expected X/Y/Z position/rotation)")
            channels[stack[-1]] = ch
        else:
            raise err(lineno, f"unexpected {toks[0]!r} in the hierarchy")
    if stack or not names:
        raise err(len(lines), "hierarchy ends before its braces close" if stack else "no ROOT joint")
    # MOTION section.
    while i < len(lines) and not lines[i].strip():
        i += 1
    if i >= len(lines) or lines[i].strip().upper() != "MOTION":
        raise err(i + 1, "expected 'MOTION' after the hierarchy")
    i += 1

    def header(label: str) -> tuple[str, int]:
        nonlocal i
        while i < len(lines) and not lines[i].strip():
            i += 1
        if i >= len(lines):
            raise err(i, f"missing '{label}'")
        line = lines[i]
        i += 1
        if not line.strip().lower().startswith(label.lower()):
            raise err(i, f"expected '{label}', got {line.strip()[:40]!r}")
        return line.strip()[len(label) :].strip(), i

    val, ln = header("Frames:")
    try:
        n_frames = int(val)
    except ValueError:
        raise err(ln, f"Frames: not an integer: {val!r}") from None
    if n_frames < 0:
        raise err(ln, f"Frames: negative count {n_frames}")
    val, ln = header("Frame Time:")
    try:
        frame_time = float(val)
    except ValueError:
        raise err(ln, f"Frame Time: not a number: {val!r}") from None
    if not (math.isfinite(frame_time) and frame_time > 0):
        raise err(ln, f"Frame Time: must be positive, got {val!r}")
    labels = [f"{names[j]} {c}" for j in range(len(names)) for c in channels[j]]
    n_ch = len(labels)
    motion = np.empty((n_frames, n_ch))
    f = 0
    while f < n_frames:
        if i >= len(lines):
            raise err(len(lines), f"file ends after {f} of {n_frames} frames (truncated?)")
        toks = lines[i].split()
        i += 1
        if not toks:
            continue
        if len(toks) != n_ch:
            if len(toks) < n_ch:
                detail = f"; first missing: channel {len(toks) + 1} ({labels[len(toks)]})"
            else:
                detail = f"; {len(toks) - n_ch} values more than the hierarchy's channels"
            raise err(i, f"frame {f}: expected {n_ch} channel values, got {len(toks)}{detail}")
        for k, tok in enumerate(toks):
            try:
                v = float(tok)
            except ValueError:
                raise err(i, f"frame {f}, channel {k + 1} ({labels[k]}): not a number: {tok!r}") from None
            if not math.isfinite(v):
                raise err(i, f"frame {f}, channel {k + 1} ({labels[k]}): not finite: {tok!r}")
            motion[f, k] = v
        f += 1
    for k in range(i, len(lines)):
        if lines[k].strip():
            raise err(k + 1, f"trailing data after the last of {n_frames} frames (wrong frame count?)")
    return BvhSkeleton(names, parents, np.asarray(offsets, dtype=np.float64), channels, end_sites, frame_time, motion)


def _rot(axis: int, deg: np.ndarray) -> np.ndarray:
    """Rotation matrices about a coordinate axis, shape (F, 3, 3)."""
    a = np.deg2rad(deg)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    if axis == 0:
        m = [[o, z, z], [z, c, -s], [z, s, c]]
    elif axis == 1:
        m = [[c, z, s], [z, o, z], [-s, z, c]]
    else:
        m = [[c, -s, z], [s, c, z], [z, z, o]]
    return np.moveaxis(np.array(m), (0, 1), (-2, -1))


def forward_kinematics(bvh: BvhSkeleton) -> tuple[np.ndarray, np.ndarray]:
    """World positions and rotations of every joint in every frame (file units).

    Returns:
        ``(pos, rot)``: shapes (F, J, 3) and (F, J, 3, 3).
    """
    n_f = bvh.motion.shape[0]
    n_j = len(bvh.names)
    pos = np.zeros((n_f, n_j, 3))
    rot = np.zeros((n_f, n_j, 3, 3))
    col = 0
    for j in range(n_j):
        t = np.broadcast_to(bvh.offsets[j], (n_f, 3)).copy()
        r = np.broadcast_to(np.eye(3), (n_f, 3, 3)).copy()
        chans = bvh.channels[j]
        if any(c.lower() in _POS_AXES for c in chans):
            t = np.zeros((n_f, 3))
        for c in chans:
            v = bvh.motion[:, col]
            col += 1
            lc = c.lower()
            if lc in _POS_AXES:
                t[:, _POS_AXES[lc]] = v
            else:
                r = r @ _rot(_ROT_AXES[lc], v)
        p = bvh.parents[j]
        if p < 0:
            pos[:, j], rot[:, j] = t, r
        else:
            pos[:, j] = pos[:, p] + np.einsum("fij,fj->fi", rot[:, p], t)
            rot[:, j] = rot[:, p] @ r
    return pos, rot


def _canonical(name: str) -> str:
    return name.split(":")[-1].split("|")[-1].replace(" ", "").lower()


def read_bvh_arrays(
    path: str | Path,
    *,
    units: str | float = "auto",
    sensor_distance: float = 2.5,
    sensor_height: float = 0.8,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a BVH file as Kinect joints seen by a virtual sensor in front of the actor.

    Args:
        path: The ``.bvh`` file.
        units: ``"auto"``, ``"m"``, ``"cm"``, ``"mm"``, ``"inch"`` or a factor to metres.
        sensor_distance: Sensor to the actor's mean position, horizontally [m].
        sensor_height: Sensor above the floor (the lowest foot position) [m].

    Returns:
        ``(t, xyz, tracked)``: frame times (F,) [s], joints (F, 25, 3) [m] in the camera frame, all tracked.

    Raises:
        MalformedInputError: A malformed file (``path:line``, channel), a hierarchy that cannot be mapped (names
            the Kinect joints without a BVH joint and lists the file's joints), or units that cannot be detected.
        PerceptionError: Bad ``units`` or sensor placement.
    """
    path = Path(path)
    if not (math.isfinite(sensor_distance) and 0.5 <= sensor_distance <= 10.0):
        raise PerceptionError(f"sensor_distance must be in [0.5, 10] m, got {sensor_distance!r}")
    if not (math.isfinite(sensor_height) and 0.0 <= sensor_height <= 3.0):
        raise PerceptionError(f"sensor_height must be in [0, 3] m, got {sensor_height!r}")
    bvh = parse_bvh(path)
    by_name: dict[str, int] = {}
    for j, n in enumerate(bvh.names):
        by_name.setdefault(_canonical(n), j)
    idx: dict[str, int] = {}
    for key, aliases in ALIASES.items():
        for a in aliases:
            if a in by_name:
                idx[key] = by_name[a]
                break
    missing = [k for k in _REQUIRED if k not in idx]
    if missing:
        wanted = "; ".join(f"{k} (looked for {', '.join(ALIASES[k])})" for k in missing)
        raise MalformedInputError(
            f"{path}: cannot map the hierarchy onto the Kinect skeleton: no joint for {wanted}. "
            f"Joints in the file: {', '.join(bvh.names)}"
        )
    if bvh.motion.shape[0] == 0:
        raise MalformedInputError(f"{path}: no frames")
    pos, rot = forward_kinematics(bvh)

    def chain(child: int, ancestor: int) -> list[int]:
        out = [child]
        while out[-1] != ancestor:
            p = bvh.parents[out[-1]]
            if p < 0:
                raise MalformedInputError(
                    f"{path}: joint {bvh.names[child]!r} is not below {bvh.names[ancestor]!r} in the hierarchy"
                )
            out.append(p)
        return out[::-1]

    spine = chain(idx["neck"], idx["hips"])
    head_path = chain(idx["head"], idx["hips"])
    leg = chain(idx["AnkleLeft"], idx["HipLeft"])

    def path_length(joints: list[int]) -> float:
        return float(sum(np.linalg.norm(bvh.offsets[b]) for b in joints[1:]))

    raw_len = path_length(head_path) + path_length(leg)
    if isinstance(units, str):
        if units == "auto":
            scale = None
            for u, s in _UNITS.items():
                if _PATH_RANGE[0] <= raw_len * s <= _PATH_RANGE[1]:
                    scale = s
                    break
            if scale is None:
                raise MalformedInputError(
                    f"{path}: cannot detect the units: hips-to-head plus leg path is {raw_len:.4g} file units, "
                    f"which is no adult in m, cm, mm or inches; pass units="
                )
        elif units in _UNITS:
            scale = _UNITS[units]
        else:
            raise PerceptionError(f"units must be 'auto', one of {', '.join(_UNITS)} or a factor, got {units!r}")
    else:
        scale = float(units)
        if not (math.isfinite(scale) and scale > 0):
            raise PerceptionError(f"units factor must be positive, got {units!r}")
    pos = pos * scale
    n_f = pos.shape[0]
    P = lambda key: pos[:, idx[key]]  # noqa: E731
    k = {n: i for i, n in enumerate(KINECT_JOINTS)}
    out = np.zeros((n_f, len(KINECT_JOINTS), 3))
    for key in (
        "ShoulderLeft", "ElbowLeft", "WristLeft", "ShoulderRight", "ElbowRight", "WristRight",
        "HipLeft", "KneeLeft", "AnkleLeft", "HipRight", "KneeRight", "AnkleRight",
    ):  # fmt: skip
        out[:, k[key]] = P(key)
    out[:, k["SpineBase"]] = P("hips")
    # SpineMid halfway along the spine chain (by length), SpineShoulder at the neck base.
    seg = np.linalg.norm(np.diff(pos[:, spine], axis=1), axis=-1)  # (F, S)
    cum = np.concatenate([np.zeros((n_f, 1)), np.cumsum(seg, axis=1)], axis=1)
    half = cum[:, -1:] / 2.0
    s_i = np.clip((cum < half).sum(axis=1) - 1, 0, len(spine) - 2)
    rows = np.arange(n_f)
    a, b = pos[:, spine][rows, s_i], pos[:, spine][rows, s_i + 1]
    w = ((half[:, 0] - cum[rows, s_i]) / np.maximum(seg[rows, s_i], 1e-12))[:, None]
    out[:, k["SpineMid"]] = a + w * (b - a)
    neck, head = P("neck"), P("head")
    out[:, k["SpineShoulder"]] = neck
    out[:, k["Neck"]] = 0.5 * (neck + head)
    up = head - neck
    up /= np.maximum(np.linalg.norm(up, axis=-1, keepdims=True), 1e-12)
    body_scale = (raw_len * scale) / 1.45
    out[:, k["Head"]] = head + 0.09 * body_scale * up
    for side in ("Left", "Right"):
        wrist, elbow = P(f"Wrist{side}"), P(f"Elbow{side}")
        fore = wrist - elbow
        fore /= np.maximum(np.linalg.norm(fore, axis=-1, keepdims=True), 1e-12)
        if f"Middle{side}" in idx:
            mid = P(f"Middle{side}")
            out[:, k[f"Hand{side}"]] = 0.5 * (wrist + mid)
            out[:, k[f"HandTip{side}"]] = mid + (mid - wrist)
        else:
            out[:, k[f"Hand{side}"]] = wrist + 0.08 * body_scale * fore
            out[:, k[f"HandTip{side}"]] = wrist + 0.16 * body_scale * fore
        if f"Thumb{side}" in idx:
            out[:, k[f"Thumb{side}"]] = P(f"Thumb{side}")
        else:
            # Off the palm toward the body's front: the hand's own x axis is scheme-dependent, so use the
            # forearm and the world up.
            side_v = np.cross(fore, np.array([0.0, 1.0, 0.0]))
            side_v /= np.maximum(np.linalg.norm(side_v, axis=-1, keepdims=True), 1e-12)
            out[:, k[f"Thumb{side}"]] = out[:, k[f"Hand{side}"]] + 0.05 * body_scale * side_v
        ankle = P(f"Ankle{side}")
        if f"Foot{side}" in idx:
            out[:, k[f"Foot{side}"]] = P(f"Foot{side}")
        else:
            fwd = np.einsum("fij,j->fi", rot[:, idx[f"Ankle{side}"]], np.array([0.0, 0.0, 1.0]))
            out[:, k[f"Foot{side}"]] = ankle + 0.12 * body_scale * fwd
    # Virtual sensor in front of the actor.
    left = P("HipLeft") - P("HipRight")
    left[:, 1] = 0.0
    world_up = np.array([0.0, 1.0, 0.0])
    fwd = np.cross(left, world_up).mean(axis=0)
    if np.linalg.norm(fwd) < 1e-9:
        raise MalformedInputError(f"{path}: cannot tell which way the actor faces (hips collapsed)")
    fwd /= np.linalg.norm(fwd)
    z_cam = -fwd  # from the sensor toward the actor
    x_cam = np.cross(world_up, z_cam)  # the person's right
    R = np.stack([x_cam, world_up, z_cam])  # rows: camera axes in the world
    floor = float(min(out[:, k[j], 1].min() for j in ("FootLeft", "FootRight", "AnkleLeft", "AnkleRight")))
    centre = P("hips").mean(axis=0)
    cam = np.array([centre[0], floor + sensor_height, centre[2]]) + fwd * sensor_distance
    xyz = (out - cam) @ R.T
    t = np.arange(n_f) * bvh.frame_time
    return t, xyz, np.ones((n_f, len(KINECT_JOINTS)), dtype=bool)
