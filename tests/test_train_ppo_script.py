"""`experiments/train_ppo.py`: the code path of `seamless-sim train-ppo`, PPO from scratch by default."""

import json

import pytest

TINY = ["--steps", "32", "--envs", "2", "--n-steps", "16", "--batch-size", "16", "--epochs", "1", "--quiet"]
FILES = {"episodes.csv", "ppo_curves.png", "ppo_game.json", "ppo_game.pt", "ppo_game.zip", "ppo_record.json",
         "ppo_state.pt"}  # fmt: skip


@pytest.mark.extras
def test_script_trains_from_scratch_unless_a_teacher_is_named(tmp_path, run_script):
    pytest.importorskip("stable_baselines3")
    res = run_script("train_ppo", *TINY, "--out", str(tmp_path / "scratch"))
    assert res.returncode == 0, res.stderr
    assert {p.name for p in (tmp_path / "scratch").iterdir()} == FILES
    record = json.loads((tmp_path / "scratch" / "ppo_record.json").read_text())
    assert record["config"]["teacher_threshold"] is None and record.get("imitation") is None
    assert record["timesteps"] == 32 and "wrote" in res.stdout
    res = run_script("train_ppo", *TINY, "--teacher-threshold", "60", "--imitation-steps", "32",
                     "--imitation-epochs", "1", "--out", str(tmp_path / "imitation"))  # fmt: skip
    assert res.returncode == 0, res.stderr
    record = json.loads((tmp_path / "imitation" / "ppo_record.json").read_text())
    assert record["config"]["teacher_threshold"] == 60 and record["imitation"]["steps"] >= 32
    assert "imitation:" in res.stdout
    # The folder holds a run: one line naming the reason, exit 2, nothing overwritten.
    before = (tmp_path / "scratch" / "ppo_game.pt").read_bytes()
    res = run_script("train_ppo", *TINY, "--out", str(tmp_path / "scratch"))
    assert res.returncode == 2 and res.stderr.startswith("train_ppo.py: error:")
    assert "already holds" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert (tmp_path / "scratch" / "ppo_game.pt").read_bytes() == before


def test_script_refuses_bad_settings_in_one_line(tmp_path, run_script):
    res = run_script("train_ppo", "--teacher-threshold", "60", "--no-imitation")
    assert res.returncode == 2 and "not allowed with" in res.stderr
    pytest.importorskip("stable_baselines3")  # the command checks for it before the settings
    res = run_script("train_ppo", *TINY, "--batch-size", "7", "--out", str(tmp_path / "bad"))
    assert res.returncode == 2 and "multiple of batch_size" in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and not (tmp_path / "bad").exists()
