"""The thesis' guessing game (4.2.2) as a Gymnasium environment: read the person's mood, drop the ball in a box."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from envs.errors import EnvError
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
)
from envs.game.senses import BONES, Senses
from envs.game.view import GameView, person_in_world
from envs.person import BOXES, GamePersonTraits, PersonTraitRanges, sample_traits
from envs.physics import CpuPhysics
from perception.estimator import FaceScorer
from perception.synthetic import RealFaceBank
from perception.synthetic.recorded_body import RecordedBodyBank
from perception.thesis import BODY_STATES, MOODS
from seamless_sim import robot
from seamless_sim.twin import Twin

__all__ = ["ACTION_A", "ACTION_B", "ACTION_RELEASE", "BONES", "HOVER_A", "HOVER_B", "HOVER_NONE", "NO_MOOD",
           "NO_STATE", "GameConfig", "GameSnapshot", "GuessingGameEnv"]

_MAX_TIME = 1.0e4  # [s] observation bound of game times (episodes end after at most a few minutes)
_MAX_SCORE = 1.0e5  # [points] observation bound of the scores (2 points per 100 ms for 10^4 s)


class GuessingGameEnv(gym.Env):
    """The robot holds a ball, hovers it over box A and box B, reads the person's mood, and drops it.

    ## Description

    A person has a hidden preferred box. While the ball is over that box their mood drifts positive, over the
    other box negative (``envs.person``). The robot perceives the person only through a Kinect skeleton stream
    and a face stream (``perception``: body states every 100 ms, face CNN, HMM) and must drop the ball into the
    preferred box. The arm moves by NN-IK hover poses and the PID servos of the MuJoCo twin; the ball falls
    with real physics and may miss.

    ## Action Space

    ``Discrete(3)``:

    | action | meaning |
    | --- | --- |
    | 0 | move the hand over box A (and hover there) |
    | 1 | move the hand over box B |
    | 2 | open the gripper: release the ball |

    ## Observation Space

    ``Dict`` (flatten with ``gymnasium.wrappers.FlattenObservation`` for vector policies):

    | key | space | meaning | unit |
    | --- | --- | --- | --- |
    | ``p_positive`` | Box(0, 1, (1,), float64) | latest filtered P(positive mood) from the HMM (0.5 before) | - |
    | ``mood`` | Discrete(3) | decoded mood: 0 positive, 1 negative, 2 none yet | - |
    | ``body_state`` | Discrete(11) | latest body state 0..9 = A..J (Table 3-10), 10 = none/undecided | - |
    | ``hover`` | Discrete(3) | hand settled over box A (0), box B (1), or elsewhere/moving (2) | - |
    | ``dwell`` | Box(0, 1e4, (1,), float64) | time the hand has been settled over the current box | s |
    | ``scores`` | Box(-1e5, 1e5, (2,), float64) | the thesis' points of box A and box B | points |
    | ``hand_pos`` | Box(-3, 3, (3,), float64) | left hand site (``left_hand``) in the robot frame | m |
    | ``holding`` | Discrete(2) | 1 while the gripper holds the ball | - |
    | ``time`` | Box(0, 1e4, (1,), float64) | game time | s |
    | ``qpos`` | Box(lower, upper, (16,), float64) | ``obs_mode="full"`` only: joint angles | rad |
    | ``qvel`` | Box(-vmax, vmax, (16,), float64) | ``obs_mode="full"`` only: joint speeds | rad/s |

    The bounds 1e4 s and 1e5 points are never reached (an episode lasts minutes). ``qpos`` lies within the
    joint limits (``Twin.lower``, ``Twin.upper``), ``qvel`` within twice each drive's no-load speed (``vmax``),
    both in ``Twin.joint_names`` order. ``tests/test_env_docs.py`` checks this table against the spaces.

    Scores follow thesis 4.2.2: each 100 ms step whose decoded mood is positive while the hand was settled
    over a box adds ``points_per_step`` to that box, a negative step subtracts it. The perception pipeline
    decides a step about 1.7 s after it (the body features need future frames), and the evidence is credited to
    the box the hand was over *at that step*, not where it is when the decision arrives.

    ## Rewards

    ``+1`` when the ball comes to rest in the preferred box, ``-1`` in the other box or outside both, and
    ``-time_cost`` per second of game time. ``info`` carries each term (``reward_outcome``, ``reward_time``);
    their sum is the reward.

    ## Starting State

    The ball is gripped (the "Take this" hand-over is done) and the hand rests between the boxes at hover
    height. ``reset(options={"preferred_box": "A", "traits": GamePersonTraits(...)})`` fixes the person;
    ``options={"start": "take_this"}`` starts at the home pose and plays the hand-over ("Hello", "Take this")
    first. Voice commands are env-level events: ``env.unwrapped.command("Bye bye")`` after the game.

    ## Episode End

    Terminated when the released (or dropped) ball has come to rest (in a box, on the table or the floor).
    Truncated after ``max_game_time`` of game time (120 s; the registered ``TimeLimit`` of 240 steps of 0.5 s
    agrees for the default config). ``step()`` after the end raises ``RuntimeError``: call ``reset()``.

    ## Arguments

    ``gym.make("Seamless/GuessingGame-v0", render_mode=None, obs_mode="default", camera="front", width=480,
    height=360, config=GameConfig(), person_ranges=PersonTraitRanges(), face_images=True, use_body=True,
    use_face=True, face_stride=2, show_person=True, real_faces=None, face_classifier=None,
    real_bodies=None)``.
    ``render_mode="rgb_array"`` renders ``camera``
    (``front``, ``kinect``, ``overview``, ``side``) with the person's tracked skeleton drawn in front of the
    Kinect (``show_person``); ``"human"`` opens MuJoCo's viewer (needs a display). ``face_images=False`` gives
    the person's FER scores directly (an upstream classifier), which skips the face CNN; ``face_stride=k``
    classifies the face of every k-th 100 ms step; ``use_body`` / ``use_face`` switch the perception channels
    off. The person's faces are cartoons, read by the CNN trained on them (``FaceClassifier.load("synthetic")``);
    ``real_faces=RealFaceBank.from_fer2013(DIR)`` shows real FER2013 photographs of the same expressions instead,
    read by the real-camera CNN (``"fer2013"``): the sim-to-real experiment ``experiments/face_sim2real.py``.
    ``face_classifier=`` replaces the shipped CNN by any object with ``predict_proba(images) -> (M, 7)``.
    ``real_bodies=RecordedBodyBank(...)`` (``perception.synthetic.recorded_body``) plays back recorded
    skeleton clips of the shown mood's valence instead of the synthetic body
    (``experiments/game_real_persons.py``).
    ``env.unwrapped.model`` / ``.data`` are the MuJoCo model and data, as in Gymnasium's ``MujocoEnv``.

    ## Vector env

    ``gym.make_vec("Seamless/GuessingGame-v0", num_envs=N, vectorization_mode="vector_entry_point")`` gives
    :class:`envs.vector.GuessingGameVectorEnv`: N games in one process (or, with ``n_workers=K``, spread over K
    worker processes) with Gymnasium's ``VectorEnv`` API and autoreset modes, each sub-env's episode
    bit-identical to this env's with the same seed.

    ## Version History

    * v0: initial version. December 2026, Gymnasium conventions only (every seeded episode is unchanged):
      ``step()`` after the end raises, ``dt`` and ``metadata["render_fps"] = 1 / dt`` (was 10),
      ``options["preferred_box"]`` other than "A", "B" or None raises. December 2026, speed only
      (every seeded episode is unchanged): a tick's physics through ``envs.physics`` (one ``mj_forward`` per
      tick), the person's streams rendered once per step, a leaner face-CNN forward; the native vector env.
      December 2026, no seeded episode changed: ``face_classifier=``, ``model`` / ``data``; a negative or
      non-integer seed, a non-string command, and ``step`` after ``close`` raise clear errors.
    """

    # One rendered frame per step: 2 fps for the default 0.5 s step (an instance with another
    # ``decision_period`` carries its own ``metadata["render_fps"] = 1 / dt``), so RecordVideo plays in real time.
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 2}

    def __init__(self, render_mode: str | None = None, *, obs_mode: str = "default", camera: str = "front",
                 width: int = 480, height: int = 360, config: GameConfig | None = None,
                 person_ranges: PersonTraitRanges | None = None, face_images: bool = True, use_body: bool = True,
                 use_face: bool = True, face_stride: int = 2, show_person: bool = True,
                 real_faces: RealFaceBank | None = None,
                 face_classifier: FaceScorer | None = None,
                 real_bodies: RecordedBodyBank | None = None) -> None:  # fmt: skip
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvError(f"render_mode must be one of {self.metadata['render_modes']} or None, "
                           f"got {render_mode!r}")
        if obs_mode not in ("default", "full"):
            raise EnvError(f"obs_mode must be 'default' or 'full', got {obs_mode!r}")
        self.render_mode, self.obs_mode = render_mode, obs_mode
        self.config = config or GameConfig()
        self.person_ranges = person_ranges or PersonTraitRanges()
        self.show_person = show_person
        self.senses = Senses(face_images=face_images, use_body=use_body, use_face=use_face,
                             face_stride=int(face_stride), real_faces=real_faces,
                             face_classifier=face_classifier, real_bodies=real_bodies)  # fmt: skip
        self.twin = Twin(control_rate=100.0, timestep=self.config.physics_timestep)
        self.view = GameView(self.twin, camera, width, height)
        fps = 1.0 / self.dt
        self.metadata = {**type(self).metadata, "render_fps": round(fps) if math.isclose(fps, round(fps)) else fps}
        # The physics of this one game; a vector env steps many games' physics together instead.
        self.physics = CpuPhysics([(self.twin.model, self.twin.data)], self.twin.n_substeps)
        self.game = Game(self.twin, self.config, self.senses)
        self._closed = False
        self.action_space = spaces.Discrete(3)
        self.observation_space = self._observation_space()
        # Called as tick_callback(env) after every 100 ms of game time (recorders use it for 10 Hz replays).
        self.tick_callback: Any = None

    def _observation_space(self) -> spaces.Dict:
        obs = {
            "p_positive": spaces.Box(0.0, 1.0, (1,), np.float64),
            "mood": spaces.Discrete(len(MOODS) + 1),
            "body_state": spaces.Discrete(len(BODY_STATES) + 1),
            "hover": spaces.Discrete(3),
            "dwell": spaces.Box(0.0, _MAX_TIME, (1,), np.float64),
            "scores": spaces.Box(-_MAX_SCORE, _MAX_SCORE, (2,), np.float64),
            "hand_pos": spaces.Box(-3.0, 3.0, (3,), np.float64),
            "holding": spaces.Discrete(2),
            "time": spaces.Box(0.0, _MAX_TIME, (1,), np.float64),
        }
        if self.obs_mode == "full":
            obs["qpos"] = spaces.Box(self.twin.lower, self.twin.upper, dtype=np.float64)
            speed = 2.0 * np.array([robot.joint(n).spec.speed_limit for n in self.twin.joint_names])
            obs["qvel"] = spaces.Box(-speed, speed, dtype=np.float64)
        return spaces.Dict(obs)

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        self._check_open("reset")
        _check_seed(seed)
        super().reset(seed=seed)
        rng = self.np_random
        start, preferred, traits = _episode_options(options, rng, self.person_ranges)
        self.game.reset(rng.spawn(1)[0], preferred, traits, start)
        return self._get_obs(), self.game.info()

    # Step phases (``envs.game.Game``): ``begin_step``, per tick the arm's controls -> physics -> ``tick_react``
    # (until ``outcome`` is set), the game's ``perceive`` and ``finish_step``. The vector env (``envs.vector``)
    # runs the same phases with one physics call for all its games, so each stays bit-identical to this env.
    def step(self, action):
        self.begin_step(action)
        for _ in range(self.ticks_per_step):
            self.physics.step(self.game.arm.tick_controls()[None])
            self.tick_react()
            if self.outcome is not None:
                break
        self.game.perceive()
        return self.finish_step()

    def begin_step(self, action: Any) -> None:
        """Raise unless a step may be taken now; then start the action."""
        self._check_open("step")
        if self.person is None:
            raise RuntimeError("call reset() before step()")
        if self.game.ended:
            raise RuntimeError("step() after the episode ended (terminated or truncated); call reset() first")
        self._apply_action(action)

    def tick_react(self) -> None:
        """After a tick's physics (:meth:`Game.tick_react`); then ``tick_callback(env)``, if set."""
        self.game.tick_react(render_now=self.tick_callback is not None)  # a recorder sees every tick's streams
        if self.tick_callback is not None:
            self.tick_callback(self)

    def finish_step(self):
        """The step's return value, once its ticks are simulated and perceived."""
        reward, terminated, truncated, terms = self.game.finish_step()
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), reward, terminated, truncated, {**self.game.info(), **terms}

    def validate_action(self, action: Any) -> None:
        """Raise ``EnvError`` (a ``ValueError``) for an action ``step`` would refuse (changes nothing)."""
        if not self.action_space.contains(action):
            raise EnvError(f"action must be 0 (box A), 1 (box B) or 2 (release), got {action!r}")

    def _apply_action(self, action: Any) -> None:
        """High-level action: start the move to a box, or open the gripper."""
        self.validate_action(action)
        action = int(action)
        if self.game.ball.released_at is not None:
            return
        if action == ACTION_RELEASE:
            self.game.release()
        else:
            self.game.arm.move_to(BOXES[action])

    def end_episode(self) -> None:
        """Mark the episode as ended by the caller (a time limit outside the env): ``step`` raises until reset."""
        self.game.ended = True

    def _check_open(self, what: str) -> None:
        if self._closed:
            raise RuntimeError(f"{what}() on a closed env; make a new one")

    # ------------------------------------------------------------------ views
    @property
    def dt(self) -> float:
        """Game time per ``step`` [s] (``config.decision_period``), as Gymnasium's MuJoCo envs define ``dt``."""
        return self.config.decision_period

    model = property(lambda self: self.twin.model, doc="The MuJoCo model (``mujoco.MjModel``), as ``MujocoEnv``.")
    data = property(lambda self: self.twin.data, doc="The MuJoCo data (``mujoco.MjData``), as ``MujocoEnv``.")
    ticks_per_step = property(lambda self: self.config.ticks_per_step, doc="100 ms ticks per ``step``.")
    controls_per_tick = property(lambda self: self.game.arm.controls_per_tick, doc="Control periods per tick.")
    outcome = property(lambda self: self.game.outcome, doc='"A", "B", "missed" once the ball rests, else None.')
    ended = property(lambda self: self.game.ended, doc="The episode has ended: ``step`` raises until ``reset``.")
    scores = property(lambda self: self.game.board.scores, doc="The points of box A and box B.")
    person = property(lambda self: self.senses.person, doc="This episode's person (None before ``reset``).")
    estimator = property(lambda self: self.senses.estimator, doc="The mood estimator of this episode.")
    face_classifier = property(lambda self: self.senses.face_classifier, doc="The classifier of the face crops.")
    face_images = property(lambda self: self.senses.face_images, doc="The person shows face crops.")
    use_body = property(lambda self: self.senses.use_body, doc="The body channel is perceived.")
    use_face = property(lambda self: self.senses.use_face, doc="The face channel is perceived.")
    face_stride = property(lambda self: self.senses.face_stride, doc="Faces of every k-th tick are read.")
    real_faces = property(lambda self: self.senses.real_faces, doc="Real photographs instead of cartoons.")

    def _get_obs(self) -> dict[str, Any]:
        twin, board = self.twin, self.game.board
        over = board.settled_over
        obs: dict[str, Any] = {
            "p_positive": np.array([board.p_positive]),
            "mood": int(board.mood),
            "body_state": int(board.body_state),
            "hover": HOVER_A if over == "A" else HOVER_B if over == "B" else HOVER_NONE,
            "dwell": np.array([board.dwell(twin.time)]),
            "scores": np.array([board.scores["A"], board.scores["B"]]),
            "hand_pos": twin.site_pose("left_hand")[:3, 3].copy(),
            "holding": int(self.game.ball.holding()),
            "time": np.array([self.game.time]),
        }
        if self.obs_mode == "full":
            space = self.observation_space
            obs["qpos"] = np.clip(twin.joint_positions(), space["qpos"].low, space["qpos"].high)
            obs["qvel"] = np.clip(twin.joint_velocities(), space["qvel"].low, space["qvel"].high)
        return obs

    def snapshot(self) -> GameSnapshot:
        """The game's state now, for recorders and viewers (read-only: changing it changes nothing)."""
        if self.person is None:
            raise RuntimeError("call reset() before snapshot()")
        return self.game.snapshot()

    def command(self, utterance: str):
        """A voice command (thesis Appendix A) as an env-level event; returns the robot's ``Reply``.

        Before the first step and after the episode has ended, the robot carries the command out on the twin
        ("Bye bye" waves, "Set home" goes home, ...). While a game is running it declines (no state changes):
        the game's own actions move the hand.

        Raises:
            EnvError: ``utterance`` is not a string.
        """
        if not isinstance(utterance, str):
            raise EnvError(f"command() takes the utterance as a string, got {type(utterance).__name__}")
        if self.person is None:
            raise RuntimeError("call reset() before command()")
        return self.game.command(utterance)

    # ------------------------------------------------------------------ render
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array' or 'human'")
            return None
        if self.render_mode == "human":
            return self.view.show()
        return self.view.frame(self.person_world_points() if self.show_person else None)

    def person_world_points(self) -> tuple[np.ndarray, list[tuple[int, int]]] | None:
        """The person's latest skeleton frame in the robot (world) frame and its tracked bones (None before).

        The synthetic person stands in front of the ``kinect`` camera (:func:`envs.game.view.person_in_world`).
        """
        return person_in_world(self.twin, self.senses.person_in_camera())

    def close(self) -> None:
        self.view.close()
        self.twin.close()
        self._closed = True


def _episode_options(options: dict[str, Any] | None, rng: np.random.Generator,
                     ranges: PersonTraitRanges) -> tuple[str, str, GamePersonTraits]:  # fmt: skip
    """``reset``'s options checked, the person drawn where they leave it open: (start, preferred box, traits)."""
    options = dict(options or {})
    unknown = set(options) - {"preferred_box", "traits", "start"}
    if unknown:
        raise EnvError(f"unknown reset options {sorted(unknown)}; valid: preferred_box, traits, start")
    start = options.get("start", "gripped")
    if start not in ("gripped", "take_this"):
        raise EnvError(f"options['start'] must be 'gripped' or 'take_this', got {start!r}")
    preferred = options.get("preferred_box")
    if preferred is None:
        preferred = BOXES[int(rng.integers(2))]
    elif preferred not in BOXES:  # "" or "a" is a mistake, not "pick one at random"
        raise EnvError(f"options['preferred_box'] must be 'A', 'B' or None (random), got {preferred!r}")
    traits = options.get("traits")
    if traits is None:
        traits = sample_traits(rng, ranges)
    if not isinstance(traits, GamePersonTraits):
        raise EnvError("options['traits'] must be an envs.person.GamePersonTraits")
    return start, preferred, traits


def _check_seed(seed: Any) -> None:
    """Raise ``EnvError`` unless ``seed`` is None or an int >= 0 (numpy's seeds)."""
    if seed is None:
        return
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise EnvError(f"seed must be a non-negative int or None, got {seed!r}")
    if seed < 0:
        raise EnvError(f"seed must be a non-negative int or None (numpy's seeds), got {seed}")
