"""Baseline policies for ``Seamless/GuessingGame-v0``: the thesis' hover-and-score rule and a random policy.

A policy is called as ``policy(obs, info) -> action``. Policies never read ``info["preferred_box"]`` (the hidden
preference; tests enforce it): they see only what the robot perceives.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from envs.guessing_game_v0 import ACTION_A, ACTION_B, ACTION_RELEASE, HOVER_NONE

__all__ = ["POLICIES", "RandomPolicy", "ThesisPolicy", "make_policy"]


class ThesisPolicy:
    """Thesis 4.2.2: hover over box A and box B alternately, and drop the ball when a box's score reaches 80.

    The environment keeps the scores as the thesis does (+points per positive 100 ms step while the hand is over
    a box, - per negative step). The policy dwells ``dwell`` seconds over a box, then switches to the other; when
    a box reaches ``threshold`` it goes there (if it is not there already) and releases.

    Args:
        threshold: Score that triggers the drop (80 points in the thesis).
        dwell: Time over one box before switching [s] (choice; the thesis does not say).
        first_box: Box to visit first (0 = A, 1 = B).
    """

    def __init__(self, threshold: float = 80.0, dwell: float = 6.0, first_box: int = ACTION_A) -> None:
        if not threshold > 0 or not dwell > 0 or first_box not in (ACTION_A, ACTION_B):
            raise ValueError("threshold and dwell must be positive, first_box 0 (A) or 1 (B)")
        self.threshold, self.dwell, self.first_box = float(threshold), float(dwell), int(first_box)
        self.reset()

    def reset(self) -> None:
        """Forget the episode (called automatically when the game clock goes back)."""
        self._goal = self.first_box
        self._last_time = -1.0

    def __call__(self, obs: Mapping[str, Any], info: Mapping[str, Any] | None = None) -> int:
        t = float(np.asarray(obs["time"]).reshape(-1)[0])
        if t < self._last_time:
            self.reset()
        self._last_time = t
        scores = np.asarray(obs["scores"], dtype=float).reshape(-1)
        hover = int(obs["hover"])
        best = int(np.argmax(scores))
        if scores[best] >= self.threshold:
            if hover == best:
                return ACTION_RELEASE
            self._goal = best
            return best
        if hover != HOVER_NONE and hover == self._goal and float(np.asarray(obs["dwell"]).reshape(-1)[0]) >= self.dwell:
            self._goal = 1 - hover
        return self._goal


class RandomPolicy:
    """Uniformly random boxes, releasing with probability ``p_release`` per step.

    Args:
        rng: Random source (seeded for reproducible rollouts).
        p_release: Probability of releasing at each step.
    """

    def __init__(self, rng: np.random.Generator | None = None, p_release: float = 0.05) -> None:
        if not 0.0 <= p_release <= 1.0:
            raise ValueError(f"p_release must be in [0, 1], got {p_release}")
        self.rng = rng if rng is not None else np.random.default_rng()
        self.p_release = float(p_release)

    def reset(self) -> None:
        """Nothing to forget."""

    def __call__(self, obs: Mapping[str, Any], info: Mapping[str, Any] | None = None) -> int:
        if self.rng.random() < self.p_release:
            return ACTION_RELEASE
        return int(self.rng.integers(2))


POLICIES = {"thesis": ThesisPolicy, "random": RandomPolicy}


def make_policy(name: str, seed: int | None = None, **kwargs: Any):
    """Build a policy by name (``thesis`` or ``random``); ``seed`` seeds the random one."""
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; valid: {', '.join(POLICIES)}")
    if name == "random":
        kwargs.setdefault("rng", np.random.default_rng(seed))
    return POLICIES[name](**kwargs)
