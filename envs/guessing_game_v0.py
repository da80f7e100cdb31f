"""The thesis' guessing game (4.2.2) as a Gymnasium environment: read the person's mood, drop the ball in a box."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from envs.errors import EnvError
from envs.physics import CpuPhysics, control_start_times
from envs.person import BOXES, GamePerson, GamePersonTraits, PersonTraitRanges, sample_traits
from perception.streams.synthetic_face import RealFaceBank
from perception.thesis import KINECT_JOINTS, STATE_PERIOD
from seamless_sim import model, motions, robot
from seamless_sim.profiles import MIN_JERK_PEAK_SPEED, min_jerk
from seamless_sim.twin import Twin

__all__ = ["GameConfig", "GameSnapshot", "GuessingGameEnv"]

_MAX_TIME = 1.0e4  # [s] observation bound of game times (episodes end after at most a few minutes)
_MAX_SCORE = 1.0e5  # [points] observation bound of the scores (2 points per 100 ms for 10^4 s)
# Observation body-state and mood codes for "nothing decoded yet".
NO_STATE = 10
NO_MOOD = 2
HOVER_A, HOVER_B, HOVER_NONE = 0, 1, 2
ACTION_A, ACTION_B, ACTION_RELEASE = 0, 1, 2
_clip = np._core.umath.clip  # the ufunc np.clip calls (its Python wrapper costs more than a small call)


def _norm3(v: np.ndarray) -> float:
    """``float(np.linalg.norm(v))`` of a contiguous 1-D float64 array, bit for bit (norm = sqrt(v.dot(v)))."""
    return math.sqrt(v.dot(v))


@dataclass(frozen=True)
class GameConfig:
    """Rules and timing of the game (the thesis fixes only the 80-point threshold).

    Attributes:
        decision_period: Game time per ``step`` [s] (a multiple of the 100 ms perception step).
        points_per_step: Score change per 100 ms of decoded mood over a box (+ positive, - negative).
        threshold: Score at which the thesis' robot drops the ball (80 points, thesis 4.2.2).
        settle_time: The hand counts as over a box only after resting there this long [s], so that a
            mood still meant for the previous box is not credited to this one.
        hover_clearance: Height of the ball's bottom above the box rim while hovering [m].
        time_cost: Reward per second of game time (negative: a small cost).
        max_game_time: Truncation time [s] (the registered ``max_episode_steps`` matches the default).
        settle_ball_time: After a release, the ball counts as at rest after this long below 2 cm/s [s].
        scoring: ``"hovered"``: a decoded mood changes only the score of the box the hand is over (the thesis'
            words, 4.2.2); ``"zero_sum"``: it also changes the other box's score by the opposite amount, reading
            "the person does not want this box" as "the person wants the other one" in a two-box game.
        physics_timestep: Physics and servo-loop period [s]. 2 ms (500 Hz) instead of the twin's 1 ms doubles
            the game's speed; the servos are continuous-time PIDs and their 30 deg step responses agree within
            1 % at both rates (README), and the grasp and the drops behave the same.
    """

    decision_period: float = 0.5
    points_per_step: float = 2.0
    threshold: float = 80.0
    settle_time: float = 2.5
    hover_clearance: float = 0.09
    time_cost: float = 0.01
    max_game_time: float = 120.0
    settle_ball_time: float = 0.3
    scoring: str = "zero_sum"
    physics_timestep: float = 0.002

    def __post_init__(self) -> None:
        if not (math.isfinite(self.physics_timestep) and 0.0 < self.physics_timestep <= 0.005):
            raise EnvError(f"GameConfig.physics_timestep must be in (0, 0.005] s, got {self.physics_timestep}")
        if self.scoring not in ("hovered", "zero_sum"):
            raise EnvError(f"GameConfig.scoring must be 'hovered' or 'zero_sum', got {self.scoring!r}")
        n = self.decision_period / STATE_PERIOD
        if not (n >= 1 and abs(n - round(n)) < 1e-9):
            raise EnvError(f"GameConfig.decision_period must be a positive multiple of {STATE_PERIOD} s, "
                             f"got {self.decision_period}")
        for name in ("points_per_step", "threshold", "hover_clearance", "max_game_time", "settle_ball_time"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise EnvError(f"GameConfig.{name} must be positive, got {v}")
        for name in ("time_cost", "settle_time"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise EnvError(f"GameConfig.{name} must be >= 0, got {v}")


@dataclass(frozen=True)
class GameSnapshot:
    """What a running game shows now, truth included (``GuessingGameEnv.snapshot()``; recorders read this).

    Attributes:
        game_time: Game time since the reset [s].
        p_positive: Latest filtered P(positive mood) from the HMM (0.5 before the first decided step).
        body_state: Latest body state 0..9 = A..J (Table 3-10), ``NO_STATE`` (10) before the first.
        scores: The points of box A and box B (a copy).
        decision_time: Game time of the release [s]; None before it.
        outcome: ``"A"``, ``"B"``, ``"missed"`` once the ball has come to rest, else None.
        preferred_box: The person's hidden preference.
        true_mood: The person's hidden mood now (0 positive, 1 negative).
    """

    game_time: float
    p_positive: float
    body_state: int
    scores: dict[str, float]
    decision_time: float | None
    outcome: str | None
    preferred_box: str
    true_mood: int


class _Trajectory:
    """Minimum-jerk joint-target path from ``start`` to ``goal`` (16 joints), sampled at the control rate."""

    def __init__(self, start: np.ndarray, goal: np.ndarray, t0: float, slew: np.ndarray, min_duration: float):
        self.start, self.goal, self.t0 = start.copy(), goal.copy(), t0
        peak = MIN_JERK_PEAK_SPEED * np.abs(goal - start) / slew  # no joint's peak speed above its slew limit
        self.duration = max(min_duration, float(peak.max(initial=0.0)))

    def __call__(self, t: float) -> np.ndarray:
        return self.sample([t])[0]

    def sample(self, times: list[float]) -> np.ndarray:
        """Targets (len(times), 16) at the given times [s]."""
        if self.duration <= 0:
            s = np.ones(len(times))
        else:
            s = min_jerk((np.asarray(times, dtype=float) - self.t0) / self.duration)
        return self.start + s[:, None] * (self.goal - self.start)

    def done(self, t: float) -> bool:
        return t >= self.t0 + self.duration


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
    use_face=True, face_stride=2, show_person=True, real_faces=None)``. ``render_mode="rgb_array"`` renders ``camera``
    (``front``, ``kinect``, ``overview``, ``side``) with the person's tracked skeleton drawn in front of the
    Kinect (``show_person``); ``"human"`` opens MuJoCo's viewer (needs a display). ``face_images=False`` gives
    the person's FER scores directly (an upstream classifier), which skips the face CNN; ``face_stride=k``
    classifies the face of every k-th 100 ms step; ``use_body`` / ``use_face`` switch the perception channels
    off. The person's faces are cartoons, read by the CNN trained on them (``FaceClassifier.load("synthetic")``);
    ``real_faces=RealFaceBank.from_fer2013(DIR)`` shows real FER2013 photographs of the same expressions instead,
    read by the real-camera CNN (``"fer2013"``): the sim-to-real experiment ``experiments/face_sim2real.py``.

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
    """

    # One rendered frame per step: 2 fps for the default 0.5 s step (an instance with another
    # ``decision_period`` carries its own ``metadata["render_fps"] = 1 / dt``), so RecordVideo plays in real time.
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 2}

    def __init__(self, render_mode: str | None = None, *, obs_mode: str = "default", camera: str = "front",
                 width: int = 480, height: int = 360, config: GameConfig | None = None,
                 person_ranges: PersonTraitRanges | None = None, face_images: bool = True, use_body: bool = True,
                 use_face: bool = True, face_stride: int = 2, show_person: bool = True,
                 real_faces: RealFaceBank | None = None) -> None:  # fmt: skip
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        if obs_mode not in ("default", "full"):
            raise EnvError(f"obs_mode must be 'default' or 'full', got {obs_mode!r}")
        self.render_mode = render_mode
        self.obs_mode = obs_mode
        self.camera = camera
        self.width, self.height = int(width), int(height)
        self.config = config or GameConfig()
        self.person_ranges = person_ranges or PersonTraitRanges()
        self.face_images = face_images
        self.use_body, self.use_face = use_body, use_face
        self.face_stride = int(face_stride)
        self.show_person = show_person
        if real_faces is not None and not isinstance(real_faces, RealFaceBank):
            raise EnvError("real_faces must be a perception.streams.synthetic_face.RealFaceBank or None")
        self.real_faces = real_faces
        self.twin = Twin(control_rate=100.0, timestep=self.config.physics_timestep)
        cameras = [self.twin.model.camera(i).name for i in range(self.twin.model.ncam)]
        if camera not in cameras:
            raise EnvError(f"unknown camera {camera!r}; valid: {', '.join(cameras)}")
        self._ticks_per_step = round(self.config.decision_period / STATE_PERIOD)
        fps = 1.0 / self.dt
        self.metadata = {**type(self).metadata, "render_fps": round(fps) if math.isclose(fps, round(fps)) else fps}
        self._controls_per_tick = round(STATE_PERIOD * self.twin.control_rate)
        # The physics of this one game; a vector env steps many games' physics together instead.
        self.physics = CpuPhysics([(self.twin.model, self.twin.data)], self.twin.n_substeps)
        self._target_lo, self._target_hi = self.twin.lower.copy(), self.twin.upper.copy()
        self._target_res = self.twin.resolution.copy()
        self._actuators = np.array([self.twin.model.actuator(n).id for n in self.twin.joint_names])
        m = self.twin.model
        self._ball_body = m.body("ball").id
        self._ball_qadr = m.jnt_qposadr[m.joint("ball").id]
        self._ball_dadr = m.jnt_dofadr[m.joint("ball").id]
        self._box_pos = {b: self.twin.body_position(f"box_{b.lower()}") for b in BOXES}
        self._poses = motions.hover_poses(self.config.hover_clearance)
        self._gripped_state: np.ndarray | None = None
        self._viewer: Any = None  # mujoco.viewer handle in render_mode="human"
        self.action_space = spaces.Discrete(3)
        obs = {
            "p_positive": spaces.Box(0.0, 1.0, (1,), np.float64),
            "mood": spaces.Discrete(3),
            "body_state": spaces.Discrete(11),
            "hover": spaces.Discrete(3),
            "dwell": spaces.Box(0.0, _MAX_TIME, (1,), np.float64),
            "scores": spaces.Box(-_MAX_SCORE, _MAX_SCORE, (2,), np.float64),
            "hand_pos": spaces.Box(-3.0, 3.0, (3,), np.float64),
            "holding": spaces.Discrete(2),
            "time": spaces.Box(0.0, _MAX_TIME, (1,), np.float64),
        }
        if obs_mode == "full":
            obs["qpos"] = spaces.Box(self.twin.lower, self.twin.upper, dtype=np.float64)
            speed = 2.0 * np.array([robot.joint(n).spec.speed_limit for n in self.twin.joint_names])
            obs["qvel"] = spaces.Box(-speed, speed, dtype=np.float64)
        self.observation_space = spaces.Dict(obs)
        self.person: GamePerson | None = None
        # Called as tick_callback(env) after every 100 ms of game time (recorders use it for 10 Hz replays).
        self.tick_callback: Any = None

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"preferred_box", "traits", "start"}
        if unknown:
            raise EnvError(f"unknown reset options {sorted(unknown)}; valid: preferred_box, traits, start")
        start = options.get("start", "gripped")
        if start not in ("gripped", "take_this"):
            raise EnvError(f"options['start'] must be 'gripped' or 'take_this', got {start!r}")
        rng = self.np_random
        preferred = options.get("preferred_box")
        if preferred is None:
            preferred = BOXES[int(rng.integers(2))]
        elif preferred not in BOXES:  # "" or "a" is a mistake, not "pick one at random"
            raise EnvError(f"options['preferred_box'] must be 'A', 'B' or None (random), got {preferred!r}")
        traits = options.get("traits")
        if traits is None:
            traits = sample_traits(rng, self.person_ranges)
        if not isinstance(traits, GamePersonTraits):
            raise EnvError("options['traits'] must be an envs.person.GamePersonTraits")
        # One face per 100 ms step; the estimator classifies the faces of every face_stride-th step only, so
        # the person draws just those (the others' random numbers are still drawn: the same episode).
        self.person = GamePerson(rng.spawn(1)[0], preferred, traits, face_images=self.face_images,
                                 real_faces=self.real_faces,
                                 face_image_stride=max(self.face_stride, 1))  # fmt: skip
        from perception.estimator import MoodEstimator

        # Cartoon faces are read by the CNN trained on cartoons; real photographs by the real-camera CNN.
        # Loaded only when faces are images: torch is not imported for scores-only games.
        classifier = None
        if self.face_images:
            classifier = _face_classifier("fer2013" if self.real_faces is not None else "synthetic")
        self.estimator = MoodEstimator(classifier=classifier,
                                       use_body=self.use_body, use_face=self.use_face,
                                       face_stride=self.face_stride, t0=0.0)  # fmt: skip
        from seamless_sim.voice import VoiceInterface

        self.voice = VoiceInterface(self.twin)
        if start == "gripped":
            self.twin.set_state(self._gripped())
            self.voice.state = "holding"
        else:  # the episode includes the hand-over: "Hello", "Take this" from the home pose
            self.twin.reset()
            for utterance in ("Hello", "Take this"):
                self.voice.hear(utterance)
        self._traj = _Trajectory(self.twin.targets, self.twin.targets, self.twin.time, self.twin.slew_limit, 0.0)
        self._goal: str | None = None
        self._released_at: float | None = None
        self._rest_since: float | None = None
        self._outcome: str | None = None
        self._settled_over: str | None = None
        self._settled_since = 0.0
        self._over_log: list[str | None] = []  # box the hand was settled over, per 100 ms step
        self.scores = {b: 0.0 for b in BOXES}
        self._p_positive = 0.5
        self._mood = NO_MOOD
        self._body_state = NO_STATE
        self._game_t0 = self.twin.time
        self._n_steps = 0
        self._ended = False
        self._last_chunk = None
        self._pending: list = []  # person chunks not yet given to the estimator
        self._moods: list[int] = []  # moods the person showed in ticks whose streams are not rendered yet
        return self._get_obs(), self._info()

    @property
    def dt(self) -> float:
        """Game time per ``step`` [s] (``config.decision_period``), as Gymnasium's MuJoCo envs define ``dt``."""
        return self.config.decision_period

    @property
    def ticks_per_step(self) -> int:
        """100 ms ticks per ``step`` (``dt / STATE_PERIOD``)."""
        return self._ticks_per_step

    @property
    def controls_per_tick(self) -> int:
        """Servo control periods per tick (rows of :meth:`tick_controls`)."""
        return self._controls_per_tick

    @property
    def outcome(self) -> str | None:
        """``"A"``, ``"B"`` or ``"missed"`` once the dropped ball has come to rest, else None."""
        return self._outcome

    @property
    def ended(self) -> bool:
        """The episode has terminated or been truncated: ``step`` raises until ``reset``."""
        return self._ended

    def end_episode(self) -> None:
        """Mark the episode as ended by the caller (a time limit outside the env): ``step`` raises until ``reset``."""
        self._ended = True

    # Step phases: ``step`` is ``begin_step``, then per tick ``tick_controls`` -> physics -> ``tick_react`` (until
    # ``outcome`` is set), then ``perceive`` (= ``take_chunk``, the estimator's push, ``score_steps``) and
    # ``finish_step``. A vector env that steps many games' physics in one call (``envs.vector``) runs the same
    # phases, so its games stay bit-identical to this env.
    def step(self, action):
        self.begin_step(action)
        for _ in range(self._ticks_per_step):
            self.physics.step(self.tick_controls()[None])
            self.tick_react()
            if self._outcome is not None:
                break
        self.perceive()
        return self.finish_step()

    def begin_step(self, action: Any) -> None:
        """Raise unless a step may be taken now; then start the action."""
        if self.person is None:
            raise RuntimeError("call reset() before step()")
        if self._ended:
            raise RuntimeError("step() after the episode ended (terminated or truncated); call reset() first")
        self._apply_action(action)

    def finish_step(self):
        """The step's return value, once its ticks are simulated and perceived."""
        self._n_steps += 1
        reward, reward_info = self._get_rew()
        terminated = self._outcome is not None
        # The registered TimeLimit gives the same step count for the default config; this honours any config.
        truncated = not terminated and self.twin.time - self._game_t0 >= self.config.max_game_time - 1e-6
        self._ended = terminated or truncated
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), reward, terminated, truncated, {**self._info(), **reward_info}

    def validate_action(self, action: Any) -> None:
        """Raise ``EnvError`` (a ``ValueError``) for an action ``step`` would refuse (changes nothing)."""
        if not self.action_space.contains(action):
            raise EnvError(f"action must be 0 (box A), 1 (box B) or 2 (release), got {action!r}")

    def _apply_action(self, action: Any) -> None:
        """High-level action: start the move to a box, or open the gripper."""
        self.validate_action(action)
        action = int(action)
        if self._released_at is not None:
            return
        if action == ACTION_RELEASE:
            self._release()
        else:
            self._move_to(BOXES[action])

    def _get_rew(self) -> tuple[float, dict[str, float]]:
        r_time = -self.config.time_cost * self.config.decision_period
        r_outcome = 0.0
        if self._outcome is not None:
            r_outcome = 1.0 if self._outcome == self.person.preferred_box else -1.0
        return r_outcome + r_time, {"reward_outcome": r_outcome, "reward_time": r_time}

    # ----------------------------------------------------------------- internals
    def _gripped(self) -> np.ndarray:
        """The physics state with the ball gripped at the start pose (computed once per process, then reused)."""
        if self._gripped_state is None:
            self._gripped_state = motions.gripped_state(self.config.hover_clearance, self.config.physics_timestep)
        return self._gripped_state

    def _move_to(self, box: str) -> None:
        if self._goal == box:
            return
        self._goal = box
        now = self.twin.time
        self._traj = _Trajectory(self.twin.targets, self._poses[box], now, self.twin.slew_limit, 0.6)

    def _release(self) -> None:
        self._released_at = self.twin.time
        goal = self.twin.targets.copy()
        goal[self.twin.joint_names.index("left_grip")] = 0.0
        self._traj = _Trajectory(self._traj(self.twin.time), goal, self.twin.time, self.twin.slew_limit, 0.0)

    def _ball_over(self) -> str | None:
        """Box whose footprint the ball is above (for the person), or None."""
        p = self.twin.data.xpos[self._ball_body]
        for b, c in self._box_pos.items():
            if abs(p[0] - c[0]) < model.BOX_INNER_HALF and abs(p[1] - c[1]) < model.BOX_INNER_HALF:
                return b
        return None

    def _holding(self) -> bool:
        return self._released_at is None and self._ball_near_hand()

    def tick_controls(self) -> np.ndarray:
        """Actuator controls (n_controls, nu) of the next 100 ms tick: the trajectory at each control period.

        Row k is what ``Twin.set_targets(traj(t_k + dt), clip=True)`` writes before control period k (clipped
        into the joint limits, rounded to whole hall counts), computed for the whole tick at once.
        """
        twin = self.twin
        d = twin.data
        times = control_start_times(d.time, twin.model.opt.timestep, twin.n_substeps, self._controls_per_tick)
        dt = twin.dt
        q = self._traj.sample([t + dt for t in times])
        if not np.isfinite(q).all():
            raise ValueError("servo targets became non-finite")
        lo, hi = self._target_lo, self._target_hi
        q = _clip(q, lo, hi)  # np.clip's ufunc without its Python wrapper: the same values
        if twin.quantize_targets:
            q = _clip(np.round(q / self._target_res) * self._target_res, lo, hi)
        ctrl = np.empty((len(times), d.ctrl.shape[0]))
        ctrl[:] = d.ctrl
        ctrl[:, self._actuators] = q
        return ctrl

    def tick_react(self) -> None:
        """After a tick's physics: settling over a box, the person's reaction, the ball's outcome."""
        twin = self.twin
        # Settled over a box = the held ball is above the box's footprint and almost still.
        over = None
        if self._released_at is None:
            speed = _norm3(twin.data.qvel[self._ball_dadr : self._ball_dadr + 3])
            if speed < 0.05:
                over = self._ball_over()
        if over != self._settled_over:
            self._settled_over, self._settled_since = over, twin.time
        scored = over if over is not None and twin.time - self._settled_since >= self.config.settle_time else None
        self._over_log.append(scored)
        self._moods.append(self.person.react(self._ball_over() if self._released_at is None else None))
        if self.tick_callback is not None:  # a recorder sees the person's streams tick by tick
            self._render_person()
        self._check_ball()
        if self.tick_callback is not None:
            self.tick_callback(self)

    def _render_person(self) -> None:
        """Render the person's streams of the ticks since the last call (one call: the same frames as tick by tick)."""
        if self._moods:
            chunk = self.person.render(self._moods)
            self._moods = []
            self._last_chunk = chunk
            self._pending.append(chunk)

    def take_chunk(self):
        """The person's streams not yet given to the estimator (one ``PersonChunk``), or None."""
        self._render_person()
        if not self._pending:
            return None
        from perception.streams.person import PersonChunk

        chunk = self._pending[0] if len(self._pending) == 1 else PersonChunk.concatenate(self._pending)
        self._pending = []
        return chunk

    def perceive(self) -> None:
        """Feed the person's streams since the last call to the mood estimator and score its decided steps.

        Called once per env step: the person's streams of the decision period are rendered in one call, the
        estimator batches their skeleton frames and faces (one face-CNN call), and each decided 100 ms step is
        credited to the box the hand was over then.
        """
        chunk = self.take_chunk()
        if chunk is not None:
            self.score_steps(self.estimator.push(chunk.skeleton, chunk.faces))

    def score_steps(self, est: Any) -> None:
        """Score the steps the estimator has just decided (``est``: the ``MoodEstimate`` of its push)."""
        first = self.estimator.n_steps - len(est)
        for k in range(len(est)):
            p = float(est.p_positive[k])
            box = self._over_log[first + k] if first + k < len(self._over_log) else None
            if box is not None:
                delta = self.config.points_per_step * (1.0 if p >= 0.5 else -1.0)
                self.scores[box] += delta
                if self.config.scoring == "zero_sum":
                    self.scores["B" if box == "A" else "A"] -= delta
            self._p_positive = p
            self._mood = 0 if p >= 0.5 else 1
            s = int(est.states[k])
            self._body_state = s if s >= 0 else NO_STATE

    def _ball_near_hand(self) -> bool:
        d = self.twin.data
        return _norm3(d.xpos[self._ball_body] - d.site_xpos[self.twin._site["left_hand"]]) < 0.08

    def _check_ball(self) -> None:
        """Detect a slip or the end of a drop: the ball at rest away from the hand, or 5 s after the release."""
        if self._released_at is None:
            if self._ball_near_hand():
                return
            self._released_at = self.twin.time  # slipped out of the hand: counts as a release
        d = self.twin.data
        speed = _norm3(d.qvel[self._ball_dadr : self._ball_dadr + 3])
        if speed < 0.02 and not self._ball_near_hand():
            self._rest_since = self._rest_since if self._rest_since is not None else self.twin.time
            if self.twin.time - self._rest_since >= self.config.settle_ball_time:
                self._outcome = self._where_ball()
        else:
            self._rest_since = None
        if self.twin.time - self._released_at > 5.0:  # still rolling (or stuck in the hand) after 5 s
            self._outcome = self._where_ball()

    def _where_ball(self) -> str:
        p = self.twin.data.xpos[self._ball_body]
        for b, c in self._box_pos.items():
            inside = (abs(p[0] - c[0]) < model.BOX_INNER_HALF and abs(p[1] - c[1]) < model.BOX_INNER_HALF
                      and p[2] < c[2] + model.BOX_HEIGHT)  # fmt: skip
            if inside:
                return b
        return "missed"

    def _get_obs(self) -> dict[str, Any]:
        twin = self.twin
        over = self._settled_over
        obs: dict[str, Any] = {
            "p_positive": np.array([self._p_positive]),
            "mood": int(self._mood),
            "body_state": int(self._body_state),
            "hover": HOVER_A if over == "A" else HOVER_B if over == "B" else HOVER_NONE,
            "dwell": np.array([twin.time - self._settled_since if over is not None else 0.0]),
            "scores": np.array([self.scores["A"], self.scores["B"]]),
            "hand_pos": twin.site_pose("left_hand")[:3, 3].copy(),
            "holding": int(self._holding()),
            "time": np.array([twin.time - self._game_t0]),
        }
        if self.obs_mode == "full":
            space = self.observation_space
            obs["qpos"] = np.clip(twin.joint_positions(), space["qpos"].low, space["qpos"].high)
            obs["qvel"] = np.clip(twin.joint_velocities(), space["qvel"].low, space["qvel"].high)
        return obs

    def _info(self) -> dict[str, Any]:
        released = None if self._released_at is None else self._released_at - self._game_t0
        return {
            "preferred_box": self.person.preferred_box if self.person else None,
            "outcome": self._outcome,
            "decision_time": released,
            "true_mood": self.person.mood if self.person else None,
            "scores": dict(self.scores),
            "traits": {f.name: float(getattr(self.person.traits, f.name)) for f in fields(self.person.traits)}
            if self.person
            else {},
        }

    def snapshot(self) -> GameSnapshot:
        """The game's state now, for recorders and viewers (read-only: changing it changes nothing)."""
        if self.person is None:
            raise RuntimeError("call reset() before snapshot()")
        return GameSnapshot(
            game_time=self.twin.time - self._game_t0,
            p_positive=self._p_positive,
            body_state=self._body_state,
            scores=dict(self.scores),
            decision_time=None if self._released_at is None else self._released_at - self._game_t0,
            outcome=self._outcome,
            preferred_box=self.person.preferred_box,
            true_mood=self.person.mood,
        )

    def command(self, utterance: str):
        """A voice command (thesis Appendix A) as an env-level event; returns the robot's ``Reply``.

        Before the first step and after the episode has ended, the robot carries the command out on the twin
        ("Bye bye" waves, "Set home" goes home, ...). While a game is running it declines (no state changes):
        the game's own actions move the hand.
        """
        from seamless_sim.voice import Reply

        if self.person is None:
            raise RuntimeError("call reset() before command()")
        if self._n_steps > 0 and self._outcome is None:
            return Reply("I am playing the guessing game; let me finish first.", None, False)
        return self.voice.hear(utterance)

    # ------------------------------------------------------------------ render
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array' or 'human'")
            return None
        callback = _person_drawer(self) if self.show_person else None
        if self.render_mode == "human":
            return self._show()
        return self.twin.render(self.camera, width=self.width, height=self.height, scene_callback=callback)

    def _show(self) -> None:
        """render_mode="human": MuJoCo's interactive viewer (needs a display), synced every call."""
        import os

        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise RuntimeError("render_mode='human' needs a display (DISPLAY is not set); use 'rgb_array'")
        if self._viewer is None:
            import mujoco.viewer

            self._viewer = mujoco.viewer.launch_passive(self.twin.model, self.twin.data)
        self._viewer.sync()

    def person_world_points(self) -> tuple[np.ndarray, list[tuple[int, int]]] | None:
        """The person's latest skeleton frame in the robot (world) frame, and its tracked bones.

        The synthetic person stands in front of the ``kinect`` camera; Kinect camera space (x right, y up,
        z away from the camera) maps onto the MuJoCo camera frame (x right, y up, looking along -z).

        Returns:
            (25, 3) joint positions [m] and the list of (i, j) bones with both ends tracked; None before the
            first frame.
        """
        chunk = self._last_chunk
        if chunk is None or len(chunk.skeleton.t) == 0:
            return None
        xyz = chunk.skeleton.xyz[-1]
        tracked = chunk.skeleton.tracked[-1]
        d = self.twin.data
        cam = self.twin.model.camera("kinect").id
        R = d.cam_xmat[cam].reshape(3, 3)
        world = d.cam_xpos[cam] + (np.nan_to_num(xyz) * [1.0, 1.0, -1.0]) @ R.T
        return world, [(a, b) for a, b in BONES if tracked[a] and tracked[b]]

    def close(self) -> None:
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
        self.twin.close()




@functools.cache
def _face_classifier(name: str):
    """A shipped face CNN by name, loaded once per process, one torch thread (one env per core)."""
    from perception.face import FaceClassifier

    return FaceClassifier.load(name, num_threads=1)


_BONE_NAMES = (
    ("SpineBase", "SpineMid"), ("SpineMid", "SpineShoulder"), ("SpineShoulder", "Neck"), ("Neck", "Head"),
    ("SpineShoulder", "ShoulderLeft"), ("ShoulderLeft", "ElbowLeft"), ("ElbowLeft", "WristLeft"),
    ("WristLeft", "HandLeft"), ("HandLeft", "HandTipLeft"), ("WristLeft", "ThumbLeft"),
    ("SpineShoulder", "ShoulderRight"), ("ShoulderRight", "ElbowRight"), ("ElbowRight", "WristRight"),
    ("WristRight", "HandRight"), ("HandRight", "HandTipRight"), ("WristRight", "ThumbRight"),
    ("SpineBase", "HipLeft"), ("HipLeft", "KneeLeft"), ("KneeLeft", "AnkleLeft"), ("AnkleLeft", "FootLeft"),
    ("SpineBase", "HipRight"), ("HipRight", "KneeRight"), ("KneeRight", "AnkleRight"), ("AnkleRight", "FootRight"),
)  # fmt: skip
BONES = tuple((KINECT_JOINTS.index(a), KINECT_JOINTS.index(b)) for a, b in _BONE_NAMES)  # Kinect V2 skeleton


def _person_drawer(env: GuessingGameEnv):
    """A scene callback drawing the person's latest skeleton as capsules in front of the kinect camera."""
    import mujoco

    pts = env.person_world_points()
    if pts is None:
        return None
    world, bones = pts

    def draw(scene: Any) -> None:
        for a, b in bones:
            if scene.ngeom >= scene.maxgeom:
                break
            g = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.zeros(9),
                                np.array([0.95, 0.75, 0.55, 1.0], dtype=np.float32))  # fmt: skip
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.03, world[a], world[b])
            scene.ngeom += 1

    return draw
