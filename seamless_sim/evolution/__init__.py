"""Interactive evolution of emotional gestures (thesis 3.4.2.2): the GA, human and simulated raters, resume.

The loop, its choices where the thesis is silent, the saved state and the raters: docs/gestures.md
("The interactive GA"). Modules: ``individuals``, ``raters`` (the interface, simulated raters, the panel),
``human`` (the terminal rater), ``operators``, ``config``, ``run`` (:class:`Evolution`), ``resume`` (the saved
state) and ``library`` (the final population as a gesture library).
"""

from seamless_sim.evolution.config import EvolutionConfig
from seamless_sim.evolution.human import HumanRater, StopEvolution
from seamless_sim.evolution.individuals import Individual
from seamless_sim.evolution.operators import crossover, genome_distance, mutate, tournament_select
from seamless_sim.evolution.raters import (
    EFFORT_SCALE,
    SHAPE_SIGMA,
    Rater,
    RaterPanel,
    RaterProfile,
    RatingItem,
    SimulatedRater,
    expected_score,
    make_panel,
    make_rater,
    mood_evidence,
)
from seamless_sim.evolution.run import Evolution, run_evolution

__all__ = [
    "EFFORT_SCALE",
    "SHAPE_SIGMA",
    "Evolution",
    "EvolutionConfig",
    "HumanRater",
    "Individual",
    "Rater",
    "RaterPanel",
    "RaterProfile",
    "RatingItem",
    "SimulatedRater",
    "StopEvolution",
    "crossover",
    "expected_score",
    "genome_distance",
    "make_panel",
    "make_rater",
    "mood_evidence",
    "mutate",
    "run_evolution",
    "tournament_select",
]
