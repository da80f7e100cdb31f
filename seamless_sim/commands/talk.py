"""``seamless-sim talk``: speak the Appendix A voice commands to the twin and hear its replies."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "talk to the robot: Hello, Take this, Game start, Bye bye, Set home (stdin, or --say ...)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    parser.add_argument("--say", action="append", default=None, metavar="TEXT",
                        help="a command to say (repeatable); without --say, lines are read from stdin")  # fmt: skip
    parser.add_argument("--video", type=Path, default=None, help="record the robot's motions to this .mp4")
    parser.add_argument("--camera", default="front")
    parser.add_argument("--fps", type=int, default=25)


def run(args: argparse.Namespace) -> int:
    """Run the conversation."""
    from perception.io import prepare_output_file
    from seamless_sim.errors import InvalidInputError, NotFoundError
    from seamless_sim.twin import Twin, VideoWriter
    from seamless_sim.voice import COMMANDS, VoiceInterface, normalize

    if args.fps < 1:
        raise InvalidInputError(f"--fps must be >= 1, got {args.fps}")
    known = [k.capitalize() for k in COMMANDS]
    for text in args.say or []:  # every --say is checked before the twin starts
        if not normalize(text):
            raise InvalidInputError(f"--say {text!r}: an empty command; say one of {', '.join(known)}")
        if normalize(text) not in COMMANDS:
            raise NotFoundError("command", text, known)
    if args.video is not None:
        prepare_output_file(args.video)
    twin = Twin()
    video = None if args.video is None else VideoWriter(args.video, fps=args.fps)
    every = max(1, round(twin.control_rate / args.fps))
    tick = [0]

    def record(t: Twin) -> None:
        if video is not None and tick[0] % every == 0:
            video.write(t.render(args.camera, width=480, height=360))
        tick[0] += 1

    voice = VoiceInterface(twin, callback=record)
    interactive = args.say is None and sys.stdin.isatty()
    lines = args.say if args.say is not None else sys.stdin
    if interactive:
        print("Say something to the robot (Hello, Take this, Game start, Bye bye, Set home; Ctrl-D to stop).")
    unknown: list[str] = []
    for line in lines:
        text = line.strip()
        if not text:
            continue
        if not interactive:
            print(f"you> {text}")
        if normalize(text) not in COMMANDS:
            unknown.append(text)
        reply = voice.hear(text)
        print(f"robot> {reply.text}" + (f"   [{reply.task}, t = {twin.time:.1f} s]" if reply.accepted else ""))
    if video is not None:
        video.close()
        print(f"wrote {args.video} ({video.n_frames} frames)")
    twin.close()
    if unknown and not interactive:  # a script of commands with one the robot does not know failed
        raise InvalidInputError(f"{len(unknown)} unknown command(s): {', '.join(map(repr, unknown))}; the robot "
                                f"understands {', '.join(known)}")  # fmt: skip
    return 0
