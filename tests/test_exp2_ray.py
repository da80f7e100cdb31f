"""experiments/exp2_mood.py --part synthetic on Ray: the results equal the serial run's (timings aside)."""

import json

import pytest


@pytest.mark.extras
def test_exp2_synthetic_on_ray_equals_serial(tmp_path, run_script):
    pytest.importorskip("ray")
    base = ["--part", "synthetic", "--seed", "5", "--replicates", "2", "--positive-clips", "2",
            "--negative-clips", "2", "--clip-seconds", "3", "--judges", "5", "--calibration-clips", "4",
            "--noise-levels", "0", "0.02", "--drop-levels", "0.1"]  # fmt: skip
    docs = {}
    for mode in ("serial", "ray"):
        extra = ["--workers", "2"] if mode == "ray" else []  # the script starts a 2-CPU cluster
        res = run_script("exp2_mood", *base, "--mode", mode, *extra, "--out", tmp_path / mode)
        assert res.returncode == 0, res.stderr
        docs[mode] = json.loads((tmp_path / mode / "synthetic.json").read_text())["results"]
        docs[mode].pop("seconds")
        assert docs[mode].pop("task_map")["mode"] == mode
        assert (tmp_path / mode / "synthetic_pairs.png").is_file()  # with the first clips' timelines
    assert docs["ray"] == docs["serial"]
    assert docs["ray"]["per_clip"]["mood"] == [0, 0, 1, 1, 0, 0, 1, 1]  # clip order: replicate by replicate
