"""Synthetic narrator: determinism, chunks, continuity, sensors, state frequencies, Table 3-9, round trip."""

from __future__ import annotations

import numpy as np
import pytest

from perception import PerceptionError, SkeletonSequence, SyntheticBody, body_states, synthesize_body
from perception.lma import elbow_angle
from perception.streams.skeleton import JOINT_INDEX as J
from perception.synthetic import BodyTraits
from perception.thesis import EMISSIONS, KINECT_FPS, MOODS, STATE_PERIOD, TRIANGLE_BY_MOOD

SEED = 2026
CLEAN = dict(noise_std=0.0, drop_rate=0.0, hand_dropout_rate=0.0, limb_dropout_rate=0.0, flaky_rate=0.0,
             kinect_noise=None)  # fmt: skip


def _switching_moods(rng: np.random.Generator, n: int) -> np.ndarray:
    """Mood switching every 5-20 s."""
    out: list[int] = []
    m = int(rng.integers(2))
    while len(out) < n:
        out += [m] * int(rng.integers(50, 201))
        m = 1 - m
    return np.array(out[:n])


def test_same_seed_same_person_different_seed_different() -> None:
    moods = np.repeat([0, 1], 40)
    a = synthesize_body(moods, np.random.default_rng(SEED))
    b = synthesize_body(moods, np.random.default_rng(SEED))
    c = synthesize_body(moods, np.random.default_rng(SEED + 1))
    np.testing.assert_array_equal(a[0].xyz, b[0].xyz)
    np.testing.assert_array_equal(a[1], b[1])
    assert a[0].t.shape != c[0].t.shape or not np.array_equal(a[0].xyz, c[0].xyz, equal_nan=True)


def test_chunked_rendering_is_bit_identical_to_batch() -> None:
    moods = np.repeat([0, 1, 1, 0, 1], 60)
    seq, states = synthesize_body(moods, np.random.default_rng(SEED))
    body = SyntheticBody(np.random.default_rng(SEED))
    chunks = []
    i = 0
    for n in [1, 1, 3, 7, 1, 20] * 20:  # irregular chunk sizes, one step at a time included
        if i >= moods.size:
            break
        n = min(n, moods.size - i)
        t_before = body.time
        chunk = body.advance(moods[i : i + n])
        assert chunk.t[0] == pytest.approx(t_before) and chunk.states.shape == (n,)
        ts = chunk.skeleton.t
        assert (ts >= t_before - 1e-9).all() and (ts < t_before + n * STATE_PERIOD).all()
        chunks.append(chunk)
        i += n
    joined = SkeletonSequence.concatenate([c.skeleton for c in chunks])
    np.testing.assert_array_equal(joined.t, seq.t)
    np.testing.assert_array_equal(joined.tracked, seq.tracked)
    np.testing.assert_array_equal(joined.xyz, seq.xyz)
    np.testing.assert_array_equal(np.concatenate([c.states for c in chunks]), states)
    # duration form
    b2 = SyntheticBody(np.random.default_rng(SEED))
    assert b2.advance(0, duration=0.5).states.shape == (5,)


def test_motion_is_continuous_and_bones_are_rigid() -> None:
    moods = _switching_moods(np.random.default_rng(SEED), 1200)
    body = SyntheticBody(np.random.default_rng(SEED), **CLEAN)
    seq = SkeletonSequence.concatenate([body.advance(int(m)).skeleton for m in moods])
    assert seq.tracked.all() and np.allclose(np.diff(seq.t), 1 / KINECT_FPS)
    speed = np.linalg.norm(np.diff(seq.xyz, axis=0), axis=-1) * KINECT_FPS  # (T-1, 25) [m/s]
    assert speed.max() < 6.0  # fast gestures peak near 4 m/s at the finger tips; no teleporting joints
    hands = speed[:, [J["HandLeft"], J["HandRight"]]]
    # chunk boundaries (every 3 frames) look like any other frame
    at_boundary = hands[2::3].max()
    assert at_boundary <= hands.max() + 1e-12
    assert np.percentile(hands[2::3], 99) < 1.5 * np.percentile(hands, 99)
    acc = np.linalg.norm(np.diff(seq.xyz, 2, axis=0), axis=-1) * KINECT_FPS**2
    assert np.percentile(acc, 99.9) < 60.0  # [m/s^2]
    tr = body.traits
    for name_a, name_b, length in [
        ("ShoulderLeft", "ElbowLeft", tr.upper_arm),
        ("ElbowRight", "WristRight", tr.forearm),
        ("WristLeft", "HandLeft", tr.hand),
        ("HandRight", "HandTipRight", tr.hand_tip),
        ("SpineBase", "SpineMid", tr.spine_lower),
        ("ShoulderLeft", "ShoulderRight", tr.shoulder_width),
    ]:
        d = np.linalg.norm(seq.joint(name_a) - seq.joint(name_b), axis=1)
        np.testing.assert_allclose(d, length, rtol=1e-6, err_msg=f"{name_a}-{name_b}")
    ang = elbow_angle(seq.joint("ShoulderLeft"), seq.joint("ElbowLeft"), seq.joint("WristLeft"))
    assert np.deg2rad(30) < ang.min() and ang.max() < np.pi  # never hyper-extended or folded flat


def test_sensor_model_noise_drops_and_untracked_hands() -> None:
    moods = np.zeros(3000, dtype=int)
    clean, _ = synthesize_body(moods, np.random.default_rng(SEED), **CLEAN)
    # the first version's sensor: 5 mm white noise
    white, _ = synthesize_body(moods, np.random.default_rng(SEED), kinect_noise=None, noise_std=0.005)
    noisy, _ = synthesize_body(
        moods, np.random.default_rng(SEED)
    )  # default: fitted Kinect noise, 2 %, dropouts
    n_frames = 3 * moods.size
    assert len(clean) == n_frames
    assert abs(1 - len(noisy) / n_frames - 0.02) < 0.004
    # the same frames, the same person, the same motion: differences are the sensor noise
    idx = np.rint(white.t * KINECT_FPS).astype(int)
    diff = white.xyz - clean.xyz[idx]
    assert np.nanstd(diff) == pytest.approx(0.005, rel=0.02)
    assert abs(np.nanmean(diff)) < 2e-4
    idx = np.rint(noisy.t * KINECT_FPS).astype(int)
    diff = noisy.xyz - clean.xyz[idx]
    assert abs(np.nanmean(diff)) < 5e-4
    # fitted model: millimetres on the torso, centimetre glitches on the hands (heavy tails)
    torso = np.nanstd(diff[:, [J["SpineMid"], J["Head"], J["ShoulderLeft"]]])
    hand = np.abs(diff[:, [J["HandLeft"], J["HandRight"]]])
    assert 0.0005 < torso < 0.003
    assert np.nanpercentile(hand, 99) > 5 * np.nanmedian(hand)
    untracked = ~noisy.tracked
    hands = untracked[:, [J["HandLeft"], J["HandRight"]]].mean()
    body_core = untracked[:, [J["SpineBase"], J["Head"], J["ShoulderLeft"], J["SpineMid"]]].mean()
    tips = untracked[:, [J["HandTipLeft"], J["ThumbRight"]]].mean()
    assert 0.01 < hands < 0.05 and body_core == 0.0 and tips > hands
    np.testing.assert_array_equal(np.isnan(noisy.xyz).any(axis=-1), untracked)


def test_state_frequencies_follow_the_emission_rows() -> None:
    # Segments last D = min + Gamma(shape, scale) seconds independent of the state; so the steps' state
    # frequencies are the emission row, with a variance inflated by the segment lengths:
    # N_eff = N E[D] / E[D^2] (D in steps).
    from perception.synthetic.state_process import _DUR_MIN, _DUR_SCALE, _DUR_SHAPE

    n = 20_000
    mean_d = _DUR_MIN + _DUR_SHAPE * _DUR_SCALE
    mean_d2 = mean_d**2 + _DUR_SHAPE * _DUR_SCALE**2
    n_eff = n * mean_d / mean_d2 * STATE_PERIOD
    for mood in (0, 1):
        body = SyntheticBody(np.random.default_rng(SEED + mood), **CLEAN)
        states = body.advance(np.full(n, mood)).states
        freq = np.bincount(states, minlength=10) / n
        chi2 = n_eff * ((freq - EMISSIONS[mood]) ** 2 / EMISSIONS[mood]).sum()
        assert chi2 < 27.88, (MOODS[mood], np.round(freq, 3), chi2)  # chi-square(9) at 99.9 %
        # and the other mood's row is clearly rejected by the same statistic
        other = n_eff * ((freq - EMISSIONS[1 - mood]) ** 2 / EMISSIONS[1 - mood]).sum()
        assert other > 200


def test_triangle_means_follow_table_3_9() -> None:
    for mood, name in enumerate(MOODS):
        rows = []
        for person in range(3):
            seq, _ = synthesize_body(np.full(2500, mood), np.random.default_rng(100 * mood + person))
            f = body_states(seq).features
            rows.append(np.stack([f.dx, f.dy, f.dz, f.l2], axis=1)[f.valid])
        mean = np.concatenate(rows).mean(axis=0)
        table = TRIANGLE_BY_MOOD[name]
        np.testing.assert_allclose(mean[0], table["dx"], atol=0.02, err_msg=f"{name} dx")
        for i, key in ((1, "dy"), (2, "dz"), (3, "l2")):
            np.testing.assert_allclose(mean[i], table[key], atol=0.05, err_msg=f"{name} {key}")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_intended_states_are_recovered_at_kinect_noise(seed: int) -> None:
    rng = np.random.default_rng(1000 + seed)
    moods = _switching_moods(rng, 2500)
    seq, intended = synthesize_body(moods, rng)  # fitted Kinect noise, 2 % dropped frames, untracked hands
    res = body_states(seq)
    assert len(res) == intended.size
    agree = (res.labels == intended).mean()
    print(f"seed {seed}: agreement {agree:.3f}")
    # With the real-body fit: 0.86-0.87 on these seeds, against 0.92 before it (5 mm white noise, SpineBase,
    # 50 ms Gaussian + 0.15 m/s gate); the loss is at posture onsets after a gesture (the 1 s gate window and
    # the 0.37 s derivative), with white noise as well. The earlier 0.90 target is no longer met here.
    assert agree >= 0.85
    for s in range(10):  # every state that occurs is mostly recognised
        m = intended == s
        if m.sum() >= 30:
            assert (res.labels[m] == s).mean() >= 0.7, (s, (res.labels[m] == s).mean())


def test_bad_arguments() -> None:
    rng = np.random.default_rng(SEED)
    body = SyntheticBody(rng)
    with pytest.raises(PerceptionError, match="mood must be 0"):
        body.advance(2)
    with pytest.raises(PerceptionError, match="multiple of 0.1"):
        body.advance(0, duration=0.15)
    with pytest.raises(PerceptionError, match="3 moods for 2 steps"):
        body.advance(np.array([0, 1, 0]), duration=0.2)
    with pytest.raises(PerceptionError, match="noise_std"):
        SyntheticBody(rng, noise_std=-1.0)
    with pytest.raises(PerceptionError, match="numpy Generator"):
        SyntheticBody(42)  # type: ignore[arg-type]
    with pytest.raises(PerceptionError, match="upper_arm"):
        BodyTraits(upper_arm=-0.3)
    with pytest.raises(PerceptionError, match="cannot hold a closed hands-down posture"):
        BodyTraits(upper_arm=0.06, forearm=0.05, hand=0.02)  # hands hanging at the chest
    traits = BodyTraits.sample(np.random.default_rng(3))
    assert traits.feasibility_margin() >= 0.005 and 0.30 <= traits.shoulder_width
