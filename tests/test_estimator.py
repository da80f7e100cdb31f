import subprocess
import sys

import numpy as np
import pytest

from perception.errors import MalformedInputError
from perception.estimator import MoodEstimate, MoodEstimator, face_rows
from perception.hmm import MISSING, MoodFusionHMM, MoodHMM
from perception.states import body_states
from perception.streams.face import FaceSequence
from perception.synthetic.person import SyntheticPerson, mood_timeline

SEED = 20261213


class _CountingClassifier:
    """Stand-in for FaceClassifier: scores from the mean grey level, and counts the images it sees."""

    def __init__(self):
        self.seen = 0

    def predict_proba(self, images):
        self.seen += len(images)
        g = images.reshape(len(images), -1).mean(axis=1) / 255.0
        p = np.full((len(images), 7), 0.02)
        p[:, 3] = 0.4 + 0.5 * g  # "happy" confidence grows with brightness
        return p / p.sum(axis=1, keepdims=True)


@pytest.fixture(scope="module")
def recording():
    p = SyntheticPerson(np.random.default_rng(SEED), face_images=True, face_scores=True)
    moods = np.array([0] * 80 + [1] * 70)
    return p.record(moods)


def test_batch_estimate_shapes_and_consistency(recording):
    est = MoodEstimator().estimate(recording.skeleton, recording.faces)
    st = body_states(recording.skeleton)
    n = len(st)
    assert len(est) == n and abs(n - 150) <= 1
    np.testing.assert_array_equal(est.states, st.labels)
    np.testing.assert_allclose(est.t, st.t)
    assert est.face.shape == (n, 7) and est.path.shape == (n,)
    assert ((est.p_positive > 0) & (est.p_positive < 1)).all()
    # Given scores (upstream classifier), one frame per step: the step's last detected frame.
    last = np.floor((recording.faces.t - est.t[0]) / 0.1 + 1e-6).astype(int)
    for i in (0, 10, 77):
        idx = np.flatnonzero((last == i) & recording.faces.detected)[-1]
        np.testing.assert_allclose(est.face[i], recording.faces.scores[idx])
    hmm = MoodHMM()
    np.testing.assert_allclose(est.p_positive, hmm.filter(st.labels, face=est.face))
    np.testing.assert_array_equal(est.path, hmm.viterbi(st.labels, face=est.face))
    np.testing.assert_array_equal(est.mood, (est.p_positive < 0.5).astype(np.int8))


def test_images_are_classified_at_the_chosen_rate(recording):
    clf = _CountingClassifier()
    est = MoodEstimator(classifier=clf, use_given_scores=False, face_stride=2).estimate(
        recording.skeleton, recording.faces
    )
    n = len(est)
    assert clf.seen == (n + 1) // 2  # one face every other step
    has = est.face.any(axis=1)
    assert has[::2].all() and not has[1::2].any()
    np.testing.assert_allclose(est.face[has].sum(axis=1), 1.0)
    clf2 = _CountingClassifier()
    est2 = MoodEstimator(classifier=clf2, use_given_scores=False, faces_per_step=3).estimate(
        recording.skeleton, recording.faces
    )
    assert clf2.seen == 3 * n  # 30 Hz faces: three frames per step, all classified and averaged
    assert est2.face.any(axis=1).all()


def test_face_gaps_and_other_rates(recording):
    # A 15 Hz face camera with a 2 s gap: steps in the gap get no face (0.5/0.5 transitions).
    faces = recording.faces.select(np.arange(0, len(recording.faces), 2))
    keep = (faces.t < 4.0) | (faces.t >= 6.0)
    faces = faces.select(keep)
    est = MoodEstimator().estimate(recording.skeleton, faces)
    gap = (est.t >= 4.0) & (est.t < 6.0)
    assert not est.face[gap].any()
    assert est.face[~gap].any(axis=1).mean() > 0.4  # 1.5 frames per step at 15 Hz: some steps have none
    # Undetected frames never count as faces.
    none = FaceSequence(t=recording.faces.t, scores=np.tile(np.eye(7)[6], (len(recording.faces), 1)),
                        detected=np.zeros(len(recording.faces), dtype=bool))
    est = MoodEstimator().estimate(recording.skeleton, none)
    assert not est.face.any()
    np.testing.assert_allclose(est.p_positive, MoodHMM().filter(est.states))


def test_online_equals_batch(recording):
    """100 ms chunks of both streams, as the guessing-game environment feeds them."""
    p = SyntheticPerson(np.random.default_rng(SEED + 1), face_images=False)
    moods = mood_timeline(np.random.default_rng(SEED), 120, switch_s=(3.0, 6.0))
    chunks = [p.step(int(m)) for m in moods]
    from perception.synthetic.person import PersonChunk

    whole = PersonChunk.concatenate(chunks)
    batch = MoodEstimator().estimate(whole.skeleton, whole.faces)
    est = MoodEstimator()
    outs = []
    for c in chunks:
        outs.append(est.push(c.skeleton, c.faces))
    assert sum(len(o) for o in outs) < len(batch)  # the last steps wait for future skeleton frames
    outs.append(est.flush())
    online = MoodEstimate.concatenate(outs)
    assert est.n_steps == len(batch) == len(online)
    np.testing.assert_array_equal(online.states, batch.states)
    np.testing.assert_allclose(online.face, batch.face)
    np.testing.assert_allclose(online.p_positive, batch.p_positive, atol=1e-12)
    assert online.path is None
    np.testing.assert_array_equal(est.history().path, batch.path)
    # Steps come out at most LATENCY + 0.1 s after their end.
    from perception.states import LATENCY

    first_out = next(i for i, o in enumerate(outs) if len(o))
    assert (first_out + 1) * 0.1 <= LATENCY + 0.25
    est.reset()
    assert est.n_steps == 0 and len(est.history()) == 0


def test_ablations(recording):
    full = MoodEstimator().estimate(recording.skeleton, recording.faces)
    face_only = MoodEstimator(use_body=False).estimate(recording.skeleton, recording.faces)
    no_body = np.full(len(full), MISSING)
    np.testing.assert_allclose(face_only.p_positive, MoodHMM().filter(no_body, face=full.face))
    np.testing.assert_array_equal(face_only.states, full.states)  # states are reported, just not used
    sticky = [[0.98, 0.02], [0.02, 0.98]]
    body_est = MoodEstimator(use_face=False, fallback_transitions=sticky)
    body_only = body_est.estimate(recording.skeleton, recording.faces)
    assert not body_only.face.any()
    ref = MoodHMM().filter(full.states, transitions=np.array(sticky))
    np.testing.assert_allclose(body_only.p_positive, ref)
    # Body only, online.
    est = MoodEstimator(use_face=False, fallback_transitions=sticky)
    est.push(recording.skeleton, recording.faces)
    online = MoodEstimate.concatenate([est.history(), est.flush()])
    np.testing.assert_allclose(online.p_positive, body_only.p_positive, atol=1e-12)


def test_fusion_model_batch_online_and_ablations():
    p = SyntheticPerson(np.random.default_rng(SEED + 2), face_images=False)
    moods = mood_timeline(np.random.default_rng(SEED + 3), 150, switch_s=(4.0, 8.0))
    chunks = [p.step(int(m)) for m in moods]
    from perception.synthetic.person import PersonChunk

    whole = PersonChunk.concatenate(chunks)
    est = MoodEstimator(model="fusion")
    assert isinstance(est.hmm, MoodFusionHMM) and est.model == "fusion"
    batch = est.estimate(whole.skeleton, whole.faces)
    hmm = est.hmm
    np.testing.assert_allclose(batch.p_positive, hmm.filter(batch.states, face=batch.face))
    np.testing.assert_array_equal(batch.path, hmm.viterbi(batch.states, face=batch.face))
    # The same face rows and body states as the thesis model sees: only the fusion rule differs.
    thesis_est = MoodEstimator().estimate(whole.skeleton, whole.faces)
    np.testing.assert_array_equal(thesis_est.states, batch.states)
    np.testing.assert_allclose(thesis_est.face, batch.face)
    online = MoodEstimator(model="fusion")
    outs = [online.push(c.skeleton, c.faces) for c in chunks] + [online.flush()]
    got = MoodEstimate.concatenate(outs)
    np.testing.assert_allclose(got.p_positive, batch.p_positive, atol=1e-12)
    np.testing.assert_array_equal(online.history().path, batch.path)
    # Ablations drop one channel's evidence.
    body_only = MoodEstimator(model="fusion", use_face=False).estimate(whole.skeleton, whole.faces)
    np.testing.assert_allclose(body_only.p_positive, hmm.filter(batch.states))
    face_only = MoodEstimator(model="fusion", use_body=False).estimate(whole.skeleton, whole.faces)
    np.testing.assert_allclose(face_only.p_positive, hmm.filter(np.full(len(batch), MISSING), face=batch.face))
    on_body = MoodEstimator(model="fusion", use_face=False)
    on_body.push(whole.skeleton, whole.faces)
    rest = MoodEstimate.concatenate([on_body.history(), on_body.flush()])
    np.testing.assert_allclose(rest.p_positive, body_only.p_positive, atol=1e-12)
    # A custom fusion model is used as given.
    custom = MoodFusionHMM(switch_prob=0.05)
    assert MoodEstimator(custom).hmm is custom and MoodEstimator(custom, model="fusion").model == "fusion"


def test_model_choice_errors():
    with pytest.raises(MalformedInputError, match="model must be one of"):
        MoodEstimator(model="bayes")
    with pytest.raises(MalformedInputError, match="MoodHMM"):
        MoodEstimator(MoodHMM(), model="fusion")
    with pytest.raises(MalformedInputError, match="thesis model only"):
        MoodEstimator(model="fusion", use_face=False, fallback_transitions=[[0.9, 0.1], [0.1, 0.9]])
    with pytest.raises(MalformedInputError, match="MoodHMM or a MoodFusionHMM"):
        MoodEstimator(hmm="thesis")


def test_face_rows_average():
    scores = np.array([[1, 0, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0, 0.0]])
    rows = face_rows(scores, np.array([0, 0, 2]), 4)
    np.testing.assert_allclose(rows[0], [0.5, 0.5, 0, 0, 0, 0, 0])
    assert not rows[1].any() and not rows[3].any()
    np.testing.assert_allclose(rows[2, 3], 1.0)


def test_bad_input(recording):
    with pytest.raises(MalformedInputError, match="skeleton"):
        MoodEstimator().estimate()
    with pytest.raises(MalformedInputError, match="faces_per_step"):
        MoodEstimator(faces_per_step=0)
    with pytest.raises(MalformedInputError, match="fallback_transitions"):
        MoodEstimator(fallback_transitions=[[0.5, 0.6], [0.5, 0.5]])
    with pytest.raises(ValueError, match="not after the last frame"):
        est = MoodEstimator()
        est.push(recording.skeleton)
        est.push(recording.skeleton)


def _accuracy(moods, est, exclude_steps=10):
    n = min(len(est), len(moods))
    keep = np.ones(n, dtype=bool)
    for s in np.flatnonzero(np.diff(moods[:n])) + 1:
        keep[s : s + exclude_steps] = False
    return float(np.mean((est.mood[:n] == moods[:n])[keep]))


def _cnn_or_skip():
    from perception.errors import PerceptionError
    from perception.face import FaceClassifier

    try:
        return FaceClassifier.load("synthetic")
    except PerceptionError as exc:  # pragma: no cover - the checkpoint ships with the repository
        pytest.skip(str(exc))


def _run_accuracy(n_persons, seconds, n_clips, seed):
    """Small version of experiments/mood_accuracy.py: skeleton frames and face images through the CNN.

    Returns per model ("thesis", "fusion"): (filtered accuracy per person, clip Viterbi-majority accuracy).
    """
    clf = _cnn_or_skip()
    models = {m: MoodEstimator(model=m) for m in ("thesis", "fusion")}
    root = np.random.SeedSequence(seed)
    s_persons, s_clips = root.spawn(2)
    accs = {m: [] for m in models}
    clips = {m: [] for m in models}

    def record(s, moods=None, n=0):
        # One rendered face per 100 ms step: the one the estimator classifies (see mood_accuracy.py).
        p = SyntheticPerson(np.random.default_rng(s), face_scores=False, face_frame_stride=3)
        moods = p.mood_timeline(n) if moods is None else moods
        rec = p.record(moods)
        return moods, body_states(rec.skeleton), clf.classify(rec.faces)

    for s in s_persons.spawn(n_persons):
        moods, states, faces = record(s, n=int(seconds * 10))
        for m, est in models.items():
            accs[m].append(_accuracy(moods, est.estimate(states=states, faces=faces)))
    for i, s in enumerate(s_clips.spawn(n_clips)):
        _, states, faces = record(s, np.full(30, i % 2))
        for m, est in models.items():
            clips[m].append(np.mean(est.estimate(states=states, faces=faces).path == i % 2) > 0.5)
    return {m: (np.array(accs[m]), float(np.mean(clips[m]))) for m in models}


def test_mood_accuracy_fast():
    """3 persons x 60 s and 30 clips of 3 s, both models.

    At scale (experiments/mood_accuracy.py: 40 persons, 1000 clips) the thesis model reaches about 0.90
    filtered and 0.81 on clips, the fusion model about 0.96 and 0.97 (targets: 0.90 / 0.97); these
    thresholds guard against regressions, with room for the small N.
    """
    res = _run_accuracy(3, 60.0, 30, SEED)
    for m, (accs, clips) in res.items():
        print(f"{m}: filtered accuracy per person {np.round(accs, 3)}, clip majority {clips:.2f}")
    accs, clips = res["thesis"]
    assert accs.mean() >= 0.8 and accs.min() >= 0.65
    assert clips >= 0.6
    accs, clips = res["fusion"]
    assert accs.mean() >= 0.88 and accs.min() >= 0.75
    assert clips >= 0.85


@pytest.mark.slow
def test_mood_accuracy_at_scale():
    """10 persons x 120 s and 200 clips (about 60 s): the experiment's levels, minus a margin."""
    res = _run_accuracy(10, 120.0, 200, SEED + 1)
    for m, (accs, clips) in res.items():
        print(f"{m}: filtered accuracy {accs.mean():.3f} (min {accs.min():.3f}), clip majority {clips:.3f}")
    accs, clips = res["thesis"]
    assert accs.mean() >= 0.85
    assert clips >= 0.74
    accs, clips = res["fusion"]
    assert accs.mean() >= 0.91
    assert clips >= 0.94


def test_cli_perceive(tmp_path):
    png = tmp_path / "timeline.png"
    js = tmp_path / "timeline.json"
    cmd = [sys.executable, "-m", "seamless_sim.cli", "perceive", "--synthetic", "negative", "--duration", "4",
           "--seed", "3", "--plot", str(png), "--json", str(js)]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    if "face checkpoint missing" in out.stderr:
        pytest.skip("shipped face CNN checkpoint not built yet")
    assert out.returncode == 0, out.stderr
    assert "mood" in out.stdout and png.stat().st_size > 1000 and js.stat().st_size > 100
    # Own-format skeleton file without face, and bad input.
    from perception.streams.skeleton import write_skeleton

    p = SyntheticPerson(np.random.default_rng(SEED), face_images=False)
    path = write_skeleton(tmp_path / "rec.npz", p.record(np.zeros(30, dtype=int)).skeleton)
    out = subprocess.run([sys.executable, "-m", "seamless_sim.cli", "perceive", str(path)],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "steps" in out.stdout
    bad = tmp_path / "bad.csv"
    bad.write_text("# seamless-skeleton v1\nnot,a,header\n")
    for args in ([str(bad)], [str(tmp_path / "missing.npz")], [], [str(path), "--synthetic", "positive"]):
        out = subprocess.run([sys.executable, "-m", "seamless_sim.cli", "perceive", *args],
                             capture_output=True, text=True, timeout=300)  # fmt: skip
        assert out.returncode != 0
        lines = out.stderr.strip().splitlines()
        assert len(lines) == 1 and "error" in lines[0], out.stderr


def test_many_estimators_at_once_equal_each_on_its_own():
    # Three persons in 0.5 s chunks, one without faces in some pushes and one without a skeleton in one push:
    # push_many gives every estimator bit for bit what its own push gives (the body states in one pass).
    persons = [SyntheticPerson(np.random.default_rng(SEED + 30 + k), face_images=False) for k in range(3)]
    alone, together = [MoodEstimator() for _ in persons], [MoodEstimator() for _ in persons]
    steps = 0
    for r in range(18):
        chunks = [p.record(np.full(5, (k + r // 6) % 2)) for k, p in enumerate(persons)]
        sks, fcs = [c.skeleton for c in chunks], [c.faces for c in chunks]
        if r == 3:
            sks[2] = None  # this person's skeleton chunk of this push never arrives
        if r % 4 == 1:
            fcs[1] = None
        got = MoodEstimator.push_many(together, sks, fcs)
        for est, sk, fc, g in zip(alone, sks, fcs, got, strict=True):
            want = est.push(sk, fc)
            steps += len(want)
            pairs = ((g.t, want.t), (g.states, want.states), (g.face, want.face),
                     (g.p_positive, want.p_positive))  # fmt: skip
            for a, b in pairs:
                assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
    assert steps > 150
    with pytest.raises(ValueError, match="2 estimators, 1 skeleton"):
        MoodEstimator.push_many(together[:2], [None], [None, None])


def test_frames_to_classify_and_pushed_scores_equal_its_own_classification(recording):
    # One caller classifies the frames the estimator would classify (frames_to_classify) and pushes the scores:
    # the estimate is bit for bit the one of the estimator classifying them itself, with the same classifier.
    clf = _CountingClassifier()
    own = MoodEstimator(classifier=clf, use_given_scores=False, face_stride=2, faces_per_step=2, t0=0.0)
    given = MoodEstimator(classifier=_FailingClassifier(), use_given_scores=False, face_stride=2,
                          faces_per_step=2, t0=0.0)  # fmt: skip
    sk, fc = recording.skeleton, recording.faces
    n_picked = 0
    outs_own, outs_given = [], []
    for a in np.arange(0.0, 15.0, 0.5):
        sk_c, fc_c = sk[(sk.t >= a) & (sk.t < a + 0.5)], fc.select((fc.t >= a) & (fc.t < a + 0.5))
        pick = given.frames_to_classify(fc_c)
        steps = np.floor(fc_c.t[pick] / 0.1 + 1e-6).astype(int)
        assert (steps % 2 == 0).all() and fc_c.detected[pick].all()
        assert (np.bincount(steps) <= 2).all()  # at most faces_per_step frames per step
        n_picked += pick.size
        scores = _CountingClassifier().predict_proba(fc_c.images[pick])
        outs_given.append(given.push(sk_c, fc_c, face_scores=scores))
        outs_own.append(own.push(sk_c, fc_c))
    a, b = MoodEstimate.concatenate(outs_own), MoodEstimate.concatenate(outs_given)
    assert len(a) > 100 and clf.seen <= n_picked and clf.seen > 0
    for x, y in ((a.states, b.states), (a.face, b.face), (a.p_positive, b.p_positive)):
        assert np.array_equal(x, y)
    with pytest.raises(MalformedInputError, match=r"face_scores must have shape \(\d+, 7\)"):
        given.push(None, fc_c, face_scores=np.zeros((pick.size + 1, 7)))
    # Without the face channel, or when the stream's own scores are read, nothing is classified.
    assert MoodEstimator(use_face=False, t0=0.0).frames_to_classify(fc).size == 0
    assert MoodEstimator(t0=0.0).frames_to_classify(fc).size == 0  # the recording carries scores
    with pytest.raises(MalformedInputError, match="step grid"):
        MoodEstimator(use_given_scores=False).frames_to_classify(fc)


class _FailingClassifier:
    def predict_proba(self, images):
        raise AssertionError("the estimator classified faces it was given scores for")
