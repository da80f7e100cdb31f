"""SB3 on the native vector env: the adapter's steps equal SB3's own DummyVecEnv; PPO runs on it."""

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the ids)

_ID = "Seamless/GuessingGame-v0"
_KW = {"face_images": False}


def _native(n: int, mode: str = "SameStep"):
    return gym.make_vec(_ID, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **_KW)


def _actions(t: int) -> np.ndarray:
    # Hover A/B alternately; sub-env 0 releases early so that its episode ends (and autoresets) mid-run.
    return np.array([2 if t in (14, 15, 16) else (t // 6) % 2, (t // 8) % 2])


@pytest.mark.extras
def test_adapter_equals_dummy_vec_env_across_autoresets():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import DummyVecEnv

    from envs.sb3 import make_sb3_vec_env

    ours = make_sb3_vec_env(_native(2))
    ref = DummyVecEnv([lambda: gym.make(_ID, **_KW) for _ in range(2)])
    for v in (ours, ref):
        v.seed(10)
    obs_a, obs_b = ours.reset(), ref.reset()
    ended = 0
    for t in range(50):
        for k in obs_b:
            np.testing.assert_array_equal(obs_a[k], obs_b[k], err_msg=f"step {t}: {k}")
        obs_a, rew_a, done_a, info_a = ours.step(_actions(t))
        obs_b, rew_b, done_b, info_b = ref.step(_actions(t))
        np.testing.assert_array_equal(rew_a, rew_b)
        np.testing.assert_array_equal(done_a, done_b)
        for i in np.flatnonzero(done_b):
            ended += 1
            assert info_a[i]["TimeLimit.truncated"] == info_b[i]["TimeLimit.truncated"]
            assert info_a[i]["outcome"] == info_b[i]["outcome"]
            for k, v in info_b[i]["terminal_observation"].items():
                np.testing.assert_array_equal(info_a[i]["terminal_observation"][k], v)
    assert ended >= 1  # the comparison crossed an autoreset
    ours.close()
    ref.close()


@pytest.mark.extras
def test_ppo_learns_on_the_native_vector_env():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env(_native(2))
    model = PPO("MultiInputPolicy", venv, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=32)
    assert model.num_timesteps == 32
    venv.close()


def test_adapter_needs_same_step_autoreset():
    pytest.importorskip("stable_baselines3")
    from envs.sb3 import make_sb3_vec_env

    venv = _native(1, mode="NextStep")
    with pytest.raises(ValueError, match="SameStep"):
        make_sb3_vec_env(venv)
    venv.close()


def test_unbatch_infos_respects_masks():
    from envs.sb3 import unbatch_infos

    infos = {"a": np.array([1, 0]), "_a": np.array([True, False]), "d": {"x": np.array([5, 6])}}
    assert unbatch_infos(infos, 2) == [{"a": 1, "d": {"x": 5}}, {"d": {"x": 6}}]
