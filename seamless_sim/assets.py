"""Where the generated model files live, and how to (re)write or check them."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import seamless_assets
from perception.io import write_text

__all__ = ["ASSET_DIR", "REPO_ROOT", "SCENE_XML", "ROBOT_XML", "ROBOT_URDF", "WEIGHTS_DIR", "check", "generate", "write"]

# The checkout's root (README, experiments); meaningful only when running from a clone, not from a wheel.
REPO_ROOT = Path(__file__).resolve().parents[1]
# Package data of ``seamless_assets`` (the repository's assets/ folder), wherever the package is installed.
ASSET_DIR = seamless_assets.path("seamless")
WEIGHTS_DIR = seamless_assets.path("weights")
ROBOT_XML = ASSET_DIR / "seamless.xml"
SCENE_XML = ASSET_DIR / "scene.xml"
ROBOT_URDF = ASSET_DIR / "seamless.urdf"


def _generators() -> dict[Path, Callable[[], str]]:
    from seamless_sim import model, tuning  # MuJoCo: only when the files are (re)generated

    return {ROBOT_XML: tuning.tuned_robot_mjcf, SCENE_XML: model.scene_mjcf, ROBOT_URDF: model.urdf}


def generate() -> dict[Path, str]:
    """Text of every generated model file, keyed by its path."""
    return {path: gen() for path, gen in _generators().items()}


def write(directory: Path | None = None) -> list[Path]:
    """Write the generated files (into ``directory`` instead of ``assets/seamless`` if given).

    Returns:
        The paths written.
    """
    out = []
    for path, text in generate().items():
        target = path if directory is None else Path(directory) / path.name
        target.parent.mkdir(parents=True, exist_ok=True)
        write_text(target, text)
        out.append(target)
    return out


def check() -> list[Path]:
    """Committed files that differ from what the generator writes (empty when all are current)."""
    stale = []
    for path, text in generate().items():
        if not path.exists() or path.read_text() != text:
            stale.append(path)
    return stale
