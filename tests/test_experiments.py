"""Smoke tests of the experiment scripts: tiny sizes, outputs exist and are sane (not the science)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]


_TINY_SYNTHETIC = [
    "--part", "synthetic", "--seed", "3", "--replicates", "2", "--positive-clips", "3", "--negative-clips", "3",
    "--clip-seconds", "8", "--judges", "40", "--calibration-clips", "12",
    "--noise-levels", "0", "0.005", "0.06", "--drop-levels", "0.02", "0.4",
]  # fmt: skip


@pytest.fixture(scope="module")
def synthetic_run(tmp_path_factory, run_script):
    out = tmp_path_factory.mktemp("exp2")
    proc = run_script("exp2_mood", *_TINY_SYNTHETIC, "--out", out)
    assert proc.returncode == 0, proc.stderr
    return run_script, out, json.loads((out / "synthetic.json").read_text())


def test_exp2_synthetic_writes_json_and_plots(synthetic_run):
    _, out, doc = synthetic_run
    res = doc["results"]
    assert "| positive | thesis-calibrated |" in (out / "synthetic_tables.md").read_text()
    for name in ("synthetic_pairs.png", "synthetic_sweeps.png"):
        assert (out / name).stat().st_size > 10_000
        assert name in res["plots"]
    assert doc["config"]["args"]["seed"] == 3 and "--part synthetic" in doc["config"]["command"]
    n_clips = 2 * (3 + 3)
    assert len(res["per_clip"]["mood"]) == n_clips and sum(res["per_clip"]["mood"]) == 2 * 3
    for ch in ("both", "body_only", "face_only", "fusion"):
        xs = np.array(res["per_clip"]["x"][ch])
        assert xs.shape == (n_clips,) and np.all((xs >= 0) & (xs <= 100))
        steps = res["confusion"]["steps"][ch]
        assert np.sum(steps["counts"]) >= n_clips * 60  # ~80 decoded steps per 8 s clip
        assert np.allclose(np.sum(steps["row_normalised"], axis=1), 1.0)
        assert np.sum(res["confusion"]["clips_majority"][ch]["counts"]) == n_clips
        # accuracy per mood is the mean of the per-clip scores of that mood
        moods = np.array(res["per_clip"]["mood"])
        assert res["accuracy"][ch]["positive"]["viterbi"]["mean"] == pytest.approx(xs[moods == 0].mean())
    for name in ("thesis_calibrated", "attentive"):
        ys = np.array(res["per_clip"]["y"][name])
        assert np.all((ys >= 0) & (ys <= 100))
        assert np.allclose(ys * 40 / 100, np.round(ys * 40 / 100))  # a share of 40 judges
        for mood in ("positive", "negative"):
            r = res["replicates"][name][mood]
            assert len(r["t"]) == 2 and all(p is None or 0 <= p <= 1 for p in r["p"])
    cal = res["judge_calibration"]
    assert cal["positive_mean"] == pytest.approx(cal["target_positive_mean"], abs=0.5)
    assert cal["negative_mean"] == pytest.approx(cal["target_negative_mean"], abs=0.5)
    assert res["thesis"]["positive"]["repairs"] == [{"clip": 4, "field": "y", "value": "41.714"}]


def test_exp2_synthetic_sweeps_share_the_narrators(synthetic_run):
    """The sweeps re-render the same narrators: at the default sensor setting they give the main result."""
    _, _, doc = synthetic_run
    res = doc["results"]
    assert res["behaviour_identical_across_sensor_settings"] is True
    x = res["per_clip"]["x"]
    moods = np.array(res["per_clip"]["mood"])
    for key, default_index in (("noise_std", 0), ("drop_rate", 0)):  # extra white noise: default 0
        sw = res["sweeps"][key]
        assert sw["levels"][default_index] == sw["default"]
        for ch in ("both", "body_only", "face_only", "fusion"):
            for m, mood in enumerate(("positive", "negative")):
                got = sw["channels"][ch][mood]["mean"][default_index]
                assert got == pytest.approx(np.mean(np.array(x[ch])[moods == m]))
        face = sw["channels"]["face_only"]["positive"]["mean"]
        assert max(face) == min(face)  # the face-only model never sees the skeleton


def test_exp2_synthetic_narrators_are_the_default_population(synthetic_run):
    """Narrators' expressiveness is SyntheticPerson's own default draw (uniform 0.4..1 since dfdde1a)."""
    from perception.synthetic.person import DEFAULT_EXPRESSIVENESS

    _, _, doc = synthetic_run
    res = doc["results"]
    assert res["protocol"]["narrator_expressiveness_uniform"] == list(DEFAULT_EXPRESSIVENESS)
    e = np.array(res["per_clip"]["expressiveness"])
    lo, hi = DEFAULT_EXPRESSIVENESS
    assert np.all((e >= lo) & (e <= hi)) and e.std() > 0.05  # 12 clips: a Beta(2.5, 2) draw falls below 0.4


def test_exp2_synthetic_fusion_row_is_the_fusion_model(synthetic_run):
    """The fusion channel scores clip 0 exactly as MoodEstimator(model="fusion") decodes it."""
    from perception.estimator import MoodEstimator
    from perception.face import FaceClassifier
    from perception.judges import record_clip
    from perception.states import body_states

    _, out, doc = synthetic_run
    res = doc["results"]
    assert "fusion" in res["protocol"]["channels"] and "positive" in res["pooled_fusion"]["thesis_calibrated"]
    x = np.array(res["per_clip"]["x"]["fusion"])
    assert not np.array_equal(x, np.array(res["per_clip"]["x"]["both"]))  # another model, other scores
    assert "| model, fusion, both |" in (out / "synthetic_tables.md").read_text()
    # clip 0 (positive) again, from the script's seed tree (root seed 3 -> calibration, clips, judges)
    _, s_clips, _ = np.random.SeedSequence(3).spawn(3)
    rec, _ = record_clip(s_clips.spawn(len(x))[0], 0, 80, 0.005, 0.02, images=True)
    faces = FaceClassifier.load("synthetic", num_threads=1).classify(rec.faces)
    fusion = MoodEstimator(model="fusion")
    est = fusion.estimate(states=body_states(rec.skeleton), faces=faces)
    assert res["fusion_parameters"]["body_weight"] == fusion.hmm.body_weight
    assert res["fusion_parameters"]["face_weight"] == fusion.hmm.face_weight
    assert 100.0 * np.mean(est.path == 0) == pytest.approx(x[0])


def test_exp2_synthetic_is_deterministic(synthetic_run, tmp_path):
    run_script, _, doc = synthetic_run
    assert run_script("exp2_mood", *_TINY_SYNTHETIC, "--out", tmp_path).returncode == 0
    again = json.loads((tmp_path / "synthetic.json").read_text())["results"]
    first = dict(doc["results"])
    for d in (first, again):
        d.pop("seconds")
        d.pop("task_map")  # its timings
    assert again == first


def test_exp2_synthetic_bad_arguments_fail_in_one_line(tmp_path, run_script):
    proc = run_script("exp2_mood", "--part", "synthetic", "--clip-seconds", "5.05", "--out", tmp_path)
    assert proc.returncode == 2
    err = proc.stderr.strip()
    assert err.startswith("exp2_mood.py: error: ValueError") and "--clip-seconds" in err and "\n" not in err
    proc = run_script("exp2_mood", "--part", "synthetic", "--noise-levels", "0.5", "--out", tmp_path)
    assert proc.returncode == 2
    assert "--noise-levels" in proc.stderr


def test_exp3_game_writes_json_and_plot(tmp_path, run_script):
    argv = ["--seed", "5", "--episodes", "2", "--expressiveness", "0.8", "--noise", "0.03",
            "--control-episodes", "1", "--cnn-episodes", "0", "--mode", "serial", "--quiet", "--out", str(tmp_path)]  # fmt: skip
    proc = run_script("exp3_game", *argv)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "exp3_game.png").stat().st_size > 10_000
    assert "| `control,no_preference` | yes | FER scores | 1 |" in (tmp_path / "exp3_tables.md").read_text()
    doc = json.loads((tmp_path / "exp3_game.json").read_text())
    cells = {c["name"]: c for c in doc["results"]["cells"]}
    assert set(cells) == {
        "expressiveness=0.8,both",
        "expressiveness=0.8,face_only",
        "noise=0.03,both",
        "default,face_only",
        "control,no_preference",
    }
    for c in cells.values():
        assert c["episodes"] == len(c["per_episode"]) and c["seeds"][0] == 5
        lo, hi = c["success_ci95"]
        assert 0 <= lo <= c["success_rate"] <= hi <= 1
        assert c["success_rate"] == pytest.approx(np.mean([e["success"] for e in c["per_episode"]]))
        assert not c["face_images"]
        d = c["decision_time"]
        released = [e["decision_time_s"] for e in c["per_episode"] if e["decision_time_s"] is not None]
        assert d["n"] == len(released)
    assert cells["expressiveness=0.8,face_only"]["use_body"] is False
    assert all(e["expressiveness"] == 0.8 for e in cells["expressiveness=0.8,both"]["per_episode"])
    assert all(e["noise_std"] == 0.03 for e in cells["noise=0.03,both"]["per_episode"])
    assert cells["control,no_preference"]["person_ranges"]["preference"] == [0.0, 0.0]
    # the same seed gives the same person's preference in every cell
    boxes = {c["per_episode"][0]["preferred_box"] for c in cells.values()}
    assert len(boxes) == 1


def test_exp3_game_rejects_bad_levels(tmp_path, run_script):
    assert run_script("exp3_game", "--expressiveness", "1.5", "--out", tmp_path).returncode == 2


def test_source_state_names_the_commit_or_says_there_is_no_checkout(tmp_path, monkeypatch):
    from seamless_sim.provenance import REPO, relative_to_repo, source_state

    state = source_state()
    if (REPO / ".git").exists():
        assert len(state["commit"]) == 40 and isinstance(state["modified"], list)
    monkeypatch.setenv("SEAMLESS_SOURCE_COMMIT", "abc123")
    assert source_state(repo=tmp_path) == {"commit": "abc123", "modified": None, "checkout": False}
    assert relative_to_repo(REPO / "experiments" / "x.json") == "experiments/x.json"
    assert relative_to_repo(tmp_path / "y.json") == str((tmp_path / "y.json").resolve())
