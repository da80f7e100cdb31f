"""Render the README picture of the twin (docs/seamless.png): the robot waving, from the front camera."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from seamless_sim.twin import Twin

POSE = {"right_q2": -1.9, "right_q4": 1.2, "right_q3": -0.3, "left_q2": -0.35, "left_q4": -1.3, "left_grip": 0.5,
        "neck_yaw": -0.25, "neck_roll": 0.1}  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "seamless.png")
    parser.add_argument("--width", type=int, default=960)
    parser.add_argument("--height", type=int, default=540)
    args = parser.parse_args()
    import cv2

    twin = Twin()
    twin.set_joint_positions(POSE)
    twin.step(100)
    views = [twin.render(cam, width=args.width // 2, height=args.height, shadows=True) for cam in ("front", "side")]
    img = np.concatenate(views, axis=1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
