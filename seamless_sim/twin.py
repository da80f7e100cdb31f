"""The digital twin: load the scene, command the joint servos, step, read state, render and record video."""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from seamless_sim import assets, gl, robot
from seamless_sim.errors import InvalidInputError, NotFoundError, SeamlessError
from perception.profiles import MIN_JERK_PEAK_SPEED, min_jerk

gl.select_backend()
import mujoco  # noqa: E402  (after the GL backend is chosen)

__all__ = ["SimulationError", "Twin", "VideoWriter", "min_jerk", "write_mp4"]

_LOG = logging.getLogger(__name__)
_LIMIT_TOL = 1e-9  # [rad] targets this close outside a limit count as on it


class SimulationError(SeamlessError):
    """The physics became unstable (non-finite state or MuJoCo's instability warning)."""


class Twin:
    """The Seamless robot in its scene, driven through its joint servos.

    The servos (``seamless_sim.servo``) run inside ``mj_step`` at the physics rate (1 kHz). The host sends joint
    targets at ``control_rate`` and ``step`` advances one control period per call, like the PC that sends angle
    commands to the robot's STM32 board.

    Args:
        scene: MJCF file to load; default ``assets/seamless/scene.xml``.
        control_rate: Host command rate in [Hz]; the physics rate must be a whole multiple of it.
        quantize_targets: Round targets to whole hall counts, as the STM32 receives them.
        timestep: Physics (and servo loop) period in [s] instead of the model's 1 ms, e.g. 0.002 for twice the
            speed: the servos are continuous-time PIDs, so their step responses barely change (README).

    Raises:
        NotFoundError: The scene file does not exist.
        InvalidInputError: ``control_rate`` does not divide the physics rate.
    """

    def __init__(self, scene: str | Path | None = None, *, control_rate: float = 100.0,
                 quantize_targets: bool = True, timestep: float | None = None) -> None:  # fmt: skip
        path = Path(scene) if scene is not None else assets.SCENE_XML
        if not path.is_file():
            raise NotFoundError("scene file", str(path))
        self.model = mujoco.MjModel.from_xml_path(str(path))
        if timestep is not None:
            if not (math.isfinite(timestep) and 0.0 < timestep <= 0.005):
                raise InvalidInputError(f"timestep must be in (0, 0.005] s, got {timestep}")
            self.model.opt.timestep = timestep
        self.data = mujoco.MjData(self.model)
        substeps = 1.0 / (control_rate * self.model.opt.timestep) if control_rate > 0 else 0.0
        if not math.isfinite(substeps) or substeps < 1 or abs(substeps - round(substeps)) > 1e-6:
            raise InvalidInputError(
                f"control_rate {control_rate} Hz must divide the physics rate {1 / self.model.opt.timestep:.0f} Hz"
            )
        self.n_substeps = int(round(substeps))
        self.control_rate = float(control_rate)
        self.quantize_targets = quantize_targets
        self.joint_names: tuple[str, ...] = robot.JOINT_NAMES
        m = self.model
        try:
            jid = [m.joint(n).id for n in self.joint_names]
            self._act = np.array([m.actuator(n).id for n in self.joint_names])
            self._site = {n: m.site(n).id for n in ("head", "left_hand", "right_hand")}
        except KeyError as exc:
            raise NotFoundError("robot element in scene", f"{path}: {exc}") from None
        self._index = {n: i for i, n in enumerate(self.joint_names)}
        self._qadr = m.jnt_qposadr[jid]
        self._dadr = m.jnt_dofadr[jid]
        self.lower = m.jnt_range[jid, 0].copy()
        self.upper = m.jnt_range[jid, 1].copy()
        self.resolution = np.array([robot.joint(n).spec.resolution for n in self.joint_names])
        # Setpoint rate limits of the servos (dcmotor slewmax, the controller's 4th parameter) in [rad/s].
        self.slew_limit = m.actuator_dynprm[self._act, 7].copy()
        if not (self.slew_limit > 0).all():
            raise InvalidInputError(f"{path}: every joint servo needs a positive setpoint rate limit")
        self._renderers: dict[tuple[int, int], Any] = {}
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self, keyframe: str = "home") -> None:
        """Reset physics to a keyframe (servo integrators and setpoint slews included)."""
        try:
            key = self.model.key(keyframe).id
        except KeyError:
            names = [self.model.key(i).name for i in range(self.model.nkey)]
            raise NotFoundError("keyframe", keyframe, names) from None
        mujoco.mj_resetDataKeyframe(self.model, self.data, key)
        mujoco.mj_forward(self.model, self.data)

    @property
    def time(self) -> float:
        """Simulation time in [s]."""
        return float(self.data.time)

    @property
    def dt(self) -> float:
        """Control period in [s]."""
        return self.n_substeps * float(self.model.opt.timestep)

    def get_state(self) -> np.ndarray:
        """Full physics state (positions, velocities, servo states, targets, time) as one array."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        out = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, out, spec)
        return out

    def set_state(self, state: np.ndarray) -> None:
        """Restore a state from ``get_state``."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.asarray(state, dtype=float)
        if state.shape != (mujoco.mj_stateSize(self.model, spec),):
            raise InvalidInputError(f"state has shape {state.shape}, expected ({mujoco.mj_stateSize(self.model, spec)},)")
        mujoco.mj_setState(self.model, self.data, state, spec)
        mujoco.mj_forward(self.model, self.data)

    # ---------------------------------------------------------------- targets
    def _names_to_index(self, names: Iterable[str]) -> np.ndarray:
        idx = []
        for n in names:
            if n not in self._index:
                raise NotFoundError("joint", n, self.joint_names)
            idx.append(self._index[n])
        return np.array(idx, dtype=int)

    def _check_values(self, idx: np.ndarray, values: np.ndarray, clip: bool) -> np.ndarray:
        bad = ~np.isfinite(values)
        if bad.any():
            k = int(np.argmax(bad))
            raise InvalidInputError(f"target for {self.joint_names[idx[k]]} is {values[k]}; targets must be finite")
        lo, hi = self.lower[idx], self.upper[idx]
        if clip:
            return np.clip(values, lo, hi)
        out = (values < lo - _LIMIT_TOL) | (values > hi + _LIMIT_TOL)
        if out.any():
            k = int(np.argmax(out))
            raise InvalidInputError(
                f"target {values[k]:.6g} rad for {self.joint_names[idx[k]]} is outside its limits "
                f"[{lo[k]:.6g}, {hi[k]:.6g}] rad"
            )
        return np.clip(values, lo, hi)

    def _parse(self, targets: Mapping[str, float] | Sequence[float] | np.ndarray | None,
               named: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        if targets is None and not named:
            raise InvalidInputError("no targets given")
        if isinstance(targets, Mapping):
            named = {**targets, **named}
            targets = None
        if targets is not None:
            if named:
                raise InvalidInputError("give targets either as one array or by name, not both")
            values = np.asarray(targets, dtype=float)
            if values.shape != (len(self.joint_names),):
                raise InvalidInputError(
                    f"target array has shape {values.shape}, expected ({len(self.joint_names)},) in the order "
                    f"{', '.join(self.joint_names)}"
                )
            return np.arange(len(self.joint_names)), values
        idx = self._names_to_index(named)
        return idx, np.array([named[self.joint_names[i]] for i in idx], dtype=float)

    def set_targets(self, targets: Mapping[str, float] | Sequence[float] | np.ndarray | None = None, /, *,
                    clip: bool = False, **named: float) -> None:  # fmt: skip
        """Set servo position targets.

        Args:
            targets: All 16 targets as an array in ``joint_names`` order, or a mapping name -> angle (others keep
                their targets). Angles in [rad].
            clip: Clip out-of-limit targets instead of raising.
            **named: Targets by joint name, e.g. ``left_q1=-0.5``.

        Raises:
            NotFoundError: A name is not a joint; the message lists the valid names.
            InvalidInputError: Wrong shape, a non-finite value, or a target outside the joint's limits.
                Nothing is changed when an error is raised.
        """
        idx, values = self._parse(targets, named)
        values = self._check_values(idx, values, clip)
        if self.quantize_targets:
            res = self.resolution[idx]
            values = np.clip(np.round(values / res) * res, self.lower[idx], self.upper[idx])
        self.data.ctrl[self._act[idx]] = values

    @property
    def targets(self) -> np.ndarray:
        """Current servo targets (16,) in [rad], ``joint_names`` order."""
        return self.data.ctrl[self._act].copy()

    def set_joint_positions(self, q: Mapping[str, float] | Sequence[float] | np.ndarray | None = None, /,
                            **named: float) -> None:  # fmt: skip
        """Teleport joints (zero velocity) and set their targets to match, so the servos hold the pose.

        Passive finger joints follow the gripper joint. Same arguments and errors as ``set_targets``.
        """
        idx, values = self._parse(q, named)
        values = self._check_values(idx, values, clip=False)
        self.data.qpos[self._qadr[idx]] = values
        self.data.qvel[self._dadr[idx]] = 0.0
        m = self.model
        for i in idx:
            name = self.joint_names[i]
            if name.endswith("_grip"):
                arm = name.split("_")[0]
                for f in ("finger2", "finger3"):
                    j = m.joint(f"{arm}_{f}").id
                    self.data.qpos[m.jnt_qposadr[j]] = self.data.qpos[self._qadr[i]]
                    self.data.qvel[m.jnt_dofadr[j]] = 0.0
        self.set_targets(dict(zip((self.joint_names[i] for i in idx), values)))
        # Servo slew states hold the effective setpoint: put them on the new targets, integrators to zero.
        self._reset_servo_states(idx)
        mujoco.mj_forward(self.model, self.data)

    def _reset_servo_states(self, idx: np.ndarray) -> None:
        """Put the servos of the given joints at rest on their targets, holding the pose against gravity.

        The slew state (the effective setpoint) goes to the target; the integral is preloaded with the gravity
        torque of the new pose (within its anti-windup clamp), as a settled servo would hold it.
        """
        m, d = self.model, self.data
        d.qvel[:] = np.where(np.isin(np.arange(m.nv), self._dadr[idx]), 0.0, d.qvel)
        mujoco.mj_forward(m, d)
        for i in idx:
            a = self._act[i]
            adr, num = m.actuator_actadr[a], m.actuator_actnum[a]
            if num >= 1:
                d.act[adr] = d.ctrl[a]  # slew state = effective setpoint
            if num >= 2:
                ki, imax = m.actuator_gainprm[a, 5], m.actuator_dynprm[a, 8]
                hold = d.qfrc_bias[self._dadr[i]] / ki if ki > 0 else 0.0
                d.act[adr + 1] = np.clip(hold, -imax, imax) if imax > 0 else hold

    # --------------------------------------------------------------- stepping
    def step(self, n: int = 1) -> None:
        """Advance ``n`` control periods.

        Raises:
            SimulationError: The state became non-finite or MuJoCo reported an instability.
        """
        if n < 0 or int(n) != n:
            raise InvalidInputError(f"n must be a non-negative integer, got {n}")
        warn_before = int(self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)
        mujoco.mj_step(self.model, self.data, nstep=int(n) * self.n_substeps)
        # mj_step leaves poses and contacts at the start of its last step; recompute them for the new state.
        mujoco.mj_forward(self.model, self.data)
        if int(self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number) > warn_before or not np.isfinite(
            self.data.qpos
        ).all():
            raise SimulationError(f"physics became unstable at t = {self.time:.3f} s")

    def move_to(self, targets: Mapping[str, float] | Sequence[float] | np.ndarray | None = None, /, *,
                duration: float, callback: Callable[[Twin], None] | None = None, **named: float) -> None:  # fmt: skip
        """Move to targets along a minimum-jerk path sent at the control rate, then return.

        Args:
            targets: As for ``set_targets``.
            duration: Time for the move in [s]; rounded up to whole control periods, and stretched where a joint
                would otherwise exceed its servo's setpoint rate limit (``slew_limit``).
            callback: Called as ``callback(twin)`` after every control period (e.g. to record frames).
            **named: Targets by joint name.
        """
        if not (math.isfinite(duration) and duration >= 0):
            raise InvalidInputError(f"duration must be a finite non-negative number, got {duration}")
        idx, goal = self._parse(targets, named)
        goal = self._check_values(idx, goal, clip=False)
        start = self.targets[idx]
        # A minimum-jerk move peaks at MIN_JERK_PEAK_SPEED x its mean speed: stretch it so that no joint's peak
        # exceeds its servo's setpoint rate limit, or the servo would lag behind the path.
        fastest = MIN_JERK_PEAK_SPEED * np.abs(goal - start) / self.slew_limit[idx]
        duration = max(duration, float(fastest.max(initial=0.0)))
        n = max(1, int(math.ceil(duration / self.dt - 1e-9)))
        names = [self.joint_names[i] for i in idx]
        for k in range(1, n + 1):
            s = min_jerk(k / n)
            self.set_targets(dict(zip(names, start + s * (goal - start))))
            self.step()
            if callback is not None:
                callback(self)

    # ---------------------------------------------------------------- reading
    def joint_positions(self, names: Sequence[str] | None = None, *, measured: bool = False) -> np.ndarray:
        """Joint angles in [rad], ``joint_names`` order or the given names.

        Args:
            names: Subset of joint names.
            measured: Return what the robot's hall sensors report (whole counts) instead of the true angle.
        """
        idx = np.arange(len(self.joint_names)) if names is None else self._names_to_index(names)
        q = self.data.qpos[self._qadr[idx]].copy()
        if measured:
            q = np.round(q / self.resolution[idx]) * self.resolution[idx]
        return q

    def joint_velocities(self, names: Sequence[str] | None = None) -> np.ndarray:
        """Joint speeds in [rad/s], ``joint_names`` order or the given names."""
        idx = np.arange(len(self.joint_names)) if names is None else self._names_to_index(names)
        return self.data.qvel[self._dadr[idx]].copy()

    def arm_positions(self, arm: str) -> np.ndarray:
        """The six joint angles (6,) of one arm in [rad], thesis convention."""
        return self.joint_positions(robot.arm_joint_names(arm))

    def site_id(self, site: str) -> int:
        """MuJoCo id of the site ``head``, ``left_hand`` or ``right_hand`` (its row of ``data.site_xpos``).

        Raises:
            NotFoundError: Another name (the message lists the valid ones).
        """
        if site not in self._site:
            raise NotFoundError("site", site, self._site)
        return self._site[site]

    def site_pose(self, site: str) -> np.ndarray:
        """Pose (4, 4) of ``head``, ``left_hand`` or ``right_hand`` in the robot (world) frame."""
        s = self.site_id(site)
        T = np.eye(4)
        T[:3, :3] = self.data.site_xmat[s].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[s]
        return T

    def hand_pose(self, arm: str) -> np.ndarray:
        """Hand-tip pose (4, 4) of one arm in the robot frame (``left_hand``/``right_hand`` site)."""
        if arm not in robot.ARMS:
            raise NotFoundError("arm", arm, robot.ARMS)
        return self.site_pose(f"{arm}_hand")

    def body_position(self, body: str) -> np.ndarray:
        """World position (3,) of a body, e.g. ``ball``, ``box_a``."""
        try:
            return self.data.xpos[self.model.body(body).id].copy()
        except KeyError:
            names = [self.model.body(i).name for i in range(self.model.nbody)]
            raise NotFoundError("body", body, names) from None

    def contacts(self) -> list[tuple[str, str, float]]:
        """Active contacts as (geom1, geom2, distance in [m])."""
        m, d = self.model, self.data
        return [(m.geom(c.geom1).name, m.geom(c.geom2).name, float(c.dist)) for c in d.contact[: d.ncon]]

    # -------------------------------------------------------------- rendering
    def render(self, camera: str = "front", *, width: int = 320, height: int = 240, shadows: bool = False,
               scene_callback: Callable[[mujoco.MjvScene], None] | None = None) -> np.ndarray:  # fmt: skip
        """Render an RGB frame offscreen (``MUJOCO_GL=egl``, or ``osmesa``).

        Args:
            camera: Camera name (``front``, ``kinect``, ``side``).
            width: Image width in [px].
            height: Image height in [px].
            shadows: Render shadows (about 10x slower in software rendering).
            scene_callback: Called as ``scene_callback(scene)`` after the scene is built, to add marker geoms.

        Returns:
            Array (height, width, 3) uint8.
        """
        try:
            cam = self.model.camera(camera).id
        except KeyError:
            names = [self.model.camera(i).name for i in range(self.model.ncam)]
            raise NotFoundError("camera", camera, names) from None
        renderer = self._renderers.get((width, height))
        if renderer is None:
            if not shadows:
                self.model.vis.quality.offsamples = 0  # anti-aliasing off: ~10x faster on llvmpipe
            renderer = mujoco.Renderer(self.model, height, width)
            self._renderers[(width, height)] = renderer
        renderer.update_scene(self.data, camera=cam)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = shadows
        if scene_callback is not None:
            scene_callback(renderer.scene)
        return renderer.render()

    def close(self) -> None:
        """Free the renderers' GL contexts."""
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()

    def __enter__(self) -> Twin:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class VideoWriter:
    """Write RGB frames to an H.264 ``.mp4`` (yuv420p, ffmpeg from imageio-ffmpeg; opens on the first frame).

    H.264 in yuv420p is what browsers, Jupyter and VS Code play (OpenCV's ``mp4v`` is not). Frames of odd
    width or height are padded by one edge row/column (yuv420p needs even sizes). The video is written to a
    temporary file next to ``path`` and renamed onto it by :meth:`close`, so ``path`` is never a partial video.

    Args:
        path: Output file; parent directories are created.
        fps: Frames per second.
    """

    def __init__(self, path: str | Path, fps: float) -> None:
        if not (math.isfinite(fps) and fps > 0):
            raise InvalidInputError(f"fps must be positive, got {fps}")
        self.path = Path(path)
        self.fps = float(fps)
        self.n_frames = 0
        self._writer: Any = None
        self._size: tuple[int, int] | None = None
        self._tmp = self.path.with_name(f".{self.path.stem}.partial{self.path.suffix or '.mp4'}")

    def write(self, frame: np.ndarray) -> None:
        """Append one (H, W, 3) uint8 RGB frame."""
        frame = np.asarray(frame)
        if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
            raise InvalidInputError(f"frame must be (H, W, 3) uint8, got {frame.shape} {frame.dtype}")
        h, w = frame.shape[:2]
        if self._writer is None:
            import imageio_ffmpeg

            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._writer = imageio_ffmpeg.write_frames(
                str(self._tmp), (w + w % 2, h + h % 2), fps=self.fps, codec="libx264", pix_fmt_in="rgb24",
                pix_fmt_out="yuv420p", macro_block_size=1, quality=None, ffmpeg_log_level="error",
                output_params=["-crf", "23", "-preset", "veryfast", "-movflags", "+faststart", "-f", "mp4"],
            )  # fmt: skip
            self._writer.send(None)  # start ffmpeg
            self._size = (w, h)
        elif (w, h) != self._size:
            raise InvalidInputError(f"frame size {(w, h)} differs from the video's {self._size}")
        if w % 2 or h % 2:
            frame = np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")
        self._writer.send(np.ascontiguousarray(frame))
        self.n_frames += 1

    def close(self) -> None:
        """Finish the file (and move it into place)."""
        if self._writer is not None:
            writer, self._writer = self._writer, None
            try:
                writer.close()
            except BaseException:
                self._tmp.unlink(missing_ok=True)
                raise
            self._tmp.replace(self.path)

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def write_mp4(frames: Iterable[np.ndarray], path: str | Path, fps: float) -> Path:
    """Write RGB frames to ``path`` and return it."""
    with VideoWriter(path, fps) as w:
        for f in frames:
            w.write(f)
    if w.n_frames == 0:
        raise InvalidInputError(f"no frames to write to {path}")
    return Path(path)
