"""Seeded synthetic Kinect V2 skeletons of a person telling a positive or negative story, driven by mood.

:class:`SyntheticBody` is stateful: :meth:`SyntheticBody.advance` renders the next chunk (any whole number of
100 ms steps, e.g. one step every 100 ms for the guessing-game environment) for the mood of each step, and
continues smoothly from the previous chunk. :func:`synthesize_body` renders a whole mood sequence at once.
The output is bit-identical however the steps are chunked (every random stream is consumed in step order).

Model, per 100 ms step (moods: 0 = positive, 1 = negative):

1. **Body state.** The person performs *segments*: a body state A..J drawn from
   :data:`perception.thesis.EMISSIONS` (row = the mood), held for a duration drawn independently of the state:
   ``1.2 s + Gamma(shape 3, scale 0.4 s)`` (mean 2.4 s, sd 0.7 s, rarely above 4.5 s: a gesture phrase or a
   held posture), rounded to whole steps. A mood change ends the current segment at once. Because the
   duration never depends on the state (and truncation by a mood change does not either), the fraction of
   steps in each state is exactly the emission row in expectation, and so is the fraction of segments. The
   intended state of each step is returned.

   *Why 2.4 s.* Each segment is one independent draw from the emission row, so shorter holds carry more mood
   information per second (the thesis rows overlap: one draw decides the mood right 68 % of the time, six
   draws 87 %). But the decoder's windows (1 s hands-moving gate, 2 s elbow spectrum, posture transitions of
   0.1-0.3 s) cost about two steps of disagreement at every segment boundary, so the skeleton -> state
   recovery falls with the hold (measured on synthetic persons at Kinect-like noise, mood switching every
   5-20 s; mean hold -> agreement): 4.0 s -> 0.94, 2.5 s -> 0.92, 2.4 s -> 0.92, 2.2 s -> 0.91,
   2.0 s -> 0.90, 1.6 s -> 0.86, 1.2 s -> 0.81, 1.0 s -> 0.77, 0.8 s -> 0.67. 2.4 s keeps the issue's
   >= 90 % with a margin and is within the 0.5-4 s of real gesture phrases and held postures.
2. **Posture (states E..J)**: both hands are placed so that the thesis thresholds hold with a margin, with
   ``dy`` measured from SpineMid as perception measures it: raised (>= 0.14 m + 0.03) or normal
   (<= 0.14 m - 0.025; arms hanging, the hands raised by 0..0.2 m), ``l2``
   closed (0.08..0.15 m), neutral (0.23 m .. shoulder width - 0.04) or opened (shoulder width + 0.06 and
   more), relative to this person's own shoulder width. Raised postures are higher in the positive mood, and
   opened ones wider, so that the mean features over all steps of a mood are near Table 3-9's.
3. **Gesture (states A..D)**: around a mood-dependent base pose (Table 3-9: positive hands high and wide,
   negative low and close), A and B pump both elbows sinusoidally, moving the hands along the
   shoulder-hand line (A: 0.40..0.46 rad per elbow at 0.90..1.05 Hz around an elbow angle of 116..126 deg,
   where a radian of elbow moves the hand little: about 0.3 m/s; B: 0.40..0.48 rad at 1.4..1.9 Hz around
   62..75 deg: about 0.7 m/s); C and D move the hands on ellipses at a fixed elbow angle (C: 0.4..0.6 Hz,
   0.26..0.32 m/s; D: 0.8..1.2 Hz, 0.6..0.8 m/s). So A/B read ``direction_change`` about 0.8..0.9 (both
   elbows) and C/D about 0.03, on either side of the 0.488 threshold by a wide margin, and the speeds are
   away from 0.39 m/s and from the 0.18 m/s moving gate of :mod:`perception.states` (issue 12 raised A and
   C from 0.25 and 0.19..0.24 m/s when the gate moved from 0.15 m/s). Positive gestures are held high and
   wide (centroid 0.36..0.46 m above SpineMid, hands 0.60..0.85 m apart), negative ones at the chest
   (0.20..0.28 m, 0.34..0.50 m apart). A and C (the
   low-speed gestures) start where the hands are and drift at most 0.3 m to their base at 0.1 m/s.
4. **Transitions**: each segment starts from the current pose and reaches its target with a minimum-jerk
   profile in 0.12..0.3 s (longer where the hand would exceed 3 m/s; hand direction around the shoulder,
   interpolated on the sphere, and reach separately), while the previous segment's oscillation fades out
   over 0.15 s and the new one fades in. C/D keep the elbow angle
   and change the reach only slowly (a ramp of at least 2.5 s), so a gesture never starts with a fake
   direction change.
5. **Skeleton**: a standing person facing the sensor (camera frame: x = the person's right, y up, z away),
   per-person bone lengths (:class:`BodyTraits`, realistic proportions scaled by body size, feasibility of
   every state checked), analytic two-link arm IK with the elbow pointing down and out, slow postural sway
   and head motion, at 30 Hz.
6. **Sensor**: the Kinect joint-noise model fitted to real NTU RGB+D recordings
   (:mod:`perception.streams.kinect_noise`: coloured jitter per joint group plus the glitch episodes of
   "inferred" joints; the first version used 5 mm white noise, still available as
   ``kinect_noise=None, noise_std=0.005``), optional extra white noise, dropped frames (default 2 %, independent),
   untracked episodes (each hand group Wrist/Hand/HandTip/Thumb: 0.1 per second, 0.1..0.4 s; other
   limb joints 0.02 per second; hand tips and thumbs also 3 % of single frames).

Cost: about 0.2 ms of CPU per 100 ms step in :meth:`SyntheticBody.advance` (measured by
``experiments/state_recovery.py``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields

import numpy as np

from perception.errors import PerceptionError
from perception.streams.kinect_noise import KinectNoise, KinectNoiseProcess
from perception.streams.skeleton import JOINT_INDEX, N_JOINTS, SkeletonSequence
from perception.thesis import (
    BODY_STATE_TABLE,
    BODY_STATES,
    EMISSIONS,
    KINECT_FPS,
    L2_CLOSED_MAX,
    RAISED_DY_MIN,
    STATE_PERIOD,
)

__all__ = [
    "DEFAULT_DROP_RATE",
    "DEFAULT_NOISE_STD",
    "BodyChunk",
    "BodyTraits",
    "SyntheticBody",
    "synthesize_body",
]

DEFAULT_NOISE_STD = 0.0  # [m] extra white noise per joint and axis, on top of the fitted Kinect model
DEFAULT_DROP_RATE = 0.02  # fraction of frames dropped
_FPS = KINECT_FPS
_FPSTEP = int(round(_FPS * STATE_PERIOD))  # 3 frames per step

# Segment durations [s]: _DUR_MIN + Gamma(_DUR_SHAPE, _DUR_SCALE), independent of the state (mean 2.4 s; the
# module docstring gives the trade-off against skeleton -> state recovery).
_DUR_MIN = 1.2
_DUR_SHAPE = 3.0
_DUR_SCALE = 0.4
# Posture margins from the thresholds [m].
_DY_RAISED_MARGIN = 0.03
_DY_NORMAL_MARGIN = 0.025
_L2_CLOSED = (0.08, 0.15)
_L2_NEUTRAL_LO = 0.23
_L2_NEUTRAL_MARGIN = 0.04
_L2_OPENED_MARGIN = 0.06
# Raised-posture centroid height above SpineMid by mood [m], how far normal-height (hanging) hands are raised
# [m], and opened-posture width beyond the shoulders [m].
_DY_RAISED = ((0.28, 0.44), (0.18, 0.26))
_NORMAL_RAISE = (0.0, 0.2)
_L2_OPENED_EXTRA = ((0.12, 0.40), (0.06, 0.20))
# Forward offset of the hands by still posture (hands, height) [m] (hands ahead of the pelvis).
_FORWARD = {
    ("closed", "raised"): (0.18, 0.26), ("opened", "normal"): (0.0, 0.06), ("neutral", "raised"): (0.12, 0.22),
    ("closed", "normal"): (0.08, 0.12), ("opened", "raised"): (0.05, 0.20), ("neutral", "normal"): (0.06, 0.12),
}  # fmt: skip
# Gesture base pose by mood: centroid height above SpineMid dy [m], hand distance l2 [m], hands forward [m].
_GESTURE_BASE = (
    {"dy": (0.36, 0.46), "l2": (0.60, 0.85), "fwd": (0.04, 0.12)},
    {"dy": (0.20, 0.28), "l2": (0.34, 0.50), "fwd": (0.20, 0.30)},
)
# Gesture base height of a mobile state whose condition asks for normal height (no thesis state does; the thesis'
# gestures are all raised): centroid height above SpineMid [m], hands about at the waist.
_GESTURE_DY_NORMAL = (0.02, RAISED_DY_MIN - _DY_NORMAL_MARGIN - 0.03)
# Gesture motion of the mobile states by speed: high direction change pumps the elbows (A, B), low circles the
# hands on ellipses (C, D).
_PUMP = {"low": {"f": (0.90, 1.05), "a": (0.40, 0.46), "theta": (116.0, 126.0)},
         "high": {"f": (1.40, 1.90), "a": (0.40, 0.48), "theta": (62.0, 75.0)}}  # fmt: skip
_ELLIPSE = {"low": {"f": (0.40, 0.60), "v": (0.26, 0.32)}, "high": {"f": (0.80, 1.20), "v": (0.60, 0.80)}}
_ELLIPSE_ASPECT = (0.75, 1.0)
_ELLIPSE_MIN_REACH = 0.55  # fraction of the reach: circling hands stay well away from the shoulders
_PUMP_REACH_SPEED = 0.15  # [m/s] A: change of reach to the pumping pose
_PUMP_REACH_TIME = (0.3, 1.5)  # [s]
_REACH_DRIFT_SPEED = 0.08  # [m/s] C/D change of reach
_REACH_DRIFT_MIN = 2.5  # [s]
_TRANSITION = (0.12, 0.30)  # [s] min/max posture transition time
_TRANSITION_PER_M = 0.4  # [s/m] transition time per metre of hand travel
_TRANSITION_PEAK_SPEED = 3.5  # [m/s] fastest hand in a transition
_SLOW_TRAVEL_SPEED = 0.1  # [m/s] mean travel speed into the low-speed gestures A and C
_SLOW_TRAVEL_MAX = 0.3  # [m] longest travel into A and C (they start where the hands are)
_FADE = 0.15  # [s] old oscillation fade-out / new fade-in
_STILL_SWAY = 0.004  # [m] hand sway amplitude while still
_MAX_EXT = 0.97  # fraction of full reach used by hanging arms
# Tracking dropouts.
_HAND_GROUPS = (
    ("WristLeft", "HandLeft", "HandTipLeft", "ThumbLeft"),
    ("WristRight", "HandRight", "HandTipRight", "ThumbRight"),
)
_LIMB_JOINTS = (
    "ElbowLeft", "ElbowRight", "KneeLeft", "KneeRight", "AnkleLeft", "AnkleRight", "FootLeft", "FootRight",
)  # fmt: skip
_FLAKY_JOINTS = ("HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight")


def _minjerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


@dataclass(frozen=True)
class BodyTraits:
    """One synthetic person: bone lengths [m], placement in the camera frame, and posture constants.

    Attributes:
        spine_lower: SpineBase to SpineMid [m].
        spine_upper: SpineMid to SpineShoulder [m].
        neck: SpineShoulder to Neck [m].
        head: Neck to Head (centre) [m].
        shoulder_width: ShoulderLeft to ShoulderRight [m].
        shoulder_drop: Shoulders below SpineShoulder [m].
        upper_arm: Shoulder to elbow [m].
        forearm: Elbow to wrist [m].
        hand: Wrist to hand (palm centre) [m].
        hand_tip: Hand to hand tip [m].
        thumb: Hand to thumb [m].
        hip_width: HipLeft to HipRight [m].
        thigh: Hip to knee [m].
        shin: Knee to ankle [m].
        foot: Ankle to foot [m].
        position: SpineBase in the camera frame, (3,) [m].
        yaw: Turn of the body about the vertical [rad], 0 = facing the sensor.
        lean: Forward lean of the torso [rad].
    """

    spine_lower: float = 0.24
    spine_upper: float = 0.21
    neck: float = 0.05
    head: float = 0.10
    shoulder_width: float = 0.34
    shoulder_drop: float = 0.03
    upper_arm: float = 0.29
    forearm: float = 0.25
    hand: float = 0.08
    hand_tip: float = 0.08
    thumb: float = 0.05
    hip_width: float = 0.16
    thigh: float = 0.42
    shin: float = 0.40
    foot: float = 0.12
    position: tuple[float, float, float] = (0.0, -0.25, 2.3)
    yaw: float = 0.0
    lean: float = 0.03

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name in ("position", "yaw", "lean"):
                continue
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise PerceptionError(f"BodyTraits.{f.name}: expected a positive length [m], got {v!r}")
        pos = tuple(float(v) for v in self.position)
        if len(pos) != 3 or not all(math.isfinite(v) for v in pos):
            raise PerceptionError(f"BodyTraits.position: expected 3 finite numbers [m], got {self.position}")
        object.__setattr__(self, "position", pos)
        if not (abs(self.yaw) <= 0.5 and abs(self.lean) <= 0.3):
            raise PerceptionError(
                f"BodyTraits: yaw {self.yaw!r} / lean {self.lean!r} rad out of range (|0.5|, |0.3|)"
            )
        if self.shoulder_width < 0.27:
            raise PerceptionError(
                f"BodyTraits.shoulder_width: {self.shoulder_width} m leaves no room for the neutral form "
                f"(needs >= 0.27 m)"
            )
        margin = self.feasibility_margin()
        if margin < 0.005:
            raise PerceptionError(
                f"BodyTraits: these proportions cannot hold a closed hands-down posture with dy below "
                f"{RAISED_DY_MIN} m - {_DY_NORMAL_MARGIN} m (margin {margin:.3f} m); lengthen the arms or "
                f"shorten the torso"
            )

    @property
    def reach(self) -> float:
        """Shoulder to hand (palm centre) with a straight arm [m]."""
        return self.upper_arm + self.forearm + self.hand

    def feasibility_margin(self) -> float:
        """How far below the normal-form limit the hardest still posture (H: closed, normal) can go [m]."""
        geo = _Geometry(self)
        hands = geo.hanging_hands(l2=_L2_CLOSED[1], forward=_FORWARD["closed", "normal"][1], raise_by=0.0)
        dy = geo.dy(hands)
        return (RAISED_DY_MIN - _DY_NORMAL_MARGIN) - dy

    @classmethod
    def sample(cls, rng: np.random.Generator) -> BodyTraits:
        """A random adult: body size 0.92..1.08 of the defaults, each length +-3 %, placement and yaw random.

        Proportions that cannot hold every state (see :meth:`feasibility_margin`) are redrawn.
        """
        base = cls()
        lengths = [f.name for f in fields(cls) if f.name not in ("position", "yaw", "lean")]
        for _ in range(100):
            size = rng.uniform(0.92, 1.08)
            jitter = rng.normal(1.0, 0.03, size=len(lengths)).clip(0.92, 1.08)
            vals = {n: getattr(base, n) * size * j for n, j in zip(lengths, jitter)}
            vals["shoulder_width"] = max(vals["shoulder_width"], 0.30)
            pos = (rng.uniform(-0.3, 0.3), rng.uniform(-0.35, -0.1), rng.uniform(1.8, 2.8))
            try:
                yaw, lean = float(rng.uniform(-0.15, 0.15)), float(rng.uniform(0.0, 0.07))
                return cls(**vals, position=pos, yaw=yaw, lean=lean)
            except PerceptionError:
                continue
        raise PerceptionError("BodyTraits.sample: no feasible body in 100 draws")  # pragma: no cover


class _Geometry:
    """Body-frame geometry of one person: origin SpineBase, axes (right, up, forward)."""

    def __init__(self, tr: BodyTraits) -> None:
        self.tr = tr
        c, s = math.cos(tr.lean), math.sin(tr.lean)
        up = np.array([0.0, c, s])  # leaning torso axis
        self.spine_mid = up * tr.spine_lower
        self.spine_shoulder = up * (tr.spine_lower + tr.spine_upper)
        self.neck = up * (tr.spine_lower + tr.spine_upper + tr.neck)
        self.head = self.neck + up * tr.head
        drop = np.array([0.0, -c, -s]) * tr.shoulder_drop
        half = tr.shoulder_width / 2.0
        self.shoulders = np.stack(
            [self.spine_shoulder + drop + [-half, 0.0, 0.0], self.spine_shoulder + drop + [half, 0.0, 0.0]]
        )  # (2, 3): left, right
        self.u = tr.upper_arm
        self.f = tr.forearm + tr.hand  # elbow to hand
        # Closest hand-shoulder distance a posture may use: the elbow bent to no less than 40 deg.
        fold = float(np.sqrt(self.u**2 + self.f**2 - 2.0 * self.u * self.f * math.cos(math.radians(40.0))))
        self.d_min = max(abs(self.u - self.f) + 0.08, fold)
        self.d_max = _MAX_EXT * (self.u + self.f)

    def dy(self, hands: np.ndarray) -> float:
        """Centroid height above SpineMid, the perception reference (SPEC.md section 3) [m]."""
        return float((self.head[1] + hands[0, 1] + hands[1, 1]) / 3.0 - self.spine_mid[1])

    def hands_at(self, dy: float, l2: float, forward: float, dx: float = 0.0) -> np.ndarray:
        y = (3.0 * (dy + self.spine_mid[1]) - self.head[1]) / 2.0
        return np.array([[dx - l2 / 2.0, y, forward], [dx + l2 / 2.0, y, forward]])

    def hanging_hands(self, l2: float, forward: float, raise_by: float) -> np.ndarray:
        """Hands as low as the arms reach (``_MAX_EXT`` of full length), ``raise_by`` [m] higher."""
        out = np.empty((2, 3))
        for i, sign in enumerate((-1.0, 1.0)):
            sh = self.shoulders[i]
            lat = sign * l2 / 2.0 - sh[0]
            fwd = forward - sh[2]
            drop = math.sqrt(max(self.d_max**2 - lat * lat - fwd * fwd, 0.0))
            out[i] = [sign * l2 / 2.0, sh[1] - drop + raise_by, forward]
        return out

    def reach_ok(self, hands: np.ndarray) -> bool:
        d = np.linalg.norm(hands - self.shoulders, axis=1)
        return bool(((d <= self.d_max + 1e-9) & (d >= self.d_min)).all())

    def d_of_theta(self, theta: np.ndarray) -> np.ndarray:
        return np.sqrt(self.u**2 + self.f**2 - 2.0 * self.u * self.f * np.cos(theta))

    def lever(self, theta: np.ndarray) -> np.ndarray:
        """Hand displacement along the shoulder-hand line per radian of elbow angle [m/rad]."""
        return self.u * self.f * np.sin(theta) / self.d_of_theta(theta)

    def theta_of_d(self, d: np.ndarray) -> np.ndarray:
        c = (self.u**2 + self.f**2 - d * d) / (2.0 * self.u * self.f)
        return np.arccos(np.clip(c, -1.0, 1.0))


@dataclass
class _Segment:
    state: int  # index of BODY_STATE_TABLE
    mood: int
    k0: int  # first frame
    k1: int  # planned end frame (exclusive)
    start_dir: np.ndarray  # (2, 3) unit hand directions from the shoulders at k0
    start_d: np.ndarray  # (2,) reach at k0
    target_dir: np.ndarray  # (2, 3)
    target_d: np.ndarray  # (2,)
    t_move: float  # [s] direction transition
    t_reach: float  # [s] reach transition
    reach_linear: bool  # C/D: slow linear reach ramp
    kind: str  # "still", "pump", "ellipse"
    slow: bool  # a low-speed gesture (drifts into place; a pump keeps its hands slow)
    freq: float = 0.0
    amp: np.ndarray | None = None  # (2,) elbow amplitude [rad] or ellipse radii (2, 2) [m]
    phase: np.ndarray | None = None  # (2,)
    axes_sign: np.ndarray | None = None  # (2,) ellipse handedness per arm
    prev: _Segment | None = None  # for the fade-out of its motion


@dataclass(frozen=True)
class BodyChunk:
    """A rendered chunk of steps.

    Attributes:
        skeleton: The frames (dropped frames absent), times [s].
        states: Intended body state per step, shape (n,), ints 0..9 (A..J).
        t: Step start times, shape (n,), [s].
        moods: The mood of each step, shape (n,), 0 = positive, 1 = negative.
    """

    skeleton: SkeletonSequence
    states: np.ndarray
    t: np.ndarray
    moods: np.ndarray


class SyntheticBody:
    """A synthetic narrator whose body expresses a mood, rendered chunk by chunk at 30 Hz.

    Args:
        rng: Random generator; the body draws four independent child streams from it once.
        traits: The person; ``None`` draws one with :meth:`BodyTraits.sample`.
        noise_std: Extra white sensor noise per joint and axis [m], added to ``kinect_noise`` (default 0;
            the first version's only noise, 5 mm).
        drop_rate: Fraction of frames dropped (independently).
        hand_dropout_rate: Untracked episodes per second of each hand group (Wrist, Hand, HandTip, Thumb).
        limb_dropout_rate: Untracked episodes per second of each elbow/knee/ankle/foot.
        flaky_rate: Extra single-frame untracked probability of hand tips and thumbs.
        t0: Time of the first frame [s].
        kinect_noise: Joint-noise model (default :meth:`KinectNoise.fitted`, fitted to real NTU RGB+D
            recordings); ``None`` = only the white ``noise_std``.

    Raises:
        PerceptionError: A rate or noise level is out of range.
    """

    def __init__(
        self,
        rng: np.random.Generator,
        traits: BodyTraits | None = None,
        *,
        noise_std: float = DEFAULT_NOISE_STD,
        drop_rate: float = DEFAULT_DROP_RATE,
        hand_dropout_rate: float = 0.1,
        limb_dropout_rate: float = 0.02,
        flaky_rate: float = 0.03,
        t0: float = 0.0,
        kinect_noise: KinectNoise | None | str = "fitted",
    ) -> None:
        for name, v, hi in (
            ("noise_std", noise_std, 0.1),
            ("drop_rate", drop_rate, 0.5),
            ("hand_dropout_rate", hand_dropout_rate, 5.0),
            ("limb_dropout_rate", limb_dropout_rate, 5.0),
            ("flaky_rate", flaky_rate, 0.5),
        ):
            if not (math.isfinite(v) and 0.0 <= v <= hi):
                raise PerceptionError(f"SyntheticBody: {name} must be in [0, {hi}], got {v!r}")
        if not isinstance(rng, np.random.Generator):
            raise PerceptionError(f"SyntheticBody: rng must be a numpy Generator, got {type(rng).__name__}")
        r_traits, self._r_seg, self._r_noise, self._r_track, self._r_drop, r_kinect = rng.spawn(6)
        if isinstance(kinect_noise, str):
            if kinect_noise != "fitted":
                raise PerceptionError("SyntheticBody: kinect_noise must be a KinectNoise, None or 'fitted'")
            kinect_noise = KinectNoise.fitted()
        self.kinect_noise = kinect_noise
        self._kinect = None if kinect_noise is None else KinectNoiseProcess(kinect_noise, r_kinect)
        self.traits = traits if traits is not None else BodyTraits.sample(r_traits)
        self._geo = _Geometry(self.traits)
        self._still_joints = self._still_skeleton()
        self.noise_std = float(noise_std)
        self.drop_rate = float(drop_rate)
        self.t0 = float(t0)
        self._step = 0  # next step to render
        self._seg: _Segment | None = None
        # Slow sway of the whole body [m] and of the head [rad]: sums of sinusoids with random phases.
        self._sway_f = r_traits.uniform(0.08, 0.3, size=(2, 3))
        self._sway_ph = r_traits.uniform(0, 2 * np.pi, size=(2, 3))
        self._nod_f = r_traits.uniform(0.1, 0.5, size=2)
        self._nod_ph = r_traits.uniform(0, 2 * np.pi, size=2)
        self._still_ph = r_traits.uniform(0, 2 * np.pi, size=(2, 2))
        # Tracking: groups of joints that drop out together, their rate [1/s] and durations [s].
        groups = [np.array([JOINT_INDEX[n] for n in g]) for g in _HAND_GROUPS]
        groups += [np.array([JOINT_INDEX[n]]) for n in _LIMB_JOINTS]
        self._groups = groups
        self._group_p = np.array([hand_dropout_rate] * 2 + [limb_dropout_rate] * len(_LIMB_JOINTS)) / _FPS
        self._group_dur = np.array([(0.1, 0.4)] * 2 + [(0.1, 1.0)] * len(_LIMB_JOINTS))
        self._group_left = np.zeros(len(groups), dtype=np.int64)  # frames left in the current episode
        self._flaky = np.array([JOINT_INDEX[n] for n in _FLAKY_JOINTS])
        self._flaky_rate = float(flaky_rate)
        # Initial pose: arms hanging, hands beside the thighs.
        sw = self.traits.shoulder_width
        self._init_hands = self._geo.hanging_hands(sw + 0.1, forward=0.03, raise_by=0.02)

    # ---------------------------------------------------------------------------------------------- public
    @property
    def time(self) -> float:
        """Start time of the next step to render [s]."""
        return self.t0 + self._step * STATE_PERIOD

    def advance(self, mood: int | np.ndarray, duration: float | None = None) -> BodyChunk:
        """Render the next chunk.

        Args:
            mood: The mood (0 positive, 1 negative) of every step of the chunk, or one per step, shape (n,).
            duration: Chunk length [s], a whole number of 100 ms steps; default one step (or ``len(mood)``
                steps for an array).

        Returns:
            The chunk: frames at 30 Hz in ``[time, time + duration)`` minus dropped ones, and the intended
            state of each step.

        Raises:
            PerceptionError: Bad mood values or a duration that is not a positive multiple of 100 ms.
        """
        moods = np.atleast_1d(np.asarray(mood))
        if moods.ndim != 1 or moods.size == 0 or not np.isin(moods, (0, 1)).all():
            raise PerceptionError(
                f"SyntheticBody.advance: mood must be 0 (positive) or 1 (negative), got {mood!r}"
            )
        if duration is not None:
            n = round(duration / STATE_PERIOD)
            if n < 1 or abs(n * STATE_PERIOD - duration) > 1e-6:
                raise PerceptionError(
                    f"SyntheticBody.advance: duration must be a positive multiple of {STATE_PERIOD} s, "
                    f"got {duration!r}"
                )
            if moods.size == 1:
                moods = np.repeat(moods, n)
            elif moods.size != n:
                raise PerceptionError(f"SyntheticBody.advance: {moods.size} moods for {n} steps")
        moods = moods.astype(np.int64)
        return self._render(moods)

    # -------------------------------------------------------------------------------------------- segments
    def _new_segment(self, k0: int, mood: int) -> _Segment:
        r = self._r_seg
        state = int(r.choice(len(BODY_STATES), p=EMISSIONS[mood]))
        rule = BODY_STATE_TABLE[state]
        slow = rule["speed"] == "low"
        dur = _DUR_MIN + r.gamma(_DUR_SHAPE, _DUR_SCALE)
        k1 = k0 + _FPSTEP * max(1, int(round(dur / STATE_PERIOD)))
        geo = self._geo
        start_hands = self._hands_at_frame(k0)
        prev = self._seg
        if prev is not None:
            # The new base starts at the previous base; the previous gesture fades out on top of it.
            kk = np.array([k0])
            pd, pr = self._base(prev, (kk - prev.k0) / _FPS)
            start_hands = start_hands - self._offset(prev, kk, pd, pr)[0]
        v = start_hands - geo.shoulders
        start_d = np.linalg.norm(v, axis=1)
        start_dir = v / start_d[:, None]
        params: dict = {}
        if rule["motion"] == "still":
            target = self._posture(state, mood)
            kind = "still"
            params["phase"] = r.uniform(0, 2 * np.pi, size=2)
        else:
            base = _GESTURE_BASE[mood]
            dy_range = _GESTURE_DY_NORMAL if rule["height"] == "normal" else base["dy"]
            target = geo.hands_at(r.uniform(*dy_range), r.uniform(*base["l2"]), r.uniform(*base["fwd"]))
            if rule["direction_change"] == "high":
                p = _PUMP[rule["speed"]]
                kind = "pump"
                theta0 = np.deg2rad(r.uniform(*p["theta"]))
                params.update(
                    freq=r.uniform(*p["f"]),
                    amp=r.uniform(*p["a"], size=2),
                    phase=r.uniform(0, 2 * np.pi) + np.array([0.0, r.choice([0.0, np.pi])]),
                )
                d_target = np.full(2, float(geo.d_of_theta(theta0)))
            else:
                p = _ELLIPSE[rule["speed"]]
                kind = "ellipse"
                f = r.uniform(*p["f"])
                speed = r.uniform(*p["v"])
                aspect = r.uniform(*_ELLIPSE_ASPECT, size=2)
                rho_major = speed / (2 * np.pi * f * (1 + aspect) / 2)
                params.update(
                    freq=f,
                    amp=np.stack([rho_major, rho_major * aspect], axis=1),
                    phase=r.uniform(0, 2 * np.pi) + np.array([0.0, r.choice([0.0, np.pi])]),
                    axes_sign=np.array([1.0, r.choice([-1.0, 1.0])]),
                )
                d_target = np.linalg.norm(target - geo.shoulders, axis=1)
                d_target = np.clip(d_target, _ELLIPSE_MIN_REACH * geo.d_max, geo.d_max - 0.02)
            if slow:
                # Low-speed gestures start where the hands are and drift at most _SLOW_TRAVEL_MAX.
                delta = target - start_hands
                dist = np.linalg.norm(delta, axis=1, keepdims=True)
                target = start_hands + delta * np.minimum(1.0, _SLOW_TRAVEL_MAX / np.maximum(dist, 1e-9))
            tv = target - geo.shoulders
            target = geo.shoulders + tv / np.linalg.norm(tv, axis=1)[:, None] * d_target[:, None]
        tv = target - geo.shoulders
        target_d = np.linalg.norm(tv, axis=1)
        target_dir = tv / target_d[:, None]
        # Hand path: the arc around the shoulder combined with the change of reach.
        arc = np.arccos(np.clip((start_dir * target_dir).sum(-1), -1.0, 1.0)) * 0.5 * (start_d + target_d)
        travel = float(np.hypot(arc, target_d - start_d).max())
        t_move = float(np.clip(_TRANSITION[0] + _TRANSITION_PER_M * travel, *_TRANSITION))
        t_move = t_reach = max(t_move, 1.875 * travel / _TRANSITION_PEAK_SPEED)  # min-jerk peak = 1.875 mean
        d_change = float(np.abs(target_d - start_d).max())
        if slow and kind != "still":
            # A low-speed gesture drifts into place rather than jumping there.
            travel_dir = float(arc.max())
            t_move = max(t_move, travel_dir / _SLOW_TRAVEL_SPEED)
        if slow and kind == "pump":
            t_reach = float(np.clip(d_change / _PUMP_REACH_SPEED, *_PUMP_REACH_TIME))
        reach_linear = kind == "ellipse"
        if reach_linear:
            t_reach = max(_REACH_DRIFT_MIN, d_change / _REACH_DRIFT_SPEED)
        if prev is not None:
            # The fade-out needs the predecessor's own motion only: keep a copy without its history.
            prev = dataclasses.replace(prev, prev=None)
        return _Segment(
            state=state, mood=mood, k0=k0, k1=k1, start_dir=start_dir, start_d=start_d, target_dir=target_dir,
            target_d=target_d, t_move=t_move, t_reach=t_reach, reach_linear=reach_linear, kind=kind, slow=slow,
            prev=prev, **params,
        )  # fmt: skip

    def _posture(self, state: int, mood: int) -> np.ndarray:
        """Hand targets (2, 3) for a still state that meet its thresholds with margins."""
        r = self._r_seg
        geo = self._geo
        sw = self.traits.shoulder_width
        rule = BODY_STATE_TABLE[state]
        closed, opened, raised = rule["hands"] == "closed", rule["hands"] == "opened", rule["height"] == "raised"
        fwd_lo, fwd_hi = _FORWARD[rule["hands"], rule["height"]]
        for attempt in range(20):
            if closed:
                l2 = r.uniform(*_L2_CLOSED)
            elif opened:
                lo, hi = _L2_OPENED_EXTRA[mood]
                l2 = sw + _L2_OPENED_MARGIN + r.uniform(0.0, hi - lo) + max(lo - _L2_OPENED_MARGIN, 0.0)
            else:
                l2 = r.uniform(_L2_NEUTRAL_LO, sw - _L2_NEUTRAL_MARGIN)
            fwd = r.uniform(fwd_lo, fwd_hi)
            dx = r.normal(0.0, 0.01)
            if raised:
                hands = geo.hands_at(r.uniform(*_DY_RAISED[mood]), l2, fwd, dx)
            else:
                hands = geo.hanging_hands(l2, fwd, raise_by=r.uniform(*_NORMAL_RAISE))
                hands[:, 0] += dx
            if geo.reach_ok(hands) and self._posture_ok(hands, state):
                return hands
        # The traits guarantee the hardest case with the upper bounds; fall back to a safe pose.
        if closed:
            l2 = _L2_CLOSED[0]
        else:
            l2 = sw + 0.1 if opened else 0.5 * (_L2_NEUTRAL_LO + sw - _L2_NEUTRAL_MARGIN)
        if raised:
            return geo.hands_at(_DY_RAISED[1][1], l2, fwd_lo)
        return geo.hanging_hands(l2, fwd_lo, raise_by=0.0)

    def _posture_ok(self, hands: np.ndarray, state: int) -> bool:
        geo = self._geo
        dy = geo.dy(hands)
        l2 = float(np.linalg.norm(hands[0] - hands[1]))
        sw = self.traits.shoulder_width
        rule = BODY_STATE_TABLE[state]
        raised = rule["height"] == "raised"
        if raised and dy < RAISED_DY_MIN + _DY_RAISED_MARGIN:
            return False
        if not raised and dy > RAISED_DY_MIN - _DY_NORMAL_MARGIN:
            return False
        if rule["hands"] == "closed":
            return l2 <= L2_CLOSED_MAX - 0.035
        if rule["hands"] == "opened":
            return l2 >= sw + _L2_OPENED_MARGIN - 1e-9
        return _L2_NEUTRAL_LO - 1e-9 <= l2 <= sw - _L2_NEUTRAL_MARGIN + 1e-9

    # ------------------------------------------------------------------------------------------------ pose
    def _hands_at_frame(self, k: int) -> np.ndarray:
        """Noise-free hand positions (2, 3) in the body frame at frame ``k`` (continuity of a new segment)."""
        if self._seg is None:
            return self._init_hands.copy()
        return self._hands(self._seg, np.array([k]))[0]

    def _base(self, seg: _Segment, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Base hand directions (n, 2, 3) and reach (n, 2) at times ``tau`` [s] into the segment."""
        a = _minjerk(tau / seg.t_move)[:, None, None]
        d0, d1 = seg.start_dir, seg.target_dir
        omega = np.arccos(np.clip((d0 * d1).sum(-1), -1.0, 1.0))[None, :, None]  # (1, 2, 1)
        # Spherical interpolation (constant angular rate along the arc); nlerp for tiny arcs.
        so = np.sin(omega)
        safe = so > 1e-6
        wa = np.where(safe, np.sin((1.0 - a) * omega) / np.where(safe, so, 1.0), 1.0 - a)
        wb = np.where(safe, np.sin(a * omega) / np.where(safe, so, 1.0), a)
        direction = wa * d0 + wb * d1
        direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
        if seg.reach_linear:
            b = np.clip(tau / seg.t_reach, 0.0, 1.0)[:, None]
        else:
            b = _minjerk(tau / seg.t_reach)[:, None]
        reach = seg.start_d + b * (seg.target_d - seg.start_d)
        return direction, reach

    def _offset(self, seg: _Segment, k: np.ndarray, direction: np.ndarray, reach: np.ndarray) -> np.ndarray:
        """Gesture displacement (n, 2, 3) of ``seg`` at frames ``k`` around the given base pose."""
        geo = self._geo
        tau = (k - seg.k0) / _FPS
        env = _minjerk(tau / _FADE)[:, None]
        t_abs = (k / _FPS)[:, None]
        if seg.kind == "pump":
            theta_b = geo.theta_of_d(reach)
            amp = seg.amp
            if seg.slow:
                # A: while the arm is still more bent than its pumping pose (longer lever), pump less so
                # that the hands stay slow.
                lev_b = geo.lever(theta_b)
                ratio = np.divide(geo.lever(geo.theta_of_d(seg.target_d)), lev_b, out=np.ones_like(lev_b),
                                  where=lev_b > 1e-12)  # fmt: skip
                amp = amp * np.minimum(1.0, ratio)
            theta = theta_b + env * amp * np.sin(2 * np.pi * seg.freq * t_abs + seg.phase)
            theta = np.clip(theta, np.deg2rad(35.0), np.deg2rad(172.0))
            return direction * (geo.d_of_theta(theta) - reach)[..., None]
        e1, e2 = _tangent_axes(direction)
        if seg.kind == "ellipse":
            ph = 2 * np.pi * seg.freq * t_abs + seg.phase
            c = seg.amp[:, 0] * np.cos(ph)
            s = seg.amp[:, 1] * np.sin(ph) * seg.axes_sign
            tang = env[..., None] * (c[..., None] * e1 + s[..., None] * e2)
        else:
            ph = 2 * np.pi * np.array([0.23, 0.31]) * t_abs[..., None] + self._still_ph
            tang = env[..., None] * _STILL_SWAY * (np.sin(ph[..., :1]) * e1 + np.sin(ph[..., 1:]) * e2)
        # Move on the sphere of radius ``reach`` (the elbow angle stays fixed).
        p = direction * reach[..., None] + tang
        p *= (reach / np.linalg.norm(p, axis=-1))[..., None]
        return p - direction * reach[..., None]

    def _hands(self, seg: _Segment, k: np.ndarray) -> np.ndarray:
        """Hand positions (n, 2, 3) in the body frame at frames ``k`` (all within ``seg``)."""
        tau = (k - seg.k0) / _FPS
        direction, reach = self._base(seg, tau)
        hands = self._geo.shoulders + direction * reach[..., None] + self._offset(seg, k, direction, reach)
        prev = seg.prev
        if prev is not None and (tau < _FADE).any():
            w = 1.0 - _minjerk(tau / _FADE)
            sel = w > 0
            pd, pr = self._base(prev, (k[sel] - prev.k0) / _FPS)
            hands[sel] += w[sel, None, None] * self._offset(prev, k[sel], pd, pr)
        return hands

    # ---------------------------------------------------------------------------------------------- render
    def _render(self, moods: np.ndarray) -> BodyChunk:
        n = moods.size
        j0 = self._step
        states = np.empty(n, dtype=np.int64)
        pieces: list[tuple[_Segment, int, int]] = []  # (segment, first frame, end frame)
        for i in range(n):
            k = _FPSTEP * (j0 + i)
            seg = self._seg
            if seg is None or k >= seg.k1 or seg.mood != moods[i]:
                if seg is not None and k < seg.k1:
                    seg.k1 = k  # a mood change ends the segment
                self._seg = seg = self._new_segment(k, int(moods[i]))
            states[i] = seg.state
            if pieces and pieces[-1][0] is seg:
                pieces[-1] = (seg, pieces[-1][1], k + _FPSTEP)
            else:
                pieces.append((seg, k, k + _FPSTEP))
        self._step = j0 + n
        k_all = np.arange(_FPSTEP * j0, _FPSTEP * (j0 + n))
        hands = np.empty((k_all.size, 2, 3))
        for seg, ka, kb in pieces:
            ks = np.arange(ka, kb)
            hands[ks - k_all[0]] = self._hands(seg, ks)
        xyz = self._skeleton(k_all, hands)
        tracked = self._tracking(k_all.size)
        xyz += self._r_noise.normal(0.0, 1.0, size=xyz.shape) * self.noise_std
        if self._kinect is not None:
            xyz += self._kinect.sample(k_all.size)
        keep = self._r_drop.random(k_all.size) >= self.drop_rate
        t = self.t0 + k_all / _FPS
        seq = SkeletonSequence(t[keep], xyz[keep], tracked[keep])
        return BodyChunk(
            skeleton=seq,
            states=states,
            t=self.t0 + (j0 + np.arange(n)) * STATE_PERIOD,
            moods=moods.copy(),
        )

    def _skeleton(self, k: np.ndarray, hands: np.ndarray) -> np.ndarray:
        """All 25 joints (n, 25, 3) in the camera frame, noise-free."""
        geo = self._geo
        tr = self.traits
        n = k.size
        t = k / _FPS
        body = np.empty((n, N_JOINTS, 3))
        body[:] = self._still_joints  # trunk, shoulders and legs do not move in the body frame
        J = JOINT_INDEX
        # Head: slow nods (about the right axis) and side tilts, a few centimetres at most.
        nod = 0.08 * np.sin(2 * np.pi * self._nod_f[0] * t + self._nod_ph[0])
        tilt = 0.06 * np.sin(2 * np.pi * self._nod_f[1] * t + self._nod_ph[1])
        hv = geo.head - geo.neck
        cn, sn = np.cos(nod), np.sin(nod)
        body[:, J["Head"]] = geo.neck + np.stack(
            [hv[1] * np.sin(tilt), hv[1] * cn * np.cos(tilt) - hv[2] * sn, hv[2] * cn + hv[1] * sn], axis=1
        )
        # Arms: analytic IK, elbow toward a pole down, out and back.
        sh = geo.shoulders[None]
        v = hands - sh
        d = np.linalg.norm(v, axis=-1)
        dc = np.clip(d, geo.d_min - 0.05, geo.u + geo.f - 1e-6)
        nhat = v / d[..., None]
        hands = sh + nhat * dc[..., None]
        cos_b = (geo.u**2 + dc**2 - geo.f**2) / (2 * geo.u * dc)
        sin_b = np.sqrt(np.clip(1.0 - cos_b**2, 0.0, 1.0))
        pole = np.array([[-0.45, -1.0, -0.25], [0.45, -1.0, -0.25]])[None]
        m = pole - (pole * nhat).sum(-1, keepdims=True) * nhat
        m /= np.linalg.norm(m, axis=-1, keepdims=True)
        elbows = sh + geo.u * (cos_b[..., None] * nhat + sin_b[..., None] * m)
        fore = hands - elbows
        fore_dir = fore / np.linalg.norm(fore, axis=-1, keepdims=True)
        wrists = elbows + fore_dir * tr.forearm
        tips = hands + fore_dir * tr.hand_tip
        side = _cross(fore_dir, m)  # thumb points across the palm
        side *= np.array([1.0, -1.0])[None, :, None]
        thumbs = hands + tr.thumb * (0.5 * fore_dir + 0.866 * side)
        for i, s in enumerate(("Left", "Right")):
            body[:, J[f"Elbow{s}"]] = elbows[:, i]
            body[:, J[f"Wrist{s}"]] = wrists[:, i]
            body[:, J[f"Hand{s}"]] = hands[:, i]
            body[:, J[f"HandTip{s}"]] = tips[:, i]
            body[:, J[f"Thumb{s}"]] = thumbs[:, i]
        # Postural sway: a slow translation of the whole body, and a slight sway of the upper body.
        sway = 0.004 * np.sin(2 * np.pi * self._sway_f[0] * t[:, None] + self._sway_ph[0])
        body += sway[:, None, :]
        # Body frame (right, up, forward) -> camera (x, y, z) with yaw about the vertical.
        cy, sy = math.cos(tr.yaw), math.sin(tr.yaw)
        rot = np.array([[cy, 0.0, -sy], [0.0, 1.0, 0.0], [sy, 0.0, cy]]) @ np.diag([1.0, 1.0, -1.0])
        return body @ rot.T + np.asarray(tr.position)

    def _still_skeleton(self) -> np.ndarray:
        """The joints (25, 3) that stay put in the body frame (trunk, shoulders, legs); zero elsewhere."""
        geo = self._geo
        tr = self.traits
        body = np.zeros((N_JOINTS, 3))
        J = JOINT_INDEX
        body[J["SpineMid"]] = geo.spine_mid
        body[J["SpineShoulder"]] = geo.spine_shoulder
        body[J["Neck"]] = geo.neck
        body[J["ShoulderLeft"]] = geo.shoulders[0]
        body[J["ShoulderRight"]] = geo.shoulders[1]
        for s, sign in (("Left", -1.0), ("Right", 1.0)):
            hip = np.array([sign * tr.hip_width / 2, -0.06 * tr.thigh / 0.42, 0.0])
            knee = hip + [0.0, -tr.thigh, 0.02]
            ankle = knee + [0.0, -tr.shin, -0.03]
            foot = ankle + [sign * 0.02, -0.04, tr.foot]
            body[J[f"Hip{s}"]] = hip
            body[J[f"Knee{s}"]] = knee
            body[J[f"Ankle{s}"]] = ankle
            body[J[f"Foot{s}"]] = foot
        return body

    def _tracking(self, n: int) -> np.ndarray:
        tracked = np.ones((n, N_JOINTS), dtype=bool)
        g = len(self._groups)
        # One draw per frame, in frame order, so that chunking does not change the stream.
        draws = self._r_track.random((n, 2 * g + self._flaky.size))
        u = draws[:, : 2 * g].reshape(n, g, 2)
        flaky = draws[:, 2 * g :] < self._flaky_rate
        tracked[:, self._flaky] &= ~flaky
        left = self._group_left
        lo, hi = self._group_dur[:, 0], self._group_dur[:, 1]
        for i in range(n):
            start = (left == 0) & (u[i, :, 0] < self._group_p)
            if start.any():
                dur = lo + (hi - lo) * u[i, :, 1]
                left = np.where(start, np.maximum(1, np.rint(dur * _FPS).astype(np.int64)), left)
            off = left > 0
            if off.any():
                for gi in np.flatnonzero(off):
                    tracked[i, self._groups[gi]] = False
                left = left - off
        self._group_left = left
        return tracked


def _tangent_axes(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to ``direction`` (..., 3): roughly horizontal and roughly vertical."""
    # e1 = up x direction with up = +y
    e1 = np.stack([direction[..., 2], np.zeros(direction.shape[:-1]), -direction[..., 0]], axis=-1)
    n1 = np.sqrt((e1 * e1).sum(-1, keepdims=True))
    e1 = np.where(n1 > 1e-6, e1 / np.maximum(n1, 1e-12), np.array([1.0, 0.0, 0.0]))
    e2 = _cross(direction, e1)
    return e1, e2


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` along the last axis without its axis juggling (it dominates small batches)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def synthesize_body(
    moods: np.ndarray,
    rng: np.random.Generator,
    *,
    traits: BodyTraits | None = None,
    noise_std: float = DEFAULT_NOISE_STD,
    drop_rate: float = DEFAULT_DROP_RATE,
    hand_dropout_rate: float = 0.1,
    limb_dropout_rate: float = 0.02,
    flaky_rate: float = 0.03,
    t0: float = 0.0,
    kinect_noise: KinectNoise | None | str = "fitted",
) -> tuple[SkeletonSequence, np.ndarray]:
    """Render a whole mood sequence (one mood per 100 ms step) with a :class:`SyntheticBody`.

    Args:
        moods: Mood per step, shape (N,), 0 = positive, 1 = negative.
        rng: Random generator.
        traits: The person (``None`` = drawn from ``rng``).
        noise_std: Extra white sensor noise per joint and axis [m] (on top of ``kinect_noise``).
        drop_rate: Fraction of dropped frames.
        hand_dropout_rate: Untracked episodes per second of each hand group.
        limb_dropout_rate: Untracked episodes per second of each other limb joint.
        flaky_rate: Single-frame untracked probability of hand tips and thumbs.
        t0: Time of the first frame [s].
        kinect_noise: Joint-noise model; see :class:`SyntheticBody`.

    Returns:
        ``(skeleton, intended_states)``: 30 Hz frames over ``N * 0.1`` s, and the intended state per step,
        shape (N,), ints 0..9 (A..J).
    """
    body = SyntheticBody(
        rng,
        traits,
        noise_std=noise_std,
        drop_rate=drop_rate,
        hand_dropout_rate=hand_dropout_rate,
        limb_dropout_rate=limb_dropout_rate,
        flaky_rate=flaky_rate,
        t0=t0,
        kinect_noise=kinect_noise,
    )
    moods = np.asarray(moods)
    if moods.size == 0:
        return SkeletonSequence.empty(), np.zeros(0, dtype=np.int64)
    chunk = body.advance(moods)
    return chunk.skeleton, chunk.states
