"""MediaPipe Pose world landmarks (33 points, metres, hip-centred) as JSON or CSV, on the 25 Kinect V2 joints.

MediaPipe's world landmarks have their origin between the hips, x to the image's right, y down and z away from
the camera, in metres. They become Kinect V2 camera coordinates as ``(-x, -y, z + HIP_DISTANCE_M)``: the
same half turn about z as for k4abt data, with the hips placed :data:`HIP_DISTANCE_M` in front of the sensor
(LMA features use differences only, so the placement does not change them). Left and right are the person's,
as MediaPipe labels them on an unmirrored image. The Kinect joints are weighted sums of landmarks, one table
(:data:`MEDIAPIPE_TO_KINECT`), and a joint's score is the lowest ``visibility`` (and ``presence``, where
given) of the landmarks it uses: tracked (2) from :data:`VISIBILITY_TRACKED` up, inferred (1) below it,
not tracked (0) where a landmark is missing. Without visibility columns every landmark counts as visible.

Layouts (examples in ``docs/body_sources_trackers.md``): JSON, a list of frames or an object whose ``frames``
is that list, a frame being 33 landmarks (``{"x", "y", "z", "visibility"?, "presence"?}`` or ``[x, y, z,
...]``), a list of poses (the first is used) or an object with ``pose_world_landmarks`` / ``world_landmarks``
/ ``landmarks`` / ``landmark`` and an optional ``timestamp_ms`` [ms] or ``t`` [s]; CSV with a header, wide
(one row per frame: ``x_0``, ``x0``, 1-based ``x1``, ``0_x`` or ``left_shoulder_x`` style columns for x, y,
z, visibility / v and presence) or long (one row per landmark: a ``landmark`` / ``lm_id`` / ``id`` column and
``x, y, z`` or ``world_x, ...`` / ``wx_m, ...``), times from ``timestamp_ms`` / ``t_ms`` / ``timestamp`` [ms]
or ``t`` / ``time`` [s] columns, else ``frame`` / ``frame_id`` over ``fps``, else the row order over ``fps``.
Frames without a pose (``[]``, ``null``, all landmark cells empty or ``nan``) are dropped frames; one landmark
empty, ``nan`` or ``null`` is missing (its joints untracked). Memory follows the frames
read (JSON item by item, CSV row by row).
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from perception.errors import MalformedInputError, PerceptionError
from perception.io import parse_ascii_float
from perception.streams.json_stream import JsonStream
from perception.streams.source_file import MAX_DURATION_S, open_regular_file
from perception.thesis import KINECT_JOINTS

__all__ = [
    "HIP_DISTANCE_M",
    "MEDIAPIPE_LANDMARKS",
    "MEDIAPIPE_TO_KINECT",
    "NECK_FRACTION",
    "SPINE_MID_FRACTION",
    "VISIBILITY_TRACKED",
    "MediaPipeRecording",
    "is_mediapipe_csv",
    "is_mediapipe_json",
    "read_mediapipe_arrays",
    "to_kinect",
]

# MediaPipe's PoseLandmark order, lower case.
MEDIAPIPE_LANDMARKS: tuple[str, ...] = (
    "nose",
    "left_eye_inner",
    "left_eye",
    "left_eye_outer",
    "right_eye_inner",
    "right_eye",
    "right_eye_outer",
    "left_ear",
    "right_ear",
    "mouth_left",
    "mouth_right",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_pinky",
    "right_pinky",
    "left_index",
    "right_index",
    "left_thumb",
    "right_thumb",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
    "left_heel",
    "right_heel",
    "left_foot_index",
    "right_foot_index",
)

# Where Kinect V2 puts SpineMid and Neck, measured on a real Kinect V2 capture (the KinectReader sample of
# microsoft/LabanotationSuite, 154 frames): SpineMid's projection on SpineBase -> SpineShoulder lies at 0.576
# of the way (median), Neck's on SpineShoulder -> Head at 0.358.
SPINE_MID_FRACTION = 0.576
NECK_FRACTION = 0.358
HIP_DISTANCE_M = 2.0  # [m] where the hip centre is placed in front of the virtual sensor
VISIBILITY_TRACKED = 0.5  # MediaPipe's own drawing threshold for visibility and presence


def _avg(*names: str) -> dict[str, float]:
    return {n: 1.0 / len(names) for n in names}


def _lerp(p: dict[str, float], q: dict[str, float], f: float) -> dict[str, float]:
    out = {n: (1.0 - f) * w for n, w in p.items()}
    for n, w in q.items():
        out[n] = out.get(n, 0.0) + f * w
    return out


def _side(side: str) -> dict[str, dict[str, float]]:
    s, x = side[0].upper() + side[1:], side
    return {
        f"Shoulder{s}": {f"{x}_shoulder": 1.0},
        f"Elbow{s}": {f"{x}_elbow": 1.0},
        f"Wrist{s}": {f"{x}_wrist": 1.0},
        # Palm centre: halfway from the wrist to the knuckles (MediaPipe's pinky and index points).
        f"Hand{s}": {f"{x}_wrist": 0.5, f"{x}_pinky": 0.25, f"{x}_index": 0.25},
        # Finger tip: the index knuckle as far again beyond the wrist (knuckle -> tip ~ wrist -> knuckle).
        f"HandTip{s}": {f"{x}_index": 2.0, f"{x}_wrist": -1.0},
        f"Thumb{s}": {f"{x}_thumb": 1.0},
        f"Hip{s}": {f"{x}_hip": 1.0},
        f"Knee{s}": {f"{x}_knee": 1.0},
        f"Ankle{s}": {f"{x}_ankle": 1.0},
        f"Foot{s}": {f"{x}_foot_index": 1.0},
    }


_HIPS = _avg("left_hip", "right_hip")
_SHOULDERS = _avg("left_shoulder", "right_shoulder")
_EARS = _avg("left_ear", "right_ear")
# Kinect V2 joint <- weights of MediaPipe landmarks (they sum to 1 per joint). The one mapping table.
MEDIAPIPE_TO_KINECT: dict[str, dict[str, float]] = {
    "SpineBase": _HIPS,
    "SpineMid": _lerp(_HIPS, _SHOULDERS, SPINE_MID_FRACTION),
    "Neck": _lerp(_SHOULDERS, _EARS, NECK_FRACTION),
    "Head": _EARS,  # the head's centre lies between the ears
    "SpineShoulder": _SHOULDERS,
    **_side("left"),
    **_side("right"),
}
_N = len(MEDIAPIPE_LANDMARKS)
_INDEX = {n: i for i, n in enumerate(MEDIAPIPE_LANDMARKS)}
_W = np.zeros((len(KINECT_JOINTS), _N))
for _j, _name in enumerate(KINECT_JOINTS):
    for _lm, _w in MEDIAPIPE_TO_KINECT[_name].items():
        _W[_j, _INDEX[_lm]] = _w
_SOURCES = [np.flatnonzero(row) for row in _W]  # landmarks each Kinect joint is built from
_AXES = np.array([-1.0, -1.0, 1.0])
_OFFSET = np.array([0.0, 0.0, HIP_DISTANCE_M])


class MediaPipeRecording(NamedTuple):
    """A MediaPipe Pose world-landmark recording, raw and on the 25 Kinect V2 joints.

    Attributes:
        t: Frame times of the frames with a pose, shape (T,), [s]; strictly increasing.
        xyz: Kinect V2 joint positions, shape (T, 25, 3), [m]; NaN where the state is 0.
        state: Kinect V2 tracking states, shape (T, 25), int8 (0, 1 inferred, 2 tracked).
        landmarks: The world landmarks as read, shape (T, 33, 3), [m], MediaPipe's axes.
        score: Per-landmark min(visibility, presence), shape (T, 33); 1 where the file gives neither.
    """

    t: np.ndarray
    xyz: np.ndarray
    state: np.ndarray
    landmarks: np.ndarray
    score: np.ndarray

    def tracked(self, min_tracking_state: int = 1) -> np.ndarray:
        """Per-joint tracked flags, shape (T, 25): state >= ``min_tracking_state`` (1 or 2)."""
        if min_tracking_state not in (1, 2):
            raise PerceptionError(f"min_tracking_state must be 1 or 2, got {min_tracking_state!r}")
        return self.state >= min_tracking_state


def to_kinect(landmarks: np.ndarray, score: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Map world landmarks (T, 33, 3) and scores (T, 33) onto Kinect V2 positions (T, 25, 3) and states."""
    xyz = np.einsum("jl,tlc->tjc", _W, np.nan_to_num(landmarks)) * _AXES + _OFFSET
    missing = ~np.isfinite(landmarks).all(axis=-1)  # (T, 33)
    state = np.empty(xyz.shape[:2], dtype=np.int8)
    for j, uses in enumerate(_SOURCES):  # joint by joint: no (T, 25, 33) temporary
        low = score[:, uses].min(axis=1)
        state[:, j] = np.where(missing[:, uses].any(axis=1), 0, np.where(low >= VISIBILITY_TRACKED, 2, 1))
    xyz[state == 0] = np.nan
    return xyz, state


# ---------------------------------------------------------------------------------------------- sniffing
_HEADER_HINTS = re.compile(
    r"(?:^|[,_ ])(?:x_?0|x_?1|0_x|nose_x|left_shoulder_x|visibility|lm_id|landmark)", re.IGNORECASE
)


def is_mediapipe_json(head: bytes) -> bool:
    """Whether the first bytes of a JSON file look like MediaPipe landmarks (a landmark key or a list)."""
    h = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    keys = (b'"visibility"', b'"pose_world_landmarks"', b'"world_landmarks"', b'"landmark"', b'"presence"')
    return h[:1] in (b"[", b"{") and (any(k in head for k in keys) or h[:1] == b"[")


def is_mediapipe_csv(head: bytes) -> bool:
    """Whether the first line of a CSV file is a MediaPipe landmark header (see the module docstring)."""
    first = head.lstrip(b"\xef\xbb\xbf").split(b"\n", 1)[0].decode("utf-8", "replace")
    return _HEADER_HINTS.search(first) is not None and "," in first


# ------------------------------------------------------------------------------------------------ reader
def read_mediapipe_arrays(path: str | Path, *, fps: float = 30.0) -> MediaPipeRecording:
    """Read MediaPipe Pose world landmarks (JSON or CSV, layouts in the module docstring).

    Args:
        path: The file (a regular file); ``.csv`` is read as CSV, anything else as JSON unless it starts like
            a CSV header.
        fps: Frame rate [Hz] for files without times (frames at ``index / fps``).

    Returns:
        The frames that hold a pose.

    Raises:
        MalformedInputError: Not the layouts above, a landmark count other than 33, a non-number, NaN/inf,
            visibility outside 0..1, times not increasing or spanning over a day; names file, line and field.
        OSError: The file cannot be opened.
    """
    path = Path(path)
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 10_000):
        raise PerceptionError(f"fps must be in (0, 10000] Hz, got {fps!r}")
    with open_regular_file(path) as fh:
        head = fh.peek(4096)[:4096] if hasattr(fh, "peek") else b""
        if path.suffix.lower() == ".csv" or head.lstrip(b"\xef\xbb\xbf \t\r\n")[:1] not in (b"[", b"{"):
            frames = _csv_frames(fh, path, fps)
        else:
            frames = _json_frames(fh, path)
        ts: list[float] = []
        lms: list[np.ndarray | None] = []
        scs: list[np.ndarray | None] = []
        try:
            _collect(frames, fps, ts, lms, scs)
        finally:
            frames.close()  # while the file is open: the generator's cleanup needs it
    if not ts:
        raise MalformedInputError(f"{path}: no frames")
    keep = np.array([lm is not None for lm in lms])
    n = int(keep.sum())
    landmarks = np.array([lm for lm in lms if lm is not None], dtype=np.float64).reshape(n, _N, 3)
    score = np.array([s for s in scs if s is not None], dtype=np.float64).reshape(n, _N)
    t = np.asarray(ts, dtype=np.float64)[keep]
    if n:
        t = t - float(ts[0])
    xyz, state = to_kinect(landmarks, score)
    return MediaPipeRecording(t=t, xyz=xyz, state=state, landmarks=landmarks, score=score)


_Frame = tuple[str, "float | None", "np.ndarray | None", "np.ndarray | None"]


def _collect(frames: Iterator[_Frame], fps: float, ts: list[float], lms: list, scs: list) -> None:
    """Check the frames' times and keep their landmarks (``None`` for a frame without a pose)."""
    timed: bool | None = None
    for k, (where, t, lm, sc) in enumerate(frames):
        if timed is None:
            timed = t is not None
        elif timed != (t is not None):
            raise MalformedInputError(f"{where}: a time on some frames only")
        tt = t if t is not None else k / fps
        if not math.isfinite(tt):
            raise MalformedInputError(f"{where}: time not finite: {tt!r}")
        if ts and tt <= ts[-1]:
            raise MalformedInputError(f"{where}: time {tt!r} s not after the previous frame's {ts[-1]!r} s")
        if ts and tt - ts[0] > MAX_DURATION_S:
            raise MalformedInputError(
                f"{where}: time {tt!r} s is more than {MAX_DURATION_S} s after the first frame"
            )
        ts.append(tt)
        lms.append(lm)
        scs.append(sc)


# ------------------------------------------------------------------------------------------------- JSON
def _json_frames(fh: Any, path: Path) -> Iterator[_Frame]:
    js = JsonStream(fh, path)
    if js.peek() == "[":
        yield from _json_frame_list(js, path)
    else:
        seen = False
        for key in js.object_keys():
            if key == "frames":
                seen = True
                yield from _json_frame_list(js, path)
            else:
                js.value()
        if not seen:
            raise MalformedInputError(f"{path}:1: expected a list of frames or an object with 'frames'")
    js.end()


def _json_frame_list(js: JsonStream, path: Path) -> Iterator[_Frame]:
    for f, line in enumerate(js.array_items()):
        where = f"{path}:{line}: frames[{f}]"
        frame = js.value()
        t = None
        pose: Any = frame
        if isinstance(frame, dict):
            if "timestamp_ms" in frame:
                t = _number(frame["timestamp_ms"], f"{where}.timestamp_ms") / 1000.0
            elif "t" in frame:
                t = _number(frame["t"], f"{where}.t")
            for key in ("pose_world_landmarks", "world_landmarks", "landmarks", "landmark"):
                if key in frame:
                    pose = frame[key]
                    where = f"{where}.{key}"
                    break
            else:
                raise MalformedInputError(
                    f"{where}: no landmarks (expected pose_world_landmarks, world_landmarks, landmarks or "
                    f"landmark)"
                )
        if isinstance(pose, dict) and "landmark" in pose:  # protobuf LandmarkList as a dict
            pose, where = pose["landmark"], f"{where}.landmark"
        if pose is None or pose == []:
            yield where, t, None, None
            continue
        if not isinstance(pose, list):
            raise MalformedInputError(
                f"{where}: expected a list of {_N} landmarks, got {type(pose).__name__}"
            )
        if pose and isinstance(pose[0], list) and pose[0] and isinstance(pose[0][0], (dict, list)):
            pose, where = pose[0], f"{where}[0]"  # a list of poses: the first one
        lm, sc = _landmarks(pose, where)
        if np.isnan(lm).all():
            yield where, t, None, None  # every landmark missing: no pose
            continue
        yield where, t, lm, sc


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise MalformedInputError(f"{where}: expected a number, got {v!r}")
    try:
        x = float(v)
    except OverflowError:
        raise MalformedInputError(f"{where}: a number beyond the float range") from None
    if not math.isfinite(x):
        raise MalformedInputError(f"{where}: not finite: {v!r}")
    return x


def _landmarks(pose: list, where: str) -> tuple[np.ndarray, np.ndarray]:
    if len(pose) != _N:
        raise MalformedInputError(f"{where}: expected {_N} landmarks, got {len(pose)}")
    fast = _landmarks_fast(pose)
    if fast is not None:
        return fast
    return _landmarks_checked(pose, where)


def _landmarks_fast(pose: list) -> tuple[np.ndarray, np.ndarray] | None:
    """The common case (dicts of plain numbers, in range) at once; None sends the frame to the checker."""
    if not all(type(p) is dict for p in pose):
        return None
    try:
        vals = [(p["x"], p["y"], p["z"]) for p in pose]
    except KeyError:
        return None
    if not all(type(v) in (float, int) for xyz in vals for v in xyz):
        return None
    try:
        lm = np.array(vals, dtype=np.float64)
    except OverflowError:
        return None
    if not np.isfinite(lm).all():
        return None
    sc = np.ones(_N)
    for key in ("visibility", "presence"):
        raw = [p.get(key) for p in pose]
        given = [i for i, v in enumerate(raw) if v is not None]
        if not given:
            continue
        if not all(type(raw[i]) in (float, int) for i in given):
            return None
        try:
            v = np.array([raw[i] for i in given], dtype=np.float64)
        except OverflowError:  # an integer beyond float range: the checker names it
            return None
        if not ((v >= 0.0) & (v <= 1.0)).all():
            return None
        sc[given] = np.minimum(sc[given], v)
    return lm, sc


def _landmarks_checked(pose: list, where: str) -> tuple[np.ndarray, np.ndarray]:
    """Landmark by landmark, naming the first bad field."""
    lm = np.empty((_N, 3))
    sc = np.ones(_N)
    for i, p in enumerate(pose):
        w = f"{where}[{i}] ({MEDIAPIPE_LANDMARKS[i]})"
        if isinstance(p, dict):
            vals = [p.get("x"), p.get("y"), p.get("z")]
            extra = [p.get("visibility"), p.get("presence")]
        elif isinstance(p, list) and 3 <= len(p) <= 5:
            vals, extra = p[:3], (p[3:] + [None, None])[:2]
        else:
            raise MalformedInputError(f"{w}: expected {{x, y, z, visibility}} or [x, y, z, ...], got {p!r}")
        if all(v is None or (type(v) is float and math.isnan(v)) for v in vals):
            lm[i] = np.nan  # a missing landmark (null or NaN): the joints built from it are not tracked
            continue
        for c, axis in enumerate("xyz"):
            lm[i, c] = _number(vals[c], f"{w}.{axis}")
        for name, v in zip(("visibility", "presence"), extra, strict=True):
            if v is not None:
                s = _number(v, f"{w}.{name}")
                if not 0.0 <= s <= 1.0:
                    raise MalformedInputError(f"{w}.{name}: expected 0..1, got {v!r}")
                sc[i] = min(sc[i], s)
    return lm, sc


# -------------------------------------------------------------------------------------------------- CSV
_TIME_COLS = {
    "timestamp_ms": 1e-3,
    "t_ms": 1e-3,
    "time_ms": 1e-3,
    "timestamp": 1e-3,
    "t": 1.0,
    "time": 1.0,
    "time_s": 1.0,
    "timestamp_s": 1.0,
}
# A plain decimal number (no blanks, underscores, non-ASCII digits, nan or inf): parsed in one numpy call.
_PLAIN = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_PLAIN_SEQ = re.compile(rf"{_PLAIN}(?:,{_PLAIN})*", re.ASCII)
_FRAME_COLS = ("frame", "frame_id", "frame_index", "frame_idx")
_ID_COLS = ("landmark", "landmark_id", "landmark_index", "lm_id", "lm", "id", "index")
_AXIS = {"x": 0, "y": 1, "z": 2, "visibility": 3, "vis": 3, "v": 3, "presence": 4}
_WORLD = (("world_x", "world_y", "world_z"), ("wx_m", "wy_m", "wz_m"), ("wx", "wy", "wz"))
_PREFIX = re.compile(r"^(?:pose_|world_|landmarks?_|lm_)+")
_BY_INDEX = (
    re.compile(r"^(x|y|z|visibility|vis|v|presence)_?(\d+)$"),
    re.compile(r"^(\d+)_(x|y|z|visibility|presence)$"),
)
_BY_NAME = re.compile(r"^([a-z_]+?)_(x|y|z|visibility|presence)$")


def _norm(name: str) -> str:
    return re.sub(r"[\s\-/.:]+", "_", name.strip().lower())


def _wide_columns(cols: list[str]) -> dict[tuple[int, int], int] | None:
    """(landmark, field) -> column for a wide header, or None when the header is not one."""
    found: dict[tuple[str | int, int], int] = {}
    for k, raw in enumerate(cols):
        c = _PREFIX.sub("", raw)
        m = _BY_INDEX[0].match(c)
        if m:
            found[(int(m.group(2)), _AXIS[m.group(1)])] = k
            continue
        m = _BY_INDEX[1].match(c)
        if m:
            found[(int(m.group(1)), _AXIS[m.group(2)])] = k
            continue
        m = _BY_NAME.match(c)
        if m and m.group(1) in _INDEX:
            found[(m.group(1), _AXIS[m.group(2)])] = k
    if not found:
        return None
    ints = {i for i, _ in found if isinstance(i, int)}
    base = 0 if 0 in ints else 1
    out: dict[tuple[int, int], int] = {}
    for (i, field), k in found.items():
        idx = _INDEX[i] if isinstance(i, str) else i - base
        if 0 <= idx < _N:
            out[(idx, field)] = k
    return out


def _csv_frames(fh: Any, path: Path, fps: float) -> Iterator[_Frame]:
    text = io.TextIOWrapper(fh, encoding="utf-8-sig", newline="")
    reader = csv.reader(text)
    try:
        header = next(reader, None)
        if header is None:
            raise MalformedInputError(f"{path}:1: empty file: expected a header row")
        cols = [_norm(c) for c in header]
        time_col = next(((k, _TIME_COLS[c]) for k, c in enumerate(cols) if c in _TIME_COLS), None)
        frame_col = next((k for k, c in enumerate(cols) if c in _FRAME_COLS), None)
        id_col = next((k for k, c in enumerate(cols) if c in _ID_COLS), None)
        if id_col is not None:
            yield from _long_rows(reader, path, cols, id_col, time_col, frame_col, fps)
            return
        wide = _wide_columns(cols)
        if not wide:
            raise MalformedInputError(
                f"{path}:1: not a MediaPipe landmark header (expected x_0..z_32 style columns or a landmark "
                f"column with x, y, z)"
            )
        missing = [
            f"{MEDIAPIPE_LANDMARKS[i]}.{'xyz'[c]}" for i in range(_N) for c in range(3) if (i, c) not in wide
        ]
        if missing:
            raise MalformedInputError(
                f"{path}:1: header lacks {len(missing)} landmark columns: {', '.join(missing[:6])}"
            )
        layout = [[wide.get((i, c)) for c in range(5)] for i in range(_N)]  # column per landmark field
        xyz_cols = [wide[(i, c)] for i in range(_N) for c in range(3)]
        score_cols = [
            (
                np.array([i for i in range(_N) if (i, c) in wide]),
                [wide[(i, c)] for i in range(_N) if (i, c) in wide],
            )
            for c in (3, 4)
        ]
        for row in reader:
            line = reader.line_num
            if not row or all(not c.strip() for c in row):
                continue
            where = f"{path}:{line}"
            if len(row) != len(cols):
                raise MalformedInputError(f"{where}: expected {len(cols)} columns, got {len(row)}")
            t = _row_time(row, where, cols, time_col, frame_col, fps)
            fast = _plain_row(row, xyz_cols, score_cols)
            if fast is not None:
                yield where, t, *fast
                continue
            cells = [[_blank_nan(row[k]) if k is not None else "" for k in ks] for ks in layout]
            if not any(c[0] or c[1] or c[2] for c in cells):
                yield where, t, None, None  # no pose in this frame
                continue
            yield (where, t, *_landmark_cells(cells, where))
    except csv.Error as exc:
        raise MalformedInputError(f"{path}:{reader.line_num}: not a readable CSV row ({exc})") from None
    except UnicodeDecodeError as exc:
        raise MalformedInputError(f"{path}: not UTF-8 text ({exc.reason})") from None
    finally:
        if not fh.closed:
            text.detach()  # the caller closes the file, not this wrapper


def _row_time(
    row: list[str], where: str, cols: list[str], time_col: Any, frame_col: int | None, fps: float
) -> float | None:
    if time_col is not None:
        k, scale = time_col
        return _cell(row[k], f"{where}: {cols[k]}") * scale
    if frame_col is not None:
        return _cell(row[frame_col], f"{where}: {cols[frame_col]}") / fps
    return None


def _plain_row(
    row: list[str], xyz_cols: list[int], score_cols: list[tuple[np.ndarray, list[int]]]
) -> tuple[np.ndarray, np.ndarray] | None:
    """A wide row of plain numbers at once (landmarks, scores); None sends it to the cell-by-cell parser."""
    toks = [row[k] for k in xyz_cols]
    if not _PLAIN_SEQ.fullmatch(",".join(toks)):
        return None
    lm = np.array(toks, dtype=np.float64).reshape(_N, 3)
    if not np.isfinite(lm).all():
        return None
    sc = np.ones(_N)
    for landmarks, cols in score_cols:
        if not cols:
            continue
        toks = [row[k] for k in cols]
        if not _PLAIN_SEQ.fullmatch(",".join(toks)):
            return None
        v = np.array(toks, dtype=np.float64)
        if not ((v >= 0.0) & (v <= 1.0)).all():
            return None
        sc[landmarks] = np.minimum(sc[landmarks], v)
    return lm, sc


def _blank_nan(tok: str) -> str:
    """A cell's text; ``nan`` (what exporters write for a landmark MediaPipe did not give) counts as empty."""
    tok = tok.strip()
    return "" if tok.lower() == "nan" else tok


def _cell(tok: str, where: str) -> float:
    try:
        v = parse_ascii_float(tok.strip())
    except ValueError:
        raise MalformedInputError(f"{where}: not a number: {tok!r}") from None
    if not math.isfinite(v):
        raise MalformedInputError(f"{where}: not finite: {tok!r}")
    return v


def _landmark_cells(
    cells: list[list[str]], where: str, wheres: list[str] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Landmarks (33, 3) and scores (33,) from text cells (x, y, z, visibility, presence per landmark).

    ``wheres``: per landmark, the ``path:line`` of its row (one row per landmark); else ``where`` for all.
    """
    # Fast path: every coordinate a plain finite number, scores plain numbers in 0..1 or empty.
    coords = [c for row in cells for c in row[:3]]
    if _PLAIN_SEQ.fullmatch(",".join(coords)):
        lm = np.array(coords, dtype=np.float64).reshape(_N, 3)
        sc = np.ones(_N)
        ok = bool(np.isfinite(lm).all())
        for c in (3, 4):
            given = [i for i in range(_N) if cells[i][c]]
            if not ok or not given:
                continue
            toks = [cells[i][c] for i in given]
            if not _PLAIN_SEQ.fullmatch(",".join(toks)):
                ok = False
                break
            v = np.array(toks, dtype=np.float64)
            if not ((v >= 0.0) & (v <= 1.0)).all():
                ok = False
                break
            sc[given] = np.minimum(sc[given], v)
        if ok:
            return lm, sc
    lm = np.empty((_N, 3))
    sc = np.ones(_N)
    for i in range(_N):
        name = MEDIAPIPE_LANDMARKS[i]
        w = wheres[i] if wheres else where
        if not (cells[i][0] or cells[i][1] or cells[i][2]):
            lm[i] = np.nan  # a missing landmark: the joints built from it are not tracked
            continue
        for c in range(3):
            lm[i, c] = _cell(cells[i][c], f"{w}: {name}.{'xyz'[c]}")
        for c in (3, 4):
            if cells[i][c]:
                s = _cell(cells[i][c], f"{w}: {name}.{('visibility', 'presence')[c - 3]}")
                if not 0.0 <= s <= 1.0:
                    raise MalformedInputError(f"{w}: {name}: visibility/presence outside 0..1: {s!r}")
                sc[i] = min(sc[i], s)
    return lm, sc


def _long_rows(
    reader: Any, path: Path, cols: list[str], id_col: int, time_col: Any, frame_col: int | None, fps: float
) -> Iterator[_Frame]:
    coord = next(
        (tuple(cols.index(c) for c in names) for names in _WORLD if all(c in cols for c in names)), None
    )
    if coord is None:
        if not all(c in cols for c in "xyz"):
            raise MalformedInputError(f"{path}:1: a landmark column but no x, y, z (or world_x, ...) columns")
        coord = tuple(cols.index(c) for c in "xyz")
    vis = next((cols.index(c) for c in ("visibility", "vis", "v") if c in cols), None)
    pres = cols.index("presence") if "presence" in cols else None
    key_col = frame_col if frame_col is not None else (time_col[0] if time_col is not None else None)
    if key_col is None:
        raise MalformedInputError(f"{path}:1: one row per landmark needs a frame or time column")
    cur_key: str | None = None
    cells: list[list[str]] = []
    wheres: list[str] = []
    start = ""
    first_row: list[str] = []

    def flush() -> _Frame:
        where = start
        if any(not c for c in cells):
            missing = [MEDIAPIPE_LANDMARKS[i] for i, c in enumerate(cells) if not c]
            raise MalformedInputError(f"{where}: frame {cur_key!r} lacks landmarks {', '.join(missing[:6])}")
        t = _row_time(first_row, where, cols, time_col, frame_col, fps)
        if all(not c[k] for c in cells for k in range(3)):
            return where, t, None, None
        return (where, t, *_landmark_cells(cells, where, wheres))

    for row in reader:
        line = reader.line_num
        if not row or all(not c.strip() for c in row):
            continue
        where = f"{path}:{line}"
        if len(row) != len(cols):
            raise MalformedInputError(f"{where}: expected {len(cols)} columns, got {len(row)}")
        key = row[key_col].strip()
        if key != cur_key:
            if cur_key is not None:
                yield flush()
            cur_key, cells, start, first_row = key, [[] for _ in range(_N)], where, row
            wheres = [where] * _N
        ident = _norm(row[id_col])
        if ident in _INDEX:
            i = _INDEX[ident]
        elif ident.isdigit() and int(ident) < _N:
            i = int(ident)
        else:
            raise MalformedInputError(
                f"{where}: {cols[id_col]}: not a landmark index 0..32 or name: {row[id_col]!r}"
            )
        if cells[i]:
            raise MalformedInputError(f"{where}: landmark {i} twice in frame {key!r}")
        wheres[i] = where
        cells[i] = [
            _blank_nan(row[coord[0]]),
            _blank_nan(row[coord[1]]),
            _blank_nan(row[coord[2]]),
            _blank_nan(row[vis]) if vis is not None else "",
            _blank_nan(row[pres]) if pres is not None else "",
        ]
    if cur_key is not None:
        yield flush()
