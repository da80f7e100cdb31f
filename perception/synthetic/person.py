"""A seeded synthetic person: skeleton and face streams of a mood given step by step.

Design, traits and defaults: docs/synthetic_person.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from perception.errors import MalformedInputError
from perception.streams.face import FaceSequence
from perception.streams.skeleton import SkeletonSequence
from perception.synthetic.anatomy import BodyTraits
from perception.synthetic.body import DEFAULT_DROP_RATE, DEFAULT_NOISE_STD, SyntheticBody
from perception.synthetic.face import SyntheticFace
from perception.synthetic.face_render import FaceTraits
from perception.synthetic.photos import RealFaceBank
from perception.synthetic.recorded_body import RecordedBody, RecordedBodyBank
from perception.thesis import KINECT_FPS, STATE_PERIOD

__all__ = ["DEFAULT_EXPRESSIVENESS", "PersonChunk", "PersonTraits", "SyntheticPerson", "mood_timeline"]

# Default expressiveness of a person: uniform on this range (why: docs/synthetic_person.md).
DEFAULT_EXPRESSIVENESS = (0.4, 1.0)


def mood_timeline(
    rng: np.random.Generator,
    n_steps: int,
    switch_s: tuple[float, float] = (5.0, 20.0),
    start: int | None = None,
) -> NDArray[np.int64]:
    """Mood per 100 ms step that switches after a uniform ``switch_s`` seconds (whole steps).

    Args:
        rng: Random source.
        n_steps: Number of 100 ms steps.
        switch_s: ``(min, max)`` time between switches [s], 0.1 <= min <= max.
        start: First mood (0 positive, 1 negative); None draws it.

    Returns:
        (n_steps,) int64 of 0 / 1.
    """
    lo, hi = switch_s
    if not (isinstance(n_steps, (int, np.integer)) and n_steps >= 0):
        raise MalformedInputError(f"n_steps must be an int >= 0, got {n_steps!r}")
    if not (math.isfinite(lo) and math.isfinite(hi) and STATE_PERIOD <= lo <= hi):
        raise MalformedInputError(
            f"switch_s must be (min, max) with {STATE_PERIOD} <= min <= max, got {switch_s}"
        )
    if start not in (None, 0, 1):
        raise MalformedInputError(f"start must be 0, 1 or None, got {start!r}")
    mood = int(rng.integers(2)) if start is None else int(start)
    out = np.empty(n_steps, dtype=np.int64)
    i = 0
    lo_n, hi_n = round(lo / STATE_PERIOD), round(hi / STATE_PERIOD)
    while i < n_steps:
        run = int(rng.integers(lo_n, hi_n + 1))
        out[i : i + run] = mood
        i += run
        mood = 1 - mood
    return out


@dataclass(frozen=True)
class PersonTraits:
    """A synthetic person's traits.

    Attributes:
        expressiveness: Face expressiveness in [0, 1] (None in :meth:`SyntheticPerson` draws one).
        noise_std: Extra white Kinect joint noise per axis [m], in [0, 0.1], on top of the fitted model.
        drop_rate: Share of dropped skeleton frames, in [0, 0.5].
    """

    expressiveness: float = 0.6
    noise_std: float = DEFAULT_NOISE_STD
    drop_rate: float = DEFAULT_DROP_RATE

    def __post_init__(self) -> None:
        for name, lo, hi in (("expressiveness", 0.0, 1.0), ("noise_std", 0.0, 0.1), ("drop_rate", 0.0, 0.5)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise MalformedInputError(f"PersonTraits.{name} must be in [{lo}, {hi}], got {v!r}")


@dataclass(frozen=True)
class PersonChunk:
    """Both streams of a stretch of time, with the ground truth.

    Attributes:
        skeleton: Skeleton frames (30 Hz, dropped frames absent).
        faces: Face frames (crops and/or scores as configured; ``labels`` = shown expression).
        mood: True mood per 100 ms step, shape (n,), 0 positive / 1 negative.
        states: Intended body state per step, shape (n,), 0..9.
        t: Step start times, shape (n,) [s].
    """

    skeleton: SkeletonSequence
    faces: FaceSequence
    mood: NDArray[np.int64]
    states: NDArray[np.int64]
    t: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.mood.shape[0])

    @staticmethod
    def concatenate(parts: list[PersonChunk]) -> PersonChunk:
        """Join consecutive chunks."""
        if not parts:
            raise MalformedInputError("PersonChunk.concatenate: no chunks")
        return PersonChunk(
            SkeletonSequence.concatenate([p.skeleton for p in parts]),
            FaceSequence.concat([p.faces for p in parts]),
            np.concatenate([p.mood for p in parts]),
            np.concatenate([p.states for p in parts]),
            np.concatenate([p.t for p in parts]),
        )


class SyntheticPerson:
    """A narrator whose body and face express the mood given from outside, 100 ms step by step.

    Args:
        rng: Random source; traits (if drawn), body and face get independent child streams.
        traits: Person traits; None draws the expressiveness (uniform on :data:`DEFAULT_EXPRESSIVENESS`,
            0.4..1) and keeps the default Kinect noise (the fitted model, 2 % dropped frames).
        expressiveness: Overrides ``traits.expressiveness``.
        body_traits: Skeleton proportions; None draws them.
        face_traits: Face look; None draws it (with the person's expressiveness).
        face_images: Render face crops (the costly part).
        face_scores: Produce "upstream classifier" FER scores as well.
        face_fps: Face camera rate [Hz].
        face_frame_stride: Deliver only every k-th face camera frame (see
            :class:`~perception.synthetic.SyntheticFace`): render just the faces that will be
            classified.
        t0: Time of the first frame [s].
        real_faces: Show real face photographs of the shown expressions instead of cartoons (see
            :class:`~perception.synthetic.RealFaceBank`); every other stream is unchanged.
        face_image_stride: Draw cartoon faces only on every k-th delivered face frame (``image_stride`` of
            :class:`~perception.synthetic.SyntheticFace`; needs ``face_scores=False``).
        real_bodies: Play back recorded skeleton clips of the mood's valence instead of the synthetic body
            (:class:`~perception.synthetic.recorded_body.RecordedBody`, same body random stream and sensor);
            the chunks' ``states`` are then ``NO_STATE`` (-1).
    """

    def __init__(
        self,
        rng: np.random.Generator,
        traits: PersonTraits | None = None,
        *,
        expressiveness: float | None = None,
        body_traits: BodyTraits | None = None,
        face_traits: FaceTraits | None = None,
        face_images: bool = True,
        face_scores: bool = True,
        face_fps: float = KINECT_FPS,
        face_frame_stride: int = 1,
        t0: float = 0.0,
        real_faces: RealFaceBank | None = None,
        face_image_stride: int = 1,
        real_bodies: RecordedBodyBank | None = None,
    ) -> None:
        if not isinstance(rng, np.random.Generator):
            raise MalformedInputError(f"rng must be a numpy Generator, got {type(rng).__name__}")
        r_traits, r_body, r_face, self._r_timeline = rng.spawn(4)
        if traits is None:
            traits = PersonTraits(expressiveness=float(r_traits.uniform(*DEFAULT_EXPRESSIVENESS)))
        if expressiveness is not None:
            traits = PersonTraits(expressiveness, traits.noise_std, traits.drop_rate)
        self.traits = traits
        if face_traits is None:
            face_traits = FaceTraits.sample(r_traits, expressiveness=traits.expressiveness)
        if real_bodies is not None and not isinstance(real_bodies, RecordedBodyBank):
            raise MalformedInputError(
                f"real_bodies must be a RecordedBodyBank or None, got {type(real_bodies).__name__}"
            )
        body_kw = {"noise_std": traits.noise_std, "drop_rate": traits.drop_rate, "t0": t0}
        self.body: SyntheticBody | RecordedBody = (
            SyntheticBody(r_body, body_traits, **body_kw)
            if real_bodies is None
            else RecordedBody(real_bodies, r_body, body_traits, **body_kw)
        )
        self.face = SyntheticFace(
            r_face,
            face_traits,
            fps=face_fps,
            images=face_images,
            scores=face_scores,
            frame_stride=face_frame_stride,
            t0=t0,
            real_faces=real_faces,
            image_stride=face_image_stride,
        )
        self.t0 = float(t0)
        self._n_steps = 0

    @property
    def time(self) -> float:
        """Start of the next step [s]."""
        return self.t0 + self._n_steps * STATE_PERIOD

    @property
    def n_steps(self) -> int:
        """Steps rendered so far."""
        return self._n_steps

    def mood_timeline(self, n_steps: int, switch_s: tuple[float, float] = (5.0, 20.0)) -> NDArray[np.int64]:
        """A switching mood timeline from this person's own timeline stream (see :func:`mood_timeline`)."""
        return mood_timeline(self._r_timeline, n_steps, switch_s)

    def step(self, mood: int, duration: float = STATE_PERIOD) -> PersonChunk:
        """Render the next ``duration`` seconds (a whole number of 100 ms steps) in ``mood``.

        Args:
            mood: 0 positive, 1 negative.
            duration: [s], a positive multiple of 0.1.

        Returns:
            Both streams of the interval, and the truth.
        """
        if mood not in (0, 1) or isinstance(mood, bool):
            raise MalformedInputError(f"mood must be 0 (positive) or 1 (negative), got {mood!r}")
        n = round(duration / STATE_PERIOD)
        if not (math.isfinite(duration) and n >= 1 and abs(n * STATE_PERIOD - duration) < 1e-9):
            raise MalformedInputError(
                f"duration must be a positive multiple of {STATE_PERIOD} s, got {duration!r}"
            )
        return self.record(np.full(n, int(mood)))

    def record(self, moods: NDArray[np.integer] | list[int]) -> PersonChunk:
        """Render one step per entry of ``moods`` (0/1), continuing from the previous call.

        Args:
            moods: Mood per 100 ms step, shape (n,), n >= 1.

        Returns:
            Both streams over ``n * 0.1`` s, and the truth.
        """
        m = np.asarray(moods)
        if m.ndim != 1 or m.size == 0 or not np.isin(m, (0, 1)).all():
            raise MalformedInputError("moods must be a non-empty 1-D array of 0 (positive) / 1 (negative)")
        m = m.astype(np.int64)
        body = self.body.advance(m)
        parts = []
        change = np.flatnonzero(np.diff(m)) + 1
        bounds = np.concatenate([[0], change, [m.size]])
        for a, b in zip(bounds[:-1], bounds[1:]):
            parts.append(self.face.step(int(m[a]), (b - a) * STATE_PERIOD))
        nonempty = [p for p in parts if len(p)]
        faces = FaceSequence.concat(nonempty) if len(nonempty) > 1 else (nonempty or parts)[0]
        self._n_steps += m.size
        states = np.asarray(body.states, dtype=np.int64)
        return PersonChunk(body.skeleton, faces, m, states, np.asarray(body.t, dtype=np.float64))
