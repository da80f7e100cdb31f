"""The gesture genome: the thesis' nine genes plus the rotational speed, their bounds and encodings."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from seamless_sim import robot
from seamless_sim.errors import InvalidInputError, NotFoundError

__all__ = [
    "GENES_PER_CHROMOSOME",
    "GENE_NAMES",
    "GENOME_LOWER",
    "GENOME_NAMES",
    "GENOME_SIZE",
    "GENOME_UPPER",
    "LMA_AXES",
    "MOODS",
    "SPINE_BASE",
    "V_INDEX",
    "centroid_to_robot",
    "check_genome",
    "check_mood",
    "clip_genome",
    "genome_from_dict",
    "genome_to_dict",
]

MOODS = ("positive", "negative")
GENE_NAMES: tuple[str, ...] = (
    "right_q1",
    "right_q2",
    "right_q3",
    "right_q4",
    "right_q5",
    "right_q6",
    "dx",
    "dy",
    "dz",
)
GENES_PER_CHROMOSOME = len(GENE_NAMES)  # 9, thesis Figure 3-28
GENOME_NAMES: tuple[str, ...] = (*GENE_NAMES, "v")
GENOME_SIZE = len(GENOME_NAMES)
V_INDEX = 9  # index of v

# Search box of the genome (choice; the thesis gives none). Right arm: a gesture sub-range of the joint limits
# (forward flexion to overhead, abduction to the side, no adduction across the chest, elbow never straight so
# that the loop has room), always at least 0.05 rad inside the limits. Centroid: from arms hanging low to arms
# over the head, up to 0.12 m to either side and 0.5 m forward. Speed: from still (a held posture) to a loop
# whose elbow runs at about 77 % of its servo's rate limit.
GENOME_LOWER = np.array([-0.35, -2.0, -1.0, 0.45, -1.0, -0.8, -0.12, -0.05, 0.00, 0.0])
GENOME_UPPER = np.array([2.60, 0.10, 1.0, 2.10, 1.0, 0.8, 0.12, 0.85, 0.50, 2.00])
GENOME_LOWER.setflags(write=False)
GENOME_UPPER.setflags(write=False)

# Rows: unit vectors of (dx, dy, dz) in the robot frame (perception.lma.AXES_X_FORWARD_Z_UP; repeated here so
# that importing this module does not import perception, and checked equal in the tests).
LMA_AXES = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
LMA_AXES.setflags(write=False)
SPINE_BASE = np.asarray(robot.SPINE_BASE, dtype=float)


def check_genome(genome: Any) -> np.ndarray:
    """Validate a genome: shape (10,), finite.

    Raises:
        InvalidInputError: Wrong shape or a non-finite entry (the message names the gene).
    """
    g = np.asarray(genome, dtype=float)
    if g.shape != (GENOME_SIZE,):
        raise InvalidInputError(
            f"genome must have shape ({GENOME_SIZE},) in the order {', '.join(GENOME_NAMES)}; got {g.shape}"
        )
    bad = ~np.isfinite(g)
    if bad.any():
        k = int(np.argmax(bad))
        raise InvalidInputError(f"genome gene {GENOME_NAMES[k]} is {g[k]}; genes must be finite")
    return g.copy()


def clip_genome(genome: Any) -> tuple[np.ndarray, list[str]]:
    """Clip a genome into :data:`GENOME_LOWER`..:data:`GENOME_UPPER`.

    Returns:
        ``(genome, repairs)``: the clipped copy and one message per clipped gene.
    """
    g = check_genome(genome)
    c = np.clip(g, GENOME_LOWER, GENOME_UPPER)
    changed = np.flatnonzero(np.abs(c - g) > 0)
    repairs = [f"gene {GENOME_NAMES[i]} clipped from {g[i]:.4g} to {c[i]:.4g}" for i in changed]
    return c, repairs


def genome_to_dict(genome: Any) -> dict[str, float]:
    """Genome as ``{name: value}`` in :data:`GENOME_NAMES` order."""
    g = check_genome(genome)
    return {n: float(v) for n, v in zip(GENOME_NAMES, g, strict=True)}


def genome_from_dict(values: Mapping[str, float]) -> np.ndarray:
    """Genome (10,) from ``{name: value}``.

    Raises:
        InvalidInputError: A gene is missing or unknown.
    """
    missing = [n for n in GENOME_NAMES if n not in values]
    extra = [n for n in values if n not in GENOME_NAMES]
    if missing or extra:
        raise InvalidInputError(
            f"genome dict: missing {missing or 'none'}, unknown {extra or 'none'}; "
            f"genes are {', '.join(GENOME_NAMES)}"
        )
    return check_genome([float(values[n]) for n in GENOME_NAMES])


def centroid_to_robot(d: np.ndarray) -> np.ndarray:
    """Centroid genes (..., 3) ``(dx, dy, dz)`` -> centroid position (..., 3) in the robot frame [m]."""
    return SPINE_BASE + np.asarray(d, dtype=float) @ LMA_AXES



def check_mood(mood: str) -> str:
    """The mood if it is one of :data:`MOODS`; raises ``NotFoundError`` naming them otherwise."""
    if mood not in MOODS:
        raise NotFoundError("mood", mood, MOODS)
    return mood
