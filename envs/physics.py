"""Physics stepping of one or many guessing games behind one small interface (CPU MuJoCo now, a GPU backend later).

The games never call ``mujoco.mj_step`` themselves: each 100 ms tick they hand a block of servo targets, one row
per control period, to a :class:`PhysicsBatch` and read positions back from its ``MjData`` afterwards. A backend
that steps the same model elsewhere (MuJoCo Warp, MJX) only has to implement :meth:`PhysicsBatch.step` and keep
the ``MjData`` fields the games read (``time``, ``qpos``, ``qvel``, ``xpos``, ``site_xpos``, ``cam_xpos``,
``cam_xmat``, ``ctrl``) in step.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Protocol

import mujoco
import numpy as np

from envs.errors import EnvError
from seamless_sim.twin import SimulationError

__all__ = ["CpuPhysics", "PhysicsBatch", "control_start_times"]


class PhysicsBatch(Protocol):
    """N copies of the scene stepped together, one control block per call."""

    n_substeps: int  # physics steps per control period

    def step(self, ctrl: np.ndarray, active: np.ndarray | None = None) -> None:
        """Advance every active copy by ``ctrl.shape[1]`` control periods.

        Args:
            ctrl: Actuator controls (n_envs, n_controls, nu), row k held during control period k.
            active: (n_envs,) bool, the copies to step (None: all); the others are left untouched.
        """
        ...


class CpuPhysics:
    """MuJoCo on the CPU: each copy is a ``(MjModel, MjData)`` pair, optionally spread over threads.

    Each control period runs ``mj_step`` for ``n_substeps`` physics steps, as :meth:`seamless_sim.twin.Twin.step`
    does; one ``mj_forward`` after the block then brings poses and contacts up to the new state for the
    readers. ``Twin.step`` calls ``mj_forward`` after every control period; that call changes no state the next
    ``mj_step`` integrates (MuJoCo saves the solver's warm start ``qacc_warmstart`` in ``mj_step``'s integrator,
    not in ``mj_forward``), so leaving it out inside the block gives bit-identical trajectories and saves about
    a sixth of the physics time. MuJoCo releases the GIL while it steps, so ``n_threads > 1`` runs copies in
    parallel; results do not depend on the thread count.

    Args:
        pairs: One ``(model, data)`` per copy (the models must be the same scene).
        n_substeps: Physics steps per control period.
        n_threads: Worker threads (1: step in the calling thread).
    """

    def __init__(self, pairs: Sequence[tuple[mujoco.MjModel, mujoco.MjData]], n_substeps: int,
                 n_threads: int = 1) -> None:  # fmt: skip
        if not pairs:
            raise EnvError("CpuPhysics needs at least one (model, data) pair")
        if isinstance(n_threads, bool) or not isinstance(n_threads, int) or n_threads < 1:
            raise EnvError(f"n_threads must be an int >= 1, got {n_threads!r}")
        self.pairs = list(pairs)
        self.n_substeps = int(n_substeps)
        self.n_threads = min(int(n_threads), len(self.pairs))
        self._pool = ThreadPoolExecutor(self.n_threads) if self.n_threads > 1 else None
        self._badqacc = int(mujoco.mjtWarning.mjWARN_BADQACC)

    def _run(self, i: int, ctrl: np.ndarray) -> None:
        m, d = self.pairs[i]
        warn_before = int(d.warning[self._badqacc].number)
        d_ctrl, n_substeps, mj_step = d.ctrl, self.n_substeps, mujoco.mj_step  # one attribute lookup per tick
        for row in ctrl:
            d_ctrl[:] = row
            mj_step(m, d, nstep=n_substeps)
        # mj_step leaves poses and contacts at the start of its last step; recompute them for the new state.
        mujoco.mj_forward(m, d)
        if int(d.warning[self._badqacc].number) > warn_before or not np.isfinite(d.qpos).all():
            raise SimulationError(f"physics became unstable at t = {d.time:.3f} s")

    def step(self, ctrl: np.ndarray, active: np.ndarray | None = None) -> None:
        """Advance the active copies (see :meth:`PhysicsBatch.step`).

        Raises:
            SimulationError: A copy's state became non-finite or MuJoCo reported an instability.
        """
        n = len(self.pairs)
        if ctrl.ndim != 3 or ctrl.shape[0] != n:
            raise EnvError(f"ctrl must have shape ({n}, n_controls, nu), got {ctrl.shape}")
        idx = range(n) if active is None else np.flatnonzero(active)
        if self._pool is None:
            for i in idx:
                self._run(int(i), ctrl[i])
        else:
            for f in [self._pool.submit(self._run, int(i), ctrl[i]) for i in idx]:
                f.result()

    def close(self) -> None:
        """Stop the worker threads."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None


def control_start_times(time: float, timestep: float, n_substeps: int, n_controls: int) -> list[float]:
    """``data.time`` at the start of each of the next ``n_controls`` control periods, as MuJoCo adds it up.

    MuJoCo advances ``time`` by ``timestep`` per physics step (a float sum, not ``time + k * dt``), so the
    servo targets of a whole tick can be computed before it is stepped and still equal those a step-by-step
    loop computes from ``data.time``.
    """
    out = []
    t = float(time)
    for _ in range(n_controls):
        out.append(t)
        for _ in range(n_substeps):
            t += timestep
    return out
