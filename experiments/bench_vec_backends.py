"""Which vector env to train with: env-steps/s of the game under SB3's and Gymnasium's vector envs, one run.

Times ``Seamless/GuessingGame-v0`` with ``--envs`` copies under SB3's ``DummyVecEnv`` and ``SubprocVecEnv``,
Gymnasium's ``SyncVectorEnv`` and ``AsyncVectorEnv``, and the native vector env (``gym.make_vec(...,
vectorization_mode="vector_entry_point")``, through ``envs.sb3.make_sb3_vec_env`` for SB3), with face images
through the CNN and with face scores given. Same action pattern everywhere (hover over A and B alternately);
the build and the first steps are not timed. Prints a table with each backend's ratio to ``DummyVecEnv`` and
writes JSON + Markdown to --out.
"""

from __future__ import annotations

import argparse
import functools
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from seamless_sim.scripting import write_results

DEFAULT_OUT = Path(__file__).resolve().parent / "results" / "bench_vec_backends"
_ID = "Seamless/GuessingGame-v0"


def _sb3(kind: str, n: int, kwargs: dict):
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    import envs  # noqa: F401
    from envs.sb3 import make_sb3_vec_env

    if kind == "native":
        venv = gym.make_vec(_ID, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode="SameStep",
                            **kwargs)  # fmt: skip
        return make_sb3_vec_env(venv)
    cls = DummyVecEnv if kind == "dummy" else SubprocVecEnv
    return cls([functools.partial(_single, kwargs) for _ in range(n)])


def _single(kwargs: dict):
    import gymnasium as gym

    import envs  # noqa: F401  (a SubprocVecEnv worker starts without the registrations)

    return gym.make(_ID, **kwargs)


def _gym(kind: str, n: int, kwargs: dict):
    import gymnasium as gym

    import envs  # noqa: F401

    return gym.make_vec(_ID, num_envs=n, vectorization_mode=kind, **kwargs)


def time_backend(make, api: str, n: int, steps: int, warmup: int = 2) -> float:
    """Env-steps per second (sub-env steps summed) of ``steps`` vector steps after ``warmup`` untimed ones."""
    venv = make()
    try:
        if api == "sb3":
            venv.seed(0)
            venv.reset()
        else:
            venv.reset(seed=0)
        t0 = 0.0
        for t in range(warmup + steps):
            if t == warmup:
                t0 = time.perf_counter()
            actions = np.full(n, (t // 12) % 2)
            venv.step(actions)
        return n * steps / (time.perf_counter() - t0)
    finally:
        venv.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--envs", type=int, default=2, help="sub-environments (processes for the Subproc/Async ones)")
    parser.add_argument("--steps", type=int, default=40, help="timed vector steps per backend")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    if args.envs < 1 or args.steps < 1:
        parser.error("--envs and --steps must be >= 1")
    from perception.io import write_text

    backends = [
        ("SB3 DummyVecEnv", "sb3", "dummy"),
        ("SB3 SubprocVecEnv", "sb3", "subproc"),
        ("Gymnasium SyncVectorEnv", "gym", "sync"),
        ("Gymnasium AsyncVectorEnv", "gym", "async"),
        ("native vector env (SB3 adapter)", "sb3", "native"),
    ]
    rows: dict[str, dict[str, float]] = {}
    for faces in (True, False):
        kwargs = {"face_images": faces}
        label = "face images + CNN" if faces else "face scores"
        for name, api, kind in backends:
            build = _sb3 if api == "sb3" else _gym
            rate = time_backend(lambda: build(kind, args.envs, kwargs), api, args.envs, args.steps)
            rows[f"{name} | {label}"] = {"env_steps_per_s": rate}
            print(f"{name:<34} {label:<18} {rate:7.1f} env-steps/s", flush=True)
    for key, row in rows.items():
        ref = rows[f"SB3 DummyVecEnv | {key.split(' | ')[1]}"]["env_steps_per_s"]
        row["vs_dummy"] = row["env_steps_per_s"] / ref
    lines = [f"{args.envs} sub-envs, {args.steps} timed vector steps each (0.5 s of game per env step)", "",
             "| backend | faces | env-steps/s | vs DummyVecEnv |", "|---|---|---|---|"]  # fmt: skip
    for key, row in rows.items():
        name, label = key.split(" | ")
        lines.append(f"| {name} | {label} | {row['env_steps_per_s']:.1f} | {row['vs_dummy']:.2f} |")
    print("\n".join(lines))
    doc = {
        "config": {
            "command": "experiments/bench_vec_backends.py " + " ".join(sys.argv[1:] if argv is None else argv),
            "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
            "python": platform.python_version(),
            "cpus": os.cpu_count(),
        },
        "results": rows,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    write_results(args.out / "bench_vec_backends.json", doc, indent=2)
    write_text(args.out / "bench_vec_backends.md", "\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
