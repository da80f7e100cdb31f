"""The thesis' numbers used across the perception package, one home for each, and its table of body states.

Source: J. Inthiam, "Mood perception model for social robot based on human facial and bodily expression".
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

__all__ = [
    "BODY_STATES",
    "BODY_STATE_CONDITIONS",
    "BODY_STATE_TABLE",
    "DIRECTION_CHANGE_HIGH",
    "EMISSIONS",
    "FER_CLASSES",
    "HAND_SPEED_HIGH",
    "KINECT_FPS",
    "KINECT_BONES",
    "KINECT_BONE_NAMES",
    "KINECT_JOINTS",
    "L2_CLOSED_MAX",
    "MOODS",
    "NEGATIVE_EMOTIONS",
    "POSITIVE_EMOTIONS",
    "RAISED_DY_MIN",
    "START_PROB",
    "STATE_PERIOD",
    "TRIANGLE_BY_MOOD",
    "BodyStateRule",
    "body_state_emissions",
    "check_body_state_table",
]

# Kinect V2 body joints in the SDK's JointType order.
KINECT_JOINTS: tuple[str, ...] = (
    "SpineBase", "SpineMid", "Neck", "Head",
    "ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft",
    "ShoulderRight", "ElbowRight", "WristRight", "HandRight",
    "HipLeft", "KneeLeft", "AnkleLeft", "FootLeft",
    "HipRight", "KneeRight", "AnkleRight", "FootRight",
    "SpineShoulder", "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight",
)  # fmt: skip
KINECT_FPS = 30.0
# The Kinect V2 skeleton's 24 bones (parent, child), by joint name; KINECT_BONES holds their joint indices.
KINECT_BONE_NAMES: tuple[tuple[str, str], ...] = (
    ("SpineBase", "SpineMid"), ("SpineMid", "SpineShoulder"), ("SpineShoulder", "Neck"), ("Neck", "Head"),
    ("SpineShoulder", "ShoulderLeft"), ("ShoulderLeft", "ElbowLeft"), ("ElbowLeft", "WristLeft"),
    ("WristLeft", "HandLeft"), ("HandLeft", "HandTipLeft"), ("WristLeft", "ThumbLeft"),
    ("SpineShoulder", "ShoulderRight"), ("ShoulderRight", "ElbowRight"), ("ElbowRight", "WristRight"),
    ("WristRight", "HandRight"), ("HandRight", "HandTipRight"), ("WristRight", "ThumbRight"),
    ("SpineBase", "HipLeft"), ("HipLeft", "KneeLeft"), ("KneeLeft", "AnkleLeft"), ("AnkleLeft", "FootLeft"),
    ("SpineBase", "HipRight"), ("HipRight", "KneeRight"), ("KneeRight", "AnkleRight"),
    ("AnkleRight", "FootRight"),
)  # fmt: skip
KINECT_BONES: tuple[tuple[int, int], ...] = tuple(
    (KINECT_JOINTS.index(a), KINECT_JOINTS.index(b)) for a, b in KINECT_BONE_NAMES
)

# Hidden moods; index 0 = positive, 1 = negative.
MOODS: tuple[str, ...] = ("positive", "negative")

# Body states of thesis Table 3-10, one row per state: its letter, the posture/motion condition that defines it
# (Eq. 3-1..3-4 on the step's LMA features), and its Eq. 3-8 emission probabilities as printed (positive,
# negative). Conditions: ``motion`` mobile/still (hands moving, a gate the thesis leaves open:
# ``perception.states.MOTION_SPEED_MIN``); mobile states by ``direction_change`` high/low and ``speed``
# high/low; still states by ``hands`` closed/neutral/opened and ``height`` raised/normal. Every reader
# (``perception.states.classify``, the synthetic person's choice of posture, the observation sizes) takes the
# states from here, so that adding a state means adding a row.
@dataclass(frozen=True)
class BodyStateRule:
    """One body state: its letter, its condition on the step's features, its printed emissions (Eq. 3-8).

    Attributes:
        letter: The state's name (Table 3-10).
        condition: Feature -> value that the state requires, e.g. ``{"motion": "still", "hands": "closed"}``;
            features and values in :data:`BODY_STATE_CONDITIONS`.
        emission: P(state | positive), P(state | negative) as printed (rows are normalised in ``EMISSIONS``).
    """

    letter: str
    condition: Mapping[str, str]
    emission: tuple[float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "condition", MappingProxyType(dict(self.condition)))
        for feature, value in self.condition.items():
            if value not in BODY_STATE_CONDITIONS.get(feature, ()):
                raise ValueError(f"body state {self.letter}: unknown condition {feature}={value!r}; "
                                 f"valid: {BODY_STATE_CONDITIONS}")  # fmt: skip

    def __getitem__(self, feature: str) -> str | None:
        """The value the state requires of ``feature``, or None when it does not care."""
        return self.condition.get(feature)


# The conditions a body state may put on a step (values of each feature, in the order the thresholds split them).
BODY_STATE_CONDITIONS: dict[str, tuple[str, ...]] = {
    "motion": ("mobile", "still"),
    "direction_change": ("high", "low"),
    "speed": ("high", "low"),
    "hands": ("closed", "neutral", "opened"),
    "height": ("raised", "normal"),
}


def _rule(letter: str, emission: tuple[float, float], **condition: str) -> BodyStateRule:
    return BodyStateRule(letter, condition, emission)


BODY_STATE_TABLE: tuple[BodyStateRule, ...] = (
    _rule("A", (0.087, 0.086), motion="mobile", direction_change="high", speed="low"),
    _rule("B", (0.368, 0.068), motion="mobile", direction_change="high", speed="high"),
    _rule("C", (0.103, 0.229), motion="mobile", direction_change="low", speed="low"),
    _rule("D", (0.077, 0.072), motion="mobile", direction_change="low", speed="high"),
    _rule("E", (0.062, 0.166), motion="still", hands="closed", height="raised"),
    _rule("F", (0.064, 0.117), motion="still", hands="opened", height="normal"),
    _rule("G", (0.030, 0.023), motion="still", hands="neutral", height="raised"),
    _rule("H", (0.088, 0.138), motion="still", hands="closed", height="normal"),
    _rule("I", (0.054, 0.016), motion="still", hands="opened", height="raised"),
    _rule("J", (0.067, 0.085), motion="still", hands="neutral", height="normal"),
)


def check_body_state_table(table: Sequence[BodyStateRule]) -> None:
    """Raise ``ValueError`` unless every combination of condition values matches exactly one state of ``table``.

    Then each valid step has one state, whatever its features.
    """
    letters = [r.letter for r in table]
    if len(set(letters)) != len(letters):
        raise ValueError(f"body state letters must be unique, got {letters}")
    names = list(BODY_STATE_CONDITIONS)
    for values in itertools.product(*BODY_STATE_CONDITIONS.values()):
        step = dict(zip(names, values, strict=True))
        hits = [r.letter for r in table if all(step[f] == v for f, v in r.condition.items())]
        if len(hits) != 1:
            raise ValueError(f"body state table: a step with {step} matches {hits or 'no state'}, not one")


def body_state_emissions(table: Sequence[BodyStateRule]) -> np.ndarray:
    """The emission matrix (2, n_states) of a table, rows positive / negative normalised (read-only)."""
    printed = np.ascontiguousarray(np.array([r.emission for r in table], dtype=np.float64).T)
    em = printed / printed.sum(axis=1, keepdims=True)
    em.setflags(write=False)
    return em


check_body_state_table(BODY_STATE_TABLE)
BODY_STATES: tuple[str, ...] = tuple(r.letter for r in BODY_STATE_TABLE)  # index 0..9 = A..J
STATE_PERIOD = 0.1  # one body state every 100 ms [s]

# Eq. 3-1..3-4 thresholds.
RAISED_DY_MIN = 0.14  # [m] raised if dy >= this
L2_CLOSED_MAX = 0.19  # [m] closed if l2 <= this; opened if l2 >= shoulder width
HAND_SPEED_HIGH = 0.39  # [m/s]
DIRECTION_CHANGE_HIGH = 0.488  # elbow-angle frequency magnitude

# Table 3-9 triangle parameters by mood: dx, dy, dz, l2 [m].
TRIANGLE_BY_MOOD: dict[str, dict[str, float]] = {
    "positive": {"dx": 0.003, "dy": 0.316, "dz": 0.088, "l2": 0.623},
    "negative": {"dx": -0.002, "dy": 0.122, "dz": 0.123, "l2": 0.302},
}

# Eq. 3-8 emission probabilities, rows positive / negative, columns the states of BODY_STATE_TABLE; the printed
# rows sum to 1.0 and 1.0 up to rounding, so they are normalised.
EMISSIONS = body_state_emissions(BODY_STATE_TABLE)
START_PROB = np.array([0.5, 0.5])
START_PROB.setflags(write=False)

# FER2013 classes, in the dataset's label order.
FER_CLASSES: tuple[str, ...] = ("angry", "disgust", "fear", "happy", "sad", "surprise", "neutral")
POSITIVE_EMOTIONS: tuple[int, ...] = (3, 5)  # happy, surprise
NEGATIVE_EMOTIONS: tuple[int, ...] = (0, 1, 2, 4)  # angry, disgust, fear, sad
