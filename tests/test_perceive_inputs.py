"""``perceive`` on inputs that used to hang or to report a mood without evidence: one-line errors, exit 2."""

import os
import threading
from pathlib import Path

import pytest

from seamless_sim import cli

DATA = Path(__file__).parent / "data"
REAL_CSV = DATA / "kinect_csv" / "Ges01_wavehand.csv"


def _one_line_error(capsys, argv, match):
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == cli.EXIT_ERROR, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert match in err, err
    return err


def _untracked_copy(path: Path) -> Path:
    """The real Kinect V2 CSV with every joint's tracking state set to 0 (not tracked)."""
    lines = []
    for line in REAL_CSV.read_text().splitlines():
        parts = line.split(",")
        for j in range(25):
            parts[1 + 4 * j + 3] = "0"
        lines.append(",".join(parts))
    path.write_text("\n".join(lines) + "\n")
    return path


def test_all_untracked_recording_reports_no_mood(tmp_path, capsys):
    bad = _untracked_copy(tmp_path / "untracked.csv")
    _one_line_error(capsys, ["perceive", str(bad)], f"{bad}: no usable evidence")
    # The same file with its tracking states kept perceives as before (exit 0, a mood line).
    assert cli.main(["perceive", str(REAL_CSV)]) == 0
    assert "-> mood " in capsys.readouterr().out


def _with_deadline(fn, seconds=60.0):
    """Run fn in a thread; fail (instead of hanging the suite) when it does not return in time."""
    box = {}
    th = threading.Thread(target=lambda: box.setdefault("v", fn()), daemon=True)
    th.start()
    th.join(seconds)
    assert not th.is_alive(), "perceive blocked on a named pipe"
    return box["v"]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
def test_named_pipes_are_refused_without_opening(tmp_path, capsys):
    fifo = tmp_path / "pipe.skeleton"
    os.mkfifo(fifo)
    code = _with_deadline(lambda: cli.main(["perceive", str(fifo), "--checkpoint", "synthetic"]))
    err = capsys.readouterr().err
    assert code == cli.EXIT_ERROR and err.count("\n") == 1, err
    assert f"{fifo}: skeleton recording must be a regular file, this is a named pipe (FIFO)" in err
    face = tmp_path / "faces.mp4"
    os.mkfifo(face)
    code = _with_deadline(lambda: cli.main(["perceive", str(REAL_CSV), "--face", str(face)]))
    err = capsys.readouterr().err
    assert code == cli.EXIT_ERROR and err.count("\n") == 1, err
    assert (
        f"{face}: face stream must be a regular file or an image folder, this is a named pipe (FIFO)" in err
    )


def test_folder_as_skeleton_file_is_refused(tmp_path, capsys):
    _one_line_error(
        capsys, ["perceive", str(tmp_path)], "skeleton recording must be a regular file, this is a folder"
    )
