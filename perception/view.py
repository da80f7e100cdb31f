"""Rerun view of perception: skeleton and head-hands triangle in 3D, face crop and scores, body states, mood.

``rerun`` is imported only when a view is made. Entity paths and the layout: ``docs/live_and_view.md``.
"""

from __future__ import annotations

import logging
import os
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from perception.errors import PerceptionError
from perception.thesis import BODY_STATES, FER_CLASSES, KINECT_BONES, KINECT_JOINTS

if TYPE_CHECKING:
    from perception.estimator import MoodEstimate
    from perception.streams.face import FaceSequence
    from perception.streams.skeleton import SkeletonSequence

__all__ = [
    "APPLICATION_ID",
    "BODY",
    "BODY_STATE",
    "FACE_CROP",
    "FACE_SCORES",
    "KINECT_BONES",
    "LOG",
    "MOOD",
    "P_POSITIVE",
    "SKELETON",
    "TIMELINE",
    "TRUE_MOOD",
    "VITERBI",
    "PerceptionView",
    "blueprint",
    "log_estimate",
    "log_face_frames",
    "log_skeleton",
    "log_skeleton_frame",
    "log_steps",
    "log_text",
    "log_viterbi",
]

_log = logging.getLogger(__name__)

APPLICATION_ID = "seamless_sim_perception"
TIMELINE = "time"  # a duration timeline [s] on the recording's (or session's) clock
ROOT = "perception"
BODY = f"{ROOT}/body"  # the 3D space: Kinect camera frame (x to the sensor's left, y up, z away), metres
SKELETON = f"{BODY}/skeleton"  # .../joints (points), .../bones (lines), .../triangle, .../centroid
BODY_STATE = f"{ROOT}/state"  # the body state A..J per 100 ms step (a state lane)
FACE_CROP = f"{ROOT}/face/crop"  # the 48x48 grey crop the CNN saw
FACE_SCORES = f"{ROOT}/face/scores"  # its 7 FER class scores (a bar chart)
MOOD = f"{ROOT}/mood"
P_POSITIVE = f"{MOOD}/p_positive"  # filtered P(positive | data so far)
VITERBI = f"{MOOD}/viterbi"  # the Viterbi path, 1 = positive
TRUE_MOOD = f"{MOOD}/true"  # the true mood where it is known, 1 = positive
LOG = f"{ROOT}/log"  # text: source, summary, live counters

_TRIANGLE = tuple(KINECT_JOINTS.index(n) for n in ("Head", "HandLeft", "HandRight"))
_SPINE_MID = KINECT_JOINTS.index("SpineMid")
_JOINT_COLOUR = (240, 190, 140)
_TRIANGLE_COLOUR = (250, 200, 40)
_COLOURS = {P_POSITIVE: (140, 80, 200), VITERBI: (90, 90, 90), TRUE_MOOD: (40, 170, 70)}
_NAMES = {
    P_POSITIVE: "filtered P(positive)",
    VITERBI: "Viterbi (1 = positive)",
    TRUE_MOOD: "true mood (1 = positive)",
}
_NO_DATA = "no data"


def _rr() -> Any:
    import rerun as rr  # optional dependency: imported only when a view is made

    return rr


def blueprint() -> Any:
    """The layout: the 3D skeleton left; face crop and scores, body-state lane and mood plot right."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                origin=BODY,
                name="skeleton and head-hands triangle",
                # From beside and above the sensor, towards where a person stands (2-3 m in front of it).
                eye_controls=rrb.EyeControls3D(
                    position=(1.2, 0.6, -0.1), look_target=(0.0, -0.25, 2.4), eye_up=(0.0, 1.0, 0.0)
                ),  # fmt: skip
            ),
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.Spatial2DView(origin=FACE_CROP, name="face crop"),
                    rrb.BarChartView(
                        origin=FACE_SCORES,
                        name="face scores: " + ", ".join(f"{i} {c}" for i, c in enumerate(FER_CLASSES)),
                    ),
                    column_shares=[1, 2],
                ),
                rrb.StateTimelineView(origin=BODY_STATE, name="body state per 100 ms"),
                rrb.TimeSeriesView(origin=MOOD, name="mood", axis_y=rrb.ScalarAxis(range=(-0.05, 1.05))),
                rrb.TextLogView(origin=LOG, name="log"),
                row_shares=[3, 1, 3, 1],
            ),
            column_shares=[2, 3],
        ),
        collapse_panels=True,
    )


def _static(rec: Any) -> None:
    rr = _rr()
    rec.log(BODY, rr.ViewCoordinates.LUF, static=True)  # Kinect camera frame: x left, y up, z forward
    for path, colour in _COLOURS.items():
        rec.log(path, rr.SeriesLines(colors=[colour], names=_NAMES[path], widths=2.0), static=True)


class PerceptionView:
    """A rerun recording of perception, written to an ``.rrd`` file and/or shown in a spawned viewer.

    The file is written under a temporary name next to ``path`` and renamed onto it by :meth:`close`, so a
    reader never sees half a recording under the final name.

    Args:
        path: ``.rrd`` file to write, or None.
        spawn: Also start a rerun viewer (the ``rerun`` command of the installed rerun-sdk) and stream to it.
        port: The spawned viewer's gRPC port on this machine.
        application_id: Rerun application id.
        recording_id: Rerun recording id (None: a random one).

    Raises:
        ValueError: Neither ``path`` nor ``spawn``.
        PerceptionError: ``spawn`` but no rerun viewer can be found.
    """

    def __init__(self, path: str | Path | None = None, *, spawn: bool = False, port: int = 9876,
                 application_id: str = APPLICATION_ID, recording_id: str | None = None) -> None:  # fmt: skip
        if path is None and not spawn:
            raise ValueError("a view needs an .rrd path, spawn=True, or both")
        rr = _rr()
        self.path = None if path is None else Path(path)
        self._tmp = None
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        self.closed = False
        bp = blueprint()
        if self.path is not None:
            self._tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        if spawn:
            # The viewer of the installed rerun-sdk: next to this interpreter (a venv that is not activated
            # has no rerun on PATH), else on PATH.
            exe = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
            try:
                rr.spawn(port=port, connect=False, executable_path=exe, recording=self.rec)
            except RuntimeError as exc:  # no viewer executable
                raise PerceptionError(
                    f"cannot start the rerun viewer: {str(exc).strip().splitlines()[0]}"
                ) from None
            sinks = [rr.GrpcSink(f"rerun+http://127.0.0.1:{port}/proxy")]
            if self._tmp is not None:
                sinks.append(rr.FileSink(str(self._tmp)))
            self.rec.set_sinks(*sinks, default_blueprint=bp)
        else:
            assert self._tmp is not None
            self.rec.save(str(self._tmp), default_blueprint=bp)
        _static(self.rec)

    def close(self, *, keep: bool = True) -> Path | None:
        """Flush and close (once); rename the file onto ``path`` (``keep=False``: remove it); the path.

        A spawned viewer that cannot be reached (it failed to start, or was closed) is reported in the log;
        the file is still finished.
        """
        if self.closed:
            return self.path if keep and self.path is not None and self.path.exists() else None
        self.closed = True
        try:
            self.rec.flush()
        except RuntimeError as exc:  # rerun: "gRPC has been unable to connect ..."
            _log.warning("rerun viewer not reached: %s", " ".join(str(exc).split())[:200])
        self.rec.disconnect()
        if self._tmp is None:
            return None
        if keep and self._tmp.exists():
            os.replace(self._tmp, self.path)  # type: ignore[arg-type]
            return self.path
        self._tmp.unlink(missing_ok=True)
        return None

    def __enter__(self) -> PerceptionView:
        return self

    def __exit__(self, exc_type: object, *rest: object) -> None:
        self.close(keep=exc_type is None)


# ------------------------------------------------------------------------------------------- skeleton
def _skeleton_parts(xyz: np.ndarray, tracked: np.ndarray) -> dict[str, Any]:
    """Archetypes of one frame: joints, bones, head-hands triangle and its centroid (tracked joints only)."""
    rr = _rr()
    parts: dict[str, Any] = {
        "joints": rr.Points3D(xyz[tracked], radii=0.025, colors=[_JOINT_COLOUR]),
        "bones": rr.LineStrips3D(
            [xyz[[a, b]] for a, b in KINECT_BONES if tracked[a] and tracked[b]],
            radii=0.012,
            colors=[_JOINT_COLOUR],
        ),  # fmt: skip
    }
    if tracked[list(_TRIANGLE)].all():
        tri = xyz[list(_TRIANGLE)]
        parts["triangle"] = rr.LineStrips3D(
            [np.vstack([tri, tri[:1]])], radii=0.01, colors=[_TRIANGLE_COLOUR]
        )
        pts = [tri.mean(axis=0)]
        if tracked[_SPINE_MID]:
            pts.append(xyz[_SPINE_MID])  # the reference point of the centroid offsets (dx, dy, dz)
        colours = [_TRIANGLE_COLOUR, (60, 160, 230)][: len(pts)]
        parts["centroid"] = rr.Points3D(pts, radii=0.03, colors=colours,
                                        labels=["centroid", "SpineMid"][: len(pts)])  # fmt: skip
    else:
        parts["triangle"] = rr.Clear(recursive=False)
        parts["centroid"] = rr.Clear(recursive=False)
    return parts


def log_skeleton_frame(
    rec: Any, t: float, xyz: np.ndarray, tracked: np.ndarray, *, path: str = SKELETON
) -> None:
    """One skeleton frame: xyz (25, 3) [m] (any frame, e.g. the world), tracked (25,), at time t [s]."""
    rec.set_time(TIMELINE, duration=float(t))
    xyz = np.nan_to_num(np.asarray(xyz, dtype=np.float64))
    tracked = np.asarray(tracked, dtype=bool)
    for name, part in _skeleton_parts(xyz, tracked).items():
        rec.log(f"{path}/{name}", part)


def log_skeleton(rec: Any, seq: SkeletonSequence, *, stride: int = 1, path: str = SKELETON) -> None:
    """Every ``stride``-th frame of a skeleton sequence (Kinect camera frame)."""
    for i in range(0, len(seq), max(int(stride), 1)):
        log_skeleton_frame(rec, float(seq.t[i]), seq.xyz[i], seq.tracked[i], path=path)


# ----------------------------------------------------------------------------------------------- face
def log_face_frames(rec: Any, faces: FaceSequence, *, scores: bool = True) -> None:
    """The detected frames of a face stream: the crop (where it has images) and, if ``scores``, its scores."""
    rr = _rr()
    for i in np.flatnonzero(faces.detected):
        rec.set_time(TIMELINE, duration=float(faces.t[i]))
        if faces.images is not None:
            rec.log(FACE_CROP, rr.Image(faces.images[i]))
        if scores and faces.scores is not None:
            rec.log(FACE_SCORES, rr.BarChart(faces.scores[i]))


# ---------------------------------------------------------------------------------------------- steps
def _series(rec: Any, path: str, t: np.ndarray, values: np.ndarray) -> None:
    rr = _rr()
    if len(t):
        rec.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                         columns=rr.Scalars.columns(scalars=np.asarray(values, float)))  # fmt: skip


def log_steps(rec: Any, est: MoodEstimate, *, truth: Sequence[int] | np.ndarray | None = None,
              face_scores: bool = False) -> None:  # fmt: skip
    """Per 100 ms step: body state, P(positive), the Viterbi path (if ``est.path``), the true mood (if given).

    Args:
        rec: The recording.
        est: Steps of a :class:`~perception.estimator.MoodEstimate`.
        truth: True mood per step (0 positive, 1 negative), same length, or None.
        face_scores: Also log each step's face scores (the rows the mood model used) as the bar chart.
    """
    rr = _rr()
    n = len(est)
    if n == 0:
        return
    t = np.asarray(est.t, dtype=np.float64)
    letters = [BODY_STATES[s] if s >= 0 else _NO_DATA for s in est.states.tolist()]
    rec.send_columns(BODY_STATE, indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                     columns=rr.StateChange.columns(state=letters))  # fmt: skip
    _series(rec, P_POSITIVE, t, est.p_positive)
    if est.path is not None:
        log_viterbi(rec, t, est.path)
    if truth is not None:
        truth = np.asarray(truth)
        if truth.shape != (n,):
            raise ValueError(f"truth: expected shape ({n},), got {truth.shape}")
        _series(rec, TRUE_MOOD, t, 1.0 - truth)
    if face_scores:
        for i in np.flatnonzero(est.face.any(axis=1)):
            rec.set_time(TIMELINE, duration=float(t[i]))
            rec.log(FACE_SCORES, rr.BarChart(est.face[i]))


def log_viterbi(rec: Any, t: np.ndarray, path: np.ndarray) -> None:
    """The Viterbi path (N,) (0 positive, 1 negative) at step times t (N,) [s], plotted as 1 = positive."""
    _series(rec, VITERBI, np.asarray(t, dtype=np.float64), 1.0 - np.asarray(path, dtype=np.float64))


def log_text(rec: Any, t: float, text: str) -> None:
    """A line in the view's log at time t [s]."""
    rec.set_time(TIMELINE, duration=float(t))
    rec.log(LOG, _rr().TextLog(text))


def log_estimate(rec: Any, est: MoodEstimate, *, skeleton: SkeletonSequence | None = None,
                 faces: FaceSequence | None = None, truth: Sequence[int] | np.ndarray | None = None,
                 title: str = "", stride: int = 1) -> None:  # fmt: skip
    """A whole perceived recording: skeleton, face crops, the steps (with their face scores), a title."""
    if title:
        log_text(rec, float(est.t[0]) if len(est) else 0.0, title)
    if skeleton is not None:
        log_skeleton(rec, skeleton, stride=stride)
    if faces is not None:
        log_face_frames(rec, faces, scores=False)
    log_steps(rec, est, truth=truth, face_scores=True)
