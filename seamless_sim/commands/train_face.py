"""``seamless-sim train-face``: train the Table 3-11 face-emotion CNN on FER2013 or on synthetic faces."""

from __future__ import annotations

import argparse
import json
import logging
import platform
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

HELP = (
    "train the face-emotion CNN (thesis Table 3-11) on FER2013 (csv or image folders) or synthetic faces; "
    "write weights + report"
)

_log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--data",
        "--csv",
        dest="data",
        type=Path,
        metavar="PATH",
        help="FER2013: fer2013.csv (emotion,pixels,Usage) or the image-folder tree "
        "(train/<class>/Training_*.jpg, test/<class>/{PublicTest,PrivateTest}_*.jpg): "
        "train on Training, select the epoch on PublicTest, "
        "report on PrivateTest",
    )
    src.add_argument(
        "--synthetic",
        type=int,
        metavar="N",
        help="train on N synthetic faces (class-balanced, every image a new random person)",
    )
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument(
        "--name",
        default="face_cnn",
        help="file stem: NAME.pt, NAME.json (report), NAME_confusion.png, NAME_training.png",
    )
    parser.add_argument("--epochs", type=int, default=None, help="epochs (default 5 synthetic, 20 FER2013)")
    parser.add_argument("--batch-size", type=int, default=128, help="batch size (thesis: 128)")
    parser.add_argument(
        "--lr",
        type=float,
        default=None,
        help="learning rate (default: 1e-3 Adam for synthetic faces, 3e-3 AdamW one-cycle peak for FER2013)",
    )
    parser.add_argument(
        "--arch",
        choices=("thesis", "double"),
        default="thesis",
        help="network: thesis = Table 3-11 (default); double = two 3x3 convs per block (VGG-style)",
    )
    parser.add_argument("--width", type=float, default=1.0, help="channel multiplier of the conv blocks")
    parser.add_argument(
        "--init",
        metavar="CHECKPOINT",
        default=None,
        help="start from a trained checkpoint (file or shipped name) instead of random weights: a warm "
        "restart, a second learning-rate cycle; --arch/--width must match it",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue an interrupted run from OUT/NAME.state.pt (written after every epoch)",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of data generation, init, dropout, shuffling"
    )
    parser.add_argument(
        "--val",
        type=int,
        default=None,
        metavar="N",
        help="synthetic validation faces (default N/10, at least 700)",
    )
    parser.add_argument("--test", type=int, default=2100, metavar="N", help="synthetic held-out test faces")
    parser.add_argument("--half", action="store_true", help="store the checkpoint in float16 (half the size)")
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's choice)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def _check(args: argparse.Namespace) -> None:
    from seamless_sim.errors import InvalidInputError

    if args.synthetic is not None and args.synthetic < 7:
        raise InvalidInputError(f"--synthetic must be >= 7 (one face per class), got {args.synthetic}")
    if args.epochs is not None and args.epochs < 1:
        raise InvalidInputError(f"--epochs must be >= 1, got {args.epochs}")
    if args.batch_size < 1 or (args.lr is not None and not args.lr > 0):
        raise InvalidInputError("--batch-size must be >= 1 and --lr > 0")
    if (args.val is not None and args.val < 0) or args.test < 0:
        raise InvalidInputError("--val and --test must be >= 0")
    if args.threads is not None and args.threads < 1:
        raise InvalidInputError(f"--threads must be >= 1, got {args.threads}")
    if not args.name or "/" in args.name:
        raise InvalidInputError(f"--name must be a plain file stem, got {args.name!r}")


def _data(args: argparse.Namespace) -> tuple[Any, Any, Any, dict[str, Any]]:
    import numpy as np

    from perception.face import LabeledFaces, read_fer2013
    from perception.synthetic import synthetic_face_dataset

    if args.data is not None:
        from perception.errors import MalformedInputError

        splits = read_fer2013(args.data, progress=not args.no_progress)
        train, val, test = splits["Training"], splits["PublicTest"], splits["PrivateTest"]
        if len(train) == 0:
            raise MalformedInputError(f"{args.data}: no Training images")
        info = {
            "source": "fer2013",
            "path": str(args.data),
            "layout": "image folders" if args.data.is_dir() else "csv",
            "train": len(train),
            "val": len(val),
            "test": len(test),
            "protocol": "Training: fit; PublicTest: epoch and test-time-flip choice; PrivateTest: reported",
        }
        return train, (val if len(val) else None), (test if len(test) else None), info
    n_val = args.val if args.val is not None else max(args.synthetic // 10, 700)
    # Three independent streams: train, validation and test persons never coincide.
    s_train, s_val, s_test = np.random.SeedSequence(args.seed).spawn(3)
    t0 = time.perf_counter()
    train = LabeledFaces(*synthetic_face_dataset(args.synthetic, np.random.default_rng(s_train)))
    val = LabeledFaces(*synthetic_face_dataset(n_val, np.random.default_rng(s_val))) if n_val else None
    test = (
        LabeledFaces(*synthetic_face_dataset(args.test, np.random.default_rng(s_test))) if args.test else None
    )
    _log.info(
        "drew %d + %d + %d synthetic faces in %.1f s",
        args.synthetic,
        n_val,
        args.test,
        time.perf_counter() - t0,
    )
    info = {
        "source": "synthetic",
        "generator": "perception.synthetic.synthetic_face_dataset",
        "seed": args.seed,
        "streams": "numpy SeedSequence(seed).spawn(3): train, val, test",
        "train": args.synthetic,
        "val": n_val,
        "test": args.test,
    }
    return train, val, test, info


def _plot_history(history: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ep = [h["epoch"] for h in history]
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4), dpi=100)
    ax[0].plot(ep, [h["loss"] for h in history], "o-")
    ax[0].set(xlabel="epoch", ylabel="train cross-entropy", title="loss")
    ax[1].plot(ep, [h["train_accuracy"] for h in history], "o-", label="train (augmented, dropout)")
    if any(h["val_accuracy"] is not None for h in history):
        ax[1].plot(ep, [h["val_accuracy"] for h in history], "s-", label="validation")
    ax[1].set(xlabel="epoch", ylabel="accuracy", title="accuracy", ylim=(0, 1.02))
    ax[1].legend(loc="lower right")
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _config(args: argparse.Namespace) -> Any:
    """The training config: the thesis' (synthetic) or the FER2013 recipe, with the flags' overrides."""
    from perception.face import TrainConfig

    overrides: dict[str, Any] = {
        "batch_size": args.batch_size,
        "seed": args.seed,
        "convs_per_block": 2 if args.arch == "double" else 1,
        "width": args.width,
    }
    if args.epochs is not None:
        overrides["epochs"] = args.epochs
    if args.lr is not None:
        overrides["lr"] = args.lr
    if args.data is not None:
        return TrainConfig.fer2013(**overrides)
    return TrainConfig(**{"epochs": 5, **overrides})


def _outputs(args: argparse.Namespace) -> tuple[Path, Path, Path, Path]:
    """``(checkpoint, training state, report, scratch)`` paths, after clearing what a killed run left.

    Raises:
        InvalidInputError: An earlier run's training state is there without ``--resume``.
    """
    from perception.io import remove_stale_temps

    out: Path = args.out
    ckpt = out / f"{args.name}.pt"
    state = out / f"{args.name}.state.pt"
    record = out / f"{args.name}.json"
    scratch = out / f".{args.name}.eval.pt"  # the weights as stored, evaluated before they are published
    # What a killed earlier run left: its committed set completed, its temporary files removed.
    remove_stale_temps(out, [ckpt.name, record.name, state.name, scratch.name])
    scratch.unlink(missing_ok=True)
    if state.exists() and not args.resume:
        from seamless_sim.errors import InvalidInputError

        raise InvalidInputError(
            f"{state}: an earlier run's training state is there; pass --resume to continue it, "
            "or delete it to start again"
        )
    return ckpt, state, record, scratch


def _warm_start(args: argparse.Namespace) -> tuple[Any, dict[str, Any] | None]:
    """``--init``: the network to start from and what the report says of it; ``(None, None)`` without it.

    Raises:
        InvalidInputError: The checkpoint's architecture is not the one ``--arch``/``--width`` ask for.
    """
    if args.init is None:
        return None, None
    from perception.face import FaceClassifier

    clf0 = FaceClassifier.load(args.init)  # validates the file or name; fails before loading the data
    init = clf0.model
    arch = init.architecture
    if arch != (2 if args.arch == "double" else 1, args.width):
        from seamless_sim.errors import InvalidInputError

        raise InvalidInputError(
            f"--init {args.init}: a network with {arch[0]} conv(s) per block and width {arch[1]}; "
            f"pass --arch {'double' if arch[0] == 2 else 'thesis'} --width {arch[1]} to restart it"
        )
    return init, {
        "checkpoint": args.init,
        "file": Path(clf0.meta["path"]).name,
        "command": clf0.meta.get("command"),
        "best_epoch": clf0.meta.get("best_epoch"),
        "train_seconds": clf0.meta.get("train_seconds"),
    }


def _command(args: argparse.Namespace, config: Any) -> str:
    """The command line that repeats this run, for the checkpoint's record."""
    return (
        "seamless-sim train-face "
        + (f"--data {args.data}" if args.data is not None else f"--synthetic {args.synthetic}")
        + f" --epochs {config.epochs} --batch-size {config.batch_size} --lr {config.lr} --seed {config.seed}"
        + (f" --arch {args.arch}" if args.arch != "thesis" else "")
        + (f" --width {args.width}" if args.width != 1.0 else "")
        + (f" --init {args.init}" if args.init is not None else "")
        + (" --half" if args.half else "")
    )


def _evaluate_as_stored(
    args: argparse.Namespace,
    scratch: Path,
    model: Any,
    val: Any,
    test: Any,
    meta_final: dict[str, Any],
    report: dict[str, Any],
) -> None:
    """Evaluate the weights as stored (float16 rounding included), filling ``meta_final`` and ``report``.

    Test-time flip averaging is kept only where it helps on the validation split (never decided on the test
    split); the test split is evaluated once, with that choice, and its confusion plotted.
    """
    from perception.face import FaceClassifier, evaluate, plot_confusion, save_checkpoint

    save_checkpoint(scratch, model, meta_final, half=args.half)
    clf = FaceClassifier.load(scratch, flip=False)
    if val is not None:
        plain = evaluate(clf, val)
        flipped = evaluate(FaceClassifier.load(scratch, flip=True), val)
        meta_final["tta_flip"] = bool(flipped["accuracy"] > plain["accuracy"])
        report["val"] = {
            k: v for k, v in (flipped if meta_final["tta_flip"] else plain).items() if k != "confusion"
        }
        report["val_accuracy_plain"] = plain["accuracy"]
        report["val_accuracy_flip"] = flipped["accuracy"]
    else:
        meta_final["tta_flip"] = False
    report["tta_flip"] = meta_final["tta_flip"]
    if test is not None:
        clf = FaceClassifier.load(scratch, flip=meta_final["tta_flip"])
        report["test"] = evaluate(clf, test)
        meta_final["test_accuracy"] = report["test"]["accuracy"]
        meta_final["test_group_accuracy"] = report["test"]["group_accuracy"]
        plot_confusion(report["test"], args.out / f"{args.name}_confusion.png", title=f"{args.name} test")


def run(args: argparse.Namespace) -> int:
    """Train, evaluate and write the checkpoint and report."""
    _check(args)
    out: Path = args.out
    from perception.io import prepare_output_dir, publish_files

    prepare_output_dir(out)  # fail before loading data or training, not after
    import torch

    from perception.face import save_checkpoint, train_face_cnn

    if args.threads is not None:
        torch.set_num_threads(args.threads)
    config = _config(args)
    ckpt, state, record, scratch = _outputs(args)
    init, init_info = _warm_start(args)
    train, val, test, data_info = _data(args)
    meta: dict[str, Any] = {
        "data": data_info,
        "command": _command(args, config),
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
    }
    if init is not None:
        meta["init"] = init_info
    result = train_face_cnn(
        train,
        val,
        config,
        progress=not args.no_progress,
        checkpoint=None,  # published with its report at the end; the state file holds the best weights so far
        meta=meta,
        half=args.half,
        state=state,
        init=init,
    )
    # The epochs' own times, so a resumed run reports the whole training.
    train_seconds = round(sum(h["seconds"] for h in result.history), 1)
    report: dict[str, Any] = {
        "checkpoint": ckpt.name,
        **meta,
        "platform": platform.platform(),
        "train_config": asdict(config),
        "train_seconds": train_seconds,
        "best_epoch": result.best_epoch,
        "history": result.history,
    }
    meta_final = {
        **meta,
        "train_config": report["train_config"],
        "history": result.history,
        "best_epoch": result.best_epoch,
        "train_seconds": train_seconds,
    }
    _evaluate_as_stored(args, scratch, result.model, val, test, meta_final, report)
    # The weights and their report as one set: a kill leaves the old pair or the new pair (perception.io).
    with publish_files(ckpt, record) as (tmp_ckpt, tmp_record):
        save_checkpoint(tmp_ckpt, result.model, meta_final, half=args.half)
        tmp_record.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    scratch.unlink(missing_ok=True)
    _plot_history(result.history, out / f"{args.name}_training.png")
    state.unlink(missing_ok=True)  # finished: the checkpoint and report hold everything
    acc = report.get("test", {}).get("accuracy")
    print(
        f"wrote {ckpt} ({ckpt.stat().st_size / 1e6:.2f} MB), best epoch {result.best_epoch}, "
        f"{train_seconds:.0f} s training" + (f", test accuracy {acc:.4f}" if acc is not None else "")
    )
    return 0
