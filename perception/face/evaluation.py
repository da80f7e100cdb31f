"""Face-CNN evaluation: accuracy reports on labelled faces and their confusion-matrix plots."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from perception.face.inference import FaceClassifier
from perception.face.network import FaceCNN
from perception.io import write_text
from perception.streams.face import N_CLASSES
from perception.streams.fer2013 import LabeledFaces
from perception.thesis import FER_CLASSES, NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS

__all__ = ["evaluate", "plot_confusion", "save_report"]

_GROUPS = {
    "positive": POSITIVE_EMOTIONS,
    "negative": NEGATIVE_EMOTIONS,
    "neutral": (FER_CLASSES.index("neutral"),),
}


def evaluate(model: FaceCNN | FaceClassifier, data: LabeledFaces) -> dict[str, Any]:
    """Accuracy report of a model on labelled faces.

    Returns:
        A JSON-ready dict: ``n``, ``accuracy``, ``per_class`` (name -> ``{"accuracy", "support"}``),
        ``confusion`` (7x7 counts, rows true class, columns predicted), ``group_accuracy`` (true and
        predicted group agree, groups positive = happy/surprise, negative = angry/disgust/fear/sad,
        neutral), ``positive_group_accuracy`` / ``negative_group_accuracy`` (share of the faces of that
        group predicted into it), ``classes``.
    """
    clf = model if isinstance(model, FaceClassifier) else FaceClassifier(model)
    pred = clf.predict(data.images) if len(data) else np.zeros(0, np.int64)
    y = data.labels
    conf = np.zeros((N_CLASSES, N_CLASSES), np.int64)
    np.add.at(conf, (y, pred), 1)
    group_of = np.empty(N_CLASSES, np.int64)
    for gi, members in enumerate(_GROUPS.values()):
        group_of[list(members)] = gi
    gy, gp = group_of[y], group_of[pred]

    def share(mask: np.ndarray) -> float | None:
        return float(mask.mean()) if mask.size else None

    report: dict[str, Any] = {
        "n": int(len(y)),
        "accuracy": share(pred == y),
        "per_class": {
            name: {"accuracy": share(pred[y == c] == c), "support": int((y == c).sum())}
            for c, name in enumerate(FER_CLASSES)
        },
        "confusion": conf.tolist(),
        "group_accuracy": share(gy == gp),
        "classes": list(FER_CLASSES),
    }
    for gi, name in enumerate(_GROUPS):
        if name != "neutral":
            report[f"{name}_group_accuracy"] = share(gp[gy == gi] == gi)
    return report


def plot_confusion(report: Mapping[str, Any], path: str | Path, title: str = "") -> Path:
    """Save the confusion matrix of an :func:`evaluate` report as a PNG (row-normalised, counts annotated)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    conf = np.asarray(report["confusion"], dtype=np.float64)
    rows = conf.sum(axis=1, keepdims=True)
    norm = np.divide(conf, rows, out=np.zeros_like(conf), where=rows > 0)
    fig, ax = plt.subplots(figsize=(6.4, 5.6), dpi=100)
    im = ax.imshow(norm, vmin=0, vmax=1, cmap="Blues")
    classes = report.get("classes", FER_CLASSES)
    ax.set_xticks(range(len(classes)), classes, rotation=45, ha="right")
    ax.set_yticks(range(len(classes)), classes)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    for i in range(conf.shape[0]):
        for j in range(conf.shape[1]):
            if conf[i, j]:
                ax.text(
                    j,
                    i,
                    f"{norm[i, j]:.2f}\n{int(conf[i, j])}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white" if norm[i, j] > 0.5 else "black",
                )
    acc = report.get("accuracy")
    ax.set_title(f"{title} accuracy {acc:.4f} (n={report.get('n')})".strip() if acc is not None else title)
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def save_report(
    report: Mapping[str, Any], out_dir: str | Path, name: str, title: str = ""
) -> tuple[Path, Path]:
    """Write an :func:`evaluate` report to ``out_dir/<name>.json`` and its ``<name>_confusion.png``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    json_path = out_dir / f"{name}.json"
    write_text(json_path, json.dumps(report, indent=2) + "\n")
    return json_path, plot_confusion(report, out_dir / f"{name}_confusion.png", title)
