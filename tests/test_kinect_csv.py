"""The Kinect V2 body data CSV reader (KinectReader format): hand-written files and one real capture."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from perception import MalformedInputError, PerceptionError, read_skeleton
from perception.streams.kinect_csv import (
    KINECT_CSV_FIELDS,
    TICKS_PER_SECOND,
    is_kinect_csv,
    read_kinect_csv_arrays,
)
from perception.streams.skeleton import JOINT_INDEX as J
from perception.thesis import KINECT_JOINTS

REAL = Path(__file__).parent / "data" / "kinect_csv" / "Ges01_wavehand.csv"


def _line(
    tick: int,
    joint_xyz: dict[int, tuple[float, float, float]] | None = None,
    states: dict[int, int] | None = None,
    trailing: str = ",",
) -> str:
    """One frame: joint j at (j/100, -j/100, 2 + j/1000) unless overridden, state 2 unless overridden."""
    cells = [str(tick)]
    for j in range(25):
        x, y, z = (joint_xyz or {}).get(j, (j / 100, -j / 100, 2 + j / 1000))
        cells += [repr(x), repr(y), repr(z), str((states or {}).get(j, 2))]
    return ",".join(cells) + trailing


def _write(tmp_path: Path, lines: list[str], name: str = "joints.csv", eol: str = "\n") -> Path:
    p = tmp_path / name
    p.write_bytes(eol.join(lines).encode() + eol.encode())
    return p


def test_hand_written_file_known_answers(tmp_path: Path) -> None:
    t0 = 89810293609
    lines = [
        _line(t0),
        _line(t0 + 333_333, {J["HandLeft"]: (0.25, -0.5, 2.5)}, {J["HandLeft"]: 1}),
        "",  # blank lines are skipped
        _line(t0 + 1_000_000, {J["HandRight"]: (0.0, 0.0, 0.0)}, {J["HandRight"]: 0}),  # frame dropped
    ]
    p = _write(tmp_path, lines, eol="\r\n")
    rec = read_kinect_csv_arrays(p)
    np.testing.assert_allclose(rec.t, [0.0, 0.0333333, 0.1], atol=1e-12)
    assert rec.ticks.tolist() == [t0, t0 + 333_333, t0 + 1_000_000]
    assert rec.xyz.shape == (3, 25, 3) and rec.state.shape == (3, 25)
    j = J["ElbowRight"]  # index 9
    np.testing.assert_array_equal(rec.xyz[0, j], [0.09, -0.09, 2.009])
    np.testing.assert_array_equal(rec.xyz[1, J["HandLeft"]], [0.25, -0.5, 2.5])
    assert rec.state[1, J["HandLeft"]] == 1 and rec.state[2, J["HandRight"]] == 0
    assert np.isnan(rec.xyz[2, J["HandRight"]]).all()  # state 0: no position
    assert int((rec.state == 2).sum()) == 3 * 25 - 2
    # min_tracking_state 1 (default, as for NTU): inferred counts; 2: tracked only.
    seq = read_skeleton(p)
    assert seq.tracked[1, J["HandLeft"]] and not seq.tracked[2, J["HandRight"]]
    np.testing.assert_array_equal(seq.xyz, rec.xyz)
    np.testing.assert_array_equal(seq.t, rec.t)
    seq2 = read_skeleton(p, min_tracking_state=2)
    assert not seq2.tracked[1, J["HandLeft"]] and np.isnan(seq2.xyz[1, J["HandLeft"]]).all()
    assert int(seq2.tracked.sum()) == 3 * 25 - 2
    with pytest.raises(PerceptionError, match="min_tracking_state"):
        rec.tracked(0)


def test_dispatch_without_trailing_comma_and_other_extension(tmp_path: Path) -> None:
    lines = [_line(10, trailing=""), _line(20, trailing="")]
    for name in ("take.csv", "take.txt", "take"):
        seq = read_skeleton(_write(tmp_path, lines, name=name))
        assert len(seq) == 2 and seq.t[1] == pytest.approx(10 / TICKS_PER_SECOND)
    assert is_kinect_csv(b"123,0.1,") and is_kinect_csv(b"\xef\xbb\xbf123,0.1")
    assert not is_kinect_csv(b"# seamless-skeleton v1\n") and not is_kinect_csv(b"12\n1\n")


def test_own_csv_still_reads(tmp_path: Path) -> None:
    from perception import SkeletonSequence, write_skeleton

    seq = SkeletonSequence(np.array([0.0, 0.1]), np.ones((2, 25, 3)))
    back = read_skeleton(write_skeleton(tmp_path / "own.csv", seq))
    np.testing.assert_array_equal(back.xyz, seq.xyz)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda ls: ls[:1] + [ls[1].rsplit(",", 3)[0]], r":2: expected 101 fields .*got 99"),
        (lambda ls: ls[:1] + [ls[1] + "0.5,"], r":2: expected 101 fields .*got 102"),
        (lambda ls: ls[:1] + ["12.5" + ls[1][ls[1].index(",") :]], r":2: timestamp: not an integer"),
        (lambda ls: [ls[0].replace("0.05,", "0.o5,", 1)] + ls[1:], r":1: ElbowLeft\.x: not a number"),
        (lambda ls: [ls[0].replace("0.05,", "nan,", 1)] + ls[1:], r":1: ElbowLeft\.x: not finite"),
        (lambda ls: [ls[0].replace(",2,", ",3,", 1)] + ls[1:], r":1: SpineBase\.state: expected"),
        (lambda ls: [ls[0].replace(",2,", ",,", 1)] + ls[1:], r":1: SpineBase\.state: .* got ''"),
        (lambda ls: [ls[1], ls[0]], r":2: timestamp 10 not after the previous frame's 20 \(line 1\)"),
        (lambda ls: [ls[0], ls[0]], r":2: timestamp 10 not after"),
        (lambda ls: ["", " "], r":1: no frames"),
    ],
)
def test_malformed_rows_name_file_and_line(tmp_path: Path, mutate, message: str) -> None:
    lines = mutate([_line(10), _line(20)])
    p = _write(tmp_path, lines)
    with pytest.raises(MalformedInputError, match=re.escape(str(p)) + message):
        read_kinect_csv_arrays(p)


def test_not_text(tmp_path: Path) -> None:
    p = tmp_path / "bad.csv"
    p.write_bytes(b"123,\xff\xfe")
    with pytest.raises(MalformedInputError, match="not a text file"):
        read_skeleton(p)


def test_real_capture() -> None:
    """A real KinectReader capture (microsoft/LabanotationSuite, MIT; tests/data/kinect_csv/README.md)."""
    rec = read_kinect_csv_arrays(REAL)
    assert KINECT_CSV_FIELDS == 101 and len(KINECT_JOINTS) == 25
    assert rec.xyz.shape == (154, 25, 3)
    assert rec.ticks[0] == 89810293609
    np.testing.assert_array_equal(rec.xyz[0, J["SpineBase"]], [0.0111604, -0.367822, 2.69467])
    assert rec.t[-1] == pytest.approx(5.1669343)
    assert {int(s): int((rec.state == s).sum()) for s in (0, 1, 2)} == {0: 0, 1: 13, 2: 3837}
    dt = np.diff(rec.t)
    assert 0.032 < float(np.median(dt)) < 0.034 and dt.max() < 0.07  # ~30 Hz, at most one dropped frame
    # A plausible standing person facing the sensor: head above neck above SpineMid above SpineBase,
    # shoulders 0.3-0.45 m apart, about 2.7 m away.
    y = rec.xyz[:, :, 1]
    assert (y[:, J["Head"]] > y[:, J["Neck"]]).all() and (y[:, J["Neck"]] > y[:, J["SpineMid"]]).all()
    assert (y[:, J["SpineMid"]] > y[:, J["SpineBase"]]).all()
    width = np.linalg.norm(rec.xyz[:, J["ShoulderLeft"]] - rec.xyz[:, J["ShoulderRight"]], axis=-1)
    assert 0.3 < float(np.median(width)) < 0.45
    assert 2.5 < float(np.median(rec.xyz[:, J["SpineMid"], 2])) < 2.9
    seq = read_skeleton(REAL)
    assert len(seq) == 154 and seq.tracked.all()


# ------------------------------------------------------------------------------ bounds, blocks, non-files
@pytest.mark.parametrize(
    ("tick", "message"),
    [
        (2**63, r":2: timestamp 9223372036854775808 outside 0\.\.9223372036854775807"),
        (10**30, r":2: timestamp 10{30} outside"),
        (10 + 10**17, r":2: timestamp 100000000000000010 is 1e\+10 s after the first frame; recordings"),
        (10 + 86_400 * TICKS_PER_SECOND + 1, r":2: timestamp \d+ is 86400 s after the first frame"),
    ],
)
def test_timestamps_out_of_bounds_name_the_line(tmp_path: Path, tick: int, message: str) -> None:
    p = _write(tmp_path, [_line(10), _line(tick)])
    with pytest.raises(MalformedInputError, match=re.escape(str(p)) + message):
        read_kinect_csv_arrays(p)
    with pytest.raises(MalformedInputError, match=message):
        read_skeleton(p)


def test_negative_timestamp_and_overflowing_number(tmp_path: Path) -> None:
    p = _write(tmp_path, [_line(-5)])
    with pytest.raises(MalformedInputError, match=r":1: timestamp -5 outside 0\.\."):
        read_kinect_csv_arrays(p)
    p = _write(tmp_path, [_line(10), _line(20, {J["Head"]: (0.0, 1e999, 0.0)})])
    with pytest.raises(MalformedInputError, match=r":2: Head\.y: not finite: 'inf'"):
        read_kinect_csv_arrays(p)
    p = _write(tmp_path, [_line(10), "20," + ",".join(["1e999", "0", "0", "2"] * 25)])
    with pytest.raises(MalformedInputError, match=r":2: SpineBase\.x: not finite: '1e999'"):
        read_kinect_csv_arrays(p)


def test_first_error_in_file_order_across_blocks(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import perception.streams.kinect_csv as kc

    monkeypatch.setattr(kc, "_BLOCK_BYTES", 700)  # about one row per block
    p = _write(tmp_path, [_line(10), _line(30), _line(20), _line(40)[:-9]])
    msg = r":3: timestamp 20 not after the previous frame's 30 \(line 2\)"
    with pytest.raises(MalformedInputError, match=msg):
        read_kinect_csv_arrays(p)
    p = _write(tmp_path, [_line(10), _line(20), "x" * (3 * kc.MAX_LINE_BYTES)])
    with pytest.raises(MalformedInputError, match=rf":3: line longer than {kc.MAX_LINE_BYTES} bytes"):
        read_kinect_csv_arrays(p)


def test_block_parse_equals_field_by_field_parse(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The block-wise fast path and the field-by-field parser agree on a messy file of random rows."""
    import perception.streams.kinect_csv as kc

    seed = 20261222
    print(f"seed {seed}")
    rng = np.random.default_rng(seed)
    lines, tick = [], 10**12
    for _ in range(300):
        tick += int(rng.integers(300_000, 700_000))
        xyz = {j: tuple(float(v) for v in rng.normal(0, 1, 3)) for j in range(25)}
        states = {j: int(rng.integers(0, 3)) for j in range(25)}
        line = _line(tick, xyz, states, trailing="," if rng.random() < 0.5 else "")
        if rng.random() < 0.1:
            line = " " + line.replace(",", " ,", 3)  # blanks around cells are allowed
        lines.append(line)
        if rng.random() < 0.05:
            lines.append("")
    text = "\r\n".join(lines) + "\r\n"
    p = tmp_path / "messy.csv"
    p.write_bytes(b"\xef\xbb\xbf" + text.encode())
    monkeypatch.setattr(kc, "_BLOCK_BYTES", 4096)
    fast = read_kinect_csv_arrays(p)
    monkeypatch.setattr(kc, "_PLAIN_CHARS", {})  # no block is plain: row by row with the row pattern
    rows = read_kinect_csv_arrays(p)
    monkeypatch.setattr(kc, "_ROW", re.compile(r"(?!)"))  # every row through the field-by-field parser
    slow = read_kinect_csv_arrays(p)
    assert fast.xyz.shape == (300, 25, 3)
    for other in (rows, slow):
        np.testing.assert_array_equal(fast.xyz, other.xyz)
        np.testing.assert_array_equal(fast.state, other.state)
        np.testing.assert_array_equal(fast.ticks, other.ticks)
        np.testing.assert_array_equal(fast.t, other.t)
    # Against the numbers written, independently of both parsers.
    first = lines[0].strip().split(",")
    assert fast.ticks[0] == int(first[0])
    if first[4].strip() != "0":
        assert fast.xyz[0, 0, 0] == float(first[1])


def test_property_any_row_values_give_frames_or_one_clear_error(tmp_path: Path) -> None:
    """Rows with any timestamps (beyond int64 too) and odd cells: valid arrays or one MalformedInputError."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    cells = st.sampled_from(
        [
            "0.5",
            "1e999",
            "-1e999",
            "nan",
            "inf",
            "1_0",
            "\u0663",
            "-0",
            "+.5e3",
            "",
            " 1 ",
            "3",
            "2",
            "0x1",
            "1e-400",
            "9" * 400,
        ]
    )

    @settings(
        max_examples=150,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture],
    )
    @given(
        ticks=st.one_of(
            st.lists(st.integers(0, 2**65), min_size=1, max_size=4, unique=True).map(sorted),
            st.lists(st.integers(-(2**70), 2**70), min_size=1, max_size=4),
        ),
        cell=st.one_of(st.none(), cells),
        field=st.integers(0, 100),
        row=st.integers(0, 3),
    )
    def check(ticks: list[int], cell: str | None, field: int, row: int) -> None:
        lines = [_line(t) for t in ticks]
        parts = lines[row % len(lines)].split(",")
        if cell is not None:
            parts[field] = cell
        lines[row % len(lines)] = ",".join(parts)
        p = _write(tmp_path, lines)
        try:
            rec = read_kinect_csv_arrays(p)
        except MalformedInputError as exc:
            assert str(exc).startswith(f"{p}:") and "\n" not in str(exc)
            return
        assert np.isfinite(rec.t).all() and (np.diff(rec.t) > 0).all() and rec.t[-1] <= 86_400
        assert rec.ticks.dtype == np.int64 and (rec.ticks >= 0).all()
        assert np.isfinite(rec.xyz[rec.state > 0]).all() and set(np.unique(rec.state)) <= {0, 1, 2}

    check()


@pytest.mark.parametrize("plain", [True, False])
def test_first_error_in_file_order_within_a_block(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, plain
) -> None:
    """Several problems in one block: the earliest line is reported, whichever parser path runs."""
    import perception.streams.kinect_csv as kc

    if not plain:
        monkeypatch.setattr(kc, "_PLAIN_CHARS", {})
    lines = [_line(10), _line(30), _line(20), _line(2**64), _line(40, {3: (1e999, 0.0, 0.0)})]
    p = _write(tmp_path, lines)
    with pytest.raises(MalformedInputError, match=r":3: timestamp 20 not after"):
        read_kinect_csv_arrays(p)
    p = _write(tmp_path, [_line(10), _line(2**64), _line(5)])
    with pytest.raises(MalformedInputError, match=r":2: timestamp 18446744073709551616 outside"):
        read_kinect_csv_arrays(p)
    p = _write(tmp_path, [_line(10), _line(5, {3: (1e999, 0.0, 0.0)})])
    with pytest.raises(MalformedInputError, match=r":2: Head\.x: not finite"):
        read_kinect_csv_arrays(p)
    p = _write(tmp_path, [_line(10), _line(20).replace(",2,", ",2.0,", 1), _line(15)])
    with pytest.raises(MalformedInputError, match=r":2: SpineBase\.state: expected tracking state 0, 1 or 2"):
        read_kinect_csv_arrays(p)
