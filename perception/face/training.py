"""Training the face CNN: :class:`TrainConfig` (the recipes), :func:`train_face_cnn` (seeded, resumable)."""

from __future__ import annotations

import hashlib
import logging
import math
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import torch
from torch import nn

from perception.errors import MalformedInputError, PerceptionError
from perception.face.augment import _augment
from perception.face.checkpoints import save_checkpoint
from perception.face.inference import _predict_logits
from perception.face.network import FaceCNN, _to_tensor
from perception.io import atomic_write
from perception.streams.fer2013 import LabeledFaces

__all__ = ["TrainConfig", "TrainResult", "train_face_cnn"]

_log = logging.getLogger(__name__)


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
    config = config or TrainConfig()
    if len(train) == 0:
        raise ValueError("train: no images")
    init_digest = _check_init(init, config)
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
        result = TrainResult(model=model)
        best_acc, best_state = -1.0, None
        first_epoch = 1
        if state_path is not None and state_path.is_file():
            best_acc, best_state = _resume(state_path, config, n, init_digest, opt, g, result)
            first_epoch = len(result.history) + 1
        for epoch in range(first_epoch, config.epochs + 1):
            t0 = time.perf_counter()
            total_loss, correct = _train_epoch(model, opt, loss_fn, x_all, y_all, g, config, epoch, progress)
            entry = _epoch_entry(model, val, epoch, total_loss / n, correct / n, t0)
            result.history.append(entry)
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
                extra = {"n_train": n, "init": init_digest, "best_score": best_acc, "best": best_state}
                _save_train_state(state_path, _state_payload(config, opt, g, result, **extra))
            if on_epoch is not None:
                on_epoch(entry)
    assert best_state is not None
    model.load_state_dict(best_state)
    model.eval()
    return result


def _state_payload(
    config: TrainConfig,
    opt: torch.optim.Optimizer,
    g: torch.Generator,
    result: TrainResult,
    *,
    n_train: int,
    init: str | None,
    best_score: float,
    best: dict[str, torch.Tensor] | None,
) -> dict[str, Any]:
    # What a resume needs after an epoch: weights, optimiser, both generators, history, the best so far.
    return {
        "format": _STATE_FORMAT,
        "config": asdict(config),
        "n_train": n_train,
        "init": init,
        "model": result.model.state_dict(),
        "optimizer": opt.state_dict(),
        "generator": g.get_state(),
        "torch_rng": torch.get_rng_state(),
        "history": result.history,
        "best_epoch": result.best_epoch,
        "best_score": best_score,
        "best": best,
    }


def _check_init(init: FaceCNN | None, config: TrainConfig) -> str | None:
    # The digest of a warm restart's starting weights (None without one), after checking its architecture.
    init_digest = _state_digest(init) if init is not None else None
    if init is not None:
        arch = init.architecture
        if arch != (config.convs_per_block, config.width):
            raise PerceptionError(
                f"init: a network with {arch[0]} conv(s) per block and width {arch[1]}, "
                f"but the config asks for {config.convs_per_block} and {config.width}"
            )
    return init_digest


def _resume(
    state_path: Path,
    config: TrainConfig,
    n: int,
    init_digest: str | None,
    opt: torch.optim.Optimizer,
    g: torch.Generator,
    result: TrainResult,
) -> tuple[float, dict[str, torch.Tensor]]:
    # Restore a training-state file into the run (model, optimiser, both generators, history, best epoch);
    # returns the best score and weights so far.
    saved = _load_train_state(state_path, config, n)
    if saved.get("init") != init_digest:
        raise PerceptionError(f"{state_path}: saved by a run started from other init weights")
    result.model.load_state_dict(saved["model"])
    opt.load_state_dict(saved["optimizer"])
    g.set_state(saved["generator"])
    torch.set_rng_state(saved["torch_rng"])
    result.history = list(saved["history"])
    result.best_epoch, best_acc, best_state = saved["best_epoch"], saved["best_score"], saved["best"]
    _log.info("%s: resuming after epoch %d", state_path, len(result.history))
    return best_acc, best_state


def _train_epoch(
    model: FaceCNN,
    opt: torch.optim.Optimizer,
    loss_fn: nn.Module,
    x_all: torch.Tensor,
    y_all: torch.Tensor,
    g: torch.Generator,
    config: TrainConfig,
    epoch: int,
    progress: bool,
) -> tuple[float, int]:
    # One pass over the shuffled training set: (summed loss, correct predictions), both over the images.
    from tqdm import tqdm

    n = len(y_all)
    n_batches = math.ceil(n / config.batch_size)
    n_steps = n_batches * config.epochs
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
    return total_loss, correct


def _epoch_entry(
    model: FaceCNN, val: LabeledFaces | None, epoch: int, loss: float, train_accuracy: float, t0: float
) -> dict[str, Any]:
    # The epoch's history entry (validation accuracy measured here; seconds since t0), logged.
    entry: dict[str, Any] = {
        "epoch": epoch,
        "loss": loss,
        "train_accuracy": train_accuracy,
        "val_accuracy": None,
    }
    if val is not None and len(val):
        entry["val_accuracy"] = float((_predict_logits(model, val.images).argmax(1) == val.labels).mean())
    entry["seconds"] = time.perf_counter() - t0
    _log.info(
        "epoch %d: loss %.4f, train acc %.4f, val acc %s, %.1f s",
        epoch,
        entry["loss"],
        entry["train_accuracy"],
        "-" if entry["val_accuracy"] is None else f"{entry['val_accuracy']:.4f}",
        entry["seconds"],
    )
    return entry
