r"""Face CNN on real faces: FER2013 accuracy, the Haar detector + crop on real faces, portraits, speed.

Four parts, each written to ``--out`` (JSON with the configuration and the command, PNGs):

* **accuracy** (``accuracy.json``, ``<name>_confusion.png``): every ``--checkpoint`` (file or shipped name) on
  the ``--split`` of a FER2013 csv or image-folder tree (default PrivateTest, the reported test split; no
  shipped model was trained or selected on it): 7-class accuracy, per-class recall, the confusion matrix, and
  the accuracy of the thesis' valence groups (positive = happy, surprise; negative = angry, disgust, fear,
  sad; neutral), the only thing the mood model reads. With and without test-time flip averaging.
* **detection** (``detection.json``, ``detection.png``): how the thesis pipeline (OpenCV Haar cascade, largest
  face, crop, 48x48 ``INTER_AREA``) frames real faces compared with FER2013's own crops. Each FER2013 face is
  enlarged 4x (bicubic) and put in the middle of a 2x larger frame (borders replicated), the detector runs
  on the frame, and the crop grown by each ``--margins`` value is classified. The margin is chosen on
  PublicTest (``--detect-n`` faces) and reported on PrivateTest: it becomes the checkpoint's ``crop_margin``,
  which ``seamless-sim perceive`` applies to camera frames.
* **portraits** (``portraits.json``, ``portraits.png``): ``--portraits DIR``, real photographs (for example
  the example images of the face_recognition repository): faces found per image and each checkpoint's
  reading of the largest face. No labels: a look, not a benchmark.
* **speed** (``speed.json``): images/s of each checkpoint through ``FaceClassifier`` at batch 1 and 64, one
  torch thread (as the game runs it), in the same process.

Usage (the committed results)::

    .venv/bin/python experiments/face_real.py --data DIR/fer2013 --portraits DIR/portraits \
        --out experiments/results/face_real
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import cv2  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from tqdm import tqdm  # noqa: E402

from perception.face import (
    FaceClassifier,
    FaceCNN,
    LabeledFaces,
    evaluate,
    plot_confusion,
    read_fer2013,
    set_checkpoint_meta,
)  # noqa: E402
from perception.io import write_text  # noqa: E402
from perception.streams.face import IMAGE_SUFFIXES, FaceDetector, to_gray  # noqa: E402
from perception.thesis import FER_CLASSES  # noqa: E402
from seamless_sim.provenance import source_state  # noqa: E402

DEFAULT_OUT = Path(__file__).parent / "results" / "face_real"
_UPSCALE = 4  # a 48 px face becomes 192 px, a typical webcam face size at 1-2 m
_CANVAS = 2  # frame side / face side


def _write_json(path: Path, doc: dict[str, Any]) -> None:
    write_text(path, json.dumps(doc, indent=2) + "\n")


def _load(name: str, flip: bool | None = None) -> FaceClassifier:
    return FaceClassifier.load(name, num_threads=1, flip=flip)  # a shipped name or a checkpoint file


def _label(name: str) -> str:
    return Path(name).stem if Path(name).suffix else name


def accuracy_part(data: LabeledFaces, names: list[str], out: Path, split: str) -> dict[str, Any]:
    res: dict[str, Any] = {}
    for name in names:
        entry: dict[str, Any] = {}
        for flip in (False, True):
            clf = _load(name, flip=flip)
            rep = evaluate(clf, data)
            entry["flip" if flip else "plain"] = rep
        shipped = bool(_load(name).flip)
        entry["shipped_setting"] = "flip" if shipped else "plain"
        rep = entry[entry["shipped_setting"]]
        plot_confusion(rep, out / f"{_label(name)}_confusion.png", title=f"{_label(name)} on FER2013 {split}")
        res[name] = entry
        recall = ", ".join(f"{c} {rep['per_class'][c]['accuracy']:.2f}" for c in FER_CLASSES)
        print(
            f"{name}: {split} n={rep['n']} accuracy {rep['accuracy']:.4f} "
            f"(plain {entry['plain']['accuracy']:.4f}, flip {entry['flip']['accuracy']:.4f}); "
            f"valence groups {rep['group_accuracy']:.4f}; recall {recall}"
        )
    return res


def _framed(face: np.ndarray) -> np.ndarray:
    big = cv2.resize(face, None, fx=_UPSCALE, fy=_UPSCALE, interpolation=cv2.INTER_CUBIC)
    pad = big.shape[0] * (_CANVAS - 1) // 2
    return cv2.copyMakeBorder(big, pad, pad, pad, pad, cv2.BORDER_REPLICATE)


def _detect_split(
    data: LabeledFaces, clf: FaceClassifier, margins: list[float], n: int, rng: np.random.Generator
) -> dict[str, Any]:
    pick = np.sort(rng.choice(len(data), size=min(n, len(data)), replace=False))
    det = FaceDetector()
    boxes: list[tuple[int, int, int, int] | None] = []
    frames = []
    for i in tqdm(pick, desc="Haar on framed faces", unit="img"):
        frame = _framed(data.images[i])
        frames.append(frame)
        boxes.append(det.detect(frame))
    found = np.array([b is not None for b in boxes])
    labels = data.labels[pick]
    direct = clf.predict(data.images[pick])
    out: dict[str, Any] = {
        "n": int(len(pick)),
        "detected": int(found.sum()),
        "detection_rate": float(found.mean()),
        "direct_accuracy_all": float((direct == labels).mean()),
        "direct_accuracy_detected": float((direct[found] == labels[found]).mean()) if found.any() else None,
        "margins": {},
    }
    face_side = 48 * _UPSCALE
    sizes = np.array([b[2] / face_side for b in boxes if b is not None])
    mid = frames[0].shape[0] / 2
    centre = np.array(
        [
            ((b[0] + b[2] / 2 - mid) / face_side, (b[1] + b[3] / 2 - mid) / face_side)
            for b in boxes
            if b is not None
        ]
    )
    if sizes.size:
        out["box_side_over_fer_side"] = {
            "median": float(np.median(sizes)),
            "p10": float(np.quantile(sizes, 0.1)),
            "p90": float(np.quantile(sizes, 0.9)),
        }
        out["box_centre_offset_over_fer_side"] = {
            "x_median": float(np.median(centre[:, 0])),
            "y_median": float(np.median(centre[:, 1])),
        }
    for m in margins:
        cropper = FaceDetector(margin=m)
        crops = np.stack([cropper.crop(f, b) for f, b in zip(frames, boxes, strict=True) if b is not None])
        pred = clf.predict(crops) if len(crops) else np.zeros(0, np.int64)
        out["margins"][str(m)] = {
            "accuracy_detected": float((pred == labels[found]).mean()) if found.any() else None
        }
    return out


def detection_part(
    splits: dict[str, LabeledFaces], name: str, margins: list[float], n: int, seed: int, out: Path
) -> dict[str, Any]:
    clf = _load(name)
    rng_val, rng_test = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    val = _detect_split(splits["PublicTest"], clf, margins, n, rng_val)
    best = max(margins, key=lambda m: (val["margins"][str(m)]["accuracy_detected"] or 0.0, -m))
    test = _detect_split(splits["PrivateTest"], clf, margins, n, rng_test)
    res = {
        "checkpoint": name,
        "chosen_on": "PublicTest",
        "crop_margin": best,
        "PublicTest": val,
        "PrivateTest": test,
    }
    print(
        f"detection ({name}): Haar finds {test['detection_rate']:.1%} of {test['n']} framed PrivateTest "
        f"faces (PublicTest {val['detection_rate']:.1%}); margin {best} chosen on PublicTest; PrivateTest: "
        f"accuracy on detected crops {test['margins'][str(best)]['accuracy_detected']:.4f} vs FER's crops "
        f"{test['direct_accuracy_detected']:.4f}"
    )
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=100)
    for split, r, style in (("PublicTest (selection)", val, "o-"), ("PrivateTest (report)", test, "s-")):
        ax.plot(margins, [r["margins"][str(m)]["accuracy_detected"] for m in margins], style, label=split)
        ax.axhline(r["direct_accuracy_detected"], ls=":", color=ax.lines[-1].get_color(), lw=1)
    ax.axvline(best, color="k", lw=0.8, ls="--")
    ax.set(
        xlabel="crop margin (fraction of the Haar box side per side)",
        ylabel="7-class accuracy",
        title=f"Haar + crop on real faces ({_label(name)}); dotted: FER's own crops",
    )
    ax.legend(loc="lower left", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "detection.png")
    plt.close(fig)
    return res


def portraits_part(folder: Path, names: list[str], margin: float, out: Path) -> dict[str, Any]:
    det = FaceDetector(margin=margin)
    files = sorted(p for p in folder.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES)
    clfs = {n: _load(n) for n in names}
    rows, crops = [], []
    for f in files:
        img = cv2.imread(str(f), cv2.IMREAD_COLOR)
        if img is None:
            continue
        gray = to_gray(img)
        found = det.detect_all(gray)
        box = max(found, key=lambda b: b[2] * b[3]) if found else None
        row: dict[str, Any] = {"file": str(f.relative_to(folder)), "faces": int(len(found))}
        if box is not None:
            crop = det.crop(gray, box)
            crops.append((f.name, crop))
            for n, clf in clfs.items():
                p = clf.predict_proba(crop[None])[0]
                row[n] = {"top": FER_CLASSES[int(p.argmax())], "p": round(float(p.max()), 3)}
        rows.append(row)
    for r in rows:
        print(
            f"  {r['file']}: {r['faces']} face(s); "
            + ", ".join(f"{n} -> {r[n]['top']} ({r[n]['p']:.2f})" for n in names if n in r)
        )
    if crops:
        cols = min(8, len(crops))
        nrow = -(-len(crops) // cols)
        fig, axes = plt.subplots(nrow, cols, figsize=(1.6 * cols, 2.0 * nrow), dpi=100, squeeze=False)
        for ax in axes.ravel():
            ax.axis("off")
        for ax, (_name, crop), r in zip(
            axes.ravel(), crops, [r for r in rows if names[0] in r], strict=False
        ):
            ax.imshow(crop, cmap="gray", vmin=0, vmax=255)
            ax.set_title("\n".join(f"{_label(n)[:8]}: {r[n]['top']}" for n in names), fontsize=6)
        fig.tight_layout()
        fig.savefig(out / "portraits.png")
        plt.close(fig)
    return {"folder": folder.name, "margin": margin, "images": rows}


def speed_part(names: list[str], seconds: float, seed: int) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    images = rng.integers(0, 256, (64, 48, 48), dtype=np.uint8)
    res: dict[str, Any] = {"torch_threads": 1}
    # The cost of the next-larger network (two convs per block; untrained weights, same speed as trained).
    flip = _load(names[0]).flip
    variants = {n: (lambda n=n: _load(n)) for n in names}
    variants["double_conv_variant"] = lambda: FaceClassifier(FaceCNN(convs_per_block=2), flip=flip)
    for name, make in variants.items():
        clf = make()
        entry = {"flip": clf.flip}
        for batch in (1, 64):
            x = images[:batch]
            clf.predict_proba(x)  # warm up
            n, t0 = 0, time.perf_counter()
            while time.perf_counter() - t0 < seconds:
                clf.predict_proba(x)
                n += batch
            entry[f"batch_{batch}_img_per_s"] = round(n / (time.perf_counter() - t0), 1)
        res[name] = entry
        print(
            f"speed {name} (flip {clf.flip}): batch 1 {entry['batch_1_img_per_s']:.0f} img/s, "
            f"batch 64 {entry['batch_64_img_per_s']:.0f} img/s (1 thread)"
        )
    return res


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, required=True, help="FER2013 csv or image-folder tree")
    parser.add_argument(
        "--checkpoint", action="append", help="file or shipped name (default: fer2013, fer2013_thesis, synthetic)"
    )
    parser.add_argument("--split", default="PrivateTest", choices=("Training", "PublicTest", "PrivateTest"))
    parser.add_argument("--margins", default="0,0.05,0.1,0.15,0.2,0.3", help="crop margins to compare")
    parser.add_argument("--detect-n", type=int, default=1000, help="faces per split in the detection part")
    parser.add_argument("--portraits", type=Path, help="folder of real photographs (optional)")
    parser.add_argument(
        "--record-margin",
        action="store_true",
        help="write the margin chosen on PublicTest into the first checkpoint (meta crop_margin) and record",
    )
    parser.add_argument("--speed-seconds", type=float, default=2.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument(
        "--skip", action="append", default=[], choices=("accuracy", "detection", "portraits", "speed")
    )
    args = parser.parse_args(argv)
    names = args.checkpoint or ["fer2013", "fer2013_thesis", "synthetic"]
    margins = [float(m) for m in args.margins.split(",")]
    args.out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    splits = read_fer2013(args.data, progress=True)
    doc: dict[str, Any] = {
        "command": " ".join([Path(sys.argv[0]).name, *(argv if argv is not None else sys.argv[1:])]),
        "config": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
        "data": {u: len(d) for u, d in splits.items()},
        "source": source_state(),
        "platform": platform.platform(),
        "torch": torch.__version__,
    }
    if "accuracy" not in args.skip:
        doc["accuracy"] = accuracy_part(splits[args.split], names, args.out, args.split)
        _write_json(args.out / "accuracy.json", doc)
    margin = 0.0
    if "detection" not in args.skip:
        det = detection_part(splits, names[0], margins, args.detect_n, args.seed, args.out)
        margin = det["crop_margin"]
        if args.record_margin:
            ckpt = Path(_load(names[0]).meta["path"])
            set_checkpoint_meta(
                ckpt, crop_margin=margin, crop_margin_chosen_by="experiments/face_real.py on PublicTest"
            )
            print(f"recorded crop_margin {margin} in {ckpt}")
        _write_json(
            args.out / "detection.json", {**{k: doc[k] for k in ("command", "config", "source")}, **det}
        )
    if args.portraits is not None and "portraits" not in args.skip:
        por = portraits_part(args.portraits, names, margin, args.out)
        _write_json(
            args.out / "portraits.json", {**{k: doc[k] for k in ("command", "config", "source")}, **por}
        )
    if "speed" not in args.skip:
        sp = speed_part(names, args.speed_seconds, args.seed)
        _write_json(args.out / "speed.json", {**{k: doc[k] for k in ("command", "config", "platform")}, **sp})
    print(f"done in {time.perf_counter() - t0:.0f} s; results in {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
