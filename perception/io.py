"""Safe file input and output: atomic writes, output checks, folder locks, ``.npz`` reading that checks first.

``perception`` depends on nothing else of ours, so these helpers live here and ``seamless_sim`` and ``envs``
use them too: every writer of results, checkpoints and state goes through :func:`atomic_write`.
"""

from __future__ import annotations

import json
import math
import os
import re
import secrets
import tempfile
import zipfile
import zlib
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np

from perception.errors import MalformedInputError

__all__ = [
    "MAX_NPZ_BYTES",
    "DirectoryLock",
    "atomic_write",
    "finish_publish",
    "load_npz",
    "parse_ascii_float",
    "parse_ascii_int",
    "prepare_output_dir",
    "prepare_output_file",
    "publish_files",
    "read_json_object",
    "remove_stale_temps",
    "resolve_published",
    "user_data_dir",
    "write_bytes",
    "write_text",
]

# Cap of the uncompressed arrays of one .npz file [bytes]: 1 GiB is 16 h of a 30 Hz Kinect skeleton
# (25 x 3 float64 + tracked flags) or 4 h of 30 Hz 48 x 48 grey faces.
MAX_NPZ_BYTES = 1 << 30
_READ_CHUNK = 1 << 20


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_write(path: str | Path, mode: str = "w", *, encoding: str | None = None,
                 newline: str | None = None) -> Iterator[IO[Any]]:  # fmt: skip
    """Open a temporary file next to ``path``; on success flush, fsync and rename it onto ``path``.

    Readers (and a crash at any moment) see either the old file or the complete new one, never a part. On
    an exception the temporary file is removed and ``path`` is untouched.

    Args:
        path: Target file; its folder must exist.
        mode: ``"w"`` (text) or ``"wb"`` (bytes).
        encoding: Text encoding (``"utf-8"`` when None, for text mode).
        newline: As for :func:`open` (text mode).

    Yields:
        The open temporary file.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    path = Path(path)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    tmp = Path(tmp_name)
    try:
        # mkstemp creates 0600; give the file the mode a plain open() would.
        os.chmod(tmp, 0o666 & ~_umask())
        if mode == "w":
            fh: IO[Any] = os.fdopen(fd, "w", encoding=encoding or "utf-8", newline=newline)
        else:
            fh = os.fdopen(fd, "wb")
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


def _fsync_dir(directory: Path) -> None:
    """Make the rename itself durable (POSIX); a no-op where folders cannot be opened."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with atomic_write(path, "w") as fh:
        fh.write(text)
    return Path(path)


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_write(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def user_data_dir(app: str = "seamless-sim") -> Path:
    """Where commands write what they make when the user names no place (not created here).

    ``$XDG_DATA_HOME/APP``, else ``~/.local/share/APP`` (the XDG base-directory rule); never inside the
    installed package.
    """
    base = os.environ.get("XDG_DATA_HOME", "")
    root = Path(base) if os.path.isabs(base) else Path.home() / ".local" / "share"  # a relative value is ignored
    return root / app


# ------------------------------------------------------------------------------------------- file sets
# A set of files (weights and their record) is published through a journal in the folder of the set:
# ``.NAME.publish.json`` (NAME: the first file's name) lists (temporary file, target) pairs. Writing the
# journal (atomically) is the moment the new set exists; the renames after it may be cut short by a kill, and
# :func:`resolve_published` (readers) and :func:`finish_publish` (the next writer) complete them.
_JOURNAL_SUFFIX = ".publish.json"


def _journals(directory: Path) -> list[Path]:
    try:
        return sorted(p for p in directory.iterdir() if p.name.startswith(".") and p.name.endswith(_JOURNAL_SUFFIX))
    except OSError:
        return []


def _read_journal(journal: Path) -> list[tuple[Path, Path]]:
    try:
        pairs = json.loads(journal.read_text(encoding="utf-8"))["files"]
        return [(journal.parent / tmp, journal.parent / target) for tmp, target in pairs
                if Path(tmp).name == tmp and Path(target).name == target]  # fmt: skip
    except (OSError, ValueError, KeyError, TypeError):
        return []  # not a journal of ours (it is written atomically, so never half of one)


@contextmanager
def publish_files(*targets: str | Path) -> Iterator[list[Path]]:
    """Write several files of one folder so that readers see either all old or all new ones, never a mix.

    Yields one temporary path per target; the caller writes each (with any writer that takes a path). On
    success the set is committed by writing one journal file atomically, then every temporary file is renamed
    onto its target and the journal removed. A kill before the commit leaves the old set (and temporary
    files that :func:`remove_stale_temps` cleans); a kill after it leaves the new set, completed by
    :func:`resolve_published` for readers and :func:`finish_publish` for the next writer. On an exception the
    temporary files are removed and the targets are untouched.

    A target that is a symbolic link is written through: its destination gets the new file, the link stays.

    Args:
        targets: The files of the set, all in one folder (after following symbolic links).

    Yields:
        The temporary paths, in the order of ``targets``.

    Raises:
        ValueError: No targets, or targets in different folders.
    """
    if not targets:
        raise ValueError("publish_files needs at least one file")
    real = [Path(os.path.realpath(t)) for t in targets]
    directory = real[0].parent
    if any(p.parent != directory for p in real):
        raise ValueError(f"publish_files: the files of a set must share a folder, got {[str(p) for p in real]}")
    if len({p.name for p in real}) != len(real):
        raise ValueError(f"publish_files: a file is named twice in {[str(p) for p in real]}")
    finish_publish(directory)
    token = secrets.token_hex(4)
    temps = [directory / f".{p.name}.{token}.tmp" for p in real]
    journal = directory / f".{real[0].name}{_JOURNAL_SUFFIX}"
    try:
        yield list(temps)
        for tmp in temps:
            if not tmp.is_file():
                raise FileNotFoundError(2, "publish_files: the caller did not write this file", str(tmp))
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
            os.chmod(tmp, 0o666 & ~_umask())
        write_text(journal, json.dumps({"files": [[t.name, p.name] for t, p in zip(temps, real, strict=True)]}) + "\n")
    except BaseException:
        for tmp in temps:
            tmp.unlink(missing_ok=True)
        raise
    finish_publish(directory)


def finish_publish(directory: str | Path) -> list[Path]:
    """Complete the renames of every committed set in ``directory`` (a writer killed after its commit).

    Returns:
        The files put in place.
    """
    done: list[Path] = []
    for journal in _journals(Path(directory)):
        for tmp, target in _read_journal(journal):
            if tmp.exists():
                os.replace(tmp, target)
                done.append(target)
        _fsync_dir(Path(directory))
        journal.unlink(missing_ok=True)
    return done


def resolve_published(path: str | Path) -> Path:
    """The file a reader of ``path`` should open: the new one of a committed but unfinished set, else ``path``.

    Reads only (an installed package's folder may be read-only); symbolic links are followed.
    """
    path = Path(path)
    real = Path(os.path.realpath(path))
    for journal in _journals(real.parent):
        for tmp, target in _read_journal(journal):
            if target.name == real.name and tmp.is_file():
                return tmp
    return path


def remove_stale_temps(directory: str | Path, names: Sequence[str]) -> list[Path]:
    """Remove temporary files a killed writer left for ``names`` in ``directory`` (committed sets finished first).

    Matches the temporary files of :func:`atomic_write` and :func:`publish_files` (``.NAME.*.tmp``, and those
    of a set's journal).

    Returns:
        The files removed.
    """
    directory = Path(directory)
    finish_publish(directory)
    removed = []
    for name in [*names, *(f".{n}{_JOURNAL_SUFFIX}" for n in names)]:  # and a journal cut short while written
        for tmp in directory.glob(f".{_glob_escape(name)}.*.tmp"):
            if tmp.is_file():
                tmp.unlink(missing_ok=True)
                removed.append(tmp)
    return removed


def _glob_escape(name: str) -> str:
    """``name`` with the glob characters ``*?[`` taken literally."""
    return re.sub(r"([*?\[])", r"[\1]", name)


# --------------------------------------------------------------------------------------------------- .npz
def load_npz(path: str | Path, *, kind: str = "", max_bytes: int = MAX_NPZ_BYTES) -> dict[str, np.ndarray]:
    """Read every array of an ``.npz`` file, checking each member before allocating it.

    Each member's ``.npy`` header is read first: its dtype must hold no Python objects, and its shape times
    item size plus the header must equal the size the zip directory declares; the declared sizes must stay
    under ``max_bytes`` in total. The data is then decompressed in chunks up to exactly that size (a zip
    bomb stops at the declared size), and the CRC is checked. A header claiming a shape of 10^10 frames thus
    fails in microseconds instead of allocating terabytes.

    Args:
        path: The file.
        kind: The file's format for messages, e.g. ``"seamless-skeleton"``.
        max_bytes: Cap of the uncompressed arrays together [bytes].

    Returns:
        Arrays by name (without the ``.npy`` suffix), in file order.

    Raises:
        MalformedInputError: Not a zip file, a corrupt or truncated member, a header that disagrees with the
            member's size, object arrays, or more than ``max_bytes`` (the message names the file and member).
    """
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as zf:
            infos = [i for i in zf.infolist() if not i.is_dir()]
            total = sum(i.file_size for i in infos)
            if total > max_bytes:
                raise MalformedInputError(
                    f"{path}: arrays of {total} bytes uncompressed exceed the cap of {max_bytes} bytes"
                )
            out: dict[str, np.ndarray] = {}
            for info in infos:
                name = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
                out[name] = _read_member(zf, info, path)
            return out
    except MalformedInputError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, EOFError, NotImplementedError,
            RuntimeError, ValueError) as exc:  # fmt: skip
        raise MalformedInputError(f"{path}: not a readable {kind + ' ' if kind else ''}.npz file ({exc})") from None


def _read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path) -> np.ndarray:
    where = f"{path}: member {info.filename!r}"
    with zf.open(info) as fh:
        try:
            version = np.lib.format.read_magic(fh)
            if version == (1, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
            elif version == (2, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
            else:
                raise MalformedInputError(f"{where}: unsupported .npy version {version}")
        except ValueError as exc:
            raise MalformedInputError(f"{where}: not a .npy array ({exc})") from None
        if dtype.hasobject:
            raise MalformedInputError(f"{where}: holds Python objects (dtype {dtype}); refusing to unpickle")
        n_items = math.prod(shape)
        n_bytes = n_items * dtype.itemsize
        header = fh.tell()
        if header + n_bytes != info.file_size:
            raise MalformedInputError(
                f"{where}: header says shape {shape} of {dtype} ({n_bytes} bytes), but the member holds "
                f"{info.file_size - header} bytes of data"
            )
        buf = bytearray(n_bytes)
        view = memoryview(buf)
        got = 0
        while got < n_bytes:
            n = fh.readinto(view[got : got + _READ_CHUNK])
            if not n:
                raise MalformedInputError(f"{where}: truncated after {got} of {n_bytes} bytes")
            got += n
        if fh.read(1):  # also makes zipfile check the CRC
            raise MalformedInputError(f"{where}: more data than its header declares")
    array = np.frombuffer(buf, dtype=dtype, count=n_items)
    return array.reshape(shape, order="F" if fortran else "C")


# ------------------------------------------------------------------------------------------------ numbers
# Python's int() and float() also take "1_000", surrounding blanks and non-ASCII digits ("١٢"); recorded
# files hold plain ASCII numbers, so anything else is a malformed file, not a number.
_INT = re.compile(r"[+-]?[0-9]+", re.ASCII)
_FLOAT = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:nan|inf|infinity)",
                    re.ASCII | re.IGNORECASE)  # fmt: skip


def read_json_object(path: str | Path, *, what: str, max_bytes: int, shown: str | Path | None = None) -> dict:
    """Parse a small JSON file whose top level is an object, with a size cap checked before reading.

    Args:
        path: The file to read (a regular file).
        what: What the file is, for the messages, e.g. ``"checkpoint record"``.
        max_bytes: Largest file accepted [bytes].
        shown: The name the messages give the file (default ``path``), e.g. the published name of a file read
            through :func:`resolve_published`.

    Returns:
        The parsed object.

    Raises:
        MalformedInputError: Not a regular file, larger than ``max_bytes``, not UTF-8 JSON, or not an object
            (one line naming the file).
    """
    p = Path(path)
    name = p if shown is None else shown
    if not p.is_file():
        raise MalformedInputError(f"{name}: no such regular file")
    size = p.stat().st_size
    if size > max_bytes:
        raise MalformedInputError(f"{name}: {size} bytes, too large for a {what}")
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise MalformedInputError(f"{name}: not a JSON {what} ({exc})") from None
    if not isinstance(doc, dict):
        raise MalformedInputError(f"{name}: not a JSON object but a {type(doc).__name__}")
    return doc


def parse_ascii_int(token: str) -> int:
    """``int(token)`` for plain ASCII decimal integers only (``[+-]digits``).

    Raises:
        ValueError: Anything else (underscores, blanks, non-ASCII digits, decimals).
    """
    if not _INT.fullmatch(token):
        raise ValueError(f"not an integer: {token!r}")
    return int(token)


def parse_ascii_float(token: str) -> float:
    """``float(token)`` for plain ASCII decimal numbers only (and ``nan``/``inf``, which callers may reject).

    Raises:
        ValueError: Anything else (underscores, blanks, non-ASCII digits, hexadecimal).
    """
    if not _FLOAT.fullmatch(token):
        raise ValueError(f"not a number: {token!r}")
    return float(token)


# ---------------------------------------------------------------------------------------------- outputs
def prepare_output_dir(path: str | Path) -> Path:
    """Create ``path`` (with parents) and prove that files can be created in it, before any work starts.

    Raises:
        OSError: The folder cannot be created or written (the message names it), e.g. a file of that name
            exists, or no permission.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise NotADirectoryError(20, "output location exists and is not a folder", str(path))
    path.mkdir(parents=True, exist_ok=True)
    fd, probe = tempfile.mkstemp(dir=path, prefix=".write-test.")
    os.close(fd)
    os.unlink(probe)
    return path


def prepare_output_file(path: str | Path) -> Path:
    """Create the folder of an output file and prove it writable (see :func:`prepare_output_dir`)."""
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(21, "output file is a folder", str(path))
    prepare_output_dir(path.parent)
    return path


class DirectoryLock:
    """An exclusive lock on a folder, held until :meth:`release` (or the process ends, even by kill -9).

    The lock is ``fcntl.flock`` on ``DIR/.lock``, which records the holder's pid for the message.

    Raises:
        BlockingIOError: From the constructor when another process holds the lock (the message names the
            folder and that process).
    """

    def __init__(self, directory: str | Path, what: str = "run") -> None:
        import fcntl

        self.path = Path(directory) / ".lock"
        self._fh = open(self.path, "a+")  # noqa: SIM115  (held open for the lock's lifetime)
        try:
            fcntl.flock(self._fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._fh.seek(0)
            holder = self._fh.read().strip() or "unknown"
            self._fh.close()
            raise BlockingIOError(
                11, f"another {what} is using this folder (pid {holder}); wait for it or pick another", str(directory)
            ) from None
        self._fh.seek(0)
        self._fh.truncate()
        self._fh.write(f"{os.getpid()}\n")
        self._fh.flush()

    def release(self) -> None:
        """Give the lock up (idempotent)."""
        if not self._fh.closed:
            self._fh.close()

    def __enter__(self) -> DirectoryLock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()
