"""What the robot senses of the person in a game: the simulated person's streams and the mood estimator on them.

Each 100 ms tick the person reacts to the ball; once per env step the streams of the step's ticks are rendered
in one call and pushed to the estimator, whose decided steps go to the scoreboard.
"""

from __future__ import annotations

import functools

import numpy as np

from envs.errors import EnvError
from envs.person import GamePerson, GamePersonTraits
from perception.estimator import FaceScorer, MoodEstimate, MoodEstimator
from perception.synthetic import RealFaceBank
from perception.synthetic.person import PersonChunk
from perception.synthetic.recorded_body import RecordedBodyBank
from perception.thesis import KINECT_BONES

__all__ = ["BONES", "Senses"]

BONES = KINECT_BONES  # the Kinect V2 skeleton (joint index pairs), kept under its old name


@functools.cache
def _shipped_classifier(name: str) -> FaceScorer:
    """A shipped face CNN by name, loaded once per process, one torch thread (one env per core)."""
    from perception.face import FaceClassifier

    return FaceClassifier.load(name, num_threads=1)


class Senses:
    """The simulated person of one game and the robot's mood estimator watching them.

    Args:
        face_images: The person shows face crops that the face CNN reads (False: FER scores directly).
        use_body: Perceive the body channel.
        use_face: Perceive the face channel.
        face_stride: Classify the face of every k-th 100 ms step.
        real_faces: Show real photographs of the expressions instead of cartoons.
        face_classifier: Reads the face crops: any object with ``predict_proba(images (M, 48, 48) uint8) ->
            (M, 7)``; None: the shipped CNN for the faces shown (cartoons: ``"synthetic"``, real photographs:
            ``"fer2013"``), loaded when a game first needs it.
        real_bodies: Play back recorded skeleton clips of the person's shown valence instead of the synthetic
            body (:class:`perception.synthetic.recorded_body.RecordedBodyBank`).
    """

    def __init__(self, *, face_images: bool, use_body: bool, use_face: bool, face_stride: int,
                 real_faces: RealFaceBank | None, face_classifier: FaceScorer | None,
                 real_bodies: RecordedBodyBank | None = None) -> None:  # fmt: skip
        if real_faces is not None and not isinstance(real_faces, RealFaceBank):
            raise EnvError("real_faces must be a perception.synthetic.RealFaceBank or None")
        if face_classifier is not None and not callable(getattr(face_classifier, "predict_proba", None)):
            raise EnvError(f"face_classifier must have a predict_proba(images) method, got "
                           f"{type(face_classifier).__name__}")  # fmt: skip
        if real_bodies is not None and not isinstance(real_bodies, RecordedBodyBank):
            raise EnvError("real_bodies must be a perception.synthetic.recorded_body.RecordedBodyBank")
        self.real_bodies = real_bodies
        self.face_images, self.use_body, self.use_face = face_images, use_body, use_face
        self.face_stride = face_stride
        self.real_faces = real_faces
        self._classifier = face_classifier
        self.person: GamePerson | None = None
        self.estimator: MoodEstimator | None = None
        self.last_chunk: PersonChunk | None = None

    @property
    def face_classifier(self) -> FaceScorer:
        """The classifier of the face crops (the shipped one is loaded on first use)."""
        if self._classifier is None:
            # Cartoon faces are read by the CNN trained on cartoons; real photographs by the real-camera CNN.
            self._classifier = _shipped_classifier("fer2013" if self.real_faces is not None else "synthetic")
        return self._classifier

    def reset(self, rng: np.random.Generator, preferred_box: str, traits: GamePersonTraits) -> None:
        """A new person (their streams drawn from ``rng``) and a fresh estimator starting at time 0."""
        # One face per 100 ms step; the estimator classifies the faces of every face_stride-th step only, so
        # the person draws just those (the others' random numbers are still drawn: the same episode).
        self.person = GamePerson(rng, preferred_box, traits, face_images=self.face_images,
                                 real_faces=self.real_faces,
                                 face_image_stride=max(self.face_stride, 1),
                                 real_bodies=self.real_bodies)  # fmt: skip
        self.estimator = MoodEstimator(classifier=self.face_classifier if self.face_images else None,
                                       use_body=self.use_body, use_face=self.use_face,
                                       face_stride=self.face_stride, t0=0.0)  # fmt: skip
        self.last_chunk = None
        self._pending: list[PersonChunk] = []  # rendered chunks not yet given to the estimator
        self._moods: list[int] = []  # moods shown in ticks whose streams are not rendered yet

    def react(self, ball_over: str | None, *, render_now: bool = False) -> None:
        """One 100 ms tick of the person with the ball over ``"A"``, ``"B"`` or neither.

        Args:
            ball_over: Where the ball is.
            render_now: Render the tick's streams at once (a recorder watching tick by tick); the frames are
                the same either way.
        """
        self._moods.append(self.person.react(ball_over))
        if render_now:
            self._render()

    def _render(self) -> None:
        """Render the streams of the ticks since the last call (one call: the same frames as tick by tick)."""
        if self._moods:
            chunk = self.person.render(self._moods)
            self._moods = []
            self.last_chunk = chunk
            self._pending.append(chunk)

    def take_chunk(self) -> PersonChunk | None:
        """The person's streams not yet given to the estimator (one ``PersonChunk``), or None."""
        self._render()
        if not self._pending:
            return None
        chunk = self._pending[0] if len(self._pending) == 1 else PersonChunk.concatenate(self._pending)
        self._pending = []
        return chunk

    def perceive(self) -> tuple[MoodEstimate, int] | None:
        """Push the streams since the last call to the estimator: its newly decided steps and the first's index."""
        chunk = self.take_chunk()
        if chunk is None:
            return None
        est = self.estimator.push(chunk.skeleton, chunk.faces)
        return est, self.estimator.n_steps - len(est)

    def person_in_camera(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The latest skeleton frame, Kinect camera space: (25, 3) joints [m] and (25,) tracked; None before any."""
        chunk = self.last_chunk
        if chunk is None or len(chunk.skeleton.t) == 0:
            return None
        return chunk.skeleton.xyz[-1], chunk.skeleton.tracked[-1]
