"""The labelled real-motion corpus index (clip ids, labels, splits): reading it and finding its files."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from perception.errors import MalformedInputError
from perception.io import read_json_object

__all__ = ["SPLITS", "CorpusClip", "read_corpus"]

SPLITS: tuple[str, ...] = ("train", "validation", "test")
_MOODS = ("positive", "negative", "neutral")
_MAX_BYTES = 4 << 20


@dataclass(frozen=True)
class CorpusClip:
    """One indexed clip.

    Attributes:
        id: Clip id (the file stem).
        source: Dataset key (its licence is in the index's ``licences``).
        style: Acted style (happy, sad, angry, normal, ...).
        mood: ``positive``, ``negative`` or ``neutral``.
        core: One of the four core styles (happy, sad, angry, normal).
        content: Motion type (the group held out together).
        actor: Actor id, or None where the source names none.
        split: ``train``, ``validation`` or ``test``.
    """

    id: str
    source: str
    style: str
    mood: str
    core: bool
    content: str
    actor: str | None
    split: str

    def path(self, root: str | Path, suffix: str = ".bvh") -> Path:
        """The clip's file under the folder ``root`` that holds the source's files."""
        return Path(root) / f"{self.id}{suffix}"


def read_corpus(path: str | Path) -> tuple[list[CorpusClip], dict]:
    """Read a corpus index JSON: ``(clips, index)`` (the whole index for its licences and splits).

    Raises:
        MalformedInputError: Missing/non-regular/oversized file, not JSON, or a clip with a bad field (named).
    """
    p = Path(path)
    d = read_json_object(p, what="corpus index", max_bytes=_MAX_BYTES)
    if not isinstance(d.get("clips"), list):
        raise MalformedInputError(f"{p}: no 'clips' list")
    clips = []
    for i, c in enumerate(d["clips"]):
        try:
            clip = CorpusClip(
                id=str(c["id"]), source=str(c["source"]), style=str(c["style"]), mood=str(c["mood"]),
                core=bool(c["core"]), content=str(c["content"]),
                actor=None if c["actor"] is None else str(c["actor"]), split=str(c["split"]),
            )  # fmt: skip
        except (KeyError, TypeError) as exc:
            raise MalformedInputError(f"{p}: clips[{i}]: missing field {exc}") from None
        if clip.split not in SPLITS:
            raise MalformedInputError(f"{p}: clips[{i}] ({clip.id}): split {clip.split!r} not in {SPLITS}")
        if clip.mood not in _MOODS:
            raise MalformedInputError(f"{p}: clips[{i}] ({clip.id}): mood {clip.mood!r} not in {_MOODS}")
        clips.append(clip)
    return clips, d
