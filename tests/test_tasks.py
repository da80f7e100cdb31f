"""seamless_sim.tasks: results in task order, on_result, errors that name the task, serial without Ray."""

import sys
import time

import pytest

from seamless_sim.errors import InvalidInputError, SeamlessError
from seamless_sim.tasks import TaskError, map_tasks


def _power(x: int, p: int = 2, delay: float = 0.0) -> tuple[int, int]:
    time.sleep(delay)  # later tasks finish first on Ray: the results must still come back in task order
    return x, x**p


def _fail_on_three(x: int) -> int:
    if x == 3:
        raise ValueError("three is\nnot allowed")
    return x


@pytest.fixture(scope="module")
def ray_cluster():
    """A local Ray cluster of 2 CPUs, started by the caller (the tests), shared by this module's tests."""
    ray = pytest.importorskip("ray")
    from ray import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this test module
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_serial_results_in_order_and_on_result():
    seen: list[tuple[int, tuple[int, int]]] = []
    tasks = [{"x": x} for x in range(5)]
    out = map_tasks(_power, tasks, common={"p": 3}, progress=False,
                    on_result=lambda i, r: seen.append((i, r)))  # fmt: skip
    assert out == [(x, x**3) for x in range(5)]
    assert seen == list(enumerate(out))


def test_stats():
    stats: dict = {}
    map_tasks(_power, [{"x": x} for x in range(3)], common={"p": 3}, progress=False, stats=stats)
    assert stats["mode"] == "serial" and stats["tasks"] == 3 and stats["tasks_s"] >= 0
    assert stats["bytes"]["task"] > 0 and stats["bytes"]["result"] > 0


def test_serial_needs_no_ray(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    assert map_tasks(_power, [{"x": 2}], progress=False) == [(2, 4)]
    with pytest.raises(InvalidInputError, match=r"seamless-sim\[ray\]"):
        map_tasks(_power, [{"x": 2}], mode="ray", progress=False)


def test_serial_error_names_the_task():
    names = [f"x={x}" for x in range(5)]
    with pytest.raises(TaskError, match=r"^squares: x=3 failed: ValueError: three is not allowed$") as info:
        map_tasks(_fail_on_three, [{"x": x} for x in range(5)], names=names, desc="squares", progress=False)
    assert isinstance(info.value, SeamlessError) and isinstance(info.value.__cause__, ValueError)


def test_bad_arguments():
    with pytest.raises(InvalidInputError, match="mode"):
        map_tasks(_power, [{"x": 1}], mode="threads")
    with pytest.raises(InvalidInputError, match="names"):
        map_tasks(_power, [{"x": 1}], names=["a", "b"])
    assert map_tasks(_power, [], mode="ray") == []  # nothing to do: no cluster either


@pytest.mark.extras
def test_ray_cluster_started_by_the_call_goes_down(monkeypatch):
    ray = pytest.importorskip("ray")
    if ray.is_initialized():
        pytest.skip("a cluster is up in this process")
    from ray import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    assert map_tasks(_power, [{"x": x} for x in range(3)], mode="ray", workers=2, progress=False) == [
        (0, 0), (1, 1), (2, 4)]  # fmt: skip
    assert not ray.is_initialized()


@pytest.mark.extras
def test_ray_results_in_task_order(ray_cluster):
    tasks = [{"x": x, "delay": 0.3 if x < 2 else 0.0} for x in range(6)]
    seen: list[int] = []
    stats: dict = {}
    out = map_tasks(_power, tasks, mode="ray", common={"p": 3}, max_in_flight=3, progress=False,
                    on_result=lambda i, r: seen.append(i), stats=stats)  # fmt: skip
    assert stats["mode"] == "ray" and stats["cpus"] == 2 and stats["cluster_start_s"] == 0.0
    assert stats["bytes"]["function"] > 0
    assert out == map_tasks(_power, tasks, common={"p": 3}, progress=False)
    assert sorted(seen) == list(range(6))
    assert ray_cluster.is_initialized()  # a cluster the caller started stays up


@pytest.mark.extras
def test_ray_error_names_the_task(ray_cluster):
    names = [f"x={x}" for x in range(5)]
    msg = r"^squares: x=3 failed on a Ray worker: ValueError: three is not allowed$"
    with pytest.raises(TaskError, match=msg):
        map_tasks(_fail_on_three, [{"x": x} for x in range(5)], mode="ray", names=names, desc="squares",
                  progress=False)  # fmt: skip
    assert ray_cluster.is_initialized()
    assert map_tasks(_power, [{"x": 4}], mode="ray", progress=False) == [(4, 16)]  # still usable


def test_public_names_import():
    import envs.distributed
    import seamless_sim.tasks

    for module in (seamless_sim.tasks, envs.distributed):
        for name in module.__all__:
            assert getattr(module, name) is not None
    assert envs.distributed.import_ray is seamless_sim.tasks.import_ray  # one home, importable from both
