"""Azure Kinect / Orbbec Femto body tracking (k4abt) JSON, as the SDK's offline processor writes it.

Layout (Azure-Kinect-Samples ``body-tracking-samples/offline_processor``; Orbbec's k4abt-compatible SDK
writes the same)::

    {"bone_list": [...], "joint_names": ["PELVIS", ..., "EAR_RIGHT"], "k4abt_sdk_version": "1.1.2",
     "source_file": "...", "frames": [
        {"timestamp_usec": 0, "frame_id": 0, "num_bodies": 1, "bodies": [
            {"body_id": 1, "joint_positions": [[x, y, z] * 32], "joint_orientations": [[w, x, y, z] * 32],
             "confidence_levels": [c * 32]}]}, ...]}

Positions are in millimetres in the depth camera frame (x right, y down, z forward). They become Kinect V2
camera coordinates in metres as ``(-x, -y, z) / 1000`` (a half turn about z, so the frame stays
right-handed); the depth camera's tilt is not undone, as for Kinect V2 data. Frame times are
``(timestamp_usec - first) / 1e6`` s; frames without the chosen body are dropped frames.

``confidence_levels`` (optional; recorders built on the SDK's ``k4abt_joint_t.confidence_level`` add it)
are the SDK's NONE 0, LOW 1, MEDIUM 2, HIGH 3, mapped to Kinect V2 tracking states 0 / 1 (inferred) / 2 / 2;
without them every joint of a body counts as tracked (2). The 32 joints map onto the 25 Kinect V2 joints by
:data:`K4ABT_TO_KINECT`; clavicles, nose, eyes and ears are not used. Other keys (orientations, bone list,
frame_id) are ignored. The document is read item by item (:mod:`perception.streams.json_stream`), so memory
follows the frames kept, not the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from perception.errors import MalformedInputError, PerceptionError
from perception.streams.json_stream import JsonStream
from perception.streams.source_file import MAX_DURATION_S, open_regular_file
from perception.thesis import KINECT_JOINTS

__all__ = [
    "K4ABT_JOINTS",
    "K4ABT_TO_KINECT",
    "MAX_BODIES",
    "K4abtRecording",
    "is_k4abt_json",
    "read_k4abt_arrays",
]

# The SDK's k4abt_joint_id_t order (K4ABT_JOINT_COUNT = 32).
K4ABT_JOINTS: tuple[str, ...] = (
    "PELVIS",
    "SPINE_NAVEL",
    "SPINE_CHEST",
    "NECK",
    "CLAVICLE_LEFT",
    "SHOULDER_LEFT",
    "ELBOW_LEFT",
    "WRIST_LEFT",
    "HAND_LEFT",
    "HANDTIP_LEFT",
    "THUMB_LEFT",
    "CLAVICLE_RIGHT",
    "SHOULDER_RIGHT",
    "ELBOW_RIGHT",
    "WRIST_RIGHT",
    "HAND_RIGHT",
    "HANDTIP_RIGHT",
    "THUMB_RIGHT",
    "HIP_LEFT",
    "KNEE_LEFT",
    "ANKLE_LEFT",
    "FOOT_LEFT",
    "HIP_RIGHT",
    "KNEE_RIGHT",
    "ANKLE_RIGHT",
    "FOOT_RIGHT",
    "HEAD",
    "NOSE",
    "EYE_LEFT",
    "EAR_LEFT",
    "EYE_RIGHT",
    "EAR_RIGHT",
)

# Kinect V2 joint <- k4abt joint. The trees match joint for joint: the arms and the neck branch from
# SPINE_CHEST as they branch from SpineShoulder, and SPINE_NAVEL is the one joint between it and the pelvis.
K4ABT_TO_KINECT: dict[str, str] = {
    "SpineBase": "PELVIS",
    "SpineMid": "SPINE_NAVEL",
    "Neck": "NECK",
    "Head": "HEAD",
    "ShoulderLeft": "SHOULDER_LEFT",
    "ElbowLeft": "ELBOW_LEFT",
    "WristLeft": "WRIST_LEFT",
    "HandLeft": "HAND_LEFT",
    "ShoulderRight": "SHOULDER_RIGHT",
    "ElbowRight": "ELBOW_RIGHT",
    "WristRight": "WRIST_RIGHT",
    "HandRight": "HAND_RIGHT",
    "HipLeft": "HIP_LEFT",
    "KneeLeft": "KNEE_LEFT",
    "AnkleLeft": "ANKLE_LEFT",
    "FootLeft": "FOOT_LEFT",
    "HipRight": "HIP_RIGHT",
    "KneeRight": "KNEE_RIGHT",
    "AnkleRight": "ANKLE_RIGHT",
    "FootRight": "FOOT_RIGHT",
    "SpineShoulder": "SPINE_CHEST",
    "HandTipLeft": "HANDTIP_LEFT",
    "ThumbLeft": "THUMB_LEFT",
    "HandTipRight": "HANDTIP_RIGHT",
    "ThumbRight": "THUMB_RIGHT",
}

MAX_BODIES = 64  # per frame; the SDK tracks a handful
_N = len(K4ABT_JOINTS)
_SOURCE = np.array([K4ABT_JOINTS.index(K4ABT_TO_KINECT[name]) for name in KINECT_JOINTS])
_STATE_OF_CONFIDENCE = np.array([0, 1, 2, 2], dtype=np.int8)  # NONE, LOW, MEDIUM, HIGH -> Kinect V2 state
# Depth camera (x right, y down, z forward, mm) -> Kinect V2 camera space (x to the sensor's left, y up, m).
_AXES = np.array([-1.0, -1.0, 1.0]) / 1000.0
_MAX_USEC = (1 << 63) - 1
_SPELLINGS = {"SPINE_NAVAL": "SPINE_NAVEL"}  # the SDK's 1.0 headers spelled it so
_SNIFF_KEYS = (b'"joint_positions"', b'"k4abt_sdk_version"', b'"bone_list"', b'"timestamp_usec"')


class K4abtRecording(NamedTuple):
    """One body of a k4abt JSON file, on the 25 Kinect V2 joints.

    Attributes:
        t: Frame times, shape (T,), [s] from the file's first frame; strictly increasing.
        xyz: Joint positions, shape (T, 25, 3), [m], Kinect V2 camera space; NaN where the state is 0.
        state: Kinect V2 tracking states, shape (T, 25), int8 (0 not tracked, 1 inferred, 2 tracked).
        body_id: The body kept.
        timestamps_usec: Device timestamps of the frames kept, shape (T,), int64, [us].
    """

    t: np.ndarray
    xyz: np.ndarray
    state: np.ndarray
    body_id: int
    timestamps_usec: np.ndarray

    def tracked(self, min_tracking_state: int = 1) -> np.ndarray:
        """Per-joint tracked flags, shape (T, 25): state >= ``min_tracking_state`` (1 or 2)."""
        if min_tracking_state not in (1, 2):
            raise PerceptionError(f"min_tracking_state must be 1 or 2, got {min_tracking_state!r}")
        return self.state >= min_tracking_state


def is_k4abt_json(head: bytes) -> bool:
    """Whether the first bytes of a JSON file look like k4abt output (one of its distinctive keys)."""
    return head.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"{") and any(k in head for k in _SNIFF_KEYS)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


class _Body:
    __slots__ = ("frames", "order", "pos", "state")

    def __init__(self, order: int) -> None:
        self.order = order
        self.frames: list[int] = []
        self.pos: list[np.ndarray] = []
        self.state: list[np.ndarray] = []


def read_k4abt_arrays(
    path: str | Path, *, body: int | None = None, min_tracking_state: int = 1
) -> K4abtRecording:
    """Read a k4abt (Azure Kinect / Orbbec body tracking) JSON file: one body on the 25 Kinect V2 joints.

    Args:
        path: The JSON file (a regular file).
        body: ``body_id`` to keep; ``None`` keeps the body with the most joint-frames of state
            ``>= min_tracking_state`` (ties: the first seen).
        min_tracking_state: Used only to choose the body (1 or 2).

    Returns:
        The chosen body's frames.

    Raises:
        MalformedInputError: Invalid JSON, a missing or wrong field (timestamps, bodies, 32 joints of 3 finite
            numbers, confidence levels 0..3, joint names other than the SDK's), more than :data:`MAX_BODIES`
            bodies in a frame, a body twice in a frame, timestamps not increasing or spanning over a day, no
            frames, or ``body`` not in the file; the message names the file, line and field.
        OSError: The file cannot be opened.
    """
    path = Path(path)
    if min_tracking_state not in (1, 2):
        raise PerceptionError(f"min_tracking_state must be 1 or 2, got {min_tracking_state!r}")
    bodies: dict[int, _Body] = {}
    stamps: list[int] = []
    with open_regular_file(path) as fh:
        js = JsonStream(fh, path)
        if js.peek() != "{":
            raise MalformedInputError(
                f"{path}:{js.lineno}: expected a JSON object with 'frames' (k4abt output)"
            )
        seen_frames = False
        for key in js.object_keys():
            if key == "frames":
                seen_frames = True
                for f, line in enumerate(js.array_items()):
                    _frame(js.value(), f, line, path, bodies, stamps)
            elif key == "joint_names":
                line = js.lineno
                names = js.value()
                if isinstance(names, list) and all(isinstance(n, str) for n in names):
                    names = [_SPELLINGS.get(n, n) for n in names]
                if names != list(K4ABT_JOINTS):
                    raise MalformedInputError(
                        f"{path}:{line}: joint_names: expected the 32 k4abt joints in SDK order "
                        f"(PELVIS, SPINE_NAVEL, ..., EAR_RIGHT), got {str(names)[:120]}"
                    )
            else:
                js.value()  # bone_list, k4abt_sdk_version, source_file, camera_calibration, ...
        js.end()
    if not seen_frames:
        raise MalformedInputError(f"{path}: key 'frames' missing (k4abt output has a list of frames)")
    if not stamps:
        raise MalformedInputError(f"{path}: frames: no frames")
    if body is not None:
        if body not in bodies:
            raise MalformedInputError(f"{path}: body_id {body} not in the file; bodies: {sorted(bodies)}")
        chosen = body
    elif not bodies:
        chosen = -1
    else:
        chosen = max(
            bodies,
            key=lambda b: (
                sum(int((s >= min_tracking_state).sum()) for s in bodies[b].state),
                -bodies[b].order,
            ),
        )
    rec = bodies.get(chosen, _Body(0))
    usec = np.asarray(stamps, dtype=np.int64)[np.asarray(rec.frames, dtype=np.int64)]
    n = len(rec.frames)
    raw = np.asarray(rec.pos, dtype=np.float64).reshape(n, _N, 3)
    conf = np.asarray(rec.state, dtype=np.int8).reshape(n, _N)
    xyz = raw[:, _SOURCE] * _AXES
    state = _STATE_OF_CONFIDENCE[conf[:, _SOURCE]]
    xyz[state == 0] = np.nan
    t = (usec - stamps[0]).astype(np.float64) / 1e6
    return K4abtRecording(t=t, xyz=xyz, state=state, body_id=int(chosen), timestamps_usec=usec)


def _frame(frame: Any, f: int, line: int, path: Path, bodies: dict[int, _Body], stamps: list[int]) -> None:
    where = f"{path}:{line}: frames[{f}]"
    if not isinstance(frame, dict):
        raise MalformedInputError(f"{where}: expected an object, got {type(frame).__name__}")
    ts = frame.get("timestamp_usec")
    if not _is_int(ts):
        raise MalformedInputError(f"{where}.timestamp_usec: expected an integer [us], got {ts!r}")
    if not 0 <= ts <= _MAX_USEC:
        raise MalformedInputError(f"{where}.timestamp_usec: {ts} outside 0..{_MAX_USEC}")
    if stamps and ts <= stamps[-1]:
        raise MalformedInputError(f"{where}.timestamp_usec: {ts} not after the previous frame's {stamps[-1]}")
    if stamps and ts - stamps[0] > MAX_DURATION_S * 1_000_000:
        raise MalformedInputError(
            f"{where}.timestamp_usec: {ts} is {(ts - stamps[0]) / 1e6:.6g} s after the first frame; "
            f"recordings longer than {MAX_DURATION_S} s are refused"
        )
    items = frame.get("bodies")
    if not isinstance(items, list):
        raise MalformedInputError(f"{where}.bodies: expected a list, got {type(items).__name__}")
    if len(items) > MAX_BODIES:
        raise MalformedInputError(f"{where}.bodies: {len(items)} bodies, more than {MAX_BODIES}")
    n_bodies = frame.get("num_bodies", len(items))
    if n_bodies != len(items):
        raise MalformedInputError(
            f"{where}.num_bodies: {n_bodies!r}, but the frame lists {len(items)} bodies"
        )
    frame_no = len(stamps)
    stamps.append(ts)
    seen: set[int] = set()
    for b, item in enumerate(items):
        bw = f"{where}.bodies[{b}]"
        if not isinstance(item, dict):
            raise MalformedInputError(f"{bw}: expected an object, got {type(item).__name__}")
        body_id = item.get("body_id")
        if not _is_int(body_id):
            raise MalformedInputError(f"{bw}.body_id: expected an integer, got {body_id!r}")
        if body_id in seen:
            raise MalformedInputError(f"{bw}.body_id: {body_id} appears twice in the frame")
        seen.add(body_id)
        pos = _positions(item.get("joint_positions"), f"{bw}.joint_positions")
        levels = item.get("confidence_levels")
        if levels is None:
            conf = np.full(_N, 3, dtype=np.int8)  # no levels written: every joint of the body counts
        else:
            if (
                not isinstance(levels, list)
                or len(levels) != _N
                or not all(_is_int(c) and 0 <= c <= 3 for c in levels)
            ):
                raise MalformedInputError(
                    f"{bw}.confidence_levels: expected {_N} integers 0..3 (NONE, LOW, MEDIUM, HIGH), "
                    f"got {str(levels)[:80]}"
                )
            conf = np.array(levels, dtype=np.int8)
        rec = bodies.get(body_id)
        if rec is None:
            rec = bodies[body_id] = _Body(len(bodies))
        rec.frames.append(frame_no)
        rec.pos.append(pos)
        rec.state.append(conf)


def _positions(value: Any, where: str) -> np.ndarray:
    if not isinstance(value, list) or len(value) != _N:
        got = f"{len(value)} entries" if isinstance(value, list) else type(value).__name__
        raise MalformedInputError(f"{where}: expected {_N} joints of [x, y, z] in mm, got {got}")
    for j, p in enumerate(value):
        if (
            not isinstance(p, list)
            or len(p) != 3
            or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in p)
        ):
            raise MalformedInputError(
                f"{where}[{j}] ({K4ABT_JOINTS[j]}): expected [x, y, z] numbers, got {p!r}"
            )
    try:
        arr = np.array(value, dtype=np.float64)
    except OverflowError:  # an integer beyond float range
        raise MalformedInputError(f"{where}: a coordinate beyond the float range") from None
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise MalformedInputError(f"{where}[{j}] ({K4ABT_JOINTS[j]}): not finite: {value[j]!r}")
    return arr
