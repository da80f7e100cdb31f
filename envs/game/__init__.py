"""The parts the guessing-game envs are built from: rules and scoring, the arm, the ball, the robot's senses.

:class:`Game` composes them into one game stepped tick by tick; ``envs.guessing_game_v0`` (and the
joint-target and vector envs) wrap it in Gymnasium's API; :class:`GameView` renders it.
"""

from envs.game.arm import Arm, Trajectory
from envs.game.ball import Ball
from envs.game.game import Game
from envs.game.rules import (
    ACTION_A,
    ACTION_B,
    ACTION_RELEASE,
    HOVER_A,
    HOVER_B,
    HOVER_NONE,
    NO_MOOD,
    NO_STATE,
    GameConfig,
    GameSnapshot,
    Scoreboard,
)
from envs.game.senses import BONES, Senses
from envs.game.view import GameView, person_in_world

__all__ = [
    "ACTION_A",
    "ACTION_B",
    "ACTION_RELEASE",
    "BONES",
    "HOVER_A",
    "HOVER_B",
    "HOVER_NONE",
    "NO_MOOD",
    "NO_STATE",
    "Arm",
    "Ball",
    "Game",
    "GameConfig",
    "GameSnapshot",
    "GameView",
    "Scoreboard",
    "Senses",
    "Trajectory",
    "person_in_world",
]
