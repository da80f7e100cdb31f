"""Training-time augmentation of face batches: flips, shifts, and rotation/zoom warps."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import torch
from torch import nn

from perception.streams.face import FACE_SIZE

if TYPE_CHECKING:
    from perception.face.training import TrainConfig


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
