import numpy as np
import pytest

from seamless_sim import kinematics, robot
from seamless_sim.errors import InvalidInputError, NotFoundError

SEED = 20261213


def _random_q(rng, n, arm="left"):
    lim = robot.arm_limits(arm)
    return rng.uniform(lim[:, 0], lim[:, 1], size=(n, 6))


def _rot(axis, angle):
    c, s = np.cos(angle), np.sin(angle)
    if axis == "x":
        R = [[1, 0, 0], [0, c, -s], [0, s, c]]
    else:
        R = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    T = np.eye(4)
    T[:3, :3] = R
    return T


def _trans(axis, dist):
    T = np.eye(4)
    T["xyz".index(axis), 3] = dist
    return T


def _fk_reference(q):
    """Textbook modified-DH product, one configuration at a time, from robot.DH_TABLE."""
    T = np.eye(4)
    for row, qi in zip(robot.DH_TABLE, list(q) + [0.0]):
        T = T @ _rot("x", row.alpha) @ _trans("x", row.a) @ _rot("z", qi + row.theta_offset) @ _trans("z", row.d)
    return T


def test_zero_pose_hangs_down():
    T = kinematics.fk("left", np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [0, -robot.SHOULDER_OFFSET, -0.695], atol=1e-12)
    Tr = kinematics.fk_robot("left", np.zeros(6))
    np.testing.assert_allclose(Tr[:3, 3], [0, robot.SHOULDER_OFFSET, robot.SHOULDER_HEIGHT - 0.695], atol=1e-12)
    Tr = kinematics.fk_robot("right", np.zeros(6))
    np.testing.assert_allclose(Tr[:3, 3], [0, -robot.SHOULDER_OFFSET, robot.SHOULDER_HEIGHT - 0.695], atol=1e-12)


def test_joint_sign_conventions_in_robot_frame():
    # q1 < 0 raises the left arm forward, q2 < 0 abducts it outwards, q4 < 0 flexes the elbow forward.
    q = np.zeros(6)
    q[0] = -np.pi / 2
    np.testing.assert_allclose(kinematics.fk_robot("left", q)[:3, 3], [0.695, 0.2, 1.2], atol=1e-12)
    q = np.zeros(6)
    q[1] = -np.pi / 2
    np.testing.assert_allclose(kinematics.fk_robot("left", q)[:3, 3], [0, 0.895, 1.2], atol=1e-12)
    q = np.zeros(6)
    q[3] = -np.pi / 2
    np.testing.assert_allclose(kinematics.fk_robot("left", q)[:3, 3], [0.415, 0.2, 0.92], atol=1e-12)


def test_fk_matches_reference_product():
    rng = np.random.default_rng(SEED)
    q = _random_q(rng, 50)
    T = kinematics.fk("left", q)
    for qi, Ti in zip(q, T):
        np.testing.assert_allclose(Ti, _fk_reference(qi), atol=1e-12)


def test_fk_batch_shapes():
    rng = np.random.default_rng(SEED)
    q = _random_q(rng, 12).reshape(3, 4, 6)
    T = kinematics.fk("right", q)
    assert T.shape == (3, 4, 4, 4)
    np.testing.assert_allclose(T[1, 2], kinematics.fk("right", q[1, 2]))
    R = T[..., :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)


@pytest.mark.parametrize("arm", robot.ARMS)
def test_jacobian_matches_finite_differences(arm):
    rng = np.random.default_rng(SEED)
    q = _random_q(rng, 20, arm)
    J = kinematics.jacobian(arm, q)
    eps = 1e-6
    for qi, Ji in zip(q, J):
        T0 = kinematics.fk(arm, qi)
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = eps
            Tp, Tm = kinematics.fk(arm, qi + dq), kinematics.fk(arm, qi - dq)
            v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * eps)
            dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * eps) @ T0[:3, :3].T  # skew(omega)
            w = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
            np.testing.assert_allclose(Ji[:3, j], v, atol=1e-7)
            np.testing.assert_allclose(Ji[3:, j], w, atol=1e-7)


def test_mirror_property():
    rng = np.random.default_rng(SEED)
    q = _random_q(rng, 100)
    TL = kinematics.fk("left", q)
    TR = kinematics.fk("right", kinematics.mirror_q(q))
    np.testing.assert_allclose(TR, kinematics.mirror_pose(TL), atol=1e-12)
    np.testing.assert_allclose(kinematics.mirror_pose(kinematics.mirror_pose(TL)), TL, atol=1e-15)
    # In the robot frame the hands are mirror images through the sagittal plane (y -> -y).
    pL = kinematics.fk_robot("left", q)[:, :3, 3]
    pR = kinematics.fk_robot("right", kinematics.mirror_q(q))[:, :3, 3]
    np.testing.assert_allclose(pR, pL * [1, -1, 1], atol=1e-12)
    assert np.linalg.det(TR[:, :3, :3]).min() > 0.999


def test_mirrored_limits_are_the_mirror_of_left_limits():
    left, right = robot.arm_limits("left"), robot.arm_limits("right")
    for s, (lo, hi), (rlo, rhi) in zip(robot.MIRROR_SIGN, left, right):
        assert sorted([s * lo, s * hi]) == [rlo, rhi]


def test_head_pose():
    T = kinematics.fk_head(np.zeros(2))
    h = robot.SHOULDER_HEIGHT + robot.NECK_OFFSET
    np.testing.assert_allclose(T[:3, 3], np.add(robot.HEAD_OFFSET, [0, 0, h]))
    down = kinematics.fk_head([0.3, 0.0])  # positive roll nods down: the screen normal points below horizon
    assert down[2, 0] < 0
    left = kinematics.fk_head([0.0, 0.3])  # positive yaw turns to the robot's left
    assert left[1, 0] > 0


def test_rotation_error_small_angles_precise():
    for ang in [1e-9, 1e-5, 0.3, 3.0]:
        assert abs(kinematics.rotation_error(np.eye(3), _rot("x", ang)[:3, :3]) - ang) < 1e-14 + 1e-12 * ang


@pytest.mark.parametrize("bad", [np.zeros(5), np.array([0, 0, np.nan, 0, 0, 0]), np.float64(1.0)])
def test_bad_input_raises(bad):
    with pytest.raises(InvalidInputError):
        kinematics.fk("left", bad)


def test_unknown_arm():
    with pytest.raises(NotFoundError, match="valid: left, right"):
        kinematics.fk("middle", np.zeros(6))
