"""Ray backend of the episode runner: each ``EpisodeSpec`` plays as a task on an actor that reuses its env."""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import asdict
from typing import Any

from envs.episode import EpisodeResult, EpisodeSpec, env_key, make_env, run_episode
from seamless_sim.errors import InvalidInputError, SeamlessError
from seamless_sim.tasks import import_ray, joined_cluster

__all__ = ["RayEpisodeError", "import_ray", "run_episodes_ray", "shutdown_workers"]

_log = logging.getLogger(__name__)

# Episodes queued per actor: one playing, one waiting, so that an actor never idles while the driver reacts.
_QUEUE_PER_ACTOR = 2


class RayEpisodeError(SeamlessError, RuntimeError):
    """An episode failed on a Ray worker (the message names its seed and the worker's error)."""


class _EpisodeWorker:
    """Actor body: plays specs one after another on one env per (env_id, env_kwargs), made on first use.

    Reusing the env is exact: ``run_episode`` resets it with the spec's seed, which fixes the episode.
    """

    def __init__(self) -> None:
        self._envs: dict[str, Any] = {}

    def play(self, index: int, spec: EpisodeSpec) -> tuple[int, dict[str, Any]]:
        key = env_key(spec)
        if key not in self._envs:
            self._envs[key] = make_env(spec)
        return index, asdict(run_episode(spec, env=self._envs[key]))

    def close(self) -> None:
        for env in self._envs.values():
            env.close()
        self._envs.clear()


# Actors kept between calls on a cluster this process joined (key: the Ray job id), so that later calls skip
# the worker start, the imports and the env construction. A cluster started by a call goes down with it.
_ACTORS: dict[str, list[Any]] = {}
_ACTOR_CLASS: list[Any] = []


def _actors(ray: Any, n: int) -> list[Any]:
    if not _ACTOR_CLASS:
        _ACTOR_CLASS.append(ray.remote(num_cpus=1)(_EpisodeWorker))
    actors = _ACTORS.setdefault(ray.get_runtime_context().get_job_id(), [])
    while len(actors) < n:
        actors.append(_ACTOR_CLASS[0].remote())
    return actors[:n]


def shutdown_workers() -> None:
    """Stop the actors kept by :func:`run_episodes_ray` on the cluster this process has joined."""
    import ray

    if ray.is_initialized():
        for actor in _ACTORS.pop(ray.get_runtime_context().get_job_id(), []):
            ray.kill(actor)


def run_episodes_ray(
    specs: Sequence[EpisodeSpec],
    *,
    address: str | None = None,
    workers: int = 0,
    progress: bool = True,
    on_result: Callable[[int, EpisodeResult], None] | None = None,
) -> list[EpisodeResult]:
    """Run episodes on a Ray cluster and return their results in spec order (same results as ``run_episode``).

    One actor per worker CPU holds a reused env; specs are queued on the actors as they free up and each
    result is handed to ``on_result`` as soon as it arrives, so a caller can save it before the others finish.
    On a cluster the caller has joined (``ray.init`` before the call) the actors and their envs stay up for
    the next call (:func:`shutdown_workers` stops them); a cluster this call starts is shut down at its end.

    Args:
        specs: The episodes (any mix of env ids and kwargs).
        address: Cluster to join (``"auto"``, ``"HOST:6379"``, ``"ray://HOST:10001"``); None starts a local
            cluster for this call (or uses the one this process has already started with ``ray.init``).
        workers: Actors (0: one per CPU of the cluster).
        progress: Show a tqdm progress bar.
        on_result: Called as ``on_result(i, result)`` when episode ``specs[i]`` has finished.

    Returns:
        One result per spec, in spec order.

    Raises:
        InvalidInputError: Ray is not installed, or ``workers`` is negative.
        RayEpisodeError: An episode raised on a worker.
    """
    from tqdm import tqdm

    import_ray()  # the install hint comes first, as for every Ray entry point
    specs = list(specs)
    if workers < 0:
        raise InvalidInputError(f"workers must be >= 0, got {workers}")
    if not specs:
        return []
    with joined_cluster(address, workers) as (ray, started):
        results: list[EpisodeResult | None] = [None] * len(specs)
        bar = tqdm(total=len(specs), desc="episodes (ray)", unit="ep", disable=not progress)
        try:
            n_cpu = int(ray.cluster_resources().get("CPU", 1))
            n_actors = max(1, min(len(specs), workers or n_cpu))
            actors = _actors(ray, n_actors)
            queue = iter(range(len(specs)))
            pending: dict[Any, tuple[int, int]] = {}  # object ref -> (spec index, actor index)

            def submit(k: int) -> None:
                i = next(queue, None)
                if i is not None:
                    pending[actors[k].play.remote(i, specs[i])] = (i, k)

            for k in range(n_actors):
                for _ in range(_QUEUE_PER_ACTOR):
                    submit(k)
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                i, k = pending.pop(ready[0])
                try:
                    _, record = ray.get(ready[0])
                except ray.exceptions.RayError as exc:
                    seed = specs[i].seed
                    raise RayEpisodeError(f"episode seed {seed} failed on a Ray worker: {exc}") from None
                results[i] = EpisodeResult(**record)
                if on_result is not None:
                    on_result(i, results[i])
                bar.update(1)
                submit(k)
        except BaseException:
            shutdown_workers()  # an actor may be mid-episode; fresh ones next time
            raise
        finally:
            bar.close()
            if started:  # the cluster goes down with this call (joined_cluster); its actors first
                shutdown_workers()
    return results  # type: ignore[return-value]

