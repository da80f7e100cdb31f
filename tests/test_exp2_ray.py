"""experiments/exp2_mood.py --part synthetic on Ray: the results equal the serial run's (timings aside)."""

import json

import pytest


@pytest.mark.extras
def test_exp2_synthetic_on_ray_equals_serial(tmp_path, run_serial_and_ray):
    pytest.importorskip("ray")
    base = ["--part", "synthetic", "--seed", "5", "--replicates", "2", "--positive-clips", "2",
            "--negative-clips", "2", "--clip-seconds", "3", "--judges", "5", "--calibration-clips", "4",
            "--noise-levels", "0", "0.02", "--drop-levels", "0.1"]  # fmt: skip
    docs = {}
    for mode, out in run_serial_and_ray("exp2_mood", tmp_path, *base).items():
        docs[mode] = json.loads((out / "synthetic.json").read_text())["results"]
        docs[mode].pop("seconds")
        assert docs[mode].pop("task_map")["mode"] == mode
        assert (out / "synthetic_pairs.png").is_file()  # with the first clips' timelines
    assert docs["ray"] == docs["serial"]
    assert docs["ray"]["per_clip"]["mood"] == [0, 0, 1, 1, 0, 0, 1, 1]  # clip order: replicate by replicate
