"""SB3 on the native vector env: the adapter's steps equal SB3's own DummyVecEnv; PPO runs on it."""

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the ids)

_ID = "Seamless/GuessingGame-v0"
_KW = {"face_images": False}


def _native(n: int, mode: str = "SameStep", n_workers: int = 1):
    return gym.make_vec(_ID, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode,
                        n_workers=n_workers, **_KW)  # fmt: skip


def _actions(t: int) -> np.ndarray:
    # Hover A/B alternately; sub-env 0 releases early so that its episode ends (and autoresets) mid-run.
    return np.array([2 if t in (14, 15, 16) else (t // 6) % 2, (t // 8) % 2])


@pytest.mark.extras
@pytest.mark.parametrize("n_workers", [1, 2])
def test_adapter_equals_dummy_vec_env_across_autoresets(n_workers):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import DummyVecEnv

    from envs.sb3 import make_sb3_vec_env

    ours = make_sb3_vec_env(_native(2, n_workers=n_workers))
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


@pytest.mark.extras
def test_train_ppo_writes_policy_log_and_resumes(tmp_path, capsys, monkeypatch):
    pytest.importorskip("stable_baselines3")
    import csv

    from envs import training
    from envs.training import FINAL_MODEL, FINAL_POLICY, PPOConfig, train_ppo
    from seamless_sim import cli
    from seamless_sim.errors import InvalidInputError

    config = PPOConfig(total_steps=96, n_envs=2, n_steps=16, batch_size=16, n_epochs=1, checkpoint_every=32)
    out = tmp_path / "ppo"
    record = train_ppo(config, out, progress=False)
    assert record["timesteps"] == 96
    assert (out / "ppo_curves.png").stat().st_size > 5_000
    with pytest.raises(InvalidInputError, match="already holds"):
        train_ppo(config, out, progress=False)
    longer = PPOConfig(**{**config.__dict__, "total_steps": 128})
    with pytest.raises(InvalidInputError, match="other settings"):
        train_ppo(longer, out, resume=True, progress=False)
    # Interrupted at 64 steps (after the resume point there), then resumed to the end.
    part = tmp_path / "part"
    real = training._callback

    def interrupting(*args):
        cb = real(*args)
        step = cb._on_step

        def on_step():
            go_on = step()
            if cb.num_timesteps >= 64:
                raise KeyboardInterrupt
            return go_on

        cb._on_step = on_step
        return cb

    monkeypatch.setattr(training, "_callback", interrupting)
    with pytest.raises(KeyboardInterrupt):
        train_ppo(config, part, progress=False)
    monkeypatch.setattr(training, "_callback", real)
    assert not (part / FINAL_MODEL).exists()
    # Resumed on games in 2 worker processes: the same games, so not another setting.
    assert train_ppo(config, part, resume=True, progress=False, env_workers=2)["timesteps"] == 96
    with open(part / "episodes.csv", newline="") as fh:
        assert all(int(r["timesteps"]) <= 96 for r in csv.DictReader(fh))
    with open(out / "episodes.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert all(r["success"] in ("0", "1") for r in rows)
    # The trained policy plays through the rollout plug-in: the safe file and SB3's own zip (trusted) alike.
    assert cli.main(["rollout", "--episodes", "2", "--face-scores", "--mode", "serial", "--quiet",
                     "--policy", f"ppo:{out / FINAL_POLICY}", "--out", str(tmp_path / "roll")]) == 0  # fmt: skip
    assert "2 episodes, policy ppo:" in capsys.readouterr().out
    assert cli.main(["rollout", "--episodes", "2", "--face-scores", "--mode", "serial", "--quiet", "--trust-pickle",
                     "--policy", f"sb3:PPO:{out / FINAL_MODEL}", "--out", str(tmp_path / "roll_zip")]) == 0  # fmt: skip
    assert "2 episodes, policy sb3:PPO" in capsys.readouterr().out
    safe, pickled = ((tmp_path / d / "episodes.csv").read_text().splitlines() for d in ("roll", "roll_zip"))
    assert safe == pickled  # the same episodes
    # Two batches of forked workers after the policy ran in this process (they hung with torch's default threads).
    import subprocess
    import sys

    code = ("from envs.rollout import EpisodeSpec, run_episodes\n"
            f"specs = [EpisodeSpec(seed=s, policy='sb3:PPO:{out / FINAL_MODEL}', env_kwargs={{'face_images': False}}, "
            "policy_kwargs={'trust_pickle': True})"
            " for s in (1, 2)]\n"
            "for _ in range(2):\n"
            "    print([r.n_steps > 0 for r in run_episodes(specs, workers=2, mode='async', progress=False)])\n")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split("\n")[:2] == ["[True, True]", "[True, True]"]


def test_teacher_returns_to_go_on_a_hand_built_game():
    from envs.training import PPOConfig, _teacher_steps

    class Venv:  # two games: game 0 ends at its 2nd step (reward 1), game 1 runs on (0.1 per step)
        t = 0

        def _obs(self):
            z = np.zeros((2, 1))
            return {"time": z + self.t, "scores": np.zeros((2, 2)), "hover": np.array([2, 2]), "dwell": z}

        def reset(self):
            return self._obs()

        def step(self, act):
            self.t += 1
            done = np.array([self.t == 2, False])
            rew = np.array([1.0 if self.t == 2 else 0.0, 0.1])
            infos = [{"outcome": "A", "preferred_box": "A", "decision_time": 1.0} if d else {} for d in done]
            return self._obs(), rew, done, infos

    cfg = PPOConfig(n_envs=2, teacher_threshold=80.0, imitation_steps=6, gamma=0.5, n_steps=64, batch_size=64)
    data = _teacher_steps(cfg, Venv(), progress=False)
    ret = data["returns"].reshape(3, 2)
    np.testing.assert_allclose(ret[:, 0], [0.5, 1.0, 0.0])  # game 0: 0 + 0.5 * 1, then 1, then a new game
    assert data["known"].reshape(3, 2)[:, 0].tolist() == [True, True, False]  # the new game has not ended
    assert not data["known"].reshape(3, 2)[:, 1].any()  # game 1 never ends: no return targets
    assert data["episodes"] == 1 and data["success_rate"] == 1.0
    assert data["actions"].tolist() == [0, 0, 0, 0, 0, 0]  # the thesis rule's first box, A


@pytest.mark.extras
def test_imitation_copies_the_teacher_and_ppo_resumes_after_it(tmp_path):
    pytest.importorskip("stable_baselines3")
    from envs.training import PPOConfig, train_ppo

    config = PPOConfig(total_steps=32, n_envs=2, n_steps=16, batch_size=32, n_epochs=1, checkpoint_every=32,
                       teacher_threshold=40.0, imitation_steps=240, imitation_epochs=15)  # fmt: skip
    record = train_ppo(config, tmp_path / "bc", progress=False)
    im = record["imitation"]
    assert im["steps"] == 240 and im["teacher_episodes"] >= 2
    # Most teacher actions are "stay" / "switch": chance agreement is about 0.5; imitation must do far better.
    assert im["agreement"] > 0.8, im
    assert record["timesteps"] == 32 and (tmp_path / "bc" / "imitation.zip").is_file()


@pytest.mark.extras
def test_game_features_add_the_hovered_and_the_other_score():
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3.common.preprocessing import preprocess_obs

    from envs.training import GameFeatures

    env = gym.make(_ID, **_KW)
    space = env.observation_space
    extractor = GameFeatures(space)
    obs = {k: torch.as_tensor(np.stack([space[k].sample()] * 3)) for k in space}
    obs["hover"] = torch.tensor([[0], [1], [2]])  # over A, over B, over no box (the buffer's unit axis)
    obs["scores"] = torch.tensor([[30.0, -30.0], [30.0, -30.0], [30.0, -30.0]])
    feats = extractor(preprocess_obs(obs, space))
    assert feats.shape == (3, extractor.features_dim)
    np.testing.assert_allclose(feats[:, -2:].numpy(), [[0.3, -0.3], [-0.3, 0.3], [0.0, 0.0]], atol=1e-6)
    env.close()
