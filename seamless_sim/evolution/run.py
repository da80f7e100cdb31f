"""One interactive evolution run (:class:`Evolution`): initialise, breed, rate, replace, until done."""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from perception import io as safe_io
from seamless_sim import gestures as G
from seamless_sim.errors import InvalidInputError, SeamlessError
from seamless_sim.evolution import library, resume
from seamless_sim.evolution.config import EvolutionConfig
from seamless_sim.evolution.individuals import Individual
from seamless_sim.evolution.operators import crossover, genome_distance, mutate, tournament_select
from seamless_sim.evolution.raters import Rater, RatingItem
from seamless_sim.evolution.resume import _STATE_FILE, _remove_temps

__all__ = ["Evolution", "run_evolution"]

_LOG = logging.getLogger(__name__)


class Evolution:
    """One interactive evolution run for one mood.

    Args:
        mood: ``"positive"`` or ``"negative"``.
        rater: Who scores the gestures.
        evaluator: Has ``evaluate(genome)`` returning a result with ``plan.genome``, ``plan.repairs`` and
            ``features`` (a ``GestureFeatures``), raising ``InfeasibleGestureError``; and ``plan(genome)``
            for rendering (``seamless_sim.gestures.GestureEvaluator``).
        config: GA settings.
        rng: Random generator of the GA operators.
        out_dir: Directory for ``state.json``, the generation snapshots and ``gestures.json`` (None: nothing
            is written).
        meta: Extra information stored with the run (command line, seed).
    """

    def __init__(
        self,
        mood: str,
        rater: Rater,
        evaluator: G.GestureEvaluator,
        config: EvolutionConfig | None = None,
        *,
        rng: np.random.Generator,
        out_dir: str | Path | None = None,
        meta: Mapping[str, Any] | None = None,
    ) -> None:
        self.mood = G.check_mood(mood)
        self.rater = rater
        self.evaluator = evaluator
        self.config = config or EvolutionConfig()
        self.rng = rng
        self.out_dir = None if out_dir is None else Path(out_dir)
        self.meta = dict(meta or {})
        self.population: list[Individual] = []
        self.history: list[dict[str, Any]] = []
        self.generation = -1  # -1 = not initialised; 0 = initial population rated
        self.next_id = 0
        self.n_infeasible = 0
        self.infeasible_reasons: dict[str, int] = {}

    # -------------------------------------------------------------------------------------- queries
    @property
    def fitness(self) -> np.ndarray:
        """Fitness of each member (n,)."""
        return np.array([ind.fitness for ind in self.population])

    @property
    def average_fitness(self) -> float:
        """Population mean fitness."""
        return float(np.mean(self.fitness)) if self.population else math.nan

    @property
    def done(self) -> bool:
        """Stop condition reached or generation cap hit."""
        if self.generation < 0:
            return False
        cfg = self.config
        return self.average_fitness >= cfg.stop_fitness or self.generation >= cfg.max_generations

    @property
    def stop_reason(self) -> str | None:
        """Why the run ended (None while it goes on)."""
        if not self.done:
            return None
        if self.average_fitness >= self.config.stop_fitness:
            return f"average fitness {self.average_fitness:.1f} >= {self.config.stop_fitness:g}"
        return f"generation cap {self.config.max_generations}"

    def ranked(self) -> list[Individual]:
        """Members, fittest first (ties: lower id first)."""
        return sorted(self.population, key=lambda ind: (-ind.fitness, ind.id))

    # ------------------------------------------------------------------------------------ internals
    def _assess(self, genome: np.ndarray) -> tuple[np.ndarray, dict[str, Any], tuple[str, ...]] | None:
        try:
            res = self.evaluator.evaluate(genome)
        except G.InfeasibleGestureError as exc:
            self.n_infeasible += 1
            key = exc.reason.split(":")[0][:60]
            self.infeasible_reasons[key] = self.infeasible_reasons.get(key, 0) + 1
            _LOG.debug("infeasible genome: %s", exc.reason)
            return None
        genome = np.asarray(res.plan.genome, dtype=float).copy()
        return genome, res.features.to_dict(), tuple(res.plan.repairs)

    def _new(
        self, genome: np.ndarray, features: dict[str, Any], repairs: tuple[str, ...], parents: tuple[int, ...]
    ) -> Individual:
        ind = Individual(self.next_id, genome, max(self.generation, 0), parents, [], features, repairs)
        self.next_id += 1
        return ind

    def _rate(self, members: Sequence[Individual], generation: int) -> None:
        for k, ind in enumerate(members):
            item = RatingItem(ind, self.mood, generation, k + 1, len(members), self.evaluator)
            score = float(self.rater.rate(item))
            if not (math.isfinite(score) and 0.0 <= score <= 100.0):
                raise InvalidInputError(f"rater returned {score} for gesture {ind.id}; scores are 0..100")
            ind.ratings.append(score)

    def _stats(self) -> dict[str, float]:
        f = self.fitness
        return {"mean": float(f.mean()), "max": float(f.max()), "min": float(f.min()), "std": float(f.std())}

    # ------------------------------------------------------------------------------------- the loop
    def initialize(self) -> None:
        """Draw, perform and rate the initial population (generation 0) and save it.

        Raises:
            SeamlessError: Not enough feasible genomes within ``max_tries`` draws per member.
        """
        cfg = self.config
        tries = 0
        while len(self.population) < cfg.population:
            if tries >= cfg.max_tries * cfg.population:
                raise SeamlessError(
                    f"only {len(self.population)} feasible initial gestures in {tries} draws "
                    f"(infeasible: {self.infeasible_reasons})"
                )
            tries += 1
            got = self._assess(G.random_genome(self.rng, self.mood))
            if got is None:
                continue
            genome, feats, repairs = got
            if self.population:
                members = np.array([p.genome for p in self.population])
                if genome_distance(genome, members).min() < cfg.min_distance:
                    continue
            self.population.append(self._new(genome, feats, repairs, ()))
        self.generation = 0
        self._rate(self.population, 0)
        entry = {"generation": 0, **self._stats(), "best_id": self.ranked()[0].id, "children": []}
        entry.update(replaced=None, decision="initial population", n_infeasible=self.n_infeasible)
        self.history.append(entry)
        self.save()

    def _make_child(self, pa: Individual, pb: Individual, slot: int) -> Individual | None:
        cfg = self.config
        for _ in range(cfg.max_tries):
            kids = crossover(pa.genome, pb.genome, self.rng, cfg.crossover_rate)
            g = mutate(kids[slot], self.rng, cfg.mutation_rate, cfg.mutation_scale)
            got = self._assess(g)
            if got is not None:
                return self._new(*got, (pa.id, pb.id))
        return None

    def step(self) -> dict[str, Any]:
        """Run one generation and return its history entry.

        Re-rate the population (if ``rerate``), breed two children, rate them, apply the replacement rule,
        save.
        """
        if self.generation < 0:
            raise SeamlessError("call initialize() first")
        cfg = self.config
        gen = self.generation + 1
        if cfg.rerate:
            self._rate(self.population, gen)
        fit = self.fitness
        i_a = tournament_select(fit, cfg.tournament, self.rng)
        i_b = tournament_select(fit, cfg.tournament, self.rng, exclude=i_a)
        pa, pb = self.population[i_a], self.population[i_b]
        children = [c for c in (self._make_child(pa, pb, 0), self._make_child(pa, pb, 1)) if c is not None]
        for c in children:
            c.born = gen
        self._rate(children, gen)
        entry: dict[str, Any] = {
            "generation": gen,
            "parents": [pa.id, pb.id],
            "children": [{"id": c.id, "rating": c.fitness} for c in children],
            "replaced": None,
        }
        if not children:
            entry["decision"] = "no feasible child"
        else:
            child = max(children, key=lambda c: (c.fitness, -c.id))
            entry["replaced"], entry["decision"] = self._replace_weakest(child)
        self.generation = gen
        entry.update(self._stats())
        entry["best_id"] = self.ranked()[0].id
        entry["n_infeasible"] = self.n_infeasible
        self.history.append(entry)
        self.save()
        return entry

    def _replace_weakest(self, child: Individual) -> tuple[int | None, str]:
        # The replacement rule: the child takes the weakest member's place if it is fitter and no closer than
        # min_distance to every other member. Returns (the replaced member's id or None, the decision).
        cfg = self.config
        i_w = int(np.argmin(self.fitness))
        weakest = self.population[i_w]
        others = np.array([p.genome for k, p in enumerate(self.population) if k != i_w])
        dist = genome_distance(child.genome, others)
        if not child.fitness > weakest.fitness:
            return None, (
                f"child {child.id} ({child.fitness:.1f}) not fitter than the weakest {weakest.id} "
                f"({weakest.fitness:.1f})"
            )
        if dist.min() < cfg.min_distance:
            near = [p.id for k, p in enumerate(self.population) if k != i_w][int(np.argmin(dist))]
            return None, (
                f"child {child.id} too similar to member {near} (distance {dist.min():.3f} "
                f"< {cfg.min_distance})"
            )
        self.population[i_w] = child
        return (
            weakest.id,
            f"child {child.id} ({child.fitness:.1f}) replaced {weakest.id} ({weakest.fitness:.1f})",
        )

    def run(self, *, progress: bool = False) -> Evolution:
        """Initialise if needed, then evolve until :attr:`done`; writes the library at the end.

        Args:
            progress: Show a tqdm progress bar over the generations.

        Raises:
            StopEvolution: The rater stopped the run (state saved at the last complete generation).
        """
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(
                total=self.config.max_generations,
                initial=max(self.generation, 0),
                desc=f"evolve {self.mood}",
                unit="gen",
                leave=False,
            )
        if self.out_dir is not None:
            _remove_temps(self.out_dir)  # what a killed earlier run left mid-write
        try:
            if self.generation < 0:
                self.initialize()
            while not self.done:
                self.step()
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(mean=f"{self.average_fitness:.1f}", best=f"{self.fitness.max():.1f}")
        finally:
            if bar is not None:
                bar.close()
        if self.out_dir is not None:
            self.write_library(self.out_dir / "gestures.json")
            _remove_temps(self.out_dir)
        return self

    # ---------------------------------------------------------------------------------- persistence
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume (JSON-ready)."""
        return resume.run_state(self)

    def save(self) -> None:
        """Write ``generations/gen_NNNN.json``, then ``state.json`` (each an atomic replace)."""
        resume.save_run(self)

    @classmethod
    def load(
        cls,
        out_dir: str | Path,
        rater: Rater,
        evaluator: G.GestureEvaluator,
        *,
        config: EvolutionConfig | None = None,
    ) -> Evolution:
        """Resume a saved run.

        Args:
            out_dir: The run directory (with ``state.json``).
            rater: A rater of the saved kind; its state (e.g. the panel's noise generators) is restored.
            evaluator: As for the constructor (same mood).
            config: If given, must equal the saved configuration except ``max_generations`` and
                ``stop_fitness`` (which may be changed to run longer).

        Raises:
            NotFoundError: No saved run in ``out_dir``.
            InvalidInputError: The file is not a saved run, or the rater kind or configuration differs.
        """
        return resume.load_run(cls, out_dir, rater, evaluator, config)

    def library_entries(self) -> list[dict[str, Any]]:
        """The population, fittest first, as gesture-library entries (with the key poses m1..m3)."""
        return library.library_entries(self)

    def write_library(self, path: str | Path) -> Path:
        """Write the final population as the mood's gesture library (``gestures.save_library``)."""
        return library.write_library(self, path)


def run_evolution(
    mood: str,
    rater: Rater,
    evaluator: G.GestureEvaluator,
    config: EvolutionConfig,
    *,
    rng: np.random.Generator,
    out_dir: str | Path | None = None,
    progress: bool = False,
) -> Evolution:
    """Start (or resume, when ``out_dir`` holds a saved run) and run an evolution to its end.

    Holds a lock on ``out_dir`` while it runs, so that a second run on the same folder refuses.

    Raises:
        InvalidInputError: The saved run in ``out_dir`` is for another mood (or see :meth:`Evolution.load`).
        BlockingIOError: Another process is running an evolution in ``out_dir``.
    """
    if out_dir is None:
        return Evolution(mood, rater, evaluator, config, rng=rng).run(progress=progress)
    with safe_io.DirectoryLock(safe_io.prepare_output_dir(out_dir), "evolve run"):
        if (Path(out_dir) / _STATE_FILE).is_file():
            evo = Evolution.load(out_dir, rater, evaluator, config=config)
            if evo.mood != mood:
                raise InvalidInputError(f"{out_dir} holds a {evo.mood} run, not a {mood} one")
        else:
            evo = Evolution(mood, rater, evaluator, config, rng=rng, out_dir=out_dir)
        return evo.run(progress=progress)
