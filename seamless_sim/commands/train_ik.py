"""``seamless-sim train-ik``: train the IK network from sampled FK poses and write the checkpoint and its record."""

from __future__ import annotations

import argparse
import json
import logging

HELP = "train the neural IK network (left arm; the right arm uses it through the mirror), write its weights"

log = logging.getLogger(__name__)

DEFAULT_NAME = "ik_left.pt"  # the file name of the shipped left-arm weights, in the user's data folder


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments (defaults: the shipped weights' settings)."""
    from perception.io import user_data_dir
    from seamless_sim.ik.model import NetConfig
    from seamless_sim.ik.train import TrainConfig

    t, n = TrainConfig(), NetConfig()
    parser.add_argument("--out", default=None,
                        help=f"checkpoint to write (.pt; its record goes beside it as .json); default "
                             f"{user_data_dir() / DEFAULT_NAME} ($XDG_DATA_HOME/seamless-sim, never the installed "
                             "weights). A symbolic link is written through: its target gets the new files, the link "
                             "stays")  # fmt: skip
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
    """Train, write ``--out`` and a ``.json`` record of the run next to it (as one set), print where and the errors."""
    import hashlib
    import os
    from pathlib import Path

    import numpy as np

    from perception.io import prepare_output_file, publish_files, remove_stale_temps, user_data_dir
    from seamless_sim.ik import data as ikdata
    from seamless_sim.ik.model import NetConfig, save_checkpoint
    from seamless_sim.ik.train import TrainConfig, train_network

    given = Path(args.out) if args.out is not None else user_data_dir() / DEFAULT_NAME
    if given.suffix != ".pt":
        raise ValueError(f"--out must end in .pt, got {given}")
    out = Path(os.path.realpath(given))  # a link is written through, never replaced by a file
    if out.suffix != ".pt":
        raise ValueError(f"--out {given} is a link to {out}, which does not end in .pt")
    record = out.with_suffix(".json")
    # Before minutes of training: every output must be writable.
    for path in (out, record, *([Path(args.save_data)] if args.save_data else [])):
        prepare_output_file(path)
    # What a killed earlier run left: its committed set completed, its temporary files removed.
    remove_stale_temps(out.parent, [out.name, record.name])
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
    # The weights and their record as one set: a kill leaves the old pair or the new pair (perception.io).
    with publish_files(out, record) as (tmp_weights, tmp_record):
        save_checkpoint(tmp_weights, module, net_config, meta)
        digest = hashlib.sha256(tmp_weights.read_bytes()).hexdigest()
        doc = {"config": net_config.__dict__, **meta, "weights_sha256": digest}
        tmp_record.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    v = meta["validation"]
    through = f" (through the link {given})" if given.is_symlink() else ""
    print(
        f"wrote {out}{through} and {record.name} ({out.stat().st_size / 1e6:.2f} MB) after "
        f"{meta['train_seconds']:.0f} s training. "
        f"Network alone on {config.n_val} held-out poses: position {v['pose_pos_mm_median']:.1f} mm median "
        f"({v['pose_pos_mm_p95']:.1f} mm 95th), orientation {v['pose_rot_deg_median']:.2f} deg median; "
        f"position-only input {v['position_pos_mm_median']:.1f} mm median"
    )
    return 0
