"""Body mood learned from real motion: the corpus index, normalised joint windows and a small causal network.

The network (torch) loads on first use of its names; the feature and corpus code needs numpy only.
Design, training data and results: docs/body_mood_real.md.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS: dict[str, str] = {
    "SPLITS": "perception.body_mood.corpus",
    "CorpusClip": "perception.body_mood.corpus",
    "read_corpus": "perception.body_mood.corpus",
    "FEATURE_JOINTS": "perception.body_mood.features",
    "N_FEATURES": "perception.body_mood.features",
    "WINDOW_STEPS": "perception.body_mood.features",
    "StepJoints": "perception.body_mood.features",
    "mirror_sequence": "perception.body_mood.features",
    "step_joints": "perception.body_mood.features",
    "windows": "perception.body_mood.features",
    "BODY_CLASSES": "perception.body_mood.net",
    "BodyMoodConfig": "perception.body_mood.net",
    "BodyMoodModel": "perception.body_mood.net",
    "BodyMoodNet": "perception.body_mood.net",
    "TrainResult": "perception.body_mood.net",
    "train_body_mood": "perception.body_mood.net",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'perception.body_mood' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
