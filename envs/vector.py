"""Native vector env of the guessing game: N games in one process, their physics stepped together."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, concatenate, create_empty_array, iterate

from envs.errors import EnvError
from envs.guessing_game_joint_v0 import GuessingGameJointEnv
from envs.guessing_game_v0 import GuessingGameEnv
from envs.physics import CpuPhysics
from perception.estimator import MoodEstimator
from perception.thesis import FER_CLASSES, STATE_PERIOD

__all__ = ["FACE_BATCHING", "GuessingGameJointVectorEnv", "GuessingGameVectorEnv"]

FACE_BATCHING = ("per_env", "batched")
_NEUTRAL = FER_CLASSES.index("neutral")


class GuessingGameVectorEnv(VectorEnv):
    """``gym.make_vec("Seamless/GuessingGame-v0", num_envs=N, vectorization_mode="vector_entry_point")``.

    N games of :class:`~envs.guessing_game_v0.GuessingGameEnv` in one process, with Gymnasium's ``VectorEnv``
    API. Every 100 ms tick the N games' servo targets go to one :class:`~envs.physics.PhysicsBatch` (CPU MuJoCo,
    optionally on threads; a GPU backend can replace it), the N persons react, and once per env step each
    game's person streams of the decision period are rendered in one call and perceived.

    Sub-env ``i`` reset with seed ``s`` plays exactly the episode of ``gym.make(id).reset(seed=s)`` under the
    same actions, bit for bit, including the registered ``TimeLimit`` (``max_episode_steps``). ``reset(seed=s)``
    seeds sub-env ``i`` with ``s + i``, as ``SyncVectorEnv`` does; later episodes continue each sub-env's
    random stream.

    Autoreset (``autoreset_mode``, Gymnasium's definitions): ``NEXT_STEP`` (default) resets a sub-env on the
    step after it ended, ignoring that step's action and returning reward 0, not terminated, not truncated and
    the reset's observation and info; ``SAME_STEP`` resets at once and puts the last observation and info in
    ``info["final_obs"]`` / ``info["final_info"]``; ``DISABLED`` leaves it to the caller
    (``reset(options={"reset_mask": mask})``).

    Args:
        num_envs: Number of games.
        autoreset_mode: An ``AutoresetMode`` or its value (``"NextStep"``, ``"SameStep"``, ``"Disabled"``).
        max_episode_steps: Truncate after this many steps (``make_vec`` passes the registered value); None:
            only the game's own ``max_game_time``.
        n_threads: Threads stepping the physics (MuJoCo releases the GIL; results do not depend on it).
        face_batching: ``"per_env"`` (default): each game's face CNN call is the single env's, so episodes are
            bit-identical to it; ``"batched"``: the faces of all games of a decision period go through one CNN
            call (faster; the CPU CNN's results depend on the batch size in the last float bits, about 1e-6 in
            a probability, so episodes may drift from the single env's). With ``face_images=False`` there is no
            CNN and both are the same.
        **env_kwargs: Arguments of the single env (``config``, ``face_images``, ``obs_mode``, ...); with
            ``render_mode="rgb_array"``, :meth:`render` returns one frame per game.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"]}
    env_class: type[GuessingGameEnv] = GuessingGameEnv

    def __init__(self, num_envs: int = 1, *, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 max_episode_steps: int | None = None, n_threads: int = 1, face_batching: str = "per_env",
                 **env_kwargs: Any) -> None:  # fmt: skip
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise EnvError(f"num_envs must be an int >= 1, got {num_envs!r}")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            valid = [m.value for m in AutoresetMode]
            raise EnvError(f"autoreset_mode must be one of {valid}, got {autoreset_mode!r}") from None
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool) or int(max_episode_steps) < 1):
            raise EnvError(f"max_episode_steps must be a positive int or None, got {max_episode_steps!r}")
        if face_batching not in FACE_BATCHING:
            raise EnvError(f"face_batching must be one of {FACE_BATCHING}, got {face_batching!r}")
        render_mode = env_kwargs.get("render_mode")
        if render_mode not in (None, "rgb_array"):
            raise EnvError(f"render_mode must be 'rgb_array' or None in the vector env, got {render_mode!r}")
        self.num_envs = int(num_envs)
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.render_mode = render_mode
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.face_batching = face_batching
        self.envs: list[GuessingGameEnv] = [self.env_class(**env_kwargs) for _ in range(self.num_envs)]
        first = self.envs[0]
        self.physics = CpuPhysics([(e.twin.model, e.twin.data) for e in self.envs], first.twin.n_substeps,
                                  n_threads=n_threads)  # fmt: skip
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._nu = first.twin.model.nu
        self._ticks = first.ticks_per_step
        self._n_controls = first.controls_per_tick
        self._observations = create_empty_array(self.single_observation_space, self.num_envs)
        self._env_obs: list[Any] = [None] * self.num_envs
        self._rewards = np.zeros(self.num_envs, dtype=np.float64)
        self._terminations = np.zeros(self.num_envs, dtype=np.bool_)
        self._truncations = np.zeros(self.num_envs, dtype=np.bool_)
        self._autoreset_envs = np.zeros(self.num_envs, dtype=np.bool_)
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._was_reset = False

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        """Reset all sub-envs, or those of ``options["reset_mask"]`` (other options go to each sub-env)."""
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise EnvError(f"seed list must have num_envs={self.num_envs} entries, got {len(seeds)}")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(self.num_envs, dtype=np.bool_)
        elif not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (self.num_envs,)):
            raise EnvError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)")
        elif not mask.any():
            raise EnvError("options['reset_mask'] must select at least one sub-env")
        infos: dict[str, Any] = {}
        for i in np.flatnonzero(mask):
            self._env_obs[i], info = self.envs[i].reset(seed=seeds[i], options=options or None)
            infos = self._add_info(infos, info, i)
        self._terminations[mask] = False
        self._truncations[mask] = False
        self._autoreset_envs[mask] = False
        self._elapsed[mask] = 0
        self._was_reset = True
        self._observations = concatenate(self.single_observation_space, self._env_obs, self._observations)
        return self._copy_obs(), infos

    def step(self, actions: Any):
        """Step every sub-env with its action (see the class docstring for the autoreset modes)."""
        if not self._was_reset:
            raise RuntimeError("call reset() before step()")
        acts = list(iterate(self.action_space, actions))
        if len(acts) != self.num_envs:
            raise EnvError(f"actions must hold num_envs={self.num_envs} actions, got {len(acts)}")
        pending = self._autoreset_envs & (self.autoreset_mode == AutoresetMode.NEXT_STEP)
        for i, (env, a) in enumerate(zip(self.envs, acts, strict=True)):
            if pending[i]:
                continue  # this step resets the sub-env and ignores its action, as SyncVectorEnv does
            try:  # every action checked before any game moves
                env.validate_action(a)
            except ValueError as exc:
                raise EnvError(f"sub-env {i}: {exc}") from None
        # Infos are batched in sub-env order, as SyncVectorEnv does (the first value fixes an entry's dtype).
        env_infos: list[list[dict[str, Any]]] = [[] for _ in range(self.num_envs)]
        stepping = np.ones(self.num_envs, dtype=np.bool_)
        for i, env in enumerate(self.envs):
            if self.autoreset_mode == AutoresetMode.NEXT_STEP and self._autoreset_envs[i]:
                self._env_obs[i], info = env.reset()
                self._rewards[i] = 0.0
                self._terminations[i] = self._truncations[i] = False
                self._elapsed[i] = 0
                env_infos[i].append(info)
                stepping[i] = False
            elif env.ended:
                raise RuntimeError(
                    f"sub-env {i} has ended; with autoreset_mode=DISABLED reset it (options['reset_mask']) first"
                )
        for i in np.flatnonzero(stepping):
            self.envs[i].begin_step(acts[i])
        self._simulate(stepping)
        self._perceive(stepping)
        for i in np.flatnonzero(stepping):
            env = self.envs[i]
            obs, reward, terminated, truncated, info = env.finish_step()
            self._elapsed[i] += 1
            if self.max_episode_steps is not None and self._elapsed[i] >= self.max_episode_steps:
                truncated = True  # as gymnasium.wrappers.TimeLimit
                env.end_episode()
            self._env_obs[i], self._rewards[i] = obs, reward
            self._terminations[i], self._truncations[i] = terminated, truncated
            if self.autoreset_mode == AutoresetMode.SAME_STEP and (terminated or truncated):
                env_infos[i].append({"final_obs": obs, "final_info": info})
                self._env_obs[i], info = env.reset()
                self._elapsed[i] = 0
            env_infos[i].append(info)
        infos: dict[str, Any] = {}
        for i, parts in enumerate(env_infos):
            for info in parts:
                infos = self._add_info(infos, info, i)
        self._autoreset_envs = self._terminations | self._truncations
        self._observations = concatenate(self.single_observation_space, self._env_obs, self._observations)
        return (self._copy_obs(), self._rewards.copy(), self._terminations.copy(), self._truncations.copy(),
                infos)  # fmt: skip

    def _simulate(self, stepping: np.ndarray) -> None:
        """The ticks of one env step for the stepping sub-envs: targets, one batched physics call, reactions."""
        running = stepping.copy()
        ctrl = np.zeros((self.num_envs, self._n_controls, self._nu))
        for _ in range(self._ticks):
            if not running.any():
                break
            for i in np.flatnonzero(running):
                ctrl[i] = self.envs[i].tick_controls()
            self.physics.step(ctrl, running)
            for i in np.flatnonzero(running):
                env = self.envs[i]
                env.tick_react()
                if env.outcome is not None:
                    running[i] = False

    def _perceive(self, stepping: np.ndarray) -> None:
        """Perception of the decision period, for all stepping games together.

        The games' body-state features in one pass, the face CNN per game or in one call for all games, then
        each game's mood filter and scoring.
        """
        idx = np.flatnonzero(stepping)
        chunks = [self.envs[i].take_chunk() for i in idx]
        live = [(i, c) for i, c in zip(idx, chunks, strict=True) if c is not None]
        if not live:
            return
        faces = [c.faces for _, c in live]
        first = self.envs[0]
        if self.face_batching == "batched" and first.face_images and first.use_face:
            faces = self._scored_faces(live)
        estimators = [self.envs[i].estimator for i, _ in live]
        ests = MoodEstimator.push_many(estimators, [c.skeleton for _, c in live], faces)
        for (i, _), est in zip(live, ests, strict=True):
            self.envs[i].score_steps(est)

    def _scored_faces(self, live: list[tuple[int, Any]]) -> list[Any]:
        """Every game's faces of the step with their FER scores from one face-CNN call for all games."""
        picks, images = [], []
        for i, chunk in live:
            pick = _frames_to_classify(chunk.faces, self.envs[i].face_stride)
            picks.append(pick)
            images.append(chunk.faces.images[pick])
        all_images = np.concatenate(images) if images else np.zeros((0, 48, 48), np.uint8)
        # One CNN call for every game's faces (the games share the process-wide classifier).
        scores = self.envs[0].estimator.classifier.predict_proba(all_images)
        out, start = [], 0
        for (_, chunk), pick in zip(live, picks, strict=True):
            rows = np.zeros((len(chunk.faces), scores.shape[1]))
            rows[:, _NEUTRAL] = 1.0  # frames the estimator does not classify (as FaceClassifier.classify marks them)
            rows[pick] = scores[start : start + pick.size]
            start += pick.size
            out.append(chunk.faces.with_scores(rows))
        return out

    def _copy_obs(self) -> Any:
        return {k: v.copy() for k, v in self._observations.items()}

    # ------------------------------------------------------------------ misc
    def render(self) -> tuple[Any, ...] | None:
        """One ``rgb_array`` frame per game (None without ``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            return None
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        """Close the games and the physics threads."""
        self.physics.close()
        for env in self.envs:
            env.close()


class GuessingGameJointVectorEnv(GuessingGameVectorEnv):
    """``gym.make_vec("Seamless/GuessingGameJoint-v0", ...)``: the native vector env of the joint-target game.

    :class:`GuessingGameVectorEnv` of :class:`~envs.guessing_game_joint_v0.GuessingGameJointEnv` (same arguments).
    """

    env_class = GuessingGameJointEnv


def _frames_to_classify(faces: Any, face_stride: int) -> np.ndarray:
    """Indices of the face frames a game's estimator classifies: detected, on every ``face_stride``-th step.

    The game's estimator classifies the last detected face of each 100 ms step whose index is a multiple of
    ``face_stride``; its persons show one face per step, so this is every detected face on those steps.
    """
    step = np.floor(faces.t / STATE_PERIOD + 1e-6).astype(np.int64)
    detected = np.ones(len(faces), dtype=bool) if faces.detected is None else faces.detected
    ok = detected & (step % face_stride == 0)
    return np.flatnonzero(ok)

