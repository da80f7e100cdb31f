"""Seeded synthetic Kinect V2 skeletons of a person whose body expresses a mood, rendered chunk by chunk.

:class:`SyntheticBody` renders the next chunk (any whole number of 100 ms steps) for the mood of each step and
continues smoothly from the previous chunk; the output is bit-identical however the steps are chunked (every
random stream is consumed in step order). :func:`synthesize_body` renders a whole mood sequence at once.
It composes the body (:mod:`~perception.synthetic.anatomy`), the state process
(:mod:`~perception.synthetic.state_process`), the motion (:mod:`~perception.synthetic.motion`) and the sensor
(:mod:`~perception.synthetic.kinect_noise`). The model and its numbers: ``docs/synthetic_person.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.errors import PerceptionError
from perception.streams.skeleton import SkeletonSequence
from perception.synthetic.anatomy import BodyGeometry, BodySkeleton, BodyTraits
from perception.synthetic.kinect_noise import (
    KinectNoise,
    KinectNoiseProcess,
    KinectTracking,
    check_sensor_rates,
    resolve_kinect_noise,
)
from perception.synthetic.motion import HandMotion, Segment
from perception.synthetic.state_process import FRAMES_PER_STEP, draw_segment, plan_steps
from perception.thesis import KINECT_FPS, STATE_PERIOD

__all__ = ["DEFAULT_DROP_RATE", "DEFAULT_NOISE_STD", "BodyChunk", "SyntheticBody", "synthesize_body"]

DEFAULT_NOISE_STD = 0.0  # [m] extra white noise per joint and axis, on top of the fitted Kinect model
DEFAULT_DROP_RATE = 0.02  # fraction of frames dropped


@dataclass(frozen=True)
class BodyChunk:
    """A rendered chunk of steps.

    Attributes:
        skeleton: The frames (dropped frames absent), times [s].
        states: Intended body state per step, shape (n,), indices of ``BODY_STATES``.
        t: Step start times, shape (n,), [s].
        moods: The mood of each step, shape (n,), 0 = positive, 1 = negative.
    """

    skeleton: SkeletonSequence
    states: np.ndarray
    t: np.ndarray
    moods: np.ndarray


class SyntheticBody:
    """A synthetic narrator whose body expresses a mood, rendered chunk by chunk at 30 Hz.

    Args:
        rng: Random generator; the body draws four independent child streams from it once.
        traits: The person; ``None`` draws one with :meth:`BodyTraits.sample`.
        noise_std: Extra white sensor noise per joint and axis [m], added to ``kinect_noise`` (default 0;
            the first version's only noise, 5 mm).
        drop_rate: Fraction of frames dropped (independently).
        hand_dropout_rate: Untracked episodes per second of each hand group (Wrist, Hand, HandTip, Thumb).
        limb_dropout_rate: Untracked episodes per second of each elbow/knee/ankle/foot.
        flaky_rate: Extra single-frame untracked probability of hand tips and thumbs.
        t0: Time of the first frame [s].
        kinect_noise: Joint-noise model (default :meth:`KinectNoise.fitted`, fitted to real NTU RGB+D
            recordings); ``None`` = only the white ``noise_std``.

    Raises:
        PerceptionError: A rate or noise level is out of range.
    """

    def __init__(
        self,
        rng: np.random.Generator,
        traits: BodyTraits | None = None,
        *,
        noise_std: float = DEFAULT_NOISE_STD,
        drop_rate: float = DEFAULT_DROP_RATE,
        hand_dropout_rate: float = 0.1,
        limb_dropout_rate: float = 0.02,
        flaky_rate: float = 0.03,
        t0: float = 0.0,
        kinect_noise: KinectNoise | None | str = "fitted",
    ) -> None:
        check_sensor_rates("SyntheticBody", noise_std=noise_std, drop_rate=drop_rate,
                           hand_dropout_rate=hand_dropout_rate, limb_dropout_rate=limb_dropout_rate,
                           flaky_rate=flaky_rate)  # fmt: skip
        if not isinstance(rng, np.random.Generator):
            raise PerceptionError(f"SyntheticBody: rng must be a numpy Generator, got {type(rng).__name__}")
        r_traits, r_seg, self._r_noise, r_track, self._r_drop, r_kinect = rng.spawn(6)
        kinect_noise = resolve_kinect_noise("SyntheticBody", kinect_noise)
        self.kinect_noise = kinect_noise
        self._kinect = None if kinect_noise is None else KinectNoiseProcess(kinect_noise, r_kinect)
        self.traits = traits if traits is not None else BodyTraits.sample(r_traits)
        geo = BodyGeometry(self.traits)
        self.noise_std = float(noise_std)
        self.drop_rate = float(drop_rate)
        self.t0 = float(t0)
        self._step = 0  # next step to render
        self._seg: Segment | None = None
        self._r_seg = r_seg
        # Slow sway of the whole body [m] and of the head [rad]: sums of sinusoids with random phases.
        sway = (r_traits.uniform(0.08, 0.3, size=(2, 3)), r_traits.uniform(0, 2 * np.pi, size=(2, 3)))
        nod = (r_traits.uniform(0.1, 0.5, size=2), r_traits.uniform(0, 2 * np.pi, size=2))
        still_phase = r_traits.uniform(0, 2 * np.pi, size=(2, 2))
        self._skeleton = BodySkeleton(geo, sway, nod)
        self._tracking = KinectTracking(r_track, hand_dropout_rate, limb_dropout_rate, flaky_rate)
        # Initial pose: arms hanging, hands beside the thighs.
        rest = geo.hanging_hands(self.traits.shoulder_width + 0.1, forward=0.03, raise_by=0.02)
        self._motion = HandMotion(geo, r_seg, still_phase, rest)

    @property
    def time(self) -> float:
        """Start time of the next step to render [s]."""
        return self.t0 + self._step * STATE_PERIOD

    def advance(self, mood: int | np.ndarray, duration: float | None = None) -> BodyChunk:
        """Render the next chunk.

        Args:
            mood: The mood (0 positive, 1 negative) of every step of the chunk, or one per step, shape (n,).
            duration: Chunk length [s], a whole number of 100 ms steps; default one step (or ``len(mood)``
                steps for an array).

        Returns:
            The chunk: frames at 30 Hz in ``[time, time + duration)`` minus dropped ones, and the intended
            state of each step.

        Raises:
            PerceptionError: Bad mood values or a duration that is not a positive multiple of 100 ms.
        """
        moods = np.atleast_1d(np.asarray(mood))
        if moods.ndim != 1 or moods.size == 0 or not np.isin(moods, (0, 1)).all():
            raise PerceptionError(
                f"SyntheticBody.advance: mood must be 0 (positive) or 1 (negative), got {mood!r}"
            )
        if duration is not None:
            n = round(duration / STATE_PERIOD)
            if n < 1 or abs(n * STATE_PERIOD - duration) > 1e-6:
                raise PerceptionError(
                    f"SyntheticBody.advance: duration must be a positive multiple of {STATE_PERIOD} s, "
                    f"got {duration!r}"
                )
            if moods.size == 1:
                moods = np.repeat(moods, n)
            elif moods.size != n:
                raise PerceptionError(f"SyntheticBody.advance: {moods.size} moods for {n} steps")
        moods = moods.astype(np.int64)
        return self._render(moods)

    def _start_segment(self, k0: int, mood: int, current: Segment | None) -> Segment:
        state, n_frames = draw_segment(self._r_seg, mood)
        return self._motion.segment(k0, k0 + n_frames, state, mood, current)

    def _render(self, moods: np.ndarray) -> BodyChunk:
        n = moods.size
        j0 = self._step
        states, pieces, self._seg = plan_steps(moods, j0, self._seg, self._start_segment)
        self._step = j0 + n
        k_all = np.arange(FRAMES_PER_STEP * j0, FRAMES_PER_STEP * (j0 + n))
        hands = np.empty((k_all.size, 2, 3))
        for seg, ka, kb in pieces:
            ks = np.arange(ka, kb)
            hands[ks - k_all[0]] = self._motion.hands(seg, ks)
        xyz = self._skeleton.joints(k_all, hands)
        tracked = self._tracking.sample(k_all.size)
        xyz += self._r_noise.normal(0.0, 1.0, size=xyz.shape) * self.noise_std
        if self._kinect is not None:
            xyz += self._kinect.sample(k_all.size)
        keep = self._r_drop.random(k_all.size) >= self.drop_rate
        t = self.t0 + k_all / KINECT_FPS
        seq = SkeletonSequence(t[keep], xyz[keep], tracked[keep])
        return BodyChunk(
            skeleton=seq,
            states=states,
            t=self.t0 + (j0 + np.arange(n)) * STATE_PERIOD,
            moods=moods.copy(),
        )


def synthesize_body(
    moods: np.ndarray,
    rng: np.random.Generator,
    *,
    traits: BodyTraits | None = None,
    noise_std: float = DEFAULT_NOISE_STD,
    drop_rate: float = DEFAULT_DROP_RATE,
    hand_dropout_rate: float = 0.1,
    limb_dropout_rate: float = 0.02,
    flaky_rate: float = 0.03,
    t0: float = 0.0,
    kinect_noise: KinectNoise | None | str = "fitted",
) -> tuple[SkeletonSequence, np.ndarray]:
    """Render a whole mood sequence (one mood per 100 ms step) with a :class:`SyntheticBody`.

    Args:
        moods: Mood per step, shape (N,), 0 = positive, 1 = negative.
        rng: Random generator.
        traits: The person (``None`` = drawn from ``rng``).
        noise_std: Extra white sensor noise per joint and axis [m] (on top of ``kinect_noise``).
        drop_rate: Fraction of dropped frames.
        hand_dropout_rate: Untracked episodes per second of each hand group.
        limb_dropout_rate: Untracked episodes per second of each other limb joint.
        flaky_rate: Single-frame untracked probability of hand tips and thumbs.
        t0: Time of the first frame [s].
        kinect_noise: Joint-noise model; see :class:`SyntheticBody`.

    Returns:
        ``(skeleton, intended_states)``: 30 Hz frames over ``N * 0.1`` s, and the intended state per step,
        shape (N,), indices of ``BODY_STATES``.
    """
    body = SyntheticBody(
        rng,
        traits,
        noise_std=noise_std,
        drop_rate=drop_rate,
        hand_dropout_rate=hand_dropout_rate,
        limb_dropout_rate=limb_dropout_rate,
        flaky_rate=flaky_rate,
        t0=t0,
        kinect_noise=kinect_noise,
    )
    moods = np.asarray(moods)
    if moods.size == 0:
        return SkeletonSequence.empty(), np.zeros(0, dtype=np.int64)
    chunk = body.advance(moods)
    return chunk.skeleton, chunk.states
