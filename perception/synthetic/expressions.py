"""What the synthetic face shows when: expression episodes driven by the mood, and upstream-classifier scores.

Each expression is a point in a small parameter space (:data:`EXPRESSIONS`, drawn by
:mod:`~perception.synthetic.face_render`). Expressions come in episodes; a mood change starts a new one at
once. Per episode, with ``e`` the person's expressiveness: neutral with probability :func:`neutral_share`
``= 0.6 - 0.4 e``, else a class from :data:`EMOTION_GIVEN_MOOD`; congruent episodes last ``0.5 s + Gamma(2,
0.6 s)``, ones against the mood ``0.3 s + Gamma(2, 0.15 s)`` at 0.6 of the intensity, neutral stretches
longer for impassive people; intensity ``0.45 + 0.55 e`` plus noise. Why these numbers:
``docs/synthetic_person.md``.
"""

from __future__ import annotations

import numpy as np

from perception.streams.face import N_CLASSES
from perception.thesis import FER_CLASSES, NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS

__all__ = ["EMOTION_GIVEN_MOOD", "EXPRESSIONS", "PARAM_NAMES", "ExpressionProcess", "expression_params",
           "neutral_share", "upstream_scores"]

_C = {name: i for i, name in enumerate(FER_CLASSES)}

# Expression parameters: brow_raise, brow_tilt (+ inner ends down), eye_open, mouth_curve (+ corners up),
# mouth_open, mouth_width, wrinkle (disgust nose wrinkles + lip asymmetry), cheek (smile lines).
PARAM_NAMES = (
    "brow_raise",
    "brow_tilt",
    "eye_open",
    "mouth_curve",
    "mouth_open",
    "mouth_width",
    "wrinkle",
    "cheek",
)
EXPRESSIONS: dict[str, np.ndarray] = {
    "angry": np.array([-0.6, 1.0, 0.75, -0.15, 0.0, 0.80, 0.0, 0.0]),
    "disgust": np.array([-0.35, 0.45, 0.55, -0.45, 0.10, 0.90, 1.0, 0.0]),
    "fear": np.array([0.75, -0.75, 1.40, -0.25, 0.55, 1.20, 0.0, 0.0]),
    "happy": np.array([0.10, 0.0, 0.80, 1.0, 0.25, 1.25, 0.0, 1.0]),
    "sad": np.array([0.05, -0.9, 0.75, -0.9, 0.0, 0.90, 0.0, 0.0]),
    "surprise": np.array([1.0, 0.0, 1.50, 0.0, 1.00, 0.60, 0.0, 0.0]),
    "neutral": np.array([0.0, 0.0, 1.00, 0.0, 0.00, 1.00, 0.0, 0.0]),
}
_EXPR = np.stack([EXPRESSIONS[c] for c in FER_CLASSES])  # (7, 8) in FER order
_EXPR.setflags(write=False)
_NEUTRAL = _C["neutral"]

# Class of an *emotional* (non-neutral) expression episode given the mood; rows positive / negative, FER
# order.
# Neutral episodes are drawn first (a share that falls with expressiveness, see neutral_share).
EMOTION_GIVEN_MOOD = np.array(
    [
        # angry disgust fear happy sad  surprise neutral
        [0.015, 0.010, 0.015, 0.700, 0.020, 0.240, 0.0],  # positive: 6 % against the mood
        [0.200, 0.130, 0.160, 0.040, 0.450, 0.020, 0.0],  # negative: 6 % against the mood
    ]
)
EMOTION_GIVEN_MOOD.setflags(write=False)

# Score-vector confusions: extra logit given to class j when class i is shown.
_CONFUSION = np.zeros((N_CLASSES, N_CLASSES))
for _a, _b, _w in (
    ("fear", "surprise", 1.0),
    ("surprise", "fear", 0.8),
    ("angry", "disgust", 0.9),
    ("disgust", "angry", 1.0),
    ("sad", "neutral", 1.0),
    ("neutral", "sad", 0.6),
    ("fear", "sad", 0.5),
    ("happy", "neutral", 0.5),
    ("neutral", "happy", 0.3),
    ("angry", "sad", 0.4),
):
    _CONFUSION[_C[_a], _C[_b]] = _w
_CONFUSION.setflags(write=False)

# Classes against each mood (mood 0 positive: the negative group; mood 1 negative: the positive group).
_INCONGRUENT = (frozenset(NEGATIVE_EMOTIONS), frozenset(POSITIVE_EMOTIONS))
_INCONGRUENT_INTENSITY = 0.6
# Expression episodes (module docstring): congruent ones last _EMOTION_EPISODE[0] + Gamma(shape, scale)
# seconds, incongruent ones _INCONGRUENT_EPISODE, neutral ones _NEUTRAL_EPISODE[0] + Gamma(shape, scale * (1 +
# _NEUTRAL_DULL * (1 - e))) (longer for little expressive people); a share neutral_share(e) is neutral.
_EMOTION_EPISODE = (0.5, 2.0, 0.6)  # [s]: mean 1.7 s
_INCONGRUENT_EPISODE = (0.3, 2.0, 0.15)  # [s]: mean 0.6 s (fleeting)
_NEUTRAL_EPISODE = (0.3, 2.0, 0.25)  # [s]: mean 0.8 s at e = 1
_NEUTRAL_DULL = 1.5
_NEUTRAL_P = (0.2, 0.6)  # share of neutral episodes at e = 1 and at e = 0
_EPISODE_MAX = 6.0  # [s]
_ONSET = 0.15  # ramp from neutral to full intensity [s]
_BLINK_RATE = 0.25  # blinks per second
_BLINK_LEN = 0.12  # [s]


def expression_params(expression: int | np.ndarray, intensity: float) -> np.ndarray:
    """Drawing parameters (8,) of a FER class or of parameters (8,), blended from neutral by ``intensity``."""
    if isinstance(expression, (int, np.integer)):
        if not 0 <= int(expression) < N_CLASSES:
            raise ValueError(f"expression class must be in 0..{N_CLASSES - 1}, got {expression}")
        target = _EXPR[int(expression)]
    else:
        target = np.asarray(expression, dtype=np.float64)
        if target.shape != (len(PARAM_NAMES),):
            raise ValueError(
                f"expression parameters must have shape ({len(PARAM_NAMES)},), got {target.shape}"
            )
    return _EXPR[_NEUTRAL] + float(intensity) * (target - _EXPR[_NEUTRAL])


def neutral_share(expressiveness: float) -> float:
    """Share of a person's expression episodes that are neutral: ``0.6`` at expressiveness 0, ``0.2`` at 1."""
    lo, hi = _NEUTRAL_P
    return hi - (hi - lo) * float(expressiveness)


def _emotion_probs(mood: int, expressiveness: float) -> np.ndarray:
    """P(shown class of the next episode | mood, expressiveness): less expressive people show neutral more."""
    pn = neutral_share(expressiveness)
    p = EMOTION_GIVEN_MOOD[mood] * ((1.0 - pn) / EMOTION_GIVEN_MOOD[mood].sum())
    p[_NEUTRAL] += pn
    return p / p.sum()


def _episode_duration(
    rng: np.random.Generator, shown: int, incongruent: bool, expressiveness: float
) -> float:
    """Length of an expression episode [s] (see the module docstring)."""
    if shown == _NEUTRAL:
        lo, shape, scale = _NEUTRAL_EPISODE
        scale *= 1.0 + _NEUTRAL_DULL * (1.0 - expressiveness)
    elif incongruent:
        lo, shape, scale = _INCONGRUENT_EPISODE
    else:
        lo, shape, scale = _EMOTION_EPISODE
    return float(min(lo + rng.gamma(shape, scale), _EPISODE_MAX))


def upstream_scores(
    shown: np.ndarray, strength: np.ndarray, expressiveness: float, rng: np.random.Generator
) -> np.ndarray:
    """Noisy FER score vectors (M, 7) peaked on ``shown`` (M,) with ``strength`` (M,) in [0, 1]."""
    m = shown.shape[0]
    # One draw per frame (8 normals) so that chunked and unchunked calls consume the stream alike.
    z = rng.standard_normal((m, N_CLASSES + 1))
    margin = 0.8 + 3.6 * strength * (0.35 + 0.65 * expressiveness)
    logits = 0.75 * z[:, :N_CLASSES]
    logits += _CONFUSION[shown] * np.clip(0.9 + 0.2 * z[:, N_CLASSES:], 0.5, 1.3)
    logits[np.arange(m), shown] += margin
    logits -= logits.max(axis=1, keepdims=True)
    e = np.exp(logits)
    return e / e.sum(axis=1, keepdims=True)


class ExpressionProcess:
    """The expression a face shows, frame by frame, for a mood: episodes, their onset ramp, and blinks.

    Args:
        rng: Random source (the episodes and the blinks).
        expressiveness: The person's expressiveness in [0, 1].
    """

    def __init__(self, rng: np.random.Generator, expressiveness: float) -> None:
        self._rng = rng
        self.expressiveness = expressiveness
        self._episode_left = 0.0  # [s]
        self._episode_age = 0.0  # [s]
        self._shown = _NEUTRAL
        self._intensity = 1.0
        self._mood = -1
        self._blink_left = 0.0  # [s]
        self.n_episodes = 0  # count of expression episodes begun

    def _new_episode(self, mood: int) -> None:
        rng, e = self._rng, self.expressiveness
        self._shown = int(rng.choice(N_CLASSES, p=_emotion_probs(mood, e)))
        incongruent = self._shown in _INCONGRUENT[mood]
        self._episode_left = _episode_duration(rng, self._shown, incongruent, e)
        self._episode_age = 0.0
        self.n_episodes += 1
        self._intensity = float(np.clip(0.45 + 0.55 * e + rng.normal(0, 0.12), 0.3, 1.0))
        if incongruent:
            # Expressions against the mood are fleeting and weak (a smile while telling a sad story).
            self._intensity *= _INCONGRUENT_INTENSITY
        self._mood = mood

    def frames(self, mood: int, n: int, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The next ``n`` frames, ``dt`` [s] apart, in ``mood``.

        Returns:
            ``(shown, strength, blink, episode)``: the shown FER class (n,), its intensity (n,) (1 for
            neutral), the eye-open factor (n,) and the episode number (n,) of each frame.
        """
        rng = self._rng
        shown = np.empty(n, np.int64)
        strength = np.empty(n)
        blink = np.empty(n)
        episode = np.empty(n, np.int64)
        for i in range(n):
            if mood != self._mood:
                # A mood change ends the current episode: the face follows the mood promptly.
                self._new_episode(mood)
            elif self._episode_left <= 0:
                self._new_episode(mood)
            ramp = min(self._episode_age / _ONSET, 1.0)
            shown[i] = self._shown
            episode[i] = self.n_episodes
            strength[i] = 1.0 if self._shown == _NEUTRAL else self._intensity * ramp
            if self._blink_left <= 0 and rng.random() < _BLINK_RATE * dt:
                self._blink_left = _BLINK_LEN
            blink[i] = 0.15 if self._blink_left > 0 else 1.0
            self._blink_left -= dt
            self._episode_left -= dt
            self._episode_age += dt
        return shown, strength, blink, episode
