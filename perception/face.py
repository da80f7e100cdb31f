"""Face emotion CNN of thesis Table 3-11 (:class:`FaceCNN`): training, checkpoints, evaluation, inference.

Four checkpoints ship (:data:`CHECKPOINTS`): ``"fer2013"`` (:data:`DEFAULT_CHECKPOINT`), the double-conv
variant trained on real FER2013 faces for real cameras (two learning-rate cycles; ``"fer2013_stage1"`` is it
after the first); ``"fer2013_thesis"``, the thesis' network trained the same way; and ``"synthetic"``, trained on
the simulated person's cartoon faces, which the simulated person and the guessing game load by name. Network, preprocessing, training recipes,
checkpoint format and measured accuracies: ``perception/README.md`` ("Face CNN").
"""

from __future__ import annotations

import hashlib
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
from perception.io import atomic_write, resolve_published, write_text
from perception.streams.face import FACE_SIZE, N_CLASSES, FaceSequence
from perception.streams.fer2013 import (
    FER_USAGES,
    LabeledFaces,
    load_fer2013,
    load_fer2013_folder,
    read_fer2013,
    write_fer2013,
)
from perception.thesis import FER_CLASSES, NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS

__all__ = [
    "CHECKPOINTS",
    "CHECKPOINT_FORMAT",
    "DEFAULT_CHECKPOINT",
    "FER2013_CHECKPOINT",
    "FER2013_THESIS_CHECKPOINT",
    "SYNTHETIC_CHECKPOINT",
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
    "load_fer2013_folder",
    "read_fer2013",
    "plot_confusion",
    "save_checkpoint",
    "save_report",
    "set_checkpoint_meta",
    "train_face_cnn",
    "write_fer2013",
]

_log = logging.getLogger(__name__)

WEIGHTS_DIR = seamless_assets.path("weights")  # package data (the repository's assets/weights)
SYNTHETIC_CHECKPOINT = WEIGHTS_DIR / "face_cnn_synthetic.pt"
FER2013_CHECKPOINT = WEIGHTS_DIR / "face_cnn_fer2013.pt"  # two 3x3 convs per block, 0.75 width, two cycles
FER2013_STAGE1_CHECKPOINT = WEIGHTS_DIR / "face_cnn_fer2013_stage1.pt"  # the same network after its first cycle
FER2013_THESIS_CHECKPOINT = WEIGHTS_DIR / "face_cnn_fer2013_thesis.pt"  # the Table 3-11 network
# Shipped checkpoints by name: "fer2013" reads real camera faces ("fer2013_stage1": its first learning-rate
# cycle, the start of its second; "fer2013_thesis": the thesis' network, same data and protocol), "synthetic"
# the simulated person's cartoons.
CHECKPOINTS = {
    "fer2013": FER2013_CHECKPOINT,
    "fer2013_stage1": FER2013_STAGE1_CHECKPOINT,
    "fer2013_thesis": FER2013_THESIS_CHECKPOINT,
    "synthetic": SYNTHETIC_CHECKPOINT,
}
_DEFAULT_NAME = "fer2013"  # real cameras; the simulated person loads "synthetic" by name
DEFAULT_CHECKPOINT = CHECKPOINTS[_DEFAULT_NAME]
CHECKPOINT_FORMAT = "seamless-face-cnn"
_CHECKPOINT_VERSION = 1
_GROUPS = {
    "positive": POSITIVE_EMOTIONS,
    "negative": NEGATIVE_EMOTIONS,
    "neutral": (FER_CLASSES.index("neutral"),),
}


# ---------------------------------------------------------------------------------------------- model


class FaceCNN(nn.Module):
    """The Table 3-11 CNN: 3 conv blocks (32, 64, 128 channels) -> 4608 -> 256 -> 128 -> 7 logits.

    Args:
        n_classes: Output classes (7 for FER2013).
        dropout_conv: Dropout probability after each conv block's batch norm.
        dropout_fc: Dropout probability after FC 1 and FC 2.
        convs_per_block: 3x3 conv + batch norm + ReLU layers per block (1 = the thesis' network; 2 is the
            VGG-style variant, about twice the compute).
        width: Channel multiplier of the conv blocks (1 = 32, 64, 128 channels).

    Attributes:
        architecture: ``(convs_per_block, width)``, whatever ``config`` records (the thesis network's
            checkpoints leave both out).
    """

    def __init__(
        self,
        n_classes: int = N_CLASSES,
        dropout_conv: float = 0.1,
        dropout_fc: float = 0.3,
        convs_per_block: int = 1,
        width: float = 1.0,
    ) -> None:
        super().__init__()
        if convs_per_block not in (1, 2, 3) or not 0.25 <= width <= 4:
            raise ValueError(
                f"convs_per_block must be 1..3 and width in [0.25, 4], got {convs_per_block}, {width}"
            )
        self.architecture = (int(convs_per_block), float(width))  # (convs per block, width)
        self.config = {
            "n_classes": int(n_classes),
            "dropout_conv": float(dropout_conv),
            "dropout_fc": float(dropout_fc),
        }
        if convs_per_block != 1 or width != 1.0:  # the thesis network's checkpoints keep their old form
            self.config.update(convs_per_block=int(convs_per_block), width=float(width))
        channels = [max(1, round(c * width)) for c in (32, 64, 128)]

        def block(c_in: int, c_out: int) -> nn.Sequential:
            layers: list[nn.Module] = []
            for k in range(convs_per_block):
                layers += [
                    nn.Conv2d(c_in if k == 0 else c_out, c_out, kernel_size=3, padding=1),
                    nn.BatchNorm2d(c_out),
                    nn.ReLU(inplace=True),
                ]
            return nn.Sequential(*layers, nn.Dropout(dropout_conv), nn.MaxPool2d(2))

        self.features = nn.Sequential(
            block(1, channels[0]), block(channels[0], channels[1]), block(channels[1], channels[2])
        )
        self.classifier = nn.Sequential(
            nn.Flatten(),
            nn.Linear(6 * 6 * channels[2], 256),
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
    with atomic_write(path, "wb") as fh:  # never leave a half-written checkpoint behind
        torch.save(payload, fh)
    return path


def load_checkpoint(path: str | Path) -> tuple[FaceCNN, dict[str, Any]]:
    """Load a :func:`save_checkpoint` file (``weights_only=True``); the model in eval mode, float32.

    Raises:
        MalformedInputError: Missing, unreadable or foreign file, or weights that do not fit the network.
    """
    path = Path(path)
    if not path.is_file():
        raise MalformedInputError(f"{path}: no such checkpoint")
    try:  # the new file of a set that a killed train-face committed but had not renamed yet (perception.io)
        payload = torch.load(resolve_published(path), map_location="cpu", weights_only=True)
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


def set_checkpoint_meta(path: str | Path, **updates: Any) -> Path:
    """Add or replace ``meta`` entries of a checkpoint file in place (atomically); weights stay bit-identical.

    Also updates the JSON record next to it (``NAME.json``, as ``seamless-sim train-face`` writes), if any.

    Raises:
        MalformedInputError: Not a readable face-CNN checkpoint.
    """
    path = Path(path)
    load_checkpoint(path)  # validates
    payload = torch.load(path, map_location="cpu", weights_only=True)
    payload["meta"].update(json.loads(json.dumps(updates)))
    with atomic_write(path, "wb") as fh:
        torch.save(payload, fh)
    record = path.with_suffix(".json")
    if record.is_file():
        doc = json.loads(record.read_text())
        doc.update(json.loads(json.dumps(updates)))
        write_text(record, json.dumps(doc, indent=2) + "\n")
    return path


# ---------------------------------------------------------------------------------------------- training


@dataclass(frozen=True)
class TrainConfig:
    """Training settings (thesis: Adam, batch 128, cross-entropy; the rest are our choices).

    The defaults are the recipe of the shipped synthetic-face checkpoint; :meth:`fer2013` is the recipe of
    the real-camera checkpoint.

    Attributes:
        epochs: Passes over the training set.
        batch_size: Images per step.
        lr: Learning rate (the peak rate under ``schedule="onecycle"``).
        weight_decay: Weight decay (L2 for ``adam``, decoupled for ``adamw``).
        dropout_conv: Dropout after each conv block.
        dropout_fc: Dropout after FC 1 and FC 2.
        augment: Random horizontal flip and shift of up to ``max_shift`` px (plus rotation and scale where
            ``max_rotation`` / ``max_scale`` are non-zero).
        max_shift: Largest augmentation shift [px].
        seed: Seed of initialisation, dropout, shuffling and augmentation.
        optimizer: ``"adam"`` or ``"adamw"``.
        schedule: ``"constant"`` or ``"onecycle"`` (cosine warm-up over the first 20 % of the steps, then
            cosine decay; stepped per batch).
        label_smoothing: Cross-entropy label smoothing in [0, 1).
        max_rotation: Largest augmentation rotation [deg] (0: none).
        max_scale: Largest relative augmentation zoom, e.g. 0.1 for 0.9..1.1 (0: none).
        convs_per_block: Network variant (:class:`FaceCNN`; 1 = the thesis' Table 3-11).
        width: Channel multiplier of the network (:class:`FaceCNN`).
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
    optimizer: str = "adam"
    schedule: str = "constant"
    label_smoothing: float = 0.0
    max_rotation: float = 0.0
    max_scale: float = 0.0
    convs_per_block: int = 1
    width: float = 1.0

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch_size < 1 or self.max_shift < 0:
            raise ValueError("epochs and batch_size must be >= 1, max_shift >= 0")
        if not (self.lr > 0 and math.isfinite(self.lr)) or self.weight_decay < 0:
            raise ValueError(f"lr must be > 0 and weight_decay >= 0, got {self.lr}, {self.weight_decay}")
        for p in (self.dropout_conv, self.dropout_fc, self.label_smoothing):
            if not 0 <= p < 1:
                raise ValueError(f"dropout and label_smoothing must be in [0, 1), got {p}")
        if self.optimizer not in _OPTIMIZERS:
            raise ValueError(f"optimizer {self.optimizer!r} not one of {', '.join(_OPTIMIZERS)}")
        if self.schedule not in _SCHEDULES:
            raise ValueError(f"schedule {self.schedule!r} not one of {', '.join(_SCHEDULES)}")
        if not 0 <= self.max_rotation <= 45 or not 0 <= self.max_scale < 0.5:
            raise ValueError(
                f"max_rotation must be in [0, 45] deg and max_scale in [0, 0.5), "
                f"got {self.max_rotation}, {self.max_scale}"
            )

    @classmethod
    def fer2013(cls, **overrides: Any) -> TrainConfig:
        """The real-camera recipe (``seamless-sim train-face --data``), ``overrides`` replacing its fields.

        AdamW with a one-cycle schedule, label smoothing 0.1, and flips, shifts of up to 4 px, rotations of
        up to 10 deg and zooms of 0.9..1.1 (the pose and framing spread of FER2013's web-crawled faces);
        20 epochs, dropout 0.4 after the FC layers.
        """
        base = {
            "epochs": 20,
            "batch_size": 128,
            "lr": 3e-3,
            "weight_decay": 0.05,
            "dropout_conv": 0.1,
            "dropout_fc": 0.4,
            "augment": True,
            "max_shift": 4,
            "optimizer": "adamw",
            "schedule": "onecycle",
            "label_smoothing": 0.1,
            "max_rotation": 10.0,
            "max_scale": 0.1,
        }
        base.update(overrides)
        return cls(**base)


_OPTIMIZERS = ("adam", "adamw")
_REBUILD = {
    "synthetic": "rebuild it with `seamless-sim train-face --synthetic 14000 --epochs 5 --seed 0 --half "
    "--out assets/weights --name face_cnn_synthetic`",
    "fer2013": "rebuild it from 'fer2013_stage1' with `seamless-sim train-face --data DIR/fer2013 --arch double "
    "--width 0.75 --init fer2013_stage1 --epochs 12 --lr 0.001 --seed 0 --half --threads 1 --out assets/weights "
    "--name face_cnn_fer2013` (see README, FER2013)",
    "fer2013_stage1": "rebuild it with `seamless-sim train-face --data DIR/fer2013 --arch double --width 0.75 "
    "--epochs 24 --seed 0 --half --threads 1 --out assets/weights --name face_cnn_fer2013_stage1` "
    "(see README, FER2013)",
    "fer2013_thesis": "rebuild it with `seamless-sim train-face --data DIR/fer2013 --epochs 20 --seed 0 "
    "--half --threads 1 --out assets/weights --name face_cnn_fer2013_thesis` (see README, FER2013)",
}
_SCHEDULES = ("constant", "onecycle")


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


def _augment(x: torch.Tensor, config: TrainConfig, g: torch.Generator) -> torch.Tensor:
    n = x.shape[0]
    flip = torch.rand(n, generator=g) < 0.5
    x = torch.where(flip[:, None, None, None], x.flip(-1), x)
    if config.max_rotation > 0 or config.max_scale > 0:
        return _affine(x, config, g)
    max_shift = config.max_shift
    if max_shift > 0:
        pad = nn.functional.pad(x, (max_shift,) * 4, mode="replicate")
        dx = torch.randint(0, 2 * max_shift + 1, (n,), generator=g)
        dy = torch.randint(0, 2 * max_shift + 1, (n,), generator=g)
        # Gather the shifted windows with one advanced index (no Python loop over the batch).
        rows = (dy[:, None] + torch.arange(FACE_SIZE)[None, :])[:, :, None]
        cols = (dx[:, None] + torch.arange(FACE_SIZE)[None, :])[:, None, :]
        x = pad[torch.arange(n)[:, None, None], 0, rows, cols].unsqueeze(1)
    return x


def _affine(x: torch.Tensor, config: TrainConfig, g: torch.Generator) -> torch.Tensor:
    # One batched warp: rotation, zoom and sub-pixel shift drawn uniformly per image; borders replicated.
    n = x.shape[0]
    angle = (torch.rand(n, generator=g) * 2 - 1) * math.radians(config.max_rotation)
    zoom = 1 + (torch.rand(n, generator=g) * 2 - 1) * config.max_scale
    shift = (torch.rand(n, 2, generator=g) * 2 - 1) * (2 * config.max_shift / FACE_SIZE)
    cos, sin = torch.cos(angle) / zoom, torch.sin(angle) / zoom
    theta = torch.stack(
        [torch.stack([cos, -sin, shift[:, 0]], 1), torch.stack([sin, cos, shift[:, 1]], 1)], 1
    )
    grid = nn.functional.affine_grid(theta, list(x.shape), align_corners=False)
    return nn.functional.grid_sample(x, grid, mode="bilinear", padding_mode="border", align_corners=False)


def _learning_rate(config: TrainConfig, step: int, n_steps: int) -> float:
    if config.schedule == "constant":
        return config.lr
    # One cycle: cosine rise from lr/25 over the first 20 % of the steps, cosine fall to lr/1e4.
    warm = max(1, round(0.2 * n_steps))
    if step < warm:
        lo, hi, frac = config.lr / 25, config.lr, step / warm
    else:
        lo, hi, frac = config.lr, config.lr / 1e4, (step - warm) / max(1, n_steps - warm)
    return hi + (lo - hi) * (1 + math.cos(math.pi * frac)) / 2


def _make_optimizer(model: FaceCNN, config: TrainConfig) -> torch.optim.Optimizer:
    if config.optimizer == "adamw":
        return torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    return torch.optim.Adam(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)


_STATE_FORMAT = "seamless-face-train-state"


def _save_train_state(path: Path, payload: dict[str, Any]) -> None:
    with atomic_write(path, "wb") as fh:
        torch.save(payload, fh)


def _load_train_state(path: Path, config: TrainConfig, n_train: int) -> dict[str, Any]:
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types on bad files
        raise MalformedInputError(f"{path}: not a readable training state ({type(exc).__name__})") from None
    if not isinstance(payload, dict) or payload.get("format") != _STATE_FORMAT:
        raise MalformedInputError(f"{path}: not a {_STATE_FORMAT} file")
    if payload.get("config") != asdict(config) or payload.get("n_train") != n_train:
        raise PerceptionError(
            f"{path}: saved by a run with another configuration or training set; "
            "delete it or use the same settings to resume"
        )
    return payload


def _state_digest(model: FaceCNN) -> str:
    # SHA-256 of the weights in state_dict order: names a warm restart's starting point.
    h = hashlib.sha256()
    for name, tensor in model.state_dict().items():
        h.update(name.encode())
        h.update(tensor.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()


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
    state: str | Path | None = None,
    init: FaceCNN | None = None,
) -> TrainResult:
    """Train a :class:`FaceCNN` (Adam/AdamW, cross-entropy with optional label smoothing); seeded, CPU.

    Args:
        train: Training faces.
        val: Validation faces (selects the best epoch), or None (keep the last epoch).
        config: Settings; None uses :class:`TrainConfig` defaults.
        progress: Show tqdm progress bars (one per epoch).
        checkpoint: Save the best (or last) weights here whenever they improve (see :func:`save_checkpoint`).
        meta: Extra checkpoint metadata (the training config and history are added).
        half: Store the checkpoint in float16.
        on_epoch: Called with each epoch's history entry.
        state: Training-state file, written atomically after every epoch (weights, optimiser, random
            generators, history, best weights). If it exists, training resumes after its last epoch and
            ends bit-identical to an uninterrupted run.
        init: Start from these weights instead of a random initialisation (a warm restart: a second
            schedule over a trained network). Its ``convs_per_block`` and ``width`` must be the config's.

    Returns:
        The trained model (eval mode), history and best epoch. Bit-identical for the same seed and torch
        thread count.

    Raises:
        PerceptionError: ``state`` was written by a run with other settings, another training set or
            other ``init`` weights; ``init`` has another architecture than ``config``.
    """
    from tqdm import tqdm

    config = config or TrainConfig()
    if len(train) == 0:
        raise ValueError("train: no images")
    init_digest = _state_digest(init) if init is not None else None
    if init is not None:
        arch = init.architecture
        if arch != (config.convs_per_block, config.width):
            raise PerceptionError(
                f"init: a network with {arch[0]} conv(s) per block and width {arch[1]}, "
                f"but the config asks for {config.convs_per_block} and {config.width}"
            )
    state_path = Path(state) if state is not None else None
    with _seeded(config.seed):
        model = FaceCNN(
            dropout_conv=config.dropout_conv,
            dropout_fc=config.dropout_fc,
            convs_per_block=config.convs_per_block,
            width=config.width,
        )
        if init is not None:
            model.load_state_dict(init.state_dict())
        opt = _make_optimizer(model, config)
        loss_fn = nn.CrossEntropyLoss(label_smoothing=config.label_smoothing)
        g = torch.Generator().manual_seed(config.seed + 1)
        x_all = _to_tensor(train.images)
        y_all = torch.from_numpy(train.labels)
        n = len(train)
        n_batches = math.ceil(n / config.batch_size)
        n_steps = n_batches * config.epochs
        result = TrainResult(model=model)
        best_acc, best_state = -1.0, None
        first_epoch = 1
        if state_path is not None and state_path.is_file():
            saved = _load_train_state(state_path, config, n)
            if saved.get("init") != init_digest:
                raise PerceptionError(f"{state_path}: saved by a run started from other init weights")
            model.load_state_dict(saved["model"])
            opt.load_state_dict(saved["optimizer"])
            g.set_state(saved["generator"])
            torch.set_rng_state(saved["torch_rng"])
            result.history = list(saved["history"])
            result.best_epoch, best_acc, best_state = saved["best_epoch"], saved["best_score"], saved["best"]
            first_epoch = len(result.history) + 1
            _log.info("%s: resuming after epoch %d", state_path, first_epoch - 1)
        for epoch in range(first_epoch, config.epochs + 1):
            t0 = time.perf_counter()
            model.train()
            order = torch.randperm(n, generator=g)
            total_loss, correct = 0.0, 0
            bar = tqdm(
                range(n_batches),
                desc=f"epoch {epoch}/{config.epochs}",
                unit="batch",
                disable=not progress,
                leave=False,
            )
            for b in bar:
                lr = _learning_rate(config, (epoch - 1) * n_batches + b, n_steps)
                for group in opt.param_groups:
                    group["lr"] = lr
                idx = order[b * config.batch_size : (b + 1) * config.batch_size]
                x, y = x_all[idx], y_all[idx]
                if config.augment:
                    x = _augment(x, config, g)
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
            if state_path is not None:
                _save_train_state(
                    state_path,
                    {
                        "format": _STATE_FORMAT,
                        "config": asdict(config),
                        "n_train": n,
                        "init": init_digest,
                        "model": model.state_dict(),
                        "optimizer": opt.state_dict(),
                        "generator": g.get_state(),
                        "torch_rng": torch.get_rng_state(),
                        "history": result.history,
                        "best_epoch": result.best_epoch,
                        "best_score": best_acc,
                        "best": best_state,
                    },
                )
            if on_epoch is not None:
                on_epoch(entry)
    assert best_state is not None
    model.load_state_dict(best_state)
    model.eval()
    return result


def _predict_logits(
    model: FaceCNN, images: np.ndarray, batch_size: int = 512, *, flip: bool = False
) -> np.ndarray:
    # Logits (float64) of the images, or of their mirror images with flip.
    was_training = model.training
    model.eval()
    out = []
    with torch.inference_mode():
        for start in range(0, len(images), batch_size):
            x = _to_tensor(images[start : start + batch_size])
            out.append(model(x.flip(-1) if flip else x).double().numpy())
    model.train(was_training)
    return np.concatenate(out) if out else np.zeros((0, model.config["n_classes"]))


def _max_pool_2x2(x: torch.Tensor) -> torch.Tensor:
    # MaxPool2d(2) of an even-sized map as two elementwise maxima of strided views: the same values (a maximum
    # is exact in any order) at a fraction of the cost of the pooling kernel on small CPU batches.
    rows = torch.maximum(x[:, :, 0::2], x[:, :, 1::2])
    return torch.maximum(rows[..., 0::2], rows[..., 1::2])


def _is_plain_2x2_pool(layer: nn.MaxPool2d, x: torch.Tensor) -> bool:
    two = (2, (2, 2))
    return (layer.kernel_size in two and layer.stride in (*two, None) and layer.padding in (0, (0, 0))
            and layer.dilation in (1, (1, 1)) and not layer.ceil_mode and not layer.return_indices
            and x.shape[-1] % 2 == 0 and x.shape[-2] % 2 == 0)  # fmt: skip


def _eval_forward(model: FaceCNN, x: torch.Tensor) -> torch.Tensor:
    """``model(x)`` in eval mode, bit for bit, with less overhead: dropout skipped, 2x2 pooling by maxima.

    Runs the same convolution, batch-norm and linear kernels on the same tensors as :meth:`FaceCNN.forward`
    (the CPU kernels' results depend on the batch size, so the batch is kept as given).
    """
    mean = x.mean(dim=(1, 2, 3), keepdim=True)
    std = x.std(dim=(1, 2, 3), keepdim=True).clamp_min(1.0)
    x = (x - mean) / std
    for block in model.features:
        for layer in block:
            if isinstance(layer, nn.Dropout):
                continue
            if isinstance(layer, nn.MaxPool2d) and _is_plain_2x2_pool(layer, x):
                x = _max_pool_2x2(x)
            else:
                x = layer(x)
    for layer in model.classifier:
        if isinstance(layer, nn.Dropout):
            continue
        x = x.flatten(1) if isinstance(layer, nn.Flatten) else layer(x)
    return x


def _eval_logits(model: FaceCNN, images: np.ndarray, batch_size: int, *, flip: bool = False) -> np.ndarray:
    # As _predict_logits(model.eval()), through _eval_forward.
    if model.training:
        return _predict_logits(model, images, batch_size, flip=flip)
    out = []
    with torch.inference_mode():
        for start in range(0, len(images), batch_size):
            x = _to_tensor(images[start : start + batch_size])
            out.append(_eval_forward(model, x.flip(-1) if flip else x).double().numpy())
    return np.concatenate(out) if out else np.zeros((0, model.config["n_classes"]))


def _softmax(logits: np.ndarray) -> np.ndarray:
    p = np.exp(logits - logits.max(axis=1, keepdims=True))
    return p / p.sum(axis=1, keepdims=True)


# ---------------------------------------------------------------------------------------------- inference


class FaceClassifier:
    """Inference wrapper around a trained :class:`FaceCNN`: batched, eval mode, no autograd.

    Args:
        model: The network (put in eval mode).
        meta: Checkpoint metadata (kept as ``self.meta``).
        batch_size: Images per forward pass.
        num_threads: Torch intra-op threads during a call (restored afterwards); None leaves torch's setting.
        flip: Test-time flip averaging (the mean of the softmax of the image and of its mirror image; twice
            the compute); None takes the checkpoint's ``meta["tta_flip"]`` (chosen on the validation split
            when it was trained), False when absent.
    """

    def __init__(
        self,
        model: FaceCNN,
        meta: Mapping[str, Any] | None = None,
        *,
        batch_size: int = 256,
        num_threads: int | None = None,
        flip: bool | None = None,
    ) -> None:
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size}")
        if num_threads is not None and num_threads < 1:
            raise ValueError(f"num_threads must be >= 1, got {num_threads}")
        self.model = model.eval()
        self.meta = dict(meta or {})
        self.batch_size = int(batch_size)
        self.num_threads = num_threads
        self.flip = bool(self.meta.get("tta_flip", False)) if flip is None else bool(flip)

    @classmethod
    def load(cls, path: str | Path | None = None, **kwargs: Any) -> FaceClassifier:
        """Load a checkpoint file, a shipped one by name (:data:`CHECKPOINTS`), or the default ("fer2013").

        :data:`CHECKPOINTS` maps the names to files; None loads :data:`DEFAULT_CHECKPOINT`.

        Raises:
            PerceptionError: A shipped checkpoint is missing (the message says how to rebuild it).
            MalformedInputError: The file is unreadable or not a face-CNN checkpoint.
        """
        if path is None or (isinstance(path, str) and path in CHECKPOINTS):
            name = _DEFAULT_NAME if path is None else path
            path = CHECKPOINTS[name]
            if not path.is_file():
                raise PerceptionError(f"{path}: shipped face checkpoint {name!r} missing; {_REBUILD[name]}")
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
        if len(images) == 0:
            return np.zeros((0, N_CLASSES))
        with self._threads():
            p = _softmax(_eval_logits(self.model, images, self.batch_size))
            if self.flip:
                p = (p + _softmax(_eval_logits(self.model, images, self.batch_size, flip=True))) / 2
        return p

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
    write_text(json_path, json.dumps(report, indent=2) + "\n")
    return json_path, plot_confusion(report, out_dir / f"{name}_confusion.png", title)
