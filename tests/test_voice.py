"""Voice commands (thesis Appendix A) and the motions behind them."""

import numpy as np
import pytest

from seamless_sim import motions, robot
from seamless_sim.twin import Twin
from seamless_sim.voice import COMMANDS, VoiceInterface, normalize


@pytest.fixture(scope="module")
def session():
    twin = Twin()
    contacts = []

    def watch(t):
        contacts.extend((a, b) for a, b, _ in t.contacts() if "ball" not in a + b)

    voice = VoiceInterface(twin, callback=watch)
    return twin, voice, contacts


def test_normalize():
    assert normalize("  Bye-Bye! ") == "bye bye"
    assert normalize("TAKE this.") == "take this"


def test_appendix_a_replies_and_tasks(session):
    twin, voice, contacts = session
    script = [("Hello", "Hello, Nice to meet you", "standby"), ("Take this", "Yes, sir", "grip"),
              ("Game start", "Ok, Let have fun", "game"), ("Bye bye", "Bye bye, see you again", "wave"),
              ("Set home", "Yes, sir", "home")]  # fmt: skip
    for said, text, task in script:
        r = voice.hear(said)
        assert (r.text, r.task, r.accepted) == (text, task, True)
        if task == "grip":
            ball, hand = twin.body_position("ball"), twin.hand_pose("left")
            assert np.linalg.norm(ball - (hand[:3, 3] - hand[:3, 0] * 0.039)) < 0.01  # ball in the hand
        if task == "game":
            assert np.linalg.norm(twin.body_position("ball")[:2] - [0.45, 0.10]) < 0.03  # over box B
    twin.step(150)  # the shoulders' integrators take a moment to settle under gravity
    np.testing.assert_allclose(twin.joint_positions()[:14], 0.0, atol=0.01)  # home
    assert voice.state == "home"
    assert set(COMMANDS) == {"hello", "take this", "game start", "bye bye", "set home"}


def test_motions_never_touch_the_table_or_the_boxes(session):
    _, _, contacts = session
    assert not [c for c in contacts if "table" in c[0] + c[1] or "box" in c[0] + c[1]]


def test_unknown_or_unfitting_commands_change_nothing():
    twin = Twin()
    voice = VoiceInterface(twin)
    before = twin.get_state()
    for said in ("Dance", "Game start", ""):  # unknown, no ball yet, silence
        r = voice.hear(said)
        assert not r.accepted and r.task is None and r.text
        np.testing.assert_array_equal(twin.get_state(), before)
    assert voice.state == "home"
    voice.hear("take this")
    r = voice.hear("Take this")
    assert not r.accepted and "already" in r.text


def test_hover_poses_hold_the_ball_over_each_box():
    poses = motions.hover_poses()
    from seamless_sim import kinematics, model

    for key, centre in (("A", model.BOXES["box_a"]), ("B", model.BOXES["box_b"])):
        q = np.array([poses[key][robot.JOINT_NAMES.index(n)] for n in robot.arm_joint_names("left")])
        T = kinematics.fk_robot("left", q)
        ball = T[:3, 3] - T[:3, 0] * model.GRASP_OFFSET
        np.testing.assert_allclose(ball[:2], centre, atol=2e-3)
        assert ball[2] - model.BALL_RADIUS > model.TABLE_TOP + model.BOX_HEIGHT + 0.05
        assert T[2, 0] < -0.5  # the hand points downwards, so the ball falls out when it opens
