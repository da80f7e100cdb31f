"""Recorded skeleton clips played back as a body: a clip of the current mood's valence, cut at each switch.

:class:`RecordedBody` has the interface of :class:`~perception.synthetic.SyntheticBody` (``time``,
``advance(mood, duration) -> BodyChunk``), so :class:`~perception.synthetic.SyntheticPerson` can use either.
For each step it plays frames of a clip of that step's valence (0 positive, 1 negative) from a
:class:`RecordedBodyBank`: a first clip from a random frame, the next clip of the same valence from its start
when one ends, and a new clip of the other valence, from a random frame, at the first frame of a step whose
mood differs. Each clip is moved rigidly so that its mean SpineBase lies at the person's place in the Kinect
camera frame and turned by the person's yaw, both drawn as for a synthetic body
(:meth:`~perception.synthetic.BodyTraits.sample`); the sensor (fitted Kinect joint noise, untracked joints,
dropped frames) is the synthetic body's. Every random stream is consumed in frame order, so the output is the
same however the steps are chunked, and deterministic under a seed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from perception.errors import MalformedInputError, PerceptionError
from perception.streams.skeleton import SkeletonSequence
from perception.synthetic.anatomy import BodyTraits
from perception.synthetic.body import DEFAULT_DROP_RATE, DEFAULT_NOISE_STD, BodyChunk
from perception.synthetic.kinect_noise import (
    KinectNoise,
    KinectNoiseProcess,
    KinectTracking,
    check_sensor_rates,
    resolve_kinect_noise,
)
from perception.synthetic.state_process import FRAMES_PER_STEP
from perception.thesis import KINECT_FPS, KINECT_JOINTS, STATE_PERIOD

__all__ = ["NO_STATE", "RecordedBody", "RecordedBodyBank"]

NO_STATE = -1  # ``BodyChunk.states`` of a recorded body: a recording has no intended body state
_SPINE_BASE = KINECT_JOINTS.index("SpineBase")
_VALENCE_OF_MOOD = {"positive": 0, "negative": 1}


def _resample(seq: SkeletonSequence, where: str) -> tuple[np.ndarray, np.ndarray]:
    """Joints (F, 25, 3) and tracked flags (F, 25) at 30 Hz from the clip's first frame (linear in time)."""
    t = np.asarray(seq.t, dtype=np.float64)
    xyz = np.asarray(seq.xyz, dtype=np.float64)
    tracked = np.asarray(seq.tracked, dtype=bool)
    if t.size < 2:
        raise MalformedInputError(f"{where}: a clip needs at least 2 frames, got {t.size}")
    if not (np.isfinite(t).all() and np.isfinite(xyz).all() and (np.diff(t) > 0).all()):
        raise MalformedInputError(f"{where}: frame times must increase and joints be finite")
    n = int(math.floor((t[-1] - t[0]) * KINECT_FPS + 1e-6)) + 1
    tq = t[0] + np.arange(n) / KINECT_FPS
    if n == t.size and np.allclose(tq, t, atol=1e-4):
        return xyz.copy(), tracked.copy()
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, t.size - 2)
    w = np.clip((tq - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)[:, None, None]
    out = (1.0 - w) * xyz[i] + w * xyz[i + 1]
    return out, tracked[i] & tracked[i + 1]


class RecordedBodyBank:
    """Recorded skeleton clips with their valence (0 positive, 1 negative), resampled to 30 Hz.

    Args:
        clips: ``(clip, valence)`` pairs; each clip a :class:`SkeletonSequence` in a Kinect camera frame (e.g.
            from :func:`perception.read_skeleton`) of at least 2 frames; both valences must be present.
        names: A name per clip (default ``clip0``, ``clip1``, ...), for reports.
        source: Where the clips come from, for reports.

    Raises:
        MalformedInputError: A valence other than 0 / 1, a valence without clips, a bad clip.
    """

    def __init__(self, clips: Sequence[tuple[SkeletonSequence, int]], names: Sequence[str] | None = None,
                 source: str = "") -> None:  # fmt: skip
        clips = list(clips)
        names = [f"clip{i}" for i in range(len(clips))] if names is None else [str(n) for n in names]
        if len(names) != len(clips):
            raise MalformedInputError(f"RecordedBodyBank: {len(names)} names for {len(clips)} clips")
        self.names: list[str] = names
        self.source = str(source)
        self.valences = np.empty(len(clips), dtype=np.int64)
        self._xyz: list[np.ndarray] = []
        self._tracked: list[np.ndarray] = []
        self._centre: list[np.ndarray] = []
        for i, item in enumerate(clips):
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], SkeletonSequence)):
                raise MalformedInputError(f"RecordedBodyBank: clips[{i}] must be (SkeletonSequence, valence)")
            seq, v = item
            if isinstance(v, bool) or v not in (0, 1):
                raise MalformedInputError(f"RecordedBodyBank: clips[{i}] ({names[i]}): valence not 0 / 1, "
                                          f"got {v!r}")  # fmt: skip
            xyz, tracked = _resample(seq, f"RecordedBodyBank: clips[{i}] ({names[i]})")
            self.valences[i] = int(v)
            self._xyz.append(xyz)
            self._tracked.append(tracked)
            self._centre.append(xyz[:, _SPINE_BASE].mean(axis=0))
        for v in (0, 1):
            if not (self.valences == v).any():
                raise MalformedInputError(f"RecordedBodyBank: no clip of valence {v} "
                                          f"({'positive' if v == 0 else 'negative'})")  # fmt: skip
        self._of = [np.flatnonzero(self.valences == v) for v in (0, 1)]

    @classmethod
    def from_corpus(cls, index: str | Path, root: str | Path, split: str, *, core_only: bool = True,
                    suffix: str = ".bvh") -> RecordedBodyBank:  # fmt: skip
        """The positive and negative clips of one split of a corpus index (``perception.body_mood.corpus``).

        Args:
            index: The corpus index JSON.
            root: The folder that holds the clips' files.
            split: ``train``, ``validation`` or ``test``.
            core_only: Only the core styles (happy; sad, angry), not the extra ones (proud, tired, ...).
            suffix: The clips' file suffix.

        Raises:
            MalformedInputError: A bad index or clip file, an unknown split, or a valence without clips.
        """
        from perception.body_mood.corpus import SPLITS, read_corpus
        from perception.streams.skeleton import read_skeleton

        if split not in SPLITS:
            raise MalformedInputError(f"{index}: split {split!r} not in {SPLITS}")
        clips, _ = read_corpus(index)
        chosen = [
            c for c in clips if c.split == split and c.mood in _VALENCE_OF_MOOD and (c.core or not core_only)
        ]
        pairs = [(read_skeleton(c.path(root, suffix)), _VALENCE_OF_MOOD[c.mood]) for c in chosen]
        return cls(pairs, [c.id for c in chosen], source=f"{index} ({split}) in {root}")

    def __len__(self) -> int:
        return len(self._xyz)

    def n_frames(self, i: int) -> int:
        """Frames of clip ``i`` at 30 Hz."""
        return int(self._xyz[i].shape[0])

    def clips_of(self, valence: int) -> np.ndarray:
        """Indices of the clips of ``valence`` (0 positive, 1 negative)."""
        return self._of[int(valence)].copy()

    def frames(self, i: int, start: int, stop: int) -> tuple[np.ndarray, np.ndarray]:
        """Frames start:stop of clip ``i`` about its mean SpineBase: joints (n, 25, 3), tracked (n, 25)."""
        return self._xyz[i][start:stop] - self._centre[i], self._tracked[i][start:stop]

    def body(self, rng: np.random.Generator, traits: BodyTraits | None = None, **kwargs) -> RecordedBody:
        """A :class:`RecordedBody` playing this bank (keyword arguments as :class:`RecordedBody`)."""
        return RecordedBody(self, rng, traits, **kwargs)


class RecordedBody:
    """A body that plays back recorded clips of the current mood's valence, chunk by chunk at 30 Hz.

    The interface of :class:`~perception.synthetic.SyntheticBody`; ``BodyChunk.states`` is :data:`NO_STATE`.

    Args:
        bank: The clips.
        rng: Random generator; the body draws independent child streams from it once (placement, playback,
            noise, tracking, drops).
        traits: Only ``position`` (SpineBase place in the camera frame) and ``yaw`` are used; ``None`` draws
            them with :meth:`BodyTraits.sample` as a synthetic body does.
        noise_std: Extra white sensor noise per joint and axis [m], added to ``kinect_noise``.
        drop_rate: Fraction of frames dropped (independently).
        hand_dropout_rate: Untracked episodes per second of each hand group.
        limb_dropout_rate: Untracked episodes per second of each elbow/knee/ankle/foot.
        flaky_rate: Extra single-frame untracked probability of hand tips and thumbs.
        t0: Time of the first frame [s].
        kinect_noise: Joint-noise model (default the fitted one); ``None`` = only ``noise_std``.

    Raises:
        PerceptionError: A bad bank, rng, rate or noise level.
    """

    def __init__(
        self,
        bank: RecordedBodyBank,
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
        if not isinstance(bank, RecordedBodyBank):
            raise PerceptionError(f"RecordedBody: bank must be a RecordedBodyBank, got {type(bank).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise PerceptionError(f"RecordedBody: rng must be a numpy Generator, got {type(rng).__name__}")
        check_sensor_rates("RecordedBody", noise_std=noise_std, drop_rate=drop_rate,
                           hand_dropout_rate=hand_dropout_rate, limb_dropout_rate=limb_dropout_rate,
                           flaky_rate=flaky_rate)  # fmt: skip
        if not math.isfinite(t0):
            raise PerceptionError(f"RecordedBody: t0 must be finite, got {t0!r}")
        r_traits, self._r_play, self._r_noise, r_track, self._r_drop, r_kinect = rng.spawn(6)
        kinect_noise = resolve_kinect_noise("RecordedBody", kinect_noise)
        self.kinect_noise = kinect_noise
        self._kinect = None if kinect_noise is None else KinectNoiseProcess(kinect_noise, r_kinect)
        self._tracking = KinectTracking(r_track, hand_dropout_rate, limb_dropout_rate, flaky_rate)
        self.traits = traits if traits is not None else BodyTraits.sample(r_traits)
        cy, sy = math.cos(self.traits.yaw), math.sin(self.traits.yaw)
        self._rot = np.array([[cy, 0.0, -sy], [0.0, 1.0, 0.0], [sy, 0.0, cy]])  # the synthetic body's yaw
        self._pos = np.asarray(self.traits.position, dtype=np.float64)
        self.bank = bank
        self.noise_std, self.drop_rate, self.t0 = float(noise_std), float(drop_rate), float(t0)
        self._step = 0
        self._clip: int | None = None  # clip playing now, its next frame, and its valence
        self._frame = 0
        self._valence = -1
        self.log: list[tuple[int, str, int]] = []  # (first frame index, clip name, clip frame) of each piece

    @property
    def time(self) -> float:
        """Start time of the next step to render [s]."""
        return self.t0 + self._step * STATE_PERIOD

    def advance(self, mood: int | np.ndarray, duration: float | None = None) -> BodyChunk:
        """Render the next chunk (the arguments and result of :meth:`SyntheticBody.advance`).

        Raises:
            PerceptionError: Bad mood values or a duration that is not a positive multiple of 100 ms.
        """
        moods = np.atleast_1d(np.asarray(mood))
        if moods.ndim != 1 or moods.size == 0 or not np.isin(moods, (0, 1)).all():
            raise PerceptionError(
                f"RecordedBody.advance: mood must be 0 (positive) or 1 (negative), got {mood!r}"
            )
        if duration is not None:
            n = round(duration / STATE_PERIOD)
            if not math.isfinite(duration) or n < 1 or abs(n * STATE_PERIOD - duration) > 1e-6:
                raise PerceptionError(f"RecordedBody.advance: duration must be a positive multiple of "
                                      f"{STATE_PERIOD} s, got {duration!r}")  # fmt: skip
            if moods.size == 1:
                moods = np.repeat(moods, n)
            elif moods.size != n:
                raise PerceptionError(f"RecordedBody.advance: {moods.size} moods for {n} steps")
        moods = moods.astype(np.int64)
        n = moods.size
        j0 = self._step
        k0 = FRAMES_PER_STEP * j0
        frame_mood = np.repeat(moods, FRAMES_PER_STEP)
        xyz = np.empty((frame_mood.size, len(KINECT_JOINTS), 3))
        rec_tracked = np.empty((frame_mood.size, len(KINECT_JOINTS)), dtype=bool)
        i = 0
        while i < frame_mood.size:
            v = int(frame_mood[i])
            if self._clip is None or v != self._valence:  # a mood switch: a clip of the new valence
                self._start_clip(v, from_start=False, k=k0 + i)
            elif self._frame >= self.bank.n_frames(self._clip):  # the clip ended: the next of this valence
                self._start_clip(v, from_start=True, k=k0 + i)
            run_end = i + 1
            while run_end < frame_mood.size and frame_mood[run_end] == v:
                run_end += 1
            take = min(run_end - i, self.bank.n_frames(self._clip) - self._frame)
            part, trk = self.bank.frames(self._clip, self._frame, self._frame + take)
            xyz[i : i + take] = part @ self._rot.T + self._pos
            rec_tracked[i : i + take] = trk
            self._frame += take
            i += take
        self._step = j0 + n
        tracked = self._tracking.sample(frame_mood.size) & rec_tracked
        xyz += self._r_noise.normal(0.0, 1.0, size=xyz.shape) * self.noise_std
        if self._kinect is not None:
            xyz += self._kinect.sample(frame_mood.size)
        keep = self._r_drop.random(frame_mood.size) >= self.drop_rate
        t = self.t0 + (k0 + np.arange(frame_mood.size)) / KINECT_FPS
        return BodyChunk(
            skeleton=SkeletonSequence(t[keep], xyz[keep], tracked[keep]),
            states=np.full(n, NO_STATE, dtype=np.int64),
            t=self.t0 + (j0 + np.arange(n)) * STATE_PERIOD,
            moods=moods.copy(),
        )

    def _start_clip(self, valence: int, *, from_start: bool, k: int) -> None:
        of = self.bank.clips_of(valence)
        self._clip = int(of[int(self._r_play.integers(of.size))])
        self._frame = 0 if from_start else int(self._r_play.integers(self.bank.n_frames(self._clip)))
        self._valence = valence
        self.log.append((k, self.bank.names[self._clip], self._frame))
