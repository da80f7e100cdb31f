"""Native vector env of the guessing game: N games stepped together, in one process or spread over several."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, concatenate, create_empty_array, iterate

from envs.errors import EnvError
from envs.guessing_game_joint_v0 import GuessingGameJointEnv
from envs.guessing_game_v0 import GuessingGameEnv
from envs.physics import CpuPhysics
from envs.shards import WORKER_CONTEXTS, WorkerPool
from perception.estimator import MoodEstimator

__all__ = ["FACE_BATCHING", "GuessingGameJointVectorEnv", "GuessingGameVectorEnv"]

FACE_BATCHING = ("per_env", "batched")
# A vector step's results per game, unbatched: observations, rewards, terminations, truncations, infos.
_StepResult = tuple[list[Any], np.ndarray, np.ndarray, np.ndarray, list[list[dict[str, Any]]]]


class GuessingGameVectorEnv(VectorEnv):
    """``gym.make_vec("Seamless/GuessingGame-v0", num_envs=N, vectorization_mode="vector_entry_point")``.

    N games of :class:`~envs.guessing_game_v0.GuessingGameEnv` with Gymnasium's ``VectorEnv`` API. Every 100 ms
    tick the games' servo targets go to one :class:`~envs.physics.PhysicsBatch` (CPU MuJoCo, optionally on
    threads; a GPU backend can replace it), the persons react, and once per env step each game's person streams
    of the decision period are rendered in one call and perceived, the body-state features of all games in one
    pass. With ``n_workers=k`` the games are split into k shards of consecutive games, each stepped in its own
    worker process (one per free core), all shards at once.

    Sub-env ``i`` reset with seed ``s`` plays exactly the episode of ``gym.make(id).reset(seed=s)`` under the
    same actions, bit for bit, including the registered ``TimeLimit`` (``max_episode_steps``), whatever
    ``n_workers`` and ``n_threads`` are. ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i``, as
    ``SyncVectorEnv`` does; later episodes continue each sub-env's random stream.

    Autoreset (``autoreset_mode``, Gymnasium's definitions): ``NEXT_STEP`` (default) resets a sub-env on the
    step after it ended, ignoring that step's action and returning reward 0, not terminated, not truncated and
    the reset's observation and info; ``SAME_STEP`` resets at once and puts the last observation and info in
    ``info["final_obs"]`` / ``info["final_info"]``; ``DISABLED`` leaves it to the caller
    (``reset(options={"reset_mask": mask})``). Every action is checked before any game moves.

    Args:
        num_envs: Number of games.
        autoreset_mode: An ``AutoresetMode`` or its value (``"NextStep"``, ``"SameStep"``, ``"Disabled"``).
        max_episode_steps: Truncate after this many steps (``make_vec`` passes the registered value); None:
            only the game's own ``max_game_time``.
        n_threads: Threads stepping the physics of each process's games (MuJoCo releases the GIL).
        n_workers: Processes the games are spread over (1: all in this process). Each worker's games run as
            ``n_workers=1`` would run them; the results are the same.
        worker_context: ``multiprocessing`` start method of the workers (``"spawn"``, ``"forkserver"``,
            ``"fork"``).
        face_batching: ``"per_env"`` (default): each game's face CNN call is the single env's, so episodes are
            bit-identical to it; ``"batched"``: the faces of all games of a process in a decision period go
            through one CNN call (the CPU CNN's results depend on the batch size in the last float bits, about
            1e-6 in a probability, so episodes may drift from the single env's; on one CPU core it is no
            faster). With ``face_images=False`` there is no CNN and both are the same.
        **env_kwargs: Arguments of the single env (``config``, ``face_images``, ``obs_mode``, ...); with
            ``render_mode="rgb_array"``, :meth:`render` returns one frame per game.

    Attributes:
        envs: The single envs (``n_workers=1`` only: with workers they live in the worker processes).
        physics: Their :class:`~envs.physics.PhysicsBatch` (``n_workers=1`` only).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"]}
    env_class: type[GuessingGameEnv] = GuessingGameEnv

    def __init__(self, num_envs: int = 1, *, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 max_episode_steps: int | None = None, n_threads: int = 1, n_workers: int = 1,
                 worker_context: str = "spawn", face_batching: str = "per_env", **env_kwargs: Any) -> None:  # fmt: skip
        self._games: _Games | _ShardedGames | None = None  # close() works whatever fails below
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
        if (isinstance(n_workers, bool) or not isinstance(n_workers, (int, np.integer))
                or not 1 <= n_workers <= num_envs):  # fmt: skip
            raise EnvError(f"n_workers must be an int in [1, num_envs={num_envs}], got {n_workers!r}")
        if worker_context not in WORKER_CONTEXTS:
            raise EnvError(f"worker_context must be one of {WORKER_CONTEXTS}, got {worker_context!r}")
        render_mode = env_kwargs.get("render_mode")
        if render_mode not in (None, "rgb_array"):
            raise EnvError(f"render_mode must be 'rgb_array' or None in the vector env, got {render_mode!r}")
        self.num_envs = int(num_envs)
        self.n_workers = int(n_workers)
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.render_mode = render_mode
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.face_batching = face_batching
        games = {"env_class": self.env_class, "autoreset_mode": mode, "max_episode_steps": self.max_episode_steps,
                 "n_threads": n_threads, "face_batching": face_batching, "env_kwargs": env_kwargs}  # fmt: skip
        if self.n_workers == 1:
            self._games = _Games(num_envs=self.num_envs, **games)
        else:
            self._games = _ShardedGames(self.num_envs, self.n_workers, worker_context, games)
        self.single_observation_space, self.single_action_space = self._games.spaces()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._observations = create_empty_array(self.single_observation_space, self.num_envs)
        self._was_reset = False

    @property
    def envs(self) -> list[GuessingGameEnv]:
        """The single envs (AttributeError with ``n_workers > 1``)."""
        return self._local_games("envs").envs

    @property
    def physics(self) -> CpuPhysics:
        """Their physics batch (AttributeError with ``n_workers > 1``)."""
        return self._local_games("physics").physics  # type: ignore[return-value]

    def _local_games(self, what: str) -> _Games:
        if self._games is None:
            raise AttributeError(f"{what}: the vector env is closed")
        if not isinstance(self._games, _Games):
            raise AttributeError(f"{what}: the games live in {self.n_workers} worker processes (n_workers > 1)")
        return self._games

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        """Reset all sub-envs, or those of ``options["reset_mask"]`` (other options go to each sub-env)."""
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        elif isinstance(seed, (list, tuple)):
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise EnvError(f"seed list must have num_envs={self.num_envs} entries, got {len(seeds)}")
        else:
            raise EnvError(f"seed must be a non-negative int, a list of num_envs={self.num_envs} seeds or None, "
                           f"got {seed!r}")  # fmt: skip
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(self.num_envs, dtype=np.bool_)
        elif not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (self.num_envs,)):
            raise EnvError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)")
        elif not mask.any():
            raise EnvError("options['reset_mask'] must select at least one sub-env")
        env_obs, env_infos = self._live_games().reset(seeds, options or None, mask)
        self._was_reset = True
        return self._batched(env_obs), self._batched_infos(env_infos)

    def step(self, actions: Any):
        """Step every sub-env with its action (see the class docstring for the autoreset modes)."""
        games = self._live_games()
        if not self._was_reset:
            raise RuntimeError("call reset() before step()")
        try:
            acts = list(iterate(self.action_space, actions))
        except TypeError:  # a scalar or None: nothing to iterate over
            raise EnvError(f"actions must hold num_envs={self.num_envs} actions (one row per sub-env), "
                           f"got {type(actions).__name__} {actions!r}") from None  # fmt: skip
        if len(acts) != self.num_envs:
            raise EnvError(f"actions must hold num_envs={self.num_envs} actions, got {len(acts)}")
        bad_action, ended = games.problems(acts)
        problem = bad_action or ended  # a refused action first, as the checks run in that order
        if problem is not None:
            raise problem
        env_obs, rewards, terminations, truncations, env_infos = games.step(acts)
        return self._batched(env_obs), rewards, terminations, truncations, self._batched_infos(env_infos)

    def _live_games(self) -> _Games | _ShardedGames:
        if self._games is None:
            raise RuntimeError("the vector env is closed")
        return self._games

    def _batched(self, env_obs: list[Any]) -> Any:
        """The games' observations as one batch (a fresh copy: a later step does not overwrite it)."""
        self._observations = concatenate(self.single_observation_space, env_obs, self._observations)
        return {k: v.copy() for k, v in self._observations.items()}

    def _batched_infos(self, env_infos: list[list[dict[str, Any]]]) -> dict[str, Any]:
        """Infos batched in sub-env order, as ``SyncVectorEnv`` does (the first value fixes an entry's dtype)."""
        infos: dict[str, Any] = {}
        for i, parts in enumerate(env_infos):
            for info in parts:
                infos = self._add_info(infos, info, i)
        return infos

    # ------------------------------------------------------------------ misc
    def render(self) -> tuple[Any, ...] | None:
        """One ``rgb_array`` frame per game (None without ``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            return None
        return self._live_games().render()

    def close_extras(self, **kwargs: Any) -> None:
        """Close the games, the physics threads and the worker processes."""
        if self._games is not None:
            self._games.close()
            self._games = None


class _Games:
    """The games of one process: the single envs, their physics batch and each game's episode bookkeeping.

    Everything of a vector step that touches a game happens here; the results come back per game, unbatched,
    so that :class:`GuessingGameVectorEnv` batches them the same way whether its games live in its own process
    or in worker processes (:class:`_ShardedGames`, one ``_Games`` per worker).

    Args:
        first: The vector env's index of this process's first game (for error messages).
    """

    def __init__(self, env_class: type[GuessingGameEnv], num_envs: int, autoreset_mode: AutoresetMode,
                 max_episode_steps: int | None, n_threads: int, face_batching: str, env_kwargs: dict[str, Any],
                 first: int = 0) -> None:  # fmt: skip
        self.num_envs = num_envs
        self.autoreset_mode = autoreset_mode
        self.max_episode_steps = max_episode_steps
        self.face_batching = face_batching
        self.first = first
        self.envs: list[GuessingGameEnv] = []
        self.physics: CpuPhysics | None = None
        try:
            self.envs = [env_class(**env_kwargs) for _ in range(num_envs)]
            head = self.envs[0]
            self.physics = CpuPhysics([(e.twin.model, e.twin.data) for e in self.envs], head.twin.n_substeps,
                                      n_threads=n_threads)  # fmt: skip
        except BaseException:
            self.close()
            raise
        self._nu = head.twin.model.nu
        self._ticks = head.ticks_per_step
        self._n_controls = head.controls_per_tick
        self._env_obs: list[Any] = [None] * num_envs
        self._rewards = np.zeros(num_envs, dtype=np.float64)
        self._terminations = np.zeros(num_envs, dtype=np.bool_)
        self._truncations = np.zeros(num_envs, dtype=np.bool_)
        self._autoreset_envs = np.zeros(num_envs, dtype=np.bool_)
        self._elapsed = np.zeros(num_envs, dtype=np.int64)

    def spaces(self) -> tuple[Any, Any]:
        """The single env's observation and action spaces."""
        return self.envs[0].observation_space, self.envs[0].action_space

    def reset(self, seeds: list[int | None], options: dict[str, Any] | None,
              mask: np.ndarray) -> tuple[list[Any], list[list[dict[str, Any]]]]:  # fmt: skip
        """Reset the games of ``mask``: every game's observation, and each game's infos (the reset ones' only)."""
        env_infos: list[list[dict[str, Any]]] = [[] for _ in range(self.num_envs)]
        for i in np.flatnonzero(mask):
            self._env_obs[i], info = self.envs[i].reset(seed=seeds[i], options=options)
            env_infos[i].append(info)
        self._terminations[mask] = False
        self._truncations[mask] = False
        self._autoreset_envs[mask] = False
        self._elapsed[mask] = 0
        return list(self._env_obs), env_infos

    def problems(self, acts: list[Any]) -> tuple[EnvError | None, RuntimeError | None]:
        """The first refused action and the first ended game a step would meet (None: none); changes nothing."""
        pending = self._autoreset_envs & (self.autoreset_mode == AutoresetMode.NEXT_STEP)
        bad_action = ended = None
        for i, (env, a) in enumerate(zip(self.envs, acts, strict=True)):
            if pending[i]:
                continue  # this step resets the sub-env and ignores its action, as SyncVectorEnv does
            try:
                env.validate_action(a)
            except ValueError as exc:
                bad_action = bad_action or EnvError(f"sub-env {self.first + i}: {exc}")
            if env.ended and ended is None:
                ended = RuntimeError(f"sub-env {self.first + i} has ended; with autoreset_mode=DISABLED reset it "
                                     "(options['reset_mask']) first")  # fmt: skip
        return bad_action, ended

    def step(self, acts: list[Any]) -> _StepResult:
        """One vector step of these games (the actions already passed :meth:`problems`).

        Returns every game's observation, the rewards, terminations and truncations (copies), and each game's
        infos in the order they are batched.
        """
        env_infos: list[list[dict[str, Any]]] = [[] for _ in range(self.num_envs)]
        stepping = np.ones(self.num_envs, dtype=np.bool_)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            for i in np.flatnonzero(self._autoreset_envs):
                self._env_obs[i], info = self.envs[i].reset()
                self._rewards[i] = 0.0
                self._terminations[i] = self._truncations[i] = False
                self._elapsed[i] = 0
                env_infos[i].append(info)
                stepping[i] = False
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
        self._autoreset_envs = self._terminations | self._truncations
        return (list(self._env_obs), self._rewards.copy(), self._terminations.copy(), self._truncations.copy(),
                env_infos)  # fmt: skip

    def _simulate(self, stepping: np.ndarray) -> None:
        """The ticks of one env step for the stepping games: targets, one batched physics call, reactions."""
        running = stepping.copy()
        ctrl = np.zeros((self.num_envs, self._n_controls, self._nu))
        for _ in range(self._ticks):
            if not running.any():
                break
            for i in np.flatnonzero(running):
                ctrl[i] = self.envs[i].game.arm.tick_controls()
            self.physics.step(ctrl, running)  # type: ignore[union-attr]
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
        chunks = [self.envs[i].senses.take_chunk() for i in idx]
        live = [(i, c) for i, c in zip(idx, chunks, strict=True) if c is not None]
        if not live:
            return
        faces = [c.faces for _, c in live]
        estimators = [self.envs[i].estimator for i, _ in live]
        head = self.envs[0]
        scores = None
        if self.face_batching == "batched" and head.face_images and head.use_face:
            scores = self._batched_scores(estimators, faces, head.face_classifier)
        ests = MoodEstimator.push_many(estimators, [c.skeleton for _, c in live], faces, scores)
        for (i, _), est in zip(live, ests, strict=True):
            self.envs[i].game.score_steps(est)

    @staticmethod
    def _batched_scores(estimators: list[MoodEstimator], faces: list[Any], classifier: Any) -> list[np.ndarray]:
        """Each game's FER scores of the frames its estimator would classify, from one classifier call for all.

        The games share the process-wide classifier; each estimator says which of its frames it would read.
        """
        picks = [est.frames_to_classify(f) for est, f in zip(estimators, faces, strict=True)]
        images = [f.images[p] for f, p in zip(faces, picks, strict=True)]
        scores = classifier.predict_proba(np.concatenate(images))
        bounds = np.cumsum([0, *(p.size for p in picks)])
        return [scores[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]

    def render(self) -> tuple[Any, ...]:
        """One ``rgb_array`` frame per game."""
        return tuple(env.render() for env in self.envs)

    def close(self) -> None:
        """Close the physics threads and the games."""
        if self.physics is not None:
            self.physics.close()
        for env in self.envs:
            env.close()


class _ShardedGames:
    """The games of a vector env split into consecutive shards, one :class:`_Games` per worker process.

    Every call goes to all workers at once and the per-game results come back concatenated in game order, so
    :class:`GuessingGameVectorEnv` sees the same results as from one ``_Games`` of all the games.
    """

    def __init__(self, num_envs: int, n_workers: int, context: str, games: dict[str, Any]) -> None:
        sizes = [len(part) for part in np.array_split(np.arange(num_envs), n_workers)]
        self.bounds = np.cumsum([0, *sizes])
        kwargs = [{**games, "num_envs": n, "first": int(a)} for n, a in zip(sizes, self.bounds[:-1], strict=True)]
        self.pool = WorkerPool(_Games, kwargs, context=context, name="vector-env worker")

    def _split(self, values: Any) -> list[Any]:
        return [values[a:b] for a, b in zip(self.bounds[:-1], self.bounds[1:], strict=True)]

    def spaces(self) -> tuple[Any, Any]:
        return self.pool.call("spaces", [()] * len(self.pool))[0]

    def reset(self, seeds: list[int | None], options: dict[str, Any] | None,
              mask: np.ndarray) -> tuple[list[Any], list[list[dict[str, Any]]]]:  # fmt: skip
        args = [(s, options, m) for s, m in zip(self._split(seeds), self._split(mask), strict=True)]
        parts = self.pool.call("reset", args)
        return [o for p in parts for o in p[0]], [i for p in parts for i in p[1]]

    def problems(self, acts: list[Any]) -> tuple[EnvError | None, RuntimeError | None]:
        found = self.pool.call("problems", [(a,) for a in self._split(acts)])
        bad_actions = [b for b, _ in found if b is not None]
        ended = [e for _, e in found if e is not None]
        return (bad_actions[0] if bad_actions else None), (ended[0] if ended else None)

    def step(self, acts: list[Any]) -> _StepResult:
        parts = self.pool.call("step", [(a,) for a in self._split(acts)])
        return ([o for p in parts for o in p[0]], *(np.concatenate([p[k] for p in parts]) for k in (1, 2, 3)),
                [i for p in parts for i in p[4]])  # type: ignore[return-value]  # fmt: skip

    def render(self) -> tuple[Any, ...]:
        return tuple(f for part in self.pool.call("render", [()] * len(self.pool)) for f in part)

    def close(self) -> None:
        self.pool.close()


class GuessingGameJointVectorEnv(GuessingGameVectorEnv):
    """``gym.make_vec("Seamless/GuessingGameJoint-v0", ...)``: the native vector env of the joint-target game.

    :class:`GuessingGameVectorEnv` of :class:`~envs.guessing_game_joint_v0.GuessingGameJointEnv` (same arguments).
    """

    env_class = GuessingGameJointEnv

