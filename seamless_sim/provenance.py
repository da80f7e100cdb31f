"""Provenance of experiment results: which code produced them.

Experiments store :func:`source_state` next to their numbers so that every committed figure can be traced to
a commit (and to the files that were modified when it ran).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

__all__ = ["REPO", "SOURCE_PATHS", "relative_to_repo", "source_state"]

REPO = Path(__file__).resolve().parent.parent
SOURCE_PATHS = ("perception", "envs", "seamless_sim", "experiments", "assets")  # code and data of a run


def relative_to_repo(path: str | Path, repo: Path = REPO) -> str:
    """``path`` relative to the repository root where it lies inside it (keeps committed results portable)."""
    p = Path(path).resolve()
    return str(p.relative_to(repo)) if p.is_relative_to(repo) else str(p)


def source_state(repo: Path = REPO, paths: tuple[str, ...] = SOURCE_PATHS) -> dict:
    """The code a run used: the git commit and the modified files under ``paths``.

    Outside a git checkout (e.g. a ``git archive`` export) the commit comes from ``$SEAMLESS_SOURCE_COMMIT``
    and ``modified`` is None.

    Returns:
        ``{"commit": str | None, "modified": list[str] | None}`` (plus ``"checkout": False`` outside git).
    """
    try:
        commit = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True, text=True,
                                check=True, timeout=10).stdout.strip()  # fmt: skip
        status = subprocess.run(["git", "-C", str(repo), "status", "--porcelain", "--", *paths],
                                capture_output=True, text=True, check=True, timeout=10).stdout  # fmt: skip
        return {"commit": commit, "modified": [line[3:] for line in status.splitlines()]}
    except (OSError, subprocess.SubprocessError):
        return {"commit": os.environ.get("SEAMLESS_SOURCE_COMMIT"), "modified": None, "checkout": False}
