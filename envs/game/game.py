"""One guessing game on a twin, tick by tick: the arm, the ball, the scoreboard and the robot's senses."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

from envs.game.arm import Arm
from envs.game.ball import Ball
from envs.game.rules import GameConfig, GameSnapshot, Scoreboard
from envs.game.senses import Senses
from envs.person import GamePerson, GamePersonTraits
from seamless_sim import motions
from seamless_sim.twin import Twin

__all__ = ["Game"]


class Game:
    """The state and rules of one game, stepped in the phases the envs (and the vector env) run.

    A step: an action (``arm.move_to``, :meth:`release`, ``arm.hold``), then per 100 ms tick the arm's
    :meth:`Arm.tick_controls` -> physics -> :meth:`tick_react` (until the ball has an outcome), then
    :meth:`perceive` (or the senses' ``take_chunk``, a batched push and :meth:`score_steps`) and
    :meth:`finish_step`. Stepping many games' physics in one call with the same phases gives each game the
    episode it has alone.

    Args:
        twin: The game's twin.
        config: The rules.
        senses: The person and the robot's mood estimator.
    """

    def __init__(self, twin: Twin, config: GameConfig, senses: Senses) -> None:
        self.twin, self.config, self.senses = twin, config, senses
        self.arm = Arm(twin, config.hover_clearance)
        self.ball = Ball(twin, config.settle_ball_time)
        self.board = Scoreboard(config)
        self.voice: Any = None
        self.t0 = 0.0  # twin time at the start of the game [s]
        self.n_steps = 0
        self.ended = False
        self._gripped_state: np.ndarray | None = None

    @property
    def person(self) -> GamePerson | None:
        """The person of this game (None before the first reset)."""
        return self.senses.person

    @property
    def outcome(self) -> str | None:
        """``"A"``, ``"B"`` or ``"missed"`` once the dropped ball has come to rest, else None."""
        return self.ball.outcome

    @property
    def time(self) -> float:
        """Game time since the reset [s]."""
        return self.twin.time - self.t0

    def reset(self, rng: np.random.Generator, preferred_box: str, traits: GamePersonTraits, start: str) -> None:
        """A new game with a new person; ``start`` ``"gripped"`` (ball in the hand) or ``"take_this"``."""
        from seamless_sim.voice import VoiceInterface

        self.senses.reset(rng, preferred_box, traits)
        self.voice = VoiceInterface(self.twin)
        if start == "gripped":
            self.twin.set_state(self._gripped())
            self.voice.state = "holding"
        else:  # the episode includes the hand-over: "Hello", "Take this" from the home pose
            self.twin.reset()
            for utterance in ("Hello", "Take this"):
                self.voice.hear(utterance)
        self.arm.reset()
        self.ball.reset()
        self.board.reset()
        self.t0 = self.twin.time
        self.n_steps = 0
        self.ended = False

    def _gripped(self) -> np.ndarray:
        """The physics state with the ball gripped at the start pose (computed once, then reused)."""
        if self._gripped_state is None:
            self._gripped_state = motions.gripped_state(self.config.hover_clearance, self.config.physics_timestep)
        return self._gripped_state

    def release(self) -> None:
        """Open the gripper now."""
        self.ball.release()
        self.arm.open_hand()

    def tick_react(self, *, render_now: bool = False) -> None:
        """After a tick's physics: settling over a box, the person's reaction, the ball's outcome."""
        self.board.log_tick(self.ball.resting_over(), self.twin.time)
        self.senses.react(self.ball.over_box() if self.ball.released_at is None else None, render_now=render_now)
        self.ball.check()

    def perceive(self) -> None:
        """Feed the person's streams of the step to the mood estimator and score its decided steps."""
        decided = self.senses.perceive()
        if decided is not None:
            self.board.credit(*decided)

    def score_steps(self, est: Any) -> None:
        """Score the steps the estimator has just decided (``est``: the ``MoodEstimate`` of its push)."""
        self.board.credit(est, self.senses.estimator.n_steps - len(est))

    def finish_step(self) -> tuple[float, bool, bool, dict[str, float]]:
        """After a step's ticks: ``(reward, terminated, truncated, reward terms)``; the game ends with either."""
        self.n_steps += 1
        reward, terms = self.board.reward(self.outcome, self.person.preferred_box)
        terminated = self.outcome is not None
        # The registered TimeLimit gives the same step count for the default config; this honours any config.
        truncated = not terminated and self.twin.time - self.t0 >= self.config.max_game_time - 1e-6
        self.ended = terminated or truncated
        return reward, terminated, truncated, terms

    def _game_time(self, t: float | None) -> float | None:
        return None if t is None else t - self.t0

    def info(self) -> dict[str, Any]:
        """The env's ``info``: truth (preference, mood, traits), outcome, release time and scores."""
        p = self.person
        return {
            "preferred_box": p.preferred_box if p else None,
            "outcome": self.outcome,
            "decision_time": self._game_time(self.ball.released_at),
            "true_mood": p.mood if p else None,
            "scores": dict(self.board.scores),
            "traits": {f.name: float(getattr(p.traits, f.name)) for f in fields(p.traits)} if p else {},
        }

    def snapshot(self) -> GameSnapshot:
        """The game's state now, truth included (a frozen copy)."""
        b, p = self.board, self.person
        return GameSnapshot(game_time=self.time, p_positive=b.p_positive, body_state=b.body_state,
                            scores=dict(b.scores), decision_time=self._game_time(self.ball.released_at),
                            outcome=self.outcome, preferred_box=p.preferred_box, true_mood=p.mood)  # fmt: skip

    def command(self, utterance: str) -> Any:
        """A voice command: carried out before the first step and after the end, declined while playing."""
        from seamless_sim.voice import Reply

        if self.n_steps > 0 and self.outcome is None:
            return Reply("I am playing the guessing game; let me finish first.", None, False)
        return self.voice.hear(utterance)
