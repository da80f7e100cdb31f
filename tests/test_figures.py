"""Result figures redrawn from their committed JSON (``--plot-only``), with the intervals they show."""

import json
import shutil

import numpy as np
import pytest

from envs.rollout import wilson_interval
from seamless_sim import assets
from seamless_sim.errors import InvalidInputError
from seamless_sim.stats import t_interval

RESULTS = assets.REPO_ROOT / "experiments" / "results"


def test_rl_vs_thesis_plot_only_redraws_from_json(tmp_path, run_script):
    shutil.copy(RESULTS / "rl_vs_thesis" / "rl_vs_thesis.json", tmp_path)
    res = run_script("rl_vs_thesis", "--plot-only", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "rl_vs_thesis.png").stat().st_size > 10_000
    # The table is a pure function of the committed results: the same as the committed one.
    assert (tmp_path / "rl_vs_thesis.md").read_text() == (RESULTS / "rl_vs_thesis" / "rl_vs_thesis.md").read_text()
    assert run_script("rl_vs_thesis", "--plot-only", "--out", str(tmp_path / "none")).returncode == 2


def test_bench_game_plot_only_redraws_from_json(tmp_path, run_script):
    shutil.copy(RESULTS / "bench_game" / "bench_game.json", tmp_path)
    res = run_script("bench_game", "--plot-only", "--out", str(tmp_path / "bench_game.json"))
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "bench_game.png").stat().st_size > 10_000


def test_t_interval_by_hand():
    # The per-person intervals of the mood figure: Student t over the persons.
    half = 4.302652729911275 * 0.1 / np.sqrt(3)  # t(0.975, 2) * sd / sqrt(n)
    np.testing.assert_allclose(t_interval([0.8, 0.9, 1.0]), [0.9 - half, 0.9 + half], rtol=1e-9)
    np.testing.assert_allclose(t_interval([0.5, 0.5, 0.5]), [0.5, 0.5], atol=1e-12)  # no spread, no interval
    assert np.isnan(t_interval([0.7])).all()  # one person: no interval
    half90 = 2.919985580355516 * 0.1 / np.sqrt(3)  # t(0.95, 2)
    np.testing.assert_allclose(t_interval([0.8, 0.9, 1.0], level=0.9), [0.9 - half90, 0.9 + half90], rtol=1e-9)
    with pytest.raises(InvalidInputError):
        t_interval([])
    with pytest.raises(InvalidInputError):
        t_interval([0.1, float("nan")])
    # ... and Wilson over the clips.
    np.testing.assert_allclose(wilson_interval(8, 10), [0.4901625, 0.9433178], atol=1e-6)


@pytest.mark.slow
def test_mood_accuracy_plot_only_recomputes_only_the_example(tmp_path, run_script):
    doc = json.loads((RESULTS / "mood" / "mood_accuracy.json").read_text())
    (tmp_path / "mood_accuracy.json").write_text(json.dumps(doc))
    res = run_script("mood_accuracy", "--plot-only", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "mood_accuracy.png").stat().st_size > 20_000
    assert json.loads((tmp_path / "mood_accuracy.json").read_text()) == doc  # the results are not rewritten
