"""Headless guessing-game rollouts: one pure episode runner, and a Gymnasium vector-env pool that runs many.

``run_episode(spec)`` plays one fully specified episode (the seed fixes the person, their hidden preference
and every noise source) and returns an ``EpisodeResult``; it needs nothing but the spec, so a distributed engine
can ship specs to workers and call it there. ``run_episodes(specs, workers=...)`` runs a list of specs on a
``gymnasium.vector.AsyncVectorEnv`` (one process per core; ``mode="sync"`` for one process) with one policy per
sub-environment, and returns the same results in spec order: a spec gives bit-identical results either way.

This module is also the ``seamless-sim rollout`` command (and ``experiments/rollout.py``): it appends each
episode to ``OUT/episodes.jsonl`` as it ends (so a crash loses at most the episodes in flight), ``--resume``
plays only the missing seeds, and ``summary.json`` / ``episodes.csv`` are written (atomically) at the end.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["EpisodeResult", "EpisodeSpec", "run_episode", "run_episodes", "summarize"]

_NATIVE_GAMES = 16  # games of the native vector env when workers is 0

HELP = "run guessing-game episodes headless with a policy and a person population; write a JSON/CSV summary"


@dataclass(frozen=True)
class EpisodeSpec:
    """Everything that determines one episode.

    Attributes:
        seed: ``env.reset(seed=...)``: draws the person, their preference and all noise.
        policy: ``"thesis"`` or ``"random"`` (seeded with ``seed``).
        env_id: Registered environment id.
        env_kwargs: Keyword arguments for ``gym.make`` (e.g. ``person_ranges``, ``face_images``).
        policy_kwargs: Keyword arguments of the policy.
    """

    seed: int
    policy: str = "thesis"
    env_id: str = "Seamless/GuessingGame-v0"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    policy_kwargs: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class EpisodeResult:
    """What happened in one episode.

    Attributes:
        seed: The episode's seed.
        preferred_box: The person's hidden preference.
        outcome: ``"A"``, ``"B"``, ``"missed"``, or None when truncated before the ball came to rest.
        success: The ball came to rest in the preferred box.
        decision_time: Game time of the release [s] (None: never released).
        game_time: Game time at the end [s].
        episode_return: Sum of rewards.
        n_steps: Environment steps.
        truncated: Ended by the time limit.
        traits: The person's traits.
    """

    seed: int
    preferred_box: str
    outcome: str | None
    success: bool
    decision_time: float | None
    game_time: float
    episode_return: float
    n_steps: int
    truncated: bool
    traits: dict[str, float]


def _make_env(spec: EpisodeSpec, **extra: Any):
    import gymnasium as gym

    import envs  # noqa: F401  (registers the ids)

    return gym.make(spec.env_id, **{**spec.env_kwargs, **extra})


def _optional_time(value: Any) -> float | None:
    """A time from an info dict, None when absent (a vector env's info arrays turn None into NaN)."""
    if value is None:
        return None
    value = float(value)
    return None if math.isnan(value) else value


def _result(spec: EpisodeSpec, env_unwrapped: Any, info: dict, total: float, n: int, truncated: bool,
            game_time: float) -> EpisodeResult:  # fmt: skip
    traits = {f.name: float(getattr(env_unwrapped.person.traits, f.name)) for f in fields(env_unwrapped.person.traits)}
    return EpisodeResult(
        seed=spec.seed,
        preferred_box=info["preferred_box"],
        outcome=info["outcome"],
        success=info["outcome"] == info["preferred_box"],
        decision_time=_optional_time(info["decision_time"]),
        game_time=game_time,
        episode_return=total,
        n_steps=n,
        truncated=truncated,
        traits=traits,
    )


def run_episode(spec: EpisodeSpec, *, env: Any = None, frame_callback: Any = None) -> EpisodeResult:
    """Play one episode to its end.

    Args:
        spec: The episode.
        env: An environment made from ``spec`` to reuse (its ``reset(seed)`` makes the episode independent of
            what it did before); None makes one.
        frame_callback: Called as ``frame_callback(env)`` after reset and after every step (to render video or
            log a replay).

    Returns:
        The result.
    """
    from envs.policies import make_policy

    own = env is None
    env = env if env is not None else _make_env(spec)
    try:
        policy = make_policy(spec.policy, seed=spec.seed, action_space=env.action_space, **spec.policy_kwargs)
        obs, info = env.reset(seed=spec.seed)
        if frame_callback is not None:
            frame_callback(env)
        total, n = 0.0, 0
        while True:
            obs, reward, terminated, truncated, info = env.step(policy(obs, _public(info)))
            total += float(reward)
            n += 1
            if frame_callback is not None:
                frame_callback(env)
            if terminated or truncated:
                break
        return _result(spec, env.unwrapped, info, total, n, bool(truncated) and not terminated, float(obs["time"][0]))
    finally:
        if own:
            env.close()


def _public(info: dict[str, Any]) -> dict[str, Any]:
    """The info a policy may see: without the hidden preference and the person's true mood."""
    return {k: v for k, v in info.items() if k not in ("preferred_box", "true_mood")}


def run_episodes(specs: Sequence[EpisodeSpec], *, workers: int = 0, mode: str = "async", progress: bool = True,
                 on_result: Callable[[int, EpisodeResult], None] | None = None,
                 address: str | None = None) -> list[EpisodeResult]:  # fmt: skip
    """Run episodes on a Gymnasium vector env (one sub-env per worker) and return results in spec order.

    All specs must share ``env_id`` and ``env_kwargs`` (one vector env serves them). Each sub-env runs one spec
    at a time with its own policy; when it ends, the sub-env is reset with the next spec's seed
    (``autoreset_mode=DISABLED`` and ``reset_mask``), so every episode is exactly ``run_episode(spec)``.

    Args:
        specs: The episodes.
        workers: Sub-environments (0: one per CPU core).
        mode: ``"async"`` (``AsyncVectorEnv``, one process each), ``"sync"`` (``SyncVectorEnv``),
            ``"native"`` (the native vector env ``envs.vector``: ``workers`` games in this process, 0: up to
            16; the same episodes, faster), ``"serial"`` (a plain loop over ``run_episode`` with one reused env) or
            ``"ray"`` (Ray tasks on a
            local or remote cluster, :func:`envs.distributed.run_episodes_ray`; any mix of env kwargs).
        progress: Show a tqdm progress bar.
        on_result: Called as ``on_result(i, result)`` as soon as episode ``specs[i]`` has finished (episodes
            finish out of order in vector modes), e.g. to save it before the others are done.
        address: Ray cluster to join in ``mode="ray"`` (None: a local cluster).
    """
    import os

    from tqdm import tqdm

    from envs.policies import make_policy

    specs = list(specs)
    if mode == "ray":
        from envs.distributed import run_episodes_ray

        return run_episodes_ray(specs, address=address, workers=workers, progress=progress, on_result=on_result)
    if address is not None:
        raise ValueError("address is a Ray cluster address: it needs mode='ray'")
    if not specs:
        return []
    if len({(s.env_id, json.dumps(s.env_kwargs, sort_keys=True, default=repr)) for s in specs}) != 1:
        raise ValueError("run_episodes needs one env_id and env_kwargs for all specs (run groups separately)")
    if mode not in ("async", "sync", "native", "serial"):
        raise ValueError(f"mode must be 'async', 'sync', 'native', 'serial' or 'ray', got {mode!r}")
    bar = tqdm(total=len(specs), desc="episodes", unit="ep", disable=not progress)
    results: list[EpisodeResult | None] = [None] * len(specs)
    if mode == "serial":
        env = _make_env(specs[0])
        try:
            for i, s in enumerate(specs):
                results[i] = run_episode(s, env=env)
                if on_result is not None:
                    on_result(i, results[i])
                bar.update(1)
        finally:
            env.close()
            bar.close()
        return results  # type: ignore[return-value]
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    import envs  # noqa: F401

    spec0 = specs[0]
    if mode == "native":
        n_env = min(len(specs), workers if workers > 0 else _NATIVE_GAMES)
        venv = gym.make_vec(spec0.env_id, num_envs=n_env, vectorization_mode="vector_entry_point",
                            autoreset_mode=AutoresetMode.DISABLED, **spec0.env_kwargs)  # fmt: skip
    else:
        n_env = min(len(specs), workers if workers > 0 else (os.cpu_count() or 1))
        vec_cls = gym.vector.AsyncVectorEnv if mode == "async" else gym.vector.SyncVectorEnv
        venv = vec_cls([lambda: _make_env(spec0) for _ in range(n_env)], autoreset_mode=AutoresetMode.DISABLED)
    try:
        slot = list(range(n_env))  # spec index per sub-env, -1 idle
        next_spec = n_env
        seeds = [specs[i].seed for i in slot]
        obs, infos = venv.reset(seed=seeds)
        space = venv.single_action_space
        idle = np.zeros(space.shape, space.dtype) if space.shape else 0  # what an idle sub-env is stepped with
        policies = [make_policy(specs[i].policy, seed=specs[i].seed, action_space=space, **specs[i].policy_kwargs)
                    for i in slot]  # fmt: skip
        totals = np.zeros(n_env)
        steps = np.zeros(n_env, dtype=int)
        while any(s >= 0 for s in slot):
            actions = np.array([
                policies[k](_index(obs, k), _public(_index(infos, k))) if slot[k] >= 0 else idle for k in range(n_env)
            ])  # fmt: skip
            obs, rewards, term, trunc, infos = venv.step(actions)
            totals += rewards
            steps += 1
            done = np.asarray(term) | np.asarray(trunc)
            if not done.any():
                continue
            reset_mask = np.zeros(n_env, dtype=bool)
            new_seeds: list[int | None] = [None] * n_env
            for k in np.flatnonzero(done):
                i = slot[k]
                if i >= 0:
                    info_k = _index(infos, k)
                    unwrapped = _Snapshot(info_k["traits"])
                    results[i] = _result(specs[i], unwrapped, info_k, float(totals[k]), int(steps[k]),
                                         bool(trunc[k]) and not bool(term[k]), float(_index(obs, k)["time"][0]))  # fmt: skip
                    if on_result is not None:
                        on_result(i, results[i])
                    bar.update(1)
                totals[k], steps[k] = 0.0, 0
                reset_mask[k] = True
                if next_spec < len(specs):
                    slot[k] = next_spec
                    new_seeds[k] = specs[next_spec].seed
                    policies[k] = make_policy(specs[next_spec].policy, seed=specs[next_spec].seed, action_space=space,
                                              **specs[next_spec].policy_kwargs)  # fmt: skip
                    next_spec += 1
                else:
                    slot[k] = -1  # idle: reset so that it can keep stepping, results ignored
            obs, infos = _masked_reset(venv, obs, infos, reset_mask, new_seeds)
    finally:
        venv.close()
        bar.close()
    return results  # type: ignore[return-value]


class _Snapshot:
    """Stands in for the unwrapped env when results come back from a vector env (traits travel in info)."""

    def __init__(self, traits: dict[str, float]) -> None:
        from envs.person import GamePersonTraits

        self.person = type("P", (), {"traits": GamePersonTraits(**traits)})()


def _masked_reset(venv: Any, obs: Any, infos: Any, mask: np.ndarray, seeds: list[int | None]):
    new_obs, new_infos = venv.reset(seed=seeds, options={"reset_mask": mask})
    return new_obs, new_infos


def _index(batched: Any, k: int) -> Any:
    """Sub-env ``k``'s entry of a batched observation or info dict."""
    if isinstance(batched, dict):
        out = {}
        for key, v in batched.items():
            if key.startswith("_"):
                continue
            out[key] = _index(v, k) if isinstance(v, dict) else v[k]
        return out
    return batched[k]


def wilson_interval(k: int, n: int) -> list[float]:
    """95 % Wilson score interval ``[low, high]`` of a proportion of ``k`` successes in ``n > 0`` trials."""
    p, z = k / n, 1.959963984540054
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return [centre - half, centre + half]


def summarize(results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """Success rate (with a 95 % Wilson interval), decision times and outcome counts."""
    n = len(results)
    if n == 0:
        raise ValueError("no results to summarize")
    k = sum(r.success for r in results)
    p = k / n
    times = np.array([r.decision_time for r in results if r.decision_time is not None], dtype=float)
    return {
        "episodes": n,
        "success_rate": p,
        "success_ci95": wilson_interval(k, n),
        "outcomes": dict(Counter(str(r.outcome) for r in results)),
        "truncated": sum(r.truncated for r in results),
        "decision_time_mean_s": float(times.mean()) if times.size else None,
        "decision_time_median_s": float(np.median(times)) if times.size else None,
        "decision_time_p90_s": float(np.percentile(times, 90)) if times.size else None,
        "mean_return": float(np.mean([r.episode_return for r in results])),
        "game_time_total_s": float(sum(r.game_time for r in results)),
    }


# --------------------------------------------------------------------------------------------- command
ENV_IDS = ("Seamless/GuessingGame-v0", "Seamless/GuessingGameJoint-v0")
EPISODES_LOG = "episodes.jsonl"  # one finished episode per line, appended (and fsynced) as each one ends
RUN_FILE = "run.json"  # the settings that determine the episodes, to check a --resume against
# Arguments that change how a run executes or what it records, not which episodes it plays (``verbose`` and
# ``command`` come from the ``seamless-sim`` parser). ``workers`` and ``mode`` are kept in the summary's ``run``.
_RUN_CONTROL = ("workers", "mode", "address", "quiet", "out", "resume", "overwrite", "video", "rrd", "verbose", "command")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``seamless-sim rollout`` / ``experiments/rollout.py``."""
    parser.add_argument("--episodes", type=int, default=20, help="number of episodes (seeds seed .. seed+N-1)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument("--policy", default="thesis", metavar="POLICY",
                        help="thesis, random, MODULE:CALLABLE (a class is instantiated per episode, given action_space, seed, rng if it takes them; a function "
                             "or object is called as policy(obs, info) -> action), or sb3:ALGO:MODEL.zip "
                             "(a saved Stable-Baselines3 model, e.g. sb3:PPO:ppo_game.zip)")  # fmt: skip
    parser.add_argument("--env", default=ENV_IDS[0], help=f"environment id: {', '.join(ENV_IDS)}")
    parser.add_argument("--workers", type=int, default=0,
                        help="vector-env workers, or Ray actors with --mode ray (0: one per core of the machine / cluster)")  # fmt: skip
    parser.add_argument("--mode", choices=("async", "sync", "native", "serial", "ray"), default="async",
                        help="async: AsyncVectorEnv (one process per worker); sync: SyncVectorEnv; native: the native "
                             "vector env, --workers games in one process (0: up to 16; same episodes); serial: one env; "
                             "ray: Ray tasks (pip install 'seamless-sim[ray]'), see --address")  # fmt: skip
    parser.add_argument("--address", default=None,
                        help="with --mode ray: the cluster to join (auto, HOST:6379, ray://HOST:10001); "
                             "default: start a local one")  # fmt: skip
    parser.add_argument("--preference", type=float, default=None,
                        help="fix the persons' preference weight (0 = no preference, 1 = full)")  # fmt: skip
    parser.add_argument("--expressiveness", type=float, nargs=2, default=None, metavar=("LO", "HI"))
    parser.add_argument("--noise", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                        help="Kinect joint noise range [m]")  # fmt: skip
    parser.add_argument("--face-scores", action="store_true",
                        help="persons give FER scores directly (skip face images and the CNN: faster)")  # fmt: skip
    parser.add_argument("--no-body", action="store_true", help="perceive without the body channel")
    parser.add_argument("--no-face", action="store_true", help="perceive without the face channel")
    parser.add_argument("--scoring", choices=("zero_sum", "hovered"), default="zero_sum")
    parser.add_argument("--video", type=int, nargs="*", default=[], metavar="SEED", help="episodes to save as .mp4")
    parser.add_argument("--rrd", type=int, nargs="*", default=[], metavar="SEED", help="episodes to save as .rrd")
    parser.add_argument("--out", type=Path, default=Path("out/rollout"), help="output directory")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true",
                       help=f"finish the run in --out: keep its finished episodes ({EPISODES_LOG}), play the rest")  # fmt: skip
    again.add_argument("--overwrite", action="store_true", help="replace the results of an earlier run in --out")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def specs_from_args(args: argparse.Namespace) -> list[EpisodeSpec]:
    """The episode specs an argument namespace asks for."""
    from envs.guessing_game_v0 import GameConfig
    from envs.person import PersonTraitRanges
    from seamless_sim.errors import InvalidInputError, NotFoundError

    if args.episodes < 1:
        raise InvalidInputError(f"--episodes must be >= 1, got {args.episodes}")
    if args.env not in ENV_IDS:
        raise NotFoundError("environment", args.env, ENV_IDS)
    ranges: dict[str, tuple[float, float]] = {}
    if args.preference is not None:
        if not 0.0 <= args.preference <= 1.0:
            raise InvalidInputError(f"--preference must be in [0, 1], got {args.preference}")
        ranges["preference"] = (args.preference, args.preference)
    if args.expressiveness is not None:
        ranges["expressiveness"] = tuple(args.expressiveness)
    if args.noise is not None:
        ranges["noise_std"] = tuple(args.noise)
    kwargs: dict[str, Any] = {
        "person_ranges": PersonTraitRanges(**ranges),
        "face_images": not args.face_scores,
        "use_body": not args.no_body,
        "use_face": not args.no_face,
    }
    if args.env == "Seamless/GuessingGame-v0":
        kwargs["config"] = GameConfig(scoring=args.scoring)
    return [EpisodeSpec(seed=args.seed + i, policy=args.policy, env_id=args.env, env_kwargs=kwargs)
            for i in range(args.episodes)]  # fmt: skip


def _action_space(env_id: str) -> Any:
    """The action space of a registered id, without building the env."""
    from gymnasium import spaces

    from envs.guessing_game_joint_v0 import ACTION_JOINTS

    if env_id == "Seamless/GuessingGameJoint-v0":
        return spaces.Box(-1.0, 1.0, (len(ACTION_JOINTS),), np.float32)
    return spaces.Discrete(3)


def _settings(args: argparse.Namespace) -> dict[str, Any]:
    """The arguments that determine the episodes (JSON-ready)."""
    return {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()
            if k not in _RUN_CONTROL and not k.startswith("_")}  # fmt: skip


def _result_from_dict(d: dict[str, Any]) -> EpisodeResult:
    return EpisodeResult(**{f.name: d[f.name] for f in fields(EpisodeResult)})


def _read_log(path: Path) -> list[EpisodeResult]:
    """Finished episodes of an earlier run; a last line cut short by a crash is dropped (and cut off the file)."""
    from seamless_sim.errors import InvalidInputError

    if not path.is_file():
        return []
    raw = path.read_bytes()
    complete = raw[: raw.rfind(b"\n") + 1]  # a line without its newline was being written when the run died
    results: list[EpisodeResult] = []
    for lineno, line in enumerate(complete.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            results.append(_result_from_dict(json.loads(line)))
        except (ValueError, KeyError, TypeError) as exc:
            raise InvalidInputError(f"{path}:{lineno}: not an episode record ({exc})") from None
    if len(complete) < len(raw):
        with open(path, "r+b") as fh:
            fh.truncate(len(complete))
    return results


def _prepare_out(args: argparse.Namespace, settings: dict[str, Any]) -> dict[int, EpisodeResult]:
    """Check ``--out`` before any episode runs; returns the episodes already finished there (``--resume``)."""
    from perception.io import prepare_output_dir, write_text
    from seamless_sim.errors import InvalidInputError

    out = prepare_output_dir(args.out)
    log, run_file = out / EPISODES_LOG, out / RUN_FILE
    earlier = log.exists() or run_file.exists() or (out / "summary.json").exists()
    done: dict[int, EpisodeResult] = {}
    if args.resume and run_file.is_file():
        try:
            saved = json.loads(run_file.read_text())["settings"]
        except (ValueError, KeyError, TypeError) as exc:
            raise InvalidInputError(f"{run_file}: not a rollout run file ({exc})") from None
        diff = sorted(k for k in set(saved) | set(settings) if saved.get(k) != settings.get(k))
        if diff:
            changes = ", ".join(f"--{k.replace('_', '-')} {saved.get(k)!r} -> {settings.get(k)!r}" for k in diff)
            raise InvalidInputError(f"{out} holds a run with other settings ({changes}); resume with the same ones")
        done = {r.seed: r for r in _read_log(log)}
    elif args.resume:
        if earlier:
            raise InvalidInputError(f"{out} holds results but no {RUN_FILE}; it cannot be resumed (use --overwrite)")
    elif earlier and not args.overwrite:
        raise InvalidInputError(f"{out} already holds a rollout; pass --resume to finish it, --overwrite to "
                                "replace it, or pick another --out")  # fmt: skip
    else:
        log.unlink(missing_ok=True)
    write_text(run_file, json.dumps({"settings": settings}, indent=2, default=str) + "\n")
    return done


def _write_results(out: Path, results: Sequence[EpisodeResult], summary: dict[str, Any]) -> None:
    import io

    from perception.io import write_text

    write_text(out / "summary.json", json.dumps(summary, indent=2, default=str) + "\n")
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    trait_names = sorted(results[0].traits)
    w.writerow([f.name for f in fields(EpisodeResult) if f.name != "traits"] + trait_names)
    for r in results:
        row = asdict(r)
        traits = row.pop("traits")
        w.writerow(list(row.values()) + [traits[t] for t in trait_names])
    write_text(out / "episodes.csv", buf.getvalue())


def run(args: argparse.Namespace) -> int:
    """Run the rollouts, saving each episode as it ends; then write the summary and the table."""
    import os

    from envs.policies import make_policy
    from seamless_sim.errors import Interrupted

    if args.address is not None and args.mode != "ray":
        from seamless_sim.errors import InvalidInputError

        raise InvalidInputError(f"--address {args.address} joins a Ray cluster: it needs --mode ray")
    specs = specs_from_args(args)
    # A bad --policy fails now, not in the first episode.
    make_policy(args.policy, seed=args.seed, action_space=_action_space(args.env))
    settings = _settings(args)
    done = _prepare_out(args, settings)
    out: Path = args.out
    wanted = {s.seed for s in specs}
    done = {seed: r for seed, r in done.items() if seed in wanted}
    todo = [s for s in specs if s.seed not in done]
    if done:
        print(f"resuming {out}: {len(done)} of {len(specs)} episodes already finished")
    t0 = time.perf_counter()
    new: list[EpisodeResult] = []
    with open(out / EPISODES_LOG, "a", encoding="utf-8") as log:

        def save(i: int, result: EpisodeResult) -> None:
            log.write(json.dumps(asdict(result)) + "\n")
            log.flush()
            os.fsync(log.fileno())
            done[result.seed] = result
            new.append(result)

        try:
            run_episodes(todo, workers=args.workers, mode=args.mode, progress=not args.quiet, on_result=save,
                         address=args.address)  # fmt: skip
        except KeyboardInterrupt:
            raise Interrupted(f"{len(done)} of {len(specs)} episodes saved in {out}; the same command with "
                              "--resume finishes the run") from None  # fmt: skip
    wall = time.perf_counter() - t0
    results = [done[s.seed] for s in specs]
    summary = summarize(results)
    # Timing covers the episodes this invocation played (all of them, unless it resumed a run).
    summary["wall_time_s"] = wall
    summary["real_time_factor"] = sum(r.game_time for r in new) / wall if new else None
    summary["config"] = settings
    summary["run"] = {"workers": args.workers, "mode": args.mode, "address": args.address}
    _write_results(out, results, summary)
    for seed in sorted(set(args.video) | set(args.rrd)):
        from envs.recording import record_episode

        spec = next((s for s in specs if s.seed == seed), EpisodeSpec(seed, args.policy, args.env, specs[0].env_kwargs))
        _, paths = record_episode(spec, out, video=seed in args.video, rrd=seed in args.rrd)
        for p in paths:
            print(f"wrote {p}")
    lo, hi = summary["success_ci95"]
    print(f"{summary['episodes']} episodes, policy {args.policy}: success {100 * summary['success_rate']:.1f} % "
          f"(95 % CI {100 * lo:.1f}-{100 * hi:.1f}), outcomes {summary['outcomes']}, truncated {summary['truncated']}")  # fmt: skip
    if summary["decision_time_mean_s"] is not None:
        print(f"decision time: mean {summary['decision_time_mean_s']:.1f} s, median "
              f"{summary['decision_time_median_s']:.1f} s, 90th percentile {summary['decision_time_p90_s']:.1f} s")  # fmt: skip
    speed = f" (x{summary['real_time_factor']:.1f} real time)" if new else ""
    print(f"{wall:.1f} s wall for {sum(r.game_time for r in new):.0f} s of game time{speed}; wrote "
          f"{out / 'summary.json'}, {out / 'episodes.csv'}")  # fmt: skip
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``experiments/rollout.py`` (errors and Ctrl-C as in the ``seamless-sim`` command line)."""
    from seamless_sim import cli

    return cli.main(["rollout", *(sys.argv[1:] if argv is None else argv)])
