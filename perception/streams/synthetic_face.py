"""Seeded synthetic faces: 48x48 grey cartoon faces showing FER2013 expressions, driven by a mood sequence.

Faces are drawn with OpenCV primitives (face oval, hair, eyes with pupils, brows, nose, mouth) at twice the
output resolution with anti-aliased lines, then rotated and area-resized to 48x48, so a CNN has real shape
cues to learn. Each expression is a point in a small parameter space (:data:`EXPRESSIONS`):

========= ============================================================================
class     drawing
========= ============================================================================
angry     brows low, inner ends pulled down (slanted), narrowed eyes, tight flat mouth
disgust   lowered asymmetric brows, squint, nose wrinkles, one upper-lip corner raised
fear      brows raised and pulled together (inner ends up), wide eyes, wide open mouth
happy     smile (mouth corners up), slightly squinted eyes, lifted cheeks
sad       inner brow ends raised, eyes a little closed, frown (corners down)
surprise  brows high, eyes wide, round open mouth
neutral   level brows, open eyes, straight closed mouth
========= ============================================================================

A person (:class:`FaceTraits`) fixes face shape, skin/hair/background grey levels, camera noise and an
``expressiveness`` in [0, 1]; frames add position/scale/rotation jitter, brightness change, side lighting,
defocus blur, occasional occluders, noise and blinks.
Expression intensity blends the neutral face with the class's target, so weak expressions look like neutral.

:class:`SyntheticFace` is the stateful source used by live code (the guessing-game environment calls it every
100 ms): :meth:`SyntheticFace.step` returns the next frames for the current mood (0 = positive, 1 = negative).
Shown expressions come in **episodes**; a mood change starts a new one at once (the face follows the mood
promptly). Per episode, with ``e`` the person's expressiveness:

* **class**: neutral with probability :func:`neutral_share` ``= 0.6 - 0.4 e`` (0.6 for an impassive person,
  0.2 for a very expressive one; people often look neutral while talking, thesis 4.2), else drawn from
  :data:`EMOTION_GIVEN_MOOD` (positive mood: happy 0.70, surprise 0.24; negative mood: sad 0.45, angry 0.20,
  fear 0.16, disgust 0.13; in both, 6 % of the emotional episodes go against the mood);
* **duration**: a congruent expression lasts ``0.5 s + Gamma(2, 0.6 s)`` (mean 1.7 s; spontaneous
  expressions last about 0.5-4 s), one against the mood ``0.3 s + Gamma(2, 0.15 s)`` (mean 0.6 s: a
  fleeting smile while telling a sad story, also weaker, at 0.6 of the intensity), a neutral stretch
  ``0.3 s + Gamma(2, 0.25 s * (1 + 1.5 (1 - e)))`` (mean 0.8 s at e = 1, 1.55 s at e = 0: impassive people
  look neutral for longer), at most 6 s; the first 0.15 s ramp up from neutral;
* **intensity**: ``0.45 + 0.55 e`` plus noise (sd 0.12), clipped to 0.3..1.

Measured (tests/test_synthetic_face.py): neutral 14 % of the time at e = 0.9 and 46 % at e = 0.2.
Why these numbers (they are our design; the thesis gives no face statistics): with the first version
(neutral in 45 % of the episodes, every episode about 1.2 s, 11 % of the emotional ones against the mood, as
long as the others) a 3 s clip held no congruent expression in about a tenth of the cases and a smile in a sad
story counted as much as a sad face, which capped every decoder far below issue 3's targets (0.97 on 3 s
clips needs the face to show the mood within 3 s for nearly every person, since the body alone decides only
about 73 % of the clips). Longer congruent displays, brief incongruent ones and neutral time that grows with
impassiveness keep both failure modes (a neutral clip, a misleading face) but make them rarer;
``experiments/mood_accuracy.py`` reports the accuracy by expressiveness.

The "upstream classifier already ran" path gets score vectors: a softmax of noisy logits peaked on
the shown class, with a margin growing with expressiveness and intensity and confusions between similar
classes (fear/surprise, angry/disgust, sad/neutral): top-1 agreement with the shown class is about 0.8 for a
little expressive person (0.1) and 0.97 for a very expressive one (0.95), mean top confidence 0.5 to 0.8
(tests/test_synthetic_face.py prints them). Expressions against the mood are weaker, so each mood's own group
gets the higher mean confidence, which is what Eq. 3-6/3-7 read.

``frame_stride`` delivers only every k-th camera frame (the expression process still runs at ``fps``), so a
consumer that classifies, say, one face every 200 ms need not pay for drawing the others.
:func:`synthesize_faces` is the batch form; :func:`synthetic_face_dataset` draws class-balanced labelled
crops of many random persons for CNN training.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields
from pathlib import Path
from typing import ClassVar

import numpy as np

from perception.errors import MalformedInputError
from perception.streams.face import FACE_SIZE, N_CLASSES, FaceSequence
from perception.streams.fer2013 import read_fer2013
from perception.thesis import FER_CLASSES, NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS

__all__ = [
    "EMOTION_GIVEN_MOOD",
    "EXPRESSIONS",
    "FaceTraits",
    "RealFaceBank",
    "SyntheticFace",
    "neutral_share",
    "render_face",
    "render_scene",
    "synthesize_faces",
    "synthetic_face_dataset",
]

_C = {name: i for i, name in enumerate(FER_CLASSES)}

# Expression parameters: brow_raise, brow_tilt (+ inner ends down), eye_open, mouth_curve (+ corners up),
# mouth_open, mouth_width, wrinkle (disgust nose wrinkles + lip asymmetry), cheek (smile lines).
_PARAM_NAMES = (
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

# Class of an *emotional* (non-neutral) expression episode given the mood; rows positive / negative, FER order.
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


@dataclass(frozen=True)
class FaceTraits:
    """One synthetic person's face; every field a plain float.

    Attributes:
        expressiveness: How strongly and how often (vs neutral) the person shows emotion, in [0, 1].
        face_width: Face oval width relative to the default, in [0.8, 1.2].
        face_height: Face oval height relative to the default, in [0.85, 1.15].
        eye_spacing: Eye distance relative to the default, in [0.85, 1.15].
        eye_size: Eye size relative to the default, in [0.8, 1.25].
        mouth_y: Mouth height offset in face-box units, in [-0.04, 0.04].
        brow_thickness: Brow thickness relative to the default, in [0.7, 1.4].
        skin: Skin grey level, in [0, 255].
        hair: Hair grey level, in [0, 255].
        hair_line: Hair line height offset in face-box units, in [-0.06, 0.08] (positive = lower).
        background: Background grey level, in [0, 255].
        noise: Camera noise standard deviation, in grey levels.
    """

    expressiveness: float = 0.6
    face_width: float = 1.0
    face_height: float = 1.0
    eye_spacing: float = 1.0
    eye_size: float = 1.0
    mouth_y: float = 0.0
    brow_thickness: float = 1.0
    skin: float = 170.0
    hair: float = 50.0
    hair_line: float = 0.0
    background: float = 110.0
    noise: float = 4.0

    _RANGES: ClassVar[dict[str, tuple[float, float]]] = {
        "expressiveness": (0.0, 1.0),
        "face_width": (0.8, 1.2),
        "face_height": (0.85, 1.15),
        "eye_spacing": (0.85, 1.15),
        "eye_size": (0.8, 1.25),
        "mouth_y": (-0.04, 0.04),
        "brow_thickness": (0.7, 1.4),
        "skin": (0.0, 255.0),
        "hair": (0.0, 255.0),
        "hair_line": (-0.06, 0.08),
        "background": (0.0, 255.0),
        "noise": (0.0, 30.0),
    }

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            lo, hi = self._RANGES[f.name]
            ok = isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)
            if not (ok and lo <= v <= hi):
                raise ValueError(f"FaceTraits.{f.name} must be a number in [{lo}, {hi}], got {v!r}")

    @classmethod
    def sample(cls, rng: np.random.Generator, *, expressiveness: float | None = None) -> FaceTraits:
        """Draw a random person; ``expressiveness`` fixes that trait (else Beta(2.5, 2) ~ 0.55 mean)."""
        skin = rng.uniform(95, 215)
        # Hair and background keep some contrast to the skin so that the face outline stays visible.
        hair = float(np.clip(skin - rng.uniform(60, 150), 0, 255))
        bg_side = rng.choice([-1.0, 1.0])
        background = float(np.clip(skin + bg_side * rng.uniform(35, 110), 0, 255))
        return cls(
            expressiveness=float(rng.beta(2.5, 2.0)) if expressiveness is None else float(expressiveness),
            face_width=float(rng.uniform(0.88, 1.12)),
            face_height=float(rng.uniform(0.9, 1.1)),
            eye_spacing=float(rng.uniform(0.9, 1.1)),
            eye_size=float(rng.uniform(0.85, 1.2)),
            mouth_y=float(rng.uniform(-0.03, 0.03)),
            brow_thickness=float(rng.uniform(0.8, 1.3)),
            skin=float(skin),
            hair=hair,
            hair_line=float(rng.uniform(-0.04, 0.06)),
            background=background,
            noise=float(rng.uniform(1.5, 7.0)),
        )


# Haar box of a render_scene face relative to the drawn face box (mean of 60 detections, seed 0):
# side 0.97 of the drawn side, centre 0.06 of the side lower.
_HAAR_BOX_SCALE = 0.97
_HAAR_BOX_DY = 0.06
_SS = 2  # supersampling factor of the drawing canvas
_SHIFT = 4  # sub-pixel bits for cv2 drawing
_ONE = 1 << _SHIFT


_MOUTH_U = np.linspace(-1.0, 1.0, 9)  # lip curve parameter, corner to corner
_MOUTH_U2 = _MOUTH_U**2
_MOUTH_1MU2 = 1 - _MOUTH_U**2
for _a in (_MOUTH_U, _MOUTH_U2, _MOUTH_1MU2):
    _a.setflags(write=False)


def _p(x: float, y: float) -> tuple[int, int]:
    return round(x * _ONE), round(y * _ONE)


def _draw_face(
    canvas: np.ndarray,
    box: tuple[float, float, float],
    traits: FaceTraits,
    expr: np.ndarray,
    eye_open_scale: float,
) -> None:
    """Draw one face into ``canvas`` (grey uint8, modified in place).

    Args:
        canvas: Grey image (H, W) uint8.
        box: Face box ``(cx, cy, s)``: centre and side [px of canvas]; the oval spans about 0.84 s x 1.1 s.
        traits: The person.
        expr: Expression parameters (8,), see ``_PARAM_NAMES``.
        eye_open_scale: Blink factor in [0, 1].
    """
    import cv2

    cx, cy, s = box
    brow_raise, brow_tilt, eye_open, mouth_curve, mouth_open, mouth_width, wrinkle, cheek = expr
    skin = int(round(traits.skin))
    hair = int(round(traits.hair))
    aa = cv2.LINE_AA
    dark = max(int(traits.skin * 0.25), 0)
    mid = int(traits.skin * 0.6)

    def X(u: float) -> float:  # face-box units -> canvas px (u, v in [-0.5, 0.5] across the box)
        return cx + u * s

    def Y(v: float) -> float:
        return cy + v * s

    def L(d: float) -> int:  # length in face-box units -> shifted px
        return max(round(d * s * _ONE), 1)

    def T(d: float) -> int:  # line thickness (integer px, no shift)
        return max(round(d * s), 1)

    fw, fh = 0.42 * traits.face_width, 0.56 * traits.face_height
    # Hair: a bigger dark oval behind the top of the head, then the face oval over it.
    # Hair: an oval around the whole head; the face (skin) oval spans hair line to chin inside it.
    chin = 0.04 + fh
    top = -0.31 + traits.hair_line
    cv2.ellipse(canvas, _p(X(0), Y(0.0)), (L(fw * 1.1), L(fh * 1.06)), 0, 180, 360, hair, -1, aa, _SHIFT)
    cv2.ellipse(canvas, _p(X(0), Y(0.0)), (L(fw * 1.1), L(0.2)), 0, 0, 180, hair, -1, aa, _SHIFT)
    cv2.ellipse(
        canvas, _p(X(0), Y((top + chin) / 2)), (L(fw), L((chin - top) / 2)), 0, 0, 360, skin, -1, aa, _SHIFT
    )

    # Eye sockets: a soft darker band that also gives the Haar cascade its eye/cheek contrast.
    ex = 0.165 * traits.eye_spacing
    ey = -0.06
    esz = 0.075 * traits.eye_size
    sock = int(traits.skin * 0.82)
    for sx in (-1, 1):
        cv2.ellipse(
            canvas, _p(X(sx * ex), Y(ey)), (L(esz * 1.5), L(esz * 0.95)), 0, 0, 360, sock, -1, aa, _SHIFT
        )
    # Eyes: white of the eye and pupil; height follows eye_open (and blinks).
    open_h = max(esz * 0.55 * eye_open * eye_open_scale, 0.004)
    white = min(int(traits.skin * 0.35 + 150), 255)
    for sx in (-1, 1):
        c = _p(X(sx * ex), Y(ey))
        cv2.ellipse(canvas, c, (L(esz), L(open_h)), 0, 0, 360, white, -1, aa, _SHIFT)
        pr = min(esz * 0.5, open_h)
        cv2.circle(canvas, c, L(pr), dark, -1, aa, _SHIFT)

    # Brows: inner ends move down with brow_tilt (> 0: angry), both ends with brow_raise.
    by = ey - 0.105 - 0.075 * brow_raise
    bt = T(0.035 * traits.brow_thickness)
    for sx in (-1, 1):
        inner = (X(sx * (ex - 0.075)), Y(by + 0.055 * brow_tilt))
        outer = (X(sx * (ex + 0.085)), Y(by - 0.01 * brow_tilt))
        cv2.line(canvas, _p(*inner), _p(*outer), hair, bt, aa, _SHIFT)

    # Nose: bridge shadow and nostrils.
    cv2.line(canvas, _p(X(0.03), Y(ey + 0.04)), _p(X(0.035), Y(0.12)), mid, T(0.018), aa, _SHIFT)
    for sx in (-1, 1):
        cv2.circle(canvas, _p(X(sx * 0.035), Y(0.14)), L(0.018), mid, -1, aa, _SHIFT)
    if wrinkle > 0.05:
        wt = T(0.015)
        g = int(traits.skin * (1 - 0.3 * min(wrinkle, 1.0)))
        for sx in (-1, 1):
            for k in (0, 1):
                a = (X(sx * (0.055 + 0.02 * k)), Y(0.02 + 0.035 * k))
                b = (X(sx * (0.1 + 0.02 * k)), Y(0.05 + 0.035 * k))
                cv2.line(canvas, _p(*a), _p(*b), g, wt, aa, _SHIFT)

    # Cheek/smile lines.
    if cheek > 0.05:
        g = int(traits.skin * (1 - 0.25 * min(cheek, 1.0)))
        for sx in (-1, 1):
            cv2.ellipse(
                canvas,
                _p(X(sx * 0.17), Y(0.2)),
                (L(0.06), L(0.1)),
                0,
                90 - sx * 70,
                90 + sx * 10,
                g,
                T(0.015),
                aa,
                _SHIFT,
            )

    # Mouth: upper and lower lip curves between the corners; the opening between them is filled dark.
    my = 0.29 + traits.mouth_y
    mw = 0.13 * mouth_width
    curve = 0.075 * mouth_curve  # corner lift (+ up)
    asym = 0.05 * wrinkle  # disgust: right corner raised, left lowered
    gap = 0.13 * mouth_open
    u = _MOUTH_U
    base = Y(my) - curve * s * _MOUTH_U2 + asym * s * u  # corners lifted by `curve`, centre at my
    xs = X(0) + u * mw * s
    upper = base - gap * s * 0.35 * _MOUTH_1MU2
    lower = base + gap * s * 0.65 * _MOUTH_1MU2
    # Upper lip left to right, then lower lip right to left, in shifted px (rounding is per coordinate, so
    # each lip's points are the same rows whether rounded alone or as the opening's polygon).
    n = u.size
    poly = np.empty((2 * n, 2))
    poly[:n, 0], poly[:n, 1] = xs, upper
    poly[n:, 0], poly[n:, 1] = xs[::-1], lower[::-1]
    poly = np.round(poly * _ONE).astype(np.int32)
    if gap > 0.01:
        cv2.fillPoly(canvas, [poly], dark, aa, _SHIFT)
    lip = int(traits.skin * 0.45)
    cv2.polylines(canvas, [poly[:n]], False, lip, T(0.028), aa, _SHIFT)
    if gap > 0.01:
        cv2.polylines(canvas, [np.ascontiguousarray(poly[n:][::-1])], False, lip, T(0.022), aa, _SHIFT)


def _frame_params(rng: np.random.Generator) -> tuple[float, float, float, float, float]:
    """Per-frame jitter: dx, dy (face-box units), scale, rotation [deg], brightness gain."""
    return (
        float(rng.normal(0, 0.025)),
        float(rng.normal(0, 0.025)),
        float(np.exp(rng.normal(0, 0.04))),
        float(rng.normal(0, 4.0)),
        float(np.exp(rng.normal(0, 0.06))),
    )


_U, _V = np.meshgrid(np.linspace(-1, 1, FACE_SIZE), np.linspace(-1, 1, FACE_SIZE))
_OCCLUDE_P = 0.04  # share of crops with an occluder (a hand, a microphone)
_BLUR_P = 0.3  # share of crops with defocus blur


def _nuisance(canvas: np.ndarray, rng: np.random.Generator) -> None:
    """Occasional occluder drawn onto the supersampled canvas (in place)."""
    import cv2

    u = rng.random(6)
    if u[0] < _OCCLUDE_P:
        size = canvas.shape[0]
        c = (int(u[1] * size), int((0.35 + 0.6 * u[2]) * size))
        axes = (int((0.12 + 0.15 * u[3]) * size), int((0.08 + 0.12 * u[4]) * size))
        cv2.ellipse(canvas, c, axes, float(u[5] * 180), 0, 360, int(rng.integers(20, 236)), -1, cv2.LINE_AA)


def _lighting_and_blur(img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Side lighting (a linear brightness ramp up to +-25 %) and, sometimes, defocus blur."""
    import cv2

    u = rng.random(4)
    theta, amp = 2 * np.pi * u[0], 0.25 * u[1]
    ramp = 1.0 + amp * (np.cos(theta) * _U + np.sin(theta) * _V)
    out = img.astype(np.float32) * ramp.astype(np.float32)
    if u[2] < _BLUR_P:
        out = cv2.GaussianBlur(out, (0, 0), 0.4 + 0.6 * float(u[3]))
    return out


def _finish(img: np.ndarray, traits: FaceTraits, gain: float, rng: np.random.Generator) -> np.ndarray:
    out = img.astype(np.float32) * gain
    if traits.noise > 0:
        out += rng.normal(0.0, traits.noise, size=img.shape).astype(np.float32)
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


def _skip_face(traits: FaceTraits, rng: np.random.Generator) -> None:
    """Draw from ``rng`` exactly what ``render_face(traits, ..., rng)`` (jitter on) draws, without drawing."""
    _frame_params(rng)
    if rng.random(6)[0] < _OCCLUDE_P:  # _nuisance's occluder grey
        rng.integers(20, 236)
    rng.random(4)  # _lighting_and_blur
    if traits.noise > 0:  # _finish
        rng.normal(0.0, traits.noise, size=(FACE_SIZE, FACE_SIZE))


def render_face(
    traits: FaceTraits,
    expression: int | np.ndarray,
    rng: np.random.Generator,
    *,
    intensity: float = 1.0,
    blink: float = 1.0,
    jitter: bool = True,
) -> np.ndarray:
    """Draw one 48x48 face crop (framed like FER2013: forehead to chin).

    Args:
        traits: The person.
        expression: FER class index 0..6, or expression parameters (8,) (see :data:`EXPRESSIONS`).
        rng: Random source for jitter and noise.
        intensity: Blend between the neutral face (0) and the full expression (1).
        blink: Eye-open factor in [0, 1] (0 = closed).
        jitter: Apply per-frame nuisances: position/scale/rotation/brightness jitter, side lighting,
            defocus blur (30 % of frames) and an occluder (4 %).

    Returns:
        Grey image (48, 48) uint8.
    """
    import cv2

    params = _expression_params(expression, intensity)
    size = FACE_SIZE * _SS
    dx, dy, scale, rot, gain = _frame_params(rng) if jitter else (0.0, 0.0, 1.0, 0.0, 1.0)
    canvas = np.full((size, size), int(round(traits.background)), np.uint8)
    # Frame the face as the Haar cascade frames the faces of render_scene, so that the CNN trained on these
    # crops sees the same framing on detected crops.
    s = size / _HAAR_BOX_SCALE * scale
    cx = size / 2 + dx * s
    cy = size / 2 - _HAAR_BOX_DY * s + dy * s
    _draw_face(canvas, (cx, cy + 0.02 * s, 0.98 * s), traits, params, blink)
    if jitter:
        _nuisance(canvas, rng)
    if rot != 0.0:
        m = cv2.getRotationMatrix2D((size / 2, size / 2), rot, 1.0)
        canvas = cv2.warpAffine(
            canvas, m, (size, size), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
        )
    img = cv2.resize(canvas, (FACE_SIZE, FACE_SIZE), interpolation=cv2.INTER_AREA)
    if jitter:
        img = _lighting_and_blur(img, rng)
    return _finish(img, traits, gain, rng)


def render_scene(
    traits: FaceTraits,
    expression: int | np.ndarray,
    rng: np.random.Generator,
    *,
    frame_size: tuple[int, int] = (240, 320),
    face_size: float = 110.0,
    center: tuple[float, float] | None = None,
    intensity: float = 1.0,
    blink: float = 1.0,
) -> tuple[np.ndarray, tuple[int, int, int, int]]:
    """Draw a camera frame with one face (with neck and shoulders) for the Haar detector path.

    Args:
        traits: The person.
        expression: FER class index 0..6, or expression parameters (8,).
        rng: Random source for noise.
        frame_size: Frame ``(height, width)`` [px].
        face_size: Face box side [px] (the 48x48 crop of :func:`render_face` frames that box).
        center: Face box centre ``(x, y)`` [px]; None puts it near the upper middle.
        intensity: Blend between neutral (0) and the full expression (1).
        blink: Eye-open factor in [0, 1].

    Returns:
        The grey frame (H, W) uint8 and the face box ``(x, y, w, h)`` [px] that was drawn.
    """
    h, w = frame_size
    params = _expression_params(expression, intensity)
    if center is None:
        center = (w / 2, h * 0.45)
    canvas = np.full((h * _SS, w * _SS), int(round(traits.background)), np.uint8)
    import cv2

    s = face_size * _SS
    cx, cy = center[0] * _SS, center[1] * _SS
    # Neck and shoulders below the face.
    shirt = int(np.clip(traits.background + (60 if traits.background < 128 else -60), 0, 255))
    cv2.rectangle(
        canvas,
        (int(cx - 0.18 * s), int(cy + 0.4 * s)),
        (int(cx + 0.18 * s), int(cy + 0.9 * s)),
        int(traits.skin * 0.9),
        -1,
    )
    cv2.ellipse(canvas, (int(cx), int(cy + 1.35 * s)), (int(0.85 * s), int(0.6 * s)), 0, 180, 360, shirt, -1)
    _draw_face(canvas, (cx, cy + 0.02 * s, s * 0.98), traits, params, blink)
    frame = cv2.resize(canvas, (w, h), interpolation=cv2.INTER_AREA)
    box = (
        int(round(center[0] - face_size / 2)),
        int(round(center[1] - face_size / 2)),
        int(face_size),
        int(face_size),
    )
    return _finish(frame, traits, 1.0, rng), box


def _expression_params(expression: int | np.ndarray, intensity: float) -> np.ndarray:
    if isinstance(expression, (int, np.integer)):
        if not 0 <= int(expression) < N_CLASSES:
            raise ValueError(f"expression class must be in 0..{N_CLASSES - 1}, got {expression}")
        target = _EXPR[int(expression)]
    else:
        target = np.asarray(expression, dtype=np.float64)
        if target.shape != (len(_PARAM_NAMES),):
            raise ValueError(
                f"expression parameters must have shape ({len(_PARAM_NAMES)},), got {target.shape}"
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


def _scores(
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


class RealFaceBank:
    """Real face photographs by FER class, shown by :class:`SyntheticFace` instead of cartoons (sim-to-real).

    Each expression episode of the simulated person shows one photograph of the episode's class, drawn from
    the bank, for all of the episode's frames, each frame shifted by up to 1 px and with camera noise (sd 2
    grey levels), as a video of a person holding an expression would give. What cartoons model and photos
    cannot: the onset ramp and the weaker incongruent displays (a photograph has its own intensity, and the
    identity changes between episodes, since FER2013 has one photo per person). Never ship the photos: give
    the bank a user's own FER2013 copy (:meth:`from_fer2013`, by default its PrivateTest split, which no
    shipped model was trained or selected on).

    Args:
        images: Grey 48x48 crops, shape (N, 48, 48), uint8.
        labels: FER class index per image, shape (N,); every class must have at least one image.
        source: Where the photos come from (for records).

    Raises:
        ValueError: A class without images, or wrong shapes.
    """

    def __init__(self, images: np.ndarray, labels: np.ndarray, source: str = "") -> None:
        images, labels = np.asarray(images), np.asarray(labels)
        if images.ndim != 3 or images.shape[1:] != (FACE_SIZE, FACE_SIZE) or images.dtype != np.uint8:
            raise ValueError(f"images must be uint8 (N, 48, 48), got {images.dtype} {images.shape}")
        if labels.shape != (len(images),):
            raise ValueError(f"labels must have shape ({len(images)},), got {labels.shape}")
        self._by_class = [np.flatnonzero(labels == c) for c in range(N_CLASSES)]
        empty = [FER_CLASSES[c] for c in range(N_CLASSES) if self._by_class[c].size == 0]
        if empty:
            raise ValueError(f"RealFaceBank: no images of class(es) {', '.join(empty)}")
        self.images = images
        self.images.setflags(write=False)
        self.labels = labels
        self.source = source

    @classmethod
    def from_fer2013(cls, path: str | Path, split: str = "PrivateTest") -> RealFaceBank:
        """The ``split`` of a FER2013 csv or image-folder tree (read by :func:`read_fer2013`).

        Raises:
            MalformedInputError: Unreadable data, or the split is empty.
        """
        data = read_fer2013(path)[split]
        if len(data) == 0:
            raise MalformedInputError(f"{path}: no {split} images")
        return cls(data.images, data.labels, source=f"{path} ({split})")

    def __len__(self) -> int:
        return int(len(self.images))

    def draw(self, expression: int, rng: np.random.Generator) -> np.ndarray:
        """One photograph (48, 48) uint8 of class ``expression``, uniformly among the bank's."""
        idx = self._by_class[int(expression)]
        return self.images[idx[int(rng.integers(idx.size))]]

    @staticmethod
    def frame(photo: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A video frame of a held photograph: shifted by up to 1 px (edges replicated), noise sd 2."""
        dy, dx = rng.integers(-1, 2, size=2)
        padded = np.pad(photo, 1, mode="edge")
        img = padded[1 + dy : 1 + dy + FACE_SIZE, 1 + dx : 1 + dx + FACE_SIZE].astype(np.float32)
        img += rng.normal(0.0, 2.0, size=img.shape).astype(np.float32)
        return np.clip(img + 0.5, 0, 255).astype(np.uint8)


class SyntheticFace:
    """A synthetic person's face over time; call :meth:`step` with the current mood to get the next frames.

    State (current expression episode, blink, clock) carries over between calls, and the expression process,
    the rendering and the scores draw from three child streams of ``rng``, so calling ``step`` every 100 ms
    gives bit-identical frames to one long call with the same moods.

    Args:
        rng: Random source (the traits, if drawn, come from it; then three child streams are spawned).
        traits: The person; None draws one with :meth:`FaceTraits.sample`.
        fps: Camera frame rate [Hz]; the expression process runs at this rate.
        images: Render 48x48 crops (the costly part; False gives scores only).
        scores: Produce "upstream classifier" score vectors.
        frame_stride: Deliver (and draw) only camera frames ``k`` with ``k % frame_stride == 0``, e.g. the
            frames a consumer will classify (``fps=30, frame_stride=6``: 5 faces per second). Shown
            expressions are those of the full-rate stream at the delivered times; images and scores are
            drawn only for the delivered frames.
        t0: Time of the first frame [s].
        real_faces: Show real photographs of the shown class (:class:`RealFaceBank`) instead of drawing
            cartoons; the expression process and the scores are the same as with cartoons (same seed, same
            shown classes), only the images differ.
        image_stride: Draw the cartoon only on delivered frames ``k`` with ``k % image_stride == 0`` (the ones
            a consumer will classify, e.g. a mood estimator's ``face_stride`` at one face per step); the other
            frames come with ``detected`` False and a blank crop. Their random numbers are still drawn, so
            every drawn frame and the labels equal those of ``image_stride=1``. Needs ``scores=False`` (an
            undetected frame has no scores); ignored with ``real_faces``.
    """

    def __init__(
        self,
        rng: np.random.Generator,
        traits: FaceTraits | None = None,
        *,
        fps: float = 30.0,
        images: bool = True,
        scores: bool = True,
        frame_stride: int = 1,
        t0: float = 0.0,
        real_faces: RealFaceBank | None = None,
        image_stride: int = 1,
    ) -> None:
        if not (math.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be a positive number, got {fps}")
        if (
            isinstance(frame_stride, bool)
            or not isinstance(frame_stride, numbers.Integral)
            or frame_stride < 1
        ):
            raise ValueError(f"frame_stride must be an int >= 1, got {frame_stride!r}")
        if (
            isinstance(image_stride, bool)
            or not isinstance(image_stride, numbers.Integral)
            or image_stride < 1
        ):
            raise ValueError(f"image_stride must be an int >= 1, got {image_stride!r}")
        if image_stride > 1 and scores:
            raise ValueError("image_stride > 1 needs scores=False (an undrawn frame has no scores)")
        if not (images or scores):
            raise ValueError("SyntheticFace needs images=True or scores=True")
        self.traits = FaceTraits.sample(rng) if traits is None else traits
        self._rng_expr, self._rng_img, self._rng_score = rng.spawn(3)
        self.fps = float(fps)
        self.frame_stride = int(frame_stride)
        self.image_stride = int(image_stride)
        self.images = images
        self.scores = scores
        self.t0 = float(t0)
        self._frame = 0  # index of the next frame
        self._end = 0.0  # time (relative to t0) up to which frames have been produced [s]
        self._episode_left = 0.0  # [s]
        self._episode_age = 0.0  # [s]
        self._shown = _NEUTRAL
        self._intensity = 1.0
        self._mood = -1
        self._blink_left = 0.0  # [s]
        self.real_faces = real_faces
        self._episode = 0  # count of expression episodes begun
        self._photo_episode = -1  # episode whose photograph self._photo holds
        self._photo: np.ndarray | None = None

    @property
    def time(self) -> float:
        """Time up to which frames have been produced [s] (absolute)."""
        return self.t0 + self._end

    def _new_episode(self, mood: int) -> None:
        rng, e = self._rng_expr, self.traits.expressiveness
        self._shown = int(rng.choice(N_CLASSES, p=_emotion_probs(mood, e)))
        incongruent = self._shown in _INCONGRUENT[mood]
        self._episode_left = _episode_duration(rng, self._shown, incongruent, e)
        self._episode_age = 0.0
        self._episode += 1
        self._intensity = float(np.clip(0.45 + 0.55 * e + rng.normal(0, 0.12), 0.3, 1.0))
        if incongruent:
            # Expressions against the mood are fleeting and weak (a smile while telling a sad story).
            self._intensity *= _INCONGRUENT_INTENSITY
        self._mood = mood

    def step(self, mood: int, duration: float) -> FaceSequence:
        """Produce the frames of the next ``duration`` seconds while the person is in ``mood``.

        Args:
            mood: 0 = positive, 1 = negative.
            duration: Length of the interval [s], >= 0. Frames fall at ``t0 + k / fps``; the interval
                ``[time, time + duration)`` gets the frames whose times lie in it (3 per 100 ms at 30 Hz).

        Returns:
            The frames (possibly none), with ``labels`` = shown class and scores/images as configured.
        """
        if mood not in (0, 1):
            raise ValueError(f"mood must be 0 (positive) or 1 (negative), got {mood!r}")
        if not (math.isfinite(duration) and duration >= 0):
            raise ValueError(f"duration must be a finite number >= 0, got {duration!r}")
        self._end += float(duration)
        # Frame k is due when k / fps < end (a tiny tolerance absorbs float drift of summed durations).
        n_due = int(math.floor(self._end * self.fps - 1e-6)) + 1
        n = max(n_due - self._frame, 0)
        dt = 1.0 / self.fps
        rng, e = self._rng_expr, self.traits.expressiveness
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
            episode[i] = self._episode
            strength[i] = 1.0 if self._shown == _NEUTRAL else self._intensity * ramp
            if self._blink_left <= 0 and rng.random() < _BLINK_RATE * dt:
                self._blink_left = _BLINK_LEN
            blink[i] = 0.15 if self._blink_left > 0 else 1.0
            self._blink_left -= dt
            self._episode_left -= dt
            self._episode_age += dt
        k = self._frame + np.arange(n)
        self._frame += n
        if self.frame_stride > 1:
            # Only every frame_stride-th camera frame is delivered (and drawn): the expression process above
            # ran at the full rate, so the delivered frames show what a full-rate camera would show then.
            keep = k % self.frame_stride == 0
            k, shown, strength, blink, episode = (
                k[keep],
                shown[keep],
                strength[keep],
                blink[keep],
                episode[keep],
            )
        t = self.t0 + k / self.fps
        imgs = None
        detected = None
        if self.images and self.real_faces is not None:
            imgs = np.empty((k.size, FACE_SIZE, FACE_SIZE), np.uint8)
            for i in range(k.size):
                if episode[i] != self._photo_episode:
                    self._photo = self.real_faces.draw(int(shown[i]), self._rng_img)
                    self._photo_episode = int(episode[i])
                assert self._photo is not None
                imgs[i] = RealFaceBank.frame(self._photo, self._rng_img)
        elif self.images:
            imgs = np.empty((k.size, FACE_SIZE, FACE_SIZE), np.uint8)
            drawn = k % self.image_stride == 0
            for i in range(k.size):
                if drawn[i]:
                    imgs[i] = render_face(
                        self.traits,
                        int(shown[i]),
                        self._rng_img,
                        intensity=float(strength[i]),
                        blink=float(blink[i]),
                    )
                else:
                    _skip_face(self.traits, self._rng_img)
                    imgs[i] = 0
            detected = None if drawn.all() else drawn
        sc = _scores(shown, strength, e, self._rng_score) if self.scores else None
        return FaceSequence(t=t, images=imgs, scores=sc, detected=detected, labels=shown)


def synthesize_faces(
    mood: np.ndarray,
    rng: np.random.Generator,
    *,
    traits: FaceTraits | None = None,
    fps: float = 30.0,
    images: bool = True,
    scores: bool = True,
    t0: float = 0.0,
) -> FaceSequence:
    """Batch form of :class:`SyntheticFace`: one frame per entry of ``mood``.

    Args:
        mood: Mood per frame, shape (M,), ints 0 = positive, 1 = negative.
        rng: Random source.
        traits: The person; None draws one.
        fps: Frame rate [Hz]; frame ``m`` is at ``t0 + m / fps``.
        images: Render 48x48 crops.
        scores: Produce score vectors.
        t0: Time of the first frame [s].

    Returns:
        M frames with ``labels`` = shown class.
    """
    mood = np.asarray(mood)
    if mood.ndim != 1 or not np.isin(mood, (0, 1)).all():
        raise ValueError("mood must be a 1-D array of 0 (positive) / 1 (negative)")
    face = SyntheticFace(rng, traits, fps=fps, images=images, scores=scores, t0=t0)
    if mood.size == 0:
        return face.step(0, 0.0)
    parts = []
    change = np.flatnonzero(np.diff(mood)) + 1
    bounds = np.concatenate([[0], change, [mood.size]])
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        # Durations in whole frames: frame k is due when k / fps < end.
        parts.append(face.step(int(mood[a]), (b - a) / fps))
    out = FaceSequence.concat(parts)
    if len(out) != mood.size:  # float rounding of the summed durations (never seen; guard the contract)
        raise AssertionError(f"synthesize_faces: produced {len(out)} frames for {mood.size} moods")
    return out


def synthetic_face_dataset(
    n: int,
    rng: np.random.Generator,
    *,
    classes: tuple[int, ...] | None = None,
    intensity: tuple[float, float] = (0.25, 1.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Class-balanced labelled crops, every image a freshly drawn person (for CNN training/evaluation).

    Args:
        n: Number of images.
        rng: Random source; different seeds give disjoint random persons.
        classes: FER class indices to draw (None: all 7); labels keep the FER indices.
        intensity: Range of expression intensity (uniform); neutral images always have intensity 1.

    Returns:
        ``images`` (n, 48, 48) uint8 and ``labels`` (n,) int64, in random order.
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    cls = np.arange(N_CLASSES) if classes is None else np.asarray(classes, dtype=np.int64)
    if cls.size == 0 or ((cls < 0) | (cls >= N_CLASSES)).any():
        raise ValueError(f"classes must be FER indices 0..{N_CLASSES - 1}, got {classes}")
    labels = cls[np.arange(n) % cls.size]
    labels = labels[rng.permutation(n)]
    images = np.empty((n, FACE_SIZE, FACE_SIZE), np.uint8)
    lo, hi = intensity
    for i in range(n):
        traits = FaceTraits.sample(rng)
        blink = 0.15 if rng.random() < 0.03 else 1.0
        images[i] = render_face(
            traits, int(labels[i]), rng, intensity=float(rng.uniform(lo, hi)), blink=blink
        )
    return images, labels
