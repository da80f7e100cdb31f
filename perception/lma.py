"""Laban Movement Analysis (LMA) features of the head-hands triangle and the elbows, one row every 100 ms.

:func:`lma_features` computes the features of thesis section 3.2.3 (centroid offsets ``dx, dy, dz`` from
SpineMid, side lengths ``l1, l2, l3``, shoulder width, hand ``speed`` and ``motion``, elbow
``direction_change``) from a Kinect skeleton, :func:`lma_features_from_points` from plain point tracks (the
robot's own sites). The feature table, axes, the resampling / smoothing / derivative signal path and the
handling of missing data are in ``docs/perception.md``; every number there is a constant of this module.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from perception.errors import PerceptionError
from perception.streams.skeleton import JOINT_INDEX, SkeletonSequence
from perception.thesis import KINECT_FPS, STATE_PERIOD

__all__ = [
    "AXES_KINECT",
    "AXES_X_FORWARD_Z_UP",
    "CONTEXT_FRAMES",
    "DC_FREQS",
    "DC_WINDOW",
    "FEATURE_FPS",
    "FRAMES_PER_STEP",
    "MAX_GAP",
    "MOTION_WINDOW",
    "SMOOTH_SIGMA",
    "SPEED_WINDOW",
    "MEDIAN_TAPS",
    "REFERENCE_JOINT",
    "SG_TAPS",
    "LMAFeatures",
    "direction_change",
    "elbow_angle",
    "features_of_joints",
    "features_of_joints_many",
    "hand_motion_speed",
    "kinect_feature_joints",
    "lma_features",
    "lma_features_from_points",
    "step_grid",
    "triangle_features",
]

FEATURE_FPS = KINECT_FPS  # feature grid rate [Hz]
FRAMES_PER_STEP = int(round(FEATURE_FPS * STATE_PERIOD))  # 3
MAX_GAP = 0.5  # [s] longest gap interpolated
SMOOTH_SIGMA = 0.05  # [s] Gaussian smoothing of positions
SPEED_WINDOW = 0.5  # [s] mean hand speed window (15 frames)
MOTION_WINDOW = 1.0  # [s] median hand speed window for the moving gate and shoulder width (31 frames)
DC_WINDOW = 2.0  # [s] elbow-angle spectrum window (61 frames)
DC_FREQS = np.arange(0.5, 5.0 + 1e-9, 0.25)  # [Hz] spectrum evaluation grid
DC_FREQS.setflags(write=False)
MEDIAN_TAPS = 5  # running median before smoothing and before the hand-motion derivative [frames]
SG_TAPS = 11  # Savitzky-Golay first-derivative window of the hand motion [frames] (quadratic)
_SG_ORDER = 2
REFERENCE_JOINT = "SpineMid"  # default centroid reference (choice: the thesis does not say)
_DC_MIN_WEIGHT = 0.5  # fraction of the window weight an elbow needs
_GRID_TOL = 1e-6  # [s] a timestamp this close to a grid point sits on it
_STEP_EPS = 1e-6  # fraction of a step: float slack when assigning times to steps

# Rows: unit vectors of (dx, dy, dz) in the input frame.
AXES_KINECT = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])
AXES_KINECT.setflags(write=False)
AXES_X_FORWARD_Z_UP = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
AXES_X_FORWARD_Z_UP.setflags(write=False)

_SMOOTH_RADIUS = int(np.ceil(3 * SMOOTH_SIGMA * FEATURE_FPS))  # 5 frames
_SPEED_HALF = int(round(SPEED_WINDOW * FEATURE_FPS / 2))  # 7 -> 15 frames
_MOTION_HALF = int(round(MOTION_WINDOW * FEATURE_FPS / 2))  # 15 -> 31 frames
_DC_HALF = int(round(DC_WINDOW * FEATURE_FPS / 2))  # 30 -> 61 frames
# Grid frames needed on each side of a step's frames (used by the online tracker as well).
_MEDIAN_HALF = MEDIAN_TAPS // 2
_SG_HALF = SG_TAPS // 2
CONTEXT_FRAMES = (
    max(_DC_HALF, _MOTION_HALF + _SG_HALF, _SPEED_HALF + _SG_HALF) + _SMOOTH_RADIUS + _MEDIAN_HALF + 1
)

# Feature joints, in the order of the internal (T, 10, 3) array.
_REF, _HEAD, _SH_L, _EL_L, _WR_L, _HA_L, _SH_R, _EL_R, _WR_R, _HA_R = range(10)
_SMOOTHED = [_REF, _HEAD, _SH_L, _HA_L, _SH_R, _HA_R]
# The feature joints after the reference joint (index _REF = 0).
_KINECT_FEATURE_JOINTS = (
    "Head", "ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft",
    "ShoulderRight", "ElbowRight", "WristRight", "HandRight",
)  # fmt: skip


@dataclass(frozen=True)
class LMAFeatures:
    """LMA features per 100 ms step (module docstring for the definitions).

    Attributes:
        t: Step start times, shape (N,), [s]; step ``n`` covers ``[t[n], t[n] + 0.1)``.
        dx, dy, dz: Triangle centroid minus reference point along the feature axes, shape (N,), [m].
        l1, l2, l3: Triangle sides head-left hand, left hand-right hand, right hand-head, shape (N,), [m].
        shoulder_width: Shoulder-to-shoulder distance, shape (N,), [m].
        speed: Both-hand speed (mean over the hands, median over the speed window), shape (N,), [m/s].
        motion: Median both-hand speed over the motion window, shape (N,), [m/s].
        direction_change: Combined elbow-angle amplitude spectrum peak, shape (N,), [rad].
        valid: Shape, shoulder width, speed and motion all known, shape (N,), bool. Features are NaN exactly
            where they could not be computed (``direction_change`` may be NaN where ``valid`` is True when
            no elbow was seen).
    """

    t: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    dz: np.ndarray
    l1: np.ndarray
    l2: np.ndarray
    l3: np.ndarray
    shoulder_width: np.ndarray
    speed: np.ndarray
    motion: np.ndarray
    direction_change: np.ndarray
    valid: np.ndarray

    def __post_init__(self) -> None:
        for f in fields(self):
            a = np.array(getattr(self, f.name), copy=True)
            a.setflags(write=False)
            object.__setattr__(self, f.name, a)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def as_array(self) -> np.ndarray:
        """The ten features as columns, shape (N, 10): dx dy dz l1 l2 l3 shoulder_width speed motion dc."""
        return np.stack([getattr(self, n) for n in self.names()], axis=1)

    @staticmethod
    def names() -> tuple[str, ...]:
        """Feature names in :meth:`as_array` column order."""
        return ("dx", "dy", "dz", "l1", "l2", "l3", "shoulder_width", "speed", "motion", "direction_change")

    def select(self, index: slice | np.ndarray) -> LMAFeatures:
        """A subset of the steps."""
        return LMAFeatures(**{f.name: getattr(self, f.name)[index] for f in fields(self)})


# ----------------------------------------------------------------------------------------------- per frame
def triangle_features(
    head: np.ndarray,
    left_hand: np.ndarray,
    right_hand: np.ndarray,
    reference: np.ndarray,
    *,
    axes: np.ndarray = AXES_KINECT,
) -> dict[str, np.ndarray]:
    """Centroid offsets and side lengths of the head-left hand-right hand triangle, batched.

    Args:
        head: Head positions, shape (..., 3), [m].
        left_hand: Left hand positions, shape (..., 3), [m].
        right_hand: Right hand positions, shape (..., 3), [m].
        reference: Reference point (SpineMid by default in :func:`lma_features`), shape (..., 3), [m].
        axes: Rows = unit vectors of dx, dy, dz in the input frame, shape (3, 3).

    Returns:
        ``{"dx", "dy", "dz", "l1", "l2", "l3"}``, each shape (...,), [m]; NaN where an input is NaN.
    """
    head, lh, rh, ref = (np.asarray(a, dtype=np.float64) for a in (head, left_hand, right_hand, reference))
    off = (head + lh + rh) / 3.0 - ref
    d = off @ np.asarray(axes, dtype=np.float64).T
    return {
        "dx": d[..., 0],
        "dy": d[..., 1],
        "dz": d[..., 2],
        "l1": np.linalg.norm(head - lh, axis=-1),
        "l2": np.linalg.norm(lh - rh, axis=-1),
        "l3": np.linalg.norm(rh - head, axis=-1),
    }


def elbow_angle(shoulder: np.ndarray, elbow: np.ndarray, wrist: np.ndarray) -> np.ndarray:
    """Interior elbow angle between upper arm and forearm, batched.

    Args:
        shoulder: Shoulder positions, shape (..., 3), [m].
        elbow: Elbow positions, shape (..., 3), [m].
        wrist: Wrist (or hand) positions, shape (..., 3), [m].

    Returns:
        Angle in [0, pi] rad (pi = straight arm), shape (...,); NaN where an input is NaN or a segment has
        zero length.
    """
    a = np.asarray(shoulder, dtype=np.float64) - elbow
    b = np.asarray(wrist, dtype=np.float64) - elbow
    na = np.linalg.norm(a, axis=-1)
    nb = np.linalg.norm(b, axis=-1)
    den = na * nb
    ok = den > 1e-12
    cos = np.divide(np.einsum("...i,...i->...", a, b), den, out=np.full(den.shape, np.nan), where=ok)
    return np.arccos(np.clip(cos, -1.0, 1.0))


def direction_change(angles: np.ndarray, *, fps: float = FEATURE_FPS) -> np.ndarray:
    """Elbow-angle direction-change magnitude of whole windows (the per-step statistic of this module).

    Args:
        angles: Elbow angles of each window, shape (..., E, K) with E elbows (1 or 2) and K samples at
            ``fps``, [rad]; NaN = missing sample.
        fps: Sample rate [Hz].

    Returns:
        Peak over :data:`DC_FREQS` of the summed single-sided amplitude spectra of the E elbows, scaled to
        two elbows (``2 / E_available``), shape (...,), [rad]; NaN where no elbow has enough data.
    """
    angles = np.asarray(angles, dtype=np.float64)
    k = angles.shape[-1]
    tau = (np.arange(k) - (k - 1) / 2.0) / fps
    hann = np.hanning(k + 2)[1:-1]
    amp = _amplitude_spectrum(angles, tau, hann)  # (..., E, F), NaN for unusable elbows
    usable = np.isfinite(amp[..., 0])  # (..., E)
    n_use = usable.sum(axis=-1)
    total = np.where(usable[..., None], amp, 0.0).sum(axis=-2)  # (..., F)
    peak = total.max(axis=-1)
    scale = np.divide(2.0, n_use, out=np.full(n_use.shape, np.nan), where=n_use > 0)
    return peak * scale


def _amplitude_spectrum(x: np.ndarray, tau: np.ndarray, hann: np.ndarray) -> np.ndarray:
    """Hann-weighted, linearly detrended single-sided amplitude spectrum of windows ``x`` (..., K) [rad]."""
    m = np.isfinite(x)
    w = hann * m
    xz = np.where(m, x, 0.0)
    s0 = w.sum(axis=-1)
    s1 = (w * tau).sum(axis=-1)
    s2 = (w * tau * tau).sum(axis=-1)
    sy = (w * xz).sum(axis=-1)
    sty = (w * tau * xz).sum(axis=-1)
    ok = s0 >= _DC_MIN_WEIGHT * hann.sum()
    den = s0 * s2 - s1 * s1
    ok &= den > 1e-12 * np.maximum(s0, 1e-300) ** 2
    s0_ = np.where(ok, s0, 1.0)
    den_ = np.where(ok, den, 1.0)
    slope = (s0_ * sty - s1 * sy) / den_
    icpt = (sy - slope * s1) / s0_
    r = (xz - icpt[..., None] - slope[..., None] * tau) * w
    phase = np.exp(-2j * np.pi * np.outer(tau, DC_FREQS))  # (K, F)
    amp = 2.0 * np.abs(r @ phase) / s0_[..., None]
    return np.where(ok[..., None], amp, np.nan)


# ---------------------------------------------------------------------------------------------------- grid
def step_grid(t: np.ndarray, t0: float | None = None) -> tuple[float, int]:
    """The 100 ms step grid of a recording.

    Args:
        t: Frame times, shape (T,), [s], increasing.
        t0: Start of step 0 [s]; ``None`` = the multiple of 100 ms at or just before ``t[0]`` (so that a
            recording starting at 0 s with its first frame dropped keeps its steps).

    Returns:
        ``(t0, n_steps)``: every frame lies in one of the ``n_steps`` steps ``[t0 + 0.1 n, t0 + 0.1 (n+1))``.
    """
    t = np.asarray(t, dtype=np.float64)
    if t.size == 0:
        return (0.0 if t0 is None else float(t0)), 0
    if t0 is None:
        t0 = np.floor(t[0] / STATE_PERIOD + _STEP_EPS) * STATE_PERIOD
    t0 = float(t0)
    if t[0] < t0 - _GRID_TOL:
        raise ValueError(f"t0={t0} is after the first frame (t={t[0]})")
    n = int(np.floor((t[-1] - t0) / STATE_PERIOD + _STEP_EPS)) + 1
    return t0, n


# -------------------------------------------------------------------------------------------------- public
def lma_features(
    seq: SkeletonSequence,
    *,
    t0: float | None = None,
    steps: tuple[int, int] | None = None,
    reference: str = REFERENCE_JOINT,
) -> LMAFeatures:
    """LMA features of a Kinect skeleton sequence, one row per 100 ms step.

    Args:
        seq: The skeleton sequence (untracked joints and dropped frames allowed).
        t0: Start of step 0 [s]; see :func:`step_grid`.
        steps: ``(n_start, n_stop)`` to compute only those steps of the grid (the online tracker uses it);
            ``None`` = all steps.
        reference: Kinect joint the centroid offsets are measured from (default SpineMid, a
            choice; ``"SpineBase"`` gives the first version's features).

    Returns:
        The features; ``len == n_steps`` of :func:`step_grid` (or ``n_stop - n_start``).
    """
    pos, valid = kinect_feature_joints(seq, reference=reference)
    return _features(seq.t, pos, valid, None, AXES_KINECT, t0, steps)


def kinect_feature_joints(
    seq: SkeletonSequence, *, reference: str = REFERENCE_JOINT
) -> tuple[np.ndarray, np.ndarray]:
    """The ten joints the features use, in the order of :func:`features_of_joints`.

    Args:
        seq: The skeleton sequence.
        reference: Kinect joint name of the centroid reference (default SpineMid).

    Returns:
        ``(pos, valid)``: positions (T, 10, 3) [m] and tracked flags (T, 10) of the reference joint, Head,
        ShoulderLeft, ElbowLeft, WristLeft, HandLeft, ShoulderRight, ElbowRight, WristRight, HandRight.

    Raises:
        PerceptionError: ``reference`` is not a Kinect joint name (the message lists them).
    """
    if reference not in JOINT_INDEX:
        raise PerceptionError(f"reference joint {reference!r} unknown; valid: {', '.join(JOINT_INDEX)}")
    idx = np.array([JOINT_INDEX[reference]] + [JOINT_INDEX[n] for n in _KINECT_FEATURE_JOINTS])
    return seq.xyz[:, idx], seq.tracked[:, idx]


def features_of_joints(
    t: np.ndarray,
    pos: np.ndarray,
    valid: np.ndarray,
    *,
    t0: float | None = None,
    steps: tuple[int, int] | None = None,
) -> LMAFeatures:
    """:func:`lma_features` on the output of :func:`kinect_feature_joints` (no re-validation; for trackers).

    Args:
        t: Frame times (T,) [s], strictly increasing.
        pos: (T, 10, 3) [m], NaN where not tracked.
        valid: (T, 10) bool.
        t0: Start of step 0 [s]; see :func:`step_grid`.
        steps: ``(n_start, n_stop)`` or ``None`` for all steps.
    """
    return _features(t, pos, valid, None, AXES_KINECT, t0, steps)


def lma_features_from_points(
    t: np.ndarray,
    head: np.ndarray,
    left_hand: np.ndarray,
    right_hand: np.ndarray,
    shoulder_left: np.ndarray,
    shoulder_right: np.ndarray,
    reference: np.ndarray,
    *,
    left_elbow: np.ndarray | None = None,
    right_elbow: np.ndarray | None = None,
    left_wrist: np.ndarray | None = None,
    right_wrist: np.ndarray | None = None,
    elbow_angles: np.ndarray | None = None,
    axes: np.ndarray = AXES_KINECT,
    t0: float | None = None,
    hand_motion: str = "smooth",
) -> LMAFeatures:
    """LMA features from plain point tracks (e.g. a robot's head and hand sites), one row per 100 ms step.

    Args:
        t: Sample times, shape (T,), [s], strictly increasing (any rate; resampled to 30 Hz).
        head: Head positions, shape (T, 3), [m]; NaN = missing sample.
        left_hand: Left hand positions, shape (T, 3), [m].
        right_hand: Right hand positions, shape (T, 3), [m].
        shoulder_left: Left shoulder positions, shape (T, 3), [m].
        shoulder_right: Right shoulder positions, shape (T, 3), [m].
        reference: Reference point for the centroid offsets (the Kinect SpineMid, or the robot's trunk
            point), shape (T, 3), [m].
        left_elbow: Optional elbow positions, shape (T, 3), [m]; with the shoulders and wrists (or hands)
            they give the elbow angles.
        right_elbow: Optional, as ``left_elbow``.
        left_wrist: Optional wrist positions, shape (T, 3), [m]; the hand is used when missing.
        right_wrist: Optional, as ``left_wrist``.
        elbow_angles: Optional interior elbow angles (left, right), shape (T, 2), [rad] (pi = straight),
            e.g. from joint encoders; overrides the elbow positions. Without either, ``direction_change``
            is NaN.
        axes: Rows = unit vectors of dx, dy, dz in the input frame, shape (3, 3); e.g.
            :data:`AXES_X_FORWARD_Z_UP` for a z-up frame with x pointing forward.
        t0: Start of step 0 [s]; see :func:`step_grid`.
        hand_motion: How ``speed`` and ``motion`` are measured: ``"smooth"`` (default; for jitter-free tracks
            such as a robot's sites: the hands, a 50 ms Gaussian and central differences, the first version's
            estimate, which keeps the robot's gesture measurements of Experiment I unchanged) or
            ``"robust"`` (what :func:`lma_features` does for Kinect skeletons: wrists, running median,
            Savitzky-Golay derivative).

    Returns:
        The features.

    Raises:
        ValueError: Shapes disagree, ``t`` is not strictly increasing, or ``hand_motion`` is unknown.
    """
    if hand_motion not in ("smooth", "robust"):
        raise ValueError(f"hand_motion: expected 'smooth' or 'robust', got {hand_motion!r}")
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1:
        raise ValueError(f"t: expected shape (T,), got {t.shape}")
    if t.size > 1 and not (np.diff(t) > 0).all():
        raise ValueError("t: not strictly increasing")
    n = t.shape[0]
    nan3 = np.full((n, 3), np.nan)

    def arr(name: str, a: np.ndarray | None) -> np.ndarray:
        if a is None:
            return nan3
        a = np.asarray(a, dtype=np.float64)
        if a.shape != (n, 3):
            raise ValueError(f"{name}: expected shape ({n}, 3), got {a.shape}")
        return a

    pos = np.stack(
        [
            arr("reference", reference),
            arr("head", head),
            arr("shoulder_left", shoulder_left),
            arr("left_elbow", left_elbow),
            arr("left_wrist", left_wrist),
            arr("left_hand", left_hand),
            arr("shoulder_right", shoulder_right),
            arr("right_elbow", right_elbow),
            arr("right_wrist", right_wrist),
            arr("right_hand", right_hand),
        ],
        axis=1,
    )
    angles = None
    if elbow_angles is not None:
        angles = np.asarray(elbow_angles, dtype=np.float64)
        if angles.shape != (n, 2):
            raise ValueError(f"elbow_angles: expected shape ({n}, 2), got {angles.shape}")
    axes = np.asarray(axes, dtype=np.float64)
    if axes.shape != (3, 3):
        raise ValueError(f"axes: expected shape (3, 3), got {axes.shape}")
    return _features(t, pos, np.isfinite(pos).all(axis=-1), angles, axes, t0, None, robust=hand_motion == "robust")


def hand_motion_speed(points: np.ndarray, *, fps: float = FEATURE_FPS) -> np.ndarray:
    """Jitter-robust speed of point tracks: running median, then a Savitzky-Golay first derivative.

    Args:
        points: Uniformly sampled positions, shape (K, H, 3), [m]; NaN = missing sample.
        fps: Sample rate [Hz].

    Returns:
        Speed per sample and track, shape (K, H), [m/s]; NaN where the sample is missing. Where the
        derivative window is incomplete (gaps, ends), central differences of the median-filtered track
        stand in.
    """
    p = _running_median(np.asarray(points, dtype=np.float64))
    k = p.shape[0]
    pad = np.full((_SG_HALF,) + p.shape[1:], np.nan)
    win = np.lib.stride_tricks.sliding_window_view(np.concatenate([pad, p, pad]), SG_TAPS, axis=0)
    vel = np.einsum("k...t,t->k...", win, _SG_DERIV)[:k]  # NaN where any window sample is missing
    speed = np.linalg.norm(vel, axis=-1) * fps
    return np.where(np.isfinite(speed), speed, _speed(p) * fps)


def _sg_derivative_coefficients(taps: int, order: int) -> np.ndarray:
    """Savitzky-Golay first-derivative taps [1/frame] (least-squares polynomial slope at the centre)."""
    x = np.arange(taps) - taps // 2
    return np.linalg.pinv(np.vander(x, order + 1, increasing=True))[1]


_SG_DERIV = _sg_derivative_coefficients(SG_TAPS, _SG_ORDER)
_SG_DERIV.setflags(write=False)


def _running_median(x: np.ndarray) -> np.ndarray:
    """Running median of MEDIAN_TAPS samples along axis 0, NaN-aware; missing samples stay missing."""
    k = x.shape[0]
    pad = np.full((_MEDIAN_HALF,) + x.shape[1:], np.nan)
    win = np.lib.stride_tricks.sliding_window_view(np.concatenate([pad, x, pad]), MEDIAN_TAPS, axis=0)
    win = win.reshape(k, -1, MEDIAN_TAPS)
    med = _nanmedian_rows(win).reshape(x.shape)
    return np.where(np.isfinite(x), med, np.nan)


# ---------------------------------------------------------------------------------------------------- core
def _features(
    t: np.ndarray,
    pos: np.ndarray,
    valid: np.ndarray,
    angles: np.ndarray | None,
    axes: np.ndarray,
    t0: float | None,
    steps: tuple[int, int] | None,
    *,
    robust: bool = True,
) -> LMAFeatures:
    t0, n_total = step_grid(t, t0)
    n_start, n_stop = (0, n_total) if steps is None else steps
    n = max(n_stop - n_start, 0)
    if n == 0:
        return _no_features()
    grid = _grid(t0, n_start, n_stop)
    raw_g = _resample(t, pos, valid, grid)
    ang = None if angles is None else _resample(t, angles[:, :, None], np.isfinite(angles), grid)[:, :, 0]
    f = _grid_features(raw_g, n, axes, robust=robust, ang=ang)
    return LMAFeatures(t=t0 + np.arange(n_start, n_stop) * STATE_PERIOD, **f)


def features_of_joints_many(
    streams: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray, float, tuple[int, int]]],
) -> list[LMAFeatures]:
    """:func:`features_of_joints` of many streams at once, each stream's result bit for bit the same.

    Streams whose step ranges have the same length share one pass of the array code (their frames are
    resampled one stream at a time, then stacked along a stream axis), so that many trackers (one per game of
    a vector env) cost little more than one. Every operation is the per-stream one along the time axis, and
    the stacking keeps each stream's reductions in the same order (tests compare against one call per
    stream).

    Args:
        streams: ``(t, pos, valid, t0, (n_start, n_stop))`` per stream, as :func:`features_of_joints` takes
            them (``t0`` given).

    Returns:
        One :class:`LMAFeatures` per stream, in order.
    """
    out: list[LMAFeatures | None] = [None] * len(streams)
    groups: dict[int, list[int]] = {}
    for i, (_, _, _, _, (n_start, n_stop)) in enumerate(streams):
        n = max(n_stop - n_start, 0)
        if n == 0:
            out[i] = _no_features()
        else:
            groups.setdefault(n, []).append(i)
    for n, idx in groups.items():
        grids = [_grid(streams[i][3], *streams[i][4]) for i in idx]
        resampled = [_resample(*streams[i][:3], g) for i, g in zip(idx, grids, strict=True)]
        raw = np.stack(resampled, axis=1)  # (K, S, 10, 3)
        f = _grid_features(raw, n, AXES_KINECT, robust=True, ang=None)
        for k, i in enumerate(idx):
            t0, (n_start, n_stop) = streams[i][3], streams[i][4]
            out[i] = LMAFeatures(t=t0 + np.arange(n_start, n_stop) * STATE_PERIOD,
                                 **{name: v[:, k] for name, v in f.items()})  # fmt: skip
    return out  # type: ignore[return-value]


def _no_features() -> LMAFeatures:
    e = np.zeros(0)
    return LMAFeatures(e, e, e, e, e, e, e, e, e, e, e, np.zeros(0, dtype=bool))


def _grid(t0: float, n_start: int, n_stop: int) -> np.ndarray:
    """Grid frames [k_lo, k_hi) of steps [n_start, n_stop): their frames and the context the windows need."""
    k_lo = FRAMES_PER_STEP * n_start - CONTEXT_FRAMES
    k_hi = FRAMES_PER_STEP * n_stop + CONTEXT_FRAMES
    return t0 + np.arange(k_lo, k_hi) / FEATURE_FPS


def _grid_features(raw_g: np.ndarray, n: int, axes: np.ndarray, *, robust: bool,
                   ang: np.ndarray | None) -> dict[str, np.ndarray]:  # fmt: skip
    """The per-step features of resampled grid frames: ``raw_g`` (K, ..., 10, 3) -> each (n, ...).

    Axis 0 is time; any axes between time and the joints (streams of :func:`features_of_joints_many`) are
    carried along. ``ang``: resampled elbow angles (K, ..., 2) instead of computing them from the joints.
    """
    fps = FEATURE_FPS
    fs = FRAMES_PER_STEP
    pos_g = np.full_like(raw_g, np.nan)
    # Elbows and wrists only feed the (unsmoothed) angles and the hand motion.
    pos_g[..., _SMOOTHED, :] = _smooth(_running_median(raw_g[..., _SMOOTHED, :]))

    def joint(a: np.ndarray, j: int) -> np.ndarray:
        return a[..., j, :]

    tri = triangle_features(joint(pos_g, _HEAD), joint(pos_g, _HA_L), joint(pos_g, _HA_R), joint(pos_g, _REF),
                            axes=axes)  # fmt: skip
    sw = np.linalg.norm(joint(pos_g, _SH_L) - joint(pos_g, _SH_R), axis=-1)
    if robust:
        hands = raw_g[..., [_HA_L, _HA_R], :]
        wrists = raw_g[..., [_WR_L, _WR_R], :]
        motion_pts = np.where(np.isfinite(wrists).all(axis=-1, keepdims=True), wrists, hands)
        both = _nanmean(hand_motion_speed(motion_pts, fps=fps), axis=-1)  # (K, ...) [m/s]
    else:  # the first version: smoothed hands, central differences
        both = _nanmean(_speed(_smooth(raw_g[..., [_HA_L, _HA_R], :])) * fps, axis=-1)
    # Elbow angles from unsmoothed positions: the spectrum needs no smoothing (joint jitter spreads over all
    # bins, about 0.01 rad each) and smoothing would damp the gesture band (-1 dB at 1.5 Hz).
    if ang is None:
        wl = np.where(np.isfinite(joint(raw_g, _WR_L)), joint(raw_g, _WR_L), joint(raw_g, _HA_L))
        wr = np.where(np.isfinite(joint(raw_g, _WR_R)), joint(raw_g, _WR_R), joint(raw_g, _HA_R))
        left = elbow_angle(joint(raw_g, _SH_L), joint(raw_g, _EL_L), wl)
        ang = np.stack([left, elbow_angle(joint(raw_g, _SH_R), joint(raw_g, _EL_R), wr)], axis=-1)

    # Local grid index of each step's first frame, and of its centre frame.
    first = fs * np.arange(n) + CONTEXT_FRAMES
    centre = first + fs // 2
    shape = {}
    step_idx = first[:, None] + np.arange(fs)
    for name, v in tri.items():
        shape[name] = _nanmean(v[step_idx], axis=1)
    sw_step = _nanmedian(_windows(sw, centre, _MOTION_HALF))
    speed = _nanmedian(_windows(both, centre, _SPEED_HALF))
    motion = _nanmedian(_windows(both, centre, _MOTION_HALF))
    ang_w = np.stack([_windows(ang[..., e], centre, _DC_HALF) for e in range(2)], axis=-2)  # (N, ..., 2, 61)
    dc = direction_change(ang_w, fps=fps)

    valid_step = np.isfinite(sw_step) & np.isfinite(speed) & np.isfinite(motion)
    for v in shape.values():
        valid_step &= np.isfinite(v)
    return {**shape, "shoulder_width": sw_step, "speed": speed, "motion": motion, "direction_change": dc,
            "valid": valid_step}


def _resample(t: np.ndarray, x: np.ndarray, valid: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Linear interpolation of each joint's valid samples onto ``grid`` across gaps <= MAX_GAP.

    Args:
        t: Sample times (T,). x: Values (T, J, C). valid: (T, J). grid: (K,), uniform at FEATURE_FPS.

    Returns:
        (K, J, C), NaN where a grid time is outside the joint's samples or inside a longer gap.
    """
    if t.size and grid.size:
        k = (t - grid[0]) * FEATURE_FPS
        ki = np.rint(k)
        if (np.abs(k - ki) <= _GRID_TOL * FEATURE_FPS).all() and (t.size < 2 or (np.diff(ki) > 0).all()):
            return _resample_on_grid(ki.astype(np.int64), x, valid, grid.size)
    return _resample_interp(t, x, valid, grid)


def _resample_interp(t: np.ndarray, x: np.ndarray, valid: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """:func:`_resample` for samples at any times: ``np.interp`` per joint and coordinate."""
    n_j, n_c = x.shape[1], x.shape[2]
    out = np.full((grid.shape[0], n_j, n_c), np.nan)
    for j in range(n_j):
        sel = valid[:, j]
        tv = t[sel]
        m = tv.shape[0]
        if m == 0:
            continue
        xv = x[sel, j]
        i = np.searchsorted(tv, grid)
        il = np.clip(i - 1, 0, m - 1)
        ir = np.clip(i, 0, m - 1)
        on_sample = (np.abs(grid - tv[il]) <= _GRID_TOL) | (np.abs(tv[ir] - grid) <= _GRID_TOL)
        inside = (i > 0) & (i < m) & (tv[ir] - tv[il] <= MAX_GAP + _GRID_TOL)
        ok = on_sample | inside
        if not ok.any():
            continue
        g = grid[ok]
        for c in range(n_c):
            out[ok, j, c] = np.interp(g, tv, xv[:, c])
    return out


def _resample_on_grid(idx: np.ndarray, x: np.ndarray, valid: np.ndarray, k: int) -> np.ndarray:
    """:func:`_resample` for samples that sit on grid points ``idx`` (the usual 30 Hz stream), vectorised."""
    reach = int(np.floor(MAX_GAP * FEATURE_FPS + 1e-6))  # farther samples cannot bracket a fillable point
    sel = (idx >= -reach) & (idx < k + reach)
    idx, x, valid = idx[sel] + reach, x[sel], valid[sel]
    n = k + 2 * reach
    n_j, n_c = x.shape[1], x.shape[2]
    vals = np.full((n, n_j, n_c), np.nan)
    have = np.zeros((n, n_j), dtype=bool)
    vals[idx] = np.where(valid[..., None], x, np.nan)
    have[idx] = valid
    pos = np.arange(n)[:, None]
    prev = np.maximum.accumulate(np.where(have, pos, -1), axis=0)
    nxt = np.minimum.accumulate(np.where(have, pos, n)[::-1], axis=0)[::-1]
    ok = (prev >= 0) & (nxt < n) & (nxt - prev <= reach)
    p = np.where(ok, prev, 0)
    q = np.where(ok, nxt, 0)
    span = np.maximum(q - p, 1)
    w = ((pos - p) / span)[..., None]
    cols = np.arange(n_j)[None, :]
    out = vals[p, cols] * (1.0 - w) + vals[q, cols] * w
    out = np.where(ok[..., None], out, np.nan)
    return out[reach : reach + k]


_KERNEL = np.exp(-0.5 * (np.arange(-_SMOOTH_RADIUS, _SMOOTH_RADIUS + 1) / (SMOOTH_SIGMA * FEATURE_FPS)) ** 2)
_KERNEL /= _KERNEL.sum()
_KERNEL.setflags(write=False)


def _smooth(x: np.ndarray) -> np.ndarray:
    """NaN-aware Gaussian smoothing along axis 0; missing samples stay missing (no gap filling)."""
    m = np.isfinite(x)
    k = x.shape[0]
    c = int(np.prod(x.shape[1:]))
    # Values (zeros where missing) and their mask side by side, filtered in one pass.
    both = np.concatenate([np.where(m, x, 0.0).reshape(k, c), m.reshape(k, c).astype(np.float64)], axis=1)
    both = np.pad(both, [(_SMOOTH_RADIUS, _SMOOTH_RADIUS), (0, 0)])
    win = np.lib.stride_tricks.sliding_window_view(both, _KERNEL.size, axis=0)  # (K, 2c, taps)
    out = np.einsum("kct,t->kc", win, _KERNEL)
    num, den = out[:, :c].reshape(x.shape), out[:, c:].reshape(x.shape)
    return np.divide(num, den, out=np.full(x.shape, np.nan), where=m)


def _speed(p: np.ndarray) -> np.ndarray:
    """Per-frame displacement magnitude [m/frame] by central differences (one-sided at gaps); (K, H, 3)."""
    nan = np.full((1,) + p.shape[1:], np.nan)
    fwd = np.concatenate([p[1:] - p[:-1], nan])
    bwd = np.concatenate([nan, p[1:] - p[:-1]])
    f_ok = np.isfinite(fwd).all(axis=-1, keepdims=True)
    b_ok = np.isfinite(bwd).all(axis=-1, keepdims=True)
    v = np.where(f_ok & b_ok, 0.5 * (np.where(f_ok, fwd, 0.0) + np.where(b_ok, bwd, 0.0)), np.nan)
    v = np.where(f_ok & ~b_ok, fwd, v)
    v = np.where(b_ok & ~f_ok, bwd, v)
    return np.linalg.norm(v, axis=-1)


def _windows(a: np.ndarray, centres: np.ndarray, half: int) -> np.ndarray:
    """Rows ``a[c - half .. c + half]`` per centre, NaN outside ``a``: (K, ...) -> (N, ..., 2 half + 1)."""
    idx = centres[:, None] + np.arange(-half, half + 1)
    ok = ((idx >= 0) & (idx < a.shape[0])).reshape(idx.shape + (1,) * (a.ndim - 1))
    w = np.where(ok, a[np.minimum(np.maximum(idx, 0), a.shape[0] - 1)], np.nan)
    # Streams axes: the window axis last and contiguous, as for one stream.
    return w if a.ndim == 1 else np.ascontiguousarray(np.moveaxis(w, 1, -1))


def _nanmean(a: np.ndarray, axis: int) -> np.ndarray:
    m = np.isfinite(a)
    cnt = m.sum(axis=axis)
    s = np.where(m, a, 0.0).sum(axis=axis)
    return np.divide(s, cnt, out=np.full(cnt.shape, np.nan), where=cnt > 0)


def _nanmedian(a: np.ndarray) -> np.ndarray:
    """Row-wise median of finite values of (N, K), NaN for rows without any."""
    return _nanmedian_rows(a)


def _nanmedian_rows(a: np.ndarray) -> np.ndarray:
    """Median over the last axis of the finite values of (..., K), NaN where there are none."""
    m = np.isfinite(a)
    k = a.shape[-1]
    cnt = np.count_nonzero(m, axis=-1).reshape(-1)
    srt = np.sort(np.where(m, a, np.inf), axis=-1).reshape(-1, k)  # finite values first
    rows = np.arange(cnt.size)
    # The middle one or two finite values (cnt // 2 < k; no finite value: index 0, masked below).
    med = 0.5 * (srt[rows, np.maximum(cnt - 1, 0) // 2] + srt[rows, cnt // 2])
    return np.where(cnt > 0, med, np.nan).reshape(a.shape[:-1])
