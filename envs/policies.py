"""Baseline policies for ``Seamless/GuessingGame-v0``: the thesis' hover-and-score rule and a random policy.

A policy is called as ``policy(obs, info) -> action``. Policies never read ``info["preferred_box"]`` (the hidden
preference; tests enforce it): they see only what the robot perceives. :func:`make_policy` also loads a user's
policy (``"MODULE:CALLABLE"``), a learned policy in the safe format (``"ppo:POLICY.json"``) or, only when trusted,
a Stable-Baselines3 zip (``"sb3:ALGO:MODEL.zip"``), for both envs.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from envs.errors import EnvError
from envs.guessing_game_v0 import ACTION_A, ACTION_B, ACTION_RELEASE, HOVER_NONE
from seamless_sim.errors import InvalidInputError

__all__ = ["PICKLE_RISK", "POLICIES", "RandomPolicy", "SB3Policy", "ThesisPolicy", "make_policy"]

# Why an SB3 zip needs the trust flag, for its help and error texts.
PICKLE_RISK = ("a Stable-Baselines3 .zip stores Python objects with cloudpickle, and loading it runs any code "
               "placed in it")  # fmt: skip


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
        for name, value in (("threshold", threshold), ("dwell", dwell)):
            if not value > 0:
                raise EnvError(f"ThesisPolicy.{name} must be > 0, got {value}")
        if first_box not in (ACTION_A, ACTION_B):
            raise EnvError(f"ThesisPolicy.first_box must be 0 (A) or 1 (B), got {first_box!r}")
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

    def __init__(self, rng: np.random.Generator | None = None, p_release: float = 0.05,
                 action_space: Any = None) -> None:  # fmt: skip
        if not 0.0 <= p_release <= 1.0:
            raise EnvError(f"RandomPolicy.p_release must be in [0, 1], got {p_release}")
        self.rng = rng if rng is not None else np.random.default_rng()
        self.p_release = float(p_release)
        # A Box action space (GuessingGameJoint-v0): uniform joint targets instead of box choices.
        box = action_space is not None and hasattr(action_space, "low")
        self._box = (action_space.low, action_space.high, action_space.dtype) if box else None

    def reset(self) -> None:
        """Nothing to forget."""

    def __call__(self, obs: Mapping[str, Any], info: Mapping[str, Any] | None = None) -> Any:
        if self._box is not None:
            low, high, dtype = self._box
            return self.rng.uniform(low, high).astype(dtype)
        if self.rng.random() < self.p_release:
            return ACTION_RELEASE
        return int(self.rng.integers(2))


class SB3Policy:
    """A saved Stable-Baselines3 model as a policy: ``model.predict(obs, deterministic=True)``.

    Loading one sets torch to one thread in this process (:func:`make_policy` says so): a policy MLP gains
    nothing from more, and a process whose torch has started its thread pool can no longer fork safely, while
    the rollout runner forks ``AsyncVectorEnv`` workers for every batch of episodes (measured: with torch's
    default threads, the second batch's workers hung).

    Args:
        model: A loaded model (e.g. ``stable_baselines3.PPO.load("ppo_game.zip")``), trained on the env's own
            observation space (a ``Dict``: ``MultiInputPolicy``).
    """

    def __init__(self, model: Any) -> None:
        self.model = model

    def __call__(self, obs: Mapping[str, Any], info: Mapping[str, Any] | None = None) -> Any:
        action, _ = self.model.predict(obs, deterministic=True)
        action = np.asarray(action)
        return int(action) if action.ndim == 0 and action.dtype.kind in "iu" else action


POLICIES = {"thesis": ThesisPolicy, "random": RandomPolicy}


def make_policy(name: str, seed: int | None = None, *, action_space: Any = None, trust_pickle: bool = False,
                **kwargs: Any):  # fmt: skip
    """Build a policy for one episode.

    Args:
        name: ``"thesis"``, ``"random"`` (seeded with ``seed``; uniform joint targets for a Box
            ``action_space``), ``"MODULE:CALLABLE"`` (imported, with the working directory on the path; a class
            is instantiated once per episode with ``kwargs``, any other callable is used as
            ``policy(obs, info) -> action`` for every episode), ``"ppo:POLICY.json"`` (a learned policy saved
            as a JSON config and a weights-only ``.pt`` file, :mod:`envs.saved_policy`: nothing in it can run
            code), or ``"sb3:ALGO:MODEL.zip"`` (a saved Stable-Baselines3 model, e.g. ``sb3:PPO:ppo_game.zip``;
            only with ``trust_pickle=True``, see :data:`PICKLE_RISK`; loading it sets torch to one thread in
            this process, see :class:`SB3Policy`).
        seed: The episode's seed.
        action_space: The env's action space (``random`` samples it; ``thesis`` needs ``Discrete(3)``).
        trust_pickle: Allow ``sb3:`` zips, whose loading runs code stored in the file: only for files you made
            or trust.
        kwargs: Keyword arguments of a policy class.

    Raises:
        InvalidInputError: Unknown name, a module or attribute that does not import, a policy that does not
            fit the action space, or an ``sb3:`` zip without ``trust_pickle``.
    """
    if name == "random":
        kwargs.setdefault("rng", np.random.default_rng(seed))
        return RandomPolicy(action_space=action_space, **kwargs)
    if name == "thesis":
        if action_space is not None and getattr(action_space, "n", None) != 3:
            raise InvalidInputError("the thesis policy chooses box A / box B / release (Discrete(3) actions); "
                                    "for joint-target actions use random or your own MODULE:CALLABLE")  # fmt: skip
        return ThesisPolicy(**kwargs)
    if name.startswith("sb3:"):
        algo, _, path = name[4:].partition(":")
        if not algo or not path:
            raise InvalidInputError(f"policy {name!r}: expected sb3:ALGO:MODEL.zip, e.g. sb3:PPO:ppo_game.zip")
        if trust_pickle is not True:
            raise InvalidInputError(f"policy {name!r} refused: {PICKLE_RISK}. Pass --trust-pickle (trust_pickle=True) "
                                    "only for a file you made or trust, or use a policy saved in the safe format "
                                    "(ppo:POLICY.json)")  # fmt: skip
        return SB3Policy(_load_sb3(algo, str(Path(path).resolve())))
    if name.startswith("ppo:"):
        policy = _load_saved(str(Path(name[4:]).resolve()))
        if action_space is not None and not policy.fits(action_space):
            raise InvalidInputError(f"policy {name!r} was trained for {policy.config['action']['type']} actions "
                                    f"{policy.action_summary()}, the env has {action_space}")  # fmt: skip
        return policy
    if ":" in name:
        obj = _import_object(name)
        if isinstance(obj, type):
            offered = {"action_space": action_space, "seed": seed, "rng": np.random.default_rng(seed)}
            params = inspect.signature(obj).parameters
            return obj(**{k: v for k, v in offered.items() if k in params and k not in kwargs}, **kwargs)
        if kwargs:
            raise InvalidInputError(f"policy {name!r} is not a class; it takes no keyword arguments")
        return obj
    raise InvalidInputError(f"unknown policy {name!r}; valid: {', '.join(POLICIES)}, MODULE:CALLABLE, ppo:POLICY.json, "
                            "sb3:ALGO:MODEL.zip (with --trust-pickle)")  # fmt: skip


def _import_object(spec: str) -> Any:
    module_name, _, attr = spec.partition(":")
    cwd = os.getcwd()
    added = cwd not in sys.path
    if added:  # a console script's sys.path lacks the working directory, where a user's policy file sits
        sys.path.insert(0, cwd)
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise InvalidInputError(f"policy {spec!r}: cannot import module {module_name!r} ({exc})") from None
    finally:
        if added:
            sys.path.remove(cwd)
    obj: Any = module
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise InvalidInputError(f"policy {spec!r}: {module_name} has no attribute {attr!r}") from None
    if not callable(obj):
        raise InvalidInputError(f"policy {spec!r} is not callable (policy(obs, info) -> action)")
    return obj


@functools.cache
def _load_saved(path: str) -> Any:
    """A safe-format policy, loaded once per process (policies are made once per episode)."""
    from envs.saved_policy import load_policy

    return load_policy(path)


@functools.cache
def _load_sb3(algo: str, path: str) -> Any:
    """A Stable-Baselines3 model, loaded once per process (policies are made once per episode)."""
    try:
        import stable_baselines3
    except ImportError:
        raise InvalidInputError("sb3:... policies need stable-baselines3 (pip install stable-baselines3)") from None
    cls = getattr(stable_baselines3, algo, None)
    if cls is None or not hasattr(cls, "load"):
        raise InvalidInputError(f"stable_baselines3 has no algorithm {algo!r} (e.g. PPO, A2C, DQN, SAC)")
    if not Path(path).is_file():
        raise InvalidInputError(f"no saved model at {path}")
    import torch

    torch.set_num_threads(1)  # fork-safe for the rollout runner's worker processes (SB3Policy)
    return cls.load(path, device="cpu")
