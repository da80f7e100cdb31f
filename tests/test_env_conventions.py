"""Gymnasium conventions of both envs: the end of an episode, dt and render_fps, options, action clipping."""

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401
from envs.guessing_game_v0 import ACTION_RELEASE, GameConfig

FAST = {"face_images": False}
IDS = ["Seamless/GuessingGame-v0", "Seamless/GuessingGameJoint-v0"]


def test_step_after_termination_raises():
    env = gym.make("Seamless/GuessingGame-v0", **FAST)
    env.reset(seed=3)
    for _ in range(40):
        *_, terminated, truncated, info = env.step(ACTION_RELEASE)
        if terminated:
            break
    assert terminated and info["outcome"] is not None
    with pytest.raises(RuntimeError, match="after the episode ended"):
        env.step(ACTION_RELEASE)  # used to return the terminal reward again, terminated=True
    env.reset(seed=3)
    env.step(ACTION_RELEASE)  # reset makes stepping legal again
    env.close()


def test_step_after_own_truncation_raises():
    env = gym.make("Seamless/GuessingGame-v0", config=GameConfig(max_game_time=1.0), **FAST).unwrapped
    env.reset(seed=0)
    *_, terminated, truncated, _ = env.step(0)
    *_, terminated, truncated, _ = env.step(0)
    assert truncated and not terminated
    with pytest.raises(RuntimeError):
        env.step(0)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_dt_and_render_fps_agree_with_the_step(env_id):
    env = gym.make(env_id, **FAST)
    u = env.unwrapped
    assert u.dt == pytest.approx(u.config.decision_period)
    assert env.metadata["render_fps"] * u.dt == pytest.approx(1.0)  # one frame per step plays in real time
    env.reset(seed=0)
    t0 = float(env.unwrapped.twin.time)
    env.step(env.action_space.sample() if env_id.endswith("Joint-v0") else 0)
    assert float(env.unwrapped.twin.time) - t0 == pytest.approx(u.dt)
    env.close()
    slow = gym.make("Seamless/GuessingGame-v0", config=GameConfig(decision_period=1.0), **FAST)
    assert slow.metadata["render_fps"] == 1 and type(slow.unwrapped).metadata["render_fps"] == 2
    slow.close()


@pytest.mark.extras
def test_record_video_plays_in_real_time(tmp_path):
    pytest.importorskip("moviepy", reason="RecordVideo needs moviepy (the rl extra)")
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(gym.make("Seamless/GuessingGame-v0", render_mode="rgb_array", width=96, height=64, **FAST),
                      str(tmp_path), episode_trigger=lambda i: True)  # fmt: skip
    env.reset(seed=0)
    for _ in range(4):
        env.step(0)
    env.close()

    (video,) = tmp_path.glob("*.mp4")
    meta = next(imageio_ffmpeg.read_frames(str(video)))
    assert meta["fps"] == pytest.approx(2.0)


@pytest.mark.parametrize("bad", ["", "a", "C", 0])
def test_preferred_box_option_is_validated(bad):
    env = gym.make("Seamless/GuessingGame-v0", **FAST)
    with pytest.raises(ValueError, match="preferred_box"):
        env.reset(seed=0, options={"preferred_box": bad})  # "" used to pick a random box silently
    _, info = env.reset(seed=0, options={"preferred_box": None})
    assert info["preferred_box"] in ("A", "B")
    env.close()


def test_unknown_and_bad_options_raise():
    env = gym.make("Seamless/GuessingGame-v0", **FAST)
    for options in ({"preferred": "A"}, {"start": "standing"}, {"traits": {"expressiveness": 1.0}}):
        with pytest.raises(ValueError):
            env.reset(seed=0, options=options)
    env.close()


def test_joint_env_clips_out_of_bounds_actions():
    a = gym.make("Seamless/GuessingGameJoint-v0", **FAST)
    b = gym.make("Seamless/GuessingGameJoint-v0", **FAST)
    a.reset(seed=5)
    b.reset(seed=5)
    action = np.linspace(-1, 1, 15).astype(np.float32)
    wild = action * 3.0  # far outside the Box
    for _ in range(3):
        oa, *_ = a.step(np.clip(wild, -1.0, 1.0))
        ob, *_ = b.step(wild)
    for key in oa:  # a wild action behaves exactly as its clipped version (it used to raise)
        np.testing.assert_array_equal(oa[key], ob[key])
    a.close()
    b.close()


@pytest.mark.parametrize("bad", [np.ones(15, bool), np.full(15, "1"), np.ones(15, complex), np.zeros(14)])
def test_joint_env_validates_dtype_and_shape(bad):
    env = gym.make("Seamless/GuessingGameJoint-v0", **FAST)
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(bad)
    env.close()


# Bad calls grouped by cause: each raises the project's error (EnvError, a ValueError) or a RuntimeError with a
# one-line message that says what is wrong, never a foreign exception type or a misleading reason.
@pytest.mark.parametrize("seed", [-1, 1.5, "3", True])
def test_a_seed_numpy_refuses_raises_env_error(seed):
    env = gym.make("Seamless/GuessingGame-v0", **FAST)
    with pytest.raises(envs.EnvError, match="seed must be a non-negative int") as info:
        env.reset(seed=seed)
    assert "\n" not in str(info.value)
    env.reset(seed=0)  # the env is still usable
    env.close()


@pytest.mark.parametrize("utterance", [None, 3, b"Hello"])
def test_command_needs_a_string(utterance):
    env = gym.make("Seamless/GuessingGame-v0", **FAST)
    env.reset(seed=0)
    with pytest.raises(envs.EnvError, match="utterance as a string"):
        env.unwrapped.command(utterance)
    assert env.unwrapped.command("Hello").text  # still answers a real command
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_step_and_reset_after_close_say_the_env_is_closed(env_id):
    env = gym.make(env_id, **FAST)
    env.reset(seed=0)
    env.close()
    with pytest.raises(RuntimeError, match="closed env"):
        env.step(env.action_space.sample())
    with pytest.raises(RuntimeError, match="closed env"):
        env.reset(seed=0)


@pytest.mark.parametrize("env_id", IDS)
def test_model_and_data_as_mujoco_env(env_id):
    import mujoco

    env = gym.make(env_id, **FAST)
    env.reset(seed=0)
    u = env.unwrapped
    assert isinstance(u.model, mujoco.MjModel) and isinstance(u.data, mujoco.MjData)
    assert u.model is u.twin.model and u.data is u.twin.data
    t0 = u.data.time
    env.step(env.action_space.sample())
    assert u.data.time == pytest.approx(t0 + u.dt)  # the live data, not a copy
    env.close()


@pytest.mark.parametrize("mode", ["NextStep", "SameStep", "Disabled"])
def test_vector_env_declares_its_autoreset_mode(mode):
    from gymnasium.vector import AutoresetMode

    venv = gym.make_vec("Seamless/GuessingGame-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        autoreset_mode=mode, **FAST)
    assert venv.metadata["autoreset_mode"] == AutoresetMode(mode)
    assert isinstance(venv.metadata["autoreset_mode"], AutoresetMode)
    venv.close()
    # the class default, for wrappers that read it before an instance exists
    assert type(venv).metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
