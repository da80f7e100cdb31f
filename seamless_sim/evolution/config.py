"""Settings of the interactive GA (:class:`EvolutionConfig`)."""

from __future__ import annotations

from dataclasses import dataclass

from seamless_sim.errors import InvalidInputError

__all__ = ["EvolutionConfig"]


@dataclass(frozen=True)
class EvolutionConfig:
    """Settings of the interactive GA (docs/gestures.md, "The interactive GA").

    Attributes:
        population: Members (the thesis' 10 gestures per mood).
        tournament: Tournament size.
        crossover_rate: Probability that crossover happens (else the children copy their parents).
        mutation_rate: Per-gene mutation probability.
        mutation_scale: Mutation standard deviation as a fraction of each gene's range.
        min_distance: Smallest :func:`genome_distance` of a replacing child to every remaining member.
        stop_fitness: Stop when the population's average fitness reaches this (0-100).
        max_generations: Generation cap (200, as Experiment I: with the default simulated panel, seed 0,
            the positive run reaches 80 after 11 generations (21 s) and the negative one after 67 (91 s)).
            A human rater stops whenever they like (``q``), so the cap matters only for simulated raters.
        rerate: Rate every member again in each generation (the thesis' loop).
        max_tries: Draws per child (or initial member) before giving up on a feasible genome.
    """

    population: int = 10
    tournament: int = 3
    crossover_rate: float = 0.9
    mutation_rate: float = 0.2
    mutation_scale: float = 0.1
    min_distance: float = 0.03
    stop_fitness: float = 80.0
    max_generations: int = 200
    rerate: bool = True
    max_tries: int = 40

    def __post_init__(self) -> None:
        checks = {
            "population >= 2": self.population >= 2,
            "tournament >= 1": self.tournament >= 1,
            "0 <= crossover_rate <= 1": 0 <= self.crossover_rate <= 1,
            "0 <= mutation_rate <= 1": 0 <= self.mutation_rate <= 1,
            "mutation_scale >= 0": self.mutation_scale >= 0,
            "0 <= min_distance < 1": 0 <= self.min_distance < 1,
            "0 <= stop_fitness <= 100": 0 <= self.stop_fitness <= 100,
            "max_generations >= 0": self.max_generations >= 0,
            "max_tries >= 1": self.max_tries >= 1,
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            raise InvalidInputError(f"EvolutionConfig: need {', '.join(bad)}")
