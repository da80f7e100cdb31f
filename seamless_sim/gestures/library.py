"""Gesture library files: one mood's gestures as JSON."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from perception import io as safe_io
from seamless_sim.errors import InvalidInputError, NotFoundError
from seamless_sim.gestures.genome import MOODS, check_genome, check_mood, genome_from_dict, genome_to_dict

__all__ = ["load_library", "save_library"]

_LIBRARY_FORMAT = "seamless-gestures"
_LIBRARY_VERSION = 1


def save_library(
    path: str | Path,
    mood: str,
    gestures: Sequence[Mapping[str, Any]],
    *,
    meta: Mapping[str, Any] | None = None,
) -> Path:
    """Write a mood's gesture library as JSON (atomically).

    Args:
        path: Output file.
        mood: The mood of every gesture.
        gestures: One dict per gesture with at least ``genome`` (``{name: value}`` or a list of 10); other
            keys (fitness, ratings, features, segments, repairs) are kept as given.
        meta: Extra top-level information (configuration, run details).

    Returns:
        The path.
    """
    check_mood(mood)
    items = []
    for i, gest in enumerate(gestures):
        if "genome" not in gest:
            raise InvalidInputError(f"gesture {i} has no 'genome'")
        gen = gest["genome"]
        g = genome_from_dict(gen) if isinstance(gen, Mapping) else check_genome(gen)
        items.append({**gest, "genome": genome_to_dict(g)})
    doc = {"format": _LIBRARY_FORMAT, "version": _LIBRARY_VERSION, "mood": mood, **dict(meta or {})}
    doc["gestures"] = items
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return safe_io.write_text(path, json.dumps(doc, indent=1) + "\n")


def load_library(path: str | Path) -> tuple[str, list[dict[str, Any]]]:
    """Read a gesture library written by :func:`save_library`.

    Returns:
        ``(mood, gestures)``; each gesture dict has its ``genome`` as an array (10,).

    Raises:
        NotFoundError: The file does not exist.
        InvalidInputError: Not a gesture library, or a malformed entry (the message names it).
    """
    path = Path(path)
    if not path.is_file():
        raise NotFoundError("gesture library", str(path))
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{path}: not JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(doc, dict) or doc.get("format") != _LIBRARY_FORMAT:
        raise InvalidInputError(f"{path}: not a gesture library (format must be {_LIBRARY_FORMAT!r})")
    mood = doc.get("mood")
    if mood not in MOODS:
        raise InvalidInputError(f"{path}: mood {mood!r} is not one of {', '.join(MOODS)}")
    out = []
    for i, gest in enumerate(doc.get("gestures", [])):
        try:
            g = genome_from_dict(gest["genome"])
        except (KeyError, TypeError, InvalidInputError) as exc:
            raise InvalidInputError(f"{path}: gesture {i}: bad genome ({exc})") from None
        out.append({**gest, "genome": g})
    return mood, out
