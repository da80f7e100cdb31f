"""The face emotion CNN of thesis Table 3-11 (:class:`FaceCNN`) and its input tensors."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from perception.streams.face import N_CLASSES

__all__ = ["FaceCNN"]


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
