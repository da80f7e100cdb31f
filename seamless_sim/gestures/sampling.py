"""Genomes made from poses: random ones for the GA's first population, symmetric ones by hand."""

from __future__ import annotations

from typing import Any

import numpy as np

from seamless_sim import ik, kinematics
from seamless_sim.errors import SeamlessError
from seamless_sim.gestures._joints import to_base
from seamless_sim.gestures.genome import (
    GENOME_LOWER,
    GENOME_SIZE,
    GENOME_UPPER,
    LMA_AXES,
    SPINE_BASE,
    V_INDEX,
    check_mood,
)
from seamless_sim.gestures.style import MOOD_STYLES

__all__ = ["random_genome", "symmetric_genome"]

_IK_TOL = 1e-3  # [m]

# Hand sampling box of the initial population (robot frame, right hand; the left hand uses its mirror image):
# in front of and beside the robot, from below the table top to above the head (choice).
_INIT_BOX_RIGHT = np.array([[-0.05, 0.55], [-0.85, 0.05], [0.55, 1.85]])


def random_genome(rng: np.random.Generator, mood: str | None = None) -> np.ndarray:
    """A random genome with both hands placed uniformly around the robot (the GA's initial population).

    Uniform joint angles would mostly raise the hands (the shoulder range reaches overhead), so the hands are
    drawn instead: the right hand uniformly in a box beside and in front of the robot (``_INIT_BOX_RIGHT``),
    its angles by the IK (random seed within the gene box; redrawn until the IK reaches it within the
    gene box), the left hand uniformly in the mirror box, and the centroid genes from Eq. 3-10 (clipped to
    the box). ``v`` is uniform. ``mood`` picks the head posture used for Eq. 3-10 (default positive).

    Args:
        rng: Random generator.
        mood: ``"positive"`` or ``"negative"`` or None.

    Returns:
        Genome (10,) within the bounds.

    Raises:
        SeamlessError: No reachable right-hand position in 20 batches of draws (not expected).
    """
    style = MOOD_STYLES[check_mood(mood or "positive")]
    lo, hi = GENOME_LOWER, GENOME_UPPER
    h = kinematics.fk_head(style.neck(0.0))[:3, 3]
    box = _INIT_BOX_RIGHT
    for _ in range(20):
        n = 16
        r = box[:, 0] + rng.uniform(size=(n, 3)) * (box[:, 1] - box[:, 0])
        seeds = lo[:6] + rng.uniform(size=(n, 6)) * (hi[:6] - lo[:6])
        res = ik.solve("right", to_base("right", r), q_seed=seeds, pos_tol=_IK_TOL)
        ok = res.reached & np.all((res.q >= lo[:6]) & (res.q <= hi[:6]), axis=1)
        if not ok.any():
            continue
        k = int(np.argmax(ok))
        lh = box[:, 0] + rng.uniform(size=3) * (box[:, 1] - box[:, 0])
        lh[1] = -lh[1]
        g = np.empty(GENOME_SIZE)
        g[:6] = res.q[k]
        g[6:9] = LMA_AXES @ ((r[k] + lh + h) / 3.0 - SPINE_BASE)
        g[V_INDEX] = lo[V_INDEX] + rng.uniform() * (hi[V_INDEX] - lo[V_INDEX])
        return np.clip(g, lo, hi)
    raise SeamlessError("random_genome: no reachable right-hand position drawn")



def symmetric_genome(q_right: Any, v: float, mood: str) -> np.ndarray:
    """The genome whose centre pose has the left hand at the mirror image of the right hand.

    Eq. 3-10 read backwards: ``c = (r + mirror(r) + h) / 3`` with the mood's head at phase 0. Handy for
    hand-made typical gestures (tests, examples); the GA does not use it.

    Args:
        q_right: Right-arm angles (6,) in [rad].
        v: Rotational speed in [rad/s].
        mood: Picks the head posture.

    Returns:
        Genome (10,) (not clipped: check it with :func:`clip_genome` if needed).
    """
    q = kinematics.check_q(q_right)
    style = MOOD_STYLES[check_mood(mood)]
    r = kinematics.fk_robot("right", q)[:3, 3]
    mirror = r * np.array([1.0, -1.0, 1.0])
    h = kinematics.fk_head(style.neck(0.0))[:3, 3]
    d = LMA_AXES @ ((r + mirror + h) / 3.0 - SPINE_BASE)
    return np.concatenate([q, d, [float(v)]])
