"""SkeletonSequence validation, the own .npz/.csv format, and the NTU RGB+D .skeleton reader/writer."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from perception import MalformedInputError, PerceptionError, SkeletonSequence, read_skeleton, write_skeleton
from perception.streams.skeleton import (
    JOINT_INDEX,
    N_JOINTS,
    read_ntu_skeleton,
    write_ntu_skeleton,
)
from perception.thesis import KINECT_JOINTS

SEED = 20261213


def _random_seq(rng: np.random.Generator, n: int = 40, drop: float = 0.1, untracked: float = 0.1):
    keep = rng.random(n) >= drop
    keep[0] = True
    t = (np.arange(n) / 30.0)[keep]
    xyz = rng.normal([0.0, 0.0, 2.2], 0.4, size=(t.size, N_JOINTS, 3))
    tracked = rng.random((t.size, N_JOINTS)) >= untracked
    return SkeletonSequence(t, xyz, tracked)


# ---------------------------------------------------------------------------------------------- the container
def test_sequence_validates_and_masks_untracked() -> None:
    t = np.array([0.0, 1 / 30, 3 / 30])
    xyz = np.ones((3, N_JOINTS, 3))
    tracked = np.ones((3, N_JOINTS), dtype=bool)
    tracked[1, JOINT_INDEX["HandLeft"]] = False
    seq = SkeletonSequence(t, xyz, tracked)
    assert np.isnan(seq.xyz[1, JOINT_INDEX["HandLeft"]]).all()  # untracked never silently used
    assert np.isfinite(seq.xyz[tracked]).all()
    assert xyz[1, JOINT_INDEX["HandLeft"], 0] == 1.0  # the caller's array is not modified
    with pytest.raises(ValueError):
        seq.xyz[0, 0, 0] = 5.0  # read-only
    # tracked=None: tracked wherever finite
    xyz2 = xyz.copy()
    xyz2[2, 3] = np.nan
    seq2 = SkeletonSequence(t, xyz2)
    assert not seq2.tracked[2, 3] and seq2.tracked.sum() == 3 * N_JOINTS - 1
    # 0/1 integer flags are accepted
    assert SkeletonSequence(t, xyz, tracked.astype(np.int8)).tracked.dtype == np.bool_


@pytest.mark.parametrize(
    ("t", "xyz_shape", "tracked_shape", "match"),
    [
        (np.zeros((2, 1)), (2, 25, 3), (2, 25), r"t: expected shape \(T,\)"),
        (np.array([0.0, 0.1]), (2, 24, 3), (2, 25), r"xyz: expected shape \(2, 25, 3\)"),
        (np.array([0.0, 0.1]), (2, 25, 3), (2, 24), r"tracked: expected shape \(2, 25\)"),
        (np.array([0.0, 0.0]), (2, 25, 3), (2, 25), r"not strictly increasing at frame 1"),
        (np.array([0.1, 0.0]), (2, 25, 3), (2, 25), r"not strictly increasing at frame 1"),
        (np.array([0.0, np.nan]), (2, 25, 3), (2, 25), r"frame 1: non-finite time"),
    ],
)
def test_sequence_rejects_bad_arrays(t, xyz_shape, tracked_shape, match) -> None:
    with pytest.raises(MalformedInputError, match=match):
        SkeletonSequence(t, np.zeros(xyz_shape), np.ones(tracked_shape, dtype=bool))


def test_sequence_rejects_nan_in_tracked_joint_naming_frame_and_joint() -> None:
    xyz = np.zeros((3, N_JOINTS, 3))
    xyz[2, JOINT_INDEX["ElbowRight"], 1] = np.inf
    with pytest.raises(MalformedInputError, match=r"frame 2 .*joint ElbowRight: tracked but not finite"):
        SkeletonSequence(np.arange(3) / 30, xyz, np.ones((3, N_JOINTS), dtype=bool))
    with pytest.raises(MalformedInputError, match="bool"):
        SkeletonSequence(np.arange(3) / 30, np.zeros((3, N_JOINTS, 3)), np.full((3, N_JOINTS), 2))


def test_iteration_slicing_and_helpers() -> None:
    rng = np.random.default_rng(SEED)
    seq = _random_seq(rng, n=60)
    frames = list(seq)
    assert len(frames) == len(seq) and [f.t for f in frames] == seq.t.tolist()
    np.testing.assert_array_equal(frames[3].xyz, seq.xyz[3])
    np.testing.assert_array_equal(frames[3].tracked, seq.tracked[3])
    assert seq[5].t == seq.t[5]
    part = seq.between(0.5, 1.0)
    assert (part.t >= 0.5).all() and (part.t < 1.0).all()
    assert len(seq.between(0.0, 0.5)) + len(part) + len(seq.between(1.0, 99.0)) == len(seq)  # tiles
    joined = SkeletonSequence.concatenate([seq.between(0, 0.5), part, seq.between(1.0, 99)])
    np.testing.assert_array_equal(joined.t, seq.t)
    np.testing.assert_array_equal(joined.xyz, seq.xyz)
    with pytest.raises(MalformedInputError):
        SkeletonSequence.concatenate([part, seq.between(0, 0.5)])  # backwards in time
    np.testing.assert_array_equal(seq.joint("Head"), seq.xyz[:, 3])
    with pytest.raises(PerceptionError, match="valid: SpineBase"):
        seq.joint("Nose")
    moved = seq.translated([1.0, 2.0, 3.0])
    np.testing.assert_allclose(moved.xyz[seq.tracked], seq.xyz[seq.tracked] + [1.0, 2.0, 3.0])
    assert np.isnan(moved.xyz[~seq.tracked]).all()
    assert len(SkeletonSequence.empty()) == 0 and seq.duration == pytest.approx(seq.t[-1] - seq.t[0])


# ---------------------------------------------------------------------------------------------- own format
@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_own_format_round_trip_is_exact(tmp_path: Path, suffix: str) -> None:
    rng = np.random.default_rng(SEED)
    seq = _random_seq(rng)
    path = write_skeleton(tmp_path / f"rec{suffix}", seq)
    back = read_skeleton(path)
    np.testing.assert_array_equal(back.t, seq.t)
    np.testing.assert_array_equal(back.tracked, seq.tracked)
    np.testing.assert_array_equal(back.xyz, seq.xyz)  # NaN where untracked, bit-exact elsewhere
    # dispatch on contents when the extension says nothing
    odd = tmp_path / "rec.dat"
    odd.write_bytes(path.read_bytes())
    np.testing.assert_array_equal(read_skeleton(odd).xyz, seq.xyz)


def test_csv_layout_is_documented_one(tmp_path: Path) -> None:
    xyz = np.zeros((2, N_JOINTS, 3))
    xyz[:, 0] = [0.5, -0.25, 2.0]
    tracked = np.ones((2, N_JOINTS), dtype=bool)
    tracked[1, 0] = False
    path = write_skeleton(tmp_path / "a.csv", SkeletonSequence([0.0, 0.1], xyz, tracked))
    lines = path.read_text().splitlines()
    assert lines[0] == "# seamless-skeleton v1"
    assert lines[1].startswith("t,SpineBase_x,SpineBase_y,SpineBase_z,SpineBase_tracked,SpineMid_x")
    assert lines[1].endswith("ThumbRight_z,ThumbRight_tracked") and len(lines[1].split(",")) == 101
    assert lines[2].startswith("0.0,0.5,-0.25,2.0,1,")
    assert lines[3].startswith("0.1,,,,0,")


def _csv_text(rows: list[list[str]]) -> str:
    header = ",".join(["t"] + [f"{n}_{c}" for n in KINECT_JOINTS for c in ("x", "y", "z", "tracked")])
    return "# seamless-skeleton v1\n" + header + "\n" + "\n".join(",".join(r) for r in rows) + "\n"


def _csv_row(t: str, first: list[str] | None = None) -> list[str]:
    row = [t] + ["0.1", "0.2", "2.0", "1"] * N_JOINTS
    if first is not None:
        row[1:5] = first
    return row


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("t,SpineBase_x\n", r":1: expected first line '# seamless-skeleton v1'"),
        ("# seamless-skeleton v1\nt,x,y\n", r":2: expected the column header"),
        ("# seamless-skeleton v1\n", r":2: unexpected end of file: no column header"),
        (_csv_text([_csv_row("0.0")[:-1]]), r":3: expected 101 columns, got 100"),
        (_csv_text([_csv_row("0.0"), _csv_row("abc")]), r":4: t: not a number: 'abc'"),
        (_csv_text([_csv_row("0.0", ["nan", "0", "2", "1"])]), r":3: SpineBase_x: not finite: 'nan'"),
        (_csv_text([_csv_row("0.0", ["1", "", "2", "1"])]), r":3: SpineBase_y: not a number: ''"),
        (
            _csv_text([_csv_row("0.0", ["1", "1", "2", "2"])]),
            r":3: SpineBase_tracked: expected 0 or 1, got '2'",
        ),  # noqa: E501
        (_csv_text([_csv_row("0.1"), _csv_row("0.1")]), r":4: t not strictly increasing"),
    ],
)
def test_csv_malformed_names_file_and_line(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(MalformedInputError, match=re.escape(str(path)) + match):
        read_skeleton(path)


def test_csv_untracked_values_are_ignored(tmp_path: Path) -> None:
    path = tmp_path / "u.csv"
    path.write_text(_csv_text([_csv_row("0.0", ["nan", "junk", "", "0"])]))
    seq = read_skeleton(path)
    assert not seq.tracked[0, 0] and np.isnan(seq.xyz[0, 0]).all() and seq.tracked[0, 1:].all()


def _npz(path: Path, **over) -> Path:
    data = {
        "format": np.array("seamless-skeleton"),
        "version": np.array(1),
        "joints": np.array(KINECT_JOINTS),
        "t": np.array([0.0, 0.1]),
        "xyz": np.zeros((2, N_JOINTS, 3)),
        "tracked": np.ones((2, N_JOINTS), dtype=bool),
    }
    data.update(over)
    data = {k: v for k, v in data.items() if v is not None}
    np.savez(path, **data)
    return path


@pytest.mark.parametrize(
    ("over", "match"),
    [
        ({"tracked": None}, r"key 'tracked' missing"),
        ({"version": np.array(2)}, r"version: unsupported version 2"),
        ({"format": np.array("other")}, r"format: expected 'seamless-skeleton'"),
        ({"joints": np.array(KINECT_JOINTS[::-1])}, r"joints: expected the 25 Kinect V2 joint names"),
        ({"xyz": np.zeros((2, 24, 3))}, r"xyz: expected shape \(2, 25, 3\)"),
        ({"tracked": np.ones((2, N_JOINTS), dtype=np.int8)}, r"tracked: expected dtype bool"),
        ({"xyz": np.full((2, N_JOINTS, 3), np.nan)}, r"frame 0 .*joint SpineBase: tracked but not finite"),
        ({"t": np.array([0.1, 0.1])}, r"not strictly increasing"),
    ],
)
def test_npz_malformed_names_file_and_key(tmp_path: Path, over: dict, match: str) -> None:
    path = _npz(tmp_path / "bad.npz", **over)
    with pytest.raises(MalformedInputError, match=re.escape(str(path)) + ".*" + match):
        read_skeleton(path)


def test_npz_not_a_zip(tmp_path: Path) -> None:
    path = tmp_path / "x.npz"
    path.write_bytes(b"PK\x03\x04 definitely not a zip archive")
    with pytest.raises(MalformedInputError, match="not a readable seamless-skeleton .npz"):
        read_skeleton(path)


def test_unknown_formats(tmp_path: Path) -> None:
    path = tmp_path / "x.txt"
    path.write_text("hello\n")
    with pytest.raises(MalformedInputError, match="unknown skeleton format"):
        read_skeleton(path)
    with pytest.raises(PerceptionError, match="valid: .npz, .csv, .skeleton"):
        write_skeleton(tmp_path / "x.json", SkeletonSequence.empty())
    with pytest.raises(OSError):
        read_skeleton(tmp_path / "missing.skeleton")


# ---------------------------------------------------------------------------------------------- NTU RGB+D
def _joint_line(x: float, y: float, z: float, state: int = 2) -> str:
    # Real NTU joint lines: x y z depthX depthY colorX colorY orientationW X Y Z trackingState
    rest = "277.419 191.8218 1036.233 519.1677 -0.2285648 0.0199474 0.9705397 -0.07139592"
    return f"{x:.7g} {y:.7g} {z:.7g} {rest} {state}"


def _body_lines(body_id: int, base: np.ndarray, states: list[int] | None = None) -> list[str]:
    states = states if states is not None else [2] * N_JOINTS
    lines = [f"{body_id} 0 1 1 1 1 0 0.02764709 0.05745083 2", "25"]
    lines += [_joint_line(*(base + 0.01 * j), states[j]) for j in range(N_JOINTS)]
    return lines


def _ntu(frames: list[list[list[str]]]) -> str:
    out = [str(len(frames))]
    for bodies in frames:
        out.append(str(len(bodies)))
        for b in bodies:
            out += b
    return "\r\n".join(out) + "\r\n"  # the dataset's files have Windows line ends


def test_ntu_reader_keeps_one_body_and_drops_frames(tmp_path: Path) -> None:
    a = 72057594037931101
    b = 72057594037931102
    half = [2] * N_JOINTS
    half[:13] = [0] * 13  # body b: only 12 tracked joints per frame
    inferred = [2] * N_JOINTS
    inferred[JOINT_INDEX["HandLeft"]] = 1
    frames = [
        [
            _body_lines(a, np.array([0.1, 0.2, 3.0]), inferred),
            _body_lines(b, np.array([1.0, 0.0, 4.0]), half),
        ],  # noqa: E501
        [],  # no body: a dropped frame
        [_body_lines(b, np.array([1.1, 0.0, 4.0]), half), _body_lines(a, np.array([0.2, 0.2, 3.0]))],
        [_body_lines(b, np.array([1.2, 0.0, 4.0]))],
    ]
    path = tmp_path / "S001C001P001R001A001.skeleton"
    path.write_text(_ntu(frames))
    seq = read_skeleton(path)
    np.testing.assert_allclose(seq.t, [0.0, 2 / 30])  # body a, frames 0 and 2; frame 1 dropped
    np.testing.assert_allclose(seq.xyz[1, 0], [0.2, 0.2, 3.0])
    np.testing.assert_allclose(seq.xyz[0, 5], [0.15, 0.25, 3.05])
    assert seq.tracked[0, JOINT_INDEX["HandLeft"]]  # inferred counts by default
    strict = read_skeleton(path, min_tracking_state=2)
    hl = JOINT_INDEX["HandLeft"]
    assert not strict.tracked[0, hl] and np.isnan(strict.xyz[0, hl]).all()
    other = read_ntu_skeleton(path, body=b)
    np.testing.assert_allclose(other.t, [0.0, 2 / 30, 3 / 30])
    assert not other.tracked[0, :13].any() and other.tracked[2].all()
    with pytest.raises(MalformedInputError, match="bodyID 5 not in the file"):
        read_ntu_skeleton(path, body=5)


def test_ntu_ties_broken_by_motion(tmp_path: Path) -> None:
    still = [_body_lines(1, np.array([0.0, 0.0, 3.0])) for _ in range(3)]
    moving = [_body_lines(2, np.array([0.1 * i, 0.0, 3.0])) for i in range(3)]
    path = tmp_path / "two.skeleton"
    path.write_text(_ntu([[s, m] for s, m in zip(still, moving, strict=True)]))
    np.testing.assert_allclose(read_skeleton(path).xyz[:, 0, 0], [0.0, 0.1, 0.2])


def test_ntu_round_trip_with_dropped_frames(tmp_path: Path) -> None:
    rng = np.random.default_rng(SEED)
    seq = _random_seq(rng, n=50, drop=0.2)
    path = write_skeleton(tmp_path / "r.skeleton", seq)
    back = read_skeleton(path)
    np.testing.assert_allclose(back.t, seq.t - seq.t[0], atol=1e-12)
    np.testing.assert_array_equal(back.tracked, seq.tracked)
    np.testing.assert_array_equal(back.xyz, seq.xyz)  # repr() keeps full precision
    empty = read_skeleton(write_ntu_skeleton(tmp_path / "e.skeleton", SkeletonSequence.empty()))
    assert len(empty) == 0
    with pytest.raises(MalformedInputError, match="not on the 30 Hz grid"):
        write_skeleton(tmp_path / "off.skeleton", SkeletonSequence([0.0, 0.05], np.zeros((2, N_JOINTS, 3))))


def _good_ntu_lines() -> list[str]:
    body = _body_lines(7, np.array([0.0, 0.0, 3.0]))
    return _ntu([[body], [body]]).splitlines()


# Line numbers in the 2-frame good file: 1 frame count, 2 body count, 3 body info, 4 joint count,
# 5..29 joints, 30 body count, 31 body info, 32 joint count, 33..57 joints.
def _edit(lines: list[str], lineno: int, new: str | None) -> list[str]:
    out = list(lines)
    if new is None:
        del out[lineno - 1]
    else:
        out[lineno - 1] = new
    return out


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda ls: [], r":1: empty file: expected the frame count"),
        (
            lambda ls: ls[:40],
            r":41: unexpected end of file: expected joint 8 \(ShoulderRight\) of body 0 in frame 1",
        ),  # noqa: E501
        (lambda ls: ls[:3], r":4: unexpected end of file: expected joint count of body 0 in frame 0"),
        (lambda ls: _edit(ls, 1, "3"), r":58: unexpected end of file: expected body count of frame 2"),
        (lambda ls: _edit(ls, 1, "1"), r":30: trailing data after the last of 1 frames"),
        (lambda ls: _edit(ls, 1, "two"), r":1: frame count: not an integer: 'two'"),
        (lambda ls: _edit(ls, 1, "-1"), r":1: frame count: expected >= 0, got -1"),
        (lambda ls: _edit(ls, 1, "2 3"), r":1: frame count: expected 1 value, got 2"),
        (lambda ls: _edit(ls, 30, "7"), r":30: body count of frame 1: expected in 0..6, got 7"),
        (lambda ls: _edit(ls, 30, "2"), r":58: unexpected end of file: expected body 1 info line of frame 1"),
        (
            lambda ls: _edit(ls, 3, "7 0 1 1 1 1 0 0.02 2"),
            r":3: body 0 info line of frame 0: expected 10 values, got 9",
        ),  # noqa: E501
        (lambda ls: _edit(ls, 3, "7 0 1 1 1 1 0 nan 0.05 2"), r":3: leanX: not finite: 'nan'"),
        (lambda ls: _edit(ls, 3, "x7 0 1 1 1 1 0 0.1 0.05 2"), r":3: bodyID: not an integer: 'x7'"),
        (lambda ls: _edit(ls, 4, "24"), r":4: joint count: expected 25 \(Kinect V2\), got 24"),
        (lambda ls: _edit(ls, 4, "25.0"), r":4: joint count of body 0 in frame 0: not an integer: '25.0'"),
        (
            lambda ls: _edit(ls, 9, _joint_line(0, 0, 3)[:-2]),
            r":9: joint 4 \(ShoulderLeft\).*expected 12 values, got 11",
        ),  # noqa: E501
        (lambda ls: _edit(ls, 9, "0.1 abc" + _joint_line(0, 0, 3)[3:]), r":9: y: not a number: 'abc'"),
        (lambda ls: _edit(ls, 10, "NaN" + _joint_line(0, 0, 3)[1:]), r":10: x: not finite: 'NaN'"),
        (
            lambda ls: _edit(ls, 11, _joint_line(0, 0, 3).replace("1036.233", "inf")),
            r":11: colorX: not finite: 'inf'",
        ),  # noqa: E501
        (
            lambda ls: _edit(ls, 12, _joint_line(0, 0, 3, state=3)),
            r":12: trackingState: expected 0, 1 or 2, got 3",
        ),  # noqa: E501
        (
            lambda ls: _edit(ls, 12, _joint_line(0, 0, 3)[:-1] + "2.0"),
            r":12: trackingState: not an integer: '2.0'",
        ),  # noqa: E501
        (lambda ls: _edit(ls, 20, ""), r":20: joint 15 \(FootLeft\).*expected 12 values, got 0"),
        (
            lambda ls: ls[:29] + ["1"] + ls[2:20],
            r":49: unexpected end of file: expected joint 16 \(HipRight\)",
        ),  # noqa: E501
    ],
)
def test_ntu_malformed_names_file_and_line(tmp_path: Path, mutate, match: str) -> None:
    path = tmp_path / "bad.skeleton"
    path.write_text("\n".join(mutate(_good_ntu_lines())) + "\n")
    with pytest.raises(MalformedInputError, match=re.escape(str(path)) + match):
        read_skeleton(path)


def test_ntu_duplicate_body_and_binary_garbage(tmp_path: Path) -> None:
    body = _body_lines(7, np.array([0.0, 0.0, 3.0]))
    path = tmp_path / "dup.skeleton"
    path.write_text(_ntu([[body, body]]))
    dup = re.escape(str(path)) + r":30: bodyID 7 appears twice in frame 0"
    with pytest.raises(MalformedInputError, match=dup):
        read_skeleton(path)
    junk = tmp_path / "junk.skeleton"
    junk.write_bytes(b"1\n\xff\xfe\x00binary")
    with pytest.raises(MalformedInputError, match="not a text file"):
        read_skeleton(junk)


def test_good_ntu_fixture_reads() -> None:
    # Guard for the malformed cases above: the unmutated file is valid.
    lines = _good_ntu_lines()
    assert len(lines) == 57


def test_good_ntu_fixture_parses(tmp_path: Path) -> None:
    path = tmp_path / "good.skeleton"
    path.write_text("\n".join(_good_ntu_lines()) + "\n\n")  # trailing blank lines are fine
    seq = read_skeleton(path)
    assert len(seq) == 2 and seq.tracked.all()


def test_public_names_import() -> None:
    import importlib

    import perception

    mine = (
        "perception.streams.skeleton",
        "perception.lma",
        "perception.states",
        "perception.synthetic.body",
    )  # noqa: E501
    for module in mine:
        mod = importlib.import_module(module)
        for name in mod.__all__:
            assert hasattr(mod, name), f"{module}.{name}"
    names = ["read_skeleton", "write_skeleton", "SkeletonSequence", "body_states", "BodyStateTracker"]
    names += ["lma_features"]
    names += ["lma_features_from_points", "synthesize_body", "SyntheticBody", "BodyTraits"]
    for name in names:
        assert name in perception.__all__ and getattr(perception, name) is not None


# ------------------------------------------------------------------------------------------ non-regular files
def _call_with_deadline(fn, seconds: float = 10.0):
    """Run ``fn`` in a thread; fail (instead of hanging the suite) if it does not return in time."""
    import threading

    box: dict[str, BaseException | object] = {}

    def target() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - handed back to the test
            box["error"] = exc

    th = threading.Thread(target=target, daemon=True)
    th.start()
    th.join(seconds)
    return th.is_alive(), box


def _unblock(fifo: Path) -> None:
    """Open the FIFO for writing (non-blocking) so that a reader stuck in open() returns."""
    import os

    try:
        fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
        os.close(fd)
    except OSError:
        pass


READERS = {
    "read_skeleton": lambda p: read_skeleton(p),
    "read_ntu_skeleton": lambda p: read_ntu_skeleton(p),
    "read_kinect_csv_arrays": lambda p: __import__(
        "perception.streams.kinect_csv", fromlist=["x"]
    ).read_kinect_csv_arrays(p),
}


@pytest.mark.parametrize("suffix", ["", ".skeleton", ".csv", ".npz", ".bvh", ".json", ".txt"])
@pytest.mark.parametrize("reader", sorted(READERS))
def test_fifo_is_refused_without_blocking(tmp_path: Path, suffix: str, reader: str) -> None:
    import os

    if not hasattr(os, "mkfifo"):
        pytest.skip("no named pipes on this platform")
    fifo = tmp_path / f"pipe{suffix}"
    os.mkfifo(fifo)
    alive, box = _call_with_deadline(lambda: READERS[reader](fifo))
    if alive:
        _unblock(fifo)
        pytest.fail(f"{reader} blocked on a FIFO")
    err = box.get("error")
    assert isinstance(err, MalformedInputError), box
    kind = "a named pipe (FIFO)"
    assert str(err) == f"{fifo}: not a regular file ({kind}); recordings are read from regular files only"


def test_directory_and_device_are_refused(tmp_path: Path) -> None:
    d = tmp_path / "take.skeleton"
    d.mkdir()
    for fn in READERS.values():
        with pytest.raises(MalformedInputError, match=r"take\.skeleton: not a regular file \(a directory\)"):
            fn(d)
    if Path("/dev/null").exists():
        alive, box = _call_with_deadline(lambda: read_skeleton("/dev/null"))
        assert not alive
        assert isinstance(box.get("error"), MalformedInputError)
        assert "a character device" in str(box["error"])
    with pytest.raises(FileNotFoundError):
        read_skeleton(tmp_path / "missing.csv")


def test_open_regular_file_refuses_a_swap_to_fifo(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A file replaced by a FIFO between the stat and the open is refused on the descriptor (no block)."""
    import os

    import perception.streams.source_file as sf

    if not hasattr(os, "mkfifo"):
        pytest.skip("no named pipes on this platform")
    fifo = tmp_path / "swapped.csv"
    os.mkfifo(fifo)
    monkeypatch.setattr(sf, "check_regular_file", lambda path: None)  # the stat saw a regular file
    alive, box = _call_with_deadline(lambda: sf.open_regular_file(fifo))
    if alive:
        _unblock(fifo)
        pytest.fail("open_regular_file blocked on a FIFO")
    assert isinstance(box.get("error"), MalformedInputError) and "named pipe" in str(box["error"])


# ------------------------------------------------------------------------------------------------- fuzzing
_TOKENS = [b"1e999", b"nan", b"NaN", b"-", b",", b"\n", b"\r", b"{", b"}", b"[", b"]", b'"', b":", b"9" * 40]
_TOKENS += [b"\xff", "\u0663".encode(), b"1_0", b"null", b"true", b"-1", b"0", b" ", b"\x00", b"#"]


_DELIMS = b",\n\r \t:[{}]"


def _mutate(data: bytes, edits: list[tuple[int, int, int]]) -> bytes:
    out = bytearray(data)
    for pos, op, arg in edits:
        if not out:
            break
        i = pos % len(out)
        if op == 0:  # replace a whole field (from a delimiter to the next) by a token
            starts = [0] + [k + 1 for k, c in enumerate(out) if c in _DELIMS]
            i = min(starts[pos % len(starts)], len(out) - 1)
            j = i
            while j < len(out) and out[j] not in _DELIMS:
                j += 1
            out[i : max(j, i + 1)] = _TOKENS[arg % len(_TOKENS)]
        elif op == 1:  # delete a span
            del out[i : i + 1 + arg % 64]
        elif op == 2:  # duplicate a span
            out[i:i] = out[i : i + 1 + arg % 256]
        else:  # truncate
            del out[i:]
    return bytes(out)


def _fuzz_sources(tmp_path: Path) -> dict[str, bytes]:
    """Small valid files of every text format read_skeleton knows (BVH has its own fuzz tests)."""
    import json

    data = Path(__file__).parent / "data"
    seq = _random_seq(np.random.default_rng(SEED), n=3, drop=0.0)
    out = {
        "own.csv": write_skeleton(tmp_path / "src.csv", seq).read_bytes(),
        "ntu.skeleton": write_ntu_skeleton(tmp_path / "src.skeleton", seq).read_bytes(),
        "kinect.csv": b"".join(
            (data / "kinect_csv" / "Ges01_wavehand.csv").read_bytes().splitlines(True)[:3]
        ),
        "pose.csv": b"".join(
            (data / "trackers" / "mediapipe_wavehand.csv").read_bytes().splitlines(True)[:3]
        ),
    }
    k4 = json.loads((data / "trackers" / "k4abt_wavehand.json").read_text())
    k4["frames"] = k4["frames"][:2]
    out["bt.json"] = json.dumps(k4).encode()
    mp = json.loads((data / "trackers" / "mediapipe_wavehand.json").read_text())
    out["pose.json"] = json.dumps(mp[:2]).encode()
    return out


def test_fuzzed_files_give_a_sequence_or_one_clear_error(tmp_path: Path) -> None:
    """Mutated files of every text format: a valid sequence, or one MalformedInputError naming the file."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    sources = _fuzz_sources(tmp_path)
    edit = st.tuples(st.integers(0, 10**6), st.integers(0, 3), st.integers(0, 10**4))

    @settings(max_examples=300, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
    @given(name=st.sampled_from(sorted(sources)), edits=st.lists(edit, min_size=1, max_size=4))
    def check(name: str, edits: list[tuple[int, int, int]]) -> None:
        p = tmp_path / name
        p.write_bytes(_mutate(sources[name], edits))
        try:
            seq = read_skeleton(p)
        except MalformedInputError as exc:
            msg = str(exc)
            assert msg.startswith(str(p)) and "\n" not in msg, msg
        else:
            assert isinstance(seq, SkeletonSequence)
            assert np.isfinite(seq.xyz[seq.tracked]).all() and np.isfinite(seq.t).all()

    check()


def test_ntu_fast_path_equals_line_by_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Bodies parsed all at once give what the field-by-field parser gives (random file, small blocks)."""
    import perception.streams.skeleton as sk
    import perception.streams.source_file as sf

    rng = np.random.default_rng(SEED)
    frames = []
    for f in range(40):
        bodies = [_body_lines(7, rng.normal([0, 0, 3], 0.5), rng.integers(0, 3, N_JOINTS).tolist())]
        if f % 3 == 0:
            bodies.append(_body_lines(9, rng.normal([1, 0, 3], 0.5)))
        frames.append(bodies if f % 11 else [])
    path = tmp_path / "many.skeleton"
    path.write_text(_ntu(frames))
    fast = read_ntu_skeleton(path)
    monkeypatch.setattr(sk, "_NTU_PLAIN_CHARS", {})  # no body is plain: field by field
    real_blocks = sf.iter_line_blocks
    monkeypatch.setattr(sk, "iter_line_blocks", lambda fh, p: real_blocks(fh, p, block_bytes=333))
    slow = read_ntu_skeleton(path)
    assert len(fast) == 36
    np.testing.assert_array_equal(fast.t, slow.t)
    np.testing.assert_array_equal(fast.xyz, slow.xyz)
    np.testing.assert_array_equal(fast.tracked, slow.tracked)
    text = _ntu([[_body_lines(7, np.array([1e999, 0.0, 3.0]))]])
    for name, token in (("inf", "inf"), ("big", "1e999")):  # the second passes the plain characters
        (tmp_path / f"{name}.skeleton").write_text(text.replace("inf", token))
        with pytest.raises(MalformedInputError, match=rf"{name}\.skeleton:5: x: not finite: '{token}'"):
            read_ntu_skeleton(tmp_path / f"{name}.skeleton")


@pytest.mark.parametrize("suffix", [".npz", ".csv", ".skeleton"])
def test_writers_replace_files_atomically(
    tmp_path: Path, suffix: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A write that fails half-way leaves the old file whole and no temporary file behind."""
    import perception.io as pio

    seq = _random_seq(np.random.default_rng(SEED), n=5, drop=0.0)
    path = write_skeleton(tmp_path / f"take{suffix}", seq)
    before = path.read_bytes()

    def broken_fsync(fd: int) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(pio.os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="disk full"):
        write_skeleton(path, seq.translated([1.0, 0.0, 0.0]))
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]
