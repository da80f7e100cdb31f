"""HMM mood model (thesis Eq. 3-5..3-8): face-driven transitions, log-space Viterbi, forward filter, smoother.

Three model classes:

- :class:`DiscreteHMM` is a categorical hidden Markov model with any number of hidden states ``K`` and
  symbols ``M`` whose transition matrix may change at every step. It offers the contract's
  :meth:`~DiscreteHMM.viterbi` and :meth:`~DiscreteHMM.filter_proba`, and hmmlearn-shaped
  :meth:`~DiscreteHMM.decode` ``-> (log_prob, states)``, :meth:`~DiscreteHMM.predict_proba` (smoothed
  posteriors) and :meth:`~DiscreteHMM.score` (log-likelihood); parameters end in ``_`` as in hmmlearn.
- :class:`MoodHMM` is the thesis' two-mood model (0 = positive, 1 = negative) over the ten body states
  A..J, whose transitions come from the face (:meth:`MoodHMM.transitions`), with the SPEC.md section 7
  signatures ``viterbi(obs, face=None, transitions=None)`` and ``filter(...) -> P(positive)``, and an
  online filter (:meth:`MoodHMM.online`) costing O(1) per 100 ms step. It is the default everywhere.
- :class:`MoodFusionHMM` is an option with the same call signatures: the face group (positive, negative,
  neutral) is a second observation next to the body state instead of the transition matrix, both
  likelihoods are tempered for the seconds-long holds of postures and expressions, and a constant sticky
  chain keeps the memory (its docstring explains why; ``perception.estimator.MoodEstimator(model="fusion")``
  uses it). Its parameters are counted from labelled recordings, the two tempering weights calibrated on them
  (:meth:`MoodFusionHMM.fit`).

Conventions (shared by every method):

- ``obs`` is ``(N,)`` or ``(B, N)`` (any leading batch shape) of integer symbols ``0..M-1``. A step whose
  symbol is unknown (the body-state classifier could not decide) is :data:`MISSING` (``-1``) or masked in
  a ``numpy.ma.MaskedArray``; its emission probability is 1 in every state, so it carries no evidence.
- ``transitions`` is ``(K, K)`` (constant), ``(N, K, K)`` (shared by the batch) or ``(..., N, K, K)``;
  ``transitions[..., n, i, j] = P(x_n = j | x_{n-1} = i)`` is the matrix from step ``n-1`` to step ``n``.
  ``transitions[..., 0, :, :]`` is unused (step 0 draws from the start distribution) but must still be a
  valid stochastic matrix. Rows must sum to 1 (within 1e-6).
- Probabilities are floored at :data:`PROB_FLOOR` (1e-12) before taking logs, so every log is finite
  and no NaN can arise: an impossible event becomes merely very unlikely. Inputs are validated and bad
  ones raise :class:`~perception.errors.MalformedInputError` naming the field and index.

Viterbi ties. Two candidate scores count as equal when they differ by at most ``tie_tol`` (default
1e-7 in log-probability, i.e. a probability ratio within 1 + 1e-7); this absorbs the rounding
differences between the scanned and the plain recursion. Ties go to the lower state index (positive
before negative) both for the final state and for every back-pointer. Taken together this returns, among
all paths whose log-probabilities lie within the tolerance of the best, the one whose *reversed* state
sequence is lexicographically smallest: the latest steps prefer the lower index first.

Thesis examples (section 2.5, reproduced in tests/test_mood.py). The Markov chain of Table 2-4 gives
P(S1, S1, S1, S2, S2, S3) = 1.152e-2. For the umbrella example (observations O1 O2 O2 O1 O2) the thesis
takes the best state of each column of its trellis and answers Rainy, Cloudy, Sunny, Rainy, Sunny, a path
of probability 6.2208e-5. True Viterbi back-tracks and answers Sunny on all five days, probability
9.95328e-4 (16x likelier); three paths tie exactly at that value (day 1 Sunny, Rainy or Cloudy, since
0.1 * 0.8 = 0.8 * 0.1 = 0.4 * 0.2), and the tie rule picks Sunny. (The thesis' h = 0.2331 for Rainy on day
1 is 0.333 * 0.7; with its own B(O1 | Rainy) = 0.8 it is 0.2664.)

Face-driven transitions can favour switching: a_pp is the mean *confidence* of the positive faces, which
for a 7-class softmax is often below 0.5, so a_pp + a_nn < 1 happens and the Viterbi path may then
alternate between the moods from step to step where the body evidence is weak. That is the thesis'
formula, kept as it is (a 0.5 floor on the stay probabilities did not improve the accuracy on synthetic
persons; see experiments/mood_accuracy.py).

Algorithms. Every result equals the textbook recursion (tests check it); what differs is how the
work is vectorised:

- Many sequences (``B >= 256``) with two states: the recursion runs over time with numpy vectorised over
  the batch (time-major arrays), in the difference form below.
- Two states and few, long sequences (the batch is concatenated into one sequence, with reset steps whose
  transition rows all equal the start distribution). With ``d_n = delta_n(0) - delta_n(1)`` the
  max-product recursion is ``d_n = rho_n clip(d_{n-1}, a_n, b_n) + c_n`` (``rho_n = -1`` where the step
  favours switching, ``a00 a11 < a01 a10``); a running sign and a cumulative sum turn it into a pure clamp
  recursion ``D_n = clip(D_{n-1}, L_n, H_n)``, and clamps compose into clamps, so a work-efficient
  (Blelloch-style) associative scan gives every ``d_n`` in O(N) vectorised work and log depth. Long
  inputs (>= 128 steps) are cut into up to 8192 chunks run side by side (one numpy lane per chunk): each
  chunk's composite clamp comes from the images of -inf and +inf, the scan above over the composites gives
  every chunk's entry value, and the exact recursion then runs over all chunks at once. Back-pointers
  come for all steps at once; back-tracking is a composition of maps {0,1} -> {0,1} (constant, identity
  or swap), resolved per chunk from both end states and then across chunks (backward fill plus swap
  parity). The forward filter and the smoother use the scan over normalised 2x2 probability matrices.
- More than two states: the recursion over time, vectorised over the batch.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from perception import thesis
from perception.errors import MalformedInputError

__all__ = [
    "DEFAULT_FACE_WINDOW",
    "DEFAULT_MIN_PROB",
    "FUSION_BODY_WEIGHT",
    "FUSION_FACE_EMISSIONS",
    "FUSION_FACE_WEIGHT",
    "FUSION_SWITCH_PROB",
    "MISSING",
    "N_FACE_SYMBOLS",
    "PROB_FLOOR",
    "DiscreteHMM",
    "MoodFusionHMM",
    "MoodFusionOnlineFilter",
    "MoodHMM",
    "MoodOnlineFilter",
    "OnlineFilter",
    "face_symbols",
    "face_transition_probs",
]

_log = logging.getLogger(__name__)

MISSING = -1  # observation symbol for "no decision at this step" (emission probability 1 in every state)
PROB_FLOOR = 1e-12  # every probability is raised to at least this before taking logs
DEFAULT_FACE_WINDOW = 10  # face frames (100 ms steps) averaged for each transition: 1 s
DEFAULT_MIN_PROB = 1e-3  # face-derived a_pp, a_nn are clipped to [this, 1 - this]
_TIE_TOL = 1e-7  # log-probability differences up to this count as ties
_SCAN_MAX_BATCH = 256  # two-state batches at least this big use the time loop instead of the scan
_SCAN_BASE = 32  # scan sub-problems this small run as a plain Python loop
_CHUNK_MIN = 64  # chunked Viterbi: at least this many steps per chunk (else the plain scan)
_MAX_LANES = 8192  # chunked Viterbi: at most this many chunks side by side
_clip = np._core.umath.clip  # the clip ufunc itself: np.clip's Python wrapper costs more than small calls
_ROW_SUM_TOL = 1e-6


# ----------------------------------------------------------------------------------------------------------
# Validation helpers
# ----------------------------------------------------------------------------------------------------------


def _first_bad(mask: NDArray[np.bool_]) -> tuple[int, ...]:
    return tuple(int(i) for i in np.argwhere(mask)[0])


def _fmt_index(idx: tuple[int, ...]) -> str:
    return "[" + ", ".join(str(i) for i in idx) + "]"


def _check_prob_vector(name: str, p: ArrayLike, size: int | None = None) -> NDArray[np.float64]:
    """Validate a non-negative finite vector with positive sum; returns it normalised to sum 1."""
    arr = np.asarray(p, dtype=np.float64)
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        want = f"({size},)" if size is not None else "(K,)"
        raise MalformedInputError(f"{name} must have shape {want}, got {arr.shape}")
    bad = ~np.isfinite(arr) | (arr < 0)
    if bad.any():
        i = _first_bad(bad)
        raise MalformedInputError(
            f"{name}{_fmt_index(i)} = {arr[i]} is not a finite non-negative probability"
        )
    total = arr.sum()
    if total <= 0:
        raise MalformedInputError(f"{name} sums to 0; it must hold at least one positive probability")
    return arr / total


def _check_emissions(emissions: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(emissions, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise MalformedInputError(f"emissions must have shape (n_states, n_symbols), got {arr.shape}")
    bad = ~np.isfinite(arr) | (arr < 0)
    if bad.any():
        i = _first_bad(bad)
        raise MalformedInputError(
            f"emissions{_fmt_index(i)} = {arr[i]} is not a finite non-negative probability"
        )
    sums = arr.sum(axis=1, keepdims=True)
    if (sums <= 0).any():
        row = int(np.argmax(sums[:, 0] <= 0))
        raise MalformedInputError(f"emissions row {row} sums to 0")
    return arr / sums


def _check_stochastic(name: str, arr: NDArray[np.float64], n_states: int) -> None:
    """Raise unless ``arr`` (..., K, K) holds finite probabilities whose rows sum to 1."""
    if arr.ndim < 2 or arr.shape[-2:] != (n_states, n_states):
        raise MalformedInputError(
            f"{name} must have shape ({n_states}, {n_states}), (N, {n_states}, {n_states}) or "
            f"(..., N, {n_states}, {n_states}), got {arr.shape}"
        )
    bad = ~np.isfinite(arr) | (arr < 0) | (arr > 1 + _ROW_SUM_TOL)
    if bad.any():
        i = _first_bad(bad)
        raise MalformedInputError(f"{name}{_fmt_index(i)} = {arr[i]} is not a probability in [0, 1]")
    err = np.abs(arr.sum(axis=-1) - 1.0)
    if (err > _ROW_SUM_TOL).any():
        i = _first_bad(err > _ROW_SUM_TOL)
        raise MalformedInputError(
            f"{name}{_fmt_index(i)} row sums to {arr[i].sum():.9g}, not 1 (each row is a distribution)"
        )


def _as_obs(obs: ArrayLike, n_symbols: int) -> NDArray[np.intp]:
    """Validate observations. Returns an intp array where masked entries and ``MISSING`` become ``n_symbols``
    (the index of the "no evidence" column of the extended emission tables)."""
    mask = None
    if isinstance(obs, np.ma.MaskedArray):
        mask = np.ma.getmaskarray(obs)
        data = np.asarray(obs.data)
    else:
        data = np.asarray(obs)
    if data.ndim < 1:
        raise MalformedInputError(f"obs must have shape (N,) or (B, N), got a scalar {data!r}")
    if data.shape[-1] < 1:
        raise MalformedInputError(f"obs must hold at least one step, got shape {data.shape}")
    numeric = np.issubdtype(data.dtype, np.integer) or np.issubdtype(data.dtype, np.floating)
    if data.dtype == np.bool_ or not numeric:
        raise MalformedInputError(f"obs must be integer symbols 0..{n_symbols - 1}, got dtype {data.dtype}")
    if np.issubdtype(data.dtype, np.floating):
        check = data if mask is None else np.where(mask, 0.0, data)
        bad = ~np.isfinite(check) | (check != np.round(check))
        if bad.any():
            i = _first_bad(bad)
            raise MalformedInputError(f"obs{_fmt_index(i)} = {data[i]} is not an integer symbol")
        data = check
    out = data.astype(np.intp, copy=True)
    if mask is not None:
        out[mask] = MISSING
    lo, hi = (int(out.min()), int(out.max())) if out.size else (0, 0)
    if lo < MISSING or hi >= n_symbols:
        bad = (out < MISSING) | (out >= n_symbols)
        i = _first_bad(bad)
        raise MalformedInputError(
            f"obs{_fmt_index(i)} = {out[i]} is out of range: symbols are 0..{n_symbols - 1}, "
            f"or {MISSING} for a missing observation"
        )
    if lo == MISSING:
        out[out == MISSING] = n_symbols
    return out


def _check_face(face: ArrayLike, n_classes: int = len(thesis.FER_CLASSES)) -> NDArray[np.float64]:
    arr = np.asarray(face, dtype=np.float64)
    if arr.ndim < 2 or arr.shape[-1] != n_classes:
        raise MalformedInputError(
            f"face must have shape (N, {n_classes}) or (..., N, {n_classes}) (FER scores per step), "
            f"got {arr.shape}"
        )
    bad = ~np.isfinite(arr)
    if bad.any():
        i = _first_bad(bad)
        raise MalformedInputError(f"face{_fmt_index(i)} is {arr[i]}: face scores must be finite (no NaN)")
    bad = (arr < 0) | (arr > 1 + 1e-6)
    if bad.any():
        i = _first_bad(bad)
        raise MalformedInputError(f"face{_fmt_index(i)} = {arr[i]} is not a probability in [0, 1]")
    sums = arr.sum(axis=-1)
    bad = sums > 1 + 1e-3
    if bad.any():
        i = _first_bad(bad)
        raise MalformedInputError(
            f"face{_fmt_index(i)} sums to {sums[i]:.6g}: rows must be class probabilities (softmax), "
            "or all zero for 'no face'"
        )
    return arr


# ----------------------------------------------------------------------------------------------------------
# Two-state kernels: difference form d_n = delta_n(0) - delta_n(1)
# ----------------------------------------------------------------------------------------------------------


def _clamp_scan(d0: float, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> NDArray[np.float64]:
    """All prefixes of ``D_n = clip(D_{n-1}, lo_n, hi_n)`` from ``D_0 = d0``; returns ``D_1..D_n`` (n,).

    Requires ``lo <= hi`` elementwise. Work-efficient scan: pairs of clamps compose into one clamp
    (``clip(clip(x, l1, h1), l2, h2) = clip(x, clip(l1, l2, h2), clip(h1, l2, h2))``); the odd prefixes
    come from the half-size problem, the even ones from one more clamp. Clamps only compare, so the
    result is exact: no rounding at all.
    """
    n = lo.shape[0]
    out = np.empty(n)
    if n <= _SCAN_BASE:
        d = d0
        for k in range(n):
            d = min(max(d, float(lo[k])), float(hi[k]))
            out[k] = d
        return out
    h = n // 2
    lo2 = lo[: 2 * h].reshape(h, 2)
    hi2 = hi[: 2 * h].reshape(h, 2)
    lp = _clip(lo2[:, 0], lo2[:, 1], hi2[:, 1])
    hp = _clip(hi2[:, 0], lo2[:, 1], hi2[:, 1])
    odd = _clamp_scan(d0, lp, hp)
    out2 = out[: 2 * h].reshape(h, 2)
    out2[:, 1] = odd
    out2[0, 0] = d0
    out2[1:, 0] = odd[:-1]
    _clip(out2[:, 0], lo2[:, 0], hi2[:, 0], out=out2[:, 0])
    if n > 2 * h:
        out[-1] = min(max(float(odd[-1]), float(lo[-1])), float(hi[-1]))
    return out


def _step_params(
    lo: NDArray[np.float64] | float, hi: NDArray[np.float64] | float, k: NDArray[np.float64]
) -> tuple[Any, Any, NDArray[np.float64], Any]:
    """Rewrite ``d' = max(d, lo) - max(d, hi) + k`` as ``d' = rho clip(d, a, b) + c`` with ``a <= b``.

    ``lo <= hi`` (staying is likelier than switching twice): ``rho = 1, a = lo, b = hi, c = k - hi``.
    ``lo > hi`` (switching favoured): ``rho = -1, a = hi, b = lo, c = k + lo``. Returns ``(a, b, c, flip)``
    with ``flip`` = (rho == -1), a bool (scalar) or bool array, False when no step flips.
    """
    flip = np.greater(lo, hi)
    if not np.any(flip):
        return lo, hi, np.subtract(k, hi), False
    a = np.minimum(lo, hi)
    b = np.maximum(lo, hi)
    c = np.where(flip, np.add(k, lo), np.subtract(k, hi))
    return a, b, c, flip


def _signed_clamp_prefix(d0: float, a: Any, b: Any, c: NDArray[np.float64], flip: Any) -> NDArray[np.float64]:
    """All values of ``d_n = rho_n clip(d_{n-1}, a_n, b_n) + c_n`` (``rho = -1`` where ``flip``) from ``d0``.

    Args are per step n = 1..m: arrays of length m (``a``, ``b``, ``flip`` may be scalars). Returns
    (m + 1,) with ``d[0] = d0``. A running sign and a cumulative sum reduce it to the pure clamp recursion
    of :func:`_clamp_scan`: with ``sigma_n = rho_1 ... rho_n`` and ``u_n = sigma_n d_n``,
    ``u_n = clip(u_{n-1}, a', b') + sigma_n c_n`` where ``[a', b'] = sigma_{n-1} [a_n, b_n]`` (sorted).
    """
    m = c.shape[0]
    d = np.empty(m + 1)
    d[0] = d0
    if m == 0:
        return d
    if not np.any(flip):
        cum = np.cumsum(c)
        lo_s = np.empty(m)
        hi_s = np.empty(m)
        scalar = np.ndim(a) == 0
        lo_s[0] = a if scalar else a[0]
        hi_s[0] = b if scalar else b[0]
        np.subtract(a if scalar else a[1:], cum[:-1], out=lo_s[1:])
        np.subtract(b if scalar else b[1:], cum[:-1], out=hi_s[1:])
        np.add(_clamp_scan(d0, lo_s, hi_s), cum, out=d[1:])
        return d
    flip_a = np.broadcast_to(flip, (m,))
    a_a = np.broadcast_to(np.asarray(a, dtype=np.float64), (m,))
    b_a = np.broadcast_to(np.asarray(b, dtype=np.float64), (m,))
    sigma = 1.0 - 2.0 * (np.cumsum(flip_a, dtype=np.int64) & 1)  # sigma_n after step n
    pos = np.empty(m, dtype=np.bool_)
    pos[0] = True
    pos[1:] = sigma[:-1] > 0
    cum = np.cumsum(sigma * c)
    prev = np.empty(m)
    prev[0] = 0.0
    prev[1:] = cum[:-1]
    lo_s = np.where(pos, a_a, -b_a) - prev
    hi_s = np.where(pos, b_a, -a_a) - prev
    d[1:] = sigma * (_clamp_scan(d0, lo_s, hi_s) + cum)
    return d


def _viterbi2_diff_scan(
    d0: float, lo: NDArray[np.float64] | float, hi: NDArray[np.float64] | float, k: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Every ``d_n`` (m + 1,) of the two-state max-product recursion ``d_n = max(d, lo) - max(d, hi) + k_n``.

    Per step n = 1..m: ``lo = la10 - la00``, ``hi = la11 - la01`` (arrays or scalars) and
    ``k = la00 - la01 + le_n(0) - le_n(1)`` (array), where ``d_n = delta_n(0) - delta_n(1)``.
    """
    a, b, c, flip = _step_params(lo, hi, k)
    return _signed_clamp_prefix(d0, a, b, c, flip)


def _lanes(x: Any, n_lanes: int, length: int) -> Any:
    """First ``n_lanes * length`` entries of a per-step array as (length, n_lanes): lane j holds chunk j."""
    if np.ndim(x) == 0:
        return x
    return np.ascontiguousarray(x[: n_lanes * length].reshape(n_lanes, length).T)


def _viterbi2_chunked(
    d0: float,
    lo: Any,
    hi: Any,
    k: NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.intp]],
    tol: float,
    n_lanes: int,
    want_d: bool,
) -> tuple[NDArray[np.int8], NDArray[np.float64] | None, NDArray[np.float64], NDArray[np.float64]]:
    """Two-state Viterbi over one long sequence, split into ``n_lanes`` chunks run side by side.

    The recursion runs over time with numpy vectorised across chunks (one lane per chunk), so each numpy
    call does ``n_lanes`` steps' worth of work:

    1. Each chunk's composite map ``G(x) = clip(sigma x + C, lower, upper)`` (clamp maps compose into clamp
       maps): its images of -BIG and +BIG give ``lower, upper``; ``sigma`` and ``C`` come from the steps'
       signs and shifts.
    2. The true value entering each chunk, from the chunk-level recursion ``F_c = G_c(F_{c-1})``
       (:func:`_signed_clamp_prefix` over the composites: a scan).
    3. The exact recursion from those entry values, storing ``d`` before every step; back-pointers for
       all steps at once.
    4. Back-tracking per chunk from both possible end states (two lanes), then the chunk-level
       composition of the resulting maps {0,1} -> {0,1} (:func:`_backtrack2`), then the per-chunk pick.

    The steps that do not fill a whole chunk (fewer than one chunk length) run through the scan.
    Args as :func:`_viterbi2_diff_scan`, plus the tie tolerance; ``k`` may also be ``(table, symbols)``
    for ``k = table[symbols]`` with constant ``lo, hi`` (gathered straight into the chunk layout). Returns
    the path (m + 1,), all ``d`` (m + 1,) if ``want_d`` (else None), ``d`` before each step of the chunks
    in chunk layout (length, n_lanes), and ``d`` over the remaining steps (from the last chunk's exit).
    """
    if isinstance(k, tuple):
        table, sym = k
        m = sym.shape[0]
    else:
        m = k.shape[0]
    length = m // n_lanes
    main = n_lanes * length
    big = 1e300
    if isinstance(k, tuple) and not np.any(np.greater(lo, hi)):
        # Constant, staying favoured: c = k - hi per symbol, gathered straight into lanes.
        a_l, b_l, flip_f, flips = lo, hi, False, False
        c_table = table - hi
        c_l = c_table[sym[:main].reshape(n_lanes, length).T]
        rho_l = None
        k_tail = table[sym[main:]]
    else:
        if isinstance(k, tuple):
            k = table[sym]
        a_f, b_f, c_f, flip_f = _step_params(lo, hi, k)
        flips = bool(np.any(flip_f))
        a_l, b_l = _lanes(a_f, n_lanes, length), _lanes(b_f, n_lanes, length)
        c_l = _lanes(c_f, n_lanes, length)
        rho_l = 1.0 - 2.0 * _lanes(np.broadcast_to(flip_f, (m,)), n_lanes, length) if flips else None
        k_tail = k[main:]
    a_row = (lambda i: a_l) if np.ndim(a_l) == 0 else (lambda i: a_l[i])
    b_row = (lambda i: b_l) if np.ndim(b_l) == 0 else (lambda i: b_l[i])

    # 1. Composite maps.
    v_lo = np.full(n_lanes, -big)
    v_hi = np.full(n_lanes, big)
    for i in range(length):
        for v in (v_lo, v_hi):
            _clip(v, a_row(i), b_row(i), out=v)
            if rho_l is not None:
                v *= rho_l[i]
            v += c_l[i]
    lower = np.minimum(v_lo, v_hi)
    upper = np.maximum(v_lo, v_hi)
    if rho_l is None:
        sigma = np.ones(n_lanes)
        shift = c_l.sum(axis=0)
    else:
        # Interior maps x -> rho x + c compose to x -> sigma x + C with C = sum_i (rho_{i+1} ... rho_L) c_i.
        neg = rho_l < 0
        after = np.cumsum(neg[::-1], axis=0, dtype=np.int64)[::-1] - neg  # flips strictly after step i
        shift = ((1.0 - 2.0 * (after & 1)) * c_l).sum(axis=0)
        sigma = 1.0 - 2.0 * (neg.sum(axis=0) & 1)
    # 2. Entry values: F_c = clip(sigma F + C, lower, upper) = rho' clip(F, a', b') + C.
    pos = sigma > 0
    ca = np.where(pos, lower - shift, shift - upper)
    cb = np.where(pos, upper - shift, shift - lower)
    exits = _signed_clamp_prefix(d0, ca, cb, shift, ~pos)  # (n_lanes + 1,): d0, then each chunk's exit
    # 3. Exact recursion from the entry values.
    d_prev = np.empty((length, n_lanes))
    v = exits[:-1].copy()
    for i in range(length):
        d_prev[i] = v
        _clip(v, a_row(i), b_row(i), out=v)
        if rho_l is not None:
            v *= rho_l[i]
        v += c_l[i]
    lo_l, hi_l = _lanes(lo, n_lanes, length), _lanes(hi, n_lanes, length)
    psi0 = d_prev < np.subtract(lo_l, tol)
    psi1 = d_prev < np.subtract(hi_l, tol)
    # Remaining steps (fewer than one chunk): plain scan from the last exit.
    tail_lo = lo if np.ndim(lo) == 0 else lo[main:]
    tail_hi = hi if np.ndim(hi) == 0 else hi[main:]
    d_tail = _viterbi2_diff_scan(float(v[-1]), tail_lo, tail_hi, k_tail)
    last = int(d_tail[-1] < -tol)
    x_tail = _backtrack2(
        d_tail[:-1] < np.subtract(tail_lo, tol),
        d_tail[:-1] < np.subtract(tail_hi, tol),
        last,
        with_swaps=flips,
    )
    # 4. Back-tracking: per chunk from both end states, then which end state each chunk really has.
    diff = psi0 ^ psi1
    x0 = np.empty((length, n_lanes), dtype=np.bool_)
    x1 = np.empty((length, n_lanes), dtype=np.bool_)
    cur0 = np.zeros(n_lanes, dtype=np.bool_)
    cur1 = np.ones(n_lanes, dtype=np.bool_)
    tmp = np.empty(n_lanes, dtype=np.bool_)
    for i in range(length - 1, -1, -1):
        np.logical_and(cur0, diff[i], out=tmp)
        np.logical_xor(psi0[i], tmp, out=x0[i])
        np.logical_and(cur1, diff[i], out=tmp)
        np.logical_xor(psi0[i], tmp, out=x1[i])
        cur0, cur1 = x0[i], x1[i]
    ends = _backtrack2(x0[0, 1:], x1[0, 1:], int(x_tail[0]), with_swaps=True)  # state after each chunk
    x_main = x0 ^ (ends.astype(np.bool_) & (x0 ^ x1))
    path = np.empty(m + 1, dtype=np.int8)
    path[:main] = x_main.T.reshape(-1)
    path[main:] = x_tail
    if not want_d:
        return path, None, d_prev, d_tail
    d = np.empty(m + 1)
    d[:main] = d_prev.T.reshape(-1)
    d[main:] = d_tail
    return path, d, d_prev, d_tail


def _backtrack2(
    psi0: NDArray[np.bool_], psi1: NDArray[np.bool_], last: int, with_swaps: bool = True
) -> NDArray[np.int8]:
    """Resolve ``x_k = psi_{k+1}(x_{k+1})`` for all k at once; ``psi0[k], psi1[k]`` are the back-pointers
    of step k+1 for current state 0 and 1, ``last`` the final state. Returns x (len(psi0) + 1,) int8.

    Each map {0,1} -> {0,1} is constant (psi0 == psi1), the identity (0, 1) or a swap (1, 0). x_k is the
    value of the nearest constant map at or after k (or ``last``), flipped once per swap in between.
    ``with_swaps=False`` skips the swap check when no step favours switching (then no swap can occur).
    """
    m = psi0.shape[0]
    x = np.empty(m + 1, dtype=np.int8)
    x[m] = last
    if m == 0:
        return x
    const = psi0 == psi1
    cidx = np.flatnonzero(const)
    # before[k] = number of constant maps at indices < k, so the next one at or after k is cidx[before[k]].
    before = np.empty(m, dtype=np.int32 if m < 2**31 else np.int64)
    before[0] = 0
    np.cumsum(const[:-1], out=before[1:])
    cval = np.empty(cidx.shape[0] + 1, dtype=np.int8)
    cval[:-1] = psi0[cidx]
    cval[-1] = last
    np.take(cval, before, out=x[:m])
    if with_swaps:
        swap = psi0 & ~psi1
        if swap.any():
            sb = np.zeros(m + 1, dtype=np.int64)
            np.cumsum(swap, out=sb[1:])
            nxt = np.append(cidx, m)[before]
            x[:m] ^= ((sb[nxt] - sb[:m]) & 1).astype(np.int8)
    return x


def _prod_scan(
    v0: float, v1: float, m00: NDArray[np.float64], m01: NDArray[np.float64], m10: NDArray[np.float64],
    m11: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """All normalised prefixes ``r_k = v M_1 ... M_k / |.|_1`` of a 2-vector times 2x2 non-negative matrices.

    Same work-efficient scan as :func:`_clamp_scan` in the (+, *) semiring; each pair product is rescaled
    to unit sum (the scale does not change a normalised result). Returns ``(r0, r1)``, each (n,).
    """
    n = m00.shape[0]
    r0 = np.empty(n)
    r1 = np.empty(n)
    if n <= _SCAN_BASE:
        a, b = v0, v1
        for k in range(n):
            x = a * float(m00[k]) + b * float(m10[k])
            y = a * float(m01[k]) + b * float(m11[k])
            s = x + y
            a, b = x / s, y / s
            r0[k], r1[k] = a, b
        return r0, r1
    h = n // 2
    a00, a01, a10, a11 = m00[0 : 2 * h : 2], m01[0 : 2 * h : 2], m10[0 : 2 * h : 2], m11[0 : 2 * h : 2]
    b00, b01, b10, b11 = m00[1 : 2 * h : 2], m01[1 : 2 * h : 2], m10[1 : 2 * h : 2], m11[1 : 2 * h : 2]
    p00 = a00 * b00 + a01 * b10
    p01 = a00 * b01 + a01 * b11
    p10 = a10 * b00 + a11 * b10
    p11 = a10 * b01 + a11 * b11
    s = p00 + p01
    s += p10
    s += p11
    np.reciprocal(s, out=s)
    p00 *= s
    p01 *= s
    p10 *= s
    p11 *= s
    q0, q1 = _prod_scan(v0, v1, p00, p01, p10, p11)
    r0[1 : 2 * h : 2] = q0
    r1[1 : 2 * h : 2] = q1
    ne = (n + 1) // 2
    s0 = np.empty(ne)
    s1 = np.empty(ne)
    s0[0], s1[0] = v0, v1
    s0[1:] = q0[: ne - 1]
    s1[1:] = q1[: ne - 1]
    x = s0 * m00[0::2] + s1 * m10[0::2]
    y = s0 * m01[0::2] + s1 * m11[0::2]
    tot = x + y
    np.divide(x, tot, out=r0[0::2])
    np.divide(y, tot, out=r1[0::2])
    return r0, r1


# ----------------------------------------------------------------------------------------------------------
# The model
# ----------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Prepared:
    """Validated inputs: obs (B, N) intp, batch shape, log transitions broadcastable to (B, N, K, K)."""

    obs: NDArray[np.intp]
    batch_shape: tuple[int, ...]
    log_trans: NDArray[np.float64]  # (Bt, Nt, K, K) with Bt in {1, B}, Nt in {1, N}

    @property
    def n_seq(self) -> int:
        return self.obs.shape[0]

    @property
    def n_steps(self) -> int:
        return self.obs.shape[1]


class DiscreteHMM:
    """Categorical HMM with per-step transition matrices, decoded and filtered in log space.

    Args:
        startprob: Start distribution (K,); normalised to sum 1.
        emissionprob: Emission probabilities (K, M), ``[i, m] = P(symbol m | state i)``; rows normalised.
        transmat: Default transition matrix (K, K), used when a method gets no ``transitions``; uniform
            when omitted. Rows must sum to 1.
        tie_tol: Log-probability difference up to which two Viterbi candidates count as tied (ties go
            to the lower state index; see the module docstring).

    Attributes:
        startprob_: (K,) start distribution.
        emissionprob_: (K, M) emission probabilities.
        transmat_: (K, K) default transition matrix.
        n_components: Number of hidden states K.
        n_features: Number of symbols M.
    """

    def __init__(
        self,
        startprob: ArrayLike,
        emissionprob: ArrayLike,
        transmat: ArrayLike | None = None,
        *,
        tie_tol: float = _TIE_TOL,
    ) -> None:
        self.emissionprob_ = _check_emissions(emissionprob)
        k, m = self.emissionprob_.shape
        self.startprob_ = _check_prob_vector("startprob", startprob, k)
        if transmat is None:
            self.transmat_ = np.full((k, k), 1.0 / k)
        else:
            t = np.asarray(transmat, dtype=np.float64)
            if t.shape != (k, k):
                raise MalformedInputError(f"transmat must have shape ({k}, {k}), got {t.shape}")
            _check_stochastic("transmat", t, k)
            self.transmat_ = t
        if not (np.isfinite(tie_tol) and tie_tol >= 0):
            raise MalformedInputError(f"tie_tol must be a finite non-negative number, got {tie_tol}")
        self.tie_tol = float(tie_tol)
        self.n_components = k
        self.n_features = m
        for arr in (self.emissionprob_, self.startprob_, self.transmat_):
            arr.setflags(write=False)
        self._log_start = np.log(np.maximum(self.startprob_, PROB_FLOOR))
        emit = np.maximum(self.emissionprob_, PROB_FLOOR)
        # Column M (where validation puts MISSING) is the "no evidence" symbol: probability 1 in every state.
        self._emit_ext = np.concatenate([emit, np.ones((k, 1))], axis=1)
        self._log_emit_ext = np.log(self._emit_ext)

    # ---------------------------------------------------------------- input preparation

    def _prepare(self, obs: ArrayLike, transitions: ArrayLike | None) -> _Prepared:
        o = _as_obs(obs, self.n_features)
        batch_shape = o.shape[:-1]
        n = o.shape[-1]
        o2 = o.reshape(-1, n)
        k = self.n_components
        if transitions is None:
            trans = self.transmat_.reshape(1, 1, k, k)
        else:
            trans = np.asarray(transitions, dtype=np.float64)
            _check_stochastic("transitions", trans, k)
            if trans.ndim == 2:
                trans = trans.reshape(1, 1, k, k)
            else:
                if trans.shape[-3] != n:
                    raise MalformedInputError(
                        f"transitions has {trans.shape[-3]} steps (shape {trans.shape}) but obs has {n} "
                        f"(shape {o.shape})"
                    )
                lead = trans.shape[:-3]
                try:
                    np.broadcast_shapes(lead, batch_shape)
                    if np.broadcast_shapes(lead, batch_shape) != batch_shape:
                        raise ValueError
                except ValueError:
                    raise MalformedInputError(
                        f"transitions batch shape {lead} does not match obs batch shape {batch_shape}"
                    ) from None
                if math.prod(lead) == 1:
                    trans = trans.reshape(1, n, k, k)
                else:
                    trans = np.broadcast_to(trans, (*batch_shape, n, k, k)).reshape(-1, n, k, k)
        log_trans = np.log(np.maximum(trans, PROB_FLOOR))
        return _Prepared(o2, batch_shape, log_trans)

    def _log_emit_steps(self, obs: NDArray[np.intp]) -> NDArray[np.float64]:
        """Log emissions (B, N, K) for validated obs (B, N)."""
        return np.moveaxis(self._log_emit_ext[:, obs], 0, -1)

    # ---------------------------------------------------------------- Viterbi

    def viterbi(self, obs: ArrayLike, transitions: ArrayLike | None = None) -> NDArray[np.int8]:
        """Most likely hidden-state path (true Viterbi with back-tracking).

        Args:
            obs: Symbols (N,) or (B, N) ints, ``MISSING`` or masked for no observation.
            transitions: Per-step transition matrices (see module docstring), or None for ``transmat_``.

        Returns:
            States (..., N) int8 (the shape of ``obs``).
        """
        return self._viterbi(self._prepare(obs, transitions))[0].reshape(np.shape(obs))

    def decode(self, obs: ArrayLike, transitions: ArrayLike | None = None) -> tuple[Any, NDArray[np.int8]]:
        """hmmlearn-shaped Viterbi: ``(log_prob, states)``.

        Args:
            obs: Symbols (N,) or (B, N).
            transitions: Per-step transition matrices, or None for ``transmat_``.

        Returns:
            ``log_prob``: log joint probability of the best path and the observations (float, or (B,)
            array for batched obs); ``states``: (..., N) int8.
        """
        prep = self._prepare(obs, transitions)
        path, logp = self._viterbi(prep, with_score=True)
        states = path.reshape(np.shape(obs))
        if prep.batch_shape == ():
            return float(logp[0]), states
        return logp.reshape(prep.batch_shape), states

    def log_joint(self, obs: ArrayLike, states: ArrayLike, transitions: ArrayLike | None = None) -> Any:
        """Log joint probability log P(states, obs) of given state paths (with the same floors as decoding).

        Args:
            obs: Symbols (N,) or (B, N).
            states: Hidden states, same shape as ``obs``, ints 0..K-1.
            transitions: Per-step transition matrices, or None for ``transmat_``.

        Returns:
            float for a single sequence, (B,) array for a batch.
        """
        prep = self._prepare(obs, transitions)
        s = np.asarray(states)
        if s.shape != np.shape(obs):
            raise MalformedInputError(f"states must have the shape of obs {np.shape(obs)}, got {s.shape}")
        if not np.issubdtype(s.dtype, np.integer) or ((s < 0) | (s >= self.n_components)).any():
            raise MalformedInputError(f"states must be ints 0..{self.n_components - 1}")
        logp = self._path_log_prob(prep, s.reshape(prep.obs.shape))
        return float(logp[0]) if prep.batch_shape == () else logp.reshape(prep.batch_shape)

    def _path_log_prob(self, prep: _Prepared, path: NDArray[np.integer]) -> NDArray[np.float64]:
        b, n = prep.obs.shape
        p = path.astype(np.intp, copy=False)
        m1 = self.n_features + 1
        total = self._log_start[p[:, 0]]
        total = total + self._log_emit_ext.ravel()[p * m1 + prep.obs].sum(axis=1)
        if n > 1:
            lt = prep.log_trans
            bt, nt, k, _ = lt.shape
            idx = p[:, :-1] * k + p[:, 1:]  # (B, N-1)
            if bt == 1 and nt == 1:
                total = total + lt.ravel()[idx].sum(axis=1)
            else:
                flat = lt.reshape(bt, nt, k * k)
                rows = np.arange(b)[:, None] if bt > 1 else 0
                cols = np.arange(1, n)[None, :] if nt > 1 else 0
                total = total + flat[rows, cols, idx].sum(axis=1)
        return total

    def _viterbi(
        self, prep: _Prepared, with_score: bool = False
    ) -> tuple[NDArray[np.int8], NDArray[np.float64] | None]:
        """Best paths (B, N) and, if asked, their log joint probabilities (B,) (else None)."""
        score = None
        if self.n_components == 2 and prep.n_seq < _SCAN_MAX_BATCH and prep.n_steps > 1:
            path, score = self._viterbi2_scan(prep, with_score)
        elif self.n_components == 2:
            path = self._viterbi2_loop(prep)
        else:
            path = self._viterbi_loop(prep)
        if with_score and score is None:
            score = self._path_log_prob(prep, path)
        return path, score

    def _viterbi_loop(self, prep: _Prepared) -> NDArray[np.int8]:
        """Plain log-space recursion over time, vectorised over the batch; any number of states."""
        obs = prep.obs
        b, n = obs.shape
        k = self.n_components
        tol = self.tie_tol
        le = self._log_emit_steps(obs)  # (B, N, K)
        lt = prep.log_trans
        delta = self._log_start[None, :] + le[:, 0]
        psi = np.zeros((n, b, k), dtype=np.int8)
        for t in range(1, n):
            a = lt[:, t if lt.shape[1] > 1 else 0]  # (Bt, K, K)
            cand = delta[:, :, None] + a  # (B, K_prev, K)
            best = cand.max(axis=1)
            psi[t] = np.argmax(cand >= (best - tol)[:, None, :], axis=1)
            delta = best + le[:, t]
        path = np.empty((b, n), dtype=np.int8)
        path[:, -1] = np.argmax(delta >= (delta.max(axis=1) - tol)[:, None], axis=1)
        rows = np.arange(b)
        for t in range(n - 1, 0, -1):
            path[:, t - 1] = psi[t, rows, path[:, t]]
        return path

    def _trans_components(
        self, prep: _Prepared
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Two-state log transitions as (Bt, Nt) arrays la00, la01, la10, la11."""
        lt = prep.log_trans
        return lt[..., 0, 0], lt[..., 0, 1], lt[..., 1, 0], lt[..., 1, 1]

    def _ediff_steps(self, obs: NDArray[np.intp]) -> NDArray[np.float64]:
        table = self._log_emit_ext[0] - self._log_emit_ext[1]
        return table[obs]

    def _viterbi2_loop(self, prep: _Prepared) -> NDArray[np.int8]:
        """Two-state recursion over time in difference form, vectorised over the batch (time-major)."""
        obs = prep.obs
        b, n = obs.shape
        tol = self.tie_tol
        e_t = self._ediff_steps(np.ascontiguousarray(obs.T))  # (N, B)
        la00, la01, la10, la11 = self._trans_components(prep)  # (Bt, Nt)
        # d_n = max(d, lo) - max(d, hi) + k_n, lo = la10 - la00, hi = la11 - la01, k = la00 - la01 + ediff.
        lo = np.ascontiguousarray((la10 - la00).T)  # (Nt, Bt)
        hi = np.ascontiguousarray((la11 - la01).T)
        k = (la00 - la01).T + e_t  # (N, B)
        lo_t, hi_t = lo - tol, hi - tol
        d = np.full(b, self._log_start[0] - self._log_start[1]) + e_t[0]
        psi0 = np.zeros((n, b), dtype=np.bool_)
        psi1 = np.zeros((n, b), dtype=np.bool_)
        varying = lo.shape[0] > 1
        t1 = np.empty(b)
        for t in range(1, n):
            j = t if varying else 0
            np.less(d, lo_t[j], out=psi0[t])
            np.less(d, hi_t[j], out=psi1[t])
            np.maximum(d, lo[j], out=t1)
            np.maximum(d, hi[j], out=d)
            np.subtract(t1, d, out=d)
            d += k[t]
        x = np.empty((n, b), dtype=np.int8)
        x[-1] = d < -tol
        for t in range(n - 1, 0, -1):
            x[t - 1] = np.where(x[t] != 0, psi1[t], psi0[t])
        return np.ascontiguousarray(x.T)

    def _flat_components(
        self, prep: _Prepared
    ) -> tuple[NDArray[np.intp], tuple[NDArray[np.float64] | float, ...]]:
        """Concatenate the batch into one sequence; reset steps get transition rows equal to the start.

        Returns the flat obs (T,) and the log transitions la00, la01, la10, la11 for flat steps 1..T-1
        (arrays of length T-1, or floats when constant).
        """
        obs = prep.obs
        b, n = obs.shape
        flat = obs.reshape(-1)
        la = self._trans_components(prep)
        bt, nt = la[0].shape
        if b == 1 and nt == 1:
            return flat, tuple(float(c[0, 0]) for c in la)
        comps = []
        ls = self._log_start
        reset = (ls[0], ls[1], ls[0], ls[1])
        for c, r in zip(la, reset):
            full = np.empty((b, n))
            full[:] = c if nt > 1 else c[:, :1]  # broadcast (Bt, Nt) -> (B, N)
            full[:, 0] = r
            comps.append(full.reshape(-1)[1:])
        return flat, tuple(comps)

    def _viterbi2_scan(
        self, prep: _Prepared, with_score: bool = False
    ) -> tuple[NDArray[np.int8], NDArray[np.float64] | None]:
        """Two-state Viterbi over the concatenated batch: clamp scan, chunked lanes for long inputs."""
        b, n = prep.obs.shape
        tol = self.tie_tol
        flat, (la00, la01, la10, la11) = self._flat_components(prep)
        lo = np.subtract(la10, la00)
        hi = np.subtract(la11, la01)
        m = flat.shape[0] - 1
        table = self._log_emit_ext[0] - self._log_emit_ext[1]
        d0 = float(self._log_start[0] - self._log_start[1] + table[flat[0]])
        n_lanes = min(m // _CHUNK_MIN, _MAX_LANES)
        constant = np.ndim(la00) == 0
        single = b == 1 and constant
        if n_lanes >= 2:
            k_in: Any
            if constant:
                k_in = (table + (la00 - la01), flat[1:])
            else:
                k_in = np.add(np.subtract(la00, la01), table[flat[1:]])
            want_d = with_score and not single
            x, d, d_prev, d_tail = _viterbi2_chunked(d0, lo, hi, k_in, tol, n_lanes, want_d)
        else:
            d = _viterbi2_diff_scan(d0, lo, hi, np.add(np.subtract(la00, la01), table[flat[1:]]))
            dp = d[:-1]
            psi0 = dp < np.subtract(lo, tol)
            psi1 = dp < np.subtract(hi, tol)
            x = _backtrack2(psi0, psi1, int(d[-1] < -tol), with_swaps=bool(np.any(np.greater(lo, hi))))
            single = False
        if not with_score:
            return x.reshape(b, n), None
        # delta_n(1) = delta_{n-1}(1) + max(d_{n-1} + la01, la11) + le_n(1); a reset step adds the previous
        # sequence's final max(d, 0) on top of its own start term, which the per-sequence sum takes back.
        le1 = self._log_emit_ext[1]
        if single:
            # One sequence, constant transitions: the sum needs no time order (chunk layout + tail).
            total = float(np.maximum(d_prev + la01, la11).sum())
            total += float(np.maximum(d_tail[:-1] + la01, la11).sum())
            counts = np.bincount(flat, minlength=le1.shape[0])
            total += float(counts @ le1) + self._log_start[1] + max(float(d_tail[-1]), 0.0)
            return x.reshape(b, n), np.array([total])
        assert d is not None
        term = np.empty(flat.shape[0])
        term[0] = self._log_start[1]
        np.maximum(d[:-1] + la01, la11, out=term[1:])
        term += le1[flat]
        ends = d[n - 1 :: n]  # d at the last step of each sequence
        score = term.reshape(b, n).sum(axis=1) + np.maximum(ends, 0.0)
        score[1:] -= np.maximum(ends[:-1], 0.0)
        return x.reshape(b, n), score

    # ---------------------------------------------------------------- forward filter and smoother

    def filter_proba(self, obs: ArrayLike, transitions: ArrayLike | None = None) -> NDArray[np.float64]:
        """Filtered posteriors P(x_n = i | obs_0..n) by the normalised forward algorithm.

        Args:
            obs: Symbols (N,) or (B, N).
            transitions: Per-step transition matrices, or None for ``transmat_``.

        Returns:
            (..., N, K) posteriors; each row sums to 1.
        """
        prep = self._prepare(obs, transitions)
        alpha, _ = self._forward(prep)
        return alpha.reshape(*np.shape(obs), self.n_components)

    def predict_proba(self, obs: ArrayLike, transitions: ArrayLike | None = None) -> NDArray[np.float64]:
        """Smoothed posteriors P(x_n = i | all obs) by forward-backward (as hmmlearn's ``predict_proba``).

        Args:
            obs: Symbols (N,) or (B, N).
            transitions: Per-step transition matrices, or None for ``transmat_``.

        Returns:
            (..., N, K) posteriors; each row sums to 1.
        """
        prep = self._prepare(obs, transitions)
        alpha, _ = self._forward(prep)
        beta = self._backward(prep)
        post = alpha * beta
        post /= post.sum(axis=-1, keepdims=True)
        return post.reshape(*np.shape(obs), self.n_components)

    def score(self, obs: ArrayLike, transitions: ArrayLike | None = None) -> Any:
        """Log-likelihood log P(obs) (forward algorithm).

        Args:
            obs: Symbols (N,) or (B, N).
            transitions: Per-step transition matrices, or None for ``transmat_``.

        Returns:
            float for one sequence, (B,) array for a batch.
        """
        prep = self._prepare(obs, transitions)
        _, loglik = self._forward(prep)
        return float(loglik[0]) if prep.batch_shape == () else loglik.reshape(prep.batch_shape)

    def _emit_steps(self, obs: NDArray[np.intp]) -> NDArray[np.float64]:
        return np.moveaxis(self._emit_ext[:, obs], 0, -1)  # (B, N, K)

    def _forward(self, prep: _Prepared) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Filtered posteriors (B, N, K) and log-likelihoods (B,)."""
        if self.n_components == 2 and prep.n_seq < _SCAN_MAX_BATCH and prep.n_steps > 1:
            return self._forward2_scan(prep)
        return self._forward_loop(prep)

    def _forward_loop(self, prep: _Prepared) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        obs = prep.obs
        b, n = obs.shape
        e = self._emit_steps(obs)
        trans = np.exp(prep.log_trans)  # floored probabilities
        alpha = np.empty((b, n, self.n_components))
        a = np.exp(self._log_start)[None, :] * e[:, 0]
        c = a.sum(axis=1)
        loglik = np.log(c)
        alpha[:, 0] = a / c[:, None]
        for t in range(1, n):
            m = trans[:, t if trans.shape[1] > 1 else 0]  # (Bt, K, K)
            a = np.einsum("bi,bij->bj", alpha[:, t - 1], np.broadcast_to(m, (b, *m.shape[1:]))) * e[:, t]
            c = a.sum(axis=1)
            loglik += np.log(c)
            alpha[:, t] = a / c[:, None]
        return alpha, loglik

    def _backward(self, prep: _Prepared) -> NDArray[np.float64]:
        """Backward messages (B, N, K), each normalised to sum 1 (scale does not matter for posteriors)."""
        if self.n_components == 2 and prep.n_seq < _SCAN_MAX_BATCH and prep.n_steps > 1:
            beta = self._backward2_scan(prep)
            if np.isfinite(beta).all():
                return beta
        return self._backward_loop(prep)

    def _backward_loop(self, prep: _Prepared) -> NDArray[np.float64]:
        obs = prep.obs
        b, n = obs.shape
        k = self.n_components
        e = self._emit_steps(obs)
        trans = np.exp(prep.log_trans)
        beta = np.empty((b, n, k))
        beta[:, -1] = 1.0 / k
        for t in range(n - 1, 0, -1):
            m = np.broadcast_to(trans[:, t if trans.shape[1] > 1 else 0], (b, k, k))
            v = np.einsum("bij,bj->bi", m, e[:, t] * beta[:, t])
            beta[:, t - 1] = v / v.sum(axis=1, keepdims=True)
        return beta

    def _flat_prob_matrices(
        self, prep: _Prepared
    ) -> tuple[NDArray[np.intp], NDArray[np.float64], tuple[NDArray[np.float64], ...]]:
        """Flat obs (T,), emission probabilities (T, 2) and matrices m_ij = a_ij e_j for flat steps 1..T-1."""
        flat, la = self._flat_components(prep)
        e = self._emit_ext[:, flat]  # (2, T)
        a00, a01, a10, a11 = (np.exp(c) for c in la)
        e0, e1 = e[0, 1:], e[1, 1:]
        return flat, e, (a00 * e0, a01 * e1, a10 * e0, a11 * e1)

    def _forward2_scan(self, prep: _Prepared) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        b, n = prep.obs.shape
        flat, e, (m00, m01, m10, m11) = self._flat_prob_matrices(prep)
        start = np.exp(self._log_start)
        v = start * e[:, 0]
        c0 = v.sum()
        v /= c0
        r0, r1 = _prod_scan(float(v[0]), float(v[1]), m00, m01, m10, m11)
        alpha = np.empty((flat.shape[0], 2))
        alpha[0] = v
        alpha[1:, 0] = r0
        alpha[1:, 1] = r1
        if not np.isfinite(alpha).all():  # only for numerically impossible sequences: use the loop
            return self._forward_loop(prep)
        # Per-step normalisers c_n = sum_j e_n(j) sum_i alpha_{n-1}(i) a_n(i, j), from the filtered values.
        c = np.empty(flat.shape[0])
        c[0] = c0
        c[1:] = alpha[:-1, 0] * (m00 + m01) + alpha[:-1, 1] * (m10 + m11)
        loglik = np.log(c).reshape(b, n).sum(axis=1)
        return alpha.reshape(b, n, 2), loglik

    def _backward2_scan(self, prep: _Prepared) -> NDArray[np.float64]:
        b, n = prep.obs.shape
        flat, _, (m00, m01, m10, m11) = self._flat_prob_matrices(prep)
        # beta_{n-1} = M_n beta_n: as a row-vector prefix product over reversed, transposed matrices.
        r0, r1 = _prod_scan(0.5, 0.5, m00[::-1], m10[::-1], m01[::-1], m11[::-1])
        beta = np.empty((flat.shape[0], 2))
        beta[-1] = 0.5
        beta[:-1, 0] = r0[::-1]
        beta[:-1, 1] = r1[::-1]
        return beta.reshape(b, n, 2)

    def online(self) -> OnlineFilter:
        """A fresh online forward filter over this model (O(K^2) per step)."""
        return OnlineFilter(self)


class OnlineFilter:
    """Online forward filter: one observation at a time, O(K^2) work and O(K) memory per step.

    ``step`` returns the same posteriors as :meth:`DiscreteHMM.filter_proba` on the sequence so far.

    Args:
        hmm: The model.
    """

    def __init__(self, hmm: DiscreteHMM) -> None:
        self.hmm = hmm
        self._start = np.exp(hmm._log_start)
        self.reset()

    def reset(self) -> None:
        """Forget everything: the next step is step 0."""
        self.posterior = np.array(self._start)  # P(x_n | obs so far), (K,)
        self.n_steps = 0
        self.log_likelihood = 0.0

    def step(self, obs: int, transmat: ArrayLike | None = None) -> NDArray[np.float64]:
        """Absorb one observation.

        Args:
            obs: Symbol 0..M-1, or ``MISSING``.
            transmat: Transition matrix (K, K) from the previous step to this one; None for ``transmat_``.
                Ignored at step 0.

        Returns:
            Posterior P(x_n = i | obs_0..n), (K,) (a copy).
        """
        hmm = self.hmm
        o = int(_as_obs(np.asarray([obs]), hmm.n_features)[0])
        e = hmm._emit_ext[:, o]
        if self.n_steps == 0:
            a = self._start * e
        else:
            if transmat is None:
                m = hmm.transmat_
            else:
                m = np.asarray(transmat, dtype=np.float64)
                if m.shape != (hmm.n_components,) * 2:
                    raise MalformedInputError(
                        f"transmat must have shape {(hmm.n_components,) * 2}, got {m.shape}"
                    )
                _check_stochastic("transmat", m, hmm.n_components)
            a = (self.posterior @ np.maximum(m, PROB_FLOOR)) * e
        c = a.sum()
        self.log_likelihood += math.log(c)
        self.posterior = a / c
        self.n_steps += 1
        return self.posterior.copy()


# ----------------------------------------------------------------------------------------------------------
# Face-driven transitions (Eq. 3-5..3-7) and the mood model
# ----------------------------------------------------------------------------------------------------------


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
    f = _check_face(face)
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


class MoodHMM(DiscreteHMM):
    """The thesis' mood model: hidden moods {0 positive, 1 negative}, observed body states A..J (0..9).

    Emissions and start default to the thesis' Eq. 3-8 and Table 3-12 values (``perception.thesis``);
    transitions come from the face (:meth:`transitions`), or default to 0.5/0.5 (the thesis' value for a
    neutral face or no face) when neither face scores nor transitions are given.

    Args:
        emissions: (2, 10) emission probabilities, rows positive / negative; default ``thesis.EMISSIONS``.
        start: (2,) start distribution; default ``thesis.START_PROB``.
        window: Face window for the transitions, in 100 ms steps (default 10 = 1 s).
        min_prob: Clip margin for face-derived stay probabilities (default 1e-3): a fully confident face
            still leaves a 0.1 % chance to switch, so that logs stay finite and strong body evidence can
            override a wrong face.
        tie_tol: Viterbi tie tolerance (see the module docstring).
    """

    def __init__(
        self,
        emissions: ArrayLike | None = None,
        start: ArrayLike | None = None,
        *,
        window: int = DEFAULT_FACE_WINDOW,
        min_prob: float = DEFAULT_MIN_PROB,
        tie_tol: float = _TIE_TOL,
    ) -> None:
        em = thesis.EMISSIONS if emissions is None else emissions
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

    def viterbi(  # type: ignore[override]
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> NDArray[np.int8]:
        """Most likely mood path (0 positive, 1 negative), (..., N) int8.

        Args:
            obs: Body states (N,) or (B, N), ints 0..9, ``MISSING`` or masked where undecided.
            face: FER scores (..., N, 7), turned into transitions by :meth:`transitions`.
            transitions: Transition matrices (2, 2), (N, 2, 2) or (..., N, 2, 2), instead of ``face``.
        """
        return super().viterbi(obs, self._resolve(obs, face, transitions))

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

    def decode(  # type: ignore[override]
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> tuple[Any, NDArray[np.int8]]:
        """``(log_prob, states)`` of the Viterbi path (hmmlearn-shaped); see :meth:`viterbi`."""
        return super().decode(obs, self._resolve(obs, face, transitions))

    def predict_proba(  # type: ignore[override]
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """Smoothed posteriors (..., N, 2) given the whole sequence (forward-backward)."""
        return super().predict_proba(obs, self._resolve(obs, face, transitions))

    def score(  # type: ignore[override]
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> Any:
        """Log-likelihood log P(obs) given the face-driven transitions."""
        return super().score(obs, self._resolve(obs, face, transitions))

    def online(self) -> MoodOnlineFilter:  # type: ignore[override]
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

    def step(self, obs: int, face: ArrayLike | None = None) -> float:
        """Absorb one 100 ms step.

        Args:
            obs: Body state 0..9, or ``MISSING``.
            face: FER scores (7,) of this step's face frame, or None (no face).

        Returns:
            P(positive | everything so far).
        """
        slot = self._filter.n_steps % self.hmm.window
        if face is None:
            conf, top = 0.0, -1
        else:
            f = _check_face(np.asarray(face, dtype=np.float64).reshape(1, -1))[0]
            conf = float(f.max())
            top = int(f.argmax()) if conf > 0 else -1
        is_pos = top in thesis.POSITIVE_EMOTIONS
        is_neg = top in thesis.NEGATIVE_EMOTIONS
        self._pos_conf[slot] = conf if is_pos else 0.0
        self._pos_cnt[slot] = int(is_pos)
        self._neg_conf[slot] = conf if is_neg else 0.0
        self._neg_cnt[slot] = int(is_neg)
        lo, hi = self.hmm.min_prob, 1.0 - self.hmm.min_prob
        n_pos = int(self._pos_cnt.sum())
        n_neg = int(self._neg_cnt.sum())
        a_pp = min(max(float(self._pos_conf.sum()) / n_pos, lo), hi) if n_pos else 0.5
        a_nn = min(max(float(self._neg_conf.sum()) / n_neg, lo), hi) if n_neg else 0.5
        m = np.array([[a_pp, 1.0 - a_pp], [1.0 - a_nn, a_nn]])
        post = self._filter.step(obs, m)
        self.p_positive = float(post[0])
        return self.p_positive


# ----------------------------------------------------------------------------------------------------------
# Evidence-fusion mood model (an option next to the thesis model, which stays the default)
# ----------------------------------------------------------------------------------------------------------

N_FACE_SYMBOLS = 3  # face groups: 0 positive (happy, surprise), 1 negative (angry, disgust, fear, sad), 2 neutral
# Defaults of MoodFusionHMM: MoodFusionHMM.fit(..., calibrate=True) on the 20 labelled synthetic training
# persons of experiments/mood_accuracy.py (seed 0; `experiments/mood_accuracy.py` prints the counted and the
# calibrated refit), rounded. The face table and the switch rate are counted; the two weights maximise the
# filtered log-likelihood of the true moods on those training persons (never on the held-out ones). The
# counted run-length weights were 0.0603 (1 / 16.6 steps, mean run of equal decoded body states) and 0.0754
# (1 / 13.3 steps, face groups): about 3x too little evidence per step, the body relatively over-weighted.
FUSION_FACE_EMISSIONS = np.array([[0.737, 0.020, 0.243], [0.018, 0.739, 0.243]])  # P(pos/neg/neutral | mood)
FUSION_FACE_EMISSIONS.setflags(write=False)
FUSION_BODY_WEIGHT = 0.157  # calibrated (counted: 0.0603)
FUSION_FACE_WEIGHT = 0.240  # calibrated (counted: 0.0754)
FUSION_SWITCH_PROB = 0.00763  # per 100 ms step, counted: moods switching every 5-20 s


def _check_confidence_bins(edges: Any) -> tuple[float, ...]:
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


def face_symbols(face: ArrayLike, confidence_bins: Any = None) -> NDArray[np.intp]:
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
    edges = _check_confidence_bins(confidence_bins)
    f = _check_face(face)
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


def _golden_max(f: Any, lo: float, hi: float, xtol: float) -> tuple[float, float]:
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


class MoodFusionHMM:
    """Evidence-fusion mood model: the face is a second observation, not the transition matrix.

    Hidden moods {0 positive, 1 negative} follow a constant Markov chain that switches with probability
    ``switch_prob`` per 100 ms step. Each step brings two observations, both optional: the body state
    (symbols 0..9, ``MISSING``) with the thesis emission rows (Eq. 3-8), and the face group of the step's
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

    Implementation: the pair (body, face) is one symbol of a :class:`DiscreteHMM` over 11 x (3 K + 1) symbols
    (``MISSING`` included), whose tempered emission table is scaled by one common constant (an extra,
    never observed symbol takes up the rest of each row), so the likelihood ratios are exact and the fast
    two-state Viterbi, filter and smoother apply.

    Args:
        body_emissions: (2, 10) P(body state | mood); default ``thesis.EMISSIONS``.
        face_emissions: (2, 3 * K) P(face symbol | mood); default :data:`FUSION_FACE_EMISSIONS` (K = 1).
        body_weight: Exponent of the body likelihood, in [0, 1].
        face_weight: Exponent of the face likelihood, in [0, 1].
        switch_prob: Mood switch probability per step, in (0, 0.5].
        start: (2,) start distribution; default ``thesis.START_PROB``.
        tie_tol: Viterbi tie tolerance (see the module docstring).
        confidence_bins: Edges in (0, 1) splitting the top-class confidence into K bins, so that the face
            symbol is (group, bin) (:func:`face_symbols`) and ``face_emissions`` is (2, 3 * K), columns
            ``group * K + bin``; it must then be given (e.g. by :meth:`fit`). None or () = groups only.

    Attributes:
        body_emissions_: (2, 10) body table (rows normalised).
        face_emissions_: (2, 3 * K) face table (rows normalised; K = 1 without confidence bins).
        confidence_bins: The edges, a tuple (empty: groups only).
        n_face_symbols: 3 * K.
        startprob_: (2,) start distribution.
        transmat_: (2, 2) the constant transition matrix.
        fit_info_: None, or (models made by :meth:`fit`) the counted weights and switch probability and,
            with ``calibrate``, the filtered log-likelihood before and after the calibration.
    """

    n_components = 2

    def __init__(
        self,
        body_emissions: ArrayLike | None = None,
        face_emissions: ArrayLike | None = None,
        *,
        body_weight: float = FUSION_BODY_WEIGHT,
        face_weight: float = FUSION_FACE_WEIGHT,
        switch_prob: float = FUSION_SWITCH_PROB,
        start: ArrayLike | None = None,
        tie_tol: float = _TIE_TOL,
        confidence_bins: Any = None,
    ) -> None:
        self.confidence_bins = _check_confidence_bins(confidence_bins)
        nf = N_FACE_SYMBOLS * (len(self.confidence_bins) + 1)
        self.n_face_symbols = nf
        if face_emissions is None and self.confidence_bins:
            raise MalformedInputError(
                f"confidence_bins {self.confidence_bins} need face_emissions of shape (2, {nf}) "
                "(e.g. from fit)"
            )
        body = _check_emissions(thesis.EMISSIONS if body_emissions is None else body_emissions)
        face = _check_emissions(FUSION_FACE_EMISSIONS if face_emissions is None else face_emissions)
        if body.shape != (2, len(thesis.BODY_STATES)):
            raise MalformedInputError(f"body_emissions must have shape (2, 10), got {body.shape}")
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
        self.startprob_ = _check_prob_vector("start", thesis.START_PROB if start is None else start, 2)
        for arr in (self.body_emissions_, self.face_emissions_, self.transmat_, self.startprob_):
            arr.setflags(write=False)
        # Joint symbol b * (nf + 1) + f with b in 0..10 (10 = no body state) and f in 0..nf (nf = no face).
        pb = np.concatenate([np.maximum(body, PROB_FLOOR) ** self.body_weight, np.ones((2, 1))], axis=1)
        pf = np.concatenate([np.maximum(face, PROB_FLOOR) ** self.face_weight, np.ones((2, 1))], axis=1)
        joint = (pb[:, :, None] * pf[:, None, :]).reshape(2, -1)
        scale = 1.0 / joint.sum(axis=1).max()
        # Scaled by one constant; the never-observed last symbol makes the rows sum to 1 (ratios exact).
        table = np.concatenate([joint * scale, 1.0 - joint.sum(axis=1, keepdims=True) * scale], axis=1)
        self._hmm = DiscreteHMM(self.startprob_, table, self.transmat_, tie_tol=tie_tol)
        self._log_lik = np.log(joint)  # (2, 11 * (nf + 1)) per-step log-likelihoods (unscaled)
        self.fit_info_: dict[str, Any] | None = None  # set by fit

    @classmethod
    def fit(
        cls,
        obs: list[ArrayLike],
        face: list[ArrayLike],
        moods: list[ArrayLike],
        *,
        body_emissions: ArrayLike | None = None,
        smoothing: float = 1.0,
        calibrate: bool = False,
        calibrate_switch: bool = False,
        confidence_bins: Any = None,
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
            obs: Per recording, body states (N,) ints 0..9 or ``MISSING``.
            face: Per recording, FER scores (N, 7) (all-zero rows: no face).
            moods: Per recording, the true mood per step (N,), 0 / 1.
            body_emissions: Body table to keep; default the thesis rows (the generator follows them).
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
        bins = _check_confidence_bins(confidence_bins)
        nf = N_FACE_SYMBOLS * (len(bins) + 1)
        kwargs = {**kwargs, "confidence_bins": bins}
        counts = np.full((2, nf), float(smoothing))
        body_syms, face_syms = [], []
        n_switch = n_pairs = 0
        for i, (o, f, m) in enumerate(zip(obs, face, moods, strict=True)):
            o = _as_obs(np.asarray(o), len(thesis.BODY_STATES))
            o = np.where(o == len(thesis.BODY_STATES), MISSING, o)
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
        face_table = counts / counts.sum(axis=1, keepdims=True)
        counted = {
            "body_weight": min(1.0, 1.0 / _mean_run_length(body_syms)),
            "face_weight": min(1.0, 1.0 / _mean_run_length(face_syms)),
            "switch_prob": switch,
        }
        model = cls(body_emissions, face_table, **counted, **kwargs)
        info: dict[str, Any] = {"counted": dict(counted), "calibrated": False}
        if calibrate:
            # Joint symbols once; recordings padded at the end with "no body, no face" (the filter is
            # causal, so padding changes no real step) and left out of the sum by the weights.
            n_max = max(s.size for s in body_syms)
            none = len(thesis.BODY_STATES) * (nf + 1) + nf
            sym = np.full((len(body_syms), n_max), none, dtype=np.intp)
            true = np.zeros((len(body_syms), n_max), dtype=np.intp)
            valid = np.zeros((len(body_syms), n_max), dtype=bool)
            for i, (o, g, m) in enumerate(zip(body_syms, face_syms, moods, strict=True)):
                b = np.where(o == MISSING, len(thesis.BODY_STATES), o)
                sym[i, : o.size] = b * (nf + 1) + np.where(g == MISSING, nf, g)
                true[i, : o.size] = np.asarray(m)
                valid[i, : o.size] = True
            names = ["body_weight", "face_weight"] + (["switch_prob"] if calibrate_switch else [])
            bounds = {"body_weight": (1e-4, 1.0), "face_weight": (1e-4, 1.0), "switch_prob": (1e-4, 0.5)}
            params = dict(counted)

            def objective(values: dict[str, float]) -> float:
                h = cls(body_emissions, face_table, **values, **kwargs)
                return h._filtered_log_lik(sym, true, valid)

            info["log_lik_counted"] = best = objective(params)
            for _sweep in range(_CALIB_SWEEPS):
                moved = 0.0
                for name in names:
                    lo, hi = bounds[name]
                    x0 = math.log(params[name])

                    def f(x: float, name: str = name) -> float:
                        return objective({**params, name: min(max(math.exp(x), lo), hi)})

                    x, fx = _golden_max(f, math.log(lo), math.log(hi), _CALIB_XTOL)
                    if fx > best:  # a line search never makes the objective worse
                        params[name] = min(max(math.exp(x), lo), hi)
                        best = fx
                        moved = max(moved, abs(x - x0))
                if moved <= _CALIB_XTOL:
                    break
            model = cls(body_emissions, face_table, **params, **kwargs)
            info.update(calibrated=True, log_lik=best, sweeps=_sweep + 1)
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
            obs: Per recording, body states (N,) ints 0..9 or ``MISSING``.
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
            obs: Body states (N,) or (B, N), ints 0..9, ``MISSING`` or masked.
            face: FER scores (..., N, 7) or None (no face at any step).
        """
        o = _as_obs(obs, len(thesis.BODY_STATES))  # MISSING -> 10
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
    ) -> tuple[Any, NDArray[np.int8]]:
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
    ) -> Any:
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

    def step(self, obs: int, face: ArrayLike | None = None) -> float:
        """Absorb one 100 ms step.

        Args:
            obs: Body state 0..9, or ``MISSING``.
            face: FER scores (7,) of this step's face, or None (no face).

        Returns:
            P(positive | everything so far).
        """
        f = None if face is None else np.asarray(face, dtype=np.float64).reshape(1, -1)
        sym = int(self.hmm.symbols(np.asarray([obs]), f)[0])
        self.p_positive = float(self._filter.step(sym)[0])
        return self.p_positive
