"""Train PPO (Stable-Baselines3) on ``Seamless/GuessingGame-v0`` in the native vector env; resumable.

Writes the policy in the safe format, OUT/ppo_game.json + .pt (play it with
``seamless-sim rollout --policy ppo:OUT/ppo_game.json``), SB3's own pickled OUT/ppo_game.zip
(``--policy sb3:PPO:OUT/ppo_game.zip --trust-pickle``), the resume point ppo_state.pt, one row per training
episode in episodes.csv, ppo_curves.png and ppo_record.json.
Needs the ``[rl]`` extra (``pip install 'seamless-sim[rl]'``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DEFAULT_OUT = Path("out/ppo")


def main(argv: list[str] | None = None) -> int:
    from envs.training import PPOConfig

    d = PPOConfig()
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=d.total_steps, help="environment steps in all")
    parser.add_argument("--envs", type=int, default=d.n_envs, help="games in the native vector env")
    parser.add_argument("--seed", type=int, default=d.seed)
    parser.add_argument("--face-images", action="store_true",
                        help="faces as images through the CNN (full pipeline; default: face scores, 2x faster)")  # fmt: skip
    parser.add_argument("--n-steps", type=int, default=d.n_steps, help="rollout length per game")
    parser.add_argument("--batch-size", type=int, default=d.batch_size)
    parser.add_argument("--epochs", type=int, default=d.n_epochs, help="passes over each rollout")
    parser.add_argument("--lr", type=float, default=d.learning_rate)
    parser.add_argument("--ent-coef", type=float, default=d.ent_coef)
    parser.add_argument("--checkpoint-every", type=int, default=d.checkpoint_every, help="steps between resume points")
    parser.add_argument("--teacher-threshold", type=float, default=None, metavar="POINTS",
                        help="first imitate ThesisPolicy at this drop threshold (default: PPO from scratch)")  # fmt: skip
    parser.add_argument("--teacher-dwell", type=float, default=d.teacher_dwell, help="the teacher's dwell [s]")
    parser.add_argument("--imitation-steps", type=int, default=d.imitation_steps, help="teacher steps recorded")
    parser.add_argument("--imitation-epochs", type=int, default=d.imitation_epochs)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--resume", action="store_true", help="continue the run in --out from its resume point")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    try:
        config = PPOConfig(total_steps=args.steps, n_envs=args.envs, seed=args.seed, face_images=args.face_images,
                           n_steps=args.n_steps, batch_size=args.batch_size, n_epochs=args.epochs,
                           learning_rate=args.lr, ent_coef=args.ent_coef,
                           checkpoint_every=args.checkpoint_every, teacher_threshold=args.teacher_threshold,
                           teacher_dwell=args.teacher_dwell, imitation_steps=args.imitation_steps,
                           imitation_epochs=args.imitation_epochs)  # fmt: skip
    except ValueError as exc:
        parser.error(str(exc))
    from envs.training import train_ppo
    from seamless_sim.errors import SeamlessError

    try:
        record = train_ppo(config, args.out, resume=args.resume, progress=not args.quiet)
    except SeamlessError as exc:
        print(f"train_ppo.py: error: {exc}", file=sys.stderr)
        return 2
    if record.get("imitation"):
        im = record["imitation"]
        print(f"imitation: {im['steps']} teacher steps ({im['teacher_episodes']} episodes, success "
              f"{im['teacher_success_rate']}), agreement {im['agreement']:.3f}")  # fmt: skip
    last = record["last_200_episodes"]
    print(f"{record['timesteps']} steps, {record['episodes']} episodes; last 200: success {last['success_rate']}, "
          f"decision time {last['decision_time_mean_s']} s; wrote {args.out / 'ppo_game.zip'}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
