"""Real face photographs by FER class, shown by the synthetic face instead of cartoons (sim-to-real)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from perception.errors import MalformedInputError
from perception.streams.face import FACE_SIZE, N_CLASSES
from perception.streams.fer2013 import read_fer2013
from perception.thesis import FER_CLASSES

__all__ = ["RealFaceBank"]


class RealFaceBank:
    """Real face photographs by FER class, shown by the synthetic face instead of cartoons (sim-to-real).

    Each expression episode of the simulated person shows one photograph of the episode's class, drawn from
    the bank, for all of the episode's frames, each frame shifted by up to 1 px and with camera noise (sd 2
    grey levels), as a video of a person holding an expression would give. What cartoons model and photos
    cannot: the onset ramp and the weaker incongruent displays (a photograph has its own intensity, and the
    identity changes between episodes, since FER2013 has one photo per person). Never ship the photos: give
    the bank a user's own FER2013 copy (:meth:`from_fer2013`, by default its PrivateTest split, which no
    shipped model was trained or selected on).

    Args:
        images: Grey 48x48 crops, shape (N, 48, 48), uint8.
        labels: FER class index per image, shape (N,); every class must have at least one image.
        source: Where the photos come from (for records).

    Raises:
        ValueError: A class without images, or wrong shapes.
    """

    def __init__(self, images: np.ndarray, labels: np.ndarray, source: str = "") -> None:
        images, labels = np.asarray(images), np.asarray(labels)
        if images.ndim != 3 or images.shape[1:] != (FACE_SIZE, FACE_SIZE) or images.dtype != np.uint8:
            raise ValueError(f"images must be uint8 (N, 48, 48), got {images.dtype} {images.shape}")
        if labels.shape != (len(images),):
            raise ValueError(f"labels must have shape ({len(images)},), got {labels.shape}")
        self._by_class = [np.flatnonzero(labels == c) for c in range(N_CLASSES)]
        empty = [FER_CLASSES[c] for c in range(N_CLASSES) if self._by_class[c].size == 0]
        if empty:
            raise ValueError(f"RealFaceBank: no images of class(es) {', '.join(empty)}")
        self.images = images
        self.images.setflags(write=False)
        self.labels = labels
        self.source = source

    @classmethod
    def from_fer2013(cls, path: str | Path, split: str = "PrivateTest") -> RealFaceBank:
        """The ``split`` of a FER2013 csv or image-folder tree (read by :func:`read_fer2013`).

        Raises:
            MalformedInputError: Unreadable data, or the split is empty.
        """
        data = read_fer2013(path)[split]
        if len(data) == 0:
            raise MalformedInputError(f"{path}: no {split} images")
        return cls(data.images, data.labels, source=f"{path} ({split})")

    def __len__(self) -> int:
        return int(len(self.images))

    def draw(self, expression: int, rng: np.random.Generator) -> np.ndarray:
        """One photograph (48, 48) uint8 of class ``expression``, uniformly among the bank's."""
        idx = self._by_class[int(expression)]
        return self.images[idx[int(rng.integers(idx.size))]]

    @staticmethod
    def frame(photo: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A video frame of a held photograph: shifted by up to 1 px (edges replicated), noise sd 2."""
        dy, dx = rng.integers(-1, 2, size=2)
        padded = np.pad(photo, 1, mode="edge")
        img = padded[1 + dy : 1 + dy + FACE_SIZE, 1 + dx : 1 + dx + FACE_SIZE].astype(np.float32)
        img += rng.normal(0.0, 2.0, size=img.shape).astype(np.float32)
        return np.clip(img + 0.5, 0, 255).astype(np.uint8)
