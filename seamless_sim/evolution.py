"""Interactive evolution of emotional gestures (thesis 3.4.2.2): the GA, human and simulated raters, resume.

The loop, its choices where the thesis is silent, the saved state and the raters: docs/gestures.md
("The interactive GA").
"""

from __future__ import annotations

import json
import logging
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Protocol, TextIO

import numpy as np

from perception import io as safe_io
from perception.thesis import DIRECTION_CHANGE_HIGH, HAND_SPEED_HIGH, TRIANGLE_BY_MOOD
from seamless_sim import gestures as G
from seamless_sim import replay
from seamless_sim.errors import InvalidInputError, NotFoundError, SeamlessError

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

_LOG = logging.getLogger(__name__)
_RANGE = G.GENOME_UPPER - G.GENOME_LOWER
_STATE_FILE = "state.json"
_FORMAT = "seamless-evolution"
_VERSION = 1

# Spread of a person's triangle features around their mood's mean [m] (choice; Table 3-9 gives the means).
# dz is wider: its two means differ by only 3.5 cm, so it should weigh little.
SHAPE_SIGMA: dict[str, float] = {"dx": 0.05, "dy": 0.15, "dz": 0.20, "l2": 0.20}
# Width of the movement cues around the Eq. 3-3 / 3-4 thresholds: one unit of log-odds per this much (choice).
EFFORT_SCALE: dict[str, float] = {"speed": 0.10, "direction_change": 0.15}


class StopEvolution(SeamlessError):
    """The rater asked to stop (typed ``q`` or closed the input); the last complete generation is saved."""


# ------------------------------------------------------------------------------------------------ raters
@dataclass
class Individual:
    """One gesture of the population.

    Attributes:
        id: Unique number within the run.
        genome: Genome (10,) after repairs.
        born: Generation it was made in.
        parents: Ids of its parents (empty for the initial population).
        ratings: Every rating it received, in order.
        features: Measured LMA summary (``GestureFeatures.to_dict()``).
        repairs: What the planner changed in the genome it was made with.
    """

    id: int
    genome: np.ndarray
    born: int
    parents: tuple[int, ...] = ()
    ratings: list[float] = field(default_factory=list)
    features: dict[str, Any] = field(default_factory=dict)
    repairs: tuple[str, ...] = ()

    @property
    def fitness(self) -> float:
        """Mean rating (NaN before the first rating)."""
        return float(np.mean(self.ratings)) if self.ratings else math.nan

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "id": self.id,
            "genome": [float(x) for x in self.genome],
            "born": self.born,
            "parents": list(self.parents),
            "ratings": [float(x) for x in self.ratings],
            "fitness": None if not self.ratings else self.fitness,
            "features": self.features,
            "repairs": list(self.repairs),
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Individual:
        """Inverse of :meth:`to_dict`."""
        return cls(
            id=int(d["id"]),
            genome=G.check_genome(d["genome"]),
            born=int(d["born"]),
            parents=tuple(int(p) for p in d.get("parents", ())),
            ratings=[float(x) for x in d.get("ratings", [])],
            features=dict(d.get("features", {})),
            repairs=tuple(d.get("repairs", ())),
        )


@dataclass(frozen=True)
class RatingItem:
    """What a rater is asked to rate.

    Attributes:
        individual: The gesture.
        mood: The mood it should express.
        generation: Current generation.
        position: 1-based position in this round of ratings.
        total: Gestures in this round.
        evaluator: The ``GestureEvaluator`` that performed it (for rendering), or None.
    """

    individual: Individual
    mood: str
    generation: int
    position: int
    total: int
    evaluator: G.GestureEvaluator | None = None


class Rater(Protocol):
    """Scores gestures 0-100."""

    kind: str

    def rate(self, item: RatingItem) -> float:
        """Score in [0, 100] of one performed gesture."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """JSON-ready state (random generator, profiles) for resuming."""
        ...

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict`."""
        ...


def mood_evidence(features: G.GestureFeatures | Mapping[str, Any]) -> dict[str, float]:
    """Log-odds positive vs negative of a gesture's measured features, per cue.

    Args:
        features: Measured summary (``GestureFeatures`` or its dict).

    Returns:
        ``{"shape": ..., "effort": ...}`` in nats. ``shape``: sum over ``dx, dy, dz, l2`` of
        ``(mu_pos - mu_neg) (x - (mu_pos + mu_neg) / 2) / sigma^2`` (Table 3-9 means, :data:`SHAPE_SIGMA`).
        ``effort``: ``(speed - 0.39) / 0.10 + (direction_change - 0.488) / 0.15`` (Eq. 3-3, 3-4 thresholds,
        :data:`EFFORT_SCALE`).
    """
    f = features if isinstance(features, G.GestureFeatures) else G.GestureFeatures.from_dict(features)
    pos, neg = TRIANGLE_BY_MOOD["positive"], TRIANGLE_BY_MOOD["negative"]
    shape = 0.0
    for name, sigma in SHAPE_SIGMA.items():
        x = float(getattr(f, name))
        shape += (pos[name] - neg[name]) * (x - 0.5 * (pos[name] + neg[name])) / sigma**2
    effort = (f.speed - HAND_SPEED_HIGH) / EFFORT_SCALE["speed"]
    effort += (f.direction_change - DIRECTION_CHANGE_HIGH) / EFFORT_SCALE["direction_change"]
    return {"shape": float(shape), "effort": float(effort)}


def _sigmoid(x: float) -> float:
    return 0.5 * (1.0 + math.tanh(0.5 * x))


@dataclass(frozen=True)
class RaterProfile:
    """One simulated rater.

    Attributes:
        posture_weight: Weight ``w`` of the posture impression (the movement impression gets ``1 - w``).
        shape_gain: Sensitivity to the triangle evidence (multiplies its log-odds).
        effort_gain: Sensitivity to the movement evidence.
        bias: Points added to every score (lenient > 0, strict < 0).
        noise: Standard deviation of a single rating's noise in points.
    """

    posture_weight: float = 0.5
    shape_gain: float = 1.0
    effort_gain: float = 1.0
    bias: float = 0.0
    noise: float = 5.0

    def __post_init__(self) -> None:
        if not (
            0.0 <= self.posture_weight <= 1.0
            and self.shape_gain >= 0
            and self.effort_gain >= 0
            and self.noise >= 0
            and math.isfinite(self.bias)
        ):
            raise InvalidInputError(f"bad rater profile {self}")


def expected_score(
    features: G.GestureFeatures | Mapping[str, Any], mood: str, profile: RaterProfile
) -> float:
    """Noise-free score (0-100) a rater gives a gesture for ``mood`` (docs/gestures.md, "Raters")."""
    G._check_mood(mood)
    ev = mood_evidence(features)
    sign = 1.0 if mood == "positive" else -1.0
    p_shape = _sigmoid(sign * profile.shape_gain * ev["shape"])
    p_effort = _sigmoid(sign * profile.effort_gain * ev["effort"])
    w = profile.posture_weight
    raw = 100.0 * (w * p_shape + (1.0 - w) * p_effort) + profile.bias
    return float(min(max(raw, 0.0), 100.0))


def _rng_state(rng: np.random.Generator) -> dict[str, Any]:
    return rng.bit_generator.state


def _rng_from_state(state: Mapping[str, Any]) -> np.random.Generator:
    name = state.get("bit_generator")
    if name != "PCG64":
        raise InvalidInputError(f"saved random generator is {name!r}; only PCG64 states can be resumed")
    bg = np.random.PCG64()
    bg.state = dict(state)
    return np.random.Generator(bg)


class SimulatedRater:
    """A simulated person rating gestures from their measured LMA features.

    Args:
        mood: The mood the gestures should express.
        profile: The person's traits.
        rng: Random generator of the rating noise.
    """

    kind = "simulated"

    def __init__(self, mood: str, profile: RaterProfile, rng: np.random.Generator) -> None:
        self.mood = G._check_mood(mood)
        self.profile = profile
        self.rng = rng

    def score(self, features: G.GestureFeatures | Mapping[str, Any]) -> float:
        """One noisy rating, a whole number in 0..100."""
        x = expected_score(features, self.mood, self.profile) + self.rng.normal(0.0, self.profile.noise)
        return float(np.clip(np.round(x), 0.0, 100.0))

    def rate(self, item: RatingItem) -> float:
        """Rate one gesture from its stored features."""
        return self.score(item.individual.features)

    def state_dict(self) -> dict[str, Any]:
        """Profile and random-generator state."""
        profile = asdict(self.profile)
        return {"kind": self.kind, "mood": self.mood, "profile": profile, "rng": _rng_state(self.rng)}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict`."""
        self.mood = G._check_mood(state["mood"])
        self.profile = RaterProfile(**state["profile"])
        self.rng = _rng_from_state(state["rng"])


class RaterPanel:
    """Several simulated raters; a gesture's rating is the mean of theirs.

    Args:
        raters: The panel.
    """

    kind = "simulated"

    def __init__(self, raters: Sequence[SimulatedRater]) -> None:
        if not raters:
            raise InvalidInputError("a rater panel needs at least one rater")
        self.raters = list(raters)

    @property
    def mood(self) -> str:
        """The panel's mood."""
        return self.raters[0].mood

    def rate(self, item: RatingItem) -> float:
        """Mean of the raters' scores."""
        return float(np.mean([r.rate(item) for r in self.raters]))

    def state_dict(self) -> dict[str, Any]:
        """Every rater's state."""
        return {"kind": "panel", "raters": [r.state_dict() for r in self.raters]}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict` (the panel takes the saved size)."""
        saved = state.get("raters", [])
        if not saved:
            raise InvalidInputError("saved rater panel is empty")
        mood = self.mood
        self.raters = [SimulatedRater(mood, RaterProfile(), np.random.default_rng(0)) for _ in saved]
        for r, s in zip(self.raters, saved, strict=True):
            r.load_state_dict(s)


def make_panel(mood: str, n: int, rng: np.random.Generator, *, noise: float = 5.0) -> RaterPanel:
    """A panel of ``n`` simulated raters with individual traits drawn from ``rng``.

    Traits (choice): posture weight ``N(0.5, 0.08)`` clipped to [0.2, 0.8]; cue sensitivities log-normal with
    sigma 0.25; bias ``N(0, 4)`` points; rating noise ``noise`` points. Each rater's noise generator is
    spawned from ``rng``.

    Args:
        mood: The mood to rate.
        n: Panel size (>= 1).
        rng: Random generator.
        noise: Rating noise in points.
    """
    if n < 1:
        raise InvalidInputError(f"panel size must be >= 1, got {n}")
    raters = []
    for child in rng.spawn(n):
        prof = RaterProfile(
            posture_weight=float(np.clip(child.normal(0.5, 0.08), 0.2, 0.8)),
            shape_gain=float(np.exp(child.normal(0.0, 0.25))),
            effort_gain=float(np.exp(child.normal(0.0, 0.25))),
            bias=float(child.normal(0.0, 4.0)),
            noise=float(noise),
        )
        raters.append(SimulatedRater(mood, prof, child))
    return RaterPanel(raters)


class HumanRater:
    """A person at the terminal: each gesture is written as a clip, then a score 0-100 is read.

    For every gesture the rater writes ``clip_dir/gesture_NNNN.mp4`` (rendered from the front camera;
    made once per gesture) and/or ``clip_dir/gesture_NNNN.rrd`` (a rerun replay; ``rerun FILE`` opens it),
    prints their paths, and asks for a score. Input is validated: a number in [0, 100]; anything else asks
    again (up to ``max_attempts`` times); ``q`` or the end of input stops the run (raises
    :class:`StopEvolution`; the last complete generation is on disk).

    Args:
        clip_dir: Where the clips go.
        formats: Any of ``"mp4"``, ``"rrd"``, or empty for no clip (e.g. when watching elsewhere).
        stdin: Input stream (default ``sys.stdin``).
        stdout: Prompt stream (default ``sys.stdout``).
        camera: Camera of the mp4 clips.
        width: Clip width in [px].
        height: Clip height in [px].
        max_attempts: Invalid answers tolerated per gesture.
        viewer: Spawn the rerun viewer on each replay (needs a display).
    """

    kind = "human"

    def __init__(
        self,
        clip_dir: str | Path,
        *,
        formats: Sequence[str] = ("mp4",),
        stdin: TextIO | None = None,
        stdout: TextIO | None = None,
        camera: str = "front",
        width: int = 480,
        height: int = 360,
        max_attempts: int = 5,
        viewer: bool = False,
    ) -> None:
        bad = [f for f in formats if f not in ("mp4", "rrd")]
        if bad:
            raise NotFoundError("clip format", bad[0], ("mp4", "rrd"))
        if max_attempts < 1:
            raise InvalidInputError("max_attempts must be >= 1")
        self.clip_dir = Path(clip_dir)
        self.formats = tuple(formats)
        self.stdin = stdin
        self.stdout = stdout
        self.camera, self.width, self.height = camera, int(width), int(height)
        self.max_attempts = int(max_attempts)
        self.viewer = viewer

    def _clips(self, item: RatingItem) -> list[Path]:
        ind = item.individual
        paths = []
        if not self.formats or item.evaluator is None:
            return paths
        self.clip_dir.mkdir(parents=True, exist_ok=True)
        for fmt in self.formats:
            path = self.clip_dir / f"gesture_{ind.id:04d}.{fmt}"
            if not path.exists():
                if fmt == "mp4":
                    plan = item.evaluator.plan(ind.genome)
                    G.render_gesture(plan, path, camera=self.camera, width=self.width, height=self.height)
                else:
                    replay.write_gesture_replay(item.evaluator.evaluate(ind.genome), path)
            paths.append(path)
            if fmt == "rrd" and self.viewer:
                replay.open_viewer(path)
        return paths

    def rate(self, item: RatingItem) -> float:
        """Show the gesture and read its score.

        Raises:
            StopEvolution: ``q`` typed or input closed.
            InvalidInputError: ``max_attempts`` invalid answers in a row.
        """
        out = self.stdout or sys.stdout
        inp = self.stdin or sys.stdin
        clips = self._clips(item)
        ind = item.individual
        where = ", ".join(str(p) for p in clips) if clips else "(no clip)"
        out.write(
            f"\n[generation {item.generation}] gesture {item.position}/{item.total} (id {ind.id}), "
            f"should look {item.mood}: {where}\n"
        )
        for _ in range(self.max_attempts):
            out.write("  score 0-100 (q = stop and save): ")
            out.flush()
            line = inp.readline()
            if line == "":
                raise StopEvolution("input closed")
            text = line.strip()
            if text.lower() in ("q", "quit", "exit"):
                raise StopEvolution("stopped by the rater")
            try:
                x = float(text)
            except ValueError:
                out.write(f"  {text!r} is not a number; type a score from 0 to 100\n")
                continue
            if not math.isfinite(x) or not 0.0 <= x <= 100.0:
                out.write(f"  {text} is outside 0..100\n")
                continue
            return x
        raise InvalidInputError(
            f"no valid score (0-100) after {self.max_attempts} answers for gesture {ind.id}"
        )

    def state_dict(self) -> dict[str, Any]:
        """No state."""
        return {"kind": self.kind}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Nothing to restore."""


def make_rater(kind: str, mood: str, rng: np.random.Generator, **kwargs: Any) -> Rater:
    """``"simulated"``: :func:`make_panel` (``panel`` = size, default 5); ``"human"``: :class:`HumanRater`."""
    if kind == "simulated":
        return make_panel(mood, int(kwargs.pop("panel", 5)), rng, **kwargs)
    if kind == "human":
        return HumanRater(**kwargs)
    raise NotFoundError("rater", kind, ("human", "simulated"))


# --------------------------------------------------------------------------------------------- operators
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


# ------------------------------------------------------------------------------------------------- the GA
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
        self.mood = G._check_mood(mood)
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
            i_w = int(np.argmin(self.fitness))
            weakest = self.population[i_w]
            others = np.array([p.genome for k, p in enumerate(self.population) if k != i_w])
            dist = genome_distance(child.genome, others)
            if not child.fitness > weakest.fitness:
                entry["decision"] = (
                    f"child {child.id} ({child.fitness:.1f}) not fitter than the weakest {weakest.id} "
                    f"({weakest.fitness:.1f})"
                )
            elif dist.min() < cfg.min_distance:
                near = [p.id for k, p in enumerate(self.population) if k != i_w][int(np.argmin(dist))]
                entry["decision"] = (
                    f"child {child.id} too similar to member {near} (distance {dist.min():.3f} "
                    f"< {cfg.min_distance})"
                )
            else:
                self.population[i_w] = child
                entry["replaced"] = weakest.id
                entry["decision"] = (
                    f"child {child.id} ({child.fitness:.1f}) replaced {weakest.id} ({weakest.fitness:.1f})"
                )
        self.generation = gen
        entry.update(self._stats())
        entry["best_id"] = self.ranked()[0].id
        entry["n_infeasible"] = self.n_infeasible
        self.history.append(entry)
        self.save()
        return entry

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
        return {
            "format": _FORMAT,
            "version": _VERSION,
            "mood": self.mood,
            "config": asdict(self.config),
            "meta": self.meta,
            "generation": self.generation,
            "next_id": self.next_id,
            "n_infeasible": self.n_infeasible,
            "infeasible_reasons": self.infeasible_reasons,
            "rng": _rng_state(self.rng),
            "rater": self.rater.state_dict(),
            "population": [p.to_dict() for p in self.population],
            "history": self.history,
            "done": self.done,
            "stop_reason": self.stop_reason,
        }

    def save(self) -> None:
        """Write ``generations/gen_NNNN.json``, then ``state.json`` (each an atomic replace)."""
        if self.out_dir is None:
            return
        state = self.state_dict()
        self.out_dir.mkdir(parents=True, exist_ok=True)
        snap = {
            "generation": self.generation,
            "mood": self.mood,
            "population": state["population"],
            "stats": self.history[-1] if self.history else None,
        }
        # The snapshot first: state.json names the generation to resume from, so once it says N, gen_N exists.
        _write_json(self.out_dir / "generations" / f"gen_{self.generation:04d}.json", snap)
        _write_json(self.out_dir / _STATE_FILE, state)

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
        path = Path(out_dir) / _STATE_FILE
        if not path.is_file():
            raise NotFoundError("saved evolution run", str(path))
        try:
            st = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise InvalidInputError(f"{path}: not JSON ({exc.msg} at line {exc.lineno})") from None
        if not isinstance(st, dict) or st.get("format") != _FORMAT:
            raise InvalidInputError(f"{path}: not a saved evolution run")
        try:
            return cls._from_state(st, path, rater, evaluator, config)
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
            if isinstance(exc, SeamlessError):
                raise
            what = f"field {exc}" if isinstance(exc, KeyError) else str(exc)
            raise InvalidInputError(
                f"{path}: not a valid saved evolution run ({type(exc).__name__}: {what})"
            ) from None

    @classmethod
    def _from_state(
        cls,
        st: dict[str, Any],
        path: Path,
        rater: Rater,
        evaluator: G.GestureEvaluator,
        config: EvolutionConfig | None,
    ) -> Evolution:
        saved_cfg = EvolutionConfig(**st["config"])
        if config is not None:
            keep = {"max_generations", "stop_fitness"}
            diff = [
                f.name
                for f in fields(EvolutionConfig)
                if f.name not in keep and getattr(config, f.name) != getattr(saved_cfg, f.name)
            ]
            if diff:
                raise InvalidInputError(
                    f"{path}: the saved run used different settings for {', '.join(diff)}"
                )
            saved_cfg = config
        saved_kind = st["rater"].get("kind")
        want = "human" if saved_kind == "human" else "simulated"
        if rater.kind != want:
            raise InvalidInputError(
                f"{path}: the saved run was rated by a {want} rater, not a {rater.kind} one"
            )
        rater.load_state_dict(st["rater"])
        rng = _rng_from_state(st["rng"])
        evo = cls(st["mood"], rater, evaluator, saved_cfg, rng=rng, out_dir=path.parent, meta=st["meta"])
        evo.generation = int(st["generation"])
        evo.next_id = int(st["next_id"])
        evo.n_infeasible = int(st["n_infeasible"])
        evo.infeasible_reasons = dict(st["infeasible_reasons"])
        evo.population = [Individual.from_dict(p) for p in st["population"]]
        evo.history = list(st["history"])
        return evo

    def library_entries(self) -> list[dict[str, Any]]:
        """The population, fittest first, as gesture-library entries (with the key poses m1..m3)."""
        out = []
        for rank, ind in enumerate(self.ranked()):
            entry: dict[str, Any] = {"rank": rank + 1, **ind.to_dict()}
            if hasattr(self.evaluator, "plan"):
                try:
                    plan = self.evaluator.plan(ind.genome)
                    entry["segments"] = plan.segment_poses()
                    entry["amplitude"] = plan.amplitude
                except G.InfeasibleGestureError as exc:  # a stored genome is always feasible; say so if not
                    entry["segments_error"] = exc.reason
            out.append(entry)
        return out

    def write_library(self, path: str | Path) -> Path:
        """Write the final population as the mood's gesture library (``gestures.save_library``)."""
        meta = {
            "generations": self.generation,
            "stop_reason": self.stop_reason,
            "average_fitness": self.average_fitness,
            "config": asdict(self.config),
            "run": self.meta,
            "history": [{k: h[k] for k in ("generation", "mean", "max", "min")} for h in self.history],
        }
        return G.save_library(path, self.mood, self.library_entries(), meta=meta)


def _remove_temps(out_dir: Path) -> list[Path]:
    """Remove the temporary files of atomic writes that a kill cut short (``.gen_NNNN.json.*.tmp`` and the like).

    Runs under the folder's lock (or from the one process that owns the run), so no writer is using them.
    """
    gen_dir = Path(out_dir) / "generations"
    names = [p.name[1:].split(".json.", 1)[0] + ".json" for p in gen_dir.glob(".gen_*.json.*.tmp")]
    removed = safe_io.remove_stale_temps(gen_dir, names) if gen_dir.is_dir() else []
    return removed + safe_io.remove_stale_temps(out_dir, [_STATE_FILE, "gestures.json"])


def _write_json(path: Path, obj: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    safe_io.write_text(path, json.dumps(obj, indent=1) + "\n")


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
