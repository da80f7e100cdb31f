"""Rerun replays (``.rrd``, written offline without a viewer) of the twin, gestures and evolution runs.

Generic parts, usable for any episode of the twin (the guessing game writes its replays with them):

* :func:`log_model_geometry`: the scene's geoms (boxes, capsules, cylinders, spheres) as static shapes under
  one entity per body, ``<root>/<body>/<geom>``, in the body's frame;
* :func:`log_twin_trajectory`: body poses over time (``Transform3D`` columns on ``<root>/<body>``, from
  MuJoCo's forward kinematics of recorded ``qpos``), plus joint angle / target series;
* :func:`log_joint_series`, :func:`log_point_track`, :func:`log_scalar_series`: time series;
* :class:`TwinRecorder`: a ``Twin`` callback (e.g. ``twin.move_to(..., callback=recorder)``) that samples
  the state every control period; :meth:`TwinRecorder.log` writes it.

Gesture parts: :func:`log_lma_triangle`, :func:`log_fitness_history`, :func:`write_gesture_replay` (laid
out by :func:`gesture_blueprint`). Reading: :func:`summarize_recording` (entities, rows, time ranges, the
layout's views), :func:`verify_recording` (``rerun rrd verify``), :func:`open_viewer` (spawns ``rerun FILE``
when a display exists).

Timelines: ``time`` (simulation time, a duration in seconds) and ``generation`` (a sequence). Frames: the
robot (world) frame, x forward, y left, z up, in metres (``ViewCoordinates.RIGHT_HAND_Z_UP``).
"""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from seamless_sim import robot
from seamless_sim.errors import InvalidInputError, NotFoundError, SeamlessError

if TYPE_CHECKING:  # MuJoCo and the GL backend load with the first replay written, not on import
    import mujoco

    from seamless_sim.twin import Twin

__all__ = [
    "APP_ID",
    "TwinRecorder",
    "log_fitness_history",
    "log_joint_series",
    "log_lma_triangle",
    "log_model_geometry",
    "log_point_track",
    "log_scalar_series",
    "log_twin_trajectory",
    "close_recording",
    "gesture_blueprint",
    "new_recording",
    "open_viewer",
    "rerun_cli",
    "summarize_recording",
    "verify_recording",
    "write_gesture_replay",
]

_LOG = logging.getLogger(__name__)
APP_ID = "seamless_sim"
_GEOM = {
    "plane": 0,
    "hfield": 1,
    "sphere": 2,
    "capsule": 3,
    "ellipsoid": 4,
    "cylinder": 5,
    "box": 6,
    "mesh": 7,
}
_VISUAL_GROUP = 2
_COLORS = {
    "left_hand": (40, 120, 230),
    "right_hand": (230, 90, 40),
    "head": (60, 170, 90),
    "lma": (240, 200, 40),
}


def _rr():
    import rerun as rr

    return rr


def new_recording(path: str | Path | None = None, *, recording_id: str | None = None,
                  blueprint: Any = None) -> Any:  # fmt: skip
    """A rerun ``RecordingStream`` (application ``seamless_sim``), saving to ``path`` when given.

    Nothing is spawned or served: the data goes to the file only. Finish with :func:`close_recording`.

    Args:
        path: The ``.rrd`` file to write, or None.
        recording_id: Rerun recording id (None: a random one).
        blueprint: A ``rerun.blueprint.Blueprint`` stored in the file as its default layout (the viewer opens
            the file with it), or None for the viewer's own heuristics.
    """
    rr = _rr()
    rec = rr.RecordingStream(APP_ID, recording_id=recording_id)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        rec.save(str(path), default_blueprint=blueprint)
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    return rec


def close_recording(rec: Any) -> None:
    """Flush a recording and close its file (the ``.rrd`` is complete, footer included, when this returns)."""
    rec.flush()
    rec.disconnect()


def _time_column(timeline: str, times: np.ndarray) -> Any:
    rr = _rr()
    return rr.TimeColumn(timeline, duration=np.asarray(times, dtype=float))


def _rgba(rgba: np.ndarray) -> list[int]:
    return [int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in rgba]


def _quat_xyzw(q_wxyz: np.ndarray) -> Any:
    rr = _rr()
    w, x, y, z = (float(v) for v in q_wxyz)
    return rr.Quaternion(xyzw=[x, y, z, w])


def _body_name(model: mujoco.MjModel, b: int) -> str:
    return model.body(b).name or f"body{b}"


def _robot_bodies(model: mujoco.MjModel) -> np.ndarray:
    trunk = model.body("trunk").id
    return model.body_rootid == trunk


def log_model_geometry(
    rec: Any, model: mujoco.MjModel, *, root: str = "world", robot_visual_only: bool = True, skip_planes: bool = True
) -> list[str]:
    """Log every geom of a MuJoCo model as a static shape in its body's frame.

    Args:
        rec: Recording stream.
        model: ``mujoco.MjModel``.
        root: Entity path prefix; bodies become ``<root>/<body>``.
        robot_visual_only: For the robot's bodies log only the visual geoms (group 2; the collision geoms
            duplicate them); other bodies (table, boxes, ball) log all their geoms.
        skip_planes: Leave out planes (the floor) and height fields.

    Returns:
        Entity paths of the geoms logged.
    """
    rr = _rr()
    is_robot = _robot_bodies(model)
    paths = []
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        if b == 0 and skip_planes:
            continue
        typ = int(model.geom_type[g])
        if skip_planes and typ in (_GEOM["plane"], _GEOM["hfield"]):
            continue
        if is_robot[b] and robot_visual_only and int(model.geom_group[g]) != _VISUAL_GROUP:
            continue
        size = model.geom_size[g]
        color = [_rgba(model.geom_rgba[g])]
        if typ == _GEOM["box"]:
            shape = rr.Boxes3D(half_sizes=[size], colors=color, fill_mode=rr.components.FillMode.Solid)
        elif typ == _GEOM["capsule"]:
            shape = rr.Capsules3D(
                lengths=[2 * size[1]], radii=[size[0]], translations=[[0.0, 0.0, -size[1]]], colors=color
            )
        elif typ == _GEOM["cylinder"]:
            shape = rr.Cylinders3D(
                lengths=[2 * size[1]], radii=[size[0]], colors=color, fill_mode=rr.components.FillMode.Solid
            )
        elif typ == _GEOM["sphere"]:
            shape = rr.Ellipsoids3D(
                half_sizes=[[size[0]] * 3], colors=color, fill_mode=rr.components.FillMode.Solid
            )
        elif typ == _GEOM["ellipsoid"]:
            shape = rr.Ellipsoids3D(half_sizes=[size], colors=color, fill_mode=rr.components.FillMode.Solid)
        else:
            _LOG.debug("replay: geom %s of type %d not drawn", model.geom(g).name, typ)
            continue
        path = f"{root}/{_body_name(model, b)}/{model.geom(g).name or f'geom{g}'}"
        rec.log(
            path,
            rr.Transform3D(translation=model.geom_pos[g], quaternion=_quat_xyzw(model.geom_quat[g])),
            static=True,
        )
        rec.log(path, shape, static=True)
        paths.append(path)
    return paths


def body_poses(model: mujoco.MjModel, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World poses of every body for each recorded ``qpos`` (MuJoCo forward kinematics).

    Args:
        model: ``mujoco.MjModel``.
        qpos: (T, nq).

    Returns:
        ``(xpos (T, nbody, 3), xmat (T, nbody, 3, 3))``.
    """
    import mujoco

    qpos = np.asarray(qpos, dtype=float)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise InvalidInputError(f"qpos must have shape (T, {model.nq}), got {qpos.shape}")
    data = mujoco.MjData(model)
    xpos = np.empty((len(qpos), model.nbody, 3))
    xmat = np.empty((len(qpos), model.nbody, 3, 3))
    for k, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        xpos[k] = data.xpos
        xmat[k] = data.xmat.reshape(-1, 3, 3)
    return xpos, xmat


def log_twin_trajectory(
    rec: Any,
    model: Any,
    times: np.ndarray,
    qpos: np.ndarray,
    *,
    root: str = "world",
    timeline: str = "time",
    geometry: bool = True,
    q: np.ndarray | None = None,
    targets: np.ndarray | None = None,
    joint_names: Sequence[str] = robot.JOINT_NAMES,
    joint_prefix: str = "joints",
) -> None:
    """Log a recorded episode of the twin: geometry (static), body poses and, optionally, joint series.

    Args:
        rec: Recording stream.
        model: ``mujoco.MjModel`` the ``qpos`` belong to.
        times: Sample times (T,) in [s].
        qpos: Full ``qpos`` per sample (T, nq).
        root: Entity path prefix of the 3D scene.
        timeline: Timeline name.
        geometry: Also log the static geometry (once per recording and root).
        q: Measured joint angles (T, J) in [rad] to plot, or None.
        targets: Servo targets (T, J) in [rad] to plot, or None.
        joint_names: Names of the J columns.
        joint_prefix: Entity prefix of the joint plots.
    """
    rr = _rr()
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or len(times) != len(qpos):
        raise InvalidInputError(f"times {np.shape(times)} and qpos {np.shape(qpos)} disagree")
    if geometry:
        log_model_geometry(rec, model, root=root)
    xpos, xmat = body_poses(model, qpos)
    tcol = _time_column(timeline, times)
    for b in range(1, model.nbody):
        path = f"{root}/{_body_name(model, b)}"
        if np.ptp(xpos[:, b], axis=0).max() < 1e-12 and np.ptp(xmat[:, b], axis=0).max() < 1e-12:
            rec.log(path, rr.Transform3D(translation=xpos[0, b], mat3x3=xmat[0, b]), static=True)
            continue
        rec.send_columns(
            path, indexes=[tcol], columns=rr.Transform3D.columns(translation=xpos[:, b], mat3x3=xmat[:, b])
        )
    if q is not None or targets is not None:
        log_joint_series(rec, joint_names, times, q, targets, prefix=joint_prefix, timeline=timeline)


def log_scalar_series(
    rec: Any,
    path: str,
    times: np.ndarray,
    values: np.ndarray,
    *,
    timeline: str = "time",
    name: str | None = None,
    color: Sequence[int] | None = None,
    sequence: bool = False,
) -> None:
    """One scalar plot: values (T,) at times (T,) (or generation numbers when ``sequence``)."""
    rr = _rr()
    values = np.asarray(values, dtype=float)
    ok = np.isfinite(values)
    if not ok.any():
        return
    t = np.asarray(times)[ok]
    idx = rr.TimeColumn(timeline, sequence=t.astype(np.int64)) if sequence else _time_column(timeline, t)
    rec.send_columns(path, indexes=[idx], columns=rr.Scalars.columns(scalars=values[ok]))
    style = {"names": name or path.rsplit("/", 1)[-1]}
    if color is not None:
        style["colors"] = [list(color)]
    rec.log(path, rr.SeriesLines(**style), static=True)


def log_joint_series(
    rec: Any,
    names: Sequence[str],
    times: np.ndarray,
    q: np.ndarray | None,
    targets: np.ndarray | None = None,
    *,
    prefix: str = "joints",
    timeline: str = "time",
) -> None:
    """Joint angle (and target) plots in [rad]: ``<prefix>/<joint>/measured`` and ``.../target``."""
    for arr, kind, color in ((q, "measured", (40, 120, 230)), (targets, "target", (230, 90, 40))):
        if arr is None:
            continue
        arr = np.asarray(arr, dtype=float)
        if arr.shape != (len(times), len(names)):
            raise InvalidInputError(
                f"{kind} joint series has shape {arr.shape}, expected ({len(times)}, {len(names)})"
            )
        for j, n in enumerate(names):
            log_scalar_series(
                rec,
                f"{prefix}/{n}/{kind}",
                times,
                arr[:, j],
                timeline=timeline,
                name=f"{n} {kind}",
                color=color,
            )


def log_point_track(
    rec: Any,
    path: str,
    times: np.ndarray,
    points: np.ndarray,
    *,
    timeline: str = "time",
    color: Sequence[int] = (255, 255, 255),
    radius: float = 0.015,
    trail: bool = True,
) -> None:
    """A moving point ``path`` (one per sample) and, with ``trail``, its whole path ``path/trail``."""
    rr = _rr()
    points = np.asarray(points, dtype=float)
    ok = np.isfinite(points).all(axis=1)
    rec.send_columns(
        path,
        indexes=[_time_column(timeline, np.asarray(times)[ok])],
        columns=rr.Points3D.columns(positions=points[ok]),
    )
    rec.log(path, rr.Points3D.from_fields(radii=[radius], colors=[list(color)]), static=True)
    if trail and ok.sum() > 1:
        rec.log(
            f"{path}/trail",
            rr.LineStrips3D([points[ok]], colors=[list(color)], radii=[radius / 4]),
            static=True,
        )


def log_lma_triangle(
    rec: Any,
    times: np.ndarray,
    head: np.ndarray,
    left_hand: np.ndarray,
    right_hand: np.ndarray,
    reference: Sequence[float],
    *,
    path: str = "world/lma",
    timeline: str = "time",
) -> None:
    """The LMA triangle head - left hand - right hand per sample, its centroid, and the reference point."""
    rr = _rr()
    head, lh, rh = (np.asarray(a, dtype=float) for a in (head, left_hand, right_hand))
    strips = [np.stack([h, a, b, h]) for h, a, b in zip(head, lh, rh, strict=True)]
    tcol = _time_column(timeline, times)
    rec.send_columns(f"{path}/triangle", indexes=[tcol], columns=rr.LineStrips3D.columns(strips=strips))
    rec.log(
        f"{path}/triangle",
        rr.LineStrips3D.from_fields(colors=[list(_COLORS["lma"])], radii=[0.004]),
        static=True,
    )
    rec.send_columns(
        f"{path}/centroid", indexes=[tcol], columns=rr.Points3D.columns(positions=(head + lh + rh) / 3.0)
    )
    rec.log(
        f"{path}/centroid", rr.Points3D.from_fields(colors=[list(_COLORS["lma"])], radii=[0.02]), static=True
    )
    rec.log(
        f"{path}/reference",
        rr.Points3D([list(reference)], colors=[[200, 200, 200]], radii=[0.02], labels=["SpineBase"]),
        static=True,
    )


def log_fitness_history(
    rec: Any,
    history: Sequence[Mapping[str, Any]],
    *,
    path: str = "fitness",
    stop_fitness: float | None = None,
) -> None:
    """Population fitness per generation (timeline ``generation``): mean, max and min, and the stop line."""
    if not history:
        return
    gen = np.array([h["generation"] for h in history], dtype=np.int64)
    for key, color in (("mean", (40, 120, 230)), ("max", (60, 170, 90)), ("min", (230, 90, 40))):
        log_scalar_series(
            rec,
            f"{path}/{key}",
            gen,
            np.array([h[key] for h in history], dtype=float),
            timeline="generation",
            sequence=True,
            color=color,
        )
    if stop_fitness is not None:
        log_scalar_series(
            rec,
            f"{path}/stop",
            gen,
            np.full(len(gen), float(stop_fitness)),
            timeline="generation",
            sequence=True,
            color=(150, 150, 150),
        )


class TwinRecorder:
    """Samples a ``Twin`` every call: time, full ``qpos``, joint angles, targets, head and hand sites.

    Use as a callback (``twin.move_to(..., callback=recorder)``) or call ``recorder(twin)`` after each step;
    :meth:`log` writes everything with :func:`log_twin_trajectory` and :func:`log_point_track`.

    Args:
        every: Keep one sample in ``every`` calls.
    """

    def __init__(self, every: int = 1) -> None:
        if every < 1:
            raise InvalidInputError("every must be >= 1")
        self.every = int(every)
        self._n = 0
        self.model: mujoco.MjModel | None = None
        self.t: list[float] = []
        self.qpos: list[np.ndarray] = []
        self.q: list[np.ndarray] = []
        self.targets: list[np.ndarray] = []
        self.sites: dict[str, list[np.ndarray]] = {"head": [], "left_hand": [], "right_hand": []}

    def __call__(self, twin: Twin) -> None:
        """Record one sample (every ``every``-th call)."""
        k = self._n
        self._n += 1
        if k % self.every:
            return
        if self.model is None:
            self.model = twin.model
        elif self.model is not twin.model:
            raise InvalidInputError("TwinRecorder: samples from two different twins")
        self.t.append(twin.time)
        self.qpos.append(twin.data.qpos.copy())
        self.q.append(twin.joint_positions())
        self.targets.append(twin.targets)
        for s, lst in self.sites.items():
            lst.append(twin.site_pose(s)[:3, 3].copy())

    def __len__(self) -> int:
        return len(self.t)

    def log(
        self,
        rec: Any,
        *,
        root: str = "world",
        timeline: str = "time",
        joints: bool = True,
        tracks: bool = True,
    ) -> None:
        """Write the samples (geometry, body poses, joint series, hand and head tracks)."""
        if not self.t:
            raise SeamlessError("TwinRecorder: nothing recorded")
        t = np.array(self.t)
        log_twin_trajectory(
            rec,
            self.model,
            t,
            np.array(self.qpos),
            root=root,
            timeline=timeline,
            q=np.array(self.q) if joints else None,
            targets=np.array(self.targets) if joints else None,
        )
        if tracks:
            for s, lst in self.sites.items():
                log_point_track(
                    rec, f"{root}/tracks/{s}", t, np.array(lst), timeline=timeline, color=_COLORS[s]
                )


def gesture_blueprint(*, fitness: bool = False) -> Any:
    """The gesture replay's layout: the robot, tracks and LMA triangle in 3D left; its series right.

    Right, top to bottom: joint angles and servo targets, the per-step LMA features, the eye channel, the
    population fitness per generation (``fitness=True``; it plots on the ``generation`` timeline), and the
    genes and measured features as text.
    """
    import rerun.blueprint as rrb

    plots: list[Any] = [
        rrb.TimeSeriesView(origin="joints", name="joint angles and servo targets [rad]"),
        rrb.TimeSeriesView(
            origin="lma", name="LMA per 100 ms step: dy, l2 [m], speed [m/s], direction change [rad]"
        ),
        rrb.TimeSeriesView(origin="eyes", name="eye channel (gaze side, gaze up, radius)"),
    ]
    if fitness:
        plots.append(
            rrb.TimeSeriesView(origin="fitness", name="fitness per generation (timeline: generation)")
        )
    plots.append(rrb.TextDocumentView(origin="gesture", name="genes and measured features"))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="robot, hand and head tracks, LMA triangle"),
            rrb.Vertical(*plots, row_shares=[2, 2, 1, 2, 2] if fitness else [2, 2, 1, 2]),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def write_gesture_replay(
    result: Any,
    path: str | Path,
    *,
    history: Sequence[Mapping[str, Any]] | None = None,
    stop_fitness: float | None = None,
    title: str | None = None,
    every: int = 2,
    extra_text: str = "",
) -> Path:
    """Write a gesture's execution (and optionally the run's fitness history) as an ``.rrd``.

    Contents: the robot and scene in 3D (``world/<body>``), the hand and head tracks (``world/tracks``), the
    LMA triangle with its centroid and SpineBase (``world/lma``), joint angles and targets
    (``joints/<joint>/measured|target``), the eye channel (``eyes/*``), the per-step LMA features
    (``lma/dy``, ``lma/l2``, ``lma/speed``, ``lma/direction_change``) on the ``time`` timeline, the fitness
    history (``fitness/mean|max|min``) on the ``generation`` timeline, and a text summary (``gesture``), laid
    out by :func:`gesture_blueprint`.

    Args:
        result: A ``seamless_sim.gestures.GestureResult``.
        path: Output file.
        history: Evolution history entries (with ``generation``, ``mean``, ``max``, ``min``).
        stop_fitness: Drawn as a line in the fitness plot.
        title: Heading of the text summary.
        every: Keep every ``every``-th control step (2 = 50 Hz at the default 100 Hz).
        extra_text: Markdown appended to the summary.

    Returns:
        The path.
    """
    import mujoco

    from seamless_sim import assets, gestures

    rr = _rr()
    path = Path(path)
    rec = new_recording(path, blueprint=gesture_blueprint(fitness=bool(history)))
    plan = result.plan
    sl = slice(None, None, max(1, int(every)))
    t = result.t[sl]
    model = mujoco.MjModel.from_xml_path(str(assets.SCENE_XML))
    if model.nq != result.qpos.shape[1]:
        raise InvalidInputError(f"result qpos has {result.qpos.shape[1]} entries; the scene has {model.nq}")
    log_twin_trajectory(rec, model, t, result.qpos[sl], q=result.q[sl], targets=result.targets[sl])
    for s in ("head", "left_hand", "right_hand"):
        log_point_track(rec, f"world/tracks/{s}", t, result.points[s][sl], color=_COLORS[s])
    log_lma_triangle(
        rec,
        t,
        result.points["head"][sl],
        result.points["left_hand"][sl],
        result.points["right_hand"][sl],
        robot.SPINE_BASE,
    )
    for k, name in enumerate(("gaze_side", "gaze_up", "radius")):
        log_scalar_series(rec, f"eyes/{name}", plan.t[sl], plan.eyes[sl, k])
    lt = np.asarray(result.lma.t) + 0.05  # step centres
    for name in ("dy", "l2", "speed", "direction_change"):
        log_scalar_series(rec, f"lma/{name}", lt, np.asarray(getattr(result.lma, name)))
    if history:
        log_fitness_history(rec, history, stop_fitness=stop_fitness)
    f = result.features
    genes = gestures.genome_to_dict(plan.genome)
    lines = [f"# {title or f'{plan.mood} gesture'}", "", "| gene | value |", "| --- | ---: |"]
    lines += [f"| {k} | {v:.4f} |" for k, v in genes.items()]
    lines += ["", "| measured | value |", "| --- | ---: |"]
    lines += [f"| {k} | {getattr(f, k):.4f} |" for k in ("dx", "dy", "dz", "l2", "speed", "direction_change")]
    lines += ["", f"Repairs: {'; '.join(plan.repairs) or 'none'}", "", extra_text]
    rec.log("gesture", rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN), static=True)
    close_recording(rec)
    return path


# ------------------------------------------------------------------------------------------- reading
def summarize_recording(path: str | Path) -> dict[str, Any]:
    """What an ``.rrd`` holds: per entity the rows, timelines and time ranges.

    Returns:
        ``{"path", "application_id", "recording_id", "entities": {path: {"rows", "static_rows",
        "timelines": {name: [min, max]}}}, "views": [{"kind", "name", "origin", "contents"}]}``
        (durations in [s], sequences as integers; ``views``: the stored default layout's views, with their
        entity queries, sorted by kind, origin and name; empty when the file has no blueprint).

    Raises:
        NotFoundError: No such file.
        InvalidInputError: The file cannot be read as a recording.
    """
    from rerun.chunk import RrdReader

    path = Path(path)
    if not path.is_file():
        raise NotFoundError("recording", str(path))
    try:
        reader = RrdReader(path)
        stores = reader.recordings()
        if not stores:
            raise InvalidInputError(f"{path}: no recording inside")
        entities: dict[str, dict[str, Any]] = {}
        for chunk in reader.stream(store=stores[0]):
            e = entities.setdefault(chunk.entity_path, {"rows": 0, "static_rows": 0, "timelines": {}})
            if chunk.is_static:
                e["static_rows"] += chunk.num_rows
                continue
            e["rows"] += chunk.num_rows
            batch = chunk.to_record_batch()
            for name in chunk.timeline_names:
                col = batch.column(name).to_numpy(zero_copy_only=False)
                if col.dtype.kind == "m":
                    col = col.astype("timedelta64[ns]").astype(np.int64) / 1e9
                lo, hi = float(np.min(col)), float(np.max(col))
                old = e["timelines"].get(name)
                e["timelines"][name] = [lo, hi] if old is None else [min(old[0], lo), max(old[1], hi)]
        views = _blueprint_views(reader)
    except (OSError, ValueError, RuntimeError) as exc:
        raise InvalidInputError(f"{path}: cannot read the recording ({exc})") from None
    return {
        "path": str(path),
        "application_id": stores[0].application_id,
        "recording_id": stores[0].recording_id,
        "entities": dict(sorted(entities.items())),
        "views": views,
    }


def _blueprint_views(reader: Any) -> list[dict[str, Any]]:
    """The views of the first blueprint store of an ``RrdReader`` (kind, name, origin, contents), sorted."""
    stores = reader.blueprints()
    if not stores:
        return []
    fields = {"kind": "ViewBlueprint:class_identifier", "name": "ViewBlueprint:display_name",
              "origin": "ViewBlueprint:space_origin"}  # fmt: skip
    query = "ViewContents:query"
    views: dict[str, dict[str, Any]] = {}
    contents: dict[str, list[str]] = {}
    for chunk in reader.stream(store=stores[0]):
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if query in names:
            cells = [c for c in batch.column(names.index(query)).to_pylist() if c]
            if cells:
                contents[chunk.entity_path.rsplit("/", 1)[0]] = list(cells[-1])
        if fields["kind"] not in names:
            continue
        for key, column in fields.items():
            if column in names:
                cells = [c for c in batch.column(names.index(column)).to_pylist() if c]
                if cells:  # the last logged value of a component (a list cell of one string)
                    value = cells[-1]
                    value = value[0] if isinstance(value, list) else value
                    views.setdefault(chunk.entity_path, {})[key] = value
    out = [{"kind": v.get("kind", ""), "name": v.get("name", ""), "origin": v.get("origin", ""),
            "contents": contents.get(path, [])} for path, v in views.items()]  # fmt: skip
    return sorted(out, key=lambda v: (v["kind"], v["origin"], v["name"]))


def rerun_cli() -> str | None:
    """Path of the ``rerun`` command (next to this Python, or on PATH), or None."""
    here = Path(sys.executable).parent / "rerun"
    if here.is_file():
        return str(here)
    return shutil.which("rerun")


def verify_recording(path: str | Path) -> tuple[bool, str]:
    """Run ``rerun rrd verify FILE``.

    Returns:
        ``(ok, output)``.

    Raises:
        NotFoundError: The ``rerun`` command is not installed.
    """
    cli = rerun_cli()
    if cli is None:
        raise NotFoundError("program", "rerun (rerun-sdk's command line)")
    proc = subprocess.run([cli, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=300)
    return proc.returncode == 0, (proc.stdout + proc.stderr).strip()


def has_display() -> bool:
    """A graphical display is available (``DISPLAY`` or ``WAYLAND_DISPLAY`` set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_viewer(path: str | Path) -> bool:
    """Spawn the rerun viewer on a file when a display exists; returns whether it was spawned."""
    cli = rerun_cli()
    if cli is None or not has_display():
        return False
    subprocess.Popen(
        [cli, str(path)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    return True
