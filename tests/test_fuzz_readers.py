"""Property-based fuzzing of the public readers (``read_skeleton`` on every text format, ``read_faces``).

Property: a mutated or generated file gives a valid sequence, or the project's ``MalformedInputError`` naming the
file; never another exception, never a hang. Mutations that make a file invalid by the format's rules (a count
written with non-ASCII digits or underscores, a header that claims 10^9 frames) must be refused. Small files,
seeded (``derandomize=True``), in the default run; the last tests show that the properties catch the bug classes
when they are put back.
"""

from __future__ import annotations

import signal
import tempfile
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from perception import MalformedInputError, SkeletonSequence, read_skeleton, write_skeleton
from perception.streams.skeleton import write_ntu_skeleton

DATA = Path(__file__).resolve().parent / "data"
FUZZ = settings(max_examples=150, derandomize=True, deadline=None, database=None,
                suppress_health_check=list(HealthCheck))  # fmt: skip
NO_SHRINK = settings(FUZZ, phases=[Phase.explicit, Phase.generate])  # a put-back bug only has to be found
_HANG_S = 20  # far above any parse of these few-kB files


class _Hang(Exception):
    pass


@contextmanager
def _no_hang(seconds: float = _HANG_S):
    def alarm(signum, frame):
        raise _Hang(f"no answer within {seconds} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _seq(n: int = 4) -> SkeletonSequence:
    rng = np.random.default_rng(0)
    xyz = np.array([0.0, 0.0, 2.5]) + rng.normal(0, 0.2, (n, 25, 3))
    tracked = np.ones((n, 25), bool)
    tracked[1, 3] = False
    return SkeletonSequence(np.arange(n) / 30.0, xyz, tracked)


def _seeds() -> dict[str, bytes]:
    with tempfile.TemporaryDirectory() as d:
        ntu = write_ntu_skeleton(Path(d) / "a.skeleton", _seq()).read_bytes()
        own = write_skeleton(Path(d) / "a.csv", _seq()).read_bytes()
    kinect = b"\n".join((DATA / "kinect_csv" / "Ges01_wavehand.csv").read_bytes().splitlines()[:5]) + b"\n"
    bvh = (DATA / "bvh" / "cmu_style_inches.bvh").read_bytes()
    return {".skeleton": ntu, "own.csv": own, "kinect.csv": kinect, ".bvh": bvh}


SEEDS = _seeds()
TOKENS = ["", "0", "-1", "1", "3", "nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "99999999999999999999",
          "1000000000", "1e18", "٣", "0_3", "1_0", "３", " 3", "3.5", "abc", "{", "}", "JOINT", "\x00", "é"]  # fmt: skip


def _suffix(kind: str) -> str:
    return ".csv" if kind.endswith(".csv") else kind


def _check(path: Path, timeout: float = _HANG_S) -> SkeletonSequence | None:
    """The property for one file: a valid sequence, or MalformedInputError naming the file."""
    try:
        with _no_hang(timeout), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            seq = read_skeleton(path)
    except MalformedInputError as exc:
        assert str(path) in str(exc) or path.name in str(exc), f"error does not name the file: {exc}"
        return None
    assert isinstance(seq, SkeletonSequence)
    n = len(seq.t)
    assert seq.xyz.shape == (n, 25, 3) and seq.tracked.shape == (n, 25)
    assert np.isfinite(seq.t).all() and np.isfinite(seq.xyz[seq.tracked]).all()
    return seq


@st.composite
def _mutated(draw, kind: str) -> bytes:
    lines = SEEDS[kind].split(b"\n")
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["token", "token", "delete", "duplicate", "truncate", "bytes"]))
        i = draw(st.integers(0, max(0, len(lines) - 1)))
        if op == "token":
            sep = b"," if b"," in lines[i] else b" "
            toks = lines[i].split(sep)
            j = draw(st.integers(0, max(0, len(toks) - 1)))
            toks[j] = draw(st.sampled_from(TOKENS)).encode()
            lines[i] = sep.join(toks)
        elif op == "delete" and len(lines) > 1:
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "truncate":
            data = b"\n".join(lines)
            lines = data[: draw(st.integers(0, len(data)))].split(b"\n")
        else:
            lines[i] = draw(st.binary(max_size=12))
    return b"\n".join(lines)


_TMP = tempfile.TemporaryDirectory(prefix="fuzz-")  # removed when the test process ends
_COUNT = iter(range(1 << 62))


def _scratch() -> Path:
    d = Path(_TMP.name) / str(next(_COUNT))
    d.mkdir()
    return d


def _write(kind: str, data: bytes) -> Path:
    path = _scratch() / f"rec{_suffix(kind)}"
    path.write_bytes(data)
    return path


@pytest.mark.parametrize("kind", sorted(SEEDS))
def test_the_seed_files_read(kind):
    assert len(_check(_write(kind, SEEDS[kind]))) >= 3


@pytest.mark.parametrize("kind", sorted(SEEDS))
def test_mutated_files_give_a_sequence_or_the_projects_error_naming_the_file(kind, profile=FUZZ):
    @profile
    @given(data=_mutated(kind))
    def prop(data: bytes) -> None:
        _check(_write(kind, data))

    prop()


@FUZZ
@given(data=st.binary(max_size=400), kind=st.sampled_from(sorted(SEEDS)))
def test_arbitrary_bytes_give_a_sequence_or_the_projects_error(data, kind):
    _check(_write(kind, data))


_MUTATED = test_mutated_files_give_a_sequence_or_the_projects_error_naming_the_file


# ---------------------------------------------------------------------------- what a format forbids
_DIGITS = {"arabic": str.maketrans("0123456789", "٠١٢٣٤٥٦٧٨٩"),
           "fullwidth": str.maketrans("0123456789", "０１２３４５６７８９")}  # fmt: skip


def _odd_count(n: int, style: str) -> str:
    """``n`` written as Python's int() reads it but a recorded file never holds it."""
    if style == "underscore":
        return "0_" + str(n)
    return str(n).translate(_DIGITS[style])


def _with_count(kind: str, text: str) -> bytes:
    data = SEEDS[kind].decode()
    if kind == ".bvh":
        return data.replace("Frames: 3", f"Frames: {text}").encode()
    head, _, rest = data.partition("\n")  # NTU: the first line is the frame count
    return f"{text}\n{rest}".encode()


def _true_count(kind: str) -> int:
    data = SEEDS[kind].decode()
    return 3 if kind == ".bvh" else int(data.partition("\n")[0])


@pytest.mark.parametrize("kind", [".bvh", ".skeleton"])
def test_a_count_in_digits_a_recorded_file_never_holds_is_refused(kind):
    @FUZZ
    @given(style=st.sampled_from(["arabic", "fullwidth", "underscore"]))
    def prop(style: str) -> None:
        path = _write(kind, _with_count(kind, _odd_count(_true_count(kind), style)))
        assert _check(path) is None, f"accepted a count written as {_odd_count(_true_count(kind), style)!r}"

    prop()


@pytest.mark.parametrize("kind", [".bvh", ".skeleton"])
def test_a_header_claiming_huge_counts_is_refused_without_allocating_them(kind):
    @FUZZ
    @given(exponent=st.integers(7, 30))
    def prop(exponent: int) -> None:
        path = _write(kind, _with_count(kind, str(10**exponent)))
        assert _check(path) is None

    prop()


# ------------------------------------------------------------------------------------------------ faces
def test_read_faces_on_generated_npz_arrays():
    from perception.streams.face import FORMAT_NAME, FORMAT_VERSION, read_faces

    arrays = st.fixed_dictionaries({}, optional={
        "format": st.sampled_from([np.array(FORMAT_NAME), np.array("other"), np.array(3)]),
        "version": st.sampled_from([np.array(FORMAT_VERSION), np.array(99), np.array("1")]),
        "t": st.sampled_from([np.arange(3) / 10.0, np.array([0.0, 0.0, 0.1]), np.array([np.nan, 1, 2]),
                              np.zeros((3, 2))]),
        "detected": st.sampled_from([np.ones(3, bool), np.ones(2, bool), np.array([1, 0, 2])]),
        "images": st.sampled_from([np.zeros((3, 48, 48), np.uint8), np.zeros((3, 48, 40), np.uint8),
                                   np.zeros((3, 48, 48), np.float64)]),
        "scores": st.sampled_from([np.full((3, 7), 1 / 7), np.full((3, 6), 1 / 6), np.full((3, 7), np.nan)]),
        "labels": st.sampled_from([np.zeros(3, np.int8), np.full(3, 9, np.int8)]),
    })  # fmt: skip

    @FUZZ
    @given(arrays=arrays, cut=st.one_of(st.none(), st.integers(0, 600)))
    def prop(arrays, cut) -> None:
        path = _scratch() / "faces.npz"
        with open(path, "wb") as fh:
            np.savez(fh, **arrays)
        if cut is not None:
            path.write_bytes(path.read_bytes()[:cut])
        try:
            with _no_hang():
                seq = read_faces(path)
        except MalformedInputError as exc:
            assert str(path) in str(exc) or path.name in str(exc), f"error does not name the file: {exc}"
            return
        n = len(seq.t)
        assert np.isfinite(seq.t).all() and seq.detected.shape == (n,)

    prop()


@FUZZ
@given(fps=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5), st.booleans(),
                     st.text(max_size=3)))  # fmt: skip
def test_read_faces_fps_is_a_positive_number_or_the_projects_error(fps):
    from perception.streams.face import read_faces

    d = _scratch()  # an empty image folder: a valid fps gets "holds no image"
    try:
        read_faces(d, fps=fps)
    except MalformedInputError as exc:
        assert str(d) in str(exc)
        ok = not isinstance(fps, bool | str) and np.isfinite(fps) and fps > 0
        assert ("fps" in str(exc)) != ok, str(exc)


# ----------------------------------------------------------------------------- the bug classes put back
def _fails(prop) -> bool:
    try:
        prop()
    except BaseException as exc:  # noqa: BLE001  (hypothesis re-raises the property's failure)
        return not isinstance(exc, KeyboardInterrupt)
    return False


def test_the_suite_catches_python_int_parsing_put_back(monkeypatch):
    """``int()`` reads ``٣``, ``３`` and ``0_3``: the BVH count check must then fail."""
    from perception.streams.bvh import parse

    monkeypatch.setattr(parse, "parse_ascii_int", lambda tok: int(tok))
    assert _fails(lambda: test_a_count_in_digits_a_recorded_file_never_holds_is_refused(".bvh"))


def test_the_suite_catches_an_error_that_does_not_name_the_file(monkeypatch):
    from perception.streams import skeleton

    real = skeleton.read_ntu_skeleton

    def nameless(path, **kw):
        try:
            return real(path, **kw)
        except MalformedInputError as exc:
            raise MalformedInputError(str(exc).replace(str(path), "input")) from None

    monkeypatch.setattr(skeleton, "read_ntu_skeleton", nameless)
    assert _fails(lambda: _MUTATED(".skeleton", NO_SHRINK))


def test_the_suite_catches_a_bare_exception_escaping_a_reader(monkeypatch):
    from perception.streams import skeleton

    real = skeleton._read_csv

    def crashing(path):
        seq = real(path)
        if len(seq) < 4:  # a frame lost to a mutation: the old "index out of range" class of crash
            raise IndexError("list index out of range")
        return seq

    monkeypatch.setattr(skeleton, "_read_csv", crashing)
    assert _fails(lambda: _MUTATED("own.csv", NO_SHRINK))


def test_the_suite_catches_a_reader_that_hangs(monkeypatch):
    import time

    from perception.streams import skeleton

    monkeypatch.setattr(skeleton, "read_ntu_skeleton", lambda path, **kw: time.sleep(60))
    with pytest.raises(_Hang):
        _check(_write(".skeleton", SEEDS[".skeleton"]), timeout=0.5)
