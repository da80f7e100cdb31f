"""Mood perception from Kinect skeleton and face streams: LMA features, body states, face CNN and HMM.

This package does not import MuJoCo (it runs on recorded data alone). Heavy modules (torch, OpenCV) are
imported lazily: ``import perception`` is cheap, and names load on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from perception.errors import MalformedInputError, PerceptionError

# Public name -> defining module. Each module adds its own names here.
_EXPORTS: dict[str, str] = {
    "FaceDetector": "perception.streams.face",
    "FaceSequence": "perception.streams.face",
    "read_faces": "perception.streams.face",
    "write_faces": "perception.streams.face",
    "FaceTraits": "perception.synthetic",
    "SyntheticFace": "perception.synthetic",
    "synthesize_faces": "perception.synthetic",
    "FaceClassifier": "perception.face",
    "FaceCNN": "perception.face",
    "LabeledFaces": "perception.face",
    "load_fer2013": "perception.face",
    "SkeletonFrame": "perception.streams.skeleton",
    "SkeletonSequence": "perception.streams.skeleton",
    "read_skeleton": "perception.streams.skeleton",
    "write_skeleton": "perception.streams.skeleton",
    "read_k4abt_arrays": "perception.streams.k4abt",
    "read_mediapipe_arrays": "perception.streams.mediapipe_pose",
    "LMAFeatures": "perception.lma",
    "lma_features": "perception.lma",
    "lma_features_from_points": "perception.lma",
    "BodyStates": "perception.states",
    "BodyStateTracker": "perception.states",
    "body_states": "perception.states",
    "BodyTraits": "perception.synthetic",
    "SyntheticBody": "perception.synthetic",
    "synthesize_body": "perception.synthetic",
    "DiscreteHMM": "perception.hmm",
    "MoodHMM": "perception.hmm",
    "MoodFusionHMM": "perception.hmm",
    "MoodOnlineFilter": "perception.hmm",
    "OnlineFilter": "perception.hmm",
    "MoodEstimate": "perception.estimator",
    "MoodEstimator": "perception.estimator",
    "PersonChunk": "perception.synthetic.person",
    "PersonTraits": "perception.synthetic.person",
    "SyntheticPerson": "perception.synthetic.person",
    "mood_timeline": "perception.synthetic.person",
}

__all__ = ["MalformedInputError", "PerceptionError", *_EXPORTS]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'perception' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
