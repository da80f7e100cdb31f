"""The guessing game's rules: its config, the codes of its actions and observations, and the scoreboard."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from envs.errors import EnvError
from envs.person import BOXES
from perception.thesis import BODY_STATES, MOODS, STATE_PERIOD

__all__ = ["ACTION_A", "ACTION_B", "ACTION_RELEASE", "HOVER_A", "HOVER_B", "HOVER_NONE", "NO_MOOD", "NO_STATE",
           "GameConfig", "GameSnapshot", "Scoreboard"]

# Observation body-state and mood codes for "nothing decoded yet": one past the last state / mood.
NO_STATE = len(BODY_STATES)
NO_MOOD = len(MOODS)
HOVER_A, HOVER_B, HOVER_NONE = 0, 1, 2
ACTION_A, ACTION_B, ACTION_RELEASE = 0, 1, 2


@dataclass(frozen=True)
class GameConfig:
    """Rules and timing of the game (the thesis fixes only the 80-point threshold).

    Attributes:
        decision_period: Game time per ``step`` [s] (a multiple of the 100 ms perception step).
        points_per_step: Score change per 100 ms of decoded mood over a box (+ positive, - negative).
        threshold: Score at which the thesis' robot drops the ball (80 points, thesis 4.2.2).
        settle_time: The hand counts as over a box only after resting there this long [s], so that a
            mood still meant for the previous box is not credited to this one.
        hover_clearance: Height of the ball's bottom above the box rim while hovering [m].
        time_cost: Reward per second of game time (negative: a small cost).
        max_game_time: Truncation time [s] (the registered ``max_episode_steps`` matches the default).
        settle_ball_time: After a release, the ball counts as at rest after this long below 2 cm/s [s].
        scoring: ``"hovered"``: a decoded mood changes only the score of the box the hand is over (the thesis'
            words, 4.2.2); ``"zero_sum"``: it also changes the other box's score by the opposite amount, reading
            "the person does not want this box" as "the person wants the other one" in a two-box game.
        physics_timestep: Physics and servo-loop period [s]. 2 ms (500 Hz) instead of the twin's 1 ms doubles
            the game's speed; the servos are continuous-time PIDs and their 30 deg step responses agree within
            1 % at both rates (README), and the grasp and the drops behave the same.
    """

    decision_period: float = 0.5
    points_per_step: float = 2.0
    threshold: float = 80.0
    settle_time: float = 2.5
    hover_clearance: float = 0.09
    time_cost: float = 0.01
    max_game_time: float = 120.0
    settle_ball_time: float = 0.3
    scoring: str = "zero_sum"
    physics_timestep: float = 0.002

    def __post_init__(self) -> None:
        if not (math.isfinite(self.physics_timestep) and 0.0 < self.physics_timestep <= 0.005):
            raise EnvError(f"GameConfig.physics_timestep must be in (0, 0.005] s, got {self.physics_timestep}")
        if self.scoring not in ("hovered", "zero_sum"):
            raise EnvError(f"GameConfig.scoring must be 'hovered' or 'zero_sum', got {self.scoring!r}")
        n = self.decision_period / STATE_PERIOD
        if not (n >= 1 and abs(n - round(n)) < 1e-9):
            raise EnvError(f"GameConfig.decision_period must be a positive multiple of {STATE_PERIOD} s, "
                           f"got {self.decision_period}")
        for name in ("points_per_step", "threshold", "hover_clearance", "max_game_time", "settle_ball_time"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise EnvError(f"GameConfig.{name} must be positive, got {v}")
        for name in ("time_cost", "settle_time"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise EnvError(f"GameConfig.{name} must be >= 0, got {v}")

    @property
    def ticks_per_step(self) -> int:
        """100 ms perception ticks per ``step``."""
        return round(self.decision_period / STATE_PERIOD)


@dataclass(frozen=True)
class GameSnapshot:
    """What a running game shows now, truth included (``GuessingGameEnv.snapshot()``; recorders read this).

    Attributes:
        game_time: Game time since the reset [s].
        p_positive: Latest filtered P(positive mood) from the HMM (0.5 before the first decided step).
        body_state: Latest body state, an index of ``BODY_STATES`` (Table 3-10), ``NO_STATE`` before the first.
        scores: The points of box A and box B (a copy).
        decision_time: Game time of the release [s]; None before it.
        outcome: ``"A"``, ``"B"``, ``"missed"`` once the ball has come to rest, else None.
        preferred_box: The person's hidden preference.
        true_mood: The person's hidden mood now (0 positive, 1 negative).
    """

    game_time: float
    p_positive: float
    body_state: int
    scores: dict[str, float]
    decision_time: float | None
    outcome: str | None
    preferred_box: str
    true_mood: int


class Scoreboard:
    """The thesis' points per box (4.2.2), the settling rule, and the latest decoded mood and body state.

    Each 100 ms tick logs the box the hand was settled over (held still above it for ``settle_time``); each
    decided perception step is credited to the box of *its* tick, not to where the hand is when the decision
    arrives.

    Args:
        config: The game's rules.
    """

    def __init__(self, config: GameConfig) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        """A new game: zero scores, nothing decoded, the hand over no box."""
        self.scores = {b: 0.0 for b in BOXES}
        self.p_positive = 0.5
        self.mood = NO_MOOD
        self.body_state = NO_STATE
        self.settled_over: str | None = None
        self.settled_since = 0.0
        self._over_log: list[str | None] = []  # box the hand was settled over, per 100 ms tick

    def log_tick(self, over: str | None, now: float) -> None:
        """After a tick: ``over`` is the box the held ball rests above now (None: none, or moving)."""
        if over != self.settled_over:
            self.settled_over, self.settled_since = over, now
        scored = over if over is not None and now - self.settled_since >= self.config.settle_time else None
        self._over_log.append(scored)

    def dwell(self, now: float) -> float:
        """Time the hand has been settled over the current box [s] (0 over none)."""
        return now - self.settled_since if self.settled_over is not None else 0.0

    def credit(self, est: Any, first: int) -> None:
        """Score the steps ``first .. first + len(est) - 1`` an estimator has just decided (a ``MoodEstimate``)."""
        for k in range(len(est)):
            p = float(est.p_positive[k])
            box = self._over_log[first + k] if first + k < len(self._over_log) else None
            if box is not None:
                delta = self.config.points_per_step * (1.0 if p >= 0.5 else -1.0)
                self.scores[box] += delta
                if self.config.scoring == "zero_sum":
                    self.scores["B" if box == "A" else "A"] -= delta
            self.p_positive = p
            self.mood = 0 if p >= 0.5 else 1
            s = int(est.states[k])
            self.body_state = s if s >= 0 else NO_STATE

    def reward(self, outcome: str | None, preferred_box: str) -> tuple[float, dict[str, float]]:
        """The step's reward and its terms: +-1 for the ball's outcome, minus the time cost of the step."""
        r_time = -self.config.time_cost * self.config.decision_period
        r_outcome = 0.0
        if outcome is not None:
            r_outcome = 1.0 if outcome == preferred_box else -1.0
        return r_outcome + r_time, {"reward_outcome": r_outcome, "reward_time": r_time}
