"""Gymnasium environments of seamless-sim, registered on import.

``import envs`` registers

* ``Seamless/GuessingGame-v0``: the thesis' guessing game, ``Discrete(3)`` actions (box A, box B, release);
* ``Seamless/GuessingGameJoint-v0``: the same game with continuous joint-target actions, for RL.

Both have a native vector env (``envs.vector``): ``gym.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")`` runs N games in one process, ``n_workers=K`` spreads them over K
worker processes (the same games).
"""

from gymnasium.envs.registration import register, registry

from envs.errors import EnvError
from envs.guessing_game_joint_v0 import GuessingGameJointEnv
from envs.guessing_game_v0 import GameConfig, GameSnapshot, GuessingGameEnv
from envs.person import GamePersonTraits, PersonTraitRanges
from envs.vector import GuessingGameJointVectorEnv, GuessingGameVectorEnv

__all__ = ["EnvError", "GameConfig", "GamePersonTraits", "GameSnapshot", "GuessingGameEnv", "GuessingGameJointEnv",
           "GuessingGameJointVectorEnv", "GuessingGameVectorEnv", "PersonTraitRanges"]

_MAX_STEPS = round(GameConfig().max_game_time / GameConfig().decision_period)

if "Seamless/GuessingGame-v0" not in registry:
    register(
        id="Seamless/GuessingGame-v0",
        entry_point="envs.guessing_game_v0:GuessingGameEnv",
        vector_entry_point="envs.vector:GuessingGameVectorEnv",
        max_episode_steps=_MAX_STEPS,
    )

if "Seamless/GuessingGameJoint-v0" not in registry:
    register(
        id="Seamless/GuessingGameJoint-v0",
        entry_point="envs.guessing_game_joint_v0:GuessingGameJointEnv",
        vector_entry_point="envs.vector:GuessingGameJointVectorEnv",
        max_episode_steps=round(GameConfig().max_game_time / 0.1),
    )
