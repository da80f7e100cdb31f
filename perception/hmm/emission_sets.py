"""Named body emission tables P(body symbol | mood) for the mood models, with their provenance.

``"thesis"`` is the thesis' Eq. 3-8 table; ``"bandai_fitted"`` is the same table of body states counted on the
training split of real acted-emotion motion capture; ``"net_odds"`` turns the body-mood network's binned
P(positive) into a table (docs/body_mood_real.md).
"""

from __future__ import annotations

import datetime
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

import seamless_assets
from perception import thesis
from perception.errors import MalformedInputError
from perception.hmm.validate import check_emissions
from perception.io import read_json_object, write_text

__all__ = [
    "EMISSION_SETS",
    "EmissionSet",
    "count_states",
    "emission_set",
    "fit_emissions",
    "net_odds_table",
    "read_emission_set",
    "resolve_emissions",
    "write_emission_set",
]

_N_STATES = len(thesis.BODY_STATES)
_N_MOODS = len(thesis.MOODS)
_FILES = {"bandai_fitted": "body_emissions_bandai.json"}  # shipped tables (assets/weights)
EMISSION_SETS: tuple[str, ...] = ("thesis", "bandai_fitted", "net_odds")
_MAX_BYTES = 1 << 20  # an emission-set file is a few kB


@dataclass(frozen=True)
class EmissionSet:
    """A named (2, S) body emission table, rows positive / negative, columns the S body symbols.

    Attributes:
        name: The set's name.
        table: (2, S) read-only, rows normalised (S = ``len(thesis.BODY_STATES)``).
        provenance: Where the table comes from (source, split, date, command, counts, smoothing ...).
    """

    name: str
    table: NDArray[np.float64]
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = check_emissions(self.table)
        if t.shape != (_N_MOODS, _N_STATES):
            raise MalformedInputError(
                f"emission set {self.name!r}: table must be ({_N_MOODS}, {_N_STATES}), got {t.shape}"
            )
        t.setflags(write=False)
        object.__setattr__(self, "table", t)


def count_states(labels: list[ArrayLike], moods: list[int], n_moods: int = _N_MOODS) -> NDArray[np.float64]:
    """Counts ``[mood, state]`` of the valid body states (0 .. S-1) of labelled clips; invalid (< 0) skipped.

    Args:
        labels: Per clip, body-state labels (N,) ints in -1 .. S-1.
        moods: Per clip, its mood index (0 .. n_moods-1).
        n_moods: Number of rows.

    Returns:
        (n_moods, S) float counts.
    """
    if len(labels) != len(moods):
        raise MalformedInputError(f"count_states: {len(labels)} clips of labels but {len(moods)} moods")
    counts = np.zeros((n_moods, _N_STATES))
    for i, (lab, m) in enumerate(zip(labels, moods, strict=True)):
        a = np.asarray(lab)
        if a.ndim != 1 or not np.issubdtype(a.dtype, np.integer) or (a >= _N_STATES).any():
            raise MalformedInputError(
                f"count_states: clip {i}: labels must be (N,) ints in -1..{_N_STATES - 1}"
            )
        if not (isinstance(m, (int, np.integer)) and 0 <= m < n_moods):
            raise MalformedInputError(f"count_states: clip {i}: mood {m!r} is not in 0..{n_moods - 1}")
        counts[m] += np.bincount(a[a >= 0], minlength=_N_STATES)
    return counts


def fit_emissions(counts: ArrayLike, smoothing: float = 1.0) -> NDArray[np.float64]:
    """Emission table from counts with additive (Laplace) smoothing: ``(c + s) / (sum_row + S s)``.

    Args:
        counts: (K, S) non-negative counts, S = ``len(thesis.BODY_STATES)``.
        smoothing: Pseudo-count added to every cell, >= 0 (a row of zeros needs > 0).

    Returns:
        (K, S) rows summing to 1.
    """
    c = np.asarray(counts, dtype=np.float64)
    if c.ndim != 2 or c.shape[1] != _N_STATES:
        raise MalformedInputError(f"fit_emissions: counts must be (K, {_N_STATES}), got {c.shape}")
    if not np.isfinite(c).all() or (c < 0).any():
        raise MalformedInputError("fit_emissions: counts must be finite and non-negative")
    if not (np.isfinite(smoothing) and smoothing >= 0):
        raise MalformedInputError(f"fit_emissions: smoothing must be >= 0, got {smoothing!r}")
    s = c + float(smoothing)
    if (s.sum(axis=1) <= 0).any():
        raise MalformedInputError("fit_emissions: a row has no counts; use smoothing > 0")
    return s / s.sum(axis=1, keepdims=True)


def net_odds_table(n_bins: int = _N_STATES) -> NDArray[np.float64]:
    """Table over ``n_bins`` equal bins of a classifier's P(positive) whose likelihood ratio is its odds.

    Row positive is ``c_b / sum(c)``, row negative ``(1 - c_b) / sum(1 - c)`` with ``c_b`` the bin centres;
    the bins are symmetric about 0.5, so both sums are ``n_bins / 2`` and the ratio of the rows in bin ``b``
    is exactly ``c_b / (1 - c_b)``: a calibrated P(positive) becomes the same evidence in the HMM.
    """
    c = (np.arange(n_bins) + 0.5) / n_bins
    return np.stack([c, 1.0 - c]) / (n_bins / 2.0)


def read_emission_set(path: str | Path, name: str | None = None) -> EmissionSet:
    """Read an emission-set JSON file (``{"name", "table", "provenance"}``).

    Raises:
        MalformedInputError: Missing or non-regular file, too large, not JSON, or a bad field (named).
    """
    p = Path(path)
    d = read_json_object(p, what="emission set", max_bytes=_MAX_BYTES)
    for key, kind in (("name", str), ("table", list), ("provenance", dict)):
        if not isinstance(d.get(key), kind):
            raise MalformedInputError(f"{p}: field {key!r} missing or not a {kind.__name__}")
    try:
        table = np.asarray(d["table"], dtype=np.float64)
    except (TypeError, ValueError):
        raise MalformedInputError(
            f"{p}: field 'table' is not a ({_N_MOODS}, {_N_STATES}) table of numbers"
        ) from None
    try:
        return EmissionSet(name or d["name"], table, d["provenance"])
    except MalformedInputError as exc:
        raise MalformedInputError(f"{p}: {exc}") from None


def write_emission_set(path: str | Path, es: EmissionSet) -> Path:
    """Write ``es`` as JSON (atomically)."""
    d = {"name": es.name, "table": es.table.tolist(), "provenance": es.provenance}
    return write_text(path, json.dumps(d, indent=1) + "\n")


def emission_set(name: str = "thesis") -> EmissionSet:
    """A named body emission table: ``"thesis"`` (Eq. 3-8), ``"bandai_fitted"``, ``"net_odds"``.

    The mood models take the name directly (``MoodHMM(emissions="bandai_fitted")``,
    ``MoodFusionHMM(body_emissions="net_odds")``); the set also carries the table's provenance.

    Raises:
        MalformedInputError: Unknown name (the message lists the valid ones).
    """
    if name == "thesis":
        return EmissionSet("thesis", thesis.EMISSIONS, {
            "source": "J. Inthiam, 'Mood perception model for social robot based on human facial and bodily "
            "expression', Eq. 3-8 (printed rows normalised)",
        })  # fmt: skip
    if name == "net_odds":
        return EmissionSet("net_odds", net_odds_table(), {
            "source": f"constructed: symbols are {_N_STATES} equal bins of the body-mood network's "
            "P(positive); the row ratio in each bin is the odds at the bin centre",
            "date": datetime.date(2026, 12, 22).isoformat(),
        })  # fmt: skip
    if name in _FILES:
        return read_emission_set(seamless_assets.path("weights", _FILES[name]), name)
    raise MalformedInputError(f"unknown emission set {name!r}; valid: {', '.join(EMISSION_SETS)}")


def resolve_emissions(emissions: ArrayLike | str | None) -> ArrayLike:
    """The body emission table a mood model was given: a name of :data:`EMISSION_SETS`, a table, or None.

    Args:
        emissions: A set's name (its :func:`emission_set` table), an array (returned as it is, checked by
            the model), or None (the thesis' ``thesis.EMISSIONS``).

    Raises:
        MalformedInputError: Unknown name (the message lists the valid ones).
    """
    if emissions is None:
        return thesis.EMISSIONS
    if isinstance(emissions, str):
        return emission_set(emissions).table
    return emissions
