"""The ten body states of thesis Table 3-10 (A..J), one every 100 ms, from LMA features (Eq. 3-1..3-4).

A valid step is *mobile* when its hand ``motion`` reaches :data:`MOTION_SPEED_MIN` (a gate the thesis leaves
open, calibrated on real Kinect V2 recordings), then split by direction change and speed (A..D), else by hand
distance and height (E..J); steps without usable data get label ``-1``. :func:`body_states` labels a whole
recording, :class:`BodyStateTracker` the same labels online. The state table, the gate's calibration and the
boundary rules are in ``docs/perception.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from perception.lma import (
    CONTEXT_FRAMES,
    FEATURE_FPS,
    FRAMES_PER_STEP,
    MAX_GAP,
    REFERENCE_JOINT,
    LMAFeatures,
    features_of_joints,
    features_of_joints_many,
    kinect_feature_joints,
    lma_features,
    step_grid,
)
from perception.streams.skeleton import SkeletonSequence
from perception.thesis import (
    BODY_STATE_TABLE,
    BODY_STATES,
    DIRECTION_CHANGE_HIGH,
    HAND_SPEED_HIGH,
    L2_CLOSED_MAX,
    RAISED_DY_MIN,
    STATE_PERIOD,
    BodyStateRule,
)

__all__ = [
    "INVALID",
    "LATENCY",
    "MOTION_SPEED_MIN",
    "BodyStateTracker",
    "BodyStates",
    "body_states",
    "classify",
]

# [m/s] hands moving (mobile) if the median hand-motion speed reaches this (calibrated on real recordings)
MOTION_SPEED_MIN = 0.18
INVALID = -1  # label of a step without usable data
# Online delay: a step is final once data reaches its last window frame plus an interpolation gap.
LATENCY = (CONTEXT_FRAMES - FRAMES_PER_STEP // 2) / FEATURE_FPS + MAX_GAP


@dataclass(frozen=True)
class BodyStates:
    """Body states per 100 ms step.

    Attributes:
        t: Step start times, shape (N,), [s]; step ``n`` covers ``[t[n], t[n] + 0.1)``.
        labels: State per step, shape (N,), int64: 0..9 for A..J, :data:`INVALID` (-1) without usable data.
        valid: ``labels >= 0``, shape (N,), bool.
        mobile: Hands moving (states A-D), shape (N,), bool (False where invalid).
        features: The LMA features the labels come from.
    """

    t: np.ndarray
    labels: np.ndarray
    valid: np.ndarray
    mobile: np.ndarray
    features: LMAFeatures

    def __post_init__(self) -> None:
        kinds = (("t", np.float64), ("labels", np.int64), ("valid", np.bool_), ("mobile", np.bool_))
        for name, dtype in kinds:
            a = np.array(getattr(self, name), dtype=dtype, copy=True)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def letters(self) -> str:
        """The labels as a string of letters A..J, ``-`` for invalid steps."""
        return "".join(BODY_STATES[i] if i >= 0 else "-" for i in self.labels.tolist())

    @staticmethod
    def concatenate(parts: list[BodyStates]) -> BodyStates:
        """Join consecutive results (e.g. the tracker's outputs) in time order."""
        parts = [p for p in parts if len(p)]
        if not parts:
            return _empty_states()
        names = ("t", "valid", *LMAFeatures.names())
        feats = LMAFeatures(**{n: np.concatenate([getattr(p.features, n) for p in parts]) for n in names})
        return BodyStates(
            t=np.concatenate([p.t for p in parts]),
            labels=np.concatenate([p.labels for p in parts]),
            valid=np.concatenate([p.valid for p in parts]),
            mobile=np.concatenate([p.mobile for p in parts]),
            features=feats,
        )


def classify(
    features: LMAFeatures,
    *,
    motion_min: float = MOTION_SPEED_MIN,
    table: Sequence[BodyStateRule] = BODY_STATE_TABLE,
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 3-1..3-4 and Table 3-10 on per-step features: each valid step gets the state whose condition it meets.

    Args:
        features: LMA features, N steps.
        motion_min: Hands-moving gate on :attr:`LMAFeatures.motion` [m/s] (default
            :data:`MOTION_SPEED_MIN`; other values are for calibration studies).
        table: The states (default :data:`perception.thesis.BODY_STATE_TABLE`); a table that
            :func:`perception.thesis.check_body_state_table` accepts gives every valid step one state.

    Returns:
        ``(labels, mobile)``: labels (N,) int64, indices of ``table`` or :data:`INVALID`, and the mobile
        flags (N,) bool.
    """
    met, ok = _conditions(features, motion_min)
    labels = np.full(ok.shape, INVALID, dtype=np.int64)
    for index, rule in enumerate(table):
        match = ok.copy()
        for feature, value in rule.condition.items():
            match &= met[feature][value]
        labels[match] = index
    return labels, met["motion"]["mobile"] & ok


def _conditions(features: LMAFeatures, motion_min: float) -> tuple[dict[str, dict[str, np.ndarray]], np.ndarray]:
    """Each condition value of ``BODY_STATE_CONDITIONS`` per step (N,) bool, and the steps with usable data."""
    f = features
    ok = f.valid.copy()
    with np.errstate(invalid="ignore"):
        mobile = ok & (f.motion >= motion_min)
        high_dc = f.direction_change >= DIRECTION_CHANGE_HIGH
        high_v = f.speed >= HAND_SPEED_HIGH
        raised = f.dy >= RAISED_DY_MIN
        closed = f.l2 <= L2_CLOSED_MAX
        opened = ~closed & (f.l2 >= f.shoulder_width)
    ok &= ~(mobile & ~np.isfinite(f.direction_change))  # a moving step needs its elbow spectrum
    met = {
        "motion": {"mobile": mobile, "still": ~mobile},
        "direction_change": {"high": high_dc, "low": ~high_dc},
        "speed": {"high": high_v, "low": ~high_v},
        "hands": {"closed": closed, "neutral": ~closed & ~opened, "opened": opened},
        "height": {"raised": raised, "normal": ~raised},
    }
    return met, ok


def body_states(
    seq: SkeletonSequence,
    *,
    t0: float | None = None,
    reference: str = REFERENCE_JOINT,
    motion_min: float = MOTION_SPEED_MIN,
) -> BodyStates:
    """Body states A..J of a skeleton recording, one per 100 ms step.

    Args:
        seq: The recording (dropped frames and untracked joints allowed).
        t0: Start of step 0 [s]; ``None`` = the multiple of 100 ms at or before the first frame.
        reference: Kinect joint the centroid offsets (dy) are measured from (default SpineMid).
        motion_min: Hands-moving gate [m/s] (default :data:`MOTION_SPEED_MIN`).

    Returns:
        The states; ``t`` are step start times.
    """
    feats = lma_features(seq, t0=t0, reference=reference)
    return _states(feats, motion_min)


def _states(feats: LMAFeatures, motion_min: float = MOTION_SPEED_MIN) -> BodyStates:
    labels, mobile = classify(feats, motion_min=motion_min)
    return BodyStates(t=feats.t, labels=labels, valid=labels >= 0, mobile=mobile, features=feats)


def _empty_states() -> BodyStates:
    e = np.zeros(0)
    feats = LMAFeatures(e, e, e, e, e, e, e, e, e, e, e, np.zeros(0, dtype=bool))
    return BodyStates(e, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=bool), np.zeros(0, dtype=bool), feats)


class BodyStateTracker:
    """Online body states: push skeleton chunks, get each 100 ms step once its features are final.

    The labels equal those of :func:`body_states` on the concatenated stream (the same code computes them
    on a buffer of the last few seconds). A step is emitted :data:`LATENCY` seconds after its end, or by
    :meth:`flush` at the end of the stream. Cost per push: one feature computation over the buffer.

    Args:
        t0: Start of step 0 [s]; ``None`` = the multiple of 100 ms at or before the first frame pushed.
        reference: Kinect joint the centroid offsets are measured from (default SpineMid).
    """

    def __init__(self, t0: float | None = None, *, reference: str = REFERENCE_JOINT) -> None:
        self._t0 = t0
        self._reference = reference
        self._t = np.zeros(0)
        self._pos = np.zeros((0, 10, 3))  # the feature joints only (lma.kinect_feature_joints)
        self._valid = np.zeros((0, 10), dtype=bool)
        self._next = 0  # next step to emit
        self._last_t = -np.inf

    @property
    def n_emitted(self) -> int:
        """Steps emitted so far."""
        return self._next

    def push(self, chunk: SkeletonSequence) -> BodyStates:
        """Add frames (later than every frame pushed before) and return the steps that became final.

        Raises:
            ValueError: The chunk starts at or before the last frame pushed.
        """
        return self._emit(self._add(chunk))

    @staticmethod
    def push_many(
        trackers: Sequence[BodyStateTracker], chunks: Sequence[SkeletonSequence]
    ) -> list[BodyStates]:
        """``[tr.push(c) for tr, c in zip(trackers, chunks)]`` with one feature pass for all of them.

        Each tracker's result is bit for bit its own :meth:`push`'s
        (:func:`~perception.lma.features_of_joints_many`); many trackers (one per game of a vector env) then
        cost little more than one.

        Raises:
            ValueError: A chunk starts at or before its tracker's last frame (then no tracker has taken
                anything).
        """
        if len(trackers) != len(chunks):
            raise ValueError(f"{len(trackers)} trackers for {len(chunks)} chunks")
        for i, (tr, chunk) in enumerate(zip(trackers, chunks, strict=True)):
            tr._check_later(chunk, f"chunk {i}")
        stops = [tr._add(chunk) for tr, chunk in zip(trackers, chunks, strict=True)]
        todo = [i for i, (tr, n) in enumerate(zip(trackers, stops, strict=True)) if n > tr._next]
        feats = features_of_joints_many([trackers[i]._request(stops[i]) for i in todo])
        out = [_empty_states() for _ in trackers]
        for i, f in zip(todo, feats, strict=True):
            out[i] = trackers[i]._advance(stops[i], f)
        return out

    def flush(self) -> BodyStates:
        """Return the remaining steps (end of stream: their windows end with the data)."""
        if self._t0 is None or not len(self._t):
            return _empty_states()
        _, n_total = step_grid(np.array([self._last_t]), self._t0)
        return self._emit(n_total)

    def _check_later(self, chunk: SkeletonSequence, label: str = "chunk") -> None:
        """Raise ``ValueError`` unless ``chunk`` starts after the last frame pushed."""
        if len(chunk) and chunk.t[0] <= self._last_t:
            raise ValueError(f"{label} starts at t={chunk.t[0]}, not after the last frame (t={self._last_t})")

    def _add(self, chunk: SkeletonSequence) -> int:
        """Append a chunk's frames; the step count that is final now (-1: none yet)."""
        self._check_later(chunk)
        if len(chunk):
            if self._t0 is None:
                self._t0 = step_grid(chunk.t)[0]
            pos, valid = kinect_feature_joints(chunk, reference=self._reference)
            self._t = np.concatenate([self._t, chunk.t])
            self._pos = np.concatenate([self._pos, pos])
            self._valid = np.concatenate([self._valid, valid])
            self._last_t = float(chunk.t[-1])
        if self._t0 is None or not len(self._t):
            return -1
        # Step n is final when data reaches its last window frame plus one interpolation gap.
        return int(np.floor((self._last_t - self._t0 - LATENCY) / STATE_PERIOD + 1e-6))

    def _emit(self, n_stop: int) -> BodyStates:
        if n_stop <= self._next:
            return _empty_states()
        t, pos, valid, t0, steps = self._request(n_stop)
        return self._advance(n_stop, features_of_joints(t, pos, valid, t0=t0, steps=steps))

    def _request(self, n_stop: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, tuple[int, int]]:
        """The feature call of steps [next, n_stop): (t, pos, valid, t0, steps)."""
        assert self._t0 is not None
        return self._t, self._pos, self._valid, self._t0, (self._next, n_stop)

    def _advance(self, n_stop: int, feats: LMAFeatures) -> BodyStates:
        """Steps up to ``n_stop`` are emitted: drop the frames no later step can see; their states."""
        self._next = n_stop
        # Keep only the frames later steps can still see (their first window frame minus one gap).
        keep_from = self._t0 + (FRAMES_PER_STEP * self._next - CONTEXT_FRAMES) / FEATURE_FPS - MAX_GAP - 0.05
        i = int(np.searchsorted(self._t, keep_from, side="left"))
        if i > 0:
            self._t, self._pos, self._valid = self._t[i:], self._pos[i:], self._valid[i:]
        return _states(feats)
