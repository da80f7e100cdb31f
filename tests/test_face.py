"""Face CNN: FER2013 CSV loader, Table 3-11 shapes, checkpoints, tiny training run, shipped checkpoint."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from perception.errors import MalformedInputError, PerceptionError
from perception.face import (
    DEFAULT_CHECKPOINT,
    FaceClassifier,
    FaceCNN,
    LabeledFaces,
    TrainConfig,
    evaluate,
    load_checkpoint,
    load_fer2013,
    save_checkpoint,
    save_report,
    train_face_cnn,
    write_fer2013,
)
from perception.streams.face import NEUTRAL_SCORES, FaceDetector, FaceSequence
from perception.synthetic import FaceTraits, SyntheticFace, render_scene, synthetic_face_dataset
from perception.thesis import NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS

SEED = 4242


@pytest.fixture(autouse=True)
def one_torch_thread():
    # On a shared 2-core machine two OpenMP threads wait on each other whenever another process holds a
    # core: the tiny training runs 9x slower (10.8 s vs 94.6 s measured). One thread is steady.
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def _row(label: int, pixels: np.ndarray, usage: str = "Training") -> str:
    return f"{label},{' '.join(map(str, pixels.reshape(-1)))},{usage}\n"


# ---------------------------------------------------------------- FER2013 CSV


def test_fer2013_round_trip_and_splits(tmp_path):
    rng = np.random.default_rng(SEED)
    splits = {
        u: LabeledFaces(rng.integers(0, 256, (n, 48, 48), dtype=np.uint8), rng.integers(0, 7, n))
        for u, n in (("Training", 9), ("PublicTest", 3), ("PrivateTest", 4))
    }
    path = write_fer2013(tmp_path / "fer2013.csv", splits)
    assert path.read_text().splitlines()[0] == "emotion,pixels,Usage"
    got = load_fer2013(path)
    for u, data in splits.items():
        np.testing.assert_array_equal(got[u].images, data.images)
        np.testing.assert_array_equal(got[u].labels, data.labels)


def test_fer2013_real_layout_variants(tmp_path):
    px = np.arange(2304) % 256
    # Kaggle's icml_face_data.csv: other column order, spaces in the header, quoted pixels; CRLF lines.
    text = 'emotion, Usage, pixels\r\n3,PublicTest,"' + " ".join(map(str, px)) + '"\r\n\r\n'
    p = tmp_path / "icml.csv"
    p.write_text(text, newline="")
    got = load_fer2013(p)
    assert len(got["PublicTest"]) == 1 and len(got["Training"]) == 0
    np.testing.assert_array_equal(got["PublicTest"].images[0].reshape(-1), px)
    assert got["PublicTest"].labels[0] == 3
    # train.csv without Usage: all Training.
    p2 = tmp_path / "train.csv"
    p2.write_text("emotion,pixels\n" + f"5,{' '.join(map(str, px))}\n")
    assert len(load_fer2013(p2)["Training"]) == 1


@pytest.mark.parametrize(
    ("body", "match"),
    [
        ("", "empty file"),
        ("emotion,Usage\n", "header .* lacks column.* pixels"),
        ("emotion,pixels,Usage\n", "no data rows"),
        ("emotion,pixels,Usage\n{good}{bad_count}", r"t.csv:3: pixels has 2303 values, expected 2304"),
        ("emotion,pixels,Usage\n{bad_token}", r"t.csv:2: pixels: value 'abc' is not an integer"),
        ("emotion,pixels,Usage\n{nan_token}", r"t.csv:2: pixels: value 'nan' is not an integer"),
        ("emotion,pixels,Usage\n{too_big}", r"t.csv:2: pixels: value 256 \(pixel 10\) outside 0..255"),
        ("emotion,pixels,Usage\n{bad_label}", r"t.csv:2: emotion 7 not in 0..6"),
        ("emotion,pixels,Usage\n{text_label}", r"t.csv:2: emotion 'happy' is not an integer"),
        ("emotion,pixels,Usage\n{bad_usage}", r"t.csv:2: Usage 'Validation' not one of"),
        ("emotion,pixels,Usage\n{good}{short_row}", r"t.csv:3: expected 3 fields, got 2"),
        ("emotion,pixels,Usage\n{good}{good}{truncated}", r"t.csv:4: expected 3 fields, got 2 \(truncated"),
        ("emotion,pixels,Usage\n{good}{cut_pixels}", r"t.csv:3: pixels has 1000 values, expected 2304"),
    ],
)
def test_fer2013_malformed_rows_name_file_and_line(tmp_path, body, match):
    px = np.full(2304, 7)
    big = px.copy()
    big[10] = 256
    rows = {
        "good": _row(1, px),
        "bad_count": _row(2, px[:-1]),
        "bad_token": _row(0, px).replace(" 7 ", " abc ", 1),
        "nan_token": _row(0, px).replace(" 7 ", " nan ", 1),
        "too_big": _row(0, big),
        "bad_label": _row(7, px),
        "text_label": _row(0, px).replace("0,", "happy,", 1),
        "bad_usage": _row(0, px, "Validation"),
        "short_row": "3," + " ".join(map(str, px)) + "\n",
        "truncated": "4," + " ".join(map(str, px[:1000])),
        "cut_pixels": _row(4, px[:1000]),
    }
    p = tmp_path / "t.csv"
    p.write_text(body.format(**rows))
    with pytest.raises(MalformedInputError, match=match):
        load_fer2013(p)


def test_fer2013_missing_file(tmp_path):
    with pytest.raises(MalformedInputError, match="nope.csv: no such file"):
        load_fer2013(tmp_path / "nope.csv")


def test_labeled_faces_validation():
    with pytest.raises(MalformedInputError, match="images"):
        LabeledFaces(np.zeros((2, 48, 48), np.float32), np.zeros(2, int))
    with pytest.raises(MalformedInputError, match="index 1: 9 not in 0..6"):
        LabeledFaces(np.zeros((2, 48, 48), np.uint8), np.array([0, 9]))


# ---------------------------------------------------------------- network


def test_network_matches_table_3_11():
    model = FaceCNN().eval()
    x = torch.rand(5, 1, 48, 48) * 255
    shapes = []
    h = x
    for block in model.features:
        h = block(h)
        shapes.append(tuple(h.shape[1:]))
    assert shapes == [(32, 24, 24), (64, 12, 12), (128, 6, 6)]
    fcs = [m for m in model.classifier if isinstance(m, torch.nn.Linear)]
    assert [(m.in_features, m.out_features) for m in fcs] == [(4608, 256), (256, 128), (128, 7)]
    convs = [m for m in model.features.modules() if isinstance(m, torch.nn.Conv2d)]
    assert all(c.kernel_size == (3, 3) for c in convs)
    assert sum(isinstance(m, torch.nn.BatchNorm2d) for m in model.modules()) == 3
    assert model(x).shape == (5, 7)
    # Per-image standardisation inside: brightness and contrast changes do not change the output.
    np.testing.assert_allclose(model(x * 0.5 + 40).detach(), model(x).detach(), rtol=1e-4, atol=1e-4)
    assert torch.isfinite(model(torch.full((1, 1, 48, 48), 128.0))).all()  # flat image


def test_checkpoint_round_trip_half_and_errors(tmp_path):
    with torch.random.fork_rng():
        torch.manual_seed(0)
        model = FaceCNN().eval()
    images = synthetic_face_dataset(20, np.random.default_rng(SEED))[0]
    ref = FaceClassifier(model).predict_proba(images)
    path = save_checkpoint(tmp_path / "m.pt", model, {"note": "x"})
    loaded, meta = load_checkpoint(path)
    assert meta["note"] == "x" and meta["storage_dtype"] == "float32" and not loaded.training
    np.testing.assert_allclose(FaceClassifier(loaded).predict_proba(images), ref, atol=1e-6)
    half = save_checkpoint(tmp_path / "h.pt", model, half=True)
    assert half.stat().st_size < 0.55 * path.stat().st_size
    m16, meta16 = load_checkpoint(half)
    assert meta16["storage_dtype"] == "float16"
    assert all(p.dtype == torch.float32 for p in m16.parameters())
    np.testing.assert_allclose(FaceClassifier(m16).predict_proba(images), ref, atol=0.02)
    # Malformed files.
    bad = tmp_path / "bad.pt"
    bad.write_bytes(path.read_bytes()[:1000])
    with pytest.raises(MalformedInputError, match="bad.pt: not a readable torch checkpoint"):
        load_checkpoint(bad)
    other = tmp_path / "other.pt"
    torch.save({"state_dict": model.state_dict()}, other)
    with pytest.raises(MalformedInputError, match="other.pt: not a seamless-face-cnn checkpoint"):
        load_checkpoint(other)
    wrong = tmp_path / "wrong.pt"
    torch.save(
        {"format": "seamless-face-cnn", "version": 1, "model": {}, "state_dict": {"x": torch.zeros(1)}}, wrong
    )
    with pytest.raises(MalformedInputError, match="wrong.pt: weights do not fit FaceCNN"):
        load_checkpoint(wrong)
    nan_state = {k: v.clone() for k, v in model.state_dict().items()}
    nan_state["classifier.1.weight"][0, 0] = float("nan")
    nan_path = tmp_path / "nan.pt"
    torch.save(
        {"format": "seamless-face-cnn", "version": 1, "model": model.config, "state_dict": nan_state},
        nan_path,
    )
    with pytest.raises(MalformedInputError, match="classifier.1.weight.*NaN"):
        load_checkpoint(nan_path)


def test_classifier_inputs_batches_and_threads():
    with torch.random.fork_rng():
        torch.manual_seed(1)
        model = FaceCNN()
    images = synthetic_face_dataset(30, np.random.default_rng(SEED))[0]
    threads = torch.get_num_threads()
    a = FaceClassifier(model, batch_size=7, num_threads=1).predict_proba(images)
    assert torch.get_num_threads() == threads  # restored
    b = FaceClassifier(model, batch_size=64).predict_proba(images)
    assert a.shape == (30, 7) and a.dtype == np.float64
    np.testing.assert_allclose(a.sum(1), 1.0, atol=1e-12)
    np.testing.assert_allclose(a, b, atol=1e-5)
    assert FaceClassifier(model).predict_proba(np.zeros((0, 48, 48), np.uint8)).shape == (0, 7)
    with pytest.raises(MalformedInputError, match="expected shape"):
        FaceClassifier(model).predict_proba(images[0])
    with pytest.raises(MalformedInputError, match="dtype uint8"):
        FaceClassifier(model).predict_proba(images.astype(np.float32))
    # classify: undetected frames get neutral scores, without running the CNN on them.
    seq = FaceSequence(t=np.arange(3.0), images=images[:3], detected=np.array([True, False, True]))
    out = FaceClassifier(model).classify(seq)
    np.testing.assert_array_equal(out.scores[1], NEUTRAL_SCORES)
    np.testing.assert_allclose(out.scores[[0, 2]], b[[0, 2]], atol=1e-5)


# ---------------------------------------------------------------- training and evaluation


def test_tiny_training_run_learns_three_classes(tmp_path):
    # Happy / sad / surprise, 600 new persons, 3 epochs of batch 16 (about 5 s on 2 cores): >= 90 % on 300
    # other persons. Measured 98.7-100 % over 3 data seeds x 2 training seeds; 2 epochs is not enough (70 %).
    classes = (3, 4, 5)
    train = LabeledFaces(
        *synthetic_face_dataset(600, np.random.default_rng(SEED), classes=classes, intensity=(0.6, 1.0))
    )
    test = LabeledFaces(
        *synthetic_face_dataset(300, np.random.default_rng(SEED + 1), classes=classes, intensity=(0.6, 1.0))
    )
    seen = []
    config = TrainConfig(epochs=3, batch_size=16, seed=3)
    ckpt = tmp_path / "tiny.pt"
    result = train_face_cnn(train, test, config, progress=False, checkpoint=ckpt, on_epoch=seen.append)
    assert [h["epoch"] for h in seen] == [1, 2, 3] and result.best_epoch in (1, 2, 3)
    assert seen[2]["loss"] < seen[1]["loss"] < seen[0]["loss"]
    report = evaluate(result.model, test)
    print(f"tiny run: accuracy {report['accuracy']:.3f}, history {result.history}")
    assert report["accuracy"] >= 0.9
    assert sum(map(sum, report["confusion"])) == 300
    # The checkpoint holds the best epoch and reproduces its predictions.
    clf = FaceClassifier.load(ckpt)
    assert clf.meta["best_epoch"] == result.best_epoch
    np.testing.assert_array_equal(clf.predict(test.images), FaceClassifier(result.model).predict(test.images))
    json_path, png_path = save_report(report, tmp_path, "tiny", title="tiny")
    assert json.loads(json_path.read_text())["accuracy"] == report["accuracy"]
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_training_is_seeded_and_leaves_global_rng_alone():
    train = LabeledFaces(*synthetic_face_dataset(64, np.random.default_rng(SEED)))
    config = TrainConfig(epochs=1, batch_size=32, seed=11)
    state = torch.random.get_rng_state()
    a = train_face_cnn(train, None, config, progress=False).model.state_dict()
    assert torch.equal(torch.random.get_rng_state(), state)
    b = train_face_cnn(train, None, config, progress=False).model.state_dict()
    c = train_face_cnn(
        train, None, TrainConfig(epochs=1, batch_size=32, seed=12), progress=False
    ).model.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not torch.equal(a["classifier.7.weight"], c["classifier.7.weight"])


def test_evaluate_groups_on_a_known_confusion():
    class Fixed(FaceClassifier):
        def __init__(self, pred: np.ndarray) -> None:
            self._pred = pred

        def predict(self, images: np.ndarray) -> np.ndarray:
            return self._pred

    y = np.array([3, 3, 5, 0, 4, 6, 6])  # happy happy surprise angry sad neutral neutral
    p = np.array(
        [3, 5, 2, 1, 4, 6, 4]
    )  # right, same group, wrong group, same group, right, right, wrong group
    rep = evaluate(Fixed(p), LabeledFaces(np.zeros((7, 48, 48), np.uint8), y))
    assert rep["accuracy"] == pytest.approx(3 / 7)
    assert rep["per_class"]["happy"] == {"accuracy": 0.5, "support": 2}
    assert rep["positive_group_accuracy"] == pytest.approx(2 / 3)
    assert rep["negative_group_accuracy"] == pytest.approx(1.0)
    assert rep["group_accuracy"] == pytest.approx(5 / 7)
    assert rep["confusion"][3][5] == 1 and rep["confusion"][6][4] == 1


def test_train_face_command(tmp_path, capsys):
    from seamless_sim import cli

    out = tmp_path / "run"
    rc = cli.main(
        [
            "train-face",
            "--synthetic",
            "70",
            "--epochs",
            "1",
            "--val",
            "0",
            "--test",
            "70",
            "--batch-size",
            "35",
            "--half",
            "--no-progress",
            "--out",
            str(out),
            "--name",
            "m",
        ]
    )
    assert rc == 0
    report = json.loads((out / "m.json").read_text())
    assert report["data"]["train"] == 70 and report["test"]["n"] == 70 and "val" not in report
    assert len(report["history"]) == 1 and report["train_config"]["batch_size"] == 35
    for name in ("m.pt", "m_confusion.png", "m_training.png"):
        assert (out / name).stat().st_size > 0
    clf = FaceClassifier.load(out / "m.pt")
    assert clf.meta["storage_dtype"] == "float16" and clf.meta["test_accuracy"] == report["test"]["accuracy"]
    # The CSV path: a tiny file in the real format; bad input exits 2 with a one-line reason.
    rng = np.random.default_rng(SEED)
    splits = {
        u: LabeledFaces(*synthetic_face_dataset(14, rng)) for u in ("Training", "PublicTest", "PrivateTest")
    }
    csv_path = write_fer2013(tmp_path / "fer2013.csv", splits)
    assert (
        cli.main(["train-face", "--csv", str(csv_path), "--epochs", "1", "--no-progress", "--out", str(out)])
        == 0
    )
    data = json.loads((out / "face_cnn.json").read_text())["data"]
    assert {k: data[k] for k in ("source", "path", "layout", "train", "val", "test")} == {
        "source": "fer2013",
        "path": str(csv_path),
        "layout": "csv",
        "train": 14,
        "val": 14,
        "test": 14,
    }
    capsys.readouterr()
    bad = tmp_path / "bad.csv"
    bad.write_text("emotion,pixels,Usage\n0,1 2 3,Training\n")
    assert cli.main(["train-face", "--csv", str(bad), "--no-progress", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.csv:2: pixels has 3 values" in err[0]
    assert cli.main(["train-face", "--synthetic", "3", "--out", str(out)]) == 2


# ---------------------------------------------------------------- shipped checkpoint


@pytest.fixture(scope="module")
def shipped() -> FaceClassifier:
    """The synthetic-face checkpoint (the simulated person's cartoons; loaded by name)."""
    from perception.face import SYNTHETIC_CHECKPOINT

    if not SYNTHETIC_CHECKPOINT.is_file():
        pytest.fail(f"shipped checkpoint {SYNTHETIC_CHECKPOINT} is missing")
    return FaceClassifier.load("synthetic")


def test_shipped_checkpoint_is_small_and_documented(shipped):
    from perception.face import SYNTHETIC_CHECKPOINT

    assert SYNTHETIC_CHECKPOINT.stat().st_size < 4e6
    report = json.loads(SYNTHETIC_CHECKPOINT.with_suffix(".json").read_text())
    assert report["test"]["accuracy"] == pytest.approx(shipped.meta["test_accuracy"])
    assert shipped.meta["data"]["source"] == "synthetic"
    with pytest.raises(MalformedInputError, match="no such checkpoint"):
        FaceClassifier.load(SYNTHETIC_CHECKPOINT.with_name("missing.pt"))
    assert issubclass(MalformedInputError, PerceptionError)


def test_shipped_checkpoint_on_held_out_synthetic_faces(shipped):
    # Persons from a seed the training never used (training used SeedSequence(0) streams).
    data = LabeledFaces(*synthetic_face_dataset(700, np.random.default_rng(SEED)))
    rep = evaluate(shipped, data)
    print(
        f"shipped: accuracy {rep['accuracy']:.3f}, group {rep['group_accuracy']:.3f}, "
        f"positive {rep['positive_group_accuracy']:.3f}, negative {rep['negative_group_accuracy']:.3f}"
    )
    assert rep["accuracy"] >= 0.9
    assert rep["positive_group_accuracy"] >= 0.9 and rep["negative_group_accuracy"] >= 0.9


def test_shipped_checkpoint_on_detected_crops_and_mood_driven_faces(shipped):
    rng = np.random.default_rng(SEED + 5)
    det = FaceDetector()
    crops, labels = [], []
    for i in range(140):
        frame, _ = render_scene(FaceTraits.sample(rng), i % 7, rng, face_size=float(rng.uniform(80, 140)))
        found = det.detect(frame)
        if found is not None:
            crops.append(det.crop(frame, found))
            labels.append(i % 7)
    acc = (shipped.predict(np.stack(crops)) == np.array(labels)).mean()
    print(f"shipped on Haar crops of scenes: {acc:.3f} ({len(labels)}/140 detected)")
    assert acc >= 0.85
    # Mood-driven stream: the share of positive- vs negative-group predictions follows the mood.
    for mood, own, other in (
        (0, POSITIVE_EMOTIONS, NEGATIVE_EMOTIONS),
        (1, NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS),
    ):
        seq = SyntheticFace(np.random.default_rng(SEED + mood)).step(mood, 20.0)
        top = shipped.classify(seq).scores.argmax(1)
        assert np.isin(top, own).mean() > 3 * np.isin(top, other).mean()


# ---------------------------------------------------------------- real-camera recipe, resume, TTA, names


def _tiny_faces(n: int, seed: int) -> LabeledFaces:
    return LabeledFaces(*synthetic_face_dataset(n, np.random.default_rng(seed)))


def test_interrupted_training_resumes_bit_identical(tmp_path):
    train, val = _tiny_faces(42, 1), _tiny_faces(14, 2)
    config = TrainConfig.fer2013(epochs=3, batch_size=16, seed=5)
    whole = train_face_cnn(train, val, config, progress=False)

    class Stop(Exception):
        pass

    def stop_after_2(entry):
        if entry["epoch"] == 2:
            raise Stop

    state = tmp_path / "run.state.pt"
    with pytest.raises(Stop):
        train_face_cnn(train, val, config, progress=False, state=state, on_epoch=stop_after_2)
    assert state.is_file() and not (tmp_path / "run.state.pt.tmp").exists()
    resumed = train_face_cnn(train, val, config, progress=False, state=state)
    assert [h["epoch"] for h in resumed.history] == [1, 2, 3]
    assert resumed.best_epoch == whole.best_epoch
    for k, v in whole.model.state_dict().items():
        assert torch.equal(v, resumed.model.state_dict()[k]), k
    with pytest.raises(PerceptionError, match="another configuration"):
        train_face_cnn(train, val, TrainConfig.fer2013(epochs=4, batch_size=16, seed=5), state=state)


def test_warm_restart_starts_from_the_given_weights(tmp_path):
    train, val = _tiny_faces(42, 1), _tiny_faces(14, 2)
    first = train_face_cnn(train, val, TrainConfig(epochs=2, batch_size=16, seed=6), progress=False).model
    # A restart with a tiny learning rate stays next to its starting weights; a fresh run does not.
    config = TrainConfig(epochs=1, batch_size=16, seed=5, lr=1e-9)
    restarted = train_face_cnn(train, val, config, progress=False, init=first).model
    fresh = train_face_cnn(train, val, config, progress=False).model
    w0 = first.state_dict()["classifier.7.weight"]
    assert torch.allclose(restarted.state_dict()["classifier.7.weight"], w0, atol=1e-5)
    assert not torch.allclose(fresh.state_dict()["classifier.7.weight"], w0, atol=1e-2)
    # Architecture must match; a state file remembers its starting weights.
    with pytest.raises(PerceptionError, match="asks for 2 and 1.0"):
        train_face_cnn(train, val, TrainConfig(epochs=1, convs_per_block=2), progress=False, init=first)
    state = tmp_path / "r.state.pt"
    train_face_cnn(train, val, config, progress=False, init=first, state=state)
    with pytest.raises(PerceptionError, match="other init weights"):
        train_face_cnn(train, val, config, progress=False, init=fresh, state=state)


def test_train_face_init_names_the_architecture_to_pass(tmp_path, capsys):
    from seamless_sim import cli

    args = ["train-face", "--synthetic", "14", "--epochs", "1", "--val", "7", "--test", "7", "--no-progress"]
    assert cli.main([*args, "--init", "fer2013", "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--arch double --width 0.75" in err[0]
    assert cli.main([*args, "--init", "synthetic", "--out", str(tmp_path / "b")]) == 0
    report = json.loads((tmp_path / "b" / "face_cnn.json").read_text())
    assert report["init"]["file"] == "face_cnn_synthetic.pt" and "--init synthetic" in report["command"]


def test_affine_augmentation_stays_within_the_image_range():
    from perception.face.augment import _augment

    config = TrainConfig.fer2013()
    x = torch.rand(64, 1, 48, 48) * 100 + 50
    g = torch.Generator().manual_seed(0)
    y = _augment(x, config, g)
    assert y.shape == x.shape
    # Bilinear sampling with border padding mixes input pixels only: no value leaves the input's range.
    assert y.min() >= x.min() - 1e-4 and y.max() <= x.max() + 1e-4
    assert not torch.allclose(y, x)
    flat = torch.full((4, 1, 48, 48), 77.0)
    torch.testing.assert_close(_augment(flat, config, g), flat)  # a flat image stays flat
    with pytest.raises(ValueError, match="optimizer"):
        TrainConfig(optimizer="sgd")
    with pytest.raises(ValueError, match="max_rotation"):
        TrainConfig(max_rotation=90)


def test_flip_averaging_is_the_mean_of_both_softmaxes():
    with torch.random.fork_rng():
        torch.manual_seed(0)
        model = FaceCNN().eval()
    rng = np.random.default_rng(SEED)
    images = rng.integers(0, 256, (5, 48, 48), dtype=np.uint8)
    with torch.no_grad():
        x = torch.from_numpy(images.astype(np.float32)).unsqueeze(1)
        want = (torch.softmax(model(x).double(), 1) + torch.softmax(model(x.flip(-1)).double(), 1)) / 2
    got = FaceClassifier(model, flip=True).predict_proba(images)
    np.testing.assert_allclose(got, want.numpy(), atol=1e-6)
    sym = np.concatenate([images[:, :, :24], images[:, :, :24][:, :, ::-1]], axis=2)  # mirror-symmetric
    plain, flipped = FaceClassifier(model), FaceClassifier(model, flip=True)
    np.testing.assert_allclose(flipped.predict_proba(sym), plain.predict_proba(sym), atol=1e-6)
    assert FaceClassifier(model, {"tta_flip": True}).flip and not FaceClassifier(model).flip


def test_shipped_checkpoints_load_by_name(monkeypatch, tmp_path):
    from perception import face

    syn = FaceClassifier.load("synthetic")
    assert syn.meta["path"] == str(face.SYNTHETIC_CHECKPOINT) and not syn.flip
    monkeypatch.setitem(face.CHECKPOINTS, "fer2013", tmp_path / "gone.pt")
    msg = "'fer2013' missing; rebuild it from 'fer2013_stage1' with `seamless-sim train-face --data"
    with pytest.raises(PerceptionError, match=msg):
        FaceClassifier.load("fer2013")


# ---------------------------------------------------------------- the real-camera checkpoint


@pytest.fixture(scope="module")
def real_camera() -> FaceClassifier:
    from perception.face import FER2013_CHECKPOINT

    if not FER2013_CHECKPOINT.is_file():
        pytest.fail(f"shipped checkpoint {FER2013_CHECKPOINT} is missing")
    return FaceClassifier.load("fer2013")


def test_real_camera_checkpoint_is_the_default_and_documented(real_camera):
    from perception.face import FER2013_CHECKPOINT

    assert DEFAULT_CHECKPOINT == FER2013_CHECKPOINT
    assert FaceClassifier.load().meta["path"] == str(FER2013_CHECKPOINT)
    assert FER2013_CHECKPOINT.stat().st_size < 4e6
    record = json.loads(FER2013_CHECKPOINT.with_suffix(".json").read_text())
    meta = real_camera.meta
    assert record["data"]["source"] == meta["data"]["source"] == "fer2013"
    assert (record["data"]["train"], record["data"]["val"], record["data"]["test"]) == (28709, 3589, 3589)
    assert record["test"]["n"] == 3589 and record["test"]["accuracy"] == pytest.approx(meta["test_accuracy"])
    assert record["tta_flip"] == meta["tta_flip"] == real_camera.flip
    # The flip choice was made on PublicTest: it is the better of the two validation figures.
    assert (record["val_accuracy_flip"] > record["val_accuracy_plain"]) == record["tta_flip"]
    assert 0.0 <= meta["crop_margin"] <= 0.5 and record["crop_margin"] == meta["crop_margin"]
    assert sum(record["test"]["per_class"][c]["support"] for c in record["test"]["per_class"]) == 3589


@pytest.mark.parametrize("name", ["fer2013", "fer2013_stage1", "fer2013_thesis"])
def test_real_camera_checkpoints_match_their_records(name):
    from perception.face import CHECKPOINTS

    clf = FaceClassifier.load(name)
    record = json.loads(CHECKPOINTS[name].with_suffix(".json").read_text())
    assert record["checkpoint"] == CHECKPOINTS[name].name
    assert record["test"]["accuracy"] == pytest.approx(clf.meta["test_accuracy"])
    assert record["tta_flip"] == clf.meta["tta_flip"] == clf.flip
    assert (record["val_accuracy_flip"] > record["val_accuracy_plain"]) == record["tta_flip"]
    assert 0.0 <= clf.meta["crop_margin"] <= 0.5 and record["crop_margin"] == clf.meta["crop_margin"]
    # The default is the double-conv variant (after its second cycle); the thesis' Table 3-11 network ships beside it.
    arch = (clf.model.config.get("convs_per_block", 1), clf.model.config.get("width", 1.0))
    assert arch == ((1, 1.0) if name == "fer2013_thesis" else (2, 0.75))
    assert record["train_config"].get("convs_per_block", 1) == arch[0]


def test_default_checkpoint_is_a_warm_restart_of_stage1():
    from perception.face import CHECKPOINTS

    record = json.loads(CHECKPOINTS["fer2013"].with_suffix(".json").read_text())
    stage1 = json.loads(CHECKPOINTS["fer2013_stage1"].with_suffix(".json").read_text())
    assert record["init"]["now_shipped_as"] == "fer2013_stage1" and record["init"]["command"] == stage1["command"]
    assert "--init fer2013_stage1" in record["rebuild"][1] and "--name face_cnn_fer2013_stage1" in record["rebuild"][0]
    # Chosen on PublicTest: the second cycle's best epoch beats the first cycle's there.
    best = max(h["val_accuracy"] for h in record["history"])
    assert best == pytest.approx(record["val_accuracy_plain"], abs=2e-3) and best > stage1["val_accuracy_plain"]


def test_real_camera_checkpoint_reads_a_real_smile(real_camera):
    # NASA portrait (public domain, tests/data/faces/README.md): a broad smile, found by the Haar cascade.
    import cv2

    from perception.face import SYNTHETIC_CHECKPOINT
    from perception.thesis import FER_CLASSES

    photo = cv2.imread(str(Path(__file__).parent / "data" / "faces" / "astronaut.png"), cv2.IMREAD_GRAYSCALE)
    det = FaceDetector(margin=real_camera.meta["crop_margin"])
    box = det.detect(photo)
    assert box is not None and 60 <= box[2] <= 120
    p = real_camera.predict_proba(det.crop(photo, box)[None])[0]
    cartoon = FaceClassifier.load(SYNTHETIC_CHECKPOINT).predict_proba(det.crop(photo, box)[None])[0]
    print(f"real-camera CNN: {dict(zip(FER_CLASSES, np.round(p, 3), strict=True))}")
    print(f"cartoon CNN: {FER_CLASSES[int(cartoon.argmax())]}")
    assert FER_CLASSES[int(p.argmax())] == "happy" and p[list(POSITIVE_EMOTIONS)].sum() > 0.5


def test_network_variants_keep_the_thesis_checkpoint_format(tmp_path):
    thesis = FaceCNN()
    # The thesis network's parameter names and constructor record are those of the shipped checkpoints.
    assert thesis.config == {"n_classes": 7, "dropout_conv": 0.1, "dropout_fc": 0.3}
    assert "features.0.0.weight" in thesis.state_dict() and "features.2.1.running_mean" in thesis.state_dict()
    assert sum(p.numel() for p in thesis.parameters()) == 1_306_823  # Table 3-11 with 3x3 kernels
    double = FaceCNN(convs_per_block=2, width=0.5)
    path = save_checkpoint(tmp_path / "d.pt", double)
    loaded, _ = load_checkpoint(path)
    assert loaded.config == double.config
    assert len(loaded.features[0]) == 8  # 2 x (conv, bn, relu) + dropout + pool
    x = torch.rand(3, 1, 48, 48) * 255
    torch.testing.assert_close(loaded(x), double.eval()(x))
    with pytest.raises(ValueError, match="convs_per_block"):
        FaceCNN(convs_per_block=4)


def test_set_checkpoint_meta_keeps_the_weights(tmp_path):
    model = FaceCNN()
    path = save_checkpoint(tmp_path / "m.pt", model, {"a": 1}, half=True)
    (tmp_path / "m.json").write_text(json.dumps({"a": 1}))
    before = torch.load(path, weights_only=True)["state_dict"]
    from perception.face import set_checkpoint_meta

    set_checkpoint_meta(path, crop_margin=0.1)
    after = torch.load(path, weights_only=True)
    assert after["meta"]["a"] == 1 and after["meta"]["crop_margin"] == 0.1
    assert all(torch.equal(before[k], after["state_dict"][k]) for k in before)
    assert json.loads((tmp_path / "m.json").read_text()) == {"a": 1, "crop_margin": 0.1}
    with pytest.raises(MalformedInputError):
        set_checkpoint_meta(tmp_path / "nope.pt", x=1)


def _checkpoint_set(d: Path) -> tuple[Path, Path]:
    """A checkpoint ``m.pt`` (meta ``{"a": 1}``) and its record ``m.json`` (``{"a": 1}``) in ``d``."""
    path = save_checkpoint(d / "m.pt", FaceCNN(width=0.25), {"a": 1}, half=True)
    (d / "m.json").write_text(json.dumps({"a": 1}))
    return path, d / "m.json"


def _seen(path: Path, record: Path) -> tuple[Any, Any]:
    """What readers see of the update: ``crop_margin`` in the checkpoint's meta and in its record."""
    from perception.io import resolve_published

    _, meta = load_checkpoint(path)
    return meta.get("crop_margin"), json.loads(resolve_published(record).read_text()).get("crop_margin")


_META_KILLER = textwrap.dedent("""
    import os, sys
    from pathlib import Path
    from perception.face import set_checkpoint_meta
    k, real, n = int(sys.argv[2]), os.replace, [0]
    def replace(a, b):
        n[0] += 1
        if n[0] == k:
            os._exit(9)  # killed before this rename
        return real(a, b)
    os.replace = replace
    set_checkpoint_meta(Path(sys.argv[1]) / "m.pt", crop_margin=0.25)
""")


@pytest.mark.parametrize("kill_at", [1, 2, 3, 99])
def test_set_checkpoint_meta_killed_at_any_rename_leaves_the_old_or_the_new_set(tmp_path, kill_at):
    """os.replace calls: 1 commits the set's journal, 2 and 3 move the checkpoint and the record (99: none)."""
    import subprocess
    import sys

    path, record = _checkpoint_set(tmp_path)
    weights = torch.load(path, weights_only=True)["state_dict"]
    proc = subprocess.run([sys.executable, "-c", _META_KILLER, str(tmp_path), str(kill_at)], capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert proc.returncode == (9 if kill_at <= 3 else 0), proc.stderr
    assert _seen(path, record) == ((None, None) if kill_at == 1 else (0.25, 0.25))
    # The next update completes or drops what the killed one left, and leaves no temporary file.
    from perception.face import set_checkpoint_meta

    set_checkpoint_meta(path, crop_size=48)
    assert _seen(path, record) == ((None, None) if kill_at == 1 else (0.25, 0.25))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json", "m.pt"]
    on_disk = torch.load(path, weights_only=True)
    assert on_disk["meta"]["crop_size"] == json.loads(record.read_text())["crop_size"] == 48
    assert all(torch.equal(weights[k], on_disk["state_dict"][k]) for k in weights)


def test_set_checkpoint_meta_without_a_record_and_bad_records(tmp_path):
    from perception.face import set_checkpoint_meta

    path, record = _checkpoint_set(tmp_path)
    record.unlink()
    set_checkpoint_meta(path, crop_margin=0.5)
    assert load_checkpoint(path)[1]["crop_margin"] == 0.5 and not record.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.pt"]
    before = path.read_bytes()
    for text, match in (("[1, 2]", "not a JSON object"), ("{oops", "not a JSON record")):
        record.write_text(text)
        with pytest.raises(MalformedInputError, match=match):
            set_checkpoint_meta(path, crop_margin=0.75)
        assert path.read_bytes() == before  # refused before anything was written
    other = tmp_path / "elsewhere"
    other.mkdir()
    (other / "r.json").write_text("{}")
    record.unlink()
    record.symlink_to(other / "r.json")
    with pytest.raises(MalformedInputError, match="another folder"):
        set_checkpoint_meta(path, crop_margin=0.75)
    assert path.read_bytes() == before
