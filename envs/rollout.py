"""Batch rollouts: many ``EpisodeSpec`` on a Gymnasium vector env (or serially, or on Ray), and their summary.

``run_episodes(specs, workers=...)`` runs a list of specs on a ``gymnasium.vector.AsyncVectorEnv`` (one
process per core; ``mode="sync"``: one process, ``"native"``: the native vector env, ``"ray"``: a Ray cluster)
with one policy per sub-environment and returns the results in spec order: a spec gives bit-identical results
in every mode, equal to ``envs.episode.run_episode(spec)``. The ``seamless-sim rollout`` command
(``seamless_sim.commands.rollout``) runs it from the command line.
"""

from __future__ import annotations

import functools
import math
import multiprocessing
import os
import signal
import warnings
from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from tqdm import tqdm

from envs.distributed import run_episodes_ray
from envs.episode import (
    EpisodeResult,
    EpisodeSpec,
    env_key,
    episode_result,
    make_env,
    public_info,
    run_episode,
)
from envs.errors import EnvError
from envs.person import GamePersonTraits
from envs.policies import make_policy

# EpisodeSpec, EpisodeResult and run_episode live in envs.episode; importable from here as before.
__all__ = ["EpisodeResult", "EpisodeSpec", "run_episode", "run_episodes", "summarize", "wilson_interval"]

_NATIVE_GAMES = 16  # games of the native vector env when workers is 0


def run_episodes(specs: Sequence[EpisodeSpec], *, workers: int = 0, mode: str = "async", progress: bool = True,
                 on_result: Callable[[int, EpisodeResult], None] | None = None,
                 address: str | None = None, processes: int = 1) -> list[EpisodeResult]:  # fmt: skip
    """Run episodes on a Gymnasium vector env (one sub-env per worker) and return results in spec order.

    All specs must share ``env_id`` and ``env_kwargs`` (one vector env serves them). Each sub-env runs one spec
    at a time with its own policy; when it ends, the sub-env is reset with the next spec's seed
    (``autoreset_mode=DISABLED`` and ``reset_mask``), so every episode is exactly ``run_episode(spec)``.

    Args:
        specs: The episodes.
        workers: Sub-environments (0: one per CPU core).
        mode: ``"async"`` (``AsyncVectorEnv``, one process each), ``"sync"`` (``SyncVectorEnv``),
            ``"native"`` (the native vector env ``envs.vector``: ``workers`` games, 0: up to
            16 per process; the same episodes, faster), ``"serial"`` (a plain loop over ``run_episode`` with one reused env) or
            ``"ray"`` (Ray tasks on a
            local or remote cluster, :func:`envs.distributed.run_episodes_ray`; any mix of env kwargs).
        progress: Show a tqdm progress bar.
        on_result: Called as ``on_result(i, result)`` as soon as episode ``specs[i]`` has finished (episodes
            finish out of order in vector modes), e.g. to save it before the others are done.
        address: Ray cluster to join in ``mode="ray"`` (None: a local cluster).
        processes: With ``mode="native"``: processes the games are spread over (the native env's
            ``n_workers``, one per free core; the same episodes).
    """
    specs = list(specs)
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise EnvError(f"processes must be an int >= 1, got {processes!r}")
    if processes > 1 and mode != "native":
        raise EnvError(f"processes spreads the native vector env over processes: it needs mode='native', not {mode!r}")
    if mode == "ray":
        return run_episodes_ray(specs, address=address, workers=workers, progress=progress, on_result=on_result)
    if address is not None:
        raise EnvError("address is a Ray cluster address: it needs mode='ray'")
    if not specs:
        return []
    if len({env_key(s) for s in specs}) != 1:
        raise EnvError("run_episodes needs one env_id and env_kwargs for all specs (run groups separately)")
    if mode not in ("async", "sync", "native", "serial"):
        raise EnvError(f"mode must be 'async', 'sync', 'native', 'serial' or 'ray', got {mode!r}")
    bar = tqdm(total=len(specs), desc="episodes", unit="ep", disable=not progress)
    results: list[EpisodeResult | None] = [None] * len(specs)
    if mode == "serial":
        return _run_serial(specs, results, on_result, bar)
    venv, n_env = _vector_env(specs, mode, workers, processes)
    interrupted = False
    try:
        _run_vector(venv, n_env, specs, results, on_result, bar)
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        bar.close()
        if interrupted and mode == "async":
            # The workers ignore Ctrl-C and finish their step; closing waits for it without Gymnasium's warning
            # about the pending call (the caller reports the interruption in one line).
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                venv.close()
        else:
            venv.close()
    return results  # type: ignore[return-value]


def _run_serial(specs: list[EpisodeSpec], results: list[EpisodeResult | None],
                on_result: Callable[[int, EpisodeResult], None] | None, bar: tqdm) -> list[EpisodeResult]:  # fmt: skip
    """``mode="serial"``: one env reused by ``run_episode`` for every spec in turn; closes the env and bar."""
    env = make_env(specs[0])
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


def _vector_env(specs: list[EpisodeSpec], mode: str, workers: int, processes: int) -> tuple[Any, int]:
    """The vector env of ``mode`` (native, async or sync) for the specs' env, and its number of sub-envs."""
    spec0 = specs[0]
    if mode == "native":
        n_env = min(len(specs), workers if workers > 0 else _NATIVE_GAMES * processes)
        venv = gym.make_vec(spec0.env_id, num_envs=n_env, vectorization_mode="vector_entry_point",
                            autoreset_mode=AutoresetMode.DISABLED, n_workers=min(processes, n_env),
                            **spec0.env_kwargs)  # fmt: skip
    else:
        n_env = min(len(specs), workers if workers > 0 else (os.cpu_count() or 1))
        vec_cls = gym.vector.AsyncVectorEnv if mode == "async" else gym.vector.SyncVectorEnv
        make = functools.partial(_make_worker_env, spec0) if mode == "async" else functools.partial(make_env, spec0)
        venv = vec_cls([make for _ in range(n_env)], autoreset_mode=AutoresetMode.DISABLED)
    return venv, n_env


def _run_vector(venv: Any, n_env: int, specs: list[EpisodeSpec], results: list[EpisodeResult | None],
                on_result: Callable[[int, EpisodeResult], None] | None, bar: tqdm) -> None:  # fmt: skip
    """Step every sub-env with its spec's policy; a finished one is reset with the next spec (or idles).

    Fills ``results`` in spec order; the caller closes ``venv`` and ``bar``.
    """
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
            policies[k](_index(obs, k), public_info(_index(infos, k))) if slot[k] >= 0 else idle for k in range(n_env)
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
                traits = GamePersonTraits(**info_k["traits"])  # traits travel in info
                results[i] = episode_result(specs[i], traits, info_k, float(totals[k]), int(steps[k]),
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


def _make_worker_env(spec: EpisodeSpec) -> gym.Env:
    """A sub-env of ``AsyncVectorEnv``, built in its worker process, which leaves Ctrl-C to the parent.

    A terminal's Ctrl-C reaches every process of the foreground group; a worker that took it would print its
    traceback and die mid-step. Ignoring it there lets the parent stop the run and close the workers.
    (``AsyncVectorEnv`` also calls this once in the parent, for the spaces: that one keeps its Ctrl-C.)
    """
    if multiprocessing.parent_process() is not None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return make_env(spec)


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
        raise EnvError("no results to summarize")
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
