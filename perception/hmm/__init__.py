"""Hidden Markov models of mood: a categorical HMM with per-step transitions and the two mood models on it."""

from perception.hmm.discrete import TIE_TOL, BaseHMM, DiscreteHMM, OnlineFilter
from perception.hmm.fusion import (
    FUSION_BODY_WEIGHT,
    FUSION_FACE_EMISSIONS,
    FUSION_FACE_WEIGHT,
    FUSION_SWITCH_PROB,
    N_FACE_SYMBOLS,
    MoodFusionHMM,
    MoodFusionOnlineFilter,
    face_symbols,
)
from perception.hmm.protocol import MoodFilter, MoodModel
from perception.hmm.thesis_mood import (
    DEFAULT_FACE_WINDOW,
    DEFAULT_MIN_PROB,
    MoodHMM,
    MoodOnlineFilter,
    face_transition_probs,
)
from perception.hmm.validate import MISSING, PROB_FLOOR

# Named body emission tables (thesis, fitted on real motion, network odds).
from perception.hmm.emission_sets import EMISSION_SETS, EmissionSet, emission_set  # noqa: E402

__all__ = [
    "DEFAULT_FACE_WINDOW",
    "DEFAULT_MIN_PROB",
    "EMISSION_SETS",
    "FUSION_BODY_WEIGHT",
    "FUSION_FACE_EMISSIONS",
    "FUSION_FACE_WEIGHT",
    "FUSION_SWITCH_PROB",
    "MISSING",
    "N_FACE_SYMBOLS",
    "PROB_FLOOR",
    "TIE_TOL",
    "BaseHMM",
    "DiscreteHMM",
    "EmissionSet",
    "MoodFilter",
    "MoodFusionHMM",
    "MoodFusionOnlineFilter",
    "MoodHMM",
    "MoodModel",
    "MoodOnlineFilter",
    "OnlineFilter",
    "emission_set",
    "face_symbols",
    "face_transition_probs",
]
