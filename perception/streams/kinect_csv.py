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
state other than 0/1/2, timestamps that do not increase) raises :class:`perception.errors.MalformedInputError`
naming ``path:line``.

:func:`perception.read_skeleton` reads a file as this format, whatever its extension, when its first line
starts with ``<digits>,`` (the project's own CSV starts with ``# seamless-skeleton``). As for NTU files,
joints with a state of at least ``min_tracking_state`` (default 1: inferred counts) are tracked.
:func:`read_kinect_csv_arrays` also returns the raw states, which
:class:`perception.streams.skeleton.SkeletonSequence` does not carry.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from perception.errors import MalformedInputError, PerceptionError
from perception.io import parse_ascii_float, parse_ascii_int
from perception.thesis import KINECT_JOINTS

__all__ = [
    "KINECT_CSV_FIELDS",
    "TICKS_PER_SECOND",
    "KinectCsvRecording",
    "is_kinect_csv",
    "read_kinect_csv_arrays",
]

TICKS_PER_SECOND = 10_000_000  # Kinect sensor timestamps are in 100 ns units
_N_JOINTS = len(KINECT_JOINTS)
KINECT_CSV_FIELDS = 1 + 4 * _N_JOINTS  # 101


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

    Args:
        path: The file.

    Returns:
        Times, positions, raw tracking states and sensor timestamps of every frame.

    Raises:
        MalformedInputError: Not UTF-8/ASCII text, no frames, a line with another field count, a non-number,
            NaN/inf, a tracking state other than 0/1/2, or a timestamp not after the previous one; the
            message names ``path:line``.
        OSError: The file cannot be opened.
    """
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise MalformedInputError(f"{path}: not a text file ({exc.reason} at byte {exc.start})") from None
    ticks: list[int] = []
    values: list[list[float]] = []
    states: list[list[int]] = []
    linenos: list[int] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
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
        row: list[float] = []
        st: list[int] = []
        for j, name in enumerate(KINECT_JOINTS):
            base = 1 + 4 * j
            for c, axis in enumerate("xyz"):
                tok = cells[base + c].strip()
                try:
                    v = parse_ascii_float(tok)
                except ValueError:
                    msg = f"{path}:{lineno}: {name}.{axis}: not a number: {tok!r}"
                    raise MalformedInputError(msg) from None
                if not math.isfinite(v):
                    raise MalformedInputError(f"{path}:{lineno}: {name}.{axis}: not finite: {tok!r}")
                row.append(v)
            tok = cells[base + 3].strip()
            if tok not in ("0", "1", "2"):
                raise MalformedInputError(
                    f"{path}:{lineno}: {name}.state: expected tracking state 0, 1 or 2, got {tok!r}"
                )
            st.append(int(tok))
        if ticks and tick <= ticks[-1]:
            raise MalformedInputError(
                f"{path}:{lineno}: timestamp {tick} not after the previous frame's {ticks[-1]} "
                f"(line {linenos[-1]})"
            )
        ticks.append(tick)
        values.append(row)
        states.append(st)
        linenos.append(lineno)
    if not ticks:
        raise MalformedInputError(f"{path}:1: no frames (expected lines of {KINECT_CSV_FIELDS} fields)")
    tick_arr = np.asarray(ticks, dtype=np.int64)
    state = np.asarray(states, dtype=np.int8).reshape(len(ticks), _N_JOINTS)
    xyz = np.asarray(values, dtype=np.float64).reshape(len(ticks), _N_JOINTS, 3)
    xyz[state == 0] = np.nan  # a not-tracked joint has no position, whatever the file holds
    t = (tick_arr - tick_arr[0]).astype(np.float64) / TICKS_PER_SECOND
    return KinectCsvRecording(t=t, xyz=xyz, state=state, ticks=tick_arr)
