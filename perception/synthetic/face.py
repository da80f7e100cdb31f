"""A synthetic person's face over time: the expression process rendered as cartoon crops, photos or scores.

:class:`SyntheticFace` is the stateful source the guessing-game environment calls every 100 ms; shown
expressions follow :class:`~perception.synthetic.expressions.ExpressionProcess`, drawn by
:mod:`~perception.synthetic.face_render` (or real photographs,
:class:`~perception.synthetic.photos.RealFaceBank`).
``frame_stride`` delivers only every k-th camera frame, so a consumer that classifies one face every 200 ms
need not pay for drawing the others. :func:`synthesize_faces` is the batch form;
:func:`synthetic_face_dataset`
draws class-balanced labelled crops of many random persons for CNN training.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from perception.streams.face import FACE_SIZE, N_CLASSES, FaceSequence
from perception.synthetic.expressions import ExpressionProcess, upstream_scores
from perception.synthetic.face_render import FaceTraits, render_face, skip_face
from perception.synthetic.photos import RealFaceBank

__all__ = ["SyntheticFace", "synthesize_faces", "synthetic_face_dataset"]


class SyntheticFace:
    """A synthetic person's face over time; call :meth:`step` with the current mood to get the next frames.

    State (current expression episode, blink, clock) carries over between calls, and the expression process,
    the rendering and the scores draw from three child streams of ``rng``, so calling ``step`` every 100 ms
    gives bit-identical frames to one long call with the same moods.

    Args:
        rng: Random source (the traits, if drawn, come from it; then three child streams are spawned).
        traits: The person; None draws one with :meth:`FaceTraits.sample`.
        fps: Camera frame rate [Hz]; the expression process runs at this rate.
        images: Render 48x48 crops (the costly part; False gives scores only).
        scores: Produce "upstream classifier" score vectors.
        frame_stride: Deliver (and draw) only camera frames ``k`` with ``k % frame_stride == 0``, e.g. the
            frames a consumer will classify (``fps=30, frame_stride=6``: 5 faces per second). Shown
            expressions are those of the full-rate stream at the delivered times; images and scores are
            drawn only for the delivered frames.
        t0: Time of the first frame [s].
        real_faces: Show real photographs of the shown class (:class:`RealFaceBank`) instead of drawing
            cartoons; the expression process and the scores are the same as with cartoons (same seed, same
            shown classes), only the images differ.
        image_stride: Draw the cartoon only on delivered frames ``k`` with ``k % image_stride == 0`` (the ones
            a consumer will classify, e.g. a mood estimator's ``face_stride`` at one face per step); the other
            frames come with ``detected`` False and a blank crop. Their random numbers are still drawn, so
            every drawn frame and the labels equal those of ``image_stride=1``. Needs ``scores=False`` (an
            undetected frame has no scores); ignored with ``real_faces``.
    """

    def __init__(
        self,
        rng: np.random.Generator,
        traits: FaceTraits | None = None,
        *,
        fps: float = 30.0,
        images: bool = True,
        scores: bool = True,
        frame_stride: int = 1,
        t0: float = 0.0,
        real_faces: RealFaceBank | None = None,
        image_stride: int = 1,
    ) -> None:
        if not (math.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be a positive number, got {fps}")
        if (
            isinstance(frame_stride, bool)
            or not isinstance(frame_stride, numbers.Integral)
            or frame_stride < 1
        ):
            raise ValueError(f"frame_stride must be an int >= 1, got {frame_stride!r}")
        if (
            isinstance(image_stride, bool)
            or not isinstance(image_stride, numbers.Integral)
            or image_stride < 1
        ):
            raise ValueError(f"image_stride must be an int >= 1, got {image_stride!r}")
        if image_stride > 1 and scores:
            raise ValueError("image_stride > 1 needs scores=False (an undrawn frame has no scores)")
        if not (images or scores):
            raise ValueError("SyntheticFace needs images=True or scores=True")
        self.traits = FaceTraits.sample(rng) if traits is None else traits
        self._rng_expr, self._rng_img, self._rng_score = rng.spawn(3)
        self.fps = float(fps)
        self.frame_stride = int(frame_stride)
        self.image_stride = int(image_stride)
        self.images = images
        self.scores = scores
        self.t0 = float(t0)
        self._frame = 0  # index of the next frame
        self._end = 0.0  # time (relative to t0) up to which frames have been produced [s]
        self._process = ExpressionProcess(self._rng_expr, self.traits.expressiveness)
        self.real_faces = real_faces
        self._photo_episode = -1  # episode whose photograph self._photo holds
        self._photo: np.ndarray | None = None

    @property
    def time(self) -> float:
        """Time up to which frames have been produced [s] (absolute)."""
        return self.t0 + self._end

    def step(self, mood: int, duration: float) -> FaceSequence:
        """Produce the frames of the next ``duration`` seconds while the person is in ``mood``.

        Args:
            mood: 0 = positive, 1 = negative.
            duration: Length of the interval [s], >= 0. Frames fall at ``t0 + k / fps``; the interval
                ``[time, time + duration)`` gets the frames whose times lie in it (3 per 100 ms at 30 Hz).

        Returns:
            The frames (possibly none), with ``labels`` = shown class and scores/images as configured.
        """
        if mood not in (0, 1):
            raise ValueError(f"mood must be 0 (positive) or 1 (negative), got {mood!r}")
        if not (math.isfinite(duration) and duration >= 0):
            raise ValueError(f"duration must be a finite number >= 0, got {duration!r}")
        self._end += float(duration)
        # Frame k is due when k / fps < end (a tiny tolerance absorbs float drift of summed durations).
        n_due = int(math.floor(self._end * self.fps - 1e-6)) + 1
        n = max(n_due - self._frame, 0)
        e = self.traits.expressiveness
        shown, strength, blink, episode = self._process.frames(mood, n, 1.0 / self.fps)
        k = self._frame + np.arange(n)
        self._frame += n
        if self.frame_stride > 1:
            # Only every frame_stride-th camera frame is delivered (and drawn): the expression process above
            # ran at the full rate, so the delivered frames show what a full-rate camera would show then.
            keep = k % self.frame_stride == 0
            k, shown, strength, blink, episode = (
                k[keep],
                shown[keep],
                strength[keep],
                blink[keep],
                episode[keep],
            )
        t = self.t0 + k / self.fps
        imgs = None
        detected = None
        if self.images and self.real_faces is not None:
            imgs = np.empty((k.size, FACE_SIZE, FACE_SIZE), np.uint8)
            for i in range(k.size):
                if episode[i] != self._photo_episode:
                    self._photo = self.real_faces.draw(int(shown[i]), self._rng_img)
                    self._photo_episode = int(episode[i])
                assert self._photo is not None
                imgs[i] = RealFaceBank.frame(self._photo, self._rng_img)
        elif self.images:
            imgs = np.empty((k.size, FACE_SIZE, FACE_SIZE), np.uint8)
            drawn = k % self.image_stride == 0
            for i in range(k.size):
                if drawn[i]:
                    imgs[i] = render_face(
                        self.traits,
                        int(shown[i]),
                        self._rng_img,
                        intensity=float(strength[i]),
                        blink=float(blink[i]),
                    )
                else:
                    skip_face(self.traits, self._rng_img)
                    imgs[i] = 0
            detected = None if drawn.all() else drawn
        sc = upstream_scores(shown, strength, e, self._rng_score) if self.scores else None
        return FaceSequence(t=t, images=imgs, scores=sc, detected=detected, labels=shown)


def synthesize_faces(
    mood: np.ndarray,
    rng: np.random.Generator,
    *,
    traits: FaceTraits | None = None,
    fps: float = 30.0,
    images: bool = True,
    scores: bool = True,
    t0: float = 0.0,
) -> FaceSequence:
    """Batch form of :class:`SyntheticFace`: one frame per entry of ``mood``.

    Args:
        mood: Mood per frame, shape (M,), ints 0 = positive, 1 = negative.
        rng: Random source.
        traits: The person; None draws one.
        fps: Frame rate [Hz]; frame ``m`` is at ``t0 + m / fps``.
        images: Render 48x48 crops.
        scores: Produce score vectors.
        t0: Time of the first frame [s].

    Returns:
        M frames with ``labels`` = shown class.
    """
    mood = np.asarray(mood)
    if mood.ndim != 1 or not np.isin(mood, (0, 1)).all():
        raise ValueError("mood must be a 1-D array of 0 (positive) / 1 (negative)")
    face = SyntheticFace(rng, traits, fps=fps, images=images, scores=scores, t0=t0)
    if mood.size == 0:
        return face.step(0, 0.0)
    parts = []
    change = np.flatnonzero(np.diff(mood)) + 1
    bounds = np.concatenate([[0], change, [mood.size]])
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        # Durations in whole frames: frame k is due when k / fps < end.
        parts.append(face.step(int(mood[a]), (b - a) / fps))
    out = FaceSequence.concat(parts)
    if len(out) != mood.size:  # float rounding of the summed durations (never seen; guard the contract)
        raise AssertionError(f"synthesize_faces: produced {len(out)} frames for {mood.size} moods")
    return out


def synthetic_face_dataset(
    n: int,
    rng: np.random.Generator,
    *,
    classes: tuple[int, ...] | None = None,
    intensity: tuple[float, float] = (0.25, 1.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Class-balanced labelled crops, every image a freshly drawn person (for CNN training/evaluation).

    Args:
        n: Number of images.
        rng: Random source; different seeds give disjoint random persons.
        classes: FER class indices to draw (None: all 7); labels keep the FER indices.
        intensity: Range of expression intensity (uniform); neutral images always have intensity 1.

    Returns:
        ``images`` (n, 48, 48) uint8 and ``labels`` (n,) int64, in random order.
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    cls = np.arange(N_CLASSES) if classes is None else np.asarray(classes, dtype=np.int64)
    if cls.size == 0 or ((cls < 0) | (cls >= N_CLASSES)).any():
        raise ValueError(f"classes must be FER indices 0..{N_CLASSES - 1}, got {classes}")
    labels = cls[np.arange(n) % cls.size]
    labels = labels[rng.permutation(n)]
    images = np.empty((n, FACE_SIZE, FACE_SIZE), np.uint8)
    lo, hi = intensity
    for i in range(n):
        traits = FaceTraits.sample(rng)
        blink = 0.15 if rng.random() < 0.03 else 1.0
        images[i] = render_face(
            traits, int(labels[i]), rng, intensity=float(rng.uniform(lo, hi)), blink=blink
        )
    return images, labels
