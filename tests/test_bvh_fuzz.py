"""Property-based fuzzing of the BVH reader (Hypothesis, seeded, small): a mutated file either reads as a finite
Kinect skeleton or raises one MalformedInputError that names the file; nothing else escapes.
"""

from __future__ import annotations

import re
import tempfile
import warnings
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from perception import MalformedInputError, read_skeleton
from perception.streams.bvh import BvhUnitsWarning

DATA = Path(__file__).parent / "data" / "bvh"
SOURCES = [
    DATA / "cmu_style_inches.bvh",
    DATA / "conventions" / "biped_3dsmax.bvh",
    DATA / "conventions" / "lafan1.bvh",
]
ODD_TOKENS = ["٣", "0_3", "1_0", "nan", "inf", "-inf", "1e308", "1e999", "0x10", "", "{", "}", "JOINT", "End",
              "Site", "ROOT", "OFFSET", "CHANNELS", "MOTION", "Frames:", "-0", "1e-320", "99999999999999999999",
              "\t", "\x00", "é", "Xrotation", "Yposition", "3", "-1", "0"]  # fmt: skip

_edit = st.one_of(
    st.tuples(st.just("token"), st.integers(0, 10**6), st.integers(0, 50), st.sampled_from(ODD_TOKENS)),
    st.tuples(st.just("drop_line"), st.integers(0, 10**6)),
    st.tuples(st.just("dup_line"), st.integers(0, 10**6)),
    st.tuples(st.just("swap_lines"), st.integers(0, 10**6), st.integers(0, 10**6)),
    st.tuples(st.just("truncate"), st.integers(0, 10**6)),
    # aimed at the places where the probed bugs were: the two MOTION headers and the frame values
    st.tuples(st.just("header"), st.sampled_from(["Frames:", "Frame Time:"]), st.sampled_from(ODD_TOKENS)),
    st.tuples(st.just("value"), st.integers(0, 10**6), st.integers(0, 10**3), st.sampled_from(ODD_TOKENS)),
    st.tuples(st.just("byte"), st.integers(0, 10**6), st.integers(0, 255)),
)


def _mutate(text: str, edits: list[tuple]) -> bytes:
    lines = text.splitlines()
    data: bytes | None = None
    for e in edits:
        if data is not None:  # byte-level edits come last
            if e[0] == "byte" and data:
                i = e[1] % len(data)
                data = data[:i] + bytes([e[2]]) + data[i + 1 :]
            continue
        k = e[1] % len(lines) if lines and isinstance(e[1], int) else 0
        if e[0] == "token" and lines:
            toks = lines[k].split() or [""]
            toks[e[2] % len(toks)] = e[3]
            lines[k] = " ".join(toks)
        elif e[0] == "header":
            at = [i for i, ln in enumerate(lines) if ln.strip().startswith(e[1])]
            if at:
                lines[at[0]] = f"{e[1]} {e[2]}"
        elif e[0] == "value":
            at = [i for i, ln in enumerate(lines) if ln.strip().startswith("Frame Time:")]
            frames = list(range(at[0] + 1, len(lines))) if at else []
            if frames:
                k = frames[e[1] % len(frames)]
                toks = lines[k].split() or [""]
                toks[e[2] % len(toks)] = e[3]
                lines[k] = " ".join(toks)
        elif e[0] == "drop_line" and lines:
            del lines[k]
        elif e[0] == "dup_line" and lines:
            lines.insert(k, lines[k])
        elif e[0] == "swap_lines" and lines:
            m = e[2] % len(lines)
            lines[k], lines[m] = lines[m], lines[k]
        elif e[0] == "truncate":
            data = ("\n".join(lines) + "\n").encode()
            data = data[: e[1] % (len(data) + 1)]
        elif e[0] == "byte":
            data = ("\n".join(lines) + "\n").encode()
            if data:
                i = e[1] % len(data)
                data = data[:i] + bytes([e[2]]) + data[i + 1 :]
    return data if data is not None else ("\n".join(lines) + "\n").encode()


def _check_accepted(data: bytes) -> None:
    """An independent oracle for a file that was read: plain ASCII counts, period and frame values."""
    head, _, motion = data.partition(b"MOTION")
    lines = motion.split(b"\n")
    frames = next(ln for ln in lines if ln.strip()).strip()
    assert re.fullmatch(rb"Frames:\s*[+-]?[0-9]+", frames), frames
    period = lines[[ln.strip() for ln in lines].index(frames) + 1].strip()
    m = re.fullmatch(rb"Frame Time:\s*([0-9.eE+-]+)", period)
    assert m and 1e-6 <= float(m.group(1)) <= 10.0, period
    body = b"\n".join(lines[[ln.strip() for ln in lines].index(period) + 1 :])
    assert re.fullmatch(rb"[0-9.eE+\- \t\r\n]*", body), body[:80]


@seed(20261222)
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
@given(src=st.sampled_from(SOURCES), edits=st.lists(_edit, min_size=1, max_size=4))
def test_mutated_files_read_or_fail_cleanly(src: Path, edits: list[tuple]) -> None:
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "fuzz.bvh"
        p.write_bytes(_mutate(src.read_text(), edits))
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", BvhUnitsWarning)
                seq = read_skeleton(p)
        except MalformedInputError as e:
            msg = str(e)
            assert msg.startswith(str(p)) and "\n" not in msg, msg
            return
        _check_accepted(p.read_bytes())
        assert seq.xyz.ndim == 3 and seq.xyz.shape[1:] == (25, 3)
        assert np.isfinite(seq.xyz).all() and np.isfinite(seq.t).all()
        assert (np.diff(seq.t) > 0).all()
