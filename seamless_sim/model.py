"""Generate the robot's MJCF, scene MJCF and URDF from ``seamless_sim.robot`` (the one source of truth).

``seamless-sim build-assets`` writes ``assets/seamless/{seamless.xml, scene.xml, seamless.urdf}``; a test checks that
the committed files equal what this module writes. Every body frame of an arm is its DH frame (joint axis = local z),
so the MJCF, the URDF and ``kinematics.fk`` agree by construction, and the tests check that they do.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from seamless_sim import robot, servo
from seamless_sim.errors import InvalidInputError
from seamless_sim.kinematics import dh_transform

__all__ = [
    "BALL_RADIUS",
    "BOXES",
    "FINGER_NAMES",
    "GRASP_OFFSET",
    "HAND_SITES",
    "BodySpec",
    "GeomSpec",
    "robot_bodies",
    "robot_mjcf",
    "scene_mjcf",
    "urdf",
]

# --- scene layout (choice; only the names are fixed) --------------------------------------------------------
TABLE_TOP = 0.70  # [m] table surface height
TABLE_CENTER = (0.55, 0.10)  # [m] x, y of the table centre in the robot frame
TABLE_HALF = (0.25, 0.45, 0.02)  # [m] half sizes (x, y, thickness)
BOX_INNER_HALF = 0.085  # [m] inner half width of a box
BOX_HEIGHT = 0.12  # [m]
BOX_WALL = 0.008  # [m]
# Both boxes lie in front of the left (dominant) hand, 30 cm apart (thesis Figure 4-6 shows two boxes side by side).
BOXES = {"box_a": (0.45, 0.40), "box_b": (0.45, 0.10)}
BALL_RADIUS = 0.034  # [m] a tennis-ball-sized ball
BALL_MASS = 0.058  # [kg]
# The Kinect V2 sits on a bracket in front of the neck, under the head, looking level at the person across the
# table (the synthetic persons of perception stand about 2.2 m in front of it with their feet 1.3 m below it).
KINECT_POS = (0.22, 0.0, 1.30)  # [m]
PERSON_X = 2.45  # [m] where the synthetic person stands (for the overview camera)

# --- hand and gripper (choice) ------------------------------------------------------------------------------
PALM_LENGTH = 0.070  # [m] wrist centre to finger hinges, along the hand's x axis
FINGER_RADIAL = 0.042  # [m] finger hinge distance from the hand axis (outside the ball, so the fingers can cage it)
FINGER_LENGTH = 0.055  # [m] proximal segment
FINGER_TIP_LENGTH = 0.035  # [m] distal segment, bent inwards by FINGER_TIP_BEND
FINGER_TIP_BEND = math.radians(45.0)
FINGER_SPLAY = math.radians(25.0)  # [rad] outward tilt of an open finger (grip joint = 0)
# A gripped ball rests against the palm: its centre lies this far behind the hand-tip site, along the hand axis.
GRASP_OFFSET = robot.HAND_LENGTH - (PALM_LENGTH + 0.036)
FINGER_NAMES = ("grip", "finger2", "finger3")  # finger 1's joint is the actuated <arm>_grip
HAND_SITES = {"left": "left_hand", "right": "right_hand"}

_GREY, _DARK, _WHITE, _ACCENT = "0.62 0.64 0.67 1", "0.18 0.19 0.21 1", "0.92 0.92 0.90 1", "0.10 0.45 0.80 1"


def _fmt(x: float) -> str:
    s = f"{x:.10f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _vec(v) -> str:
    return " ".join(_fmt(float(x)) for x in v)


def _quat_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix, w >= 0."""
    q = np.empty(4)
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q[:] = (0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s)
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def _rpy_from_matrix(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (fixed axes X, Y, Z: R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.cos(pitch) > 1e-9:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything into yaw
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    return roll, pitch, yaw


def _rot_axis(axis: str, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _pose(R: np.ndarray | None = None, p=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = p
    return T


@dataclass
class GeomSpec:
    """One geom: ``kind`` is capsule/cylinder (``fromto``), sphere or box (``pos``, ``size``)."""

    name: str
    kind: str
    size: tuple[float, ...]
    fromto: tuple[float, ...] | None = None
    pos: tuple[float, ...] = (0.0, 0.0, 0.0)
    quat: tuple[float, ...] | None = None
    rgba: str = _GREY
    collide: bool = True


@dataclass
class BodySpec:
    """A rigid body of the robot: its pose in the parent frame, its joint (hinge about local z) and inertia."""

    name: str
    parent: str | None
    T: np.ndarray  # parent frame -> body frame, (4, 4)
    joint: str | None = None
    joint_class: str | None = None
    limits: tuple[float, float] | None = None
    mass: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[float, float, float] = (0.0, 0.0, 0.0)  # principal moments about the COM, body axes
    geoms: list[GeomSpec] = field(default_factory=list)
    sites: list[tuple[str, tuple[float, float, float], np.ndarray | None]] = field(default_factory=list)


def _cylinder_inertia(mass: float, radius: float, length: float, axis: int) -> tuple[float, float, float]:
    """Principal moments of a solid cylinder along body axis ``axis`` (0, 1, 2)."""
    axial = 0.5 * mass * radius**2
    trans = mass * (3 * radius**2 + length**2) / 12.0
    out = [trans, trans, trans]
    out[axis] = axial
    return (out[0], out[1], out[2])


def _dh_body_transform(i: int) -> np.ndarray:
    row = robot.DH_TABLE[i]
    return dh_transform(row.alpha, row.a, row.theta_offset, row.d)


def _arm_bodies(arm: str) -> list[BodySpec]:
    """Bodies of one arm. Body i is DH frame i (joint i about local z); see module docstring."""
    names = robot.arm_joint_names(arm)
    lim = robot.arm_limits(arm)
    drive = ("shoulder", "shoulder", "elbow", "elbow", "wrist", "wrist")
    base = robot.transform_base_to_robot(arm)
    base[2, 3] = 0.0  # bodies hang from the trunk, whose frame sits at the shoulder line centre
    L = robot.LINKS
    r_sh, r_ua, r_fa = L["shoulder"].radius, L["upper_arm"].radius, L["forearm"].radius
    bodies: list[BodySpec] = []
    for i, jname in enumerate(names):
        T = _dh_body_transform(i)
        parent = "trunk" if i == 0 else f"{names[i - 1]}_link"
        if i == 0:
            T = base @ T
        b = BodySpec(f"{jname}_link", parent, T, jname, drive[i], (float(lim[i, 0]), float(lim[i, 1])))
        if i == 0:  # shoulder flexion housing: a drum on the joint axis, frame 1 sits at the shoulder
            m = L["shoulder"].mass
            b.mass, b.inertia = m, _cylinder_inertia(m, r_sh, 0.09, 2)
            b.geoms.append(GeomSpec(f"{jname}_drum", "cylinder", (r_sh,), (0, 0, -0.045, 0, 0, 0.045), rgba=_DARK))
        elif i == 1:  # abduction drive, axis forward
            m = 0.4
            b.mass, b.inertia = m, _cylinder_inertia(m, 0.04, 0.08, 2)
            b.geoms.append(GeomSpec(f"{jname}_drum", "cylinder", (0.040,), (0, 0, -0.04, 0, 0, 0.04), rgba=_DARK))
        elif i == 2:  # upper arm: origin at the elbow, shoulder at z = -L_UA
            m, ln = L["upper_arm"].mass, robot.UPPER_ARM_LENGTH
            b.mass, b.com, b.inertia = m, (0, 0, -0.45 * ln), _cylinder_inertia(m, r_ua, ln, 2)
            b.geoms.append(GeomSpec(f"{jname}_upper_arm", "capsule", (r_ua,), (0, 0, -ln + 0.06, 0, 0, -0.05)))
        elif i == 3:  # elbow drive, axis lateral
            m = 0.3
            b.mass, b.inertia = m, _cylinder_inertia(m, 0.038, 0.08, 2)
            b.geoms.append(GeomSpec(f"{jname}_drum", "cylinder", (0.038,), (0, 0, -0.04, 0, 0, 0.04), rgba=_DARK))
        elif i == 4:  # forearm: origin at the wrist, elbow at z = -L_LA
            m, ln = L["forearm"].mass, robot.LOWER_ARM_LENGTH
            b.mass, b.com, b.inertia = m, (0, 0, -0.45 * ln), _cylinder_inertia(m, r_fa, ln, 2)
            b.geoms.append(GeomSpec(f"{jname}_forearm", "capsule", (r_fa,), (0, 0, -ln + 0.05, 0, 0, -0.045)))
        else:  # hand: x along the hand, tip (DH hand frame) at x = L_h
            m = L["hand"].mass
            b.mass, b.com, b.inertia = m, (0.035, 0, 0), _cylinder_inertia(m, 0.035, PALM_LENGTH, 0)
            b.geoms.append(GeomSpec(f"{jname}_wrist", "sphere", (0.032,), rgba=_DARK))
            b.geoms.append(
                GeomSpec(f"{arm}_palm", "cylinder", (0.036,), (0.015, 0, 0, PALM_LENGTH - 0.01, 0, 0), rgba=_DARK)
            )
            b.geoms.append(GeomSpec(f"{arm}_palm_plate", "cylinder", (0.05,), (PALM_LENGTH - 0.012, 0, 0,
                                    PALM_LENGTH, 0, 0), rgba=_DARK))  # fmt: skip
            b.sites.append((robot_hand_site(arm), (robot.HAND_LENGTH, 0.0, 0.0), None))
        bodies.append(b)
    bodies.extend(_finger_bodies(arm, f"{names[-1]}_link"))
    return bodies


def robot_hand_site(arm: str) -> str:
    """Name of the hand-tip site of an arm."""
    return HAND_SITES[arm]


def _finger_bodies(arm: str, hand_body: str) -> list[BodySpec]:
    """Three fingers at 120 deg around the hand axis, each a hinge at the palm rim that curls towards the axis.

    Finger frame: x along the finger (tip at x = FINGER_LENGTH), hinge axis z. At grip = 0 the finger is splayed
    outwards by FINGER_SPLAY; positive grip angles close it. Fingers 2 and 3 follow finger 1 through equality
    constraints (one actuated DOF).
    """
    m = robot.LINKS["finger"].mass
    r = robot.LINKS["finger"].radius
    lo, hi = robot.GRIP_RANGE
    out = []
    for k, fname in enumerate(FINGER_NAMES):
        phi = 2.0 * math.pi * k / 3.0
        radial = np.array([0.0, math.cos(phi), math.sin(phi)])  # outward direction in the hand's y-z plane
        tangent = np.cross([1.0, 0.0, 0.0], radial)  # hinge axis; +angle turns the finger towards the axis
        # Finger frame axes in hand coordinates: x = along the open finger, z = hinge axis (pointing so that a
        # positive rotation moves the tip towards -radial), y = z cross x.
        x_open = math.cos(FINGER_SPLAY) * np.array([1.0, 0.0, 0.0]) + math.sin(FINGER_SPLAY) * radial
        z_axis = -tangent
        y_axis = np.cross(z_axis, x_open)
        R = np.column_stack([x_open, y_axis, z_axis])
        T = _pose(R, np.array([PALM_LENGTH, 0.0, 0.0]) + FINGER_RADIAL * radial)
        jname = f"{arm}_{fname}"
        b = BodySpec(f"{jname}_link", hand_body, T, jname, "gripper" if k == 0 else "finger", (lo, hi))
        b.mass, b.com = m, (FINGER_LENGTH / 2, 0, 0)
        b.inertia = _cylinder_inertia(m, r, FINGER_LENGTH + FINGER_TIP_LENGTH, 0)
        b.geoms.append(GeomSpec(f"{jname}_proximal", "capsule", (r,), (0.006, 0, 0, FINGER_LENGTH, 0, 0),
                                rgba=_WHITE))  # fmt: skip
        tip = (FINGER_LENGTH + FINGER_TIP_LENGTH * math.cos(FINGER_TIP_BEND),
               FINGER_TIP_LENGTH * math.sin(FINGER_TIP_BEND), 0.0)  # fmt: skip
        b.geoms.append(GeomSpec(f"{jname}_distal", "capsule", (r,), (FINGER_LENGTH, 0, 0, *tip), rgba=_WHITE))
        out.append(b)
    return out


def _neck_bodies() -> list[BodySpec]:
    """Neck yaw (about z on the trunk centre line), then neck roll (nodding about the yawed y axis), then head."""
    lo_r, hi_r = robot.joint("neck_roll").lower, robot.joint("neck_roll").upper
    lo_y, hi_y = robot.joint("neck_yaw").lower, robot.joint("neck_yaw").upper
    yaw = BodySpec("neck_yaw_link", "trunk", _pose(None, (0, 0, robot.NECK_OFFSET)), "neck_yaw", "neck_yaw",
                   (lo_y, hi_y))  # fmt: skip
    m = robot.LINKS["neck"].mass
    yaw.mass, yaw.com, yaw.inertia = m, (0, 0, -0.03), _cylinder_inertia(m, 0.03, 0.06, 2)
    yaw.geoms.append(GeomSpec("neck", "cylinder", (0.03,), (0, 0, -0.07, 0, 0, 0.06), rgba=_DARK))
    # Roll body: hinge axis = robot y through the head's centre of mass, so rotate the body frame so that local
    # z -> robot +y (x stays forward, local y = robot -z): a positive angle nods down, as in kinematics.fk_head.
    # Robot-frame offsets (x, y, z) from the pivot read (x, -z, y) locally.
    R = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    head = BodySpec("neck_roll_link", "neck_yaw_link", _pose(R, (0, 0, robot.NECK_ROLL_HEIGHT)), "neck_roll",
                    "neck_roll", (lo_r, hi_r))  # fmt: skip
    hx, hy, hz = robot.HEAD_OFFSET
    hz -= robot.NECK_ROLL_HEIGHT  # head site above the pivot
    centre = (hx - 0.055, -hz, hy)
    m = robot.LINKS["head"].mass
    head.mass, head.com = m, (0.0, 0.0, 0.0)  # balanced on the nodding axis
    head.inertia = (m * (0.12**2 + 0.16**2) / 12, m * (0.10**2 + 0.16**2) / 12, m * (0.10**2 + 0.12**2) / 12)
    head.geoms.append(GeomSpec("head_shell", "box", (0.05, 0.09, 0.12), pos=centre, rgba=_WHITE))
    screen_pos = (hx - 0.002, -hz, hy)
    head.geoms.append(GeomSpec("eyes_screen", "box", (0.002, 0.075, 0.10), pos=screen_pos, rgba=_DARK,
                               collide=False))  # fmt: skip
    for side, dy in (("left", 0.035), ("right", -0.035)):  # the "eyes" drawn on the screen (thesis Figure 3-2)
        head.geoms.append(GeomSpec(f"{side}_eye", "cylinder", (0.016,), (hx - 0.001, -hz - 0.012, dy, hx + 0.001,
                                   -hz - 0.012, dy), rgba=_ACCENT, collide=False))  # fmt: skip
    head.sites.append(("head", (hx, -hz, hy), R.T))  # site frame: x out of the screen, z up
    return [yaw, head]


def robot_bodies() -> list[BodySpec]:
    """All bodies of the robot in tree order (parents before children)."""
    trunk = BodySpec("trunk", None, _pose(None, (0, 0, robot.SHOULDER_HEIGHT)))
    m, r = robot.LINKS["trunk"].mass, robot.LINKS["trunk"].radius
    trunk.mass, trunk.com = m, (0, 0, -0.2)
    trunk.inertia = (m * (0.28**2 + 0.45**2) / 12, m * (0.26**2 + 0.45**2) / 12, m * (0.26**2 + 0.28**2) / 12)
    trunk.geoms.append(GeomSpec("torso", "box", (0.12, r, 0.20), pos=(0, 0, -0.19), rgba=_WHITE))
    trunk.geoms.append(GeomSpec("shoulder_bar", "capsule", (0.04,), (0, -0.14, 0.0, 0, 0.14, 0.0), rgba=_GREY,
                                collide=False))  # fmt: skip
    trunk.geoms.append(GeomSpec("pedestal", "cylinder", (0.08,), (0, 0, -robot.SHOULDER_HEIGHT, 0, 0, -0.39),
                                rgba=_DARK))  # fmt: skip
    trunk.geoms.append(GeomSpec("kinect", "box", (0.03, 0.125, 0.02), pos=(KINECT_POS[0] - 0.03, 0,
                                KINECT_POS[2] - robot.SHOULDER_HEIGHT), rgba=_DARK, collide=False))  # fmt: skip
    trunk.geoms.append(GeomSpec("kinect_bracket", "box", (0.08, 0.015, 0.008), pos=(KINECT_POS[0] - 0.12, 0,
                                KINECT_POS[2] - robot.SHOULDER_HEIGHT - 0.02), rgba=_GREY, collide=False))  # fmt: skip
    return [trunk, *_neck_bodies(), *_arm_bodies("left"), *_arm_bodies("right")]


# ------------------------------------------------------------------------------------------------- MJCF
def _el(parent: ET.Element, tag: str, **attrs: object) -> ET.Element:
    return ET.SubElement(parent, tag, {k.rstrip("_"): str(v) for k, v in attrs.items() if v is not None})


def _geom_el(parent: ET.Element, g: GeomSpec) -> None:
    cls = "collision" if g.collide else "visual"
    attrs: dict[str, object] = {"name": g.name, "class": cls, "type": g.kind, "size": _vec(g.size)}
    if g.fromto is not None:
        attrs["fromto"] = _vec(g.fromto)
    else:
        attrs["pos"] = _vec(g.pos)
    if g.quat is not None:
        attrs["quat"] = _vec(g.quat)
    attrs["rgba"] = g.rgba
    _el(parent, "geom", **attrs)


def _servo_defaults(default: ET.Element, gains: Mapping[str, servo.ServoTuning] | None) -> None:
    """One default class per servo type, holding armature, damping, limits and the drive's PID (STYLE.md).

    Without ``gains`` the classes keep the same joints but drive them with plain torque motors (same torque
    limit): the "no servo logic" reference model of the benchmark.
    """
    for cls in (*servo.SERVO_CLASSES, "finger"):
        armature, damping, frictionloss, torque_limit = servo.passive_parameters(cls)
        d = _el(default, "default", class_=cls)
        _el(d, "joint", armature=_fmt(armature), damping=_fmt(damping), frictionloss=_fmt(frictionloss))
        if cls == "finger":
            continue  # passive fingers follow the gripper through equality constraints
        if gains is None:
            _el(d, "motor", forcerange=_vec((-torque_limit, torque_limit)))
            continue
        g = gains[cls]
        _el(d, "dcmotor", input="pos", nominal=_vec(g.nominal), saturation=_fmt(g.torque_limit),
            controller=_vec((g.kp, g.ki, g.kd, g.slewmax, g.imax, g.nominal[0])))  # fmt: skip


def robot_mjcf(servos: bool = True, gains: Mapping[str, servo.ServoTuning] | None = None) -> str:
    """The robot-only MJCF (``assets/seamless/seamless.xml`` with the tuned gains).

    Args:
        servos: Drive the joints with the PID servos (the twin). False gives the same model with plain torque
            motors instead, for reference measurements (and for computing the loads the gains are tuned on).
        gains: Servo class -> gains, needed with ``servos``: ``seamless_sim.tuning.tuned_gains()``, or call
            ``seamless_sim.tuning.tuned_robot_mjcf()``.

    Raises:
        InvalidInputError: ``servos`` without ``gains``.
    """
    if servos and gains is None:
        raise InvalidInputError(
            "robot_mjcf(servos=True) needs gains=...: use seamless_sim.tuning.tuned_robot_mjcf() for the twin's "
            "gains, or robot_mjcf(servos=False) for plain motors"
        )
    if not servos:
        gains = None
    root = ET.Element("mujoco", model="seamless")
    _el(root, "compiler", angle="radian", autolimits="true")
    # Elliptic friction cones with impratio 10 hold the ball without slip; the fingers cage it below its equator,
    # so a gripped ball moves < 2 mm in the hand over 30 s of arm motion without the (costly) noslip solver.
    _el(root, "option", timestep=_fmt(servo.CONTROL_PERIOD), integrator="implicitfast", cone="elliptic",
        impratio="10")  # fmt: skip
    default = _el(root, "default")
    top = _el(default, "default", class_="seamless")
    _el(top, "geom", solref="0.004 1", solimp="0.95 0.99 0.001")
    vis = _el(top, "default", class_="visual")
    _el(vis, "geom", group="2", contype="0", conaffinity="0", density="0")
    col = _el(top, "default", class_="collision")
    _el(col, "geom", group="3", density="0", friction="1.0 0.02 0.001", condim="4")
    _servo_defaults(top, gains)
    world = _el(root, "worldbody")
    elements: dict[str, ET.Element] = {}
    for b in robot_bodies():
        parent = world if b.parent is None else elements[b.parent]
        attrs: dict[str, object] = {"name": b.name, "pos": _vec(b.T[:3, 3])}
        q = _quat_from_matrix(b.T[:3, :3])
        if not np.allclose(q, [1, 0, 0, 0]):
            attrs["quat"] = _vec(q)
        if b.parent is None:
            attrs["childclass"] = "seamless"
        el = _el(parent, "body", **attrs)
        elements[b.name] = el
        _el(el, "inertial", pos=_vec(b.com), mass=_fmt(b.mass), diaginertia=_vec(b.inertia))
        if b.joint is not None:
            assert b.limits is not None
            _el(el, "joint", name=b.joint, class_=b.joint_class, axis="0 0 1", range=_vec(b.limits))
        for g in b.geoms:
            _geom_el(el, g)
            if g.collide:  # every collision geom has a visual twin, so group 2 alone shows the whole robot
                _geom_el(el, GeomSpec(g.name + "_visual", g.kind, g.size, g.fromto, g.pos, g.quat, g.rgba, False))
        for sname, spos, srot in b.sites:
            squat = None if srot is None else _vec(_quat_from_matrix(srot))
            _el(el, "site", name=sname, pos=_vec(spos), quat=squat, size="0.008", rgba="1 0.3 0.1 0.6", group="4")
    contact = _el(root, "contact")
    for arm in robot.ARMS:  # fingers never touch each other (they would only jam at full closure)
        f = [f"{arm}_{n}_link" for n in FINGER_NAMES]
        for a, b2 in ((0, 1), (0, 2), (1, 2)):
            _el(contact, "exclude", body1=f[a], body2=f[b2])
        # The trunk is welded to the world, so MuJoCo's parent-child filter does not apply to its children.
        for link in ("q1", "q2"):
            _el(contact, "exclude", body1="trunk", body2=f"{arm}_{link}_link")
        # Drums at the shoulder and elbow overlap the arm segments they carry by design.
        _el(contact, "exclude", body1=f"{arm}_q1_link", body2=f"{arm}_q3_link")
        _el(contact, "exclude", body1=f"{arm}_q3_link", body2=f"{arm}_q5_link")
    for link in ("neck_yaw_link", "neck_roll_link"):
        _el(contact, "exclude", body1="trunk", body2=link)
    equality = _el(root, "equality")
    for arm in robot.ARMS:
        for n in FINGER_NAMES[1:]:
            _el(equality, "joint", name=f"{arm}_{n}_coupling", joint1=f"{arm}_{n}", joint2=f"{arm}_grip",
                polycoef="0 1 0 0 0", solref="0.005 1")  # fmt: skip
    actuator = _el(root, "actuator")
    for j in robot.JOINTS:
        _el(actuator, "dcmotor" if servos else "motor", name=j.name, joint=j.name, class_=_joint_class(j.name))
    sensor = _el(root, "sensor")
    for j in robot.JOINTS:
        _el(sensor, "jointpos", name=f"{j.name}_pos", joint=j.name)
    for site in ("head", *HAND_SITES.values()):
        _el(sensor, "framepos", name=f"{site}_pos", objtype="site", objname=site)
    keyframe = _el(root, "keyframe")
    _el(keyframe, "key", name="home", qpos=_vec(np.zeros(_n_robot_qpos())), ctrl=_vec(np.zeros(len(robot.JOINTS))))
    return _to_text(root)


def _joint_class(name: str) -> str:
    return {"shoulder": "shoulder", "elbow": "elbow", "wrist": "wrist", "gripper": "gripper"}.get(
        robot.joint(name).drive, name
    )


def _n_robot_qpos() -> int:
    return sum(1 for b in robot_bodies() if b.joint is not None)


def _to_text(root: ET.Element) -> str:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def scene_mjcf(robot_file: str = "seamless.xml") -> str:
    """The scene (``assets/seamless/scene.xml``): robot, floor, table, box A, box B, ball, lights, cameras."""
    root = ET.Element("mujoco", model="seamless scene")
    _el(root, "include", file=robot_file)
    _el(root, "statistic", center="0.5 0 1.0", extent="1.6")
    visual = _el(root, "visual")
    _el(visual, "headlight", diffuse="0.6 0.6 0.6", ambient="0.3 0.3 0.3", specular="0 0 0")
    _el(visual, "global", azimuth="150", elevation="-20", offwidth="1280", offheight="960")
    _el(visual, "quality", shadowsize="2048")
    asset = _el(root, "asset")
    _el(asset, "texture", name="grid", type="2d", builtin="checker", rgb1="0.2 0.3 0.4", rgb2="0.1 0.15 0.2",
        width="512", height="512", mark="edge", markrgb="0.8 0.8 0.8")  # fmt: skip
    _el(asset, "material", name="grid", texture="grid", texrepeat="4 4", reflectance="0.1")
    _el(asset, "texture", name="skybox", type="skybox", builtin="gradient", rgb1="0.3 0.5 0.7", rgb2="0 0 0",
        width="512", height="3072")  # fmt: skip
    default = _el(root, "default")
    prop = _el(default, "default", class_="prop")
    _el(prop, "geom", friction="0.8 0.02 0.001", condim="4", solref="0.004 1", solimp="0.95 0.99 0.001")
    world = _el(root, "worldbody")
    _el(world, "light", name="key", pos="1.5 -1.0 3.0", dir="-0.4 0.3 -1", directional="true", castshadow="true")
    _el(world, "light", name="fill", pos="-1 1 3", dir="0.3 -0.3 -1", directional="true", castshadow="false",
        diffuse="0.3 0.3 0.3")  # fmt: skip
    _el(world, "geom", name="floor", type="plane", size="0 0 0.05", material="grid", class_="prop")
    tx, ty = TABLE_CENTER
    table = _el(world, "body", name="table", pos=_vec((tx, ty, TABLE_TOP - TABLE_HALF[2])), childclass="prop")
    _el(table, "geom", name="table_top", type="box", size=_vec(TABLE_HALF), rgba="0.55 0.42 0.30 1")
    for k, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        leg_h = (TABLE_TOP - 2 * TABLE_HALF[2]) / 2
        _el(table, "geom", name=f"table_leg{k}", type="box", size=_vec((0.02, 0.02, leg_h)),
            pos=_vec((sx * (TABLE_HALF[0] - 0.03), sy * (TABLE_HALF[1] - 0.03), -TABLE_HALF[2] - leg_h)),
            rgba="0.45 0.33 0.22 1")  # fmt: skip
    for name, (bx, by) in BOXES.items():
        _box_body(world, name, bx, by, "0.85 0.25 0.2 1" if name == "box_a" else "0.2 0.55 0.85 1")
    ball = _el(world, "body", name="ball", pos=_vec((0.45, 0.25, TABLE_TOP + BALL_RADIUS + 0.3)), childclass="prop")
    _el(ball, "freejoint", name="ball")
    _el(ball, "geom", name="ball", type="sphere", size=_fmt(BALL_RADIUS), mass=_fmt(BALL_MASS),
        rgba="0.85 0.9 0.2 1", condim="6", priority="1", friction="1.2 0.02 0.002")  # fmt: skip
    # Cameras. mode="fixed" with xyaxes: kinect looks along +x at the person, front looks back at the robot.
    # Cameras (mode fixed): kinect looks level along +x at the person; front and side look at the robot;
    # overview shows robot, table and the person.
    _el(world, "camera", name="kinect", pos=_vec(KINECT_POS), xyaxes="0 -1 0 0 0 1", fovy="60")
    _el(world, "camera", name="front", pos="2.1 -0.9 1.6", xyaxes=_look_at((2.1, -0.9, 1.6), (0.25, 0.1, 1.05)),
        fovy="45")  # fmt: skip
    _el(world, "camera", name="side", pos="0.5 -2.2 1.3", xyaxes=_look_at((0.5, -2.2, 1.3), (0.5, 0.0, 1.05)),
        fovy="45")  # fmt: skip
    overview = (1.35, -2.7, 1.75)
    _el(world, "camera", name="overview", pos=_vec(overview), xyaxes=_look_at(overview, (1.25, 0.1, 0.9)),
        fovy="50")  # fmt: skip
    return _to_text(root)


def _look_at(pos: tuple[float, float, float], target: tuple[float, float, float]) -> str:
    """MJCF ``xyaxes`` of a camera at ``pos`` looking at ``target`` with the world z axis up."""
    f = np.subtract(target, pos, dtype=float)
    f /= np.linalg.norm(f)
    x = np.cross(f, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(x, f)
    return _vec(np.round(np.concatenate([x, y]), 6))


def _box_body(world: ET.Element, name: str, bx: float, by: float, rgba: str) -> None:
    b = _el(world, "body", name=name, pos=_vec((bx, by, TABLE_TOP)), childclass="prop")
    a, h, w = BOX_INNER_HALF, BOX_HEIGHT / 2, BOX_WALL / 2
    _el(b, "geom", name=f"{name}_bottom", type="box", size=_vec((a + 2 * w, a + 2 * w, w)), pos=_vec((0, 0, w)),
        rgba=rgba)  # fmt: skip
    for k, (dx, dy, sx, sy) in enumerate(((1, 0, w, a + 2 * w), (-1, 0, w, a + 2 * w), (0, 1, a, w), (0, -1, a, w))):
        _el(b, "geom", name=f"{name}_wall{k}", type="box", size=_vec((sx, sy, h)),
            pos=_vec((dx * (a + w), dy * (a + w), h)), rgba=rgba)  # fmt: skip
    _el(b, "site", name=f"{name}_inside", pos=_vec((0, 0, h)), size=_vec((a, a, h)), type="box",
        rgba="0 0 0 0", group="5")  # fmt: skip


# ------------------------------------------------------------------------------------------------- URDF
def urdf() -> str:
    """The robot as URDF (``assets/seamless/seamless.urdf``): same frames, limits, inertias; fingers as mimic joints."""
    root = ET.Element("robot", name="seamless")
    bodies = robot_bodies()
    efforts = {j.name: j.spec.torque_limit for j in robot.JOINTS}
    speeds = {j.name: j.spec.speed_limit for j in robot.JOINTS}
    world = _el(root, "link", name="world")
    del world
    for b in bodies:
        link = _el(root, "link", name=b.name)
        inertial = _el(link, "inertial")
        _el(inertial, "origin", xyz=_vec(b.com), rpy="0 0 0")
        _el(inertial, "mass", value=_fmt(b.mass))
        ixx, iyy, izz = b.inertia
        _el(inertial, "inertia", ixx=_fmt(ixx), ixy="0", ixz="0", iyy=_fmt(iyy), iyz="0", izz=_fmt(izz))
        for g in b.geoms:
            for tag in ("visual", "collision") if g.collide else ("visual",):
                _urdf_geom(link, tag, g)
        if b.parent is None:
            j = _el(root, "joint", name="world_to_trunk", type="fixed")
            _el(j, "parent", link="world")
        elif b.joint is None:
            j = _el(root, "joint", name=f"{b.name}_fixed", type="fixed")
            _el(j, "parent", link=b.parent)
        else:
            j = _el(root, "joint", name=b.joint, type="revolute")
            _el(j, "parent", link=b.parent)
        _el(j, "child", link=b.name)
        _el(j, "origin", xyz=_vec(b.T[:3, 3]), rpy=_vec(_rpy_from_matrix(b.T[:3, :3])))
        if b.joint is not None:
            assert b.limits is not None
            _el(j, "axis", xyz="0 0 1")
            arm = b.joint.split("_")[0]
            ref = f"{arm}_grip" if b.joint.endswith(FINGER_NAMES[1:]) else b.joint
            _el(j, "limit", lower=_fmt(b.limits[0]), upper=_fmt(b.limits[1]), effort=_fmt(efforts[ref]),
                velocity=_fmt(speeds[ref]))  # fmt: skip
            if ref != b.joint:
                _el(j, "mimic", joint=ref, multiplier="1", offset="0")
        for sname, spos, srot in b.sites:  # sites become fixed child links
            site = _el(root, "link", name=sname)
            del site
            sj = _el(root, "joint", name=f"{sname}_site", type="fixed")
            _el(sj, "parent", link=b.name)
            _el(sj, "child", link=sname)
            rpy = (0.0, 0.0, 0.0) if srot is None else _rpy_from_matrix(srot)
            _el(sj, "origin", xyz=_vec(spos), rpy=_vec(rpy))
    return '<?xml version="1.0"?>\n' + _to_text(root)


def _urdf_geom(link: ET.Element, tag: str, g: GeomSpec) -> None:
    el = _el(link, tag, name=g.name if tag == "collision" else f"{g.name}_visual")
    geo_parent = el
    if g.fromto is not None:
        a, b = np.array(g.fromto[:3]), np.array(g.fromto[3:])
        axis = b - a
        length = float(np.linalg.norm(axis))
        z = axis / length
        ref = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
        x = np.cross(ref, z)
        x /= np.linalg.norm(x)
        R = np.column_stack([x, np.cross(z, x), z])
        _el(geo_parent, "origin", xyz=_vec((a + b) / 2), rpy=_vec(_rpy_from_matrix(R)))
        geometry = _el(geo_parent, "geometry")
        length_total = length + (2 * g.size[0] if g.kind == "capsule" else 0.0)
        _el(geometry, "cylinder", radius=_fmt(g.size[0]), length=_fmt(length_total))
    else:
        _el(geo_parent, "origin", xyz=_vec(g.pos), rpy="0 0 0")
        geometry = _el(geo_parent, "geometry")
        if g.kind == "sphere":
            _el(geometry, "sphere", radius=_fmt(g.size[0]))
        else:
            _el(geometry, "box", size=_vec(2 * np.asarray(g.size)))
    if tag == "visual":
        mat = _el(el, "material", name=f"{g.name}_material")
        _el(mat, "color", rgba=g.rgba)
