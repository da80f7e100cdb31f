"""experiments/exp1_gestures.py on Ray: every GA run's record equals the serial run's (wall times aside)."""

import json

import pytest

_TIMES = ("wall_s", "s_per_simulated_gesture", "dir")  # how long a run took, and where it was written


@pytest.mark.extras
def test_exp1_runs_on_ray_equal_serial(tmp_path, run_script):
    pytest.importorskip("ray")
    base = ["--seed", "3", "--runs", "1", "--population", "2", "--generations", "1", "--panel", "1",
            "--no-progress"]  # fmt: skip
    runs = {}
    for mode in ("serial", "ray"):
        extra = ["--workers", "2"] if mode == "ray" else []  # the script starts a 2-CPU cluster
        res = run_script("exp1_gestures", *base, "--mode", mode, *extra, "--out", tmp_path / mode,
                         "--work", tmp_path / f"work_{mode}")  # fmt: skip
        assert res.returncode in (0, 1), res.stderr  # 1: a tiny run misses the thesis' checks
        doc = json.loads((tmp_path / mode / "exp1.json").read_text())
        runs[mode] = {m: [{k: v for k, v in r.items() if k not in _TIMES} for r in rs]
                      for m, rs in doc["runs"].items()}  # fmt: skip
        assert doc["config"]["mode"] == mode
    assert runs["ray"] == runs["serial"]
    assert [len(runs["ray"][m]) for m in ("positive", "negative")] == [1, 1]
    assert (tmp_path / "work_ray" / "negative_run0" / "exp1_timing.json").is_file()  # written by its task
