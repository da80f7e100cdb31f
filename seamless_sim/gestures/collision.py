"""Kinematic collision checks of robot poses in the scene, and parking the ball out of the gestures' way."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from seamless_sim import assets, robot
from seamless_sim.errors import NotFoundError
from seamless_sim.gestures._joints import GRIP, N_JOINTS

__all__ = ["CollisionChecker", "park_ball", "robot_geom_mask"]


class CollisionChecker:
    """Kinematic collision check of robot poses in the scene (robot vs robot, robot vs table/boxes/ball).

    Uses its own copy of the scene model, with every collision geom's margin set to ``margin`` so that MuJoCo
    reports pairs closer than that; the twin's physics model is not touched. The floor is ignored (the arms
    cannot reach it and the pedestal stands on it). The ball is parked in box A, as in
    :func:`perform_gesture`.

    Args:
        margin: Clearance in [m].
        scene: Scene MJCF; default ``assets/seamless/scene.xml``.
    """

    def __init__(self, margin: float = 0.01, scene: str | Path | None = None) -> None:
        path = Path(scene) if scene is not None else assets.SCENE_XML
        if not path.is_file():
            raise NotFoundError("scene file", str(path))
        self._mj = mujoco
        self.model = mujoco.MjModel.from_xml_path(str(path))
        self.data = mujoco.MjData(self.model)
        self.margin = float(margin)
        m = self.model
        self.robot_geom = robot_geom_mask(m)
        collides = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        m.geom_margin[collides] = self.margin
        m.geom_gap[:] = 0.0
        self._ignore = np.zeros(m.ngeom, dtype=bool)
        try:
            self._ignore[m.geom("floor").id] = True
        except KeyError:
            pass
        mujoco.mj_resetDataKeyframe(m, self.data, m.key("home").id)
        park_ball(m, self.data)
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in robot.JOINT_NAMES])
        fingers = ("finger2", "finger3")
        self._fingers = {
            arm: [m.jnt_qposadr[m.joint(f"{arm}_{f}").id] for f in fingers] for arm in robot.ARMS
        }

    def _set(self, q: np.ndarray) -> None:
        d = self.data
        d.qpos[self._qadr] = q
        for k, arm in enumerate(robot.ARMS):
            d.qpos[self._fingers[arm]] = q[GRIP[k]]

    def contacts(self, q: np.ndarray) -> list[tuple[str, str, float]]:
        """Robot contacts closer than the margin at one pose.

        Args:
            q: Joint angles (16,) in ``robot.JOINT_NAMES`` order [rad].

        Returns:
            ``[(geom1, geom2, distance [m]), ...]`` for pairs with at least one robot geom.
        """
        m, d = self.model, self.data
        self._set(np.asarray(q, dtype=float))
        self._mj.mj_kinematics(m, d)
        self._mj.mj_collision(m, d)
        out = []
        for c in d.contact[: d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if self._ignore[g1] or self._ignore[g2] or not (self.robot_geom[g1] or self.robot_geom[g2]):
                continue
            out.append((m.geom(g1).name, m.geom(g2).name, float(c.dist)))
        return out

    def first_collision(self, qs: np.ndarray) -> tuple[int, tuple[str, str, float]] | None:
        """First pose of a batch (n, 16) with a contact: ``(index, (geom1, geom2, distance))``, or None."""
        for i, q in enumerate(np.asarray(qs, dtype=float).reshape(-1, N_JOINTS)):
            hit = self.contacts(q)
            if hit:
                return i, min(hit, key=lambda h: h[2])
        return None


def robot_geom_mask(model: mujoco.MjModel) -> np.ndarray:
    """Boolean mask (ngeom,) of the robot's collision geoms (bodies under ``trunk``)."""
    trunk = model.body("trunk").id
    collides = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    return (model.body_rootid[model.geom_bodyid] == trunk) & collides


_BALL_PARK = np.array([0.45, 0.40, 0.745, 1.0, 0.0, 0.0, 0.0])  # in box A (choice): out of the gesture space


def park_ball(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Put the ball (if the scene has one) at rest inside box A, out of the gestures' way."""
    try:
        j = model.joint("ball").id
    except KeyError:
        return
    adr, dof = model.jnt_qposadr[j], model.jnt_dofadr[j]
    data.qpos[adr : adr + 7] = _BALL_PARK
    data.qvel[dof : dof + 6] = 0.0
    mujoco.mj_forward(model, data)
