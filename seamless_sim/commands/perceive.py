"""``seamless-sim perceive``: body-state and mood timeline of recordings, synthetic people or live input."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path
from typing import Any

HELP = (
    "print (and optionally plot, or show in rerun) the body-state and mood timeline of a recording, a "
    "synthetic person, or live: a camera, stream or video and a skeleton stream (docs/live_and_view.md)"
)

_log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    parser.add_argument(
        "file",
        nargs="?",
        type=Path,
        help="skeleton recording: NTU RGB+D .skeleton, Kinect V2 CSV, BVH, Azure Kinect / Orbbec body "
        "tracking JSON, MediaPipe Pose JSON/CSV, or the project's own .npz / .csv",
    )
    parser.add_argument(
        "--face",
        type=Path,
        metavar="PATH",
        help="face stream on the same clock: a video, an image folder (needs --face-fps) or a faces .npz",
    )
    parser.add_argument(
        "--face-fps", type=float, help="frame rate of --face [Hz] (image folders; videos without one)"
    )
    parser.add_argument(
        "--synthetic",
        choices=("positive", "negative"),
        help="instead of FILE, record a seeded synthetic person telling a positive or negative story",
    )
    parser.add_argument(
        "--duration",
        type=float,
        help="--synthetic: length [s] (default 10); live: stop after this long [s] (default: at the end of "
        "the "
        "video or pipe, or Ctrl-C)",
    )
    parser.add_argument("--seed", type=int, default=0, help="--synthetic: random seed (default 0)")
    parser.add_argument(
        "--checkpoint",
        help="face CNN: a checkpoint file or a shipped name (default: 'fer2013', the real-camera model, for "
        "recordings; 'synthetic' for --synthetic, whose faces are cartoons)",
    )
    parser.add_argument(
        "--window", type=int, default=10, help="face window of the transitions [steps of 100 ms]"
    )
    parser.add_argument("--plot", type=Path, metavar="PNG", help="also save the timeline as a PNG plot")
    parser.add_argument("--json", type=Path, metavar="FILE", help="also save the per-step timeline as JSON")
    parser.add_argument(
        "--rrd", type=Path, metavar="FILE", help="also write a rerun view of perception (.rrd)"
    )
    parser.add_argument("--spawn", action="store_true", help="also show the rerun view in a new viewer")
    live = parser.add_argument_group("live perception (instead of FILE; the protocol: docs/live_and_view.md)")
    live.add_argument(
        "--live",
        metavar="SOURCE",
        help="face channel from a camera index (0), a stream URL (rtsp://..., http://...) or a video file, "
        "played at its own frame rate",
    )
    live.add_argument(
        "--skeleton-udp",
        metavar="HOST:PORT",
        help="body channel: JSON-lines skeleton datagrams received on this address (127.0.0.1:PORT for this "
        "machine only; port 0 picks one and prints it)",
    )
    live.add_argument(
        "--skeleton-stdin",
        action="store_true",
        help="body channel: JSON-lines skeleton messages on standard input",
    )
    live.add_argument(
        "--as-fast-as-possible",
        action="store_true",
        help="--live video file: do not wait for each frame's time (benchmarks; the timeline is the same)",
    )
    live.add_argument(
        "--jsonl",
        action="store_true",
        help="live: print one JSON object per 100 ms step (and a last one with the summary) instead of the "
        "status line",
    )


def _mood_char(m: int) -> str:
    return "+" if m == 0 else "-"


def _face_char(row: Any) -> str:
    from perception.thesis import NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS

    if not row.any():
        return "."
    top = int(row.argmax())
    if top in POSITIVE_EMOTIONS:
        return "p"
    if top in NEGATIVE_EMOTIONS:
        return "n"
    return "o"  # neutral


def timeline_lines(est: Any, per_line: int = 10) -> list[str]:
    """Text timeline: one line per second (10 steps): time, states, face group, filtered and Viterbi mood."""
    from perception.thesis import BODY_STATES

    lines = [
        "body: A..J per 100 ms, '-' no data; face: p positive, n negative, o neutral, '.' none; "
        "mood: + positive, - negative",
        f"{'t [s]':>8}  {'body':<{per_line}}  {'face':<{per_line}}  {'filtered':<{per_line}}  "
        f"{'viterbi':<{per_line}}  P(pos)",
    ]
    for a in range(0, len(est), per_line):
        b = min(a + per_line, len(est))
        body = "".join(BODY_STATES[s] if s >= 0 else "-" for s in est.states[a:b].tolist())
        face = "".join(_face_char(r) for r in est.face[a:b])
        filt = "".join(_mood_char(m) for m in est.mood[a:b].tolist())
        vit = "".join(_mood_char(m) for m in est.path[a:b].tolist())
        lines.append(
            f"{est.t[a]:8.1f}  {body:<{per_line}}  {face:<{per_line}}  {filt:<{per_line}}  "
            f"{vit:<{per_line}}  {float(est.p_positive[a:b].mean()):.2f}"
        )
    return lines


def summary(est: Any, truth: Any = None) -> dict[str, Any]:
    """Shares of positive steps and the clip's majority mood (Viterbi)."""
    import numpy as np

    n = len(est)
    out: dict[str, Any] = {
        "steps": n,
        "duration_s": round(n * 0.1, 3),
        "body_valid_share": float(np.mean(est.states >= 0)) if n else 0.0,
        "face_share": float(np.mean(est.face.any(axis=1))) if n else 0.0,
        "filtered_positive_share": float(np.mean(est.mood == 0)) if n else 0.0,
        "viterbi_positive_share": float(np.mean(est.path == 0)) if n else 0.0,
    }
    out["mood"] = "positive" if out["viterbi_positive_share"] >= 0.5 else "negative"
    if truth is not None and n:
        out["filtered_accuracy"] = float(np.mean(est.mood == truth))
        out["viterbi_accuracy"] = float(np.mean(est.path == truth))
    return out


def plot_timeline(est: Any, path: Path, title: str = "", truth: Any = None) -> Path:
    """Save the state/face/mood timeline as a PNG (matplotlib, Agg), written atomically.

    Top: the body state of each 100 ms step, orange where the person moves (A-D), blue where still (E-J).
    Middle: the face CNN's top score, up for a positive emotion, down for a negative one. Bottom: the filtered
    P(positive), the Viterbi path and, for synthetic input, the true mood.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from perception.io import atomic_write
    from perception.thesis import BODY_STATE_TABLE, BODY_STATES, NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS

    mobile = np.array([r.condition.get("motion") == "mobile" for r in BODY_STATE_TABLE])
    t = est.t
    fig, axes = plt.subplots(
        3, 1, figsize=(11, 6.8), sharex=True, gridspec_kw={"height_ratios": [2, 1.2, 1.5]}
    )
    ok = est.states >= 0
    moving = np.zeros(len(est.states), dtype=bool)
    moving[ok] = mobile[est.states[ok]]
    letters = "".join(np.array(BODY_STATES)[mobile])
    still = "".join(np.array(BODY_STATES)[~mobile])
    axes[0].scatter(t[ok & moving], est.states[ok & moving], s=6, c="tab:orange",
                    label=f"mobile ({letters[0]}-{letters[-1]})")  # fmt: skip
    axes[0].scatter(t[ok & ~moving], est.states[ok & ~moving], s=6, c="tab:blue",
                    label=f"immobile ({still[0]}-{still[-1]})")  # fmt: skip
    axes[0].set_yticks(range(len(BODY_STATES)), BODY_STATES)
    axes[0].set_ylim(-0.5, len(BODY_STATES) - 0.5)
    axes[0].set_ylabel("body state (per 100 ms step)")
    axes[0].invert_yaxis()
    axes[0].legend(loc="upper right", fontsize=7, title="body", title_fontsize=7)
    conf = est.face.max(axis=1)
    top = est.face.argmax(axis=1)
    has = est.face.any(axis=1)
    pos = has & np.isin(top, POSITIVE_EMOTIONS)
    neg = has & np.isin(top, NEGATIVE_EMOTIONS)
    axes[1].vlines(t[pos], 0, conf[pos], color="tab:green", lw=1, label="positive face")
    axes[1].vlines(t[neg], 0, -conf[neg], color="tab:red", lw=1, label="negative face")
    axes[1].axhline(0, color="k", lw=0.5)
    axes[1].set_ylim(-1.05, 1.05)
    axes[1].set_ylabel("face CNN confidence\n(+ positive / - negative group)", fontsize=8)
    axes[1].legend(loc="upper right", fontsize=7)
    axes[2].plot(t, est.p_positive, color="tab:purple", lw=1, label="filtered P(positive)")
    if est.path is not None:
        axes[2].step(t, 1 - est.path, where="post", color="k", lw=1, alpha=0.7,
                     label="Viterbi (1 = positive)")  # fmt: skip
    if truth is not None:
        axes[2].step(
            t, 1 - np.asarray(truth), where="post", color="tab:green", lw=2, alpha=0.35, label="true mood"
        )
    axes[2].set_ylim(-0.05, 1.05)
    axes[2].set_ylabel("P(positive) / mood\n(1 = positive)", fontsize=8)
    axes[2].set_xlabel("time [s]")
    axes[2].legend(loc="upper right", fontsize=7)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_write(path, "wb") as fh:
            fig.savefig(fh, format="png", dpi=110)
    finally:
        plt.close(fig)
    return path


def _check_input(path: Path, what: str, *, folder_ok: bool = False) -> None:
    """Refuse a missing input, or one that is not a regular file (a FIFO or device would block the reader).

    ``stat`` looks at the path without opening it, so a named pipe is refused at once.
    """
    import os
    import stat

    from seamless_sim.errors import InvalidInputError

    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise InvalidInputError(f"{path}: no such file{' or folder' if folder_ok else ''}") from None
    if stat.S_ISREG(mode) or (folder_ok and stat.S_ISDIR(mode)):
        return
    kind = ("a folder" if stat.S_ISDIR(mode) else "a named pipe (FIFO)" if stat.S_ISFIFO(mode)
            else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode)
            else "not a regular file")  # fmt: skip
    wanted = "a regular file or an image folder" if folder_ok else "a regular file"
    raise InvalidInputError(f"{path}: {what} must be {wanted}, this is {kind}")


def _check_evidence(est: Any, source: str) -> None:
    """Refuse to report a mood that no evidence supports: no usable body step and no face in the recording."""
    from seamless_sim.errors import InvalidInputError

    if len(est) and not (est.states >= 0).any() and not est.face.any():
        raise InvalidInputError(
            f"{source}: no usable evidence: no 100 ms step has enough tracked joints for a body state and "
            "no face was seen, so there is no mood to report"
        )


def run(args: argparse.Namespace) -> int:
    """Estimate and print the timeline."""
    import numpy as np

    from perception.io import prepare_output_file
    from seamless_sim.errors import InvalidInputError

    live = args.live is not None or args.skeleton_udp is not None or args.skeleton_stdin
    if live:
        if args.file is not None or args.synthetic is not None or args.face is not None:
            raise InvalidInputError("live perception (--live, --skeleton-udp, --skeleton-stdin) takes no "
                                    "FILE, "
                                    "--synthetic or --face")  # fmt: skip
        if args.skeleton_udp is not None and args.skeleton_stdin:
            raise InvalidInputError("give one skeleton stream: --skeleton-udp or --skeleton-stdin")
        if args.duration is not None and not (np.isfinite(args.duration) and args.duration > 0):
            raise InvalidInputError(f"--duration must be a positive number of seconds, got {args.duration}")
    else:
        for flag, given in (("--as-fast-as-possible", args.as_fast_as_possible), ("--jsonl", args.jsonl)):
            if given:
                raise InvalidInputError(f"{flag} goes with --live")
        if (args.file is None) == (args.synthetic is None):
            raise InvalidInputError("give either a skeleton FILE or --synthetic positive|negative")
        if args.synthetic is not None and args.face is not None:
            raise InvalidInputError("--face goes with a FILE; --synthetic makes its own face stream")
        if args.duration is None:
            args.duration = 10.0
        if not (np.isfinite(args.duration) and 0.5 <= args.duration <= 3600):
            raise InvalidInputError(f"--duration must be in [0.5, 3600] s, got {args.duration}")
    for target in (args.plot, args.json, args.rrd):  # outputs checked before any work
        if target is not None:
            prepare_output_file(target)
    if live:
        return _run_live(args)
    view = _open_view(args)  # a viewer that cannot start is an error before any work
    try:
        return _perceive(args, view)
    except BaseException:
        if view is not None:
            view.close(keep=False)
        raise


def _open_view(args: argparse.Namespace) -> Any:
    """The rerun view that --rrd / --spawn ask for, or None."""
    if args.rrd is None and not args.spawn:
        return None
    from perception.errors import PerceptionError
    from perception.view import PerceptionView
    from seamless_sim.errors import InvalidInputError

    try:
        return PerceptionView(args.rrd, spawn=args.spawn)
    except PerceptionError as exc:
        raise InvalidInputError(f"--spawn: {exc}") from None


def _perceive(args: argparse.Namespace, view: Any) -> int:
    """A recording or a synthetic person: estimate, print, write the outputs and the view."""
    import numpy as np

    from perception.errors import PerceptionError
    from seamless_sim.errors import InvalidInputError

    try:
        from perception.estimator import MoodEstimator
        from perception.face import FaceClassifier
        from perception.hmm import MoodHMM

        truth = None
        name = args.checkpoint or ("synthetic" if args.synthetic is not None else "fer2013")
        wants_cnn = args.face is not None or args.synthetic is not None or args.checkpoint is not None
        classifier = FaceClassifier.load(name) if wants_cnn else None
        estimator = MoodEstimator(MoodHMM(window=args.window), classifier)
        if args.synthetic is not None:
            from perception.synthetic import SyntheticPerson

            mood = 0 if args.synthetic == "positive" else 1
            person = SyntheticPerson(np.random.default_rng(args.seed))
            rec = person.record(np.full(int(round(args.duration / 0.1)), mood))
            skeleton, faces, truth = rec.skeleton, rec.faces, rec.mood
            title = f"synthetic {args.synthetic} person (seed {args.seed})"
        else:
            from perception.streams.skeleton import read_skeleton

            _check_input(args.file, "skeleton recording")
            skeleton = read_skeleton(args.file)
            faces = None
            if args.face is not None:
                from perception.streams.face import read_faces

                _check_input(args.face, "face stream", folder_ok=True)
                from perception.streams.face import FaceDetector

                # Crop as the checkpoint's training faces were framed (its crop_margin, chosen on FER2013).
                assert classifier is not None
                detector = FaceDetector(margin=float(classifier.meta.get("crop_margin", 0.0)))
                faces = read_faces(args.face, fps=args.face_fps, detector=detector)
            title = str(args.file.name)
        if len(skeleton) == 0:
            raise InvalidInputError(f"{args.file}: the recording has no frames")
        est = estimator.estimate(skeleton, faces)
        if truth is not None:
            truth = truth[: len(est)]
    except PerceptionError as exc:
        raise InvalidInputError(str(exc)) from exc
    _check_evidence(est, str(args.file) if args.file is not None else title)

    for line in timeline_lines(est):
        print(line)
    info = summary(est, truth)
    print(summary_line(info))
    write_outputs(args, est, title, info, truth)
    if view is not None:
        from perception.view import log_estimate

        log_estimate(view.rec, est, skeleton=skeleton, faces=faces, truth=truth, title=title)
        view.close()
        if args.rrd is not None:
            print(f"rrd: {args.rrd}")
    return 0


def summary_line(info: dict[str, Any]) -> str:
    """The one-line summary printed after the timeline."""
    return (
        f"{info['steps']} steps ({info['duration_s']} s): body data {info['body_valid_share']:.0%}, "
        f"face {info['face_share']:.0%}; positive: filtered {info['filtered_positive_share']:.0%}, "
        f"Viterbi {info['viterbi_positive_share']:.0%} -> mood {info['mood']}"
        + (
            f"; accuracy filtered {info['filtered_accuracy']:.1%}, Viterbi {info['viterbi_accuracy']:.1%}"
            if "filtered_accuracy" in info
            else ""
        )
    )


def write_outputs(args: argparse.Namespace, est: Any, title: str, info: dict[str, Any], truth: Any = None,
                  extra: dict[str, Any] | None = None) -> None:  # fmt: skip
    """The --plot PNG and the --json timeline (printing where each went)."""
    import numpy as np

    from perception.io import write_text

    if args.plot is not None:
        print(f"plot: {plot_timeline(est, args.plot, title, truth)}")
    if args.json is not None:
        doc = {
            "source": title,
            "summary": info,
            "t": est.t.tolist(),
            "states": est.states.tolist(),
            "face": np.round(est.face, 5).tolist(),
            "p_positive": np.round(est.p_positive, 6).tolist(),
            "viterbi": est.path.tolist(),
            **(extra or {}),
        }
        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_text(args.json, json.dumps(doc))
        print(f"json: {args.json}")


# ------------------------------------------------------------------------------------------------ live
def _status(frame: Any, per_line: bool) -> str:
    """One status line for the newest step of a live update."""
    from perception.thesis import BODY_STATES, FER_CLASSES

    st = frame.steps
    s, p = int(st.states[-1]), float(st.p_positive[-1])
    row = st.face[-1]
    face = f"{FER_CLASSES[int(row.argmax())]} {row.max():.2f}" if row.any() else "none"
    body = BODY_STATES[s] if s >= 0 else "-"
    return (f"t {float(st.t[-1]):8.1f} s  body {body}  face {face:<12}  P(positive) {p:.2f} -> "
            f"{'positive' if p >= 0.5 else 'negative'}")  # fmt: skip


def _step_records(steps: Any) -> list[dict[str, Any]]:
    from perception.thesis import BODY_STATES

    out = []
    for i in range(len(steps)):
        s, row, p = int(steps.states[i]), steps.face[i], float(steps.p_positive[i])
        out.append({"t": round(float(steps.t[i]), 6), "state": BODY_STATES[s] if s >= 0 else None,
                    "face": [round(float(v), 5) for v in row] if row.any() else None,
                    "p_positive": round(p, 6), "mood": "positive" if p >= 0.5 else "negative"})  # fmt: skip
    return out


def _run_live(args: argparse.Namespace) -> int:
    """``--live`` / ``--skeleton-udp`` / ``--skeleton-stdin``: perceive until the source ends or Ctrl-C."""
    import sys

    from perception.errors import PerceptionError
    from seamless_sim.errors import InvalidInputError

    try:
        from perception import live as lv
        from perception.estimator import MoodEstimator
        from perception.hmm import MoodHMM

        classifier = None
        if args.live is not None:
            from perception.face import FaceClassifier

            classifier = FaceClassifier.load(args.checkpoint or "fer2013", num_threads=1)
        video = lv.VideoSource(args.live, fps=args.face_fps) if args.live is not None else None
    except PerceptionError as exc:
        raise InvalidInputError(str(exc)) from exc
    source: Any = None
    view: Any = None
    try:
        if args.skeleton_udp is not None:
            try:
                host, port = lv.parse_address(args.skeleton_udp)
            except PerceptionError as exc:
                raise InvalidInputError(f"--skeleton-udp: {exc}") from None
            try:
                source = lv.UdpSkeletonSource(host, port)
            except OSError as exc:  # in use, not an address of this machine, unknown host name
                reason = exc.strerror or str(exc)
                raise InvalidInputError(
                    f"--skeleton-udp {args.skeleton_udp}: cannot listen there ({reason})"
                ) from None
            bound = source.address
            print(f"listening for skeleton datagrams on {bound[0]}:{bound[1]}", file=sys.stderr, flush=True)
        elif args.skeleton_stdin:
            source = lv.LineSkeletonSource(sys.stdin.buffer)
        estimator = MoodEstimator(MoodHMM(window=args.window), classifier, t0=0.0)
        view = _open_view(args)
        tty = sys.stdout.isatty() and not args.jsonl
        shown = {"steps": 0}

        def on_update(frame: Any) -> None:
            if view is not None:
                _log_live(view.rec, frame)
            n = len(frame.steps)
            if not n:
                return
            if args.jsonl:
                for rec in _step_records(frame.steps):
                    print(json.dumps(rec), flush=True)
            elif tty:
                print("\r" + _status(frame, False), end="", flush=True)
            elif (shown["steps"] + n) // 10 > shown["steps"] // 10:  # one line a second
                print(_status(frame, True), flush=True)
            shown["steps"] += n

        session = lv.LivePerception(
            estimator,
            faces=lv.FaceChannel(classifier) if classifier is not None else None,
            body=lv.SkeletonChannel(source) if source is not None else None,
            on_update=on_update,
        )
        result = lv.run_live(session, video, pace=not args.as_fast_as_possible, duration=args.duration)
        if tty:
            print()
        est = estimator.history()
        title = f"live {args.live if args.live is not None else 'skeleton stream'}"
        if view is not None:
            from perception.view import log_text, log_viterbi

            if len(est):
                log_viterbi(view.rec, est.t, est.path)
            log_text(view.rec, float(result["session_s"]), _live_line(result))
            view.close()
    except PerceptionError as exc:
        raise InvalidInputError(str(exc)) from exc
    finally:
        if video is not None:
            video.close()
        if source is not None:
            source.close()
        if view is not None and not view.closed:  # an error: no half-written view under the final name
            view.close(keep=False)
    if len(est) == 0:
        raise InvalidInputError(f"{title}: the session ended before its first 100 ms step was final")
    _check_evidence(est, title)
    info = summary(est)
    if args.jsonl:
        print(json.dumps({"summary": info, "live": result}), flush=True)
    else:
        print(summary_line(info))
        print(_live_line(result))
    write_outputs(args, est, title, info, extra={"live": result})
    if args.rrd is not None:
        print(f"rrd: {args.rrd}")
    return 0


def _live_line(result: dict[str, Any]) -> str:
    """Frames/s, latencies and the skeleton stream's counters of a finished live session."""
    parts = []
    if "frames" in result:
        fps = result["fps"] or 0.0
        parts.append(f"{result['frames']} frames ({result['faces_detected']} with a face) in "
                     f"{result['wall_s']:.1f} s, {fps:.1f} frames/s")  # fmt: skip
        fp = result["frame_processing_s"]
        if fp["n"]:
            parts.append(f"frame processing p50 {1e3 * fp['p50']:.1f} ms, p95 {1e3 * fp['p95']:.1f} ms")
    lat = result["evidence_to_mood_s"]
    if lat["n"]:
        parts.append(f"evidence to mood p50 {lat['p50']:.2f} s, p95 {lat['p95']:.2f} s")
    sk = result.get("skeleton")
    if sk is not None:
        parts.append(
            f"skeleton: {sk['received']} received, {sk['accepted']} used, {sk['malformed']} malformed, "
            f"{sk['out_of_order']} out of order, {sk['late']} late, {sk['gap_frames']} missing"
        )
    if result.get("interrupted"):
        parts.append("stopped by Ctrl-C")
    return "live: " + "; ".join(parts)


def _log_live(rec: Any, frame: Any) -> None:
    """A live update into the rerun view: the face frame, the skeleton frames and the new steps."""
    from perception import view as pv

    if frame.faces is not None:
        pv.log_face_frames(rec, frame.faces)
    if frame.skeleton is not None:
        pv.log_skeleton(rec, frame.skeleton)
    if len(frame.steps):
        pv.log_steps(rec, frame.steps)
