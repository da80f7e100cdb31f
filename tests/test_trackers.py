"""Body-tracker readers: Azure Kinect / Orbbec k4abt JSON and MediaPipe Pose world landmarks (JSON, CSV)."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest

from perception import MalformedInputError, body_states, read_skeleton
from perception.streams.k4abt import K4ABT_JOINTS, K4ABT_TO_KINECT, read_k4abt_arrays
from perception.streams.mediapipe_pose import (
    HIP_DISTANCE_M,
    MEDIAPIPE_LANDMARKS,
    MEDIAPIPE_TO_KINECT,
    NECK_FRACTION,
    SPINE_MID_FRACTION,
    read_mediapipe_arrays,
)
from perception.streams.skeleton import JOINT_INDEX as J
from perception.thesis import KINECT_JOINTS

DATA = Path(__file__).parent / "data"
TRACKERS = DATA / "trackers"
KINECT_REAL = DATA / "kinect_csv" / "Ges01_wavehand.csv"
K = {n: i for i, n in enumerate(K4ABT_JOINTS)}
M = {n: i for i, n in enumerate(MEDIAPIPE_LANDMARKS)}


# --------------------------------------------------------------------------------------------------- k4abt
def _k4_body(body_id: int = 1, pos: dict[str, list[float]] | None = None, levels: list[int] | None = None):
    p = [[10.0 * j, -5.0 * j, 2000.0 + j] for j in range(32)]
    for name, v in (pos or {}).items():
        p[K[name]] = v
    out = {"body_id": body_id, "joint_positions": p, "joint_orientations": [[1, 0, 0, 0]] * 32}
    if levels is not None:
        out["confidence_levels"] = levels
    return out


def _k4_doc(frames: list[tuple[int, list[dict]]], **extra) -> dict:
    doc = {
        "bone_list": [["SPINE_CHEST", "SPINE_NAVEL"]],
        "frames": [
            {"bodies": b, "frame_id": i, "num_bodies": len(b), "timestamp_usec": ts}
            for i, (ts, b) in enumerate(frames)
        ],
        "joint_names": list(K4ABT_JOINTS),
        "k4abt_sdk_version": "1.1.2",
    }
    doc.update(extra)
    return doc


def _write_json(tmp_path: Path, doc, name: str = "bt.json", indent: int | None = 4) -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(doc, indent=indent), encoding="utf-8")
    return p


def test_k4abt_axes_units_and_mapping_known_answers(tmp_path: Path) -> None:
    # A person facing the camera: the depth camera has x to the right of the image and y down, so the
    # person's left shoulder is at +x and the head at -y (up); Kinect V2 has x to the sensor's left and y up.
    pos = {
        "SHOULDER_LEFT": [180.0, -400.0, 2500.0],
        "SHOULDER_RIGHT": [-170.0, -410.0, 2510.0],
        "HEAD": [5.0, -650.0, 2480.0],
        "PELVIS": [0.0, 100.0, 2520.0],
    }
    p = _write_json(tmp_path, _k4_doc([(5_000_000, [_k4_body(pos=pos)]), (5_033_333, [_k4_body(pos=pos)])]))
    rec = read_k4abt_arrays(p)
    np.testing.assert_allclose(rec.t, [0.0, 0.033333])
    np.testing.assert_allclose(rec.xyz[0, J["ShoulderLeft"]], [-0.18, 0.4, 2.5])
    np.testing.assert_allclose(rec.xyz[0, J["ShoulderRight"]], [0.17, 0.41, 2.51])
    np.testing.assert_allclose(rec.xyz[0, J["Head"]], [-0.005, 0.65, 2.48])
    np.testing.assert_allclose(rec.xyz[0, J["SpineBase"]], [0.0, -0.1, 2.52])
    # The same side convention as real Kinect V2 data: ShoulderLeft at negative x, head above pelvis.
    real = read_skeleton(KINECT_REAL)
    assert np.median(real.xyz[:, J["ShoulderLeft"], 0]) < 0 < np.median(real.xyz[:, J["ShoulderRight"], 0])
    # Every Kinect joint comes from the k4abt joint the table names (generic positions 10j, -5j, 2000+j).
    for kin, src in K4ABT_TO_KINECT.items():
        if src not in pos:
            j = K[src]
            np.testing.assert_allclose(rec.xyz[1, J[kin]], [-0.01 * j, 0.005 * j, 2.0 + j / 1000])
    assert sorted(K4ABT_TO_KINECT) == sorted(KINECT_JOINTS) and len(set(K4ABT_TO_KINECT.values())) == 25
    assert rec.state.min() == 2 and rec.body_id == 1  # no confidence levels: every joint counts
    old_names = [n.replace("SPINE_NAVEL", "SPINE_NAVAL") for n in K4ABT_JOINTS]  # the SDK 1.0 spelling
    doc = _k4_doc([(0, [_k4_body(pos=pos)])], joint_names=old_names)
    np.testing.assert_array_equal(read_k4abt_arrays(_write_json(tmp_path, doc, "old.json")).xyz, rec.xyz[:1])
    seq = read_skeleton(p)
    np.testing.assert_array_equal(seq.xyz, rec.xyz)


def test_k4abt_confidence_levels_become_tracking_states(tmp_path: Path) -> None:
    levels = [2] * 32
    levels[K["HAND_LEFT"]] = 0  # NONE
    levels[K["HAND_RIGHT"]] = 1  # LOW
    levels[K["HEAD"]] = 3  # HIGH
    p = _write_json(tmp_path, _k4_doc([(0, [_k4_body(levels=levels)])]))
    rec = read_k4abt_arrays(p)
    assert rec.state[0, J["HandLeft"]] == 0 and np.isnan(rec.xyz[0, J["HandLeft"]]).all()
    assert rec.state[0, J["HandRight"]] == 1 and rec.state[0, J["Head"]] == 2 and rec.state[0, J["Neck"]] == 2
    loose, strict = read_skeleton(p), read_skeleton(p, min_tracking_state=2)
    assert loose.tracked[0, J["HandRight"]] and not strict.tracked[0, J["HandRight"]]
    assert not loose.tracked[0, J["HandLeft"]]
    assert int(loose.tracked.sum()) == 24 and int(strict.tracked.sum()) == 23


def test_k4abt_body_choice_and_dropped_frames(tmp_path: Path) -> None:
    frames = [(0, [_k4_body(7), _k4_body(9)]), (33_000, [_k4_body(9)]), (66_000, []), (99_000, [_k4_body(9)])]
    p = _write_json(tmp_path, _k4_doc(frames))
    rec = read_k4abt_arrays(p)
    assert rec.body_id == 9 and rec.timestamps_usec.tolist() == [0, 33_000, 99_000]
    np.testing.assert_allclose(rec.t, [0.0, 0.033, 0.099])
    assert read_k4abt_arrays(p, body=7).t.tolist() == [0.0]
    assert len(read_skeleton(p, body=7)) == 1
    with pytest.raises(MalformedInputError, match=r"body_id 5 not in the file; bodies: \[7, 9\]"):
        read_k4abt_arrays(p, body=5)
    empty = _write_json(tmp_path, _k4_doc([(0, []), (10, [])]), name="empty.json")
    assert len(read_skeleton(empty)) == 0


def test_k4abt_streams_across_small_blocks(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import perception.streams.json_stream as js

    rng = np.random.default_rng(7)
    print("seed 7")
    frames = []
    for f in range(40):
        body = _k4_body(
            pos={n: rng.normal(0, 500, 3).round(3).tolist() for n in ("HAND_LEFT", "HEAD")},
            levels=rng.integers(0, 4, 32).tolist(),
        )
        frames.append((1000 + 33_333 * f, [body]))
    p = _write_json(tmp_path, _k4_doc(frames), indent=1)
    whole = read_k4abt_arrays(p)
    monkeypatch.setattr(js, "_READ_BYTES", 97)  # values cut everywhere: numbers, strings, objects
    small = read_k4abt_arrays(p)
    np.testing.assert_array_equal(whole.xyz, small.xyz)
    np.testing.assert_array_equal(whole.state, small.state)
    np.testing.assert_array_equal(whole.t, small.t)
    assert whole.xyz.shape == (40, 25, 3)


def _k4_bad(kind: str) -> str:
    good = _k4_doc([(0, [_k4_body()]), (100, [_k4_body()])])
    if kind == "joints":
        good["frames"][1]["bodies"][0]["joint_positions"].pop()
    elif kind == "nan":
        good["frames"][1]["bodies"][0]["joint_positions"][K["HEAD"]][1] = float("nan")
    elif kind == "string":
        good["frames"][1]["bodies"][0]["joint_positions"][K["NECK"]][0] = "12"
    elif kind == "order":
        good["frames"][1]["timestamp_usec"] = 0
    elif kind == "day":
        good["frames"][1]["timestamp_usec"] = 86_400_000_001
    elif kind == "huge":
        good["frames"][1]["timestamp_usec"] = 2**64
    elif kind == "count":
        good["frames"][1]["num_bodies"] = 2
    elif kind == "twice":
        good["frames"][1]["bodies"].append(_k4_body())
        good["frames"][1]["num_bodies"] = 2
    elif kind == "levels":
        good["frames"][1]["bodies"][0]["confidence_levels"] = [4] * 32
    elif kind == "names":
        good["joint_names"] = list(reversed(K4ABT_JOINTS))
    elif kind == "noframes":
        del good["frames"]
    text = json.dumps(good, indent=2)
    if kind == "trailing":
        text += "\n{}"
    if kind == "truncated":
        text = text[: len(text) // 2]
    return text


@pytest.mark.parametrize(
    ("kind", "message"),
    [
        ("joints", r":\d+: frames\[1\]\.bodies\[0\]\.joint_positions: expected 32 joints .* got 31 entries"),
        ("nan", r"frames\[1\]\.bodies\[0\]\.joint_positions\[26\] \(HEAD\): not finite"),
        ("string", r"joint_positions\[3\] \(NECK\): expected \[x, y, z\] numbers"),
        ("order", r"frames\[1\]\.timestamp_usec: 0 not after the previous frame's 0"),
        ("day", r"frames\[1\]\.timestamp_usec: 86400000001 is 86400 s after the first frame"),
        ("huge", r"frames\[1\]\.timestamp_usec: 18446744073709551616 outside 0\.\."),
        ("count", r"frames\[1\]\.num_bodies: 2, but the frame lists 1 bodies"),
        ("twice", r"frames\[1\]\.bodies\[1\]\.body_id: 1 appears twice"),
        ("levels", r"confidence_levels: expected 32 integers 0\.\.3"),
        ("names", r":\d+: joint_names: expected the 32 k4abt joints in SDK order"),
        ("noframes", r": key 'frames' missing"),
        ("trailing", r":\d+: invalid JSON: data after the end"),
        ("truncated", r":\d+: invalid JSON"),
    ],
)
def test_k4abt_malformed_names_file_line_and_field(tmp_path: Path, kind: str, message: str) -> None:
    p = tmp_path / "bad.json"
    p.write_text(_k4_bad(kind), encoding="utf-8")
    with pytest.raises(MalformedInputError, match=re.escape(str(p)) + ".*" + message):
        read_skeleton(p)


# ----------------------------------------------------------------------------------------------- MediaPipe
def _mp_pose(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    lm = rng.normal(0.0, 0.3, (33, 3))
    vis = rng.uniform(0.6, 1.0, 33)
    return lm, vis


def test_mediapipe_mapping_known_answers() -> None:
    from perception.streams.mediapipe_pose import to_kinect

    rng = np.random.default_rng(3)
    print("seed 3")
    lm, vis = _mp_pose(rng)
    xyz, state = to_kinect(lm[None], vis[None])
    kin = xyz[0]

    def mp(name: str) -> np.ndarray:  # a landmark in Kinect axes
        return lm[M[name]] * [-1, -1, 1] + [0, 0, HIP_DISTANCE_M]

    hips = (mp("left_hip") + mp("right_hip")) / 2
    shoulders = (mp("left_shoulder") + mp("right_shoulder")) / 2
    ears = (mp("left_ear") + mp("right_ear")) / 2
    np.testing.assert_allclose(kin[J["SpineBase"]], hips)
    np.testing.assert_allclose(kin[J["SpineShoulder"]], shoulders)
    np.testing.assert_allclose(kin[J["SpineMid"]], hips + SPINE_MID_FRACTION * (shoulders - hips))
    np.testing.assert_allclose(kin[J["Head"]], ears)
    np.testing.assert_allclose(kin[J["Neck"]], shoulders + NECK_FRACTION * (ears - shoulders))
    np.testing.assert_allclose(kin[J["ShoulderLeft"]], mp("left_shoulder"))
    np.testing.assert_allclose(kin[J["WristRight"]], mp("right_wrist"))
    np.testing.assert_allclose(
        kin[J["HandLeft"]], 0.5 * mp("left_wrist") + 0.25 * mp("left_pinky") + 0.25 * mp("left_index")
    )
    np.testing.assert_allclose(kin[J["HandTipRight"]], 2 * mp("right_index") - mp("right_wrist"))
    np.testing.assert_allclose(kin[J["ThumbLeft"]], mp("left_thumb"))
    np.testing.assert_allclose(kin[J["FootRight"]], mp("right_foot_index"))
    # Hip-centred input: the hip centre sits HIP_DISTANCE_M in front of the sensor, on its axis.
    centred = lm - (lm[M["left_hip"]] + lm[M["right_hip"]]) / 2
    np.testing.assert_allclose(
        to_kinect(centred[None], vis[None])[0][0, J["SpineBase"]], [0, 0, HIP_DISTANCE_M], atol=1e-12
    )
    for name, weights in MEDIAPIPE_TO_KINECT.items():
        assert sum(weights.values()) == pytest.approx(1.0), name
        assert set(weights) <= set(MEDIAPIPE_LANDMARKS)
    assert sorted(MEDIAPIPE_TO_KINECT) == sorted(KINECT_JOINTS)
    assert (state == 2).all()
    # A joint's score is its weakest landmark: a low-visibility pinky makes HandLeft inferred, not HandRight.
    vis2 = vis.copy()
    vis2[M["left_pinky"]] = 0.3
    st = to_kinect(lm[None], vis2[None])[1][0]
    assert st[J["HandLeft"]] == 1 and st[J["HandRight"]] == 2 and st[J["WristLeft"]] == 2
    lm2 = lm.copy()
    lm2[M["right_ear"]] = np.nan  # a missing landmark: the joints using it are not tracked
    xyz3, st3 = to_kinect(lm2[None], vis[None])
    assert st3[0, J["Head"]] == 0 and st3[0, J["Neck"]] == 0 and np.isnan(xyz3[0, J["Head"]]).all()
    assert st3[0, J["ShoulderLeft"]] == 2


def _layouts(lm: np.ndarray, vis: np.ndarray, t_ms: list[int]) -> dict[str, tuple[str, str]]:
    """The same frames (the second without a pose) in every accepted layout."""
    poses = [
        [
            {"x": float(x), "y": float(y), "z": float(z), "visibility": float(v)}
            for (x, y, z), v in zip(lm[f], vis[f], strict=True)
        ]
        for f in range(len(t_ms))
    ]
    poses[1] = []
    out: dict[str, tuple[str, str]] = {}
    out["tasks.json"] = (
        "json",
        json.dumps(
            [
                {"timestamp_ms": t, "pose_world_landmarks": [p] if p else []}
                for t, p in zip(t_ms, poses, strict=True)
            ]
        ),
    )
    out["proto.json"] = (
        "json",
        json.dumps(
            {
                "fps": 30,
                "frames": [
                    {"t": t / 1000, "pose_world_landmarks": {"landmark": p}}
                    for t, p in zip(t_ms, poses, strict=True)
                ],
            }
        ),
    )
    out["lists.json"] = (
        "json",
        json.dumps(
            [
                {"timestamp_ms": t, "landmarks": [[d["x"], d["y"], d["z"], d["visibility"]] for d in p]}
                for t, p in zip(t_ms, poses, strict=True)
            ]
        ),
    )

    def table(header: list[str], rows: list[list]) -> str:
        import io

        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(header)
        w.writerows(rows)
        return buf.getvalue()

    def cells(f: int, i: int) -> list:
        return ["", "", "", ""] if f == 1 else [repr(float(v)) for v in (*lm[f, i], vis[f, i])]

    for name, fmt in (
        ("x_0", lambda a, i: f"{a}_{i}"),
        ("x0", lambda a, i: f"{a}{i}"),
        ("x1", lambda a, i: f"{a}{i + 1}"),
        ("name", lambda a, i: f"{MEDIAPIPE_LANDMARKS[i]}_{a}"),
        ("world", lambda a, i: f"world_landmark_{a}_{i}"),
    ):
        vis_name = "v" if name in ("x1", "x0") else "visibility"
        header = ["timestamp_ms"] + [fmt(a, i) for i in range(33) for a in ("x", "y", "z", vis_name)]
        header = [h.replace("_visibility", "_visibility") for h in header]
        rows = [[t] + [c for i in range(33) for c in cells(f, i)] for f, t in enumerate(t_ms)]
        out[f"wide_{name}.csv"] = ("csv", table(header, rows))
    long_rows = [[f, t, i, *cells(f, i)[:3], cells(f, i)[3]] for f, t in enumerate(t_ms) for i in range(33)]
    out["long.csv"] = (
        "csv",
        table(
            ["frame", "t_ms", "lm_id", "wx_m", "wy_m", "wz_m", "visibility"],
            [[r[0], r[1], r[2], r[3], r[4], r[5], r[6]] for r in long_rows],
        ),
    )
    named = [[t, MEDIAPIPE_LANDMARKS[i].upper(), *cells(f, i)] for f, t in enumerate(t_ms) for i in range(33)]
    out["long_names.csv"] = ("csv", table(["timestamp_ms", "landmark", "x", "y", "z", "visibility"], named))
    return out


def test_mediapipe_every_layout_reads_the_same(tmp_path: Path) -> None:
    rng = np.random.default_rng(11)
    print("seed 11")
    frames = [_mp_pose(rng) for _ in range(4)]
    lm = np.stack([f[0] for f in frames])
    vis = np.stack([f[1] for f in frames])
    vis[0, M["left_wrist"]] = 0.2
    t_ms = [1000, 1033, 1067, 1100]
    expect = None
    for name, (kind, text) in _layouts(lm, vis, t_ms).items():
        p = tmp_path / (name if kind == "csv" else name.replace(".json", ".txt"))  # sniffed, not by suffix
        p.write_text(text, encoding="utf-8")
        seq = read_skeleton(p)
        rec = read_mediapipe_arrays(p)
        assert len(seq) == 3, name  # frame 1 has no pose: a dropped frame
        np.testing.assert_allclose(seq.t, [0.0, 0.067, 0.1], err_msg=name)
        np.testing.assert_allclose(rec.landmarks, lm[[0, 2, 3]], err_msg=name)
        if expect is None:
            expect = seq
        np.testing.assert_allclose(seq.xyz, expect.xyz, err_msg=name)
        np.testing.assert_array_equal(seq.tracked, expect.tracked, err_msg=name)
    assert expect is not None
    state = read_mediapipe_arrays(tmp_path / "long.csv").state
    assert state[0, J["WristLeft"]] == 1 and state[0, J["HandLeft"]] == 1 and state[1].min() == 2
    # the low-visibility wrist makes its joints inferred: dropped at min_tracking_state=2 ...
    assert read_skeleton(tmp_path / "long.csv", min_tracking_state=2).tracked[0, J["WristLeft"]] == 0
    assert read_skeleton(tmp_path / "long.csv").tracked[0, J["WristLeft"]]  # ... kept by default


def test_json_dispatch(tmp_path: Path) -> None:
    """Bare landmark lists have no sniffed key: the .json suffix still picks the MediaPipe reader."""
    rng = np.random.default_rng(2)
    doc = {"frames": [[[float(v) for v in p] for p in _mp_pose(rng)[0]] for _ in range(2)]}
    p = tmp_path / "poses.json"
    p.write_text(json.dumps(doc))
    assert len(read_skeleton(p)) == 2
    q = tmp_path / "poses.dat"
    q.write_text(json.dumps(doc))
    with pytest.raises(MalformedInputError, match="unknown skeleton format"):
        read_skeleton(q)
    r = tmp_path / "other.json"
    r.write_text('{"hello": 1}')
    with pytest.raises(MalformedInputError, match=r"other\.json:1: expected a list of frames or an object"):
        read_skeleton(r)


def test_mediapipe_frames_without_times_use_fps(tmp_path: Path) -> None:
    rng = np.random.default_rng(5)
    frames = [
        [{"x": float(x), "y": float(y), "z": float(z)} for x, y, z in _mp_pose(rng)[0]] for _ in range(3)
    ]
    p = tmp_path / "plain.json"
    p.write_text(json.dumps(frames))
    np.testing.assert_allclose(read_skeleton(p).t, [0, 1 / 30, 2 / 30])
    np.testing.assert_allclose(read_skeleton(p, fps=10).t, [0, 0.1, 0.2])
    assert read_skeleton(p).tracked.all()  # no visibility given: every landmark counts


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (
            lambda fr: fr[1]["pose_world_landmarks"][0].pop(),
            r":\d+: frames\[1\]\.pose_world_landmarks\[0\]: "
            r"expected 33 landmarks, got 32",
        ),
        (
            lambda fr: fr[1]["pose_world_landmarks"][0][15].update(visibility=1.5),
            r"\[15\] \(left_wrist\)\.visibility: expected 0\.\.1",
        ),
        (
            lambda fr: fr[1]["pose_world_landmarks"][0][0].update(x="1"),
            r"\[0\] \(nose\)\.x: expected a number",
        ),
        (lambda fr: fr[1].update(timestamp_ms=0), r"frames\[1\]\S*: time 0\.0 s not after"),
        (lambda fr: fr[1].pop("timestamp_ms"), r"a time on some frames only"),
        (lambda fr: fr[1].update(pose_world_landmarks=5), r"expected a list of 33 landmarks, got int"),
    ],
)
def test_mediapipe_json_malformed(tmp_path: Path, mutate, message: str) -> None:
    rng = np.random.default_rng(1)
    frames = [
        {
            "timestamp_ms": 33 * f,
            "pose_world_landmarks": [
                [
                    {"x": float(x), "y": float(y), "z": float(z), "visibility": 0.9}
                    for x, y, z in _mp_pose(rng)[0]
                ]
            ],
        }
        for f in range(3)
    ]
    mutate(frames)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(frames))
    with pytest.raises(MalformedInputError, match=re.escape(str(p)) + ".*" + message):
        read_skeleton(p)


def test_mediapipe_csv_malformed(tmp_path: Path) -> None:
    header = ["t"] + [f"{a}_{i}" for i in range(33) for a in "xyz"]
    p = tmp_path / "bad.csv"
    p.write_text(",".join(header[:-1]) + "\n")
    with pytest.raises(
        MalformedInputError, match=r":1: header lacks 1 landmark columns: right_foot_index\.z"
    ):
        read_skeleton(p)
    row = ["0.1"] + ["0.5"] * 99
    row[40] = "abc"
    p.write_text(",".join(header) + "\n" + ",".join(row) + "\n")
    with pytest.raises(MalformedInputError, match=r"bad\.csv:2: left_elbow\.x: not a number: 'abc'"):
        read_skeleton(p)
    p.write_text(",".join(header) + "\n" + ",".join(["0.1"] + ["0.5"] * 98) + "\n")
    with pytest.raises(MalformedInputError, match=r":2: expected 100 columns, got 99"):
        read_skeleton(p)


# ------------------------------------------------------------------------------------------- end to end
@pytest.mark.parametrize("name", ["k4abt_wavehand.json", "mediapipe_wavehand.json", "mediapipe_wavehand.csv"])
def test_fixtures_give_the_body_states_of_the_kinect_capture(name: str) -> None:
    """The fixtures carry the first 2 s of the real Kinect V2 capture (see tests/data/trackers/README.md):
    read back through their own format and mapping, they give the capture's body states, step for step."""
    seq = read_skeleton(TRACKERS / name)
    ref = read_skeleton(KINECT_REAL)[:60]
    assert len(seq) == 60
    np.testing.assert_allclose(seq.t, ref.t, atol=1e-3)
    got, want = body_states(seq), body_states(ref)
    assert got.valid.all() and len(got.labels) == len(want.labels) == 20
    np.testing.assert_array_equal(got.labels, want.labels)
    assert len(set(got.labels.tolist())) >= 2  # the wave changes the state
    width = np.linalg.norm(seq.xyz[:, J["ShoulderLeft"]] - seq.xyz[:, J["ShoulderRight"]], axis=-1)
    assert 0.3 < float(np.median(width)) < 0.45
    y = seq.xyz[:, :, 1]
    assert (y[:, J["Head"]] > y[:, J["Neck"]]).all() and (y[:, J["Neck"]] > y[:, J["SpineBase"]]).all()


@pytest.mark.parametrize("name", ["k4abt_wavehand.json", "mediapipe_wavehand.csv"])
def test_perceive_command_runs_on_tracker_recordings(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    from seamless_sim.cli import main

    assert main(["perceive", str(TRACKERS / name)]) == 0
    out = capsys.readouterr().out
    assert "20 steps (2.0 s): body data 100%" in out and "-> mood" in out


def test_doc_mapping_tables_match_the_code() -> None:
    doc = (Path(__file__).parents[1] / "docs" / "body_sources_trackers.md").read_text(encoding="utf-8")
    k4_part, mp_part = doc.split("\n## MediaPipe", 1)
    rows = dict(re.findall(r"^\| `(\w+)` \| `(\w+)` \|", k4_part, re.MULTILINE))
    assert rows == K4ABT_TO_KINECT
    for kin, weights in MEDIAPIPE_TO_KINECT.items():
        m = re.search(rf"^\| `{kin}` \| ([^|]+) \|", mp_part, re.MULTILINE)
        assert m, kin
        named = set(re.findall(r"[a-z_]+(?=\b)", m.group(1))) & set(MEDIAPIPE_LANDMARKS)
        assert named == set(weights), kin


def test_public_names() -> None:
    import perception
    import perception.streams.k4abt as k4
    import perception.streams.mediapipe_pose as mpp

    for mod in (k4, mpp):
        for name in mod.__all__:
            assert hasattr(mod, name), name
    for name in ("read_k4abt_arrays", "read_mediapipe_arrays"):
        assert name in perception.__all__ and callable(getattr(perception, name))


# ------------------------------------------------------------------------------------------------ properties
_EXTREME_INTS = [2**63 - 1, 2**63, 2**64, 10**17, 10**19, 10**400, -1, -(2**63) - 1]


def _numbers():
    from hypothesis import strategies as st

    return st.one_of(
        st.floats(-1e4, 1e4),
        st.floats(allow_nan=True, allow_infinity=True),
        st.sampled_from(_EXTREME_INTS),
        st.integers(-(10**6), 10**6),
        st.booleans(),
        st.text(max_size=3),
        st.none(),
    )


def _stamps(scale: int):
    """Increasing plausible stamps, extreme ones, or anything."""
    from hypothesis import strategies as st

    one = st.one_of(st.sampled_from(_EXTREME_INTS), st.integers(0, 2**65))
    return st.one_of(
        st.lists(st.integers(0, 10**4), min_size=1, max_size=3, unique=True).map(
            lambda v: [scale * x for x in sorted(v)]
        ),
        st.lists(one, min_size=1, max_size=3),
        st.lists(one, min_size=1, max_size=3, unique=True).map(sorted),
    )


def _settings():
    from hypothesis import HealthCheck, settings

    return settings(
        max_examples=150,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture],
    )


def test_property_k4abt_any_values_give_frames_or_one_clear_error(tmp_path: Path) -> None:
    """Any timestamps, coordinates, confidences and ids: a valid recording or one MalformedInputError."""
    from hypothesis import given
    from hypothesis import strategies as st

    @_settings()
    @given(
        stamps=_stamps(33_333),
        value=_numbers(),
        joint=st.integers(0, 31),
        axis=st.integers(0, 2),
        level=st.one_of(st.integers(0, 3), st.integers(-2, 5)),
        body_id=st.one_of(st.integers(0, 10), st.sampled_from(_EXTREME_INTS), st.text(max_size=2)),
    )
    def check(stamps, value, joint, axis, level, body_id) -> None:
        levels = [2] * 32
        levels[joint] = level
        body = _k4_body(body_id=body_id, levels=levels)
        body["joint_positions"][joint][axis] = value
        p = tmp_path / "prop.json"
        p.write_text(json.dumps(_k4_doc([(s, [body]) for s in stamps])), encoding="utf-8")
        try:
            rec = read_k4abt_arrays(p)
        except MalformedInputError as exc:
            assert str(exc).startswith(str(p)) and "\n" not in str(exc)
            return
        assert np.isfinite(rec.t).all() and (np.diff(rec.t) > 0).all() and rec.t[-1] <= 86_400
        assert np.isfinite(rec.xyz[rec.state > 0]).all() and set(np.unique(rec.state)) <= {0, 1, 2}

    check()


def test_property_mediapipe_any_values_give_frames_or_one_clear_error(tmp_path: Path) -> None:
    """Any times, coordinates, visibilities, JSON or CSV: a valid recording or one MalformedInputError."""
    from hypothesis import given
    from hypothesis import strategies as st

    lm, vis = _mp_pose(np.random.default_rng(0))

    @_settings()
    @given(
        times=st.one_of(_stamps(33), st.lists(_numbers(), min_size=1, max_size=3)),
        value=_numbers(),
        field=st.sampled_from(["x", "y", "z", "visibility", "presence"]),
        landmark=st.integers(0, 32),
        as_csv=st.booleans(),
    )
    def check(times, value, field, landmark, as_csv) -> None:
        frames = []
        for t in times:
            pose = [
                {"x": float(x), "y": float(y), "z": float(z), "visibility": float(v)}
                for (x, y, z), v in zip(lm, vis, strict=True)
            ]
            pose[landmark][field] = value
            frames.append({"timestamp_ms": t, "pose_world_landmarks": [pose]})
        p = tmp_path / ("prop.csv" if as_csv else "prop.json")
        if as_csv:
            fields = ("x", "y", "z", "visibility", "presence")
            header = ["timestamp_ms"] + [f"{a}_{i}" for i in range(33) for a in fields]
            rows = [
                [str(f["timestamp_ms"])]
                + [str(d.get(a, "")) for d in f["pose_world_landmarks"][0] for a in fields]
                for f in frames
            ]
            p.write_text("\n".join(",".join(r) for r in [header, *rows]) + "\n", encoding="utf-8")
        else:
            p.write_text(json.dumps(frames), encoding="utf-8")
        try:
            rec = read_mediapipe_arrays(p)
        except MalformedInputError as exc:
            assert str(exc).startswith(str(p)) and "\n" not in str(exc)
            return
        assert np.isfinite(rec.t).all() and (np.diff(rec.t) > 0).all() and rec.t[-1] <= 86_400
        assert np.isfinite(rec.xyz[rec.state > 0]).all() and ((rec.score >= 0) & (rec.score <= 1)).all()

    check()


def test_perceive_on_a_fifo_stops_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``seamless-sim perceive FIFO`` refuses the pipe at once instead of blocking (thread deadline)."""
    import os
    import threading

    from seamless_sim.cli import main

    if not hasattr(os, "mkfifo"):
        pytest.skip("no named pipes on this platform")
    fifo = tmp_path / "stream.json"
    os.mkfifo(fifo)
    box: dict = {}
    th = threading.Thread(target=lambda: box.update(rc=main(["perceive", str(fifo)])), daemon=True)
    th.start()
    th.join(20)
    if th.is_alive():
        fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)  # release the blocked reader, then fail
        os.close(fd)
        pytest.fail("perceive blocked on a FIFO")
    assert box["rc"] != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(fifo) in err[0]
    assert "named pipe (FIFO)" in err[0] and "regular file" in err[0]


def test_mediapipe_nan_cells_mean_missing(tmp_path: Path) -> None:
    """Exporters write nan for frames without a pose (dropped) and missing landmarks (joints untracked)."""
    lm, vis = _mp_pose(np.random.default_rng(4))
    fields = ("x", "y", "z", "visibility")
    header = ["frame", "lm_id", "x", "y", "z", "visibility"]
    rows = []
    for f in range(3):
        for i in range(33):
            cells = [repr(float(v)) for v in (*lm[i], vis[i])]
            if f == 1 or (f == 2 and i == M["left_ear"]):
                cells = ["nan"] * 4
            rows.append([str(f), str(i), *cells])
    p = tmp_path / "long_nan.csv"
    p.write_text("\n".join(",".join(r) for r in [header, *rows]) + "\n")
    seq = read_skeleton(p)
    np.testing.assert_allclose(seq.t, [0.0, 2 / 30])  # frame 1 dropped
    untracked = {KINECT_JOINTS[j] for j in np.flatnonzero(~seq.tracked[1])}
    assert untracked == {"Head", "Neck"} and seq.tracked[0].all()
    rows[5][3] = "nan"  # only y of one landmark: an error, not a missing landmark
    p.write_text("\n".join(",".join(r) for r in [header, *rows]) + "\n")
    with pytest.raises(MalformedInputError, match=r"long_nan\.csv:7: right_eye\.y: not a number: ''"):
        read_skeleton(p)
    pose = [dict(zip(fields, (*map(float, lm[i]), float(vis[i])), strict=True)) for i in range(33)]
    gone = [dict.fromkeys(fields, float("nan")) for _ in range(33)]
    one = [dict(d) for d in pose]
    one[M["right_wrist"]] = {"x": None, "y": None, "z": None}
    q = tmp_path / "nan.json"
    q.write_text(
        json.dumps(
            [{"t": 0.0, "landmarks": pose}, {"t": 0.1, "landmarks": gone}, {"t": 0.2, "landmarks": one}]
        )
    )
    seq = read_skeleton(q)
    np.testing.assert_allclose(seq.t, [0.0, 0.2])
    untracked = {KINECT_JOINTS[j] for j in np.flatnonzero(~seq.tracked[1])}
    assert untracked == {"WristRight", "HandRight", "HandTipRight"}


def test_mediapipe_long_csv_with_image_and_world_columns(tmp_path: Path) -> None:
    """A long export with image columns beside the world ones (x_px, ..., wx_m, ...): world ones are read."""
    lm, vis = _mp_pose(np.random.default_rng(8))
    header = "frame,t_ms,lm_id,x_px,y_px,z_norm,visibility,presence,wx_m,wy_m,wz_m"
    rows = [header]
    for f, t in enumerate((0, 33, 66)):
        for i in range(33):
            if f == 1:  # no pose: the export writes nan everywhere
                rows.append(f"{f},{t},{i},nan,nan,nan,nan,nan,nan,nan,nan")
            else:
                x, y, z = lm[i].tolist()
                v = float(vis[i])
                rows.append(f"{f},{t},{i},{640 * x:.1f},{480 * y:.1f},0.1,{v!r},0.99,{x!r},{y!r},{z!r}")
    p = tmp_path / "pose_export.csv"
    p.write_text("\n".join(rows) + "\n")
    rec = read_mediapipe_arrays(p)
    np.testing.assert_allclose(rec.t, [0.0, 0.066])
    np.testing.assert_array_equal(rec.landmarks[0], lm)
    np.testing.assert_allclose(rec.score[0], np.minimum(vis, 0.99))
