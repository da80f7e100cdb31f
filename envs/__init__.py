"""Gymnasium environments of seamless-sim, registered on import.

``import envs`` registers

* ``Seamless/GuessingGame-v0``: the thesis' guessing game, ``Discrete(3)`` actions (box A, box B, release);
* ``Seamless/GuessingGameJoint-v0``: the same game with continuous joint-target actions, for RL.
"""

from gymnasium.envs.registration import register, registry

from envs.guessing_game_joint_v0 import GuessingGameJointEnv
from envs.guessing_game_v0 import GameConfig, GuessingGameEnv
from envs.person import GamePersonTraits, PersonTraitRanges

__all__ = ["GameConfig", "GamePersonTraits", "GuessingGameEnv", "GuessingGameJointEnv", "PersonTraitRanges"]

_MAX_STEPS = round(GameConfig().max_game_time / GameConfig().decision_period)

if "Seamless/GuessingGame-v0" not in registry:
    register(
        id="Seamless/GuessingGame-v0",
        entry_point="envs.guessing_game_v0:GuessingGameEnv",
        max_episode_steps=_MAX_STEPS,
    )

if "Seamless/GuessingGameJoint-v0" not in registry:
    register(
        id="Seamless/GuessingGameJoint-v0",
        entry_point="envs.guessing_game_joint_v0:GuessingGameJointEnv",
        max_episode_steps=round(GameConfig().max_game_time / 0.1),
    )
