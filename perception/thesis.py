"""Numbers from the thesis (and SPEC.md section 3) used across the perception package: one home for each."""

from __future__ import annotations

import numpy as np

__all__ = [
    "BODY_STATES",
    "DIRECTION_CHANGE_HIGH",
    "EMISSIONS",
    "FER_CLASSES",
    "HAND_SPEED_HIGH",
    "KINECT_FPS",
    "KINECT_JOINTS",
    "L2_CLOSED_MAX",
    "MOODS",
    "NEGATIVE_EMOTIONS",
    "POSITIVE_EMOTIONS",
    "RAISED_DY_MIN",
    "START_PROB",
    "STATE_PERIOD",
    "TRIANGLE_BY_MOOD",
]

# Kinect V2 body joints in the SDK's JointType order (SPEC.md section 3).
KINECT_JOINTS: tuple[str, ...] = (
    "SpineBase", "SpineMid", "Neck", "Head",
    "ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft",
    "ShoulderRight", "ElbowRight", "WristRight", "HandRight",
    "HipLeft", "KneeLeft", "AnkleLeft", "FootLeft",
    "HipRight", "KneeRight", "AnkleRight", "FootRight",
    "SpineShoulder", "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight",
)  # fmt: skip
KINECT_FPS = 30.0

# Hidden moods; index 0 = positive, 1 = negative (SPEC.md section 7).
MOODS: tuple[str, ...] = ("positive", "negative")

# Body states of thesis Table 3-10; index 0..9 = A..J.
BODY_STATES: tuple[str, ...] = tuple("ABCDEFGHIJ")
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

# Eq. 3-8 emission probabilities, rows positive / negative, columns A..J; printed rows sum to 1.0 and 1.0 up to
# rounding, so they are normalised here.
_EMISSIONS_PRINTED = np.array(
    [
        [0.087, 0.368, 0.103, 0.077, 0.062, 0.064, 0.030, 0.088, 0.054, 0.067],
        [0.086, 0.068, 0.229, 0.072, 0.166, 0.117, 0.023, 0.138, 0.016, 0.085],
    ]
)
EMISSIONS = _EMISSIONS_PRINTED / _EMISSIONS_PRINTED.sum(axis=1, keepdims=True)
EMISSIONS.setflags(write=False)
START_PROB = np.array([0.5, 0.5])
START_PROB.setflags(write=False)

# FER2013 classes, in the dataset's label order.
FER_CLASSES: tuple[str, ...] = ("angry", "disgust", "fear", "happy", "sad", "surprise", "neutral")
POSITIVE_EMOTIONS: tuple[int, ...] = (3, 5)  # happy, surprise
NEGATIVE_EMOTIONS: tuple[int, ...] = (0, 1, 2, 4)  # angry, disgust, fear, sad
