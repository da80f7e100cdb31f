"""Train PPO (Stable-Baselines3) on ``Seamless/GuessingGame-v0``: ``seamless-sim train-ppo`` from a checkout.

The options, the training and the files are the command's (``seamless_sim.commands.train_ppo``; see
``seamless-sim train-ppo --help``), with one difference kept for the committed runs' command lines: PPO
starts from a random initialisation unless ``--teacher-threshold POINTS`` asks for imitation of
``ThesisPolicy`` first (the command imitates at 60 points by default). Writes OUT/ppo_game.json + .pt (play
it with ``seamless-sim rollout --policy ppo:OUT/ppo_game.json``), SB3's pickled OUT/ppo_game.zip, the resume
point ppo_state.pt, episodes.csv, ppo_curves.png and ppo_record.json. Needs the ``[rl]`` extra.
"""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    from seamless_sim import cli
    from seamless_sim.commands import train_ppo as command
    from seamless_sim.errors import SeamlessError

    parser = argparse.ArgumentParser(prog="train_ppo.py", description=__doc__.split("\n\n")[0],
                                     formatter_class=cli.HelpFormatter)  # fmt: skip
    command.add_arguments(parser)
    # None: no teacher, PPO from scratch (the script's default since its first run; results/ppo/).
    parser.set_defaults(teacher_threshold=None)
    for action in parser._actions:
        if action.dest == "teacher_threshold":
            action.help = "first imitate ThesisPolicy at this drop threshold (default: none, from scratch)"
    args = parser.parse_args(argv)
    try:
        return int(command.run(args) or 0)
    except (SeamlessError, ValueError) as exc:  # a bad setting or output folder: one line, as the command
        print(f"train_ppo.py: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return cli.EXIT_ERROR


if __name__ == "__main__":
    raise SystemExit(main())
