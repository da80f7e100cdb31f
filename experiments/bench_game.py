"""Speed of the guessing game: real-time factor of one env on one core, and of vector envs on all cores.

Prints game seconds simulated per wall second (the real-time factor) for ``Seamless/GuessingGame-v0``
with the full perception pipeline (face images through the CNN) and with FER scores given directly, a
breakdown of one 100 ms tick (physics, person, perception), and episodes/second of ``envs.rollout.run_episodes``
with 1 worker and with one per core (the ratio is the vector-env scaling). Results go to --out as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path


def time_env(face_images: bool, game_seconds: float, seed: int) -> dict[str, float]:
    """Real-time factor of one env under a fixed action pattern (hover A/B alternately, no release)."""
    import gymnasium as gym

    import envs  # noqa: F401

    env = gym.make("Seamless/GuessingGame-v0", face_images=face_images)
    env.reset(seed=seed)
    env.step(0)  # warm up (torch, caches)
    u = env.unwrapped
    n_steps = int(game_seconds / u.config.decision_period)
    parts = {"physics": 0.0, "person": 0.0, "perception": 0.0}
    twin_step, person_step, push = u.twin.step, u.person.step, u.estimator.push

    def timed(key, fn):
        def wrapper(*a, **k):
            t0 = time.perf_counter()
            out = fn(*a, **k)
            parts[key] += time.perf_counter() - t0
            return out

        return wrapper

    u.twin.step, u.person.step, u.estimator.push = timed("physics", twin_step), timed("person", person_step), \
        timed("perception", push)  # fmt: skip
    t0 = time.perf_counter()
    for i in range(n_steps):
        env.step((i // 12) % 2)  # 6 s over each box
    wall = time.perf_counter() - t0
    env.close()
    ticks = n_steps * round(u.config.decision_period / 0.1)
    out = {"real_time_factor": n_steps * u.config.decision_period / wall, "wall_s": wall}
    for k, v in parts.items():
        out[f"{k}_ms_per_tick"] = 1e3 * v / ticks
    out["other_ms_per_tick"] = 1e3 * wall / ticks - sum(out[f"{k}_ms_per_tick"] for k in parts)
    return out


def time_rollouts(n_episodes: int, workers: int, face_images: bool, seed: int) -> dict[str, float]:
    from envs.rollout import EpisodeSpec, run_episodes

    specs = [EpisodeSpec(seed=seed + i, env_kwargs={"face_images": face_images}) for i in range(n_episodes)]
    mode = "serial" if workers == 1 else "async"
    t0 = time.perf_counter()
    res = run_episodes(specs, workers=workers, mode=mode, progress=False)
    wall = time.perf_counter() - t0
    game = sum(r.game_time for r in res)
    return {"episodes_per_s": n_episodes / wall, "real_time_factor": game / wall, "wall_s": wall}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--game-seconds", type=float, default=60.0, help="game time per single-env measurement")
    parser.add_argument("--episodes", type=int, default=8, help="episodes per rollout measurement")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "bench_game.json")
    args = parser.parse_args()
    import torch

    torch.set_num_threads(1)
    cores = os.cpu_count() or 1
    res: dict[str, object] = {"cores": cores}
    for face_images in (True, False):
        key = "cnn" if face_images else "scores"
        r = time_env(face_images, args.game_seconds, args.seed)
        res[f"single_env_{key}"] = r
        print(f"one env, one core, {'face images + CNN' if face_images else 'FER scores given   '}: "
              f"x{r['real_time_factor']:.1f} real time  (per 100 ms tick: physics {r['physics_ms_per_tick']:.2f} ms, "
              f"person {r['person_ms_per_tick']:.2f} ms, perception {r['perception_ms_per_tick']:.2f} ms, "
              f"other {r['other_ms_per_tick']:.2f} ms)")  # fmt: skip
    one = time_rollouts(args.episodes, 1, True, args.seed)
    many = time_rollouts(args.episodes, cores, True, args.seed)
    res["rollouts_1_worker"], res[f"rollouts_{cores}_workers"] = one, many
    res["vector_scaling"] = many["episodes_per_s"] / one["episodes_per_s"]
    print(f"rollouts of {args.episodes} episodes: 1 worker {one['episodes_per_s']:.3f} ep/s "
          f"(x{one['real_time_factor']:.1f}), {cores} workers {many['episodes_per_s']:.3f} ep/s "
          f"(x{many['real_time_factor']:.1f}); scaling {res['vector_scaling']:.2f}")  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
