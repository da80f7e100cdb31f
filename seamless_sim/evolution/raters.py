"""Who scores the gestures: the rater interface, simulated raters from LMA features, and their panel."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any, Protocol

import numpy as np

from perception.thesis import DIRECTION_CHANGE_HIGH, HAND_SPEED_HIGH, TRIANGLE_BY_MOOD
from seamless_sim import gestures as G
from seamless_sim.errors import InvalidInputError, NotFoundError
from seamless_sim.evolution.human import HumanRater
from seamless_sim.evolution.individuals import Individual
from seamless_sim.evolution.resume import _rng_from_state, _rng_state

__all__ = [
    "EFFORT_SCALE",
    "SHAPE_SIGMA",
    "Rater",
    "RaterPanel",
    "RaterProfile",
    "RatingItem",
    "SimulatedRater",
    "expected_score",
    "make_panel",
    "make_rater",
    "mood_evidence",
]

# Spread of a person's triangle features around their mood's mean [m] (choice; Table 3-9 gives the means).
# dz is wider: its two means differ by only 3.5 cm, so it should weigh little.
SHAPE_SIGMA: dict[str, float] = {"dx": 0.05, "dy": 0.15, "dz": 0.20, "l2": 0.20}
# Width of the movement cues around the Eq. 3-3 / 3-4 thresholds: one unit of log-odds per this much (choice).
EFFORT_SCALE: dict[str, float] = {"speed": 0.10, "direction_change": 0.15}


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
    G.check_mood(mood)
    ev = mood_evidence(features)
    sign = 1.0 if mood == "positive" else -1.0
    p_shape = _sigmoid(sign * profile.shape_gain * ev["shape"])
    p_effort = _sigmoid(sign * profile.effort_gain * ev["effort"])
    w = profile.posture_weight
    raw = 100.0 * (w * p_shape + (1.0 - w) * p_effort) + profile.bias
    return float(min(max(raw, 0.0), 100.0))


class SimulatedRater:
    """A simulated person rating gestures from their measured LMA features.

    Args:
        mood: The mood the gestures should express.
        profile: The person's traits.
        rng: Random generator of the rating noise.
    """

    kind = "simulated"

    def __init__(self, mood: str, profile: RaterProfile, rng: np.random.Generator) -> None:
        self.mood = G.check_mood(mood)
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
        self.mood = G.check_mood(state["mood"])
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


def make_rater(kind: str, mood: str, rng: np.random.Generator, **kwargs: Any) -> Rater:
    """``"simulated"``: :func:`make_panel` (``panel`` = size, default 5); ``"human"``: :class:`HumanRater`."""
    if kind == "simulated":
        return make_panel(mood, int(kwargs.pop("panel", 5)), rng, **kwargs)
    if kind == "human":
        return HumanRater(**kwargs)
    raise NotFoundError("rater", kind, ("human", "simulated"))
