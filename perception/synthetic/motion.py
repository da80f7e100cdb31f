"""How the synthetic person moves: minimum-jerk transitions into each body state, then the state's gesture.

Still states hold a posture (:func:`~perception.synthetic.anatomy.still_posture`) with a slight sway; A and B
pump both elbows (high direction change), C and D circle the hands on ellipses at a fixed elbow angle (low
direction change); the slow gestures drift into place. :class:`HandMotion` gives the hand positions of a
:class:`Segment` at any frame. Design notes and the measured speeds: ``docs/synthetic_person.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from perception.profiles import MIN_JERK_PEAK_SPEED, min_jerk
from perception.synthetic.anatomy import (
    DY_NORMAL_MARGIN,
    BodyGeometry,
    cross3,
    still_posture,
)
from perception.thesis import BODY_STATE_TABLE, KINECT_FPS, RAISED_DY_MIN

__all__ = ["HandMotion", "Segment"]

_FPS = KINECT_FPS

# Gesture base pose by mood: centroid height above SpineMid dy [m], hand distance l2 [m], hands forward [m].
_GESTURE_BASE = (
    {"dy": (0.36, 0.46), "l2": (0.60, 0.85), "fwd": (0.04, 0.12)},
    {"dy": (0.20, 0.28), "l2": (0.34, 0.50), "fwd": (0.20, 0.30)},
)
# Gesture base height of a mobile state whose condition asks for normal height (no thesis state does; the
# thesis' gestures are all raised): centroid height above SpineMid [m], hands about at the waist.
_GESTURE_DY_NORMAL = (0.02, RAISED_DY_MIN - DY_NORMAL_MARGIN - 0.03)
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


@dataclass
class Segment:
    """One performed body state: its frames, the hands' start and target, and its motion."""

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
    prev: Segment | None = None  # for the fade-out of its motion


class HandMotion:
    """Both hands of one body over time, segment by segment (body frame: SpineBase; right, up, forward).

    Args:
        geo: The body.
        rng: Random source of the segments' targets and gesture parameters (the state process draws each
            segment's state and length from the same stream first).
        still_phase: Phases (2, 2) [rad] of the still hands' sway.
        rest_hands: Hand positions (2, 3) before the first segment.
    """

    def __init__(self, geo: BodyGeometry, rng: np.random.Generator, still_phase: np.ndarray,
                 rest_hands: np.ndarray) -> None:  # fmt: skip
        self._geo = geo
        self._r = rng
        self._still_ph = still_phase
        self.rest_hands = rest_hands

    def segment(self, k0: int, k1: int, state: int, mood: int, prev: Segment | None) -> Segment:
        """The segment performing ``state`` over frames ``k0 .. k1 - 1``, from where ``prev`` leaves the hands.

        Args:
            k0: First frame.
            k1: Planned end frame (exclusive).
            state: Index of ``BODY_STATE_TABLE``.
            mood: 0 positive, 1 negative.
            prev: The segment before (None: the hands start from the rest pose).
        """
        r = self._r
        rule = BODY_STATE_TABLE[state]
        slow = rule["speed"] == "low"
        geo = self._geo
        start_hands = self._hands_at_frame(k0, prev)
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
            target = still_posture(geo, rule, mood, r)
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
        t_move = t_reach = max(t_move, MIN_JERK_PEAK_SPEED * travel / _TRANSITION_PEAK_SPEED)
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
        return Segment(
            state=state, mood=mood, k0=k0, k1=k1, start_dir=start_dir, start_d=start_d, target_dir=target_dir,
            target_d=target_d, t_move=t_move, t_reach=t_reach, reach_linear=reach_linear, kind=kind,
            slow=slow,
            prev=prev, **params,
        )  # fmt: skip

    def _hands_at_frame(self, k: int, current: Segment | None) -> np.ndarray:
        """Noise-free hand positions (2, 3) in the body frame at frame ``k`` (continuity of a new segment)."""
        if current is None:
            return self.rest_hands.copy()
        return self.hands(current, np.array([k]))[0]

    def _base(self, seg: Segment, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Base hand directions (n, 2, 3) and reach (n, 2) at times ``tau`` [s] into the segment."""
        a = min_jerk(tau / seg.t_move)[:, None, None]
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
            b = min_jerk(tau / seg.t_reach)[:, None]
        reach = seg.start_d + b * (seg.target_d - seg.start_d)
        return direction, reach

    def _offset(self, seg: Segment, k: np.ndarray, direction: np.ndarray, reach: np.ndarray) -> np.ndarray:
        """Gesture displacement (n, 2, 3) of ``seg`` at frames ``k`` around the given base pose."""
        geo = self._geo
        tau = (k - seg.k0) / _FPS
        env = min_jerk(tau / _FADE)[:, None]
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

    def hands(self, seg: Segment, k: np.ndarray) -> np.ndarray:
        """Hand positions (n, 2, 3) in the body frame at frames ``k`` (all within ``seg``)."""
        tau = (k - seg.k0) / _FPS
        direction, reach = self._base(seg, tau)
        hands = self._geo.shoulders + direction * reach[..., None] + self._offset(seg, k, direction, reach)
        prev = seg.prev
        if prev is not None and (tau < _FADE).any():
            w = 1.0 - min_jerk(tau / _FADE)
            sel = w > 0
            pd, pr = self._base(prev, (k[sel] - prev.k0) / _FPS)
            hands[sel] += w[sel, None, None] * self._offset(prev, k[sel], pd, pr)
        return hands


def _tangent_axes(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to ``direction`` (..., 3): roughly horizontal and roughly vertical."""
    # e1 = up x direction with up = +y
    e1 = np.stack([direction[..., 2], np.zeros(direction.shape[:-1]), -direction[..., 0]], axis=-1)
    n1 = np.sqrt((e1 * e1).sum(-1, keepdims=True))
    e1 = np.where(n1 > 1e-6, e1 / np.maximum(n1, 1e-12), np.array([1.0, 0.0, 0.0]))
    e2 = cross3(direction, e1)
    return e1, e2
