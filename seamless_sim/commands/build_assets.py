"""``seamless-sim build-assets``: regenerate the MJCF and URDF files from ``seamless_sim.robot``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "generate assets/seamless/{seamless.xml, scene.xml, seamless.urdf} from the robot table (--check to verify)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="write the files (the default)")
    mode.add_argument("--check", action="store_true", help="exit 1 if a committed file differs from the generator")
    parser.add_argument("--out", type=Path, default=None, help="write into this directory instead of assets/seamless")


def run(args: argparse.Namespace) -> int:
    """Write or check the generated files."""
    from seamless_sim import assets

    if args.check:
        stale = assets.check()
        for path in stale:
            print(f"stale: {path} (run `seamless-sim build-assets`)", file=sys.stderr)
        if not stale:
            print("assets are up to date")
        return 1 if stale else 0
    for path in assets.write(args.out):
        print(f"wrote {path}")
    return 0
