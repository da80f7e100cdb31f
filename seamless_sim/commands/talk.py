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
    from seamless_sim.errors import InvalidInputError
    from seamless_sim.twin import Twin, VideoWriter
    from seamless_sim.voice import VoiceInterface

    if args.fps < 1:
        raise InvalidInputError(f"--fps must be >= 1, got {args.fps}")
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
    for line in lines:
        text = line.strip()
        if not text:
            continue
        if not interactive:
            print(f"you> {text}")
        reply = voice.hear(text)
        print(f"robot> {reply.text}" + (f"   [{reply.task}, t = {twin.time:.1f} s]" if reply.accepted else ""))
    if video is not None:
        video.close()
        print(f"wrote {args.video} ({video.n_frames} frames)")
    twin.close()
    return 0
