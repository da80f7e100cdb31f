"""Evidence-fusion mood model: the face group is a second, tempered observation next to the body state."""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from perception import thesis
from perception.errors import MalformedInputError
from perception.hmm.discrete import TIE_TOL, DiscreteHMM, OnlineFilter
from perception.hmm.emission_sets import resolve_emissions
from perception.hmm.validate import (
    MISSING,
    PROB_FLOOR,
    as_obs,
    check_emissions,
    check_face,
    check_prob_vector,
)

__all__ = [
    "FUSION_BODY_WEIGHT",
    "FUSION_FACE_EMISSIONS",
    "FUSION_FACE_WEIGHT",
    "FUSION_SWITCH_PROB",
    "N_FACE_SYMBOLS",
    "MoodFusionHMM",
    "MoodFusionOnlineFilter",
    "face_symbols",
]

_log = logging.getLogger(__name__)
_N_STATES = len(thesis.BODY_STATES)  # body symbols 0 .. S-1; S marks "no body state" in the joint symbol

N_FACE_SYMBOLS = 3  # face groups: 0 positive (happy, surprise), 1 negative (angry, disgust, fear, sad), 2 neutral
# Defaults of MoodFusionHMM: fitted with MoodFusionHMM.fit(calibrate=True) on the labelled synthetic training
# persons of experiments/mood_accuracy.py, rounded (how, and the counted values: docs/mood.md).
FUSION_FACE_EMISSIONS = np.array([[0.737, 0.020, 0.243], [0.018, 0.739, 0.243]])  # P(pos/neg/neutral | mood)
FUSION_FACE_EMISSIONS.setflags(write=False)
FUSION_BODY_WEIGHT = 0.157  # calibrated (counted: 0.0603)
FUSION_FACE_WEIGHT = 0.240  # calibrated (counted: 0.0754)
FUSION_SWITCH_PROB = 0.00763  # per 100 ms step, counted: moods switching every 5-20 s


def check_confidence_bins(edges: Any) -> tuple[float, ...]:
    """Validated confidence-bin edges: a strictly increasing tuple of numbers in (0, 1), maybe empty."""
    if edges is None:
        return ()
    try:
        e = tuple(float(x) for x in edges)
    except (TypeError, ValueError):
        raise MalformedInputError(f"confidence_bins must be a sequence of numbers, got {edges!r}") from None
    if any(not (0.0 < x < 1.0) for x in e) or any(b <= a for a, b in zip(e, e[1:])):
        raise MalformedInputError(
            f"confidence_bins must be strictly increasing numbers in (0, 1), got {edges!r}"
        )
    return e


def face_symbols(face: ArrayLike, confidence_bins: Sequence[float] | None = None) -> NDArray[np.intp]:
    """Face symbol per step from FER scores: the group of the top class (and its confidence bin).

    Args:
        face: FER scores (..., N, 7) in ``thesis.FER_CLASSES`` order; an all-zero row means no face.
        confidence_bins: Edges ``e_1 < ... < e_{K-1}`` in (0, 1) that split the top-class score (the
            thesis' confidence, Eq. 3-6/3-7) into K bins: bin k holds ``e_k <= score < e_{k+1}`` (a score
            exactly on an edge goes to the upper bin). None or () = one bin (the face group alone).

    Returns:
        (..., N) ints ``group * K + bin``: group 0 positive (happy, surprise), 1 negative (angry, disgust,
        fear, sad), 2 neutral; ``MISSING`` (-1) where there is no face. With one bin, just the group.
    """
    edges = check_confidence_bins(confidence_bins)
    f = check_face(face)
    top = f.argmax(axis=-1)
    conf = f.max(axis=-1)
    group = np.full(top.shape, 2, dtype=np.intp)
    group[np.isin(top, thesis.POSITIVE_EMOTIONS)] = 0
    group[np.isin(top, thesis.NEGATIVE_EMOTIONS)] = 1
    if edges:
        group = group * (len(edges) + 1) + np.searchsorted(np.asarray(edges), conf, side="right")
    group[conf <= 0] = MISSING
    return group


def _mean_run_length(seqs: list[NDArray[np.intp]]) -> float:
    """Mean length [steps] of the runs of equal symbols, ``MISSING`` steps left out (they split no run)."""
    n_steps = n_runs = 0
    for s in seqs:
        v = s[s != MISSING]
        if v.size:
            n_steps += v.size
            n_runs += 1 + int(np.count_nonzero(v[1:] != v[:-1]))
    return n_steps / n_runs if n_runs else 1.0


_CALIB_SWEEPS = 20  # at most this many cycles of line searches in MoodFusionHMM.fit(calibrate=True)
_CALIB_XTOL = 1e-3  # line-search tolerance in log-parameter (relative 0.1 %)
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def _golden_max(f: Callable[[float], float], lo: float, hi: float, xtol: float) -> tuple[float, float]:
    """Golden-section search for the maximum of ``f`` on ``[lo, hi]``; returns ``(x, f(x))``.

    Finds the maximum of a unimodal function; for other functions a local one. The ends are compared too,
    so a maximum at a bound is found.
    """
    a, b = lo, hi
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    fc, fd = f(c), f(d)
    while b - a > xtol:
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - _GOLDEN * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + _GOLDEN * (b - a)
            fd = f(d)
    best = max(((c, fc), (d, fd), (lo, f(lo)), (hi, f(hi))), key=lambda t: t[1])
    return best


@dataclass(frozen=True)
class _Counts:
    """What :meth:`MoodFusionHMM.fit` counts on labelled recordings before any calibration."""

    face_table: NDArray[np.float64]  # (2, nf) per-mood face-symbol frequencies (smoothed)
    body_syms: list[NDArray[np.intp]]  # per recording, body states (N,) with MISSING
    face_syms: list[NDArray[np.intp]]  # per recording, face symbols (N,) with MISSING
    switch_prob: float  # mood switches per step, clipped to [1e-4, 0.5]


def _count_recordings(
    obs: list[ArrayLike],
    face: list[ArrayLike],
    moods: list[ArrayLike],
    bins: tuple[float, ...],
    smoothing: float,
) -> _Counts:
    """Validate the recordings and count the face symbols per mood and the mood switches."""
    nf = N_FACE_SYMBOLS * (len(bins) + 1)
    counts = np.full((2, nf), float(smoothing))
    body_syms, face_syms = [], []
    n_switch = n_pairs = 0
    for i, (o, f, m) in enumerate(zip(obs, face, moods, strict=True)):
        o = as_obs(np.asarray(o), _N_STATES)
        o = np.where(o == _N_STATES, MISSING, o)
        g = face_symbols(f, bins)
        m = np.asarray(m)
        if not (o.ndim == 1 and g.shape == o.shape and m.shape == o.shape and np.isin(m, (0, 1)).all()):
            raise MalformedInputError(
                f"fit: recording {i}: obs {o.shape}, face {np.shape(f)} and moods {m.shape} must be "
                f"(N,), (N, 7) and (N,) with moods 0/1"
            )
        ok = g != MISSING
        np.add.at(counts, (m[ok], g[ok]), 1.0)
        body_syms.append(o)
        face_syms.append(g)
        n_switch += int(np.count_nonzero(m[1:] != m[:-1]))
        n_pairs += max(m.size - 1, 0)
    switch = min(max(n_switch / max(n_pairs, 1), 1e-4), 0.5)
    return _Counts(counts / counts.sum(axis=1, keepdims=True), body_syms, face_syms, switch)


def _padded_joint_symbols(
    body_syms: list[NDArray[np.intp]], face_syms: list[NDArray[np.intp]], moods: list[ArrayLike], nf: int
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.bool_]]:
    """Joint symbols, true moods and valid-step mask, each (B, N_max), of recordings of unequal length.

    Recordings are padded at the end with "no body, no face" (the filter is causal, so padding changes no
    real step) and left out of the calibration's sum by the mask.
    """
    n_max = max(s.size for s in body_syms)
    none = _N_STATES * (nf + 1) + nf
    sym = np.full((len(body_syms), n_max), none, dtype=np.intp)
    true = np.zeros((len(body_syms), n_max), dtype=np.intp)
    valid = np.zeros((len(body_syms), n_max), dtype=bool)
    for i, (o, g, m) in enumerate(zip(body_syms, face_syms, moods, strict=True)):
        b = np.where(o == MISSING, _N_STATES, o)
        sym[i, : o.size] = b * (nf + 1) + np.where(g == MISSING, nf, g)
        true[i, : o.size] = np.asarray(m)
        valid[i, : o.size] = True
    return sym, true, valid


_CALIB_BOUNDS = {"body_weight": (1e-4, 1.0), "face_weight": (1e-4, 1.0), "switch_prob": (1e-4, 0.5)}


def _calibrate(
    objective: Callable[[dict[str, float]], float], start: dict[str, float], names: list[str], best: float
) -> tuple[dict[str, float], float, int]:
    """Cyclic golden-section line searches in log-parameter over ``names``, from ``start`` (scoring ``best``).

    Returns:
        The parameters, their objective and the number of sweeps.
    """
    params = dict(start)
    for _sweep in range(_CALIB_SWEEPS):
        moved = 0.0
        for name in names:
            lo, hi = _CALIB_BOUNDS[name]
            x0 = math.log(params[name])

            def f(x: float, name: str = name, lo: float = lo, hi: float = hi) -> float:
                return objective({**params, name: min(max(math.exp(x), lo), hi)})

            x, fx = _golden_max(f, math.log(lo), math.log(hi), _CALIB_XTOL)
            if fx > best:  # a line search never makes the objective worse
                params[name] = min(max(math.exp(x), lo), hi)
                best = fx
                moved = max(moved, abs(x - x0))
        if moved <= _CALIB_XTOL:
            break
    return params, best, _sweep + 1


class MoodFusionHMM:
    """Evidence-fusion mood model: the face is a second observation, not the transition matrix.

    Hidden moods {0 positive, 1 negative} follow a constant Markov chain that switches with probability
    ``switch_prob`` per 100 ms step. Each step brings two observations, both optional: the body state
    (symbols 0 .. S-1 for the S states of ``thesis.BODY_STATES``, or ``MISSING``) with the thesis emission
    rows (Eq. 3-8), and the face group of the step's
    face (:func:`face_symbols`: positive, negative or neutral top class, or no face) with
    ``face_emissions`` = P(group | mood). The per-step likelihood is a weighted (tempered) product::

        L_n(mood) = P(body_n | mood) ** body_weight * P(face_n | mood) ** face_weight

    The weights make this a composite likelihood: a person holds a posture or an expression for seconds, so
    the 100 ms observations of one hold are nearly copies of each other, not independent draws. With a
    weight of one over the mean run length of equal observations, a hold contributes about one draw's
    evidence however long it lasts (the thesis model counts each of its steps, i.e. tens of times over).

    Compared with :class:`MoodHMM`: the thesis turns the face into the transition matrix (a_pp, a_nn from
    Eq. 3-6/3-7), so a confident face can only favour staying in a mood by up to a factor of 2 per step
    (0.999 vs 0.5) while each held body state is counted every step; and a neutral face makes the chain
    memoryless. Here both channels add evidence on one log-odds scale, and the memory comes from the
    sticky chain.

    Parameters come from labelled recordings with :meth:`fit` (counting, no accuracy tuning): the face
    table is the per-mood frequency of the face groups, each weight is one over the mean run length of its
    observations, and ``switch_prob`` is the observed mood switch rate. ``fit(calibrate=True)`` instead
    takes the two weights that maximise the filtered log-likelihood of the true moods on the same
    recordings (:meth:`calibration_log_lik`), which accounts for how reliable each channel is and for
    decoder flicker. The defaults (:data:`FUSION_FACE_EMISSIONS`, :data:`FUSION_BODY_WEIGHT`,
    :data:`FUSION_FACE_WEIGHT`, :data:`FUSION_SWITCH_PROB`) were fitted with ``calibrate=True`` on the
    synthetic training persons of ``experiments/mood_accuracy.py`` (which prints the refit): they describe
    the synthetic narrators and the shipped face CNN, and should be refitted on real recordings.

    With ``confidence_bins`` the face symbol is (group, bin of the top-class score) and the face table has
    3 x K columns, counted by :meth:`fit` the same way; on the synthetic persons of
    ``experiments/mood_accuracy.py`` (CNN scores saturated near 1) it changed nothing beyond noise (3 s clips
    0.966 -> 0.968, perception/README.md), so the defaults use the groups alone.

    Implementation: the pair (body, face) is one symbol of a :class:`DiscreteHMM` over (S + 1) x (3 K + 1)
    symbols (``MISSING`` included), whose tempered emission table is scaled by one common constant (an extra,
    never observed symbol takes up the rest of each row), so the likelihood ratios are exact and the fast
    two-state Viterbi, filter and smoother apply.

    Args:
        body_emissions: (2, S) P(body state | mood), or the name of a set of
            :mod:`perception.hmm.emission_sets` (``"thesis"``, ``"bandai_fitted"``, ``"net_odds"``); default
            ``thesis.EMISSIONS``.
        face_emissions: (2, 3 * K) P(face symbol | mood); default :data:`FUSION_FACE_EMISSIONS` (K = 1).
        body_weight: Exponent of the body likelihood, in [0, 1].
        face_weight: Exponent of the face likelihood, in [0, 1].
        switch_prob: Mood switch probability per step, in (0, 0.5].
        start: (2,) start distribution; default ``thesis.START_PROB``.
        tie_tol: Viterbi tie tolerance (see docs/mood.md).
        confidence_bins: Edges in (0, 1) splitting the top-class confidence into K bins, so that the face
            symbol is (group, bin) (:func:`face_symbols`) and ``face_emissions`` is (2, 3 * K), columns
            ``group * K + bin``; it must then be given (e.g. by :meth:`fit`). None or () = groups only.

    Attributes:
        body_emissions_: (2, S) body table (rows normalised).
        face_emissions_: (2, 3 * K) face table (rows normalised; K = 1 without confidence bins).
        confidence_bins: The edges, a tuple (empty: groups only).
        n_face_symbols: 3 * K.
        startprob_: (2,) start distribution.
        transmat_: (2, 2) the constant transition matrix.
        fit_info_: None, or (models made by :meth:`fit`) the counted weights and switch probability and,
            with ``calibrate``, the filtered log-likelihood before and after the calibration.
    """

    n_components = 2
    name = "fusion"

    def __init__(
        self,
        body_emissions: ArrayLike | str | None = None,
        face_emissions: ArrayLike | None = None,
        *,
        body_weight: float = FUSION_BODY_WEIGHT,
        face_weight: float = FUSION_FACE_WEIGHT,
        switch_prob: float = FUSION_SWITCH_PROB,
        start: ArrayLike | None = None,
        tie_tol: float = TIE_TOL,
        confidence_bins: Sequence[float] | None = None,
    ) -> None:
        self.confidence_bins = check_confidence_bins(confidence_bins)
        nf = N_FACE_SYMBOLS * (len(self.confidence_bins) + 1)
        self.n_face_symbols = nf
        if face_emissions is None and self.confidence_bins:
            raise MalformedInputError(
                f"confidence_bins {self.confidence_bins} need face_emissions of shape (2, {nf}) "
                "(e.g. from fit)"
            )
        body = check_emissions(resolve_emissions(body_emissions))
        face = check_emissions(FUSION_FACE_EMISSIONS if face_emissions is None else face_emissions)
        if body.shape != (2, _N_STATES):
            raise MalformedInputError(f"body_emissions must have shape (2, {_N_STATES}), got {body.shape}")
        if face.shape != (2, nf):
            raise MalformedInputError(
                f"face_emissions must have shape (2, {nf}) (3 groups x {nf // N_FACE_SYMBOLS} confidence "
                f"bins), got {face.shape}"
            )
        for name, w in (("body_weight", body_weight), ("face_weight", face_weight)):
            if isinstance(w, bool) or not isinstance(w, (int, float, np.floating)) or not 0.0 <= w <= 1.0:
                raise MalformedInputError(f"{name} must be a number in [0, 1], got {w!r}")
        if isinstance(switch_prob, bool) or not isinstance(switch_prob, (int, float, np.floating)) or not (
            0.0 < switch_prob <= 0.5
        ):
            raise MalformedInputError(f"switch_prob must be in (0, 0.5], got {switch_prob!r}")
        self.body_emissions_ = body
        self.face_emissions_ = face
        self.body_weight = float(body_weight)
        self.face_weight = float(face_weight)
        self.switch_prob = float(switch_prob)
        q = self.switch_prob
        self.transmat_ = np.array([[1.0 - q, q], [q, 1.0 - q]])
        self.startprob_ = check_prob_vector("start", thesis.START_PROB if start is None else start, 2)
        for arr in (self.body_emissions_, self.face_emissions_, self.transmat_, self.startprob_):
            arr.setflags(write=False)
        # Joint symbol b * (nf + 1) + f with b in 0..S (S = no body state) and f in 0..nf (nf = no face).
        pb = np.concatenate([np.maximum(body, PROB_FLOOR) ** self.body_weight, np.ones((2, 1))], axis=1)
        pf = np.concatenate([np.maximum(face, PROB_FLOOR) ** self.face_weight, np.ones((2, 1))], axis=1)
        joint = (pb[:, :, None] * pf[:, None, :]).reshape(2, -1)
        scale = 1.0 / joint.sum(axis=1).max()
        # Scaled by one constant; the never-observed last symbol makes the rows sum to 1 (ratios exact).
        table = np.concatenate([joint * scale, 1.0 - joint.sum(axis=1, keepdims=True) * scale], axis=1)
        self._hmm = DiscreteHMM(self.startprob_, table, self.transmat_, tie_tol=tie_tol)
        self._log_lik = np.log(joint)  # (2, (S + 1) * (nf + 1)) per-step log-likelihoods
        self.fit_info_: dict[str, Any] | None = None  # set by fit

    @classmethod
    def fit(
        cls,
        obs: list[ArrayLike],
        face: list[ArrayLike],
        moods: list[ArrayLike],
        *,
        body_emissions: ArrayLike | str | None = None,
        smoothing: float = 1.0,
        calibrate: bool = False,
        calibrate_switch: bool = False,
        confidence_bins: Sequence[float] | None = None,
        **kwargs: Any,
    ) -> MoodFusionHMM:
        """Estimate the parameters from labelled recordings (counting; optionally calibrated weights).

        Counting: the face table is the per-mood frequency of the face groups, each tempering weight is
        one over the mean run length of its observations, and the switch probability is the observed
        rate of mood switches. The run-length rule ignores how reliable a channel is and is thrown off by
        decoder flicker (a flickering channel has short runs and so too large a weight).

        ``calibrate=True`` then replaces the two weights by the maximiser of the conditional
        log-likelihood of the true moods under the *filtered* posterior on these same recordings,
        ``sum_n log P(mood_n | body_1..n, face_1..n)`` (:meth:`calibration_log_lik`), a proper scoring
        rule: if the model with some weights is the true conditional model, those weights maximise it in
        expectation. The search is over log-weights in [1e-4, 1] (cyclic golden-section line searches,
        starting at the counted weights; deterministic). ``calibrate_switch=True`` also calibrates the
        switch probability (over [1e-4, 0.5]); by default it stays the counted switch rate, which is
        observed directly (the filtered log-likelihood rewards reacting fast right after a switch and so
        tends to push it above the true rate).

        Args:
            obs: Per recording, body states (N,) ints 0 .. S-1 or ``MISSING``.
            face: Per recording, FER scores (N, 7) (all-zero rows: no face).
            moods: Per recording, the true mood per step (N,), 0 / 1.
            body_emissions: Body table to keep, or a set's name (as in the constructor); default the thesis
                rows (the generator follows them).
            smoothing: Added to every face-group count (Laplace smoothing).
            calibrate: Calibrate the body and face weights (see above).
            calibrate_switch: Calibrate the switch probability as well (needs ``calibrate``).
            confidence_bins: Confidence-bin edges of the face symbols (:func:`face_symbols`); the face
                table is then counted over (group, bin) symbols, shape (2, 3 * K). None = groups only.
            **kwargs: Passed to the constructor (e.g. ``start``).

        Returns:
            The model: face table = per-mood face-group frequencies; body and face weights = one over the
            mean run length of equal body states / face groups, or calibrated; switch probability = mood
            switches per step, or calibrated. Its ``fit_info_`` holds the counted weights and switch
            probability and the mean per-step filtered log-likelihood before and after the calibration.

        Raises:
            MalformedInputError: Unequal numbers of recordings, wrong shapes, moods other than 0/1, or
                ``calibrate`` / ``calibrate_switch`` not booleans, ``calibrate_switch`` without ``calibrate``.
        """
        if not (len(obs) == len(face) == len(moods)) or not obs:
            raise MalformedInputError("fit needs equally many (>= 1) obs, face and moods recordings")
        for name, flag in (("calibrate", calibrate), ("calibrate_switch", calibrate_switch)):
            if not isinstance(flag, (bool, np.bool_)):
                raise MalformedInputError(f"fit: {name} must be True or False, got {flag!r}")
        if calibrate_switch and not calibrate:
            raise MalformedInputError("fit: calibrate_switch=True needs calibrate=True")
        bins = check_confidence_bins(confidence_bins)
        body_emissions = resolve_emissions(body_emissions)  # a named set read once, not per calibration step
        kwargs = {**kwargs, "confidence_bins": bins}
        c = _count_recordings(obs, face, moods, bins, smoothing)
        counted = {
            "body_weight": min(1.0, 1.0 / _mean_run_length(c.body_syms)),
            "face_weight": min(1.0, 1.0 / _mean_run_length(c.face_syms)),
            "switch_prob": c.switch_prob,
        }
        model = cls(body_emissions, c.face_table, **counted, **kwargs)
        info: dict[str, Any] = {"counted": dict(counted), "calibrated": False}
        if calibrate:
            sym, true, valid = _padded_joint_symbols(c.body_syms, c.face_syms, moods, c.face_table.shape[1])

            def objective(values: dict[str, float]) -> float:
                h = cls(body_emissions, c.face_table, **values, **kwargs)
                return h._filtered_log_lik(sym, true, valid)

            names = ["body_weight", "face_weight"] + (["switch_prob"] if calibrate_switch else [])
            info["log_lik_counted"] = objective(counted)
            params, best, sweeps = _calibrate(objective, counted, names, info["log_lik_counted"])
            model = cls(body_emissions, c.face_table, **params, **kwargs)
            info.update(calibrated=True, log_lik=best, sweeps=sweeps)
            _log.info(
                "MoodFusionHMM.fit calibrated %s -> %s (mean filtered log-lik per step %.4f -> %.4f)",
                {k: round(v, 4) for k, v in counted.items()},
                {k: round(v, 4) for k, v in params.items()},
                info["log_lik_counted"],
                best,
            )
        model.fit_info_ = info
        return model

    def calibration_log_lik(
        self, obs: list[ArrayLike], face: list[ArrayLike | None], moods: list[ArrayLike]
    ) -> float:
        """Mean per-step log-probability of the true moods under the filtered posterior.

        ``mean_n log P(mood_n | body_1..n, face_1..n)`` over all steps of all recordings: the objective
        that ``fit(calibrate=True)`` maximises (0 is perfect, log 0.5 = -0.693 is a coin).

        Args:
            obs: Per recording, body states (N,) ints 0 .. S-1 or ``MISSING``.
            face: Per recording, FER scores (N, 7), or None (no face).
            moods: Per recording, the true mood per step (N,), 0 / 1.
        """
        if not (len(obs) == len(face) == len(moods)) or not obs:
            raise MalformedInputError(
                "calibration_log_lik needs equally many (>= 1) obs, face and moods recordings"
            )
        total = 0.0
        n = 0
        for i, (o, f, m) in enumerate(zip(obs, face, moods, strict=True)):
            sym = self.symbols(o, f)
            m = np.asarray(m)
            if sym.ndim != 1 or m.shape != sym.shape or not np.isin(m, (0, 1)).all():
                raise MalformedInputError(
                    f"calibration_log_lik: recording {i}: moods {m.shape} must be (N,) 0/1 like obs "
                    f"{sym.shape}"
                )
            ones = np.ones((1, m.size), dtype=bool)
            total += self._filtered_log_lik(sym[None], m[None].astype(np.intp), ones) * m.size
            n += m.size
        return total / max(n, 1)

    def _filtered_log_lik(
        self, sym: NDArray[np.intp], true: NDArray[np.intp], valid: NDArray[np.bool_]
    ) -> float:
        """Mean log P(true_n | symbols_1..n) over the ``valid`` steps of (B, N) joint symbols."""
        p_pos = self._hmm.filter_proba(sym)[..., 0]
        p_true = np.where(true == 0, p_pos, 1.0 - p_pos)[valid]
        return float(np.log(np.maximum(p_true, PROB_FLOOR)).mean()) if p_true.size else 0.0

    def symbols(self, obs: ArrayLike, face: ArrayLike | None = None) -> NDArray[np.intp]:
        """Joint (body, face) symbols (..., N) of the internal :class:`DiscreteHMM`.

        Args:
            obs: Body states (N,) or (B, N), ints 0 .. S-1, ``MISSING`` or masked.
            face: FER scores (..., N, 7) or None (no face at any step).
        """
        o = as_obs(obs, len(thesis.BODY_STATES))  # MISSING -> S
        nf = self.n_face_symbols
        if face is None:
            g = np.full(o.shape, nf, dtype=np.intp)
        else:
            g = face_symbols(face, self.confidence_bins)
            if g.shape[-1] != o.shape[-1]:
                raise MalformedInputError(
                    f"face has {g.shape[-1]} steps (shape {np.shape(face)}) but obs has {o.shape[-1]}"
                )
            g = np.where(g == MISSING, nf, g)
            o, g = np.broadcast_arrays(o, g)
        return o * (nf + 1) + g

    def log_likelihoods(self, obs: ArrayLike, face: ArrayLike | None = None) -> NDArray[np.float64]:
        """Per-step tempered log-likelihoods (..., N, 2) of the observations under each mood."""
        return np.moveaxis(self._log_lik[:, self.symbols(obs, face)], 0, -1)

    def viterbi(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> NDArray[np.int8]:
        """Most likely mood path (..., N) int8 (0 positive, 1 negative).

        Args:
            obs: Body states (N,) or (B, N).
            face: FER scores (..., N, 7), or None.
            transitions: Transition matrices instead of the constant ``transmat_``, or None.
        """
        return self._hmm.viterbi(self.symbols(obs, face), transitions)

    def decode(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> tuple[float | NDArray[np.float64], NDArray[np.int8]]:
        """``(log_prob, states)`` of the Viterbi path; ``log_prob`` up to a constant per step."""
        return self._hmm.decode(self.symbols(obs, face), transitions)

    def filter(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """P(positive | observations up to n), (..., N), by the normalised forward algorithm."""
        return self._hmm.filter_proba(self.symbols(obs, face), transitions)[..., 0]

    def predict_proba(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """Smoothed posteriors (..., N, 2) given the whole sequence (forward-backward)."""
        return self._hmm.predict_proba(self.symbols(obs, face), transitions)

    def score(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> float | NDArray[np.float64]:
        """Log-likelihood of the observations, up to a constant per step (the common table scale)."""
        return self._hmm.score(self.symbols(obs, face), transitions)

    def online(self) -> MoodFusionOnlineFilter:
        """A fresh online filter (one 100 ms step at a time, O(1) per step)."""
        return MoodFusionOnlineFilter(self)

    def __repr__(self) -> str:
        return (
            f"MoodFusionHMM(body_weight={self.body_weight:.4g}, face_weight={self.face_weight:.4g}, "
            f"switch_prob={self.switch_prob:.4g}, face_emissions={np.round(self.face_emissions_, 4).tolist()}"
            + (f", confidence_bins={self.confidence_bins}" if self.confidence_bins else "")
            + ")"
        )


class MoodFusionOnlineFilter:
    """Online P(positive) of a :class:`MoodFusionHMM`: one body state and optionally one face per step.

    Equals :meth:`MoodFusionHMM.filter` on the sequence so far (up to rounding); O(1) per step.

    Args:
        hmm: The model.
    """

    def __init__(self, hmm: MoodFusionHMM) -> None:
        self.hmm = hmm
        self._filter = OnlineFilter(hmm._hmm)
        self.reset()

    def reset(self) -> None:
        """Forget the history."""
        self._filter.reset()
        self.p_positive = float(self._filter.posterior[0])

    @property
    def n_steps(self) -> int:
        """Steps absorbed so far."""
        return self._filter.n_steps

    def step(self, obs: int, face: ArrayLike | None = None, transmat: ArrayLike | None = None) -> float:
        """Absorb one 100 ms step.

        Args:
            obs: Body state 0 .. S-1, or ``MISSING``.
            face: FER scores (7,) of this step's face, or None (no face).
            transmat: Transition matrix (2, 2) from the previous step to this one instead of the constant
                ``transmat_``, or None.

        Returns:
            P(positive | everything so far).
        """
        f = None if face is None else np.asarray(face, dtype=np.float64).reshape(1, -1)
        sym = int(self.hmm.symbols(np.asarray([obs]), f)[0])
        self.p_positive = float(self._filter.step(sym, transmat)[0])
        return self.p_positive
