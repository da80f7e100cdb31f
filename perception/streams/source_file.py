"""Opening recorded files safely: regular files only, checked before any open, and bounded head reads."""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from perception.errors import MalformedInputError

__all__ = ["MAX_DURATION_S", "check_regular_file", "iter_line_blocks", "open_regular_file", "read_head"]

# Longest recording the readers accept [s], first to last frame: a day. A later timestamp is a corrupt file,
# not a recording, and would otherwise become billions of 100 ms steps for the stages after the reader.
MAX_DURATION_S = 86_400

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _kind(mode: int) -> str:
    for test, name in _KINDS:
        if test(mode):
            return name
    return "not a regular file"


def _refuse(path: Path, mode: int) -> MalformedInputError:
    return MalformedInputError(
        f"{path}: not a regular file ({_kind(mode)}); recordings are read from regular files only"
    )


def check_regular_file(path: str | Path) -> os.stat_result:
    """``os.stat`` the file and refuse anything but a regular file (FIFO, device, directory, socket).

    Nothing is opened, so a named pipe without a writer cannot block the caller.

    Args:
        path: The file (symbolic links are followed).

    Returns:
        The file's ``os.stat`` result.

    Raises:
        MalformedInputError: ``path`` is not a regular file; the message names it and what it is.
        OSError: ``path`` does not exist or cannot be examined.
    """
    path = Path(path)
    st = os.stat(path)
    if not stat.S_ISREG(st.st_mode):
        raise _refuse(path, st.st_mode)
    return st


def open_regular_file(path: str | Path) -> BinaryIO:
    """Open a regular file for binary reading, refusing other kinds first (see :func:`check_regular_file`).

    The file is opened non-blocking and checked again on the open descriptor, so a file swapped for a FIFO
    between the check and the open is refused too instead of blocking.

    Args:
        path: The file.

    Returns:
        The open file (binary, buffered); the caller closes it.

    Raises:
        MalformedInputError: Not a regular file.
        OSError: The file cannot be opened.
    """
    path = Path(path)
    check_regular_file(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    flags |= getattr(os, "O_BINARY", 0)
    fd = os.open(path, flags)
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise _refuse(path, st.st_mode)
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_head(path: str | Path, n_bytes: int = 4096) -> bytes:
    """The first ``n_bytes`` bytes (or fewer) of a regular file, for sniffing its format."""
    with open_regular_file(path) as fh:
        return fh.read(n_bytes)


def iter_line_blocks(
    fh: BinaryIO, path: Path, *, block_bytes: int = 1 << 20, max_line_bytes: int = 1 << 16
) -> Iterator[tuple[int, list[str]]]:
    """Read a text file in blocks of whole lines: yields ``(number of the first line, lines)``.

    Lines split as ``str.splitlines`` splits the whole text (a CR LF is never cut between blocks); UTF-8
    with an optional BOM. Memory: one block and one line at most.

    Args:
        fh: The open binary file.
        path: Its name for messages.
        block_bytes: Bytes read at a time.
        max_line_bytes: Longest line accepted [bytes].

    Raises:
        MalformedInputError: A line longer than ``max_line_bytes``, or bytes that are not UTF-8 (the message
            names the byte offset).
    """
    buf = b""
    offset = 0  # bytes of the file before buf
    lineno = 1
    first = True
    while True:
        data = fh.read(block_bytes)
        eof = not data
        buf += data
        if eof:
            cut = len(buf)
        else:
            # Cut after the last line break; a CR at the very end may be half of a CR LF, so it waits.
            cut = max(buf.rfind(b"\n"), buf.rfind(b"\r", 0, len(buf) - 1)) + 1
            if cut == 0:
                if len(buf) > max_line_bytes:
                    raise MalformedInputError(f"{path}:{lineno}: line longer than {max_line_bytes} bytes")
                continue
        block, buf = buf[:cut], buf[cut:]
        if len(buf) > max_line_bytes:
            at = lineno + len(block.splitlines())
            raise MalformedInputError(f"{path}:{at}: line longer than {max_line_bytes} bytes")
        try:
            text = block.decode("utf-8-sig" if first else "utf-8")
        except UnicodeDecodeError as exc:
            at = offset + exc.start + (3 if first and block.startswith(b"\xef\xbb\xbf") else 0)
            raise MalformedInputError(f"{path}: not a text file ({exc.reason} at byte {at})") from None
        lines = text.splitlines()
        if lines:
            yield lineno, lines
        lineno += len(lines)
        offset += cut
        first = False
        if eof:
            return
