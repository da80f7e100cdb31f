"""A Kinect V2 joint-noise model fitted to real recordings: coloured jitter plus glitch episodes.

Each joint belongs to a group (:data:`JOINT_GROUPS`: torso and head, elbows, wrists, hands with hand tips and
thumbs, legs). Its position error is the sum of

* **jitter**: an AR(1) process per axis, stationary SD ``sigma`` [m], lag-one correlation ``rho`` per frame
  (so its spectrum falls off above a few hertz like the real one, unlike white noise);
* **glitches**: episodes that start with probability ``glitch_rate`` per frame and last a geometric number of
  frames with mean ``glitch_frames``; during an episode the joint is displaced by an offset drawn from
  N(0, ``glitch_sigma``^2) per axis and redrawn with probability ``redraw`` each frame. These are the jumps of
  "inferred" Kinect joints (NTU tracking state 1), which flicker on and off and sit centimetres away from
  the limb; the joint stays *tracked*, as the NTU reader counts inferred joints by default.

:meth:`KinectNoise.fitted` holds the parameters that ``experiments/kinect_noise.py`` fitted to the still
joints of the five public NTU RGB+D sample recordings (rates and lengths of the glitch episodes from the
inferred runs, ``rho`` from the lag-one correlation of the residual, ``sigma`` and ``glitch_sigma`` so that
the median and 90th percentile of the frame-to-frame speed of still joints match); that script prints the
real and synthetic figures and writes the comparison plot. :meth:`KinectNoise.white` is the first
version's model (independent Gaussian noise per frame, joint and axis).

:class:`KinectNoiseProcess` draws the errors frame by frame from three child streams of its generator, so
chunks of any size give the same errors as one long call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from perception.errors import PerceptionError
from perception.streams.skeleton import JOINT_INDEX, N_JOINTS
from perception.thesis import KINECT_FPS, KINECT_JOINTS

__all__ = [
    "JOINT_GROUPS",
    "SENSOR_RATE_LIMITS",
    "GroupNoise",
    "KinectNoise",
    "KinectNoiseProcess",
    "KinectTracking",
    "check_sensor_rates",
    "resolve_kinect_noise",
]

# Tracking dropouts.
_HAND_GROUPS = (
    ("WristLeft", "HandLeft", "HandTipLeft", "ThumbLeft"),
    ("WristRight", "HandRight", "HandTipRight", "ThumbRight"),
)
_LIMB_JOINTS = (
    "ElbowLeft", "ElbowRight", "KneeLeft", "KneeRight", "AnkleLeft", "AnkleRight", "FootLeft", "FootRight",
)  # fmt: skip
_FLAKY_JOINTS = ("HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight")

JOINT_GROUPS: dict[str, tuple[str, ...]] = {
    "torso": ("SpineBase", "SpineMid", "Neck", "Head", "SpineShoulder", "ShoulderLeft", "ShoulderRight",
              "HipLeft", "HipRight"),
    "elbows": ("ElbowLeft", "ElbowRight"),
    "wrists": ("WristLeft", "WristRight"),
    "hands": ("HandLeft", "HandRight", "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight"),
    "legs": ("KneeLeft", "KneeRight", "AnkleLeft", "AnkleRight", "FootLeft", "FootRight"),
}  # fmt: skip


@dataclass(frozen=True)
class GroupNoise:
    """Noise of one joint group (module docstring).

    Attributes:
        sigma: Jitter SD per axis [m].
        rho: Jitter lag-one correlation per 30 Hz frame, in [0, 1).
        glitch_rate: Probability per frame that a glitch episode starts, in [0, 1].
        glitch_frames: Mean episode length [frames], >= 1.
        glitch_sigma: Offset SD per axis during an episode [m].
        redraw: Probability per frame that the offset is redrawn within an episode, in [0, 1].
    """

    sigma: float
    rho: float = 0.0
    glitch_rate: float = 0.0
    glitch_frames: float = 1.0
    glitch_sigma: float = 0.0
    redraw: float = 0.0

    def __post_init__(self) -> None:
        checks = (
            ("sigma", self.sigma, 0.0, 0.1),
            ("rho", self.rho, 0.0, 0.999),
            ("glitch_rate", self.glitch_rate, 0.0, 1.0),
            ("glitch_frames", self.glitch_frames, 1.0, 1e4),
            ("glitch_sigma", self.glitch_sigma, 0.0, 0.5),
            ("redraw", self.redraw, 0.0, 1.0),
        )
        for name, v, lo, hi in checks:
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise PerceptionError(f"GroupNoise.{name}: expected a number in [{lo}, {hi}], got {v!r}")


@dataclass(frozen=True)
class KinectNoise:
    """Joint noise per group; every group of :data:`JOINT_GROUPS` must be given.

    Attributes:
        groups: Group name -> :class:`GroupNoise`.
    """

    groups: dict[str, GroupNoise] = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = sorted(set(JOINT_GROUPS) - set(self.groups))
        extra = sorted(set(self.groups) - set(JOINT_GROUPS))
        if missing or extra:
            raise PerceptionError(
                f"KinectNoise: groups must be exactly {', '.join(JOINT_GROUPS)}; missing {missing}, unknown {extra}"
            )

    @classmethod
    def white(cls, std: float) -> KinectNoise:
        """Independent Gaussian noise of ``std`` [m] per frame, joint and axis (the first version's model)."""
        return cls({g: GroupNoise(sigma=float(std)) for g in JOINT_GROUPS})

    @classmethod
    def fitted(cls) -> KinectNoise:
        """The model fitted to the NTU RGB+D sample recordings (``experiments/kinect_noise.py``)."""
        return cls(dict(_FITTED))

    def scaled(self, factor: float) -> KinectNoise:
        """Every SD (jitter and glitch offsets) times ``factor``."""
        return KinectNoise(
            {
                g: GroupNoise(
                    sigma=p.sigma * factor,
                    rho=p.rho,
                    glitch_rate=p.glitch_rate,
                    glitch_frames=p.glitch_frames,
                    glitch_sigma=p.glitch_sigma * factor,
                    redraw=p.redraw,
                )  # fmt: skip
                for g, p in self.groups.items()
            }
        )

    def per_joint(self) -> dict[str, np.ndarray]:
        """Parameters as arrays over the 25 Kinect joints (name -> (25,))."""
        out = {n: np.zeros(len(KINECT_JOINTS)) for n in GroupNoise.__dataclass_fields__}
        for g, names in JOINT_GROUPS.items():
            p = self.groups[g]
            for name in names:
                j = KINECT_JOINTS.index(name)
                for key in out:
                    out[key][j] = getattr(p, key)
        return out


# Fitted by experiments/kinect_noise.py (stage 1: grid search on a simulated still joint) on the still joints of
# the five NTU RGB+D sample files; the torso was then adjusted by hand on synthetic persons (whose own head nods
# and sway raise the still-torso median): stage 1 gave sigma 0.00121, glitch_rate 0.0082, glitch_sigma 0.0291,
# which read median x1.39 / p90 x0.75 of the real ones on the persons. The script's JSON has the real and the
# synthetic figures. Refit on your own sensor's recordings.
_FITTED: dict[str, GroupNoise] = {
    "torso": GroupNoise(sigma=0.0008, rho=0.86, glitch_rate=0.02, glitch_frames=7.4, glitch_sigma=0.0016, redraw=1.0),
    "elbows": GroupNoise(sigma=0.0006, rho=0.51, glitch_rate=0.1011, glitch_frames=4.4, glitch_sigma=0.003, redraw=0.3),
    "wrists": GroupNoise(sigma=0.00145, rho=0.72, glitch_rate=0.0338, glitch_frames=6.2, glitch_sigma=0.0112, redraw=1.0),
    "hands": GroupNoise(sigma=0.00487, rho=0.36, glitch_rate=0.0558, glitch_frames=8.1, glitch_sigma=0.0266, redraw=0.3),
    "legs": GroupNoise(sigma=0.0005, rho=0.3, glitch_rate=0.0193, glitch_frames=8.2, glitch_sigma=0.0071, redraw=1.0),
}  # fmt: skip


class KinectNoiseProcess:
    """Stateful sampler of :class:`KinectNoise` errors, frame by frame.

    Args:
        noise: The model.
        rng: Random generator; three child streams are spawned from it once.
    """

    def __init__(self, noise: KinectNoise, rng: np.random.Generator) -> None:
        self.noise = noise
        p = noise.per_joint()
        self._sigma = p["sigma"][:, None]
        self._rho = p["rho"][:, None]
        self._innov = self._sigma * np.sqrt(1.0 - self._rho**2)
        self._g_rate = p["glitch_rate"]
        self._g_stop = 1.0 / p["glitch_frames"]
        self._g_sigma = p["glitch_sigma"][:, None]
        self._redraw = p["redraw"]
        self._r_jitter, self._r_glitch, self._r_offset = rng.spawn(3)
        n_j = len(KINECT_JOINTS)
        self._e: np.ndarray | None = None  # AR state (25, 3)
        self._on = np.zeros(n_j, dtype=bool)
        self._off = np.zeros((n_j, 3))

    def sample(self, n: int) -> np.ndarray:
        """Errors of the next ``n`` frames, shape (n, 25, 3), [m]."""
        n_j = len(KINECT_JOINTS)
        z = self._r_jitter.standard_normal((n, n_j, 3))
        u = self._r_glitch.random((n, n_j, 2))
        zo = self._r_offset.standard_normal((n, n_j, 3))
        # Everything elementwise is computed for all frames at once (the same products and comparisons); only
        # the AR recursion and the glitch on/off states run frame by frame.
        jitter = self._innov * z
        glitch = self._g_sigma * zo
        may_start = u[:, :, 0] < self._g_rate
        may_stop = u[:, :, 0] < self._g_stop
        may_redraw = u[:, :, 1] < self._redraw
        err = np.empty((n, n_j, 3))
        offs = np.empty((n, n_j, 3))
        ons = np.empty((n, n_j), dtype=bool)
        e, on, off = self._e, self._on, self._off
        for k in range(n):
            e = self._sigma * z[k] if e is None else self._rho * e + jitter[k]
            start = ~on & may_start[k]
            stop = on & may_stop[k]
            keep = on & ~stop
            new_off = start | (keep & may_redraw[k])
            on = keep | start
            off = np.where(new_off[:, None], glitch[k], off)
            err[k], offs[k], ons[k] = e, off, on
        self._e, self._on, self._off = e, on, off
        return err + np.where(ons[..., None], offs, 0.0)


class KinectTracking:
    """Untracked joints of a Kinect V2 skeleton: episodes per joint group, and single flaky frames.

    Each hand group (Wrist, Hand, HandTip, Thumb) drops out for 0.1..0.4 s at ``hand_dropout_rate`` episodes
    per second, each other limb joint for 0.1..1 s at ``limb_dropout_rate``; hand tips and thumbs also miss
    single frames with probability ``flaky_rate``. One draw per frame, in frame order, so that chunks of any
    size give the same flags.

    Args:
        rng: Random source.
        hand_dropout_rate: Untracked episodes per second of each hand group.
        limb_dropout_rate: Untracked episodes per second of each elbow/knee/ankle/foot.
        flaky_rate: Extra single-frame untracked probability of hand tips and thumbs.
        fps: Frame rate [Hz].
    """

    def __init__(self, rng: np.random.Generator, hand_dropout_rate: float, limb_dropout_rate: float,
                 flaky_rate: float, fps: float = KINECT_FPS) -> None:  # fmt: skip
        self._r_track = rng
        groups = [np.array([JOINT_INDEX[n] for n in g]) for g in _HAND_GROUPS]
        groups += [np.array([JOINT_INDEX[n]]) for n in _LIMB_JOINTS]
        self._groups = groups
        self._group_p = np.array([hand_dropout_rate] * 2 + [limb_dropout_rate] * len(_LIMB_JOINTS)) / fps
        self._group_dur = np.array([(0.1, 0.4)] * 2 + [(0.1, 1.0)] * len(_LIMB_JOINTS))
        self._group_left = np.zeros(len(groups), dtype=np.int64)  # frames left in the current episode
        self._flaky = np.array([JOINT_INDEX[n] for n in _FLAKY_JOINTS])
        self._flaky_rate = float(flaky_rate)
        self._fps = fps

    def sample(self, n: int) -> np.ndarray:
        """Tracked flags (n, 25) of the next ``n`` frames."""
        tracked = np.ones((n, N_JOINTS), dtype=bool)
        g = len(self._groups)
        # One draw per frame, in frame order, so that chunking does not change the stream.
        draws = self._r_track.random((n, 2 * g + self._flaky.size))
        u = draws[:, : 2 * g].reshape(n, g, 2)
        flaky = draws[:, 2 * g :] < self._flaky_rate
        tracked[:, self._flaky] &= ~flaky
        left = self._group_left
        lo, hi = self._group_dur[:, 0], self._group_dur[:, 1]
        for i in range(n):
            start = (left == 0) & (u[i, :, 0] < self._group_p)
            if start.any():
                dur = lo + (hi - lo) * u[i, :, 1]
                left = np.where(start, np.maximum(1, np.rint(dur * self._fps).astype(np.int64)), left)
            off = left > 0
            if off.any():
                for gi in np.flatnonzero(off):
                    tracked[i, self._groups[gi]] = False
                left = left - off
        self._group_left = left
        return tracked


# Upper bounds of a simulated sensor's rates (the lower bound is 0): white noise [m], dropped frames (a share),
# untracked episodes per second of a hand group / a limb joint, single-frame flicker of tips and thumbs (a share).
SENSOR_RATE_LIMITS: dict[str, float] = {
    "noise_std": 0.1,
    "drop_rate": 0.5,
    "hand_dropout_rate": 5.0,
    "limb_dropout_rate": 5.0,
    "flaky_rate": 0.5,
}


def check_sensor_rates(owner: str, **rates: float) -> None:
    """Check a simulated body's sensor rates against :data:`SENSOR_RATE_LIMITS`.

    Args:
        owner: The class or function the rates are for, named in the error.
        **rates: Rate name -> value; each must be a finite number in [0, its limit].

    Raises:
        PerceptionError: A rate is not a number or lies outside its range (one line naming it).
    """
    for name, v in rates.items():
        hi = SENSOR_RATE_LIMITS[name]
        if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 <= v <= hi):
            raise PerceptionError(f"{owner}: {name} must be in [0, {hi}], got {v!r}")


def resolve_kinect_noise(owner: str, kinect_noise: KinectNoise | None | str) -> KinectNoise | None:
    """The joint-noise model a simulated body asks for: ``"fitted"`` (:meth:`KinectNoise.fitted`), a model or None.

    Raises:
        PerceptionError: A string other than ``"fitted"``.
    """
    if isinstance(kinect_noise, str):
        if kinect_noise != "fitted":
            raise PerceptionError(f"{owner}: kinect_noise must be a KinectNoise, None or 'fitted'")
        return KinectNoise.fitted()
    return kinect_noise
