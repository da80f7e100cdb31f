"""Face-CNN inference: :class:`FaceClassifier` (batched, eval mode, no autograd) and its fast forward pass."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from perception.errors import MalformedInputError, PerceptionError
from perception.face.checkpoints import _DEFAULT_NAME, _REBUILD, CHECKPOINTS, load_checkpoint
from perception.face.network import FaceCNN, _to_tensor
from perception.streams.face import FACE_SIZE, N_CLASSES, FaceSequence

__all__ = ["FaceClassifier"]


def _check_images(images: Any) -> np.ndarray:
    images = np.asarray(images)
    if images.ndim != 3 or images.shape[1:] != (FACE_SIZE, FACE_SIZE):
        raise MalformedInputError(f"images: expected shape (N, 48, 48), got {images.shape}")
    if images.dtype != np.uint8:
        raise MalformedInputError(f"images: expected dtype uint8, got {images.dtype}")
    return images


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
