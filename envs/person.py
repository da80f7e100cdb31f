"""The simulated person of the guessing game: a hidden preferred box, a mood that follows the ball, two streams.

The person watches the robot's hand. While the ball is over their preferred box their mood drifts positive,
over the other box negative (thesis 4.2.2). The robot never sees the preference or the mood: it sees only the
person's Kinect skeleton and face streams, rendered by ``perception.synthetic.SyntheticPerson`` from the
mood, and must infer the mood with the HMM like it would with a real person.

Mood dynamics, per 100 ms step (all knobs are ``PersonTraits``):

* the person reacts to where the ball was ``reaction_delay`` seconds ago: +1 over the preferred box, -1 over
  the other, and no pull while the ball is between boxes;
* a valence ``v`` in [-1, 1] follows that pull as a first-order lag with time constant ``mood_inertia``;
* with ``preference < 1`` the pull is mixed with an own mood that switches every 5-20 s regardless of the ball
  (``preference = 0``: a person with no preference, whose mood says nothing about the boxes);
* the expressed mood is positive when ``v > 0.1``, negative when ``v < -0.1``, and keeps its last value in
  between (hysteresis), then ``mood_noise`` flips it for single steps at random (a person is not a sensor).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields, replace

import numpy as np

from envs.errors import EnvError
from perception.synthetic import RealFaceBank
from perception.synthetic.person import PersonChunk, SyntheticPerson, mood_timeline
from perception.synthetic.person import PersonTraits as StreamTraits
from perception.synthetic.recorded_body import RecordedBodyBank
from perception.thesis import STATE_PERIOD

__all__ = ["BOXES", "GamePerson", "GamePersonTraits", "PersonTraitRanges", "sample_traits", "with_preference"]

BOXES = ("A", "B")
_HYSTERESIS = 0.1
_FACE_FPS = 10.0  # face camera rate in the game [Hz]: one face per 100 ms step keeps the CNN cost low


@dataclass(frozen=True)
class GamePersonTraits:
    """How a simulated person reacts and expresses.

    Attributes:
        expressiveness: Face expressiveness in [0, 1].
        noise_std: Extra white Kinect joint noise [m], on top of the noise model fitted to real recordings
            (``perception.synthetic.kinect_noise``).
        drop_rate: Share of dropped skeleton frames.
        reaction_delay: Delay between the ball's position and the person's reaction [s].
        mood_inertia: Time constant of the mood's drift [s].
        preference: Weight in [0, 1] of the ball in the mood (0: no preference).
        mood_noise: Probability per step that the expressed mood flips for that step.
    """

    expressiveness: float = 0.6
    noise_std: float = 0.0
    drop_rate: float = 0.02
    reaction_delay: float = 0.5
    mood_inertia: float = 0.8
    preference: float = 1.0
    mood_noise: float = 0.02

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise EnvError(f"GamePersonTraits.{f.name} must be a finite number, got {v!r}")
        for name in ("expressiveness", "preference", "mood_noise"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise EnvError(f"GamePersonTraits.{name} must be in [0, 1], got {getattr(self, name)}")
        for name in ("reaction_delay", "mood_inertia"):
            if not 0.0 <= getattr(self, name) <= 10.0:
                raise EnvError(f"GamePersonTraits.{name} must be in [0, 10] s, got {getattr(self, name)}")
        self.stream_traits()  # validates the stream traits

    def stream_traits(self) -> StreamTraits:
        """The traits of the skeleton and face streams."""
        return StreamTraits(expressiveness=self.expressiveness, noise_std=self.noise_std, drop_rate=self.drop_rate)


@dataclass(frozen=True)
class PersonTraitRanges:
    """Uniform ranges a population of persons is drawn from (``sample_traits``); a pair (x, x) fixes a trait."""

    expressiveness: tuple[float, float] = (0.4, 1.0)
    noise_std: tuple[float, float] = (0.0, 0.0)  # extra white noise; the fitted Kinect model is always on
    drop_rate: tuple[float, float] = (0.0, 0.04)
    reaction_delay: tuple[float, float] = (0.3, 0.8)
    mood_inertia: tuple[float, float] = (0.4, 1.5)
    preference: tuple[float, float] = (1.0, 1.0)
    mood_noise: tuple[float, float] = (0.0, 0.05)


def sample_traits(rng: np.random.Generator, ranges: PersonTraitRanges | None = None) -> GamePersonTraits:
    """Draw one person's traits uniformly from ``ranges``."""
    ranges = ranges or PersonTraitRanges()
    values = {}
    for f in fields(ranges):
        lo, hi = getattr(ranges, f.name)
        if hi < lo:
            raise EnvError(f"PersonTraitRanges.{f.name} must be (low, high) with low <= high, got ({lo}, {hi})")
        values[f.name] = float(lo if lo == hi else rng.uniform(lo, hi))
    return GamePersonTraits(**values)


class GamePerson:
    """A person with a hidden preferred box who watches the ball, stepped every 100 ms.

    Args:
        rng: Random source (mood noise, own mood, and the stream generators get independent children).
        preferred_box: ``"A"`` or ``"B"``.
        traits: Reaction and expression traits.
        face_images: Render face crops (the robot runs its face CNN on them); False gives only FER scores,
            as if an upstream classifier ran (faster, for large sweeps).
        real_faces: Show real face photographs instead of cartoons (:class:`RealFaceBank`).
        face_image_stride: Draw the cartoon face only on every k-th 100 ms step (the steps the robot's
            estimator classifies, its ``face_stride``); the other steps' face frames are marked undetected.
            The random streams, and so every drawn face, are those of ``face_image_stride=1``.
        real_bodies: Play back recorded skeleton clips of the shown mood's valence instead of the synthetic
            body (:class:`perception.synthetic.recorded_body.RecordedBodyBank`); the face is unchanged.
    """

    def __init__(self, rng: np.random.Generator, preferred_box: str, traits: GamePersonTraits | None = None,
                 *, face_images: bool = True, real_faces: RealFaceBank | None = None,
                 face_image_stride: int = 1,
                 real_bodies: RecordedBodyBank | None = None) -> None:  # fmt: skip
        if preferred_box not in BOXES:
            raise EnvError(f"preferred_box must be one of {BOXES}, got {preferred_box!r}")
        self.preferred_box = preferred_box
        self.traits = traits or GamePersonTraits()
        r_streams, r_own, self._r_noise = rng.spawn(3)
        t = self.traits
        self.streams = SyntheticPerson(
            r_streams,
            t.stream_traits(),
            face_images=face_images,
            face_scores=not face_images,
            face_fps=_FACE_FPS,
            real_faces=real_faces,
            face_image_stride=face_image_stride if face_images else 1,
            real_bodies=real_bodies,
        )
        self._own = mood_timeline(r_own, 6000)  # 10 min of a mood of their own (used when preference < 1)
        self._delay = deque([None] * max(0, round(t.reaction_delay / STATE_PERIOD)))
        self._alpha = 1.0 - math.exp(-STATE_PERIOD / t.mood_inertia) if t.mood_inertia > 0 else 1.0
        self.valence = 0.0
        self._mood = int(r_own.integers(2))  # before any evidence the person is in either mood
        self.n_steps = 0

    @property
    def time(self) -> float:
        """Start of the next step [s]."""
        return self.streams.time

    @property
    def mood(self) -> int:
        """The mood the person is in now (0 positive, 1 negative): ground truth, hidden from the robot."""
        return self._mood

    def _pull(self, ball_over: str | None) -> float | None:
        self._delay.append(ball_over)
        seen = self._delay.popleft()
        own = 1.0 - 2.0 * float(self._own[self.n_steps % self._own.size])  # +1 positive, -1 negative
        p = self.traits.preference
        if seen is None:
            return None if p >= 1.0 else (1.0 - p) * own
        ball = 1.0 if seen == self.preferred_box else -1.0
        return p * ball + (1.0 - p) * own

    def step(self, ball_over: str | None) -> PersonChunk:
        """Advance 100 ms with the ball over ``"A"``, ``"B"`` or neither (None); returns both streams.

        The same as ``render([react(ball_over)])``.

        Returns:
            The skeleton and face frames of the step and the truth (``mood`` as expressed).
        """
        return self.render([self.react(ball_over)])

    def render(self, moods: list[int]) -> PersonChunk:
        """Both streams of the steps whose shown moods ``react`` returned, in one call.

        The stream generators draw their random numbers in time order, so one call for several steps gives
        the same frames as one call per step (``SyntheticPerson.record``), only faster.
        """
        return self.streams.record(np.asarray(moods, dtype=np.int64))

    def react(self, ball_over: str | None) -> int:
        """Advance the mood 100 ms with the ball over ``"A"``, ``"B"`` or neither (None).

        Returns:
            The mood shown in this step (0 positive, 1 negative; ``mood_noise`` may flip it for the step),
            for :meth:`render`.
        """
        if ball_over not in (None, *BOXES):
            raise EnvError(f"ball_over must be 'A', 'B' or None, got {ball_over!r}")
        pull = self._pull(ball_over)
        if pull is not None:
            self.valence += self._alpha * (pull - self.valence)
        if self.valence > _HYSTERESIS:
            self._mood = 0
        elif self.valence < -_HYSTERESIS:
            self._mood = 1
        shown = self._mood
        if self._r_noise.random() < self.traits.mood_noise:
            shown = 1 - shown
        self.n_steps += 1
        return shown


def with_preference(traits: GamePersonTraits, preference: float) -> GamePersonTraits:
    """A copy of ``traits`` with another preference weight."""
    return replace(traits, preference=preference)
