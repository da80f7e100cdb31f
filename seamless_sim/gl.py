"""Pick the headless OpenGL backend before MuJoCo is imported: EGL, falling back to OSMesa."""

from __future__ import annotations

import ctypes.util
import os

__all__ = ["select_backend"]


def select_backend() -> str:
    """Set ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM``) unless the user already chose.

    MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported, so this runs from
    ``seamless_sim/__init__.py``. EGL (Mesa llvmpipe works without a GPU) comes first; OSMesa is used only when
    no EGL library exists and ``libOSMesa`` does (with ``MUJOCO_GL=osmesa`` but no library,
    even ``import mujoco`` fails, so it is never chosen blindly).

    Returns:
        The backend in effect.
    """
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    if not chosen:
        if ctypes.util.find_library("EGL"):
            chosen = "egl"
        elif ctypes.util.find_library("OSMesa"):
            chosen = "osmesa"
        else:
            chosen = "egl"  # let rendering fail with MuJoCo's own message; simulation works regardless
        os.environ["MUJOCO_GL"] = chosen
    if chosen in ("egl", "osmesa"):
        os.environ.setdefault("PYOPENGL_PLATFORM", chosen)
    return chosen
