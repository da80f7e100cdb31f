"""Smoke run of an installed seamless-sim wheel, from a directory outside the repository.

``tests/test_packaging.py`` runs this file with the temporary venv's python, in an empty working directory.
It checks that every package comes from that venv (not from the checkout), makes both environments, and
runs the commands a new user runs first.
"""

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import envs
import perception
import seamless_assets
import seamless_sim
from seamless_sim import cli

# A new user's first call, in a fresh interpreter: the "envs:" prefix registers the envs; no torch for scores.
first = ("import sys, gymnasium as gym; env = gym.make('envs:Seamless/GuessingGame-v0', face_images=False); "
         "env.reset(seed=0); env.step(0); print('torch' in sys.modules)")  # fmt: skip
res = subprocess.run([sys.executable, "-c", first], capture_output=True, text=True, check=True)
assert res.stdout.strip().splitlines()[-1] == "False", res.stdout
print("gym.make('envs:...') without importing envs first, no torch")

prefix = Path(sys.prefix).resolve()
for module in (envs, perception, seamless_assets, seamless_sim):
    where = Path(module.__file__).resolve()
    assert where.is_relative_to(prefix), f"{module.__name__} imported from {where}, not from the venv {prefix}"
print("packages from", prefix)

# GuessingGame-v0 with its defaults reads face images with the shipped CNN (weights from the package data).
JOINT_ACTION = np.zeros(15, np.float32)
for env_id, kwargs, action in (("Seamless/GuessingGame-v0", {}, 0),
                               ("Seamless/GuessingGameJoint-v0", {"face_images": False}, JOINT_ACTION)):  # fmt: skip
    env = gym.make(env_id, **kwargs)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(action)
    assert np.isfinite(reward), reward
    env.close()
    print("made and stepped", env_id)

out = Path("out")
rollout = ["rollout", "--episodes", "1", "--mode", "serial", "--face-scores", "--quiet", "--out", str(out / "rollout")]
assert cli.main(rollout) == 0
assert json.loads((out / "rollout" / "summary.json").read_text())["episodes"] == 1
perceive = ["perceive", "--synthetic", "positive", "--duration", "3", "--json", str(out / "perceive.json")]
assert cli.main(perceive) == 0
assert cli.main(["evolve", "--mood", "positive", "--population", "4", "--generations", "1", "--panel", "1",
                 "--no-progress", "--out", str(out / "evolve")]) == 0  # fmt: skip
assert (out / "evolve" / "gestures.json").is_file()
assert cli.main(["demo", "--face-scores", "--out", str(out / "demo")]) == 0
assert (out / "demo" / "summary.json").is_file()
print("wheel smoke test passed")
