"""BVH parsing as a stream: the hierarchy line by line, the MOTION section in blocks, within limits."""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

import numpy as np

from perception.errors import MalformedInputError
from perception.io import parse_ascii_float, parse_ascii_int
from perception.streams.source_file import open_regular_file

__all__ = [
    "FRAME_TIME_RANGE",
    "MAX_FRAMES",
    "MAX_JOINTS",
    "MAX_VALUES",
    "BvhSkeleton",
    "parse_bvh",
]

# Limits (documented in docs/body_sources_bvh.md). The largest production rigs (fingers, face, twist bones)
# have a few hundred joints; 10^7 frames are 3.9 days at 30 Hz; 2^28 values are 2 GiB of float64 channels.
MAX_JOINTS = 4096
MAX_FRAMES = 10_000_000
MAX_VALUES = 1 << 28
FRAME_TIME_RANGE = (1e-6, 10.0)  # [s] per frame: 1 MHz down to 0.1 Hz
_MAX_HIERARCHY_LINE = 1 << 16  # [bytes]
_BLOCK = 1 << 21  # bytes read at a time from the MOTION section
_ROT_AXES = {"xrotation": 0, "yrotation": 1, "zrotation": 2}
_POS_AXES = {"xposition": 0, "yposition": 1, "zposition": 2}
# Bytes a MOTION section may hold: ASCII decimal numbers and blanks (no underscores, letters but exponents,
# non-ASCII digits, nan or inf).
_NUMBER_BYTES = b"0123456789.+-eE \t\r\n"


@dataclass
class BvhSkeleton:
    """A parsed BVH file.

    Attributes:
        names: Joint names in file order (End Sites are not joints).
        parents: Parent index per joint (-1 for the root).
        offsets: OFFSET per joint, shape (J, 3), file units.
        channels: Channel names per joint (e.g. ``("Xposition", ..., "Yrotation")``).
        end_sites: End Site offset per joint that has one, file units.
        frame_time: Seconds per frame.
        motion: Channel values, shape (F, C), file units and degrees.
        lines: Line number of each joint's ``ROOT`` / ``JOINT`` line (1-based).
        motion_line: Line number of the ``Frames:`` line.
    """

    names: list[str]
    parents: list[int]
    offsets: np.ndarray
    channels: list[tuple[str, ...]]
    end_sites: dict[int, np.ndarray] = field(default_factory=dict)
    frame_time: float = 1.0 / 30.0
    motion: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    lines: list[int] = field(default_factory=list)
    motion_line: int = 0


def _open_regular(path: Path) -> BinaryIO:
    """Open a regular file for reading; a FIFO, device, socket or directory is refused without blocking."""
    try:
        return open_regular_file(path)
    except FileNotFoundError:
        raise MalformedInputError(f"{path}: no such file") from None


class _Lines:
    """Numbered, bounded lines of the hierarchy part of a binary file."""

    def __init__(self, fh: BinaryIO, path: Path) -> None:
        self.fh, self.path, self.n = fh, path, 0

    def next(self) -> tuple[int, list[str]] | None:
        """The next non-blank line as ``(line number, tokens)``; None at the end of the file."""
        while True:
            raw = self.fh.readline(_MAX_HIERARCHY_LINE + 1)
            if not raw:
                return None
            self.n += 1
            if len(raw) > _MAX_HIERARCHY_LINE:
                raise self.err(self.n, f"line longer than {_MAX_HIERARCHY_LINE} bytes")
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError as e:
                raise self.err(
                    self.n, f"not a text file ({e.reason} at byte {e.start} of the line)"
                ) from None
            toks = text.split()
            if toks:
                return self.n, toks

    def err(self, lineno: int, msg: str) -> MalformedInputError:
        return MalformedInputError(f"{self.path}:{lineno}: {msg}")


def _float(src: _Lines, lineno: int, tok: str, what: str) -> float:
    try:
        v = parse_ascii_float(tok)
    except ValueError:
        raise src.err(lineno, f"{what}: not a number: {tok!r}") from None
    if not math.isfinite(v):
        raise src.err(lineno, f"{what}: not finite: {tok!r}")
    return v


@dataclass
class _Tree:
    """The hierarchy read so far: the joints in file order and the blocks still open."""

    names: list[str] = field(default_factory=list)
    parents: list[int] = field(default_factory=list)
    offsets: list[list[float] | None] = field(default_factory=list)
    channels: list[tuple[str, ...] | None] = field(default_factory=list)
    lines: list[int] = field(default_factory=list)
    end_sites: dict[int, np.ndarray] = field(default_factory=dict)
    # One entry per open block: (joint index, or -1 - owner for an End Site, the line that opened it).
    stack: list[tuple[int, int]] = field(default_factory=list)
    end_offset: list[float] | None = None


def _expect_hierarchy(src: _Lines) -> None:
    """Check that the first line is ``HIERARCHY`` (after a byte-order mark, if any)."""
    first = src.next()
    if first is not None and first[1][0].startswith("\ufeff"):  # a byte-order mark from some Windows tools
        first[1][0] = first[1][0][1:]
    if first is None or [t.upper() for t in first[1]] != ["HIERARCHY"]:
        raise src.err(first[0] if first else 1, "expected 'HIERARCHY' (not a BVH file?)")


def _open_block(src: _Lines, tree: _Tree, lineno: int, toks: list[str], in_end: bool) -> None:
    """A ``ROOT``, ``JOINT`` or ``End Site`` line and the ``{`` after it: a new joint or End Site is open."""
    key = toks[0].upper()
    stack = tree.stack
    if key == "ROOT" and (tree.names or stack):
        raise src.err(lineno, "a second ROOT (only one skeleton per file is supported)")
    if key != "ROOT" and not stack:
        raise src.err(lineno, f"{toks[0]} outside the ROOT's braces")
    if in_end:
        raise src.err(lineno, f"{toks[0]} inside an End Site")
    if key == "END":
        if toks[1:] and [t.lower() for t in toks[1:]] != ["site"]:
            raise src.err(lineno, f"expected 'End Site', got {' '.join(toks)[:60]!r}")
        what = "End Site"
    else:
        if len(toks) < 2:
            raise src.err(lineno, f"{toks[0]} without a name")
        what = f"{toks[0]} {' '.join(toks[1:])!r}"
    brace = src.next()
    if brace is None or brace[1] != ["{"]:
        got = f"got {' '.join(brace[1])[:40]!r}" if brace else "the file ends"
        raise src.err(brace[0] if brace else lineno, f"expected '{{' to open {what} (line {lineno}); {got}")
    if key == "END":
        stack.append((-1 - stack[-1][0], lineno))
        tree.end_offset = None
        return
    if len(tree.names) >= MAX_JOINTS:
        raise src.err(lineno, f"more than {MAX_JOINTS} joints (the limit of this reader)")
    tree.names.append(" ".join(toks[1:]))
    tree.parents.append(stack[-1][0] if stack else -1)
    tree.offsets.append(None)
    tree.channels.append(None)
    tree.lines.append(lineno)
    stack.append((len(tree.names) - 1, lineno))


def _close_block(src: _Lines, tree: _Tree, lineno: int, toks: list[str]) -> None:
    """A ``}`` line: the innermost open block is closed, once it has its OFFSET."""
    if len(toks) != 1:
        raise src.err(lineno, f"unexpected {' '.join(toks[1:])[:40]!r} after '}}'")
    if not tree.stack:
        raise src.err(lineno, "'}' without an open '{'")
    top, opened = tree.stack.pop()
    if top < 0:
        if tree.end_offset is None:
            raise src.err(lineno, f"the End Site opened at line {opened} has no OFFSET")
        tree.end_sites[-1 - top] = np.array(tree.end_offset)
    elif tree.offsets[top] is None:
        raise src.err(lineno, f"joint {tree.names[top]!r} (line {opened}) has no OFFSET")


def _offset(src: _Lines, tree: _Tree, lineno: int, toks: list[str], in_end: bool) -> None:
    """An ``OFFSET`` line: three numbers for the open joint or End Site, once."""
    if not tree.stack:
        raise src.err(lineno, "OFFSET outside a joint")
    if len(toks) != 4:
        raise src.err(lineno, f"OFFSET: expected 3 values, got {len(toks) - 1}")
    vals = [_float(src, lineno, t, f"OFFSET value {k + 1}") for k, t in enumerate(toks[1:])]
    if in_end:
        if tree.end_offset is not None:
            raise src.err(lineno, "a second OFFSET in this End Site")
        tree.end_offset = vals
    else:
        j = tree.stack[-1][0]
        if tree.offsets[j] is not None:
            raise src.err(lineno, f"a second OFFSET for joint {tree.names[j]!r}")
        tree.offsets[j] = vals


def _channels(src: _Lines, tree: _Tree, lineno: int, toks: list[str], in_end: bool) -> None:
    """A ``CHANNELS`` line: a count and as many distinct position/rotation names for the open joint, once."""
    if not tree.stack or in_end:
        raise src.err(lineno, "CHANNELS outside a joint")
    j = tree.stack[-1][0]
    if tree.channels[j] is not None:
        raise src.err(lineno, f"a second CHANNELS line for joint {tree.names[j]!r}")
    try:
        n = parse_ascii_int(toks[1]) if len(toks) > 1 else -1
    except ValueError:
        n = -1
    if n < 0:
        raise src.err(lineno, "CHANNELS: expected a channel count")
    ch = tuple(toks[2:])
    if len(ch) != n:
        raise src.err(lineno, f"CHANNELS: count says {n}, {len(ch)} names follow")
    seen = set()
    for c in ch:
        lc = c.lower()
        if lc not in _ROT_AXES and lc not in _POS_AXES:
            raise src.err(lineno, f"CHANNELS: unknown channel {c!r} (expected X/Y/Z position/rotation)")
        if lc in seen:
            raise src.err(lineno, f"CHANNELS: {c!r} twice")
        seen.add(lc)
    tree.channels[j] = ch


def _hierarchy(src: _Lines) -> BvhSkeleton:
    """The HIERARCHY section, line by line up to the ``}`` that closes the root."""
    _expect_hierarchy(src)
    tree = _Tree()
    while True:
        item = src.next()
        if item is None:
            raise src.err(
                src.n, "the hierarchy ends before its braces close" if tree.stack else "no ROOT joint"
            )
        lineno, toks = item
        key = toks[0].upper()
        in_end = bool(tree.stack) and tree.stack[-1][0] < 0
        if key in ("ROOT", "JOINT", "END"):
            _open_block(src, tree, lineno, toks, in_end)
        elif key == "{":
            raise src.err(lineno, "'{' without a ROOT, JOINT or End Site before it")
        elif key == "}":
            _close_block(src, tree, lineno, toks)
            if not tree.stack:
                break  # the root's block is closed
        elif key == "OFFSET":
            _offset(src, tree, lineno, toks, in_end)
        elif key == "CHANNELS":
            _channels(src, tree, lineno, toks, in_end)
        else:
            raise src.err(lineno, f"unexpected {toks[0][:40]!r} in the hierarchy")
    return BvhSkeleton(
        tree.names, tree.parents, np.asarray(tree.offsets, dtype=np.float64).reshape(-1, 3),
        [c or () for c in tree.channels], tree.end_sites, lines=tree.lines,
    )  # fmt: skip


def _header(src: _Lines, label: str, after: int) -> tuple[int, str]:
    item = src.next()
    if item is None:
        raise src.err(after, f"missing '{label}' after this line")
    lineno, toks = item
    text = " ".join(toks)
    if not text.lower().startswith(label.lower()):
        raise src.err(lineno, f"expected '{label}', got {text[:40]!r}")
    return lineno, text[len(label) :].strip()


def _motion_header(src: _Lines, n_ch: int) -> tuple[int, float, int]:
    item = src.next()
    if item is None or [t.upper() for t in item[1]] != ["MOTION"]:
        raise src.err(item[0] if item else src.n, "expected 'MOTION' after the hierarchy")
    ln, val = _header(src, "Frames:", item[0])
    try:
        n_frames = parse_ascii_int(val)
    except ValueError:
        raise src.err(ln, f"Frames: not an integer: {val[:40]!r}") from None
    if n_frames < 0:
        raise src.err(ln, f"Frames: negative count {n_frames}")
    if n_frames > MAX_FRAMES:
        raise src.err(ln, f"Frames: {n_frames} is more than the limit of {MAX_FRAMES} frames")
    if n_frames * n_ch > MAX_VALUES:
        raise src.err(
            ln, f"Frames: {n_frames} frames of {n_ch} channels are more than the limit of {MAX_VALUES} values"
        )
    frames_line = ln
    ln, val = _header(src, "Frame Time:", ln)
    try:
        frame_time = parse_ascii_float(val)
    except ValueError:
        raise src.err(ln, f"Frame Time: not a number: {val[:40]!r}") from None
    lo, hi = FRAME_TIME_RANGE
    if not (math.isfinite(frame_time) and lo <= frame_time <= hi):
        raise src.err(ln, f"Frame Time: {val[:40]!r} s is outside [{lo:g}, {hi:g}] s")
    return n_frames, frame_time, frames_line


class _MotionReader:
    """Reads the frame lines in blocks, checking counts per line and parsing numbers a block at a time."""

    def __init__(self, src: _Lines, labels: list[str], n_frames: int) -> None:
        self.src, self.labels, self.n_frames = src, labels, n_frames
        self.n_ch = len(labels)
        self.max_line = 64 * self.n_ch + 4096
        # Room for the frames claimed, but never more than the rest of the file can hold (a frame line takes
        # at least 2 bytes per value); pages are only touched as frames arrive.
        left = max(os.fstat(src.fh.fileno()).st_size - src.fh.tell(), 0)
        self.motion = np.empty((min(n_frames, left // max(2 * self.n_ch - 1, 1) + 1), self.n_ch))
        self.f = 0  # frames read

    def read(self) -> np.ndarray:
        fh, carry = self.src.fh, b""
        while True:
            data = fh.read(_BLOCK)
            if not data:
                if carry.strip():
                    self._block(carry + b"\n")
                break
            buf = carry + data
            cut = buf.rfind(b"\n") + 1
            if cut:
                self._block(buf[:cut])
            carry = buf[cut:]
            if len(carry) > self.max_line:
                raise self.src.err(self.src.n + 1, f"line longer than {self.max_line} bytes")
        if self.f < self.n_frames:
            raise self.src.err(self.src.n, f"file ends after {self.f} of {self.n_frames} frames (truncated?)")
        return self.motion[: self.f]

    def _block(self, buf: bytes) -> None:
        """Whole lines (``buf`` ends with a newline): count the values per line, then parse them at once."""
        b = np.frombuffer(buf, dtype=np.uint8)
        nl = b == 10
        blank = nl | (b == 32) | (b == 9) | (b == 13)
        starts = ~blank
        starts[1:] &= blank[:-1]
        line_of = np.cumsum(nl, dtype=np.int32) - nl  # line index (in this block) of every byte
        ends = np.flatnonzero(nl)  # one newline per line
        counts = np.bincount(line_of[starts], minlength=ends.size)
        filled = np.flatnonzero(counts)
        left = self.n_frames - self.f
        frames, beyond = filled[:left], filled[left:]
        wrong = frames[counts[frames] != self.n_ch]
        stop = min(wrong[0] if wrong.size else ends.size, beyond[0] if beyond.size else ends.size)
        good = frames[frames < stop]
        base = self.src.n  # line number before this block
        if good.size:
            vals = self._numbers(buf[: int(ends[good[-1]]) + 1], good, base)
            if self.f + good.size > self.motion.shape[0]:  # the file grew while being read
                more = np.empty((max(self.f + good.size, 2 * self.motion.shape[0]), self.n_ch))
                more[: self.f] = self.motion[: self.f]
                self.motion = more
            self.motion[self.f : self.f + good.size] = vals.reshape(good.size, self.n_ch)
            self.f += good.size
        if stop < ends.size:
            lineno, frame = base + int(stop) + 1, self.f
            self.src.n = lineno
            if beyond.size and stop == beyond[0]:
                raise self.src.err(
                    lineno, f"trailing data after the last of {self.n_frames} frames (wrong frame count?)"
                )
            n_tok = int(counts[stop])
            if n_tok < self.n_ch:
                detail = f"; first missing: channel {n_tok + 1} ({self.labels[n_tok]})"
            else:
                detail = f"; {n_tok - self.n_ch} values more than the hierarchy's channels"
            raise self.src.err(
                lineno, f"frame {frame}: expected {self.n_ch} channel values, got {n_tok}{detail}"
            )
        self.src.n = base + ends.size

    def _numbers(self, text: bytes, good: np.ndarray, base: int) -> np.ndarray:
        vals = None
        if not text.translate(None, _NUMBER_BYTES):
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                try:
                    vals = np.fromstring(text, dtype=np.float64, sep=" ")  # C speed; strict checks around it
                except (ValueError, DeprecationWarning):
                    vals = None
        if vals is None or vals.size != good.size * self.n_ch or not np.isfinite(vals).all():
            lines = text.split(b"\n")
            self._locate([lines[k] for k in good], [base + int(k) + 1 for k in good], self.f)
        return vals  # type: ignore[return-value]

    def _locate(self, good: list[bytes], good_ln: list[int], f0: int) -> None:
        """Find and raise the first bad value of a block that failed the fast parse."""
        for i, (line, ln) in enumerate(zip(good, good_ln, strict=True)):
            for k, tok in enumerate(line.split()):
                where = f"frame {f0 + i}, channel {k + 1} ({self.labels[k]})"
                try:
                    if tok.translate(None, _NUMBER_BYTES):
                        raise ValueError(tok)
                    v = parse_ascii_float(tok.decode("ascii"))
                except ValueError:
                    raise self.src.err(
                        ln, f"{where}: not a number: {tok.decode('utf-8', 'replace')[:40]!r}"
                    ) from None
                if not math.isfinite(v):
                    raise self.src.err(ln, f"{where}: not finite: {tok.decode()[:40]!r}")
            odd = line.translate(None, _NUMBER_BYTES)
            if odd:  # a control character between the values (form feed, vertical tab)
                raise self.src.err(ln, f"frame {f0 + i}: unexpected character {odd[:1]!r} between the values")
        raise self.src.err(good_ln[0], "frame values could not be read")


def read_bvh(path: str | Path, *, on_hierarchy: Callable[[BvhSkeleton], None] | None = None) -> BvhSkeleton:
    """Parse a BVH file, optionally checking the hierarchy before the MOTION section is read.

    Args:
        path: The ``.bvh`` file (a regular file).
        on_hierarchy: Called with the skeleton (no motion yet) once the hierarchy is parsed; it may raise to
            stop before the frames are read.

    Returns:
        The skeleton with its motion.

    Raises:
        MalformedInputError: Not a regular file, a syntax or count error, a value that is not a plain finite
            ASCII number, or a limit exceeded; the message names ``path:line`` (and the channel for values).
    """
    path = Path(path)
    with _open_regular(path) as fh:
        src = _Lines(fh, path)
        bvh = _hierarchy(src)
        labels = [f"{bvh.names[j]} {c}" for j in range(len(bvh.names)) for c in bvh.channels[j]]
        if not labels:
            raise src.err(src.n, "the hierarchy has no CHANNELS")
        if on_hierarchy is not None:
            on_hierarchy(bvh)
        n_frames, bvh.frame_time, bvh.motion_line = _motion_header(src, len(labels))
        bvh.motion = _MotionReader(src, labels, n_frames).read()
    return bvh


def parse_bvh(path: str | Path) -> BvhSkeleton:
    """Parse a BVH file (see :func:`read_bvh`).

    Raises:
        MalformedInputError: Any syntax or count error, naming ``path:line`` (and the channel for bad values).
    """
    return read_bvh(path)
