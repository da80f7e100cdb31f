"""The GA's operators on genomes: tournament selection, uniform crossover, reflected mutation, distance."""

from __future__ import annotations

import numpy as np

from seamless_sim import gestures as G
from seamless_sim.errors import InvalidInputError

__all__ = ["crossover", "genome_distance", "mutate", "tournament_select"]

_RANGE = G.GENOME_UPPER - G.GENOME_LOWER


def genome_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Similarity measure of the replacement rule: RMS over the genes of ``(a - b) / gene range``.

    Args:
        a: Genomes (..., 10).
        b: Genomes (..., 10).

    Returns:
        Distances (...) in [0, 1]: 0 = identical, 1 = opposite corners of the genome box.
    """
    d = (np.asarray(a, dtype=float) - np.asarray(b, dtype=float)) / _RANGE
    return np.sqrt(np.mean(d * d, axis=-1))


def tournament_select(
    fitness: np.ndarray, k: int, rng: np.random.Generator, exclude: int | None = None
) -> int:
    """Index of the fittest of ``k`` members drawn without replacement (ties: the first drawn).

    Args:
        fitness: Fitness per member (n,).
        k: Tournament size (clipped to the candidates available).
        rng: Random generator.
        exclude: A member that may not take part (e.g. the first parent).
    """
    fitness = np.asarray(fitness, dtype=float)
    cand = np.array([i for i in range(len(fitness)) if i != exclude])
    if len(cand) == 0:
        raise InvalidInputError("tournament needs at least one candidate")
    pick = rng.choice(cand, size=min(k, len(cand)), replace=False)
    return int(pick[int(np.argmax(fitness[pick]))])


def crossover(
    a: np.ndarray, b: np.ndarray, rng: np.random.Generator, rate: float = 0.9
) -> tuple[np.ndarray, np.ndarray]:
    """Uniform crossover of two parents into two children.

    With probability ``rate`` each gene comes from either parent with equal odds (the second child gets the
    other parent's gene); otherwise the children are copies of the parents. Every child gene is one of its
    parents' genes, so children lie within the genome bounds whenever the parents do.
    """
    a, b = G.check_genome(a), G.check_genome(b)
    if rng.uniform() >= rate:
        return a.copy(), b.copy()
    mask = rng.uniform(size=a.shape) < 0.5
    return np.where(mask, a, b), np.where(mask, b, a)


def _reflect(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    span = hi - lo
    y = np.mod(x - lo, 2.0 * span)
    y = np.where(y > span, 2.0 * span - y, y)
    return np.clip(lo + y, lo, hi)


def mutate(genome: np.ndarray, rng: np.random.Generator, rate: float = 0.2, scale: float = 0.1) -> np.ndarray:
    """Gaussian mutation, reflected into the genome bounds.

    Each gene with probability ``rate`` gets ``N(0, (scale x its range)^2)`` added and is reflected back into
    the genome bounds (so the result is always inside them).
    """
    g = G.check_genome(genome)
    hit = rng.uniform(size=g.shape) < rate
    step = rng.normal(0.0, scale, size=g.shape) * _RANGE
    return _reflect(np.where(hit, g + step, g), G.GENOME_LOWER, G.GENOME_UPPER)
