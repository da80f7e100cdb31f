r"""Train the body-mood network on the real-motion corpus (training split; early stopping on validation).

Usage::

    .venv/bin/python experiments/train_body_mood.py --bandai /work/data/bandai/dataset-1 \\
        --out assets/weights --name body_mood_bandai [--seed 0]
    # leave-one-content-out predictions (epochs = the shipped run's best epoch, no test-time choice):
    .venv/bin/python experiments/train_body_mood.py --bandai /work/data/bandai/dataset-1 \\
        --loco experiments/results/body_mood_real/loco_net.json

Classes: happy, sad, angry, normal (the four core styles; the extra styles are not used). Each 100 ms step of a
clip is one window (its last 2 s); training clips also enter mirrored left-right. One torch thread.
Writes ``NAME.pt`` (a state_dict, ``torch.load(weights_only=True)``), ``NAME.json`` (config, provenance, the
curve's numbers) and ``NAME_training.png``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import time
import zlib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import torch  # noqa: E402

from perception import SkeletonSequence, read_skeleton  # noqa: E402
from perception.body_mood import (  # noqa: E402
    BODY_CLASSES,
    BodyMoodConfig,
    BodyMoodModel,
    mirror_sequence,
    read_corpus,
    step_joints,
    train_body_mood,
    windows,
)
from perception.io import write_text  # noqa: E402
try:  # the noise model's module moved between releases
    from perception.synthetic.kinect_noise import KinectNoise, KinectNoiseProcess
except ImportError:  # pragma: no cover
    from perception.synthetic.kinect_noise import KinectNoise, KinectNoiseProcess  # noqa: E402
from seamless_sim.provenance import source_state  # noqa: E402


def clip_windows(clips: list, root: Path, mirror: bool) -> dict[str, list[tuple[np.ndarray, np.ndarray]]]:
    """Per clip id: [(windows, labels)] (plus the mirrored copy when ``mirror``); failing files are skipped."""
    out = {}
    for c in clips:
        try:
            seq = read_skeleton(c.path(root))
        except Exception as exc:  # noqa: BLE001 - a failing file is noted, the rest goes on
            print(f"skipped {c.id}: {exc}", file=sys.stderr)
            continue
        parts = []
        for s in [seq, mirror_sequence(seq)] if mirror else [seq]:
            sj = step_joints(s)
            steps = np.flatnonzero(sj.valid)
            parts.append(
                (windows(sj, steps), np.full(len(steps), BODY_CLASSES.index(c.style), dtype=np.int64))
            )
        out[c.id] = parts
    return out


def with_kinect_noise(seq: SkeletonSequence, clip_id: str, seed: int) -> SkeletonSequence:
    """The clip plus the Kinect noise model fitted to real recordings, seeded by (seed, clip id)."""
    rng = np.random.default_rng([seed, zlib.crc32(clip_id.encode())])
    noise = KinectNoiseProcess(KinectNoise.fitted(), rng).sample(len(seq))
    return SkeletonSequence(seq.t, np.asarray(seq.xyz) + noise, seq.tracked)


def stack(wins: dict, ids: list[str]) -> tuple[list, list]:
    xs, ys = [], []
    for i in ids:
        for x, y in wins.get(i, []):
            xs.append(x)
            ys.append(y)
    return xs, ys


def plot_curve(history: list[dict], best: int, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ep = [h["epoch"] for h in history]
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
    ax[0].plot(ep, [h["train_loss"] for h in history], label="train")
    ax[0].plot(ep, [h["val_loss"] for h in history], label="validation")
    ax[0].axvline(best, color="0.5", ls="--", lw=1, label=f"kept (epoch {best})")
    ax[0].set_xlabel("epoch")
    ax[0].set_ylabel("class-balanced cross-entropy")
    ax[0].legend(fontsize=8)
    ax[1].plot(ep, [h["val_step_accuracy"] for h in history], color="tab:green")
    ax[1].axvline(best, color="0.5", ls="--", lw=1)
    ax[1].set_xlabel("epoch")
    ax[1].set_ylabel("validation step accuracy (4 classes)")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bandai", type=Path, required=True, help="folder with the dataset-1_*.bvh files")
    ap.add_argument("--corpus", type=Path, default=ROOT / "experiments/data/body_corpus.json")
    ap.add_argument("--out", type=Path, default=ROOT / "assets/weights")
    ap.add_argument("--name", default="body_mood_bandai")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--loco", type=Path, default=None,
                    help="instead: leave-one-content-out predictions, written to this JSON")  # fmt: skip
    args = ap.parse_args()
    torch.set_num_threads(1)
    t_start = time.time()
    clips, index = read_corpus(args.corpus)
    core = [c for c in clips if c.core]
    cfg = BodyMoodConfig(seed=args.seed)
    if args.loco is not None:
        return run_loco(args, core, index, cfg, t_start)
    train_ids = [c.id for c in core if c.split == "train"]
    val_ids = [c.id for c in core if c.split == "validation"]
    wins = clip_windows([c for c in core if c.split == "train"], args.bandai, cfg.mirror)
    wins.update(clip_windows([c for c in core if c.split == "validation"], args.bandai, False))
    res = train_body_mood(stack(wins, train_ids), stack(wins, val_ids), cfg, progress=True)
    meta = {
        "classes": list(BODY_CLASSES),
        "source": index["licences"]["bandai-namco-research-motiondataset-1"]["attribution"],
        "licence": index["licences"]["bandai-namco-research-motiondataset-1"]["name"],
        "corpus_index": "experiments/data/body_corpus.json",
        "split": {"train": index["splits"]["train"], "validation (early stopping)": index["splits"]["validation"]},
        "train_clips": len([i for i in train_ids if i in wins]),
        "train_windows": int(sum(len(y) for y in stack(wins, train_ids)[1])),
        "best_epoch": res.best_epoch,
        "history": res.history,
        "seconds": time.time() - t_start,
        "threads": 1,
        "date": datetime.date.today().isoformat(),
        "command": "experiments/train_body_mood.py " + " ".join(sys.argv[1:]),
        "code": source_state(ROOT),
    }  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    BodyMoodModel(res.model, cfg, meta).save(args.out / f"{args.name}.pt")
    plot_curve(res.history, res.best_epoch, args.out / f"{args.name}_training.png",
               f"body-mood network on real mocap (train: {len(train_ids)} clips, validation: {len(val_ids)})")  # fmt: skip
    best = res.history[res.best_epoch - 1]
    print(f"best epoch {res.best_epoch}: val loss {best['val_loss']:.4f}, val step accuracy "
          f"{best['val_step_accuracy']:.3f}; {time.time() - t_start:.0f} s -> {args.out / args.name}.pt")  # fmt: skip
    return 0


def run_loco(args: argparse.Namespace, core: list, index: dict, cfg: BodyMoodConfig, t_start: float) -> int:
    """Train once per held-out emotional content (fixed epochs) and predict its clips."""
    shipped = json.loads((args.out / f"{args.name}.json").read_text())
    epochs = int(shipped["meta"]["best_epoch"])
    styles = {"happy", "sad", "angry"}
    contents = sorted({c.content for c in core if c.style in styles})
    wins = clip_windows(core, args.bandai, cfg.mirror)
    plain = clip_windows(core, args.bandai, False)
    preds: dict[str, list] = {}
    noisy: dict[str, list] = {}
    for k, held in enumerate(contents):
        train_ids = [c.id for c in core if c.content != held]
        res = train_body_mood(stack(wins, train_ids), None, cfg, epochs=epochs)
        model = BodyMoodModel(res.model, cfg)
        for c in core:
            if c.content == held and c.id in plain:
                preds[c.id] = model.predict_windows(plain[c.id][0][0]).tolist()
                _, p = model.proba(with_kinect_noise(read_skeleton(c.path(args.bandai)), c.id, cfg.seed))
                noisy[c.id] = p.tolist()
        print(f"[{k + 1}/{len(contents)}] held out {held}: {sum(c.content == held for c in core)} clips "
              f"({time.time() - t_start:.0f} s)")  # fmt: skip
    out = {"command": "experiments/train_body_mood.py " + " ".join(sys.argv[1:]), "epochs": epochs,
           "classes": list(BODY_CLASSES), "contents": contents, "seed": cfg.seed,
           "note": "each clip predicted by a network trained on every other content (all splits), "
                   "for the fixed number of epochs the shipped run chose on its validation split",
           "proba": preds, "proba_kinect_noise": noisy, "seconds": time.time() - t_start}  # fmt: skip
    write_text(args.loco, json.dumps(out) + "\n")
    print(f"wrote {args.loco}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
