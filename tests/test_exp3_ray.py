"""experiments/exp3_game.py on Ray: the grid's per-episode results equal the serial run's."""

import json

import pytest


@pytest.mark.extras
def test_exp3_grid_on_ray_equals_serial(tmp_path, run_serial_and_ray):
    pytest.importorskip("ray")
    base = ["--seed", "7", "--episodes", "1", "--expressiveness", "0.6", "--noise", "0.02",
            "--control-episodes", "1", "--cnn-episodes", "0", "--quiet"]  # fmt: skip
    cells = {}
    for mode, out in run_serial_and_ray("exp3_game", tmp_path, *base).items():
        doc = json.loads((out / "exp3_game.json").read_text())
        cells[mode] = {c["name"]: c["per_episode"] for c in doc["results"]["cells"]}
    assert cells["ray"] == cells["serial"] and len(cells["ray"]) == 5
