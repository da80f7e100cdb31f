"""Face pipeline throughput: CNN images/s at batch 1 and 64, Haar detection, synthetic rendering.

Every figure is printed next to a reference measured in the same process: the raw ``FaceCNN`` forward pass
(what the :class:`FaceClassifier` wrapper costs on top) and the 30 Hz camera rate (how many times real time).
Results go to ``--out`` as JSON (with the configuration).

    flock /tmp/seamless-train.lock .venv/bin/python experiments/bench_face.py --out out/bench_face
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

CAMERA_HZ = 30.0


def _rate(fn: Callable[[], object], items: int, min_seconds: float) -> float:
    """Items per second of ``fn`` (which handles ``items`` items), best of repeated timed blocks."""
    fn()  # warm up
    best = 0.0
    t_end = time.perf_counter() + min_seconds
    while True:
        reps, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < min_seconds / 5:
            fn()
            reps += 1
        best = max(best, reps * items / (time.perf_counter() - t0))
        if time.perf_counter() > t_end:
            return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--checkpoint", type=Path, default=None, help="face CNN checkpoint (default: shipped)"
    )
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's choice)")
    parser.add_argument("--seconds", type=float, default=2.0, help="timing length per figure [s]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent.parent / "out" / "bench_face")
    args = parser.parse_args()

    import torch

    from perception.face import FaceClassifier
    from perception.streams.face import FaceDetector
    from perception.synthetic import (
        FaceTraits,
        SyntheticFace,
        render_scene,
        synthetic_face_dataset,
    )

    if args.threads is not None:
        torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    clf = FaceClassifier.load(args.checkpoint)
    images, _ = synthetic_face_dataset(64, rng)
    results: dict[str, object] = {
        "config": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()}
        | {"checkpoint": str(clf.meta.get("path"))},
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "platform": platform.platform(),
        "processor": platform.processor(),
    }
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, checkpoint {clf.meta.get('path')}")
    print(f"{'figure':<44} {'items/s':>10} {'reference':>10} {'ratio':>7}")

    def row(name: str, rate: float, ref: float, ref_name: str) -> None:
        results[name] = {
            "per_second": rate,
            "reference": ref_name,
            "reference_per_second": ref,
            "ratio": rate / ref,
        }
        print(f"{name:<44} {rate:>10.1f} {ref:>10.1f} {rate / ref:>7.2f}  ({ref_name})")

    model = clf.model
    for batch in (1, 64):
        x = images[:batch]
        xt = torch.from_numpy(x.astype(np.float32)).unsqueeze(1)

        def raw(xt: torch.Tensor = xt) -> None:
            with torch.inference_mode():
                model(xt)

        raw_rate = _rate(raw, batch, args.seconds)
        wrapped = _rate(lambda x=x: clf.predict_proba(x), batch, args.seconds)
        row(f"cnn images/s batch {batch} (FaceClassifier)", wrapped, raw_rate, "raw FaceCNN forward")
        row(f"cnn images/s batch {batch} vs camera", wrapped, CAMERA_HZ, "30 Hz camera")

    det = FaceDetector()
    frame, _ = render_scene(FaceTraits.sample(rng), 3, rng)
    row(
        "haar detect+crop frames/s (320x240)",
        _rate(lambda: det(frame), 1, args.seconds),
        CAMERA_HZ,
        "30 Hz camera",
    )

    face = SyntheticFace(np.random.default_rng(args.seed))
    row(
        "synthetic faces rendered/s (100 ms chunks)",
        _rate(lambda: face.step(0, 0.1), 3, args.seconds),
        CAMERA_HZ,
        "30 Hz camera",
    )
    scores_only = SyntheticFace(np.random.default_rng(args.seed), images=False)
    row(
        "synthetic score vectors/s (100 ms chunks)",
        _rate(lambda: scores_only.step(0, 0.1), 3, args.seconds),
        CAMERA_HZ,
        "30 Hz camera",
    )

    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "bench_face.json"
    path.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
