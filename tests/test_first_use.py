"""A new user's first steps: shipped hover poses, a light first ``gym.make``, the ``module:`` env id, train-ppo."""

import json
import subprocess
import sys

import numpy as np
import pytest

from seamless_sim import kinematics, model, motions, robot


@pytest.mark.smoke
def test_shipped_hover_poses_equal_a_fresh_ik_solution():
    shipped = motions._shipped_hover_poses(motions.HOVER_CLEARANCE)
    assert shipped is not None, "hover_poses.json is stale: run `python -m seamless_sim.motions --write`"
    solved = motions._solve_hover_poses(motions.HOVER_CLEARANCE)
    assert set(shipped) == set(solved) == {"start", "A", "B"}
    for key in solved:
        np.testing.assert_allclose(shipped[key], solved[key], atol=1e-5, err_msg=key)
    assert motions.hover_poses()["A"] is motions.hover_poses()["A"]  # cached, read-only
    assert not motions.hover_poses()["A"].flags.writeable


def _ball_position(pose: np.ndarray) -> np.ndarray:
    q = np.array([pose[robot.JOINT_NAMES.index(n)] for n in robot.arm_joint_names("left")])
    T = kinematics.fk_robot("left", q)  # the hand tip; the ball sits GRASP_OFFSET behind it along the hand axis
    return T[:3, 3] - T[:3, 0] * model.GRASP_OFFSET


def test_other_clearances_are_solved_and_hold_the_ball_higher():
    low, high = motions.hover_poses(), motions.hover_poses(0.15)
    assert motions._shipped_hover_poses(0.15) is None  # not shipped: solved by IK
    for key in ("A", "B"):
        assert not np.allclose(low[key], high[key])
        # The ball is over the box, at the asked height above its rim (within the IK network's accuracy).
        for clearance, pose in ((motions.HOVER_CLEARANCE, low[key]), (0.15, high[key])):
            ball = _ball_position(pose)
            z = model.TABLE_TOP + model.BOX_HEIGHT + clearance + model.BALL_RADIUS
            box = model.BOXES[f"box_{key.lower()}"]
            assert np.linalg.norm(ball - [*box, z]) < 0.02, (key, clearance, ball)


def test_a_stale_or_damaged_file_is_not_used(tmp_path):
    doc = json.loads(motions.HOVER_POSES_JSON.read_text())
    assert motions._shipped_hover_poses(motions.HOVER_CLEARANCE, motions.HOVER_POSES_JSON) is not None
    stale = dict(doc, inputs=dict(doc["inputs"], ik_weights_sha256="0" * 64))  # other IK weights
    (tmp_path / "stale.json").write_text(json.dumps(stale))
    assert motions._shipped_hover_poses(motions.HOVER_CLEARANCE, tmp_path / "stale.json") is None
    short = dict(doc, poses=dict(doc["poses"], A=doc["poses"]["A"][:-1]))
    (tmp_path / "short.json").write_text(json.dumps(short))
    assert motions._shipped_hover_poses(motions.HOVER_CLEARANCE, tmp_path / "short.json") is None
    (tmp_path / "cut.json").write_text(motions.HOVER_POSES_JSON.read_text()[:100])
    assert motions._shipped_hover_poses(motions.HOVER_CLEARANCE, tmp_path / "cut.json") is None


def test_motions_check_tool(tmp_path, capsys):
    assert motions.main(["--check"]) == 0
    assert motions.main(["--write", "--out", str(tmp_path / "p.json")]) == 0
    assert json.loads((tmp_path / "p.json").read_text())["poses"] == json.loads(motions.HOVER_POSES_JSON.read_text())["poses"]
    (tmp_path / "p.json").write_text("{}")
    assert motions.main(["--check", "--out", str(tmp_path / "p.json")]) == 1


_FIRST_USE = """
import sys, time
t0 = time.perf_counter()
import gymnasium as gym
t1 = time.perf_counter()
env = gym.make("envs:Seamless/GuessingGame-v0", face_images=False)
t2 = time.perf_counter()
env.reset(seed=0)
env.step(0)
env.close()
print("torch" in sys.modules, f"{t2 - t1:.3f}")
"""


@pytest.mark.smoke
def test_first_gym_make_needs_no_import_and_no_torch(tmp_path):
    """``gym.make("envs:ID")`` imports the package itself; a scores-only game never imports torch."""
    res = subprocess.run([sys.executable, "-c", _FIRST_USE], cwd=tmp_path, capture_output=True, text=True,
                         timeout=300)  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    torch_imported, seconds = res.stdout.split()
    assert torch_imported == "False", res.stdout
    print("first gym.make (imports included):", seconds, "s")


@pytest.mark.smoke
@pytest.mark.extras
def test_train_ppo_command_runs_briefly(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from seamless_sim import cli

    out = tmp_path / "ppo"
    argv = ["train-ppo", "--steps", "64", "--envs", "2", "--n-steps", "32", "--batch-size", "32",
            "--imitation-steps", "64", "--imitation-epochs", "1", "--checkpoint-every", "64", "--quiet",
            "--out", str(out)]  # fmt: skip
    assert cli.main(argv) == 0
    record = json.loads((out / "ppo_record.json").read_text())
    assert record["timesteps"] >= 64 and record["config"]["teacher_threshold"] == 60.0
    assert record["imitation"]["steps"] == 64
    assert (out / "ppo_game.json").is_file() and (out / "imitation.json").is_file()
    printed = capsys.readouterr().out
    assert f"--policy ppo:{out / 'ppo_game.json'}" in printed
    # The printed command plays the policy (the safe format: no pickle).
    assert cli.main(["rollout", "--policy", f"ppo:{out / 'ppo_game.json'}", "--episodes", "1", "--mode", "serial",
                     "--face-scores", "--quiet", "--out", str(tmp_path / "eval")]) == 0  # fmt: skip
    assert cli.main(argv) == 2  # the folder holds a run: refused with one line, not overwritten


# The smoke subset (`pytest -m smoke`, run by `make test-min` on the lowest allowed dependency versions): both
# envs, the demo, perceive on a real recording, rollout.
DATA = __import__("pathlib").Path(__file__).parent / "data"


@pytest.mark.smoke
@pytest.mark.parametrize("env_id", ["Seamless/GuessingGame-v0", "Seamless/GuessingGameJoint-v0"])
def test_smoke_both_envs(env_id):
    """Each env passes Gymnasium's checker (headless: no render check) and plays steps; v0 reads faces by CNN."""
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env

    import envs  # noqa: F401

    env = gym.make(env_id)  # default settings: GuessingGame-v0 reads face images with the shipped CNN
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    for _ in range(3):
        action = 0 if env_id.endswith("Game-v0") else np.zeros(env.action_space.shape, env.action_space.dtype)
        obs, reward, terminated, truncated, info = env.step(action)
        assert np.isfinite(reward) and env.observation_space.contains(obs)
    env.close()


@pytest.mark.smoke
@pytest.mark.render
def test_smoke_demo_writes_a_video_and_a_valid_replay(tmp_path, capsys):
    from seamless_sim import cli, replay

    assert cli.main(["demo", "--face-scores", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    files = [__import__("pathlib").Path(f) for f in summary["files"]]
    assert {f.suffix for f in files} == {".mp4", ".rrd"} and all(f.stat().st_size > 1000 for f in files)
    rrd = next(f for f in files if f.suffix == ".rrd")
    ok, out = replay.verify_recording(rrd)  # `rerun rrd verify` of the installed rerun-sdk
    assert ok, out


@pytest.mark.smoke
def test_smoke_perceive_a_real_kinect_recording(tmp_path, capsys):
    from seamless_sim import cli

    out = tmp_path / "timeline.json"
    assert cli.main(["perceive", str(DATA / "kinect_csv" / "Ges01_wavehand.csv"), "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert len(doc["t"]) == len(doc["p_positive"]) == 52  # 5.17 s of skeleton in 100 ms steps
    assert all(0.0 <= p <= 1.0 for p in doc["p_positive"])
    assert "-> mood " in capsys.readouterr().out


@pytest.mark.smoke
def test_smoke_rollout(tmp_path, capsys):
    from seamless_sim import cli

    argv = ["rollout", "--episodes", "2", "--mode", "serial", "--face-scores", "--quiet", "--out", str(tmp_path)]
    assert cli.main(argv) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["episodes"] == 2


def test_robot_urdf_has_our_joint_names_and_kinematics():
    u = robot.urdf()
    assert set(u.actuated_joint_names) == set(robot.JOINT_NAMES)
    rng = np.random.default_rng(3)
    q = {name: 0.0 for name in robot.JOINT_NAMES}
    q_left = rng.uniform(robot.arm_limits("left")[:, 0], robot.arm_limits("left")[:, 1])
    q.update(zip(robot.arm_joint_names("left"), q_left))
    u.update_cfg(q)
    T_urdf = u.get_transform("left_hand", "world")
    T_fk = robot.transform_base_to_robot("left") @ kinematics.fk("left", q_left)
    np.testing.assert_allclose(T_urdf[:3, 3], T_fk[:3, 3], atol=1e-6)


def _readme_python_blocks() -> list[str]:
    import re

    from seamless_sim import assets

    text = (assets.REPO_ROOT / "README.md").read_text()
    return [__import__("textwrap").dedent(b) for b in re.findall(r"```python\n(.*?)```", text, flags=re.S)]


def test_readme_python_runs_as_printed(tmp_path):
    """The README's quickstart episode and its check_env line run unchanged, outside the repository."""
    blocks = _readme_python_blocks()
    quickstart = next(b for b in blocks if "env.reset(seed=1)" in b)
    checker = next(b for b in blocks if "check_env(" in b)
    code = quickstart + "\n" + checker + "\nprint('README OK')\n"
    res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stdout.strip().endswith("README OK")
    preferred, outcome, _ = res.stdout.splitlines()[0].split()
    assert preferred in "AB" and outcome in ("A", "B", "None")
