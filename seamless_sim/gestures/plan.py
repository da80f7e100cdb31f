"""Gesture planning (thesis 3.4.2.1): genes -> centre pose -> loop -> lead-in -> timeline, with repairs."""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from scipy.interpolate import CubicSpline

from seamless_sim import assets, ik, kinematics, robot
from seamless_sim.errors import InvalidInputError, SeamlessError
from seamless_sim.gestures._joints import GRIP, JOINT_LOWER, JOINT_UPPER, LEFT, N_JOINTS, NECK, RIGHT, to_base
from seamless_sim.gestures.collision import CollisionChecker
from seamless_sim.gestures.genome import (
    GENOME_LOWER,
    GENOME_UPPER,
    LMA_AXES,
    SPINE_BASE,
    V_INDEX,
    centroid_to_robot,
    check_genome,
    check_mood,
    clip_genome,
)
from seamless_sim.gestures.style import MOOD_STYLES, REST_EYES, MoodStyle
from seamless_sim.ik import IKResult
from perception.profiles import MIN_JERK_PEAK_SPEED, min_jerk

__all__ = ["GestureConfig", "GesturePlan", "InfeasibleGestureError", "plan_gesture"]

_LOOP_A, _LOOP_B = 3, 1  # right-arm joints of the loop's semi-axes: q4 (elbow), q2 (abduction)
# Lead-in routes: via poses of the right arm (the left arm takes their mirror image) tried in order from home
# to m1: out to the side with the elbow a little bent; then on up to shoulder height; elbow folded up; direct.
_VIA_LOW = np.array([0.0, -0.75, 0.0, 0.6, 0.0, 0.0])
_VIA_HIGH = np.array([0.2, -1.5, 0.0, 0.5, 0.0, 0.0])
_VIA_FOLD = np.array([-0.2, -0.45, 0.0, 1.9, 0.0, 0.0])
_VIA_ROUTES: tuple[tuple[np.ndarray, ...], ...] = ((_VIA_LOW,), (_VIA_LOW, _VIA_HIGH), (_VIA_FOLD,), ())
_LEAD_SAMPLES = 24  # collision checks per lead segment
_JUMP_TOL = 0.25  # [rad] largest left-arm joint change between neighbouring phase samples (5 deg of phase)
_IK_TOL = 1e-3  # [m]
_ARM_LENGTH = robot.UPPER_ARM_LENGTH + robot.LOWER_ARM_LENGTH + robot.HAND_LENGTH  # [m] shoulder to hand tip
_REACH_BACKOFF = 0.04  # [m] the reach repair puts the left hand this much inside the reachable point
_MAX_REPAIR_PASSES = 4


class InfeasibleGestureError(SeamlessError):
    """The genes give no executable gesture; ``reason`` says why (also the message)."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass(frozen=True)
class GestureConfig:
    """How genes become a trajectory (docs/gestures.md, "From genes to a gesture").

    Attributes:
        period: Duration of one loop m1 -> m2 -> m3 -> m1 in [s].
        n_cycles: Loops per gesture.
        ramp: Phase-rate ramp at the start and the end of the loops in [s].
        kappa: Shoulder-abduction semi-axis of the loop as a fraction of the elbow semi-axis.
        speed_margin: Planned joint speeds in the loops stay at or below this fraction of each servo's rate
            limit.
        lead_speed_margin: The same for the lead-in and lead-out moves (lower: the servos lag behind fast
            setpoint ramps, and the lead path runs close to the table).
        lead_min_duration: Shortest lead-in/out move in [s].
        settle: Hold at home after the gesture in [s].
        n_phase: IK samples of the left hand per loop.
        collision_margin: Clearance in [m] below which two geoms count as colliding in the plan check.
        max_repair_shift: Largest left-hand move in [m] the reach repair may make.
        limit_margin: The loop stays this far inside the joint limits in [rad].
        control_rate: Host command rate in [Hz] (the twin's).
        measure_margin: Time in [s] excluded at each end of the loops from the feature summary (the 2 s
            direction-change window must lie inside the loops).
    """

    period: float = 1.0
    n_cycles: int = 4
    ramp: float = 0.5
    kappa: float = 0.4
    speed_margin: float = 0.9
    lead_speed_margin: float = 0.75
    lead_min_duration: float = 0.6
    settle: float = 0.5
    n_phase: int = 72
    collision_margin: float = 0.01
    max_repair_shift: float = 0.15
    limit_margin: float = 0.05
    control_rate: float = 100.0
    measure_margin: float = 1.0

    def __post_init__(self) -> None:
        checks = {
            "period > 0": self.period > 0,
            "n_cycles >= 1": self.n_cycles >= 1,
            "0 < ramp": self.ramp > 0,
            "0 <= kappa <= 1": 0 <= self.kappa <= 1,
            "0 < speed_margin <= 1": 0 < self.speed_margin <= 1,
            "0 < lead_speed_margin <= 1": 0 < self.lead_speed_margin <= 1,
            "lead_min_duration > 0": self.lead_min_duration > 0,
            "settle >= 0": self.settle >= 0,
            "n_phase >= 12": self.n_phase >= 12,
            "collision_margin >= 0": self.collision_margin >= 0,
            "max_repair_shift >= 0": self.max_repair_shift >= 0,
            "limit_margin >= 0": self.limit_margin >= 0,
            "control_rate > 0": self.control_rate > 0,
            "measure_margin >= 0": self.measure_margin >= 0,
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            raise InvalidInputError(f"GestureConfig: need {', '.join(bad)}")
        loop = self.n_cycles * self.period + self.ramp
        if loop - 2 * self.measure_margin < 0.5:
            raise InvalidInputError(
                f"GestureConfig: the loops ({loop:.2f} s) leave under 0.5 s to measure after measure_margin "
                f"{self.measure_margin} s at each end"
            )

    @property
    def omega(self) -> float:
        """Loop phase rate in [rad/s]."""
        return 2.0 * math.pi / self.period


@dataclass(frozen=True)
class GesturePlan:
    """A planned gesture: joint targets at the control rate and its key poses.

    Attributes:
        mood: ``"positive"`` or ``"negative"``.
        genome: The genome actually planned (after repairs), (10,). ``genome[9]`` is the effective ``v``.
        genome_requested: The genome asked for, (10,).
        repairs: What was changed, one message each (empty when nothing was).
        amplitude: Loop semi-axis ``A`` on the elbow in [rad].
        t: Sample times (N,) in [s], at the control rate, from 0.
        targets: Joint targets (N, 16) in ``robot.JOINT_NAMES`` order [rad].
        phase: Loop phase (N,) in [rad], NaN outside the loops.
        eyes: Eye channel (N, 3): gaze side [m], gaze up [m], radius [m].
        segment: Part of the timeline per sample (N,): 0 lead-in, 1 loops, 2 lead-out, 3 hold.
        loop_start: Time the loops start in [s].
        loop_end: Time the loops end in [s].
        key_poses: Joint targets (3, 16) of the segment poses m1, m2, m3.
        left_hand_targets: Eq. 3-10 left-hand positions (3, 3) at m1, m2, m3, robot frame [m].
        via: Index of the lead-in route used (``gestures.plan._VIA_ROUTES``; the last one is the direct move).
        config: The configuration used.
    """

    mood: str
    genome: np.ndarray
    genome_requested: np.ndarray
    repairs: tuple[str, ...]
    amplitude: float
    t: np.ndarray
    targets: np.ndarray
    phase: np.ndarray
    eyes: np.ndarray
    segment: np.ndarray
    loop_start: float
    loop_end: float
    key_poses: np.ndarray
    left_hand_targets: np.ndarray
    via: int
    config: GestureConfig = field(default_factory=GestureConfig)

    @property
    def duration(self) -> float:
        """Total duration in [s]."""
        return float(self.t[-1])

    @property
    def centroid(self) -> np.ndarray:
        """Centroid genes ``(dx, dy, dz)`` (3,) [m] of the planned genome."""
        return self.genome[6:9].copy()

    @property
    def measure_window(self) -> tuple[float, float]:
        """Times ``[start, end)`` in [s] over which :class:`GestureFeatures` summarise the features."""
        m = self.config.measure_margin
        return self.loop_start + m, self.loop_end - m

    def segment_poses(self) -> dict[str, dict[str, float]]:
        """Key poses m1, m2, m3 as ``{"m1": {joint: angle [rad]}, ...}``."""
        names = robot.JOINT_NAMES
        return {f"m{k + 1}": dict(zip(names, map(float, self.key_poses[k]), strict=True)) for k in range(3)}


def _phase_profile(n_steps: int, dt: float, ramp: float, total_phase: float) -> np.ndarray:
    """Phase at samples 0..n_steps of a rest-to-rest loop with min-jerk-shaped rate ramps (C2)."""
    T = n_steps * dt
    t = np.arange(n_steps + 1) * dt

    def ramp_integral(s: np.ndarray) -> np.ndarray:  # integral of min_jerk from 0 to s, times ramp
        s = np.clip(s, 0.0, 1.0)
        return ramp * (2.5 * s**4 - 3.0 * s**5 + s**6)

    full = T - ramp  # integral of the rate profile over [0, T]
    end = np.where(t > T - ramp, full - ramp_integral((T - t) / ramp), t - ramp / 2)
    integ = np.where(t < ramp, ramp_integral(t / ramp), end)
    return total_phase * integ / full


def _right_loop(q_c: np.ndarray, amplitude: float, kappa: float, phi: np.ndarray) -> np.ndarray:
    phi = np.asarray(phi, dtype=float)
    q = np.broadcast_to(q_c, phi.shape + (6,)).copy()
    q[..., _LOOP_A] += amplitude * np.cos(phi)
    q[..., _LOOP_B] += amplitude * kappa * np.sin(phi)
    return q


def _ik_left(pos_robot: np.ndarray, seed: np.ndarray) -> IKResult:
    return ik.solve("left", to_base("left", pos_robot), q_seed=seed, pos_tol=_IK_TOL)


def _loop_targets(
    style: MoodStyle,
    q_c: np.ndarray,
    c: np.ndarray,
    amplitude: float,
    kappa: float,
    phi: np.ndarray,
    seed: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, IKResult]:
    """Right loop, head, Eq. 3-10 left hand and its IK at phases ``phi``: (q16 (n, 16), l (n, 3), IK)."""
    q_r = _right_loop(q_c, amplitude, kappa, phi)
    neck = style.neck(phi)
    r = kinematics.fk_robot("right", q_r)[..., :3, 3]
    h = kinematics.fk_head(neck)[..., :3, 3]
    lh = 3.0 * c - r - h
    res = _ik_left(lh, seed)
    q = np.zeros(phi.shape + (N_JOINTS,))
    q[..., NECK] = neck
    q[..., RIGHT] = q_r
    q[..., LEFT] = res.q
    q[..., GRIP] = style.grip
    return q, lh, res


def plan_gesture(
    genome: Any, mood: str, config: GestureConfig | None = None, *, checker: CollisionChecker | None = None
) -> GesturePlan:
    """Plan a gesture from a genome (every step, repair and rejection: docs/gestures.md).

    Args:
        genome: Genome (10,): right_q1..q6 [rad], dx, dy, dz [m], v [rad/s].
        mood: ``"positive"`` or ``"negative"`` (picks the head, hand and eye style).
        config: Planning settings.
        checker: Collision checker to reuse (one is made when None).

    Returns:
        The plan; ``plan.repairs`` lists any change made to the genome. Repairs are applied until the genome
        plans without any (at most :data:`_MAX_REPAIR_PASSES` passes), so ``plan.genome`` is a fixed point:
        planning it again gives exactly this plan (the GA stores it; replays and libraries re-plan it).

    Raises:
        InvalidInputError: Wrong shape or non-finite genes.
        NotFoundError: Unknown mood.
        InfeasibleGestureError: No executable gesture; the message gives the reason.
    """
    cfg = config or GestureConfig()
    check_mood(mood)
    requested = check_genome(genome)
    if checker is None:
        checker = CollisionChecker(cfg.collision_margin)
    g = requested
    repairs: list[str] = []
    for _ in range(_MAX_REPAIR_PASSES):
        plan = _plan_once(g, mood, cfg, checker)
        if not plan.repairs:
            return dataclasses.replace(plan, genome_requested=requested, repairs=tuple(repairs))
        repairs += plan.repairs
        g = plan.genome
    raise InfeasibleGestureError(
        f"repairs did not settle in {_MAX_REPAIR_PASSES} passes (last: {'; '.join(plan.repairs)})"
    )


@dataclass
class _Centre:
    """The centre pose of a gesture: right arm from the genes, left arm from Eq. 3-10 and the IK."""

    q_right: np.ndarray  # (6,) right-arm genes [rad]
    q_left: np.ndarray  # (6,) left-arm IK solution [rad]
    pose: np.ndarray  # (16,) all joints [rad]
    centroid: np.ndarray  # (3,) robot frame [m]


def _plan_once(genome: np.ndarray, mood: str, cfg: GestureConfig, checker: CollisionChecker) -> GesturePlan:
    """One planning pass of :func:`plan_gesture` (its repairs may leave a genome that needs another pass)."""
    style = MOOD_STYLES[mood]
    requested = check_genome(genome)
    g, repairs = clip_genome(requested)
    centre = _centre_pose(g, style, cfg, checker, repairs)
    amplitude, q_loop, lh = _fit_loop(g, style, cfg, checker, centre, repairs)
    key_idx = [0, cfg.n_phase // 3, 2 * cfg.n_phase // 3]
    key_poses = q_loop[key_idx].copy()
    via_used, lead = _lead_in(key_poses[0], style, checker)
    timeline = _timeline(lead, style, cfg, centre.q_right, amplitude, q_loop)
    return GesturePlan(
        mood=mood,
        genome=g,
        genome_requested=requested,
        repairs=tuple(repairs),
        amplitude=float(amplitude),
        **timeline,
        key_poses=key_poses,
        left_hand_targets=lh[key_idx].copy(),
        via=int(via_used),
        config=cfg,
    )


def _centroid_genes(r: np.ndarray, left: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Centroid genes (3,) of the triangle head ``h``, left hand ``left``, right hand ``r`` (robot frame)."""
    return LMA_AXES @ ((r + left + h) / 3.0 - SPINE_BASE)


def _genes_in_bounds(d: np.ndarray) -> bool:
    return not (np.any(d < GENOME_LOWER[6:9] - 1e-12) or np.any(d > GENOME_UPPER[6:9] + 1e-12))


def _centre_pose(
    g: np.ndarray, style: MoodStyle, cfg: GestureConfig, checker: CollisionChecker, repairs: list[str]
) -> _Centre:
    """Eq. 3-10 and the left-arm IK at the centre, with the reach and collision repairs.

    A repair rewrites the centroid genes ``g[6:9]`` in place and is appended to ``repairs``.
    """
    q_c = g[:6].copy()
    c = centroid_to_robot(g[6:9])
    r_c = kinematics.fk_robot("right", q_c)[:3, 3]
    h_c = kinematics.fk_head(style.neck(0.0))[:3, 3]
    l_c = 3.0 * c - r_c - h_c
    res = _ik_left(l_c, robot.MIRROR_SIGN * q_c)
    q_l_c = res.q
    if not bool(res.reached):
        q_l_c, new_d, why = _repair_reach(l_c, q_l_c, r_c, h_c, cfg)
        repairs.append(f"{why}; centroid genes {np.round(g[6:9], 4).tolist()} -> {np.round(new_d, 4).tolist()} m")
        g[6:9] = new_d
        c = centroid_to_robot(g[6:9])
    q_centre = np.zeros(N_JOINTS)
    q_centre[NECK], q_centre[RIGHT] = style.neck(0.0), q_c
    q_centre[LEFT], q_centre[GRIP] = q_l_c, style.grip
    hit = checker.contacts(q_centre)
    if hit:
        moved = _repair_left_collision(checker, q_centre, hit, l_c if bool(res.reached) else None, cfg)
        if moved is None:
            a, b, dist = min(hit, key=lambda x: x[2])
            raise InfeasibleGestureError(f"centre pose collides: {a} / {b} (distance {dist * 1000:.1f} mm)")
        lh_new, q_l_c, why = moved
        new_d = _centroid_genes(r_c, lh_new, h_c)
        if not _genes_in_bounds(new_d):
            raise InfeasibleGestureError(
                f"centre pose collides ({why}); the repair would move the centroid out of bounds"
            )
        repairs.append(
            f"{why}; centroid genes {np.round(g[6:9], 4).tolist()} -> {np.round(new_d, 4).tolist()} m"
        )
        g[6:9] = new_d
        c = centroid_to_robot(g[6:9])
        q_centre[LEFT] = q_l_c
    return _Centre(q_c, q_l_c, q_centre, c)


def _repair_reach(
    l_c: np.ndarray, q_l_c: np.ndarray, r_c: np.ndarray, h_c: np.ndarray, cfg: GestureConfig
) -> tuple[np.ndarray, np.ndarray, str]:
    """Left hand out of reach: ``(left-arm angles, new centroid genes, what was done)``, or a rejection.

    The hand goes to the closest point the IK reaches, stepped back toward the shoulder by ``_REACH_BACKOFF``
    so that the loop (and the head's motion) has room inside the reach (Lamarckian repair).
    """
    reached_at = kinematics.fk_robot("left", q_l_c)[:3, 3]
    shift = float(np.linalg.norm(reached_at - l_c))
    dist = float(np.linalg.norm(l_c - np.array([0.0, robot.SHOULDER_OFFSET, robot.SHOULDER_HEIGHT])))
    if shift > cfg.max_repair_shift:
        raise InfeasibleGestureError(
            f"left hand out of reach: Eq. 3-10 puts it at {np.round(l_c, 3).tolist()} m (robot frame), "
            f"{dist:.3f} m from the left shoulder (arm length {_ARM_LENGTH:.3f} m); "
            f"the closest reachable point is {shift:.3f} m away (repair limit {cfg.max_repair_shift} m)"
        )
    shoulder = np.array([0.0, robot.SHOULDER_OFFSET, robot.SHOULDER_HEIGHT])
    reach = float(np.linalg.norm(reached_at - shoulder))
    inside = shoulder + (reached_at - shoulder) * max(0.0, 1.0 - _REACH_BACKOFF / max(reach, 1e-9))
    res_in = _ik_left(inside, q_l_c)
    if bool(res_in.reached):
        reached_at, q_l_c = inside, res_in.q
        shift = float(np.linalg.norm(reached_at - l_c))
    new_d = _centroid_genes(r_c, reached_at, h_c)
    if not _genes_in_bounds(new_d):
        raise InfeasibleGestureError(
            f"left hand out of reach, and moving it to the closest reachable point ({shift:.3f} m) "
            f"would put the centroid at {np.round(new_d, 3).tolist()} m, outside the gene bounds"
        )
    why = (
        f"left hand out of reach: moved {shift:.3f} m, to {_REACH_BACKOFF * 100:.0f} cm inside the "
        f"closest reachable point"
    )
    return q_l_c, new_d, why


def _fit_loop(
    g: np.ndarray,
    style: MoodStyle,
    cfg: GestureConfig,
    checker: CollisionChecker,
    centre: _Centre,
    repairs: list[str],
) -> tuple[float, np.ndarray, np.ndarray]:
    """Loop amplitude from ``v``, shrunk to fit limits, reach, IK continuity, servo speeds and collisions.

    Returns ``(amplitude, q_loop (n_phase, 16), left-hand targets (n_phase, 3))``; a shrunk loop rewrites
    ``g[V_INDEX]`` (the effective speed) in place.
    """
    q_c, q_l_c, c = centre.q_right, centre.q_left, centre.centroid
    lim_r = robot.arm_limits("right")
    amplitude = g[V_INDEX] / cfg.omega
    room = min(
        min(q_c[_LOOP_A] - lim_r[_LOOP_A, 0], lim_r[_LOOP_A, 1] - q_c[_LOOP_A]) - cfg.limit_margin,
        (min(q_c[_LOOP_B] - lim_r[_LOOP_B, 0], lim_r[_LOOP_B, 1] - q_c[_LOOP_B]) - cfg.limit_margin)
        / cfg.kappa
        if cfg.kappa > 0
        else math.inf,
    )
    if amplitude > room:
        new = max(room, 0.0)
        repairs.append(
            f"loop amplitude {amplitude:.3f} -> {new:.3f} rad to stay inside the right-arm joint limits"
        )
        amplitude = new
    phi = np.linspace(0.0, 2.0 * math.pi, cfg.n_phase, endpoint=False)
    slew = _slew_limits()
    loop = None
    for _attempt in range(8):
        q_loop, lh, res = _loop_targets(style, q_c, c, amplitude, cfg.kappa, phi, q_l_c)
        problem = None
        if not res.reached.all():
            k = int(np.argmax(~res.reached))
            problem = (
                f"left hand leaves its reach at loop phase {math.degrees(phi[k]):.0f} deg "
                f"({res.pos_err[k]:.3f} m)"
            )
        else:
            problem = _walk_loop_ik(q_loop, lh, q_l_c)
        if problem is None:
            speed = _loop_peak_speed(q_loop, cfg.omega)
            ratio = float(np.max(speed / (cfg.speed_margin * slew)))
            if ratio > 1.0 + 1e-9:
                problem = f"servo rate limit ({ratio:.2f} x the allowed joint speed)"
                new = amplitude / ratio * 0.98
            else:
                hit = checker.first_collision(q_loop)
                if hit is not None:
                    i, (a, b, dist) = hit
                    problem = f"collision {a} / {b} at loop phase {math.degrees(phi[i]):.0f} deg"
        if problem is None:
            loop = q_loop, lh
            break
        if amplitude < 1e-3:
            raise InfeasibleGestureError(
                "gesture loop infeasible even at zero amplitude (the head motion alone moves the left hand): "
                f"{problem}"
            )
        new_amp = new if problem.startswith("servo") else 0.6 * amplitude
        if _attempt >= 6:
            new_amp = 0.0
        repairs.append(f"loop amplitude {amplitude:.3f} -> {new_amp:.3f} rad: {problem}")
        amplitude = new_amp
    if loop is None:
        raise InfeasibleGestureError("gesture loop did not become feasible")
    q_loop, lh = loop
    if amplitude < g[V_INDEX] / cfg.omega:
        g[V_INDEX] = amplitude * cfg.omega  # the effective speed of a shrunk loop
    return amplitude, q_loop, lh


def _walk_loop_ik(q_loop: np.ndarray, lh: np.ndarray, q_l_c: np.ndarray) -> str | None:
    """Keep the left-arm IK on one branch around the loop (in place); the problem if it cannot, else None.

    When neighbouring phase samples jump by more than ``_JUMP_TOL``, each sample is solved again seeded
    from its neighbour (a walk around the loop) before giving up.
    """
    jumps = np.abs(np.diff(np.concatenate([q_loop[:, LEFT], q_loop[:1, LEFT]]), axis=0)).max()
    if jumps <= _JUMP_TOL:
        return None
    q_seq = np.empty((len(lh), 6))
    prev = q_l_c
    for i in range(len(lh)):
        r1 = _ik_left(lh[i], prev)
        q_seq[i] = prev = r1.q
    q_loop[:, LEFT] = q_seq
    jumps = np.abs(np.diff(np.concatenate([q_seq, q_seq[:1]]), axis=0)).max()
    if jumps > _JUMP_TOL:
        return f"left-arm IK switches branch along the loop (jump {jumps:.2f} rad)"
    return None


def _lead_in(m1: np.ndarray, style: MoodStyle, checker: CollisionChecker) -> tuple[int, list[np.ndarray]]:
    """The first collision-free route home -> via poses -> m1: ``(route index, waypoints)``, or a rejection."""
    home = np.zeros(N_JOINTS)
    reasons = []
    for k, route in enumerate(_VIA_ROUTES):
        waypoints = [home, *(_via_pose(v, style) for v in route), m1]
        bad = None
        for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
            s = np.linspace(0.0, 1.0, _LEAD_SAMPLES + 1)[1:]
            hit = checker.first_collision(a + min_jerk(s)[:, None] * (b - a))
            if hit is not None:
                bad = f"{hit[1][0]} / {hit[1][1]}"
                break
        if bad is None:
            return k, waypoints
        reasons.append(bad)
    raise InfeasibleGestureError(f"no collision-free lead-in from home to m1 (collisions: {'; '.join(reasons)})")


def _timeline(
    lead: list[np.ndarray],
    style: MoodStyle,
    cfg: GestureConfig,
    q_c: np.ndarray,
    amplitude: float,
    q_loop: np.ndarray,
) -> dict[str, Any]:
    """Targets at the control rate: lead-in through the via poses, loops, lead-out, hold.

    Returns the :class:`GesturePlan` fields ``t``, ``targets``, ``phase``, ``eyes``, ``segment``,
    ``loop_start`` and ``loop_end``.
    """
    dt = 1.0 / cfg.control_rate
    slew = _slew_limits()
    home = lead[0]
    parts_q: list[np.ndarray] = []
    parts_seg: list[np.ndarray] = []
    parts_phase: list[np.ndarray] = []
    parts_eyes: list[np.ndarray] = []

    def add_move(a: np.ndarray, b: np.ndarray, seg: int, eyes_a: np.ndarray, eyes_b: np.ndarray) -> None:
        peak = MIN_JERK_PEAK_SPEED * np.abs(b - a) / (cfg.lead_speed_margin * slew)
        n = max(1, int(math.ceil(max(cfg.lead_min_duration, float(peak.max())) / dt - 1e-9)))
        s = min_jerk(np.arange(1, n + 1) / n)[:, None]
        parts_q.append(a + s * (b - a))
        parts_eyes.append(eyes_a + s * (eyes_b - eyes_a))
        parts_seg.append(np.full(n, seg))
        parts_phase.append(np.full(n, np.nan))

    eyes0 = style.eyes(0.0)
    parts_q.append(home[None])
    parts_eyes.append(REST_EYES[None])
    parts_seg.append(np.zeros(1, dtype=int))
    parts_phase.append(np.full(1, np.nan))
    for i, (a, b) in enumerate(zip(lead[:-1], lead[1:], strict=True)):
        add_move(a, b, 0, REST_EYES if i == 0 else eyes0, eyes0)
    n_before = sum(len(p) for p in parts_q)
    loop_start = (n_before - 1) * dt
    n_loop = int(math.ceil((cfg.n_cycles * cfg.period + cfg.ramp) / dt - 1e-9))
    phase = _phase_profile(n_loop, dt, cfg.ramp, 2.0 * math.pi * cfg.n_cycles)[1:]
    q_perf = _eval_loop(style, q_c, amplitude, cfg.kappa, q_loop[:, LEFT], phase, cfg.n_phase)
    parts_q.append(q_perf)
    parts_eyes.append(style.eyes(phase))
    parts_seg.append(np.ones(n_loop, dtype=int))
    parts_phase.append(phase)
    loop_end = loop_start + n_loop * dt
    back = lead[::-1]
    for i, (a, b) in enumerate(zip(back[:-1], back[1:], strict=True)):
        add_move(a, b, 2, eyes0, REST_EYES if i == len(back) - 2 else eyes0)
    n_hold = int(round(cfg.settle / dt))
    if n_hold:
        parts_q.append(np.repeat(home[None], n_hold, axis=0))
        parts_eyes.append(np.repeat(REST_EYES[None], n_hold, axis=0))
        parts_seg.append(np.full(n_hold, 3))
        parts_phase.append(np.full(n_hold, np.nan))
    targets = np.concatenate(parts_q)
    t = np.arange(len(targets)) * dt
    targets = np.clip(targets, JOINT_LOWER, JOINT_UPPER)  # float dust only: every part is planned inside the limits
    return {
        "t": t,
        "targets": targets,
        "phase": np.concatenate(parts_phase),
        "eyes": np.concatenate(parts_eyes),
        "segment": np.concatenate(parts_seg).astype(int),
        "loop_start": float(loop_start),
        "loop_end": float(loop_end),
    }


def _repair_left_collision(
    checker: CollisionChecker,
    q_centre: np.ndarray,
    hit: list[tuple[str, str, float]],
    l_c: np.ndarray | None,
    cfg: GestureConfig,
) -> tuple[np.ndarray, np.ndarray, str] | None:
    """Move the left hand out of a collision of the centre pose (the collision repair), or None.

    Only contacts that involve the left arm can be repaired this way: the left hand is moved in steps of
    2 cm, up to ``max_repair_shift``, away from what it touches (from the table, boxes and ball: back toward
    the body, else up; from the right arm, trunk and head: outward to the robot's left), and the first
    collision-free, reachable position is kept.
    """
    left = [h for h in hit if h[0].startswith("left_") or h[1].startswith("left_")]
    if len(left) != len(hit) or l_c is None:
        return None
    is_robot = checker.robot_geom
    env = any(
        not (is_robot[checker.model.geom(a).id] and is_robot[checker.model.geom(b).id]) for a, b, _ in hit
    )
    # Away from the table and props: back toward the body first (keeps a low posture low), then up.
    if env:
        directions = (("back", (-1.0, 0.0, 0.0)), ("up", (0.0, 0.0, 1.0)))
    else:
        directions = (("outward", (0.0, 1.0, 0.0)),)
    what = "table or props" if env else "the robot's body"
    q = q_centre.copy()
    for name, direction in directions:
        for step in np.arange(0.02, cfg.max_repair_shift + 1e-9, 0.02):
            target = l_c + step * np.asarray(direction)
            res = _ik_left(target, q_centre[LEFT])
            if not bool(res.reached):
                continue
            q[LEFT] = res.q
            if not checker.contacts(q):
                a, b, _ = hit[0]
                return target, res.q, f"left hand moved {step * 100:.0f} cm {name}, off {what} ({a} / {b})"
    return None


def _via_pose(via_right: np.ndarray, style: MoodStyle) -> np.ndarray:
    q = np.zeros(N_JOINTS)
    q[RIGHT] = via_right
    q[LEFT] = robot.MIRROR_SIGN * via_right
    q[NECK] = style.neck(0.0)
    q[GRIP] = style.grip
    return q


@functools.cache
def _slew_limits() -> np.ndarray:
    """Servo setpoint rate limits (16,) in [rad/s], read from the generated robot model (cached)."""
    m = mujoco.MjModel.from_xml_path(str(assets.ROBOT_XML))
    slew = np.array([m.actuator_dynprm[m.actuator(n).id, 7] for n in robot.JOINT_NAMES])
    slew.setflags(write=False)
    return slew


def _periodic_spline(q_left: np.ndarray, n_phase: int) -> CubicSpline:
    phi = np.linspace(0.0, 2.0 * math.pi, n_phase + 1)
    return CubicSpline(phi, np.concatenate([q_left, q_left[:1]]), bc_type="periodic", axis=0)


def _loop_peak_speed(q_loop: np.ndarray, omega: float) -> np.ndarray:
    """Peak joint speed (16,) in [rad/s] over a loop sampled at equal phases and run at rate ``omega``."""
    n = len(q_loop)
    spline = _periodic_spline(q_loop, n)
    fine = np.linspace(0.0, 2.0 * math.pi, 10 * n, endpoint=False)
    return np.abs(spline(fine, 1)).max(axis=0) * omega


def _eval_loop(
    style: MoodStyle,
    q_c: np.ndarray,
    amplitude: float,
    kappa: float,
    q_left: np.ndarray,
    phase: np.ndarray,
    n_phase: int,
) -> np.ndarray:
    q = np.zeros((len(phase), N_JOINTS))
    q[:, NECK] = style.neck(phase)
    q[:, RIGHT] = _right_loop(q_c, amplitude, kappa, phase)
    q[:, LEFT] = _periodic_spline(q_left, n_phase)(np.mod(phase, 2.0 * math.pi))
    q[:, GRIP] = style.grip
    return q
