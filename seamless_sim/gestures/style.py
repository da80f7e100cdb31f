"""Predefined head, hand and eye expression of each mood (thesis 4.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MOOD_STYLES", "REST_EYES", "MoodStyle"]


@dataclass(frozen=True)
class MoodStyle:
    """Predefined head, hand and eye expression of a mood.

    Thesis 4.1: "eye and head movements are expressed in terms of emotion schemes with predefined gestures".
    Choice: head up and turning with the arms for the
    positive mood, head hanging and nearly still for the negative one.

    Attributes:
        neck_roll: Nod angle held during the gesture in [rad] (+ = head down).
        roll_amp: Nodding amplitude over the loop in [rad].
        yaw_amp: Side-to-side head turn amplitude over the loop in [rad].
        grip: Gripper angle in [rad] (0 = open hand; the negative mood closes the hands).
        eye_radius: Drawn eye radius on the screen in [m] (the model's is 0.016).
        eye_up: Gaze offset up (+) or down (-) on the screen in [m].
        eye_side: Gaze side-to-side amplitude on the screen over the loop in [m].
        eye_rgba: Eye colour.
    """

    neck_roll: float
    roll_amp: float
    yaw_amp: float
    grip: float
    eye_radius: float
    eye_up: float
    eye_side: float
    eye_rgba: tuple[float, float, float, float]

    def neck(self, phi: np.ndarray) -> np.ndarray:
        """Neck angles (..., 2) ``[neck_roll, neck_yaw]`` in [rad] at loop phases ``phi`` (...) [rad]."""
        phi = np.asarray(phi, dtype=float)
        return np.stack([self.neck_roll + self.roll_amp * np.sin(phi), self.yaw_amp * np.sin(phi)], axis=-1)

    def eyes(self, phi: np.ndarray) -> np.ndarray:
        """Eye channel (..., 3): gaze side [m], gaze up [m], radius [m] at loop phases ``phi`` [rad]."""
        phi = np.asarray(phi, dtype=float)
        return np.stack(
            [
                self.eye_side * np.sin(phi),
                np.full(phi.shape, self.eye_up),
                np.full(phi.shape, self.eye_radius),
            ],
            axis=-1,
        )


MOOD_STYLES: dict[str, MoodStyle] = {
    "positive": MoodStyle(-0.18, 0.06, 0.25, 0.0, 0.019, 0.006, 0.008, (0.15, 0.60, 1.00, 1.0)),
    "negative": MoodStyle(0.35, 0.0, 0.08, 0.9, 0.011, -0.012, 0.0, (0.08, 0.22, 0.40, 1.0)),
}
REST_EYES = np.array([0.0, 0.0, 0.016])
