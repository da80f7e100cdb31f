"""Mood from a skeleton stream and a face stream: body states + face scores -> HMM, batch or online.

:class:`MoodEstimator` lines both streams up on the 100 ms step grid of the body states
(:func:`perception.states.body_states`, step ``n`` covers ``[t0 + 0.1 n, t0 + 0.1 (n + 1))``):

- Body: one body state per step (``-1`` where the skeleton gave no usable data: a missing observation).
- Face: the face frames whose times fall in a step (any rate, gaps allowed; both streams share one
  clock). Of the frames with a detected face, the last ``faces_per_step`` (default 1) are classified by the
  CNN (:class:`perception.face.FaceClassifier`) and their score vectors averaged into the step's FER row;
  a step without a detected face gets an all-zero row ("no face": 0.5/0.5 transitions). With
  ``face_stride = k`` only every k-th step's face is classified (the 1 s face window of
  :meth:`perception.mood.MoodHMM.transitions` still holds about 10 / k faces): this is how to cut the CNN
  cost for live use. Face streams that already carry scores (an upstream classifier ran) are used as
  they are unless ``use_given_scores=False``.
- Mood: per step the filtered P(positive) (causal) and, over a clip, the Viterbi path, from one of two models
  (``model=``): ``"thesis"`` (default), :class:`perception.mood.MoodHMM`: the body state is the observation and
  the face sets the transition matrix (thesis Eq. 3-5..3-8); or ``"fusion"``,
  :class:`perception.mood.MoodFusionHMM`: the face group is a second observation, both channels are tempered
  for the seconds-long holds of postures and expressions, and a constant sticky chain carries the memory.
  Both see exactly the same body states and face rows. On held-out synthetic persons
  (``experiments/mood_accuracy.py``) the fusion model is right on 0.966 of the 3 s clips (issue 3 asks 0.97)
  and the thesis model on 0.822: the thesis model's face can favour a mood by at most a factor of 2 per step,
  against a body state counted every step (see :mod:`perception.mood` and perception/README.md for the figures).

Batch: :meth:`MoodEstimator.estimate` on whole recordings. Online: :meth:`MoodEstimator.push` chunks of
either stream as they arrive (for example every 100 ms) and get back the steps that became final; a step
is final when its body state is (:data:`perception.states.LATENCY`, about 1.7 s after the step ends: the
body features need 1 s of future data plus the gap allowance). Its filtered value then comes from
:class:`perception.mood.MoodOnlineFilter` (O(1) per step) and equals the batch result on the same data.
:meth:`MoodEstimator.history` returns everything so far with the Viterbi path over it.

Ablations: ``use_body=False`` treats every body state as missing (face only); ``use_face=False`` ignores
the face: the thesis model then uses ``fallback_transitions`` (default 0.5/0.5, the thesis' no-face value) at
every step, the fusion model just has no face evidence.

Cost (one core, ``experiments/bench_perception.py``): :meth:`MoodEstimator.push` of a 100 ms chunk is about
1 ms (the online body-state tracker) plus one CNN call at batch 1 (about 1.5-2 ms) for each step whose face
is classified; the mood filter itself is a few microseconds for either model.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from perception.errors import MalformedInputError
from perception.mood import (
    MISSING,
    MoodFusionHMM,
    MoodFusionOnlineFilter,
    MoodHMM,
    MoodOnlineFilter,
    OnlineFilter,
)
from perception.thesis import FER_CLASSES, STATE_PERIOD

if TYPE_CHECKING:
    from perception.face import FaceClassifier
    from perception.states import BodyStates
    from perception.streams.face import FaceSequence
    from perception.streams.skeleton import SkeletonSequence

__all__ = ["MODELS", "MoodEstimate", "MoodEstimator", "face_rows"]

_log = logging.getLogger(__name__)
_N_CLASSES = len(FER_CLASSES)
_STEP_EPS = 1e-6  # fraction of a step: float slack when assigning frame times to steps (as perception.lma)
MODELS = ("thesis", "fusion")  # MoodEstimator(model=...): MoodHMM (default) or MoodFusionHMM


@dataclass(frozen=True)
class MoodEstimate:
    """Mood estimates per 100 ms step.

    Attributes:
        t: Step start times, shape (N,), [s].
        states: Body state per step, shape (N,), int64, 0..9 = A..J, -1 = missing.
        face: FER scores per step, shape (N, 7); an all-zero row means no face was used for that step.
        p_positive: Filtered P(positive | data up to the step), shape (N,).
        path: Viterbi mood path over the estimate, shape (N,), int8 (0 positive, 1 negative), or None
            (online chunks; see :meth:`MoodEstimator.history`).
    """

    t: NDArray[np.float64]
    states: NDArray[np.int64]
    face: NDArray[np.float64]
    p_positive: NDArray[np.float64]
    path: NDArray[np.int8] | None = None

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def mood(self) -> NDArray[np.int8]:
        """Filtered decision per step, (N,) int8: 1 (negative) where P(positive) < 0.5, else 0."""
        return (self.p_positive < 0.5).astype(np.int8)

    @staticmethod
    def concatenate(parts: list[MoodEstimate]) -> MoodEstimate:
        """Join consecutive estimates (paths are dropped unless every part has one)."""
        if not parts:
            return _empty_estimate()
        paths = [p.path for p in parts]
        return MoodEstimate(
            t=np.concatenate([p.t for p in parts]),
            states=np.concatenate([p.states for p in parts]),
            face=np.concatenate([p.face for p in parts]),
            p_positive=np.concatenate([p.p_positive for p in parts]),
            path=None if any(p is None for p in paths) else np.concatenate(paths),  # type: ignore[arg-type]
        )


def _empty_estimate() -> MoodEstimate:
    return MoodEstimate(
        np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros((0, _N_CLASSES)), np.zeros(0), np.zeros(0, np.int8)
    )


def _step_index(t: NDArray[np.float64], t0: float) -> NDArray[np.int64]:
    return np.floor((t - t0) / STATE_PERIOD + _STEP_EPS).astype(np.int64)


def _pick_frames(step: NDArray[np.int64], usable: NDArray[np.bool_], per_step: int) -> NDArray[np.intp]:
    """Indices of the last ``per_step`` usable frames of each step (frames in time order)."""
    idx = np.flatnonzero(usable)
    if idx.size == 0 or per_step <= 0:
        return idx[:0]
    s = step[idx]
    # Rank from the end within each run of equal steps: keep ranks < per_step.
    last_of_run = np.r_[s[1:] != s[:-1], True]
    run_end = np.flatnonzero(last_of_run)
    run_id = np.cumsum(np.r_[False, last_of_run[:-1]])
    rank_from_end = run_end[run_id] - np.arange(idx.size)
    return idx[rank_from_end < per_step]


def face_rows(
    scores: NDArray[np.float64], step: NDArray[np.int64], n_steps: int
) -> NDArray[np.float64]:
    """Average score rows (M, 7) by step index (M,) into (n_steps, 7); steps without frames get zeros."""
    out = np.zeros((n_steps, _N_CLASSES))
    if scores.shape[0] == 0:
        return out
    ok = (step >= 0) & (step < n_steps)
    counts = np.bincount(step[ok], minlength=n_steps).astype(np.float64)
    for c in range(_N_CLASSES):
        out[:, c] = np.bincount(step[ok], weights=scores[ok, c], minlength=n_steps)
    has = counts > 0
    out[has] /= counts[has, None]
    return out


class MoodEstimator:
    """Mood from a skeleton stream and a face stream (see the module docstring).

    Args:
        hmm: The mood model, a :class:`~perception.mood.MoodHMM` or a
            :class:`~perception.mood.MoodFusionHMM`; default the ``model``'s with its default parameters.
        classifier: Face CNN for face images; None loads the shipped checkpoint on first need.
        model: ``"thesis"`` (default: :class:`~perception.mood.MoodHMM`, face -> transitions, Eq. 3-5..3-8)
            or ``"fusion"`` (:class:`~perception.mood.MoodFusionHMM`, face as a second observation); must
            agree with ``hmm`` when both are given.
        use_body: Use the body states (False: face only).
        use_face: Use the face (False: body only, with ``fallback_transitions``).
        fallback_transitions: (2, 2) transitions used at every step when ``use_face`` is False; default
            0.5/0.5 (the thesis' value without a face). Thesis model only (the fusion model keeps its own
            constant transitions and just drops the face evidence).
        faces_per_step: Detected face frames classified per 100 ms step (the last ones of the step).
        face_stride: Classify the face of every k-th step only.
        use_given_scores: Use a face stream's own scores when it has them (else classify its images).
        t0: Start of step 0 [s]; None: the multiple of 100 ms at or before the first skeleton frame.
    """

    def __init__(
        self,
        hmm: MoodHMM | MoodFusionHMM | None = None,
        classifier: FaceClassifier | None = None,
        *,
        model: str | None = None,
        use_body: bool = True,
        use_face: bool = True,
        fallback_transitions: ArrayLike | None = None,
        faces_per_step: int = 1,
        face_stride: int = 1,
        use_given_scores: bool = True,
        t0: float | None = None,
    ) -> None:
        if model is not None and model not in MODELS:
            raise MalformedInputError(f"model must be one of {MODELS}, got {model!r}")
        if hmm is None:
            hmm = MoodFusionHMM() if model == "fusion" else MoodHMM()
        elif not isinstance(hmm, (MoodHMM, MoodFusionHMM)):
            raise MalformedInputError(f"hmm must be a MoodHMM or a MoodFusionHMM, got {type(hmm).__name__}")
        kind = "fusion" if isinstance(hmm, MoodFusionHMM) else "thesis"
        if model is not None and model != kind:
            raise MalformedInputError(f"model={model!r} but hmm is a {type(hmm).__name__}")
        self.model = kind
        self.hmm: MoodHMM | MoodFusionHMM = hmm
        self._classifier = classifier
        self.use_body = bool(use_body)
        self.use_face = bool(use_face)
        if fallback_transitions is None:
            fb = np.full((2, 2), 0.5)
        elif self.model == "fusion":
            raise MalformedInputError("fallback_transitions applies to the thesis model only")
        else:
            fb = np.asarray(fallback_transitions, dtype=np.float64)
            if fb.shape != (2, 2) or not np.isfinite(fb).all() or (fb < 0).any():
                raise MalformedInputError(
                    f"fallback_transitions must be a (2, 2) stochastic matrix, got {fb!r}"
                )
            if not np.allclose(fb.sum(axis=1), 1.0, atol=1e-6):
                raise MalformedInputError(f"fallback_transitions rows must sum to 1, got {fb.sum(axis=1)}")
        self.fallback_transitions = fb
        for name, v in (("faces_per_step", faces_per_step), ("face_stride", face_stride)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise MalformedInputError(f"{name} must be an int >= 1, got {v!r}")
        self.faces_per_step = int(faces_per_step)
        self.face_stride = int(face_stride)
        self.use_given_scores = bool(use_given_scores)
        self.t0 = t0
        self.reset()

    # ------------------------------------------------------------------------------------------ helpers

    @property
    def classifier(self) -> FaceClassifier:
        """The face CNN (loaded on first use)."""
        if self._classifier is None:
            from perception.face import FaceClassifier

            self._classifier = FaceClassifier.load()
        return self._classifier

    def _face_scores(
        self, faces: FaceSequence | None, t0: float, n_steps: int, first_step: int = 0
    ) -> NDArray[np.float64]:
        """FER rows (n_steps, 7) for steps first_step .. first_step + n_steps - 1."""
        if not self.use_face or faces is None or len(faces) == 0:
            return np.zeros((n_steps, _N_CLASSES))
        step = _step_index(faces.t, t0) - first_step
        usable = faces.detected & (step >= 0) & (step < n_steps)
        if self.face_stride > 1:
            usable &= (step + first_step) % self.face_stride == 0
        pick = _pick_frames(step, usable, self.faces_per_step)
        if pick.size == 0:
            return np.zeros((n_steps, _N_CLASSES))
        if faces.scores is not None and (self.use_given_scores or faces.images is None):
            sc = faces.scores[pick]
        elif faces.images is not None:
            sc = self.classifier.predict_proba(faces.images[pick])
        else:
            raise MalformedInputError("face stream has neither images nor scores")
        return face_rows(sc, step[pick], n_steps)

    def _obs(self, states: NDArray[np.int64]) -> NDArray[np.int64]:
        return states if self.use_body else np.full_like(states, MISSING)

    def _transitions(self, face: NDArray[np.float64]) -> NDArray[np.float64]:
        assert isinstance(self.hmm, MoodHMM)
        if self.use_face:
            return self.hmm.transitions(face)
        return self.fallback_transitions

    def _decode(
        self, obs: NDArray[np.int64], face: NDArray[np.float64], *, filtered: bool = True
    ) -> tuple[NDArray[np.float64] | None, NDArray[np.int8]]:
        """Filtered P(positive) (unless ``filtered`` is False) and the Viterbi path of one recording."""
        if isinstance(self.hmm, MoodFusionHMM):
            f = face if self.use_face else None
            p = self.hmm.filter(obs, face=f) if filtered else None
            return p, self.hmm.viterbi(obs, face=f)
        trans = self._transitions(face)
        p = self.hmm.filter(obs, transitions=trans) if filtered else None
        return p, self.hmm.viterbi(obs, transitions=trans)

    # ------------------------------------------------------------------------------------------ batch

    def estimate(
        self,
        skeleton: SkeletonSequence | None = None,
        faces: FaceSequence | None = None,
        *,
        states: BodyStates | None = None,
    ) -> MoodEstimate:
        """Mood of a whole recording: filtered P(positive) per step and the Viterbi path over all steps.

        Args:
            skeleton: The skeleton recording (or give ``states``).
            faces: The face stream (crops and/or scores), or None.
            states: Body states already computed (:func:`perception.states.body_states`), instead of
                ``skeleton``.

        Returns:
            One estimate per body-state step.
        """
        if states is None:
            if skeleton is None:
                raise MalformedInputError("estimate needs a skeleton sequence or body states")
            from perception.states import body_states

            states = body_states(skeleton, t0=self.t0)
        n = len(states)
        if n == 0:
            return _empty_estimate()
        t0 = float(states.t[0])
        face = self._face_scores(faces, t0, n)
        obs = self._obs(np.asarray(states.labels))
        p, path = self._decode(obs, face)
        labels = np.asarray(states.labels, dtype=np.int64)
        return MoodEstimate(np.asarray(states.t, dtype=np.float64), labels, face, p, path)

    # ------------------------------------------------------------------------------------------ online

    def reset(self) -> None:
        """Forget the streams (the next push starts a new recording)."""
        from perception.states import BodyStateTracker

        self._tracker = BodyStateTracker(t0=self.t0)
        self._filter: MoodOnlineFilter | MoodFusionOnlineFilter
        if isinstance(self.hmm, MoodFusionHMM):
            self._filter = self.hmm.online()
        else:
            self._filter = MoodOnlineFilter(self.hmm)
            self._plain_filter = OnlineFilter(self.hmm)  # body only: fixed fallback transitions
        self._t0: float | None = self.t0
        self._pending_faces: list[FaceSequence] = []
        self._done: list[MoodEstimate] = []
        self._n_steps = 0

    @property
    def n_steps(self) -> int:
        """Steps emitted so far (online)."""
        return self._n_steps

    def push(
        self, skeleton: SkeletonSequence | None = None, faces: FaceSequence | None = None
    ) -> MoodEstimate:
        """Feed the next chunk of either stream or both; returns the steps that became final.

        Args:
            skeleton: New skeleton frames (later than every frame pushed before), or None.
            faces: New face frames (later than those pushed before), or None.

        Returns:
            The newly final steps (possibly none), ``path`` None.
        """
        if faces is not None and len(faces):
            self._pending_faces.append(faces)
        if skeleton is None:
            return _empty_estimate()
        return self._absorb(self._tracker.push(skeleton))

    def flush(self) -> MoodEstimate:
        """End of stream: return the steps still waiting for future skeleton data."""
        return self._absorb(self._tracker.flush())

    def history(self) -> MoodEstimate:
        """Every step emitted so far, with the Viterbi path over them."""
        est = MoodEstimate.concatenate(self._done)
        if len(est) == 0:
            return est
        _, path = self._decode(self._obs(est.states), est.face, filtered=False)
        return MoodEstimate(est.t, est.states, est.face, est.p_positive, path)

    def _absorb(self, new: BodyStates) -> MoodEstimate:
        n = len(new)
        if n == 0:
            return _empty_estimate()
        if self._t0 is None:
            self._t0 = float(new.t[0]) - STATE_PERIOD * self._n_steps
        first = self._n_steps
        faces = self._take_faces(first + n)
        face = self._face_scores(faces, self._t0, n, first_step=first)
        obs = self._obs(np.asarray(new.labels))
        p = np.empty(n)
        for i in range(n):
            if self.use_face:
                row = face[i]
                p[i] = self._filter.step(int(obs[i]), row if row.any() else None)
            elif self.model == "fusion":
                p[i] = self._filter.step(int(obs[i]), None)
            else:
                p[i] = float(self._plain_filter.step(int(obs[i]), self.fallback_transitions)[0])
        self._n_steps += n
        labels = np.asarray(new.labels, dtype=np.int64)
        est = MoodEstimate(np.asarray(new.t, dtype=np.float64), labels, face, p, None)
        self._done.append(est)
        return est

    def _take_faces(self, stop_step: int) -> FaceSequence | None:
        """Pending face frames of steps before ``stop_step``; later ones stay pending, earlier are dropped."""
        if not self._pending_faces:
            return None
        from perception.streams.face import FaceSequence

        pending = self._pending_faces
        seq = pending[0] if len(pending) == 1 else FaceSequence.concat(pending)
        assert self._t0 is not None
        step = _step_index(seq.t, self._t0)
        later = step >= stop_step
        self._pending_faces = [seq.select(later)] if later.any() else []
        return seq.select(~later)

    def __repr__(self) -> str:
        extra = f"window={self.hmm.window}" if isinstance(self.hmm, MoodHMM) else repr(self.hmm)
        return (
            f"MoodEstimator(model={self.model!r}, use_body={self.use_body}, use_face={self.use_face}, "
            f"faces_per_step={self.faces_per_step}, face_stride={self.face_stride}, {extra})"
        )
