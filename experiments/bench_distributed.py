"""Cost of the Ray backend: per-episode overhead against the local AsyncVectorEnv pool, measured in one run.

``episodes``: plays the same episode specs serially (one env), on ``AsyncVectorEnv`` with ``--workers``
processes, and as Ray tasks on a local cluster of ``--workers`` CPUs (timed with the cluster start, and again
on the warm cluster), checks that every mode gives the same results, and prints episodes/s, the ratios and the
Ray overhead per episode. Also reports the bytes each task ships (pickled spec out, result record back).

``exp1``, ``exp2``: runs Experiment I (each GA run a task) and Experiment II's synthetic part (each replicate
a task) on tiny configs with ``--mode serial``, ``--mode ray --workers 1`` and ``--mode ray --workers N``
(each a fresh interpreter), reads the task map's timings from their JSON (cluster start apart from the
tasks), checks that the results are the serial ones and prints the Ray overhead per task and the ratios.
Results go to --out as JSON and Markdown.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from seamless_sim.scripting import write_results

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results" / "bench_distributed"
PARTS = ("episodes", "exp1", "exp2")
# The sweeps' tiny configs: 4 tasks each (2 GA runs per mood; 4 replicates), a few seconds of work per task.
_SWEEPS: dict[str, dict[str, Any]] = {
    "exp1": {
        "script": "exp1_gestures.py",
        "task": "GA run",
        "args": ["--seed", "0", "--runs", "2", "--population", "3", "--generations", "2", "--panel", "2",
                 "--no-progress"],  # fmt: skip
        "json": "exp1.json",
    },
    "exp2": {
        "script": "exp2_mood.py",
        "task": "replicate",
        "args": ["--part", "synthetic", "--seed", "0", "--replicates", "4", "--positive-clips", "4",
                 "--negative-clips", "4", "--clip-seconds", "6", "--judges", "20", "--calibration-clips", "8",
                 "--noise-levels", "0", "0.02", "--drop-levels", "0", "0.1"],  # fmt: skip
        "json": "synthetic.json",
    },
}


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _sweep_results(part: str, doc: dict) -> tuple[dict, Any]:
    """(task-map stats, the results that must not depend on the mode) of a sweep's JSON."""
    if part == "exp1":
        times = ("wall_s", "s_per_simulated_gesture", "dir")
        runs = {m: [{k: v for k, v in r.items() if k not in times} for r in rs]
                for m, rs in doc["runs"].items()}  # fmt: skip
        return doc["task_map"], {"runs": runs, "summary": doc["summary"]}
    res = dict(doc["results"])
    res.pop("seconds")
    return res.pop("task_map"), res


def bench_sweep(part: str, workers: int, work: Path) -> dict[str, Any]:
    """One sweep serially, on Ray with 1 and with ``workers`` CPUs: timings, overheads, sizes, equality."""
    sweep = _SWEEPS[part]
    modes = {"serial": ["--mode", "serial"], "ray, 1 CPU": ["--mode", "ray", "--workers", "1"],
             f"ray, {workers} CPUs": ["--mode", "ray", "--workers", str(workers)]}  # fmt: skip
    rows: dict[str, dict[str, Any]] = {}
    same = True
    ref = None
    for k, (name, flags) in enumerate(modes.items()):
        out = work / f"{part}_{k}"
        cmd = [sys.executable, str(HERE / sweep["script"]), *sweep["args"], *flags, "--out", str(out)]
        if part == "exp1":
            cmd += ["--work", str(out / "runs")]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - t0
        if proc.returncode not in (0, 1):  # exp1: 1 = a tiny run misses the thesis' checks
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-2000:]}")
        stats, results = _sweep_results(part, json.loads((out / sweep["json"]).read_text()))
        ref = results if ref is None else ref
        same &= results == ref
        keep = ("cluster_start_s", "tasks_s", "cpus", "bytes")
        rows[name] = {"script_wall_s": wall, **{k: stats[k] for k in keep}}
        n = stats["tasks"]
    serial = rows["serial"]["tasks_s"]
    for row in rows.values():
        row["s_per_task"] = row["tasks_s"] / n
        row["vs_serial"] = serial / row["tasks_s"]  # > 1: faster than serial
        # CPU time per task beyond the serial run's: the Ray overhead per task (workers' imports included)
        row["overhead_per_task_s"] = (row["cpus"] * row["tasks_s"] - serial) / n
    ray = rows[f"ray, {workers} CPUs"]
    return {"config": {"script": sweep["script"], "args": sweep["args"], "tasks": n, "task": sweep["task"]},
            "modes": rows, "identical_results": same, "bytes_per_task": ray["bytes"]}  # fmt: skip


def _sweep_lines(part: str, r: dict[str, Any]) -> list[str]:
    c = r["config"]
    b = r["bytes_per_task"]
    lines = [
        "",
        f"{part} ({c['script']} {' '.join(c['args'])}): {c['tasks']} tasks of one {c['task']}; "
        f"identical results in every mode: {r['identical_results']}",
        "",
        "| mode | script wall [s] | cluster start [s] | tasks [s] | s per task | vs serial "
        "| overhead per task [CPU s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, row in r["modes"].items():
        lines.append(f"| {name} | {row['script_wall_s']:.1f} | {row['cluster_start_s']:.1f} "
                     f"| {row['tasks_s']:.1f} | {row['s_per_task']:.2f} | {row['vs_serial']:.2f} "
                     f"| {row['overhead_per_task_s']:+.2f} |")  # fmt: skip
    lines += ["", f"A task ships {b['task']} B of its own arguments (the function, {b['function']} B, and "
              f"the shared arguments, {b['common']} B, once per call) and returns up to {b['result']} B."]
    return lines


def bench_episodes(args: argparse.Namespace) -> tuple[dict[str, Any], list[str]]:
    """The episode part: serial, the local pool, Ray cold and warm on the same specs."""
    import ray
    from ray import cloudpickle

    from envs.distributed import run_episodes_ray
    from envs.rollout import EpisodeSpec, run_episodes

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
    r = {
        "modes": rows,
        "identical_results": same,
        "ray_init_s": t_init,
        "ray_overhead_per_episode_s": (t_warm - t_pool) / args.episodes,
        "bytes_per_task": {
            "spec": len(cloudpickle.dumps(specs[0])),
            "result": len(pickle.dumps((0, asdict(serial[0])))),
        },
        "game_seconds": game,
    }
    lines = [
        f"{args.episodes} episodes ({'face images + CNN' if args.face_images else 'face scores'}), "
        f"{game:.0f} s of game time; identical results in every mode: {same}",
        "",
        "| mode | wall [s] | episodes/s | x real time | vs pool |",
        "|---|---|---|---|---|",
    ]
    for name, row in rows.items():
        lines.append(f"| {name} | {row['wall_s']:.1f} | {row['episodes_per_s']:.2f} "
                     f"| {row['real_time_factor']:.1f} | {row['vs_pool']:.2f} |")  # fmt: skip
    lines += [
        "",
        f"Ray cluster start {r['ray_init_s']:.1f} s; Ray overhead per episode on the warm cluster "
        f"{r['ray_overhead_per_episode_s']:+.2f} s; a task ships {r['bytes_per_task']['spec']} B (spec) and "
        f"returns {r['bytes_per_task']['result']} B (result record).",
    ]
    return r, lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=8, help="episodes per mode")
    parser.add_argument("--workers", type=int, default=2, help="pool processes and Ray CPUs")
    parser.add_argument("--seed", type=int, default=100, help="seed of the first episode")
    parser.add_argument("--face-images", action="store_true", help="face images + CNN (default: face scores)")
    parser.add_argument("--parts", nargs="+", choices=PARTS, default=list(PARTS), help="what to measure")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    if args.episodes < 1 or args.workers < 1:
        parser.error("--episodes and --workers must be >= 1")

    import ray

    from perception.io import write_text

    load = {"before": os.getloadavg()}  # the machine is shared: what else was running shows here
    results: dict[str, Any] = {}
    lines: list[str] = []
    same = True
    if "episodes" in args.parts:
        r, lines = bench_episodes(args)
        results.update(r)
        same &= r["identical_results"]
    with tempfile.TemporaryDirectory(prefix="bench_distributed_") as tmp:
        for part in ("exp1", "exp2"):
            if part in args.parts:
                r = bench_sweep(part, args.workers, Path(tmp))
                results.setdefault("sweeps", {})[part] = r
                lines += _sweep_lines(part, r)
                same &= r["identical_results"]
    load["after"] = os.getloadavg()
    results["load_average_1_5_15_min"] = load
    lines += ["", f"Load average (1, 5, 15 min) before {load['before']}, after {load['after']} "
              f"({os.cpu_count()} cores)."]  # fmt: skip
    doc = {
        "config": {
            "command": "experiments/bench_distributed.py " + " ".join(sys.argv[1:] if argv is None else argv),
            "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
            "python": platform.python_version(),
            "ray": ray.__version__,
            "cpus": os.cpu_count(),
        },
        "results": results,
    }
    print("\n".join(lines))
    args.out.mkdir(parents=True, exist_ok=True)
    write_results(args.out / "bench_distributed.json", doc, indent=2)
    write_text(args.out / "bench_distributed.md", "\n".join(lines) + "\n")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
