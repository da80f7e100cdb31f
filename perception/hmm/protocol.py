"""The one interface both mood models offer, so that callers never ask which model they hold."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["MoodFilter", "MoodModel"]


@runtime_checkable
class MoodFilter(Protocol):
    """Online P(positive): one body state (and optionally one face frame) per 100 ms step.

    Attributes:
        p_positive: P(positive | everything so far) after the last step.
    """

    p_positive: float

    @property
    def n_steps(self) -> int:
        """Steps absorbed so far."""
        ...

    def reset(self) -> None:
        """Forget the history."""
        ...

    def step(self, obs: int, face: ArrayLike | None = None, transmat: ArrayLike | None = None) -> float:
        """Absorb one step.

        Args:
            obs: Body state 0 .. S-1 (S = ``len(thesis.BODY_STATES)``), or ``MISSING``.
            face: FER scores (7,) of this step's face frame, or None: no face (each model handles it).
            transmat: Transition matrix (2, 2) into this step instead of the model's own, or None.

        Returns:
            P(positive | everything so far).
        """
        ...


@runtime_checkable
class MoodModel(Protocol):
    """A two-mood HMM over body states and FER face scores (0 = positive, 1 = negative).

    Attributes:
        name: The model's name in ``MoodEstimator(model=...)``: ``"thesis"`` or ``"fusion"``.
    """

    name: str

    def filter(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """P(positive | observations up to n), (..., N).

        Args:
            obs: Body states (N,) or (B, N), ints 0 .. S-1, ``MISSING`` or masked where undecided.
            face: FER scores (..., N, 7), all-zero rows where there is no face; None: no face at all.
            transitions: Transition matrices (2, 2), (N, 2, 2) or (..., N, 2, 2) instead of the model's own.
        """
        ...

    def viterbi(
        self, obs: ArrayLike, face: ArrayLike | None = None, transitions: ArrayLike | None = None
    ) -> NDArray[np.int8]:
        """Most likely mood path (..., N) int8; arguments as :meth:`filter`."""
        ...

    def online(self) -> MoodFilter:
        """A fresh online filter over this model."""
        ...
