"""Run one function over many argument sets, serially in this process or as Ray tasks, results in order."""

from __future__ import annotations

import logging
import pickle
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import Any

from seamless_sim.errors import InvalidInputError, SeamlessError

__all__ = ["MODES", "TaskError", "import_ray", "joined_cluster", "map_tasks", "ray_init_options"]

MODES = ("serial", "ray")
_INSTALL_HINT = "Ray is not installed; `pip install 'seamless-sim[ray]'` adds it"
# Tasks in flight per cluster CPU: one running, one queued, so that a worker never idles while the driver
# handles a result; the bound keeps the driver's memory flat however many tasks there are.
_IN_FLIGHT_PER_CPU = 2


class TaskError(SeamlessError, RuntimeError):
    """A task raised; the message names the task and gives the task's own error in one line."""


def import_ray() -> Any:
    """The ``ray`` module, or an :class:`InvalidInputError` that says how to install it."""
    try:
        import ray
    except ImportError:
        raise InvalidInputError(_INSTALL_HINT) from None
    return ray


def ray_init_options(address: str | None = None, workers: int = 0) -> dict[str, Any]:
    """Keyword arguments of ``ray.init`` for the project's Ray backends.

    No dashboard, the workers' output kept in their log files rather than echoed by the driver, Ray's own
    messages at WARNING and up.

    Args:
        address: Cluster to join (``"auto"``, ``"HOST:6379"``, ``"ray://HOST:10001"``); None: a local one.
        workers: CPUs of a local cluster (0: every core); ignored when joining a cluster.

    Returns:
        The options, ``address`` included.
    """
    init: dict[str, Any] = {
        "address": address,
        "include_dashboard": False,
        "log_to_driver": False,
        "logging_level": logging.WARNING,
    }
    if address is None:
        init["num_cpus"] = workers or None
    return init


@contextmanager
def joined_cluster(address: str | None = None, workers: int = 0) -> Iterator[tuple[Any, bool]]:
    """Join (or start) a Ray cluster for a block; yields ``(ray, started)``.

    A cluster this process has already joined (``ray.init`` before the block) is used as it is and stays up;
    otherwise the block joins ``address`` (None: starts a local cluster of ``workers`` CPUs) and shuts Ray
    down at its end.

    Raises:
        InvalidInputError: Ray is not installed.
    """
    ray = import_ray()
    started = not ray.is_initialized()
    if started:
        ray.init(**ray_init_options(address, workers))
    try:
        yield ray, started
    finally:
        if started:
            ray.shutdown()


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def map_tasks(
    fn: Callable[..., Any],
    tasks: Sequence[Mapping[str, Any]],
    *,
    mode: str = "serial",
    common: Mapping[str, Any] | None = None,
    names: Sequence[str] | None = None,
    address: str | None = None,
    workers: int = 0,
    max_in_flight: int = 0,
    progress: bool = True,
    desc: str = "tasks",
    on_result: Callable[[int, Any], None] | None = None,
    stats: dict[str, Any] | None = None,
) -> list[Any]:
    """Call ``fn(**tasks[i], **common)`` for every task and return the results in task order.

    ``serial`` runs the calls one after another in this process (Ray is not needed). ``ray`` runs each call
    as a Ray task of one CPU (``num_cpus=1``): ``fn`` and ``common`` are shipped once (object store), each
    task's own arguments with its task, at most ``max_in_flight`` tasks at a time. Either way each result is
    handed to ``on_result(i, result)`` as soon as it is there (in task order when serial, in completion order
    on Ray), so that a caller can save it before the others finish.

    On a cluster the caller has joined (``ray.init`` before the call) the call leaves Ray as it found it;
    otherwise it joins ``address`` (None: starts a local cluster of ``workers`` CPUs) and shuts Ray down at
    its end.

    Args:
        fn: A module-level function (picklable by reference or by cloudpickle) of keyword arguments.
        tasks: Each task's keyword arguments (picklable).
        mode: ``"serial"`` or ``"ray"``.
        common: Keyword arguments shared by every task.
        names: A short name per task for progress and errors (default: ``"task i"``).
        address: With ``mode="ray"``: the cluster to join.
        workers: With ``mode="ray"`` and ``address=None``: CPUs of the local cluster (0: every core).
        max_in_flight: With ``mode="ray"``: tasks submitted at a time (0: twice the cluster's CPUs).
        progress: Show a tqdm progress bar.
        desc: The progress bar's label.
        on_result: Called as ``on_result(i, result)`` when task ``i`` has finished.
        stats: If given, filled with ``mode``, ``tasks``, ``cpus`` (Ray: the cluster's), ``cluster_start_s``
            (joining or starting the cluster; 0 when joined before the call or serial), ``tasks_s`` (from the
            first submission to the last result) and ``bytes`` (pickled sizes: ``function`` and ``common``,
            shipped once on Ray, and the largest ``task`` arguments and ``result``).

    Returns:
        ``fn``'s return value per task, in task order.

    Raises:
        InvalidInputError: Unknown mode, negative ``workers`` or ``max_in_flight``, names of the wrong length,
            or Ray not installed for ``mode="ray"``.
        TaskError: A task raised (the message names it); on Ray, the tasks still queued are cancelled.
    """
    from tqdm import tqdm

    tasks, names = _checked_tasks(tasks, names, mode, workers, max_in_flight)
    common = dict(common or {})
    results: list[Any] = [None] * len(tasks)
    if not tasks:
        return results
    t_call = time.perf_counter()
    timing = {"cluster_start_s": 0.0, "cpus": 1}

    def done(i: int, result: Any, bar: Any) -> None:
        results[i] = result
        if on_result is not None:
            on_result(i, result)
        bar.update(1)

    if mode == "serial":
        with tqdm(total=len(tasks), desc=desc, disable=not progress) as bar:
            _run_serial(fn, tasks, common, names, desc, lambda i, result: done(i, result, bar))
        if stats is not None:
            _fill_stats(stats, "serial", timing, time.perf_counter() - t_call, fn, tasks, common, results)
        return results

    with (
        joined_cluster(address, workers) as (ray, started),
        tqdm(total=len(tasks), desc=desc, disable=not progress) as bar,
    ):
        timing["cluster_start_s"] = time.perf_counter() - t_call if started else 0.0
        timing["cpus"] = int(ray.cluster_resources().get("CPU", 1))
        t_call = time.perf_counter()
        limit = max_in_flight or _IN_FLIGHT_PER_CPU * max(1, timing["cpus"])
        _run_ray(ray, fn, tasks, common, names, desc, limit, lambda i, result: done(i, result, bar))
        if stats is not None:
            _fill_stats(stats, "ray", timing, time.perf_counter() - t_call, fn, tasks, common, results)
    return results


def _checked_tasks(
    tasks: Sequence[Mapping[str, Any]],
    names: Sequence[str] | None,
    mode: str,
    workers: int,
    max_in_flight: int,
) -> tuple[list[Mapping[str, Any]], list[str]]:
    """The tasks and their names as lists, after checking :func:`map_tasks`' arguments."""
    if mode not in MODES:
        raise InvalidInputError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    if workers < 0 or max_in_flight < 0:
        raise InvalidInputError(f"workers and max_in_flight must be >= 0, got {workers}, {max_in_flight}")
    tasks = list(tasks)
    names = [f"task {i}" for i in range(len(tasks))] if names is None else list(names)
    if len(names) != len(tasks):
        raise InvalidInputError(f"{len(names)} names for {len(tasks)} tasks")
    return tasks, names


def _run_serial(
    fn: Callable[..., Any],
    tasks: list[Mapping[str, Any]],
    common: dict[str, Any],
    names: list[str],
    desc: str,
    done: Callable[[int, Any], None],
) -> None:
    """Call the tasks one after another in this process, handing each result to ``done(i, result)``."""
    for i, kwargs in enumerate(tasks):
        try:
            result = fn(**kwargs, **common)
        except Exception as exc:
            raise TaskError(f"{desc}: {names[i]} failed: {_one_line(exc)}") from exc
        done(i, result)


def _run_ray(
    ray: Any,
    fn: Callable[..., Any],
    tasks: list[Mapping[str, Any]],
    common: dict[str, Any],
    names: list[str],
    desc: str,
    limit: int,
    done: Callable[[int, Any], None],
) -> None:
    """Run the tasks as Ray tasks of one CPU, at most ``limit`` in flight, ``done(i, result)`` as each ends.

    On an error (or an interrupt) the tasks still queued are cancelled.
    """
    remote = ray.remote(num_cpus=1)(fn)
    shared = {k: ray.put(v) for k, v in common.items()}  # top-level refs reach the task as their values
    queue = iter(range(len(tasks)))
    pending: dict[Any, int] = {}  # object ref -> task index

    def submit() -> None:
        i = next(queue, None)
        if i is not None:
            pending[remote.remote(**tasks[i], **shared)] = i

    for _ in range(limit):
        submit()
    try:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            i = pending.pop(ready[0])
            try:
                result = ray.get(ready[0])
            except ray.exceptions.RayError as exc:
                cause = _one_line(getattr(exc, "cause", None) or exc)
                raise TaskError(f"{desc}: {names[i]} failed on a Ray worker: {cause}") from None
            done(i, result)
            submit()
    except BaseException:
        for ref in pending:  # on a cluster that stays up, the queued tasks would run on for nothing
            ray.cancel(ref)
        raise


def _fill_stats(
    stats: dict[str, Any],
    mode: str,
    timing: dict[str, Any],
    tasks_s: float,
    fn: Callable[..., Any],
    tasks: list[Any],
    common: Mapping[str, Any],
    results: list[Any],
) -> None:
    """Fill :func:`map_tasks`' ``stats`` (see there)."""
    stats.update(mode=mode, tasks=len(tasks), **timing, tasks_s=tasks_s)
    stats["bytes"] = _sizes(fn, tasks, common, results)


def _sizes(fn: Callable[..., Any], tasks: list[Any], common: Mapping[str, Any], results: list[Any]) -> dict:
    """Pickled sizes [bytes]: function (as Ray ships it; None without Ray), common, largest task, result."""
    try:  # Ray ships a function by value when its module is __main__ (a script)
        from ray import cloudpickle
    except ImportError:
        cloudpickle = None
    return {
        "function": None if cloudpickle is None else len(cloudpickle.dumps(fn)),
        "common": len(pickle.dumps(dict(common))),
        "task": max(len(pickle.dumps(dict(kw))) for kw in tasks),
        "result": max(len(pickle.dumps(r)) for r in results),
    }
