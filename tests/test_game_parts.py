"""The parts of the guessing-game envs (envs.game) on their own: scoreboard, arm paths, ball, senses."""

import numpy as np
import pytest

from envs.errors import EnvError
from envs.game import NO_MOOD, NO_STATE, Arm, Ball, GameConfig, Scoreboard, Senses, Trajectory
from perception.estimator import MoodEstimate
from perception.thesis import BODY_STATES, MOODS
from perception.profiles import MIN_JERK_PEAK_SPEED
from seamless_sim.twin import Twin


def _estimate(p_positive, states):
    n = len(p_positive)
    return MoodEstimate(np.arange(n) * 0.1, np.asarray(states, dtype=np.int64), np.zeros((n, 7)),
                        np.asarray(p_positive, dtype=float))  # fmt: skip


@pytest.mark.parametrize("scoring", ["hovered", "zero_sum"])
def test_scoreboard_credits_each_step_to_the_box_of_its_tick(scoring):
    cfg = GameConfig(settle_time=0.25, scoring=scoring)
    board = Scoreboard(cfg)
    assert (board.mood, board.body_state) == (NO_MOOD, NO_STATE) == (len(MOODS), len(BODY_STATES))
    # ticks 0-1: arriving over A; 2-5 settled over A (0.25 s after arrival at t=0.0 counts from tick 3 on)
    for k, over in enumerate([None, "A", "A", "A", "A", "A", "B", "B"]):
        board.log_tick(over, now=0.1 * (k + 1))
    assert board.settled_over == "B" and board.dwell(0.9) == pytest.approx(0.2)
    # decided later, while the hand is elsewhere: credited to the box of each step's own tick
    board.credit(_estimate([0.9, 0.9, 0.9, 0.2, 0.9, 0.9, 0.9, 0.9], [1, 1, 1, 1, 1, 1, 1, -1]), first=0)
    # steps 4 and 5 were settled over A for >= 0.25 s (settled since t=0.2): +2 (pos) and +2; step 3 (0.2) no
    a_steps = [k for k in range(8) if board._over_log[k] == "A"]
    assert a_steps == [4, 5]
    assert board.scores["A"] == pytest.approx(4.0)
    assert board.scores["B"] == pytest.approx(-4.0 if scoring == "zero_sum" else 0.0)
    assert board.body_state == NO_STATE and board.mood == 0  # the last step: no body state, positive
    r, terms = board.reward("A", "B")
    assert terms == {"reward_outcome": -1.0, "reward_time": -cfg.time_cost * cfg.decision_period}
    assert r == sum(terms.values())


def test_trajectory_respects_slew_and_ends_at_the_goal():
    start, goal = np.zeros(3), np.array([1.0, -0.5, 0.0])
    slew = np.array([2.0, 2.0, 1.0])
    path = Trajectory(start, goal, 1.0, slew, 0.1)
    assert path.duration == pytest.approx(MIN_JERK_PEAK_SPEED * 1.0 / 2.0)
    t = 1.0 + np.linspace(0.0, path.duration, 2001)
    q = path.sample(list(t))
    speed = np.abs(np.diff(q, axis=0)) / np.diff(t)[:, None]
    assert (speed.max(axis=0) <= slew + 1e-3).all()
    np.testing.assert_allclose(q[0], start)
    np.testing.assert_allclose(q[-1], goal)
    assert path.done(t[-1]) and not path.done(t[-2])
    hold = Trajectory.hold(goal, 0.0)
    np.testing.assert_array_equal(hold.sample([0.0, 5.0]), [goal, goal])


def test_arm_ball_and_site_accessor_on_a_twin():
    twin = Twin(control_rate=100.0, timestep=0.002)
    assert twin.site_id("left_hand") == twin.model.site("left_hand").id
    with pytest.raises(Exception, match="right_hand"):
        twin.site_id("hand")  # the error lists the valid sites
    arm = Arm(twin, 0.09)
    ctrl = arm.tick_controls()
    assert ctrl.shape == (arm.controls_per_tick, twin.model.nu)
    arm.move_to("A")
    assert arm.goal == "A" and arm.path.duration >= 0.6
    ball = Ball(twin, 0.3)
    assert ball.released_at is None and ball.outcome is None
    ball.release()
    assert ball.released_at == twin.time and not ball.holding()


def test_senses_check_their_arguments():
    kw = {"face_images": True, "use_body": True, "use_face": True, "face_stride": 2, "real_faces": None}
    with pytest.raises(EnvError, match="predict_proba"):
        Senses(**kw, face_classifier="fer2013")
    with pytest.raises(EnvError, match="real_faces"):
        Senses(**{**kw, "real_faces": "photos"}, face_classifier=None)
