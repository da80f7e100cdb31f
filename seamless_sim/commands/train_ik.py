"""``seamless-sim train-ik``: train the IK network from sampled FK poses and write the checkpoint."""

from __future__ import annotations

import argparse
import json
import logging

HELP = "train the neural IK network (left arm; the right arm uses it through the mirror), write its weights"

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments (defaults: the shipped weights' settings)."""
    from seamless_sim.ik.model import NetConfig, default_weights_path
    from seamless_sim.ik.train import TrainConfig

    t, n = TrainConfig(), NetConfig()
    parser.add_argument("--out", default=str(default_weights_path("left")), help="checkpoint to write (.pt)")
    parser.add_argument("--seed", type=int, default=t.seed, help="seed of data, initialisation and batches")
    parser.add_argument("--samples", type=int, default=t.n_samples, help="training poses to sample")
    parser.add_argument("--steps", type=int, default=t.steps, help="Adam steps")
    parser.add_argument("--batch", type=int, default=t.batch, help="mini-batch size")
    parser.add_argument("--lr", type=float, default=t.lr, help="peak learning rate (one-cycle schedule)")
    parser.add_argument("--gesture-fraction", type=float, default=t.gesture_fraction,
                        help="share of samples with the hand in the gesture workspace in front of the chest")
    parser.add_argument("--position-only-fraction", type=float, default=t.position_only_fraction,
                        help="share of each batch trained with the orientation input hidden")
    parser.add_argument("--hidden", type=int, default=n.hidden, help="hidden layer width")
    parser.add_argument("--layers", type=int, default=n.layers, help="hidden layers")
    parser.add_argument("--heads", type=int, default=n.heads, help="joint-angle hypotheses per pose")
    parser.add_argument("--threads", type=int, default=t.threads, help="torch threads")
    parser.add_argument("--data", help="train on this .npz dataset (from --save-data) instead of sampling")
    parser.add_argument("--save-data", help="also write the sampled training set to this .npz file")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Train, write ``--out`` and a ``.json`` record of the run next to it, print the validation errors."""
    from pathlib import Path

    import numpy as np

    from seamless_sim.ik import data as ikdata
    from seamless_sim.ik.model import NetConfig, save_checkpoint
    from seamless_sim.ik.train import TrainConfig, train_network

    from perception.io import prepare_output_file, write_text

    out = Path(args.out)
    if out.suffix != ".pt":
        raise ValueError(f"--out must end in .pt, got {out}")
    # Before minutes of training: every output must be writable.
    for path in (out, out.with_suffix(".json"), *([Path(args.save_data)] if args.save_data else [])):
        prepare_output_file(path)
    config = TrainConfig(
        n_samples=args.samples, gesture_fraction=args.gesture_fraction, steps=args.steps, batch=args.batch,
        lr=args.lr, position_only_fraction=args.position_only_fraction, seed=args.seed, threads=args.threads,
    )
    net_config = NetConfig(hidden=args.hidden, layers=args.layers, heads=args.heads)
    dataset = None
    if args.data:
        dataset = ikdata.load_npz(args.data)
    elif args.save_data:
        seeds = np.random.SeedSequence(config.seed).spawn(3)  # the same draw train_network would make
        dataset = ikdata.sample_dataset(
            config.n_samples, np.random.default_rng(seeds[0]), "left", config.gesture_fraction, config.seed
        )
    if args.save_data and dataset is not None:
        ikdata.save_npz(args.save_data, dataset)
    module, _, meta = train_network(config, net_config, dataset, progress=not args.no_progress)
    if args.data:
        meta["data_file"] = str(args.data)
    save_checkpoint(out, module, net_config, meta)
    write_text(out.with_suffix(".json"), json.dumps({"config": net_config.__dict__, **meta}, indent=2) + "\n")
    v = meta["validation"]
    print(
        f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB) after {meta['train_seconds']:.0f} s training. "
        f"Network alone on {config.n_val} held-out poses: position {v['pose_pos_mm_median']:.1f} mm median "
        f"({v['pose_pos_mm_p95']:.1f} mm 95th), orientation {v['pose_rot_deg_median']:.2f} deg median; "
        f"position-only input {v['position_pos_mm_median']:.1f} mm median"
    )
    return 0
