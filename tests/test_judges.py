import numpy as np
import pytest

from perception.judges import FACE_GROUPS, JudgeModel, calibrate_judge, judge_knowledge, stratified_normal


def test_judge_simulation_matches_its_calibration():
    """Judges drawn one by one score what the calibration's expected-value formula says."""
    rng = np.random.default_rng(7)
    n_steps, n_clips = 50, 40
    moods = np.arange(n_clips) % 2
    # Evidence per step: a noisy signal of the mood, as the LLR of a face group / body state would be.
    llr = [rng.normal(0.8 * (1 - 2 * m), 1.0, n_steps) for m in moods]
    base = JudgeModel(np.zeros(4), np.zeros(10), glimpses=4)
    glimpses = np.stack([base.glimpse_llr(v, rng, 200) for v in llr])
    z = stratified_normal(rng, moods)
    targets = {"positive": {"human_mean": 60.0, "human_sd": 15.0}, "negative": {"human_mean": 45.0, "human_sd": 15.0}}
    judge, achieved = calibrate_judge(base, glimpses, moods, z, targets, n_judges=175)
    assert achieved["positive_mean"] == pytest.approx(60.0, abs=0.5)
    assert achieved["negative_mean"] == pytest.approx(45.0, abs=0.5)
    assert judge.bias > 0  # more "positive" answers than the evidence supports: the thesis' pattern
    # Simulate whole panels on the same clips: the mean share right matches the calibrated means.
    scores = np.array([[judge.score(v, int(m), rng, 175) for v, m in zip(llr, moods, strict=True)]
                       for _ in range(30)])  # fmt: skip
    assert scores[:, moods == 0].mean() == pytest.approx(60.0, abs=3.0)
    assert scores[:, moods == 1].mean() == pytest.approx(45.0, abs=3.0)
    # Without noise and bias, judges who see the same evidence are right far more often.
    sharp = JudgeModel(np.zeros(4), np.zeros(10), glimpses=4)
    right = np.mean([sharp.score(v, int(m), rng, 175) for v, m in zip(llr, moods, strict=True)])
    assert right > 80.0


def test_judge_knowledge_counts_add_one_log_likelihood_ratios():
    groups = np.array([0, 0, 1, 3])
    states = np.array([2, 2, -1, 5])
    face, body = judge_knowledge([(groups, states, 0), (np.array([1]), np.array([5]), 1)])
    assert face.shape == (len(FACE_GROUPS),) and body.shape == (10,)
    # positive: face counts 1 + (2, 1, 0, 1) over 8; negative: 1 + (0, 1, 0, 0) over 5
    np.testing.assert_allclose(face, np.log(np.array([3, 2, 1, 2]) / 8) - np.log(np.array([1, 2, 1, 1]) / 5))
    assert body[2] == pytest.approx(np.log(3 / 13) - np.log(1 / 11))
    assert body[5] == pytest.approx(np.log(2 / 13) - np.log(2 / 11))


def test_stratified_normal_gives_each_mood_the_same_quantiles():
    moods = np.array([0, 1, 0, 1, 0, 1])
    z = stratified_normal(np.random.default_rng(0), moods)
    np.testing.assert_allclose(np.sort(z[moods == 0]), np.sort(z[moods == 1]))
    assert abs(z[moods == 0].sum()) < 1e-12
