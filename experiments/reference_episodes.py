"""Reference episodes of both envs and the native vector env, as digests: a refactor must leave them bit-identical.

Sixteen seeded runs (the thesis policy and random actions; face CNN, FER scores and no face; full observations
and hovered scoring; the joint-target env; the vector env with per-game and batched face CNN calls, NextStep and
SameStep autoreset). Every observation, action, reward, flag and info value is written canonically (floats as
their hex form) and hashed. ``--write`` records the digests, ``--check`` compares with the record and exits 1 on
a difference. The digests hold for one set of library versions and one CPU kind: record them again after an
upgrade (before the refactor being checked).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import envs
from envs.policies import ThesisPolicy

RESULTS = Path(__file__).parent / "results" / "reference_episodes.json"
_GAME, _JOINT = "Seamless/GuessingGame-v0", "Seamless/GuessingGameJoint-v0"


def canon(x: Any) -> Any:
    """A JSON-able copy of ``x`` in which every float is its exact hex form."""
    if isinstance(x, dict):
        return {str(k): canon(v) for k, v in sorted(x.items(), key=lambda kv: str(kv[0]))}
    if isinstance(x, (list, tuple)):
        return [canon(v) for v in x]
    if isinstance(x, np.ndarray):
        return {"dtype": str(x.dtype), "shape": list(x.shape), "v": canon(x.tolist())}
    if isinstance(x, (float, np.floating)):
        return float(x).hex()
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if x is None or isinstance(x, str):
        return x
    return repr(x)


def _thesis(env: gym.Env, seed: int) -> Callable[[Any, Any], Any]:
    return ThesisPolicy()


def _random(env: gym.Env, seed: int) -> Callable[[Any, Any], Any]:
    env.action_space.seed(seed)
    return lambda obs, info: env.action_space.sample()


def single(env_id: str, seeds: list[int], policy: Callable, max_steps: int = 10**6, **kw: Any) -> dict[str, Any]:
    """Canonical records of one env's episodes, one per seed."""
    env = gym.make(env_id, **kw)
    out = {}
    for s in seeds:
        obs, info = env.reset(seed=s)
        rec: list[Any] = [[obs, info]]
        act = policy(env, s)
        for _ in range(max_steps):
            a = act(obs, info)
            obs, r, te, tr, info = env.step(a)
            rec.append([a, obs, r, te, tr, info])
            if te or tr:
                break
        out[f"seed{s}"] = canon(rec)
    env.close()
    return out


def vector(env_id: str, n: int, steps: int, seed: int, **kw: Any) -> Any:
    """A canonical record of ``steps`` steps of the native vector env (thesis policy or random joint targets)."""
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    obs, info = venv.reset(seed=seed)
    rec: list[Any] = [[obs, info]]
    venv.action_space.seed(seed)
    policies = [ThesisPolicy() for _ in range(n)]
    for _ in range(steps):
        if env_id == _JOINT:
            a = venv.action_space.sample()
        else:
            a = np.array([policies[i]({k: v[i] for k, v in obs.items()}) for i in range(n)])
        obs, r, te, tr, info = venv.step(a)
        rec.append([a, obs, r, te, tr, info])
    venv.close()
    return canon(rec)


def runs() -> dict[str, Any]:
    """Every reference run, by name."""
    out: dict[str, Any] = {}
    for name, rec in (
        ("v0", single(_GAME, [0, 1, 2], _thesis)),
        ("v0_scores", single(_GAME, [3, 4], _thesis, face_images=False)),
        ("v0_full_hovered", single(_GAME, [5], _thesis, obs_mode="full", config=envs.GameConfig(scoring="hovered"),
                                   face_stride=1)),
        ("v0_noface", single(_GAME, [6], _thesis, use_face=False)),
        ("v0_random", single(_GAME, [7, 8], _random)),
        ("joint", single(_JOINT, [0, 1], _random, max_steps=80)),
        ("joint_scores", single(_JOINT, [2], _random, max_steps=60, face_images=False)),
    ):  # fmt: skip
        out.update({f"{name}/{k}": v for k, v in rec.items()})
    out["vec_per_env"] = vector(_GAME, 3, 70, 10)
    out["vec_batched"] = vector(_GAME, 3, 70, 20, face_batching="batched")
    out["vec_same_step"] = vector(_GAME, 2, 60, 30, autoreset_mode="SameStep", face_images=False)
    out["vec_joint"] = vector(_JOINT, 2, 40, 40)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="record the digests")
    mode.add_argument("--check", action="store_true", help="compare with the record (exit 1 on a difference)")
    parser.add_argument("--out", type=Path, default=RESULTS, help="digest file (default: %(default)s)")
    args = parser.parse_args()
    digests = {k: hashlib.sha256(json.dumps(v, sort_keys=True).encode()).hexdigest() for k, v in runs().items()}
    if args.write:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(digests, indent=1, sort_keys=True) + "\n")
        print(f"wrote {len(digests)} digests to {args.out}")
        return 0
    want = json.loads(args.out.read_text())
    bad = sorted(k for k in set(want) | set(digests) if want.get(k) != digests.get(k))
    for k in sorted(digests):
        print(f"{'same' if k not in bad else 'DIFFERENT'}  {k}")
    print(f"{len(digests) - len(bad)} of {len(digests)} reference runs bit-identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
