"""The body-mood network (torch): a small causal 1D convolution over the last 2 s of normalised joints."""

from __future__ import annotations

import copy
import json
import logging
import pickle
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

import seamless_assets
from perception.body_mood.features import N_FEATURES, WINDOW_STEPS, step_joints, windows
from perception.errors import MalformedInputError
from perception.hmm.validate import MISSING
from perception.io import write_text
from perception.streams.skeleton import SkeletonSequence

__all__ = [
    "BODY_CLASSES",
    "BodyMoodConfig",
    "BodyMoodModel",
    "BodyMoodNet",
    "TrainResult",
    "train_body_mood",
]

_log = logging.getLogger(__name__)
BODY_CLASSES: tuple[str, ...] = ("happy", "sad", "angry", "normal")  # network outputs, in this order
_POSITIVE = (0,)  # happy
_NEGATIVE = (1, 2)  # sad, angry
_DEFAULT_NAME = "body_mood_bandai"


@dataclass(frozen=True)
class BodyMoodConfig:
    """Architecture and training settings (saved beside the weights).

    Attributes:
        width: Channels of both convolutions.
        kernel: Kernel length of both convolutions [steps].
        dropout: Dropout before the output layer (and on the input, halved).
        lr: Adam learning rate.
        weight_decay: Adam (L2) weight decay.
        batch: Minibatch size [windows].
        max_epochs: Epoch limit.
        patience: Early stopping: epochs without a better validation loss.
        mirror: Train on left-right mirrored copies too.
        seed: Seed of initialisation, shuffling and dropout.
    """

    width: int = 32
    kernel: int = 5
    dropout: float = 0.3
    lr: float = 1e-3
    weight_decay: float = 1e-3
    batch: int = 64
    max_epochs: int = 150
    patience: int = 25
    mirror: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("width", "kernel", "batch", "max_epochs", "patience"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise MalformedInputError(f"BodyMoodConfig.{name} must be an int >= 1, got {v!r}")
        if not 0.0 <= self.dropout < 1.0:
            raise MalformedInputError(f"BodyMoodConfig.dropout must be in [0, 1), got {self.dropout!r}")
        if not (self.lr > 0 and self.weight_decay >= 0):
            raise MalformedInputError("BodyMoodConfig: lr must be > 0 and weight_decay >= 0")


class BodyMoodNet(nn.Module):
    """(B, N_FEATURES, 20) windows -> (B, 4) logits over :data:`BODY_CLASSES`.

    Input standardisation (``mean``, ``std`` buffers, set from the training windows), two 1D convolutions
    (the second dilated by 2), ReLU, mean over time, dropout, a linear layer.
    """

    def __init__(self, cfg: BodyMoodConfig | None = None) -> None:
        super().__init__()
        cfg = cfg or BodyMoodConfig()
        self.register_buffer("mean", torch.zeros(N_FEATURES, 1))
        self.register_buffer("std", torch.ones(N_FEATURES, 1))
        self.inp = nn.Dropout(cfg.dropout / 2)
        self.conv1 = nn.Conv1d(N_FEATURES, cfg.width, cfg.kernel)
        self.conv2 = nn.Conv1d(cfg.width, cfg.width, cfg.kernel, dilation=2)
        self.drop = nn.Dropout(cfg.dropout)
        self.out = nn.Linear(cfg.width, len(BODY_CLASSES))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Logits (B, 4) of windows (B, N_FEATURES, WINDOW_STEPS)."""
        h = self.inp((x - self.mean) / self.std)
        h = torch.relu(self.conv1(h))
        h = torch.relu(self.conv2(h))
        return self.out(self.drop(h.mean(dim=-1)))


@dataclass
class TrainResult:
    """What :func:`train_body_mood` returns.

    Attributes:
        model: The network in eval mode with the best validation epoch's weights.
        history: Per epoch: train loss, validation loss, validation step accuracy (4 classes).
        best_epoch: 1-based epoch of the kept weights.
    """

    model: BodyMoodNet
    history: list[dict[str, float]]
    best_epoch: int


def _tensors(
    x: Sequence[NDArray[np.float32]], y: Sequence[NDArray[np.int64]]
) -> tuple[torch.Tensor, torch.Tensor]:
    return torch.from_numpy(np.concatenate(x)), torch.from_numpy(np.concatenate(y))


def train_body_mood(
    train: tuple[Sequence[NDArray[np.float32]], Sequence[NDArray[np.int64]]],
    val: tuple[Sequence[NDArray[np.float32]], Sequence[NDArray[np.int64]]] | None,
    cfg: BodyMoodConfig | None = None,
    *,
    epochs: int | None = None,
    progress: bool = False,
    on_epoch: Callable[[dict[str, float]], None] | None = None,
) -> TrainResult:
    """Train the network on windows (seeded, class-balanced cross-entropy, early stopping on validation).

    Args:
        train: (windows per clip (S_i, N_FEATURES, 20), class per window (S_i,)) of the training clips.
        val: The same for the validation clips, or None: train ``epochs`` epochs and keep the last.
        cfg: Settings.
        epochs: Epochs without validation (required when ``val`` is None).
        progress: tqdm progress bar over epochs.
        on_epoch: Called with each epoch's history row.
    """
    from tqdm import tqdm

    cfg = cfg or BodyMoodConfig()
    if val is None and epochs is None:
        raise MalformedInputError("train_body_mood: without validation data, give epochs")
    gen = torch.Generator().manual_seed(cfg.seed)
    torch.manual_seed(cfg.seed)
    x, y = _tensors(*train)
    model = BodyMoodNet(cfg)
    flat = x.transpose(1, 2).reshape(-1, N_FEATURES)
    model.mean.copy_(flat.mean(0)[:, None])
    model.std.copy_(flat.std(0).clamp_min(1e-3)[:, None])
    counts = torch.bincount(y, minlength=len(BODY_CLASSES)).float()
    weight = torch.where(
        counts > 0, counts.sum() / (len(BODY_CLASSES) * counts.clamp_min(1)), torch.zeros(())
    )
    loss_fn = nn.CrossEntropyLoss(weight=weight)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    xv, yv = _tensors(*val) if val is not None else (None, None)
    n_epochs = cfg.max_epochs if val is not None else int(epochs)  # type: ignore[arg-type]
    best, best_state, best_epoch, history = float("inf"), None, 0, []
    bar = tqdm(range(1, n_epochs + 1), desc="body-mood net", unit="epoch", disable=not progress)
    for epoch in bar:
        model.train()
        order = torch.randperm(len(y), generator=gen)
        total = 0.0
        for i in range(0, len(y), cfg.batch):
            b = order[i : i + cfg.batch]
            loss = loss_fn(model(x[b]), y[b])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(b)
        row = {"epoch": epoch, "train_loss": total / len(y)}
        if xv is not None:
            model.eval()
            with torch.no_grad():
                logits = model(xv)
                row["val_loss"] = float(loss_fn(logits, yv))
                row["val_step_accuracy"] = float((logits.argmax(1) == yv).float().mean())
            if row["val_loss"] < best - 1e-6:
                best, best_epoch = row["val_loss"], epoch
                best_state = copy.deepcopy(model.state_dict())
        history.append(row)
        bar.set_postfix({k: round(v, 3) for k, v in row.items() if k != "epoch"})
        if on_epoch is not None:
            on_epoch(row)
        if xv is not None and epoch - best_epoch >= cfg.patience:
            break
    if best_state is not None:
        model.load_state_dict(best_state)
    else:
        best_epoch = len(history)
    model.eval()
    return TrainResult(model, history, best_epoch)


class BodyMoodModel:
    """P(happy, sad, angry, normal) every 100 ms from a skeleton recording, and its HMM body evidence.

    Args:
        net: The trained network (eval mode).
        cfg: Its settings.
        meta: Provenance (training split, data, command, date, results).
    """

    def __init__(self, net: BodyMoodNet, cfg: BodyMoodConfig, meta: dict[str, Any] | None = None) -> None:
        self.net = net.eval()
        self.cfg = cfg
        self.meta = dict(meta or {})

    @classmethod
    def load(cls, name_or_path: str | Path = _DEFAULT_NAME) -> BodyMoodModel:
        """Load shipped weights by name (``"body_mood_bandai"``) or a ``.pt`` path (+ the ``.json`` beside).

        The weights are a ``state_dict`` read with ``torch.load(weights_only=True)``.

        Raises:
            MalformedInputError: Missing files, a bad config field, or weights that do not fit.
        """
        p = Path(name_or_path)
        if p.suffix != ".pt":
            p = seamless_assets.path("weights", f"{name_or_path}.pt")
        cfg_path = p.with_suffix(".json")
        for f in (p, cfg_path):
            if not f.is_file():
                raise MalformedInputError(f"{f}: no such regular file (body-mood weights and config)")
        try:
            d = json.loads(cfg_path.read_text(encoding="utf-8"))
            cfg = BodyMoodConfig(**d["config"])
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise MalformedInputError(f"{cfg_path}: not a body-mood config ({exc})") from None
        net = BodyMoodNet(cfg)
        try:
            state = torch.load(p, map_location="cpu", weights_only=True)
            net.load_state_dict(state)
        except (RuntimeError, KeyError, TypeError, ValueError, EOFError, pickle.UnpicklingError) as exc:
            raise MalformedInputError(f"{p}: weights do not fit BodyMoodNet ({exc})") from None
        return cls(net, cfg, d.get("meta", {}))

    def save(self, path: str | Path) -> Path:
        """Write ``path`` (.pt, the state_dict) and the config + meta JSON beside it."""
        p = Path(path)
        tmp = p.with_name(p.name + ".tmp")
        torch.save(self.net.state_dict(), tmp)
        tmp.replace(p)
        write_text(
            p.with_suffix(".json"),
            json.dumps({"config": asdict(self.cfg), "meta": self.meta}, indent=1) + "\n",
        )
        return p

    def predict_windows(self, x: NDArray[np.float32], batch: int = 1024) -> NDArray[np.float64]:
        """Class probabilities (S, 4) of windows (S, N_FEATURES, 20)."""
        out = []
        with torch.no_grad():
            for i in range(0, len(x), batch):
                out.append(
                    torch.softmax(self.net(torch.from_numpy(np.ascontiguousarray(x[i : i + batch]))), 1)
                )
        return torch.cat(out).double().numpy() if out else np.zeros((0, len(BODY_CLASSES)))

    def proba(
        self, seq: SkeletonSequence, t0: float | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per 100 ms step: ``(t (N,), P (N, 4))``; rows are NaN where the step has no tracked body.

        Each step's probabilities use only that step and the 1.9 s before it (causal).
        """
        sj = step_joints(seq, t0)
        p = np.full((len(sj), len(BODY_CLASSES)), np.nan)
        if sj.valid.any():
            p[sj.valid] = self.predict_windows(windows(sj, np.flatnonzero(sj.valid)))
        return sj.t, p

    @staticmethod
    def p_positive(p: NDArray[np.float64]) -> NDArray[np.float64]:
        """P(positive | positive or negative) = P(happy) / (P(happy) + P(sad) + P(angry)), (..., )."""
        pos = p[..., list(_POSITIVE)].sum(-1)
        return pos / (pos + p[..., list(_NEGATIVE)].sum(-1))

    @staticmethod
    def symbols(p: NDArray[np.float64], n_bins: int = 10) -> NDArray[np.int64]:
        """HMM body symbols: the bin (0..9) of P(positive) among 10 equal bins, ``MISSING`` where NaN.

        With the ``"net_odds"`` emission set these symbols give the HMM the network's odds as evidence.
        """
        q = BodyMoodModel.p_positive(p)
        s = np.minimum((np.nan_to_num(q, nan=0.0) * n_bins).astype(np.int64), n_bins - 1)
        return np.where(np.isfinite(q), s, MISSING)

    def __repr__(self) -> str:
        return f"BodyMoodModel(window={WINDOW_STEPS} steps, width={self.cfg.width})"
