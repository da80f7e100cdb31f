"""The thesis' mood model (Eq. 3-5..3-8): body states observed, transition matrices from the face."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from perception import thesis
from perception.errors import MalformedInputError
from perception.hmm.discrete import TIE_TOL, BaseHMM, OnlineFilter
from perception.hmm.emission_sets import resolve_emissions
from perception.hmm.validate import check_face

_N_FER = len(thesis.FER_CLASSES)

__all__ = [
    "DEFAULT_FACE_WINDOW",
    "DEFAULT_MIN_PROB",
    "MoodHMM",
    "MoodOnlineFilter",
    "face_transition_probs",
]

DEFAULT_FACE_WINDOW = 10  # face frames (100 ms steps) averaged for each transition: 1 s
DEFAULT_MIN_PROB = 1e-3  # face-derived a_pp, a_nn are clipped to [this, 1 - this]


def face_transition_probs(
    face: ArrayLike, window: int = DEFAULT_FACE_WINDOW, min_prob: float = DEFAULT_MIN_PROB
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Stay probabilities ``(a_pp, a_nn)`` per step from FER scores (thesis Eq. 3-6, 3-7).

    For step n the window holds the face frames n-window+1..n (the current one included; fewer at the
    start). ``a_pp`` is the mean confidence (top score) of the window's frames whose top class is in the
    positive group (happy, surprise); ``a_nn`` the same for the negative group (angry, disgust, fear, sad).
    A group with no frame in the window (only neutral faces, or no face) gives 0.5. Both are then clipped
    to ``[min_prob, 1 - min_prob]``.

    Args:
        face: FER scores (..., N, 7), rows are class probabilities; an all-zero row means "no face".
        window: Window length in steps (100 ms each), >= 1.
        min_prob: Clip margin, 0 < min_prob <= 0.5.

    Returns:
        ``(a_pp, a_nn)``, each (..., N).
    """
    f = check_face(face)
    if isinstance(window, bool) or not isinstance(window, (int, np.integer)) or window < 1:
        raise MalformedInputError(f"window must be an int >= 1 (steps), got {window!r}")
    if not (0 < min_prob <= 0.5):
        raise MalformedInputError(f"min_prob must be in (0, 0.5], got {min_prob}")
    conf = f.max(axis=-1)
    top = f.argmax(axis=-1)
    present = conf > 0
    pos = present & np.isin(top, thesis.POSITIVE_EMOTIONS)
    neg = present & np.isin(top, thesis.NEGATIVE_EMOTIONS)

    def window_mean(mask: NDArray[np.bool_]) -> NDArray[np.float64]:
        val = np.where(mask, conf, 0.0)
        cnt = mask.astype(np.int64)
        sv = val.copy()
        sc = cnt.copy()
        n = val.shape[-1]
        for k in range(1, min(window, n)):  # sum of the window's frames, oldest last (no cumsum drift)
            sv[..., k:] += val[..., : n - k]
            sc[..., k:] += cnt[..., : n - k]
        mean = np.where(sc > 0, sv / np.maximum(sc, 1), 0.5)
        return np.clip(mean, min_prob, 1.0 - min_prob)

    return window_mean(pos), window_mean(neg)


def _stay_to_matrices(a_pp: NDArray[np.float64], a_nn: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.empty((*a_pp.shape, 2, 2))
    out[..., 0, 0] = a_pp
    out[..., 0, 1] = 1.0 - a_pp
    out[..., 1, 0] = 1.0 - a_nn
    out[..., 1, 1] = a_nn
    return out


class MoodHMM(BaseHMM):
    """The thesis' mood model: hidden moods {0 positive, 1 negative}, observed body states 0 .. S-1.

    The S body states are those of ``thesis.BODY_STATES`` (A..J).

    Emissions and start default to the thesis' Eq. 3-8 and Table 3-12 values (``perception.thesis``);
    transitions come from the face (:meth:`transitions`), or default to 0.5/0.5 (the thesis' value for a
    neutral face or no face) when neither face scores nor transitions are given.

    Args:
        emissions: (2, S) emission probabilities, rows positive / negative, or the name of a set of
            :mod:`perception.hmm.emission_sets` (``"thesis"``, ``"bandai_fitted"``, ``"net_odds"``); default
            ``thesis.EMISSIONS``.
        start: (2,) start distribution; default ``thesis.START_PROB``.
        window: Face window for the transitions, in 100 ms steps (default 10 = 1 s).
        min_prob: Clip margin for face-derived stay probabilities (default 1e-3): a fully confident face
            still leaves a 0.1 % chance to switch, so that logs stay finite and strong body evidence can
            override a wrong face.
        tie_tol: Viterbi tie tolerance (see docs/mood.md).
    """

    name = "thesis"

    def __init__(
        self,
        emissions: ArrayLike | str | None = None,
        start: ArrayLike | None = None,
        *,
        window: int = DEFAULT_FACE_WINDOW,
        min_prob: float = DEFAULT_MIN_PROB,
        tie_tol: float = TIE_TOL,
    ) -> None:
        em = resolve_emissions(emissions)
        st = thesis.START_PROB if start is None else start
        em_arr = np.asarray(em, dtype=np.float64)
        if em_arr.shape != (len(thesis.MOODS), len(thesis.BODY_STATES)):
            raise MalformedInputError(
                f"emissions must have shape ({len(thesis.MOODS)}, {len(thesis.BODY_STATES)}), "
                f"got {em_arr.shape}"
            )
        super().__init__(st, em_arr, None, tie_tol=tie_tol)
        if isinstance(window, bool) or not isinstance(window, (int, np.integer)) or window < 1:
            raise MalformedInputError(f"window must be an int >= 1 (steps), got {window!r}")
        if not (0 < min_prob <= 0.5):
            raise MalformedInputError(f"min_prob must be in (0, 0.5], got {min_prob}")
        self.window = int(window)
        self.min_prob = float(min_prob)

    def __repr__(self) -> str:
        return f"MoodHMM(window={self.window}, min_prob={self.min_prob:g})"

    def transitions(self, face: ArrayLike) -> NDArray[np.float64]:
        """Per-step transition matrices from FER scores (Eq. 3-5..3-7).

        Args:
            face: FER scores (..., N, 7) per 100 ms step (classes in ``thesis.FER_CLASSES`` order); an
                all-zero row means no face at that step.

        Returns:
            (..., N, 2, 2); ``[n]`` is the matrix from step n-1 to step n (``[0]`` unused), rows
            ``[[a_pp, 1 - a_pp], [1 - a_nn, a_nn]]``.
        """
        a_pp, a_nn = face_transition_probs(face, self.window, self.min_prob)
        return _stay_to_matrices(a_pp, a_nn)

    def _resolve(
        self, obs: ArrayLike, face: ArrayLike | None, transitions: ArrayLike | None
    ) -> ArrayLike | None:
        if face is not None and transitions is not None:
            raise MalformedInputError("give face or transitions, not both")
        if face is not None:
            f = np.asarray(face)
            n = np.shape(obs)[-1] if np.ndim(obs) else 0
            if f.ndim >= 2 and f.shape[-2] != n:
                raise MalformedInputError(f"face has {f.shape[-2]} steps (shape {f.shape}) but obs has {n}")
            return self.transitions(f)
        return transitions

    def viterbi(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> NDArray[np.int8]:
        """Most likely mood path (0 positive, 1 negative), (..., N) int8.

        Args:
            obs: Body states (N,) or (B, N), ints 0 .. S-1, ``MISSING`` or masked where undecided.
            face: FER scores (..., N, 7), turned into transitions by :meth:`transitions`.
            transitions: Transition matrices (2, 2), (N, 2, 2) or (..., N, 2, 2), instead of ``face``.
        """
        return self._best_path(obs, self._resolve(obs, face, transitions))

    def filter(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """P(positive | observations up to n), (..., N), by the normalised forward algorithm.

        Args:
            obs: Body states (N,) or (B, N).
            face: FER scores (..., N, 7), or None.
            transitions: Transition matrices instead of ``face``, or None (0.5/0.5).
        """
        return self.filter_proba(obs, self._resolve(obs, face, transitions))[..., 0]

    def decode(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> tuple[float | NDArray[np.float64], NDArray[np.int8]]:
        """``(log_prob, states)`` of the Viterbi path (hmmlearn-shaped); see :meth:`viterbi`."""
        return self._decode(obs, self._resolve(obs, face, transitions))

    def predict_proba(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """Smoothed posteriors (..., N, 2) given the whole sequence (forward-backward)."""
        return self._smoothed(obs, self._resolve(obs, face, transitions))

    def score(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> float | NDArray[np.float64]:
        """Log-likelihood log P(obs) given the face-driven transitions."""
        return self._loglik(obs, self._resolve(obs, face, transitions))

    def online(self) -> MoodOnlineFilter:
        """A fresh online mood filter (one 100 ms step at a time, face window kept incrementally)."""
        return MoodOnlineFilter(self)


class MoodOnlineFilter:
    """Online P(positive) for live use: one body state (and optionally one face frame) per 100 ms step.

    Equals :meth:`MoodHMM.filter` with ``face`` on the sequence so far (up to rounding). The face window
    is a ring buffer of ``window`` confidences; the per-step cost is O(window + 4), independent of the
    history length.

    Args:
        hmm: The mood model.
    """

    def __init__(self, hmm: MoodHMM) -> None:
        self.hmm = hmm
        self._filter = OnlineFilter(hmm)
        self._pos_conf = np.zeros(hmm.window)
        self._neg_conf = np.zeros(hmm.window)
        self._pos_cnt = np.zeros(hmm.window, dtype=np.int64)
        self._neg_cnt = np.zeros(hmm.window, dtype=np.int64)
        self.reset()

    def reset(self) -> None:
        """Forget the history."""
        self._filter.reset()
        for a in (self._pos_conf, self._neg_conf, self._pos_cnt, self._neg_cnt):
            a[:] = 0
        self.p_positive = float(self._filter.posterior[0])

    @property
    def n_steps(self) -> int:
        """Steps absorbed so far."""
        return self._filter.n_steps

    def step(self, obs: int, face: ArrayLike | None = None, transmat: ArrayLike | None = None) -> float:
        """Absorb one 100 ms step.

        Args:
            obs: Body state 0 .. S-1, or ``MISSING``.
            face: FER scores (7,) of this step's face frame, or None (no face).
            transmat: Transition matrix (2, 2) from the previous step to this one instead of the one the
                face window gives (as ``transitions`` in the batch methods); None: from the face window.

        Returns:
            P(positive | everything so far).
        """
        if face is not None and transmat is not None:
            raise MalformedInputError("give face or transmat, not both")
        slot = self._filter.n_steps % self.hmm.window
        if face is None:
            conf, top = 0.0, -1
        else:
            f = np.asarray(face, dtype=np.float64)
            vals = f.tolist() if f.shape == (_N_FER,) else None
            if vals is not None and all(0.0 <= v <= 1.0 for v in vals) and sum(vals) <= 1.0005:
                # Clearly valid (check_face accepts it): max and argmax in plain Python, the same values.
                conf = max(vals)
                top = vals.index(conf) if conf > 0 else -1
            else:
                f = check_face(f.reshape(1, -1))[0]
                conf = float(f.max())
                top = int(f.argmax()) if conf > 0 else -1
        is_pos = top in thesis.POSITIVE_EMOTIONS
        is_neg = top in thesis.NEGATIVE_EMOTIONS
        self._pos_conf[slot] = conf if is_pos else 0.0
        self._pos_cnt[slot] = int(is_pos)
        self._neg_conf[slot] = conf if is_neg else 0.0
        self._neg_cnt[slot] = int(is_neg)
        if transmat is None:
            lo, hi = self.hmm.min_prob, 1.0 - self.hmm.min_prob
            n_pos = int(self._pos_cnt.sum())
            n_neg = int(self._neg_cnt.sum())
            a_pp = min(max(float(self._pos_conf.sum()) / n_pos, lo), hi) if n_pos else 0.5
            a_nn = min(max(float(self._neg_conf.sum()) / n_neg, lo), hi) if n_neg else 0.5
            # Stochastic by construction (a_pp, a_nn in [min_prob, 1 - min_prob]): no need to check it again.
            transmat = np.array([[a_pp, 1.0 - a_pp], [1.0 - a_nn, a_nn]])
            post = self._filter._advance(self._filter._symbol(obs), transmat)
            self.p_positive = float(post[0])
            return self.p_positive
        post = self._filter.step(obs, transmat)
        self.p_positive = float(post[0])
        return self.p_positive
