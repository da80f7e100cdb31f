"""Stress test: many random-action episodes of every registered env; count NaNs, exceptions and blow-ups.

Each episode samples its actions from the (seeded) action space: the high-level env gets random boxes and
releases, the joint-level env random joint targets every 100 ms (arms flailing into the table, boxes and each
other). Every observation and reward is checked for finiteness; MuJoCo instabilities surface as
``seamless_sim.twin.SimulationError``. Prints and saves the counts.
"""

from __future__ import annotations

import argparse
import json
import time
import traceback
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import envs  # noqa: F401

ENV_IDS = ("Seamless/GuessingGame-v0", "Seamless/GuessingGameJoint-v0")


def _finite(obs: dict) -> bool:
    return all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in obs.values())


def run(env_id: str, episodes: int, seed: int, max_steps: int) -> dict:
    env = gym.make(env_id, face_images=False)
    counts = {"episodes": 0, "steps": 0, "non_finite": 0, "exceptions": 0, "terminated": 0, "truncated": 0,
              "outcomes": {}}  # fmt: skip
    errors: list[str] = []
    for ep in tqdm(range(episodes), desc=env_id.split("/")[1], unit="ep"):
        env.action_space.seed(seed + ep)
        try:
            obs, info = env.reset(seed=seed + ep)
            ok = _finite(obs)
            for _ in range(max_steps):
                obs, r, term, trunc, info = env.step(env.action_space.sample())
                counts["steps"] += 1
                ok &= _finite(obs) and np.isfinite(r)
                if term or trunc:
                    break
            counts["non_finite"] += int(not ok)
            counts["terminated"] += int(term)
            counts["truncated"] += int(trunc or not term)
            counts["outcomes"][str(info["outcome"])] = counts["outcomes"].get(str(info["outcome"]), 0) + 1
        except Exception:  # noqa: BLE001  (counting them is the point)
            counts["exceptions"] += 1
            errors.append(traceback.format_exc(limit=3))
        counts["episodes"] += 1
    env.close()
    counts["first_errors"] = errors[:3]
    return counts


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=1000, help="episodes per env")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=400, help="cap on steps per episode")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "random_episodes.json")
    args = parser.parse_args()
    res = {}
    t0 = time.perf_counter()
    for env_id in ENV_IDS:
        res[env_id] = run(env_id, args.episodes, args.seed, args.max_steps)
        c = res[env_id]
        print(f"{env_id}: {c['episodes']} episodes, {c['steps']} steps, non-finite {c['non_finite']}, "
              f"exceptions {c['exceptions']}, terminated {c['terminated']}, outcomes {c['outcomes']}")  # fmt: skip
    res["wall_s"] = time.perf_counter() - t0
    res["config"] = {k: str(v) for k, v in vars(args).items()}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=2) + "\n")
    print(f"wrote {args.out} ({res['wall_s']:.0f} s)")
    return 0 if all(res[e]["exceptions"] == 0 and res[e]["non_finite"] == 0 for e in ENV_IDS) else 1


if __name__ == "__main__":
    raise SystemExit(main())
