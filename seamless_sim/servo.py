"""Joint servo model: the STM32 PID position loop around Maxon drives, as gain rules on given joint loads.

What the servo models and where each gain comes from: docs/servo.md. The loads come from the compiled
robot (``seamless_sim.tuning``); this module only turns them into gains.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from seamless_sim import robot
from seamless_sim.errors import InvalidInputError

__all__ = [
    "CONTROL_PERIOD",
    "CONTROL_RATE",
    "SERVO_CLASSES",
    "ServoTuning",
    "gains_from_loads",
    "passive_parameters",
    "quantize",
    "servo_class",
]

CONTROL_RATE = 1000.0  # [Hz] STM32 PID loop rate (choice: a typical 1 kHz servo tick on the F4)
CONTROL_PERIOD = 1.0 / CONTROL_RATE  # [s] = the physics timestep

# Servo types: default class -> drive. Fingers 2 and 3 are passive (coupled to the gripper joint).
SERVO_CLASSES: dict[str, str] = {
    "neck_roll": "neck_roll",
    "neck_yaw": "neck_yaw",
    "shoulder": "shoulder",
    "elbow": "elbow",
    "wrist": "wrist",
    "gripper": "gripper",
}


@dataclass(frozen=True)
class _Rule:
    """Pole-placement targets of one servo type.

    Attributes:
        omega: Closed-loop natural frequency in [rad/s].
        zeta: Damping ratio.
        ti: Integral time in units of 1/omega (ki = kp * omega / ti).
        slew_cap: Upper bound of the setpoint rate limit as a fraction of the no-load output speed.
        torque_share: Share of the torque limit the ramp-tracking peak may use.
    """

    omega: float
    zeta: float = 1.0
    ti: float = 10.0
    slew_cap: float = 0.7
    torque_share: float = 0.6


_RULES: dict[str, _Rule] = {
    "neck_roll": _Rule(omega=25.0),
    "neck_yaw": _Rule(omega=25.0),
    "shoulder": _Rule(omega=15.0),
    "elbow": _Rule(omega=25.0),
    "wrist": _Rule(omega=35.0),
    "gripper": _Rule(omega=30.0, slew_cap=0.3),
}

_FINGER_ARMATURE = 2e-4  # [kg m^2] linkage inertia of a passive finger (choice; keeps the coupling well conditioned)
# Passive joint friction and viscous damping at the output (choice: gearhead no-load losses), per drive.
_FRICTION = {"neck_roll": 0.005, "neck_yaw": 0.005, "shoulder": 0.3, "elbow": 0.1, "wrist": 0.02, "gripper": 0.01}
_DAMPING = {"neck_roll": 0.01, "neck_yaw": 0.005, "shoulder": 0.5, "elbow": 0.15, "wrist": 0.02, "gripper": 0.01}


@dataclass(frozen=True)
class ServoTuning:
    """What the MJCF default class of one servo type holds.

    Attributes:
        armature: Reflected rotor inertia in [kg m^2].
        damping: Passive viscous damping in [Nm s/rad].
        frictionloss: Passive dry friction in [Nm].
        nominal: dcmotor operating point (voltage [V], output stall torque [Nm], output no-load speed [rad/s]).
        torque_limit: Continuous torque limit in [Nm].
        kp: Proportional gain in [Nm/rad].
        ki: Integral gain in [Nm/(rad s)].
        kd: Damping gain in [Nm s/rad].
        slewmax: Setpoint rate limit in [rad/s].
        imax: Integral state clamp in [rad s].
        inertia: Effective inertia the gains were placed on in [kg m^2].
        omega: Closed-loop natural frequency in [rad/s].
    """

    armature: float
    damping: float
    frictionloss: float
    nominal: tuple[float, float, float]
    torque_limit: float
    kp: float
    ki: float
    kd: float
    slewmax: float
    imax: float
    inertia: float
    omega: float


def passive_parameters(cls: str) -> tuple[float, float, float, float]:
    """Armature [kg m^2], damping [Nm s/rad], dry friction [Nm] and torque limit [Nm] of a servo class."""
    name = "gripper" if cls == "finger" else SERVO_CLASSES[cls]
    drive = robot.DRIVES[name]
    if cls == "finger":  # the Dynamixel's rotor sits on the actuated finger; the others carry only linkage
        return _FINGER_ARMATURE, _DAMPING[name], 0.0, drive.torque_limit
    return drive.armature, _DAMPING[name], _FRICTION[name], drive.torque_limit


def servo_class(joint_name: str) -> str:
    """The servo type (MJCF default class) that drives a joint."""
    drive = robot.joint(joint_name).drive
    return drive if drive in SERVO_CLASSES else joint_name


_class_of = servo_class  # the older private name, kept for callers


def gains_from_loads(inertia: Mapping[str, float], gravity: Mapping[str, float]) -> dict[str, ServoTuning]:
    """Gains of every actuated servo type by pole placement on the joint's load.

    A PID pole placement at the type's natural frequency on the effective inertia, with the setpoint rate
    limit chosen so that the peak torque of the ramp it produces stays inside the torque limit, and the
    integral clamped to what it is there for.

    Args:
        inertia: Servo class -> largest effective inertia the joint sees in [kg m^2] (armature included).
        gravity: Servo class -> largest |gravity torque| on the joint in [Nm].

    Returns:
        Default-class name -> ``ServoTuning``; insertion order is the MJCF order.
    """
    out: dict[str, ServoTuning] = {}
    for cls, drive_name in SERVO_CLASSES.items():
        drive, rule = robot.DRIVES[drive_name], _RULES[cls]
        I = inertia[cls]
        omega = rule.omega
        # A critically damped loop following a setpoint ramp of rate s peaks at an acceleration of about
        # 0.37 s omega, i.e. a torque of 0.37 I s omega: the rate limit keeps that within torque_share of the limit.
        slew = min(rule.slew_cap * drive.speed_limit, rule.torque_share * drive.torque_limit / (0.37 * I * omega))
        kp = I * omega**2
        kd = 2.0 * rule.zeta * I * omega
        ki = kp * omega / rule.ti
        # Anti-windup: the integral may supply what it is there for (the largest gravity torque and the dry
        # friction, with margin) and no more, so it cannot wind up into an overshoot.
        armature, damping, frictionloss, _ = passive_parameters(cls)
        imax = (1.25 * gravity[cls] + 2.0 * frictionloss) / ki
        out[cls] = ServoTuning(
            armature=armature,
            damping=damping,
            frictionloss=frictionloss,
            nominal=(drive.nominal_voltage, _sig(drive.output_stall_torque), _sig(drive.speed_limit)),
            torque_limit=drive.torque_limit,
            kp=_sig(kp), ki=_sig(ki), kd=_sig(kd), slewmax=_sig(slew), imax=_sig(imax), inertia=I, omega=omega,
        )  # fmt: skip
    return out


def _sig(x: float, digits: int = 4) -> float:
    """Round to ``digits`` significant digits (the gains are written into the MJCF; keep them readable)."""
    return float(f"{x:.{digits - 1}e}")


def quantize(q: np.ndarray, resolution: np.ndarray) -> np.ndarray:
    """Round joint angles to whole hall counts.

    Args:
        q: Angles (..., n) in [rad].
        resolution: Count size (n,) in [rad] (``robot.Drive.resolution``).

    Returns:
        Angles (..., n) in [rad], multiples of ``resolution``.
    """
    resolution = np.asarray(resolution, dtype=float)
    if np.any(resolution <= 0):
        raise InvalidInputError("resolution must be positive")
    return np.round(np.asarray(q, dtype=float) / resolution) * resolution
