"""Input validation shared by the HMMs: probability vectors, stochastic matrices, symbols, face scores."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from perception import thesis
from perception.errors import MalformedInputError

__all__ = [
    "MISSING",
    "PROB_FLOOR",
    "ROW_SUM_TOL",
    "as_obs",
    "check_emissions",
    "check_face",
    "check_prob_vector",
    "check_stochastic",
]

MISSING = -1  # observation symbol for "no decision at this step" (emission probability 1 in every state)
PROB_FLOOR = 1e-12  # every probability is raised to at least this before taking logs
ROW_SUM_TOL = 1e-6  # rows of a stochastic matrix must sum to 1 within this


def first_bad(mask: NDArray[np.bool_]) -> tuple[int, ...]:
    return tuple(int(i) for i in np.argwhere(mask)[0])


def fmt_index(idx: tuple[int, ...]) -> str:
    return "[" + ", ".join(str(i) for i in idx) + "]"


def check_prob_vector(name: str, p: ArrayLike, size: int | None = None) -> NDArray[np.float64]:
    """Validate a non-negative finite vector with positive sum; returns it normalised to sum 1."""
    arr = np.asarray(p, dtype=np.float64)
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        want = f"({size},)" if size is not None else "(K,)"
        raise MalformedInputError(f"{name} must have shape {want}, got {arr.shape}")
    bad = ~np.isfinite(arr) | (arr < 0)
    if bad.any():
        i = first_bad(bad)
        raise MalformedInputError(
            f"{name}{fmt_index(i)} = {arr[i]} is not a finite non-negative probability"
        )
    total = arr.sum()
    if total <= 0:
        raise MalformedInputError(f"{name} sums to 0; it must hold at least one positive probability")
    return arr / total


def check_emissions(emissions: ArrayLike) -> NDArray[np.float64]:
    """Validate a (K, M) emission table of non-negative finite entries; returns it with rows normalised."""
    arr = np.asarray(emissions, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise MalformedInputError(f"emissions must have shape (n_states, n_symbols), got {arr.shape}")
    bad = ~np.isfinite(arr) | (arr < 0)
    if bad.any():
        i = first_bad(bad)
        raise MalformedInputError(
            f"emissions{fmt_index(i)} = {arr[i]} is not a finite non-negative probability"
        )
    sums = arr.sum(axis=1, keepdims=True)
    if (sums <= 0).any():
        row = int(np.argmax(sums[:, 0] <= 0))
        raise MalformedInputError(f"emissions row {row} sums to 0")
    return arr / sums


def check_stochastic(name: str, arr: NDArray[np.float64], n_states: int) -> None:
    """Raise unless ``arr`` (..., K, K) holds finite probabilities whose rows sum to 1."""
    if arr.ndim < 2 or arr.shape[-2:] != (n_states, n_states):
        raise MalformedInputError(
            f"{name} must have shape ({n_states}, {n_states}), (N, {n_states}, {n_states}) or "
            f"(..., N, {n_states}, {n_states}), got {arr.shape}"
        )
    bad = ~np.isfinite(arr) | (arr < 0) | (arr > 1 + ROW_SUM_TOL)
    if bad.any():
        i = first_bad(bad)
        raise MalformedInputError(f"{name}{fmt_index(i)} = {arr[i]} is not a probability in [0, 1]")
    err = np.abs(arr.sum(axis=-1) - 1.0)
    if (err > ROW_SUM_TOL).any():
        i = first_bad(err > ROW_SUM_TOL)
        raise MalformedInputError(
            f"{name}{fmt_index(i)} row sums to {arr[i].sum():.9g}, not 1 (each row is a distribution)"
        )


def as_obs(obs: ArrayLike, n_symbols: int) -> NDArray[np.intp]:
    """Validate observations.

    Returns an intp array where masked entries and ``MISSING`` become ``n_symbols`` (the index of the
    "no evidence" column of the extended emission tables).
    """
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
            i = first_bad(bad)
            raise MalformedInputError(f"obs{fmt_index(i)} = {data[i]} is not an integer symbol")
        data = check
    out = data.astype(np.intp, copy=True)
    if mask is not None:
        out[mask] = MISSING
    lo, hi = (int(out.min()), int(out.max())) if out.size else (0, 0)
    if lo < MISSING or hi >= n_symbols:
        bad = (out < MISSING) | (out >= n_symbols)
        i = first_bad(bad)
        raise MalformedInputError(
            f"obs{fmt_index(i)} = {out[i]} is out of range: symbols are 0..{n_symbols - 1}, "
            f"or {MISSING} for a missing observation"
        )
    if lo == MISSING:
        out[out == MISSING] = n_symbols
    return out


def check_face(face: ArrayLike, n_classes: int = len(thesis.FER_CLASSES)) -> NDArray[np.float64]:
    """Validate FER scores (..., N, 7): finite probabilities whose rows sum to at most 1 (0 = no face)."""
    arr = np.asarray(face, dtype=np.float64)
    if arr.ndim < 2 or arr.shape[-1] != n_classes:
        raise MalformedInputError(
            f"face must have shape (N, {n_classes}) or (..., N, {n_classes}) (FER scores per step), "
            f"got {arr.shape}"
        )
    bad = ~np.isfinite(arr)
    if bad.any():
        i = first_bad(bad)
        raise MalformedInputError(f"face{fmt_index(i)} is {arr[i]}: face scores must be finite (no NaN)")
    bad = (arr < 0) | (arr > 1 + 1e-6)
    if bad.any():
        i = first_bad(bad)
        raise MalformedInputError(f"face{fmt_index(i)} = {arr[i]} is not a probability in [0, 1]")
    sums = arr.sum(axis=-1)
    bad = sums > 1 + 1e-3
    if bad.any():
        i = first_bad(bad)
        raise MalformedInputError(
            f"face{fmt_index(i)} sums to {sums[i]:.6g}: rows must be class probabilities (softmax), "
            "or all zero for 'no face'"
        )
    return arr
