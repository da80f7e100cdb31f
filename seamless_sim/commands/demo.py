"""``seamless-sim servo-demo``: a scripted servo episode of the twin; writes a video and prints tracking errors."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

HELP = "scripted servo motions of the twin (wave, nod, reach): write servo_demo.mp4, print tracking errors"

# Scripted motion (target poses by name, duration [s]): wave hello, nod, then reach over box A and back.
_SCRIPT: tuple[tuple[str, dict[str, float], float], ...] = (
    ("raise right arm", {"right_q2": -1.9, "right_q4": 1.2, "neck_yaw": -0.3}, 1.2),
    ("wave", {"right_q3": -0.5}, 0.4),
    ("wave", {"right_q3": 0.3}, 0.4),
    ("wave", {"right_q3": -0.5}, 0.4),
    ("wave", {"right_q3": 0.0}, 0.4),
    ("nod", {"neck_roll": 0.35, "neck_yaw": 0.0}, 0.5),
    ("nod", {"neck_roll": -0.1}, 0.5),
    ("lower right arm", {"right_q2": 0.0, "right_q4": 0.0, "neck_roll": 0.0}, 1.2),
    # The table is in front of the hanging hands: lift the left arm out to the side before reaching forward.
    ("lift left arm sideways", {"left_q2": -1.0, "left_q4": -1.4, "left_grip": 0.6}, 1.0),
    ("reach over box A", {"left_q1": -0.9, "left_q2": -0.25, "left_q4": -1.2, "left_q6": -0.5,
                          "neck_roll": 0.25, "neck_yaw": 0.35}, 1.2),  # fmt: skip
    ("back to the side", {"left_q1": 0.0, "left_q2": -1.0, "left_q4": -1.4, "left_q6": 0.0, "neck_roll": 0.0,
                          "neck_yaw": 0.0}, 1.2),  # fmt: skip
    ("home", {"left_q2": 0.0, "left_q4": 0.0, "left_grip": 0.0}, 1.0),
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    parser.add_argument("--out", type=Path, default=Path("out/servo_demo"), help="output directory")
    parser.add_argument("--camera", default="front", help="camera for the video (front, kinect, side)")
    parser.add_argument("--width", type=int, default=480)
    parser.add_argument("--height", type=int, default=360)
    parser.add_argument("--fps", type=int, default=25)
    parser.add_argument("--no-video", action="store_true", help="skip rendering (simulation only)")


def run(args: argparse.Namespace) -> int:
    """Run the scripted episode."""
    import numpy as np

    from perception.io import prepare_output_dir, write_text
    from seamless_sim.errors import InvalidInputError
    from seamless_sim.twin import Twin, VideoWriter

    for name in ("fps", "width", "height"):
        if getattr(args, name) < 1:
            raise InvalidInputError(f"--{name} must be >= 1, got {getattr(args, name)}")
    out: Path = prepare_output_dir(args.out)
    twin = Twin(control_rate=100.0)
    every = max(1, round(twin.control_rate / args.fps))
    video = None if args.no_video else VideoWriter(out / "servo_demo.mp4", fps=twin.control_rate / every)
    errors: list[np.ndarray] = []
    tick = [0]

    def record(t: Twin) -> None:
        errors.append(t.targets - t.joint_positions())
        if video is not None and tick[0] % every == 0:
            video.write(t.render(args.camera, width=args.width, height=args.height))
        tick[0] += 1

    for label, pose, duration in _SCRIPT:
        print(f"  {twin.time:5.2f} s  {label}")
        twin.move_to(pose, duration=duration, callback=record)
    for _ in range(50):  # settle
        twin.step()
        record(twin)
    if video is not None:
        video.close()
    err = np.abs(np.array(errors))
    names = twin.joint_names
    moved = [i for i, n in enumerate(names) if err[:, i].max() > 1e-6]
    summary = {
        "duration_s": twin.time,
        "tracking_error_rms_deg": {names[i]: math.degrees(float(np.sqrt(np.mean(err[:, i] ** 2)))) for i in moved},
        "tracking_error_max_deg": {names[i]: math.degrees(float(err[:, i].max())) for i in moved},
        "final_error_deg": {names[i]: math.degrees(float(err[-1, i])) for i in moved},
        "video": None if video is None else str(out / "servo_demo.mp4"),
        "frames": 0 if video is None else video.n_frames,
    }
    write_text(out / "servo_demo.json", json.dumps(summary, indent=2) + "\n")
    print(f"simulated {twin.time:.2f} s; servo tracking error while following the min-jerk targets:")
    print(f"  {'joint':<10} {'rms [deg]':>10} {'max [deg]':>10} {'final [deg]':>12}")
    for i in moved:
        n = names[i]
        print(
            f"  {n:<10} {summary['tracking_error_rms_deg'][n]:>10.3f} {summary['tracking_error_max_deg'][n]:>10.3f} "
            f"{summary['final_error_deg'][n]:>12.4f}"
        )
    if video is not None:
        print(f"wrote {out / 'servo_demo.mp4'} ({video.n_frames} frames) and {out / 'servo_demo.json'}")
    twin.close()
    return 0
