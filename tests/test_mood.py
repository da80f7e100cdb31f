import itertools

import numpy as np
import pytest

from perception import thesis
from perception.errors import MalformedInputError
from perception.hmm import (
    MISSING,
    DiscreteHMM,
    MoodFusionHMM,
    MoodHMM,
    face_symbols,
    face_transition_probs,
)

SEED = 20261213


def _random_model(rng, k, m):
    return rng.dirichlet(np.ones(k)), rng.dirichlet(np.ones(m), size=k)


def _all_paths(k, n):
    return np.array(list(itertools.product(range(k), repeat=n)), dtype=np.int64)


def _brute_force(hmm, obs, trans):
    """Log joint of every path, by enumeration; best path with the documented tie rule."""
    paths = _all_paths(hmm.n_components, len(obs))
    logj = np.array([hmm.log_joint(obs, p, trans) for p in paths])
    best = logj.max()
    tied = [tuple(p[::-1]) for p, lj in zip(paths, logj) if lj >= best - hmm.tie_tol]
    # Ties: the path whose reversed sequence is lexicographically smallest.
    return best, np.array(min(tied)[::-1]), paths, logj


def _log_joint_reference(start, emit, trans, obs, path):
    """Textbook product pi * prod a * prod b, with no floors, for cross-checking log_joint."""
    p = start[path[0]] * (1.0 if obs[0] < 0 else emit[path[0], obs[0]])
    for n in range(1, len(obs)):
        p *= trans[n, path[n - 1], path[n]] * (1.0 if obs[n] < 0 else emit[path[n], obs[n]])
    return np.log(p)


def test_missing_matches_body_state_convention():
    from perception.states import INVALID

    assert MISSING == INVALID


@pytest.mark.parametrize("k", [2, 3])
def test_viterbi_equals_brute_force_time_varying(k):
    rng = np.random.default_rng(SEED + k)
    for trial in range(40):
        start, emit = _random_model(rng, k, 4)
        hmm = DiscreteHMM(start, emit)
        n = int(rng.integers(1, 8))
        trans = rng.dirichlet(np.ones(k) * 0.6, size=(n, k))
        obs = rng.integers(-1, 4, n)  # -1 = missing
        best, path, paths, logj = _brute_force(hmm, obs, trans)
        for p, lj in zip(paths[:: max(1, len(paths) // 5)], logj[:: max(1, len(paths) // 5)]):
            assert lj == pytest.approx(_log_joint_reference(start, emit, trans, obs, p), abs=1e-9)
        logp, states = hmm.decode(obs, trans)
        assert logp == pytest.approx(best, abs=1e-9), (trial, obs)
        np.testing.assert_array_equal(states, path, err_msg=f"trial {trial} obs {obs}")


def test_viterbi_brute_force_batched_both_algorithms():
    """Small batches go through the scan, big ones (>= 256) through the time loop: both exact."""
    rng = np.random.default_rng(SEED)
    start, emit = _random_model(rng, 2, 10)
    hmm = DiscreteHMM(start, emit)
    n = 6
    for b in (3, 300):
        obs = rng.integers(-1, 10, (b, n))
        trans = rng.dirichlet(np.ones(2) * 0.5, size=(b, n, 2))
        logp, states = hmm.decode(obs, trans)
        assert states.shape == (b, n) and logp.shape == (b,)
        for i in range(0, b, max(1, b // 12)):
            best, path, _, _ = _brute_force(hmm, obs[i], trans[i])
            assert logp[i] == pytest.approx(best, abs=1e-9)
            np.testing.assert_array_equal(states[i], path)


def test_posteriors_and_score_equal_enumeration():
    rng = np.random.default_rng(SEED + 7)
    for k in (2, 3):
        start, emit = _random_model(rng, k, 5)
        hmm = DiscreteHMM(start, emit)
        n = 6
        trans = rng.dirichlet(np.ones(k), size=(n, k))
        obs = rng.integers(-1, 5, n)
        paths = _all_paths(k, n)
        joint = np.exp([hmm.log_joint(obs, p, trans) for p in paths])
        assert hmm.score(obs, trans) == pytest.approx(np.log(joint.sum()), rel=1e-12)
        smooth = hmm.predict_proba(obs, trans)
        filt = hmm.filter_proba(obs, trans)
        for t in range(n):
            marg = np.array([joint[paths[:, t] == i].sum() for i in range(k)])
            np.testing.assert_allclose(smooth[t], marg / marg.sum(), atol=1e-12)
            # Filtering at t = marginal of the joint of the prefix 0..t.
            pref = _all_paths(k, t + 1)
            pj = np.exp([hmm.log_joint(obs[: t + 1], p, trans[: t + 1]) for p in pref])
            fm = np.array([pj[pref[:, t] == i].sum() for i in range(k)])
            np.testing.assert_allclose(filt[t], fm / fm.sum(), atol=1e-12)


def _forward_reference(start, emit, trans, obs):
    """Unnormalised forward algorithm in log space, then normalised (textbook)."""
    n = len(obs)
    le = np.array([np.zeros(len(start)) if o < 0 else np.log(emit[:, o]) for o in obs])
    la = np.log(np.maximum(trans, 1e-300))
    log_alpha = np.log(start) + le[0]
    out = [log_alpha]
    for t in range(1, n):
        log_alpha = np.logaddexp.reduce(log_alpha[:, None] + la[t], axis=0) + le[t]
        out.append(log_alpha)
    out = np.array(out)
    return np.exp(out - np.logaddexp.reduce(out, axis=1, keepdims=True)), np.logaddexp.reduce(out[-1])


@pytest.mark.parametrize("b,n", [(1, 3000), (4, 500), (300, 40)])
def test_filter_equals_normalised_forward(b, n):
    rng = np.random.default_rng(SEED + b)
    start, emit = _random_model(rng, 2, 10)
    hmm = DiscreteHMM(start, emit)
    obs = rng.integers(-1, 10, (b, n))
    trans = rng.dirichlet(np.ones(2) * 0.7, size=(b, n, 2))
    filt = hmm.filter_proba(obs, trans)
    smooth = hmm.predict_proba(obs, trans)
    score = hmm.score(obs, trans)
    np.testing.assert_allclose(filt.sum(axis=-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(smooth.sum(axis=-1), 1.0, atol=1e-12)
    for i in range(0, b, max(1, b // 4)):
        ref, ref_ll = _forward_reference(start, emit, trans[i], obs[i])
        np.testing.assert_allclose(filt[i], ref, atol=1e-10)
        assert score[i] == pytest.approx(ref_ll, rel=1e-10)
    # The smoother at the last step is the filter at the last step.
    np.testing.assert_allclose(smooth[:, -1], filt[:, -1], atol=1e-12)


def test_mood_filter_returns_p_positive():
    rng = np.random.default_rng(SEED)
    hmm = MoodHMM()
    obs = rng.integers(0, 10, 50)
    face = rng.dirichlet(np.ones(7) * 0.3, size=50)
    p = hmm.filter(obs, face=face)
    assert p.shape == (50,)
    np.testing.assert_allclose(p, hmm.filter_proba(obs, hmm.transitions(face))[:, 0])
    assert ((p > 0) & (p < 1)).all()


def test_thesis_markov_chain_example():
    """Section 2.5.1: P(S1, S1, S1, S2, S2, S3 | day 1 sunny) = 1 * 0.8 * 0.8 * 0.1 * 0.6 * 0.3 = 1.152e-2."""
    a = np.array([[0.8, 0.1, 0.1], [0.1, 0.6, 0.3], [0.2, 0.3, 0.5]])
    chain = DiscreteHMM([1.0, 0.0, 0.0], np.ones((3, 1)), a)
    states = np.array([0, 0, 0, 1, 1, 2])
    obs = np.full(6, MISSING)  # a plain Markov chain: nothing is observed
    assert np.exp(chain.log_joint(obs, states)) == pytest.approx(1.152e-2, rel=1e-12)


def _thesis_weather_hmm():
    a = [[0.8, 0.1, 0.1], [0.1, 0.6, 0.3], [0.2, 0.3, 0.5]]  # Sunny, Rainy, Cloudy
    b = [[0.1, 0.9], [0.8, 0.2], [0.4, 0.6]]  # carrying, not carrying
    return DiscreteHMM([1 / 3, 1 / 3, 1 / 3], b, a), np.array([0, 1, 1, 0, 1])


def test_thesis_viterbi_example_true_viterbi():
    """Section 2.5.3: umbrella sequence O1 O2 O2 O1 O2.

    The thesis takes the best state of each step of the Table 2-5 trellis, giving Rainy, Cloudy, Sunny,
    Rainy, Sunny (p = 6.2208e-5 as a path). True Viterbi back-tracks: Sunny on all five days,
    p = 9.95328e-4, 16x more likely. Three paths tie exactly at that probability: they differ only on
    day 1, whose emission times the transition into day 2's Sunny is 0.1 * 0.8 = 0.8 * 0.1 = 0.4 * 0.2
    = 0.08 for Sunny, Rainy and Cloudy; the tie rule (lower index first) picks Sunny.
    (The thesis' h_{2,O1} = 0.2331 is 0.333 * 0.7; with its B(O1|Rainy) = 0.8 it is 0.2664.)
    """
    hmm, y = _thesis_weather_hmm()
    logp, states = hmm.decode(y)
    np.testing.assert_array_equal(states, [0, 0, 0, 0, 0])
    assert np.exp(logp) == pytest.approx(9.95328e-4, rel=1e-9)
    best, path, paths, logj = _brute_force(hmm, y, None)
    np.testing.assert_array_equal(path, states)
    tied = {tuple(p) for p, lj in zip(paths, logj) if lj >= best - 1e-9}
    assert tied == {(0, 0, 0, 0, 0), (1, 0, 0, 0, 0), (2, 0, 0, 0, 0)}
    thesis_path = np.array([1, 2, 0, 1, 0])
    assert np.exp(hmm.log_joint(y, thesis_path)) == pytest.approx(6.2208e-5, rel=1e-9)

    # The thesis' procedure: Table 2-5's trellis T1, then the best state per column (no back-tracking).
    a = hmm.transmat_
    b = hmm.emissionprob_
    t1 = [np.full(3, 1 / 3) * b[:, y[0]]]
    for o in y[1:]:
        t1.append((t1[-1][:, None] * a).max(axis=0) * b[:, o])
    np.testing.assert_allclose(t1[0], [0.0333, 0.2664, 0.1332], rtol=2e-3)  # thesis: pi = 0.333
    # The thesis' V(S2 -> S3, O2) = 0.041958 uses its slipped 0.2331; with 0.2664 it is 0.047952.
    assert t1[1][2] == pytest.approx(0.2664 * 0.3 * 0.6, rel=2e-3)
    np.testing.assert_array_equal([int(np.argmax(col)) for col in t1], thesis_path)
    # Here the filter's per-step best state happens to coincide with the thesis' table.
    np.testing.assert_array_equal(hmm.filter_proba(y).argmax(axis=1), thesis_path)


def test_ties_go_to_lower_index():
    hmm = MoodHMM()
    # No evidence at all and 0.5/0.5 transitions: every path ties; the answer is all positive.
    obs = np.full(12, MISSING)
    np.testing.assert_array_equal(hmm.viterbi(obs), np.zeros(12))
    np.testing.assert_array_equal(hmm.viterbi(np.tile(obs, (300, 1))), np.zeros((300, 12)))
    # A symmetric model where the first step's symbol is equally likely in both states.
    sym = DiscreteHMM([0.5, 0.5], [[0.5, 0.3, 0.2], [0.5, 0.2, 0.3]], [[0.9, 0.1], [0.1, 0.9]])
    obs = np.array([0, 0, 0])
    best, path, _, _ = _brute_force(sym, obs, None)
    np.testing.assert_array_equal(sym.viterbi(obs), path)
    np.testing.assert_array_equal(path, [0, 0, 0])
    # Negative evidence at the end only: the whole tied prefix follows the last state.
    obs = np.array([0, 0, 2])
    best, path, _, _ = _brute_force(sym, obs, None)
    np.testing.assert_array_equal(sym.viterbi(obs), path)
    np.testing.assert_array_equal(path, [1, 1, 1])


def test_cross_check_hmmlearn_constant_transitions():
    hmmlearn = pytest.importorskip("hmmlearn.hmm")
    rng = np.random.default_rng(SEED)
    for k in (2, 3):
        for trial in range(3):
            start, emit = _random_model(rng, k, 10)
            trans = rng.dirichlet(np.ones(k) * 2, size=k)
            ours = DiscreteHMM(start, emit, trans)
            ref = hmmlearn.CategoricalHMM(n_components=k, n_features=10, init_params="", params="")
            ref.startprob_, ref.transmat_, ref.emissionprob_ = start, trans, emit
            x = rng.integers(0, 10, 2000)
            logp_ref, states_ref = ref.decode(x.reshape(-1, 1))  # hmmlearn wants (n, 1)
            logp, states = ours.decode(x)
            assert logp == pytest.approx(logp_ref, rel=1e-10)
            # Paths may differ only where several paths are exactly as likely (for example x, 1, 0, x versus
            # x, 0, 1, x over two equal symbols): hmmlearn breaks such ties by rounding noise, we by rule.
            assert ours.log_joint(x, states_ref) == pytest.approx(logp, abs=1e-8)
            assert (states == states_ref).mean() > 0.9
            assert ours.score(x) == pytest.approx(ref.score(x.reshape(-1, 1)), rel=1e-10)
            np.testing.assert_allclose(ours.predict_proba(x), ref.predict_proba(x.reshape(-1, 1)), atol=1e-8)
            # Batched: hmmlearn's lengths = our rows.
            xb = rng.integers(0, 10, (5, 60))
            lb_ref, sb_ref = ref.decode(xb.reshape(-1, 1), lengths=[60] * 5)
            lb, sb = ours.decode(xb)
            assert lb.sum() == pytest.approx(lb_ref, rel=1e-10)
            np.testing.assert_allclose(ours.log_joint(xb, sb_ref.reshape(5, 60)), lb, atol=1e-8)


def test_mood_hmm_thesis_parameters_and_hmmlearn():
    hmmlearn = pytest.importorskip("hmmlearn.hmm")
    hmm = MoodHMM()
    np.testing.assert_allclose(hmm.emissionprob_, thesis.EMISSIONS)
    np.testing.assert_allclose(hmm.startprob_, thesis.START_PROB)
    a = np.array([[0.95, 0.05], [0.1, 0.9]])
    ref = hmmlearn.CategoricalHMM(n_components=2, n_features=10, init_params="", params="")
    ref.startprob_, ref.transmat_, ref.emissionprob_ = thesis.START_PROB, a, thesis.EMISSIONS
    x = np.random.default_rng(SEED).integers(0, 10, 5000)
    logp_ref, s_ref = ref.decode(x.reshape(-1, 1))
    logp, s = hmm.decode(x, transitions=a)
    np.testing.assert_array_equal(s, s_ref)
    assert logp == pytest.approx(logp_ref, rel=1e-10)


def test_overridden_parameters():
    em = np.tile(np.arange(1, 11, dtype=float), (2, 1))
    em[1] = em[1][::-1]
    hmm = MoodHMM(emissions=em, start=[0.9, 0.1])
    np.testing.assert_allclose(hmm.emissionprob_.sum(axis=1), 1.0)
    np.testing.assert_allclose(hmm.startprob_, [0.9, 0.1])
    np.testing.assert_array_equal(hmm.viterbi(np.array([9, 9, 0, 0])), [0, 0, 1, 1])


@pytest.mark.parametrize("n", [1, 2, 33, 64, 65, 1000, 40001])
def test_scan_equals_plain_recursion_long(n):
    """The scanned two-state Viterbi/filter/smoother equal the plain recursion, switch-favouring steps,
    exact ties and missing observations included."""
    rng = np.random.default_rng(SEED + n)
    start, emit = _random_model(rng, 2, 10)
    hmm = DiscreteHMM(start, emit)
    obs = rng.integers(-1, 10, (2, n))
    obs[:, rng.random(n) < 0.1] = MISSING
    trans = rng.dirichlet(np.ones(2) * 0.8, size=(2, n, 2))
    trans[:, rng.random(n) < 0.1] = 0.5  # exact ties on missing + uniform steps
    prep = hmm._prepare(obs, trans)
    plain = hmm._viterbi_loop(prep)
    scanned, score = hmm._viterbi2_scan(prep, with_score=True)
    np.testing.assert_array_equal(scanned, plain)
    np.testing.assert_array_equal(hmm._viterbi2_loop(prep), plain)
    np.testing.assert_allclose(score, hmm._path_log_prob(prep, plain), rtol=1e-12, atol=1e-8)
    fa, la = hmm._forward_loop(prep)
    fb, lb = hmm._forward2_scan(prep)
    np.testing.assert_allclose(fb, fa, atol=1e-12)
    np.testing.assert_allclose(lb, la, rtol=1e-12)
    np.testing.assert_allclose(hmm._backward2_scan(prep), hmm._backward_loop(prep), atol=1e-12)
    # Constant transitions (the scalar fast path), sticky and switch-favouring.
    for a in ([[0.9, 0.1], [0.3, 0.7]], [[0.2, 0.8], [0.6, 0.4]]):
        prep = hmm._prepare(obs[:1], np.array(a))
        plain = hmm._viterbi_loop(prep)
        scanned, score = hmm._viterbi2_scan(prep, with_score=True)
        np.testing.assert_array_equal(scanned, plain)
        np.testing.assert_allclose(score, hmm._path_log_prob(prep, plain), rtol=1e-12, atol=1e-8)


def test_masked_observations_are_missing():
    rng = np.random.default_rng(SEED)
    hmm = MoodHMM()
    obs = rng.integers(0, 10, 40)
    mask = rng.random(40) < 0.3
    masked = np.ma.MaskedArray(obs, mask=mask)
    explicit = np.where(mask, MISSING, obs)
    face = rng.dirichlet(np.ones(7), size=40)
    np.testing.assert_array_equal(hmm.viterbi(masked, face=face), hmm.viterbi(explicit, face=face))
    np.testing.assert_allclose(hmm.filter(masked, face=face), hmm.filter(explicit, face=face))
    # A missing step carries no evidence: the filter only propagates through the transition.
    p = hmm.filter(np.array([1, MISSING]), transitions=np.array([[0.8, 0.2], [0.3, 0.7]]))
    assert p[1] == pytest.approx(p[0] * 0.8 + (1 - p[0]) * 0.3)


def _fer(cls, conf):
    row = np.full(7, (1 - conf) / 6)
    row[cls] = conf
    return row


def test_face_transitions_window_by_hand():
    happy, surprise, sad, angry, neutral = 3, 5, 4, 0, 6
    face = np.array(
        [
            _fer(happy, 0.8),
            _fer(surprise, 0.6),
            _fer(neutral, 0.9),
            _fer(sad, 0.7),
            np.zeros(7),  # no face
            _fer(angry, 0.5),
            np.zeros(7),
            np.zeros(7),
        ]
    )
    a_pp, a_nn = face_transition_probs(face, window=3, min_prob=1e-3)
    np.testing.assert_allclose(a_pp, [0.8, 0.7, 0.7, 0.6, 0.5, 0.5, 0.5, 0.5])
    np.testing.assert_allclose(a_nn, [0.5, 0.5, 0.5, 0.7, 0.7, 0.6, 0.5, 0.5])
    hmm = MoodHMM(window=3)
    t = hmm.transitions(face)
    assert t.shape == (8, 2, 2)
    np.testing.assert_allclose(t.sum(axis=-1), 1.0)
    np.testing.assert_allclose(t[1], [[0.7, 0.3], [0.5, 0.5]])
    np.testing.assert_allclose(t[3], [[0.6, 0.4], [0.3, 0.7]])
    # No face or neutral only: 0.5/0.5; a fully confident face is clipped away from 1.
    np.testing.assert_allclose(hmm.transitions(np.zeros((4, 7))), 0.5)
    sure = hmm.transitions(np.tile(np.eye(7)[happy], (2, 1)))
    np.testing.assert_allclose(sure[1], [[1 - 1e-3, 1e-3], [0.5, 0.5]])
    # Batched faces.
    tb = hmm.transitions(np.stack([face, face[::-1]]))
    assert tb.shape == (2, 8, 2, 2)
    np.testing.assert_allclose(tb[0], t)


def test_face_drives_the_mood():
    hmm = MoodHMM()
    n = 60
    obs = np.full(n, MISSING)  # no body evidence: the face alone decides
    face = np.array([_fer(3, 0.9)] * 30 + [_fer(4, 0.9)] * 30)
    path = hmm.viterbi(obs, face=face)
    assert (path[5:30] == 0).all() and (path[40:] == 1).all()
    p = hmm.filter(obs, face=face)
    assert (p[20:30] > 0.8).all() and (p[45:] < 0.2).all()


def test_online_filter_equals_batch():
    rng = np.random.default_rng(SEED)
    hmm = MoodHMM()
    n = 300
    obs = rng.integers(-1, 10, n)
    face = rng.dirichlet(np.ones(7) * 0.4, size=n)
    face[rng.random(n) < 0.3] = 0.0  # no face
    batch = hmm.filter(obs, face=face)
    online = hmm.online()
    got = [online.step(int(o), None if not f.any() else f) for o, f in zip(obs, face)]
    np.testing.assert_allclose(got, batch, atol=1e-12)
    assert online.n_steps == n
    online.reset()
    assert online.step(int(obs[0]), face[0] if face[0].any() else None) == pytest.approx(batch[0])
    # The generic online filter too.
    a3 = [[0.8, 0.1, 0.1], [0.2, 0.7, 0.1], [0.1, 0.1, 0.8]]
    gen = DiscreteHMM(*_random_model(rng, 3, 10), transmat=a3)
    of = gen.online()
    out = np.array([of.step(int(o)) for o in obs])
    np.testing.assert_allclose(out, gen.filter_proba(obs), atol=1e-12)
    assert of.log_likelihood == pytest.approx(gen.score(obs), rel=1e-12)


@pytest.mark.parametrize(
    "obs, match",
    [
        (np.array([0, 10, 1]), r"obs\[1\] = 10 is out of range"),
        (np.array([0, -2]), r"obs\[1\] = -2 is out of range"),
        (np.array([0.0, 1.5]), r"obs\[1\] = 1.5 is not an integer"),
        (np.array([0.0, np.nan]), r"obs\[1\] = nan is not an integer"),
        (np.array([[0, 1], [2, 11]]), r"obs\[1, 1\] = 11"),
        (np.array(3), "scalar"),
        (np.zeros(0, dtype=int), "at least one step"),
        (np.array([True, False]), "dtype bool"),
        (np.array(["a", "b"]), "dtype"),
    ],
)
def test_bad_obs(obs, match):
    with pytest.raises(MalformedInputError, match=match):
        MoodHMM().viterbi(obs)


def test_bad_face_and_transitions():
    hmm = MoodHMM()
    obs = np.zeros(4, dtype=int)
    face = np.full((4, 7), 1 / 7)
    bad = face.copy()
    bad[2, 3] = np.nan
    with pytest.raises(MalformedInputError, match=r"face\[2, 3\] is nan"):
        hmm.filter(obs, face=bad)
    with pytest.raises(MalformedInputError, match=r"face must have shape"):
        hmm.viterbi(obs, face=np.zeros((4, 6)))
    with pytest.raises(MalformedInputError, match=r"face has 3 steps"):
        hmm.viterbi(obs, face=face[:3])
    with pytest.raises(MalformedInputError, match=r"sums to"):
        hmm.viterbi(obs, face=face * 3)
    neg = face.copy()
    neg[0, 0] = -0.1
    with pytest.raises(MalformedInputError, match=r"face\[0, 0\]"):
        hmm.transitions(neg)
    with pytest.raises(MalformedInputError, match="not both"):
        hmm.viterbi(obs, face=face, transitions=np.eye(2))
    with pytest.raises(MalformedInputError, match=r"transitions\[1, 0\] row sums to"):
        hmm.viterbi(obs, transitions=np.array([[[0.5, 0.5], [0.5, 0.5]]] + [[[0.7, 0.7], [0.5, 0.5]]] * 3))
    with pytest.raises(MalformedInputError, match="transitions has 3 steps"):
        hmm.filter(obs, transitions=np.full((3, 2, 2), 0.5))
    with pytest.raises(MalformedInputError, match="transitions must have shape"):
        hmm.filter(obs, transitions=np.full((4, 3, 3), 1 / 3))
    with pytest.raises(MalformedInputError, match="batch shape"):
        hmm.filter(np.zeros((2, 4), dtype=int), transitions=np.full((3, 4, 2, 2), 0.5))
    with pytest.raises(MalformedInputError, match="emissions must have shape"):
        MoodHMM(emissions=np.ones((2, 9)))
    with pytest.raises(MalformedInputError, match=r"emissions\[0, 1\]"):
        MoodHMM(emissions=np.array([[0.1, np.nan] + [0.1] * 8, [0.1] * 10]))
    with pytest.raises(MalformedInputError, match=r"startprob\[1\]"):
        MoodHMM(start=[0.5, -0.5])
    with pytest.raises(MalformedInputError, match="window"):
        MoodHMM(window=0)
    with pytest.raises(MalformedInputError, match="min_prob"):
        MoodHMM(min_prob=0.0)
    with pytest.raises(MalformedInputError, match="out of range"):
        hmm.online().step(12)
    with pytest.raises(MalformedInputError, match="face"):
        hmm.online().step(1, np.array([np.nan] * 7))


def test_no_nan_with_extreme_inputs():
    """Zero probabilities (floored), certain faces and long runs of one symbol never give NaN."""
    hmm = MoodHMM(emissions=np.array([[1.0] + [0.0] * 9, [0.0] * 9 + [1.0]]))
    obs = np.array([0] * 50 + [9] * 50 + [MISSING] * 10)
    face = np.tile(np.eye(7)[3], (110, 1))
    for result in (hmm.filter(obs, face=face), hmm.predict_proba(obs, face=face)):
        assert np.isfinite(result).all()
    logp, path = hmm.decode(obs, face=face)
    assert np.isfinite(logp)
    assert (path[:50] == 0).all() and (path[50:100] == 1).all()


# ---------------------------------------------------------------------------------------------------- fusion


def _face_rows(rng, n, p_none=0.2):
    """Random FER rows (n, 7): a peaked softmax per step, all-zero ('no face') with probability p_none."""
    f = rng.dirichlet(np.full(7, 0.4), size=n)
    f[rng.random(n) < p_none] = 0.0
    return f


def _fusion_reference_loglik(hmm, obs, face):
    """Per-step tempered log-likelihoods (N, 2), written out from the class docstring's formula."""
    g = face_symbols(face)
    out = np.zeros((len(obs), 2))
    for n in range(len(obs)):
        for x in (0, 1):
            if obs[n] >= 0:
                out[n, x] += hmm.body_weight * np.log(hmm.body_emissions_[x, obs[n]])
            if g[n] >= 0:
                out[n, x] += hmm.face_weight * np.log(hmm.face_emissions_[x, g[n]])
    return out


def test_face_symbols_groups_and_no_face():
    face = np.zeros((5, 7))
    face[0, 3] = 1.0  # happy
    face[1, 5] = 0.9  # surprise (a row may sum to less than 1: only its top class counts)
    face[1, 6] = 0.1
    face[2, [0, 4]] = [0.7, 0.3]  # angry
    face[3, 6] = 1.0  # neutral
    np.testing.assert_array_equal(face_symbols(face), [0, 0, 1, 2, MISSING])
    for c in thesis.NEGATIVE_EMOTIONS:
        assert face_symbols(np.eye(7)[[c]])[0] == 1
    with pytest.raises(MalformedInputError, match="finite"):
        face_symbols(np.full((2, 7), np.nan))


def _check_fusion_against_brute_force(hmm, obs, face, ll):
    """Filter, Viterbi and online filter of a fusion model against references built from its log-likelihoods."""
    n = len(obs)
    a = hmm.transmat_
    # Forward algorithm with the tempered likelihoods.
    post, ref = hmm.startprob_ * np.exp(ll[0]), []
    post /= post.sum()
    ref.append(post[0])
    for t in range(1, n):
        post = (post @ a) * np.exp(ll[t])
        post /= post.sum()
        ref.append(post[0])
    np.testing.assert_allclose(hmm.filter(obs, face), ref, atol=1e-12)
    # Viterbi against enumeration of all 2^n paths (ties: reversed-lexicographic smallest).
    paths = _all_paths(2, n)
    score = np.log(hmm.startprob_)[paths[:, 0]] + ll[np.arange(n), paths].sum(axis=1)
    score += np.log(a)[paths[:, :-1], paths[:, 1:]].sum(axis=1)
    best = score.max()
    tied = [tuple(p[::-1]) for p, sc in zip(paths, score) if sc >= best - hmm._hmm.tie_tol]
    np.testing.assert_array_equal(hmm.viterbi(obs, face), np.array(min(tied)[::-1]))
    # Online, one step at a time.
    online = hmm.online()
    got = [online.step(int(o), f if f.any() else None) for o, f in zip(obs, face)]
    np.testing.assert_allclose(got, ref, atol=1e-12)
    assert online.n_steps == n


def test_fusion_filter_and_viterbi_equal_brute_force():
    rng = np.random.default_rng(SEED)
    for trial in range(25):
        hmm = MoodFusionHMM(
            rng.dirichlet(np.ones(10), size=2),
            rng.dirichlet(np.ones(3), size=2),
            body_weight=float(rng.uniform(0.05, 1.0)),
            face_weight=float(rng.uniform(0.05, 1.0)),
            switch_prob=float(rng.uniform(0.01, 0.5)),
        )
        n = int(rng.integers(1, 9))
        obs = rng.integers(-1, 10, n)
        face = _face_rows(rng, n)
        ll = _fusion_reference_loglik(hmm, obs, face)
        np.testing.assert_allclose(hmm.log_likelihoods(obs, face), ll, atol=1e-12)
        _check_fusion_against_brute_force(hmm, obs, face, ll)


def test_fusion_batched_long_and_missing():
    rng = np.random.default_rng(SEED + 1)
    hmm = MoodFusionHMM()
    obs = rng.integers(-1, 10, (3, 400))
    face = _face_rows(rng, 3 * 400).reshape(3, 400, 7)
    batched = hmm.filter(obs, face)
    path = hmm.viterbi(obs, face)
    assert batched.shape == (3, 400) and path.shape == (3, 400) and path.dtype == np.int8
    for b in range(3):
        np.testing.assert_allclose(batched[b], hmm.filter(obs[b], face[b]), atol=1e-12)
        np.testing.assert_array_equal(path[b], hmm.viterbi(obs[b], face[b]))
    post = hmm.predict_proba(obs[0], face[0])
    np.testing.assert_allclose(post.sum(axis=-1), 1.0)
    assert np.isfinite(hmm.score(obs[0], face[0]))
    # No observation at all: the filter stays at the start distribution; masked == MISSING.
    np.testing.assert_allclose(hmm.filter(np.full(50, MISSING)), 0.5)
    masked = np.ma.masked_array(obs[0], mask=obs[0] == 3)
    np.testing.assert_allclose(hmm.filter(masked, face[0]), hmm.filter(np.where(obs[0] == 3, -1, obs[0]), face[0]))


def test_fusion_channels_add_up_and_face_group_moves_the_mood():
    hmm = MoodFusionHMM()
    happy, sad = np.eye(7)[3], np.eye(7)[4]
    assert hmm.filter(np.full(30, MISSING), np.tile(happy, (30, 1)))[-1] > 0.9
    assert hmm.filter(np.full(30, MISSING), np.tile(sad, (30, 1)))[-1] < 0.1
    # State B favours positive (thesis row: 0.368 vs 0.068); with a sad face the two channels compete.
    b_only = hmm.filter(np.full(30, 1))[-1]
    both = hmm.filter(np.full(30, 1), np.tile(sad, (30, 1)))[-1]
    face_only = hmm.filter(np.full(30, MISSING), np.tile(sad, (30, 1)))[-1]
    assert face_only < both < b_only and b_only > 0.5
    ll = hmm.log_likelihoods(np.array([1]), sad[None])[0]
    lb = hmm.log_likelihoods(np.array([1]))[0]
    lf = hmm.log_likelihoods(np.array([MISSING]), sad[None])[0]
    np.testing.assert_allclose(ll, lb + lf)  # log-likelihoods of the two channels add


def test_fusion_fit_counts_tables_and_run_lengths():
    rng = np.random.default_rng(SEED + 2)
    table = np.array([[0.6, 0.1, 0.3], [0.05, 0.65, 0.3]])
    obs_l, face_l, mood_l = [], [], []
    for _ in range(6):
        moods = np.repeat(rng.integers(0, 2, 40), 50)  # runs of 5 s (switches where two runs differ)
        body = np.repeat(rng.integers(0, 10, 200), 10)  # body runs of 10 steps
        groups = np.array([rng.choice(3, p=table[m]) for m in moods[::4]]).repeat(4)  # face runs of 4
        face = np.zeros((2000, 7))
        face[np.arange(2000), np.array([3, 4, 6])[groups]] = 1.0
        obs_l.append(body)
        face_l.append(face)
        mood_l.append(moods)
    hmm = MoodFusionHMM.fit(obs_l, face_l, mood_l, smoothing=0.0)
    np.testing.assert_allclose(hmm.face_emissions_, table, atol=0.03)
    # Equal neighbours merge runs: mean run = run / (1 - P(same symbol again)).
    assert hmm.body_weight == pytest.approx(0.9 / 10, rel=0.1)
    p_same = (table**2).sum(axis=1).mean()
    assert hmm.face_weight == pytest.approx((1 - p_same) / 4, rel=0.15)
    n_switch = sum(int(np.count_nonzero(np.diff(m))) for m in mood_l)
    assert hmm.switch_prob == pytest.approx(n_switch / (6 * 1999))
    np.testing.assert_array_equal(hmm.body_emissions_, MoodFusionHMM().body_emissions_)  # thesis rows kept


def test_fusion_bad_input():
    with pytest.raises(MalformedInputError, match="body_weight"):
        MoodFusionHMM(body_weight=1.5)
    with pytest.raises(MalformedInputError, match="face_weight"):
        MoodFusionHMM(face_weight=-0.1)
    with pytest.raises(MalformedInputError, match="switch_prob"):
        MoodFusionHMM(switch_prob=0.0)
    with pytest.raises(MalformedInputError, match="face_emissions"):
        MoodFusionHMM(face_emissions=np.ones((2, 7)))
    with pytest.raises(MalformedInputError, match="body_emissions"):
        MoodFusionHMM(body_emissions=np.ones((3, 10)))
    hmm = MoodFusionHMM()
    with pytest.raises(MalformedInputError, match="steps"):
        hmm.filter(np.zeros(5, dtype=int), np.zeros((4, 7)))
    with pytest.raises(MalformedInputError, match="out of range"):
        hmm.viterbi(np.array([0, 10]))
    with pytest.raises(MalformedInputError, match="equally many"):
        MoodFusionHMM.fit([np.zeros(3, dtype=int)], [], [np.zeros(3, dtype=int)])
    with pytest.raises(MalformedInputError, match="recording 0"):
        MoodFusionHMM.fit([np.zeros(3, dtype=int)], [np.zeros((3, 7))], [np.full(3, 2)])


def _calibration_data(rng, n_rec, n, w_body, q):
    """Recordings whose true conditional model is a MoodFusionHMM with known weights.

    Moods: a chain switching with probability ``q``, start 0.5/0.5. Body: i.i.d. per step, symbol 0 or 1 with
    log-odds ``w_body * logit(0.9)`` (the model's body table is 0.9/0.1, so weight ``w_body`` is exact).
    Face: i.i.d. groups from ``face_table`` (weight 1 is exact), no face on 20 % of the steps.
    """
    face_table = np.array([[0.6, 0.1, 0.3], [0.1, 0.6, 0.3]])
    p_body = 1.0 / (1.0 + np.exp(-w_body * np.log(9.0)))
    obs_l, face_l, mood_l = [], [], []
    for _ in range(n_rec):
        m = np.empty(n, dtype=np.intp)
        m[0] = rng.integers(0, 2)
        flips = rng.random(n) < q
        for k in range(1, n):
            m[k] = m[k - 1] ^ flips[k]
        body = np.where(rng.random(n) < p_body, m, 1 - m)  # symbol == mood with probability p_body
        u = rng.random(n)
        groups = np.where(u < face_table[m, 0], 0, np.where(u < face_table[m, 0] + face_table[m, 1], 1, 2))
        face = np.zeros((n, 7))
        face[np.arange(n), np.array([3, 4, 6])[groups]] = 1.0
        face[rng.random(n) < 0.2] = 0.0
        obs_l.append(body)
        face_l.append(face)
        mood_l.append(m)
    body_table = np.zeros((2, 10))
    body_table[0, :2] = [0.9, 0.1]
    body_table[1, :2] = [0.1, 0.9]
    return obs_l, face_l, mood_l, body_table, face_table


def test_fusion_fit_calibrate_recovers_the_true_weights():
    rng = np.random.default_rng(SEED + 3)
    w_body, q = 0.3, 0.02
    obs_l, face_l, mood_l, body_table, face_table = _calibration_data(rng, 10, 2000, w_body, q)
    counted = MoodFusionHMM.fit(obs_l, face_l, mood_l, body_emissions=body_table, smoothing=0.0)
    # The run-length rule is wrong here: i.i.d. observations have runs of about 2 steps.
    assert counted.body_weight > 0.4 and counted.face_weight < 0.65
    cal = MoodFusionHMM.fit(obs_l, face_l, mood_l, body_emissions=body_table, smoothing=0.0, calibrate=True)
    assert cal.body_weight == pytest.approx(w_body, rel=0.12)
    assert cal.face_weight > 0.85  # the true 1 (the upper bound)
    assert cal.switch_prob == counted.switch_prob  # counted unless calibrate_switch
    np.testing.assert_array_equal(cal.face_emissions_, counted.face_emissions_)
    info = cal.fit_info_
    assert info["calibrated"] and not counted.fit_info_["calibrated"]
    assert counted.fit_info_["counted"] == info["counted"] == {
        "body_weight": counted.body_weight,
        "face_weight": counted.face_weight,
        "switch_prob": counted.switch_prob,
    }
    ll_cal = cal.calibration_log_lik(obs_l, face_l, mood_l)
    ll_counted = counted.calibration_log_lik(obs_l, face_l, mood_l)
    assert info["log_lik"] == pytest.approx(ll_cal) and info["log_lik_counted"] == pytest.approx(ll_counted)
    assert ll_cal > ll_counted
    # The objective written out: mean log P(true mood | obs so far) from the filter, recording by recording.
    p_pos = [cal.filter(o, f) for o, f in zip(obs_l, face_l)]
    ref = np.concatenate([np.log(np.where(m == 0, p, 1 - p)) for p, m in zip(p_pos, mood_l)]).mean()
    assert ll_cal == pytest.approx(ref, rel=1e-12)
    # The true model scores at least as well as the calibrated one, up to the search tolerance / sampling.
    true = MoodFusionHMM(body_table, face_table, body_weight=w_body, face_weight=1.0, switch_prob=q)
    assert true.calibration_log_lik(obs_l, face_l, mood_l) == pytest.approx(ll_cal, abs=2e-3)
    # A local perturbation never beats the calibrated optimum (it is a maximum, not just an improvement).
    for db, df in ((1.1, 1.0), (0.9, 1.0), (1.0, 0.9)):
        h = MoodFusionHMM(
            body_table,
            cal.face_emissions_,
            body_weight=cal.body_weight * db,
            face_weight=min(1.0, cal.face_weight * df),
            switch_prob=cal.switch_prob,
        )
        assert h.calibration_log_lik(obs_l, face_l, mood_l) <= ll_cal + 1e-12


def test_fusion_fit_calibrate_switch_recovers_the_switch_rate():
    rng = np.random.default_rng(SEED + 4)
    w_body, q = 0.3, 0.02
    obs_l, face_l, mood_l, body_table, _ = _calibration_data(rng, 10, 2000, w_body, q)
    cal = MoodFusionHMM.fit(
        obs_l, face_l, mood_l, body_emissions=body_table, smoothing=0.0, calibrate=True, calibrate_switch=True
    )
    assert cal.switch_prob == pytest.approx(q, rel=0.3)
    assert cal.body_weight == pytest.approx(w_body, rel=0.12) and cal.face_weight > 0.85


def test_fusion_fit_calibrate_bad_input():
    obs, face, moods = [np.zeros(5, dtype=int)], [np.zeros((5, 7))], [np.zeros(5, dtype=int)]
    with pytest.raises(MalformedInputError, match="calibrate must be True or False"):
        MoodFusionHMM.fit(obs, face, moods, calibrate="yes")
    with pytest.raises(MalformedInputError, match="calibrate_switch must be True or False"):
        MoodFusionHMM.fit(obs, face, moods, calibrate=True, calibrate_switch=1)
    with pytest.raises(MalformedInputError, match="needs calibrate=True"):
        MoodFusionHMM.fit(obs, face, moods, calibrate_switch=True)
    with pytest.raises(MalformedInputError, match="recording 0"):
        MoodFusionHMM.fit(obs, face, [np.full(5, 3)], calibrate=True)
    hmm = MoodFusionHMM()
    with pytest.raises(MalformedInputError, match="equally many"):
        hmm.calibration_log_lik(obs, [], moods)
    with pytest.raises(MalformedInputError, match="recording 0"):
        hmm.calibration_log_lik(obs, face, [np.full(5, 2)])
    with pytest.raises(MalformedInputError, match="recording 0"):
        hmm.calibration_log_lik(obs, face, [np.zeros(4, dtype=int)])
    # No evidence at all: the weights do not matter, the fit still returns finite in-range parameters.
    h = MoodFusionHMM.fit([np.full(20, -1)], [np.zeros((20, 7))], [np.zeros(20, dtype=int)], calibrate=True)
    assert 0 < h.body_weight <= 1 and 0 < h.face_weight <= 1 and np.isfinite(h.fit_info_["log_lik"])


# ---------------------------------------------------------------------------------------------------------
# Face symbols with confidence bins: (group, bin of the top-class score)
# ---------------------------------------------------------------------------------------------------------

EDGES = (0.6, 0.9)


def _ref_face_symbol(row, edges):
    """(group, bin) symbol of one FER row, written out: group of the top class, bin = edges <= top score."""
    if row.max() <= 0:
        return MISSING
    top = int(np.argmax(row))
    group = 0 if top in thesis.POSITIVE_EMOTIONS else 1 if top in thesis.NEGATIVE_EMOTIONS else 2
    return group * (len(edges) + 1) + sum(1 for e in edges if row.max() >= e)


def test_face_symbols_confidence_bins_at_the_edges():
    cls_ = {"happy": 3, "surprise": 5, "angry": 0, "sad": 4, "neutral": 6}
    cases = [  # (top class, top score, expected symbol with edges 0.6, 0.9)
        ("happy", 0.5, 0),
        ("happy", np.nextafter(0.6, 0.0), 0),
        ("happy", 0.6, 1),  # on an edge: the upper bin
        ("surprise", 0.89, 1),
        ("happy", 0.9, 2),
        ("happy", 1.0, 2),
        ("angry", 0.4, 3),
        ("sad", 0.6, 4),
        ("angry", 0.95, 5),
        ("neutral", 0.3, 6),
        ("neutral", 0.75, 7),
        ("neutral", 0.9, 8),
    ]
    face = np.zeros((len(cases) + 1, 7))
    for i, (c, p, _) in enumerate(cases):
        face[i, cls_[c]] = p
        other = 1 if c == "neutral" else 6  # the rest of the mass on one lower class
        face[i, other] = min(1.0 - p, p * 0.99)
    want = [w for *_, w in cases] + [MISSING]  # last row: no face
    np.testing.assert_array_equal(face_symbols(face, EDGES), want)
    np.testing.assert_array_equal(face_symbols(face, EDGES), [_ref_face_symbol(r, EDGES) for r in face])
    # No bins (None or ()): the plain groups, i.e. the symbol // K.
    g = face_symbols(face)
    np.testing.assert_array_equal(face_symbols(face, ()), g)
    np.testing.assert_array_equal(np.where(g == MISSING, MISSING, np.array(want) // 3), g)
    # One edge: two bins per group; batched shapes are kept.
    ref_one = [_ref_face_symbol(r, (0.9,)) for r in face]
    np.testing.assert_array_equal(face_symbols(face[None], [0.9])[0], ref_one)
    for bad in ((0.9, 0.6), (0.5, 0.5), (0.0, 0.5), (0.5, 1.0), ("x",), 0.5):
        with pytest.raises(MalformedInputError, match="confidence_bins"):
            face_symbols(face, bad)


def test_fusion_confidence_bins_equal_brute_force():
    rng = np.random.default_rng(SEED + 5)
    for trial in range(20):
        k = int(rng.integers(2, 4))
        edges = tuple(np.sort(rng.uniform(0.2, 0.95, k - 1)).round(3))
        if len(set(edges)) < len(edges):
            continue
        hmm = MoodFusionHMM(
            rng.dirichlet(np.ones(10), size=2),
            rng.dirichlet(np.ones(3 * k), size=2),
            body_weight=float(rng.uniform(0.05, 1.0)),
            face_weight=float(rng.uniform(0.05, 1.0)),
            switch_prob=float(rng.uniform(0.01, 0.5)),
            confidence_bins=edges,
        )
        assert hmm.face_emissions_.shape == (2, 3 * k) and hmm.n_face_symbols == 3 * k
        n = int(rng.integers(1, 9))
        obs = rng.integers(-1, 10, n)
        face = _face_rows(rng, n)
        sym = [_ref_face_symbol(r, edges) for r in face]
        ll = np.zeros((n, 2))
        for t in range(n):
            for x in (0, 1):
                if obs[t] >= 0:
                    ll[t, x] += hmm.body_weight * np.log(hmm.body_emissions_[x, obs[t]])
                if sym[t] >= 0:
                    ll[t, x] += hmm.face_weight * np.log(hmm.face_emissions_[x, sym[t]])
        np.testing.assert_allclose(hmm.log_likelihoods(obs, face), ll, atol=1e-12)
        _check_fusion_against_brute_force(hmm, obs, face, ll)


def test_fusion_confidence_bins_uninformative_split_equals_groups():
    """Splitting each group's probability evenly over the bins leaves every likelihood ratio unchanged."""
    rng = np.random.default_rng(SEED + 6)
    plain = MoodFusionHMM(body_weight=0.3, face_weight=0.4)
    split = MoodFusionHMM(
        face_emissions=np.repeat(plain.face_emissions_, 3, axis=1) / 3,
        body_weight=0.3,
        face_weight=0.4,
        confidence_bins=EDGES,
    )
    obs = rng.integers(-1, 10, 300)
    face = _face_rows(rng, 300)
    np.testing.assert_allclose(split.filter(obs, face), plain.filter(obs, face), atol=1e-12)
    np.testing.assert_array_equal(split.viterbi(obs, face), plain.viterbi(obs, face))
    # A mood-dependent split does change the result (the bins are really used).
    table = np.repeat(plain.face_emissions_, 3, axis=1) * np.array([[0.1, 0.3, 0.6] * 3, [0.6, 0.3, 0.1] * 3])
    informative = MoodFusionHMM(face_emissions=table, body_weight=0.3, face_weight=0.4, confidence_bins=EDGES)
    assert np.abs(informative.filter(obs, face) - plain.filter(obs, face)).max() > 1e-3


def test_fusion_fit_counts_confidence_bin_symbols():
    rng = np.random.default_rng(SEED + 7)
    # P(group, bin | mood), columns group * 3 + bin, bins [0, 0.6), [0.6, 0.9), [0.9, 1].
    table = np.array(
        [
            [0.05, 0.15, 0.5, 0.04, 0.02, 0.01, 0.08, 0.1, 0.05],
            [0.01, 0.03, 0.01, 0.2, 0.2, 0.3, 0.1, 0.1, 0.05],
        ]
    )
    score_of_bin = np.array([0.45, 0.75, 0.97])
    cls_of_group = np.array([3, 4, 6])
    obs_l, face_l, mood_l = [], [], []
    for _ in range(4):
        moods = np.repeat(rng.integers(0, 2, 50), 40)
        syms = np.array([rng.choice(9, p=table[m]) for m in moods])
        face = np.zeros((moods.size, 7))
        face[np.arange(moods.size), cls_of_group[syms // 3]] = score_of_bin[syms % 3]
        face[np.arange(moods.size), 1 + (cls_of_group[syms // 3] == 1)] = 0.01  # a small second class
        face[rng.random(moods.size) < 0.1] = 0.0  # no face: not counted
        obs_l.append(rng.integers(0, 10, moods.size))
        face_l.append(face)
        mood_l.append(moods)
    hmm = MoodFusionHMM.fit(obs_l, face_l, mood_l, smoothing=0.0, confidence_bins=EDGES)
    assert hmm.confidence_bins == EDGES and hmm.face_emissions_.shape == (2, 9)
    np.testing.assert_allclose(hmm.face_emissions_, table, atol=0.03)
    # Exact counts with Laplace smoothing: face_emissions_ = (count + s) / (total + 9 s) per mood.
    counts = np.zeros((2, 9))
    for f, m in zip(face_l, mood_l):
        s = face_symbols(f, EDGES)
        np.add.at(counts, (m[s >= 0], s[s >= 0]), 1.0)
    smoothed = MoodFusionHMM.fit(obs_l, face_l, mood_l, smoothing=1.0, confidence_bins=EDGES)
    want = (counts + 1) / (counts + 1).sum(axis=1, keepdims=True)
    np.testing.assert_allclose(smoothed.face_emissions_, want)
    # Summing the bins gives the group table of the fit without bins (same counts, same recordings).
    groups = MoodFusionHMM.fit(obs_l, face_l, mood_l, smoothing=0.0)
    np.testing.assert_allclose(hmm.face_emissions_.reshape(2, 3, 3).sum(axis=2), groups.face_emissions_)
    assert hmm.switch_prob == groups.switch_prob and hmm.body_weight == groups.body_weight
    # Calibration runs on the binned symbols and keeps the binned table.
    cal = MoodFusionHMM.fit(obs_l, face_l, mood_l, smoothing=0.0, confidence_bins=EDGES, calibrate=True)
    np.testing.assert_array_equal(cal.face_emissions_, hmm.face_emissions_)
    assert cal.confidence_bins == EDGES
    assert cal.fit_info_["log_lik"] == pytest.approx(cal.calibration_log_lik(obs_l, face_l, mood_l))
    assert cal.fit_info_["log_lik"] >= cal.fit_info_["log_lik_counted"]
    assert "confidence_bins=(0.6, 0.9)" in repr(cal)


def test_fusion_confidence_bins_bad_input():
    with pytest.raises(MalformedInputError, match="need face_emissions"):
        MoodFusionHMM(confidence_bins=EDGES)
    with pytest.raises(MalformedInputError, match=r"shape \(2, 9\)"):
        MoodFusionHMM(face_emissions=np.ones((2, 3)), confidence_bins=EDGES)
    with pytest.raises(MalformedInputError, match=r"shape \(2, 3\)"):
        MoodFusionHMM(face_emissions=np.ones((2, 9)))
    with pytest.raises(MalformedInputError, match="strictly increasing"):
        MoodFusionHMM(face_emissions=np.ones((2, 9)), confidence_bins=(0.9, 0.6))
    obs, face, moods = [np.zeros(5, dtype=int)], [np.zeros((5, 7))], [np.zeros(5, dtype=int)]
    with pytest.raises(MalformedInputError, match="confidence_bins"):
        MoodFusionHMM.fit(obs, face, moods, confidence_bins=(1.5,))
    assert MoodFusionHMM(confidence_bins=()).n_face_symbols == 3  # () = groups only, default table
