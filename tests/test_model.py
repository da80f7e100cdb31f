"""The generated MJCF/URDF: up to date, well formed, and kinematically identical to kinematics.fk."""

import mujoco
import numpy as np
import pytest
import yourdfpy

from seamless_sim import assets, kinematics, model, robot

SEED = 7


@pytest.fixture(scope="module")
def scene():
    m = mujoco.MjModel.from_xml_path(str(assets.SCENE_XML))
    return m, mujoco.MjData(m)


@pytest.fixture(scope="module")
def urdf():
    return yourdfpy.URDF.load(str(assets.ROBOT_URDF))


def _set_arm(m, d, arm, q):
    for name, v in zip(robot.arm_joint_names(arm), q):
        d.qpos[m.jnt_qposadr[m.joint(name).id]] = v


def _random_q(rng, arm, n):
    lim = robot.arm_limits(arm)
    return rng.uniform(lim[:, 0], lim[:, 1], size=(n, 6))


def test_committed_assets_match_generator():
    assert assets.check() == [], "run `seamless-sim build-assets` and commit the result"


def test_every_element_is_named(scene):
    m, _ = scene
    for kind, count in (("body", m.nbody), ("joint", m.njnt), ("geom", m.ngeom), ("site", m.nsite),
                        ("actuator", m.nu), ("camera", m.ncam), ("light", m.nlight), ("equality", m.neq)):
        for i in range(count):
            if kind == "body" and i == 0:
                continue  # world
            name = mujoco.mj_id2name(m, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), i)
            assert name, f"unnamed {kind} {i}"


def test_contract_names_exist(scene):
    m, _ = scene
    for j in robot.JOINT_NAMES:
        assert m.joint(j).id >= 0 and m.actuator(j).id >= 0
    for s in ("head", "left_hand", "right_hand"):
        assert m.site(s).id >= 0
    for b in ("box_a", "box_b", "ball"):
        assert m.body(b).id >= 0
    for c in ("kinect", "front"):
        assert m.camera(c).id >= 0
    assert m.key("home").id == 0


def test_home_keyframe_within_ranges_and_zero(scene):
    m, _ = scene
    for j in range(m.njnt):
        if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        q = m.key_qpos[0, m.jnt_qposadr[j]]
        assert q == 0.0
        assert m.jnt_range[j, 0] <= q <= m.jnt_range[j, 1]
    np.testing.assert_array_equal(m.key_ctrl[0], 0.0)


def test_joint_limits_match_robot_table(scene):
    m, _ = scene
    for j in robot.JOINTS:
        np.testing.assert_allclose(m.jnt_range[m.joint(j.name).id], [j.lower, j.upper], atol=1e-9)


def test_one_second_of_random_control_without_warnings(scene):
    m, _ = scene
    d = mujoco.MjData(m)
    rng = np.random.default_rng(SEED)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    lo = np.array([m.jnt_range[m.actuator_trnid[a, 0], 0] for a in range(m.nu)])
    hi = np.array([m.jnt_range[m.actuator_trnid[a, 0], 1] for a in range(m.nu)])
    for _ in range(10):
        d.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(m, d, nstep=100)
    assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
    for w in range(len(d.warning)):
        assert d.warning[w].number == 0, f"MuJoCo warning {mujoco.mjtWarning(w).name}"


def test_fk_matches_mujoco_sites_and_urdf(scene, urdf):
    m, _ = scene
    d = mujoco.MjData(m)
    rng = np.random.default_rng(SEED)
    qs = {arm: _random_q(rng, arm, 25) for arm in robot.ARMS}
    for k in range(25):
        mujoco.mj_resetData(m, d)
        cfg = {}
        for arm in robot.ARMS:
            _set_arm(m, d, arm, qs[arm][k])
            cfg.update(dict(zip(robot.arm_joint_names(arm), qs[arm][k])))
        mujoco.mj_kinematics(m, d)
        urdf.update_cfg(cfg)
        for arm in robot.ARMS:
            T = kinematics.fk_robot(arm, qs[arm][k])
            s = m.site(f"{arm}_hand").id
            np.testing.assert_allclose(d.site_xpos[s], T[:3, 3], atol=1e-6)
            np.testing.assert_allclose(d.site_xmat[s].reshape(3, 3), T[:3, :3], atol=1e-6)
            Tu = urdf.get_transform(f"{arm}_hand", "world")
            np.testing.assert_allclose(Tu[:3, 3], T[:3, 3], atol=1e-6)
            np.testing.assert_allclose(Tu[:3, :3], T[:3, :3], atol=1e-6)


def test_head_site_matches_fk_head(scene):
    m, _ = scene
    d = mujoco.MjData(m)
    rng = np.random.default_rng(SEED)
    for qn in rng.uniform(-0.5, 0.5, size=(10, 2)):
        d.qpos[m.jnt_qposadr[m.joint("neck_roll").id]] = qn[0]
        d.qpos[m.jnt_qposadr[m.joint("neck_yaw").id]] = qn[1]
        mujoco.mj_kinematics(m, d)
        T = kinematics.fk_head(qn)
        s = m.site("head").id
        np.testing.assert_allclose(d.site_xpos[s], T[:3, 3], atol=1e-9)
        np.testing.assert_allclose(d.site_xmat[s].reshape(3, 3), T[:3, :3], atol=1e-9)


def test_urdf_compiles_in_mujoco_with_same_kinematics_and_masses(scene, urdf):
    m, _ = scene
    mu = mujoco.MjModel.from_xml_path(str(assets.ROBOT_URDF))
    du, d = mujoco.MjData(mu), mujoco.MjData(m)
    rng = np.random.default_rng(SEED + 1)
    for arm in robot.ARMS:
        q = _random_q(rng, arm, 1)[0]
        _set_arm(m, d, arm, q)
        _set_arm(mu, du, arm, q)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_kinematics(mu, du)
    for arm in robot.ARMS:
        b = f"{arm}_q6_link"
        np.testing.assert_allclose(du.xpos[mu.body(b).id], d.xpos[m.body(b).id], atol=1e-9)
    robot_mass = sum(m.body_mass[i] for i in range(m.nbody) if m.body(i).name not in
                     ("world", "table", "box_a", "box_b", "ball"))
    urdf_mass = sum(link.inertial.mass for link in urdf.robot.links if link.inertial is not None)
    assert urdf_mass == pytest.approx(robot_mass, rel=1e-9)


def test_jacobian_matches_mj_jac_site(scene):
    m, _ = scene
    d = mujoco.MjData(m)
    rng = np.random.default_rng(SEED + 2)
    for arm in robot.ARMS:
        R = robot.transform_base_to_robot(arm)[:3, :3]
        dofs = [m.jnt_dofadr[m.joint(n).id] for n in robot.arm_joint_names(arm)]
        for q in _random_q(rng, arm, 10):
            _set_arm(m, d, arm, q)
            mujoco.mj_forward(m, d)
            jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jp, jr, m.site(f"{arm}_hand").id)
            J = kinematics.jacobian(arm, q)
            np.testing.assert_allclose(jp[:, dofs], R @ J[:3], atol=1e-9)
            np.testing.assert_allclose(jr[:, dofs], R @ J[3:], atol=1e-9)


def test_gripper_grasps_and_releases_the_ball(scene):
    """Hold the ball against the palm, close the gripper, shake the arm: the ball stays; open: it drops."""
    m, _ = scene
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    s = m.site("left_hand").id
    centre = d.site_xpos[s] - d.site_xmat[s].reshape(3, 3)[:, 0] * model.GRASP_OFFSET
    ball_q = m.jnt_qposadr[m.joint("ball").id]
    ball_v = m.jnt_dofadr[m.joint("ball").id]
    grip = m.actuator("left_grip").id
    d.ctrl[grip] = robot.GRIP_RANGE[1]
    for _ in range(400):  # "Take this": the person holds the ball in the open hand until the fingers close
        d.qpos[ball_q:ball_q + 3] = centre
        d.qpos[ball_q + 3:ball_q + 7] = [1, 0, 0, 0]
        d.qvel[ball_v:ball_v + 6] = 0
        mujoco.mj_step(m, d)
    shoulder = m.actuator("left_q2").id
    for target in (-0.3, 0.0, -0.3, 0.0):  # swing the arm sideways and back
        d.ctrl[shoulder] = target
        mujoco.mj_step(m, d, nstep=500)
    d.ctrl[shoulder] = 0.0
    mujoco.mj_step(m, d, nstep=1000)
    ball = d.xpos[m.body("ball").id]
    np.testing.assert_allclose(ball, centre, atol=0.01)
    d.ctrl[grip] = 0.0
    mujoco.mj_step(m, d, nstep=1500)
    assert d.xpos[m.body("ball").id][2] < 0.1  # on the floor
