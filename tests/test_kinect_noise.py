"""Kinect noise model: chunking, the white special case, AR(1) jitter and glitch-episode statistics, validation."""

from __future__ import annotations

import numpy as np
import pytest

from perception import PerceptionError
from perception.synthetic.kinect_noise import JOINT_GROUPS, GroupNoise, KinectNoise, KinectNoiseProcess
from perception.thesis import KINECT_JOINTS

SEED = 12


def test_chunks_give_the_same_errors_as_one_call() -> None:
    a = KinectNoiseProcess(KinectNoise.fitted(), np.random.default_rng(SEED))
    b = KinectNoiseProcess(KinectNoise.fitted(), np.random.default_rng(SEED))
    whole = a.sample(90)
    parts = np.concatenate([b.sample(3) for _ in range(20)] + [b.sample(30)])
    np.testing.assert_array_equal(whole, parts)


def test_white_and_ar1_jitter_have_their_sd_and_correlation() -> None:
    white = KinectNoiseProcess(KinectNoise.white(0.005), np.random.default_rng(SEED)).sample(4000)
    assert white.std() == pytest.approx(0.005, rel=0.02)
    assert abs(np.corrcoef(white[1:, 0, 0], white[:-1, 0, 0])[0, 1]) < 0.05
    ar = KinectNoise({g: GroupNoise(sigma=0.002, rho=0.8) for g in JOINT_GROUPS})
    e = KinectNoiseProcess(ar, np.random.default_rng(SEED)).sample(20000)
    assert e.std() == pytest.approx(0.002, rel=0.05)
    lag1 = np.mean([np.corrcoef(e[1:, j, c], e[:-1, j, c])[0, 1] for j in range(25) for c in range(3)])
    assert lag1 == pytest.approx(0.8, abs=0.02)


def test_glitch_episodes_have_their_share_and_size() -> None:
    rate, length, gsig = 0.02, 8.0, 0.03
    p = GroupNoise(sigma=0.0, glitch_rate=rate, glitch_frames=length, glitch_sigma=gsig, redraw=1.0)
    e = KinectNoiseProcess(KinectNoise({g: p for g in JOINT_GROUPS}), np.random.default_rng(SEED)).sample(20000)
    on = np.abs(e).sum(axis=-1) > 0
    # two-state chain: in an episode with probability rate * L / (1 + rate * L)
    assert on.mean() == pytest.approx(rate * length / (1 + rate * length), rel=0.08)
    assert e[on].std() == pytest.approx(gsig, rel=0.05)


def test_fitted_model_is_heavier_on_the_hands_than_on_the_torso() -> None:
    e = KinectNoiseProcess(KinectNoise.fitted(), np.random.default_rng(SEED)).sample(6000)
    speed = np.linalg.norm(np.diff(e, axis=0), axis=-1) * 30.0
    j = {n: i for i, n in enumerate(KINECT_JOINTS)}
    torso = speed[:, [j["SpineMid"], j["Head"]]]
    hands = speed[:, [j["HandLeft"], j["HandRight"]]]
    assert np.median(hands) > 5 * np.median(torso)
    assert np.percentile(hands, 90) > 3 * np.median(hands)  # heavy tail: glitches


def test_bad_parameters_are_named() -> None:
    with pytest.raises(PerceptionError, match="GroupNoise.rho"):
        GroupNoise(sigma=0.001, rho=1.0)
    with pytest.raises(PerceptionError, match=r"missing \['wrists'\]"):
        KinectNoise({g: GroupNoise(sigma=0.001) for g in JOINT_GROUPS if g != "wrists"})
    assert set(KinectNoise.fitted().scaled(2.0).groups) == set(JOINT_GROUPS)
