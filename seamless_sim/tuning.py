"""Servo tuning on the compiled robot: joint loads -> gains -> the servo MJCF, and step-response diagnostics."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from seamless_sim import model, robot, servo
from seamless_sim.errors import InvalidInputError
from seamless_sim.servo import ServoTuning

__all__ = [
    "STEP_TESTS",
    "StepMetrics",
    "joint_loads",
    "step_metrics",
    "step_response",
    "tuned_gains",
    "tuned_robot_mjcf",
]


@functools.cache
def joint_loads() -> tuple[dict[str, float], dict[str, float]]:
    """Largest inertia and gravity torque each servo type sees.

    Compiles the robot with plain motors and evaluates the mass matrix and the gravity torques at poses that
    stretch the arm away from each axis (home, arm forward, arm sideways, elbow bent) for both arms.

    Returns:
        Two dicts, servo class -> largest diagonal joint-space inertia in [kg m^2] (armature included; for the
        gripper the sum over its three coupled fingers) and servo class -> largest |gravity torque| in [Nm].
    """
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
            cls = servo.servo_class(j.name)
            dof = m.jnt_dofadr[m.joint(j.name).id]
            out[cls] = max(out.get(cls, 0.0), float(M[dof, dof]))  # includes the joint's armature
            gravity[cls] = max(gravity.get(cls, 0.0), abs(float(d.qfrc_bias[dof])))
        for arm in robot.ARMS:  # the gripper drives three coupled fingers: its inertia is their sum
            dofs = [m.jnt_dofadr[m.joint(f"{arm}_{f}").id] for f in ("grip", "finger2", "finger3")]
            out["gripper"] = max(out["gripper"], float(M[np.ix_(dofs, dofs)].sum()))
    return out, gravity


@functools.cache
def tuned_gains() -> dict[str, ServoTuning]:
    """Gains of every actuated servo type: :func:`seamless_sim.servo.gains_from_loads` on :func:`joint_loads`.

    Returns:
        Default-class name -> ``ServoTuning``; insertion order is the MJCF order.
    """
    return servo.gains_from_loads(*joint_loads())


def tuned_robot_mjcf(servos: bool = True) -> str:
    """The robot-only MJCF (``assets/seamless/seamless.xml``) with the tuned servo gains.

    Args:
        servos: Drive the joints with the PID servos (the twin). False gives the same model with plain torque
            motors instead, for reference measurements.
    """
    return model.robot_mjcf(servos=servos, gains=tuned_gains() if servos else None)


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
    default_amp, default_pose = STEP_TESTS.get(joint, (30.0, {}))
    amp = math.radians(default_amp if amplitude_deg is None else amplitude_deg)
    pose = default_pose if pose is None else pose
    m = _robot_model(tuned_robot_mjcf())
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
def _robot_model(xml: str) -> mujoco.MjModel:  # compiled once per process
    return mujoco.MjModel.from_xml_string(xml)
