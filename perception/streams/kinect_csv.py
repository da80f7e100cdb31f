"""Kinect V2 body data CSV, as written by Microsoft's KinectReader (LabanotationSuite) and similar recorders.

Format (KinectReader user manual, "Kinect Body Data File Format", microsoft/LabanotationSuite): one frame per
line, comma separated, no header::

    <timestamp>,<x>,<y>,<z>,<state>,<x>,<y>,<z>,<state>,...      (1 + 25 x 4 = 101 fields)

- ``timestamp``: Kinect sensor time, an integer in 100 ns units (10,000,000 per second); its absolute value
  has no meaning, so frame times are ``(timestamp - first timestamp) / 1e7`` [s]. Gaps (dropped frames) are
  kept.
- per joint, in the Kinect V2 SDK order (:data:`perception.thesis.KINECT_JOINTS`): ``x, y, z`` in metres in
  Kinect camera space (x to the sensor's left, y up, z away from the sensor) and the tracking state
  ``0`` (not tracked), ``1`` (inferred) or ``2`` (tracked).

Accepted variations: CR/LF or LF line ends, blank lines, and one trailing comma per line (the files in
LabanotationSuite end every line with one). Anything else (another field count, a non-number, NaN/inf, a
state other than 0/1/2, timestamps outside 0..2**63-1, not increasing or more than :data:`MAX_DURATION_S`
after the first, lines over :data:`MAX_LINE_BYTES`) raises :class:`perception.errors.MalformedInputError`
naming ``path:line``. Only regular files are read (a FIFO is refused before it is opened); the file is parsed
in blocks of lines, so memory follows the frames read.

:func:`perception.read_skeleton` reads a file as this format, whatever its extension, when its first line
starts with ``<digits>,``; as for NTU files, joints with a state of at least ``min_tracking_state`` (default
1: inferred counts) are tracked. :func:`read_kinect_csv_arrays` also returns the raw states.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import NamedTuple

import numpy as np

from perception.errors import MalformedInputError, PerceptionError
from perception.io import parse_ascii_float, parse_ascii_int
from perception.streams.source_file import MAX_DURATION_S, iter_line_blocks, open_regular_file
from perception.thesis import KINECT_JOINTS

__all__ = [
    "KINECT_CSV_FIELDS",
    "MAX_DURATION_S",
    "MAX_LINE_BYTES",
    "TICKS_PER_SECOND",
    "KinectCsvRecording",
    "is_kinect_csv",
    "read_kinect_csv_arrays",
]

TICKS_PER_SECOND = 10_000_000  # Kinect sensor timestamps are in 100 ns units
_N_JOINTS = len(KINECT_JOINTS)
KINECT_CSV_FIELDS = 1 + 4 * _N_JOINTS  # 101
MAX_LINE_BYTES = 1 << 16  # a 101-field row is under 2 KB
_MAX_TICK = (1 << 63) - 1
_MAX_SPAN_TICKS = MAX_DURATION_S * TICKS_PER_SECOND
_BLOCK_BYTES = 1 << 20
# Characters of plain rows (digits, signs, points, exponents, commas, blanks): a block of nothing else is
# parsed at once; any other character sends it through the row pattern and the field-by-field parser.
_PLAIN_CHARS = dict.fromkeys(map(ord, "0123456789+-.eE, \t\n"))
_STATE_TOKENS = frozenset(("0", "1", "2"))
# A plain row (what KinectReader writes): checked by one pattern, then parsed block-wise. Anything else goes
# through the field-by-field parser, which either names the bad field or accepts it.
_NUM = r"[ \t]*[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?[ \t]*"
_STATE = r"[ \t]*[012][ \t]*"
_ROW = re.compile(
    rf"[ \t]*[+-]?[0-9]+[ \t]*(?:,{_NUM},{_NUM},{_NUM},{_STATE}){{{_N_JOINTS}}},?[ \t]*", re.ASCII
)


class KinectCsvRecording(NamedTuple):
    """The arrays of one Kinect V2 body data CSV file.

    Attributes:
        t: Frame times, shape (T,), [s] from the first frame; strictly increasing.
        xyz: Joint positions, shape (T, 25, 3), [m], Kinect camera space; NaN where the state is 0.
        state: Joint tracking states, shape (T, 25), int8: 0 not tracked, 1 inferred, 2 tracked.
        ticks: Raw sensor timestamps, shape (T,), int64, [100 ns].
    """

    t: np.ndarray
    xyz: np.ndarray
    state: np.ndarray
    ticks: np.ndarray

    def tracked(self, min_tracking_state: int = 1) -> np.ndarray:
        """Per-joint tracked flags, shape (T, 25): state >= ``min_tracking_state`` (1 or 2).

        Raises:
            PerceptionError: ``min_tracking_state`` is not 1 or 2.
        """
        if min_tracking_state not in (1, 2):
            raise PerceptionError(f"min_tracking_state must be 1 or 2, got {min_tracking_state!r}")
        return self.state >= min_tracking_state


def is_kinect_csv(head: bytes) -> bool:
    """Whether the first bytes of a file look like a Kinect V2 body data CSV: ``<digits>,`` at the start.

    Args:
        head: The file's first bytes (at least up to the first comma).
    """
    first = head.lstrip(b"\xef\xbb\xbf").split(b",", 1)
    return len(first) == 2 and first[0].strip(b" \t").isdigit()


def read_kinect_csv_arrays(path: str | Path) -> KinectCsvRecording:
    """Read a Kinect V2 body data CSV file (KinectReader format, see the module docstring).

    The file is read in blocks of lines and each block is parsed at once, so memory stays in proportion to
    the frames read (about 0.65 of the file's size for the arrays returned).

    Args:
        path: The file (a regular file: FIFOs, devices and directories are refused before any open).

    Returns:
        Times, positions, raw tracking states and sensor timestamps of every frame.

    Raises:
        MalformedInputError: Not a regular file, not UTF-8/ASCII text, no frames, a line with another field
            count or longer than :data:`MAX_LINE_BYTES`, a non-number, NaN/inf, a tracking state other than
            0/1/2, a timestamp outside 0..2**63-1, not after the previous one, or more than
            :data:`MAX_DURATION_S` after the first; the message names ``path:line``.
        OSError: The file cannot be opened.
    """
    path = Path(path)
    parser = _Parser(path)
    with open_regular_file(path) as fh:
        for lineno, lines in iter_line_blocks(
            fh, path, block_bytes=_BLOCK_BYTES, max_line_bytes=MAX_LINE_BYTES
        ):
            parser.feed(lineno, lines)
    return parser.result()


class _Parser:
    """Parses blocks of lines into arrays, checking every row and the timestamps across blocks."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.ticks: list[np.ndarray] = []
        self.values: list[np.ndarray] = []  # (n, 100) per block: x, y, z, state per joint
        self.first_tick: int | None = None
        self.last_tick: int | None = None
        self.last_lineno = 0

    def feed(self, lineno: int, lines: list[str]) -> None:
        """Parse one block of lines (``lineno``: number of its first line)."""
        if not self._feed_plain(lineno, lines):
            self._feed_rows(lineno, lines)

    def _feed_plain(self, lineno: int, lines: list[str]) -> bool:
        """The whole block at once, if it holds only plain rows; False (nothing kept) sends it row by row."""
        text = "\n".join(lines)
        if text.translate(_PLAIN_CHARS):  # a character no plain row has
            return False
        heads: list[str] = []
        tails: list[str] = []
        linenos: list[int] = []
        for k, raw in enumerate(lines):
            line = raw.strip(" \t")
            if not line:
                continue
            commas = line.count(",")
            if commas == KINECT_CSV_FIELDS and line.endswith(","):
                line = line[:-1]
            elif commas != KINECT_CSV_FIELDS - 1:
                return False
            head, tail = line.split(",", 1)
            heads.append(head)
            tails.append(tail)
            linenos.append(lineno + k)
        if not heads:
            return True
        toks = ",".join(tails).split(",")
        if not _STATE_TOKENS.issuperset(toks[3::4]):
            return False
        try:  # within these characters, int() and float() accept exactly the plain numbers
            ticks = [int(h) for h in heads]
            vals = np.array(toks, dtype=np.float64).reshape(len(heads), 4 * _N_JOINTS)
        except ValueError:
            return False
        self._store(ticks, vals, linenos, tails)
        return True

    def _feed_rows(self, lineno: int, lines: list[str]) -> None:
        heads: list[str] = []
        tails: list[str] = []
        linenos: list[int] = []
        for k, raw in enumerate(lines):
            if _ROW.fullmatch(raw) is None:
                if not raw.strip():
                    continue
                # Not a plain row: keep the rows before it (their errors come first), then parse this one
                # field by field, which names the bad field or accepts what the row pattern does not cover.
                self._flush(heads, tails, linenos)
                heads, tails, linenos = [], [], []
                tick, tail = _parse_row(self.path, lineno + k, raw)
                self._flush([tick], [tail], [lineno + k])
                continue
            head, tail = raw.strip(" \t").split(",", 1)
            heads.append(head)
            tails.append(tail.rstrip(" \t").removesuffix(","))
            linenos.append(lineno + k)
        self._flush(heads, tails, linenos)

    def _flush(self, heads: list[str], tails: list[str], linenos: list[int]) -> None:
        if heads:
            vals = np.array(",".join(tails).split(","), dtype=np.float64).reshape(len(heads), 4 * _N_JOINTS)
            self._store([int(h) for h in heads], vals, linenos, tails)

    def _store(self, ticks: list[int], vals: np.ndarray, linenos: list[int], tails: list[str]) -> None:
        """Check timestamps and values of parsed rows, raise the first problem in file order, keep them."""
        path = self.path
        n = len(ticks)
        errors: list[tuple[int, int, str]] = []  # (row, order within a row, message)
        # Bounds in Python ints first: nothing beyond int64 reaches numpy, whatever the file holds.
        ok = next((i for i, tick in enumerate(ticks) if not 0 <= tick <= _MAX_TICK), n)
        if ok < n:
            errors.append((ok, 0, f"timestamp {ticks[ok]} outside 0..{_MAX_TICK} (100 ns ticks)"))
        tick_arr = np.array(ticks[:ok], dtype=np.int64)
        finite = np.isfinite(vals).all(axis=1)
        if not finite.all():  # an overflow such as 1e999
            i = int(np.flatnonzero(~finite)[0])
            j = int(np.flatnonzero(~np.isfinite(vals[i]))[0])
            field = f"{KINECT_JOINTS[j // 4]}.{'xyz'[j % 4]}"
            errors.append((i, 1, f"{field}: not finite: {tails[i].split(',')[j]!r}"))
        if ok:
            prev = np.concatenate(([-1 if self.last_tick is None else self.last_tick], tick_arr[:-1]))
            bad = np.flatnonzero(tick_arr <= prev)
            if bad.size:
                i = int(bad[0])
                prev_line = linenos[i - 1] if i else self.last_lineno
                errors.append(
                    (
                        i,
                        2,
                        f"timestamp {ticks[i]} not after the previous frame's {int(prev[i])} "
                        f"(line {prev_line})",
                    )
                )
            first = self.first_tick if self.first_tick is not None else ticks[0]
            span = tick_arr - first  # both in 0..2**63-1: no overflow
            far = np.flatnonzero(span > _MAX_SPAN_TICKS)
            if far.size:
                i = int(far[0])
                errors.append(
                    (
                        i,
                        3,
                        f"timestamp {ticks[i]} is {int(span[i]) / TICKS_PER_SECOND:.6g} s after "
                        f"the first frame; recordings longer than {MAX_DURATION_S} s are refused",
                    )
                )
        if errors:
            i, _, msg = min(errors)
            raise MalformedInputError(f"{path}:{linenos[i]}: {msg}")
        if self.first_tick is None:
            self.first_tick = ticks[0]
        self.ticks.append(tick_arr)
        self.values.append(vals)
        self.last_tick = ticks[-1]
        self.last_lineno = linenos[-1]

    def result(self) -> KinectCsvRecording:
        if not self.ticks:
            raise MalformedInputError(
                f"{self.path}:1: no frames (expected lines of {KINECT_CSV_FIELDS} fields)"
            )
        tick_arr = np.concatenate(self.ticks)
        self.ticks.clear()
        n = tick_arr.shape[0]
        xyz = np.empty((n, _N_JOINTS, 3))
        state = np.empty((n, _N_JOINTS), dtype=np.int8)
        i = 0
        while self.values:  # fill block by block, releasing each: the peak stays near the result's size
            vals = self.values.pop(0).reshape(-1, _N_JOINTS, 4)
            m = vals.shape[0]
            xyz[i : i + m] = vals[:, :, :3]
            state[i : i + m] = vals[:, :, 3]
            i += m
        xyz[state == 0] = np.nan  # a not-tracked joint has no position, whatever the file holds
        t = (tick_arr - tick_arr[0]).astype(np.float64) / TICKS_PER_SECOND
        return KinectCsvRecording(t=t, xyz=xyz, state=state, ticks=tick_arr)


def _parse_row(path: Path, lineno: int, raw: str) -> tuple[str, str]:
    """Check one row field by field; returns its timestamp and the rest as for the fast path."""
    line = raw.strip()
    cells = line.split(",")
    if len(cells) > 1 and not cells[-1].strip():
        cells.pop()  # one trailing comma
    if len(cells) != KINECT_CSV_FIELDS:
        raise MalformedInputError(
            f"{path}:{lineno}: expected {KINECT_CSV_FIELDS} fields (timestamp + 25 joints x (x, y, z, "
            f"state)), got {len(cells)}"
        )
    try:
        tick = parse_ascii_int(cells[0].strip())
    except ValueError:
        raise MalformedInputError(
            f"{path}:{lineno}: timestamp: not an integer (100 ns ticks): {cells[0]!r}"
        ) from None
    out: list[str] = []
    for j, name in enumerate(KINECT_JOINTS):
        base = 1 + 4 * j
        for c, axis in enumerate("xyz"):
            tok = cells[base + c].strip()
            try:
                v = parse_ascii_float(tok)
            except ValueError:
                raise MalformedInputError(f"{path}:{lineno}: {name}.{axis}: not a number: {tok!r}") from None
            if not math.isfinite(v):
                raise MalformedInputError(f"{path}:{lineno}: {name}.{axis}: not finite: {tok!r}")
            out.append(repr(v))
        tok = cells[base + 3].strip()
        if tok not in ("0", "1", "2"):
            raise MalformedInputError(
                f"{path}:{lineno}: {name}.state: expected tracking state 0, 1 or 2, got {tok!r}"
            )
        out.append(tok)
    return str(tick), ",".join(out)
