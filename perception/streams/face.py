"""Face streams: timestamped 48x48 grey face crops and/or 7-class FER scores, from video, images or ``.npz``.

A :class:`FaceSequence` holds ``M`` frames. Each frame has a time ``t`` [s], a ``detected`` flag, and (at
least one of) a 48x48 grey crop and a 7-class score vector in FER2013 order
(:data:`perception.thesis.FER_CLASSES`).

Frames without a detected face are **kept and marked**, never dropped: ``detected[m]`` is False, the crop
is all zeros, the box is ``(-1, -1, -1, -1)``, and the score row (if any) is the one-hot *neutral* vector.
Neutral is what the mood model reads as "no face" (transition probabilities 0.5/0.5), so a
consumer that ignores the mask still gets the documented behaviour; :meth:`FaceSequence.select` with
``seq.detected`` gives the face frames only.

Sources:

- :func:`read_video_faces`: a video file through OpenCV; ``t = i / fps`` with the container's frame rate
  (or ``fps=`` where the container has none).
- :func:`read_image_folder_faces`: a folder of images in natural file-name order (``f2.png`` before
  ``f10.png``); ``t = i / fps`` with the given ``fps``.
- :func:`read_faces` / :func:`write_faces`: dispatch on the path, and the project's own ``.npz`` format.

Each frame goes through :class:`FaceDetector`: OpenCV's Haar frontal-face cascade (``cv2.data.haarcascades``,
OpenCV 4.x; 5.x does not ship it), the largest face wins, and its box is cropped,
converted to grey and resized to 48x48 with ``INTER_AREA``.

Own format (``.npz``, written by :func:`write_faces`, read with ``allow_pickle=False``):

=========== ============== ======= =====================================================
key         shape          dtype   meaning
=========== ============== ======= =====================================================
format      ()             str     ``"seamless-faces"``
version     ()             int     ``1``
t           (M,)           float64 frame times [s], strictly increasing
detected    (M,)           bool    a face was found in the frame
images      (M, 48, 48)    uint8   grey crops (optional; zeros where not detected)
scores      (M, 7)         float64 FER class probabilities, rows sum to 1 (optional)
boxes       (M, 4)         int32   face box x, y, w, h in the source frame [px] (optional)
labels      (M,)           int8    annotated/shown class 0..6, -1 unknown (optional)
=========== ============== ======= =====================================================
"""

from __future__ import annotations

import logging
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from perception.errors import MalformedInputError
from perception.io import atomic_write, load_npz
from perception.thesis import FER_CLASSES

__all__ = [
    "FACE_SIZE",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "IMAGE_SUFFIXES",
    "N_CLASSES",
    "NEUTRAL_SCORES",
    "FaceDetector",
    "FaceSequence",
    "faces_from_frames",
    "read_faces",
    "read_image_folder_faces",
    "read_video_faces",
    "to_gray",
    "write_faces",
]

_log = logging.getLogger(__name__)

FACE_SIZE = 48  # crop side [px], FER2013
N_CLASSES = len(FER_CLASSES)
NEUTRAL_CLASS = FER_CLASSES.index("neutral")
NEUTRAL_SCORES = np.eye(N_CLASSES)[NEUTRAL_CLASS]
NEUTRAL_SCORES.setflags(write=False)
FORMAT_NAME = "seamless-faces"
FORMAT_VERSION = 1
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm", ".webp")
_SCORE_SUM_TOL = 1e-3  # float32 softmax rows sum to 1 within ~1e-6; 1e-3 also admits rounded CSV exports
_NO_BOX = (-1, -1, -1, -1)


def _frozen(a: np.ndarray) -> np.ndarray:
    # Always copy: freezing the caller's own array in place would surprise them.
    a = np.array(a, copy=True, order="C")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class FaceSequence:
    """``M`` timestamped face frames: grey crops and/or FER scores, plus a face-detected mask.

    Arrays are validated and stored read-only in ``__post_init__``.

    Attributes:
        t: Frame times, shape (M,), in [s]; finite, strictly increasing.
        images: Grey face crops, shape (M, 48, 48), uint8, or None. Meaningless where ``detected`` is False
            (the readers write zeros there).
        scores: FER2013 class probabilities, shape (M, 7), order :data:`perception.thesis.FER_CLASSES`,
            or None. Finite, in [0, 1], each row sums to 1 (within 1e-3; stored renormalised, float64).
            Rows where ``detected`` is False must be the one-hot neutral vector.
        detected: Face found in the frame, shape (M,), bool. None means all True.
        boxes: Face box ``(x, y, w, h)`` in the source frame, shape (M, 4), in [px], int32, or None;
            ``(-1, -1, -1, -1)`` where not detected.
        labels: Annotated (or, for synthetic faces, shown) class per frame, shape (M,), int8 in 0..6,
            -1 for unknown, or None.

    Raises:
        MalformedInputError: A field has the wrong shape or dtype, or holds NaN/inf, or ``t`` is not
            strictly increasing, or a score row does not sum to 1; the message names the field and frame.
    """

    t: np.ndarray
    images: np.ndarray | None = None
    scores: np.ndarray | None = None
    detected: np.ndarray | None = None
    boxes: np.ndarray | None = None
    labels: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=np.float64)
        if t.ndim != 1:
            raise MalformedInputError(f"FaceSequence.t: expected shape (M,), got {t.shape}")
        m = t.shape[0]
        _check_finite("t", t)
        _check_increasing(t)
        if self.images is None and self.scores is None:
            raise MalformedInputError("FaceSequence: needs images or scores (both are None)")

        if self.detected is None:
            detected = np.ones(m, dtype=bool)
        else:
            detected = np.asarray(self.detected)
            if detected.shape != (m,) or detected.dtype != np.bool_:
                raise MalformedInputError(
                    f"FaceSequence.detected: expected bool shape ({m},), "
                    f"got {detected.dtype} {detected.shape}"
                )

        images = None
        if self.images is not None:
            images = np.asarray(self.images)
            if images.shape != (m, FACE_SIZE, FACE_SIZE):
                raise MalformedInputError(
                    f"FaceSequence.images: expected shape ({m}, {FACE_SIZE}, {FACE_SIZE}), got {images.shape}"
                )
            if images.dtype != np.uint8:
                raise MalformedInputError(f"FaceSequence.images: expected dtype uint8, got {images.dtype}")

        scores = None
        if self.scores is not None:
            scores = np.asarray(self.scores)
            if scores.shape != (m, N_CLASSES):
                raise MalformedInputError(
                    f"FaceSequence.scores: expected shape ({m}, {N_CLASSES}), got {scores.shape}"
                )
            if not np.issubdtype(scores.dtype, np.floating):
                raise MalformedInputError(f"FaceSequence.scores: expected a float dtype, got {scores.dtype}")
            scores = scores.astype(np.float64)
            _check_finite("scores", scores)
            bad = np.flatnonzero(((scores < 0) | (scores > 1)).any(axis=1))
            if bad.size:
                i = int(bad[0])
                raise MalformedInputError(
                    f"FaceSequence.scores: frame {i}: values outside [0, 1]: {scores[i]}"
                )
            sums = scores.sum(axis=1)
            bad = np.flatnonzero(np.abs(sums - 1.0) > _SCORE_SUM_TOL)
            if bad.size:
                i = int(bad[0])
                raise MalformedInputError(f"FaceSequence.scores: frame {i}: row sums to {sums[i]:.6g}, not 1")
            # Renormalise only rows off by more than rounding, so that a write/read round trip is bit-exact.
            off_one = np.abs(sums - 1.0) > 1e-13
            scores[off_one] /= sums[off_one, None]
            off = ~detected & np.any(np.abs(scores - NEUTRAL_SCORES) > _SCORE_SUM_TOL, axis=1)
            if off.any():
                i = int(np.flatnonzero(off)[0])
                raise MalformedInputError(
                    f"FaceSequence.scores: frame {i} has no detected face "
                    "but its scores are not one-hot neutral"
                )

        boxes = None
        if self.boxes is not None:
            boxes = np.asarray(self.boxes)
            if boxes.shape != (m, 4) or not np.issubdtype(boxes.dtype, np.integer):
                raise MalformedInputError(
                    f"FaceSequence.boxes: expected integer shape ({m}, 4), got {boxes.dtype} {boxes.shape}"
                )
            boxes = boxes.astype(np.int32)

        labels = None
        if self.labels is not None:
            labels = np.asarray(self.labels)
            if labels.shape != (m,) or not np.issubdtype(labels.dtype, np.integer):
                raise MalformedInputError(
                    f"FaceSequence.labels: expected integer shape ({m},), got {labels.dtype} {labels.shape}"
                )
            bad = np.flatnonzero((labels < -1) | (labels >= N_CLASSES))
            if bad.size:
                i = int(bad[0])
                raise MalformedInputError(
                    f"FaceSequence.labels: frame {i}: {labels[i]} not in -1..{N_CLASSES - 1}"
                )
            labels = labels.astype(np.int8)

        object.__setattr__(self, "t", _frozen(t))
        object.__setattr__(self, "detected", _frozen(detected))
        object.__setattr__(self, "images", None if images is None else _frozen(images))
        object.__setattr__(self, "scores", None if scores is None else _frozen(scores))
        object.__setattr__(self, "boxes", None if boxes is None else _frozen(boxes))
        object.__setattr__(self, "labels", None if labels is None else _frozen(labels))

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def n_detected(self) -> int:
        """Number of frames with a detected face."""
        return int(np.count_nonzero(self.detected))

    @classmethod
    def _of_valid(cls, **fields: np.ndarray | None) -> FaceSequence:
        # A sequence of fields taken from validated sequences (a selection, or a join whose times were
        # checked): valid by construction, so __post_init__'s checks are skipped; the arrays are still copied
        # and frozen, and hold the same values and dtypes the checks would have stored.
        seq = object.__new__(cls)
        for name, a in fields.items():
            object.__setattr__(seq, name, None if a is None else _frozen(a))
        return seq

    def select(self, index: slice | np.ndarray | Sequence[int]) -> FaceSequence:
        """Return the frames picked by ``index`` (a slice, a bool mask (M,) or increasing integer indices).

        Raises:
            MalformedInputError: Integer indices that are not strictly increasing.
        """
        idx = index if isinstance(index, slice) else np.asarray(index)
        t = self.t[idx]
        keeps_order = (index.step or 1) > 0 if isinstance(index, slice) else idx.dtype == np.bool_
        if not keeps_order:  # integer indices or a backward slice
            _check_increasing(t)
        return FaceSequence._of_valid(
            t=t,
            images=None if self.images is None else self.images[idx],
            scores=None if self.scores is None else self.scores[idx],
            detected=self.detected[idx],
            boxes=None if self.boxes is None else self.boxes[idx],
            labels=None if self.labels is None else self.labels[idx],
        )

    def with_scores(self, scores: np.ndarray) -> FaceSequence:
        """Return a copy with ``scores`` (M, 7) set; rows of undetected frames become one-hot neutral."""
        scores = np.array(scores, dtype=np.float64)
        if scores.shape == (len(self), N_CLASSES):
            scores[~self.detected] = NEUTRAL_SCORES
        return FaceSequence(
            t=self.t,
            images=self.images,
            scores=scores,
            detected=self.detected,
            boxes=self.boxes,
            labels=self.labels,
        )

    @staticmethod
    def concat(seqs: Iterable[FaceSequence]) -> FaceSequence:
        """Join sequences in time order (each must start after the previous one ends).

        Optional fields are kept only where every part has them.

        Raises:
            MalformedInputError: ``seqs`` is empty, or the joined times are not strictly increasing.
        """
        seqs = list(seqs)
        if not seqs:
            raise MalformedInputError("FaceSequence.concat: no sequences given")

        def join(name: str) -> np.ndarray | None:
            parts = [getattr(s, name) for s in seqs]
            return None if any(p is None for p in parts) else np.concatenate(parts)

        t = np.concatenate([s.t for s in seqs])
        _check_increasing(t)  # every part is valid; only where they meet may the times go back
        return FaceSequence._of_valid(
            t=t,
            images=join("images"),
            scores=join("scores"),
            detected=np.concatenate([s.detected for s in seqs]),
            boxes=join("boxes"),
            labels=join("labels"),
        )


def _check_increasing(t: np.ndarray) -> None:
    if t.shape[0] > 1:
        bad = np.flatnonzero(np.diff(t) <= 0)
        if bad.size:
            i = int(bad[0]) + 1
            raise MalformedInputError(
                f"FaceSequence.t: not strictly increasing at frame {i} (t[{i - 1}]={t[i - 1]!r}, t[{i}]={t[i]!r})"
            )


def _check_finite(name: str, a: np.ndarray) -> None:
    bad = ~np.isfinite(a)
    if bad.any():
        i = int(np.flatnonzero(bad.reshape(a.shape[0], -1).any(axis=1))[0])
        raise MalformedInputError(f"FaceSequence.{name}: frame {i} is not finite: {a[i]}")


class FaceDetector:
    """OpenCV Haar frontal-face detector plus the 48x48 grey crop of the largest face.

    Args:
        cascade: Path of a Haar cascade XML; None uses OpenCV's ``haarcascade_frontalface_default.xml``.
        scale_factor: ``detectMultiScale`` image-pyramid step (> 1).
        min_neighbors: ``detectMultiScale`` minimum neighbour count; higher means fewer false positives.
        min_size: Smallest face side to look for, in [px] of the source frame.
        margin: Fraction of the box side added on every side before cropping (0 = the Haar box itself,
            the framing of the synthetic faces; the real-camera checkpoint records the margin that matches
            FER2013's framing as ``meta["crop_margin"]``, which ``seamless-sim perceive`` applies).

    Raises:
        MalformedInputError: The cascade file is missing or cannot be loaded (for example OpenCV 5.x, which
            ships no cascades).
    """

    def __init__(
        self,
        cascade: str | Path | None = None,
        *,
        scale_factor: float = 1.1,
        min_neighbors: int = 5,
        min_size: int = 24,
        margin: float = 0.0,
    ) -> None:
        import cv2

        if cascade is None:
            data = getattr(cv2, "data", None)
            if data is None or not hasattr(cv2, "CascadeClassifier"):
                raise MalformedInputError(
                    f"OpenCV {cv2.__version__} ships no Haar cascades; install opencv-python-headless<5"
                )
            cascade = Path(data.haarcascades) / "haarcascade_frontalface_default.xml"
        cascade = Path(cascade)
        try:
            self._classifier = cv2.CascadeClassifier(str(cascade))
        except (cv2.error, SystemError) as exc:  # malformed XML raises from inside OpenCV
            raise MalformedInputError(
                f"{cascade}: cannot load Haar cascade ({str(exc).strip()[:200]})"
            ) from None
        if self._classifier.empty():
            raise MalformedInputError(f"{cascade}: cannot load Haar cascade")
        if scale_factor <= 1.0:
            raise ValueError(f"scale_factor must be > 1, got {scale_factor}")
        if margin < 0:
            raise ValueError(f"margin must be >= 0, got {margin}")
        self.cascade = cascade
        self.scale_factor = float(scale_factor)
        self.min_neighbors = int(min_neighbors)
        self.min_size = int(min_size)
        self.margin = float(margin)

    def detect_all(self, gray: np.ndarray) -> list[tuple[int, int, int, int]]:
        """Every face box ``(x, y, w, h)`` [px] the cascade finds in a grey uint8 frame (H, W)."""
        found = self._classifier.detectMultiScale(
            gray,
            scaleFactor=self.scale_factor,
            minNeighbors=self.min_neighbors,
            minSize=(self.min_size, self.min_size),
        )
        return [(int(b[0]), int(b[1]), int(b[2]), int(b[3])) for b in found]

    def detect(self, gray: np.ndarray) -> tuple[int, int, int, int] | None:
        """Box ``(x, y, w, h)`` [px] of the largest face in a grey uint8 frame (H, W), or None."""
        found = self.detect_all(gray)
        if not found:
            return None
        return max(found, key=lambda b: b[2] * b[3])

    def crop(self, gray: np.ndarray, box: tuple[int, int, int, int]) -> np.ndarray:
        """The 48x48 uint8 crop of ``box`` (grown by ``margin``, clipped to the frame) from a grey frame."""
        import cv2

        x, y, w, h = box
        dx, dy = round(w * self.margin), round(h * self.margin)
        x0, y0 = max(x - dx, 0), max(y - dy, 0)
        x1, y1 = min(x + w + dx, gray.shape[1]), min(y + h + dy, gray.shape[0])
        return cv2.resize(gray[y0:y1, x0:x1], (FACE_SIZE, FACE_SIZE), interpolation=cv2.INTER_AREA)

    def __call__(self, frame: np.ndarray) -> tuple[np.ndarray | None, tuple[int, int, int, int] | None]:
        """Detect and crop: frame (H, W) grey or (H, W, 3) BGR uint8 -> (crop (48, 48) | None, box | None)."""
        gray = to_gray(frame)
        box = self.detect(gray)
        if box is None:
            return None, None
        return self.crop(gray, box), box


def to_gray(frame: np.ndarray) -> np.ndarray:
    """A uint8 frame (H, W), (H, W, 1), (H, W, 3) BGR or (H, W, 4) BGRA -> grey (H, W) uint8.

    Raises:
        MalformedInputError: Wrong dtype or shape.
    """
    import cv2

    frame = np.asarray(frame)
    if frame.dtype != np.uint8:
        raise MalformedInputError(f"frame: expected dtype uint8, got {frame.dtype}")
    if frame.ndim == 2:
        return frame
    if frame.ndim == 3 and frame.shape[2] == 1:
        return frame[:, :, 0]
    if frame.ndim == 3 and frame.shape[2] == 3:
        return cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    if frame.ndim == 3 and frame.shape[2] == 4:
        return cv2.cvtColor(frame, cv2.COLOR_BGRA2GRAY)
    raise MalformedInputError(f"frame: expected shape (H, W) or (H, W, 1|3|4), got {frame.shape}")


class _Collector:
    """Accumulates per-frame crops/boxes, marking frames without a face."""

    def __init__(self, detector: FaceDetector | None, detect: bool) -> None:
        self.detector = detector if detector is not None or not detect else FaceDetector()
        self.detect = detect
        self.images: list[np.ndarray] = []
        self.boxes: list[tuple[int, int, int, int]] = []
        self.detected: list[bool] = []

    def add(self, frame: np.ndarray) -> None:
        import cv2

        gray = to_gray(frame)
        if not self.detect:
            # The frame is already a face crop: use all of it.
            crop = cv2.resize(gray, (FACE_SIZE, FACE_SIZE), interpolation=cv2.INTER_AREA)
            box: tuple[int, int, int, int] | None = (0, 0, gray.shape[1], gray.shape[0])
        else:
            assert self.detector is not None
            box = self.detector.detect(gray)
            crop = None if box is None else self.detector.crop(gray, box)
        if crop is None or box is None:
            self.images.append(np.zeros((FACE_SIZE, FACE_SIZE), np.uint8))
            self.boxes.append(_NO_BOX)
            self.detected.append(False)
        else:
            self.images.append(crop)
            self.boxes.append(box)
            self.detected.append(True)

    def sequence(self, t: np.ndarray) -> FaceSequence:
        m = len(self.images)
        return FaceSequence(
            t=t,
            images=np.stack(self.images) if m else np.zeros((0, FACE_SIZE, FACE_SIZE), np.uint8),
            detected=np.array(self.detected, dtype=bool),
            boxes=np.array(self.boxes, dtype=np.int32).reshape(m, 4),
        )


def faces_from_frames(
    frames: Iterable[np.ndarray],
    t: np.ndarray,
    *,
    detector: FaceDetector | None = None,
    detect: bool = True,
) -> FaceSequence:
    """Detect and crop faces in in-memory frames.

    Args:
        frames: M frames, each (H, W) grey or (H, W, 3) BGR uint8.
        t: Frame times, shape (M,), in [s].
        detector: Detector to use; None builds the default :class:`FaceDetector`.
        detect: False treats every frame as an already-cropped face (it is only resized to 48x48).

    Returns:
        The sequence, frames without a face marked (``detected`` False).
    """
    c = _Collector(detector, detect)
    for i, frame in enumerate(frames):
        try:
            c.add(frame)
        except MalformedInputError as exc:
            raise MalformedInputError(f"frame {i}: {exc}") from None
    t = np.asarray(t, dtype=np.float64)
    if t.shape != (len(c.images),):
        raise MalformedInputError(f"t: expected shape ({len(c.images)},), got {t.shape}")
    return c.sequence(t)


def read_video_faces(
    path: str | Path,
    *,
    fps: float | None = None,
    detector: FaceDetector | None = None,
    detect: bool = True,
    max_frames: int | None = None,
) -> FaceSequence:
    """Read a video file with OpenCV and crop the face of every frame.

    Args:
        path: Video file (any container/codec the installed OpenCV FFmpeg build reads).
        fps: Frame rate [Hz] used for timestamps; None takes the container's (an error where it has none).
        detector: Face detector; None builds the default :class:`FaceDetector`.
        detect: False treats every frame as an already-cropped face.
        max_frames: Stop after this many frames (None: all).

    Returns:
        The sequence with ``t = i / fps`` [s]; frames without a face are marked, not dropped.

    Raises:
        MalformedInputError: The file is missing, cannot be opened or holds no decodable frame, the frame
            rate is unknown, or decoding stops before the frame count the container declares (truncated file);
            the message names the file (and the frame).
    """
    import cv2

    path = Path(path)
    if not path.is_file():
        raise MalformedInputError(f"{path}: no such video file")
    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            raise MalformedInputError(f"{path}: cannot open as a video")
        if fps is None:
            fps = float(cap.get(cv2.CAP_PROP_FPS))
            if not np.isfinite(fps) or fps <= 0:
                raise MalformedInputError(f"{path}: the container gives no frame rate; pass fps=")
        elif not _positive_rate(fps):
            raise MalformedInputError(f"{path}: fps must be a positive finite number, got {fps!r}")
        declared = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        c = _Collector(detector, detect)
        while max_frames is None or len(c.images) < max_frames:
            ok, frame = cap.read()
            if not ok:
                break
            try:
                c.add(frame)
            except MalformedInputError as exc:
                raise MalformedInputError(f"{path}: frame {len(c.images)}: {exc}") from None
    finally:
        cap.release()
    n = len(c.images)
    if n == 0:
        raise MalformedInputError(f"{path}: no decodable video frame")
    if max_frames is None and declared > 0 and n < declared:
        raise MalformedInputError(
            f"{path}: frame {n}: cannot decode (the container declares {declared} frames; truncated file?)"
        )
    _log.debug("%s: %d frames at %.3f Hz, %d with a face", path, n, fps, sum(c.detected))
    return c.sequence(np.arange(n) / fps)


def _natural_key(p: Path) -> list[Any]:
    return [int(s) if s.isdigit() else s.lower() for s in re.split(r"(\d+)", p.name)]


def read_image_folder_faces(
    path: str | Path,
    fps: float,
    *,
    detector: FaceDetector | None = None,
    detect: bool = True,
) -> FaceSequence:
    """Read a folder of frame images (natural file-name order) and crop the face of each.

    Files whose suffix is not in :data:`IMAGE_SUFFIXES` are ignored (a ``.txt`` note does not break a folder).

    Args:
        path: Folder of images.
        fps: Frame rate [Hz]: image ``i`` (in order) gets ``t = i / fps``.
        detector: Face detector; None builds the default :class:`FaceDetector`.
        detect: False treats every image as an already-cropped face (for example FER2013-style crops).

    Raises:
        MalformedInputError: The folder is missing or holds no image, or an image cannot be decoded (the
            message names that file).
    """
    import cv2

    path = Path(path)
    if not path.is_dir():
        raise MalformedInputError(f"{path}: no such image folder")
    if not _positive_rate(fps):
        raise MalformedInputError(f"{path}: fps must be a positive finite number, got {fps!r}")
    files = sorted(
        (p for p in path.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES), key=_natural_key
    )
    if not files:
        raise MalformedInputError(f"{path}: no image files ({', '.join(IMAGE_SUFFIXES)})")
    c = _Collector(detector, detect)
    for f in files:
        frame = cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
        if frame is None:
            raise MalformedInputError(f"{f}: cannot decode image")
        if frame.dtype != np.uint8:  # 16-bit PNG/TIFF: scale to 8 bit
            if frame.dtype != np.uint16:
                raise MalformedInputError(f"{f}: unsupported pixel type {frame.dtype}")
            frame = (frame >> 8).astype(np.uint8)
        try:
            c.add(frame)
        except MalformedInputError as exc:
            raise MalformedInputError(f"{f}: {exc}") from None
    return c.sequence(np.arange(len(files)) / fps)


def _positive_rate(fps: Any) -> bool:
    """Whether ``fps`` is a real number > 0 and finite (bools and strings are not)."""
    if isinstance(fps, bool) or not isinstance(fps, int | float | np.integer | np.floating):
        return False
    return bool(np.isfinite(fps) and fps > 0)


def read_faces(
    path: str | Path,
    *,
    fps: float | None = None,
    detector: FaceDetector | None = None,
    detect: bool = True,
) -> FaceSequence:
    """Read a face stream: own ``.npz`` format, an image folder, or a video file.

    Args:
        path: ``.npz`` file (:func:`write_faces`), a folder of images, or any other file as a video.
        fps: Frame rate [Hz]; required for image folders, optional for videos, ignored for ``.npz``.
        detector: Face detector for video/images; None builds the default :class:`FaceDetector`.
        detect: False treats every video frame/image as an already-cropped face.

    Raises:
        MalformedInputError: Missing, unreadable or malformed input, or an ``fps`` that is not a positive
            finite number (the message names the file).
    """
    path = Path(path)
    if fps is not None and not _positive_rate(fps):
        raise MalformedInputError(f"{path}: fps must be a positive finite number, got {fps!r}")
    if path.is_dir():
        if fps is None:
            raise MalformedInputError(f"{path}: an image folder needs fps=")
        return read_image_folder_faces(path, fps, detector=detector, detect=detect)
    if path.suffix.lower() == ".npz":
        return _read_npz(path)
    return read_video_faces(path, fps=fps, detector=detector, detect=detect)


def write_faces(path: str | Path, seq: FaceSequence) -> Path:
    """Write a sequence in the project's own ``.npz`` format (see the module docstring); returns the path."""
    path = Path(path)
    if path.suffix.lower() != ".npz":
        raise ValueError(f"{path}: the own face format is .npz")
    arrays: dict[str, np.ndarray] = {
        "format": np.array(FORMAT_NAME),
        "version": np.array(FORMAT_VERSION),
        "t": seq.t,
        "detected": seq.detected,
    }
    for name in ("images", "scores", "boxes", "labels"):
        value = getattr(seq, name)
        if value is not None:
            arrays[name] = value
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "wb") as fh:  # a crash never leaves half a file behind
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
    return path


def _read_npz(path: Path) -> FaceSequence:
    if not path.is_file():
        raise MalformedInputError(f"{path}: no such file")
    # Member headers are checked against their sizes (and a size cap) before anything is allocated.
    data = load_npz(path, kind=FORMAT_NAME)
    fmt = data.get("format")
    if fmt is None or fmt.shape != () or str(fmt) != FORMAT_NAME:
        raise MalformedInputError(f"{path}: field 'format': expected {FORMAT_NAME!r}, got {fmt!r}")
    version = data.get("version")
    if version is None or version.shape != () or int(version) != FORMAT_VERSION:
        raise MalformedInputError(f"{path}: field 'version': expected {FORMAT_VERSION}, got {version!r}")
    for key in ("t", "detected"):
        if key not in data:
            raise MalformedInputError(f"{path}: missing field {key!r}")
    unknown = set(data) - {"format", "version", "t", "detected", "images", "scores", "boxes", "labels"}
    if unknown:
        raise MalformedInputError(f"{path}: unknown fields {sorted(unknown)}")
    try:
        return FaceSequence(
            t=data["t"],
            images=data.get("images"),
            scores=data.get("scores"),
            detected=data["detected"],
            boxes=data.get("boxes"),
            labels=data.get("labels"),
        )
    except MalformedInputError as exc:
        raise MalformedInputError(f"{path}: {exc}") from None
