"""Kinect V2 skeleton streams: the :class:`SkeletonSequence` container and its file formats.

A :class:`SkeletonSequence` holds ``T`` timestamped frames of the 25 Kinect V2 body joints in the SDK's joint
order (:data:`perception.thesis.KINECT_JOINTS`), in the Kinect camera frame (x to the sensor's left, which is
the right of a person facing it; y up; z away from the sensor), in metres, with a per-joint ``tracked`` flag.

Conventions:

- **Untracked joints** are stored as NaN and flagged ``tracked[i, j] == False``; consumers must use the mask
  (or the NaN) and never read a position of an untracked joint.
- **Dropped frames** are absent frames: the timestamps keep the gap (at 30 Hz, a dropped frame leaves a
  66.7 ms step between neighbours). A frame that is present but has no tracked joint is allowed.
- Timestamps are finite and strictly increasing, in seconds.

Readers (:func:`read_skeleton` dispatches on the file extension, then on the contents):

- ``.skeleton``: the NTU RGB+D text format (Kinect V2; :func:`read_ntu_skeleton`), see below.
- ``.npz`` and ``.csv``: the project's own format (:func:`write_skeleton` writes them), see below.
- ``.bvh``: motion capture, mapped onto the Kinect joints (:mod:`perception.streams.bvh`).
- Kinect V2 body data CSV (Microsoft KinectReader; first line ``<digits>,``), any extension
  (:mod:`perception.streams.kinect_csv`).
- Azure Kinect / Orbbec body tracking JSON (:mod:`perception.streams.k4abt`) and MediaPipe Pose world
  landmarks, JSON or CSV (:mod:`perception.streams.mediapipe_pose`), any extension, by their contents.

Malformed files (truncated, wrong counts, non-numbers, NaN/inf, bad tracking states, trailing data) raise
:class:`perception.errors.MalformedInputError` with ``path:line:`` (text formats) or ``path: key`` (``.npz``).

NTU RGB+D ``.skeleton`` (one value group per line, whitespace separated)::

    <frame count>
    per frame:  <body count>                      (0 = no body seen: a dropped frame)
    per body:   bodyID clipedEdges handLeftConfidence handLeftState handRightConfidence
                handRightState isRestricted leanX leanY trackingState          (10 values)
                <joint count>                                                  (25 for Kinect V2)
    per joint:  x y z depthX depthY colorX colorY orientationW orientationX orientationY
                orientationZ trackingState                                     (12 values)

NTU files carry no timestamps: frame ``f`` is at ``t = f / 30`` s. A joint's trackingState is 0 (not tracked),
1 (inferred) or 2 (tracked); by default inferred joints count as tracked (``min_tracking_state=1``), pass
``min_tracking_state=2`` to keep only fully tracked ones. With several bodies in the file one body identity
(bodyID) is kept for the whole file: the one with the most tracked joint-frames, ties broken by the larger
motion (summed per-joint position standard deviation), then by first appearance; frames without that body
become dropped frames. ``body=<bodyID>`` picks a body explicitly.

Own format, ``.npz`` (``numpy.savez_compressed``, read with ``allow_pickle=False``):

=========== ============== ======= =====================================================
key         shape          dtype   meaning
=========== ============== ======= =====================================================
format      ()             str     ``"seamless-skeleton"``
version     ()             int     ``1``
joints      (25,)          str     joint names, :data:`perception.thesis.KINECT_JOINTS`
t           (T,)           float64 frame times [s], finite, strictly increasing
xyz         (T, 25, 3)     float64 joint positions [m], Kinect camera frame; NaN where untracked
tracked     (T, 25)        bool    joint tracked in that frame
=========== ============== ======= =====================================================

Own format, ``.csv`` (text, one frame per row, ``.`` decimal point, full float precision)::

    # seamless-skeleton v1
    t,SpineBase_x,SpineBase_y,SpineBase_z,SpineBase_tracked,SpineMid_x,...,ThumbRight_tracked
    0.0,0.0123,-0.2511,2.2014,1,...

Columns: ``t`` [s], then for each joint in Kinect order ``<name>_x``, ``<name>_y``, ``<name>_z`` [m] and
``<name>_tracked`` (``1`` or ``0``); the coordinates of an untracked joint are empty (readers ignore whatever
is there). Lines starting with ``#`` after the first are comments.
"""

from __future__ import annotations

import io
import logging
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple, overload

import numpy as np

from perception.errors import MalformedInputError, PerceptionError
from perception.io import atomic_write, load_npz, parse_ascii_float, parse_ascii_int, write_text
from perception.streams.bvh import read_bvh_arrays
from perception.streams.k4abt import is_k4abt_json, read_k4abt_arrays
from perception.streams.kinect_csv import is_kinect_csv, read_kinect_csv_arrays
from perception.streams.mediapipe_pose import is_mediapipe_csv, is_mediapipe_json, read_mediapipe_arrays
from perception.streams.source_file import check_regular_file, iter_line_blocks, open_regular_file, read_head
from perception.thesis import KINECT_FPS, KINECT_JOINTS

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "JOINT_INDEX",
    "N_JOINTS",
    "NTU_MAX_BODIES",
    "SkeletonFrame",
    "SkeletonSequence",
    "read_ntu_skeleton",
    "read_skeleton",
    "write_ntu_skeleton",
    "write_skeleton",
]

_log = logging.getLogger(__name__)

N_JOINTS = len(KINECT_JOINTS)  # 25
JOINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(KINECT_JOINTS)}
FORMAT_NAME = "seamless-skeleton"
FORMAT_VERSION = 1
NTU_MAX_BODIES = 6  # the Kinect V2 tracks at most six bodies
_CSV_MAGIC = f"# {FORMAT_NAME} v{FORMAT_VERSION}"
_CSV_HEADER = ",".join(
    ["t"] + [f"{name}_{c}" for name in KINECT_JOINTS for c in ("x", "y", "z", "tracked")]
)
_NTU_BODY_FIELDS = 10
_NTU_JOINT_FIELDS = 12
_NTU_GRID_TOL = 1e-3  # [s] how far a timestamp may sit off the 30 Hz grid when writing NTU files
_NTU_PLAIN_CHARS = dict.fromkeys(map(ord, "0123456789+-.eE \t"))  # characters of plain joint lines
_STATE_TOKENS = frozenset(("0", "1", "2"))
_SNIFF_BYTES = 1 << 16  # how much of a file read_skeleton looks at to tell the formats apart


class SkeletonFrame(NamedTuple):
    """One timestamped skeleton frame.

    Attributes:
        t: Frame time [s].
        xyz: Joint positions, shape (25, 3), [m]; NaN where not tracked. Read-only view.
        tracked: Joint tracked, shape (25,), bool. Read-only view.
    """

    t: float
    xyz: np.ndarray
    tracked: np.ndarray


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True, order="C")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class SkeletonSequence:
    """``T`` timestamped Kinect V2 skeleton frames (25 joints) with per-joint tracking flags.

    Arrays are validated, copied and stored read-only in ``__post_init__``; positions of untracked joints are
    replaced by NaN, so an untracked joint can never be used by accident.

    Attributes:
        t: Frame times, shape (T,), in [s]; finite, strictly increasing. Dropped frames are absent (gaps).
        xyz: Joint positions, shape (T, 25, 3), in [m], float64, Kinect camera frame, joint order
            :data:`perception.thesis.KINECT_JOINTS`. NaN where not tracked.
        tracked: Joint tracked flags, shape (T, 25), bool. ``None`` means "tracked wherever xyz is finite".

    Raises:
        MalformedInputError: Wrong shape or dtype, non-finite or non-increasing ``t``, or a tracked joint with
            a NaN/inf coordinate; the message names the field, frame and joint.
    """

    t: np.ndarray
    xyz: np.ndarray
    tracked: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = np.asarray(self.t)
        if t.ndim != 1:
            raise MalformedInputError(f"SkeletonSequence.t: expected shape (T,), got {t.shape}")
        if t.size and not np.issubdtype(t.dtype, np.number):
            raise MalformedInputError(f"SkeletonSequence.t: expected numbers, got dtype {t.dtype}")
        t = t.astype(np.float64)
        n = t.shape[0]
        if not np.isfinite(t).all():
            i = int(np.flatnonzero(~np.isfinite(t))[0])
            raise MalformedInputError(f"SkeletonSequence.t: frame {i}: non-finite time {t[i]!r}")
        if n > 1:
            bad = np.flatnonzero(np.diff(t) <= 0)
            if bad.size:
                i = int(bad[0]) + 1
                raise MalformedInputError(
                    f"SkeletonSequence.t: not strictly increasing at frame {i} "
                    f"(t[{i - 1}]={t[i - 1]!r}, t[{i}]={t[i]!r})"
                )
        xyz = np.asarray(self.xyz)
        if xyz.shape != (n, N_JOINTS, 3):
            raise MalformedInputError(
                f"SkeletonSequence.xyz: expected shape ({n}, {N_JOINTS}, 3), got {xyz.shape}"
            )
        if xyz.size and not np.issubdtype(xyz.dtype, np.number):
            raise MalformedInputError(f"SkeletonSequence.xyz: expected numbers, got dtype {xyz.dtype}")
        xyz = np.array(xyz, dtype=np.float64, copy=True, order="C")
        finite = np.isfinite(xyz).all(axis=-1)
        if self.tracked is None:
            tracked = finite
        else:
            tracked = np.asarray(self.tracked)
            if tracked.shape != (n, N_JOINTS):
                raise MalformedInputError(
                    f"SkeletonSequence.tracked: expected shape ({n}, {N_JOINTS}), got {tracked.shape}"
                )
            if tracked.dtype != np.bool_:
                if not np.issubdtype(tracked.dtype, np.integer) or not np.isin(tracked, (0, 1)).all():
                    raise MalformedInputError(
                        f"SkeletonSequence.tracked: expected bool (or 0/1), got dtype {tracked.dtype}"
                    )
                tracked = tracked.astype(bool)
            bad = tracked & ~finite
            if bad.any():
                i, j = (int(v) for v in np.argwhere(bad)[0])
                raise MalformedInputError(
                    f"SkeletonSequence.xyz: frame {i} (t={t[i]:.6g} s), joint {KINECT_JOINTS[j]}: "
                    f"tracked but not finite: {xyz[i, j].tolist()}"
                )
        xyz[~tracked] = np.nan
        object.__setattr__(self, "t", _frozen(t))
        object.__setattr__(self, "xyz", xyz)
        xyz.setflags(write=False)
        object.__setattr__(self, "tracked", _frozen(tracked))

    # -------------------------------------------------------------------------------- construction helpers
    @classmethod
    def empty(cls) -> SkeletonSequence:
        """A sequence with no frames."""
        return cls(np.zeros(0), np.zeros((0, N_JOINTS, 3)), np.zeros((0, N_JOINTS), dtype=bool))

    @staticmethod
    def concatenate(seqs: Sequence[SkeletonSequence]) -> SkeletonSequence:
        """Join sequences in time order (e.g. chunks of a stream).

        Args:
            seqs: Sequences whose times follow each other (each starts after the previous one ends).

        Returns:
            One sequence with all frames.

        Raises:
            MalformedInputError: The times overlap or go backwards.
        """
        seqs = [s for s in seqs if len(s)]
        if not seqs:
            return SkeletonSequence.empty()
        return SkeletonSequence(
            np.concatenate([s.t for s in seqs]),
            np.concatenate([s.xyz for s in seqs]),
            np.concatenate([s.tracked for s in seqs]),
        )

    # ---------------------------------------------------------------------------------------------- access
    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def n_frames(self) -> int:
        """Number of frames ``T``."""
        return len(self)

    @property
    def duration(self) -> float:
        """Time from the first to the last frame [s] (0 for fewer than two frames)."""
        return float(self.t[-1] - self.t[0]) if len(self) > 1 else 0.0

    def __iter__(self) -> Iterator[SkeletonFrame]:
        """Iterate over the frames in time order as :class:`SkeletonFrame`."""
        for i in range(len(self)):
            yield SkeletonFrame(float(self.t[i]), self.xyz[i], self.tracked[i])

    def frames(self) -> Iterator[SkeletonFrame]:
        """Iterate over the frames in time order (same as ``iter(seq)``)."""
        return iter(self)

    @overload
    def __getitem__(self, key: int) -> SkeletonFrame: ...

    @overload
    def __getitem__(self, key: slice | np.ndarray | Sequence[int]) -> SkeletonSequence: ...

    def __getitem__(self, key):
        """``seq[i]`` is frame ``i`` (a :class:`SkeletonFrame`); a slice, index or mask gives a sequence."""
        if isinstance(key, (int, np.integer)):
            i = int(key)
            return SkeletonFrame(float(self.t[i]), self.xyz[i], self.tracked[i])
        return SkeletonSequence(self.t[key], self.xyz[key], self.tracked[key])

    def between(self, start: float, stop: float) -> SkeletonSequence:
        """Frames with ``start <= t < stop`` [s] (a time slice; half-open so that slices tile a stream)."""
        i0, i1 = np.searchsorted(self.t, [start, stop], side="left")
        return self[int(i0) : int(i1)]

    def joint(self, name: str) -> np.ndarray:
        """Positions of one joint, shape (T, 3) [m], NaN where untracked (read-only view).

        Raises:
            PerceptionError: Unknown joint name (the message lists the valid names).
        """
        try:
            j = JOINT_INDEX[name]
        except KeyError:
            raise PerceptionError(f"unknown joint {name!r}; valid: {', '.join(KINECT_JOINTS)}") from None
        return self.xyz[:, j]

    def translated(self, offset: Sequence[float] | np.ndarray) -> SkeletonSequence:
        """The same sequence with every joint moved by ``offset`` (3,) [m] (untracked joints stay NaN)."""
        return SkeletonSequence(self.t, self.xyz + np.asarray(offset, dtype=np.float64), self.tracked)

    def shifted(self, dt: float) -> SkeletonSequence:
        """The same sequence with every timestamp moved by ``dt`` [s]."""
        return SkeletonSequence(self.t + float(dt), self.xyz, self.tracked)


# ------------------------------------------------------------------------------------------------ dispatch
def read_skeleton(
    path: str | Path,
    *,
    min_tracking_state: int = 1,
    body: int | None = None,
    bvh: dict | None = None,
    fps: float = 30.0,
) -> SkeletonSequence:
    """Read a skeleton recording onto the 25 Kinect V2 joints, whatever the source.

    Formats: NTU RGB+D ``.skeleton``, Kinect V2 body data CSV, BVH, Azure Kinect / Orbbec body tracking JSON
    (:mod:`perception.streams.k4abt`), MediaPipe Pose world landmarks as JSON or CSV
    (:mod:`perception.streams.mediapipe_pose`), or our own ``.npz`` / ``.csv``. ``.skeleton``, ``.bvh`` and
    ``.npz`` go by the extension; anything else by its first 64 KiB: ``<digits>,`` at the start is a Kinect
    V2 CSV, a ``# seamless-skeleton`` line our CSV, a MediaPipe landmark header (``x_0``, ``nose_x``,
    ``visibility``, ...) a MediaPipe CSV, JSON with a k4abt key (``joint_positions``, ``timestamp_usec``,
    ...) a k4abt file, other JSON MediaPipe landmarks, zip magic our ``.npz``, an integer first line NTU.
    Only regular files are read: FIFOs, devices and directories are refused (``os.stat``, before any open).

    Args:
        path: File to read.
        min_tracking_state: Lowest joint tracking state counted as tracked (1 = inferred or tracked, 2 =
            tracked only), for NTU, Kinect V2 CSV, k4abt (confidence LOW = inferred) and MediaPipe
            (visibility under 0.5 = inferred).
        body: NTU and k4abt: body id to keep; ``None`` picks the best-tracked body.
        bvh: ``.bvh`` only: keyword arguments of :func:`perception.streams.bvh.read_bvh_arrays`; a BVH file is
            mapped onto the 25 Kinect joints as a virtual sensor in front of the actor sees it.
        fps: MediaPipe files without times: frame rate [Hz].

    Returns:
        The sequence.

    Raises:
        MalformedInputError: The file is malformed or not a regular file (the message names the file and
            line, key or field).
        OSError: The file cannot be opened.
    """
    path = Path(path)
    check_regular_file(path)  # before any open: a FIFO or device would block or never end
    suffix = path.suffix.lower()
    if suffix == ".skeleton":
        return read_ntu_skeleton(path, min_tracking_state=min_tracking_state, body=body)
    if suffix == ".bvh":
        return SkeletonSequence(*read_bvh_arrays(path, **(bvh or {})))
    if suffix == ".npz":
        return _read_npz(path)
    head = read_head(path, _SNIFF_BYTES)
    if is_kinect_csv(head):  # Kinect V2 body data CSV (KinectReader): the first line starts with "<digits>,"
        rec = read_kinect_csv_arrays(path)
        return SkeletonSequence(rec.t, rec.xyz, rec.tracked(min_tracking_state))
    if head.startswith(_CSV_MAGIC.encode()):
        return _read_csv(path)
    if is_k4abt_json(head):
        k4 = read_k4abt_arrays(path, body=body, min_tracking_state=min_tracking_state)
        return SkeletonSequence(k4.t, k4.xyz, k4.tracked(min_tracking_state))
    if is_mediapipe_json(head) or is_mediapipe_csv(head) or suffix == ".json":
        mp = read_mediapipe_arrays(path, fps=fps)
        return SkeletonSequence(mp.t, mp.xyz, mp.tracked(min_tracking_state))
    if suffix == ".csv":
        return _read_csv(path)
    if head.startswith(b"PK\x03\x04"):
        return _read_npz(path)
    first = head.split(b"\n", 1)[0].strip()
    if first.isdigit():
        return read_ntu_skeleton(path, min_tracking_state=min_tracking_state, body=body)
    raise MalformedInputError(
        f"{path}: unknown skeleton format (expected NTU .skeleton, Kinect V2 CSV, BVH, k4abt or MediaPipe "
        f"JSON/CSV, or {FORMAT_NAME} .npz/.csv)"
    )


def write_skeleton(path: str | Path, seq: SkeletonSequence) -> Path:
    """Write a sequence in the project's own format (``.npz`` or ``.csv``) or as an NTU ``.skeleton`` file.

    Args:
        path: Output file; the extension picks the format (``.npz``, ``.csv``, ``.skeleton``).
        seq: The sequence.

    Returns:
        The path written.

    Raises:
        PerceptionError: Unknown extension.
        MalformedInputError: ``.skeleton`` only: the timestamps are not on a 30 Hz grid.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".npz":
        _write_npz(path, seq)
    elif suffix == ".csv":
        _write_csv(path, seq)
    elif suffix == ".skeleton":
        write_ntu_skeleton(path, seq)
    else:
        raise PerceptionError(f"{path}: unknown skeleton format {suffix!r}; valid: .npz, .csv, .skeleton")
    return path


# ------------------------------------------------------------------------------------------------ own .npz
def _write_npz(path: Path, seq: SkeletonSequence) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "wb") as f:  # a reader sees the old file or the whole new one
        np.savez_compressed(
            f,
            format=np.array(FORMAT_NAME),
            version=np.array(FORMAT_VERSION),
            joints=np.array(KINECT_JOINTS),
            t=seq.t,
            xyz=seq.xyz,
            tracked=seq.tracked,
        )


def _read_npz(path: Path) -> SkeletonSequence:
    check_regular_file(path)
    # Member headers are checked against their sizes before anything is allocated (perception.io).
    data = load_npz(path, kind=FORMAT_NAME)
    for key in ("format", "version", "joints", "t", "xyz", "tracked"):
        if key not in data:
            raise MalformedInputError(f"{path}: key {key!r} missing (keys: {sorted(data)})")
    fmt = data["format"]
    if fmt.shape != () or fmt.dtype.kind != "U" or str(fmt) != FORMAT_NAME:
        raise MalformedInputError(f"{path}: format: expected {FORMAT_NAME!r}, got {fmt!r}")
    version = data["version"]
    if version.shape != () or version.dtype.kind not in "iu":
        raise MalformedInputError(f"{path}: version: expected an integer, got {version!r}")
    if int(version) != FORMAT_VERSION:
        raise MalformedInputError(
            f"{path}: version: unsupported version {int(version)} (this reader: {FORMAT_VERSION})"
        )
    joints = data["joints"]
    if joints.dtype.kind != "U" or tuple(joints.tolist()) != KINECT_JOINTS:
        raise MalformedInputError(f"{path}: joints: expected the 25 Kinect V2 joint names in SDK order")
    t, xyz, tracked = data["t"], data["xyz"], data["tracked"]
    if tracked.dtype != np.bool_:
        raise MalformedInputError(f"{path}: tracked: expected dtype bool, got {tracked.dtype}")
    if xyz.dtype.kind != "f":
        raise MalformedInputError(f"{path}: xyz: expected a float dtype, got {xyz.dtype}")
    try:
        return SkeletonSequence(t, xyz, tracked)
    except MalformedInputError as exc:
        raise MalformedInputError(f"{path}: {exc}") from None


# ------------------------------------------------------------------------------------------------ own .csv
def _write_csv(path: Path, seq: SkeletonSequence) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    buf.write(_CSV_MAGIC + "\n")
    buf.write(_CSV_HEADER + "\n")
    for i in range(len(seq)):
        fields = [repr(float(seq.t[i]))]
        for j in range(N_JOINTS):
            if seq.tracked[i, j]:
                x, y, z = seq.xyz[i, j].tolist()
                fields += [repr(x), repr(y), repr(z), "1"]
            else:
                fields += ["", "", "", "0"]
        buf.write(",".join(fields) + "\n")
    write_text(path, buf.getvalue())


def _read_csv(path: Path) -> SkeletonSequence:
    n_cols = 1 + 4 * N_JOINTS
    header_seen = False
    ts: list[float] = []
    rows: list[np.ndarray] = []
    flags: list[np.ndarray] = []
    nan = math.nan
    last_line = 0
    with open_regular_file(path) as fh:
        for first, lines in iter_line_blocks(fh, path):
            for lineno, raw in enumerate(lines, start=first):
                last_line = lineno
                if lineno == 1:
                    if raw.strip() != _CSV_MAGIC:
                        raise MalformedInputError(f"{path}:1: expected first line {_CSV_MAGIC!r}")
                    continue
                line = raw.strip()
                if not line or line.startswith("#"):
                    continue
                if not header_seen:
                    if line.replace(" ", "") != _CSV_HEADER:
                        raise MalformedInputError(
                            f"{path}:{lineno}: expected the column header 't,SpineBase_x,...'"
                        )
                    header_seen = True
                    continue
                cells = line.split(",")
                if len(cells) != n_cols:
                    raise MalformedInputError(f"{path}:{lineno}: expected {n_cols} columns, got {len(cells)}")
                t = _parse_float(cells[0], path, lineno, "t")
                coords: list[float] = []
                tr: list[bool] = []
                for j in range(N_JOINTS):
                    name = KINECT_JOINTS[j]
                    flag = cells[1 + 4 * j + 3].strip()
                    if flag not in ("0", "1"):
                        raise MalformedInputError(
                            f"{path}:{lineno}: {name}_tracked: expected 0 or 1, got {flag!r}"
                        )
                    if flag == "1":
                        for c, axis in enumerate("xyz"):
                            coords.append(_parse_float(cells[1 + 4 * j + c], path, lineno, f"{name}_{axis}"))
                        tr.append(True)
                    else:
                        coords += [nan, nan, nan]
                        tr.append(False)
                if ts and t <= ts[-1]:
                    raise MalformedInputError(
                        f"{path}:{lineno}: t not strictly increasing ({ts[-1]!r} -> {t!r})"
                    )
                ts.append(t)
                rows.append(np.array(coords, dtype=np.float64))
                flags.append(np.array(tr, dtype=bool))
    if last_line == 0:
        raise MalformedInputError(f"{path}:1: expected first line {_CSV_MAGIC!r}")
    if not header_seen:
        raise MalformedInputError(f"{path}:{last_line + 1}: unexpected end of file: no column header")
    n = len(ts)
    xyz = np.array(rows, dtype=np.float64).reshape(n, N_JOINTS, 3)
    tracked = np.array(flags, dtype=bool).reshape(n, N_JOINTS)
    return SkeletonSequence(np.array(ts, dtype=np.float64), xyz, tracked)


# ----------------------------------------------------------------------------------------------------- NTU
def _parse_float(tok: str, path: Path, lineno: int, field: str) -> float:
    try:
        v = parse_ascii_float(tok.strip(" \t"))  # plain ASCII only: no "1_0", no Unicode digits
    except ValueError:
        raise MalformedInputError(f"{path}:{lineno}: {field}: not a number: {tok!r}") from None
    if not math.isfinite(v):
        raise MalformedInputError(f"{path}:{lineno}: {field}: not finite: {tok!r}")
    return v


def _parse_int(tok: str, path: Path, lineno: int, field: str) -> int:
    try:
        return parse_ascii_int(tok.strip(" \t"))  # plain ASCII only: no "1_0", no Unicode digits
    except ValueError:
        raise MalformedInputError(f"{path}:{lineno}: {field}: not an integer: {tok!r}") from None


_NTU_BODY_NAMES = (
    "bodyID", "clipedEdges", "handLeftConfidence", "handLeftState", "handRightConfidence",
    "handRightState", "isRestricted", "leanX", "leanY", "trackingState",
)  # fmt: skip
_NTU_JOINT_NAMES = (
    "x", "y", "z", "depthX", "depthY", "colorX", "colorY",
    "orientationW", "orientationX", "orientationY", "orientationZ",
)  # fmt: skip


class _NtuCursor:
    """Line cursor over an NTU file read in blocks (memory: one block), with line-numbered errors."""

    def __init__(self, path: Path, blocks: Iterator[tuple[int, list[str]]]) -> None:
        self.path = path
        self._blocks = blocks
        self._lines: list[str] = []
        self._k = 0
        self._first = 1
        self.lineno = 0  # the line last read

    def line(self) -> str | None:
        """The next line, or None at the end of the file."""
        while self._k >= len(self._lines):
            block = next(self._blocks, None)
            if block is None:
                return None
            self._first, self._lines = block
            self._k = 0
        self.lineno = self._first + self._k
        self._k += 1
        return self._lines[self._k - 1]

    def unread(self) -> None:
        """Step back over the line just read (once)."""
        self._k -= 1
        self.lineno -= 1

    def next(self, what: str, n_fields: int) -> tuple[list[str], int]:
        line = self.line()
        if line is None:
            at = self.lineno + 1
            raise MalformedInputError(f"{self.path}:{at}: unexpected end of file: expected {what}")
        toks = line.split()
        if len(toks) != n_fields:
            raise MalformedInputError(
                f"{self.path}:{self.lineno}: {what}: expected {n_fields} value{'s' * (n_fields != 1)}, "
                f"got {len(toks)}"
            )
        return toks, self.lineno

    def count(self, what: str, lo: int, hi: int | None) -> tuple[int, int]:
        toks, lineno = self.next(what, 1)
        n = _parse_int(toks[0], self.path, lineno, what)
        if n < lo or (hi is not None and n > hi):
            rng = f">= {lo}" if hi is None else f"in {lo}..{hi}"
            raise MalformedInputError(f"{self.path}:{lineno}: {what}: expected {rng}, got {n}")
        return n, lineno


def read_ntu_skeleton(
    path: str | Path, *, min_tracking_state: int = 1, body: int | None = None
) -> SkeletonSequence:
    """Read an NTU RGB+D ``.skeleton`` text file (Kinect V2) into one body's :class:`SkeletonSequence`.

    Args:
        path: The ``.skeleton`` file.
        min_tracking_state: Lowest joint trackingState counted as tracked: 1 (inferred or tracked, default)
            or 2 (tracked only). Joints with state 0 are never tracked.
        body: bodyID to keep, or ``None`` for the best-tracked body (most tracked joint-frames, then most
            motion, then first seen).

    Returns:
        Frames of the chosen body at ``t = frame / 30`` s; frames without it are dropped.

    Raises:
        MalformedInputError: Truncated file, wrong counts, non-numbers, NaN/inf, tracking states outside 0..2,
            a bodyID twice in one frame, trailing data, or ``body`` not in the file; names file and line.
    """
    path = Path(path)
    if min_tracking_state not in (1, 2):
        raise PerceptionError(f"min_tracking_state must be 1 or 2, got {min_tracking_state!r}")
    with open_regular_file(path) as fh:
        cur = _NtuCursor(path, iter_line_blocks(fh, path))
        bodies, n_frames = _read_ntu_frames(cur)
    return _ntu_sequence(path, bodies, n_frames, min_tracking_state, body)


_Bodies = dict[int, tuple[list[int], list[np.ndarray], list[np.ndarray]]]


def _read_ntu_frames(cur: _NtuCursor) -> tuple[_Bodies, int]:
    path = cur.path
    first = cur.line()
    if first is None or not first.strip():
        while first is not None and not first.strip():
            first = cur.line()
        if first is None:
            raise MalformedInputError(f"{path}:1: empty file: expected the frame count")
        raise MalformedInputError(f"{path}:1: frame count: expected 1 value, got 0")
    cur.unread()  # the first line is the frame count
    n_frames, _ = cur.count("frame count", 0, None)
    bodies: _Bodies = {}  # bodyID -> (frame indices, positions (75,) and states (25,) per frame)
    for f in range(n_frames):
        n_bodies, _ = cur.count(f"body count of frame {f}", 0, NTU_MAX_BODIES)
        seen: set[int] = set()
        for b in range(n_bodies):
            toks, lineno = cur.next(f"body {b} info line of frame {f}", _NTU_BODY_FIELDS)
            body_id = _parse_int(toks[0], path, lineno, "bodyID")
            for k in range(1, 7):
                _parse_int(toks[k], path, lineno, _NTU_BODY_NAMES[k])
            _parse_float(toks[7], path, lineno, "leanX")
            _parse_float(toks[8], path, lineno, "leanY")
            _parse_int(toks[9], path, lineno, "trackingState")
            if body_id in seen:
                raise MalformedInputError(f"{path}:{lineno}: bodyID {body_id} appears twice in frame {f}")
            seen.add(body_id)
            n_joints, jlineno = cur.count(f"joint count of body {b} in frame {f}", 0, None)
            if n_joints != N_JOINTS:
                raise MalformedInputError(
                    f"{path}:{jlineno}: joint count: expected {N_JOINTS} (Kinect V2), got {n_joints}"
                )
            joint_lines: list[tuple[int, str]] = []
            for j in range(N_JOINTS):
                line = cur.line()
                if line is None:
                    raise MalformedInputError(
                        f"{path}:{cur.lineno + 1}: unexpected end of file: expected joint {j} "
                        f"({KINECT_JOINTS[j]}) of body {b} in frame {f}"
                    )
                joint_lines.append((cur.lineno, line))
            pos, states = _ntu_joints(path, joint_lines, b, f)
            rec = bodies.setdefault(body_id, ([], [], []))
            rec[0].append(f)
            rec[1].append(pos)
            rec[2].append(states)
    while (line := cur.line()) is not None:
        if line.strip():
            raise MalformedInputError(
                f"{path}:{cur.lineno}: trailing data after the last of {n_frames} frames (wrong frame count?)"
            )
    return bodies, n_frames


def _ntu_joints(path: Path, lines: list[tuple[int, str]], b: int, f: int) -> tuple[np.ndarray, np.ndarray]:
    """Positions (75,) and tracking states (25,) of one body's 25 joint lines."""
    text = " ".join(line for _, line in lines)
    if not text.translate(_NTU_PLAIN_CHARS):  # plain numbers only: all 25 lines at once
        toks = text.split()
        if len(toks) == N_JOINTS * _NTU_JOINT_FIELDS and _STATE_TOKENS.issuperset(toks[11::12]):
            if all(len(line.split()) == _NTU_JOINT_FIELDS for _, line in lines):
                try:  # within these characters, float() accepts exactly the plain numbers
                    vals = np.array(toks, dtype=np.float64).reshape(N_JOINTS, _NTU_JOINT_FIELDS)
                except ValueError:
                    vals = None
                if vals is not None and np.isfinite(vals).all():
                    return vals[:, :3].ravel(), vals[:, 11].astype(np.int8)
    pos: list[float] = []  # line by line, naming the first bad field
    states: list[int] = []
    for j, (jl, line) in enumerate(lines):
        jt = line.split()
        if len(jt) != _NTU_JOINT_FIELDS:
            raise MalformedInputError(
                f"{path}:{jl}: joint {j} ({KINECT_JOINTS[j]}) of body {b} in frame {f}: expected "
                f"{_NTU_JOINT_FIELDS} values, got {len(jt)}"
            )
        vals_j = [_parse_float(jt[k], path, jl, _NTU_JOINT_NAMES[k]) for k in range(11)]
        state = _parse_int(jt[11], path, jl, "trackingState")
        if state not in (0, 1, 2):
            raise MalformedInputError(f"{path}:{jl}: trackingState: expected 0, 1 or 2, got {state}")
        pos += vals_j[:3]
        states.append(state)
    return np.array(pos, dtype=np.float64), np.array(states, dtype=np.int8)


def _ntu_sequence(
    path: Path, bodies: _Bodies, n_frames: int, min_tracking_state: int, body: int | None
) -> SkeletonSequence:
    if body is not None:
        if body not in bodies:
            raise MalformedInputError(f"{path}: bodyID {body} not in the file; bodies: {sorted(bodies)}")
        chosen = body
    elif not bodies:
        _log.info("%s: no body in any of %d frames", path, n_frames)
        return SkeletonSequence.empty()
    else:
        chosen = _pick_body(bodies, min_tracking_state)
        if len(bodies) > 1:
            _log.info("%s: %d bodies, keeping bodyID %d", path, len(bodies), chosen)
    frames, pos, states = bodies[chosen]
    t = np.asarray(frames, dtype=np.float64) / KINECT_FPS
    xyz = np.asarray(pos, dtype=np.float64).reshape(len(frames), N_JOINTS, 3)
    tracked = np.asarray(states, dtype=np.int64).reshape(len(frames), N_JOINTS) >= min_tracking_state
    return SkeletonSequence(t, xyz, tracked)


def _pick_body(bodies: _Bodies, min_state: int) -> int:
    best_key: tuple[int, float, int] | None = None
    best_id = next(iter(bodies))
    for order, (body_id, (frames, pos, states)) in enumerate(bodies.items()):
        st = np.asarray(states) >= min_state
        n_tracked = int(st.sum())
        xyz = np.asarray(pos, dtype=np.float64).reshape(len(frames), N_JOINTS, 3)
        motion = 0.0
        for j in range(N_JOINTS):
            sel = xyz[st[:, j], j]
            if sel.shape[0] > 1:
                motion += float(np.sqrt(sel.var(axis=0).sum()))
        key = (n_tracked, motion, -order)
        if best_key is None or key > best_key:
            best_key, best_id = key, body_id
    return best_id


def write_ntu_skeleton(path: str | Path, seq: SkeletonSequence, *, body_id: int = 72057594037927936) -> Path:
    """Write one body as an NTU RGB+D ``.skeleton`` text file (for tests and exchange).

    NTU files have no timestamps: frame ``f`` is written at ``round((t - t[0]) * 30)``, and the frames in
    between (dropped frames) get a body count of 0. Tracked joints get trackingState 2, untracked ones 0 with
    zero coordinates; depth/colour coordinates and orientations are not known and written as 0 (orientation
    ``1 0 0 0``).

    Args:
        path: Output file.
        seq: The sequence; its timestamps must lie on a 30 Hz grid (within 1 ms).
        body_id: The bodyID to write.

    Returns:
        The path written.

    Raises:
        MalformedInputError: Timestamps off the 30 Hz grid.
    """
    path = Path(path)
    if len(seq):
        rel = (seq.t - seq.t[0]) * KINECT_FPS
        idx = np.rint(rel).astype(np.int64)
        off = np.abs(rel - idx) / KINECT_FPS > _NTU_GRID_TOL
        if off.any():
            i = int(np.flatnonzero(off)[0])
            raise MalformedInputError(
                f"SkeletonSequence.t: frame {i} (t={seq.t[i]:.6g} s) is not on the 30 Hz grid of NTU files"
            )
        n_frames = int(idx[-1]) + 1
    else:
        idx = np.zeros(0, dtype=np.int64)
        n_frames = 0
    slot = np.full(n_frames, -1, dtype=np.int64)
    slot[idx] = np.arange(len(seq))
    out = [str(n_frames)]
    for f in range(n_frames):
        i = int(slot[f])
        if i < 0:
            out.append("0")
            continue
        out.append("1")
        out.append(f"{body_id} 0 0 0 0 0 0 0 0 2")
        out.append(str(N_JOINTS))
        for j in range(N_JOINTS):
            if seq.tracked[i, j]:
                x, y, z = seq.xyz[i, j].tolist()
                out.append(f"{x!r} {y!r} {z!r} 0 0 0 0 1 0 0 0 2")
            else:
                out.append("0 0 0 0 0 0 0 1 0 0 0 0")
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, "\n".join(out) + "\n")
    return path
