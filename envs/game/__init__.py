"""The parts the guessing-game envs are built from: rules and scoring, the arm, the ball, the robot's senses.

``envs.guessing_game_v0`` (and the joint-target and vector envs) compose them; each part is one concept.
"""

from envs.game.arm import Arm, Trajectory
from envs.game.ball import Ball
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

__all__ = ["ACTION_A", "ACTION_B", "ACTION_RELEASE", "BONES", "HOVER_A", "HOVER_B", "HOVER_NONE", "NO_MOOD",
           "NO_STATE", "Arm", "Ball", "GameConfig", "GameSnapshot", "Scoreboard", "Senses", "Trajectory"]
