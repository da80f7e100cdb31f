"""``seamless-sim replay``: open or summarise a rerun replay, or re-simulate a saved gesture."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = (
    "open a replay (.rrd) in the rerun viewer when a display exists, else print what it holds; or "
    "re-simulate a gesture of a library (gestures.json) into an .mp4 clip and/or an .rrd replay"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    parser.add_argument("file", type=Path, help="a .rrd replay or a gestures.json library")
    parser.add_argument(
        "--summary", action="store_true", help=".rrd: print the contents even if a display exists"
    )
    parser.add_argument("--verify", action="store_true", help=".rrd: also run `rerun rrd verify`")
    parser.add_argument("--rank", type=int, default=1, help=".json: which gesture (1 = the fittest)")
    parser.add_argument("--mp4", type=Path, help=".json: write the clip here (default: next to the library)")
    parser.add_argument("--rrd", type=Path, help=".json: also write a replay here")
    parser.add_argument("--camera", default="front", help=".json: camera of the clip (front, kinect, side)")
    parser.add_argument(
        "--no-video", action="store_true", help=".json: skip the clip (simulate and print only)"
    )


def _print_summary(summary: dict) -> None:
    ents = summary["entities"]
    print(
        f"{summary['path']}: recording {summary['recording_id']} ({summary['application_id']}), "
        f"{len(ents)} entities"
    )
    print(f"  {'entity':<44} {'rows':>6} {'static':>6}  time range")
    for name, e in ents.items():
        rng = ", ".join(f"{tl} {lo:g}..{hi:g}" for tl, (lo, hi) in e["timelines"].items())
        print(f"  {name:<44} {e['rows']:>6} {e['static_rows']:>6}  {rng}")
    views = summary.get("views") or []
    print(f"  layout: {len(views)} views" if views else "  layout: none stored (the viewer's own)")
    for v in views:
        print(f"    {v['kind']:<13} {'/' + v['origin'].strip('/'):<20} {v['name']}")


def run(args: argparse.Namespace) -> int:
    """Dispatch on the file type."""
    from perception.io import prepare_output_file
    from seamless_sim import replay
    from seamless_sim.errors import InvalidInputError, NotFoundError, SeamlessError

    path: Path = args.file
    if not path.is_file():
        raise NotFoundError("file", str(path))
    if path.suffix == ".rrd":
        if args.verify:
            ok, out = replay.verify_recording(path)
            print(out)
            if not ok:
                raise SeamlessError(f"{path} failed `rerun rrd verify`")
        if not args.summary and not args.verify and replay.open_viewer(path):
            print(f"opened {path} in the rerun viewer")
            return 0
        _print_summary(replay.summarize_recording(path))
        return 0
    if path.suffix == ".json":
        from seamless_sim import gestures as G

        mood, lib = G.load_library(path)
        if not 1 <= args.rank <= len(lib):
            raise InvalidInputError(f"--rank {args.rank}: {path} holds {len(lib)} gestures")
        entry = lib[args.rank - 1]
        mp4 = None if args.no_video else args.mp4 or path.with_name(f"{path.stem}_rank{args.rank}.mp4")
        for target in (mp4, args.rrd):  # outputs checked before the simulation
            if target is not None:
                prepare_output_file(target)
        plan = G.plan_gesture(entry["genome"], mood)
        if args.no_video:
            result = G.perform_gesture(plan)
        else:
            result = G.render_gesture(plan, mp4, camera=args.camera)
            print(f"wrote {mp4}")
        if args.rrd:
            replay.write_gesture_replay(result, args.rrd, title=f"{mood} gesture, rank {args.rank}")
            print(f"wrote {args.rrd}")
        f = result.features
        fit = entry.get("fitness")
        print(
            f"{mood} gesture rank {args.rank}"
            + (f", fitness {fit:.1f}" if isinstance(fit, (int, float)) else "")
            + f", {plan.duration:.2f} s"
        )
        print(
            f"  genes   dx {plan.genome[6]:.3f}  dy {plan.genome[7]:.3f}  dz {plan.genome[8]:.3f} m, "
            f"v {plan.genome[9]:.3f} rad/s"
        )
        print(
            f"  measured dx {f.dx:.3f}  dy {f.dy:.3f}  dz {f.dz:.3f} m, l2 {f.l2:.3f} m, "
            f"speed {f.speed:.3f} m/s, direction change {f.direction_change:.3f}"
        )
        return 0
    raise InvalidInputError(f"{path}: expected a .rrd replay or a .json gesture library")
