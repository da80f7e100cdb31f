"""Batched damped-least-squares (Levenberg-Marquardt) IK refinement on the analytic Jacobian."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seamless_sim import robot
from seamless_sim.errors import InvalidInputError

__all__ = [
    "RefineConfig",
    "pose_and_jacobian",
    "refine",
    "rotation_log",
    "safe_norm",
]

# Modes of the orientation task.
_FULL, _POSITION, _PREFERRED = "full", "position", "preferred"


@dataclass(frozen=True)
class RefineConfig:
    """Settings of the refinement loop.

    Attributes:
        max_iter: Iterations per start.
        rot_scale: Length in [m] that one radian of orientation error counts as in the full-pose cost
            (0.1 m/rad: 1 deg weighs like 1.7 mm).
        damping: Initial Levenberg-Marquardt damping mu in [m^2] (the step solves (J^T J + mu I) dq = J^T e).
        damping_min: Floor of mu in [m^2].
        damping_max: A start whose mu exceeds this has stalled (a local minimum) and stops.
        pos_eps: Position error in [m] below which a start counts as converged.
        rot_eps: Orientation error in [rad] below which a start counts as converged (full-pose mode).
        step_eps: Joint step norm in [rad] below which a start stops (converged, or at its best).
        preferred_scale: Length in [m] one radian counts as in the first stage of the preferred-orientation
            mode (0.01 m/rad: an unattainable orientation costs the position about a millimetre before the
            position-only polish).
        start_margin: Starts are moved at least this far in [rad] inside the limits.
    """

    max_iter: int = 30
    rot_scale: float = 0.1
    damping: float = 1e-4
    damping_min: float = 1e-12
    damping_max: float = 1e2
    pos_eps: float = 1e-8
    rot_eps: float = 1e-7
    step_eps: float = 1e-7
    preferred_scale: float = 0.01
    start_margin: float = 1e-3

    def __post_init__(self) -> None:
        if self.max_iter < 0 or min(self.rot_scale, self.damping, self.damping_min, self.pos_eps) <= 0:
            raise InvalidInputError(f"refinement settings must be positive: {self}")


def safe_norm(x: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis that neither overflows nor warns for huge finite entries."""
    x = np.asarray(x, dtype=float)
    m = np.max(np.abs(x), axis=-1)
    scale = np.where(m > 0, m, 1.0)
    return m * np.sqrt(np.sum((x / scale[..., None]) ** 2, axis=-1))


_DH = [(math.cos(r.alpha), math.sin(r.alpha), r.a, r.d, r.theta_offset) for r in robot.DH_TABLE]


def _round_unit(c: float) -> float:
    # cos(pi/2) is 6e-17 in floating point; treat it as the exact 0 the table means (and skip its terms).
    return 0.0 if abs(c) < 1e-12 else c


_DH = [(_round_unit(ca), _round_unit(sa), a, d, off) for ca, sa, a, d, off in _DH]


def pose_and_jacobian(q: np.ndarray, jacobian: bool = True):
    """Left-arm hand pose and geometric Jacobian, by the DH chain written out column by column.

    Equal to ``kinematics.fk("left", q)`` and ``kinematics.jacobian("left", q)`` (to rounding; tested) but
    about ten times faster on large batches: each modified-DH link ``Rx(alpha) Dx(a) Rz(theta) Dz(d)``
    mixes the frame's columns elementwise instead of multiplying 4x4 stacks.

    Args:
        q: Joint angles (n, 6) in [rad], finite.
        jacobian: Also return the Jacobian.

    Returns:
        ``(pos (n, 3) [m], rot (n, 3, 3), jac (n, 6, 6) or None)`` in the left arm's DH base frame; ``jac``
        rows are [linear; angular] like ``kinematics.jacobian``.
    """
    n = len(q)
    x = np.zeros((n, 3))
    y = np.zeros((n, 3))
    z = np.zeros((n, 3))
    x[:, 0] = y[:, 1] = z[:, 2] = 1.0
    p = np.zeros((n, 3))
    axes, origins = [], []
    for i, (ca, sa, a, d, off) in enumerate(_DH):
        if a:
            p = p + a * x
        if ca == 0.0:  # Rx(+-90 deg): y and z swap, with a sign
            y, z = sa * z, -sa * y
        elif sa != 0.0:
            y, z = ca * y + sa * z, ca * z - sa * y
        theta = off + (q[:, i] if i < 6 else 0.0)
        if i < 6 or off:
            ct = np.cos(theta)[:, None] if i < 6 else math.cos(off)
            st = np.sin(theta)[:, None] if i < 6 else math.sin(off)
            x, y = ct * x + st * y, ct * y - st * x
        if d:
            p = p + d * z
        if i < 6:
            axes.append(z)
            origins.append(p)
    rot = np.stack([x, y, z], axis=-1)
    if not jacobian:
        return p, rot, None
    zs = np.stack(axes, axis=-1)  # (n, 3, 6)
    r = p[:, :, None] - np.stack(origins, axis=-1)
    jac = np.empty((n, 6, 6))
    jac[:, 0] = zs[:, 1] * r[:, 2] - zs[:, 2] * r[:, 1]
    jac[:, 1] = zs[:, 2] * r[:, 0] - zs[:, 0] * r[:, 2]
    jac[:, 2] = zs[:, 0] * r[:, 1] - zs[:, 1] * r[:, 0]
    jac[:, 3:] = zs
    return p, rot, jac


def rotation_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector (axis times angle) of rotations, robust near 0 and pi.

    Args:
        R: Rotations (n, 3, 3).

    Returns:
        Array (n, 3) in [rad], norm in [0, pi].
    """
    vee = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], -1)
    s = np.linalg.norm(vee, axis=-1) / 2.0
    c = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    angle = np.arctan2(s, c)
    # angle / sin(angle), with its series near 0.
    small = s < 1e-6
    factor = np.where(small, 0.5 + angle**2 / 12.0, angle / (2.0 * np.where(small, 1.0, s)))
    w = vee * factor[:, None]
    near_pi = c < -0.99
    if near_pi.any():
        # sin(angle) is tiny there: take the axis from the symmetric part, the sign from the skew part.
        Rn = R[near_pi]
        B = (Rn + np.swapaxes(Rn, -1, -2)) / 2.0 - c[near_pi, None, None] * np.eye(3)
        k = np.argmax(np.diagonal(B, axis1=-2, axis2=-1), axis=-1)
        axis = B[np.arange(len(Rn)), k]
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        sign = np.where(np.sum(axis * vee[near_pi], axis=-1) < 0, -1.0, 1.0)
        w[near_pi] = axis * (sign * angle[near_pi])[:, None]
    return w


def _residual(mode: str, pos_t, rot_t, p, R):
    e_p = pos_t - p
    if mode == _POSITION:
        return e_p, None
    return e_p, rotation_log(rot_t @ np.swapaxes(R, -1, -2))


def _solve_damped(A: np.ndarray, b: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """x = A^T (A A^T + mu I)^-1 b for a stack of (m, 6) matrices A (the damped least-squares step)."""
    m = A.shape[-2]
    G = A @ np.swapaxes(A, -1, -2) + mu[:, None, None] * np.eye(m)
    y = np.linalg.solve(G, b[..., None])
    return (np.swapaxes(A, -1, -2) @ y)[..., 0]


def _step(mode, cfg, jac, e_p, e_r, mu, free, rot_scale):
    """Joint step (n, 6) for the damped problem; columns of joints held at a limit (``~free``) are zeroed."""
    Jp = jac[:, :3] * free[:, None, :]
    if mode == _POSITION:
        return _solve_damped(Jp, e_p, mu)
    A = np.concatenate([Jp, rot_scale * jac[:, 3:] * free[:, None, :]], axis=1)
    return _solve_damped(A, np.concatenate([e_p, rot_scale * e_r], axis=1), mu)


def refine(
    q0: np.ndarray,
    pos: np.ndarray,
    rot: np.ndarray | None,
    limits: np.ndarray,
    mode: str = _FULL,
    config: RefineConfig = RefineConfig(),
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """Refine left-arm IK starts towards targets by Levenberg-Marquardt steps within the joint limits.

    Each element keeps its own damping: a step that lowers its cost is taken and the damping shrinks,
    otherwise the damping grows tenfold. A joint whose step would cross a limit moves halfway to it, and
    joints resting on a limit that the step would push outwards are taken out of the step (their Jacobian
    column is zeroed), so the other joints keep working. Elements stop when converged, stalled (damping
    above ``damping_max``: a local minimum, often at a limit) or after ``max_iter`` iterations; each
    iteration runs only on the elements still going.

    Modes: ``"full"`` minimises ``|e_p|^2 + (rot_scale |e_r|)^2``; ``"position"`` minimises ``|e_p|^2``
    with minimum-norm steps (so the answer stays near the start); ``"preferred"`` first minimises
    ``|e_p|^2 + (preferred_scale |e_r|)^2`` with a small ``preferred_scale`` (position first, then as much
    orientation as costs the position no more than about a millimetre), then polishes the position alone
    with minimum-norm steps, which move the orientation by only about the leftover position error over the
    arm's length.

    Args:
        q0: Starts (n, 6) in [rad]; moved ``start_margin`` inside the limits.
        pos: Target positions (n, 3) in [m], left DH base frame.
        rot: Target orientations (n, 3, 3); may be None in ``"position"`` mode.
        limits: Joint limits (6, 2) in [rad].
        mode: ``"full"``, ``"position"`` or ``"preferred"``.
        config: Loop settings.

    Returns:
        ``(q (n, 6), pos_err (n,) [m], rot_err (n,) [rad] or None when rot is None, n_iter (n,))``.
    """
    if mode not in (_FULL, _POSITION, _PREFERRED):
        raise ValueError(f"unknown refinement mode {mode!r}")
    if mode != _POSITION and rot is None:
        raise ValueError(f"mode {mode!r} needs target orientations")
    lo, hi = limits[:, 0], limits[:, 1]
    # Starts just inside the limits: on a limit that is also a singularity (q4 = 0, the straight elbow) the
    # gradient along that joint vanishes and the joint could never leave it.
    margin = np.minimum(config.start_margin, (hi - lo) / 4)
    q = np.clip(np.array(q0, dtype=float), lo + margin, hi - margin)
    if mode == _PREFERRED:
        q, pos_err, rot_err, n_iter = _lm(q, pos, rot, limits, _FULL, config, config.preferred_scale)
    else:
        q, pos_err, rot_err, n_iter = _lm(q, pos, rot if mode == _FULL else None, limits, mode, config)
    if mode == _PREFERRED:
        q, pos_err, _, n_polish = _lm(q, pos, None, limits, _POSITION, config)
        n_iter += n_polish
        _, R, _ = pose_and_jacobian(q, jacobian=False)
        rot_err = np.linalg.norm(rotation_log(rot @ np.swapaxes(R, -1, -2)), axis=-1)
    elif mode == _POSITION and rot is not None:
        _, R, _ = pose_and_jacobian(q, jacobian=False)
        rot_err = np.linalg.norm(rotation_log(rot @ np.swapaxes(R, -1, -2)), axis=-1)
    return q, pos_err, rot_err, n_iter


_SNAP = 1e-4  # [rad] a joint pushed over a limit snaps onto it from this close


def _lm(q, pos, rot, limits, mode, cfg, rot_scale=None):
    """The Levenberg-Marquardt loop of ``refine`` from starts ``q`` within the limits (modified in place)."""
    lo, hi = limits[:, 0], limits[:, 1]
    n = len(q)
    n_iter = np.zeros(n, dtype=int)
    p, R, jac = pose_and_jacobian(q)
    e_p, e_r = _residual(mode, pos, rot, p, R)
    pc = np.sum(e_p**2, axis=-1)
    rc = np.zeros(n) if e_r is None else np.sum(e_r**2, axis=-1)
    mu = np.full(n, cfg.damping)
    active = np.arange(n)
    w2 = (cfg.rot_scale if rot_scale is None else rot_scale) ** 2
    for _ in range(cfg.max_iter):
        done = mu[active] > cfg.damping_max
        pos_ok = pc[active] < cfg.pos_eps**2
        done |= pos_ok & (rc[active] < cfg.rot_eps**2) if mode == _FULL else pos_ok
        active = active[~done]
        if not len(active):
            break
        a = active
        qa, ja, ma = q[a], jac[a], mu[a]
        epa, era = e_p[a], None if e_r is None else e_r[a]
        free = np.ones((len(a), 6))
        dq = _step(mode, cfg, ja, epa, era, ma, free, math.sqrt(w2))
        blocked = ((qa <= lo + 1e-12) & (dq < 0)) | ((qa >= hi - 1e-12) & (dq > 0))
        redo = blocked.any(axis=1)
        if redo.any():
            free[redo] = ~blocked[redo]
            dq[redo] = _step(
                mode, cfg, ja[redo], epa[redo], None if era is None else era[redo], ma[redo], free[redo],
                math.sqrt(w2),
            )
        # A joint whose step crosses a limit goes halfway to it instead of onto it (then snaps onto it once
        # within _SNAP), so a joint only comes to rest on a limit, where its column leaves the step, after
        # several steps have pushed it there: landing on the straight-elbow limit (q4 = 0, also a
        # singularity) on one overshoot would stall the start.
        q_new = qa + dq
        half = np.where(q_new < lo, (qa + lo) / 2, np.where(q_new > hi, (qa + hi) / 2, q_new))
        half = np.where(half < lo + _SNAP, lo, np.where(half > hi - _SNAP, hi, half))
        q_new = np.where((q_new < lo) | (q_new > hi), half, q_new)
        p_new, R_new, jac_new = pose_and_jacobian(q_new)
        ep_new, er_new = _residual(mode, pos[a], None if rot is None else rot[a], p_new, R_new)
        pc_new = np.sum(ep_new**2, axis=-1)
        rc_new = np.zeros(len(a)) if er_new is None else np.sum(er_new**2, axis=-1)
        ok = pc_new + w2 * rc_new < pc[a] + w2 * rc[a]
        n_iter[a] += 1
        acc = a[ok]
        q[acc], jac[acc], e_p[acc] = q_new[ok], jac_new[ok], ep_new[ok]
        pc[acc], rc[acc] = pc_new[ok], rc_new[ok]
        if e_r is not None:
            e_r[acc] = er_new[ok]
        mu[a] = np.where(ok, np.maximum(ma * 0.1, cfg.damping_min), ma * 10.0)
        # A step that barely moves the joints ends the element (the optimum, reached or not).
        mu[a[np.linalg.norm(q_new - qa, axis=-1) < cfg.step_eps]] = np.inf
    return q, np.sqrt(pc), None if e_r is None else np.linalg.norm(e_r, axis=-1), n_iter
