"""The synthetic person's body: proportions, the postures of the still states, and the 25 Kinect joints.

A body (:class:`BodyTraits`) is a standing adult facing the sensor with realistic, per-person bone lengths;
:class:`BodyGeometry` is its body frame (origin SpineBase, axes right, up, forward); :func:`still_posture`
places both hands so that a still state's thresholds hold with a margin; :class:`BodySkeleton` turns hand
positions into all 25 joints in the camera frame (analytic two-link arm IK, head motion, postural sway).
Design notes: ``docs/synthetic_person.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from perception.errors import PerceptionError
from perception.streams.skeleton import JOINT_INDEX, N_JOINTS
from perception.thesis import KINECT_FPS, L2_CLOSED_MAX, RAISED_DY_MIN, BodyStateRule

__all__ = ["BodyGeometry", "BodySkeleton", "BodyTraits", "posture_ok", "still_posture"]

# Posture margins from the thresholds [m].
DY_RAISED_MARGIN = 0.03
DY_NORMAL_MARGIN = 0.025
L2_CLOSED = (0.08, 0.15)
L2_NEUTRAL_LO = 0.23
L2_NEUTRAL_MARGIN = 0.04
L2_OPENED_MARGIN = 0.06
# Raised-posture centroid height above SpineMid by mood [m], how far normal-height (hanging) hands are raised
# [m], and opened-posture width beyond the shoulders [m].
DY_RAISED = ((0.28, 0.44), (0.18, 0.26))
NORMAL_RAISE = (0.0, 0.2)
L2_OPENED_EXTRA = ((0.12, 0.40), (0.06, 0.20))
# Forward offset of the hands by still posture (hands, height) [m] (hands ahead of the pelvis).
FORWARD = {
    ("closed", "raised"): (0.18, 0.26), ("opened", "normal"): (0.0, 0.06), ("neutral", "raised"): (0.12, 0.22),
    ("closed", "normal"): (0.08, 0.12), ("opened", "raised"): (0.05, 0.20), ("neutral", "normal"): (0.06, 0.12),
}  # fmt: skip
MAX_EXT = 0.97  # fraction of full reach used by hanging arms
_FPS = KINECT_FPS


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
                f"{RAISED_DY_MIN} m - {DY_NORMAL_MARGIN} m (margin {margin:.3f} m); lengthen the arms or "
                f"shorten the torso"
            )

    @property
    def reach(self) -> float:
        """Shoulder to hand (palm centre) with a straight arm [m]."""
        return self.upper_arm + self.forearm + self.hand

    def feasibility_margin(self) -> float:
        """How far below the normal-form limit the hardest still posture (H: closed, normal) can go [m]."""
        geo = BodyGeometry(self)
        hands = geo.hanging_hands(l2=L2_CLOSED[1], forward=FORWARD["closed", "normal"][1], raise_by=0.0)
        dy = geo.dy(hands)
        return (RAISED_DY_MIN - DY_NORMAL_MARGIN) - dy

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


class BodyGeometry:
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
        self.d_max = MAX_EXT * (self.u + self.f)

    def dy(self, hands: np.ndarray) -> float:
        """Centroid height above SpineMid, the reference perception measures dy from [m]."""
        return float((self.head[1] + hands[0, 1] + hands[1, 1]) / 3.0 - self.spine_mid[1])

    def hands_at(self, dy: float, l2: float, forward: float, dx: float = 0.0) -> np.ndarray:
        """Hands (2, 3) level with each other giving centroid height ``dy`` and distance ``l2`` [m]."""
        y = (3.0 * (dy + self.spine_mid[1]) - self.head[1]) / 2.0
        return np.array([[dx - l2 / 2.0, y, forward], [dx + l2 / 2.0, y, forward]])

    def hanging_hands(self, l2: float, forward: float, raise_by: float) -> np.ndarray:
        """Hands as low as the arms reach (``MAX_EXT`` of full length), ``raise_by`` [m] higher."""
        out = np.empty((2, 3))
        for i, sign in enumerate((-1.0, 1.0)):
            sh = self.shoulders[i]
            lat = sign * l2 / 2.0 - sh[0]
            fwd = forward - sh[2]
            drop = math.sqrt(max(self.d_max**2 - lat * lat - fwd * fwd, 0.0))
            out[i] = [sign * l2 / 2.0, sh[1] - drop + raise_by, forward]
        return out

    def reach_ok(self, hands: np.ndarray) -> bool:
        """Both hands (2, 3) within the arms' reach (not too far, not too folded)."""
        d = np.linalg.norm(hands - self.shoulders, axis=1)
        return bool(((d <= self.d_max + 1e-9) & (d >= self.d_min)).all())

    def d_of_theta(self, theta: np.ndarray) -> np.ndarray:
        """Shoulder-hand distance [m] at elbow angle ``theta`` [rad]."""
        return np.sqrt(self.u**2 + self.f**2 - 2.0 * self.u * self.f * np.cos(theta))

    def lever(self, theta: np.ndarray) -> np.ndarray:
        """Hand displacement along the shoulder-hand line per radian of elbow angle [m/rad]."""
        return self.u * self.f * np.sin(theta) / self.d_of_theta(theta)

    def theta_of_d(self, d: np.ndarray) -> np.ndarray:
        """Elbow angle [rad] giving shoulder-hand distance ``d`` [m]."""
        c = (self.u**2 + self.f**2 - d * d) / (2.0 * self.u * self.f)
        return np.arccos(np.clip(c, -1.0, 1.0))


def still_posture(geo: BodyGeometry, rule: BodyStateRule, mood: int, r: np.random.Generator) -> np.ndarray:
    """Hand targets (2, 3) in the body frame for a still state that meet its thresholds with margins.

    Args:
        geo: The body.
        rule: The state (its ``hands`` and ``height`` conditions).
        mood: 0 positive, 1 negative (raised hands higher and opened ones wider when positive).
        r: Random source.
    """
    sw = geo.tr.shoulder_width
    closed, opened, raised = rule["hands"] == "closed", rule["hands"] == "opened", rule["height"] == "raised"
    fwd_lo, fwd_hi = FORWARD[rule["hands"], rule["height"]]
    for attempt in range(20):
        if closed:
            l2 = r.uniform(*L2_CLOSED)
        elif opened:
            lo, hi = L2_OPENED_EXTRA[mood]
            l2 = sw + L2_OPENED_MARGIN + r.uniform(0.0, hi - lo) + max(lo - L2_OPENED_MARGIN, 0.0)
        else:
            l2 = r.uniform(L2_NEUTRAL_LO, sw - L2_NEUTRAL_MARGIN)
        fwd = r.uniform(fwd_lo, fwd_hi)
        dx = r.normal(0.0, 0.01)
        if raised:
            hands = geo.hands_at(r.uniform(*DY_RAISED[mood]), l2, fwd, dx)
        else:
            hands = geo.hanging_hands(l2, fwd, raise_by=r.uniform(*NORMAL_RAISE))
            hands[:, 0] += dx
        if geo.reach_ok(hands) and posture_ok(geo, hands, rule):
            return hands
    # The traits guarantee the hardest case with the upper bounds; fall back to a safe pose.
    if closed:
        l2 = L2_CLOSED[0]
    else:
        l2 = sw + 0.1 if opened else 0.5 * (L2_NEUTRAL_LO + sw - L2_NEUTRAL_MARGIN)
    if raised:
        return geo.hands_at(DY_RAISED[1][1], l2, fwd_lo)
    return geo.hanging_hands(l2, fwd_lo, raise_by=0.0)

def posture_ok(geo: BodyGeometry, hands: np.ndarray, rule: BodyStateRule) -> bool:
    """The hands (2, 3) meet the still state's thresholds with the margins."""
    dy = geo.dy(hands)
    l2 = float(np.linalg.norm(hands[0] - hands[1]))
    sw = geo.tr.shoulder_width
    raised = rule["height"] == "raised"
    if raised and dy < RAISED_DY_MIN + DY_RAISED_MARGIN:
        return False
    if not raised and dy > RAISED_DY_MIN - DY_NORMAL_MARGIN:
        return False
    if rule["hands"] == "closed":
        return l2 <= L2_CLOSED_MAX - 0.035
    if rule["hands"] == "opened":
        return l2 >= sw + L2_OPENED_MARGIN - 1e-9
    return L2_NEUTRAL_LO - 1e-9 <= l2 <= sw - L2_NEUTRAL_MARGIN + 1e-9


class BodySkeleton:
    """The 25 Kinect joints of a body over time, from its hand positions.

    Args:
        geo: The body.
        sway: Postural sway: frequencies [Hz] and phases [rad] of the whole body's slow translation, each
            (2, 3) (the first rows are used).
        nod: Head nods and side tilts: frequencies [Hz] and phases [rad], each (2,).
    """

    def __init__(self, geo: BodyGeometry, sway: tuple[np.ndarray, np.ndarray],
                 nod: tuple[np.ndarray, np.ndarray]) -> None:  # fmt: skip
        self.geo = geo
        self.traits = geo.tr
        self._sway_f, self._sway_ph = sway
        self._nod_f, self._nod_ph = nod
        self._still_joints = self._still_skeleton()

    def joints(self, k: np.ndarray, hands: np.ndarray) -> np.ndarray:
        """All 25 joints (n, 25, 3) in the camera frame, noise-free, at frames ``k`` with ``hands`` (n, 2, 3)."""
        geo = self.geo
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
        side = cross3(fore_dir, m)  # thumb points across the palm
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
        geo = self.geo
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


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` along the last axis without its axis juggling (it dominates small batches)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)
