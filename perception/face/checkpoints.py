"""Face-CNN checkpoints: the shipped ones by name (:data:`CHECKPOINTS`), the file format, save and load."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch

import seamless_assets
from perception.errors import MalformedInputError
from perception.face.network import FaceCNN
from perception.io import atomic_write, publish_files, read_json_object, remove_stale_temps, resolve_published

__all__ = [
    "CHECKPOINTS",
    "CHECKPOINT_FORMAT",
    "DEFAULT_CHECKPOINT",
    "FER2013_CHECKPOINT",
    "FER2013_STAGE1_CHECKPOINT",
    "FER2013_THESIS_CHECKPOINT",
    "SYNTHETIC_CHECKPOINT",
    "WEIGHTS_DIR",
    "load_checkpoint",
    "save_checkpoint",
    "set_checkpoint_meta",
]

WEIGHTS_DIR = seamless_assets.path("weights")  # package data (the repository's assets/weights)
SYNTHETIC_CHECKPOINT = WEIGHTS_DIR / "face_cnn_synthetic.pt"
FER2013_CHECKPOINT = WEIGHTS_DIR / "face_cnn_fer2013.pt"  # two 3x3 convs per block, 0.75 width, two cycles
FER2013_STAGE1_CHECKPOINT = WEIGHTS_DIR / "face_cnn_fer2013_stage1.pt"  # the same network, first cycle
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
_MAX_RECORD_BYTES = 16 << 20  # a train-face report (history, confusions) is about 10 kB
# How to rebuild each shipped checkpoint (said when one is missing).
_REBUILD = {
    "synthetic": "rebuild it with `seamless-sim train-face --synthetic 14000 --epochs 5 --seed 0 --half "
    "--out assets/weights --name face_cnn_synthetic`",
    "fer2013": "rebuild it from 'fer2013_stage1' with `seamless-sim train-face --data DIR/fer2013 "
    "--arch double --width 0.75 --init fer2013_stage1 --epochs 12 --lr 0.001 --seed 0 --half --threads 1 "
    "--out assets/weights --name face_cnn_fer2013` (see README, FER2013)",
    "fer2013_stage1": "rebuild it with `seamless-sim train-face --data DIR/fer2013 --arch double "
    "--width 0.75 --epochs 24 --seed 0 --half --threads 1 --out assets/weights "
    "--name face_cnn_fer2013_stage1` (see README, FER2013)",
    "fer2013_thesis": "rebuild it with `seamless-sim train-face --data DIR/fer2013 --epochs 20 --seed 0 "
    "--half --threads 1 --out assets/weights --name face_cnn_fer2013_thesis` (see README, FER2013)",
}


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
    """Add or replace ``meta`` entries of a checkpoint file in place; weights stay bit-identical.

    Also updates the JSON record next to it (``NAME.json``, as ``seamless-sim train-face`` writes), if any.
    The checkpoint and its record are published as one set (:func:`perception.io.publish_files`): a kill at
    any moment leaves readers (:func:`load_checkpoint`, :func:`perception.io.resolve_published`) both old
    files or both new ones.

    Raises:
        MalformedInputError: Not a readable face-CNN checkpoint; a record that is not a JSON object, or one
            that lies in another folder than the checkpoint (through a symbolic link).
    """
    path = Path(path)
    load_checkpoint(path)  # validates (through an unfinished set, as readers see it)
    record = path.with_suffix(".json")
    real, real_record = Path(os.path.realpath(path)), Path(os.path.realpath(record))
    # What a killed earlier update left: its committed set completed, its temporary files removed.
    remove_stale_temps(real.parent, [real.name, real_record.name])
    payload = torch.load(resolve_published(path), map_location="cpu", weights_only=True)
    new = json.loads(json.dumps(updates))  # plain types only, as weights_only loading needs
    payload["meta"].update(new)
    doc = _read_record(record)
    if doc is None:
        with publish_files(path) as (tmp,):
            with open(tmp, "wb") as fh:
                torch.save(payload, fh)
        return path
    if real_record.parent != real.parent:
        raise MalformedInputError(
            f"{path}: its record {record} lies in another folder (through a symbolic link), so the two "
            "cannot be replaced as one set"
        )
    doc.update(new)
    with publish_files(path, record) as (tmp, tmp_record):
        with open(tmp, "wb") as fh:
            torch.save(payload, fh)
        tmp_record.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    return path


def _read_record(record: Path) -> dict[str, Any] | None:
    """The JSON object of a checkpoint's record (read as readers see it), or None if there is none."""
    src = resolve_published(record)
    if not src.is_file():
        return None
    return read_json_object(src, what="record", max_bytes=_MAX_RECORD_BYTES, shown=record)
