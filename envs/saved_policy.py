"""Learned policies saved as a JSON config plus a weights-only torch file, loaded without running code from them."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from seamless_sim.errors import InvalidInputError

__all__ = ["POLICY_FORMAT", "SavedPolicy", "load_policy", "save_sb3_policy"]

POLICY_FORMAT = "seamless-sim-policy"
_VERSION = 1
_ACTIVATIONS = ("tanh", "relu")
_MAX_CONFIG_BYTES = 1 << 20  # a policy config is a few kB
_MAX_WEIGHTS_BYTES = 256 << 20  # the shipped MLPs are under 100 kB


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class SavedPolicy:
    """A Stable-Baselines3 actor (``MultiInputPolicy`` on a ``Dict`` observation) rebuilt in plain torch.

    It computes what SB3's ``policy.predict(obs, deterministic=True)`` does: each observation entry in the
    config's order, a ``Discrete`` one as a one-hot vector and a ``Box`` one flattened (and divided by its scale),
    optionally the scores of the box under the hand and of the other box, then the actor MLP and the action head
    (argmax of the logits, or the Gaussian mean clipped to the action bounds).

    Use :func:`load_policy`; called as ``policy(obs, info) -> action``.
    """

    def __init__(self, config: dict[str, Any], state: dict[str, Any], source: str = "policy") -> None:
        import torch

        self.config = config
        self.source = source
        self._obs = config["observation"]
        self._scale = {k: float(v) for k, v in config.get("obs_scale", {}).items()}
        self._hovered = bool(config.get("hovered_scores", False))
        act = torch.tanh if config["activation"] == "tanh" else torch.relu
        self._act = act
        self._layers = [(state[f"pi.{i}.weight"], state[f"pi.{i}.bias"]) for i in range(len(config["net_arch"]))]
        self._head = (state["action.weight"], state["action.bias"])
        self._action = config["action"]

    def reset(self) -> None:
        """Nothing to forget (the policy has no memory)."""

    def action_summary(self) -> str:
        """The action space the policy was trained for, in words."""
        a = self._action
        return f"Discrete({a['n']})" if a["type"] == "Discrete" else f"Box(shape={tuple(a['shape'])})"

    def fits(self, action_space: Any) -> bool:
        """Whether the policy's actions fit ``action_space`` (a Gymnasium ``Discrete`` or ``Box``)."""
        a = self._action
        if a["type"] == "Discrete":
            return type(action_space).__name__ == "Discrete" and int(action_space.n) == a["n"]
        return type(action_space).__name__ == "Box" and tuple(action_space.shape) == tuple(a["shape"])

    def features(self, obs: Mapping[str, Any]) -> Any:
        """The actor's input vector (float32 tensor of shape ``(1, n_features)``) for one observation."""
        import torch

        parts, scaled = [], {}
        for entry in self._obs:
            key = entry["key"]
            if key not in obs:
                raise InvalidInputError(f"{self.source}: the observation has no entry {key!r}")
            value = np.asarray(obs[key])
            if entry["type"] == "Discrete":
                one_hot = np.zeros(entry["n"], dtype=np.float32)
                index = int(value.reshape(-1)[0]) - entry.get("start", 0)
                if not 0 <= index < entry["n"]:
                    raise InvalidInputError(f"{self.source}: observation {key!r} = {value} outside "
                                            f"Discrete({entry['n']})")  # fmt: skip
                one_hot[index] = 1.0
                vec = one_hot
            else:
                vec = value.astype(np.float32).reshape(-1)
                if vec.size != math.prod(entry["shape"]):
                    raise InvalidInputError(f"{self.source}: observation {key!r} has {vec.size} values, expected "
                                            f"shape {entry['shape']}")  # fmt: skip
                if key in self._scale:
                    vec = vec / np.float32(self._scale[key])
            scaled[key] = vec
            parts.append(vec)
        if self._hovered:
            over, scores = scaled["hover"][:2], scaled["scores"]
            parts.append(np.array([(over * scores).sum(), (over[::-1] * scores).sum()], dtype=np.float32))
        return torch.from_numpy(np.concatenate(parts).astype(np.float32))[None]

    def __call__(self, obs: Mapping[str, Any], info: Mapping[str, Any] | None = None) -> Any:
        """The deterministic action for one observation (``info`` is not used)."""
        import torch

        with torch.no_grad():
            x = self.features(obs)
            for w, b in self._layers:
                x = self._act(x @ w.T + b)
            out = (x @ self._head[0].T + self._head[1])[0].numpy()
        if self._action["type"] == "Discrete":
            return int(np.argmax(out)) + int(self._action.get("start", 0))
        low = np.asarray(self._action["low"], dtype=np.float32)
        high = np.asarray(self._action["high"], dtype=np.float32)
        return np.clip(out.astype(np.float32), low, high).reshape(self._action["shape"])


def _space_entry(key: str, space: Any) -> dict[str, Any]:
    kind = type(space).__name__
    if kind == "Discrete":
        return {"key": key, "type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if kind == "Box":
        return {"key": key, "type": "Box", "shape": [int(n) for n in space.shape]}
    raise InvalidInputError(f"observation entry {key!r}: {kind} spaces are not supported (Discrete and Box are)")


def save_sb3_policy(model: Any, path: str | Path) -> Path:
    """Save the actor of a Stable-Baselines3 PPO/A2C model (``MultiInputPolicy``) as ``PATH`` (.json) + ``.pt``.

    The ``.pt`` file holds only tensors (``torch.load(..., weights_only=True)`` reads it); the JSON file holds
    the layout and the weights file's SHA-256. Both are published as a set (see ``perception.io.publish_files``).

    Args:
        model: The trained model (its ``features_extractor`` SB3's ``CombinedExtractor`` or our ``GameFeatures``).
        path: The config file to write (``.json``); the weights go to the same name with ``.pt``.

    Returns:
        The config path.

    Raises:
        InvalidInputError: A policy this format cannot describe (other extractors, activations or spaces).
    """
    import torch

    from perception.io import publish_files

    path = Path(path)
    if path.suffix != ".json":
        raise InvalidInputError(f"{path}: a saved policy's config file ends in .json")
    policy = model.policy
    extractor = type(policy.features_extractor).__name__
    if extractor not in ("CombinedExtractor", "GameFeatures"):
        raise InvalidInputError(f"features extractor {extractor} is not supported (CombinedExtractor, GameFeatures)")
    obs_space = policy.observation_space
    entries = [_space_entry(k, s) for k, s in obs_space.spaces.items()]
    activation = {"Tanh": "tanh", "ReLU": "relu"}.get(policy.activation_fn.__name__)
    if activation is None:
        raise InvalidInputError(f"activation {policy.activation_fn.__name__} is not supported (Tanh, ReLU)")
    linears = [m for m in policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    state = {}
    for i, layer in enumerate(linears):
        state[f"pi.{i}.weight"] = layer.weight.detach().cpu().float().clone()
        state[f"pi.{i}.bias"] = layer.bias.detach().cpu().float().clone()
    state["action.weight"] = policy.action_net.weight.detach().cpu().float().clone()
    state["action.bias"] = policy.action_net.bias.detach().cpu().float().clone()
    space = policy.action_space
    if type(space).__name__ == "Discrete":
        action = {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    elif type(space).__name__ == "Box" and not getattr(policy, "squash_output", False):
        action = {"type": "Box", "shape": [int(n) for n in space.shape], "low": space.low.reshape(-1).tolist(),
                  "high": space.high.reshape(-1).tolist()}  # fmt: skip
    else:
        raise InvalidInputError(f"action space {space} is not supported (Discrete, unsquashed Box)")
    scale: dict[str, float] = {}
    hovered = False
    if extractor == "GameFeatures":
        scale = {k: float(v) for k, v in policy.features_extractor.obs_scale.items() if k in obs_space.spaces}
        hovered = bool(policy.features_extractor._hovered)
    weights = path.with_suffix(".pt")
    with publish_files(weights, path) as (tmp_weights, tmp_config):
        torch.save(state, tmp_weights)
        config = {
            "format": POLICY_FORMAT,
            "version": _VERSION,
            "algorithm": type(model).__name__,
            "weights": weights.name,
            "weights_sha256": _sha256(tmp_weights),
            "observation": entries,
            "obs_scale": scale,
            "hovered_scores": hovered,
            "net_arch": [int(layer.out_features) for layer in linears],
            "activation": activation,
            "action": action,
        }
        tmp_config.write_text(json.dumps(config, indent=2) + "\n", encoding="utf-8")
    return path


def _check_config(config: Any, where: str) -> dict[str, Any]:
    if not isinstance(config, dict) or config.get("format") != POLICY_FORMAT:
        raise InvalidInputError(f"{where}: not a {POLICY_FORMAT} config (field 'format')")
    if config.get("version") != _VERSION:
        raise InvalidInputError(f"{where}: version {config.get('version')!r}, expected {_VERSION}")
    for key, kind in (("weights", str), ("weights_sha256", str), ("observation", list), ("net_arch", list),
                      ("activation", str), ("action", dict)):  # fmt: skip
        if not isinstance(config.get(key), kind):
            raise InvalidInputError(f"{where}: field {key!r} missing or not a {kind.__name__}")
    if config["activation"] not in _ACTIVATIONS:
        raise InvalidInputError(f"{where}: activation {config['activation']!r} not one of {_ACTIVATIONS}")
    for entry in config["observation"]:
        ok = isinstance(entry, dict) and isinstance(entry.get("key"), str) and (
            (entry.get("type") == "Discrete" and isinstance(entry.get("n"), int) and entry["n"] >= 1)
            or (entry.get("type") == "Box" and isinstance(entry.get("shape"), list)
                and all(isinstance(n, int) and n >= 0 for n in entry["shape"])))  # fmt: skip
        if not ok:
            raise InvalidInputError(f"{where}: bad observation entry {entry!r}")
    keys = {e["key"] for e in config["observation"]}
    if config.get("hovered_scores") and not {"hover", "scores"} <= keys:
        raise InvalidInputError(f"{where}: hovered_scores needs the observation entries 'hover' and 'scores'")
    action = config["action"]
    if action.get("type") == "Discrete":
        if not isinstance(action.get("n"), int) or action["n"] < 1:
            raise InvalidInputError(f"{where}: bad Discrete action {action!r}")
    elif action.get("type") == "Box":
        n = math.prod(action.get("shape") or [0])
        if n < 1 or len(action.get("low", [])) != n or len(action.get("high", [])) != n:
            raise InvalidInputError(f"{where}: bad Box action {action!r}")
    else:
        raise InvalidInputError(f"{where}: action type {action.get('type')!r} not Discrete or Box")
    if Path(config["weights"]).name != config["weights"]:
        raise InvalidInputError(f"{where}: field 'weights' must name a file beside the config, got "
                                f"{config['weights']!r}")  # fmt: skip
    return config


def load_policy(path: str | Path) -> SavedPolicy:
    """Load a :func:`save_sb3_policy` policy: JSON config, then its weights with ``weights_only=True``.

    Nothing in either file can run code: the config is JSON, the weights file is read by torch's weights-only
    unpickler (tensors and plain containers only) after its SHA-256 matched the config's.

    Args:
        path: The config file (``.json``).

    Raises:
        InvalidInputError: Missing, foreign or inconsistent files (the message names the file and field).
    """
    import torch

    from perception.io import resolve_published

    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"{path}: no such policy config file")
    source = resolve_published(path)
    if source.stat().st_size > _MAX_CONFIG_BYTES:
        raise InvalidInputError(f"{path}: {source.stat().st_size} bytes is too large for a policy config")
    try:
        config = json.loads(source.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"{path}: not JSON ({exc})") from None
    config = _check_config(config, str(path))
    weights = resolve_published(path.parent / config["weights"])
    if not weights.is_file():
        raise InvalidInputError(f"{path}: its weights file {path.parent / config['weights']} is missing")
    if weights.stat().st_size > _MAX_WEIGHTS_BYTES:
        raise InvalidInputError(f"{weights}: {weights.stat().st_size} bytes is too large for a policy")
    if _sha256(weights) != config["weights_sha256"]:
        raise InvalidInputError(f"{path}: the weights in {path.parent / config['weights']} are not the ones this "
                                "config was saved with (SHA-256 differs)")  # fmt: skip
    try:
        state = torch.load(weights, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises UnpicklingError, RuntimeError, ... on foreign files
        raise InvalidInputError(f"{weights}: not a weights-only torch file ({type(exc).__name__}: {exc})") from None
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise InvalidInputError(f"{weights}: not a dict of tensors")
    n_in = sum(e["n"] if e["type"] == "Discrete" else math.prod(e["shape"]) for e in config["observation"])
    n_in += 2 if config.get("hovered_scores") else 0
    action = config["action"]
    n_out = action["n"] if action["type"] == "Discrete" else math.prod(action["shape"])
    dims = [n_in, *config["net_arch"]]
    want = {f"pi.{i}.weight": (dims[i + 1], dims[i]) for i in range(len(config["net_arch"]))}
    want |= {f"pi.{i}.bias": (dims[i + 1],) for i in range(len(config["net_arch"]))}
    want |= {"action.weight": (n_out, dims[-1]), "action.bias": (n_out,)}
    if set(state) != set(want):
        raise InvalidInputError(f"{weights}: tensors {sorted(state)} do not match the config's {sorted(want)}")
    for key, shape in want.items():
        t = state[key]
        if tuple(t.shape) != shape or not t.is_floating_point() or not torch.isfinite(t).all():
            raise InvalidInputError(f"{weights}: tensor {key!r} of shape {tuple(t.shape)} (expected {shape}) is not "
                                    "finite floats of that shape")  # fmt: skip
    return SavedPolicy(config, {k: v.float() for k, v in state.items()}, source=str(path))
