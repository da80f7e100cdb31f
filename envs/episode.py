"""One fully specified guessing-game episode: its spec, its result, and the pure runner that plays it.

``run_episode(spec)`` needs nothing but the spec (the seed fixes the person, their hidden preference and every
noise source), so the batch runners (``envs.rollout``, ``envs.distributed``) and the recorder
(``envs.recording``) all play episodes through it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

import gymnasium as gym

import envs  # noqa: F401  (registers the env ids)
from envs.person import GamePersonTraits
from envs.policies import make_policy

__all__ = ["EpisodeResult", "EpisodeSpec", "env_key", "episode_result", "make_env", "public_info",
           "run_episode"]


@dataclass(frozen=True)
class EpisodeSpec:
    """Everything that determines one episode.

    Attributes:
        seed: ``env.reset(seed=...)``: draws the person, their preference and all noise.
        policy: ``"thesis"`` or ``"random"`` (seeded with ``seed``).
        env_id: Registered environment id.
        env_kwargs: Keyword arguments for ``gym.make`` (e.g. ``person_ranges``, ``face_images``).
        policy_kwargs: Keyword arguments of the policy.
    """

    seed: int
    policy: str = "thesis"
    env_id: str = "Seamless/GuessingGame-v0"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    policy_kwargs: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class EpisodeResult:
    """What happened in one episode.

    Attributes:
        seed: The episode's seed.
        preferred_box: The person's hidden preference.
        outcome: ``"A"``, ``"B"``, ``"missed"``, or None when truncated before the ball came to rest.
        success: The ball came to rest in the preferred box.
        decision_time: Game time of the release [s] (None: never released).
        game_time: Game time at the end [s].
        episode_return: Sum of rewards.
        n_steps: Environment steps.
        truncated: Ended by the time limit.
        traits: The person's traits.
    """

    seed: int
    preferred_box: str
    outcome: str | None
    success: bool
    decision_time: float | None
    game_time: float
    episode_return: float
    n_steps: int
    truncated: bool
    traits: dict[str, float]


def env_key(spec: EpisodeSpec) -> str:
    """The spec's ``env_id`` and ``env_kwargs`` as one string: specs with equal keys can share an env."""
    return json.dumps([spec.env_id, spec.env_kwargs], sort_keys=True, default=repr)


def make_env(spec: EpisodeSpec, **extra: Any) -> gym.Env:
    """``gym.make`` of the spec's env id and kwargs; ``extra`` adds or overrides kwargs (``render_mode``)."""
    return gym.make(spec.env_id, **{**spec.env_kwargs, **extra})


def _optional_time(value: Any) -> float | None:
    """A time from an info dict, None when absent (a vector env's info arrays turn None into NaN)."""
    if value is None:
        return None
    value = float(value)
    return None if math.isnan(value) else value


def episode_result(spec: EpisodeSpec, traits: GamePersonTraits, info: dict[str, Any], total: float, n: int,
                   truncated: bool, game_time: float) -> EpisodeResult:  # fmt: skip
    """The result of an episode from its final ``info``, the person's traits and the runner's tallies."""
    return EpisodeResult(
        seed=spec.seed,
        preferred_box=info["preferred_box"],
        outcome=info["outcome"],
        success=info["outcome"] == info["preferred_box"],
        decision_time=_optional_time(info["decision_time"]),
        game_time=game_time,
        episode_return=total,
        n_steps=n,
        truncated=truncated,
        traits={f.name: float(getattr(traits, f.name)) for f in fields(traits)},
    )


def public_info(info: dict[str, Any]) -> dict[str, Any]:
    """The info a policy may see: without the hidden preference and the person's true mood."""
    return {k: v for k, v in info.items() if k not in ("preferred_box", "true_mood")}


def run_episode(spec: EpisodeSpec, *, env: gym.Env | None = None,
                frame_callback: Callable[[gym.Env], None] | None = None) -> EpisodeResult:  # fmt: skip
    """Play one episode to its end.

    Args:
        spec: The episode.
        env: An environment made from ``spec`` to reuse (its ``reset(seed)`` makes the episode independent of
            what it did before); None makes one.
        frame_callback: Called as ``frame_callback(env)`` after reset and after every step (to render video or
            log a replay).

    Returns:
        The result.
    """
    own = env is None
    env = env if env is not None else make_env(spec)
    try:
        policy = make_policy(spec.policy, seed=spec.seed, action_space=env.action_space, **spec.policy_kwargs)
        obs, info = env.reset(seed=spec.seed)
        if frame_callback is not None:
            frame_callback(env)
        total, n = 0.0, 0
        while True:
            obs, reward, terminated, truncated, info = env.step(policy(obs, public_info(info)))
            total += float(reward)
            n += 1
            if frame_callback is not None:
                frame_callback(env)
            if terminated or truncated:
                break
        traits = env.unwrapped.person.traits
        truncated = bool(truncated) and not terminated
        return episode_result(spec, traits, info, total, n, truncated, float(obs["time"][0]))
    finally:
        if own:
            env.close()
