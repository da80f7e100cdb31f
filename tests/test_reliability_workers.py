"""Worker processes that stop answering or die: a bounded wait, one line naming the worker, the real reason."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

from envs import shards
from envs.errors import EnvError
from envs.shards import WorkerPool


class _Echo:
    """A worker's object: answers at once, or sleeps first."""

    def __init__(self, delay: float = 0.0) -> None:
        self.delay = delay

    def echo(self, x):
        time.sleep(self.delay)
        return x

    def close(self) -> None:
        pass


def _pool(n: int = 2, timeout: float = 1.5, **kw) -> WorkerPool:
    return WorkerPool(_Echo, [dict(kw) for _ in range(n)], context="fork", name="echo worker", reply_timeout=timeout)


def test_a_stopped_worker_gives_a_one_line_error_naming_it_and_its_state_not_a_hang():
    pool = _pool()
    try:
        assert pool.call("echo", [(1,), (2,)]) == [1, 2]
        pid = pool._procs[1].pid
        os.kill(pid, signal.SIGSTOP)
        t0 = time.monotonic()
        with pytest.raises(EnvError) as err:
            pool.call("echo", [(1,), (2,)])
        waited = time.monotonic() - t0
        msg = str(err.value)
        assert "\n" not in msg
        assert f"echo worker 1 (pid {pid}) sent no answer to echo() within 1.5 s" in msg
        assert "stopped" in msg
        assert waited < 30  # bounded (the timeout is 1.5 s); without it the call never returned
        with pytest.raises(EnvError, match=r"sent no answer to echo\(\).*stopped"):  # later calls: same reason
            pool.call("echo", [(1,), (2,)])
    finally:
        pool.close()  # kills the stopped worker too (SIGTERM alone would stay pending)
    assert not any(p.is_alive() for p in pool._procs)


def test_a_slow_worker_within_the_timeout_is_fine_and_a_slower_one_is_named():
    pool = _pool(timeout=5.0, delay=0.2)
    try:
        assert pool.call("echo", [("a",), ("b",)]) == ["a", "b"]
    finally:
        pool.close()
    pool = _pool(timeout=0.3, delay=2.0)
    try:
        with pytest.raises(EnvError, match=r"echo worker 0 \(pid \d+\) sent no answer to echo\(\) within 0.3 s; "
                                           r"it is (sleeping|running)"):  # fmt: skip
            pool.call("echo", [("a",), ("b",)])
    finally:
        pool.close()


def test_after_a_killed_worker_every_later_call_gives_the_real_reason():
    pool = _pool()
    try:
        pid = pool._procs[0].pid
        os.kill(pid, signal.SIGKILL)
        for _ in range(3):
            with pytest.raises(EnvError) as err:
                pool.call("echo", [(1,), (2,)])
            assert f"echo worker 0 (pid {pid}) died (was killed by SIGKILL)" in str(err.value)
            assert "interrupted" not in str(err.value)
    finally:
        pool.close()


@pytest.mark.parametrize("bad", [0, -1, float("nan"), "5", True])
def test_the_reply_timeout_is_checked(bad):
    with pytest.raises(EnvError, match="reply_timeout"):
        WorkerPool(_Echo, [{}], context="fork", reply_timeout=bad)


def test_the_default_reply_timeout_is_bounded():
    assert 0 < shards.REPLY_TIMEOUT_S < float("inf") and shards.START_TIMEOUT_S >= shards.REPLY_TIMEOUT_S
    pool = _pool(timeout=None)
    try:
        assert pool.reply_timeout == shards.REPLY_TIMEOUT_S
    finally:
        pool.close()


@pytest.mark.slow
def test_a_stopped_worker_of_the_native_vector_env_does_not_hang_step():
    from envs.vector import GuessingGameVectorEnv

    venv = GuessingGameVectorEnv(2, n_workers=2, face_images=False)
    try:
        venv.reset(seed=0)
        venv.step(np.array([0, 1]))
        venv._games.pool.reply_timeout = 3.0  # the default (minutes) would make a slow test
        pid = venv._games.pool._procs[1].pid
        os.kill(pid, signal.SIGSTOP)
        with pytest.raises(ValueError, match=rf"worker 1 \(pid {pid}\) sent no answer to \w+\(\) within 3 s; "
                                             r"it is stopped"):  # fmt: skip
            venv.step(np.array([0, 1]))
        with pytest.raises(ValueError, match="sent no answer"):
            venv.step(np.array([0, 1]))
    finally:
        venv.close()
    assert venv.closed
