"""``seamless-sim info``: model summary, joint table, limits and servo data."""

from __future__ import annotations

import argparse
import json
import math

HELP = "print the robot model summary: joints, limits, drives and servo figures"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON instead of a table")


def joint_table() -> list[dict[str, object]]:
    """One row per actuated joint with its limits and drive figures."""
    from seamless_sim import robot

    rows = []
    for j in robot.JOINTS:
        d = j.spec
        rows.append(
            {
                "joint": j.name,
                "lower_deg": round(math.degrees(j.lower), 2),
                "upper_deg": round(math.degrees(j.upper), 2),
                "motor": d.motor,
                "gear": d.gear,
                "torque_limit_nm": d.torque_limit,
                "speed_limit_rad_s": round(d.speed_limit, 3),
                "resolution_deg": round(math.degrees(d.resolution), 4),
                "armature_kg_m2": round(d.armature, 5),
                "source": d.source,
            }
        )
    return rows


def run(args: argparse.Namespace) -> int:
    """Print the summary."""
    rows = joint_table()
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    from seamless_sim import robot

    print("Seamless robot twin: 2-DOF neck, two 6-DOF arms, 3-finger grippers")
    print(
        f"arm length {robot.UPPER_ARM_LENGTH + robot.LOWER_ARM_LENGTH + robot.HAND_LENGTH:.3f} m "
        f"(upper {robot.UPPER_ARM_LENGTH}, lower {robot.LOWER_ARM_LENGTH}, hand {robot.HAND_LENGTH}); "
        f"shoulder offset {robot.SHOULDER_OFFSET} m, shoulder line {robot.SHOULDER_HEIGHT} m above the floor"
    )
    header = f"{'joint':<11} {'lower':>8} {'upper':>8} {'torque':>7} {'speed':>7} {'resol.':>8}  drive"
    print(header)
    print(f"{'':<11} {'[deg]':>8} {'[deg]':>8} {'[Nm]':>7} {'[rad/s]':>7} {'[deg]':>8}")
    for r in rows:
        print(
            f"{r['joint']:<11} {r['lower_deg']:>8.1f} {r['upper_deg']:>8.1f} {r['torque_limit_nm']:>7.2f} "
            f"{r['speed_limit_rad_s']:>7.2f} {r['resolution_deg']:>8.4f}  {r['motor']} + {r['gear']}"
        )
    return 0
