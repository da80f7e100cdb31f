"""Live perception: a camera or video and a skeleton stream, through the online estimator, step by step.

The JSON-lines skeleton protocol, the clocks and the counters are described in ``docs/live_and_view.md``.
"""

from __future__ import annotations

import json
import logging
import math
import os
import queue
import signal
import socket
import stat
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from perception.errors import MalformedInputError, PerceptionError
from perception.estimator import MoodEstimate, MoodEstimator
from perception.states import LATENCY
from perception.streams.face import FACE_SIZE, NEUTRAL_SCORES, FaceDetector, FaceSequence, to_gray
from perception.streams.skeleton import N_JOINTS, SkeletonSequence
from perception.thesis import KINECT_FPS, KINECT_JOINTS, STATE_PERIOD

if TYPE_CHECKING:
    from perception.face import FaceClassifier

__all__ = [
    "MAX_COORDINATE",
    "MAX_MESSAGE_BYTES",
    "MAX_TIME",
    "FaceChannel",
    "LiveFrame",
    "LivePerception",
    "LineSkeletonSource",
    "SkeletonChannel",
    "SkeletonMessage",
    "SkeletonStats",
    "UdpSkeletonSource",
    "VideoSource",
    "format_skeleton_message",
    "parse_address",
    "parse_skeleton_message",
    "run_live",
]

_log = logging.getLogger(__name__)

MAX_MESSAGE_BYTES = 1 << 15  # one message (datagram or line) [bytes]; 25 joints in JSON take about 1.5 kB
MAX_COORDINATE = 100.0  # |x|, |y|, |z| above this [m] is no Kinect measurement
MAX_TIME = 1e11  # |t| [s]: Unix time (1.8e9) fits with sub-microsecond resolution; beyond, precision goes
_JOINT_INDEX = {name: j for j, name in enumerate(KINECT_JOINTS)}
_STEP_EPS = 1e-6  # fraction of a step: float slack when assigning times to steps (as the estimator)


# ------------------------------------------------------------------------------------------- the protocol
@dataclass(frozen=True)
class SkeletonMessage:
    """One skeleton frame of the stream.

    Attributes:
        t: Time on the sender's clock [s].
        xyz: Joint positions (25, 3) [m], Kinect camera frame, Kinect V2 joint order; NaN where untracked.
        tracked: Tracked flags (25,), bool.
    """

    t: float
    xyz: np.ndarray
    tracked: np.ndarray


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MalformedInputError(f"{where}: expected a number, got {value!r}"[:200])
    x = float(value)
    if not math.isfinite(x):
        raise MalformedInputError(f"{where}: not finite: {value!r}")
    return x


def _point(value: Any, where: str) -> np.ndarray | None:
    if value is None:
        return None
    if not isinstance(value, list) or len(value) != 3:
        raise MalformedInputError(f"{where}: expected [x, y, z] or null, got {value!r}"[:200])
    p = np.array([_number(v, where) for v in value])
    if np.abs(p).max() > MAX_COORDINATE:
        raise MalformedInputError(f"{where}: coordinate beyond {MAX_COORDINATE:g} m: {value!r}")
    return p


def _flag(value: Any, where: str) -> bool:
    if isinstance(value, bool) or value in (0, 1):
        return bool(value)
    raise MalformedInputError(f"{where}: expected true/false (or 1/0), got {value!r}"[:200])


def _by_joint(value: Any, what: str) -> list[tuple[int, Any]]:
    """(joint index, entry) pairs of a list in Kinect order or an object keyed by joint name."""
    if isinstance(value, list):
        if len(value) != N_JOINTS:
            raise MalformedInputError(f"field {what!r}: expected {N_JOINTS} entries, got {len(value)}")
        return list(enumerate(value))
    if isinstance(value, dict):
        out = []
        for name, entry in value.items():
            j = _JOINT_INDEX.get(name)
            if j is None:
                raise MalformedInputError(
                    f"field {what!r}: unknown joint {name!r}"[:200] + f"; valid: {', '.join(KINECT_JOINTS)}"
                )
            out.append((j, entry))
        return out
    raise MalformedInputError(f"field {what!r}: expected a list in Kinect order or an object by joint name")


def parse_skeleton_message(data: bytes | str) -> SkeletonMessage:
    """Parse one message of the JSON-lines skeleton protocol.

    A message is one JSON object (one datagram, or one line of a pipe)::

        {"t": 12.345, "joints": [[x, y, z], ... 25 in Kinect V2 order ...], "tracked": [true, ...]}

    ``joints`` may instead be an object keyed by Kinect joint name (missing joints are untracked); ``null``
    for a joint marks it untracked; ``tracked`` (a list in Kinect order, or an object by name) is optional
    and defaults to "tracked wherever a position is given". Other keys are ignored.

    Args:
        data: The message, UTF-8.

    Returns:
        The frame.

    Raises:
        MalformedInputError: Not JSON, not an object, too long, or a missing or malformed field (the
            message names the field and joint).
    """
    if len(data) > MAX_MESSAGE_BYTES:
        raise MalformedInputError(f"message of {len(data)} bytes exceeds {MAX_MESSAGE_BYTES}")
    try:
        doc = json.loads(data)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
        raise MalformedInputError(f"not JSON ({exc})"[:200]) from None
    if not isinstance(doc, dict):
        raise MalformedInputError(f"expected a JSON object, got {type(doc).__name__}")
    for key in ("t", "joints"):
        if key not in doc:
            raise MalformedInputError(f"missing field {key!r}")
    t = _number(doc["t"], "field 't'")
    if abs(t) > MAX_TIME:
        raise MalformedInputError(f"field 't': beyond {MAX_TIME:g} s: {doc['t']!r}")
    xyz = np.full((N_JOINTS, 3), np.nan)
    for j, entry in _by_joint(doc["joints"], "joints"):
        p = _point(entry, f"field 'joints', joint {KINECT_JOINTS[j]}")
        if p is not None:
            xyz[j] = p
    given = np.isfinite(xyz).all(axis=1)
    tracked = given.copy()
    if doc.get("tracked") is not None:
        tracked[:] = False if isinstance(doc["tracked"], list) else given
        for j, entry in _by_joint(doc["tracked"], "tracked"):
            tracked[j] = _flag(entry, f"field 'tracked', joint {KINECT_JOINTS[j]}")
        missing = tracked & ~given
        if missing.any():
            j = int(np.flatnonzero(missing)[0])
            raise MalformedInputError(f"field 'tracked', joint {KINECT_JOINTS[j]}: tracked but no position")
    xyz[~tracked] = np.nan
    return SkeletonMessage(t, xyz, tracked)


def format_skeleton_message(t: float, xyz: np.ndarray, tracked: np.ndarray | None = None) -> bytes:
    """One protocol message (a JSON line) for a frame: t [s], xyz (25, 3) [m], tracked (25,) or None."""
    xyz = np.asarray(xyz, dtype=np.float64)
    ok = np.isfinite(xyz).all(axis=1) if tracked is None else np.asarray(tracked, dtype=bool)
    joints = [[round(float(v), 6) for v in p] if k else None for p, k in zip(xyz, ok, strict=True)]
    return (json.dumps({"t": float(t), "joints": joints}, separators=(",", ":")) + "\n").encode()


def parse_address(text: str) -> tuple[str, int]:
    """``HOST:PORT`` (``[::1]:PORT`` for IPv6) -> (host, port); port 0 picks a free one.

    Raises:
        MalformedInputError: No port, or a port outside 0..65535.
    """
    host, sep, port = text.rpartition(":")
    if not sep or not port.isascii() or not port.isdigit() or int(port) > 65535:
        raise MalformedInputError(f"{text!r}: expected HOST:PORT with a port in 0..65535")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    return host or "127.0.0.1", int(port)


# ---------------------------------------------------------------------------------------------- sources
class UdpSkeletonSource:
    """Skeleton messages as UDP datagrams (one JSON object each; several lines in one datagram are split).

    Args:
        host: Address to bind, e.g. ``127.0.0.1`` (this machine only) or ``0.0.0.0`` (every interface).
        port: Port to bind; 0 picks a free one (see :attr:`address`).
        receive_buffer: Socket receive buffer [bytes]: datagrams beyond it are lost by the kernel while
            the loop is busy (counted as gaps in the stream, not as errors).

    Raises:
        OSError: The address cannot be bound.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 0, *, receive_buffer: int = 1 << 20) -> None:
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self._sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, int(receive_buffer))
            self._sock.bind((host, int(port)))
        except OSError:
            self._sock.close()
            raise
        self._sock.setblocking(False)
        self.ended = False  # a UDP stream has no end

    @property
    def address(self) -> tuple[str, int]:
        """The bound (host, port)."""
        host, port = self._sock.getsockname()[:2]
        return str(host), int(port)

    def receive(self) -> list[bytes]:
        """Every message waiting now (never blocks)."""
        out: list[bytes] = []
        while True:
            try:
                data = self._sock.recv(MAX_MESSAGE_BYTES + 1)
            except (BlockingIOError, InterruptedError):
                return out
            out.extend(line for line in data.split(b"\n") if line.strip())

    def wait(self, timeout: float) -> None:
        """Block until a datagram is waiting or ``timeout`` [s] has passed."""
        import select

        select.select([self._sock], [], [], max(timeout, 0.0))

    def close(self) -> None:
        """Release the port."""
        self._sock.close()


class LineSkeletonSource:
    """Skeleton messages as lines of a byte stream (standard input, a pipe), read by a background thread.

    A line longer than :data:`MAX_MESSAGE_BYTES` is skipped to its end and handed on as an over-long
    message (so it is counted as malformed, and memory stays bounded).

    Args:
        stream: A binary stream, e.g. ``sys.stdin.buffer``.
    """

    def __init__(self, stream: IO[bytes]) -> None:
        self._stream = stream
        self._queue: queue.Queue[bytes | None] = queue.Queue()
        self._held: list[bytes | None] = []  # taken from the queue by wait(), handed out by receive()
        self.ended = False
        self._thread = threading.Thread(target=self._read, name="skeleton-lines", daemon=True)
        self._thread.start()

    def _read(self) -> None:
        try:
            while True:
                line = self._stream.readline(MAX_MESSAGE_BYTES + 1)
                if not line:
                    break
                if len(line) > MAX_MESSAGE_BYTES and not line.endswith(b"\n"):
                    while True:  # skip the rest of the over-long line
                        rest = self._stream.readline(MAX_MESSAGE_BYTES)
                        if not rest or rest.endswith(b"\n"):
                            break
                if line.strip():
                    self._queue.put(line)
        except (OSError, ValueError) as exc:  # the stream was closed under us
            _log.debug("skeleton stream ended: %s", exc)
        finally:
            self._queue.put(None)

    def receive(self) -> list[bytes]:
        """Every line read so far and not yet taken (never blocks)."""
        out, self._held = self._held, []
        while True:
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                break
            out.append(item)
        if out and out[-1] is None:
            self.ended = True
        return [line for line in out if line is not None]

    def wait(self, timeout: float) -> None:
        """Block until a line is waiting (or the stream ended) or ``timeout`` [s] has passed."""
        if self._held or self.ended:
            return
        try:
            self._held.append(self._queue.get(timeout=max(timeout, 0.0)))
        except queue.Empty:
            pass

    def close(self) -> None:
        """Nothing to release (the thread ends with its stream)."""


class VideoSource:
    """Frames from a camera index, a stream URL or a video file (OpenCV ``VideoCapture``).

    Times: a file's frame ``i`` is at ``i / fps`` (its own rate, or ``fps``); a camera's or a stream's frames
    carry the time they were read, on the session clock (seconds since :meth:`start`).

    Args:
        spec: ``"0"`` (camera index), ``"rtsp://..."``/``"http://..."`` (a URL) or a file path.
        fps: Frame rate [Hz] for a file whose container gives none (ignored for cameras).

    Raises:
        MalformedInputError: The file is missing or not a regular file, the source cannot be opened, or a
            file gives no frame rate and ``fps`` is None.
    """

    def __init__(self, spec: str, *, fps: float | None = None) -> None:
        # OpenCV and FFmpeg print their own lines when a source does not open; our error says it in one.
        os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")  # AV_LOG_QUIET, read when FFmpeg starts
        import cv2

        level = cv2.utils.logging.getLogLevel()
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
        try:
            self._open(cv2, str(spec), fps)
        finally:
            cv2.utils.logging.setLogLevel(level)
        self.n_read = 0  # frames read or skipped
        self.n_skipped = 0  # frames of a paced file skipped to keep up with its rate
        self._start = time.perf_counter()

    def _open(self, cv2: Any, spec: str, fps: float | None) -> None:
        if fps is not None and not (math.isfinite(fps) and fps > 0):
            raise MalformedInputError(f"fps must be a positive number, got {fps}")
        self.spec = spec
        self.is_file = not (self.spec.isascii() and self.spec.isdigit()) and "://" not in self.spec
        if self.is_file:
            path = Path(self.spec)
            try:
                mode = os.stat(path).st_mode
            except FileNotFoundError:
                raise MalformedInputError(f"{path}: no such video file") from None
            if not stat.S_ISREG(mode):  # a FIFO or device would block OpenCV's open
                raise MalformedInputError(f"{path}: a video file must be a regular file")
            self._cap = cv2.VideoCapture(str(path))
        else:
            self._cap = cv2.VideoCapture(int(self.spec) if self.spec.isdigit() else self.spec)
        if not self._cap.isOpened():
            self._cap.release()
            raise MalformedInputError(f"{self.spec}: cannot open as a camera, stream or video")
        rate = float(self._cap.get(cv2.CAP_PROP_FPS) or 0.0)
        if fps is not None:
            rate = float(fps)
        if self.is_file and not (math.isfinite(rate) and rate > 0):
            self._cap.release()
            raise MalformedInputError(f"{self.spec}: no frame rate in the container; give fps (--face-fps)")
        self.fps = rate if math.isfinite(rate) and rate > 0 else None

    def start(self, wall: float | None = None) -> None:
        """Set the session clock's zero (wall time [s] of ``time.perf_counter``; default now)."""
        self._start = time.perf_counter() if wall is None else wall

    def read(self, *, pace: bool = False) -> tuple[np.ndarray, float, float] | None:
        """The next frame, its session time [s] and its capture wall time [s]; None at the end.

        Args:
            pace: Files only: play at the file's rate: wait until the frame's time on the session clock, and
                skip frames (counted in :attr:`n_skipped`) while the caller is more than a frame behind.
        """
        if self.is_file and pace:
            assert self.fps is not None
            delay = self._start + self.n_read / self.fps - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            # Behind by more than a frame: skip (grab without decoding) as a camera would drop frames.
            while (time.perf_counter() - self._start) * self.fps - self.n_read >= 1.0:
                if not self._cap.grab():
                    return None
                self.n_read += 1
                self.n_skipped += 1
        ok, frame = self._cap.read()
        wall = time.perf_counter()
        if not ok or frame is None:
            return None
        t = self.n_read / self.fps if self.is_file else wall - self._start  # type: ignore[operator]
        self.n_read += 1
        return frame, float(t), wall

    def close(self) -> None:
        """Release the device or file."""
        self._cap.release()


# --------------------------------------------------------------------------------------------- channels
@dataclass
class SkeletonStats:
    """Counters of a skeleton stream (see ``docs/live_and_view.md``)."""

    received: int = 0
    accepted: int = 0
    malformed: int = 0
    out_of_order: int = 0
    late: int = 0
    gap_frames: int = 0
    resyncs: int = 0
    last_error: str = ""
    offset_s: float | None = None  # session time minus sender time [s]

    def as_dict(self) -> dict[str, Any]:
        """The counters by name."""
        return dict(self.__dict__)


class SkeletonChannel:
    """Parse, order and re-time a skeleton stream onto the session clock.

    The sender's clock is mapped by an offset fixed at the first message: the difference between the
    session time of its arrival and its ``t``, rounded to a whole 100 ms step (so the stream's own step
    boundaries are kept). A message whose ``t`` lies more than ``resync_after`` before the last one's (the
    sender restarted, its clock jumped back), or whose mapped time lies that much before its arrival (its
    clock runs slow, or the stream stalled), sets the offset anew. Messages mapped ahead of their arrival are
    kept as they are (a file replayed faster than real time).

    Args:
        source: A :class:`UdpSkeletonSource`, a :class:`LineSkeletonSource`, or anything with ``receive()``
            returning a list of messages (bytes) and an ``ended`` flag.
        resync_after: [s], see above; None keeps the first offset (a benchmark whose video runs faster than
            its skeleton sender).
    """

    def __init__(self, source: Any, *, resync_after: float | None = 2.0) -> None:
        self.source = source
        self.resync_after = None if resync_after is None else float(resync_after)
        self.stats = SkeletonStats()
        self.offset: float | None = None
        self._last_sender_t = -math.inf

    @property
    def ended(self) -> bool:
        """The source has no more messages (end of a pipe)."""
        return bool(getattr(self.source, "ended", False))

    def take(self, now: float, after: float) -> SkeletonSequence | None:
        """The frames received since the last call, in order, on the session clock.

        Args:
            now: Session time of arrival [s].
            after: Frames at or before this session time are late (the estimator is past them) and counted.

        Returns:
            The new frames (times strictly increasing and later than ``after``), or None if there are none.
        """
        msgs = []
        for raw in self.source.receive():
            self.stats.received += 1
            try:
                msgs.append(parse_skeleton_message(raw))
            except MalformedInputError as exc:
                self.stats.malformed += 1
                self.stats.last_error = str(exc)
        if not msgs:
            return None
        t_out: list[float] = []
        xyz_out: list[np.ndarray] = []
        tracked_out: list[np.ndarray] = []
        for m in msgs:
            r = self.resync_after
            if self.offset is None or (
                r is not None and (m.t < self._last_sender_t - r or m.t + self.offset < now - r)
            ):
                if self.offset is not None:
                    self.stats.resyncs += 1
                self.offset = round((now - m.t) / STATE_PERIOD) * STATE_PERIOD
                self.stats.offset_s = self.offset
                self._last_sender_t = -math.inf
            if m.t <= self._last_sender_t:
                self.stats.out_of_order += 1
                continue
            t_local = m.t + self.offset
            last = t_out[-1] if t_out else after
            if t_local <= last:
                self.stats.late += 1
                continue
            if math.isfinite(self._last_sender_t):
                gap = m.t - self._last_sender_t
                self.stats.gap_frames += max(int(round(gap * KINECT_FPS)) - 1, 0)
            self._last_sender_t = m.t
            t_out.append(t_local)
            xyz_out.append(m.xyz)
            tracked_out.append(m.tracked)
        if not t_out:
            return None
        self.stats.accepted += len(t_out)
        return SkeletonSequence(np.array(t_out), np.stack(xyz_out), np.stack(tracked_out))


class FaceChannel:
    """Haar detection, the 48x48 crop and the face CNN, one frame at a time.

    The Haar cascade's cost grows with the frame's pixels, so frames wider than ``detect_width`` are searched
    at that width (a 640x480 camera frame at 320x240: about a quarter of the time) and the box is scaled back;
    the crop is always cut from the full-resolution frame.

    Args:
        classifier: The face CNN.
        detector: Face detector; None builds one with the checkpoint's crop margin.
        detect_width: Widest frame searched [px]; None searches every frame at full size.
    """

    def __init__(self, classifier: FaceClassifier, detector: FaceDetector | None = None, *,
                 detect_width: int | None = 320) -> None:  # fmt: skip
        self.classifier = classifier
        if detector is None:
            detector = FaceDetector(margin=float(classifier.meta.get("crop_margin", 0.0)))
        if detect_width is not None and detect_width < 64:
            raise ValueError(f"detect_width must be >= 64 px, got {detect_width}")
        self.detector = detector
        self.detect_width = detect_width
        self.n_frames = 0
        self.n_detected = 0

    def _detect(self, gray: np.ndarray) -> tuple[int, int, int, int] | None:
        w = gray.shape[1]
        if self.detect_width is None or w <= self.detect_width:
            return self.detector.detect(gray)
        import cv2

        scale = w / self.detect_width
        small = cv2.resize(
            gray, (self.detect_width, round(gray.shape[0] / scale)), interpolation=cv2.INTER_AREA
        )
        box = self.detector.detect(small)
        if box is None:
            return None
        x, y, bw, bh = (round(v * scale) for v in box)
        return x, y, min(bw, w - x), min(bh, gray.shape[0] - y)

    def process(self, frame: np.ndarray, t: float) -> FaceSequence:
        """One frame (H, W) grey or (H, W, 3) BGR uint8 at session time t [s] -> a one-frame face sequence."""
        gray = to_gray(frame)
        box = self._detect(gray)
        self.n_frames += 1
        if box is None:
            return FaceSequence(
                t=np.array([t]), images=np.zeros((1, FACE_SIZE, FACE_SIZE), np.uint8),
                scores=NEUTRAL_SCORES[None].copy(), detected=np.array([False]),
                boxes=np.full((1, 4), -1, np.int32),
            )  # fmt: skip
        self.n_detected += 1
        crop = self.detector.crop(gray, box)
        scores = self.classifier.predict_proba(crop[None])
        return FaceSequence(t=np.array([t]), images=crop[None], scores=scores, detected=np.array([True]),
                            boxes=np.array([box], np.int32))  # fmt: skip


# ------------------------------------------------------------------------------------------------- loop
@dataclass(frozen=True)
class LiveFrame:
    """What one call of :meth:`LivePerception.push` or :meth:`LivePerception.poll` produced.

    Attributes:
        now: Session time of the call [s].
        faces: The face frame processed in this call, or None.
        skeleton: Skeleton frames (real ones) taken in this call, or None.
        steps: The 100 ms steps that became final (possibly none).
    """

    now: float
    faces: FaceSequence | None
    skeleton: SkeletonSequence | None
    steps: MoodEstimate


def _percentiles(values: Sequence[float]) -> dict[str, float | None]:
    if not values:
        return {"p50": None, "p95": None, "max": None, "n": 0}
    a = np.asarray(values)
    return {"p50": float(np.percentile(a, 50)), "p95": float(np.percentile(a, 95)), "max": float(a.max()),
            "n": int(a.size)}  # fmt: skip


@dataclass
class _Timing:
    frame_s: list[float] = field(default_factory=list)  # capture -> frame fully processed [s]
    mood_s: list[float] = field(default_factory=list)  # last evidence of a step -> its mood [s]
    evidence_wall: dict[int, float] = field(default_factory=dict)  # step -> wall time of its last evidence


class LivePerception:
    """The online estimator fed by a face channel and/or a skeleton channel, on one session clock.

    The 100 ms steps are driven by the skeleton stream. Without one (or while it is silent for
    ``fill_after`` seconds) frames with no tracked joint fill the stream, so that the face alone still moves
    the steps on; real frames that arrive after such filler are counted as late. Without a skeleton stream
    the filler runs :data:`perception.states.LATENCY` ahead of the session clock (no body state waits for
    it), so each step's mood is final when the step ends.

    Args:
        estimator: The estimator (its ``t0`` should be 0: the session clock starts at 0).
        faces: The face channel, or None (body only).
        body: The skeleton channel, or None (face only).
        fill_after: [s] silence of the skeleton channel after which filler frames move the steps on; None
            never fills while a skeleton channel is given (a step waits for its data).
        on_update: Called with each :class:`LiveFrame` that holds a face frame, skeleton frames or new steps
            (e.g. a view, a status line).
    """

    def __init__(
        self,
        estimator: MoodEstimator,
        *,
        faces: FaceChannel | None = None,
        body: SkeletonChannel | None = None,
        fill_after: float | None = 0.5,
        on_update: Callable[[LiveFrame], None] | None = None,
    ) -> None:
        if faces is None and body is None:
            raise PerceptionError("live perception needs a face channel, a skeleton channel or both")
        self.estimator = estimator
        self.faces = faces
        self.body = body
        self.fill_after = 0.0 if body is None else fill_after
        # Face only: no body state needs the tracker's look-ahead, so the filler runs that far ahead and
        # a step's mood is final as soon as the step has ended.
        self._lead = LATENCY if body is None else 0.0
        self._last_face_t = -math.inf
        self.on_update = on_update
        self.timing = _Timing()
        self.filler_frames = 0
        self._last_t = -math.inf  # last skeleton time pushed (real or filler)
        self._t0 = 0.0 if estimator.t0 is None else float(estimator.t0)
        self.n_steps = 0

    def _step_of(self, t: float) -> int:
        return int(math.floor((t - self._t0) / STATE_PERIOD + _STEP_EPS))

    def _mark(self, t: float, wall: float) -> None:
        step = self._step_of(t)
        ev = self.timing.evidence_wall
        ev[step] = max(ev.get(step, wall), wall)

    def push(self, frame: np.ndarray, t: float, wall: float | None = None) -> LiveFrame:
        """A video frame at session time t [s], captured at wall time ``wall`` (``time.perf_counter``)."""
        if self.faces is None:
            raise PerceptionError("this live session has no face channel")
        wall = time.perf_counter() if wall is None else wall
        faces = self.faces.process(frame, t)
        self._last_face_t = t
        self._mark(t, wall)
        out = self._advance(t, faces, wall)
        self.timing.frame_s.append(time.perf_counter() - wall)
        return out

    def poll(self, now: float) -> LiveFrame:
        """Take the skeleton stream's new frames (and filler) at session time ``now`` [s]."""
        return self._advance(now, None, time.perf_counter())

    def _advance(self, now: float, faces: FaceSequence | None, wall: float) -> LiveFrame:
        real = None
        if self.body is not None:
            # Frames mapped before the session's start are late too: the offset is rounded to a whole step,
            # so the first messages of a sender that started before the session can land before t0.
            real = self.body.take(now, max(self._last_t, math.nextafter(self._t0, -math.inf)))
            if real is not None:
                for tk in np.unique(np.floor((real.t - self._t0) / STATE_PERIOD + _STEP_EPS)):
                    self._mark(self._t0 + (float(tk) + 0.5) * STATE_PERIOD, wall)
        chunk = real
        filler = self._filler(now, real)
        if filler is not None:
            chunk = filler if real is None else SkeletonSequence.concatenate([real, filler])
        if chunk is not None:
            self._last_t = float(chunk.t[-1])
        steps = self.estimator.push(chunk, faces)
        return self._emitted(LiveFrame(now, faces, real, steps))

    def _filler(self, now: float, real: SkeletonSequence | None) -> SkeletonSequence | None:
        """Untracked frames on a 30 Hz grid up to ``now - fill_after`` after the last frame pushed."""
        if self.fill_after is None:
            return None
        last = float(real.t[-1]) if real is not None else self._last_t
        until = now - self.fill_after + self._lead
        if until <= last:
            return None
        base = last if math.isfinite(last) else self._t0 - 1.0 / KINECT_FPS  # the grid starts at t0
        n = int(math.floor((until - base) * KINECT_FPS + 1e-9))
        if n <= 0:
            return None
        t = base + (1 + np.arange(n)) / KINECT_FPS
        self.filler_frames += n
        return SkeletonSequence(t, np.full((n, N_JOINTS, 3), np.nan), np.zeros((n, N_JOINTS), bool))

    def _emitted(self, frame: LiveFrame) -> LiveFrame:
        n = len(frame.steps)
        if n:
            done = time.perf_counter()
            ev = self.timing.evidence_wall
            for tk in frame.steps.t:
                w = ev.pop(self._step_of(float(tk) + STATE_PERIOD / 2), None)
                if w is not None:
                    self.timing.mood_s.append(done - w)
            self.n_steps += n
        if self.on_update is not None and (n or frame.faces is not None or frame.skeleton is not None):
            self.on_update(frame)
        return frame

    def finish(self) -> LiveFrame:
        """End of the session: the steps still waiting for later data (up to the last frame's step)."""
        if self.body is None and math.isfinite(self._last_face_t):
            # Face only: the filler already runs ahead; move it just past the end of the last frame's step
            # (one grid frame more), which makes exactly that step final, and no later one.
            end = self._t0 + (self._step_of(self._last_face_t) + 1) * STATE_PERIOD
            return self._advance(end + 1.0 / KINECT_FPS, None, time.perf_counter())
        steps = self.estimator.flush()
        return self._emitted(LiveFrame(self._last_t, None, None, steps))

    def stats(self) -> dict[str, Any]:
        """Counters and timings: frames, faces, skeleton stream, filler, latency percentiles [s]."""
        out: dict[str, Any] = {"steps": self.n_steps, "filler_frames": self.filler_frames}
        if self.faces is not None:
            out["frames"] = self.faces.n_frames
            out["faces_detected"] = self.faces.n_detected
        if self.body is not None:
            out["skeleton"] = self.body.stats.as_dict()
        out["frame_processing_s"] = _percentiles(self.timing.frame_s)
        out["evidence_to_mood_s"] = _percentiles(self.timing.mood_s)
        return out


@contextmanager
def _sigint_sets(flag: threading.Event) -> Iterator[None]:
    """While inside, Ctrl-C (SIGINT) sets ``flag`` instead of raising, so a session stops between frames."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, lambda signum, frame: flag.set())
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def run_live(
    live: LivePerception,
    video: VideoSource | None = None,
    *,
    pace: bool = True,
    duration: float | None = None,
    stop: threading.Event | None = None,
    poll_interval: float = 0.01,
    on_frame: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Run a live session until the video ends, the pipe ends, ``duration`` passes, ``stop`` is set or Ctrl-C.

    Ctrl-C (in the main thread) ends the session after the frame in hand, as a normal end: the steps still
    waiting are flushed and ``interrupted`` is True in the result.

    Args:
        live: The session.
        video: The camera/stream/file, or None (skeleton stream only).
        pace: Video files: play at the file's own rate (False: as fast as possible, e.g. for benchmarks).
        duration: Stop after this much session time [s] (None: no limit).
        stop: Set it (from another thread) to stop.
        poll_interval: Skeleton-only sessions: longest wait between polls [s].
        on_frame: Called after each video frame with the number of frames read so far.

    Returns:
        ``{"wall_s", "session_s", "fps", "interrupted", **live.stats()}``; the steps went to
        ``live.on_update``
        and remain in ``live.estimator.history()``.
    """
    start = time.perf_counter()
    if video is not None:
        video.start(start)
    now = 0.0
    interrupted = threading.Event()
    with _sigint_sets(interrupted):
        while not (interrupted.is_set() or (stop is not None and stop.is_set())):
            if video is not None:
                got = video.read(pace=pace)
                if got is None:
                    break
                frame, now, wall = got
                if duration is not None and now > duration:
                    break
                live.push(frame, now, wall)
                if on_frame is not None:
                    on_frame(video.n_read)
            else:
                now = time.perf_counter() - start
                if duration is not None and now > duration:
                    break
                live.poll(now)
                if live.body is not None and live.body.ended:
                    break
                wait = getattr(live.body.source, "wait", None) if live.body is not None else None
                if wait is not None:
                    wait(poll_interval)
                else:
                    time.sleep(poll_interval)
    if live.body is not None and video is not None:
        live.poll(now)  # the stream's last frames
    live.finish()
    wall = time.perf_counter() - start
    frames = video.n_read - video.n_skipped if video is not None else 0
    out = {"wall_s": wall, "session_s": now, "fps": frames / wall if wall > 0 and frames else None,
           "interrupted": interrupted.is_set(), **live.stats()}  # fmt: skip
    if video is not None:
        out["video_frames_skipped"] = video.n_skipped
    return out
