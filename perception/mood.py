"""Mood models (thesis Eq. 3-5..3-8): the public names of :mod:`perception.hmm`, where they are defined.

Design, conventions and algorithms: docs/mood.md.
"""

from perception.hmm import (
    DEFAULT_FACE_WINDOW,
    DEFAULT_MIN_PROB,
    FUSION_BODY_WEIGHT,
    FUSION_FACE_EMISSIONS,
    FUSION_FACE_WEIGHT,
    FUSION_SWITCH_PROB,
    MISSING,
    N_FACE_SYMBOLS,
    PROB_FLOOR,
    BaseHMM,
    DiscreteHMM,
    MoodFilter,
    MoodFusionHMM,
    MoodFusionOnlineFilter,
    MoodHMM,
    MoodModel,
    MoodOnlineFilter,
    OnlineFilter,
    face_symbols,
    face_transition_probs,
)

__all__ = [
    "DEFAULT_FACE_WINDOW",
    "DEFAULT_MIN_PROB",
    "FUSION_BODY_WEIGHT",
    "FUSION_FACE_EMISSIONS",
    "FUSION_FACE_WEIGHT",
    "FUSION_SWITCH_PROB",
    "MISSING",
    "N_FACE_SYMBOLS",
    "PROB_FLOOR",
    "BaseHMM",
    "DiscreteHMM",
    "MoodFilter",
    "MoodFusionHMM",
    "MoodFusionOnlineFilter",
    "MoodHMM",
    "MoodModel",
    "MoodOnlineFilter",
    "OnlineFilter",
    "face_symbols",
    "face_transition_probs",
]
