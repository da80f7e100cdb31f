"""Seeded synthetic people: a body and a face that express a mood, as the Kinect and a camera would see them.

One concept per module: ``anatomy`` (proportions, postures, joints), ``state_process`` (which body state
when), ``motion`` (how the hands move), ``kinect_noise`` (the sensor), ``body`` (the skeleton stream),
``expressions`` (which face when), ``face_render`` (the cartoon), ``photos`` (real photographs instead),
``face`` (the face stream) and ``person`` (both streams of one person).
Design notes: docs/synthetic_person.md.
"""

from perception.synthetic.anatomy import BodyTraits
from perception.synthetic.body import (
    DEFAULT_DROP_RATE,
    DEFAULT_NOISE_STD,
    BodyChunk,
    SyntheticBody,
    synthesize_body,
)
from perception.synthetic.expressions import EMOTION_GIVEN_MOOD, EXPRESSIONS, neutral_share
from perception.synthetic.face import SyntheticFace, synthesize_faces, synthetic_face_dataset
from perception.synthetic.face_render import FaceTraits, render_face, render_scene
from perception.synthetic.kinect_noise import (
    JOINT_GROUPS,
    GroupNoise,
    KinectNoise,
    KinectNoiseProcess,
    KinectTracking,
)
from perception.synthetic.person import (
    DEFAULT_EXPRESSIVENESS,
    PersonChunk,
    PersonTraits,
    SyntheticPerson,
    mood_timeline,
)
from perception.synthetic.photos import RealFaceBank

__all__ = [
    "DEFAULT_DROP_RATE",
    "DEFAULT_EXPRESSIVENESS",
    "DEFAULT_NOISE_STD",
    "EMOTION_GIVEN_MOOD",
    "EXPRESSIONS",
    "JOINT_GROUPS",
    "BodyChunk",
    "BodyTraits",
    "FaceTraits",
    "GroupNoise",
    "KinectNoise",
    "KinectNoiseProcess",
    "KinectTracking",
    "PersonChunk",
    "PersonTraits",
    "RealFaceBank",
    "SyntheticBody",
    "SyntheticFace",
    "SyntheticPerson",
    "mood_timeline",
    "neutral_share",
    "render_face",
    "render_scene",
    "synthesize_body",
    "synthesize_faces",
    "synthetic_face_dataset",
]
