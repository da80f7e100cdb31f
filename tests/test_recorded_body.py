"""Recorded-body playback: the right valence's clip, cuts at the right step, placement, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from perception.errors import MalformedInputError, PerceptionError
from perception.streams.skeleton import SkeletonSequence
from perception.synthetic import BodyTraits, SyntheticBody
from perception.synthetic.recorded_body import NO_STATE, RecordedBody, RecordedBodyBank
from perception.thesis import KINECT_JOINTS

HAND = KINECT_JOINTS.index("HandLeft")
BASE = KINECT_JOINTS.index("SpineBase")
AT_ORIGIN = BodyTraits(position=(0.0, 0.0, 0.0), yaw=0.0)
QUIET = {"noise_std": 0.0, "drop_rate": 0.0, "hand_dropout_rate": 0.0, "limb_dropout_rate": 0.0,
         "flaky_rate": 0.0, "kinect_noise": None}  # fmt: skip


def marked_clip(code: int, n: int, fps: float = 30.0) -> SkeletonSequence:
    """A clip whose HandLeft x is ``code + frame / 1000`` (SpineBase at the origin, every joint tracked)."""
    xyz = np.zeros((n, 25, 3))
    xyz[:, HAND, 0] = code + np.arange(n) / 1000.0
    return SkeletonSequence(np.arange(n) / fps, xyz, np.ones((n, 25), dtype=bool))


def decode(seq: SkeletonSequence) -> tuple[np.ndarray, np.ndarray]:
    """(clip code, clip frame) of each output frame."""
    x = np.asarray(seq.xyz)[:, HAND, 0]
    code = np.floor(x + 1e-9).astype(int)
    return code, np.round((x - code) * 1000).astype(int)


def bank() -> RecordedBodyBank:
    # Codes 1, 2 positive (clips of 40 and 25 frames); 5, 6 negative (30 and 50 frames).
    clips = [
        (marked_clip(1, 40), 0),
        (marked_clip(2, 25), 0),
        (marked_clip(5, 30), 1),
        (marked_clip(6, 50), 1),
    ]
    return RecordedBodyBank(clips, ["p1", "p2", "n5", "n6"], source="hand-built")


def test_frames_come_from_the_valence_clip_and_cut_at_the_switch() -> None:
    moods = np.array([0] * 7 + [1] * 20 + [0] * 5)  # switches at steps 7 and 27
    body = RecordedBody(bank(), np.random.default_rng(3), AT_ORIGIN, **QUIET)
    chunk = body.advance(moods)
    code, frame = decode(chunk.skeleton)
    assert len(chunk.skeleton) == 3 * moods.size
    frame_mood = np.repeat(moods, 3)
    assert np.isin(code[frame_mood == 0], (1, 2)).all()
    assert np.isin(code[frame_mood == 1], (5, 6)).all()
    # The pieces: a new piece (a clip change or a jump in clip frames) only at a switch or where a clip ended.
    new = np.flatnonzero((np.diff(code) != 0) | (np.diff(frame) != 1)) + 1
    lengths = {1: 40, 2: 25, 5: 30, 6: 50}
    for k in new:
        at_switch = k in (21, 81)
        clip_ended = frame[k - 1] == lengths[code[k - 1]] - 1
        assert at_switch or (clip_ended and frame[k] == 0), (k, code[k - 1], frame[k - 1], code[k], frame[k])
    assert {21, 81} <= set(
        new.tolist()
    )  # the other valence starts exactly at the switched step's first frame
    assert (chunk.states == NO_STATE).all() and np.array_equal(chunk.moods, moods)
    assert [k for k, _, _ in body.log] == [0, *new.tolist()]


def test_a_long_mood_loops_through_clips_from_their_start() -> None:
    body = RecordedBody(bank(), np.random.default_rng(0), AT_ORIGIN, **QUIET)
    code, frame = decode(body.advance(np.ones(100, dtype=int)).skeleton)  # 300 frames > any clip
    assert np.isin(code, (5, 6)).all()
    starts = np.flatnonzero((np.diff(code) != 0) | (np.diff(frame) != 1)) + 1
    assert starts.size >= 4 and (frame[starts] == 0).all()


def test_deterministic_under_a_seed_and_the_same_however_chunked() -> None:
    moods = np.array([1] * 13 + [0] * 31 + [1] * 9)
    kw = {"drop_rate": 0.1, "noise_std": 0.01}

    def whole(seed: int) -> SkeletonSequence:
        return RecordedBody(bank(), np.random.default_rng(seed), **kw).advance(moods).skeleton

    a, b = whole(11), whole(11)
    assert (
        np.array_equal(a.t, b.t)
        and np.array_equal(a.xyz, b.xyz, equal_nan=True)
        and np.array_equal(a.tracked, b.tracked)
    )
    assert not np.array_equal(a.xyz, whole(12).xyz, equal_nan=True)  # another seed, another playback
    stepwise = RecordedBody(bank(), np.random.default_rng(11), **kw)
    parts = [stepwise.advance(moods[i : i + 4]).skeleton for i in range(0, moods.size, 4)]
    c = SkeletonSequence.concatenate(parts)
    assert (
        np.array_equal(a.t, c.t)
        and np.array_equal(a.xyz, c.xyz, equal_nan=True)
        and np.array_equal(a.tracked, c.tracked)
    )


def test_placed_like_the_synthetic_body() -> None:
    traits = BodyTraits.sample(np.random.default_rng(5))
    rec = RecordedBody(bank(), np.random.default_rng(1), traits, **QUIET).advance(np.zeros(30, dtype=int))
    syn = SyntheticBody(np.random.default_rng(1), traits, drop_rate=0.0, kinect_noise=None).advance(
        np.zeros(30, dtype=int)
    )
    assert np.allclose(np.asarray(rec.skeleton.xyz)[:, BASE], traits.position, atol=1e-12)
    assert np.allclose(np.asarray(syn.skeleton.xyz)[:, BASE].mean(0), traits.position, atol=0.02)
    assert np.allclose(rec.skeleton.t, syn.skeleton.t) and np.allclose(rec.t, syn.t)
    # Yaw: a point 1 m to the clip's right lands at (cos yaw, 0, sin yaw) from the place (the synthetic turn).
    yawed = BodyTraits(position=(0.1, -0.2, 2.0), yaw=0.3)
    xyz = np.zeros((4, 25, 3))
    xyz[:, HAND] = [1.0, 0.0, 0.0]
    one = RecordedBodyBank([(SkeletonSequence(np.arange(4) / 30, xyz, np.ones((4, 25), bool)), 0),
                            (marked_clip(5, 4), 1)])  # fmt: skip
    out = RecordedBody(one, np.random.default_rng(0), yawed, **QUIET).advance([0]).skeleton
    expect = np.array([0.1, -0.2, 2.0]) + [np.cos(0.3), 0.0, np.sin(0.3)]
    assert np.allclose(np.asarray(out.xyz)[:, HAND], expect)


def test_clips_are_resampled_to_30_hz() -> None:
    b = RecordedBodyBank([(marked_clip(1, 61, fps=60.0), 0), (marked_clip(5, 30), 1)])
    assert b.n_frames(0) == 31
    xyz, _ = b.frames(0, 0, 31)
    assert np.allclose(xyz[:, HAND, 0] - xyz[0, HAND, 0], np.arange(31) * 0.002)


def test_bad_input_is_refused() -> None:
    with pytest.raises(MalformedInputError, match="valence"):
        RecordedBodyBank([(marked_clip(1, 5), 0), (marked_clip(2, 5), 2)])
    with pytest.raises(MalformedInputError, match="no clip of valence 1"):
        RecordedBodyBank([(marked_clip(1, 5), 0)])
    with pytest.raises(MalformedInputError, match="2 frames"):
        RecordedBodyBank([(marked_clip(1, 1), 0), (marked_clip(2, 5), 1)])
    body = RecordedBody(bank(), np.random.default_rng(0))
    with pytest.raises(PerceptionError, match="mood"):
        body.advance([0, 2])
    with pytest.raises(PerceptionError, match="duration"):
        body.advance(0, 0.15)
    with pytest.raises(PerceptionError, match="drop_rate"):
        RecordedBody(bank(), np.random.default_rng(0), drop_rate=0.9)
    assert body.time == 0.0  # nothing was rendered by the refused calls


def test_a_person_with_real_bodies_keeps_its_face_and_plays_the_bank() -> None:
    from perception.synthetic import SyntheticPerson

    moods = np.array([0] * 12 + [1] * 12)
    kw = {"face_images": False, "face_scores": True}
    plain = SyntheticPerson(np.random.default_rng(4), **kw).record(moods)
    real = SyntheticPerson(np.random.default_rng(4), real_bodies=bank(), **kw).record(moods)
    assert np.array_equal(plain.faces.scores, real.faces.scores)  # the face stream is untouched
    assert np.array_equal(plain.faces.labels, real.faces.labels)
    assert (real.states == NO_STATE).all() and not (plain.states == NO_STATE).any()
    # The body is the bank's (placed, with sensor noise): its HandLeft sits about a clip code from the place.
    hand = np.asarray(real.skeleton.xyz)[:, HAND, 0] - np.asarray(real.skeleton.xyz)[:, BASE, 0]
    t = np.asarray(real.skeleton.t)
    ok = np.isfinite(hand)
    pos = ok & (t < 1.2)
    neg = ok & (t >= 1.2)
    assert np.median(np.abs(hand[pos])) < 2.5 and np.median(np.abs(hand[neg])) > 4.5
    with pytest.raises(MalformedInputError, match="real_bodies"):
        SyntheticPerson(np.random.default_rng(4), real_bodies="clips")


def test_the_game_plays_the_bank_as_its_person_and_its_default_is_unchanged() -> None:
    import gymnasium as gym

    import envs  # noqa: F401  (registers the ids)

    def skeletons(**kw: object) -> list[np.ndarray]:
        env = gym.make("Seamless/GuessingGame-v0", face_images=False, **kw)
        try:
            env.reset(seed=3)
            out = []
            for _ in range(4):
                env.step(0)
                out.append(np.asarray(env.unwrapped.senses.last_chunk.skeleton.xyz))
            return out
        finally:
            env.close()

    real = np.concatenate(skeletons(real_bodies=bank()))
    off = real[:, HAND, 0] - real[:, BASE, 0]
    assert np.isfinite(off).sum() > 10 and (np.abs(off[np.isfinite(off)]) > 0.8).all()  # the marked clips
    plain = np.concatenate(skeletons())
    assert np.nanmax(np.abs(plain[:, HAND, 0] - plain[:, BASE, 0])) < 0.6  # a synthetic hand is near the body
    with pytest.raises(Exception, match="real_bodies"):
        gym.make("Seamless/GuessingGame-v0", real_bodies="clips")


@pytest.mark.parametrize(
    ("field", "value"),
    [("noise_std", 0.2), ("drop_rate", -0.1), ("hand_dropout_rate", float("nan")), ("limb_dropout_rate", 6.0),
     ("flaky_rate", "x")],
)  # fmt: skip
def test_both_bodies_check_the_sensor_rates_alike(field, value) -> None:
    # One sensor model, one check: the recorded and the synthetic body refuse the same rates the same way.
    for name, make in (("SyntheticBody", lambda **kw: SyntheticBody(np.random.default_rng(0), **kw)),
                       ("RecordedBody", lambda **kw: RecordedBody(bank(), np.random.default_rng(0), **kw))):  # fmt: skip
        with pytest.raises(PerceptionError, match=rf"^{name}: {field} must be in \[0, "):
            make(**{field: value})
        with pytest.raises(PerceptionError, match=rf"^{name}: kinect_noise must be"):
            make(kinect_noise="measured")
