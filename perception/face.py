"""Face emotion CNN of thesis Table 3-11: FER2013 loader, training, evaluation report and inference wrapper.

Network (:class:`FaceCNN`), input 48x48x1 grey:

======== ============ ============ ===============================================================
layer    input        output       contents
======== ============ ============ ===============================================================
Conv. 1  48x48x1      24x24x32     conv 3x3 (pad 1), batch norm, ReLU, dropout, max-pool 2x2
Conv. 2  24x24x32     12x12x64     same
Conv. 3  12x12x64     6x6x128      same
FC. 1    4608         256          linear, ReLU, dropout
FC. 2    256          128          linear, ReLU, dropout
FC. 3    128          7            linear (logits, FER2013 class order)
======== ============ ============ ===============================================================

Choices where the thesis is silent: ReLU after each batch norm, dropout 0.1 after the conv blocks and 0.3
after FC 1 and FC 2, and each image standardised to zero mean and unit standard deviation inside the
network (so faces of any brightness and contrast look alike, and the checkpoint carries its own
preprocessing). Training: Adam (lr 1e-3), batch 128, cross-entropy (the thesis' "categorical
cross-entropy"), random horizontal flips and shifts of up to 2 px.

Checkpoints (:func:`save_checkpoint`) are a plain dict loaded with ``torch.load(..., weights_only=True)``:
``{"format": "seamless-face-cnn", "version": 1, "model": {...constructor args}, "state_dict": {...},
"meta": {...}}``; floating tensors may be stored as float16 (``half=True``) and are restored to float32.
The shipped checkpoint, trained on synthetic faces by ``seamless-sim train-face --synthetic``, lives in
``assets/weights/face_cnn_synthetic.pt`` next to its report; :meth:`FaceClassifier.load` finds it.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

import seamless_assets
from perception.errors import MalformedInputError, PerceptionError
from perception.streams.face import FACE_SIZE, N_CLASSES, FaceSequence
from perception.thesis import FER_CLASSES, NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS

__all__ = [
    "CHECKPOINT_FORMAT",
    "DEFAULT_CHECKPOINT",
    "FER_USAGES",
    "WEIGHTS_DIR",
    "FaceCNN",
    "FaceClassifier",
    "LabeledFaces",
    "TrainConfig",
    "TrainResult",
    "evaluate",
    "load_checkpoint",
    "load_fer2013",
    "plot_confusion",
    "save_checkpoint",
    "save_report",
    "train_face_cnn",
    "write_fer2013",
]

_log = logging.getLogger(__name__)

WEIGHTS_DIR = seamless_assets.path("weights")  # package data (the repository's assets/weights)
DEFAULT_CHECKPOINT = WEIGHTS_DIR / "face_cnn_synthetic.pt"
CHECKPOINT_FORMAT = "seamless-face-cnn"
_CHECKPOINT_VERSION = 1
FER_USAGES = ("Training", "PublicTest", "PrivateTest")
_N_PIXELS = FACE_SIZE * FACE_SIZE
_GROUPS = {
    "positive": POSITIVE_EMOTIONS,
    "negative": NEGATIVE_EMOTIONS,
    "neutral": (FER_CLASSES.index("neutral"),),
}


# ---------------------------------------------------------------------------------------------- data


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
                label = int(emo)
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
    out = {}
    for u in FER_USAGES:
        arr = np.stack(images[u]) if images[u] else np.zeros((0, FACE_SIZE, FACE_SIZE), np.uint8)
        out[u] = LabeledFaces(arr, np.array(labels[u], dtype=np.int64))
    _log.info("%s: %s", path, ", ".join(f"{u} {len(out[u])}" for u in FER_USAGES))
    return out


def _parse_pixels(text: str, path: Path, line: int) -> np.ndarray:
    tokens = text.split()
    if len(tokens) != _N_PIXELS:
        raise MalformedInputError(f"{path}:{line}: pixels has {len(tokens)} values, expected {_N_PIXELS}")
    try:
        values = np.array(tokens, dtype=np.int64)
    except ValueError:
        bad = next(t for t in tokens if not t.isdigit())
        raise MalformedInputError(f"{path}:{line}: pixels: value {bad!r} is not an integer 0..255") from None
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
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["emotion", "pixels", "Usage"])
        for usage, data in splits.items():
            for img, label in zip(data.images, data.labels, strict=True):
                w.writerow([int(label), " ".join(map(str, img.reshape(-1).tolist())), usage])
    return path


# ---------------------------------------------------------------------------------------------- model


class FaceCNN(nn.Module):
    """The Table 3-11 CNN: 3 conv blocks (32, 64, 128 channels) -> 4608 -> 256 -> 128 -> 7 logits.

    Args:
        n_classes: Output classes (7 for FER2013).
        dropout_conv: Dropout probability after each conv block's batch norm.
        dropout_fc: Dropout probability after FC 1 and FC 2.
    """

    def __init__(
        self, n_classes: int = N_CLASSES, dropout_conv: float = 0.1, dropout_fc: float = 0.3
    ) -> None:
        super().__init__()
        self.config = {
            "n_classes": int(n_classes),
            "dropout_conv": float(dropout_conv),
            "dropout_fc": float(dropout_fc),
        }

        def block(c_in: int, c_out: int) -> nn.Sequential:
            return nn.Sequential(
                nn.Conv2d(c_in, c_out, kernel_size=3, padding=1),
                nn.BatchNorm2d(c_out),
                nn.ReLU(inplace=True),
                nn.Dropout(dropout_conv),
                nn.MaxPool2d(2),
            )

        self.features = nn.Sequential(block(1, 32), block(32, 64), block(64, 128))
        self.classifier = nn.Sequential(
            nn.Flatten(),
            nn.Linear(6 * 6 * 128, 256),
            nn.ReLU(inplace=True),
            nn.Dropout(dropout_fc),
            nn.Linear(256, 128),
            nn.ReLU(inplace=True),
            nn.Dropout(dropout_fc),
            nn.Linear(128, n_classes),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Logits (N, n_classes) of grey images ``x`` (N, 1, 48, 48), float, in grey levels [0, 255]."""
        # Per-image standardisation; the clamp keeps flat images (std 0) finite.
        mean = x.mean(dim=(1, 2, 3), keepdim=True)
        std = x.std(dim=(1, 2, 3), keepdim=True).clamp_min(1.0)
        x = (x - mean) / std
        return self.classifier(self.features(x))


def _to_tensor(images: np.ndarray) -> torch.Tensor:
    # A float32 copy: also avoids torch's warning on read-only arrays (FaceSequence stores them read-only).
    return torch.from_numpy(np.array(images, dtype=np.float32)).unsqueeze(1)


def _check_images(images: Any) -> np.ndarray:
    images = np.asarray(images)
    if images.ndim != 3 or images.shape[1:] != (FACE_SIZE, FACE_SIZE):
        raise MalformedInputError(f"images: expected shape (N, 48, 48), got {images.shape}")
    if images.dtype != np.uint8:
        raise MalformedInputError(f"images: expected dtype uint8, got {images.dtype}")
    return images


# ---------------------------------------------------------------------------------------------- checkpoints


def save_checkpoint(
    path: str | Path, model: FaceCNN, meta: Mapping[str, Any] | None = None, *, half: bool = False
) -> Path:
    """Save ``model`` (``state_dict`` + constructor args) and JSON-like ``meta`` to ``path``.

    Args:
        path: Output file (``.pt``).
        model: The network.
        meta: Extra information (plain str/int/float/bool/list/dict values), e.g. training config, accuracy.
        half: Store floating tensors as float16 (half the size; :func:`load_checkpoint` restores float32).
    """
    path = Path(path)
    state = {}
    for k, v in model.state_dict().items():
        v = v.detach().cpu().clone()
        state[k] = v.half() if half and v.is_floating_point() else v
    payload = {
        "format": CHECKPOINT_FORMAT,
        "version": _CHECKPOINT_VERSION,
        "model": dict(model.config),
        "state_dict": state,
        "meta": json.loads(json.dumps(dict(meta or {}))),  # plain types only, as weights_only loading needs
    }
    payload["meta"]["storage_dtype"] = "float16" if half else "float32"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(payload, tmp)
    tmp.replace(path)  # never leave a half-written checkpoint behind
    return path


def load_checkpoint(path: str | Path) -> tuple[FaceCNN, dict[str, Any]]:
    """Load a :func:`save_checkpoint` file (``weights_only=True``); the model in eval mode, float32.

    Raises:
        MalformedInputError: Missing, unreadable or foreign file, or weights that do not fit the network.
    """
    path = Path(path)
    if not path.is_file():
        raise MalformedInputError(f"{path}: no such checkpoint")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises RuntimeError, UnpicklingError, EOFError, ... on bad files
        raise MalformedInputError(
            f"{path}: not a readable torch checkpoint ({type(exc).__name__}: {exc})"
        ) from None
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise MalformedInputError(f"{path}: not a {CHECKPOINT_FORMAT} checkpoint")
    if payload.get("version") != _CHECKPOINT_VERSION:
        raise MalformedInputError(
            f"{path}: checkpoint version {payload.get('version')!r}, expected {_CHECKPOINT_VERSION}"
        )
    try:
        model = FaceCNN(**payload["model"])
        state = {k: v.float() if v.is_floating_point() else v for k, v in payload["state_dict"].items()}
        model.load_state_dict(state)
    except (KeyError, TypeError, RuntimeError, AttributeError) as exc:
        raise MalformedInputError(f"{path}: weights do not fit FaceCNN ({exc})") from None
    for name, tensor in model.state_dict().items():
        if tensor.is_floating_point() and not torch.isfinite(tensor).all():
            raise MalformedInputError(f"{path}: tensor {name!r} holds NaN or inf")
    model.eval()
    return model, dict(payload.get("meta", {}))


# ---------------------------------------------------------------------------------------------- training


@dataclass(frozen=True)
class TrainConfig:
    """Training settings (thesis: Adam, batch 128, cross-entropy; the rest are our choices).

    Attributes:
        epochs: Passes over the training set.
        batch_size: Images per step.
        lr: Adam learning rate.
        weight_decay: Adam L2 weight decay.
        dropout_conv: Dropout after each conv block.
        dropout_fc: Dropout after FC 1 and FC 2.
        augment: Random horizontal flip and shift of up to ``max_shift`` px.
        max_shift: Largest augmentation shift [px].
        seed: Seed of initialisation, dropout, shuffling and augmentation.
    """

    epochs: int = 10
    batch_size: int = 128
    lr: float = 1e-3
    weight_decay: float = 0.0
    dropout_conv: float = 0.1
    dropout_fc: float = 0.3
    augment: bool = True
    max_shift: int = 2
    seed: int = 0

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch_size < 1 or self.max_shift < 0:
            raise ValueError("epochs and batch_size must be >= 1, max_shift >= 0")
        if not (self.lr > 0 and math.isfinite(self.lr)) or self.weight_decay < 0:
            raise ValueError(f"lr must be > 0 and weight_decay >= 0, got {self.lr}, {self.weight_decay}")
        for p in (self.dropout_conv, self.dropout_fc):
            if not 0 <= p < 1:
                raise ValueError(f"dropout must be in [0, 1), got {p}")


@dataclass
class TrainResult:
    """What :func:`train_face_cnn` returns.

    Attributes:
        model: The trained network, eval mode: the best validation epoch's weights when a validation set
            was given, else the last epoch's.
        history: One dict per epoch: ``epoch``, ``loss`` (mean train cross-entropy), ``train_accuracy``,
            ``val_accuracy`` (or None), ``seconds``.
        best_epoch: Epoch (1-based) whose weights ``model`` holds.
    """

    model: FaceCNN
    history: list[dict[str, Any]] = field(default_factory=list)
    best_epoch: int = 0


@contextmanager
def _seeded(seed: int) -> Iterator[None]:
    # Seed torch's global generator only inside this block, then restore it: callers' streams are untouched.
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        yield


def _augment(x: torch.Tensor, max_shift: int, g: torch.Generator) -> torch.Tensor:
    n = x.shape[0]
    flip = torch.rand(n, generator=g) < 0.5
    x = torch.where(flip[:, None, None, None], x.flip(-1), x)
    if max_shift > 0:
        pad = nn.functional.pad(x, (max_shift,) * 4, mode="replicate")
        dx = torch.randint(0, 2 * max_shift + 1, (n,), generator=g)
        dy = torch.randint(0, 2 * max_shift + 1, (n,), generator=g)
        # Gather the shifted windows with one advanced index (no Python loop over the batch).
        rows = (dy[:, None] + torch.arange(FACE_SIZE)[None, :])[:, :, None]
        cols = (dx[:, None] + torch.arange(FACE_SIZE)[None, :])[:, None, :]
        x = pad[torch.arange(n)[:, None, None], 0, rows, cols].unsqueeze(1)
    return x


def train_face_cnn(
    train: LabeledFaces,
    val: LabeledFaces | None = None,
    config: TrainConfig | None = None,
    *,
    progress: bool = True,
    checkpoint: str | Path | None = None,
    meta: Mapping[str, Any] | None = None,
    half: bool = False,
    on_epoch: Callable[[dict[str, Any]], None] | None = None,
) -> TrainResult:
    """Train a :class:`FaceCNN` with Adam and cross-entropy; seeded, on the CPU.

    Args:
        train: Training faces.
        val: Validation faces (selects the best epoch), or None (keep the last epoch).
        config: Settings; None uses :class:`TrainConfig` defaults.
        progress: Show tqdm progress bars (one per epoch).
        checkpoint: Save the best (or last) weights here whenever they improve (see :func:`save_checkpoint`).
        meta: Extra checkpoint metadata (the training config and history are added).
        half: Store the checkpoint in float16.
        on_epoch: Called with each epoch's history entry.

    Returns:
        The trained model (eval mode), history and best epoch. Bit-identical for the same seed and torch
        thread count.
    """
    from tqdm import tqdm

    config = config or TrainConfig()
    if len(train) == 0:
        raise ValueError("train: no images")
    with _seeded(config.seed):
        model = FaceCNN(dropout_conv=config.dropout_conv, dropout_fc=config.dropout_fc)
        opt = torch.optim.Adam(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
        loss_fn = nn.CrossEntropyLoss()
        g = torch.Generator().manual_seed(config.seed + 1)
        x_all = _to_tensor(train.images)
        y_all = torch.from_numpy(train.labels)
        n = len(train)
        result = TrainResult(model=model)
        best_acc, best_state = -1.0, None
        for epoch in range(1, config.epochs + 1):
            t0 = time.perf_counter()
            model.train()
            order = torch.randperm(n, generator=g)
            total_loss, correct = 0.0, 0
            batches = range(0, n, config.batch_size)
            bar = tqdm(
                batches,
                desc=f"epoch {epoch}/{config.epochs}",
                unit="batch",
                disable=not progress,
                leave=False,
            )
            for start in bar:
                idx = order[start : start + config.batch_size]
                x, y = x_all[idx], y_all[idx]
                if config.augment:
                    x = _augment(x, config.max_shift, g)
                logits = model(x)
                loss = loss_fn(logits, y)
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                total_loss += loss.item() * len(idx)
                correct += int((logits.argmax(1) == y).sum())
                bar.set_postfix(loss=f"{loss.item():.3f}")
            bar.close()
            entry: dict[str, Any] = {
                "epoch": epoch,
                "loss": total_loss / n,
                "train_accuracy": correct / n,
                "val_accuracy": None,
            }
            if val is not None and len(val):
                entry["val_accuracy"] = float(
                    (_predict_logits(model, val.images).argmax(1) == val.labels).mean()
                )
            entry["seconds"] = time.perf_counter() - t0
            result.history.append(entry)
            _log.info(
                "epoch %d: loss %.4f, train acc %.4f, val acc %s, %.1f s",
                epoch,
                entry["loss"],
                entry["train_accuracy"],
                "-" if entry["val_accuracy"] is None else f"{entry['val_accuracy']:.4f}",
                entry["seconds"],
            )
            if on_epoch is not None:
                on_epoch(entry)
            score = entry["val_accuracy"] if entry["val_accuracy"] is not None else float(epoch)
            if score > best_acc:
                best_acc, result.best_epoch = score, epoch
                best_state = {k: v.detach().clone() for k, v in model.state_dict().items()}
                if checkpoint is not None:
                    info = {
                        **dict(meta or {}),
                        "train_config": asdict(config),
                        "history": result.history,
                        "best_epoch": epoch,
                    }
                    save_checkpoint(checkpoint, model, info, half=half)
    assert best_state is not None
    model.load_state_dict(best_state)
    model.eval()
    return result


def _predict_logits(model: FaceCNN, images: np.ndarray, batch_size: int = 512) -> np.ndarray:
    was_training = model.training
    model.eval()
    out = []
    with torch.inference_mode():
        for start in range(0, len(images), batch_size):
            out.append(model(_to_tensor(images[start : start + batch_size])).double().numpy())
    model.train(was_training)
    return np.concatenate(out) if out else np.zeros((0, model.config["n_classes"]))


# ---------------------------------------------------------------------------------------------- inference


class FaceClassifier:
    """Inference wrapper around a trained :class:`FaceCNN`: batched, eval mode, no autograd.

    Args:
        model: The network (put in eval mode).
        meta: Checkpoint metadata (kept as ``self.meta``).
        batch_size: Images per forward pass.
        num_threads: Torch intra-op threads during a call (restored afterwards); None leaves torch's setting.
    """

    def __init__(
        self,
        model: FaceCNN,
        meta: Mapping[str, Any] | None = None,
        *,
        batch_size: int = 256,
        num_threads: int | None = None,
    ) -> None:
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size}")
        if num_threads is not None and num_threads < 1:
            raise ValueError(f"num_threads must be >= 1, got {num_threads}")
        self.model = model.eval()
        self.meta = dict(meta or {})
        self.batch_size = int(batch_size)
        self.num_threads = num_threads

    @classmethod
    def load(cls, path: str | Path | None = None, **kwargs: Any) -> FaceClassifier:
        """Load a checkpoint; None loads the shipped synthetic-face model :data:`DEFAULT_CHECKPOINT`.

        Raises:
            PerceptionError: The shipped checkpoint is missing (retrain it with ``seamless-sim train-face``).
            MalformedInputError: The file is unreadable or not a face-CNN checkpoint.
        """
        if path is None:
            path = DEFAULT_CHECKPOINT
            if not path.is_file():
                raise PerceptionError(
                    f"{path}: shipped face checkpoint missing; rebuild it with "
                    "`seamless-sim train-face --synthetic 14000 --epochs 5 --seed 0 --half "
                    "--out assets/weights --name face_cnn_synthetic`"
                )
        model, meta = load_checkpoint(path)
        meta["path"] = str(path)
        return cls(model, meta, **kwargs)

    @contextmanager
    def _threads(self) -> Iterator[None]:
        if self.num_threads is None:
            yield
            return
        before = torch.get_num_threads()
        torch.set_num_threads(self.num_threads)
        try:
            yield
        finally:
            torch.set_num_threads(before)

    def predict_proba(self, images: np.ndarray) -> np.ndarray:
        """Class probabilities (N, 7), float64, rows sum to 1, of grey crops (N, 48, 48) uint8.

        Raises:
            MalformedInputError: Wrong shape or dtype.
        """
        images = _check_images(images)
        with self._threads():
            logits = _predict_logits(self.model, images, self.batch_size)
        if len(logits) == 0:
            return np.zeros((0, N_CLASSES))
        p = np.exp(logits - logits.max(axis=1, keepdims=True))
        return p / p.sum(axis=1, keepdims=True)

    def predict(self, images: np.ndarray) -> np.ndarray:
        """Top class (N,) int64 of grey crops (N, 48, 48) uint8."""
        return self.predict_proba(images).argmax(axis=1)

    def classify(self, seq: FaceSequence) -> FaceSequence:
        """Fill ``seq.scores`` from its images (frames without a face get one-hot neutral, not a CNN guess).

        Raises:
            MalformedInputError: ``seq`` has no images.
        """
        if seq.images is None:
            raise MalformedInputError("FaceClassifier.classify: the sequence has no images")
        scores = np.zeros((len(seq), N_CLASSES))
        if seq.n_detected:
            scores[seq.detected] = self.predict_proba(seq.images[seq.detected])
        return seq.with_scores(scores)


# ---------------------------------------------------------------------------------------------- evaluation


def evaluate(model: FaceCNN | FaceClassifier, data: LabeledFaces) -> dict[str, Any]:
    """Accuracy report of a model on labelled faces.

    Returns:
        A JSON-ready dict: ``n``, ``accuracy``, ``per_class`` (name -> ``{"accuracy", "support"}``),
        ``confusion`` (7x7 counts, rows true class, columns predicted), ``group_accuracy`` (true and
        predicted group agree, groups positive = happy/surprise, negative = angry/disgust/fear/sad,
        neutral), ``positive_group_accuracy`` / ``negative_group_accuracy`` (share of the faces of that
        group predicted into it), ``classes``.
    """
    clf = model if isinstance(model, FaceClassifier) else FaceClassifier(model)
    pred = clf.predict(data.images) if len(data) else np.zeros(0, np.int64)
    y = data.labels
    conf = np.zeros((N_CLASSES, N_CLASSES), np.int64)
    np.add.at(conf, (y, pred), 1)
    group_of = np.empty(N_CLASSES, np.int64)
    for gi, members in enumerate(_GROUPS.values()):
        group_of[list(members)] = gi
    gy, gp = group_of[y], group_of[pred]

    def share(mask: np.ndarray) -> float | None:
        return float(mask.mean()) if mask.size else None

    report: dict[str, Any] = {
        "n": int(len(y)),
        "accuracy": share(pred == y),
        "per_class": {
            name: {"accuracy": share(pred[y == c] == c), "support": int((y == c).sum())}
            for c, name in enumerate(FER_CLASSES)
        },
        "confusion": conf.tolist(),
        "group_accuracy": share(gy == gp),
        "classes": list(FER_CLASSES),
    }
    for gi, name in enumerate(_GROUPS):
        if name != "neutral":
            report[f"{name}_group_accuracy"] = share(gp[gy == gi] == gi)
    return report


def plot_confusion(report: Mapping[str, Any], path: str | Path, title: str = "") -> Path:
    """Save the confusion matrix of an :func:`evaluate` report as a PNG (row-normalised, counts annotated)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    conf = np.asarray(report["confusion"], dtype=np.float64)
    rows = conf.sum(axis=1, keepdims=True)
    norm = np.divide(conf, rows, out=np.zeros_like(conf), where=rows > 0)
    fig, ax = plt.subplots(figsize=(6.4, 5.6), dpi=100)
    im = ax.imshow(norm, vmin=0, vmax=1, cmap="Blues")
    classes = report.get("classes", FER_CLASSES)
    ax.set_xticks(range(len(classes)), classes, rotation=45, ha="right")
    ax.set_yticks(range(len(classes)), classes)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    for i in range(conf.shape[0]):
        for j in range(conf.shape[1]):
            if conf[i, j]:
                ax.text(
                    j,
                    i,
                    f"{norm[i, j]:.2f}\n{int(conf[i, j])}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white" if norm[i, j] > 0.5 else "black",
                )
    acc = report.get("accuracy")
    ax.set_title(f"{title} accuracy {acc:.4f} (n={report.get('n')})".strip() if acc is not None else title)
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def save_report(
    report: Mapping[str, Any], out_dir: str | Path, name: str, title: str = ""
) -> tuple[Path, Path]:
    """Write an :func:`evaluate` report to ``out_dir/<name>.json`` and its ``<name>_confusion.png``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    json_path = out_dir / f"{name}.json"
    json_path.write_text(json.dumps(report, indent=2) + "\n")
    return json_path, plot_confusion(report, out_dir / f"{name}_confusion.png", title)
