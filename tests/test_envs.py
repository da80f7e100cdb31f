"""Guessing-game environments: registration, API checks, determinism, reward terms, ball physics, policies."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import envs
from envs.guessing_game_v0 import ACTION_A, ACTION_B, ACTION_RELEASE, GameConfig
from envs.person import GamePersonTraits
from envs.policies import RandomPolicy, ThesisPolicy
from envs.rollout import EpisodeSpec, run_episode, run_episodes, summarize

FAST = {"face_images": False}  # FER scores straight from the person: same game, no CNN


@pytest.fixture(scope="module")
def env():
    e = gym.make("Seamless/GuessingGame-v0", **FAST)
    yield e
    e.close()


def test_registered_in_a_fresh_interpreter():
    code = "import gymnasium as gym, envs; e = gym.make('Seamless/GuessingGame-v0'); print(e.spec.max_episode_steps)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert int(out.stdout.strip()) == 240


@pytest.mark.parametrize("env_id", ["Seamless/GuessingGame-v0", "Seamless/GuessingGameJoint-v0"])
def test_check_env(env_id):
    e = gym.make(env_id, **FAST)
    check_env(e.unwrapped, skip_render_check=True)
    e.close()


def test_check_env_with_face_images():
    e = gym.make("Seamless/GuessingGame-v0")
    check_env(e.unwrapped, skip_render_check=True)
    e.close()


def _rollout(e, seed, actions):
    obs, info = e.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, r, term, trunc, info = e.step(a)
        out.append((obs, r, term, info["scores"]))
        if term:
            break
    return out


def test_same_seed_same_episode_bit_for_bit(env):
    actions = [ACTION_A] * 6 + [ACTION_B] * 6 + [ACTION_RELEASE] * 4
    a = _rollout(env, 11, actions)
    b = _rollout(env, 11, actions)
    state_a = env.unwrapped.twin.get_state()
    c = _rollout(env, 12, actions)
    d = _rollout(env, 11, actions)
    assert repr(a) == repr(b) == repr(d)
    assert repr(a) != repr(c)
    np.testing.assert_array_equal(state_a, env.unwrapped.twin.get_state())


def test_observations_finite_and_reward_is_sum_of_terms(env):
    obs, info = env.reset(seed=3)
    assert info["preferred_box"] in ("A", "B") and info["outcome"] is None
    for a in [ACTION_A] * 8 + [ACTION_RELEASE] * 12:
        obs, r, term, trunc, info = env.step(a)
        assert env.observation_space.contains(obs)
        for k, v in obs.items():
            assert np.all(np.isfinite(v)), k
        assert r == pytest.approx(info["reward_outcome"] + info["reward_time"])
        if term:
            break
    assert term and info["outcome"] == "A"
    assert info["reward_outcome"] == (1.0 if info["preferred_box"] == "A" else -1.0)


@pytest.mark.parametrize("box", [ACTION_A, ACTION_B])
def test_ball_falls_into_the_box_it_is_released_over(env, box):
    env.reset(seed=5)
    for _ in range(8):
        obs, *_ = env.step(box)
    assert obs["hover"] == box and obs["holding"] == 1
    for _ in range(10):
        obs, r, term, trunc, info = env.step(ACTION_RELEASE)
        if term:
            break
    assert info["outcome"] == "AB"[box]
    assert obs["holding"] == 0


def test_release_between_the_boxes_misses(env):
    env.reset(seed=6)
    for _ in range(10):
        obs, r, term, trunc, info = env.step(ACTION_RELEASE)
        if term:
            break
    assert info["outcome"] == "missed" and r < -0.9


def test_invalid_actions_raise(env):
    env.reset(seed=0)
    for bad in (3, -1, 1.5, "A"):
        with pytest.raises(ValueError):
            env.step(bad)
    j = gym.make("Seamless/GuessingGameJoint-v0", **FAST)
    j.reset(seed=0)
    for bad in (np.zeros(14), np.full(15, np.nan), np.ones(15, bool), np.full(15, "x")):
        with pytest.raises(ValueError):
            j.step(bad)
    j.close()


def test_joint_env_opens_the_hand_and_drops_the_ball():
    j = gym.make("Seamless/GuessingGameJoint-v0", **FAST)
    obs, info = j.reset(seed=2)
    u = j.unwrapped
    a = u.targets_to_action(u.twin.targets)
    np.testing.assert_allclose(u.action_to_targets(a), u.twin.targets, atol=1e-6)  # float32 actions
    a[-1] = -1.0  # open the gripper between the boxes
    for _ in range(60):
        obs, r, term, trunc, info = j.step(a)
        if term:
            break
    assert term and info["outcome"] == "missed"
    j.close()


class _GuardedInfo(dict):
    """Info whose hidden entries raise when a policy touches them."""

    def __getitem__(self, key):
        if key in ("preferred_box", "true_mood"):
            raise AssertionError(f"policy read the hidden {key!r}")
        return super().__getitem__(key)

    def get(self, key, default=None):
        return self[key] if key in self else default


def test_thesis_policy_never_reads_the_hidden_preference(env):
    policy = ThesisPolicy()
    obs, info = env.reset(seed=8)
    for _ in range(40):
        obs, r, term, trunc, info = env.step(policy(obs, _GuardedInfo(info)))
        if term:
            break


def test_thesis_policy_logic():
    p = ThesisPolicy(threshold=80, dwell=6)
    base = {"time": np.array([1.0]), "scores": np.array([0.0, 0.0]), "hover": 2, "dwell": np.array([0.0])}
    assert p(base) == ACTION_A
    assert p({**base, "time": np.array([8.0]), "hover": 0, "dwell": np.array([6.5])}) == ACTION_B
    assert p({**base, "time": np.array([9.0]), "scores": np.array([-20.0, 85.0]), "hover": 2}) == ACTION_B
    assert p({**base, "time": np.array([10.0]), "scores": np.array([-20.0, 85.0]), "hover": 1}) == ACTION_RELEASE
    assert p({**base, "time": np.array([0.5])}) == ACTION_A  # a new episode resets the policy


def test_thesis_policy_wins_on_expressive_persons():
    traits = GamePersonTraits(expressiveness=0.8, mood_noise=0.0)
    e = gym.make("Seamless/GuessingGame-v0", **FAST)
    wins = 0
    for seed in range(6):
        pol = ThesisPolicy()
        obs, info = e.reset(seed=seed, options={"traits": traits})
        while True:
            obs, r, term, trunc, info = e.step(pol(obs, info))
            if term or trunc:
                break
        wins += info["outcome"] == info["preferred_box"]
    assert wins >= 5  # perception misreads a few percent of persons (200-person rate in the README)
    e.close()


def test_random_episodes_stay_finite():
    results = run_episodes([EpisodeSpec(seed=s, policy="random", env_kwargs=FAST) for s in range(10)],
                           mode="serial", progress=False)  # fmt: skip
    for r in results:
        assert r.outcome in ("A", "B", "missed", None)
        assert np.isfinite(r.episode_return)


def test_vector_rollouts_equal_serial_episodes():
    specs = [EpisodeSpec(seed=s, env_kwargs=FAST) for s in (21, 22, 23)]
    serial = [run_episode(s) for s in specs]
    vec = run_episodes(specs, workers=2, mode="async", progress=False)
    assert vec == serial
    s = summarize(vec)
    assert s["episodes"] == 3 and 0.0 <= s["success_rate"] <= 1.0


def test_truncated_episodes_have_no_decision_time_in_vector_rollouts():
    # A vector env's info arrays turn a missing decision time (None) into NaN; results must still say None.
    from envs.guessing_game_v0 import GameConfig

    specs = [EpisodeSpec(seed=s, env_kwargs={**FAST, "config": GameConfig(max_game_time=4.0)}) for s in (31, 32)]
    vec = run_episodes(specs, workers=2, mode="async", progress=False)
    assert vec == [run_episode(s) for s in specs]
    assert all(r.truncated and r.outcome is None and r.decision_time is None for r in vec)
    s = summarize(vec)
    assert s["truncated"] == 2 and s["decision_time_mean_s"] is None


def test_voice_commands_as_env_events(env):
    env.reset(seed=4)
    u = env.unwrapped
    assert u.command("Bye bye").accepted  # before the game starts
    env.step(ACTION_A)
    assert not u.command("Set home").accepted  # not while playing
    assert not u.command("Dance").accepted


def test_take_this_start():
    e = gym.make("Seamless/GuessingGame-v0", **FAST)
    obs, info = e.reset(seed=1, options={"start": "take_this"})
    assert obs["holding"] == 1
    with pytest.raises(ValueError):
        e.reset(seed=1, options={"start": "juggle"})
    with pytest.raises(ValueError):
        e.reset(seed=1, options={"colour": "red"})
    e.close()


def test_config_validation():
    with pytest.raises(ValueError):
        GameConfig(decision_period=0.25)
    with pytest.raises(ValueError):
        GameConfig(scoring="majority")
    with pytest.raises(ValueError):
        GamePersonTraits(preference=1.5)


@pytest.mark.render
def test_recording_writes_valid_replay_and_video(tmp_path):
    from envs.recording import record_episode

    result, paths = record_episode(EpisodeSpec(seed=1, env_kwargs=FAST), tmp_path, width=160, height=120)
    assert result == run_episode(EpisodeSpec(seed=1, env_kwargs=FAST))
    mp4, rrd = paths
    assert mp4.stat().st_size > 10_000
    res = subprocess.run([str(__import__("pathlib").Path(sys.executable).parent / "rerun"), "rrd", "verify", str(rrd)],
                         capture_output=True, text=True)  # fmt: skip
    assert res.returncode == 0, res.stderr


def test_rgb_render_shows_the_person():
    e = gym.make("Seamless/GuessingGame-v0", render_mode="rgb_array", camera="kinect", width=160, height=120, **FAST)
    e.reset(seed=0)
    e.step(ACTION_A)
    frame = e.render()
    assert frame.shape == (120, 160, 3)
    # the skin-coloured skeleton is in view of the kinect camera
    skin = (frame[..., 0] > 200) & (frame[..., 1] > 150) & (frame[..., 2] > 100) & (frame[..., 2] < 180)
    assert skin.sum() > 50
    e.close()


def test_human_render_without_display_says_so(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    e = gym.make("Seamless/GuessingGame-v0", render_mode="human", **FAST)
    e.reset(seed=0)
    with pytest.raises(RuntimeError, match="needs a display"):
        e.step(ACTION_A)
    e.close()
