"""IK network: torch MLP from hand pose to several joint-angle hypotheses, checkpoint I/O, numpy inference."""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

import seamless_assets
from perception.io import atomic_write, resolve_published
from seamless_sim import robot
from seamless_sim.errors import InvalidInputError, NotFoundError

__all__ = [
    "CHECKPOINT_FORMAT",
    "IKNetwork",
    "NetConfig",
    "build_module",
    "decode_angles",
    "default_weights_path",
    "encode_pose",
    "load_network",
    "save_checkpoint",
]

log = logging.getLogger(__name__)

CHECKPOINT_FORMAT = "seamless-ik/1"
N_FEATURES = 13  # position (3), 6D rotation (6), wrist centre (3), orientation flag (1)


@dataclass(frozen=True)
class NetConfig:
    """Shape of the IK network.

    Attributes:
        hidden: Width of each hidden layer.
        layers: Number of hidden layers (Linear + SiLU).
        heads: Number of joint-angle hypotheses the network outputs per pose (one per solution branch it
            learns; trained winner-takes-all).
        pos_scale: Positions are divided by this length in [m] before entering the network.
    """

    hidden: int = 256
    layers: int = 4
    heads: int = 8
    pos_scale: float = 0.7

    def __post_init__(self) -> None:
        if self.hidden < 1 or self.layers < 1 or self.heads < 1 or not self.pos_scale > 0:
            raise InvalidInputError(f"network sizes must be positive: {self}")


def default_weights_path(arm: str = "left") -> Path:
    """Shipped checkpoint of the given arm: ``weights/ik_<arm>.pt`` of the ``seamless_assets`` package data."""
    if arm not in robot.ARMS:
        raise NotFoundError("arm", arm, robot.ARMS)
    return seamless_assets.path("weights", f"ik_{arm}.pt")


def encode_pose(pos: np.ndarray, rot: np.ndarray | None, config: NetConfig) -> np.ndarray:
    """Network input features of hand poses.

    Args:
        pos: Positions (n, 3) in [m], DH base frame.
        rot: Orientations (n, 3, 3), or None when only the position is asked for (the orientation features
            are then zero and the flag is 0).
        config: Network configuration (for the position scale).

    Returns:
        Array (n, 13) float32: ``[pos / pos_scale, R[:, 0], R[:, 1], wrist / pos_scale, flag]``, where
        ``wrist = pos - L_h R[:, 0]`` is the wrist centre the pose implies (the hand frame's x axis runs along
        the hand), the point the shoulder and elbow must place.
    """
    n = len(pos)
    x = np.zeros((n, N_FEATURES), dtype=np.float32)
    x[:, :3] = pos / config.pos_scale
    if rot is not None:
        x[:, 3:6] = rot[:, :, 0]
        x[:, 6:9] = rot[:, :, 1]
        x[:, 9:12] = (pos - robot.HAND_LENGTH * rot[:, :, 0]) / config.pos_scale
        x[:, 12] = 1.0
    return x


def decode_angles(out: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """Joint angles from the network's (sin, cos) outputs.

    Args:
        out: Raw outputs (n, heads * 12), per head and joint an unnormalised (sin, cos) pair.
        limits: Joint limits (6, 2) in [rad].

    Returns:
        Angles (n, heads, 6) in [rad], clipped to the limits.
    """
    sc = out.reshape(len(out), -1, 6, 2)
    return np.clip(np.arctan2(sc[..., 0], sc[..., 1]), limits[:, 0], limits[:, 1])


def build_module(config: NetConfig):
    """The torch MLP (features -> heads * 6 (sin, cos) pairs); weights drawn from torch's global generator."""
    import torch

    layers: list[torch.nn.Module] = []
    width = N_FEATURES
    for _ in range(config.layers):
        layers += [torch.nn.Linear(width, config.hidden), torch.nn.SiLU()]
        width = config.hidden
    layers.append(torch.nn.Linear(width, config.heads * 12))
    return torch.nn.Sequential(*layers)


class IKNetwork:
    """Inference-only copy of a trained IK network, evaluated in numpy (float32).

    Attributes:
        config: Network shape.
        meta: Training record stored with the checkpoint (seed, sizes, validation errors).
    """

    def __init__(self, weights: list[tuple[np.ndarray, np.ndarray]], config: NetConfig, meta: dict) -> None:
        if len(weights) != config.layers + 1:
            raise InvalidInputError(f"expected {config.layers + 1} layers, got {len(weights)}")
        self._weights = [(np.ascontiguousarray(W.T, np.float32), b.astype(np.float32)) for W, b in weights]
        self.config = config
        self.meta = meta
        self._limits = robot.arm_limits("left")

    def predict(self, pos: np.ndarray, rot: np.ndarray | None) -> np.ndarray:
        """Joint-angle hypotheses for left-arm hand poses.

        Args:
            pos: Positions (n, 3) in [m], left DH base frame, finite.
            rot: Orientations (n, 3, 3), or None for position-only targets.

        Returns:
            Angles (n, heads, 6) in [rad], within the left arm's limits.
        """
        x = encode_pose(pos, rot, self.config)
        last = len(self._weights) - 1
        for i, (W, b) in enumerate(self._weights):
            x = x @ W + b
            if i < last:
                x = x * (0.5 + 0.5 * np.tanh(0.5 * x))  # SiLU, written so that it cannot overflow
        return decode_angles(x, self._limits)


def save_checkpoint(path: str | Path, module, config: NetConfig, meta: dict) -> Path:
    """Write a checkpoint loadable with ``torch.load(..., weights_only=True)``.

    Args:
        path: Output file; parent folders are created.
        module: The trained torch module from ``build_module(config)``.
        config: Its configuration.
        meta: JSON-like record (str, int, float, lists, dicts) stored with the weights.

    Returns:
        The path written.
    """
    import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().to(torch.float32).cpu().clone() for k, v in module.state_dict().items()}
    ckpt = {"format": CHECKPOINT_FORMAT, "config": asdict(config), "meta": meta, "state_dict": state}
    # Atomic: the shipped weights are read by ik.solve, the gestures and both envs; a failed save must not
    # leave a truncated file in their place.
    with atomic_write(path, "wb") as fh:
        torch.save(ckpt, fh)
    log.debug("wrote IK checkpoint %s", path)
    return path


def load_network(path: str | Path | None = None, arm: str = "left") -> IKNetwork:
    """Load a checkpoint (``torch.load(..., weights_only=True)``) into an ``IKNetwork``.

    Args:
        path: Checkpoint file; None for the shipped ``default_weights_path(arm)``.
        arm: Arm whose shipped weights to load when ``path`` is None.

    Raises:
        NotFoundError: The file does not exist.
        InvalidInputError: The file is not an IK checkpoint of this format (the message names the field).
    """
    import torch

    path = Path(path) if path is not None else default_weights_path(arm)
    if not path.is_file():
        raise NotFoundError("IK checkpoint", str(path), [str(default_weights_path("left"))])
    try:  # the new file of a set that a killed train-ik committed but had not renamed yet (perception.io)
        ckpt = torch.load(resolve_published(path), map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises pickle/zip errors of several kinds
        raise InvalidInputError(f"{path}: not a readable torch checkpoint ({exc})") from None
    if not isinstance(ckpt, dict) or ckpt.get("format") != CHECKPOINT_FORMAT:
        raise InvalidInputError(f"{path}: field 'format' is not {CHECKPOINT_FORMAT!r}")
    try:
        config = NetConfig(**ckpt["config"])
        state = ckpt["state_dict"]
        weights = [
            (state[f"{2 * i}.weight"].numpy(), state[f"{2 * i}.bias"].numpy())
            for i in range(config.layers + 1)
        ]
    except (KeyError, TypeError) as exc:
        raise InvalidInputError(f"{path}: missing or malformed field {exc}") from None
    for i, (W, _) in enumerate(weights):
        want_in = N_FEATURES if i == 0 else config.hidden
        want_out = config.heads * 12 if i == config.layers else config.hidden
        if W.shape != (want_out, want_in):
            raise InvalidInputError(
                f"{path}: layer {i} weight has shape {W.shape}, expected {(want_out, want_in)}"
            )
    return IKNetwork(weights, config, dict(ckpt.get("meta", {})))
