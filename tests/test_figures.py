"""Result figures redrawn from their committed JSON (``--plot-only``), with the intervals they show."""

import importlib.util
import json
import shutil

import numpy as np
import pytest

from seamless_sim import assets

RESULTS = assets.REPO_ROOT / "experiments" / "results"


def _script(name):
    spec = importlib.util.spec_from_file_location(name, assets.REPO_ROOT / "experiments" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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


def test_bench_game_spread_is_min_and_max_over_rounds():
    bench = _script("bench_game")
    rounds = [{"single_cnn": {"env_steps_per_s": v}} for v in (30.0, 35.0, 31.0)]
    assert bench._spread(rounds, lambda r: [r["single_cnn"]["env_steps_per_s"]]) == (30.0, 35.0)
    assert bench._spread(rounds, lambda r: [r["missing"]]) is None and bench._spread(None, len) is None


def test_mood_accuracy_intervals_by_hand():
    mood = _script("mood_accuracy")
    results = {
        "summary": {"m": {}},
        "per_person": {"m": {"filtered": [0.8, 0.9, 1.0], "viterbi": [0.5, 0.5, 0.5]}},
        "per_clip_viterbi_majority": {"m": [1] * 8 + [0] * 2},
    }
    ci = mood.intervals(results)["m"]
    half = 4.302652729911275 * 0.1 / np.sqrt(3)  # t(0.975, 2) * sd / sqrt(n)
    np.testing.assert_allclose(ci["switching_filtered"], [0.9 - half, 0.9 + half], rtol=1e-9)
    np.testing.assert_allclose(ci["switching_viterbi"], [0.5, 0.5], atol=1e-12)  # no spread, no interval
    np.testing.assert_allclose(ci["clips_viterbi_majority"], [0.4901625, 0.9433178], atol=1e-6)  # Wilson 8/10


@pytest.mark.slow
def test_mood_accuracy_plot_only_recomputes_only_the_example(tmp_path, run_script):
    doc = json.loads((RESULTS / "mood" / "mood_accuracy.json").read_text())
    (tmp_path / "mood_accuracy.json").write_text(json.dumps(doc))
    res = run_script("mood_accuracy", "--plot-only", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "mood_accuracy.png").stat().st_size > 20_000
    assert json.loads((tmp_path / "mood_accuracy.json").read_text()) == doc  # the results are not rewritten
