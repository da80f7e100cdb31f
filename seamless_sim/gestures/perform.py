"""Gestures on the twin: plans executed through the servos, measured through perception's LMA features."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import mujoco
import numpy as np

from perception.lma import LMAFeatures, lma_features_from_points
from perception.states import classify
from perception.thesis import BODY_STATES
from seamless_sim.errors import InvalidInputError, SeamlessError
from seamless_sim.gestures._joints import N_JOINTS
from seamless_sim.gestures.collision import CollisionChecker, park_ball, robot_geom_mask
from seamless_sim.gestures.genome import LMA_AXES, SPINE_BASE, check_genome, check_mood
from seamless_sim.gestures.plan import GestureConfig, GesturePlan, InfeasibleGestureError, plan_gesture
from seamless_sim.gestures.style import MOOD_STYLES
from seamless_sim.twin import Twin

__all__ = [
    "EyeAnimator",
    "GestureEvaluator",
    "GestureFeatures",
    "GestureResult",
    "perform_gesture",
    "summarize_features",
]


@dataclass(frozen=True)
class GestureFeatures:
    """Executed LMA features of a gesture, summarised over its measurement window (the steady loops).

    Attributes:
        dx, dy, dz: Mean triangle centroid offsets from SPINE_BASE [m] (LMA axes).
        l1, l2, l3: Mean triangle sides head-left hand, hand-hand, right hand-head [m].
        shoulder_width: Robot shoulder width [m].
        speed: Mean of the per-step both-hand speed [m/s].
        motion: Mean of the per-step moving-gate speed [m/s].
        direction_change: Mean per-step elbow direction-change magnitude [rad].
        state_counts: Steps per body state A..J (10 ints) in the window.
        n_steps: Valid 100 ms steps in the window.
        centroid_error: Largest per-step distance [m] between the measured centroid and the genes.
        tracking_error: Largest joint tracking error (target - measured) during the gesture [rad].
        n_contacts: Control steps with a robot contact during execution.
    """

    dx: float
    dy: float
    dz: float
    l1: float
    l2: float
    l3: float
    shoulder_width: float
    speed: float
    motion: float
    direction_change: float
    state_counts: tuple[int, ...]
    n_steps: int
    centroid_error: float
    tracking_error: float
    n_contacts: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        d = asdict(self)
        d["state_counts"] = list(self.state_counts)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> GestureFeatures:
        """Inverse of :meth:`to_dict`.

        Raises:
            InvalidInputError: A field is missing.
        """
        names = [f for f in cls.__dataclass_fields__]
        missing = [n for n in names if n not in d]
        if missing:
            raise InvalidInputError(f"gesture features: missing {', '.join(missing)}")
        kw = {n: d[n] for n in names}
        kw["state_counts"] = tuple(int(x) for x in d["state_counts"])
        kw["n_steps"], kw["n_contacts"] = int(d["n_steps"]), int(d["n_contacts"])
        return cls(**kw)

    @property
    def state_fractions(self) -> np.ndarray:
        """Share of the window's steps per body state A..J (10,)."""
        c = np.asarray(self.state_counts, dtype=float)
        return c / max(c.sum(), 1.0)


@dataclass(frozen=True)
class GestureResult:
    """A gesture executed on the twin: what the simulation measured, per control step.

    Attributes:
        plan: The plan that was executed.
        t: Times (N,) [s].
        q: Measured joint angles (N, 16) [rad], ``robot.JOINT_NAMES`` order.
        targets: Targets sent (N, 16) [rad] (after the twin's hall-count quantization).
        qpos: Full MuJoCo ``qpos`` (N, nq) (for replays).
        points: Measured positions (N, 3) [m] in the robot frame by name: ``head``, ``left_hand``,
            ``right_hand``, ``left_shoulder``, ``right_shoulder``, ``left_elbow``, ``right_elbow``,
            ``left_wrist``, ``right_wrist``.
        contacts: ``(time [s], geom1, geom2)`` of each new robot contact during execution.
        lma: Per-100-ms LMA features of the whole run (``perception.lma.LMAFeatures``).
        states: Body-state labels per LMA step (-1 = invalid).
        features: Summary over the measurement window.
    """

    plan: GesturePlan
    t: np.ndarray
    q: np.ndarray
    targets: np.ndarray
    qpos: np.ndarray
    points: dict[str, np.ndarray]
    contacts: tuple[tuple[float, str, str], ...]
    lma: LMAFeatures
    states: np.ndarray
    features: GestureFeatures


_POINT_BODIES = {
    "left_shoulder": "left_q1_link",
    "right_shoulder": "right_q1_link",
    "left_elbow": "left_q3_link",
    "right_elbow": "right_q3_link",
    "left_wrist": "left_q5_link",
    "right_wrist": "right_q5_link",
}


class EyeAnimator:
    """Draws the eye channel on the head screen by moving/resizing the (visual-only) eye geoms of a model."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.ids = []
        for name in ("left_eye", "right_eye"):
            try:
                self.ids.append(model.geom(name).id)
            except KeyError:
                pass
        self.base_pos = model.geom_pos[self.ids].copy()
        self.base_size = model.geom_size[self.ids].copy()
        self.base_rgba = model.geom_rgba[self.ids].copy()
        R = np.zeros(9)
        s = model.site("head").id
        mujoco.mju_quat2Mat(R, model.site_quat[s])
        R = R.reshape(3, 3)
        self.side, self.up = R[:, 1], R[:, 2]  # head-site y (left) and z (up) in the eyes' body frame

    def apply(self, eyes: np.ndarray, rgba: Sequence[float] | None) -> None:
        """Draw one eye-channel sample (3,): gaze side [m], gaze up [m], radius [m]; ``rgba`` None = rest colour."""
        if not self.ids:
            return
        m = self.model
        m.geom_pos[self.ids] = self.base_pos + eyes[0] * self.side + eyes[1] * self.up
        m.geom_size[self.ids, 0] = eyes[2]
        m.geom_rgba[self.ids] = self.base_rgba if rgba is None else np.asarray(rgba)

    def restore(self) -> None:
        """Put the eye geoms back as the model had them."""
        if not self.ids:
            return
        m = self.model
        m.geom_pos[self.ids] = self.base_pos
        m.geom_size[self.ids] = self.base_size
        m.geom_rgba[self.ids] = self.base_rgba


def perform_gesture(
    plan: GesturePlan, twin: Twin | None = None, *, frame_callback: Callable[[Twin, int], None] | None = None
) -> GestureResult:
    """Execute a plan on the twin through its servos and measure the executed LMA features.

    The twin is reset to ``home`` (ball parked in box A) and the plan's targets are sent one per control
    period; every period the simulated sites and link origins are recorded. The head-screen eyes follow the
    plan's eye channel (drawn by moving the visual eye geoms; restored afterwards).

    Args:
        plan: From :func:`plan_gesture`.
        twin: A ``seamless_sim.twin.Twin`` at the plan's control rate (one is made when None).
        frame_callback: Called as ``frame_callback(twin, k)`` after control step ``k`` (e.g. to render).

    Returns:
        The measured result.

    Raises:
        InvalidInputError: The twin's control rate differs from the plan's.
    """
    own = twin is None
    if own:
        twin = Twin(control_rate=plan.config.control_rate)
    if abs(twin.control_rate - plan.config.control_rate) > 1e-9:
        raise InvalidInputError(
            f"twin control rate {twin.control_rate} Hz differs from the plan's {plan.config.control_rate} Hz"
        )
    m, d = twin.model, twin.data
    twin.reset("home")
    park_ball(m, d)
    twin.set_joint_positions(plan.targets[0])
    robot_geoms = robot_geom_mask(m)
    floor = m.geom("floor").id if "floor" in [m.geom(i).name for i in range(m.ngeom)] else -1
    body_ids = {k: m.body(b).id for k, b in _POINT_BODIES.items()}
    eyes = EyeAnimator(m)
    style = MOOD_STYLES[plan.mood]
    n = len(plan.t)
    q = np.empty((n, N_JOINTS))
    targets = np.empty((n, N_JOINTS))
    qpos = np.empty((n, m.nq))
    pts = {k: np.empty((n, 3)) for k in ("head", "left_hand", "right_hand", *_POINT_BODIES)}
    contacts: list[tuple[float, str, str]] = []
    seen: set[tuple[str, str]] = set()
    t0 = twin.time

    def record(k: int) -> None:
        q[k] = twin.joint_positions()
        targets[k] = twin.targets
        qpos[k] = d.qpos
        for s in ("head", "left_hand", "right_hand"):
            pts[s][k] = twin.site_pose(s)[:3, 3]
        for key, b in body_ids.items():
            pts[key][k] = d.xpos[b]
        for c in d.contact[: d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if g1 == floor or g2 == floor or not (robot_geoms[g1] or robot_geoms[g2]) or c.dist > 0:
                continue
            pair = (m.geom(g1).name, m.geom(g2).name)
            if pair not in seen:
                seen.add(pair)
                contacts.append((twin.time - t0, *pair))
            n_contact_steps[0] += 1

    n_contact_steps = [0]
    try:
        eyes.apply(plan.eyes[0], style.eye_rgba if plan.segment[0] == 1 else None)
        record(0)
        for k in range(1, n):
            twin.set_targets(plan.targets[k], clip=True)
            eyes.apply(plan.eyes[k], style.eye_rgba if plan.segment[k] in (0, 1, 2) else None)
            twin.step()
            record(k)
            if frame_callback is not None:
                frame_callback(twin, k)
    finally:
        eyes.restore()
        if own:
            twin.close()
    t = plan.t.copy()
    ref = np.broadcast_to(SPINE_BASE, (n, 3))
    lma = lma_features_from_points(
        t,
        pts["head"],
        pts["left_hand"],
        pts["right_hand"],
        pts["left_shoulder"],
        pts["right_shoulder"],
        ref,
        left_elbow=pts["left_elbow"],
        right_elbow=pts["right_elbow"],
        left_wrist=pts["left_wrist"],
        right_wrist=pts["right_wrist"],
        axes=LMA_AXES,
        t0=0.0,
    )
    labels, _ = classify(lma)
    feats = summarize_features(plan, lma, labels, q=q, targets=targets, n_contacts=n_contact_steps[0])
    return GestureResult(plan, t, q, targets, qpos, pts, tuple(contacts), lma, labels, feats)


def summarize_features(
    plan: GesturePlan,
    lma: LMAFeatures,
    labels: np.ndarray,
    *,
    q: np.ndarray | None = None,
    targets: np.ndarray | None = None,
    n_contacts: int = 0,
) -> GestureFeatures:
    """Summarise per-step LMA features over the plan's measurement window.

    Args:
        plan: The plan (for its window and genes).
        lma: ``perception.lma.LMAFeatures`` of the run.
        labels: Body-state labels per step (-1 = invalid).
        q: Measured joint angles (N, 16), for the tracking error (0 when None).
        targets: Targets sent (N, 16).
        n_contacts: Control steps with a contact.

    Returns:
        The summary.

    Raises:
        SeamlessError: No valid step in the window.
    """
    start, end = plan.measure_window
    t = np.asarray(lma.t)
    sel = (t >= start - 1e-9) & (t + 0.1 <= end + 1e-9) & np.asarray(lma.valid) & (np.asarray(labels) >= 0)
    if not sel.any():
        raise SeamlessError(f"no valid LMA step in the measurement window [{start:.2f}, {end:.2f}) s")

    def mean(name: str) -> float:
        return float(np.mean(np.asarray(getattr(lma, name))[sel]))

    d_meas = np.stack([np.asarray(lma.dx)[sel], np.asarray(lma.dy)[sel], np.asarray(lma.dz)[sel]], axis=1)
    counts = np.bincount(np.asarray(labels)[sel], minlength=len(BODY_STATES))
    track = 0.0
    if q is not None and targets is not None:
        track = float(np.abs(targets - q).max())
    return GestureFeatures(
        dx=mean("dx"),
        dy=mean("dy"),
        dz=mean("dz"),
        l1=mean("l1"),
        l2=mean("l2"),
        l3=mean("l3"),
        shoulder_width=mean("shoulder_width"),
        speed=mean("speed"),
        motion=mean("motion"),
        direction_change=mean("direction_change"),
        state_counts=tuple(int(x) for x in counts),
        n_steps=int(sel.sum()),
        centroid_error=float(np.linalg.norm(d_meas - plan.genome[6:9], axis=1).max()),
        tracking_error=track,
        n_contacts=int(n_contacts),
    )


class GestureEvaluator:
    """Plans and performs genomes for one mood, reusing one twin and one collision checker.

    Results are cached by genome bytes (the simulation is deterministic), so re-rating a population does not
    re-simulate it.

    Args:
        mood: ``"positive"`` or ``"negative"``.
        config: Planning settings.
        cache_size: Results kept (most recent).
        reject_contacts: Treat a gesture that touched anything while executed (the servos lag behind the
            planned path) as infeasible.
    """

    def __init__(
        self,
        mood: str,
        config: GestureConfig | None = None,
        cache_size: int = 64,
        reject_contacts: bool = True,
    ) -> None:
        self.mood = check_mood(mood)
        self.config = config or GestureConfig()
        self.checker = CollisionChecker(self.config.collision_margin)
        self._twin: Twin | None = None
        self._cache: dict[bytes, GestureResult] = {}
        self.cache_size = int(cache_size)
        self.reject_contacts = reject_contacts
        self.n_simulated = 0

    @property
    def twin(self) -> Twin:
        """The twin used for execution (made on first use)."""
        if self._twin is None:
            self._twin = Twin(control_rate=self.config.control_rate)
        return self._twin

    def plan(self, genome: Any) -> GesturePlan:
        """:func:`plan_gesture` with this evaluator's mood, settings and checker."""
        return plan_gesture(genome, self.mood, self.config, checker=self.checker)

    def evaluate(self, genome: Any) -> GestureResult:
        """Plan and perform a genome (cached, rejections too).

        Raises:
            InfeasibleGestureError: The genome gives no executable gesture (or touched something while
                executed, with ``reject_contacts``).
        """
        key = check_genome(genome).tobytes()
        hit = self._cache.get(key)
        if hit is None:
            try:
                result = perform_gesture(self.plan(genome), self.twin)
                self.n_simulated += 1
                if self.reject_contacts and result.contacts:
                    t, a, b = result.contacts[0]
                    result = InfeasibleGestureError(f"collided while executed: {a} / {b} at t = {t:.2f} s")
            except InfeasibleGestureError as exc:
                result = exc
            hit = self._cache[key] = result
            while len(self._cache) > self.cache_size:
                self._cache.pop(next(iter(self._cache)))
        if isinstance(hit, InfeasibleGestureError):
            raise InfeasibleGestureError(hit.reason)
        return hit

    def close(self) -> None:
        """Free the twin's renderers."""
        if self._twin is not None:
            self._twin.close()
