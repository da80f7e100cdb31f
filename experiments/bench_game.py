"""Speed of the guessing game: single env, AsyncVectorEnv and the native vector env against bare physics, one run.

Measures, in one process run (so the ratios share the machine's load), env-steps per second and the real-time
factor (game seconds per wall second) of ``Seamless/GuessingGame-v0``:

* bare physics: the scene alone at the game's 2 ms timestep, the servos holding the ball (the reference);
* the single env (``gym.make``), face images + CNN and FER scores given, with a breakdown of one 100 ms tick;
* ``AsyncVectorEnv`` with 2 workers (one process each);
* the native vector env (``gym.make_vec(..., vectorization_mode="vector_entry_point")``) at N = 1, 4, 16, 64,
  with face images (per-game CNN calls, bit-identical to the single env, and one batched CNN call) and with
  FER scores given, all games in this process, and the same games split over ``--workers`` processes
  (``n_workers``, bit-identical too) at the sizes that give every worker a game;
* the bound: bare physics of 16 scenes on 1 and 2 threads gives the physics thread speedup s, and with the
  single env's physics share phi and AsyncVectorEnv(2)'s efficiency e, ``s / (2 e phi)`` is the most any native
  env can gain over AsyncVectorEnv(2) here, even if everything but its physics cost nothing (``--skip bound``).

Every env runs the same fixed action pattern (6 s over box A, 6 s over box B, no release), so no episode ends
inside a measurement. Per core = divided by the processes or threads the configuration uses. On a shared
machine the load drifts within minutes, so the measurements are interleaved in ``--rounds`` rounds and every
ratio compares neighbours in time: a single env against bare physics measured right before and after it, the
native vector env against ``AsyncVectorEnv(2)`` measured right before and after the native runs; the summary
gives medians over rounds. Results go to ``--out`` as JSON (every round, the config, the machine's load and
busiest processes before and after) and a PNG of throughput vs N.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import time
from pathlib import Path

from perception.io import atomic_write

_ROOT = Path(__file__).resolve().parent
_ENV_ID = "Seamless/GuessingGame-v0"


def _action(i: int) -> int:
    return (i // 12) % 2  # 6 s over each box at the default 0.5 s step


# Env steps run before timing: the estimator decides its first step only after perception.states.LATENCY
# (1.73 s), so the first steps of an episode skip the body-state tracker, the HMM and the face CNN and would
# make short measurements (the vector env at large N: 2 steps) look faster than a running game.
_WARMUP_STEPS = 5


def _gripped_twin():
    """The scene at the game's timestep in the game's start state (ball gripped)."""
    from envs import GameConfig
    from seamless_sim import motions
    from seamless_sim.twin import Twin

    cfg = GameConfig()
    twin = Twin(control_rate=100.0, timestep=cfg.physics_timestep)
    twin.set_state(motions.gripped_state(cfg.hover_clearance, cfg.physics_timestep))
    return twin


def time_bare_physics(game_seconds: float) -> dict[str, float]:
    """The scene at the game's timestep from the game's start state (ball gripped), targets held."""
    import mujoco

    twin = _gripped_twin()
    m, d = twin.model, twin.data
    n = round(game_seconds / m.opt.timestep)
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=n)
    wall = time.perf_counter() - t0
    return {"real_time_factor": game_seconds / wall, "wall_s": wall, "steps_per_s": n / wall}


def time_physics_threads(n_copies: int, game_seconds: float, n_threads: int) -> dict[str, float]:
    """Bare physics of ``n_copies`` scenes through the native env's :class:`~envs.physics.CpuPhysics` on threads.

    The ratio of two thread counts is the physics speedup ``s`` a native vector env can get on this machine now.
    """
    import numpy as np

    from envs.physics import CpuPhysics
    from perception.thesis import STATE_PERIOD

    twins = [_gripped_twin() for _ in range(n_copies)]
    physics = CpuPhysics([(t.model, t.data) for t in twins], twins[0].n_substeps, n_threads=n_threads)
    per_tick = round(STATE_PERIOD * twins[0].control_rate)  # control periods of one 100 ms tick
    ctrl = np.stack([np.repeat(t.data.ctrl[None], per_tick, axis=0) for t in twins])  # targets held
    ticks = max(1, round(game_seconds / STATE_PERIOD))
    physics.step(ctrl)  # threads started, caches warm
    t0 = time.perf_counter()
    for _ in range(ticks):
        physics.step(ctrl)
    wall = time.perf_counter() - t0
    physics.close()
    return {"copies": n_copies, "threads": n_threads, "real_time_factor": n_copies * ticks * STATE_PERIOD / wall,
            "wall_s": wall}  # fmt: skip


def native_bound(single: dict[str, float], async2: float, thread_speedup: float) -> dict[str, float]:
    """The most the native env could gain over ``AsyncVectorEnv(2)`` with zero per-game cost besides physics.

    With P the single env's physics time per tick, X the rest, phi = P / (P + X), AsyncVectorEnv(2)'s
    efficiency e = async2 / (2 single) and the physics thread speedup s, a native env whose person, perception
    and env code cost nothing runs at s / P per tick, i.e. at most ``s / (2 e phi)`` times AsyncVectorEnv(2).
    """
    total = sum(single[f"{part}_ms_per_tick"] for part in ("physics", "person", "perception", "other"))
    phi = single["physics_ms_per_tick"] / total
    e = async2 / (2 * single["env_steps_per_s"])
    return {"physics_share": phi, "async2_efficiency": e, "physics_thread_speedup": thread_speedup,
            "max_native_over_async2": thread_speedup / (2 * e * phi)}  # fmt: skip


def time_single_env(face_images: bool, n_steps: int, seed: int) -> dict[str, float]:
    """One env (``gym.make``), with the wall time split into physics, person, perception and the rest."""
    import gymnasium as gym

    import envs  # noqa: F401

    env = gym.make(_ENV_ID, face_images=face_images)
    env.reset(seed=seed)
    for i in range(_WARMUP_STEPS):  # torch, caches, and past the estimator's latency
        env.step(_action(i))
    u = env.unwrapped
    parts = {"physics": 0.0, "person": 0.0, "perception": 0.0}

    def timed(key, fn):
        def wrapper(*a, **k):
            t0 = time.perf_counter()
            out = fn(*a, **k)
            parts[key] += time.perf_counter() - t0
            return out

        return wrapper

    u.physics.step = timed("physics", u.physics.step)
    u.person.react, u.person.render = timed("person", u.person.react), timed("person", u.person.render)
    u.estimator.push = timed("perception", u.estimator.push)
    t0 = time.perf_counter()
    for i in range(n_steps):
        env.step(_action(i + _WARMUP_STEPS))
    wall = time.perf_counter() - t0
    env.close()
    ticks = n_steps * u.ticks_per_step
    out = {"env_steps_per_s": n_steps / wall, "real_time_factor": n_steps * u.dt / wall, "wall_s": wall,
           "cores": 1}  # fmt: skip
    for k, v in parts.items():
        out[f"{k}_ms_per_tick"] = 1e3 * v / ticks
    out["other_ms_per_tick"] = 1e3 * wall / ticks - sum(out[f"{k}_ms_per_tick"] for k in parts)
    return out


def _time_vector(venv, n_steps: int, seed: int, dt: float, cores: int) -> dict[str, float]:
    import numpy as np

    n = venv.num_envs
    venv.reset(seed=seed)
    for i in range(_WARMUP_STEPS):  # torch, caches, and past the estimator's latency
        venv.step(np.full(n, _action(i), dtype=np.int64))
    t0 = time.perf_counter()
    for i in range(n_steps):
        venv.step(np.full(n, _action(i + _WARMUP_STEPS), dtype=np.int64))
    wall = time.perf_counter() - t0
    venv.close()
    steps = n * n_steps
    return {"num_envs": n, "env_steps_per_s": steps / wall, "real_time_factor": steps * dt / wall,
            "real_time_factor_per_core": steps * dt / wall / cores, "wall_s": wall, "cores": cores}  # fmt: skip


def time_async(face_images: bool, workers: int, n_steps: int, seed: int) -> dict[str, float]:
    """``AsyncVectorEnv`` of ``workers`` single envs, one process each."""
    import gymnasium as gym

    import envs  # noqa: F401

    venv = gym.make_vec(_ENV_ID, num_envs=workers, vectorization_mode="async", face_images=face_images)
    return _time_vector(venv, n_steps, seed, 0.5, workers)


def time_native(face_images: bool, n_envs: int, n_steps: int, seed: int, face_batching: str,
                n_threads: int, n_workers: int = 1) -> dict[str, float]:  # fmt: skip
    """The native vector env with ``n_envs`` games, in this process or spread over ``n_workers`` processes."""
    import gymnasium as gym

    import envs  # noqa: F401

    venv = gym.make_vec(_ENV_ID, num_envs=n_envs, vectorization_mode="vector_entry_point", face_images=face_images,
                        face_batching=face_batching, n_threads=n_threads, n_workers=n_workers)  # fmt: skip
    out = _time_vector(venv, n_steps, seed, 0.5, n_threads * n_workers)
    out["workers"] = n_workers
    return out


def _machine_load() -> dict[str, object]:
    """Load average and the busiest other processes, so that readers know what shared the cores."""
    out: dict[str, object] = {"loadavg": list(os.getloadavg()), "cpu_count": os.cpu_count()}
    try:
        ps = subprocess.run(["ps", "-eo", "pcpu,args", "--sort=-pcpu"], capture_output=True, text=True, timeout=10)
        out["top_processes"] = [line.strip()[:160] for line in ps.stdout.splitlines()[1:6]]
    except (OSError, subprocess.SubprocessError):
        pass
    return out


_NATIVE_RUNS = ("native_cnn_per_env", "native_cnn_batched", "native_scores", "native_cnn_workers",
                "native_scores_workers")


def _median(values: list[float]) -> float:
    import statistics

    return float(statistics.median(values))


def _spread(rounds: list[dict[str, object]] | None, values) -> tuple[float, float] | None:
    """(min, max) over the rounds of ``values(round)`` (None without rounds or when a round lacks it)."""
    if not rounds:
        return None
    try:
        got = [v for r in rounds for v in values(r)]
    except (KeyError, TypeError, IndexError):
        return None
    return (min(got), max(got)) if got else None


def plot(summary: dict[str, object], path: Path, rounds: list[dict[str, object]] | None = None) -> None:
    """Env-steps/s vs N of the native vector env, single env and AsyncVectorEnv as lines.

    Markers and lines are medians over the rounds; with ``rounds`` each marker gets a bar and each horizontal
    line's legend entry its range, from the slowest to the fastest round (the run-to-run spread, not a
    confidence interval).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10.4, 5.0))
    n_rounds = len(rounds) if rounds else None
    # One colour per face mode (C0 CNN, C1 one batched CNN call, C2 scores); dashed: over worker processes.
    # Each series is drawn a little to the side of its N (x 1.0, 1.04, ...) so that the bars do not overlap.
    for shift, (key, label, style, color) in enumerate((
        ("native_cnn_per_env", "native env, 1 process, face CNN per game (bit-identical)", "o-", "C0"),
        ("native_cnn_batched", "native env, 1 process, one face-CNN call per step", "s-", "C1"),
        ("native_scores", "native env, 1 process, FER scores given", "^-", "C2"),
        ("native_cnn_workers", "native env over worker processes, face CNN per game", "o--", "C0"),
        ("native_scores_workers", "native env over worker processes, FER scores", "^--", "C2"),
    )):
        rows = summary.get(key) or {}
        if not rows:
            continue
        ns = sorted(rows, key=int)
        x, y = [int(n) * 1.04**shift for n in ns], [rows[n] for n in ns]
        spreads = [_spread(rounds, lambda r, i=i: [r[key][i]["env_steps_per_s"]]) for i in range(len(ns))]
        yerr = None
        if all(sp is not None for sp in spreads):
            yerr = [[v - sp[0] for v, sp in zip(y, spreads)], [sp[1] - v for v, sp in zip(y, spreads)]]
        ax.errorbar(x, y, yerr=yerr, fmt=style, color=color, label=label, capsize=3,
                    mfc="white" if "workers" in key else color)  # fmt: skip
    colors = {"cnn": "C0", "scores": "C2"}
    names = {"cnn": "face CNN", "scores": "FER scores"}

    def hline(value: float, spread, label: str, **kw) -> None:
        rng = "" if spread is None else f" ({spread[0]:.0f}-{spread[1]:.0f})"
        ax.axhline(value, label=f"{label}: {value:.0f}{rng}", **kw)

    for kind in ("cnn", "scores"):
        if f"single_{kind}" in summary:
            hline(summary[f"single_{kind}"], _spread(rounds, lambda r: [r[f"single_{kind}"]["env_steps_per_s"]]),
                  f"single env (gym.make), {names[kind]}", color=colors[kind], ls=":", lw=1.2)  # fmt: skip
        if f"async2_{kind}" in summary:
            hline(summary[f"async2_{kind}"], _spread(rounds, lambda r: [r[f"async2_{kind}"]["env_steps_per_s"]]),
                  f"AsyncVectorEnv, 2 workers, {names[kind]}", color=colors[kind], ls="--", lw=1.5,
                  alpha=0.6)  # fmt: skip
        if f"bound_{kind}" in summary and f"async2_{kind}" in summary:
            top = summary[f"bound_{kind}"]["max_native_over_async2"] * summary[f"async2_{kind}"]  # type: ignore[index]
            ax.axhline(top, color=colors[kind], ls="-.", lw=1,
                       label=f"bound: all but physics free, 2 threads, {names[kind]}")  # fmt: skip
    if "bare_physics_env_steps_per_s" in summary:
        hline(summary["bare_physics_env_steps_per_s"],
              _spread(rounds, lambda r: [b["real_time_factor"] / 0.5 for b in r["bare_physics"]]),
              "bare physics only (reference)", color="k", lw=1)  # fmt: skip
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    sizes = sorted({int(n) for key in _NATIVE_RUNS for n in (summary.get(key) or {})})
    if sizes:
        ax.set_xticks(sizes, [str(n) for n in sizes])
    ax.set_xlabel("games in the native vector env, N (log scale)")
    ax.set_ylabel("env steps / s, log scale (one step = 0.5 s of game)")
    spread_note = f"\nbars, (ranges): slowest to fastest of the {n_rounds} rounds" if n_rounds else ""
    ax.set_title(f"GuessingGame-v0 throughput, one run: medians of interleaved rounds{spread_note}",
                 fontsize=9)  # fmt: skip
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0,
              title="horizontal lines: settings without N, env steps / s", title_fontsize=7)  # fmt: skip
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=120)
    plt.close(fig)


def run_round(args: argparse.Namespace, kinds: list[bool], k: int) -> dict[str, object]:
    """One round of interleaved measurements: every ratio compares neighbours in time (the load drifts)."""
    r: dict[str, object] = {}
    bare = [time_bare_physics(args.bare_seconds)]
    for face_images in kinds:
        key = "cnn" if face_images else "scores"
        s = time_single_env(face_images, args.steps, args.seed)
        bare.append(time_bare_physics(args.bare_seconds))
        s["bare_physics_rtf"] = (bare[-2]["real_time_factor"] + bare[-1]["real_time_factor"]) / 2
        s["fraction_of_bare_physics"] = s["real_time_factor"] / s["bare_physics_rtf"]
        r[f"single_{key}"] = s
        print(f"[{k}] single env, {key:6s}: {s['env_steps_per_s']:6.1f} env-steps/s, x{s['real_time_factor']:.1f} "
              f"real time = {s['fraction_of_bare_physics']:.2f} of bare physics x{s['bare_physics_rtf']:.1f} "
              f"(per tick: "
              f"physics {s['physics_ms_per_tick']:.2f} ms, person {s['person_ms_per_tick']:.2f}, perception "
              f"{s['perception_ms_per_tick']:.2f}, other {s['other_ms_per_tick']:.2f})")  # fmt: skip
    r["bare_physics"] = bare
    if "bound" not in args.skip and "async" not in args.skip:
        th = [time_physics_threads(16, args.bare_seconds / 4, t) for t in (1, 2)]
        r["physics_threads"] = th
        r["physics_thread_speedup"] = th[1]["real_time_factor"] / th[0]["real_time_factor"]
        print(f"[{k}] bare physics of 16 scenes: x{th[0]['real_time_factor']:.1f} real time on 1 thread, "
              f"x{th[1]['real_time_factor']:.1f} on 2 (speedup {r['physics_thread_speedup']:.2f})")
    for face_images in kinds:
        key = "cnn" if face_images else "scores"
        modes = [("per_env", True)] if face_images else [("per_env", False)]
        if face_images and "batched" not in args.skip:
            modes.append(("batched", True))
        runs = []
        if "async" not in args.skip:
            runs.append(time_async(face_images, 2, max(2, args.vector_env_steps // 2), args.seed))
        native: dict[str, list[dict[str, float]]] = {}
        for batching, _ in modes:
            name = f"native_{key}_{batching}" if face_images else "native_scores"
            native[name] = [time_native(face_images, n, max(2, args.vector_env_steps // n), args.seed, batching,
                                        args.threads) for n in args.sizes]  # fmt: skip
        if args.workers > 1:
            native[f"native_{key}_workers"] = [
                time_native(face_images, n, max(2, args.vector_env_steps // n), args.seed, "per_env", args.threads,
                            args.workers)
                for n in args.sizes if n >= args.workers
            ]  # fmt: skip
        if "async" not in args.skip:
            runs.append(time_async(face_images, 2, max(2, args.vector_env_steps // 2), args.seed))
            a = (runs[0]["env_steps_per_s"] + runs[1]["env_steps_per_s"]) / 2
            r[f"async2_{key}"] = {"runs": runs, "env_steps_per_s": a}
            print(f"[{k}] AsyncVectorEnv(2), {key:6s}: {a:6.1f} env-steps/s (before / after the native runs: "
                  f"{runs[0]['env_steps_per_s']:.1f} / {runs[1]['env_steps_per_s']:.1f})")  # fmt: skip
            if "physics_thread_speedup" in r:
                b = r[f"bound_{key}"] = native_bound(r[f"single_{key}"], a, r["physics_thread_speedup"])
                print(f"[{k}] bound, {key:6s}: physics share {b['physics_share']:.2f}, AsyncVectorEnv(2) "
                      f"efficiency {b['async2_efficiency']:.2f} -> a native env with zero non-physics cost "
                      f"on 2 threads: at most {b['max_native_over_async2']:.2f}x AsyncVectorEnv(2)")  # fmt: skip
        for name, rows in native.items():
            r[name] = rows
            for row in rows:
                if "async" not in args.skip:
                    row["over_async2"] = row["env_steps_per_s"] / a
                extra = f", {row['over_async2']:.2f}x AsyncVectorEnv(2)" if "over_async2" in row else ""
                print(f"[{k}] {name} N={row['num_envs']:3d} ({row['workers']} process(es)): "
                      f"{row['env_steps_per_s']:6.1f} env-steps/s, "
                      f"x{row['real_time_factor_per_core']:.1f} real time per core{extra}")  # fmt: skip
    return r


def summarize(rounds: list[dict[str, object]]) -> dict[str, object]:
    """Medians over rounds of the throughputs and of the per-round ratios."""
    out: dict[str, object] = {}
    first = rounds[0]
    bare = [b["real_time_factor"] for r in rounds for b in r["bare_physics"]]  # type: ignore[index]
    out["bare_physics_rtf"] = _median(bare)
    out["bare_physics_env_steps_per_s"] = out["bare_physics_rtf"] / 0.5
    for kind in ("cnn", "scores"):
        if f"single_{kind}" in first:
            out[f"single_{kind}"] = _median([r[f"single_{kind}"]["env_steps_per_s"] for r in rounds])  # type: ignore[index]
            out[f"single_{kind}_fraction_of_bare_physics"] = _median(
                [r[f"single_{kind}"]["fraction_of_bare_physics"] for r in rounds]  # type: ignore[index]
            )
        if f"async2_{kind}" in first:
            out[f"async2_{kind}"] = _median([r[f"async2_{kind}"]["env_steps_per_s"] for r in rounds])  # type: ignore[index]
        if f"bound_{kind}" in first:
            out[f"bound_{kind}"] = {k: _median([r[f"bound_{kind}"][k] for r in rounds])  # type: ignore[index]
                                    for k in first[f"bound_{kind}"]}  # type: ignore[union-attr]
    for name in _NATIVE_RUNS:
        if name not in first or not first[name]:
            continue
        sizes = [row["num_envs"] for row in first[name]]  # type: ignore[index]
        out[name] = {str(n): _median([r[name][i]["env_steps_per_s"] for r in rounds]) for i, n in enumerate(sizes)}  # type: ignore[index]
        if "over_async2" in first[name][0]:  # type: ignore[index]
            out[f"{name}_over_async2"] = {
                str(n): _median([r[name][i]["over_async2"] for r in rounds]) for i, n in enumerate(sizes)  # type: ignore[index]
            }
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=60, help="env steps (0.5 s each) per single-env measurement")
    parser.add_argument("--vector-env-steps", type=int, default=128,
                        help="env steps per vector measurement (at least 2 vector steps)")  # fmt: skip
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 4, 16, 64], help="native vector env sizes N")
    parser.add_argument("--threads", type=int, default=1, help="physics threads of the native vector env")
    parser.add_argument("--workers", type=int, default=2,
                        help="processes of the native vector env's multi-process runs (1: leave them out)")  # fmt: skip
    parser.add_argument("--rounds", type=int, default=2, help="interleaved rounds (the summary takes medians)")
    parser.add_argument("--bare-seconds", type=float, default=10.0, help="game seconds per bare-physics figure")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--skip", nargs="*", default=[], choices=["async", "batched", "scores", "bound"],
                        help="leave measurements out (quick runs)")  # fmt: skip
    parser.add_argument("--out", type=Path, default=_ROOT / "results" / "bench_game" / "bench_game.json")
    parser.add_argument("--plot-only", action="store_true",
                        help="redraw the PNG next to --out from the results in --out (no measurement)")  # fmt: skip
    args = parser.parse_args()
    if args.plot_only:
        try:
            res = json.loads(args.out.read_text())
            plot(res["summary"], args.out.with_suffix(".png"), res.get("rounds"))
        except (OSError, ValueError, KeyError) as exc:
            parser.error(f"cannot redraw from {args.out}: {exc}")
        print(f"redrew {args.out.with_suffix('.png')} from {args.out}")
        return 0
    if (args.steps < 2 or args.vector_env_steps < 2 or min(args.sizes) < 1 or args.threads < 1 or args.rounds < 1
            or args.workers < 1):  # fmt: skip
        parser.error("--steps and --vector-env-steps must be >= 2; --sizes, --threads, --workers and --rounds >= 1")
    import torch

    torch.set_num_threads(1)
    kinds = [True] + ([] if "scores" in args.skip else [False])
    res: dict[str, object] = {"config": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
                              "machine_before": _machine_load()}  # fmt: skip
    rounds = [run_round(args, kinds, k) for k in range(args.rounds)]
    res["rounds"] = rounds
    res["summary"] = summary = summarize(rounds)
    res["machine_after"] = _machine_load()
    print("summary (medians over rounds):")
    for kind in ("cnn", "scores"):
        if f"single_{kind}" in summary:
            print(f"  single env {kind}: {summary[f'single_{kind}']:.1f} env-steps/s, "
                  f"{summary[f'single_{kind}_fraction_of_bare_physics']:.2f} of bare physics")  # fmt: skip
        if f"bound_{kind}" in summary:
            b = summary[f"bound_{kind}"]
            print(f"  bound {kind}: native / AsyncVectorEnv(2) <= {b['max_native_over_async2']:.2f} "  # type: ignore[index]
                  f"(physics share {b['physics_share']:.2f}, async efficiency {b['async2_efficiency']:.2f}, "  # type: ignore[index]
                  f"physics thread speedup {b['physics_thread_speedup']:.2f})")  # type: ignore[index]  # fmt: skip
    for name in _NATIVE_RUNS:
        if f"{name}_over_async2" in summary:
            ratios = ", ".join(f"N={n}: {v:.2f}" for n, v in summary[f"{name}_over_async2"].items())  # type: ignore[union-attr]
            print(f"  {name} / AsyncVectorEnv(2): {ratios}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(args.out) as fh:
        fh.write(json.dumps(res, indent=2) + "\n")
    png = args.out.with_suffix(".png")
    plot(summary, png, rounds)
    print(f"wrote {args.out} and {png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
