"""Live perception on one core: frames/s and frame-to-mood latency of a video, with or without skeletons.

Writes ``experiments/results/live/live.json``. Method and numbers: ``docs/live_and_view.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PHOTO = ROOT / "tests" / "data" / "faces" / "astronaut.png"  # a real smiling face (public domain)


def _pin(cpu: int) -> str:
    """Run this process (and the threads it starts) on one core, with one torch and one OpenCV thread."""
    import cv2
    import torch

    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {cpu})
    torch.set_num_threads(1)
    cv2.setNumThreads(1)
    return f"cpu {cpu}" if hasattr(os, "sched_setaffinity") else "not pinned (no sched_setaffinity)"


def make_video(path: Path, kind: str, seconds: float, size: tuple[int, int], seed: int) -> Path:
    """A 30 Hz MJPG video: the real photo drifting over a noisy background, or synthetic cartoon scenes."""
    import cv2

    rng = np.random.default_rng(seed)
    w, h = size
    n = int(round(seconds * 30))
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (w, h))
    if kind == "photo":
        face = cv2.imread(str(PHOTO), cv2.IMREAD_GRAYSCALE)
        side = int(0.45 * h)
        face = cv2.resize(face, (side, side), interpolation=cv2.INTER_AREA)
        for i in range(n):
            frame = np.full((h, w), 110, np.uint8)
            x = int((w - side) / 2 + 0.15 * w * np.sin(2 * np.pi * i / 150))
            y = int((h - side) / 2 + 0.05 * h * np.sin(2 * np.pi * i / 90))
            frame[y : y + side, x : x + side] = face
            frame = np.clip(frame + rng.normal(0, 4, frame.shape), 0, 255).astype(np.uint8)
            out.write(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR))
    else:
        from perception.synthetic import FaceTraits, render_scene

        traits = FaceTraits.sample(rng, expressiveness=0.9)
        for i in range(n):
            expression = 3 if (i // 90) % 2 == 0 else 6  # happy for 3 s, neutral for 3 s, ...
            img, _ = render_scene(traits, expression, rng, frame_size=(h, w), face_size=0.45 * h)
            out.write(cv2.cvtColor(img, cv2.COLOR_GRAY2BGR))
    out.release()
    return path


class _Sender:
    """A synthetic person's skeleton over UDP: at 30 Hz wall time, or frame k once video frame k was read."""

    def __init__(self, port: int, n_frames: int, seed: int, *, follow_video: bool) -> None:
        from perception.synthetic import SyntheticPerson

        person = SyntheticPerson(np.random.default_rng(seed), face_images=False)
        self.seq = person.record(np.zeros(int(np.ceil(n_frames / 3)) + 30, dtype=np.int64)).skeleton
        self.port, self.n, self.follow = port, n_frames, follow_video
        self.read = 0
        self.cond = threading.Condition()
        self.stop = threading.Event()
        self.sent = 0
        self.thread = threading.Thread(target=self._run, daemon=True)

    def frame_read(self, n_read: int) -> None:
        with self.cond:
            self.read = n_read
            self.cond.notify()

    def _run(self) -> None:
        from perception.live import format_skeleton_message

        seq = self.seq
        start = time.perf_counter()
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            for k in range(min(self.n, len(seq))):
                if self.stop.is_set():
                    return
                t = k / 30.0
                if self.follow:
                    with self.cond:
                        while self.read < k + 1 and not self.stop.is_set():
                            self.cond.wait(0.1)
                else:
                    delay = start + t - time.perf_counter()
                    if delay > 0:
                        time.sleep(delay)
                sock.sendto(format_skeleton_message(t, seq.xyz[k], seq.tracked[k]), ("127.0.0.1", self.port))
                self.sent += 1


def run_once(video: Path, checkpoint: str, *, pace: bool, body: bool, seed: int) -> dict[str, Any]:
    """One live session over ``video``, with a UDP skeleton stream or face only; its stats and final mood."""
    from perception.estimator import MoodEstimator
    from perception.face import FaceClassifier
    from perception.hmm import MoodHMM
    from perception.live import (
        FaceChannel,
        LivePerception,
        SkeletonChannel,
        UdpSkeletonSource,
        VideoSource,
        run_live,
    )

    clf = FaceClassifier.load(checkpoint, num_threads=1)
    src = VideoSource(str(video))
    n_frames = int(round(src._cap.get(7)))  # CAP_PROP_FRAME_COUNT
    udp = UdpSkeletonSource("127.0.0.1", 0) if body else None
    sender = _Sender(udp.address[1], n_frames, seed, follow_video=not pace) if udp is not None else None
    channel = SkeletonChannel(udp, resync_after=2.0 if pace else None) if udp is not None else None
    live = LivePerception(MoodEstimator(MoodHMM(), clf, t0=0.0), faces=FaceChannel(clf), body=channel)
    if sender is not None:
        sender.thread.start()
    cpu0 = time.process_time()
    try:
        res = run_live(live, src, pace=pace, on_frame=sender.frame_read if sender is not None else None)
        cpu = time.process_time() - cpu0
    finally:
        if sender is not None:
            sender.stop.set()
            sender.frame_read(10**9)
            sender.thread.join(5)
        src.close()
        if udp is not None:
            udp.close()
    hist = live.estimator.history()
    res["cpu_s"] = cpu  # this process's CPU time (all its threads, pinned to one core)
    res["frames_per_cpu_s"] = res["frames"] / cpu if cpu > 0 else None
    res["skeleton_sent"] = sender.sent if sender is not None else 0
    res["video_frames"] = n_frames
    res["body_valid_share"] = float(np.mean(hist.states >= 0)) if len(hist) else 0.0
    res["filtered_positive_share"] = float(np.mean(hist.p_positive >= 0.5)) if len(hist) else 0.0
    return res


def reference_stages(video: Path, checkpoint: str) -> dict[str, float]:
    """Rate of each stage alone on the same video, per CPU second: decoding, the Haar search, the CNN."""
    import cv2

    from perception.face import FaceClassifier
    from perception.live import FaceChannel

    clf = FaceClassifier.load(checkpoint, num_threads=1)
    ch = FaceChannel(clf)
    frames = []
    cap = cv2.VideoCapture(str(video))
    c0 = time.process_time()
    while True:
        ok, f = cap.read()
        if not ok:
            break
        frames.append(f)
    decode = len(frames) / (time.process_time() - c0)
    cap.release()
    grays = [cv2.cvtColor(f, cv2.COLOR_BGR2GRAY) for f in frames]
    c0 = time.process_time()
    boxes = [ch._detect(g) for g in grays]
    haar = len(grays) / (time.process_time() - c0)
    c0 = time.process_time()
    for g in grays[:30]:
        ch.detector.detect(g)
    haar_full = min(len(grays), 30) / (time.process_time() - c0)
    cnn = float("nan")
    first = next((i for i, b in enumerate(boxes) if b is not None), None)
    if first is not None:
        crop = ch.detector.crop(grays[first], boxes[first])
        c0 = time.process_time()
        for _ in range(200):
            clf.predict_proba(crop[None])
        cnn = 200 / (time.process_time() - c0)
    return {"decode_per_cpu_s": decode, "haar_per_cpu_s": haar, "haar_full_size_per_cpu_s": haar_full,
            "cnn_crops_per_cpu_s": cnn}  # fmt: skip


def _summary(run: dict[str, Any]) -> str:
    """One line of a run: rates, the same run's stage rates, latencies, counters."""
    ref, fp, lat = run["reference"], run["frame_processing_s"], run["evidence_to_mood_s"]
    sk = run.get("skeleton", {"accepted": 0, "late": 0})
    return (
        f"{run['video']:9s} {run['mode']:30s} {run['fps']:5.1f} frames/s wall, "
        f"{run['frames_per_cpu_s']:5.1f} per CPU second = {run['cpu_rate_vs_decode']:.3f} x decoding alone "
        f"({ref['decode_per_cpu_s']:.0f}/s; "
        f"Haar {ref['haar_per_cpu_s']:.1f}/s, at full size {ref['haar_full_size_per_cpu_s']:.1f}/s; "
        f"CNN {ref['cnn_crops_per_cpu_s']:.0f} crops/s); frame processing p50 {_ms(fp, 'p50')} ms p95 "
        f"{_ms(fp, 'p95')} ms; frame to mood p50 {lat['p50']:.2f} s p95 {lat['p95']:.2f} s; "
        f"skipped {run['video_frames_skipped']}; skeleton sent {run['skeleton_sent']}, used "
        f"{sk['accepted']}, late {sk['late']}; faces {run['faces_detected']}/{run['frames']}; "
        f"positive {run['filtered_positive_share']:.0%}"
    )


def _rel(path: Path) -> str:
    """A path relative to the repository where it lies inside it."""
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def _ms(p: dict[str, Any], key: str) -> str:
    return "-" if p[key] is None else f"{1e3 * p[key]:.1f}"


def main(argv: list[str] | None = None) -> int:
    """Make the videos, run each at native rate and as fast as possible, print and save the numbers."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=HERE / "results" / "live")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seconds", type=float, default=20.0, help="video length [s]")
    ap.add_argument("--size", default="640x480", help="video frame size WxH [px]")
    ap.add_argument("--videos", default="photo,synthetic", help="photo (a real face) and/or synthetic")
    ap.add_argument("--cpu", type=int, default=0, help="core to pin the run to")
    args = ap.parse_args(argv)
    w, h = (int(v) for v in args.size.lower().split("x"))
    size = (w, h)
    pinned = _pin(args.cpu)
    from perception.io import write_text
    from perception.states import LATENCY

    results: dict[str, Any] = {
        "config": {
            **{k: _rel(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
            "pinned": pinned,
        },
        "host": {"machine": platform.machine(), "python": platform.python_version(), "cpus": os.cpu_count()},
        "started": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
        "load_average_at_start": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "body_state_delay_s": LATENCY,
        "runs": [],
    }
    checkpoints = {"photo": "fer2013", "synthetic": "synthetic"}
    with tempfile.TemporaryDirectory() as tmp:
        for kind in args.videos.split(","):
            video = make_video(Path(tmp) / f"{kind}.avi", kind, args.seconds, size, args.seed)
            ref = reference_stages(video, checkpoints[kind])
            for pace, body in ((False, True), (True, True), (True, False)):
                res = run_once(video, checkpoints[kind], pace=pace, body=body, seed=args.seed)
                mode = ("native rate" if pace else "as fast as possible") + ("" if body else ", face only")
                run = {"video": kind, "checkpoint": checkpoints[kind], "mode": mode, "reference": ref, **res}
                run["cpu_rate_vs_decode"] = res["frames_per_cpu_s"] / ref["decode_per_cpu_s"]
                results["runs"].append(run)
                print(_summary(run), flush=True)
    results["finished"] = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
    results["load_average_at_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    args.out.mkdir(parents=True, exist_ok=True)
    path = write_text(args.out / "live.json", json.dumps(results, indent=1))
    print(f"body-state delay (the 2 s direction-change window): {LATENCY:.2f} s of the frame-to-mood latency")
    print(f"results: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
