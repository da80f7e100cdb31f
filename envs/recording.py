"""Record guessing-game episodes: an ``.mp4`` from a scene camera and a rerun ``.rrd`` replay.

The replay (rerun-sdk 0.41, written offline; ``rerun FILE`` opens it) holds, on the ``time`` timeline at 10 Hz:

* ``world/...``: every body of the scene as its MuJoCo geoms (boxes, capsules, cylinders, spheres), posed per
  frame, and the person's Kinect skeleton placed in front of the ``kinect`` camera;
* ``game/p_positive``, ``game/true_mood``, ``game/score_A``, ``game/score_B``, ``game/body_state``: what the robot
  perceived and the hidden truth, as time series;
* ``game/events``: the episode's text log (actions, the release, the outcome).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["SceneLogger", "record_episode"]


def _xyzw(q_wxyz: np.ndarray) -> list[float]:
    w, x, y, z = (float(v) for v in q_wxyz)
    return [x, y, z, w]


def _rgba(rgba: np.ndarray) -> list[int]:
    return [int(round(255 * float(c))) for c in rgba]


class SceneLogger:
    """Logs a MuJoCo model's bodies into a rerun recording: static geometry once, body poses per frame.

    Args:
        rec: A ``rerun.RecordingStream``.
        model: The ``mujoco.MjModel``.
        root: Entity path of the world.
        group: Geom group to draw (2 = our visual geoms; the floor plane is skipped).
    """

    def __init__(self, rec: Any, model: Any, root: str = "world", group: int = 2) -> None:
        import mujoco
        import rerun as rr

        self.rec, self.model, self.root = rec, model, root
        self._bodies: list[tuple[int, str]] = []
        by_body: dict[int, list[int]] = {}
        for g in range(model.ngeom):
            if model.geom_group[g] != group and model.geom_bodyid[g] != 0:
                if not (model.geom_group[g] == 0 and model.geom_contype[g]):  # scene props keep group 0
                    continue
            if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
                continue
            by_body.setdefault(int(model.geom_bodyid[g]), []).append(g)
        for b, geoms in by_body.items():
            path = f"{root}/{model.body(b).name or 'world'}"
            self._bodies.append((b, path))
            for g in geoms:
                self._log_geom(rr, mujoco, f"{path}/{model.geom(g).name or g}", g)

    def _log_geom(self, rr: Any, mujoco: Any, path: str, g: int) -> None:
        m = self.model
        size, pos, quat = m.geom_size[g], m.geom_pos[g], m.geom_quat[g]
        color = _rgba(m.geom_rgba[g])
        kind = m.geom_type[g]
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, quat)
        R = R.reshape(3, 3)
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            arch = rr.Boxes3D(half_sizes=[size], centers=[pos], quaternions=[_xyzw(quat)], colors=[color],
                              fill_mode="solid")  # fmt: skip
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            arch = rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], centers=[pos], colors=[color], fill_mode="solid")
        elif kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
            half = float(size[1])
            if kind == mujoco.mjtGeom.mjGEOM_CYLINDER and hasattr(rr, "Cylinders3D"):
                arch = rr.Cylinders3D(lengths=[2 * half], radii=[size[0]], centers=[pos], quaternions=[_xyzw(quat)],
                                      colors=[color], fill_mode="solid")  # fmt: skip
            else:  # rerun capsules start at their translation and extend along +z
                start = pos - R[:, 2] * half
                arch = rr.Capsules3D(lengths=[2 * half], radii=[size[0]], translations=[start],
                                     quaternions=[_xyzw(quat)], colors=[color], fill_mode="solid")  # fmt: skip
        else:
            return
        self.rec.log(path, arch, static=True)

    def log_poses(self, data: Any) -> None:
        """Log every body's pose (call after ``set_time``)."""
        import rerun as rr

        for b, path in self._bodies:
            self.rec.log(path, rr.Transform3D(translation=data.xpos[b], mat3x3=data.xmat[b].reshape(3, 3)))


class _EpisodeRecorder:
    """Called after every 100 ms tick of a GuessingGameEnv: logs the replay and/or renders video frames."""

    def __init__(self, env: Any, rrd_path: Path | None, video_path: Path | None, fps: float = 10.0) -> None:
        self.env = env
        self.rec = None
        self.video = None
        if rrd_path is not None:
            import rerun as rr

            self.rec = rr.RecordingStream("seamless_guessing_game")
            rrd_path.parent.mkdir(parents=True, exist_ok=True)
            self.rec.save(str(rrd_path))
            self.scene = SceneLogger(self.rec, env.twin.model)
            for name, color in (("p_positive", [30, 160, 60]), ("true_mood", [200, 60, 60]),
                                ("score_A", [220, 70, 50]), ("score_B", [50, 120, 220])):  # fmt: skip
                self.rec.log(f"game/{name}", rr.SeriesLines(colors=[color], names=[name]), static=True)
        if video_path is not None:
            from seamless_sim.twin import VideoWriter

            self.video = VideoWriter(video_path, fps=fps)

    def __call__(self, env: Any) -> None:
        t = float(env.twin.time - env._game_t0)
        if self.rec is not None:
            import rerun as rr

            rec = self.rec
            rec.set_time("time", duration=t)
            self.scene.log_poses(env.twin.data)
            rec.log("game/p_positive", rr.Scalars(env._p_positive))
            rec.log("game/true_mood", rr.Scalars(1.0 - env.person.mood))  # 1 = positive, as p_positive
            rec.log("game/score_A", rr.Scalars(env.scores["A"]))
            rec.log("game/score_B", rr.Scalars(env.scores["B"]))
            rec.log("game/body_state", rr.Scalars(env._body_state))
            pts = env.person_world_points()
            if pts is not None:
                world, bones = pts
                rec.log("world/person", rr.LineStrips3D([world[[a, b]] for a, b in bones], radii=0.02,
                                                        colors=[[240, 190, 140]]))  # fmt: skip
        if self.video is not None:
            self.video.write(env.render())

    def event(self, text: str) -> None:
        if self.rec is not None:
            import rerun as rr

            self.rec.log("game/events", rr.TextLog(text))

    def close(self) -> None:
        if self.video is not None:
            self.video.close()
        if self.rec is not None:
            self.rec.flush()
            self.rec.disconnect()


def record_episode(spec: Any, out_dir: Path, *, video: bool = True, rrd: bool = True, camera: str = "overview",
                   width: int = 480, height: int = 360) -> tuple[Any, list[Path]]:  # fmt: skip
    """Play one episode (``envs.rollout.EpisodeSpec``) and record it.

    Returns:
        The ``EpisodeResult`` (identical to ``run_episode(spec)``) and the files written:
        ``episode_<seed>.mp4`` and/or ``episode_<seed>.rrd`` in ``out_dir``.
    """
    import gymnasium as gym

    import envs  # noqa: F401
    from envs.rollout import run_episode

    out_dir = Path(out_dir)
    env = gym.make(spec.env_id, render_mode="rgb_array", camera=camera, width=width, height=height,
                   **spec.env_kwargs)  # fmt: skip
    u = env.unwrapped
    mp4 = out_dir / f"episode_{spec.seed}.mp4" if video else None
    rrd_path = out_dir / f"episode_{spec.seed}.rrd" if rrd else None
    recorder = _EpisodeRecorder(u, rrd_path, mp4)
    u.tick_callback = recorder
    last = {"hover": None}

    def on_step(e: Any) -> None:
        info = u._info()
        if u._released_at is not None and last["hover"] != "released":
            recorder.event(f"released at {u._released_at - u._game_t0:.1f} s; scores {info['scores']}")
            last["hover"] = "released"
        if info["outcome"] is not None:
            recorder.event(f"outcome {info['outcome']} (preferred {info['preferred_box']})")

    try:
        result = run_episode(spec, env=env, frame_callback=on_step)
    finally:
        recorder.close()
        env.close()
    return result, [p for p in (mp4, rrd_path) if p is not None]
