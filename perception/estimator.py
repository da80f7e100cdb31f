"""Mood from a skeleton stream and a face stream, batch or online: body states + face scores -> a mood model.

How the streams are lined up, the ablations and the costs: docs/mood.md ("The estimator").
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from perception.errors import MalformedInputError
from perception.hmm import MISSING, MoodFilter, MoodFusionHMM, MoodHMM, MoodModel
from perception.states import BodyStates, BodyStateTracker, body_states
from perception.streams.face import FaceSequence
from perception.streams.skeleton import SkeletonSequence
from perception.thesis import FER_CLASSES, STATE_PERIOD

__all__ = ["MODELS", "FaceScorer", "MoodEstimate", "MoodEstimator", "face_rows"]

_log = logging.getLogger(__name__)
_N_CLASSES = len(FER_CLASSES)
_STEP_EPS = 1e-6  # fraction of a step: float slack when assigning frame times to steps (as perception.lma)
MODELS = ("thesis", "fusion")  # MoodEstimator(model=...): MoodHMM (default) or MoodFusionHMM


@runtime_checkable
class FaceScorer(Protocol):
    """What reads face crops: ``perception.face.FaceClassifier``, or any object with this method."""

    def predict_proba(self, images: NDArray[np.uint8]) -> NDArray[np.float64]:
        """FER scores (M, 7) of face crops (M, 48, 48), rows in :data:`perception.thesis.FER_CLASSES` order."""
        ...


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
    """Mood from a skeleton stream and a face stream (how the streams are lined up: docs/mood.md, "The estimator").

    Args:
        hmm: The mood model, a :class:`~perception.hmm.MoodHMM` or a
            :class:`~perception.hmm.MoodFusionHMM`; default the ``model``'s with its default parameters.
        classifier: Reads the face images (a :class:`FaceScorer`, e.g. a ``FaceClassifier``); None loads the
            shipped real-camera checkpoint on first need.
        model: ``"thesis"`` (default: :class:`~perception.hmm.MoodHMM`, face -> transitions, Eq. 3-5..3-8)
            or ``"fusion"`` (:class:`~perception.hmm.MoodFusionHMM`, face as a second observation); must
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
        classifier: FaceScorer | None = None,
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
        elif not isinstance(hmm, MoodModel):
            raise MalformedInputError(
                f"hmm must be a MoodHMM or a MoodFusionHMM (a perception.hmm.MoodModel), got {type(hmm).__name__}"
            )
        if model is not None and model != hmm.name:
            raise MalformedInputError(f"model={model!r} but hmm is a {type(hmm).__name__}")
        self.model = hmm.name
        self.hmm: MoodModel = hmm
        self._classifier = classifier
        self.use_body = bool(use_body)
        self.use_face = bool(use_face)
        if fallback_transitions is None:
            fb = np.full((2, 2), 0.5)
        elif self.model != MoodHMM.name:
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
        # Transitions given to the model at every step instead of its own: only a user's fallback without
        # the face (the default 0.5/0.5 is the thesis model's own value with no face).
        self._override = fb if (fallback_transitions is not None and not self.use_face) else None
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
    def classifier(self) -> FaceScorer:
        """The face classifier (the shipped CNN is loaded on first use)."""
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
        if faces.scores is not None and (self.use_given_scores or self._scores_pushed or faces.images is None):
            sc = faces.scores[pick]
        elif faces.images is not None:
            sc = self.classifier.predict_proba(faces.images[pick])
        else:
            raise MalformedInputError("face stream has neither images nor scores")
        return face_rows(sc, step[pick], n_steps)

    def _obs(self, states: NDArray[np.int64]) -> NDArray[np.int64]:
        return states if self.use_body else np.full_like(states, MISSING)

    def _decode(
        self, obs: NDArray[np.int64], face: NDArray[np.float64], *, filtered: bool = True
    ) -> tuple[NDArray[np.float64] | None, NDArray[np.int8]]:
        """Filtered P(positive) (unless ``filtered`` is False) and the Viterbi path of one recording."""
        f = face if self.use_face else None
        p = self.hmm.filter(obs, face=f, transitions=self._override) if filtered else None
        return p, self.hmm.viterbi(obs, face=f, transitions=self._override)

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
        self._tracker = BodyStateTracker(t0=self.t0)
        self._filter: MoodFilter = self.hmm.online()
        self._t0: float | None = self.t0
        self._pending_faces: list[FaceSequence] = []
        self._done: list[MoodEstimate] = []
        self._n_steps = 0
        self._scores_pushed = False  # push(face_scores=...) gave the scores of the frames it would classify

    @property
    def n_steps(self) -> int:
        """Steps emitted so far (online)."""
        return self._n_steps

    def frames_to_classify(self, faces: FaceSequence) -> NDArray[np.intp]:
        """Indices of the frames of a chunk about to be pushed whose images this estimator would classify.

        Detected frames on every ``face_stride``-th step, the last ``faces_per_step`` of each step, when the
        face channel is on and the chunk has images the estimator reads (not its own scores). A caller that
        runs one classifier call for many estimators gives each one these frames' scores in :meth:`push`.

        Raises:
            MalformedInputError: The step grid is not known yet (no ``t0`` and nothing pushed).
        """
        if not self.use_face or len(faces) == 0 or faces.images is None:
            return np.zeros(0, dtype=np.intp)
        if faces.scores is not None and self.use_given_scores:
            return np.zeros(0, dtype=np.intp)
        if self._t0 is None:
            raise MalformedInputError(
                "frames_to_classify needs the step grid: give t0, or push skeleton frames first"
            )
        step = _step_index(faces.t, self._t0)
        usable = faces.detected.copy()
        if self.face_stride > 1:
            usable &= step % self.face_stride == 0
        return _pick_frames(step, usable, self.faces_per_step)

    def push(
        self,
        skeleton: SkeletonSequence | None = None,
        faces: FaceSequence | None = None,
        *,
        face_scores: ArrayLike | None = None,
    ) -> MoodEstimate:
        """Feed the next chunk of either stream or both; returns the steps that became final.

        Args:
            skeleton: New skeleton frames (later than every frame pushed before), or None.
            faces: New face frames (later than those pushed before), or None.
            face_scores: FER scores (K, 7) of ``faces.images[self.frames_to_classify(faces)]``, computed by the
                caller (one classifier call for many estimators); None: the estimator classifies them. Give
                them on every push or on none.

        Returns:
            The newly final steps (possibly none), ``path`` None.
        """
        self._queue_faces(faces, face_scores)
        if skeleton is None:
            return _empty_estimate()
        return self._absorb(self._tracker.push(skeleton))

    @staticmethod
    def push_many(
        estimators: Sequence[MoodEstimator],
        skeletons: Sequence[SkeletonSequence | None],
        faces: Sequence[FaceSequence | None],
        face_scores: Sequence[ArrayLike | None] | None = None,
    ) -> list[MoodEstimate]:
        """``[e.push(s, f, face_scores=c) for e, s, f, c in zip(...)]`` with one body-state feature pass.

        Each estimator's result is bit for bit its own :meth:`push`'s
        (:meth:`~perception.states.BodyStateTracker.push_many`); the HMM runs per estimator, and so does the
        face classifier unless ``face_scores`` (one entry per estimator, see :meth:`push`) gives the scores.
        For many independent persons at once, e.g. one per game of a vector env.

        Raises:
            ValueError: The three sequences differ in length, or a skeleton chunk is not later than its
                estimator's last frame (then no estimator has taken anything).
        """
        scores = [None] * len(faces) if face_scores is None else list(face_scores)
        if not len(estimators) == len(skeletons) == len(faces) == len(scores):
            raise ValueError(
                f"{len(estimators)} estimators, {len(skeletons)} skeleton and {len(faces)} face chunks, "
                f"{len(scores)} face score sets"
            )
        body = [i for i, sk in enumerate(skeletons) if sk is not None]
        trackers = [estimators[i]._tracker for i in body]
        states = BodyStateTracker.push_many(trackers, [skeletons[i] for i in body])
        new = dict(zip(body, states, strict=True))
        out = []
        for i, (est, fc, sc) in enumerate(zip(estimators, faces, scores, strict=True)):
            est._queue_faces(fc, sc)
            out.append(est._absorb(new[i]) if i in new else _empty_estimate())
        return out

    def _queue_faces(self, faces: FaceSequence | None, scores: ArrayLike | None = None) -> None:
        if faces is None or not len(faces):
            if scores is not None and np.asarray(scores).size:
                raise MalformedInputError("face_scores given without face frames")
            return
        if scores is not None:
            faces = self._with_pushed_scores(faces, np.asarray(scores, dtype=np.float64))
        self._pending_faces.append(faces)

    def _with_pushed_scores(self, faces: FaceSequence, scores: NDArray[np.float64]) -> FaceSequence:
        """``faces`` with ``scores`` on the frames :meth:`frames_to_classify` picks (one-hot neutral elsewhere)."""
        pick = self.frames_to_classify(faces)
        if scores.shape != (pick.size, _N_CLASSES):
            raise MalformedInputError(
                f"face_scores must have shape ({pick.size}, {_N_CLASSES}) (the frames_to_classify of the chunk), "
                f"got {scores.shape}"
            )
        rows = np.zeros((len(faces), _N_CLASSES))
        rows[:, FER_CLASSES.index("neutral")] = 1.0  # never classified (as FaceClassifier.classify marks them)
        rows[pick] = scores
        self._scores_pushed = True
        return faces.with_scores(rows)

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
            row = face[i]  # all zero without a face (and always with use_face=False)
            p[i] = self._filter.step(int(obs[i]), row if row.any() else None, self._override)
        self._n_steps += n
        labels = np.asarray(new.labels, dtype=np.int64)
        est = MoodEstimate(np.asarray(new.t, dtype=np.float64), labels, face, p, None)
        self._done.append(est)
        return est

    def _take_faces(self, stop_step: int) -> FaceSequence | None:
        """Pending face frames of steps before ``stop_step``; later ones stay pending, earlier are dropped."""
        if not self._pending_faces:
            return None
        pending = self._pending_faces
        seq = pending[0] if len(pending) == 1 else FaceSequence.concat(pending)
        assert self._t0 is not None
        step = _step_index(seq.t, self._t0)
        later = step >= stop_step
        self._pending_faces = [seq.select(later)] if later.any() else []
        return seq.select(~later)

    def __repr__(self) -> str:
        return (
            f"MoodEstimator(model={self.model!r}, use_body={self.use_body}, use_face={self.use_face}, "
            f"faces_per_step={self.faces_per_step}, face_stride={self.face_stride}, hmm={self.hmm!r})"
        )
