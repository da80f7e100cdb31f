"""Named robot motions: IK hover poses over the boxes, the ball hand-over, wave, nod, safe paths to home.

The table stands in front of the hanging hands (``seamless_sim.model``), so the left arm passes a side
waypoint (lifted sideways, elbow bent) on its way between home and the space above the table instead of
swinging through the table edge. The voice commands (``seamless_sim.voice``) and the guessing game
(``envs``) are built from these.

The hover poses at the default clearance ship precomputed (``hover_poses.json`` of the model files), so that
making a game env needs neither torch nor the IK network; ``python -m seamless_sim.motions --check`` recomputes
them and ``--write`` rewrites the file.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import sys
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from seamless_sim import assets, ik, kinematics, model, robot
from seamless_sim.twin import Twin

__all__ = [
    "HOVER_CLEARANCE",
    "HOVER_POSES_JSON",
    "SIDE_WAYPOINT",
    "go_home",
    "go_to",
    "grip_ball",
    "gripped_state",
    "hand_rotations",
    "hover_poses",
    "nod",
    "wave",
]

Callback = Callable[[Twin], None] | None

HOVER_CLEARANCE = 0.09  # [m] ball bottom above the box rim while hovering (choice)
# Left arm lifted sideways with the elbow bent: clear of the table both from home and from above the table.
SIDE_WAYPOINT = {"left_q1": -0.3, "left_q2": -1.4, "left_q3": 0.0, "left_q4": -0.8, "left_q5": 0.0, "left_q6": 0.0}
_TABLE_EDGE_X = model.TABLE_CENTER[0] - model.TABLE_HALF[0]
# The hover poses at HOVER_CLEARANCE, solved once by NN-IK and shipped with the model files.
HOVER_POSES_JSON = assets.ASSET_DIR / "hover_poses.json"
_POSE_KEYS = ("start", "A", "B")


def hand_rotations(tilts_deg: np.ndarray, n_azimuth: int = 9, n_roll: int = 12) -> np.ndarray:
    """Candidate hand orientations (K, 3, 3) in the robot frame.

    The hand axis points ``tilt`` below the horizon, towards an azimuth within +-80 deg of forward, with
    ``n_roll`` turns about the hand axis each.
    """
    out = []
    for tilt in np.radians(np.asarray(tilts_deg, dtype=float)):
        for az in np.radians(np.linspace(-80.0, 80.0, n_azimuth)):
            x = np.array([np.cos(tilt) * np.cos(az), np.cos(tilt) * np.sin(az), -np.sin(tilt)])
            ref = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
            y0 = np.cross(ref, x)
            y0 /= np.linalg.norm(y0)
            z0 = np.cross(x, y0)
            for roll in np.linspace(0.0, 2.0 * np.pi, n_roll, endpoint=False):
                y = np.cos(roll) * y0 + np.sin(roll) * z0
                out.append(np.column_stack([x, y, np.cross(x, y)]))
    return np.array(out)


def hover_poses(hover_clearance: float = HOVER_CLEARANCE) -> dict[str, np.ndarray]:
    """Joint targets (16,) that hold the gripped ball over box A, box B and between them ("start").

    Solved by NN-IK (full pose). The hand points as steeply down as the joint limits allow (straight down in
    front of the chest is beyond the wrist's +-70 deg), so that the ball falls out when the fingers open;
    among the reachable candidates the one closest to the start pose is taken, so that the hand moves between
    the boxes with little joint motion. The head looks down at the boxes.

    Args:
        hover_clearance: Height of the ball's bottom above the box rims [m].

    Returns:
        ``{"start", "A", "B"}`` -> targets in ``robot.JOINT_NAMES`` order (gripper closed).

    Raises:
        RuntimeError: No reachable pose holds the ball over a box (the scene layout changed).
    """
    return _hover_poses(float(hover_clearance))


@functools.cache
def _hover_poses(hover_clearance: float) -> dict[str, np.ndarray]:
    shipped = _shipped_hover_poses(hover_clearance)
    return shipped if shipped is not None else _solve_hover_poses(hover_clearance)


def _hover_inputs(hover_clearance: float) -> dict:
    """Everything the solved poses depend on: a shipped file is used only when all of it matches."""
    weights = assets.WEIGHTS_DIR / "ik_left.pt"
    return {
        "hover_clearance": hover_clearance,
        "ik_weights_sha256": hashlib.sha256(weights.read_bytes()).hexdigest() if weights.is_file() else None,
        "boxes": {k: [float(x) for x in v] for k, v in sorted(model.BOXES.items())},
        "table_top": float(model.TABLE_TOP),
        "box_height": float(model.BOX_HEIGHT),
        "ball_radius": float(model.BALL_RADIUS),
        "grasp_offset": float(model.GRASP_OFFSET),
        "joint_names": list(robot.JOINT_NAMES),
    }


def _shipped_hover_poses(hover_clearance: float, path: Path | None = None) -> dict[str, np.ndarray] | None:
    """The poses of ``hover_poses.json`` if it was solved for these inputs, else None (then they are solved)."""
    path = HOVER_POSES_JSON if path is None else Path(path)
    if hover_clearance != HOVER_CLEARANCE or not path.is_file():
        return None
    try:
        doc = json.loads(path.read_text())
        if doc.get("inputs") != _hover_inputs(hover_clearance):
            return None
        poses = {k: np.array(doc["poses"][k], dtype=float) for k in _POSE_KEYS}
    except (ValueError, KeyError, TypeError, AttributeError):
        return None
    if any(q.shape != (len(robot.JOINT_NAMES),) or not np.isfinite(q).all() for q in poses.values()):
        return None
    for q in poses.values():
        q.setflags(write=False)
    return poses


def _hover_poses_document(hover_clearance: float = HOVER_CLEARANCE) -> str:
    poses = _solve_hover_poses(hover_clearance)
    doc = {
        "about": "Hover poses of seamless_sim.motions (joint targets in joint_names order), solved by NN-IK; "
        "rewrite with `python -m seamless_sim.motions --write`.",
        "inputs": _hover_inputs(hover_clearance),
        "poses": {k: [float(x) for x in poses[k]] for k in _POSE_KEYS},
    }
    return json.dumps(doc, indent=1) + "\n"


def _solve_hover_poses(hover_clearance: float) -> dict[str, np.ndarray]:
    base = np.linalg.inv(robot.transform_base_to_robot("left"))
    names = robot.JOINT_NAMES
    centres = {b: np.array(model.BOXES[f"box_{b.lower()}"]) for b in ("A", "B")}
    centres["start"] = (centres["A"] + centres["B"]) / 2.0
    z_ball = model.TABLE_TOP + model.BOX_HEIGHT + hover_clearance + model.BALL_RADIUS
    poses: dict[str, np.ndarray] = {}
    start_q: np.ndarray | None = None
    tilts = np.array([90.0, 80.0, 70.0, 60.0, 50.0, 40.0])
    R = hand_rotations(tilts)  # (tilt, azimuth, roll) flattened, steepest first
    tilt_of = np.repeat(tilts, len(R) // len(tilts))
    for key in _POSE_KEYS:
        ball = np.array([*centres[key], z_ball])
        tip = ball + R[:, :, 0] * model.GRASP_OFFSET  # the ball sits GRASP_OFFSET behind the tip
        seed = None if start_q is None else np.broadcast_to(start_q, (len(R), 6))
        # Hundreds of candidate orientations, of which a few suffice: few restarts each.
        res = ik.solve("left", tip @ base[:3, :3].T + base[:3, 3], base[:3, :3] @ R, q_seed=seed, max_starts=3)
        ok = np.asarray(res.reached)
        best = None
        if ok.any():
            steepest = tilt_of[ok].max()
            pick = ok & (tilt_of == steepest)
            q = np.asarray(res.q)[pick]
            cost = np.abs(q).sum(axis=1) if start_q is None else np.abs(q - start_q).sum(axis=1)
            best = q[int(np.argmin(cost))]
        if best is None:
            raise RuntimeError(f"no IK solution holds the ball over {key}: check the scene layout")
        if key == "start":
            start_q = best
        target = np.zeros(len(names))
        for n, v in zip(robot.arm_joint_names("left"), best):
            target[names.index(n)] = v
        target[names.index("left_grip")] = robot.GRIP_RANGE[1]
        target[names.index("neck_roll")] = 0.3  # look down at the boxes
        target[names.index("neck_yaw")] = 0.35
        target.setflags(write=False)
        poses[key] = target
    return poses


def grip_ball(twin: Twin, callback: Callback = None) -> np.ndarray:
    """"Take this": open the left hand, the person holds the ball against the palm, the fingers close on it.

    Args:
        twin: The twin, left hand anywhere clear of obstacles (the ball is put into it).
        callback: Called as ``callback(twin)`` after every control period.

    Returns:
        The physics state after the grasp (``Twin.get_state``).
    """
    twin.move_to(left_grip=0.0, duration=0.3, callback=callback)
    twin.set_targets(left_grip=robot.GRIP_RANGE[1])
    m, d = twin.model, twin.data
    ball_q = m.jnt_qposadr[m.joint("ball").id]
    ball_v = m.jnt_dofadr[m.joint("ball").id]
    for k in range(80):  # 0.5 s held by the person while the fingers close, then 0.3 s to settle in the grip
        if k < 50:
            T = twin.hand_pose("left")
            d.qpos[ball_q : ball_q + 3] = T[:3, 3] - T[:3, 0] * model.GRASP_OFFSET
            d.qpos[ball_q + 3 : ball_q + 7] = [1.0, 0.0, 0.0, 0.0]
            d.qvel[ball_v : ball_v + 6] = 0.0
        twin.step()
        if callback is not None:
            callback(twin)
    return twin.get_state()


def gripped_state(hover_clearance: float = HOVER_CLEARANCE, timestep: float | None = None) -> np.ndarray:
    """Physics state of the scene with the ball gripped at the "start" hover pose (computed on a fresh twin).

    Args:
        hover_clearance: As for ``hover_poses``.
        timestep: Physics timestep of the twin the state is for (``Twin(timestep=...)``); None: the model's.
    """
    return _gripped_state(float(hover_clearance), None if timestep is None else float(timestep))


@functools.cache
def _gripped_state(hover_clearance: float, timestep: float | None) -> np.ndarray:
    twin = Twin(control_rate=100.0, timestep=timestep)
    pose = hover_poses(hover_clearance)["start"].copy()
    pose[twin.joint_names.index("left_grip")] = 0.0  # the hand waits open for the ball
    twin.set_joint_positions(pose)
    state = grip_ball(twin)
    twin.close()
    state.setflags(write=False)
    return state


def _left_hand_above_table(q_left: np.ndarray) -> bool:
    return bool(kinematics.fk_robot("left", q_left)[0, 3] > _TABLE_EDGE_X - 0.05)


def go_to(twin: Twin, pose: np.ndarray | Mapping[str, float], *, callback: Callback = None,
          duration: float = 1.0) -> None:  # fmt: skip
    """Move to ``pose`` (16 targets, or a mapping name -> angle for some joints).

    The left arm passes ``SIDE_WAYPOINT`` when it moves between the space above the table and anywhere else,
    so that it never sweeps through the table edge.
    """
    targets = twin.targets.copy()
    if isinstance(pose, Mapping):
        for name, v in pose.items():
            targets[twin.joint_names.index(name)] = v
    else:
        targets = np.asarray(pose, dtype=float).copy()
    names = twin.joint_names
    goal_left = np.array([targets[names.index(n)] for n in robot.arm_joint_names("left")])
    if _left_hand_above_table(goal_left) != _left_hand_above_table(twin.arm_positions("left")):
        twin.move_to(SIDE_WAYPOINT, duration=duration, callback=callback)
    twin.move_to(targets, duration=duration, callback=callback)


def go_home(twin: Twin, *, callback: Callback = None) -> None:
    """"Set home": every joint to zero (the ``home`` keyframe), via the side waypoint from above the table."""
    go_to(twin, np.zeros(len(twin.joint_names)), callback=callback)


def wave(twin: Twin, *, callback: Callback = None, times: int = 2) -> None:
    """"Bye bye": raise the right arm sideways, wave the forearm ``times`` times, lower the arm."""
    twin.move_to(right_q2=-1.9, right_q4=1.2, neck_yaw=-0.3, duration=1.2, callback=callback)
    for _ in range(times):
        twin.move_to(right_q3=-0.5, duration=0.4, callback=callback)
        twin.move_to(right_q3=0.3, duration=0.4, callback=callback)
    twin.move_to(right_q2=0.0, right_q3=0.0, right_q4=0.0, neck_yaw=0.0, duration=1.2, callback=callback)


def nod(twin: Twin, *, callback: Callback = None) -> None:
    """"Hello" (standby): a nod towards the person."""
    twin.move_to(neck_roll=0.3, neck_yaw=0.0, duration=0.5, callback=callback)
    twin.move_to(neck_roll=0.0, duration=0.5, callback=callback)


def main(argv: list[str] | None = None) -> int:
    """``python -m seamless_sim.motions [--write | --check]``: rewrite or verify the shipped hover poses."""
    parser = argparse.ArgumentParser(prog="python -m seamless_sim.motions", description=main.__doc__,
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)  # fmt: skip
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="solve the poses and write the file (the default)")
    mode.add_argument("--check", action="store_true", help="exit 1 unless the file matches a fresh solution")
    parser.add_argument("--atol", type=float, default=1e-4, help="--check: joint tolerance [rad]")
    parser.add_argument("--out", type=Path, default=HOVER_POSES_JSON, help="the file to write or check")
    args = parser.parse_args(argv)
    if args.check:
        shipped = _shipped_hover_poses(HOVER_CLEARANCE, args.out)
        if shipped is None:
            print(f"stale: {args.out} was solved for other inputs (run `python -m seamless_sim.motions`)",
                  file=sys.stderr)  # fmt: skip
            return 1
        solved = _solve_hover_poses(HOVER_CLEARANCE)
        err = max(float(np.abs(shipped[k] - solved[k]).max()) for k in _POSE_KEYS)
        if err > args.atol:
            print(f"stale: {args.out} differs from a fresh IK solution by {err:.2g} rad", file=sys.stderr)
            return 1
        print(f"{args.out} is up to date (largest difference {err:.2g} rad)")
        return 0
    from perception.io import write_text

    write_text(args.out, _hover_poses_document())
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
