"""Live perception: the JSON-lines skeleton protocol, UDP and pipe streams, video through ``perceive --live``.

Every test that waits on a socket, a pipe or a video runs under a deadline, so a regression fails instead of
hanging the suite.
"""

import json
import os
import re
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from perception.errors import MalformedInputError
from perception.estimator import MoodEstimator
from perception.hmm import MoodHMM
from perception.live import (
    MAX_MESSAGE_BYTES,
    FaceChannel,
    LineSkeletonSource,
    LivePerception,
    SkeletonChannel,
    UdpSkeletonSource,
    VideoSource,
    format_skeleton_message,
    parse_address,
    parse_skeleton_message,
    run_live,
)
from perception.states import body_states
from perception.streams.skeleton import SkeletonSequence
from perception.synthetic import SyntheticPerson
from perception.thesis import KINECT_JOINTS
from seamless_sim import cli

SEED = 20261222


def _deadline(fn, seconds=120.0):
    """fn() in a thread; fails the test when it has not returned after ``seconds``."""
    box = {}

    def target():
        try:
            box["value"] = fn()
        except BaseException as exc:  # re-raised in the test's thread
            box["error"] = exc

    th = threading.Thread(target=target, daemon=True)
    th.start()
    th.join(seconds)
    assert not th.is_alive(), f"did not finish within {seconds} s"
    if "error" in box:
        raise box["error"]
    return box["value"]


def _skeleton(n_steps=40, mood=0, seed=SEED):
    person = SyntheticPerson(np.random.default_rng(seed), face_images=False)
    return person.record(np.full(n_steps, mood)).skeleton


# ------------------------------------------------------------------------------------------- protocol
def test_message_round_trip_and_both_joint_forms():
    seq = _skeleton(5)
    xyz, tracked = seq.xyz[3].copy(), seq.tracked[3].copy()
    tracked[[7, 11]] = False  # both hands untracked in this frame
    msg = parse_skeleton_message(
        format_skeleton_message(1.25, np.where(tracked[:, None], xyz, np.nan), tracked)
    )
    assert msg.t == 1.25
    np.testing.assert_array_equal(msg.tracked, tracked)
    np.testing.assert_allclose(msg.xyz[tracked], xyz[tracked], atol=5e-7)  # 6 decimals on the wire
    assert np.isnan(msg.xyz[~tracked]).all()
    # Named joints: the ones not named are untracked; a tracked list can untrack a joint that has a position.
    named = {
        "t": 2,
        "joints": {"Head": [0.1, 0.5, 2.0], "HandLeft": [0.3, 0.1, 1.9], "HandRight": [-0.3, 0.1, 1.9]},
    }
    m = parse_skeleton_message(json.dumps(named))
    assert m.tracked.sum() == 3 and m.tracked[KINECT_JOINTS.index("HandLeft")]
    np.testing.assert_array_equal(m.xyz[KINECT_JOINTS.index("Head")], [0.1, 0.5, 2.0])
    named["tracked"] = {"HandLeft": False}
    m = parse_skeleton_message(json.dumps(named).encode())
    assert m.tracked.sum() == 2 and not m.tracked[KINECT_JOINTS.index("HandLeft")]


GOOD = {"t": 0.5, "joints": [[0.0, 0.0, 2.0]] * 25}


@pytest.mark.parametrize(
    ("doc", "match"),
    [
        (b"{not json", "not JSON"),
        (b"[1, 2]", "expected a JSON object"),
        ({"joints": GOOD["joints"]}, "missing field 't'"),
        ({"t": True, "joints": GOOD["joints"]}, "field 't': expected a number"),
        (b'{"t": NaN, "joints": []}', "field 't': not finite"),
        ({"t": 1e300, "joints": GOOD["joints"]}, "field 't': beyond 1e+11 s"),
        ({"t": 0, "joints": GOOD["joints"][:24]}, "expected 25 entries, got 24"),
        ({"t": 0, "joints": {"Hed": [0, 0, 1]}}, "unknown joint 'Hed'"),
        ({"t": 0, "joints": [[0, 0]] + GOOD["joints"][1:]}, "joint SpineBase: expected [x, y, z]"),
        ({"t": 0, "joints": [[0, 0, 1e9]] + GOOD["joints"][1:]}, "joint SpineBase: coordinate beyond"),
        ({"t": 0, "joints": [None] + GOOD["joints"][1:], "tracked": [True] * 25},
         "SpineBase: tracked but no position"),
        ({"t": 0, "joints": GOOD["joints"], "tracked": [2] * 25},
         "field 'tracked', joint SpineBase: expected true"),
        (b"{" + b" " * MAX_MESSAGE_BYTES + b"}", "exceeds"),
    ],
)  # fmt: skip
def test_malformed_messages_name_the_field(doc, match):
    data = doc if isinstance(doc, bytes) else json.dumps(doc)
    with pytest.raises(MalformedInputError, match=re.escape(match)):
        parse_skeleton_message(data)


def test_parse_address():
    assert parse_address("127.0.0.1:9000") == ("127.0.0.1", 9000)
    assert parse_address(":0") == ("127.0.0.1", 0)
    assert parse_address("[::1]:7") == ("::1", 7)
    for bad in ("localhost", "host:", "host:70000", "host:x1"):
        with pytest.raises(MalformedInputError, match="HOST:PORT"):
            parse_address(bad)


# -------------------------------------------------------------------------------------------- channel
class _ListSource:
    """Messages handed in by the test; ``receive`` returns what was added since the last call."""

    def __init__(self):
        self.pending, self.ended = [], False

    def receive(self):
        out, self.pending = self.pending, []
        return out


def test_channel_counts_and_retimes():
    src = _ListSource()
    ch = SkeletonChannel(src, resync_after=2.0)
    seq = _skeleton(3)
    frame = lambda k, t: format_skeleton_message(t, seq.xyz[k], seq.tracked[k])  # noqa: E731
    # Sender clock at 100.0 s while the session is at 0.43 s: the offset is a whole number of steps.
    src.pending = [frame(0, 100.0), frame(2, 100.0 + 2 / 30), frame(1, 100.0 + 1 / 30), b"garbage",
                   frame(3, 100.0 + 5 / 30)]  # fmt: skip
    out = ch.take(now=0.43, after=-np.inf)
    assert ch.offset == pytest.approx(-99.6)
    np.testing.assert_allclose(out.t, np.array([0, 2, 5]) / 30 + 0.4, atol=1e-9)
    s = ch.stats
    assert (s.received, s.accepted, s.malformed, s.out_of_order, s.gap_frames) == (5, 3, 1, 1, 3)
    assert "not JSON" in s.last_error
    # A frame at or before what the estimator already has is late, not an error.
    src.pending = [frame(4, 100.0 + 6 / 30)]
    assert ch.take(now=0.7, after=0.7) is None and ch.stats.late == 1
    # A sender ahead of real time (a file replayed fast) keeps its offset.
    src.pending = [frame(4, 110.0)]
    out = ch.take(now=0.8, after=0.7)
    assert ch.stats.resyncs == 0 and out.t[0] == pytest.approx(10.4)
    # The sender restarts its clock: the offset is set anew, frames flow again.
    src.pending = [frame(5, 3.0), frame(6, 3.0 + 1 / 30)]
    out = ch.take(now=5.02, after=0.7)
    assert ch.stats.resyncs == 1 and ch.offset == pytest.approx(2.0) and ch.stats.offset_s == ch.offset
    np.testing.assert_allclose(out.t, [5.0, 5.0 + 1 / 30], atol=1e-9)
    # Its clock falls behind the session's (a stalled stream): set anew as well.
    src.pending = [frame(7, 3.1)]
    out = ch.take(now=9.0, after=6.0)
    assert ch.stats.resyncs == 2 and out.t[0] == pytest.approx(9.0)


def test_frames_mapped_before_the_session_start_are_late_not_an_error():
    # The sender started a few frames before the session: its first message (t = 2/30 s) arrives at 0.01 s,
    # the offset rounds to -0.1 s, and the frames it then sends for t = 1/30 s... would map before 0.
    src = _ListSource()
    live = LivePerception(MoodEstimator(MoodHMM(), t0=0.0), body=SkeletonChannel(src), fill_after=None)
    seq = _skeleton(6)
    msg = lambda k: format_skeleton_message(k / 30, seq.xyz[k], seq.tracked[k])  # noqa: E731
    src.pending = [msg(2), msg(3), msg(4), msg(5)]  # mapped to -1/30, 0, 1/30, 2/30 s
    live.poll(0.01)
    assert live.body.offset == pytest.approx(-0.1)
    assert live.body.stats.late == 1 and live.body.stats.accepted == 3
    live.finish()
    assert live.estimator.history().t[0] >= 0.0


def test_udp_stream_gives_the_batch_body_states():
    # A sender thread streams a recording over UDP to an ephemeral port, with a malformed datagram, a
    # too-long one, a duplicate and one pair out of order; the live session's body states equal the
    # batch body_states of the frames it kept.
    seq = _skeleton(40, mood=1)
    src = UdpSkeletonSource("127.0.0.1", 0)
    host, port = src.address
    assert port > 0
    order = list(range(len(seq)))
    order[20], order[21] = order[21], order[20]  # frame 20 arrives after 21: dropped as out of order
    done = threading.Event()

    def send():
        try:
            _send()
        finally:
            done.set()

    def _send():
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as out:
            for n, k in enumerate(order):
                out.sendto(format_skeleton_message(seq.t[k], seq.xyz[k], seq.tracked[k]), (host, port))
                if n == 10:
                    out.sendto(b'{"t": "soon", "joints": []}', (host, port))
                    out.sendto(b"x" * (MAX_MESSAGE_BYTES + 10), (host, port))
                if n == 30:
                    out.sendto(format_skeleton_message(seq.t[k], seq.xyz[k], seq.tracked[k]), (host, port))
                if n % 20 == 0:
                    time.sleep(0.01)

    est = MoodEstimator(MoodHMM(), t0=0.0)
    live = LivePerception(est, body=SkeletonChannel(src, resync_after=None), fill_after=None)

    def run():
        sender = threading.Thread(target=send, daemon=True)
        sender.start()
        now = 0.0
        while not done.is_set() or (sender.is_alive() or live.body.stats.received < len(order) + 3):
            src.wait(0.05)
            live.poll(now)
            now += 0.01
        live.finish()
        return live

    _deadline(run, 60)
    src.close()
    s = live.body.stats
    assert (s.received, s.malformed, s.out_of_order, s.late) == (len(seq) + 3, 2, 2, 0)
    kept = seq[[k for k in range(len(seq)) if k != 20]]
    missing = int(np.sum(np.round(np.diff(kept.t) * 30) - 1))  # the recording's own dropped frames, and 20
    assert s.accepted == len(seq) - 1 and s.gap_frames == missing >= 1
    expected = body_states(kept.shifted(live.body.offset), t0=0.0)
    got = est.history()
    np.testing.assert_array_equal(got.states, expected.labels)
    np.testing.assert_allclose(got.t, expected.t, atol=1e-9)
    assert (got.states >= 0).mean() > 0.7


def test_pipe_stream_ends_at_eof_and_bounds_long_lines():
    r, w = os.pipe()
    seq = _skeleton(10)
    reader = os.fdopen(r, "rb")
    src = LineSkeletonSource(reader)
    with os.fdopen(w, "wb") as fh:
        for k in range(len(seq)):
            fh.write(format_skeleton_message(seq.t[k], seq.xyz[k], seq.tracked[k]))
            if k == 3:
                fh.write(b"y" * (3 * MAX_MESSAGE_BYTES) + b"\n")  # skipped to its end, counted as malformed
                fh.write(b"\n")  # blank lines are ignored
    live = LivePerception(MoodEstimator(MoodHMM(), t0=0.0), body=SkeletonChannel(src, resync_after=None),
                          fill_after=None)  # fmt: skip
    result = _deadline(lambda: run_live(live, poll_interval=0.01), 60)
    reader.close()
    s = live.body.stats
    assert src.ended and (s.received, s.accepted, s.malformed) == (len(seq) + 1, len(seq), 1)
    assert result["steps"] == len(body_states(seq.shifted(live.body.offset), t0=0.0))


def test_face_only_and_silent_stream_move_the_steps_with_filler():
    src = _ListSource()
    live = LivePerception(MoodEstimator(MoodHMM(), t0=0.0), body=SkeletonChannel(src), fill_after=0.5)
    for k in range(31):  # 3 s of silence on the stream: filler up to now - 0.5 s
        live.poll(k * 0.1)
    assert live.filler_frames == 76  # t = 0, 1/30, ..., 2.5 s
    seq = _skeleton(3)
    src.pending = [format_skeleton_message(1.0, seq.xyz[0], seq.tracked[0])]  # maps to 3.0 s: accepted
    live.poll(3.0)
    src.pending = [format_skeleton_message(0.5, seq.xyz[1], seq.tracked[1])]  # before the last one
    live.poll(3.05)
    assert live.body.stats.accepted == 1 and live.body.stats.out_of_order == 1
    live.poll(4.0)  # silent again: filler up to 3.5 s
    src.pending = [format_skeleton_message(1.2, seq.xyz[2], seq.tracked[2])]  # maps to 3.2 s: late
    live.poll(4.0)
    assert live.body.stats.late == 1 and live.filler_frames == 76 + 15
    live.finish()
    hist = live.estimator.history()
    assert live.n_steps == len(hist) and hist.t[-1] == pytest.approx(3.5, abs=0.11)
    assert (hist.states == -1).all()  # one real frame makes no body state


# ---------------------------------------------------------------------------------------------- video
def _write_video(path, expression, n_frames=60, fps=30.0, seed=SEED):
    import cv2

    from perception.synthetic import FaceTraits, render_scene

    rng = np.random.default_rng(seed)
    traits = FaceTraits.sample(rng, expressiveness=0.9)
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (320, 240))
    assert w.isOpened()
    for _ in range(n_frames):
        img, _ = render_scene(traits, expression, rng)
        w.write(cv2.cvtColor(img, cv2.COLOR_GRAY2BGR))
    w.release()
    return path


@pytest.fixture(scope="module")
def synthetic_classifier():
    from perception.face import FaceClassifier

    return FaceClassifier.load("synthetic", num_threads=1)


def test_live_video_equals_the_batch_estimate(tmp_path, synthetic_classifier):
    # The same video through the live loop and through read_video_faces + the batch estimator (with the
    # untracked skeleton frames the live loop used as its step clock): the same steps and P(positive).
    from perception.streams.face import read_video_faces

    video = _write_video(tmp_path / "happy.avi", 3)
    clf = synthetic_classifier
    emitted = []  # (session time of the update, start of each step it made final)

    def on_update(f):
        emitted.extend((f.now, float(t)) for t in f.steps.t)

    live = LivePerception(MoodEstimator(MoodHMM(), clf, t0=0.0), faces=FaceChannel(clf), on_update=on_update)
    result = _deadline(lambda: run_live(live, VideoSource(str(video)), pace=False))
    got = live.estimator.history()
    # Face only, no body look-ahead: each step is final at the first frame after it (the last one at the end).
    assert len(emitted) == 20
    assert all(now == pytest.approx(start + 0.1, abs=0.02) for now, start in emitted[:-1]), emitted
    n = 60  # the step clock over the video's frames: untracked skeleton frames at 0, 1/30, ..., 59/30 s
    clock = SkeletonSequence(np.arange(n) / 30.0, np.full((n, 25, 3), np.nan), np.zeros((n, 25), bool))
    faces = read_video_faces(video, detector=live.faces.detector)
    want = MoodEstimator(MoodHMM(), clf, t0=0.0).estimate(clock, clf.classify(faces))
    assert result["frames"] == 60 and result["faces_detected"] == faces.n_detected > 50
    np.testing.assert_allclose(got.t, want.t, atol=1e-9)
    np.testing.assert_allclose(got.face, want.face, atol=1e-6)
    np.testing.assert_allclose(got.p_positive, want.p_positive, atol=1e-6)
    np.testing.assert_array_equal(got.path, want.path)
    assert got.p_positive[-1] > 0.9  # a smiling face: positive


def test_paced_playback_takes_the_video_time(tmp_path, synthetic_classifier):
    video = _write_video(tmp_path / "short.avi", 6, n_frames=15)  # 0.5 s
    clf = synthetic_classifier
    live = LivePerception(MoodEstimator(MoodHMM(), clf, t0=0.0), faces=FaceChannel(clf))
    result = _deadline(lambda: run_live(live, VideoSource(str(video)), pace=True))
    assert result["wall_s"] >= 14 / 30  # frame 14 is not read before its time
    assert result["frames"] + result["video_frames_skipped"] == 15


def _cli_lines(capsys, argv):
    code = _deadline(lambda: cli.main(argv), 240)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_perceive_live_on_video_files(tmp_path, capsys):
    # A smiling face in --jsonl form, a sad one in the status-line form with --json.
    video = _write_video(tmp_path / "happy.avi", 3, n_frames=30)
    argv = ["perceive", "--live", str(video), "--checkpoint", "synthetic", "--as-fast-as-possible"]
    code, out, err = _cli_lines(capsys, [*argv, "--jsonl"])
    assert code == 0, err
    records = [json.loads(line) for line in out.splitlines()]
    steps, last = records[:-1], records[-1]
    assert len(steps) == last["summary"]["steps"] == 10
    assert [r["t"] for r in steps] == pytest.approx(np.arange(10) * 0.1)
    assert last["summary"]["mood"] == "positive" and last["live"]["frames"] == 30
    assert all(r["state"] is None for r in steps)  # no skeleton stream: no body state
    argv[2] = str(_write_video(tmp_path / "sad.avi", 4, n_frames=30))
    code, out, err = _cli_lines(capsys, [*argv, "--json", str(tmp_path / "t.json")])
    assert code == 0, err
    assert "-> mood negative" in out and "live: 30 frames (" in out and "frames/s" in out
    doc = json.loads((tmp_path / "t.json").read_text())
    assert len(doc["p_positive"]) == 10 and doc["live"]["frames"] == 30
    assert doc["summary"]["mood"] == "negative"


def test_perceive_live_with_a_udp_skeleton_stream(tmp_path, capsys):
    # Video and body together through the command: the stream is sent once the port is known.
    video = _write_video(tmp_path / "v.avi", 3, n_frames=45)
    seq = _skeleton(15)
    src = UdpSkeletonSource("127.0.0.1", 0)
    port = src.address[1]
    src.close()  # the command binds the same free port again

    stop = threading.Event()

    def send():  # at 30 Hz until the command has finished (it binds the port after loading the CNN)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as out:
            for k in range(3000):
                if stop.is_set():
                    break
                i = k % len(seq)
                out.sendto(format_skeleton_message(k / 30, seq.xyz[i], seq.tracked[i]), ("127.0.0.1", port))
                time.sleep(1 / 30)

    sender = threading.Thread(target=send, daemon=True)
    sender.start()
    try:
        code, out, err = _cli_lines(capsys, ["perceive", "--live", str(video), "--checkpoint", "synthetic",
                                             "--skeleton-udp", f"127.0.0.1:{port}", "--jsonl"])  # fmt: skip
    finally:
        stop.set()
    assert code == 0, err
    assert f"listening for skeleton datagrams on 127.0.0.1:{port}" in err
    last = json.loads(out.splitlines()[-1])
    sk = last["live"]["skeleton"]
    assert sk["received"] >= 5 and sk["accepted"] >= 5 and sk["malformed"] == 0, sk


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--live", "0", "rec.npz"], "takes no FILE"),
        (["--live", "nope.mp4"], "nope.mp4: no such video file"),
        (["--live", "rtsp://127.0.0.1:1/x"], "rtsp://127.0.0.1:1/x: cannot open as a camera, stream"),
        (["--live", "v.avi", "--face-fps", "0"], "fps must be a positive number, got 0.0"),
        (["--skeleton-udp", "nohost"], "--skeleton-udp: 'nohost': expected HOST:PORT"),
        (["--skeleton-udp", ":0", "--skeleton-stdin"], "give one skeleton stream"),
        (["--skeleton-stdin", "--duration", "-1"], "--duration must be a positive number"),
        (["--synthetic", "positive", "--jsonl"], "--jsonl goes with --live"),
    ],
)
def test_perceive_live_usage_errors(tmp_path, capsys, monkeypatch, argv, match):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "v.avi").write_bytes(b"")  # exists: the frame rate is checked first
    code, out, err = _cli_lines(capsys, ["perceive", *argv, "--checkpoint", "synthetic"])
    assert code == cli.EXIT_ERROR and err.count("\n") == 1 and "Traceback" not in err, err
    assert match in err, err


def test_perceive_skeleton_udp_port_in_use(capsys):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", 0))
        port = busy.getsockname()[1]
        code, out, err = _cli_lines(capsys, ["perceive", "--skeleton-udp", f"127.0.0.1:{port}"])
    assert code == cli.EXIT_ERROR and err.count("\n") == 1, err
    assert f"--skeleton-udp 127.0.0.1:{port}: cannot listen there (Address already in use)" in err


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
def test_perceive_live_refuses_a_fifo(tmp_path, capsys):
    fifo = tmp_path / "cam.mp4"
    os.mkfifo(fifo)
    code, out, err = _cli_lines(capsys, ["perceive", "--live", str(fifo), "--checkpoint", "synthetic"])
    assert code == cli.EXIT_ERROR and "a video file must be a regular file" in err, err


def test_large_frames_are_searched_at_detect_width(synthetic_classifier):
    # A 640x480 camera frame: the face found on the 320-wide copy lies where it was drawn, at full scale, and
    # the crop comes from the full-resolution frame.
    from perception.synthetic import FaceTraits, render_scene

    rng = np.random.default_rng(SEED)
    img, (x, y, w, h) = render_scene(FaceTraits.sample(rng), 3, rng, frame_size=(480, 640), face_size=200)
    for width in (320, None):
        ch = FaceChannel(synthetic_classifier, detect_width=width)
        bx, by, bw, bh = ch._detect(img)
        ix = max(0, min(x + w, bx + bw) - max(x, bx)) * max(0, min(y + h, by + bh) - max(y, by))
        assert ix / (w * h + bw * bh - ix) > 0.5, (width, (bx, by, bw, bh), (x, y, w, h))
        seq = ch.process(img, 0.0)
        assert seq.detected[0] and seq.images.shape == (1, 48, 48) and seq.scores[0].argmax() == 3
    with pytest.raises(ValueError, match="detect_width"):
        FaceChannel(synthetic_classifier, detect_width=10)


def test_perceive_skeleton_stdin_replays_a_recording(tmp_path):
    # A recording piped in as protocol lines (all at once, faster than real time) gives the same body states
    # as `perceive FILE` on the recording, shifted by the reported clock offset.
    import subprocess
    import sys

    from perception.streams.skeleton import write_skeleton

    seq = _skeleton(40, mood=0, seed=SEED + 5)
    path = write_skeleton(tmp_path / "rec.npz", seq)
    lines = b"".join(format_skeleton_message(seq.t[k], seq.xyz[k], seq.tracked[k]) for k in range(len(seq)))
    cmd = [sys.executable, "-m", "seamless_sim", "perceive"]
    live = subprocess.run(
        [*cmd, "--skeleton-stdin", "--jsonl"], input=lines, capture_output=True, timeout=120
    )
    assert live.returncode == 0, live.stderr.decode()
    records = [json.loads(x) for x in live.stdout.decode().splitlines()]
    steps, last = records[:-1], records[-1]
    assert last["live"]["skeleton"]["accepted"] == len(seq) and last["live"]["skeleton"]["resyncs"] == 0
    offset = last["live"]["skeleton"]["offset_s"]
    assert cli.main(["perceive", str(path), "--json", str(tmp_path / "b.json")]) == 0
    doc = json.loads((tmp_path / "b.json").read_text())
    by_t = {round(r["t"] - offset, 3): r["state"] for r in steps}
    want = ["ABCDEFGHIJ"[s] if s >= 0 else None for s in doc["states"]]
    assert [by_t.get(round(t, 3), "missing") for t in doc["t"]] == want
    assert sum(s is not None for s in want) > 20


@pytest.mark.skipif(os.name != "posix", reason="sends SIGINT")
def test_ctrl_c_ends_a_live_session_normally(tmp_path):
    # A skeleton stream over UDP, then Ctrl-C: the session stops between polls, flushes its steps, prints the
    # summary and exits 0.
    import signal
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "seamless_sim", "perceive", "--skeleton-udp", "127.0.0.1:0", "--jsonl"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        line = _deadline(proc.stderr.readline, 120).decode()
        port = int(line.rsplit(":", 1)[1])
        seq = _skeleton(30)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as out:
            for k in range(len(seq)):
                out.sendto(format_skeleton_message(seq.t[k], seq.xyz[k], seq.tracked[k]), ("127.0.0.1", port))
                time.sleep(1 / 60)
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 0, err.decode()
    last = json.loads(out.decode().splitlines()[-1])
    assert last["live"]["interrupted"] is True
    assert last["live"]["skeleton"]["accepted"] == len(seq)
    assert last["summary"]["steps"] >= 30 and last["summary"]["body_valid_share"] > 0.5


def test_perceive_live_reads_a_real_smile_as_positive(tmp_path, capsys):
    # A real photograph (public domain, tests/data/faces) moving across a 640x480 frame, through the default
    # real-camera checkpoint: searched at 320 px width, found in every frame, read as happy -> positive.
    import cv2

    face = cv2.imread(str(Path(__file__).parent / "data" / "faces" / "astronaut.png"), cv2.IMREAD_GRAYSCALE)
    face = cv2.resize(face, (200, 200), interpolation=cv2.INTER_AREA)
    video = tmp_path / "photo.avi"
    w = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (640, 480))
    for i in range(30):
        frame = np.full((480, 640), 110, np.uint8)
        x = 150 + 6 * i
        frame[140:340, x : x + 200] = face
        w.write(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR))
    w.release()
    code, out, err = _cli_lines(
        capsys, ["perceive", "--live", str(video), "--as-fast-as-possible", "--jsonl"]
    )
    assert code == 0, err
    records = [json.loads(line) for line in out.splitlines()]
    last = records[-1]
    assert last["live"]["faces_detected"] == 30 and last["summary"]["mood"] == "positive"
    assert all(r["face"] is not None and int(np.argmax(r["face"])) == 3 for r in records[:-1])  # happy
