"""The guessing game with real face photographs: the person shows them, the real-camera CNN reads them."""

from __future__ import annotations

import numpy as np
import pytest

from perception.face import FER2013_CHECKPOINT, SYNTHETIC_CHECKPOINT
from perception.synthetic import RealFaceBank


def _bank() -> RealFaceBank:
    labels = np.repeat(np.arange(7), 2)
    photos = (np.arange(14, dtype=np.uint8)[:, None, None] * 15 + 20).repeat(48, 1).repeat(48, 2)
    return RealFaceBank(photos, labels, source="flat test photos")


def test_game_reads_real_photos_with_the_real_camera_cnn():
    import gymnasium as gym

    import envs  # noqa: F401

    bank = _bank()
    cartoon = gym.make("Seamless/GuessingGame-v0").unwrapped
    real = gym.make("Seamless/GuessingGame-v0", real_faces=bank).unwrapped
    try:
        for env in (cartoon, real):
            env.reset(seed=3)
            env.step(0)
        assert cartoon.estimator.classifier.meta["path"] == str(SYNTHETIC_CHECKPOINT)
        assert real.estimator.classifier.meta["path"] == str(FER2013_CHECKPOINT)
        # Same person and expression process; only the pixels differ, and they are the bank's photos.
        assert cartoon.person.traits == real.person.traits
        assert real.person.streams.face.real_faces is bank
        chunk = real.person.step(None)  # the next 100 ms the person shows
        levels = bank.images.reshape(len(bank), -1)[:, 0].astype(float)
        for img in chunk.faces.images[chunk.faces.detected]:
            assert np.abs(levels - img.mean()).min() < 2  # a flat bank photo plus camera noise
    finally:
        cartoon.close()
        real.close()
    with pytest.raises(ValueError, match="RealFaceBank"):
        gym.make("Seamless/GuessingGame-v0", real_faces="fer2013/")
