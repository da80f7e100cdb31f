"""FER2013 readers and writer: ``fer2013.csv`` and the Kaggle image-folder layout, as :class:`LabeledFaces`.

No torch here, so that the simulated person can show real FER2013 faces
(:class:`~perception.synthetic.RealFaceBank`) without the CNN's dependencies;
:mod:`perception.face` re-exports every name.
"""

from __future__ import annotations

import csv
import logging
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from perception.errors import MalformedInputError
from perception.io import atomic_write, parse_ascii_int
from perception.streams.face import FACE_SIZE, N_CLASSES
from perception.thesis import FER_CLASSES

__all__ = [
    "FER_USAGES",
    "LabeledFaces",
    "load_fer2013",
    "load_fer2013_folder",
    "read_fer2013",
    "write_fer2013",
]

_log = logging.getLogger(__name__)

FER_USAGES = ("Training", "PublicTest", "PrivateTest")
_N_PIXELS = FACE_SIZE * FACE_SIZE


@dataclass(frozen=True)
class LabeledFaces:
    """Labelled 48x48 grey faces (a FER2013 split, or synthetic faces).

    Attributes:
        images: Shape (N, 48, 48), uint8.
        labels: Shape (N,), int64, FER class indices 0..6 (:data:`perception.thesis.FER_CLASSES`).

    Raises:
        MalformedInputError: Wrong shapes or dtypes, or labels outside 0..6.
    """

    images: np.ndarray
    labels: np.ndarray

    def __post_init__(self) -> None:
        images, labels = np.asarray(self.images), np.asarray(self.labels)
        if images.ndim != 3 or images.shape[1:] != (FACE_SIZE, FACE_SIZE) or images.dtype != np.uint8:
            raise MalformedInputError(
                f"LabeledFaces.images: expected uint8 (N, 48, 48), got {images.dtype} {images.shape}"
            )
        if labels.shape != (images.shape[0],) or not np.issubdtype(labels.dtype, np.integer):
            raise MalformedInputError(
                f"LabeledFaces.labels: expected integer shape ({images.shape[0]},), "
                f"got {labels.dtype} {labels.shape}"
            )
        bad = np.flatnonzero((labels < 0) | (labels >= N_CLASSES))
        if bad.size:
            raise MalformedInputError(
                f"LabeledFaces.labels: index {bad[0]}: {labels[bad[0]]} not in 0..{N_CLASSES - 1}"
            )
        object.__setattr__(self, "images", images)
        object.__setattr__(self, "labels", labels.astype(np.int64))

    def __len__(self) -> int:
        return int(self.labels.shape[0])


def load_fer2013(path: str | Path, *, progress: bool = False) -> dict[str, LabeledFaces]:
    """Read ``fer2013.csv`` (columns ``emotion``, ``pixels``, ``Usage``, in any order).

    ``pixels`` holds 2304 space-separated grey levels 0..255, row by row; ``Usage`` is one of
    ``Training`` (28,709 rows in the real file), ``PublicTest`` (3,589, the usual validation split) and
    ``PrivateTest`` (3,589, the usual test split). A file without a ``Usage`` column (Kaggle's ``train.csv``)
    counts as all ``Training``. Header names are matched after stripping spaces (``icml_face_data.csv``
    writes ``" Usage"``).

    Args:
        path: The CSV file.
        progress: Show a tqdm progress bar (by bytes read).

    Returns:
        ``{"Training": ..., "PublicTest": ..., "PrivateTest": ...}``; a split absent from the file is empty.

    Raises:
        MalformedInputError: Missing/empty file, missing columns, or a malformed row (wrong field count,
            non-integer or out-of-range emotion or pixel, wrong pixel count, unknown Usage); the message
            names the file and line.
    """
    path = Path(path)
    if not path.is_file():
        raise MalformedInputError(f"{path}: no such file")
    _sniff_csv(path)
    images: dict[str, list[np.ndarray]] = {u: [] for u in FER_USAGES}
    labels: dict[str, list[int]] = {u: [] for u in FER_USAGES}
    from tqdm import tqdm

    size = path.stat().st_size
    with (
        open(path, newline="", encoding="utf-8-sig") as fh,
        tqdm(total=size, unit="B", unit_scale=True, desc=f"reading {path.name}", disable=not progress) as bar,
    ):
        reader = csv.reader(fh)
        try:
            header = next(reader)
        except StopIteration:
            raise MalformedInputError(
                f"{path}: empty file (expected a header: emotion,pixels,Usage)"
            ) from None
        except (csv.Error, UnicodeDecodeError) as exc:
            raise MalformedInputError(f"{path}:1: cannot parse the header ({exc})") from None
        names = [h.strip() for h in header]
        missing = [c for c in ("emotion", "pixels") if c not in names]
        if missing:
            raise MalformedInputError(f"{path}:1: header {header} lacks column(s) {', '.join(missing)}")
        i_emo, i_pix = names.index("emotion"), names.index("pixels")
        i_use = names.index("Usage") if "Usage" in names else None
        n_fields = len(names)
        last = done = 0
        while True:
            try:
                row = next(reader)
            except StopIteration:
                break
            except (csv.Error, UnicodeDecodeError) as exc:
                raise MalformedInputError(f"{path}:{reader.line_num + 1}: cannot parse CSV ({exc})") from None
            line = reader.line_num
            if not row:  # blank line
                continue
            if len(row) != n_fields:
                hint = " (truncated row?)" if len(row) < n_fields else ""
                raise MalformedInputError(f"{path}:{line}: expected {n_fields} fields, got {len(row)}{hint}")
            emo = row[i_emo].strip()
            try:
                label = parse_ascii_int(emo)  # int() would take '1_0' and non-ASCII digits
            except ValueError:
                raise MalformedInputError(f"{path}:{line}: emotion {emo!r} is not an integer") from None
            if not 0 <= label < N_CLASSES:
                raise MalformedInputError(f"{path}:{line}: emotion {label} not in 0..{N_CLASSES - 1}")
            usage = row[i_use].strip() if i_use is not None else "Training"
            if usage not in images:
                raise MalformedInputError(
                    f"{path}:{line}: Usage {usage!r} not one of {', '.join(FER_USAGES)}"
                )
            images[usage].append(_parse_pixels(row[i_pix], path, line))
            labels[usage].append(label)
            if progress:
                done += sum(map(len, row)) + len(row)  # about the bytes of the row (ASCII file)
                if line - last >= 256:
                    bar.update(min(done, size) - bar.n)
                    last = line
        bar.update(size - bar.n)
    total = sum(len(v) for v in labels.values())
    if total == 0:
        raise MalformedInputError(f"{path}: no data rows")
    return _splits(path, images, labels)


_CLASS_ALIASES = {
    "angry": "angry", "anger": "angry",
    "disgust": "disgust", "disgusted": "disgust",
    "fear": "fear", "fearful": "fear", "scared": "fear",
    "happy": "happy", "happiness": "happy",
    "sad": "sad", "sadness": "sad",
    "surprise": "surprise", "surprised": "surprise",
    "neutral": "neutral",
}  # fmt: skip
_SPLIT_DIRS = {"train": "Training", "training": "Training", "val": "PublicTest", "valid": "PublicTest",
               "validation": "PublicTest", "publictest": "PublicTest", "test": "PrivateTest",
               "privatetest": "PrivateTest"}  # fmt: skip


def read_fer2013(path: str | Path, *, progress: bool = False) -> dict[str, LabeledFaces]:
    """Read FER2013 from a ``fer2013.csv`` (:func:`load_fer2013`) or an image-folder tree.

    A folder is read by :func:`load_fer2013_folder`.

    Raises:
        MalformedInputError: Neither layout, or a malformed file (see the two readers).
    """
    path = Path(path)
    if path.is_dir():
        return load_fer2013_folder(path, progress=progress)
    return load_fer2013(path, progress=progress)


def load_fer2013_folder(root: str | Path, *, progress: bool = False) -> dict[str, LabeledFaces]:
    """Read the FER2013 image-folder layout: ``<split>/<class>/<image>`` under ``root``.

    The Kaggle layout has ``train/<class>/Training_*.jpg`` and ``test/<class>/PublicTest_*.jpg`` and
    ``PrivateTest_*.jpg``: a file-name prefix ``Training``/``PublicTest``/``PrivateTest`` names the split;
    without one the folder does (``train`` -> Training, ``val``/``validation``/``publictest`` -> PublicTest,
    ``test``/``privatetest`` -> PrivateTest). Class folders are the FER2013 names (case-insensitive, with
    common aliases such as ``happiness``, ``surprised``). Images are read grey; an image that is not 48x48
    is resized with ``INTER_AREA`` (logged once). Files are read in sorted order, so the result is the same
    on every machine.

    Args:
        root: The folder holding the split folders.
        progress: Show a tqdm progress bar.

    Returns:
        ``{"Training": ..., "PublicTest": ..., "PrivateTest": ...}``; a split absent from the tree is empty.

    Raises:
        MalformedInputError: No split folders, an unknown class folder (the message lists the valid names),
            an unreadable image (named), or no images at all.
    """
    import cv2
    from tqdm import tqdm

    root = Path(root)
    if not root.is_dir():
        raise MalformedInputError(f"{root}: no such folder")
    split_dirs = sorted(d for d in root.iterdir() if d.is_dir() and d.name.lower() in _SPLIT_DIRS)
    if not split_dirs:
        found = sorted(d.name for d in root.iterdir() if d.is_dir())[:8]
        raise MalformedInputError(
            f"{root}: not a FER2013 image-folder tree (expected split folders such as train/ and test/ "
            f"holding one folder per class; found {found or 'no folders'})"
        )
    files: list[tuple[Path, str, int]] = []
    for split_dir in split_dirs:
        for class_dir in sorted(d for d in split_dir.iterdir() if d.is_dir()):
            name = _CLASS_ALIASES.get(class_dir.name.lower())
            if name is None:
                raise MalformedInputError(
                    f"{class_dir}: unknown class folder {class_dir.name!r}; valid: {', '.join(FER_CLASSES)}"
                )
            label = FER_CLASSES.index(name)
            for f in sorted(class_dir.iterdir()):
                if not f.is_file() or f.name.startswith("."):
                    continue
                prefix = f.name.split("_", 1)[0]
                usage = prefix if prefix in FER_USAGES else _SPLIT_DIRS[split_dir.name.lower()]
                files.append((f, usage, label))
    if not files:
        raise MalformedInputError(f"{root}: no images under {', '.join(d.name for d in split_dirs)}")
    images: dict[str, list[np.ndarray]] = {u: [] for u in FER_USAGES}
    labels: dict[str, list[int]] = {u: [] for u in FER_USAGES}
    resized = 0
    for f, usage, label in tqdm(files, desc=f"reading {root.name}", unit="img", disable=not progress):
        img = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)
        if img is None or img.size == 0:
            raise MalformedInputError(f"{f}: unreadable image (not a format OpenCV decodes)")
        if img.shape != (FACE_SIZE, FACE_SIZE):
            img = cv2.resize(img, (FACE_SIZE, FACE_SIZE), interpolation=cv2.INTER_AREA)
            resized += 1
        images[usage].append(img)
        labels[usage].append(label)
    if resized:
        _log.warning("%s: %d images were not 48x48 and were resized", root, resized)
    return _splits(root, images, labels)


def _splits(
    source: Path, images: dict[str, list[np.ndarray]], labels: dict[str, list[int]]
) -> dict[str, LabeledFaces]:
    out = {}
    for u in FER_USAGES:
        arr = np.stack(images[u]) if images[u] else np.zeros((0, FACE_SIZE, FACE_SIZE), np.uint8)
        out[u] = LabeledFaces(arr, np.array(labels[u], dtype=np.int64))
    _log.info("%s: %s", source, ", ".join(f"{u} {len(out[u])}" for u in FER_USAGES))
    return out


def _sniff_csv(path: Path) -> None:
    # A Git LFS pointer or a saved HTML page instead of the real file: say so instead of a parse error.
    with open(path, "rb") as fh:
        head = fh.read(512)
    text = head.decode("latin-1").lstrip().lower()
    if text.startswith("version https://git-lfs"):
        raise MalformedInputError(
            f"{path}: a Git LFS pointer, not the data "
            "(run `git lfs pull` in its repository, or download the file itself)"
        )
    if text.startswith(("<!doctype html", "<html", "<?xml")):
        raise MalformedInputError(
            f"{path}: an HTML/XML page, not fer2013.csv (the download saved a web page)"
        )


def _parse_pixels(text: str, path: Path, line: int) -> np.ndarray:
    tokens = text.split()
    if len(tokens) != _N_PIXELS:
        raise MalformedInputError(f"{path}:{line}: pixels has {len(tokens)} values, expected {_N_PIXELS}")
    bad = next((t for t in tokens if not (t.isascii() and t.isdigit())), None)
    if bad is not None:
        raise MalformedInputError(f"{path}:{line}: pixels: value {bad!r} is not an integer 0..255")
    values = np.array(tokens, dtype=np.int64)
    out_of_range = (values < 0) | (values > 255)
    if out_of_range.any():
        k = int(np.flatnonzero(out_of_range)[0])
        raise MalformedInputError(f"{path}:{line}: pixels: value {values[k]} (pixel {k}) outside 0..255")
    return values.astype(np.uint8).reshape(FACE_SIZE, FACE_SIZE)


def write_fer2013(path: str | Path, splits: Mapping[str, LabeledFaces]) -> Path:
    """Write faces in the ``fer2013.csv`` format (header ``emotion,pixels,Usage``), splits in order given."""
    path = Path(path)
    for u in splits:
        if u not in FER_USAGES:
            raise ValueError(f"unknown Usage {u!r}; valid: {', '.join(FER_USAGES)}")
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["emotion", "pixels", "Usage"])
        for usage, data in splits.items():
            for img, label in zip(data.images, data.labels, strict=True):
                w.writerow([int(label), " ".join(map(str, img.reshape(-1).tolist())), usage])
    return path
