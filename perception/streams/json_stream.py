"""Reading one large JSON document piece by piece: object keys and array items, with bounded memory."""

from __future__ import annotations

import codecs
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

from perception.errors import MalformedInputError

__all__ = ["MAX_VALUE_CHARS", "JsonStream"]

MAX_VALUE_CHARS = 64 << 20  # largest single value (one frame, one metadata entry) held at once [characters]
_READ_BYTES = 1 << 20
_WS = " \t\r\n"
_TOKEN_MARGIN = 64  # [characters] a syntax error this close to the end of the block may be a cut value


class JsonStream:
    """A cursor over a JSON text read in blocks: walk objects and arrays, decode one value at a time.

    Only the value being decoded (at most ``max_value_chars``) and one read block are held in memory, so a
    file of frames is read frame by frame. Errors name the file and the line.

    Args:
        fh: The open file (binary; UTF-8, an optional BOM is skipped).
        path: The file's name for messages.
        max_value_chars: Cap of one value [characters].
    """

    def __init__(self, fh: BinaryIO, path: Path, max_value_chars: int = MAX_VALUE_CHARS) -> None:
        self._fh = fh
        self.path = path
        self._max = max_value_chars
        self._dec = codecs.getincrementaldecoder("utf-8-sig")()
        self._buf = ""
        self._pos = 0
        self._eof = False
        self._line = 1  # line of self._pos
        self._decoder = json.JSONDecoder()

    # ------------------------------------------------------------------------------------------ buffering
    @property
    def lineno(self) -> int:
        """Line (1-based) of the cursor."""
        return self._line

    def _fill(self, at_least: int = _READ_BYTES) -> None:
        """Drop what was consumed, then read at least ``at_least`` more bytes (or to the end)."""
        self._buf = self._buf[self._pos :]
        self._pos = 0
        chunks = []
        n = 0
        while n < at_least:
            data = self._fh.read(max(_READ_BYTES, at_least - n))
            if not data:
                break
            chunks.append(data)
            n += len(data)
        try:
            self._buf += self._dec.decode(b"".join(chunks), final=not chunks)
        except UnicodeDecodeError as exc:
            raise MalformedInputError(f"{self.path}:{self._line}: not UTF-8 text ({exc.reason})") from None
        if not chunks:
            self._eof = True

    def _advance(self, end: int) -> None:
        self._line += self._buf.count("\n", self._pos, end)
        self._pos = end

    def _error(self, what: str) -> MalformedInputError:
        return MalformedInputError(f"{self.path}:{self._line}: {what}")

    def peek(self) -> str:
        """The next non-blank character ('' at the end), without consuming it."""
        while True:
            buf, pos = self._buf, self._pos
            while pos < len(buf) and buf[pos] in _WS:
                if buf[pos] == "\n":
                    self._line += 1
                pos += 1
            self._pos = pos
            if pos < len(buf):
                return buf[pos]
            if self._eof:
                return ""
            self._fill()

    def expect(self, chars: str) -> str:
        """Consume the next non-blank character, which must be one of ``chars``; returns it."""
        c = self.peek()
        if not c or c not in chars:
            got = repr(c) if c else "the end of the file"
            raise self._error(f"invalid JSON: expected {' or '.join(repr(x) for x in chars)}, got {got}")
        self._pos += 1
        return c

    def end(self) -> None:
        """Check that nothing but blanks follows."""
        if self.peek():
            raise self._error("invalid JSON: data after the end of the document")

    # --------------------------------------------------------------------------------------------- values
    def value(self) -> Any:
        """Decode the next value (of at most ``max_value_chars`` characters)."""
        self.peek()
        while True:
            try:
                obj, end = self._decoder.raw_decode(self._buf, self._pos)
            except json.JSONDecodeError as exc:
                # A value cut by the block's end fails at (or, for a string, from its start up to) the end;
                # a failure well before the end is a real syntax error, reported without reading on.
                cut = exc.msg.startswith("Unterminated string") or exc.pos >= len(self._buf) - _TOKEN_MARGIN
                if self._eof or not cut or len(self._buf) - self._pos > self._max:
                    if cut and not self._eof:
                        raise self._error(f"a JSON value longer than {self._max} characters") from None
                    line = self._line + self._buf.count("\n", self._pos, exc.pos)
                    raise MalformedInputError(f"{self.path}:{line}: invalid JSON: {exc.msg}") from None
                self._fill(max(_READ_BYTES, len(self._buf) - self._pos))  # doubling: linear overall
                continue
            if end == len(self._buf) and not self._eof:  # a number may go on in the next block
                self._fill()
                continue
            self._advance(end)
            return obj

    def object_keys(self) -> Iterator[str]:
        """Walk an object: yields each key; the caller consumes its value before asking for the next key."""
        self.expect("{")
        if self.peek() == "}":
            self._pos += 1
            return
        while True:
            if self.peek() != '"':
                raise self._error("invalid JSON: expected a key string")
            key = self.value()
            self.expect(":")
            yield key
            if self.expect(",}") == "}":
                return

    def array_items(self) -> Iterator[int]:
        """Walk an array: yields each item's line; the caller consumes the item (``value()``) each time."""
        self.expect("[")
        if self.peek() == "]":
            self._pos += 1
            return
        while True:
            self.peek()
            yield self._line
            if self.expect(",]") == "]":
                return
