"""Model files (``seamless/``) and weights (``weights/``) of seamless-sim, installed as ``seamless_assets``."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

__all__ = ["path"]


def path(*parts: str) -> Path:
    """Filesystem path of a shipped file or folder, e.g. ``path("weights", "ik_left.pt")``.

    The files are package data of this package (the repository's ``assets/`` folder in a checkout, an
    editable install or a wheel alike), found through :mod:`importlib.resources`. MuJoCo resolves
    ``<include>`` and mesh paths on disk, so the package must be installed unzipped (pip always does).

    Raises:
        FileNotFoundError: The package is not on disk (imported from a zip archive).
    """
    root = files(__name__)
    if not isinstance(root, Path):
        raise FileNotFoundError(f"seamless_assets is not installed on disk ({root!r}); reinstall it with pip")
    return root.joinpath(*parts)
