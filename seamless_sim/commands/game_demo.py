"""``seamless-sim demo`` (and ``make demo``): one headless guessing-game episode with the thesis' policy.

Prints the episode as it unfolds and its outcome, and writes ``episode_<seed>.mp4`` (overview camera: robot,
boxes and the person's skeleton), ``episode_<seed>.rrd`` (rerun replay) and ``summary.json`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict
from pathlib import Path

from envs.episode import EpisodeSpec
from envs.recording import record_episode
from perception.io import prepare_output_dir, write_text

HELP = "play one headless guessing-game episode (thesis policy); print the outcome, write .mp4 and .rrd"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    parser.add_argument("--seed", type=int, default=1, help="episode seed (person, preference, noise)")
    parser.add_argument("--out", type=Path, default=Path("out/demo"), help="output directory")
    parser.add_argument("--camera", default="overview", help="video camera: overview, front, kinect, side")
    parser.add_argument("--face-scores", action="store_true", help="skip the face CNN (person gives FER scores)")


def run(args: argparse.Namespace) -> int:
    """Play, record, report."""
    prepare_output_dir(args.out)
    spec = EpisodeSpec(seed=args.seed, env_kwargs={"face_images": not args.face_scores})
    print(f"Guessing game, seed {args.seed}: the robot holds the ball and reads the person's mood "
          "from their Kinect skeleton and face (HMM, thesis 4.2).")  # fmt: skip
    t0 = time.perf_counter()
    result, paths = record_episode(spec, args.out, camera=args.camera)
    wall = time.perf_counter() - t0
    verdict = "the preferred box" if result.success else f"not the preferred box ({result.preferred_box})"
    where = result.outcome if result.outcome in ("A", "B") else "neither box"
    print(f"The person preferred box {result.preferred_box}. The robot released the ball at "
          f"{result.decision_time:.1f} s and it landed in {where}: {verdict}." if result.decision_time is not None
          else f"No decision within {result.game_time:.0f} s (truncated).")  # fmt: skip
    print(f"return {result.episode_return:+.3f}, {result.n_steps} steps, {result.game_time:.1f} s of game time "
          f"in {wall:.1f} s (recording included)")  # fmt: skip
    summary = {"result": asdict(result), "files": [str(p) for p in paths], "wall_time_s": wall}
    write_text(args.out / "summary.json", json.dumps(summary, indent=2) + "\n")
    for p in paths:
        print(f"wrote {p}")
    print(f"wrote {args.out / 'summary.json'}; open the replay with: rerun {paths[-1]}" if paths else "")
    return 0
