"""``seamless-sim info``: model summary, joint table, limits and servo data."""

from __future__ import annotations

import argparse
import json
import math

HELP = "print the robot model summary: joints, limits, drives and servo figures"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    fmt = parser.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="print machine-readable JSON instead of a table")
    fmt.add_argument("--markdown", action="store_true",
                     help="print the README's joint, servo and step-response tables (Markdown)")  # fmt: skip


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


def joint_markdown() -> str:
    """README table: joints with limits and drives."""
    lines = [
        "| joint | range [deg] | motor + gear | torque limit [Nm] | speed limit [rad/s] | hall count [deg] | source |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in joint_table():
        lines.append(
            f"| `{r['joint']}` | {r['lower_deg']:.0f} .. {r['upper_deg']:.0f} | {r['motor']} + {r['gear']} | "
            f"{r['torque_limit_nm']:g} | {r['speed_limit_rad_s']:.2f} | {r['resolution_deg']:.4f} | {r['source']} |"
        )
    return "\n".join(lines) + "\n"


def gains_markdown() -> str:
    """README table: servo gains per class."""
    from seamless_sim import tuning

    lines = [
        "| servo class | inertia [kg m^2] | omega [rad/s] | kp [Nm/rad] | ki [Nm/(rad s)] | kd [Nm s/rad] | "
        "slew [rad/s] | integral clamp [Nm] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for cls, g in tuning.tuned_gains().items():
        lines.append(
            f"| `{cls}` | {g.inertia:.4f} | {g.omega:g} | {g.kp:g} | {g.ki:g} | {g.kd:g} | {g.slewmax:g} | "
            f"{g.ki * g.imax:.3g} |"
        )
    return "\n".join(lines) + "\n"


def step_markdown() -> str:
    """README table: 30 deg step responses of every servo type (simulated now)."""
    from seamless_sim import tuning

    lines = [
        "| 30 deg step | rise 10-90 % [s] | overshoot [%] | settling 2 % [s] | steady-state error [deg] | "
        "peak speed [rad/s] | peak torque [Nm] |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for joint in tuning.STEP_TESTS:
        m, _ = tuning.step_response(joint)
        lines.append(
            f"| `{joint}` | {m.rise_time:.3f} | {100 * m.overshoot:.2f} | {m.settling_time:.3f} | "
            f"{math.degrees(m.steady_state_error):.4f} | {m.peak_speed:.2f} | {m.peak_torque:.2f} |"
        )
    return "\n".join(lines) + "\n"


def markdown_tables() -> str:
    """All README tables."""
    return "\n".join((joint_markdown(), gains_markdown(), step_markdown()))


def run(args: argparse.Namespace) -> int:
    """Print the summary."""
    if args.markdown:
        print(markdown_tables(), end="")
        return 0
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
