"""Headless guessing-game rollouts: one pure episode runner, and a Gymnasium vector-env pool that runs many.

``run_episode(spec)`` plays one fully specified episode (the seed fixes the person, their hidden preference
and every noise source) and returns an ``EpisodeResult``; it needs nothing but the spec, so a distributed engine
can ship specs to workers and call it there. ``run_episodes(specs, workers=...)`` runs a list of specs on a
``gymnasium.vector.AsyncVectorEnv`` (one process per core; ``mode="sync"`` for one process) with one policy per
sub-environment, and returns the same results in spec order: a spec gives bit-identical results either way.

This module is also the ``seamless-sim rollout`` command (and ``experiments/rollout.py``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["EpisodeResult", "EpisodeSpec", "run_episode", "run_episodes", "summarize"]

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
        policy = make_policy(spec.policy, seed=spec.seed, **spec.policy_kwargs)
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


def run_episodes(specs: Sequence[EpisodeSpec], *, workers: int = 0, mode: str = "async",
                 progress: bool = True) -> list[EpisodeResult]:  # fmt: skip
    """Run episodes on a Gymnasium vector env (one sub-env per worker) and return results in spec order.

    All specs must share ``env_id`` and ``env_kwargs`` (one vector env serves them). Each sub-env runs one spec
    at a time with its own policy; when it ends, the sub-env is reset with the next spec's seed
    (``autoreset_mode=DISABLED`` and ``reset_mask``), so every episode is exactly ``run_episode(spec)``.

    Args:
        specs: The episodes.
        workers: Sub-environments (0: one per CPU core).
        mode: ``"async"`` (``AsyncVectorEnv``, one process each), ``"sync"`` (``SyncVectorEnv``) or
            ``"serial"`` (a plain loop over ``run_episode`` with one reused env).
        progress: Show a tqdm progress bar.
    """
    import os

    from tqdm import tqdm

    from envs.policies import make_policy

    specs = list(specs)
    if not specs:
        return []
    if len({(s.env_id, json.dumps(s.env_kwargs, sort_keys=True, default=repr)) for s in specs}) != 1:
        raise ValueError("run_episodes needs one env_id and env_kwargs for all specs (run groups separately)")
    if mode not in ("async", "sync", "serial"):
        raise ValueError(f"mode must be 'async', 'sync' or 'serial', got {mode!r}")
    bar = tqdm(total=len(specs), desc="episodes", unit="ep", disable=not progress)
    results: list[EpisodeResult | None] = [None] * len(specs)
    if mode == "serial":
        env = _make_env(specs[0])
        try:
            for i, s in enumerate(specs):
                results[i] = run_episode(s, env=env)
                bar.update(1)
        finally:
            env.close()
            bar.close()
        return results  # type: ignore[return-value]
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    import envs  # noqa: F401

    n_env = min(len(specs), workers if workers > 0 else (os.cpu_count() or 1))
    vec_cls = gym.vector.AsyncVectorEnv if mode == "async" else gym.vector.SyncVectorEnv
    spec0 = specs[0]
    venv = vec_cls([lambda: _make_env(spec0) for _ in range(n_env)], autoreset_mode=AutoresetMode.DISABLED)
    try:
        slot = list(range(n_env))  # spec index per sub-env, -1 idle
        next_spec = n_env
        seeds = [specs[i].seed for i in slot]
        obs, infos = venv.reset(seed=seeds)
        policies = [make_policy(specs[i].policy, seed=specs[i].seed, **specs[i].policy_kwargs) for i in slot]
        totals = np.zeros(n_env)
        steps = np.zeros(n_env, dtype=int)
        while any(s >= 0 for s in slot):
            actions = np.array([
                policies[k](_index(obs, k), _public(_index(infos, k))) if slot[k] >= 0 else 0 for k in range(n_env)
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
                    bar.update(1)
                totals[k], steps[k] = 0.0, 0
                reset_mask[k] = True
                if next_spec < len(specs):
                    slot[k] = next_spec
                    new_seeds[k] = specs[next_spec].seed
                    policies[k] = make_policy(specs[next_spec].policy, seed=specs[next_spec].seed,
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


def summarize(results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """Success rate (with a 95 % Wilson interval), decision times and outcome counts."""
    n = len(results)
    if n == 0:
        raise ValueError("no results to summarize")
    k = sum(r.success for r in results)
    p = k / n
    z = 1.959963984540054
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    times = np.array([r.decision_time for r in results if r.decision_time is not None], dtype=float)
    return {
        "episodes": n,
        "success_rate": p,
        "success_ci95": [centre - half, centre + half],
        "outcomes": dict(Counter(str(r.outcome) for r in results)),
        "truncated": sum(r.truncated for r in results),
        "decision_time_mean_s": float(times.mean()) if times.size else None,
        "decision_time_median_s": float(np.median(times)) if times.size else None,
        "decision_time_p90_s": float(np.percentile(times, 90)) if times.size else None,
        "mean_return": float(np.mean([r.episode_return for r in results])),
        "game_time_total_s": float(sum(r.game_time for r in results)),
    }


# --------------------------------------------------------------------------------------------- command
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``seamless-sim rollout`` / ``experiments/rollout.py``."""
    parser.add_argument("--episodes", type=int, default=20, help="number of episodes (seeds seed .. seed+N-1)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument("--policy", choices=("thesis", "random"), default="thesis")
    parser.add_argument("--env", default="Seamless/GuessingGame-v0", help="environment id")
    parser.add_argument("--workers", type=int, default=0, help="vector-env workers (0: one per core)")
    parser.add_argument("--mode", choices=("async", "sync", "serial"), default="async")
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
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def specs_from_args(args: argparse.Namespace) -> list[EpisodeSpec]:
    """The episode specs an argument namespace asks for."""
    from envs.guessing_game_v0 import GameConfig
    from envs.person import PersonTraitRanges

    if args.episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
    ranges: dict[str, tuple[float, float]] = {}
    if args.preference is not None:
        if not 0.0 <= args.preference <= 1.0:
            raise ValueError(f"--preference must be in [0, 1], got {args.preference}")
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


def run(args: argparse.Namespace) -> int:
    """Run the rollouts, print and save the summary."""
    specs = specs_from_args(args)
    t0 = time.perf_counter()
    results = run_episodes(specs, workers=args.workers, mode=args.mode, progress=not args.quiet)
    wall = time.perf_counter() - t0
    summary = summarize(results)
    summary["wall_time_s"] = wall
    summary["real_time_factor"] = summary["game_time_total_s"] / wall
    summary["config"] = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()
                         if k not in ("_run",)}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
    with open(args.out / "episodes.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        trait_names = sorted(results[0].traits)
        w.writerow([f.name for f in fields(EpisodeResult) if f.name != "traits"] + trait_names)
        for r in results:
            row = asdict(r)
            traits = row.pop("traits")
            w.writerow(list(row.values()) + [traits[t] for t in trait_names])
    for seed in sorted(set(args.video) | set(args.rrd)):
        from envs.recording import record_episode

        spec = next((s for s in specs if s.seed == seed), EpisodeSpec(seed, args.policy, args.env, specs[0].env_kwargs))
        _, paths = record_episode(spec, args.out, video=seed in args.video, rrd=seed in args.rrd)
        for p in paths:
            print(f"wrote {p}")
    lo, hi = summary["success_ci95"]
    print(f"{summary['episodes']} episodes, policy {args.policy}: success {100 * summary['success_rate']:.1f} % "
          f"(95 % CI {100 * lo:.1f}-{100 * hi:.1f}), outcomes {summary['outcomes']}, truncated {summary['truncated']}")  # fmt: skip
    if summary["decision_time_mean_s"] is not None:
        print(f"decision time: mean {summary['decision_time_mean_s']:.1f} s, median "
              f"{summary['decision_time_median_s']:.1f} s, 90th percentile {summary['decision_time_p90_s']:.1f} s")  # fmt: skip
    print(f"{wall:.1f} s wall for {summary['game_time_total_s']:.0f} s of game time "
          f"(x{summary['real_time_factor']:.1f} real time); wrote {args.out / 'summary.json'}, {args.out / 'episodes.csv'}")  # fmt: skip
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``experiments/rollout.py``."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    return run(parser.parse_args(argv))
