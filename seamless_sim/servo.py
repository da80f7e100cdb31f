"""Joint servo model: the STM32 PID position loop around Maxon motors with ESCON drivers, inside MuJoCo.

The real robot (thesis 3.1.1.3) counts hall-sensor steps on an STM32F4, closes a PID position loop there and
drives each motor through an ESCON driver. The twin models each joint with MuJoCo's native ``dcmotor`` actuator
and its on-board controller, so the servos run inside ``mj_step`` and survive ``mujoco.rollout`` and
``mujoco.batch`` (no per-step Python):

* **control rate**: the PID runs every physics step; the timestep is the STM32 loop period ``CONTROL_PERIOD``.
* **torque limit**: ``saturation`` = the gear's continuous output rating (thesis Tables 3-1..3-3; SPEC.md).
* **speed limit**: the drive voltage is clamped to the supply voltage, so back-EMF bounds the speed at the
  no-load speed / reduction (the motor's torque-speed line, from ``nominal``); the position setpoint is also
  rate-limited (``slewmax``) below that, as the STM32 firmware limits its speed command.
* **anti-windup**: the integral state is clamped (``Imax``) so the integral can supply at most 1.25 x the joint's
  largest gravity torque plus twice its dry friction: what it is there for, and not enough to wind up.
* **hall resolution**: 6 steps per electrical revolution x pole pairs x gear ratio (``robot.Drive.resolution``).
  Targets sent to the servo are whole hall counts (``quantize``), as the STM32 receives them, and the twin reports
  measured positions in counts. Feedback quantization inside the loop is not modelled: the step is at most
  0.076 deg for the arm joints and 0.15 deg for the wrist, below what gestures or the game resolve; it matters for
  the neck yaw (0.5 deg per count), where targets and readings are quantized.

Gains come from one rule (``tuned_gains``): a PID pole placement at a chosen natural frequency on the joint's
effective inertia (reflected rotor inertia + the largest link inertia the joint sees), with the setpoint rate
limit chosen so that the peak torque of the ramp it produces stays inside the torque limit. The gains live in the MJCF default class of each
servo type; nothing in Python runs the loop.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from seamless_sim import robot
from seamless_sim.errors import InvalidInputError

__all__ = [
    "CONTROL_PERIOD",
    "CONTROL_RATE",
    "SERVO_CLASSES",
    "ServoTuning",
    "passive_parameters",
    "StepMetrics",
    "joint_loads",
    "STEP_TESTS",
    "quantize",
    "step_response",
    "step_metrics",
    "tuned_gains",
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


@functools.cache
def joint_loads() -> tuple[dict[str, float], dict[str, float]]:
    """Largest inertia and gravity torque each servo type sees.

    Compiles the robot with plain motors and evaluates the mass matrix and the gravity torques at poses that
    stretch the arm away from each axis (home, arm forward, arm sideways, elbow bent) for both arms.

    Returns:
        Two dicts, servo class -> largest diagonal joint-space inertia in [kg m^2] (armature included; for the
        gripper the sum over its three coupled fingers) and servo class -> largest |gravity torque| in [Nm].
    """
    import mujoco

    from seamless_sim import model

    m = mujoco.MjModel.from_xml_string(model.robot_mjcf(servos=False))
    d = mujoco.MjData(m)
    poses = []
    for q in ([0, 0, 0, 0, 0, 0], [-1.5708, 0, 0, 0, 0, 0], [0, -1.5708, 0, 0, 0, 0], [-1.5708, 0, 0, -1.5708, 0, 0]):
        pose = np.zeros(m.nq)
        for arm in robot.ARMS:
            qa = np.asarray(q, float) if arm == "left" else robot.MIRROR_SIGN * np.asarray(q, float)
            for name, v in zip(robot.arm_joint_names(arm), qa):
                pose[m.jnt_qposadr[m.joint(name).id]] = v
        poses.append(pose)
    out: dict[str, float] = {}
    gravity: dict[str, float] = {}
    for pose in poses:
        d.qpos[:] = pose
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        for j in robot.JOINTS:
            cls = _class_of(j.name)
            dof = m.jnt_dofadr[m.joint(j.name).id]
            out[cls] = max(out.get(cls, 0.0), float(M[dof, dof]))  # includes the joint's armature
            gravity[cls] = max(gravity.get(cls, 0.0), abs(float(d.qfrc_bias[dof])))
        for arm in robot.ARMS:  # the gripper drives three coupled fingers: its inertia is their sum
            dofs = [m.jnt_dofadr[m.joint(f"{arm}_{f}").id] for f in ("grip", "finger2", "finger3")]
            out["gripper"] = max(out["gripper"], float(M[np.ix_(dofs, dofs)].sum()))
    return out, gravity


def passive_parameters(cls: str) -> tuple[float, float, float, float]:
    """Armature [kg m^2], damping [Nm s/rad], dry friction [Nm] and torque limit [Nm] of a servo class."""
    name = "gripper" if cls == "finger" else SERVO_CLASSES[cls]
    drive = robot.DRIVES[name]
    if cls == "finger":  # the Dynamixel's rotor sits on the actuated finger; the others carry only linkage
        return _FINGER_ARMATURE, _DAMPING[name], 0.0, drive.torque_limit
    return drive.armature, _DAMPING[name], _FRICTION[name], drive.torque_limit


def _class_of(joint_name: str) -> str:
    drive = robot.joint(joint_name).drive
    return drive if drive in SERVO_CLASSES else joint_name


@functools.cache
def tuned_gains() -> dict[str, ServoTuning]:
    """Gains of every actuated servo type from the pole-placement rule (see module docstring).

    Returns:
        Default-class name -> ``ServoTuning``; insertion order is the MJCF order.
    """
    inertia, gravity = joint_loads()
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


@dataclass(frozen=True)
class StepMetrics:
    """Step-response figures of one joint.

    Attributes:
        joint: Joint name.
        amplitude: Step size in [rad].
        rise_time: 10 % -> 90 % rise time in [s].
        overshoot: Peak overshoot as a fraction of the step (0 = none).
        settling_time: Time after which the error stays within 2 % of the step in [s].
        steady_state_error: Mean |error| over the last 10 % of the record in [rad].
        peak_speed: Largest joint speed in [rad/s].
        peak_torque: Largest |actuator torque| in [Nm].
        reversals: Sign changes of the error after the first crossing (0 or 1 = no ringing).
    """

    joint: str
    amplitude: float
    rise_time: float
    overshoot: float
    settling_time: float
    steady_state_error: float
    peak_speed: float
    peak_torque: float
    reversals: int


def step_metrics(joint: str, t: np.ndarray, q: np.ndarray, qd: np.ndarray, tau: np.ndarray,
                 q0: float, q1: float) -> StepMetrics:  # fmt: skip
    """Figures of a recorded step response from ``q0`` to ``q1``.

    Args:
        joint: Joint name (for the report).
        t: Times (T,) in [s], starting at the step.
        q: Joint angle (T,) in [rad].
        qd: Joint speed (T,) in [rad/s].
        tau: Actuator torque (T,) in [Nm].
        q0: Angle before the step in [rad].
        q1: Target angle in [rad].

    Returns:
        The step's metrics.
    """
    amp = q1 - q0
    if amp == 0:
        raise InvalidInputError("step amplitude must be non-zero")
    x = (q - q0) / amp  # normalised response, 0 -> 1
    t10 = t[np.argmax(x >= 0.1)] if (x >= 0.1).any() else math.inf
    t90 = t[np.argmax(x >= 0.9)] if (x >= 0.9).any() else math.inf
    err = x - 1.0
    outside = np.nonzero(np.abs(err) > 0.02)[0]
    settling = t[outside[-1] + 1] if outside.size and outside[-1] + 1 < t.size else (t[0] if not outside.size
                                                                                     else math.inf)  # fmt: skip
    # Ringing: sign changes of the error, counted once it first comes within 2 % (ignores hall-step dither).
    big = err[np.abs(err) > 0.005]
    reversals = int(np.count_nonzero(np.diff(np.sign(big)) != 0))
    tail = max(1, t.size // 10)
    return StepMetrics(
        joint=joint,
        amplitude=float(amp),
        rise_time=float(t90 - t10),
        overshoot=float(max(0.0, x.max() - 1.0)),
        settling_time=float(settling - t[0]),
        steady_state_error=float(np.mean(np.abs(q[-tail:] - q1))),
        peak_speed=float(np.max(np.abs(qd))),
        peak_torque=float(np.max(np.abs(tau))),
        reversals=reversals,
    )


# One 30 deg step per servo type (left arm; the right arm mirrors it), from a pose where the move is free of
# collisions and loads the joint with gravity where it has any.
STEP_TESTS: dict[str, tuple[float, dict[str, float]]] = {
    "neck_roll": (30.0, {}),
    "neck_yaw": (30.0, {}),
    "left_q1": (-30.0, {}),  # arm swings forward against gravity
    "left_q2": (-30.0, {}),  # abduction against gravity
    "left_q3": (-30.0, {"left_q4": -0.8}),  # rotates the bent forearm
    "left_q4": (-30.0, {"left_q1": -1.2}),  # elbow flexion with the upper arm raised forward
    "left_q5": (30.0, {"left_q4": -0.8}),
    "left_q6": (-30.0, {}),
    "left_grip": (30.0, {}),
}


def step_response(joint: str, amplitude_deg: float | None = None, *, duration: float = 3.0,
                  pose: dict[str, float] | None = None) -> tuple[StepMetrics, dict[str, np.ndarray]]:  # fmt: skip
    """Run a position step on one joint of the robot model (servos in native MuJoCo stepping).

    The robot first settles for 1.5 s at ``pose`` (other joints at zero), then the joint's target jumps by
    ``amplitude_deg``.

    Args:
        joint: Joint name.
        amplitude_deg: Step in [deg]; default from ``STEP_TESTS``.
        duration: Recorded time after the step in [s].
        pose: Initial targets by joint name; default from ``STEP_TESTS``.

    Returns:
        The metrics and the traces (``t``, ``q``, ``qd``, ``tau``, ``target``).
    """
    import mujoco

    from seamless_sim import model

    default_amp, default_pose = STEP_TESTS.get(joint, (30.0, {}))
    amp = math.radians(default_amp if amplitude_deg is None else amplitude_deg)
    pose = default_pose if pose is None else pose
    m = _robot_model(model.robot_mjcf())
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    for name, v in pose.items():
        d.qpos[m.jnt_qposadr[m.joint(name).id]] = v
        d.ctrl[m.actuator(name).id] = v
    mujoco.mj_step(m, d, nstep=1500)
    a, j = m.actuator(joint).id, m.joint(joint).id
    qa, va = m.jnt_qposadr[j], m.jnt_dofadr[j]
    q0 = float(d.ctrl[a])
    target = q0 + amp
    d.ctrl[a] = target
    n = int(round(duration / m.opt.timestep))
    tr = {k: np.empty(n) for k in ("t", "q", "qd", "tau")}
    t0 = d.time
    for i in range(n):
        mujoco.mj_step(m, d)
        tr["t"][i], tr["q"][i], tr["qd"][i], tr["tau"][i] = d.time - t0, d.qpos[qa], d.qvel[va], d.actuator_force[a]
    tr["target"] = np.full(n, target)
    return step_metrics(joint, tr["t"], tr["q"], tr["qd"], tr["tau"], q0, target), tr


@functools.cache
def _robot_model(xml: str):  # compiled once per process
    import mujoco

    return mujoco.MjModel.from_xml_string(xml)
