"""What a game looks like: the twin's camera image with the person's skeleton drawn in, or MuJoCo's viewer."""

from __future__ import annotations

import os
from typing import Any

import mujoco
import numpy as np

from envs.errors import EnvError
from envs.game.senses import BONES
from seamless_sim.twin import Twin

__all__ = ["GameView", "person_in_world"]

_SKIN = np.array([0.95, 0.75, 0.55, 1.0], dtype=np.float32)
_BONE_RADIUS = 0.03  # [m]


def person_in_world(twin: Twin, seen: tuple[np.ndarray, np.ndarray] | None,
                    ) -> tuple[np.ndarray, list[tuple[int, int]]] | None:  # fmt: skip
    """A skeleton frame of the ``kinect`` camera in the robot (world) frame, and its tracked bones.

    Kinect camera space (x right, y up, z away from the camera) maps onto the MuJoCo camera frame (x right,
    y up, looking along -z).

    Args:
        twin: The twin whose ``kinect`` camera saw the frame.
        seen: (25, 3) joints [m] in Kinect camera space and (25,) tracked flags, or None.

    Returns:
        (25, 3) joint positions [m] and the (i, j) bones with both ends tracked; None for ``seen`` None.
    """
    if seen is None:
        return None
    xyz, tracked = seen
    d = twin.data
    cam = twin.model.camera("kinect").id
    R = d.cam_xmat[cam].reshape(3, 3)
    world = d.cam_xpos[cam] + (np.nan_to_num(xyz) * [1.0, 1.0, -1.0]) @ R.T
    return world, [(a, b) for a, b in BONES if tracked[a] and tracked[b]]


class GameView:
    """Renders one game: ``rgb_array`` frames of a camera, or MuJoCo's interactive viewer (``human``).

    Args:
        twin: The game's twin.
        camera: Camera of ``rgb_array`` frames (a camera of the scene).
        width: Frame width [px].
        height: Frame height [px].
    """

    def __init__(self, twin: Twin, camera: str, width: int, height: int) -> None:
        cameras = [twin.model.camera(i).name for i in range(twin.model.ncam)]
        if camera not in cameras:
            raise EnvError(f"unknown camera {camera!r}; valid: {', '.join(cameras)}")
        self.twin, self.camera = twin, camera
        self.width, self.height = int(width), int(height)
        self._viewer: Any = None

    def frame(self, person: tuple[np.ndarray, list[tuple[int, int]]] | None) -> np.ndarray:
        """An RGB frame (height, width, 3) with the person's skeleton (``person_in_world``) as capsules."""
        return self.twin.render(self.camera, width=self.width, height=self.height,
                                scene_callback=_drawer(person))  # fmt: skip

    def show(self) -> None:
        """MuJoCo's interactive viewer (needs a display), synced every call."""
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise RuntimeError("render_mode='human' needs a display (DISPLAY is not set); use 'rgb_array'")
        if self._viewer is None:
            import mujoco.viewer

            self._viewer = mujoco.viewer.launch_passive(self.twin.model, self.twin.data)
        self._viewer.sync()

    def close(self) -> None:
        """Close the viewer, if open."""
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None


def _drawer(person: tuple[np.ndarray, list[tuple[int, int]]] | None):
    """A scene callback drawing the bones of ``person`` as capsules, or None."""
    if person is None:
        return None
    world, bones = person

    def draw(scene: Any) -> None:
        for a, b in bones:
            if scene.ngeom >= scene.maxgeom:
                break
            g = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.zeros(9), _SKIN)
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, _BONE_RADIUS, world[a], world[b])
            scene.ngeom += 1

    return draw
