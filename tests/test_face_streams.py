"""Face streams: FaceSequence validation, .npz round trip, video and image-folder sources with Haar crops."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from perception.errors import MalformedInputError
from perception.streams.face import (
    NEUTRAL_SCORES,
    FaceDetector,
    FaceSequence,
    faces_from_frames,
    read_faces,
    read_image_folder_faces,
    read_video_faces,
    write_faces,
)
from perception.synthetic import FaceTraits, render_scene

SEED = 20261213


def _seq(m: int = 5, rng: np.random.Generator | None = None) -> FaceSequence:
    rng = rng or np.random.default_rng(SEED)
    scores = rng.dirichlet(np.ones(7), size=m)
    return FaceSequence(
        t=np.arange(m) / 30.0,
        images=rng.integers(0, 256, size=(m, 48, 48), dtype=np.uint8),
        scores=scores,
        labels=rng.integers(0, 7, size=m),
    )


def _scenes(n: int, rng: np.random.Generator, blank: tuple[int, ...] = ()) -> list[np.ndarray]:
    """Frames with one synthetic face each (a blank frame at the indices in ``blank``)."""
    traits = FaceTraits.sample(rng)
    out = []
    for i in range(n):
        if i in blank:
            out.append(np.full((240, 320), int(traits.background), np.uint8))
        else:
            frame, _ = render_scene(traits, 6, rng, face_size=120)
            out.append(frame)
    return out


# ---------------------------------------------------------------- FaceSequence


def test_sequence_fields_are_validated_and_frozen():
    s = _seq()
    assert len(s) == 5 and s.detected.all() and s.n_detected == 5
    assert s.scores.dtype == np.float64 and s.labels.dtype == np.int8
    with pytest.raises(ValueError):
        s.images[0, 0, 0] = 1  # read-only
    # The caller's arrays are copied, not frozen in place.
    t = np.arange(3) / 30.0
    FaceSequence(t=t, scores=np.tile(NEUTRAL_SCORES, (3, 1)))
    t[0] = -1.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"t": np.array([0.0, 0.1, 0.1])}, "not strictly increasing at frame 2"),
        ({"t": np.array([0.0, np.nan, 0.2])}, "t: frame 1 is not finite"),
        ({"t": np.zeros((3, 1))}, r"expected shape \(M,\)"),
        ({"scores": np.full((3, 7), 1 / 6)}, "frame 0: row sums to"),
        (
            {"scores": np.array([[1.0, 0, 0, 0, 0, 0, 0], [np.nan] * 7, [1.0, 0, 0, 0, 0, 0, 0]])},
            "scores: frame 1",
        ),
        ({"scores": np.array([[1.2, -0.2, 0, 0, 0, 0, 0]] * 3)}, r"outside \[0, 1\]"),
        ({"scores": np.ones((3, 6)) / 6}, r"scores: expected shape \(3, 7\)"),
        ({"images": np.zeros((3, 48, 47), np.uint8)}, "images: expected shape"),
        ({"images": np.zeros((3, 48, 48), np.float32)}, "dtype uint8"),
        ({"labels": np.array([0, 7, 1])}, "labels: frame 1: 7"),
        ({"detected": np.array([1, 1, 0])}, "detected: expected bool"),
        ({"boxes": np.zeros((3, 4), np.float64)}, "boxes: expected integer"),
    ],
)
def test_sequence_rejects_malformed_fields(kwargs, match):
    base = {"t": np.arange(3) / 30.0, "scores": np.tile(NEUTRAL_SCORES, (3, 1))}
    base.update(kwargs)
    with pytest.raises(MalformedInputError, match=match):
        FaceSequence(**base)


def test_sequence_needs_images_or_scores_and_neutral_rows_without_face():
    with pytest.raises(MalformedInputError, match="needs images or scores"):
        FaceSequence(t=np.arange(2.0))
    happy = np.eye(7)[3]
    with pytest.raises(MalformedInputError, match="frame 1 has no detected face"):
        FaceSequence(t=np.arange(2.0), scores=np.stack([happy, happy]), detected=np.array([True, False]))
    # with_scores forces the undetected rows to neutral.
    s = FaceSequence(
        t=np.arange(2.0), images=np.zeros((2, 48, 48), np.uint8), detected=np.array([True, False])
    )
    s2 = s.with_scores(np.stack([happy, happy]))
    np.testing.assert_array_equal(s2.scores, np.stack([happy, NEUTRAL_SCORES]))


def test_scores_are_renormalised_within_tolerance():
    s = FaceSequence(t=np.arange(1.0), scores=np.array([[0.1, 0.1, 0.1, 0.4, 0.1, 0.1, 0.1 + 5e-4]]))
    np.testing.assert_allclose(s.scores.sum(axis=1), 1.0, atol=1e-12)


def test_select_and_concat():
    s = _seq(6)
    a, b = s.select(slice(0, 2)), s.select(np.array([False, False, True, True, True, True]))
    joined = FaceSequence.concat([a, b])
    np.testing.assert_array_equal(joined.t, s.t)
    np.testing.assert_array_equal(joined.images, s.images)
    np.testing.assert_array_equal(joined.labels, s.labels)
    with pytest.raises(MalformedInputError, match="not strictly increasing"):
        FaceSequence.concat([b, a])
    with pytest.raises(MalformedInputError, match="no sequences"):
        FaceSequence.concat([])
    for index in (np.array([3, 1]), np.array([2, 2]), slice(None, None, -1)):  # the order would not hold
        with pytest.raises(MalformedInputError, match="not strictly increasing"):
            s.select(index)


def test_select_and_concat_store_what_validation_stores():
    """select / concat skip re-validating their validated parts: the result equals a validated construction."""
    s = _seq(6).with_scores(np.full((6, 7), 1 / 7))
    for out in (s.select(np.array([0, 2, 5])), s.select(slice(1, 5, 2)),
                FaceSequence.concat([s.select(slice(0, 3)), s.select(slice(3, 6))])):  # fmt: skip
        fields = {k: getattr(out, k) for k in ("t", "images", "scores", "detected", "boxes", "labels")}
        ref = FaceSequence(**fields)
        for k, v in fields.items():
            w = getattr(ref, k)
            assert (v is None) == (w is None)
            if v is not None:
                assert v.dtype == w.dtype and not v.flags.writeable
                np.testing.assert_array_equal(v, w)
    assert not np.shares_memory(s.select(slice(0, 2)).t, s.t)  # copies, as a validated construction makes


# ---------------------------------------------------------------- own format


def test_npz_round_trip(tmp_path):
    s = _seq(7)
    s = FaceSequence(
        t=s.t,
        images=s.images,
        labels=s.labels,
        detected=np.array([True] * 6 + [False]),
        boxes=np.tile([1, 2, 30, 30], (7, 1)),
    ).with_scores(s.scores)
    path = write_faces(tmp_path / "faces.npz", s)
    r = read_faces(path)
    for name in ("t", "images", "scores", "detected", "boxes", "labels"):
        np.testing.assert_array_equal(getattr(r, name), getattr(s, name), err_msg=name)
    # Scores only.
    only = FaceSequence(t=s.t, scores=s.scores, detected=s.detected)
    r = read_faces(write_faces(tmp_path / "only.npz", only))
    assert r.images is None and r.boxes is None
    np.testing.assert_array_equal(r.scores, only.scores)


def test_npz_malformed(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(MalformedInputError, match="bad.npz: not a readable seamless-faces .npz file"):
        read_faces(bad)
    other = tmp_path / "other.npz"
    np.savez(other, t=np.arange(3.0))
    with pytest.raises(MalformedInputError, match="other.npz: field 'format'"):
        read_faces(other)
    nan = tmp_path / "nan.npz"
    np.savez(
        nan,
        format=np.array("seamless-faces"),
        version=np.array(1),
        t=np.array([0.0, np.nan]),
        detected=np.ones(2, bool),
        scores=np.tile(NEUTRAL_SCORES, (2, 1)),
    )
    with pytest.raises(MalformedInputError, match=r"nan.npz: FaceSequence.t: frame 1 is not finite"):
        read_faces(nan)
    wrong = tmp_path / "wrong.npz"
    np.savez(
        wrong,
        format=np.array("seamless-faces"),
        version=np.array(1),
        t=np.arange(2.0),
        detected=np.ones(2, bool),
        scores=np.ones((2, 7)),
    )
    with pytest.raises(MalformedInputError, match="wrong.npz: FaceSequence.scores: frame 0: row sums to 7"):
        read_faces(wrong)
    with pytest.raises(MalformedInputError, match="missing.npz: no such file"):
        read_faces(tmp_path / "missing.npz")


# ---------------------------------------------------------------- detector, video and images


def test_detector_finds_synthetic_faces_and_marks_frames_without():
    rng = np.random.default_rng(SEED)
    frames = _scenes(6, rng, blank=(2, 5))
    seq = faces_from_frames(frames, np.arange(6) / 30.0)
    np.testing.assert_array_equal(seq.detected, [True, True, False, True, True, False])
    assert not seq.images[2].any() and tuple(seq.boxes[2]) == (-1, -1, -1, -1)
    # The box lies on the drawn face (120 px, centred at (160, 108)).
    x, y, w, h = seq.boxes[0]
    assert 90 <= w <= 150 and abs(x + w / 2 - 160) < 15 and abs(y + h / 2 - 108) < 25


def test_video_source(tmp_path):
    rng = np.random.default_rng(SEED)
    frames = _scenes(8, rng, blank=(3,))
    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (320, 240), isColor=False)
    assert writer.isOpened()
    for f in frames:
        writer.write(f)
    writer.release()
    seq = read_faces(path)
    assert len(seq) == 8
    np.testing.assert_allclose(seq.t, np.arange(8) / 25.0)
    assert not seq.detected[3] and seq.detected[[0, 1, 2, 4, 5, 6, 7]].all()
    # fps override and frame limit.
    seq = read_video_faces(path, fps=10.0, max_frames=4)
    np.testing.assert_allclose(seq.t, np.arange(4) / 10.0)
    # Truncated file: the error names the file and the first frame it could not decode.
    data = path.read_bytes()
    trunc = tmp_path / "trunc.avi"
    trunc.write_bytes(data[: len(data) // 2])
    with pytest.raises(MalformedInputError, match=r"trunc.avi: frame \d+: cannot decode .*declares 8 frames"):
        read_faces(trunc)
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"not a video at all" * 20)
    with pytest.raises(MalformedInputError, match="junk.mp4: cannot open as a video"):
        read_faces(junk)
    with pytest.raises(MalformedInputError, match="none.avi: no such video file"):
        read_faces(tmp_path / "none.avi")


def test_image_folder_source(tmp_path):
    rng = np.random.default_rng(SEED)
    frames = _scenes(3, rng, blank=(1,))
    folder = tmp_path / "frames"
    folder.mkdir()
    # Natural order: f2 comes before f10.
    for name, f in zip(("f2.png", "f10.png", "f1.png"), (frames[1], frames[2], frames[0]), strict=True):
        cv2.imwrite(str(folder / name), f)
    (folder / "notes.txt").write_text("ignored")
    seq = read_faces(folder, fps=15.0)
    np.testing.assert_allclose(seq.t, np.arange(3) / 15.0)
    np.testing.assert_array_equal(seq.detected, [True, False, True])
    # Already-cropped faces: no detection, just resized.
    crops = read_image_folder_faces(folder, 15.0, detect=False)
    assert crops.detected.all() and crops.images.shape == (3, 48, 48)
    with pytest.raises(ValueError, match="needs fps"):
        read_faces(folder)
    (folder / "f3.jpg").write_bytes(b"\xff\xd8 broken jpeg")
    with pytest.raises(MalformedInputError, match="f3.jpg: cannot decode image"):
        read_faces(folder, fps=15.0)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(MalformedInputError, match="empty: no image files"):
        read_faces(empty, fps=15.0)


def test_detector_bad_cascade(tmp_path):
    bad = tmp_path / "cascade.xml"
    bad.write_text("<opencv_storage></opencv_storage>")
    with pytest.raises(MalformedInputError, match="cascade.xml: cannot load Haar cascade"):
        FaceDetector(bad)
    with pytest.raises(MalformedInputError, match="frame 1: frame: expected dtype uint8"):
        faces_from_frames([np.zeros((60, 60), np.uint8), np.zeros((60, 60))], np.arange(2.0))


def test_npz_header_is_checked_before_allocating(tmp_path):
    # A tiny file whose images header claims 10^9 faces (2.3 TB): refused from the header, nothing allocated.
    import io
    import zipfile

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": "|u1", "fortran_order": False, "shape": (10**9, 48, 48)}
    )
    path = tmp_path / "huge.npz"
    ok = tmp_path / "ok.npz"
    np.savez(ok, format=np.array("seamless-faces"), version=np.array(1), t=np.arange(2.0),
             detected=np.ones(2, bool), scores=np.tile(NEUTRAL_SCORES, (2, 1)))  # fmt: skip
    with zipfile.ZipFile(ok) as src, zipfile.ZipFile(path, "w") as dst:
        for info in src.infolist():
            dst.writestr(info, src.read(info))
        dst.writestr("images.npy", buf.getvalue())
    with pytest.raises(MalformedInputError, match="huge.npz"):
        read_faces(path)
