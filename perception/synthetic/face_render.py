"""The synthetic face's renderer: 48x48 grey cartoon faces (and camera frames) of an expression.

Faces are drawn with OpenCV primitives (face oval, hair, eyes with pupils, brows, nose, mouth) at twice the
output resolution with anti-aliased lines, then rotated and area-resized to 48x48, so a CNN has real shape
cues to learn. A person (:class:`FaceTraits`) fixes face shape, skin/hair/background grey levels, camera
noise and an expressiveness; frames add position/scale/rotation jitter, brightness change, side lighting,
defocus blur, occasional occluders and noise. The drawing of each expression: ``docs/synthetic_person.md``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

from perception.streams.face import FACE_SIZE
from perception.synthetic.expressions import expression_params

__all__ = ["FaceTraits", "render_face", "render_scene", "skip_face"]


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


class _Box:
    """A face box on the canvas: ``(cx, cy)`` centre and side ``s`` [px]; face-box units span [-0.5, 0.5]."""

    def __init__(self, box: tuple[float, float, float]) -> None:
        self.cx, self.cy, self.s = box

    def x(self, u: float) -> float:
        """Face-box units -> canvas px (horizontal)."""
        return self.cx + u * self.s

    def y(self, v: float) -> float:
        """Face-box units -> canvas px (vertical)."""
        return self.cy + v * self.s

    def length(self, d: float) -> int:
        """A length in face-box units -> shifted px."""
        return max(round(d * self.s * _ONE), 1)

    def thickness(self, d: float) -> int:
        """A line thickness in face-box units -> integer px (no shift)."""
        return max(round(d * self.s), 1)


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
        expr: Expression parameters (8,), see ``PARAM_NAMES``.
        eye_open_scale: Blink factor in [0, 1].
    """
    brow_raise, brow_tilt, eye_open, mouth_curve, mouth_open, mouth_width, wrinkle, cheek = expr
    b = _Box(box)
    _draw_head(canvas, b, traits)
    ex, ey = 0.165 * traits.eye_spacing, -0.06
    _draw_eyes(canvas, b, traits, ex, ey, eye_open, eye_open_scale)
    _draw_brows(canvas, b, traits, ex, ey, brow_raise, brow_tilt)
    _draw_nose(canvas, b, traits, ey, wrinkle)
    if cheek > 0.05:
        _draw_cheeks(canvas, b, traits, cheek)
    _draw_mouth(canvas, b, traits, mouth_curve, mouth_open, mouth_width, wrinkle)


def _draw_head(canvas: np.ndarray, b: _Box, traits: FaceTraits) -> None:
    """Hair: an oval around the whole head; the face (skin) oval spans hair line to chin inside it."""
    import cv2

    skin, hair, aa = int(round(traits.skin)), int(round(traits.hair)), cv2.LINE_AA
    X, Y, L = b.x, b.y, b.length
    fw, fh = 0.42 * traits.face_width, 0.56 * traits.face_height
    chin = 0.04 + fh
    top = -0.31 + traits.hair_line
    cv2.ellipse(canvas, _p(X(0), Y(0.0)), (L(fw * 1.1), L(fh * 1.06)), 0, 180, 360, hair, -1, aa, _SHIFT)
    cv2.ellipse(canvas, _p(X(0), Y(0.0)), (L(fw * 1.1), L(0.2)), 0, 0, 180, hair, -1, aa, _SHIFT)
    cv2.ellipse(
        canvas, _p(X(0), Y((top + chin) / 2)), (L(fw), L((chin - top) / 2)), 0, 0, 360, skin, -1, aa, _SHIFT
    )


def _draw_eyes(canvas: np.ndarray, b: _Box, traits: FaceTraits, ex: float, ey: float, eye_open: float,
               blink: float) -> None:  # fmt: skip
    """Eye sockets (a soft darker band: the Haar cascade's eye/cheek contrast), whites and pupils."""
    import cv2

    aa, X, Y, L = cv2.LINE_AA, b.x, b.y, b.length
    dark = max(int(traits.skin * 0.25), 0)
    esz = 0.075 * traits.eye_size
    sock = int(traits.skin * 0.82)
    for sx in (-1, 1):
        cv2.ellipse(
            canvas, _p(X(sx * ex), Y(ey)), (L(esz * 1.5), L(esz * 0.95)), 0, 0, 360, sock, -1, aa, _SHIFT
        )
    # Height of the white follows eye_open (and blinks).
    open_h = max(esz * 0.55 * eye_open * blink, 0.004)
    white = min(int(traits.skin * 0.35 + 150), 255)
    for sx in (-1, 1):
        c = _p(X(sx * ex), Y(ey))
        cv2.ellipse(canvas, c, (L(esz), L(open_h)), 0, 0, 360, white, -1, aa, _SHIFT)
        pr = min(esz * 0.5, open_h)
        cv2.circle(canvas, c, L(pr), dark, -1, aa, _SHIFT)


def _draw_brows(canvas: np.ndarray, b: _Box, traits: FaceTraits, ex: float, ey: float, brow_raise: float,
                brow_tilt: float) -> None:  # fmt: skip
    """Brows: inner ends move down with ``brow_tilt`` (> 0: angry), both ends with ``brow_raise``."""
    import cv2

    hair, X, Y = int(round(traits.hair)), b.x, b.y
    by = ey - 0.105 - 0.075 * brow_raise
    bt = b.thickness(0.035 * traits.brow_thickness)
    for sx in (-1, 1):
        inner = (X(sx * (ex - 0.075)), Y(by + 0.055 * brow_tilt))
        outer = (X(sx * (ex + 0.085)), Y(by - 0.01 * brow_tilt))
        cv2.line(canvas, _p(*inner), _p(*outer), hair, bt, cv2.LINE_AA, _SHIFT)


def _draw_nose(canvas: np.ndarray, b: _Box, traits: FaceTraits, ey: float, wrinkle: float) -> None:
    """Nose: bridge shadow and nostrils; disgust's wrinkles beside it."""
    import cv2

    aa, X, Y, L, T = cv2.LINE_AA, b.x, b.y, b.length, b.thickness
    mid = int(traits.skin * 0.6)
    cv2.line(canvas, _p(X(0.03), Y(ey + 0.04)), _p(X(0.035), Y(0.12)), mid, T(0.018), aa, _SHIFT)
    for sx in (-1, 1):
        cv2.circle(canvas, _p(X(sx * 0.035), Y(0.14)), L(0.018), mid, -1, aa, _SHIFT)
    if wrinkle > 0.05:
        wt = T(0.015)
        g = int(traits.skin * (1 - 0.3 * min(wrinkle, 1.0)))
        for sx in (-1, 1):
            for k in (0, 1):
                p0 = (X(sx * (0.055 + 0.02 * k)), Y(0.02 + 0.035 * k))
                p1 = (X(sx * (0.1 + 0.02 * k)), Y(0.05 + 0.035 * k))
                cv2.line(canvas, _p(*p0), _p(*p1), g, wt, aa, _SHIFT)


def _draw_cheeks(canvas: np.ndarray, b: _Box, traits: FaceTraits, cheek: float) -> None:
    """Cheek/smile lines."""
    import cv2

    g = int(traits.skin * (1 - 0.25 * min(cheek, 1.0)))
    for sx in (-1, 1):
        cv2.ellipse(canvas, _p(b.x(sx * 0.17), b.y(0.2)), (b.length(0.06), b.length(0.1)), 0, 90 - sx * 70,
                    90 + sx * 10, g, b.thickness(0.015), cv2.LINE_AA, _SHIFT)  # fmt: skip


def _draw_mouth(canvas: np.ndarray, b: _Box, traits: FaceTraits, mouth_curve: float, mouth_open: float,
                mouth_width: float, wrinkle: float) -> None:  # fmt: skip
    """Mouth: upper and lower lip curves between the corners; the opening between them is filled dark."""
    import cv2

    aa, s, T = cv2.LINE_AA, b.s, b.thickness
    dark = max(int(traits.skin * 0.25), 0)
    my = 0.29 + traits.mouth_y
    mw = 0.13 * mouth_width
    curve = 0.075 * mouth_curve  # corner lift (+ up)
    asym = 0.05 * wrinkle  # disgust: right corner raised, left lowered
    gap = 0.13 * mouth_open
    u = _MOUTH_U
    base = b.y(my) - curve * s * _MOUTH_U2 + asym * s * u  # corners lifted by `curve`, centre at my
    xs = b.x(0) + u * mw * s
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


def skip_face(traits: FaceTraits, rng: np.random.Generator) -> None:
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

    params = expression_params(expression, intensity)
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
    params = expression_params(expression, intensity)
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
