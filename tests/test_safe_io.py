"""perception.io: atomic writes, .npz members checked before allocation, strict ASCII numbers in the readers."""

from __future__ import annotations

import io
import re
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from perception import MalformedInputError, SkeletonSequence, read_skeleton, write_skeleton
from perception.io import atomic_write, load_npz, parse_ascii_float, parse_ascii_int, write_text
from perception.thesis import KINECT_JOINTS

N_JOINTS = len(KINECT_JOINTS)


def _npy_header(shape: tuple[int, ...], descr: str = "<f8") -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": descr, "fortran_order": False, "shape": shape})
    return buf.getvalue()


def _skeleton_members() -> dict[str, np.ndarray]:
    return {
        "format": np.array("seamless-skeleton"),
        "version": np.array(1),
        "joints": np.array(KINECT_JOINTS),
        "t": np.array([0.0, 0.1]),
        "xyz": np.zeros((2, N_JOINTS, 3)),
        "tracked": np.ones((2, N_JOINTS), dtype=bool),
    }


def _zip(path: Path, members: dict[str, bytes], compression: int = zipfile.ZIP_STORED) -> Path:
    with zipfile.ZipFile(path, "w", compression) as zf:
        for name, data in members.items():
            zf.writestr(name + ".npy", data)
    return path


def _npy_bytes(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, a)
    return buf.getvalue()


def test_huge_header_fails_before_allocating(tmp_path):
    # A claimed 5.46 TiB file: a few hundred bytes whose xyz header claims (1e10, 25, 3) float64.
    members = {k: _npy_bytes(v) for k, v in _skeleton_members().items()}
    members["xyz"] = _npy_header((10**10, N_JOINTS, 3)) + b"\0" * 16
    path = _zip(tmp_path / "huge.npz", members)
    t0 = time.perf_counter()
    with pytest.raises(MalformedInputError, match=re.escape(str(path)) + r".*'xyz.npy'.*header says shape"):
        read_skeleton(path)
    assert time.perf_counter() - t0 < 1.0


def test_zip_bomb_is_refused_from_the_directory_sizes(tmp_path):
    path = _zip(tmp_path / "bomb.npz", {"xyz": _npy_bytes(np.zeros(4_000_000))}, zipfile.ZIP_DEFLATED)
    assert path.stat().st_size < 100_000  # 32 MB of zeros
    with pytest.raises(MalformedInputError, match=r"bomb.npz: arrays of \d+ bytes uncompressed exceed the cap"):
        load_npz(path, max_bytes=1_000_000)


def test_corrupt_deflate_stream_is_malformed_input_naming_the_file(tmp_path):
    seq = SkeletonSequence(np.arange(30) / 30, np.random.default_rng(0).normal(size=(30, N_JOINTS, 3)),
                           np.ones((30, N_JOINTS), bool))  # fmt: skip
    path = write_skeleton(tmp_path / "rec.npz", seq)  # savez_compressed: deflate
    raw = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo("xyz.npy")
    local = info.header_offset
    n_name = int.from_bytes(raw[local + 26 : local + 28], "little")
    n_extra = int.from_bytes(raw[local + 28 : local + 30], "little")
    start = local + 30 + n_name + n_extra  # the member's data follows its local header
    raw[start : start + 4] = b"\xff" * 4  # deflate block type 11: "invalid block type" (zlib.error)
    path.write_bytes(bytes(raw))
    with pytest.raises(MalformedInputError, match=re.escape(str(path))):
        read_skeleton(path)


def test_object_arrays_are_refused(tmp_path):
    path = _zip(tmp_path / "obj.npz", {"a": _npy_header((1,), "|O") + b"\0" * 8})
    with pytest.raises(MalformedInputError, match="Python objects"):
        load_npz(path)


def test_load_npz_round_trip(tmp_path):
    arrays = {"a": np.arange(12.0).reshape(3, 4), "b": np.asfortranarray(np.eye(3, dtype=np.float32)),
              "s": np.array("text"), "m": np.ones((2, 2), bool)}  # fmt: skip
    np.savez_compressed(tmp_path / "x.npz", **arrays)
    back = load_npz(tmp_path / "x.npz")
    assert list(back) == list(arrays)
    for k, v in arrays.items():
        np.testing.assert_array_equal(back[k], v)
        assert back[k].dtype == v.dtype
    back["a"][0, 0] = 5.0  # writeable


@pytest.mark.parametrize("token", ["1_0", "١٢", "½", " 3", "0x10", "1.5", ""])
def test_ascii_int_rejects(token):
    with pytest.raises(ValueError):
        parse_ascii_int(token)


@pytest.mark.parametrize("token", ["1_0.5", "١.٥", "1e5_0", "0x1p3", "--1", ""])
def test_ascii_float_rejects(token):
    with pytest.raises(ValueError):
        parse_ascii_float(token)


@pytest.mark.parametrize(("token", "value"), [("-12", -12), ("+3", 3), ("007", 7)])
def test_ascii_int_accepts(token, value):
    assert parse_ascii_int(token) == value


@pytest.mark.parametrize("token", ["0.5", "-1.25e-3", ".5", "5.", "+2E10", "1036.233"])
def test_ascii_float_accepts(token):
    assert parse_ascii_float(token) == float(token)


def test_csv_reader_rejects_underscores_and_unicode_digits(tmp_path):
    header = ",".join(["t"] + [f"{n}_{c}" for n in KINECT_JOINTS for c in ("x", "y", "z", "tracked")])
    for bad in ("1_0.5", "٠.٥"):
        row = ["0.0"] + ["0.1", "0.2", "2.0", "1"] * N_JOINTS
        row[1] = bad
        path = tmp_path / "bad.csv"
        path.write_text("# seamless-skeleton v1\n" + header + "\n" + ",".join(row) + "\n", encoding="utf-8")
        with pytest.raises(MalformedInputError, match=re.escape(f"{path}:3: SpineBase_x: not a number")):
            read_skeleton(path)


def test_ntu_reader_rejects_underscores_and_unicode_digits(tmp_path):
    rest = "277.419 191.8218 1036.233 519.1677 -0.2285648 0.0199474 0.9705397 -0.07139592"
    body = ["72057594037931101 0 1 1 1 1 0 0.02764709 0.05745083 2", "25"]
    body += [f"0.1 0.2 3.0 {rest} 2"] * N_JOINTS
    for count in ("1_0", "١"):
        path = tmp_path / "bad.skeleton"
        path.write_text("\r\n".join([count, "1", *body]) + "\r\n", encoding="utf-8")
        with pytest.raises(MalformedInputError, match=re.escape(f"{path}:1")):
            read_skeleton(path)


def test_atomic_write_keeps_the_old_file_on_failure(tmp_path):
    target = tmp_path / "ckpt.bin"
    target.write_bytes(b"old and complete")
    with pytest.raises(RuntimeError):
        with atomic_write(target, "wb") as fh:
            fh.write(b"half")
            raise RuntimeError("crash mid-save")
    assert target.read_bytes() == b"old and complete"
    assert [p.name for p in tmp_path.iterdir()] == ["ckpt.bin"]  # no temporary file left


def test_atomic_write_replaces_with_normal_permissions(tmp_path):
    target = write_text(tmp_path / "a.json", "{}\n")
    assert target.read_text() == "{}\n"
    assert target.stat().st_mode & 0o777 == 0o666 & ~_umask()


def _umask() -> int:
    import os

    m = os.umask(0)
    os.umask(m)
    return m
