"""Seamless robot geometry, joint limits, inertias and drive data: the one source of truth.

Every other module (kinematics, MJCF/URDF generation, servo model, IK) reads the numbers here.
Each figure names its source: the thesis table it comes from, or "choice" where the thesis is silent.

Frames:

* robot frame: x forward, y left, z up, origin on the floor below the centre of the shoulder line.
* arm DH base frames: origin at the centre of the shoulder line. The left base is the robot frame turned
  by 180 deg about z (so the DH table's "shoulder at -L_sh along y" lies on the robot's left); the right
  base is the robot frame itself, so that the same DH table with the mirror sign vector ``MIRROR_SIGN``
  gives the mirror image of the left arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seamless_sim.errors import InvalidInputError, NotFoundError

__all__ = [
    "ARMS",
    "ARM_JOINT_SUFFIXES",
    "DH_TABLE",
    "DRIVES",
    "DHRow",
    "GRIP_RANGE",
    "Drive",
    "HAND_LENGTH",
    "HEAD_OFFSET",
    "JOINTS",
    "JOINT_NAMES",
    "JointSpec",
    "LIMITS_LEFT",
    "LOWER_ARM_LENGTH",
    "LINKS",
    "LinkSpec",
    "MIRROR_SIGN",
    "NECK_OFFSET",
    "NECK_ROLL_HEIGHT",
    "SHOULDER_HEIGHT",
    "SHOULDER_OFFSET",
    "SPINE_BASE",
    "UPPER_ARM_LENGTH",
    "arm_joint_names",
    "arm_limits",
    "joint",
    "transform_base_to_robot",
    "urdf",
]

# --- segment lengths (choice; the thesis gives only the 695 mm total) ------------------------------------
SHOULDER_OFFSET = 0.200  # L_sh: trunk centre line to shoulder joint [m]
UPPER_ARM_LENGTH = 0.280  # L_UA [m]
LOWER_ARM_LENGTH = 0.270  # L_LA [m]
HAND_LENGTH = 0.145  # L_h: wrist centre to the hand tip (the DH "hand" frame) [m]
SHOULDER_HEIGHT = 1.20  # shoulder line above the floor [m]

# Neck and head (choice: a pan-tilt neck on top of the trunk, screen facing forward). The neck yaw joint sits on
# the trunk centre line NECK_OFFSET above the shoulder line; the nodding axis (the thesis' "roll") runs through
# the head's centre of mass NECK_ROLL_HEIGHT above the yaw joint, because the 0.2 Nm neck gear (Table 3-1) could not
# hold an unbalanced head. The head site (centre of the "eyes" screen) is HEAD_OFFSET from the yaw joint, in the
# robot frame at zero neck angles.
# The robot's "SpineBase": the bottom of the trunk on its centre line, the reference point of the robot's own LMA
# triangle (the human reference is a Kinect joint, see perception.lma). Choice: 0.40 m below the shoulder line.
SPINE_BASE = (0.0, 0.0, SHOULDER_HEIGHT - 0.40)  # [m] robot frame
NECK_OFFSET = 0.10  # [m] shoulder line -> neck yaw joint
NECK_ROLL_HEIGHT = 0.14  # [m] neck yaw joint -> nodding axis
HEAD_OFFSET = (0.06, 0.0, 0.16)  # [m] neck yaw joint -> head site (screen centre)


@dataclass(frozen=True)
class DHRow:
    """One row of a modified (Craig) DH table: ``T_i = Rx(alpha) Dx(a) Rz(q + theta_offset) Dz(d)``.

    Attributes:
        alpha: Link twist alpha_{i-1} in [rad].
        a: Link length a_{i-1} in [m].
        d: Link offset d_i in [m].
        theta_offset: Constant added to the joint angle in [rad].
    """

    alpha: float
    a: float
    d: float
    theta_offset: float


_H = math.pi / 2
# Modified DH (Craig): thesis Table 3-13 with its d-column typos corrected. Rows 0..5 are q1..q6,
# row 6 is the fixed hand frame.
DH_TABLE: tuple[DHRow, ...] = (
    DHRow(+_H, 0.0, SHOULDER_OFFSET, -_H),
    DHRow(-_H, 0.0, 0.0, +_H),
    DHRow(+_H, 0.0, UPPER_ARM_LENGTH, +_H),
    DHRow(-_H, 0.0, 0.0, 0.0),
    DHRow(+_H, 0.0, LOWER_ARM_LENGTH, -_H),
    DHRow(-_H, 0.0, 0.0, -_H),
    DHRow(0.0, HAND_LENGTH, 0.0, 0.0),
)

# Mirror sign vector: fk("right", MIRROR_SIGN * q) is the mirror image (y -> -y in the robot frame) of
# fk("left", q). Joints whose zero-pose axis lies in the mirror plane flip sign (q1, q3, q4, q5); joints whose
# axis is normal to it keep their sign (q2, q6). Derived in kinematics.py and checked in tests.
MIRROR_SIGN = np.array([-1.0, 1.0, -1.0, -1.0, -1.0, 1.0])

ARMS = ("left", "right")
ARM_JOINT_SUFFIXES = ("q1", "q2", "q3", "q4", "q5", "q6")


def _rad(lo_deg: float, hi_deg: float) -> tuple[float, float]:
    return (math.radians(lo_deg), math.radians(hi_deg))


# Left-arm joint limits, thesis joint convention (choice: human-like ranges; the thesis gives none).
# With the left base frame: q1 < 0 flexes the shoulder forward (q1 = -90 deg points the arm forward),
# q2 < 0 abducts (arm out to the side), q3 rotates the upper arm about its axis, q4 < 0 flexes the elbow
# forward, q5 twists the forearm, q6 bends the wrist.
LIMITS_LEFT: tuple[tuple[float, float], ...] = (
    _rad(-180.0, 60.0),  # q1 shoulder flexion (-) / extension (+)
    _rad(-160.0, 30.0),  # q2 shoulder abduction (-) / adduction (+)
    _rad(-90.0, 90.0),  # q3 upper-arm rotation
    _rad(-145.0, 0.0),  # q4 elbow flexion (-); no hyper-extension
    _rad(-90.0, 90.0),  # q5 forearm pronation / supination
    _rad(-70.0, 70.0),  # q6 wrist flexion / extension
)


@dataclass(frozen=True)
class Drive:
    """A brushless motor with gearhead and hall sensors, as one joint's drive.

    Attributes:
        motor: Motor model (Maxon/Dynamixel designation).
        gear: Gearhead designation.
        ratio: Gear reduction (motor turns per output turn).
        torque_limit: Continuous output torque the servo may apply in [Nm] (the gear's rating).
        no_load_rpm: Motor no-load speed in [rpm].
        rotor_inertia: Rotor inertia in [kg m^2] (reflected through the gear as ``ratio**2 * rotor_inertia``).
        hall_steps: Hall-sensor steps per motor revolution (6 per electrical revolution times the pole
            pairs), or 0 when ``resolution_deg`` gives the output resolution directly.
        resolution_deg: Output position resolution in [deg] for drives with their own encoder.
        driver: Motor driver (thesis Table 3-7).
        source: Where the figures come from.
        stall_torque: Motor stall torque at the nominal voltage in [Nm] (motor side).
        nominal_voltage: Supply voltage in [V]; the driver's voltage clamp, which bounds the speed.
        efficiency: Gear efficiency (output torque / (motor torque x ratio)).
    """

    motor: str
    gear: str
    ratio: float
    torque_limit: float
    no_load_rpm: float
    rotor_inertia: float
    hall_steps: int = 0
    resolution_deg: float = 0.0
    driver: str = ""
    source: str = ""
    stall_torque: float = 0.0
    nominal_voltage: float = 24.0
    efficiency: float = 0.7

    def __post_init__(self) -> None:
        if self.ratio <= 0 or self.torque_limit <= 0 or self.no_load_rpm <= 0:
            raise InvalidInputError(f"drive {self.motor}: ratio, torque_limit and no_load_rpm must be positive")
        if self.stall_torque <= 0 or self.output_stall_torque < self.torque_limit:
            raise InvalidInputError(f"drive {self.motor}: output stall torque must be >= the torque limit")
        if (self.hall_steps > 0) == (self.resolution_deg > 0):
            raise InvalidInputError(f"drive {self.motor}: give exactly one of hall_steps and resolution_deg")

    @property
    def speed_limit(self) -> float:
        """Output no-load speed in [rad/s]: motor no-load speed divided by the reduction."""
        return self.no_load_rpm / self.ratio * 2.0 * math.pi / 60.0

    @property
    def resolution(self) -> float:
        """Output position resolution in [rad]: one hall step (or encoder count) at the gear output."""
        if self.hall_steps:
            return 2.0 * math.pi / (self.hall_steps * self.ratio)
        return math.radians(self.resolution_deg)

    @property
    def output_stall_torque(self) -> float:
        """Stall torque at the gear output in [Nm]: motor stall torque x ratio x efficiency."""
        return self.stall_torque * self.ratio * self.efficiency

    @property
    def armature(self) -> float:
        """Rotor inertia reflected to the output in [kg m^2]."""
        return self.rotor_inertia * self.ratio**2


# Drives. Neck and shoulder: thesis Tables 3-1..3-3. Elbow and wrist: the thesis' Tables 3-4/3-5 are images,
# so these are plausible Maxon flat drives of the right size (choice). Hall steps = 6 x pole pairs (Maxon catalogue:
# EC 60 flat 7 pole pairs, EC 45 flat 8, EC 32 flat 4). Rotor inertias: Maxon catalogue order of magnitude for
# these motors (choice). Stall torques (choice, the thesis gives none): 4.5 x the nominal torque, the ratio of the
# Maxon EC 45 flat 30 W data sheet (253 / 55.3 mNm); only the top of the torque-speed line depends on it, because
# the gear's continuous rating saturates the torque well below stall.
DRIVES: dict[str, Drive] = {
    "neck_roll": Drive(
        "Maxon EC 32 flat 15 W (267121)", "GS 38 A 100:1 (110456)", 100.0, 0.2, 4530.0, 20.3e-7,
        hall_steps=24, driver="ESCON 36/3 EC", source="thesis Table 3-1", stall_torque=0.115,
    ),
    "neck_yaw": Drive(
        "Maxon EC 32 flat 15 W (267121)", "GS 38 A 30:1 (110454)", 30.0, 0.2, 4530.0, 20.3e-7,
        hall_steps=24, driver="ESCON 36/3 EC", source="thesis Table 3-2", stall_torque=0.115,
    ),
    "shoulder": Drive(
        "Maxon EC 60 flat 100 W (408057)", "GP 52 C 113:1 (223095)", 113.0, 30.0, 4250.0, 1210e-7,
        hall_steps=42, driver="ESCON Module 50/4 EC-S", source="thesis Table 3-3", stall_torque=1.02,
    ),
    "elbow": Drive(
        "Maxon EC 45 flat 50 W", "planetary 100:1", 100.0, 8.0, 6110.0, 135e-7,
        hall_steps=48, driver="ESCON 36/3 EC", source="choice (thesis Table 3-4 illegible)",
        stall_torque=0.38,
    ),
    "wrist": Drive(
        "Maxon EC 32 flat 15 W", "planetary 100:1", 100.0, 2.0, 4530.0, 20.3e-7,
        hall_steps=24, driver="ESCON 36/3 EC", source="choice (thesis Table 3-5 illegible)",
        stall_torque=0.115,
    ),
    "gripper": Drive(
        "Dynamixel RX-24F", "193:1 (built in)", 193.0, 2.6, 126.0 * 193.0, 1.0e-7,
        resolution_deg=0.29, driver="RS485 bus", source="thesis Table 3-6",
        stall_torque=2.6 / 193.0, nominal_voltage=12.0, efficiency=1.0,
    ),
}
_ARM_DRIVE = ("shoulder", "shoulder", "elbow", "elbow", "wrist", "wrist")


@dataclass(frozen=True)
class JointSpec:
    """One actuated joint of the twin.

    Attributes:
        name: Joint (and actuator) name (one of ``JOINT_NAMES``).
        lower: Lower limit in [rad] (gripper: [rad] of the primary finger).
        upper: Upper limit in [rad].
        drive: Key into ``DRIVES``.
    """

    name: str
    lower: float
    upper: float
    drive: str

    def __post_init__(self) -> None:
        if not self.lower < self.upper:
            raise InvalidInputError(f"joint {self.name}: lower limit {self.lower} >= upper limit {self.upper}")
        if self.drive not in DRIVES:
            raise InvalidInputError(f"joint {self.name}: unknown drive {self.drive!r}")

    @property
    def spec(self) -> Drive:
        """The joint's drive."""
        return DRIVES[self.drive]


def arm_limits(arm: str) -> np.ndarray:
    """Joint limits of one arm in the thesis convention.

    Args:
        arm: ``"left"`` or ``"right"``.

    Returns:
        Array (6, 2) of [lower, upper] in [rad]. The right arm's limits are the left's mapped through
        ``MIRROR_SIGN`` so that mirrored poses are equally reachable.
    """
    lim = np.array(LIMITS_LEFT, dtype=float)
    if arm == "left":
        return lim
    if arm == "right":
        flipped = lim * MIRROR_SIGN[:, None]
        return np.sort(flipped, axis=1) + 0.0  # + 0.0 turns -0.0 into 0.0
    raise NotFoundError("arm", arm, ARMS)


def arm_joint_names(arm: str) -> tuple[str, ...]:
    """Joint names ``<arm>_q1`` .. ``<arm>_q6``."""
    if arm not in ARMS:
        raise NotFoundError("arm", arm, ARMS)
    return tuple(f"{arm}_{s}" for s in ARM_JOINT_SUFFIXES)


# Gripper: the primary finger's flexion, 0 = open, upper = closed on nothing (choice).
GRIP_RANGE = (0.0, math.radians(80.0))

JOINTS: tuple[JointSpec, ...] = (
    JointSpec("neck_roll", *_rad(-30.0, 30.0), "neck_roll"),  # nodding (the thesis' "roll")
    JointSpec("neck_yaw", *_rad(-80.0, 80.0), "neck_yaw"),  # side-to-side twist
    *(
        JointSpec(name, float(lo), float(hi), drv)
        for arm in ARMS
        for name, (lo, hi), drv in zip(arm_joint_names(arm), arm_limits(arm), _ARM_DRIVE)
    ),
    JointSpec("left_grip", *GRIP_RANGE, "gripper"),
    JointSpec("right_grip", *GRIP_RANGE, "gripper"),
)
JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in JOINTS)
_JOINT_BY_NAME = {j.name: j for j in JOINTS}


def joint(name: str) -> JointSpec:
    """Look up a joint by name.

    Raises:
        NotFoundError: The name is not a joint of the twin; the message lists the valid names.
    """
    try:
        return _JOINT_BY_NAME[name]
    except KeyError:
        raise NotFoundError("joint", name, JOINT_NAMES) from None


@dataclass(frozen=True)
class LinkSpec:
    """Mass properties of one link, as a capsule/box approximation (choice: aluminium frame plus drives).

    Attributes:
        mass: Mass in [kg].
        radius: Capsule radius (or half width) in [m], used for visual/collision geometry and inertia.
    """

    mass: float
    radius: float


LINKS: dict[str, LinkSpec] = {
    "trunk": LinkSpec(12.0, 0.13),
    "neck": LinkSpec(0.25, 0.03),
    "head": LinkSpec(0.60, 0.10),
    "shoulder": LinkSpec(0.60, 0.045),  # q1/q2 housing (frames 1-2)
    "upper_arm": LinkSpec(1.40, 0.045),  # carries the elbow drives
    "forearm": LinkSpec(0.80, 0.038),  # carries the wrist drives
    "hand": LinkSpec(0.35, 0.035),  # palm, Dynamixel and fingers
    "finger": LinkSpec(0.02, 0.009),
}


def transform_base_to_robot(arm: str) -> np.ndarray:
    """Pose of an arm's DH base frame in the robot frame.

    Args:
        arm: ``"left"`` or ``"right"``.

    Returns:
        Homogeneous transform (4, 4): point in base frame -> point in robot frame.
    """
    T = np.eye(4)
    T[2, 3] = SHOULDER_HEIGHT
    if arm == "left":
        T[:2, :2] = [[-1.0, 0.0], [0.0, -1.0]]
    elif arm != "right":
        raise NotFoundError("arm", arm, ARMS)
    return T


def urdf(*, load_meshes: bool = False) -> "yourdfpy.URDF":  # noqa: F821  (imported lazily)
    """The robot as a :class:`yourdfpy.URDF`, for URDF tools (viewers, planners, other simulators).

    It is the shipped ``seamless.urdf``, generated from this table like the MJCF, so its joints carry the
    names of :data:`JOINT_NAMES` and its forward kinematics equals :func:`seamless_sim.kinematics.fk`. The
    URDF lists the actuated joints in chain order, not in ``JOINT_NAMES`` order: set a configuration by name,
    ``u.update_cfg(dict(zip(JOINT_NAMES, q)))``, then read a link's pose with
    ``u.get_transform("left_hand", "world")``.

    Args:
        load_meshes: Also load visual meshes (the model uses primitive shapes only, so there are none to load).

    Returns:
        The loaded URDF, with its scene graph built (yourdfpy is imported only here).
    """
    import yourdfpy

    import seamless_assets  # the data package, not seamless_sim.assets (which imports the generators above us)

    path = seamless_assets.path("seamless") / "seamless.urdf"
    return yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=load_meshes)
