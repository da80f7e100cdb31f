"""Twin API: targets by name or array, stepping, state readout, bad calls leave the state untouched, video."""

import numpy as np
import pytest

from seamless_sim import kinematics, robot
from seamless_sim.errors import InvalidInputError, NotFoundError
from seamless_sim.twin import Twin, VideoWriter, min_jerk, write_mp4


@pytest.fixture()
def twin():
    t = Twin()
    yield t
    t.close()


def test_targets_by_name_and_array(twin):
    twin.set_targets(left_q1=-0.5, neck_yaw=0.2)
    tg = twin.targets
    i = twin.joint_names.index
    assert tg[i("left_q1")] == pytest.approx(-0.5, abs=robot.joint("left_q1").spec.resolution)
    assert tg[i("neck_yaw")] == pytest.approx(0.2, abs=robot.joint("neck_yaw").spec.resolution)
    assert tg[i("right_q1")] == 0.0
    arr = np.zeros(16)
    arr[i("right_q2")] = -0.3
    twin.set_targets(arr)
    assert twin.targets[i("left_q1")] == 0.0
    assert twin.targets[i("right_q2")] == pytest.approx(-0.3, abs=1e-3)


def test_targets_are_whole_hall_counts(twin):
    twin.set_targets(neck_yaw=0.2031, left_q1=-0.77777)
    for name in ("neck_yaw", "left_q1"):
        res = robot.joint(name).spec.resolution
        counts = twin.targets[twin.joint_names.index(name)] / res
        assert counts == pytest.approx(round(counts), abs=1e-9)


@pytest.mark.parametrize(
    "call, error",
    [
        (lambda t: t.set_targets(left_q7=0.1), NotFoundError),
        (lambda t: t.set_targets(left_q1=-0.2, left_q4=np.nan), InvalidInputError),
        (lambda t: t.set_targets(left_q1=-0.2, left_q4=0.5), InvalidInputError),  # elbow cannot hyper-extend
        (lambda t: t.set_targets(np.zeros(15)), InvalidInputError),
        (lambda t: t.set_targets(np.full(16, np.inf)), InvalidInputError),
        (lambda t: t.set_joint_positions(neck_roll=2.0), InvalidInputError),
        (lambda t: t.move_to(left_q1=-0.3, duration=-1.0), InvalidInputError),
        (lambda t: t.reset("crouch"), NotFoundError),
        (lambda t: t.hand_pose("middle"), NotFoundError),
        (lambda t: t.step(-1), InvalidInputError),
    ],
)
def test_bad_calls_raise_and_leave_state_untouched(twin, call, error):
    twin.set_targets(left_q1=-0.3)
    twin.step(3)
    before = twin.get_state()
    with pytest.raises(error):
        call(twin)
    np.testing.assert_array_equal(twin.get_state(), before)


def test_unknown_joint_error_lists_valid_names(twin):
    with pytest.raises(NotFoundError, match="left_q1, left_q2"):
        twin.set_targets(elbow=0.1)


def test_step_tracks_target_and_hand_pose_matches_fk(twin):
    # Right arm out to the side, elbow bent forward: clear of the table in front of the robot.
    twin.set_targets(right_q2=-0.6, right_q4=0.9, left_q2=-0.3)
    twin.step(200)  # 2 s at 100 Hz
    q = twin.arm_positions("right")
    np.testing.assert_allclose(q[[1, 3]], [-0.6, 0.9], atol=2e-3)
    np.testing.assert_allclose(twin.hand_pose("right"), kinematics.fk_robot("right", q), atol=1e-9)
    measured = twin.joint_positions(["right_q2"], measured=True)
    assert abs(measured[0] - q[1]) <= robot.joint("right_q2").spec.resolution / 2 + 1e-12


def test_move_to_follows_min_jerk_and_arrives(twin):
    seen = []
    twin.move_to(right_q2=-0.5, duration=1.0, callback=lambda t: seen.append(t.time))
    assert len(seen) == 100
    twin.step(200)
    assert twin.joint_positions(["right_q2"])[0] == pytest.approx(-0.5, abs=2e-3)
    s = np.linspace(0, 1, 11)
    np.testing.assert_allclose(min_jerk(s)[[0, 5, 10]], [0, 0.5, 1])
    assert np.all(np.diff(min_jerk(s)) > 0)


def test_same_commands_same_trajectory():
    a, b = Twin(), Twin()
    for t in (a, b):
        t.set_targets(left_q1=-0.4, left_grip=0.5)
        t.step(50)
    np.testing.assert_array_equal(a.get_state(), b.get_state())


def test_state_roundtrip(twin):
    twin.set_targets(left_q2=-0.5)
    twin.step(20)
    s = twin.get_state()
    twin.step(20)
    after = twin.get_state()
    twin.set_state(s)
    twin.step(20)
    np.testing.assert_array_equal(twin.get_state(), after)


def test_set_joint_positions_holds_pose(twin):
    twin.set_joint_positions(left_q1=-0.7, left_q4=-1.0, left_grip=0.4)
    twin.step(50)  # the servos hold the teleported pose: no sag under gravity
    q = twin.joint_positions(["left_q1", "left_q4", "left_grip"])
    np.testing.assert_allclose(q, [-0.7, -1.0, 0.4], atol=1e-3)


def test_control_rate_must_divide_physics_rate():
    with pytest.raises(InvalidInputError):
        Twin(control_rate=300.0)
    with pytest.raises(NotFoundError):
        Twin("no/such/scene.xml")


@pytest.mark.render
def test_render_and_video(twin, tmp_path):
    frame = twin.render("front", width=160, height=120)
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # not blank
    k = twin.render("kinect", width=160, height=120)
    assert not np.array_equal(frame, k)
    path = write_mp4([frame, frame, k], tmp_path / "clip.mp4", fps=10)
    assert path.stat().st_size > 1000
    with pytest.raises(InvalidInputError):
        VideoWriter(tmp_path / "x.mp4", fps=0)
    with pytest.raises(NotFoundError):
        twin.render("ceiling")
