import numpy as np
import pytest

from perception.errors import MalformedInputError
from perception.synthetic.person import PersonChunk, PersonTraits, SyntheticPerson, mood_timeline
from perception.thesis import NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS

SEED = 20261213


def test_mood_timeline_runs():
    rng = np.random.default_rng(SEED)
    m = mood_timeline(rng, 3000)
    assert m.shape == (3000,) and set(np.unique(m)) <= {0, 1}
    change = np.flatnonzero(np.diff(m)) + 1
    runs = np.diff(np.r_[0, change, m.size])
    assert (runs[:-1] >= 50).all() and (runs[:-1] <= 200).all()  # 5..20 s, the last run may be cut
    assert (runs <= 200).all()
    again = mood_timeline(np.random.default_rng(SEED), 3000)
    np.testing.assert_array_equal(m, again)
    fixed = mood_timeline(rng, 30, switch_s=(3.0, 3.0), start=1)
    np.testing.assert_array_equal(fixed, np.ones(30))
    with pytest.raises(MalformedInputError, match="switch_s"):
        mood_timeline(rng, 10, switch_s=(5.0, 1.0))
    with pytest.raises(MalformedInputError, match="start"):
        mood_timeline(rng, 10, start=2)


def test_stepping_equals_recording():
    """The guessing game drives the mood step by step: stepping must equal one long call."""
    moods = np.array([0] * 25 + [1] * 17 + [0] * 8)
    whole = SyntheticPerson(np.random.default_rng(SEED)).record(moods)
    p = SyntheticPerson(np.random.default_rng(SEED))
    parts = [p.step(int(m)) for m in moods]
    stepped = PersonChunk.concatenate(parts)
    np.testing.assert_array_equal(stepped.skeleton.t, whole.skeleton.t)
    np.testing.assert_array_equal(stepped.skeleton.xyz, whole.skeleton.xyz)
    np.testing.assert_array_equal(stepped.faces.t, whole.faces.t)
    np.testing.assert_array_equal(stepped.faces.images, whole.faces.images)
    np.testing.assert_array_equal(stepped.faces.scores, whole.faces.scores)
    np.testing.assert_array_equal(stepped.states, whole.states)
    np.testing.assert_array_equal(stepped.mood, moods)
    assert p.n_steps == moods.size and p.time == pytest.approx(5.0)


def test_streams_share_the_clock():
    p = SyntheticPerson(np.random.default_rng(SEED), face_images=False, t0=2.0)
    rec = p.record(np.zeros(40, dtype=int))
    assert len(rec) == 40
    np.testing.assert_allclose(rec.t, 2.0 + 0.1 * np.arange(40))
    assert rec.skeleton.t[0] >= 2.0 and rec.skeleton.t[-1] < 6.0
    assert len(rec.faces) == 120  # 30 Hz, every frame (faces are not dropped)
    assert rec.faces.t[0] == pytest.approx(2.0) and rec.faces.t[-1] < 6.0
    assert rec.faces.images is None and rec.faces.scores.shape == (120, 7)
    assert 0.9 * 120 < len(rec.skeleton) <= 120  # about 2 % dropped skeleton frames
    nxt = p.step(1, 0.3)
    assert len(nxt) == 3 and nxt.t[0] == pytest.approx(6.0) and nxt.faces.t[0] > rec.faces.t[-1]


def test_face_follows_mood_and_expressiveness():
    def group_shares(mood, expressiveness, seed):
        p = SyntheticPerson(np.random.default_rng(seed), expressiveness=expressiveness, face_images=False)
        lab = p.record(np.full(600, mood)).faces.labels
        pos, neg = np.isin(lab, POSITIVE_EMOTIONS).mean(), np.isin(lab, NEGATIVE_EMOTIONS).mean()
        return pos, neg, (lab == 6).mean()

    pos = group_shares(0, 0.8, SEED)
    neg = group_shares(1, 0.8, SEED + 1)
    assert pos[0] > 2 * pos[1] and neg[1] > 2 * neg[0]
    dull = group_shares(0, 0.05, SEED)
    assert dull[2] > pos[2]  # less expressive: more neutral faces


def test_traits_and_bad_input():
    p = SyntheticPerson(np.random.default_rng(SEED), PersonTraits(0.3, noise_std=0.01, drop_rate=0.1))
    assert p.traits.expressiveness == 0.3 and p.body.noise_std == 0.01
    assert p.face.traits.expressiveness == pytest.approx(0.3)
    q = SyntheticPerson(np.random.default_rng(SEED), expressiveness=0.9)
    assert q.traits.expressiveness == 0.9
    with pytest.raises(MalformedInputError, match="expressiveness"):
        PersonTraits(1.5)
    with pytest.raises(MalformedInputError, match="mood"):
        p.step(2)
    with pytest.raises(MalformedInputError, match="duration"):
        p.step(0, 0.15)
    with pytest.raises(MalformedInputError, match="moods"):
        p.record([])
    with pytest.raises(MalformedInputError, match="rng"):
        SyntheticPerson(42)


def test_game_person_draws_only_the_classified_faces_of_the_same_streams():
    from envs.person import GamePerson

    def streams(stride):
        p = GamePerson(np.random.default_rng(7), "A", face_image_stride=stride)
        moods = [p.react(("A", None, "B")[(i // 13) % 3]) for i in range(60)]
        return p.render(moods)

    full, every2 = streams(1), streams(2)
    drawn = np.arange(len(full.faces)) % 2 == 0  # one face per 100 ms step
    np.testing.assert_array_equal(every2.faces.detected, drawn)
    np.testing.assert_array_equal(every2.faces.images[drawn], full.faces.images[drawn])
    np.testing.assert_array_equal(every2.faces.labels, full.faces.labels)
    np.testing.assert_array_equal(every2.skeleton.xyz, full.skeleton.xyz)
