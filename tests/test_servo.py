"""The joint servos: hardware figures, step responses, limits, and that they live inside MuJoCo's stepping."""

import math

import mujoco
import numpy as np
import pytest

from seamless_sim import assets, model, robot, servo, tuning


def test_hall_resolution_per_joint():
    # EC 60 flat: 7 pole pairs -> 42 hall steps per motor turn, times the 113:1 gear (thesis Table 3-3).
    assert robot.joint("left_q1").spec.resolution == pytest.approx(2 * math.pi / (42 * 113))
    assert math.degrees(robot.joint("left_q1").spec.resolution) == pytest.approx(0.0759, abs=1e-4)
    # EC 32 flat on 30:1 (neck yaw): 24 steps x 30 = 720 counts per turn = 0.5 deg.
    assert math.degrees(robot.joint("neck_yaw").spec.resolution) == pytest.approx(0.5)
    assert math.degrees(robot.joint("left_grip").spec.resolution) == pytest.approx(0.29)


def test_speed_limits_are_no_load_speed_over_reduction():
    assert robot.DRIVES["shoulder"].speed_limit == pytest.approx(4250 / 113 * 2 * math.pi / 60)
    assert robot.DRIVES["neck_yaw"].speed_limit == pytest.approx(4530 / 30 * 2 * math.pi / 60)


def test_mjcf_servo_classes_hold_the_tuned_gains():
    m = mujoco.MjModel.from_xml_path(str(assets.ROBOT_XML))
    gains = tuning.tuned_gains()
    for j in robot.JOINTS:
        g = gains[servo._class_of(j.name)]
        a = m.actuator(j.name).id
        np.testing.assert_allclose(m.actuator_forcerange[a], [-g.torque_limit, g.torque_limit])
        assert m.dof_armature[m.jnt_dofadr[m.joint(j.name).id]] == pytest.approx(g.armature)
        assert m.actuator_gainprm[a, 4:7] == pytest.approx([g.kp, g.ki, g.kd], rel=1e-6)


@pytest.mark.parametrize("joint", list(tuning.STEP_TESTS))
def test_30_degree_step_settles_without_ringing(joint):
    metrics, tr = tuning.step_response(joint)
    drive = robot.joint(joint).spec
    print(metrics)
    assert metrics.overshoot < 0.05
    assert metrics.reversals <= 1  # at most one overshoot, no oscillation
    assert metrics.settling_time < 1.5
    assert metrics.steady_state_error < max(drive.resolution, math.radians(0.03))
    assert metrics.peak_torque <= drive.torque_limit + 1e-9
    assert metrics.peak_speed <= drive.speed_limit


def test_torque_saturates_at_the_gear_limit():
    """Pressing 80 N down on the hand of the forward-stretched arm (~55 Nm) makes the shoulder clip at 30 Nm."""
    m = mujoco.MjModel.from_xml_path(str(assets.ROBOT_XML))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    q1 = m.joint("left_q1")
    d.qpos[m.jnt_qposadr[q1.id]] = d.ctrl[m.actuator("left_q1").id] = -math.pi / 2
    d.act[m.actuator_actadr[m.actuator("left_q1").id]] = -math.pi / 2  # slew state on the setpoint
    mujoco.mj_step(m, d, nstep=500)
    d.xfrc_applied[m.body("left_q6_link").id, 2] = -80.0
    force = []
    for _ in range(300):
        mujoco.mj_step(m, d)
        force.append(d.actuator_force[m.actuator("left_q1").id])
    force = np.abs(force)
    assert force.max() == pytest.approx(30.0, rel=1e-9)
    assert d.qvel[m.jnt_dofadr[q1.id]] != 0.0  # the arm gives way


def test_zero_output_at_zero_error_without_gravity():
    m = mujoco.MjModel.from_xml_path(str(assets.ROBOT_XML))
    m.opt.gravity[:] = 0
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_step(m, d, nstep=200)
    np.testing.assert_allclose(d.actuator_force, 0.0, atol=1e-12)
    np.testing.assert_allclose(d.act, 0.0, atol=1e-12)


def test_servos_survive_mujoco_rollout():
    """mujoco.rollout (multi-threaded, no Python per step) gives the same trajectory as a Python mj_step loop."""
    from mujoco import rollout

    m = mujoco.MjModel.from_xml_path(str(assets.SCENE_XML))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    rng = np.random.default_rng(3)
    n_steps = 300
    ctrl = np.zeros((2, n_steps, m.nu))
    for b in range(2):
        ctrl[b] = rng.uniform(-0.3, 0.3, size=m.nu) * (np.arange(m.nu) < 14)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, x0, spec)
    x0 = np.tile(x0, (2, 1))
    states, _ = rollout.rollout([m, m], [mujoco.MjData(m), mujoco.MjData(m)], x0, ctrl)
    for b in range(2):
        mujoco.mj_resetDataKeyframe(m, d, 0)
        ref = np.zeros((n_steps, x0.shape[1]))
        for k in range(n_steps):
            d.ctrl[:] = ctrl[b, k]
            mujoco.mj_step(m, d)
            mujoco.mj_getState(m, d, ref[k], spec)
        np.testing.assert_array_equal(states[b], ref)
    # The servos really acted: the arm joints moved towards their targets.
    q_adr = m.jnt_qposadr[m.joint("left_q1").id]
    assert abs(states[0, -1, 1 + q_adr]) > 0.05


def test_quantize_rounds_to_counts():
    res = np.array([0.01, 0.5])
    np.testing.assert_allclose(servo.quantize([0.014, 0.8], res), [0.01, 1.0])
