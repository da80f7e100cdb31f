"""Emotional gestures from the LMA triangle (thesis 3.4.2.1): genes -> plan -> twin servos -> measured LMA.

A gesture is described by the thesis' chromosome of nine genes plus the rotational speed ``v``
(:data:`GENOME_NAMES`, one float array of shape (10,) called the *genome*):

====== ================= ======== ====================================================================
index  name              unit     meaning
====== ================= ======== ====================================================================
0..5   ``right_q1..q6``  rad      right-arm joint angles of the gesture's centre pose (thesis convention)
6..8   ``dx, dy, dz``    m        triangle centroid (head, left hand, right hand) minus the robot's
                                  ``SPINE_BASE``, in the LMA axes of the robot frame
                                  (``perception.lma.AXES_X_FORWARD_Z_UP``: dx = to the robot's right,
                                  dy = up, dz = forward), i.e. the same numbers the perception code
                                  measures and thesis Table 3-9 reports
9      ``v``             rad/s    rotational speed: peak joint speed of the right arm's gesture loop
====== ================= ======== ====================================================================

From genes to a gesture (:func:`plan_gesture`):

1. **Right hand** by forward kinematics of the right-arm genes, **head** by ``kinematics.fk_head`` of the
   mood's predefined neck motion (:data:`MOOD_STYLES`), **left hand** by Eq. 3-10, ``l = 3 c - r - h``
   (``c`` = ``SPINE_BASE`` + the centroid genes in the robot frame; SPEC.md section 5 fixes the thesis'
   1/2 typo in the dz row), **left-arm angles** by the NN-IK (``seamless_sim.ik.solve``, position only,
   seeded with the mirror image of the right arm so that the left arm takes the mirror-like posture).
2. **Three motion segments** ``[m1, m2, m3]``: the right arm circles through three key poses around the
   gene pose, ``q_r(phi) = q_c + A (cos(phi) e_q4 + kappa sin(phi) e_q2)`` with ``phi`` = 0, 120, 240 deg
   for m1, m2, m3 (elbow flexion and shoulder abduction, semi-axes ``A`` and ``kappa A``). The loop
   period is fixed (:attr:`GestureConfig.period`), so the amplitude follows the speed gene:
   ``A = v / omega`` with ``omega = 2 pi / period`` (a slow gesture is small and a fast one large, as
   in human low/high-effort movement). The left hand follows Eq. 3-10 at every phase (IK on
   :attr:`GestureConfig.n_phase` samples of the loop, joined by a periodic cubic spline), so the
   centroid stays on the gene throughout the loop and the hands move in mirror-like counter-motion
   (``delta l = -delta r``). Head and eyes move with the same phase.
3. **Timeline** (targets at the control rate, all joints): home -> via poses that lift the arms
   sideways above the table (the first collision-free route of ``_VIA_ROUTES``) -> m1 (minimum-jerk
   moves, each at most ``lead_speed_margin`` of every servo's rate limit), ``n_cycles`` loops
   m1 -> m2 -> m3 -> m1 (at most ``speed_margin`` of the rate limits) with the phase rate ramped smoothly
   up and down (velocity and acceleration continuous from rest to rest), then back the same route to
   home, and a short hold. The gesture starts and ends at the ``home`` pose. The loop period is 1 s: the
   direction-change feature (an elbow-angle spectrum over a 2 s window with its linear trend removed)
   reads a slower, 0.5 Hz loop at much less than its amplitude.

Feasibility and repair (each repair is recorded in :attr:`GesturePlan.repairs`, each rejection raises
:class:`InfeasibleGestureError` with the reason):

* genes outside :data:`GENOME_LOWER`/:data:`GENOME_UPPER`: clipped (repair);
* left hand out of reach (IK residual above 1 mm): the left hand goes to the closest point the IK reaches
  and the centroid genes are rewritten to match (Lamarckian repair) when that moves the hand at most
  :attr:`GestureConfig.max_repair_shift`, else rejected;
* loop beyond a joint limit, beyond the servo rate limits, or out of the left arm's reach: the loop
  amplitude (and so ``v``) is reduced until it fits (repair); a loop that still fails is rejected;
* self-collision or collision with the table, boxes or ball (MuJoCo collision detection with
  :attr:`GestureConfig.collision_margin` clearance, on every phase sample and along the lead-in path):
  a centre pose where only the left arm touches something has its left hand moved away in 2 cm steps
  (back or else up from the table and props, outward from the body), up to ``max_repair_shift``, and the
  centroid genes rewritten to match; a colliding loop is shrunk; anything else is rejected;
* no collision-free lead-in from home through any via pose: rejected.

Execution (:func:`perform_gesture`) sends the planned targets to the twin's servos at the control rate
and records the simulated head, hand, shoulder, elbow and wrist positions, from which
``perception.lma.lma_features_from_points`` (reference = ``robot.SPINE_BASE``) gives the *executed* LMA
features; :class:`GestureFeatures` summarises them over the steady part of the loop.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from perception import io as safe_io
from seamless_sim import kinematics, robot
from seamless_sim.errors import InvalidInputError, NotFoundError, SeamlessError

__all__ = [
    "GENES_PER_CHROMOSOME",
    "GENE_NAMES",
    "GENOME_LOWER",
    "GENOME_NAMES",
    "GENOME_UPPER",
    "LMA_AXES",
    "MOODS",
    "MOOD_STYLES",
    "CollisionChecker",
    "GestureConfig",
    "GestureEvaluator",
    "GestureFeatures",
    "GesturePlan",
    "GestureResult",
    "InfeasibleGestureError",
    "MoodStyle",
    "centroid_to_robot",
    "check_genome",
    "clip_genome",
    "genome_from_dict",
    "genome_to_dict",
    "load_library",
    "perform_gesture",
    "plan_gesture",
    "random_genome",
    "render_gesture",
    "render_segments",
    "save_library",
    "summarize_features",
    "symmetric_genome",
]

_LOG = logging.getLogger(__name__)

MOODS = ("positive", "negative")
GENE_NAMES: tuple[str, ...] = (
    "right_q1",
    "right_q2",
    "right_q3",
    "right_q4",
    "right_q5",
    "right_q6",
    "dx",
    "dy",
    "dz",
)
GENES_PER_CHROMOSOME = len(GENE_NAMES)  # 9, thesis Figure 3-28
GENOME_NAMES: tuple[str, ...] = (*GENE_NAMES, "v")
_N = len(GENOME_NAMES)
_IV = 9  # index of v

# Search box of the genome (choice; the thesis gives none). Right arm: a gesture sub-range of the joint limits
# (forward flexion to overhead, abduction to the side, no adduction across the chest, elbow never straight so
# that the loop has room), always at least 0.05 rad inside the limits. Centroid: from arms hanging low to arms
# over the head, up to 0.12 m to either side and 0.5 m forward. Speed: from still (a held posture) to a loop
# whose elbow runs at about 77 % of its servo's rate limit.
GENOME_LOWER = np.array([-0.35, -2.0, -1.0, 0.45, -1.0, -0.8, -0.12, -0.05, 0.00, 0.0])
GENOME_UPPER = np.array([2.60, 0.10, 1.0, 2.10, 1.0, 0.8, 0.12, 0.85, 0.50, 2.00])
GENOME_LOWER.setflags(write=False)
GENOME_UPPER.setflags(write=False)

# Rows: unit vectors of (dx, dy, dz) in the robot frame (perception.lma.AXES_X_FORWARD_Z_UP; repeated here so
# that importing this module does not import perception, and checked equal in the tests).
LMA_AXES = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
LMA_AXES.setflags(write=False)
_SPINE_BASE = np.asarray(robot.SPINE_BASE, dtype=float)

_J = {n: i for i, n in enumerate(robot.JOINT_NAMES)}
_NECK = np.array([_J["neck_roll"], _J["neck_yaw"]])
_LEFT = np.array([_J[n] for n in robot.arm_joint_names("left")])
_RIGHT = np.array([_J[n] for n in robot.arm_joint_names("right")])
_GRIP = np.array([_J["left_grip"], _J["right_grip"]])
_NJ = len(robot.JOINT_NAMES)
_LOWER = np.array([j.lower for j in robot.JOINTS])
_UPPER = np.array([j.upper for j in robot.JOINTS])
_T_ROBOT_TO_BASE = {arm: np.linalg.inv(robot.transform_base_to_robot(arm)) for arm in robot.ARMS}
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
class MoodStyle:
    """Predefined head, hand and eye expression of a mood.

    Thesis 4.1: "eye and head movements are expressed in terms of emotion schemes with predefined gestures".
    Choice: head up and turning with the arms for the
    positive mood, head hanging and nearly still for the negative one.

    Attributes:
        neck_roll: Nod angle held during the gesture in [rad] (+ = head down).
        roll_amp: Nodding amplitude over the loop in [rad].
        yaw_amp: Side-to-side head turn amplitude over the loop in [rad].
        grip: Gripper angle in [rad] (0 = open hand; the negative mood closes the hands).
        eye_radius: Drawn eye radius on the screen in [m] (the model's is 0.016).
        eye_up: Gaze offset up (+) or down (-) on the screen in [m].
        eye_side: Gaze side-to-side amplitude on the screen over the loop in [m].
        eye_rgba: Eye colour.
    """

    neck_roll: float
    roll_amp: float
    yaw_amp: float
    grip: float
    eye_radius: float
    eye_up: float
    eye_side: float
    eye_rgba: tuple[float, float, float, float]

    def neck(self, phi: np.ndarray) -> np.ndarray:
        """Neck angles (..., 2) ``[neck_roll, neck_yaw]`` in [rad] at loop phases ``phi`` (...) [rad]."""
        phi = np.asarray(phi, dtype=float)
        return np.stack([self.neck_roll + self.roll_amp * np.sin(phi), self.yaw_amp * np.sin(phi)], axis=-1)

    def eyes(self, phi: np.ndarray) -> np.ndarray:
        """Eye channel (..., 3): gaze side [m], gaze up [m], radius [m] at loop phases ``phi`` [rad]."""
        phi = np.asarray(phi, dtype=float)
        return np.stack(
            [
                self.eye_side * np.sin(phi),
                np.full(phi.shape, self.eye_up),
                np.full(phi.shape, self.eye_radius),
            ],
            axis=-1,
        )


MOOD_STYLES: dict[str, MoodStyle] = {
    "positive": MoodStyle(-0.18, 0.06, 0.25, 0.0, 0.019, 0.006, 0.008, (0.15, 0.60, 1.00, 1.0)),
    "negative": MoodStyle(0.35, 0.0, 0.08, 0.9, 0.011, -0.012, 0.0, (0.08, 0.22, 0.40, 1.0)),
}
_REST_EYES = np.array([0.0, 0.0, 0.016])


@dataclass(frozen=True)
class GestureConfig:
    """How genes become a trajectory (see the module docstring).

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


# ------------------------------------------------------------------------------------------------ genome
def check_genome(genome: Any) -> np.ndarray:
    """Validate a genome: shape (10,), finite.

    Raises:
        InvalidInputError: Wrong shape or a non-finite entry (the message names the gene).
    """
    g = np.asarray(genome, dtype=float)
    if g.shape != (_N,):
        raise InvalidInputError(
            f"genome must have shape ({_N},) in the order {', '.join(GENOME_NAMES)}; got {g.shape}"
        )
    bad = ~np.isfinite(g)
    if bad.any():
        k = int(np.argmax(bad))
        raise InvalidInputError(f"genome gene {GENOME_NAMES[k]} is {g[k]}; genes must be finite")
    return g.copy()


def clip_genome(genome: Any) -> tuple[np.ndarray, list[str]]:
    """Clip a genome into :data:`GENOME_LOWER`..:data:`GENOME_UPPER`.

    Returns:
        ``(genome, repairs)``: the clipped copy and one message per clipped gene.
    """
    g = check_genome(genome)
    c = np.clip(g, GENOME_LOWER, GENOME_UPPER)
    changed = np.flatnonzero(np.abs(c - g) > 0)
    repairs = [f"gene {GENOME_NAMES[i]} clipped from {g[i]:.4g} to {c[i]:.4g}" for i in changed]
    return c, repairs


def genome_to_dict(genome: Any) -> dict[str, float]:
    """Genome as ``{name: value}`` in :data:`GENOME_NAMES` order."""
    g = check_genome(genome)
    return {n: float(v) for n, v in zip(GENOME_NAMES, g, strict=True)}


def genome_from_dict(values: Mapping[str, float]) -> np.ndarray:
    """Genome (10,) from ``{name: value}``.

    Raises:
        InvalidInputError: A gene is missing or unknown.
    """
    missing = [n for n in GENOME_NAMES if n not in values]
    extra = [n for n in values if n not in GENOME_NAMES]
    if missing or extra:
        raise InvalidInputError(
            f"genome dict: missing {missing or 'none'}, unknown {extra or 'none'}; "
            f"genes are {', '.join(GENOME_NAMES)}"
        )
    return check_genome([float(values[n]) for n in GENOME_NAMES])


def centroid_to_robot(d: np.ndarray) -> np.ndarray:
    """Centroid genes (..., 3) ``(dx, dy, dz)`` -> centroid position (..., 3) in the robot frame [m]."""
    return _SPINE_BASE + np.asarray(d, dtype=float) @ LMA_AXES


# Hand sampling box of the initial population (robot frame, right hand; the left hand uses its mirror image):
# in front of and beside the robot, from below the table top to above the head (choice).
_INIT_BOX_RIGHT = np.array([[-0.05, 0.55], [-0.85, 0.05], [0.55, 1.85]])


def random_genome(rng: np.random.Generator, mood: str | None = None) -> np.ndarray:
    """A random genome with both hands placed uniformly around the robot (the GA's initial population).

    Uniform joint angles would mostly raise the hands (the shoulder range reaches overhead), so the hands are
    drawn instead: the right hand uniformly in a box beside and in front of the robot (``_INIT_BOX_RIGHT``),
    its angles by the IK (random seed within the gene box; redrawn until the IK reaches it within the
    gene box), the left hand uniformly in the mirror box, and the centroid genes from Eq. 3-10 (clipped to
    the box). ``v`` is uniform. ``mood`` picks the head posture used for Eq. 3-10 (default positive).

    Args:
        rng: Random generator.
        mood: ``"positive"`` or ``"negative"`` or None.

    Returns:
        Genome (10,) within the bounds.

    Raises:
        SeamlessError: No reachable right-hand position in 20 batches of draws (not expected).
    """
    from seamless_sim import ik

    style = MOOD_STYLES[_check_mood(mood or "positive")]
    lo, hi = GENOME_LOWER, GENOME_UPPER
    h = kinematics.fk_head(style.neck(0.0))[:3, 3]
    box = _INIT_BOX_RIGHT
    for _ in range(20):
        n = 16
        r = box[:, 0] + rng.uniform(size=(n, 3)) * (box[:, 1] - box[:, 0])
        seeds = lo[:6] + rng.uniform(size=(n, 6)) * (hi[:6] - lo[:6])
        res = ik.solve("right", _to_base("right", r), q_seed=seeds, pos_tol=_IK_TOL)
        ok = res.reached & np.all((res.q >= lo[:6]) & (res.q <= hi[:6]), axis=1)
        if not ok.any():
            continue
        k = int(np.argmax(ok))
        lh = box[:, 0] + rng.uniform(size=3) * (box[:, 1] - box[:, 0])
        lh[1] = -lh[1]
        g = np.empty(_N)
        g[:6] = res.q[k]
        g[6:9] = LMA_AXES @ ((r[k] + lh + h) / 3.0 - _SPINE_BASE)
        g[_IV] = lo[_IV] + rng.uniform() * (hi[_IV] - lo[_IV])
        return np.clip(g, lo, hi)
    raise SeamlessError("random_genome: no reachable right-hand position drawn")


def _check_mood(mood: str) -> str:
    if mood not in MOODS:
        raise NotFoundError("mood", mood, MOODS)
    return mood


# --------------------------------------------------------------------------------------------- collisions
class CollisionChecker:
    """Kinematic collision check of robot poses in the scene (robot vs robot, robot vs table/boxes/ball).

    Uses its own copy of the scene model, with every collision geom's margin set to ``margin`` so that MuJoCo
    reports pairs closer than that; the twin's physics model is not touched. The floor is ignored (the arms
    cannot reach it and the pedestal stands on it). The ball is parked in box A, as in
    :func:`perform_gesture`.

    Args:
        margin: Clearance in [m].
        scene: Scene MJCF; default ``assets/seamless/scene.xml``.
    """

    def __init__(self, margin: float = 0.01, scene: str | Path | None = None) -> None:
        import mujoco

        from seamless_sim import assets

        path = Path(scene) if scene is not None else assets.SCENE_XML
        if not path.is_file():
            raise NotFoundError("scene file", str(path))
        self._mj = mujoco
        self.model = mujoco.MjModel.from_xml_path(str(path))
        self.data = mujoco.MjData(self.model)
        self.margin = float(margin)
        m = self.model
        self.robot_geom = robot_geom_mask(m)
        collides = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        m.geom_margin[collides] = self.margin
        m.geom_gap[:] = 0.0
        self._ignore = np.zeros(m.ngeom, dtype=bool)
        try:
            self._ignore[m.geom("floor").id] = True
        except KeyError:
            pass
        mujoco.mj_resetDataKeyframe(m, self.data, m.key("home").id)
        park_ball(m, self.data)
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in robot.JOINT_NAMES])
        fingers = ("finger2", "finger3")
        self._fingers = {
            arm: [m.jnt_qposadr[m.joint(f"{arm}_{f}").id] for f in fingers] for arm in robot.ARMS
        }

    def _set(self, q: np.ndarray) -> None:
        d = self.data
        d.qpos[self._qadr] = q
        for k, arm in enumerate(robot.ARMS):
            d.qpos[self._fingers[arm]] = q[_GRIP[k]]

    def contacts(self, q: np.ndarray) -> list[tuple[str, str, float]]:
        """Robot contacts closer than the margin at one pose.

        Args:
            q: Joint angles (16,) in ``robot.JOINT_NAMES`` order [rad].

        Returns:
            ``[(geom1, geom2, distance [m]), ...]`` for pairs with at least one robot geom.
        """
        m, d = self.model, self.data
        self._set(np.asarray(q, dtype=float))
        self._mj.mj_kinematics(m, d)
        self._mj.mj_collision(m, d)
        out = []
        for c in d.contact[: d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if self._ignore[g1] or self._ignore[g2] or not (self.robot_geom[g1] or self.robot_geom[g2]):
                continue
            out.append((m.geom(g1).name, m.geom(g2).name, float(c.dist)))
        return out

    def first_collision(self, qs: np.ndarray) -> tuple[int, tuple[str, str, float]] | None:
        """First pose of a batch (n, 16) with a contact: ``(index, (geom1, geom2, distance))``, or None."""
        for i, q in enumerate(np.asarray(qs, dtype=float).reshape(-1, _NJ)):
            hit = self.contacts(q)
            if hit:
                return i, min(hit, key=lambda h: h[2])
        return None


def robot_geom_mask(model: Any) -> np.ndarray:
    """Boolean mask (ngeom,) of the robot's collision geoms (bodies under ``trunk``)."""
    trunk = model.body("trunk").id
    collides = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    return (model.body_rootid[model.geom_bodyid] == trunk) & collides


_BALL_PARK = np.array([0.45, 0.40, 0.745, 1.0, 0.0, 0.0, 0.0])  # in box A (choice): out of the gesture space


def park_ball(model: Any, data: Any) -> None:
    """Put the ball (if the scene has one) at rest inside box A, out of the gestures' way."""
    import mujoco

    try:
        j = model.joint("ball").id
    except KeyError:
        return
    adr, dof = model.jnt_qposadr[j], model.jnt_dofadr[j]
    data.qpos[adr : adr + 7] = _BALL_PARK
    data.qvel[dof : dof + 6] = 0.0
    mujoco.mj_forward(model, data)


# ---------------------------------------------------------------------------------------------- planning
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
        via: Index of the lead-in route used (``gestures._VIA_ROUTES``; the last one is the direct move).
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


def _min_jerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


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


def _to_base(arm: str, pos_robot: np.ndarray) -> np.ndarray:
    """Robot-frame positions (..., 3) -> the arm's DH base frame (``ik.solve``'s frame)."""
    T = _T_ROBOT_TO_BASE[arm]
    return np.asarray(pos_robot, dtype=float) @ T[:3, :3].T + T[:3, 3]


def _ik_left(pos_robot: np.ndarray, seed: np.ndarray):
    from seamless_sim import ik

    return ik.solve("left", _to_base("left", pos_robot), q_seed=seed, pos_tol=_IK_TOL)


def _loop_targets(
    style: MoodStyle,
    q_c: np.ndarray,
    c: np.ndarray,
    amplitude: float,
    kappa: float,
    phi: np.ndarray,
    seed: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, Any]:
    """Right loop, head, Eq. 3-10 left hand and its IK at phases ``phi``: (q16 (n, 16), l (n, 3), IK)."""
    q_r = _right_loop(q_c, amplitude, kappa, phi)
    neck = style.neck(phi)
    r = kinematics.fk_robot("right", q_r)[..., :3, 3]
    h = kinematics.fk_head(neck)[..., :3, 3]
    lh = 3.0 * c - r - h
    res = _ik_left(lh, seed)
    q = np.zeros(phi.shape + (_NJ,))
    q[..., _NECK] = neck
    q[..., _RIGHT] = q_r
    q[..., _LEFT] = res.q
    q[..., _GRIP] = style.grip
    return q, lh, res


def plan_gesture(
    genome: Any, mood: str, config: GestureConfig | None = None, *, checker: CollisionChecker | None = None
) -> GesturePlan:
    """Plan a gesture from a genome (see the module docstring for every step, repair and rejection).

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
    _check_mood(mood)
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


def _plan_once(genome: np.ndarray, mood: str, cfg: GestureConfig, checker: CollisionChecker) -> GesturePlan:
    """One planning pass of :func:`plan_gesture` (its repairs may leave a genome that needs another pass)."""
    style = MOOD_STYLES[mood]
    requested = check_genome(genome)
    g, repairs = clip_genome(requested)
    q_c = g[:6].copy()
    lim_r = robot.arm_limits("right")

    # 1. Centre pose: Eq. 3-10 and the left-arm IK, with the reach repair.
    c = centroid_to_robot(g[6:9])
    r_c = kinematics.fk_robot("right", q_c)[:3, 3]
    h_c = kinematics.fk_head(style.neck(0.0))[:3, 3]
    l_c = 3.0 * c - r_c - h_c
    seed = robot.MIRROR_SIGN * q_c
    res = _ik_left(l_c, seed)
    q_l_c = res.q
    if not bool(res.reached):
        reached_at = kinematics.fk_robot("left", q_l_c)[:3, 3]
        shift = float(np.linalg.norm(reached_at - l_c))
        dist = float(np.linalg.norm(l_c - np.array([0.0, robot.SHOULDER_OFFSET, robot.SHOULDER_HEIGHT])))
        if shift > cfg.max_repair_shift:
            raise InfeasibleGestureError(
                f"left hand out of reach: Eq. 3-10 puts it at {np.round(l_c, 3).tolist()} m (robot frame), "
                f"{dist:.3f} m from the left shoulder (arm length {_ARM_LENGTH:.3f} m); "
                f"the closest reachable point is {shift:.3f} m away (repair limit {cfg.max_repair_shift} m)"
            )
        # Step back toward the shoulder so that the loop (and the head's motion) has room inside the reach.
        shoulder = np.array([0.0, robot.SHOULDER_OFFSET, robot.SHOULDER_HEIGHT])
        reach = float(np.linalg.norm(reached_at - shoulder))
        inside = shoulder + (reached_at - shoulder) * max(0.0, 1.0 - _REACH_BACKOFF / max(reach, 1e-9))
        res_in = _ik_left(inside, q_l_c)
        if bool(res_in.reached):
            reached_at, q_l_c = inside, res_in.q
            shift = float(np.linalg.norm(reached_at - l_c))
        new_d = LMA_AXES @ ((r_c + reached_at + h_c) / 3.0 - _SPINE_BASE)
        if np.any(new_d < GENOME_LOWER[6:9] - 1e-12) or np.any(new_d > GENOME_UPPER[6:9] + 1e-12):
            raise InfeasibleGestureError(
                f"left hand out of reach, and moving it to the closest reachable point ({shift:.3f} m) "
                f"would put the centroid at {np.round(new_d, 3).tolist()} m, outside the gene bounds"
            )
        repairs.append(
            f"left hand out of reach: moved {shift:.3f} m, to {_REACH_BACKOFF * 100:.0f} cm inside the "
            f"closest reachable point; centroid genes "
            f"{np.round(g[6:9], 4).tolist()} -> {np.round(new_d, 4).tolist()} m"
        )
        g[6:9] = new_d
        c = centroid_to_robot(g[6:9])
    q_centre = np.zeros(_NJ)
    q_centre[_NECK], q_centre[_RIGHT] = style.neck(0.0), q_c
    q_centre[_LEFT], q_centre[_GRIP] = q_l_c, style.grip
    hit = checker.contacts(q_centre)
    if hit:
        moved = _repair_left_collision(checker, q_centre, hit, l_c if bool(res.reached) else None, cfg)
        if moved is None:
            a, b, dist = min(hit, key=lambda x: x[2])
            raise InfeasibleGestureError(f"centre pose collides: {a} / {b} (distance {dist * 1000:.1f} mm)")
        lh_new, q_l_c, why = moved
        new_d = LMA_AXES @ ((r_c + lh_new + h_c) / 3.0 - _SPINE_BASE)
        if np.any(new_d < GENOME_LOWER[6:9] - 1e-12) or np.any(new_d > GENOME_UPPER[6:9] + 1e-12):
            raise InfeasibleGestureError(
                f"centre pose collides ({why}); the repair would move the centroid out of bounds"
            )
        repairs.append(
            f"{why}; centroid genes {np.round(g[6:9], 4).tolist()} -> {np.round(new_d, 4).tolist()} m"
        )
        g[6:9] = new_d
        c = centroid_to_robot(g[6:9])
        q_centre[_LEFT] = q_l_c

    # 2. Loop: amplitude from v, shrunk to fit limits, reach, IK continuity, servo speeds and collisions.
    amplitude = g[_IV] / cfg.omega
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
            jumps = np.abs(np.diff(np.concatenate([q_loop[:, _LEFT], q_loop[:1, _LEFT]]), axis=0)).max()
            if jumps > _JUMP_TOL:
                # Retry seeding each sample from its neighbour (walk around the loop) before giving up.
                q_seq = np.empty((len(phi), 6))
                prev = q_l_c
                for i in range(len(phi)):
                    r1 = _ik_left(lh[i], prev)
                    q_seq[i] = prev = r1.q
                q_loop[:, _LEFT] = q_seq
                jumps = np.abs(np.diff(np.concatenate([q_seq, q_seq[:1]]), axis=0)).max()
                if jumps > _JUMP_TOL:
                    problem = f"left-arm IK switches branch along the loop (jump {jumps:.2f} rad)"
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
    if amplitude < g[_IV] / cfg.omega:
        g[_IV] = amplitude * cfg.omega  # the effective speed of a shrunk loop
    key_idx = [0, cfg.n_phase // 3, 2 * cfg.n_phase // 3]
    key_poses = q_loop[key_idx].copy()

    # 3. Timeline: lead-in through a via pose, loops, lead-out, hold.
    dt = 1.0 / cfg.control_rate
    home = np.zeros(_NJ)
    m1 = key_poses[0]
    via_used, lead = None, None
    reasons = []
    for k, route in enumerate(_VIA_ROUTES):
        waypoints = [home, *(_via_pose(v, style) for v in route), m1]
        bad = None
        for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
            s = np.linspace(0.0, 1.0, _LEAD_SAMPLES + 1)[1:]
            hit = checker.first_collision(a + _min_jerk(s)[:, None] * (b - a))
            if hit is not None:
                bad = f"{hit[1][0]} / {hit[1][1]}"
                break
        if bad is None:
            via_used, lead = k, waypoints
            break
        reasons.append(bad)
    if lead is None:
        raise InfeasibleGestureError(
            f"no collision-free lead-in from home to m1 (collisions: {'; '.join(reasons)})"
        )
    parts_q: list[np.ndarray] = []
    parts_seg: list[np.ndarray] = []
    parts_phase: list[np.ndarray] = []
    parts_eyes: list[np.ndarray] = []

    def add_move(a: np.ndarray, b: np.ndarray, seg: int, eyes_a: np.ndarray, eyes_b: np.ndarray) -> None:
        peak = 1.875 * np.abs(b - a) / (cfg.lead_speed_margin * slew)
        n = max(1, int(math.ceil(max(cfg.lead_min_duration, float(peak.max())) / dt - 1e-9)))
        s = _min_jerk(np.arange(1, n + 1) / n)[:, None]
        parts_q.append(a + s * (b - a))
        parts_eyes.append(eyes_a + s * (eyes_b - eyes_a))
        parts_seg.append(np.full(n, seg))
        parts_phase.append(np.full(n, np.nan))

    eyes0 = style.eyes(0.0)
    parts_q.append(home[None])
    parts_eyes.append(_REST_EYES[None])
    parts_seg.append(np.zeros(1, dtype=int))
    parts_phase.append(np.full(1, np.nan))
    for i, (a, b) in enumerate(zip(lead[:-1], lead[1:], strict=True)):
        add_move(a, b, 0, _REST_EYES if i == 0 else eyes0, eyes0)
    n_before = sum(len(p) for p in parts_q)
    loop_start = (n_before - 1) * dt
    n_loop = int(math.ceil((cfg.n_cycles * cfg.period + cfg.ramp) / dt - 1e-9))
    phase = _phase_profile(n_loop, dt, cfg.ramp, 2.0 * math.pi * cfg.n_cycles)[1:]
    q_perf = _eval_loop(style, q_c, amplitude, cfg.kappa, q_loop[:, _LEFT], phase, cfg.n_phase)
    parts_q.append(q_perf)
    parts_eyes.append(style.eyes(phase))
    parts_seg.append(np.ones(n_loop, dtype=int))
    parts_phase.append(phase)
    loop_end = loop_start + n_loop * dt
    back = lead[::-1]
    for i, (a, b) in enumerate(zip(back[:-1], back[1:], strict=True)):
        add_move(a, b, 2, eyes0, _REST_EYES if i == len(back) - 2 else eyes0)
    n_hold = int(round(cfg.settle / dt))
    if n_hold:
        parts_q.append(np.repeat(home[None], n_hold, axis=0))
        parts_eyes.append(np.repeat(_REST_EYES[None], n_hold, axis=0))
        parts_seg.append(np.full(n_hold, 3))
        parts_phase.append(np.full(n_hold, np.nan))
    targets = np.concatenate(parts_q)
    n_all = len(targets)
    t = np.arange(n_all) * dt
    targets = np.clip(targets, _LOWER, _UPPER)  # float dust only: every part is planned inside the limits
    return GesturePlan(
        mood=mood,
        genome=g,
        genome_requested=requested,
        repairs=tuple(repairs),
        amplitude=float(amplitude),
        t=t,
        targets=targets,
        phase=np.concatenate(parts_phase),
        eyes=np.concatenate(parts_eyes),
        segment=np.concatenate(parts_seg).astype(int),
        loop_start=float(loop_start),
        loop_end=float(loop_end),
        key_poses=key_poses,
        left_hand_targets=lh[key_idx].copy(),
        via=int(via_used),
        config=cfg,
    )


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
            res = _ik_left(target, q_centre[_LEFT])
            if not bool(res.reached):
                continue
            q[_LEFT] = res.q
            if not checker.contacts(q):
                a, b, _ = hit[0]
                return target, res.q, f"left hand moved {step * 100:.0f} cm {name}, off {what} ({a} / {b})"
    return None


def _via_pose(via_right: np.ndarray, style: MoodStyle) -> np.ndarray:
    q = np.zeros(_NJ)
    q[_RIGHT] = via_right
    q[_LEFT] = robot.MIRROR_SIGN * via_right
    q[_NECK] = style.neck(0.0)
    q[_GRIP] = style.grip
    return q


def _slew_limits() -> np.ndarray:
    """Servo setpoint rate limits (16,) in [rad/s], read from the generated robot model (cached)."""
    global _SLEW
    if _SLEW is None:
        import mujoco

        from seamless_sim import assets

        m = mujoco.MjModel.from_xml_path(str(assets.ROBOT_XML))
        _SLEW = np.array([m.actuator_dynprm[m.actuator(n).id, 7] for n in robot.JOINT_NAMES])
        _SLEW.setflags(write=False)
    return _SLEW


_SLEW: np.ndarray | None = None


def _periodic_spline(q_left: np.ndarray, n_phase: int):
    from scipy.interpolate import CubicSpline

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
    q = np.zeros((len(phase), _NJ))
    q[:, _NECK] = style.neck(phase)
    q[:, _RIGHT] = _right_loop(q_c, amplitude, kappa, phase)
    q[:, _LEFT] = _periodic_spline(q_left, n_phase)(np.mod(phase, 2.0 * math.pi))
    q[:, _GRIP] = style.grip
    return q


# --------------------------------------------------------------------------------------------- execution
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
    lma: Any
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


class _EyeAnimator:
    """Draws the eye channel on the head screen by moving/resizing the (visual-only) eye geoms of a model."""

    def __init__(self, model: Any) -> None:
        import mujoco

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
        if not self.ids:
            return
        m = self.model
        m.geom_pos[self.ids] = self.base_pos + eyes[0] * self.side + eyes[1] * self.up
        m.geom_size[self.ids, 0] = eyes[2]
        m.geom_rgba[self.ids] = self.base_rgba if rgba is None else np.asarray(rgba)

    def restore(self) -> None:
        if not self.ids:
            return
        m = self.model
        m.geom_pos[self.ids] = self.base_pos
        m.geom_size[self.ids] = self.base_size
        m.geom_rgba[self.ids] = self.base_rgba


def perform_gesture(
    plan: GesturePlan, twin: Any = None, *, frame_callback: Callable[[Any, int], None] | None = None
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
    from perception.lma import lma_features_from_points
    from perception.states import classify
    from seamless_sim.twin import Twin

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
    eyes = _EyeAnimator(m)
    style = MOOD_STYLES[plan.mood]
    n = len(plan.t)
    q = np.empty((n, _NJ))
    targets = np.empty((n, _NJ))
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
    ref = np.broadcast_to(_SPINE_BASE, (n, 3))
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
    lma: Any,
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
    counts = np.bincount(np.asarray(labels)[sel], minlength=10)[:10]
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
        self.mood = _check_mood(mood)
        self.config = config or GestureConfig()
        self.checker = CollisionChecker(self.config.collision_margin)
        self._twin: Any = None
        self._cache: dict[bytes, GestureResult] = {}
        self.cache_size = int(cache_size)
        self.reject_contacts = reject_contacts
        self.n_simulated = 0

    @property
    def twin(self) -> Any:
        """The twin used for execution (made on first use)."""
        if self._twin is None:
            from seamless_sim.twin import Twin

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


# --------------------------------------------------------------------------------------------- rendering
def render_gesture(
    plan: GesturePlan,
    path: str | Path,
    *,
    camera: str = "front",
    width: int = 480,
    height: int = 360,
    fps: float = 25.0,
    twin: Any = None,
) -> GestureResult:
    """Execute a plan and write it as an ``.mp4`` clip.

    Args:
        plan: From :func:`plan_gesture`.
        path: Output file.
        camera: Camera name (``front``, ``kinect``, ``side``).
        width: Frame width in [px].
        height: Frame height in [px].
        fps: Clip frame rate (a divisor of the control rate is used).
        twin: Twin to reuse.

    Returns:
        The measured result (the same as :func:`perform_gesture`'s).
    """
    from seamless_sim.twin import Twin, VideoWriter

    own = twin is None
    if own:
        twin = Twin(control_rate=plan.config.control_rate)
    every = max(1, int(round(plan.config.control_rate / fps)))
    writer = VideoWriter(path, fps=plan.config.control_rate / every)
    try:
        twin.reset("home")
        park_ball(twin.model, twin.data)
        writer.write(twin.render(camera, width=width, height=height))

        def frame(tw: Any, k: int) -> None:
            if k % every == 0:
                writer.write(tw.render(camera, width=width, height=height))

        result = perform_gesture(plan, twin, frame_callback=frame)
    finally:
        writer.close()
        if own:
            twin.close()
    return result


def render_segments(
    plan: GesturePlan,
    path: str | Path | None = None,
    *,
    camera: str = "front",
    width: int = 240,
    height: int = 240,
    twin: Any = None,
) -> np.ndarray:
    """Render the key poses m1, m2, m3 side by side (like thesis Tables 4-1..4-3).

    Args:
        plan: The plan.
        path: PNG file to write (None: only return the image).
        camera: Camera name.
        width: Width of one pose in [px].
        height: Height in [px].
        twin: Twin to reuse.

    Returns:
        RGB image (height, 3 width, 3) uint8.
    """
    from seamless_sim.twin import Twin

    own = twin is None
    if own:
        twin = Twin(control_rate=plan.config.control_rate)
    style = MOOD_STYLES[plan.mood]
    eyes = _EyeAnimator(twin.model)
    frames = []
    try:
        key_phases = 2.0 * math.pi * np.arange(3) / 3.0
        for k in range(3):
            twin.reset("home")
            park_ball(twin.model, twin.data)
            twin.set_joint_positions(plan.key_poses[k])
            eyes.apply(style.eyes(key_phases[k]), style.eye_rgba)
            frames.append(twin.render(camera, width=width, height=height))
    finally:
        eyes.restore()
        if own:
            twin.close()
    img = np.concatenate(frames, axis=1)
    if path is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        Path(path).parent.mkdir(parents=True, exist_ok=True)
        plt.imsave(str(path), img)
    return img


# ---------------------------------------------------------------------------------------------- library
_LIBRARY_FORMAT = "seamless-gestures"
_LIBRARY_VERSION = 1


def save_library(
    path: str | Path,
    mood: str,
    gestures: Sequence[Mapping[str, Any]],
    *,
    meta: Mapping[str, Any] | None = None,
) -> Path:
    """Write a mood's gesture library as JSON (atomically).

    Args:
        path: Output file.
        mood: The mood of every gesture.
        gestures: One dict per gesture with at least ``genome`` (``{name: value}`` or a list of 10); other
            keys (fitness, ratings, features, segments, repairs) are kept as given.
        meta: Extra top-level information (configuration, run details).

    Returns:
        The path.
    """
    _check_mood(mood)
    items = []
    for i, gest in enumerate(gestures):
        if "genome" not in gest:
            raise InvalidInputError(f"gesture {i} has no 'genome'")
        gen = gest["genome"]
        g = genome_from_dict(gen) if isinstance(gen, Mapping) else check_genome(gen)
        items.append({**gest, "genome": genome_to_dict(g)})
    doc = {"format": _LIBRARY_FORMAT, "version": _LIBRARY_VERSION, "mood": mood, **dict(meta or {})}
    doc["gestures"] = items
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return safe_io.write_text(path, json.dumps(doc, indent=1) + "\n")


def load_library(path: str | Path) -> tuple[str, list[dict[str, Any]]]:
    """Read a gesture library written by :func:`save_library`.

    Returns:
        ``(mood, gestures)``; each gesture dict has its ``genome`` as an array (10,).

    Raises:
        NotFoundError: The file does not exist.
        InvalidInputError: Not a gesture library, or a malformed entry (the message names it).
    """
    path = Path(path)
    if not path.is_file():
        raise NotFoundError("gesture library", str(path))
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{path}: not JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(doc, dict) or doc.get("format") != _LIBRARY_FORMAT:
        raise InvalidInputError(f"{path}: not a gesture library (format must be {_LIBRARY_FORMAT!r})")
    mood = doc.get("mood")
    if mood not in MOODS:
        raise InvalidInputError(f"{path}: mood {mood!r} is not one of {', '.join(MOODS)}")
    out = []
    for i, gest in enumerate(doc.get("gestures", [])):
        try:
            g = genome_from_dict(gest["genome"])
        except (KeyError, TypeError, InvalidInputError) as exc:
            raise InvalidInputError(f"{path}: gesture {i}: bad genome ({exc})") from None
        out.append({**gest, "genome": g})
    return mood, out


def symmetric_genome(q_right: Any, v: float, mood: str) -> np.ndarray:
    """The genome whose centre pose has the left hand at the mirror image of the right hand.

    Eq. 3-10 read backwards: ``c = (r + mirror(r) + h) / 3`` with the mood's head at phase 0. Handy for
    hand-made typical gestures (tests, examples); the GA does not use it.

    Args:
        q_right: Right-arm angles (6,) in [rad].
        v: Rotational speed in [rad/s].
        mood: Picks the head posture.

    Returns:
        Genome (10,) (not clipped: check it with :func:`clip_genome` if needed).
    """
    q = kinematics.check_q(q_right)
    style = MOOD_STYLES[_check_mood(mood)]
    r = kinematics.fk_robot("right", q)[:3, 3]
    mirror = r * np.array([1.0, -1.0, 1.0])
    h = kinematics.fk_head(style.neck(0.0))[:3, 3]
    d = LMA_AXES @ ((r + mirror + h) / 3.0 - _SPINE_BASE)
    return np.concatenate([q, d, [float(v)]])
