"""Stable-Baselines3 on a Gymnasium ``VectorEnv``: the native vector game (or any) as an SB3 ``VecEnv``."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

__all__ = ["make_sb3_vec_env", "unbatch_infos"]


def unbatch_infos(infos: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """Per-env info dicts from a Gymnasium vector info dict (values batched over envs, ``_key`` masks)."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        mask = infos.get(f"_{key}")
        if isinstance(value, dict):
            for i, sub in enumerate(unbatch_infos(value, n)):
                if sub and (mask is None or mask[i]):
                    out[i][key] = sub
            continue
        for i in range(n):
            if mask is None or mask[i]:
                out[i][key] = value[i]
    return out


def make_sb3_vec_env(venv: Any) -> Any:
    """Wrap a Gymnasium ``VectorEnv`` in SAME_STEP autoreset mode as a Stable-Baselines3 ``VecEnv``.

    SB3's conventions: ``reset()`` returns the observations only (infos in ``reset_infos``; seeds from
    ``seed()`` are used once), ``step_wait()`` returns ``(obs, rewards, dones, infos)`` with one info dict per
    env, ``infos[i]["terminal_observation"]`` holding the last observation of an episode that ended (the
    returned observation is already the next episode's) and ``infos[i]["TimeLimit.truncated"]``.

    Args:
        venv: The vector env, e.g. ``gym.make_vec("Seamless/GuessingGame-v0", num_envs=8,
            vectorization_mode="vector_entry_point", autoreset_mode="SameStep")``.

    Returns:
        A ``stable_baselines3.common.vec_env.VecEnv`` (SB3 must be installed: the ``[sb3]`` extra).

    Raises:
        ValueError: ``venv`` does not autoreset in ``SAME_STEP`` mode.
    """
    from gymnasium.vector import AutoresetMode
    from stable_baselines3.common.vec_env import VecEnv

    mode = venv.metadata.get("autoreset_mode")
    if mode != AutoresetMode.SAME_STEP:
        raise ValueError(f"make_sb3_vec_env needs autoreset_mode=SameStep (SB3's convention), got {mode}")

    class _GymnasiumVecEnv(VecEnv):
        def __init__(self) -> None:
            self.venv = venv
            self._actions: Any = None
            super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

        def reset(self) -> Any:
            seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
            options = self._options[0] or None  # SB3 sets the same options for every env
            obs, infos = self.venv.reset(seed=seeds, options=options)
            self.reset_infos = unbatch_infos(infos, self.num_envs)
            self._reset_seeds()
            self._reset_options()
            return obs

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = actions

        def step_wait(self) -> Any:
            obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
            per_env = unbatch_infos(infos, self.num_envs)
            dones = np.asarray(terminated) | np.asarray(truncated)
            for i in range(self.num_envs):
                info = per_env[i]
                info["TimeLimit.truncated"] = bool(truncated[i]) and not bool(terminated[i])
                if dones[i]:
                    info["terminal_observation"] = info.pop("final_obs")
                    info.update(info.pop("final_info", {}))
            return obs, np.asarray(rewards, dtype=np.float32), dones, per_env

        def close(self) -> None:
            self.venv.close()

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            if attr_name == "render_mode":
                return [getattr(self.venv, "render_mode", None)] * len(self._get_indices(indices))
            envs = getattr(self.venv, "envs", None)
            if envs is None:
                values = list(self.venv.get_attr(attr_name))
                return [values[i] for i in self._get_indices(indices)]
            return [getattr(envs[i], attr_name) for i in self._get_indices(indices)]

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            envs = getattr(self.venv, "envs", None)
            if envs is None:
                raise AttributeError(f"{type(self.venv).__name__} does not give access to its sub-envs")
            for i in self._get_indices(indices):
                setattr(envs[i], attr_name, value)

        def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list[Any]:
            envs = getattr(self.venv, "envs", None)
            if envs is None:
                raise AttributeError(f"{type(self.venv).__name__} does not give access to its sub-envs")
            return [getattr(envs[i], method_name)(*args, **kwargs) for i in self._get_indices(indices)]

        def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
            return [False] * len(self._get_indices(indices))

        def get_images(self) -> Sequence[np.ndarray | None]:
            frames = self.venv.render()
            return list(frames) if frames is not None else [None] * self.num_envs

        def _get_indices(self, indices: Any) -> Iterable[int]:
            if indices is None:
                return range(self.num_envs)
            return [indices] if isinstance(indices, int) else list(indices)

    return _GymnasiumVecEnv()
