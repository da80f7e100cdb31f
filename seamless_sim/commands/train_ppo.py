"""``seamless-sim train-ppo``: PPO (Stable-Baselines3) on ``Seamless/GuessingGame-v0``, from imitation of the rule."""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

from seamless_sim.errors import SeamlessError

HELP = (
    "train a PPO agent (Stable-Baselines3, the [rl] extra) on the guessing game in the native vector env; by "
    "default the policy first imitates the thesis' rule (ThesisPolicy at --teacher-threshold), then PPO "
    "continues. Writes OUT/ppo_game.json + .pt (the policy in the safe format: play it with `seamless-sim "
    "rollout --policy ppo:OUT/ppo_game.json`), ppo_game.zip (SB3's own pickled file), the resume point "
    "ppo_state.pt, imitation.json/.pt/.zip, episodes.csv, ppo_curves.png and ppo_record.json"
)
DEFAULT_OUT = Path("out/ppo")
# The teacher's drop threshold [points]: the lowest at which ThesisPolicy still won every game on training
# persons (docs/training.md); PPO from a random start does not learn the game within one machine's budget.
DEFAULT_TEACHER_THRESHOLD = 60.0

__all__ = ["DEFAULT_OUT", "DEFAULT_TEACHER_THRESHOLD", "HELP", "add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments (defaults from ``envs.training.PPOConfig``)."""
    from envs.training import PPOConfig  # light: numpy only (Stable-Baselines3 is imported by train_ppo)

    d = PPOConfig()
    parser.add_argument("--steps", type=int, default=d.total_steps,
                        help="PPO environment steps in all, summed over the games (imitation steps come on top)")  # fmt: skip
    parser.add_argument("--envs", type=int, default=d.n_envs, help="games in the native vector env")
    parser.add_argument("--workers", type=int, default=1,
                        help="processes the games are spread over (at most --envs; the same games, the same run)")  # fmt: skip
    parser.add_argument("--seed", type=int, default=d.seed, help="seed of the policy, the sampling and the games")
    parser.add_argument("--face-images", action="store_true",
                        help="faces as images through the face CNN (the full pipeline; about 2x slower than the "
                             "default, face scores)")  # fmt: skip
    parser.add_argument("--n-steps", type=int, default=d.n_steps, help="rollout length per game")
    parser.add_argument("--batch-size", type=int, default=d.batch_size,
                        help="minibatch size (n_steps * envs must be a multiple of it)")  # fmt: skip
    parser.add_argument("--epochs", type=int, default=d.n_epochs, help="passes over each rollout")
    parser.add_argument("--lr", type=float, default=d.learning_rate, help="Adam step size")
    parser.add_argument("--ent-coef", type=float, default=d.ent_coef, help="entropy bonus")
    parser.add_argument("--checkpoint-every", type=int, default=d.checkpoint_every,
                        help="steps between resume points")  # fmt: skip
    teacher = parser.add_mutually_exclusive_group()
    teacher.add_argument("--teacher-threshold", type=float, default=DEFAULT_TEACHER_THRESHOLD, metavar="POINTS",
                         help="first imitate ThesisPolicy at this drop threshold")  # fmt: skip
    teacher.add_argument("--no-imitation", action="store_true", help="PPO from a random initialisation")
    parser.add_argument("--teacher-dwell", type=float, default=d.teacher_dwell, help="the teacher's dwell [s]")
    parser.add_argument("--imitation-steps", type=int, default=d.imitation_steps,
                        help="teacher steps recorded, summed over the games")  # fmt: skip
    parser.add_argument("--imitation-epochs", type=int, default=d.imitation_epochs,
                        help="passes over the teacher's steps")  # fmt: skip
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help="output folder (must not hold a run, unless --resume)")  # fmt: skip
    parser.add_argument("--resume", action="store_true", help="continue the run in --out from its resume point")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Train, then print where the policy is and how it did on its last 200 training episodes."""
    from envs.training import PPOConfig, train_ppo

    if importlib.util.find_spec("stable_baselines3") is None:
        raise SeamlessError("train-ppo needs Stable-Baselines3: pip install 'seamless-sim[rl]'")
    if args.workers < 1:
        raise SeamlessError(f"--workers must be >= 1, got {args.workers}")
    config = PPOConfig(total_steps=args.steps, n_envs=args.envs, seed=args.seed, face_images=args.face_images,
                       n_steps=args.n_steps, batch_size=args.batch_size, n_epochs=args.epochs,
                       learning_rate=args.lr, ent_coef=args.ent_coef, checkpoint_every=args.checkpoint_every,
                       teacher_threshold=None if args.no_imitation else args.teacher_threshold,
                       teacher_dwell=args.teacher_dwell, imitation_steps=args.imitation_steps,
                       imitation_epochs=args.imitation_epochs)  # fmt: skip
    print(f"training PPO into {args.out.resolve()}")
    record = train_ppo(config, args.out, resume=args.resume, progress=not args.quiet,
                       env_workers=min(args.workers, args.envs))  # fmt: skip
    if record.get("imitation"):
        im = record["imitation"]
        rate = "n/a" if im["teacher_success_rate"] is None else f"{im['teacher_success_rate']:.3f}"
        print(f"imitation: {im['steps']} teacher steps ({im['teacher_episodes']} episodes, teacher success "
              f"{rate}), agreement {im['agreement']:.3f}")  # fmt: skip
    last = record["last_200_episodes"]
    success = "n/a" if last["success_rate"] is None else f"{last['success_rate']:.3f}"
    decision = "n/a" if last["decision_time_mean_s"] is None else f"{last['decision_time_mean_s']:.1f} s"
    print(f"{record['timesteps']} PPO steps, {record['episodes']} episodes in {record['wall_s_this_call']:.0f} s; "
          f"last 200 episodes: success {success}, mean decision time {decision}")  # fmt: skip
    from envs.training import FINAL_POLICY

    policy = args.out / FINAL_POLICY
    print(f"wrote {policy} (play it: seamless-sim rollout --policy ppo:{policy})")
    return 0
