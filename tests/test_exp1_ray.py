"""experiments/exp1_gestures.py on Ray: every GA run's record equals the serial run's (wall times aside)."""

import json

import pytest

_TIMES = ("wall_s", "s_per_simulated_gesture", "dir")  # how long a run took, and where it was written


@pytest.mark.extras
def test_exp1_runs_on_ray_equal_serial(tmp_path, run_serial_and_ray):
    pytest.importorskip("ray")
    base = ["--seed", "3", "--runs", "1", "--population", "2", "--generations", "1", "--panel", "1",
            "--no-progress"]  # fmt: skip
    def work(mode: str) -> list:
        return ["--work", tmp_path / f"work_{mode}"]

    # Exit code 1: a run this tiny misses the thesis' checks.
    dirs = run_serial_and_ray("exp1_gestures", tmp_path, *base, per_mode=work, ok=(0, 1))
    runs = {}
    for mode, out in dirs.items():
        doc = json.loads((out / "exp1.json").read_text())
        runs[mode] = {m: [{k: v for k, v in r.items() if k not in _TIMES} for r in rs]
                      for m, rs in doc["runs"].items()}  # fmt: skip
        assert doc["config"]["mode"] == mode
    assert runs["ray"] == runs["serial"]
    assert [len(runs["ray"][m]) for m in ("positive", "negative")] == [1, 1]
    assert (tmp_path / "work_ray" / "negative_run0" / "exp1_timing.json").is_file()  # written by its task
