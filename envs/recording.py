"""Record guessing-game episodes: an ``.mp4`` from a scene camera and a rerun ``.rrd`` replay.

The replay (rerun-sdk 0.41, written offline; ``rerun FILE`` opens it) holds, on the ``time`` timeline at 10 Hz:

* ``world/...``: every body of the scene as its MuJoCo geoms, posed per frame (``seamless_sim.replay``), and
  the person's Kinect skeleton placed in front of the ``kinect`` camera (``world/person/{joints, bones,
  triangle, centroid}``, drawn by ``perception.view``: joints, bones, head-hands triangle and its centroid);
* ``joints/...``: joint angles and servo targets;
* ``game/p_positive``, ``game/true_mood``, ``game/score_A``, ``game/score_B``, ``game/body_state``: what the robot
  perceived and the hidden truth, as time series; ``game/state``: the body state as a lane of letters A..J;
* ``game/events``: the episode's text log (the release, the outcome).

The file carries its layout (:func:`game_blueprint`), with the panels of ``perception.view`` that apply.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from envs.episode import EpisodeResult, EpisodeSpec, make_env, run_episode
from envs.guessing_game_v0 import GuessingGameEnv
from perception.thesis import BODY_STATES
from perception.view import log_skeleton_frame
from seamless_sim import replay
from seamless_sim.twin import VideoWriter

__all__ = ["game_blueprint", "record_episode"]

_NO_DATA = "no data"  # the body state before the first decoded step (as perception's view names it)


def game_blueprint() -> Any:
    """The game replay's layout, in the style of ``perception.view.blueprint``.

    Left: the scene in 3D (robot, boxes, ball and the person's Kinect skeleton) over the game's event log.
    Right: the person alone (skeleton and head-hands triangle, as perception draws it), the body-state lane,
    the mood (filtered P(positive) and the true mood, 1 = positive), the box scores, and the joint angles.
    """
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin="world", name="robot, boxes, ball and the person"),
                rrb.TextLogView(origin="game/events", name="game events"),
                row_shares=[5, 1],
            ),
            rrb.Vertical(
                rrb.Spatial3DView(origin="world/person", name="person: skeleton and head-hands triangle"),
                rrb.StateTimelineView(origin="game/state", name="body state per 100 ms"),
                rrb.TimeSeriesView(
                    origin="game",
                    contents=["/game/p_positive", "/game/true_mood"],
                    name="mood: filtered P(positive), true mood (1 = positive)",
                    axis_y=rrb.ScalarAxis(range=(-0.05, 1.05)),
                ),
                rrb.TimeSeriesView(
                    origin="game", contents=["/game/score_A", "/game/score_B"], name="box scores (points)"
                ),
                rrb.TimeSeriesView(origin="joints", name="joint angles and servo targets [rad]"),
                row_shares=[3, 1, 2, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


class _EpisodeRecorder:
    """Called after every 100 ms tick of a GuessingGameEnv: samples the episode for the replay, renders video.

    The replay is written at the end (``close``) with ``seamless_sim.replay``'s column logging: the scene's
    geometry and body poses (``log_twin_trajectory``), joint angles and targets, and the game's series. It
    reads the env through its public surface only: ``twin``, ``snapshot()``, ``person_world_points()``,
    ``render()``.
    """

    def __init__(self, env: GuessingGameEnv, rrd_path: Path | None, video_path: Path | None,
                 fps: float = 10.0) -> None:  # fmt: skip
        self.env = env
        self.rrd_path = rrd_path
        self.video: VideoWriter | None = None
        self.samples: dict[str, list] = {k: [] for k in ("t", "qpos", "q", "targets", "p_positive", "true_mood",
                                                         "score_A", "score_B", "body_state", "person")}  # fmt: skip
        self.events: list[tuple[float, str]] = []
        if video_path is not None:
            self.video = VideoWriter(video_path, fps=fps)

    def now(self) -> float:
        return float(self.env.snapshot().game_time)

    def __call__(self, env: GuessingGameEnv) -> None:
        if self.rrd_path is not None:
            s = self.samples
            snap = env.snapshot()
            s["t"].append(float(snap.game_time))
            s["qpos"].append(env.twin.data.qpos.copy())
            s["q"].append(env.twin.joint_positions())
            s["targets"].append(env.twin.targets)
            s["p_positive"].append(snap.p_positive)
            s["true_mood"].append(1.0 - snap.true_mood)  # 1 = positive, like p_positive
            s["score_A"].append(snap.scores["A"])
            s["score_B"].append(snap.scores["B"])
            s["body_state"].append(snap.body_state)
            s["person"].append(env.person_world_points())
        if self.video is not None:
            self.video.write(env.render())

    def event(self, text: str) -> None:
        self.events.append((self.now(), text))

    def close(self) -> None:
        if self.video is not None:
            self.video.close()
        if self.rrd_path is None or not self.samples["t"]:
            return
        import rerun as rr  # optional: only when a replay is written

        s = self.samples
        t = np.asarray(s["t"])
        rec = replay.new_recording(self.rrd_path, blueprint=game_blueprint())
        try:
            replay.log_twin_trajectory(rec, self.env.twin.model, t, np.asarray(s["qpos"]), q=np.asarray(s["q"]),
                                       targets=np.asarray(s["targets"]))  # fmt: skip
            colours = {"p_positive": (30, 160, 60), "true_mood": (200, 60, 60), "score_A": (220, 70, 50),
                       "score_B": (50, 120, 220), "body_state": (120, 120, 120)}  # fmt: skip
            for key, colour in colours.items():
                replay.log_scalar_series(rec, f"game/{key}", t, np.asarray(s[key], dtype=float), color=colour)
            letters = [BODY_STATES[b] if 0 <= b < len(BODY_STATES) else _NO_DATA for b in s["body_state"]]
            rec.send_columns("game/state", indexes=[rr.TimeColumn("time", duration=t)],
                             columns=rr.StateChange.columns(state=letters))  # fmt: skip
            for tk, pts in zip(t, s["person"]):
                if pts is None:
                    continue
                world, bones = pts
                # The person as perception's view draws it: joints, bones, head-hands triangle and centroid.
                tracked = np.zeros(len(world), dtype=bool)
                tracked[[j for bone in bones for j in bone]] = True  # the joints of the tracked bones
                log_skeleton_frame(rec, float(tk), world, tracked, path="world/person")
            for tk, text in self.events:
                rec.set_time("time", duration=float(tk))
                rec.log("game/events", rr.TextLog(text))
        finally:
            replay.close_recording(rec)


def record_episode(spec: EpisodeSpec, out_dir: Path, *, video: bool = True, rrd: bool = True,
                   camera: str = "overview", width: int = 480,
                   height: int = 360) -> tuple[EpisodeResult, list[Path]]:  # fmt: skip
    """Play one episode and record it.

    Returns:
        The ``EpisodeResult`` (identical to ``run_episode(spec)``) and the files written:
        ``episode_<seed>.mp4`` and/or ``episode_<seed>.rrd`` in ``out_dir``.
    """
    out_dir = Path(out_dir)
    env = make_env(spec, render_mode="rgb_array", camera=camera, width=width, height=height)
    u = env.unwrapped
    mp4 = out_dir / f"episode_{spec.seed}.mp4" if video else None
    rrd_path = out_dir / f"episode_{spec.seed}.rrd" if rrd else None
    recorder = _EpisodeRecorder(u, rrd_path, mp4)
    u.tick_callback = recorder
    last = {"hover": None}

    def on_step(e: gym.Env) -> None:
        snap = u.snapshot()
        if snap.decision_time is not None and last["hover"] != "released":
            recorder.event(f"released at {snap.decision_time:.1f} s; scores {snap.scores}")
            last["hover"] = "released"
        if snap.outcome is not None:
            recorder.event(f"outcome {snap.outcome} (preferred {snap.preferred_box})")

    try:
        result = run_episode(spec, env=env, frame_callback=on_step)
    finally:
        recorder.close()
        env.close()
    return result, [p for p in (mp4, rrd_path) if p is not None]
