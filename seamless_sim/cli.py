"""The ``seamless-sim`` command line: one subcommand per module under ``seamless_sim.commands``."""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Iterable, Sequence

from perception.errors import PerceptionError
from seamless_sim import __version__
from seamless_sim.errors import Interrupted, SeamlessError

__all__ = ["COMMANDS", "EXIT_ERROR", "EXIT_INTERRUPTED", "HelpFormatter", "build_parser", "main"]

EXIT_ERROR = 2  # bad input, unreadable or unwritable files (argparse's own code for usage errors)
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT, as shells report it)

# Subcommand -> (module with ``HELP: str``, ``add_arguments(parser)``, ``run(args) -> int``; one-line summary).
# The summary lives here so that ``seamless-sim --help`` imports no command module (the rollout and demo
# commands import ``envs``, which pulls in Gymnasium and MuJoCo). Only the chosen command's module is
# imported, and command modules import their heavy dependencies inside ``run`` where they can.
COMMANDS: dict[str, tuple[str, str]] = {  # fmt: skip
    "info": ("seamless_sim.commands.info",
             "print the robot model summary: joints, limits, drives, servo figures"),
    "train-face": ("seamless_sim.commands.train_face",
                   "train the face-expression CNN (FER2013 or synthetic faces)"),
    "perceive": ("seamless_sim.commands.perceive",
                 "body-state and mood timeline of a recording or synthetic person"),
    "train-ik": ("seamless_sim.commands.train_ik", "train the neural IK network and write its weights"),
    "build-assets": ("seamless_sim.commands.build_assets",
                     "generate (or --check) the MJCF and URDF model files"),
    "servo-demo": ("seamless_sim.commands.demo",
                   "scripted servo motions of the twin and their tracking errors"),
    "talk": ("seamless_sim.commands.talk",
             "talk to the robot: Hello, Take this, Game start, Bye bye, Set home"),
    "evolve": ("seamless_sim.commands.evolve",
               "evolve emotional gestures with the interactive GA (resumable)"),
    "replay": ("seamless_sim.commands.replay",
               "open an .rrd replay, or re-simulate a gesture of a library into .mp4/.rrd"),
    "rollout": ("seamless_sim.commands.rollout",
                "run guessing-game episodes headless with a policy; write results as they finish"),
    "demo": ("seamless_sim.commands.game_demo",
             "play one headless guessing-game episode (thesis policy); write .mp4 and .rrd"),
    "train-ppo": ("seamless_sim.commands.train_ppo",
                  "train a PPO agent on the guessing game (from imitation of the thesis rule), write its policy"),
}


class HelpFormatter(argparse.HelpFormatter):
    """Adds ``(default: X)`` to every option whose help text does not already name its default.

    Flags (``store_true``/``store_false``) and options that default to None (their help says what None means)
    are left as written.
    """

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if any(action.default is v for v in (None, False, True, argparse.SUPPRESS)) or action.nargs == 0:
            return action.help
        if "%(default)" in text or "default" in text.lower():
            return action.help
        return f"{text} (default: %(default)s)".strip()


def build_parser(commands: Iterable[str] | None = None) -> argparse.ArgumentParser:
    """Build the top-level parser.

    Args:
        commands: Subcommands whose modules are imported to add their arguments (None: all of them). The
            others are listed with their summary only, so that ``--help`` stays light.
    """
    load = set(COMMANDS) if commands is None else set(commands)
    parser = argparse.ArgumentParser(
        prog="seamless-sim",
        formatter_class=HelpFormatter,
        description="MuJoCo digital twin of the Seamless social robot. `seamless-sim COMMAND --help` lists a "
        "command's options.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress and debug details")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (module_name, summary) in COMMANDS.items():
        if name not in load:
            sub.add_parser(name, help=summary, add_help=False)
            continue
        module = importlib.import_module(module_name)
        p = sub.add_parser(name, help=summary, description=module.HELP, formatter_class=HelpFormatter)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def _command_in(argv: Sequence[str]) -> str | None:
    """The subcommand named on a command line (top-level options take no values, so it is the first word)."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in COMMANDS else None


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit status.

    The one place where errors meet the user: the project's errors (``SeamlessError``, ``PerceptionError``),
    bad values (``ValueError``) and operating-system errors (unreadable input, unwritable output, a full
    disk) print one line and exit with :data:`EXIT_ERROR`; Ctrl-C prints what was saved and exits with
    :data:`EXIT_INTERRUPTED`. ``--verbose`` shows the traceback instead.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    command = _command_in(argv)
    parser = build_parser([command] if command else [])
    args = parser.parse_args(argv)
    # Our loggers speak at INFO; third-party ones (PyOpenGL, matplotlib) only at WARNING.
    logging.basicConfig(level=logging.WARNING, format="%(message)s")
    for name in ("seamless_sim", "perception", "envs"):
        logging.getLogger(name).setLevel(logging.DEBUG if args.verbose else logging.INFO)
    try:
        return int(args._run(args) or 0)
    except (KeyboardInterrupt, Interrupted) as exc:
        if args.verbose:
            raise
        detail = f": {exc}" if isinstance(exc, Interrupted) else ""
        print(f"seamless-sim {args.command}: interrupted{detail}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (SeamlessError, PerceptionError, OSError, ValueError) as exc:
        # One line naming the reason on bad input, never a traceback (--verbose shows it).
        if args.verbose:
            raise
        print(f"seamless-sim {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_ERROR


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:  # "No such file or directory: 'x.npz'", without "[Errno 2]"
        text = exc.strerror + (f": {exc.filename}" if exc.filename is not None else "")
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


if __name__ == "__main__":
    sys.exit(main())
