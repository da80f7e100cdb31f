"""BVH reader on hostile input, grouped by cause: header counts, numbers, hierarchy syntax, file kinds, size.

Every error is one MalformedInputError line naming the file and the line.
"""

from __future__ import annotations

import os
import threading
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from perception import MalformedInputError, read_skeleton
from perception.streams.bvh import MAX_JOINTS, MAX_VALUES, parse_bvh

DATA = Path(__file__).parent / "data" / "bvh"
CMU = DATA / "cmu_style_inches.bvh"  # 21 joints, 69 channels, 3 frames; "Frames:" on line 146
TEXT = CMU.read_text()
LINES = TEXT.splitlines()
FRAMES_LINE = LINES.index("Frames: 3") + 1


def _write(tmp_path: Path, text: str, name: str = "x.bvh") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _with(tmp_path: Path, old: str, new: str) -> Path:
    assert old in TEXT
    return _write(tmp_path, TEXT.replace(old, new, 1))


# ------------------------------------------------------------------------- counts the header claims
@pytest.mark.parametrize("claim", [10**9, 10**18, 10**30])
def test_a_frame_count_beyond_the_limit_is_refused_before_reading(tmp_path: Path, claim: int) -> None:
    p = _with(tmp_path, "Frames: 3", f"Frames: {claim}")
    with pytest.raises(
        MalformedInputError, match=rf"x.bvh:{FRAMES_LINE}: Frames: {claim} is more than the limit"
    ):
        read_skeleton(p)


def test_memory_follows_the_frames_read_not_the_frames_claimed(tmp_path: Path) -> None:
    claim = MAX_VALUES // 69  # the most frames of 69 channels allowed; 3 present
    p = _with(tmp_path, "Frames: 3", f"Frames: {claim}")
    tracemalloc.start()
    try:
        with pytest.raises(MalformedInputError, match=rf"x.bvh:\d+: file ends after 3 of {claim} frames"):
            read_skeleton(p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20 << 20  # a preallocation would be 2^28 x 8 B = 2 GiB


# --------------------------------------------------------------------------------------- numbers
@pytest.mark.parametrize("bad", ["٣", "0_3", "1_0", "3.0", "0x3", "3e0", "", "3 frames"])
def test_frame_count_must_be_a_plain_ascii_integer(tmp_path: Path, bad: str) -> None:
    p = _with(tmp_path, "Frames: 3", f"Frames: {bad}")
    with pytest.raises(MalformedInputError, match=rf"x.bvh:{FRAMES_LINE}: Frames: not an integer"):
        read_skeleton(p)


@pytest.mark.parametrize("bad", ["1e308", "0", "-0.01", "nan", "inf", "1e-9", "٠.٠١", "0_01", "11"])
def test_frame_time_must_be_a_plausible_period(tmp_path: Path, bad: str) -> None:
    p = _with(tmp_path, "Frame Time: 0.0083333", f"Frame Time: {bad}")
    with pytest.raises(MalformedInputError, match=rf"x.bvh:{FRAMES_LINE + 1}: Frame Time: "):
        read_skeleton(p)


@pytest.mark.parametrize(
    "bad", ["1_0", "٣", "nan", "-inf", "1e999", "0x1p3", "1,5", "1-2", "1e", "--1", "1.2.3"]
)
def test_channel_values_must_be_plain_finite_ascii_numbers(tmp_path: Path, bad: str) -> None:
    vals = LINES[-2].split()
    vals[30] = bad  # channel 31: LeftHand Zrotation
    p = _write(tmp_path, "\n".join(LINES[:-2] + [" ".join(vals), LINES[-1]]) + "\n")
    n = len(LINES) - 1
    with pytest.raises(MalformedInputError, match=rf"x.bvh:{n}: frame 1, channel 31 \(LeftHand Zrotation\): "
                       r"not (a number|finite)"):  # fmt: skip
        read_skeleton(p)


@pytest.mark.parametrize(("old", "new", "match"), [
    ("OFFSET 0 2 0", "OFFSET 0 ٢ 0", r":8: OFFSET value 2: not a number"),
    ("OFFSET 0 2 0", "OFFSET 0 2_0 0", r":8: OFFSET value 2: not a number"),
    ("OFFSET 0 2 0", "OFFSET 0 1e999 0", r":8: OFFSET value 2: not finite"),
    ("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS ٣ Zrotation Yrotation Xrotation", r":9: CHANNELS: expected a channel count"),
])  # fmt: skip
def test_hierarchy_numbers_are_strict(tmp_path: Path, old: str, new: str, match: str) -> None:
    with pytest.raises(MalformedInputError, match=match):
        read_skeleton(_with(tmp_path, old, new))


def test_control_characters_and_a_byte_order_mark(tmp_path: Path) -> None:
    p = _write(tmp_path, TEXT.replace(LINES[-1], LINES[-1].replace(" ", "\x0c ", 1)))
    with pytest.raises(MalformedInputError, match=rf"x.bvh:{len(LINES)}: frame 2: unexpected character b'\\x0c'"):
        read_skeleton(p)
    bom = tmp_path / "bom.bvh"
    bom.write_bytes(b"\xef\xbb\xbf" + CMU.read_bytes())
    np.testing.assert_array_equal(read_skeleton(bom).xyz, read_skeleton(CMU).xyz)


def test_many_frames_of_good_numbers_parse_exactly(tmp_path: Path) -> None:
    """The block parser against Python's float(), over block boundaries (5,000 frames, odd spacing, CRLF)."""
    rng = np.random.default_rng(7)
    head = TEXT[: TEXT.index("Frames:")]
    n = 5000
    vals = rng.uniform(-180, 180, (n, 69)).round(rng.integers(0, 9))
    rows = ["\t".join(f"{v:.6g}" if k % 3 else f" {float(v)!r} " for k, v in enumerate(r)) for r in vals]
    p = _write(tmp_path, head + f"Frames: {n}\r\nFrame Time: 0.01\r\n" + "\r\n".join(rows) + "\r\n\r\n")
    got = parse_bvh(p).motion
    ref = np.array([[float(t) for t in r.split()] for r in rows])
    np.testing.assert_array_equal(got, ref)


# ------------------------------------------------------------------------------- hierarchy syntax
@pytest.mark.parametrize(("old", "new", "match"), [
    # a JOINT line without its { } block (the old reader gave NaN positions)
    ("JOINT Spine1\n      {\n", "JOINT Spine1\n", r"x.bvh:15: expected '\{' to open JOINT 'Spine1' \(line 14\); got 'OFFSET 0 4 0'"),
    ("End Site\n            {\n              OFFSET 0 3 0\n            }\n", "End Site\n",
     r"x.bvh:\d+: expected '\{' to open End Site \(line \d+\); got '\}'"),
    ("OFFSET 0 2 0\n", "OFFSET 0 2 0\n    OFFSET 0 2 0\n", r"x.bvh:9: a second OFFSET for joint 'LowerBack'"),
    ("OFFSET 0 2 0\n", "", r"x.bvh:\d+: joint 'LowerBack' \(line 6\) has no OFFSET"),
    ("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 3 Zrotation Zrotation Xrotation", r"x.bvh:9: CHANNELS: 'Zrotation' twice"),
    ("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 3 Zrotation Yrotation Wrotation", r"x.bvh:9: CHANNELS: unknown channel"),
    ("JOINT LowerBack", "JOINT", r"x.bvh:6: JOINT without a name"),
    ("MOTION", "MOTION\nROOT Again", r"x.bvh:\d+: expected 'Frames:'"),
])  # fmt: skip
def test_hierarchy_syntax_errors_name_the_line(tmp_path: Path, old: str, new: str, match: str) -> None:
    with pytest.raises(MalformedInputError, match=match):
        read_skeleton(_with(tmp_path, old, new))


def test_trailing_and_missing_frames(tmp_path: Path) -> None:
    p = _write(tmp_path, "\n".join(LINES[: FRAMES_LINE - 1] + ["Frames: 0", LINES[FRAMES_LINE]]) + "\n")
    with pytest.raises(MalformedInputError, match=rf"x.bvh:{FRAMES_LINE}: no frames"):
        read_skeleton(p)
    with pytest.raises(
        MalformedInputError, match=rf"x.bvh:{len(LINES) + 1}: trailing data after the last of 3"
    ):
        read_skeleton(_write(tmp_path, TEXT + LINES[-1] + "\n"))
    with pytest.raises(MalformedInputError, match=r"x.bvh:\d+: file ends after 0 of 3 frames"):
        read_skeleton(_write(tmp_path, "\n".join(LINES[: FRAMES_LINE + 1]) + "\n"))
    p = tmp_path / "bin.bvh"
    p.write_bytes(b"HIERARCHY\nROOT \xff\xfe\n")
    with pytest.raises(MalformedInputError, match=r"bin.bvh:2: not a text file"):
        read_skeleton(p)


# ------------------------------------------------------------------------------------ file kinds
@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "take.bvh"
    os.mkfifo(fifo)
    result: list[BaseException | None] = []

    def run() -> None:
        try:
            read_skeleton(fifo)
            result.append(None)
        except BaseException as e:  # noqa: BLE001 - handed to the test thread
            result.append(e)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(10)
    if t.is_alive():  # unblock the reader before failing
        with open(fifo, "w"):
            pass
        pytest.fail("reading a FIFO blocked")
    assert isinstance(result[0], MalformedInputError) and "take.bvh: not a regular file" in str(result[0])


def test_devices_folders_and_missing_files_are_refused(tmp_path: Path) -> None:
    for p in (Path("/dev/zero"), tmp_path):
        if p.exists():
            with pytest.raises(MalformedInputError, match="not a regular file"):
                parse_bvh(p)
    with pytest.raises(MalformedInputError, match=r"nope.bvh: no such file"):
        parse_bvh(tmp_path / "nope.bvh")


# ---------------------------------------------------------------------------------------- size
def _chain(n: int, channels: str = "CHANNELS 1 Xrotation") -> str:
    lines = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0", "CHANNELS 6 Xposition Yposition Zposition Zrotation "
             "Xrotation Yrotation"]  # fmt: skip
    for k in range(1, n):
        lines += [f"JOINT j{k}", "{", "OFFSET 0 1 0", channels]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * n
    lines += ["MOTION", "Frames: 2", "Frame Time: 0.01"] + [" ".join(["0"] * (6 + n - 1))] * 2
    return "\n".join(lines) + "\n"


def test_joint_limit(tmp_path: Path) -> None:
    p = _write(tmp_path, _chain(MAX_JOINTS + 5))
    with pytest.raises(
        MalformedInputError, match=rf"x.bvh:{6 + 4 * (MAX_JOINTS - 1)}: more than {MAX_JOINTS} joints"
    ):
        read_skeleton(p)
    # a chain just under the limit is parsed (linear work) and then has no humanoid in it
    p = _write(tmp_path, _chain(MAX_JOINTS - 1))
    assert len(parse_bvh(p).names) == MAX_JOINTS - 1
    with pytest.raises(MalformedInputError, match=r"no humanoid skeleton found.*branching at no joint"):
        read_skeleton(p)


def test_overlong_lines(tmp_path: Path) -> None:
    with pytest.raises(MalformedInputError, match=r"x.bvh:2: line longer than 65536 bytes"):
        read_skeleton(_write(tmp_path, "HIERARCHY\nROOT " + "a" * 70000 + "\n"))
    body = TEXT[: TEXT.index("Frame Time:")] + "Frame Time: 0.01\n"
    with pytest.raises(MalformedInputError, match=rf"x.bvh:{FRAMES_LINE + 2}: line longer than"):
        read_skeleton(_write(tmp_path, body + "0 " * 1_000_000))


def test_a_humanoid_among_thousands_of_extra_joints(tmp_path: Path) -> None:
    """2,000 extra one-channel joints (a long tail on the hips): the same Kinect joints, FK only where needed."""
    text = TEXT
    tail = "".join(f"JOINT tail{k}\n{{\nOFFSET 0 0 -1\nCHANNELS 1 Xrotation\n" for k in range(2000))
    tail += "End Site\n{\nOFFSET 0 0 -1\n}\n" + "}\n" * 2000
    at = text.index("  JOINT LowerBack")
    text = text[:at] + tail + text[at:]
    # the tail's channels come right after the root's six
    lines = text.splitlines()
    i = lines.index("Frame Time: 0.0083333")
    rows = [r.split() for r in lines[i + 1 :]]
    lines[i + 1 :] = [" ".join(r[:6] + ["5"] * 2000 + r[6:]) for r in rows]
    p = _write(tmp_path, "\n".join(lines) + "\n", "tail.bvh")
    np.testing.assert_allclose(read_skeleton(p).xyz, read_skeleton(CMU).xyz, atol=1e-12)
