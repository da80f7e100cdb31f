"""Public IK entry point: network hypotheses, refinement, restarts, flags and residuals for both arms."""

from __future__ import annotations

import logging
import math
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from seamless_sim import kinematics, robot
from seamless_sim.errors import InvalidInputError, NotFoundError
from seamless_sim.ik.model import default_weights_path, load_network  # torch: on the first load only
from seamless_sim.ik.refine import RefineConfig, pose_and_jacobian, refine, safe_norm

__all__ = [
    "IKResult",
    "Solver",
    "default_solver",
    "rank_hypotheses",
    "solve",
]

log = logging.getLogger(__name__)

POS_TOL = 1e-3  # default position tolerance of ``reached`` [m]
ROT_TOL = math.radians(1.0)  # default orientation tolerance of ``reached`` [rad]
ORIENTATIONS = ("required", "preferred")

_ARM_REACH = robot.UPPER_ARM_LENGTH + robot.LOWER_ARM_LENGTH + robot.HAND_LENGTH  # 0.695 m
_SHOULDER_LEFT = np.array([0.0, -robot.SHOULDER_OFFSET, 0.0])  # left shoulder joint in the left DH base frame
# Targets further than this from the shoulder are moved onto this sphere (same direction) for the solve, so
# that the arithmetic stays well scaled; their residual is still measured against the true target.
_SOLVE_RADIUS = 2.0 * _ARM_REACH
_ROT_ORTHO_TOL = 1e-6  # |R^T R - I| above this (or det R < 0): not a rotation matrix, the target is invalid
_POS_PRECISE = 1e-6  # [m] a start this close ends the search (see Solver._solve_left)
_ROT_PRECISE = 1e-5  # [rad]
_PRECISION_STARTS = 3  # starts spent on precision once a target is within tolerance
_NOT_REACHED = 1e6  # [m^2] added to the cost of a start outside tolerance


@dataclass(frozen=True)
class IKResult:
    """Answer of ``solve`` for a batch of targets of shape ``batch``.

    Attributes:
        q: Joint angles (*batch, 6) in [rad], thesis convention, always finite and within the arm's limits
            (the best found, also where ``reached`` is False).
        reached: (*batch,) bool: ``pos_err <= pos_tol`` and, when an orientation is required, ``rot_err <=
            rot_tol``. False for every invalid target.
        pos_err: (*batch,) distance in [m] between ``fk(arm, q)`` and the target position; ``inf`` where the
            target was invalid (non-finite, or an orientation that is not a rotation matrix).
        rot_err: (*batch,) geodesic angle in [rad] between ``fk(arm, q)`` and the target orientation; 0 where
            no orientation was given; ``inf`` where the target was invalid.
        valid: (*batch,) bool: the target was finite and well formed.
        n_starts: (*batch,) number of starts refined before the answer (0 for invalid targets).
    """

    q: np.ndarray
    reached: np.ndarray
    pos_err: np.ndarray
    rot_err: np.ndarray
    valid: np.ndarray
    n_starts: np.ndarray


def rank_hypotheses(
    cand: np.ndarray, pos: np.ndarray, rot: np.ndarray | None, rot_scale: float = RefineConfig.rot_scale
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Order left-arm joint hypotheses by how close their hand lands to the target.

    Args:
        cand: Hypotheses (n, k, 6) in [rad].
        pos: Target positions (n, 3) in [m], left DH base frame.
        rot: Target orientations (n, 3, 3), or None (rank by position alone).
        rot_scale: Length in [m] one radian of orientation error counts as.

    Returns:
        ``(order (n, k), pos_err (n, k) [m], rot_err (n, k) [rad] or None)``, errors sorted best first.
    """
    n, k = cand.shape[:2]
    p, R, _ = pose_and_jacobian(cand.reshape(-1, 6), jacobian=False)
    pos_err = np.linalg.norm(p.reshape(n, k, 3) - pos[:, None], axis=-1)
    if rot is None:
        order = np.argsort(pos_err, axis=1, kind="stable")
        return order, np.take_along_axis(pos_err, order, 1), None
    rot_err = kinematics.rotation_error(R.reshape(n, k, 3, 3), rot[:, None])
    order = np.argsort(pos_err**2 + (rot_scale * rot_err) ** 2, axis=1, kind="stable")
    return order, np.take_along_axis(pos_err, order, 1), np.take_along_axis(rot_err, order, 1)


def _numeric(x, name: str) -> np.ndarray:
    try:
        a = np.asarray(x)
    except ValueError as exc:  # a ragged list ("inhomogeneous shape")
        raise InvalidInputError(f"{name} must be a rectangular numeric array ({exc})") from None
    if a.dtype.kind not in "biuf":
        raise InvalidInputError(f"{name} must be a real numeric array, got dtype {a.dtype}")
    return a.astype(float)


def _restart_pool(n: int = 16, seed: int = 20261213) -> np.ndarray:
    """Fixed, well-spread left-arm restarts: the home pose, then stratified draws within the limits."""
    lim = robot.arm_limits("left")
    rng = np.random.default_rng(seed)
    u = (rng.permuted(np.tile(np.arange(n - 1), (6, 1)), axis=1).T + rng.uniform(size=(n - 1, 6))) / (n - 1)
    return np.concatenate([np.zeros((1, 6)), lim[:, 0] + u * (lim[:, 1] - lim[:, 0])])


def _check_options(arm: str, pos_tol, rot_tol, orientation: str, max_starts) -> None:
    """Refuse an unknown arm or orientation mode, and tolerances or a start budget that are not positive."""
    if arm not in robot.ARMS:
        raise NotFoundError("arm", arm, robot.ARMS)
    if orientation not in ORIENTATIONS:
        raise NotFoundError("orientation mode", orientation, ORIENTATIONS)
    if isinstance(max_starts, bool) or not isinstance(max_starts, int | np.integer):
        raise InvalidInputError(f"max_starts must be an integer >= 1, got {max_starts!r}")
    for name, tol in (("pos_tol", pos_tol), ("rot_tol", rot_tol)):
        if isinstance(tol, bool) or not isinstance(tol, int | float | np.integer | np.floating):
            raise InvalidInputError(f"{name} must be a number > 0, got {tol!r}")
    if not (pos_tol > 0 and rot_tol > 0 and max_starts >= 1):
        raise InvalidInputError(
            f"need pos_tol > 0, rot_tol > 0, max_starts >= 1; got {pos_tol}, {rot_tol}, {max_starts}"
        )


def _batch(pos, rot, q_seed):
    """``(batch, P, R, S)``: the broadcast batch shape and the inputs flattened to it.

    ``P`` is ``(n, 3)``, ``R`` ``(n, 3, 3)`` and ``S`` ``(n, 6)`` (``R`` and ``S`` None when not given), after
    their trailing shapes are checked.
    """
    pos = _numeric(pos, "pos")
    if pos.ndim < 1 or pos.shape[-1] != 3:
        raise InvalidInputError(f"pos must have shape (..., 3), got {pos.shape}")
    shapes = [pos.shape[:-1]]
    if rot is not None:
        rot = _numeric(rot, "rot")
        if rot.ndim < 2 or rot.shape[-2:] != (3, 3):
            raise InvalidInputError(f"rot must have shape (..., 3, 3) or be None, got {rot.shape}")
        shapes.append(rot.shape[:-2])
    if q_seed is not None:
        q_seed = _numeric(q_seed, "q_seed")
        if q_seed.ndim < 1 or q_seed.shape[-1] != 6:
            raise InvalidInputError(f"q_seed must have shape (..., 6) or be None, got {q_seed.shape}")
        shapes.append(q_seed.shape[:-1])
    try:
        batch = np.broadcast_shapes(*shapes)
    except ValueError:
        raise InvalidInputError(
            f"batch shapes do not broadcast: pos {pos.shape}, rot {None if rot is None else rot.shape}, "
            f"q_seed {None if q_seed is None else q_seed.shape}"
        ) from None
    n = math.prod(batch)
    P = np.broadcast_to(pos, batch + (3,)).reshape(n, 3)
    R = None if rot is None else np.broadcast_to(rot, batch + (3, 3)).reshape(n, 3, 3)
    S = None if q_seed is None else np.broadcast_to(q_seed, batch + (6,)).reshape(n, 6)
    return batch, P, R, S


def _valid_targets(P: np.ndarray, R: np.ndarray | None) -> np.ndarray:
    """(n,) bool: the position is finite and the orientation (if any) a finite proper rotation matrix."""
    valid = np.isfinite(P).all(axis=1)
    if R is not None:
        finite = np.isfinite(R).all(axis=(1, 2))
        Rf = np.where(finite[:, None, None], R, np.eye(3))
        with np.errstate(over="ignore", invalid="ignore"):  # huge finite entries overflow: not rotations
            ortho = np.abs(np.swapaxes(Rf, -1, -2) @ Rf - np.eye(3)).max(axis=(1, 2))
        valid &= finite & (ortho < _ROT_ORTHO_TOL)
        valid &= np.linalg.det(np.where(valid[:, None, None], Rf, np.eye(3))) > 0
    return valid


def _residuals(arm: str, q_arm: np.ndarray, P, R, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(pos_err, rot_err) of ``q_arm`` on the requested arm's own FK against the caller's targets.

    Only the rows ``idx`` (the valid targets) are measured; the others are infinite (``rot_err`` is 0
    everywhere when no orientation was given).
    """
    T = kinematics.fk(arm, q_arm)
    pos_err = np.full(len(q_arm), np.inf)
    rot_err = np.zeros(len(q_arm))
    pos_err[idx] = safe_norm(T[idx, :3, 3] - P[idx])
    if R is not None:
        rot_err[:] = np.inf
        rot_err[idx] = kinematics.rotation_error(T[idx, :3, :3], R[idx])
    return pos_err, rot_err


class Solver:
    """IK solver for both arms around one left-arm network (the right arm is solved through the mirror).

    The right arm's problem maps exactly onto the left arm's (``kinematics.mirror_pose`` for targets,
    ``MIRROR_SIGN`` for angles, an isometry that keeps both residuals), so one network serves both arms.

    Args:
        network: An ``IKNetwork``; a path to a checkpoint; None for the shipped weights; or False for no
            network (starts only from the seed and the fixed restart pool).
        refine_config: Refinement settings.
        n_pool: Size of the fixed restart pool tried after the seed and the network's hypotheses.
    """

    def __init__(self, network=None, refine_config: RefineConfig = RefineConfig(), n_pool: int = 16) -> None:
        if network is None or isinstance(network, (str, Path)):
            network = load_network(network)
        self.network = network or None
        self.refine_config = refine_config
        self.pool = _restart_pool(n_pool)
        self.limits = robot.arm_limits("left")

    def solve(
        self,
        arm: str,
        pos,
        rot=None,
        q_seed=None,
        *,
        pos_tol: float = POS_TOL,
        rot_tol: float = ROT_TOL,
        orientation: str = "required",
        max_starts: int = 24,
    ) -> IKResult:
        """Joint angles that put the hand of ``arm`` at the targets; see ``seamless_sim.ik.solve``."""
        _check_options(arm, pos_tol, rot_tol, orientation, max_starts)
        batch, P, R, S = _batch(pos, rot, q_seed)
        n = len(P)
        valid = _valid_targets(P, R)
        n_bad = int(n - valid.sum())
        if n_bad:
            log.debug("ik.solve: %d of %d targets not finite or not rotations: flagged", n_bad, n)

        # Work on the left arm: mirror right-arm targets and seeds.
        mirror = arm == "right"
        PL, RL, SL = self._to_left(mirror, P, R, S)

        q = np.zeros((n, 6))
        if SL is not None:
            q = np.where(np.isnan(SL), 0.0, SL)
        n_starts = np.zeros(n, dtype=int)
        idx = np.flatnonzero(valid)
        if len(idx):
            mode = "position" if RL is None else ("full" if orientation == "required" else "preferred")
            q[idx], n_starts[idx] = self._solve_left(
                PL[idx],
                None if RL is None else RL[idx],
                None if SL is None else SL[idx],
                mode,
                pos_tol,
                rot_tol,
                max_starts,
            )

        q_arm = q * robot.MIRROR_SIGN if mirror else q
        q_arm = q_arm + 0.0  # -0.0 -> 0.0
        pos_err, rot_err = _residuals(arm, q_arm, P, R, idx)
        reached = valid & (pos_err <= pos_tol)
        if R is not None and orientation == "required":
            reached &= rot_err <= rot_tol
        return IKResult(
            q_arm.reshape(batch + (6,)),
            reached.reshape(batch),
            pos_err.reshape(batch),
            rot_err.reshape(batch),
            valid.reshape(batch),
            n_starts.reshape(batch),
        )

    def _to_left(self, mirror: bool, P, R, S):
        """Targets ``(n, 3)``, ``(n, 3, 3)`` and seeds ``(n, 6)`` as the left arm's (mirrored for the right).

        Seeds are clipped to the limits; a seed row with a non-finite entry becomes NaN ("no seed").
        """
        PL = P @ kinematics.MIRROR.T if mirror else P
        RL = None if R is None else (kinematics.MIRROR @ R @ kinematics.HAND_MIRROR if mirror else R)
        SL = None
        if S is not None:
            SL = S * robot.MIRROR_SIGN if mirror else S
            good_seed = np.isfinite(SL).all(axis=1)
            clipped = np.clip(np.where(good_seed[:, None], SL, 0.0), *self.limits.T)
            SL = np.where(good_seed[:, None], clipped, np.nan)
            # NaN rows mean "no seed" from here on.
        return PL, RL, SL

    def _solve_left(self, pos, rot, seed, mode, pos_tol, rot_tol, max_starts):
        """Left-arm core on valid targets: starts in the order seed, network hypotheses, fixed pool."""
        n = len(pos)
        cfg = self.refine_config
        # Far targets: solve towards their projection on a sphere; the caller measures the true residual.
        d = pos - _SHOULDER_LEFT
        dist = safe_norm(d)
        far = dist > _SOLVE_RADIUS
        pos = pos.copy()
        pos[far] = _SHOULDER_LEFT + d[far] * (_SOLVE_RADIUS / dist[far])[:, None]
        out_of_reach = dist > _ARM_REACH + pos_tol  # no start can help: one start, no restarts

        starts = []
        if seed is not None:
            starts.append(seed)  # NaN rows (no seed) are skipped below
        if self.network is not None:
            cand = self.network.predict(pos, rot)
            order, _, _ = rank_hypotheses(cand, pos, rot, cfg.rot_scale)
            cand = np.take_along_axis(cand, order[..., None], 1)
            starts += [cand[:, k] for k in range(cand.shape[1])]
        starts += [np.broadcast_to(p, (n, 6)) for p in self.pool]
        starts = starts[:max_starts]

        # A start "succeeds" when it is precise, not merely within tolerance: near the shoulder singularity
        # (q2 near -90 deg) a poor split of q1/q3 converges slowly and can end on a limit just inside the
        # tolerance, and the next start usually lands exactly. Only the first ``_PRECISION_STARTS`` starts are
        # spent on precision; after that, any start within tolerance ends the search. A seed start that
        # reaches the tolerance ends it at once, so that the answer stays on the seed's branch.
        # In preferred-orientation mode "precise" also asks the orientation wish to be met within rot_tol.
        pos_fine, rot_fine = min(pos_tol, _POS_PRECISE), min(rot_tol, _ROT_PRECISE)
        best_q = np.zeros((n, 6))
        best_cost = np.full(n, np.inf)
        n_used = np.zeros(n, dtype=int)
        pending = np.ones(n, dtype=bool)
        tried = np.zeros(n, dtype=int)
        for i_start, start in enumerate(starts):
            sel = np.flatnonzero(pending & np.isfinite(start).all(axis=1) & ~((tried > 0) & out_of_reach))
            if not len(sel):
                continue
            tried[sel] += 1
            rot_sel = None if rot is None else rot[sel]
            q, pe, re, _ = refine(start[sel], pos[sel], rot_sel, self.limits, mode, cfg)
            if mode == "full":
                cost = pe**2 + (cfg.rot_scale * re) ** 2
                ok = (pe <= pos_tol) & (re <= rot_tol)
                fine = (pe <= pos_fine) & (re <= rot_fine)
            elif mode == "position":
                cost = pe**2
                ok, fine = pe <= pos_tol, pe <= pos_fine
            else:
                # Position decides; among precise positions the orientation wish decides.
                cost = np.maximum(pe, pos_fine) ** 2 + (1e-3 * pos_fine * re) ** 2
                ok, fine = pe <= pos_tol, (pe <= pos_fine) & (re <= rot_tol)
            cost = np.where(ok, cost, cost + _NOT_REACHED)  # any start within tolerance beats all others
            better = cost < best_cost[sel]
            upd = sel[better]
            best_q[upd], best_cost[upd], n_used[upd] = q[better], cost[better], tried[upd]
            done = fine | (ok & (i_start == 0) & (seed is not None))
            pending[sel[done]] = False
            pending &= ~((best_cost < _NOT_REACHED) & (tried >= _PRECISION_STARTS))
            if not pending.any():
                break
        return best_q, n_used


_solvers: dict[str, Solver] = {}
_lock = threading.Lock()


def default_solver(weights: str | Path | None = None) -> Solver:
    """The cached ``Solver`` for a checkpoint (None: the shipped ``assets/weights/ik_left.pt``)."""
    key = str(Path(weights).resolve() if weights is not None else default_weights_path("left"))
    with _lock:
        if key not in _solvers:
            _solvers[key] = Solver(Path(key))
        return _solvers[key]


def solve(
    arm: str,
    pos,
    rot=None,
    q_seed=None,
    *,
    pos_tol: float = POS_TOL,
    rot_tol: float = ROT_TOL,
    orientation: str = "required",
    max_starts: int = 24,
    weights: str | Path | None = None,
) -> IKResult:
    """Inverse kinematics of one arm for a batch of hand targets.

    Args:
        arm: ``"left"`` or ``"right"``.
        pos: Target hand positions (..., 3) in [m], in the arm's DH base frame (``kinematics.fk``'s frame).
        rot: Target hand orientations (..., 3, 3) in that frame, or None for position-only targets.
        q_seed: Seed configurations (..., 6) in [rad], or None. The solver starts from the seed first, so
            the answer stays on the seed's solution branch when that branch reaches the target (use the
            previous solution along a trajectory). Seeds outside the limits are clipped; rows with a
            non-finite entry count as "no seed".
        pos_tol: Position tolerance of ``reached`` in [m] (default 1 mm).
        rot_tol: Orientation tolerance of ``reached`` in [rad] (default 1 deg).
        orientation: ``"required"``: the orientation is part of the target and of ``reached``.
            ``"preferred"``: the position is the target and ``reached`` depends on it alone; the orientation
            is pursued as far as the position allows (null-space task). Ignored when ``rot`` is None.
        max_starts: Most starts (seed, network hypotheses, fixed restarts, in this order) refined per target
            before giving up; targets further than the arm's reach get one start.
        weights: Checkpoint path overriding the shipped ``assets/weights/ik_left.pt``.

    Returns:
        ``IKResult`` with ``q``, ``reached``, ``pos_err``, ``rot_err`` (and ``valid``, ``n_starts``) over the
        broadcast batch shape of ``pos``, ``rot`` and ``q_seed``. Non-finite targets and orientations that
        are not rotation matrices give ``reached=False``, ``valid=False``, infinite residuals and the
        (clipped) seed or the home pose as angles; unreachable targets give ``reached=False`` with the best
        angles found and their true residual. Nothing is ever NaN.

    Raises:
        InvalidInputError: Wrong trailing shapes, batch shapes that do not broadcast, non-numeric input or
            bad tolerances (checked before any work).
        NotFoundError: Unknown arm or orientation mode.
    """
    return default_solver(weights).solve(
        arm,
        pos,
        rot,
        q_seed,
        pos_tol=pos_tol,
        rot_tol=rot_tol,
        orientation=orientation,
        max_starts=max_starts,
    )
