"""Smoke run of an installed seamless-sim wheel, from a directory outside the repository.

``tests/test_packaging.py`` runs this file with the temporary venv's python, in an empty working directory.
It checks that every package comes from that venv (not from the checkout), makes both environments, and
runs the commands a new user runs first.
"""

import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import envs
import perception
import seamless_assets
import seamless_sim
from seamless_sim import cli

prefix = Path(sys.prefix).resolve()
for module in (envs, perception, seamless_assets, seamless_sim):
    where = Path(module.__file__).resolve()
    assert where.is_relative_to(prefix), f"{module.__name__} imported from {where}, not from the venv {prefix}"
print("packages from", prefix)

for env_id, action in (("Seamless/GuessingGame-v0", 0), ("Seamless/GuessingGameJoint-v0", np.zeros(15, np.float32))):
    env = gym.make(env_id, face_images=False)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(action)
    assert np.isfinite(reward), reward
    env.close()
    print("made and stepped", env_id)

out = Path("out")
assert cli.main(["rollout", "--episodes", "1", "--mode", "serial", "--face-scores", "--quiet", "--out", str(out / "rollout")]) == 0
assert json.loads((out / "rollout" / "summary.json").read_text())["episodes"] == 1
assert cli.main(["perceive", "--synthetic", "positive", "--duration", "3", "--json", str(out / "perceive.json")]) == 0
assert cli.main(["evolve", "--mood", "positive", "--population", "4", "--generations", "1", "--panel", "1",
                 "--no-progress", "--out", str(out / "evolve")]) == 0  # fmt: skip
assert (out / "evolve" / "gestures.json").is_file()
assert cli.main(["demo", "--face-scores", "--out", str(out / "demo")]) == 0
assert (out / "demo" / "summary.json").is_file()
print("wheel smoke test passed")
