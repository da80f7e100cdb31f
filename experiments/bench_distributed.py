"""Cost of the Ray backend: per-episode overhead against the local AsyncVectorEnv pool, measured in one run.

Plays the same episode specs serially (one env), on ``AsyncVectorEnv`` with ``--workers`` processes, and as Ray
tasks on a local cluster of ``--workers`` CPUs (timed with the cluster start, and again on the warm cluster),
checks that every mode gives the same results, and prints episodes/s, the ratios and the Ray overhead per
episode. Also reports the bytes each task ships (pickled spec out, result record back). Results go to --out as
JSON and Markdown.
"""

from __future__ import annotations

import argparse
import os
import pickle
import platform
import sys
import time
from dataclasses import asdict
from pathlib import Path

from seamless_sim.scripting import write_results

DEFAULT_OUT = Path(__file__).resolve().parent / "results" / "bench_distributed"


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=8, help="episodes per mode")
    parser.add_argument("--workers", type=int, default=2, help="pool processes and Ray CPUs")
    parser.add_argument("--seed", type=int, default=100, help="seed of the first episode")
    parser.add_argument("--face-images", action="store_true", help="face images + CNN (default: face scores)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    if args.episodes < 1 or args.workers < 1:
        parser.error("--episodes and --workers must be >= 1")

    import ray
    from ray import cloudpickle

    from envs.distributed import run_episodes_ray
    from envs.rollout import EpisodeSpec, run_episodes
    from perception.io import write_text

    specs = [EpisodeSpec(seed=args.seed + i, env_kwargs={"face_images": args.face_images})
             for i in range(args.episodes)]  # fmt: skip
    rows: dict[str, dict[str, float]] = {}
    serial, t = _timed(lambda: run_episodes(specs, mode="serial", progress=False))
    rows["serial (1 env)"] = {"wall_s": t}
    pool, t = _timed(lambda: run_episodes(specs, workers=args.workers, mode="async", progress=False))
    rows[f"AsyncVectorEnv ({args.workers} workers)"] = {"wall_s": t}
    _, t_init = _timed(lambda: ray.init(num_cpus=args.workers, include_dashboard=False, log_to_driver=False))
    cold, t = _timed(lambda: run_episodes_ray(specs, workers=args.workers, progress=False))
    rows[f"Ray ({args.workers} CPUs), first call"] = {"wall_s": t + t_init}
    warm, t = _timed(lambda: run_episodes_ray(specs, workers=args.workers, progress=False))
    rows[f"Ray ({args.workers} CPUs), warm cluster"] = {"wall_s": t}
    ray.shutdown()
    same = all([asdict(r) for r in other] == [asdict(r) for r in serial] for other in (pool, cold, warm))
    game = sum(r.game_time for r in serial)
    t_pool = rows[f"AsyncVectorEnv ({args.workers} workers)"]["wall_s"]
    for row in rows.values():
        row["episodes_per_s"] = args.episodes / row["wall_s"]
        row["real_time_factor"] = game / row["wall_s"]
        row["vs_pool"] = t_pool / row["wall_s"]
    t_warm = rows[f"Ray ({args.workers} CPUs), warm cluster"]["wall_s"]
    doc = {
        "config": {
            "command": "experiments/bench_distributed.py " + " ".join(sys.argv[1:] if argv is None else argv),
            "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
            "python": platform.python_version(),
            "ray": ray.__version__,
            "cpus": os.cpu_count(),
        },
        "results": {
            "modes": rows,
            "identical_results": same,
            "ray_init_s": t_init,
            "ray_overhead_per_episode_s": (t_warm - t_pool) / args.episodes,
            "bytes_per_task": {
                "spec": len(cloudpickle.dumps(specs[0])),
                "result": len(pickle.dumps((0, asdict(serial[0])))),
            },
            "game_seconds": game,
        },
    }
    r = doc["results"]
    lines = [
        f"{args.episodes} episodes ({'face images + CNN' if args.face_images else 'face scores'}), "
        f"{game:.0f} s of game time; identical results in every mode: {same}",
        "",
        "| mode | wall [s] | episodes/s | x real time | vs pool |",
        "|---|---|---|---|---|",
    ]
    for name, row in rows.items():
        lines.append(f"| {name} | {row['wall_s']:.1f} | {row['episodes_per_s']:.2f} | {row['real_time_factor']:.1f} "
                     f"| {row['vs_pool']:.2f} |")  # fmt: skip
    lines += [
        "",
        f"Ray cluster start {r['ray_init_s']:.1f} s; Ray overhead per episode on the warm cluster "
        f"{r['ray_overhead_per_episode_s']:+.2f} s; a task ships {r['bytes_per_task']['spec']} B (spec) and "
        f"returns {r['bytes_per_task']['result']} B (result record).",
    ]
    print("\n".join(lines))
    args.out.mkdir(parents=True, exist_ok=True)
    write_results(args.out / "bench_distributed.json", doc, indent=2)
    write_text(args.out / "bench_distributed.md", "\n".join(lines) + "\n")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
