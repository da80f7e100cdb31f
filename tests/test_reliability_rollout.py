"""``seamless-sim rollout`` under bad arguments, a concurrent run, kills and Ctrl-C: one line, no mixed results."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from perception.io import DirectoryLock
from seamless_sim import cli

FAST = ["rollout", "--face-scores", "--mode", "serial", "--quiet"]


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # a background shell job would start with SIGINT ignored


def _start(out: Path, *argv: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "seamless_sim", *argv, "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_default_sigint)  # fmt: skip


def _wait_for_lines(path: Path, n: int, proc: subprocess.Popen, timeout: float = 300.0) -> None:
    t0 = time.monotonic()
    while not path.exists() or path.read_bytes().count(b"\n") < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout
        time.sleep(0.05)


BAD = [
    (["--workers", "-1"], "--workers -1"),
    (["--no-body", "--no-face"], "--no-body and --no-face"),
    (["--episodes", "2", "--seed", "5", "--video", "99"], "--video 99: not a seed of this run (seeds 5..6)"),
    (["--episodes", "2", "--rrd", "7"], "--rrd 7: not a seed of this run"),
    (["--expressiveness", "2", "1"], "--expressiveness 2 1"),
    (["--expressiveness", "0.5", "1.5"], "--expressiveness 0.5 1.5"),
    (["--noise", "-1", "-1"], "--noise -1 -1"),
    (["--noise", "0", "5"], "--noise 0 5"),
]


@pytest.mark.parametrize(("argv", "text"), BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_arguments_exit_non_zero_with_one_line_before_any_worker_starts(argv, text, tmp_path, capsys):
    out = tmp_path / "r"
    assert cli.main([*FAST, *argv, "--out", str(out)]) == cli.EXIT_ERROR
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("seamless-sim rollout: error: ") and text in err, err
    assert not out.exists()  # refused before the output folder was touched


def test_trait_ranges_are_checked_without_starting_workers(tmp_path):
    """The same bad range through the async mode: one line, no worker traceback (checked in the parent)."""
    proc = subprocess.run([sys.executable, "-m", "seamless_sim", "rollout", "--episodes", "1", "--quiet",
                           "--expressiveness", "2", "1", "--out", str(tmp_path / "r")],
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert proc.returncode == cli.EXIT_ERROR
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr


def test_a_held_folder_lock_refuses_a_second_run_in_one_line(tmp_path, capsys):
    out = tmp_path / "r"
    out.mkdir()
    with DirectoryLock(out, "rollout"):  # another rollout (this process, another open file) holds the folder
        assert cli.main([*FAST, "--episodes", "1", "--resume", "--out", str(out)]) == cli.EXIT_ERROR
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"another rollout is using this folder (pid {os.getpid()})" in err, err
    assert not (out / "run.json").exists()
    assert cli.main([*FAST, "--episodes", "1", "--out", str(out)]) == 0  # released: the folder is usable again
    assert json.loads((out / "summary.json").read_text())["episodes"] == 1


@pytest.mark.slow
def test_a_concurrent_resume_on_a_running_folder_refuses(tmp_path, capsys):
    out = tmp_path / "r"
    proc = _start(out, *FAST, "--episodes", "400")
    try:
        _wait_for_lines(out / "episodes.jsonl", 1, proc)
        assert cli.main([*FAST, "--episodes", "400", "--resume", "--out", str(out)]) == cli.EXIT_ERROR
        err = capsys.readouterr().err
        assert f"another rollout is using this folder (pid {proc.pid})" in err and err.count("\n") == 1, err
    finally:
        proc.kill()
        proc.communicate()


@pytest.mark.slow
def test_an_overwrite_killed_after_two_episodes_leaves_no_old_summary_or_table(tmp_path):
    out = tmp_path / "r"
    assert cli.main([*FAST, "--episodes", "2", "--seed", "100", "--out", str(out)]) == 0
    assert (out / "summary.json").is_file() and (out / "episodes.csv").is_file()
    proc = _start(out, *FAST, "--episodes", "400", "--overwrite")
    try:
        t0 = time.monotonic()
        while json.loads((out / "run.json").read_text())["settings"]["episodes"] != 400:  # the new run has begun
            assert proc.poll() is None and time.monotonic() - t0 < 300, proc.communicate()
            time.sleep(0.05)
        _wait_for_lines(out / "episodes.jsonl", 2, proc)
    finally:
        proc.kill()
        proc.communicate()
    assert not (out / "summary.json").exists() and not (out / "episodes.csv").exists()
    seeds = [json.loads(line)["seed"] for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert len(seeds) >= 2 and all(s < 100 for s in seeds)  # only the new run's episodes
    assert json.loads((out / "run.json").read_text())["settings"]["episodes"] == 400


@pytest.mark.slow
def test_ctrl_c_during_an_async_rollout_prints_one_line_not_worker_tracebacks(tmp_path):
    out = tmp_path / "r"
    proc = _start(out, "rollout", "--face-scores", "--mode", "async", "--workers", "2", "--quiet", "--episodes", "400")
    try:
        _wait_for_lines(out / "episodes.jsonl", 1, proc)
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: every process of the group gets it
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == cli.EXIT_INTERRUPTED, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith("seamless-sim rollout: interrupted:") and "--resume" in lines[0]
