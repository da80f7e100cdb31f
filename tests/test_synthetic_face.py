"""Synthetic faces: determinism, chunking, mood-driven expressions, score vectors, rendering and detection."""

from __future__ import annotations

import numpy as np
import pytest

from perception.streams.face import FaceDetector, FaceSequence
from perception.synthetic import (
    FaceTraits,
    SyntheticFace,
    render_face,
    render_scene,
    synthesize_faces,
    synthetic_face_dataset,
)
from perception.thesis import FER_CLASSES, NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS

SEED = 7031
NEUTRAL = FER_CLASSES.index("neutral")


def _long(mood: int, expressiveness: float, seconds: float = 300.0, seed: int = SEED) -> FaceSequence:
    rng = np.random.default_rng(seed)
    face = SyntheticFace(rng, FaceTraits.sample(rng, expressiveness=expressiveness), images=False)
    return face.step(mood, seconds)


def test_same_seed_same_frames_and_different_seed_differs():
    a = synthesize_faces(np.repeat([0, 1], 30), np.random.default_rng(SEED))
    b = synthesize_faces(np.repeat([0, 1], 30), np.random.default_rng(SEED))
    c = synthesize_faces(np.repeat([0, 1], 30), np.random.default_rng(SEED + 1))
    np.testing.assert_array_equal(a.images, b.images)
    np.testing.assert_array_equal(a.scores, b.scores)
    np.testing.assert_array_equal(a.labels, b.labels)
    assert not np.array_equal(a.images, c.images)


def test_chunked_steps_equal_one_long_call():
    moods = [0] * 25 + [1] * 15 + [0] * 10  # 100 ms chunks
    chunked = SyntheticFace(np.random.default_rng(SEED))
    parts = [chunked.step(m, 0.1) for m in moods]
    assert all(len(p) == 3 for p in parts)  # 30 Hz: 3 frames per 100 ms
    joined = FaceSequence.concat(parts)
    whole = synthesize_faces(np.repeat(moods, 3), np.random.default_rng(SEED))
    np.testing.assert_allclose(joined.t, np.arange(150) / 30.0, atol=1e-12)
    np.testing.assert_array_equal(joined.t, whole.t)
    np.testing.assert_array_equal(joined.labels, whole.labels)
    np.testing.assert_array_equal(joined.images, whole.images)
    np.testing.assert_array_equal(joined.scores, whole.scores)
    assert chunked.time == pytest.approx(5.0)


def test_frame_times_at_other_rates_and_zero_duration():
    face = SyntheticFace(np.random.default_rng(SEED), fps=25.0, images=False)
    assert len(face.step(0, 0.0)) == 0
    seq = FaceSequence.concat([face.step(0, 0.1) for _ in range(100)])
    assert len(seq) == 250  # 10 s at 25 Hz, 2 or 3 frames per chunk
    np.testing.assert_allclose(seq.t, np.arange(250) / 25.0, atol=1e-12)


def test_shown_emotion_follows_mood_and_neutral_is_common():
    pos, neg = _long(0, 0.6).labels, _long(1, 0.6).labels
    pos_group = np.isin(pos, POSITIVE_EMOTIONS).mean(), np.isin(pos, NEGATIVE_EMOTIONS).mean()
    neg_group = np.isin(neg, POSITIVE_EMOTIONS).mean(), np.isin(neg, NEGATIVE_EMOTIONS).mean()
    print(
        f"positive mood: pos {pos_group[0]:.2f} neg {pos_group[1]:.2f}; "
        f"negative: pos {neg_group[0]:.2f} neg {neg_group[1]:.2f}"
    )
    assert pos_group[0] > 0.4 and pos_group[1] < 0.15
    assert neg_group[1] > 0.4 and neg_group[0] < 0.15
    for labels in (pos, neg):
        assert 0.25 < (labels == NEUTRAL).mean() < 0.6
    # Expressions come in episodes, not a new class every frame (mean episode 1.2 s = 36 frames).
    runs = 1 + np.count_nonzero(np.diff(pos))
    assert len(pos) / runs > 15


def test_expressiveness_means_less_neutral_and_clearer_scores():
    low, high = _long(0, 0.1), _long(0, 0.95)
    assert (low.labels == NEUTRAL).mean() > (high.labels == NEUTRAL).mean() + 0.1
    acc_low = (low.scores.argmax(1) == low.labels).mean()
    acc_high = (high.scores.argmax(1) == high.labels).mean()
    conf_low, conf_high = low.scores.max(1).mean(), high.scores.max(1).mean()
    print(
        f"score top-1 agreement {acc_low:.3f} (e=0.1) {acc_high:.3f} (e=0.95); "
        f"confidence {conf_low:.2f} {conf_high:.2f}"
    )
    assert 0.55 < acc_low < acc_high and acc_high > 0.9
    assert conf_high > conf_low + 0.1


def test_scores_group_confidence_separates_moods():
    # The thesis model builds a_pp / a_nn from the mean confidence of positive / negative top-class frames:
    # mood-congruent expressions are stronger, so each mood's own group scores higher.
    def group_conf(seq: FaceSequence) -> tuple[float, float]:
        top, conf = seq.scores.argmax(1), seq.scores.max(1)
        return conf[np.isin(top, POSITIVE_EMOTIONS)].mean(), conf[np.isin(top, NEGATIVE_EMOTIONS)].mean()

    pp, pn = group_conf(_long(0, 0.6))
    np_, nn = group_conf(_long(1, 0.6))
    print(f"a_pp/a_nn positive mood {pp:.3f}/{pn:.3f}, negative mood {np_:.3f}/{nn:.3f}")
    assert pp > np_ + 0.05 and nn > pn + 0.05


def test_expression_classes_are_distinct_drawings():
    # Same person, no jitter or noise: every pair of classes differs (mean |difference| >= 2.5 grey levels,
    # measured 2.9 for fear/surprise, the closest pair), and intensity moves the face away from neutral.
    t = FaceTraits(noise=0.0)
    imgs = np.stack(
        [render_face(t, c, np.random.default_rng(0), jitter=False).astype(float) for c in range(7)]
    )
    d = np.abs(imgs[:, None] - imgs[None]).mean(axis=(2, 3))
    assert d[~np.eye(7, dtype=bool)].min() > 2.5
    for c in range(6):
        dist = [
            np.abs(
                render_face(t, c, np.random.default_rng(0), jitter=False, intensity=a) - imgs[NEUTRAL]
            ).mean()
            for a in (0.25, 0.5, 1.0)
        ]
        assert dist[0] < dist[1] < dist[2], FER_CLASSES[c]
    x, y = synthetic_face_dataset(70, np.random.default_rng(SEED))
    assert x.shape == (70, 48, 48) and np.array_equal(np.bincount(y), np.full(7, 10))


def test_render_options_and_validation():
    rng = np.random.default_rng(SEED)
    t = FaceTraits()
    a = render_face(t, 3, np.random.default_rng(0), jitter=False)
    b = render_face(t, 3, np.random.default_rng(0), jitter=False)
    assert a.shape == (48, 48) and a.dtype == np.uint8
    np.testing.assert_array_equal(a, b)
    # Zero intensity is the neutral face.
    c = render_face(t, 3, np.random.default_rng(0), jitter=False, intensity=0.0)
    d = render_face(t, NEUTRAL, np.random.default_rng(0), jitter=False)
    np.testing.assert_array_equal(c, d)
    with pytest.raises(ValueError, match="expression class"):
        render_face(t, 7, rng)
    with pytest.raises(ValueError, match="FaceTraits.skin"):
        FaceTraits(skin=300.0)
    with pytest.raises(ValueError, match="mood must be 0"):
        SyntheticFace(rng).step(2, 0.1)
    with pytest.raises(ValueError, match="duration"):
        SyntheticFace(rng).step(0, -0.1)
    with pytest.raises(ValueError, match="mood must be a 1-D"):
        synthesize_faces(np.array([0, 1, 2]), rng)
    with pytest.raises(ValueError, match="classes"):
        synthetic_face_dataset(10, rng, classes=(9,))


def test_haar_detector_finds_most_rendered_scenes():
    rng = np.random.default_rng(SEED)
    det = FaceDetector()
    hits = 0
    n = 35
    for i in range(n):
        frame, box = render_scene(
            FaceTraits.sample(rng),
            i % 7,
            rng,
            face_size=float(rng.uniform(80, 140)),
            center=(float(rng.uniform(100, 220)), float(rng.uniform(90, 130))),
        )
        found = det.detect(frame)
        if found is not None:
            hits += 1
            assert abs(found[2] - box[2]) < 0.3 * box[2]
    print(f"Haar detections: {hits}/{n}")
    assert hits >= 0.75 * n


def test_frame_stride_delivers_every_kth_frame_of_the_same_stream():
    traits = FaceTraits.sample(np.random.default_rng(SEED), expressiveness=0.7)
    moods = [0] * 40 + [1] * 30 + [0] * 20
    full_face = SyntheticFace(np.random.default_rng(SEED + 1), traits, images=False)
    full = FaceSequence.concat([full_face.step(m, 0.1) for m in moods])
    for stride in (2, 3, 6):
        face = SyntheticFace(np.random.default_rng(SEED + 1), traits, frame_stride=stride)
        parts = [face.step(m, 0.1) for m in moods]
        got = FaceSequence.concat([p for p in parts if len(p)])
        # Same expression process: the delivered frames show what the full-rate camera shows then.
        np.testing.assert_array_equal(got.t, full.t[::stride])
        np.testing.assert_array_equal(got.labels, full.labels[::stride])
        assert got.images.shape == (len(full) // stride, 48, 48) and got.scores.shape == (len(got), 7)
        # Chunk invariance holds with a stride too.
        once = SyntheticFace(np.random.default_rng(SEED + 1), traits, frame_stride=stride)
        whole = FaceSequence.concat(
            [once.step(0, 4.0), once.step(1, 3.0), once.step(0, 2.0)]
        )
        np.testing.assert_array_equal(whole.images, got.images)
        np.testing.assert_array_equal(whole.scores, got.scores)
    with pytest.raises(ValueError, match="frame_stride"):
        SyntheticFace(np.random.default_rng(0), frame_stride=0)


def test_episode_lengths_and_neutral_share_follow_expressiveness():
    from perception.synthetic import neutral_share

    assert neutral_share(0.0) == pytest.approx(0.6) and neutral_share(1.0) == pytest.approx(0.2)

    def runs(labels):
        edge = np.flatnonzero(np.diff(labels)) + 1
        starts = np.r_[0, edge]
        return labels[starts], np.diff(np.r_[starts, labels.size]) / 30.0  # class, duration [s]

    for e in (0.2, 0.9):
        cls, dur = runs(_long(0, e, seconds=1500.0).labels)
        neutral = cls == NEUTRAL
        congruent = np.isin(cls, POSITIVE_EMOTIONS)
        incongruent = np.isin(cls, NEGATIVE_EMOTIONS)
        print(
            f"e={e}: episodes neutral {dur[neutral].mean():.2f} s, congruent {dur[congruent].mean():.2f} s, "
            f"incongruent {dur[incongruent].mean():.2f} s; neutral share of time "
            f"{dur[neutral].sum() / dur.sum():.2f}"
        )
        # Congruent expressions last longest (runs merge equal neighbours, so means exceed the draws').
        assert dur[congruent].mean() > 1.5 and dur[incongruent].mean() < 1.0
        assert dur[incongruent].sum() / dur.sum() < 0.06
        if e == 0.2:
            low_share, low_neutral = dur[neutral].sum() / dur.sum(), dur[neutral].mean()
    assert low_share > dur[neutral].sum() / dur.sum() + 0.2  # e = 0.2 vs 0.9: far more neutral time
    assert low_neutral > dur[neutral].mean() + 0.4  # and longer neutral stretches


# ---------------------------------------------------------------- real photographs instead of cartoons


def test_real_face_bank_replaces_only_the_pixels():
    from perception.synthetic import RealFaceBank

    rng = np.random.default_rng(77)
    labels = np.repeat(np.arange(7), 3)
    # Photo i is flat grey 10 * i + 20: a frame's class and source photo can be read back from its pixels.
    photos = (np.arange(21, dtype=np.uint8)[:, None, None] * 10 + 20).repeat(48, 1).repeat(48, 2)
    bank = RealFaceBank(photos, labels, source="flat test photos")
    moods = np.repeat([0, 1, 0], 40)  # 12 s of 100 ms steps

    def run(real):
        face = SyntheticFace(np.random.default_rng(5), fps=30.0, real_faces=real)
        return [face.step(int(m), 0.1) for m in moods]

    cartoon, real = run(None), run(bank)
    for a, b in zip(cartoon, real, strict=True):
        np.testing.assert_array_equal(a.labels, b.labels)  # same expression process
        np.testing.assert_array_equal(a.scores, b.scores)  # same upstream scores
        np.testing.assert_array_equal(a.t, b.t)
    labels_all = np.concatenate([c.labels for c in real])
    images = np.concatenate([c.images for c in real])
    source = np.rint((images.astype(float).mean(axis=(1, 2)) - 20) / 10).astype(int)  # noise sd 2 averages out
    assert (labels[source] == labels_all).all()  # every frame shows a photo of its shown class
    # One photograph per episode: the source changes only where the shown class (or the episode) changes.
    changes = np.flatnonzero(np.diff(source))
    assert changes.size < len(source) / 10
    assert np.abs(images.astype(int) - photos[source]).max() <= 10  # +-1 px shift of a flat photo + noise
    with pytest.raises(ValueError, match="no images of class"):
        RealFaceBank(photos[:3], labels[:3])


def test_image_stride_draws_only_every_kth_face_of_the_same_stream():
    traits = FaceTraits.sample(np.random.default_rng(SEED), expressiveness=0.7)
    moods = [0] * 47 + [1] * 53 + [0] * 29  # long enough that skipped frames include occluders (4 %)
    full_face = SyntheticFace(np.random.default_rng(SEED + 2), traits, fps=10.0, scores=False)
    full = FaceSequence.concat([full_face.step(m, 0.1) for m in moods])
    for stride in (2, 3):
        face = SyntheticFace(
            np.random.default_rng(SEED + 2), traits, fps=10.0, scores=False, image_stride=stride
        )
        got = FaceSequence.concat([face.step(m, 0.1) for m in moods])
        drawn = np.arange(len(full)) % stride == 0
        np.testing.assert_array_equal(got.t, full.t)
        np.testing.assert_array_equal(got.labels, full.labels)
        np.testing.assert_array_equal(got.detected, drawn)
        # The skipped frames' random numbers are still drawn: every drawn face equals the full stream's.
        np.testing.assert_array_equal(got.images[drawn], full.images[drawn])
        assert not got.images[~drawn].any()
    with pytest.raises(ValueError, match="image_stride"):
        SyntheticFace(np.random.default_rng(0), scores=False, image_stride=0)
    with pytest.raises(ValueError, match="scores=False"):
        SyntheticFace(np.random.default_rng(0), image_stride=2)
