"""The ``seamless-sim`` command line: one subcommand per module under ``seamless_sim.commands``."""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from seamless_sim.errors import SeamlessError

__all__ = ["COMMANDS", "build_parser", "main"]

# Subcommand -> module with ``HELP: str``, ``add_arguments(parser)`` and ``run(args) -> int``.
# Command modules import their heavy dependencies inside ``run`` so that ``--help`` stays fast.
COMMANDS: dict[str, str] = {
    "info": "seamless_sim.commands.info",
    "train-face": "seamless_sim.commands.train_face",
    "perceive": "seamless_sim.commands.perceive",
    "train-ik": "seamless_sim.commands.train_ik",
    "build-assets": "seamless_sim.commands.build_assets",
    "servo-demo": "seamless_sim.commands.demo",
    "talk": "seamless_sim.commands.talk",
    "evolve": "seamless_sim.commands.evolve",
    "replay": "seamless_sim.commands.replay",
    # Commands whose code lives in envs (which builds on seamless_sim, never the reverse): looked up by name.
    "rollout": "envs.rollout",
    "demo": "envs.demo",
}


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every registered subcommand."""
    parser = argparse.ArgumentParser(prog="seamless-sim", description=__doc__)
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress and debug details")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(module_name)
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    # Our loggers speak at INFO; third-party ones (PyOpenGL, matplotlib) only at WARNING.
    logging.basicConfig(level=logging.WARNING, format="%(message)s")
    for name in ("seamless_sim", "perception", "envs"):
        logging.getLogger(name).setLevel(logging.DEBUG if args.verbose else logging.INFO)
    try:
        return int(args._run(args) or 0)
    except (SeamlessError, OSError, ValueError) as exc:
        # One-line reason on bad input (SPEC.md section 7); --verbose shows the traceback.
        if args.verbose:
            raise
        print(f"seamless-sim {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
