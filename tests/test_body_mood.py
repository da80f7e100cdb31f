"""Body mood from real motion: named emission tables, the emission fit, the corpus split, the network."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from perception import MoodFusionHMM, MoodHMM, SkeletonSequence
from perception.errors import MalformedInputError
from perception.hmm import EMISSION_SETS, MISSING, emission_set
from perception.hmm.emission_sets import (
    EmissionSet,
    count_states,
    fit_emissions,
    net_odds_table,
    read_emission_set,
    write_emission_set,
)
from perception.thesis import EMISSIONS

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "experiments/data/body_corpus.json"


# ------------------------------------------------------------------ emission fit and named tables
def test_fit_emissions_hand_built_counts() -> None:
    counts = np.zeros((2, 10))
    counts[0, 1] = 6  # positive: six B
    counts[0, 3] = 2  # two D
    counts[1, 3] = 10  # negative: ten D
    t = fit_emissions(counts, smoothing=1.0)
    # (c + 1) / (sum + 10): positive row sum 8 + 10 = 18, negative 10 + 10 = 20.
    assert t[0, 1] == pytest.approx(7 / 18)
    assert t[0, 3] == pytest.approx(3 / 18)
    assert t[0, 0] == pytest.approx(1 / 18)
    assert t[1, 3] == pytest.approx(11 / 20)
    assert t[1, 1] == pytest.approx(1 / 20)
    np.testing.assert_allclose(t.sum(1), 1.0)
    np.testing.assert_allclose(fit_emissions(counts, 0.0)[0, 1], 6 / 8)
    with pytest.raises(MalformedInputError, match="no counts"):
        fit_emissions(np.zeros((2, 10)), 0.0)
    with pytest.raises(MalformedInputError, match="smoothing"):
        fit_emissions(counts, -1.0)


def test_count_states_skips_invalid_steps() -> None:
    labels = [np.array([1, 1, -1, 3]), np.array([3, -1, 3])]
    c = count_states(labels, [0, 1])
    assert c[0].tolist() == [0, 2, 0, 1, 0, 0, 0, 0, 0, 0]
    assert c[1].tolist() == [0, 0, 0, 2, 0, 0, 0, 0, 0, 0]
    with pytest.raises(MalformedInputError, match="clip 1"):
        count_states([np.array([1]), np.array([10])], [0, 1])
    with pytest.raises(MalformedInputError, match="mood"):
        count_states([np.array([1])], [2])


def test_net_odds_table_ratio_is_the_odds() -> None:
    t = net_odds_table()
    np.testing.assert_allclose(t.sum(1), 1.0)
    c = (np.arange(10) + 0.5) / 10
    np.testing.assert_allclose(t[0] / t[1], c / (1 - c))
    # Body-only HMM (0.5/0.5 transitions): P(positive) per step equals the bin centre.
    hmm = MoodHMM(emissions=emission_set("net_odds").table)
    np.testing.assert_allclose(hmm.filter(np.arange(10)), c)


def test_named_sets_and_thesis_kept() -> None:
    assert EMISSION_SETS == ("thesis", "bandai_fitted", "net_odds")
    np.testing.assert_array_equal(emission_set("thesis").table, EMISSIONS)
    np.testing.assert_array_equal(emission_set().table, EMISSIONS)
    with pytest.raises(MalformedInputError, match="valid: thesis, bandai_fitted, net_odds"):
        emission_set("bandai")


def test_bandai_fitted_table_and_provenance() -> None:
    es = emission_set("bandai_fitted")
    p = es.provenance
    for key in ("source", "licence", "split", "chosen_on", "date", "command", "counts", "smoothing"):
        assert key in p, key
    assert "Bandai Namco" in p["source"] and p["licence"].startswith("CC BY-NC")
    assert p["split"].startswith("train") and "test split was not read" in p["chosen_on"]
    # The shipped table is exactly the smoothed counts it records (independent recomputation).
    counts = np.asarray(p["counts"])
    np.testing.assert_allclose(
        es.table, (counts + p["smoothing"]) / (counts + p["smoothing"]).sum(1, keepdims=True)
    )
    assert not es.table.flags.writeable
    # Usable by both mood models.
    obs = np.array([1, 1, 3, 3, 3])
    assert MoodHMM(emissions=es.table).filter(obs).shape == (5,)
    assert MoodFusionHMM(body_emissions=es.table).filter(obs).shape == (5,)
    # The fitted rows favour B for positive and D for negative (what the real clips show).
    assert es.table[0, 1] > es.table[1, 1] and es.table[1, 3] > es.table[0, 3]


def test_read_emission_set_errors(tmp_path: Path) -> None:
    f = tmp_path / "e.json"
    write_emission_set(f, EmissionSet("x", net_odds_table(), {"source": "test"}))
    assert read_emission_set(f).name == "x"
    f.write_text("{not json")
    with pytest.raises(MalformedInputError, match="not a JSON"):
        read_emission_set(f)
    f.write_text(json.dumps({"name": "x", "table": [[1, 2]], "provenance": {}}))
    with pytest.raises(MalformedInputError, match=r"\(2, 10\)"):
        read_emission_set(f)
    f.write_text(json.dumps({"name": "x", "table": np.ones((2, 10)).tolist()}))
    with pytest.raises(MalformedInputError, match="'provenance'"):
        read_emission_set(f)
    with pytest.raises(MalformedInputError, match="no such regular file"):
        read_emission_set(tmp_path)


# ------------------------------------------------------------------ corpus
def test_corpus_split_holds_out_whole_contents() -> None:
    from perception.body_mood import read_corpus

    clips, index = read_corpus(CORPUS)
    assert len({c.id for c in clips}) == len(clips)
    content_split: dict[str, set[str]] = {}
    for c in clips:
        content_split.setdefault(c.content, set()).add(c.split)
        assert c.actor is None  # the source names no actor: grouping is by content
    assert all(len(s) == 1 for s in content_split.values()), content_split
    for split in ("train", "validation", "test"):
        styles = {c.style for c in clips if c.split == split}
        assert {"happy", "sad", "angry", "normal"} <= styles, split
        assert {k for k, v in content_split.items() if split in v} <= set(index["splits"][split])
    listed = [set(index["splits"][s]) for s in ("train", "validation", "test")]
    assert not (listed[0] & listed[1] or listed[0] & listed[2] or listed[1] & listed[2])
    mood = {c.style: c.mood for c in clips}
    assert (
        mood["happy"] == "positive"
        and mood["sad"] == mood["angry"] == "negative"
        and mood["normal"] == "neutral"
    )
    assert index["group_by"] == "content"
    assert "CC BY-NC" in index["licences"]["bandai-namco-research-motiondataset-1"]["name"]


def test_read_corpus_errors(tmp_path: Path) -> None:
    from perception.body_mood import read_corpus

    f = tmp_path / "c.json"
    f.write_text(json.dumps({"clips": [{"id": "a"}]}))
    with pytest.raises(MalformedInputError, match=r"clips\[0\]: missing field"):
        read_corpus(f)
    d = json.loads(CORPUS.read_text())
    d["clips"][0]["split"] = "dev"
    f.write_text(json.dumps(d))
    with pytest.raises(MalformedInputError, match="split 'dev'"):
        read_corpus(f)


# ------------------------------------------------------------------ features and network
def _body(seed: int = 0, n_steps: int = 40) -> SkeletonSequence:
    """A hand-built 30 Hz skeleton: a standing pose 2.5 m from the camera, arms swinging, small jitter."""
    from perception.thesis import KINECT_JOINTS

    pose = {
        "SpineBase": (0, 0.0, 0), "SpineMid": (0, 0.3, 0), "SpineShoulder": (0, 0.5, 0), "Neck": (0, 0.55, 0),
        "Head": (0, 0.7, 0), "ShoulderLeft": (-0.18, 0.48, 0), "ElbowLeft": (-0.22, 0.22, 0),
        "WristLeft": (-0.24, 0.0, 0), "HandLeft": (-0.24, -0.05, 0), "HandTipLeft": (-0.24, -0.12, 0),
        "ThumbLeft": (-0.2, -0.07, 0), "ShoulderRight": (0.18, 0.48, 0), "ElbowRight": (0.22, 0.22, 0),
        "WristRight": (0.24, 0.0, 0), "HandRight": (0.24, -0.05, 0), "HandTipRight": (0.24, -0.12, 0),
        "ThumbRight": (0.2, -0.07, 0), "HipLeft": (-0.1, -0.02, 0), "KneeLeft": (-0.1, -0.45, 0),
        "AnkleLeft": (-0.1, -0.85, 0), "FootLeft": (-0.1, -0.9, -0.1), "HipRight": (0.1, -0.02, 0),
        "KneeRight": (0.1, -0.45, 0), "AnkleRight": (0.1, -0.85, 0), "FootRight": (0.1, -0.9, -0.1),
    }  # fmt: skip
    base = np.array([pose[j] for j in KINECT_JOINTS], dtype=np.float64) + (0.0, 0.2, 2.5)
    n = 3 * n_steps
    t = np.arange(n) / 30.0
    rng = np.random.default_rng(seed)
    xyz = np.repeat(base[None], n, axis=0) + rng.normal(0, 0.003, (n, 25, 3))
    swing = 0.15 * np.sin(2 * np.pi * 0.8 * t + seed)
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        for j, k in (("Elbow", 0.5), ("Wrist", 1.0), ("Hand", 1.0), ("HandTip", 1.0), ("Thumb", 1.0)):
            xyz[:, KINECT_JOINTS.index(j + side), 1] += k * sign * swing
            xyz[:, KINECT_JOINTS.index(j + side), 2] -= k * sign * swing
    return SkeletonSequence(t, xyz)


def _turn(seq: SkeletonSequence, angle: float, shift: np.ndarray) -> SkeletonSequence:
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return SkeletonSequence(seq.t, np.asarray(seq.xyz) @ rot.T + shift, seq.tracked)


def test_windows_shape_and_invariance() -> None:
    from perception.body_mood import N_FEATURES, WINDOW_STEPS, mirror_sequence, step_joints, windows

    seq = _body()
    w = windows(step_joints(seq))
    assert w.shape == (len(step_joints(seq)), N_FEATURES, WINDOW_STEPS) and w.dtype == np.float32
    # Turning about the vertical and moving the person changes nothing (heading, position normalised).
    w2 = windows(step_joints(_turn(seq, 0.7, np.array([0.3, -0.1, 0.5]))))
    np.testing.assert_allclose(w2, w, atol=1e-4)
    # Body size: a person 1.3 x as large gives the same windows.
    big = SkeletonSequence(seq.t, np.asarray(seq.xyz) * 1.3, seq.tracked)
    np.testing.assert_allclose(windows(step_joints(big)), w, atol=1e-4)
    # Mirroring twice is the identity; once it is not.
    twice = mirror_sequence(mirror_sequence(seq))
    np.testing.assert_allclose(np.asarray(twice.xyz), np.asarray(seq.xyz))
    assert not np.allclose(windows(step_joints(mirror_sequence(seq))), w, atol=1e-3)


def test_network_shapes_causality_and_symbols() -> None:
    from perception.body_mood import BodyMoodModel

    model = BodyMoodModel.load()
    seq = _body(1, 60)
    t, p = model.proba(seq)
    assert p.shape == (len(t), 4)
    np.testing.assert_allclose(p.sum(1), 1.0, atol=1e-6)
    # Causal: changing the last second changes no step that ends before it.
    xyz = np.array(seq.xyz)
    late = seq.t >= seq.t[-1] - 1.0
    xyz[late] += np.random.default_rng(2).normal(0, 0.05, xyz[late].shape)
    _, p2 = model.proba(SkeletonSequence(seq.t, xyz, seq.tracked))
    first_late = int(np.floor((seq.t[late][0] - t[0]) / 0.1))
    np.testing.assert_allclose(p2[:first_late], p[:first_late], atol=1e-6)
    assert not np.allclose(p2[first_late + 1 :], p[first_late + 1 :], atol=1e-6)
    # Body evidence symbols: bins of P(positive), MISSING where there is no body.
    q = np.array([[0.9, 0.05, 0.05, 0.0], [0.0, 0.5, 0.5, 0.0], [np.nan] * 4, [0.25, 0.5, 0.25, 0.5]])
    assert BodyMoodModel.symbols(q).tolist() == [9, 0, MISSING, 2]
    np.testing.assert_allclose(BodyMoodModel.p_positive(q[3]), 0.25)


def test_shipped_weights_load_weights_only(tmp_path: Path) -> None:
    import torch

    import seamless_assets
    from perception.body_mood import BodyMoodModel, BodyMoodNet

    pt = seamless_assets.path("weights", "body_mood_bandai.pt")
    state = torch.load(pt, map_location="cpu", weights_only=True)
    net = BodyMoodNet()
    net.load_state_dict(state)
    meta = json.loads(pt.with_suffix(".json").read_text())["meta"]
    assert meta["best_epoch"] >= 1 and "train" in meta["split"] and meta["licence"].startswith("CC BY-NC")
    # Save / load round trip gives the same outputs.
    model = BodyMoodModel.load()
    model.save(tmp_path / "m.pt")
    x = np.random.default_rng(0).normal(size=(3, 126, 20)).astype(np.float32)
    np.testing.assert_array_equal(
        BodyMoodModel.load(tmp_path / "m.pt").predict_windows(x), model.predict_windows(x)
    )
    (tmp_path / "bad.pt").write_bytes(b"not torch")
    (tmp_path / "bad.json").write_text((tmp_path / "m.json").read_text())
    with pytest.raises(MalformedInputError, match="do not fit"):
        BodyMoodModel.load(tmp_path / "bad.pt")


def test_training_is_deterministic_and_learns() -> None:
    import torch

    from perception.body_mood import BodyMoodConfig, train_body_mood

    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    # Two separable toy classes: class 1 has a shifted mean in some channels.
    x = rng.normal(size=(400, 126, 20)).astype(np.float32)
    y = np.repeat([0, 1], 200).astype(np.int64)
    x[y == 1, :20] += 2.0
    cfg = BodyMoodConfig(width=8, lr=1e-2, max_epochs=8, patience=8, seed=3)
    a = train_body_mood(([x[::2]], [y[::2]]), ([x[1::2]], [y[1::2]]), cfg)
    b = train_body_mood(([x[::2]], [y[::2]]), ([x[1::2]], [y[1::2]]), cfg)
    for k, v in a.model.state_dict().items():
        torch.testing.assert_close(v, b.model.state_dict()[k])
    assert a.history == b.history and 1 <= a.best_epoch <= 8
    assert a.history[a.best_epoch - 1]["val_step_accuracy"] > 0.9
    with pytest.raises(MalformedInputError, match="epochs"):
        train_body_mood(([x], [y]), None, cfg)
