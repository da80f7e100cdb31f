"""experiments/game_real_persons.py without the data: redraw and tabulate the committed results; bad input."""

from __future__ import annotations

import shutil
from pathlib import Path

RESULTS = Path(__file__).resolve().parents[1] / "experiments" / "results" / "game_real_persons"


def test_plot_only_redraws_the_committed_results(run_script, tmp_path):
    shutil.copy(RESULTS / "game_real_persons.json", tmp_path / "game_real_persons.json")
    res = run_script("game_real_persons", "--plot-only", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "game_real_persons.png").stat().st_size > 10_000
    rows = {line.split("|")[1].strip(): line for line in res.stdout.splitlines() if line.startswith("| ")}
    assert "| 100 | 0.790 [0.70, 0.86] |" in rows["real_body"]  # 79 of 100 games, Wilson interval
    assert "| 100 | 0.980 [0.93, 0.99] |" in rows["synthetic_body"]


def test_the_data_folders_are_required_for_a_run(run_script, tmp_path):
    res = run_script("game_real_persons", "--episodes", "1", "--out", str(tmp_path))
    assert res.returncode == 2 and "--bandai and --fer" in res.stderr
    assert run_script("game_real_persons", "--plot-only", "--out", str(tmp_path / "none")).returncode == 2
