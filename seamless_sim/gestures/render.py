"""Pictures of gestures: a clip of the executed gesture, the key poses side by side."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from seamless_sim.gestures.collision import park_ball
from seamless_sim.gestures.perform import EyeAnimator, GestureResult, perform_gesture
from seamless_sim.gestures.plan import GesturePlan
from seamless_sim.gestures.style import MOOD_STYLES
from seamless_sim.twin import Twin, VideoWriter

__all__ = ["render_gesture", "render_segments"]


def render_gesture(
    plan: GesturePlan,
    path: str | Path,
    *,
    camera: str = "front",
    width: int = 480,
    height: int = 360,
    fps: float = 25.0,
    twin: Twin | None = None,
) -> GestureResult:
    """Execute a plan and write it as an ``.mp4`` clip.

    Args:
        plan: From :func:`plan_gesture`.
        path: Output file.
        camera: Camera name (``front``, ``kinect``, ``side``).
        width: Frame width in [px].
        height: Frame height in [px].
        fps: Clip frame rate (a divisor of the control rate is used).
        twin: Twin to reuse.

    Returns:
        The measured result (the same as :func:`perform_gesture`'s).
    """
    own = twin is None
    if own:
        twin = Twin(control_rate=plan.config.control_rate)
    every = max(1, int(round(plan.config.control_rate / fps)))
    writer = VideoWriter(path, fps=plan.config.control_rate / every)
    try:
        twin.reset("home")
        park_ball(twin.model, twin.data)
        writer.write(twin.render(camera, width=width, height=height))

        def frame(tw: Twin, k: int) -> None:
            if k % every == 0:
                writer.write(tw.render(camera, width=width, height=height))

        result = perform_gesture(plan, twin, frame_callback=frame)
    finally:
        writer.close()
        if own:
            twin.close()
    return result


def render_segments(
    plan: GesturePlan,
    path: str | Path | None = None,
    *,
    camera: str = "front",
    width: int = 240,
    height: int = 240,
    twin: Twin | None = None,
) -> np.ndarray:
    """Render the key poses m1, m2, m3 side by side (like thesis Tables 4-1..4-3).

    Args:
        plan: The plan.
        path: PNG file to write (None: only return the image).
        camera: Camera name.
        width: Width of one pose in [px].
        height: Height in [px].
        twin: Twin to reuse.

    Returns:
        RGB image (height, 3 width, 3) uint8.
    """
    own = twin is None
    if own:
        twin = Twin(control_rate=plan.config.control_rate)
    style = MOOD_STYLES[plan.mood]
    eyes = EyeAnimator(twin.model)
    frames = []
    try:
        key_phases = 2.0 * math.pi * np.arange(3) / 3.0
        for k in range(3):
            twin.reset("home")
            park_ball(twin.model, twin.data)
            twin.set_joint_positions(plan.key_poses[k])
            eyes.apply(style.eyes(key_phases[k]), style.eye_rgba)
            frames.append(twin.render(camera, width=width, height=height))
    finally:
        eyes.restore()
        if own:
            twin.close()
    img = np.concatenate(frames, axis=1)
    if path is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        Path(path).parent.mkdir(parents=True, exist_ok=True)
        plt.imsave(str(path), img)
    return img
