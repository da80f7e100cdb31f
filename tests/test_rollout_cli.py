"""``seamless-sim rollout``: each episode saved as it ends, kill -9 then --resume, Ctrl-C, bad input in one line."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from seamless_sim import cli

ARGS = ["rollout", "--episodes", "8", "--seed", "40", "--face-scores", "--mode", "sync", "--workers", "2", "--quiet"]
TIMING = ("wall_time_s", "real_time_factor")


def _default_sigint() -> None:
    # A shell starts background jobs with SIGINT ignored and children inherit that, so Python would not turn
    # SIGINT into KeyboardInterrupt (a suite run with `pytest ... &` failed the Ctrl-C test): restore it.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "seamless_sim", *ARGS, "--out", str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=_default_sigint)  # fmt: skip


def _lines(path: Path) -> int:
    return path.read_bytes().count(b"\n") if path.exists() else 0


def _wait_for_episodes(path: Path, n: int, proc: subprocess.Popen, timeout: float = 300.0) -> None:
    t0 = time.monotonic()
    while _lines(path) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout
        time.sleep(0.05)


def _summary(path: Path) -> dict:
    s = json.loads(path.read_text())
    return {k: v for k, v in s.items() if k not in TIMING}


def _run(out: Path, *extra: str) -> None:
    proc = _start(out, *extra)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    # A subprocess, like the killed and resumed runs: all three import the same code from disk.
    out = tmp_path_factory.mktemp("whole") / "run"
    _run(out)
    return out


def test_kill_9_then_resume_gives_the_uninterrupted_results(uninterrupted, tmp_path):
    rng = np.random.default_rng()
    seed = int(rng.integers(1 << 31))
    print("kill-moment seed", seed)  # STYLE: print any random seed
    delay = float(np.random.default_rng(seed).uniform(0.0, 2.0))
    out = tmp_path / "killed"
    proc = _start(out)
    _wait_for_episodes(out / "episodes.jsonl", 1, proc)
    time.sleep(delay)  # a random moment after the first episode ended
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    whole = {json.loads(line)["seed"]: line for line in (uninterrupted / "episodes.jsonl").read_text().splitlines()}
    raw = (out / "episodes.jsonl").read_text()
    saved = raw[: raw.rfind("\n") + 1].splitlines()
    assert 1 <= len(saved) <= 8
    for line in saved:  # every finished episode is on disk, exactly as the uninterrupted run has it
        assert line == whole[json.loads(line)["seed"]]
    assert not (out / "summary.json").exists() or len(saved) == 8
    _run(out, "--resume")
    assert (out / "episodes.csv").read_text() == (uninterrupted / "episodes.csv").read_text()
    assert _summary(out / "summary.json") == _summary(uninterrupted / "summary.json")


def test_ctrl_c_prints_what_was_saved_and_exits_non_zero(tmp_path):
    out = tmp_path / "int"
    proc = _start(out)
    _wait_for_episodes(out / "episodes.jsonl", 1, proc)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == cli.EXIT_INTERRUPTED
    last = err.strip().splitlines()[-1]
    assert last.startswith("seamless-sim rollout: interrupted: ") and f"episodes saved in {out}" in last, err
    assert "Traceback" not in err


def test_second_run_on_the_same_out_refuses(uninterrupted, capsys):
    before = (uninterrupted / "episodes.csv").read_text()
    assert cli.main([*ARGS, "--out", str(uninterrupted)]) == cli.EXIT_ERROR
    assert "already holds a rollout; pass --resume" in capsys.readouterr().err
    assert (uninterrupted / "episodes.csv").read_text() == before


def test_resume_with_other_settings_refuses(uninterrupted, capsys):
    args = [a if a != "40" else "41" for a in ARGS]
    assert cli.main([*args, "--out", str(uninterrupted), "--resume"]) == cli.EXIT_ERROR
    assert "--seed 40 -> 41" in capsys.readouterr().err


def test_unwritable_out_fails_before_any_episode(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    t0 = time.perf_counter()
    assert cli.main(["rollout", "--episodes", "50", "--out", str(blocker / "sub")]) == cli.EXIT_ERROR
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(blocker) in err
    assert time.perf_counter() - t0 < 20


@pytest.mark.parametrize(("argv", "match"), [
    (["rollout", "--env", "Bogus-v0"], "unknown environment 'Bogus-v0'; valid: Seamless/GuessingGame-v0"),
    (["rollout", "--policy", "nosuchmodule:act"], "cannot import module 'nosuchmodule'"),
    (["rollout", "--env", "Seamless/GuessingGameJoint-v0"], "the thesis policy chooses box A"),
    (["rollout", "--episodes", "0"], "--episodes must be >= 1"),
    (["rollout", "--processes", "2"], "it needs --mode native"),
    (["rollout", "--mode", "native", "--processes", "0"], "--processes 0"),
])  # fmt: skip
def test_bad_rollout_arguments_fail_in_one_line(tmp_path, capsys, argv, match):
    assert cli.main([*argv, "--out", str(tmp_path / "o")]) == cli.EXIT_ERROR
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1, err


def test_user_policy_from_a_module_in_the_working_directory(tmp_path, monkeypatch):
    (tmp_path / "my_policy.py").write_text(
        "calls = []\n\ndef act(obs, info):\n    calls.append(1)\n    return 2  # release at once\n"
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    assert cli.main(["rollout", "--episodes", "2", "--face-scores", "--mode", "serial", "--quiet",
                     "--policy", "my_policy:act", "--out", "o"]) == 0  # fmt: skip
    rows = (tmp_path / "o" / "episodes.csv").read_text().splitlines()
    assert len(rows) == 3 and sys.modules["my_policy"].calls
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["decision_time_mean_s"] < 1.0  # released at the first step


def test_joint_env_rollout_with_random_and_user_policies(tmp_path, monkeypatch):
    for policy in ("random", "envs.policies:RandomPolicy"):
        out = tmp_path / policy.replace(":", "_")
        assert cli.main(["rollout", "--env", "Seamless/GuessingGameJoint-v0", "--policy", policy, "--episodes", "2",
                         "--face-scores", "--mode", "sync", "--workers", "2", "--quiet", "--out", str(out)]) == 0  # fmt: skip
        assert json.loads((out / "summary.json").read_text())["episodes"] == 2


def test_sb3_model_policy(tmp_path, monkeypatch):
    import types

    class FakePPO:
        loaded: list = []

        @classmethod
        def load(cls, path, device="auto"):
            cls.loaded.append(path)
            return cls()

        def predict(self, obs, deterministic=False):
            assert deterministic and "scores" in obs
            return np.array(2), None

    monkeypatch.setitem(sys.modules, "stable_baselines3", types.SimpleNamespace(PPO=FakePPO))
    model = tmp_path / "ppo_game.zip"
    model.write_bytes(b"PK")
    out = tmp_path / "o"
    assert cli.main(["rollout", "--episodes", "2", "--face-scores", "--mode", "serial", "--quiet",
                     "--policy", f"sb3:PPO:{model}", "--trust-pickle", "--out", str(out)]) == 0  # fmt: skip
    assert FakePPO.loaded == [str(model)]  # loaded once, used for every episode
