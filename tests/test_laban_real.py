"""experiments/laban_real.py end to end on the committed real fixture (run as a script, never imported)."""

from __future__ import annotations

import json
from pathlib import Path

DATA = Path(__file__).parent / "data" / "kinect_csv"  # holds Ges01_wavehand.csv (LabanotationSuite, MIT)


def test_truth_then_gate_on_the_fixture(tmp_path: Path, run_script) -> None:
    out = tmp_path / "out"
    res = run_script("laban_real", "--data", DATA, "--out", out, "--truth-only")
    assert res.returncode == 0, res.stderr
    truth = json.loads((out / "laban_truth.json").read_text())
    (f,) = truth["files"]
    assert f["name"] == "Ges01_wavehand" and f["frames"] == 154
    # The wave: the right wrist moves for ~4 s, the left hangs still; no second with both wrists still.
    assert f["still_second_starts"] == [] and len(f["moving_second_starts"]) > 30
    assert len(f["still_wrist_second_starts"]["left"]) > 30 and f["still_wrist_second_starts"]["right"] == []
    assert not (out / "laban_real.json").exists()

    res = run_script("laban_real", "--data", DATA, "--out", out)
    assert res.returncode == 0, res.stderr
    doc = json.loads((out / "laban_real.json").read_text())
    g = doc["files"][0]["gate"]
    assert len(g["letters"]) == f["steps"] and set(g["letters"]) <= set("ABCDEFGHIJ-")
    s = doc["summary"]["laban"]
    assert s["moving"]["0.25"]["seconds"] == len(f["moving_second_starts"])
    assert 0.0 <= s["moving"]["0.25"]["mean_mobile_share"] <= 1.0
    assert doc["config"]["command"].startswith("experiments/laban_real.py")
    for name in ("laban_truth.png", "laban_gate.png", "laban_sweep.png", "laban_real.md"):
        assert (out / name).stat().st_size > 0


def test_missing_data_fails_in_one_line(tmp_path: Path, run_script) -> None:
    res = run_script("laban_real", "--data", tmp_path, "--out", tmp_path / "out")
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0 and "laban_real.py: error: FileNotFoundError" in res.stderr
