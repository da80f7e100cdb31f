"""The guessing game with continuous joint-target actions, for reinforcement learning."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from envs.errors import EnvError
from envs.game.rules import GameConfig
from envs.guessing_game_v0 import GuessingGameEnv
from seamless_sim import robot

__all__ = ["ACTION_JOINTS", "GuessingGameJointEnv"]

# The 14 arm and neck joints (robot.JOINT_NAMES), then the left gripper, so that the agent can open the hand.
ACTION_JOINTS: tuple[str, ...] = (
    "neck_roll", "neck_yaw", *robot.arm_joint_names("left"), *robot.arm_joint_names("right"), "left_grip",
)  # fmt: skip


class GuessingGameJointEnv(GuessingGameEnv):
    """``Seamless/GuessingGameJoint-v0``: the same person, perception, reward and episode end as
    ``Seamless/GuessingGame-v0``, but the agent sets the servo targets itself.

    ## Action Space

    ``Box(-1, 1, (15,), float32)``: targets of ``ACTION_JOINTS`` (neck_roll, neck_yaw, left_q1..6, right_q1..6, left_grip),
    each mapped linearly from [-1, 1] onto the joint's range (``Twin.lower`` .. ``Twin.upper``). The servos
    rate-limit and track them. ``left_grip`` at -1 opens the hand (the ball falls), at +1 closes it. Actions
    outside [-1, 1] are clipped to it (as Gymnasium's MuJoCo envs do); a wrong shape, a non-numeric dtype
    (bool, complex, object, str) or a non-finite entry raises ``ValueError``.

    ## Observation Space

    As ``Seamless/GuessingGame-v0`` with ``obs_mode="full"`` (joint angles and speeds included). ``hover`` is
    the box the still, held ball is above.

    ## Rewards, Starting State, Episode End

    As ``Seamless/GuessingGame-v0``. The default decision period is 0.1 s (10 Hz control), so the 120 s time
    limit is 1200 steps.

    ## Version History

    * v0: initial version. December 2026, Gymnasium conventions only: out-of-bounds actions are clipped (they
      raised), non-numeric dtypes raise; ``metadata["render_fps"]`` is 10, one frame per 0.1 s step.
    """

    metadata = {**GuessingGameEnv.metadata, "render_fps": 10}

    def __init__(self, render_mode: str | None = None, *, config: GameConfig | None = None, **kwargs: Any) -> None:
        kwargs.setdefault("obs_mode", "full")
        super().__init__(render_mode, config=config or GameConfig(decision_period=0.1), **kwargs)
        self.action_space = spaces.Box(-1.0, 1.0, (len(ACTION_JOINTS),), np.float32)
        names = self.twin.joint_names
        self._action_index = np.array([names.index(n) for n in ACTION_JOINTS])
        self._lo = self.twin.lower[self._action_index]
        self._hi = self.twin.upper[self._action_index]

    def action_to_targets(self, action: np.ndarray) -> np.ndarray:
        """Joint targets (16,) in ``Twin.joint_names`` order for an action (15,) in [-1, 1]."""
        raw = np.asarray(action)
        if raw.dtype.kind not in "fiu":
            raise EnvError(f"action must be a float array, got dtype {raw.dtype}")
        a = raw.astype(float)
        if a.shape != self.action_space.shape:
            raise EnvError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        if not np.isfinite(a).all():
            raise EnvError(f"action has a non-finite entry at index {int(np.argmax(~np.isfinite(a)))}")
        targets = self.twin.targets.copy()
        targets[self._action_index] = self._lo + (np.clip(a, -1.0, 1.0) + 1.0) / 2.0 * (self._hi - self._lo)
        return targets

    def targets_to_action(self, targets: np.ndarray) -> np.ndarray:
        """Inverse of ``action_to_targets`` (e.g. to start from the current pose)."""
        t = np.asarray(targets, dtype=float)[self._action_index]
        return (2.0 * (t - self._lo) / (self._hi - self._lo) - 1.0).astype(np.float32)

    def validate_action(self, action: Any) -> None:
        """Raise ``EnvError`` for an action ``step`` would refuse (changes nothing)."""
        self.action_to_targets(action)

    def _apply_action(self, action: Any) -> None:
        self.game.arm.hold(self.action_to_targets(action))
