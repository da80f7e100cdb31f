"""Worker processes that each hold one object and answer method calls on it, all shards called at once.

A native vector env spread over several cores keeps one shard of its games in each worker
(``GuessingGameVectorEnv(..., n_workers=k)``). :class:`WorkerPool` is the plumbing: it starts the workers, builds
each one's object there, sends every worker its call at once, waits for all the answers, and turns a worker's
exception or death into an exception in the caller.
"""

from __future__ import annotations

import multiprocessing as mp
import pickle
import signal
import time
from collections.abc import Callable, Sequence
from typing import Any

from envs.errors import EnvError

__all__ = ["REPLY_TIMEOUT_S", "START_TIMEOUT_S", "WORKER_CONTEXTS", "WorkerPool"]

WORKER_CONTEXTS = ("spawn", "forkserver", "fork")
_POLL_S = 0.5  # how often a waiting caller checks that the worker it waits for is still alive
# How long a caller waits for one worker's answer [s] before it gives up on the pool: far above a step or a
# render of 16 games on a busy machine (well under 1 s), so only a stopped, deadlocked or swapping worker hits it.
REPLY_TIMEOUT_S = 300.0
START_TIMEOUT_S = 600.0  # building a worker's object (spawn re-imports torch and MuJoCo) [s]
_STATES = {"R": "running", "S": "sleeping", "D": "in uninterruptible I/O wait", "T": "stopped (SIGSTOP or SIGTSTP)",
           "t": "stopped by a debugger", "Z": "a zombie", "X": "dead", "I": "idle"}  # fmt: skip


def _process_state(pid: int | None) -> str:
    """A worker's scheduler state from ``/proc`` (Linux), e.g. ``"stopped (SIGSTOP or SIGTSTP)"``."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as fh:
            code = fh.read().rpartition(")")[2].split()[0]
    except (OSError, IndexError):
        return "in an unknown state"
    return _STATES.get(code, f"in state {code!r}")


def _portable(exc: BaseException) -> BaseException:
    """``exc`` itself when it pickles, else a RuntimeError with its type and message."""
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:  # an exception whose arguments do not pickle
        return RuntimeError(f"{type(exc).__name__}: {exc}")


def _serve(conn: Any, build: Callable[..., Any], kwargs: dict[str, Any]) -> None:
    """A worker's loop: build the object, then answer ``(method, args)`` until ``close`` or the caller is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the caller's to handle; it closes the workers
    try:
        obj = build(**kwargs)
    except BaseException as exc:  # noqa: BLE001 - every failure goes back to the caller
        conn.send(("error", _portable(exc)))
        conn.close()
        return
    conn.send(("ok", None))
    while True:
        try:
            method, args = conn.recv()
        except (EOFError, OSError):  # the caller is gone
            break
        try:
            result = getattr(obj, method)(*args)
        except BaseException as exc:  # noqa: BLE001
            conn.send(("error", _portable(exc)))
        else:
            conn.send(("ok", result))
        if method == "close":
            break
    conn.close()


class WorkerPool:
    """One worker process per entry of ``kwargs``, each holding ``build(**kwargs[j])``.

    Args:
        build: A picklable callable (a class or module-level function) that makes a worker's object.
        kwargs: One keyword dict per worker.
        context: The ``multiprocessing`` start method: ``"spawn"`` (default; safe with torch and MuJoCo
            loaded), ``"forkserver"`` or ``"fork"``.
        name: What the workers hold, for error messages.
        reply_timeout: Seconds a call waits for a worker's answer before it raises (None:
            :data:`REPLY_TIMEOUT_S`); the object's construction gets :data:`START_TIMEOUT_S` or this,
            whichever is longer.

    Raises:
        EnvError: Bad arguments.
        Exception: Whatever ``build`` raised in a worker (every started worker is stopped first).
    """

    def __init__(self, build: Callable[..., Any], kwargs: Sequence[dict[str, Any]], *, context: str = "spawn",
                 name: str = "worker", reply_timeout: float | None = None) -> None:  # fmt: skip
        if context not in WORKER_CONTEXTS:
            raise EnvError(f"worker context must be one of {WORKER_CONTEXTS}, got {context!r}")
        if not kwargs:
            raise EnvError("WorkerPool needs at least one worker")
        timeout = REPLY_TIMEOUT_S if reply_timeout is None else reply_timeout
        if isinstance(timeout, bool) or not isinstance(timeout, int | float) or not timeout > 0:
            raise EnvError(f"reply_timeout must be a number of seconds > 0, got {reply_timeout!r}")
        self.name = name
        self.reply_timeout = float(timeout)
        self._failure: str | None = None  # why the pool can no longer be used (a worker died or stopped answering)
        self._method = "start"  # the call being answered, for messages
        self._stuck = False  # a worker sent no answer in time
        # While starting under spawn / forkserver a dying worker has usually re-run an unguarded main script.
        self._start_hint = context != "fork"
        self._in_flight = False  # a call was sent and not every answer has come back (it was interrupted)
        ctx = mp.get_context(context)
        self._conns: list[Any] = []
        self._procs: list[Any] = []
        try:
            for j, kw in enumerate(kwargs):
                parent, child = ctx.Pipe()
                proc = ctx.Process(target=_serve, args=(child, build, kw), name=f"{name}-{j}", daemon=True)
                proc.start()
                child.close()
                self._conns.append(parent)
                self._procs.append(proc)
            self._gather(max(START_TIMEOUT_S, self.reply_timeout))  # every object built, or the first error
        except BaseException:
            self.close()
            raise
        self._start_hint = False

    def __len__(self) -> int:
        return len(self._procs)

    def call(self, method: str, args: Sequence[tuple[Any, ...]]) -> list[Any]:
        """Call ``method(*args[j])`` on worker j's object, all workers at once; the results in worker order.

        Raises:
            EnvError: A worker has died or sent no answer within ``reply_timeout`` (the message names it, its pid
                and its state; later calls repeat the reason), the pool is closed, or an earlier call was
                interrupted (Ctrl-C) before every answer came back: the workers then hold state the caller
                never saw, so the pool refuses further calls (close it and make a new one).
            Exception: The first worker's exception (in worker order) after every worker has answered.
        """
        if not self._conns:
            raise EnvError(f"{self.name}s are closed")
        if self._failure is not None:
            raise EnvError(f"{self._failure}; close this env and make a new one")
        if self._in_flight:
            raise EnvError(f"an earlier call to the {self.name}s was interrupted before they all answered; close "
                           "this env and make a new one")
        if len(args) != len(self._conns):
            raise EnvError(f"{self.name} call needs {len(self._conns)} argument tuples, got {len(args)}")
        self._in_flight = True
        self._method = method
        for j, (conn, a) in enumerate(zip(self._conns, args, strict=True)):
            try:
                conn.send((method, tuple(a)))
            except (BrokenPipeError, OSError):
                raise self._died(j) from None
        return self._gather(self.reply_timeout)

    def _gather(self, timeout: float) -> list[Any]:
        # Wait for every worker's answer (so that the pipes stay in step even when one fails), then raise the
        # first error. The deadline is shared: the workers run at once, so the slowest one sets the pace.
        self._deadline = time.monotonic() + timeout
        results: list[Any] = []
        first_error: BaseException | None = None
        for j, conn in enumerate(self._conns):
            status, value = self._receive(j, conn)
            if status == "error" and first_error is None:
                first_error = value
            results.append(value)
        self._in_flight = False  # every worker has answered: the pipes are in step again
        if first_error is not None:
            raise first_error
        return results

    def _receive(self, j: int, conn: Any) -> tuple[str, Any]:
        deadline = self._deadline
        while not conn.poll(max(0.0, min(_POLL_S, deadline - time.monotonic()))):
            if not self._procs[j].is_alive():
                raise self._died(j)
            if time.monotonic() >= deadline:
                raise self._silent(j)
        try:
            return conn.recv()
        except (EOFError, OSError):
            raise self._died(j) from None

    def _died(self, j: int) -> EnvError:
        proc = self._procs[j]
        proc.join(timeout=1.0)
        code = proc.exitcode
        how = f"was killed by {signal.Signals(-code).name}" if code is not None and code < 0 and -code in \
            signal.valid_signals() else f"died with exit code {code}"  # fmt: skip
        hint = (" while starting; with the spawn and forkserver start methods the main script must run its code "
                "under `if __name__ == '__main__':`") if self._start_hint else ""
        self._failure = f"{self.name} {j} (pid {proc.pid}) died ({how}) during {self._method}(){hint}"
        return EnvError(self._failure)

    def _silent(self, j: int) -> EnvError:
        proc = self._procs[j]
        timeout = max(START_TIMEOUT_S, self.reply_timeout) if self._method == "start" else self.reply_timeout
        self._stuck = True
        self._failure = (f"{self.name} {j} (pid {proc.pid}) sent no answer to {self._method}() within {timeout:g} s; "
                         f"it is {_process_state(proc.pid)}")  # fmt: skip
        return EnvError(self._failure)

    def close(self, timeout: float = 5.0) -> None:
        """Ask every live worker to close its object (``close()``), then stop the workers; idempotent.

        A pool whose worker stopped answering kills its workers at once (SIGKILL also ends a stopped process).
        """
        if self._stuck:  # a worker that stopped answering would not answer close() either
            for proc in self._procs:
                if proc.is_alive():
                    proc.kill()
            timeout = min(timeout, 1.0)
        for conn, proc in zip(self._conns, self._procs, strict=True):
            if proc.is_alive() and not self._stuck:
                try:
                    conn.send(("close", ()))
                except (BrokenPipeError, OSError):
                    pass
        for conn, proc in zip(self._conns, self._procs, strict=True):
            try:
                if proc.is_alive() and conn.poll(timeout):
                    conn.recv()
            except (EOFError, OSError):
                pass
            proc.join(timeout=timeout)
            if proc.is_alive():
                proc.terminate()
                proc.join(timeout=timeout)
            if proc.is_alive():  # ignores SIGTERM, or is stopped
                proc.kill()
                proc.join(timeout=timeout)
            conn.close()
        self._conns, self._procs = [], []
