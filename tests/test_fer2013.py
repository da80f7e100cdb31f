"""FER2013 readers: the image-folder layout against the CSV reader, and one-line errors for bad input."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from perception.errors import MalformedInputError
from perception.streams.fer2013 import (
    FER_USAGES,
    LabeledFaces,
    load_fer2013,
    load_fer2013_folder,
    read_fer2013,
    write_fer2013,
)
from perception.thesis import FER_CLASSES

SEED = 2013


def _tree(root, rng, n_per=2):
    """A Kaggle-layout tree (PNG, lossless) and the splits it holds, in the reader's sorted order."""
    want: dict[str, tuple[list, list]] = {u: ([], []) for u in FER_USAGES}
    for split_dir, usages in (("train", ("Training",)), ("test", ("PrivateTest", "PublicTest"))):
        for c, name in sorted(enumerate(FER_CLASSES), key=lambda cn: cn[1]):
            folder = root / split_dir / name
            folder.mkdir(parents=True)
            files = []
            for usage in usages:
                for i in range(n_per):
                    img = rng.integers(0, 256, (48, 48), dtype=np.uint8)
                    files.append((f"{usage}_{c}{i:03d}.png", usage, img))
            for fname, usage, img in sorted(files):
                assert cv2.imwrite(str(folder / fname), img)
                want[usage][0].append(img)
                want[usage][1].append(c)
    return {u: LabeledFaces(np.stack(i), np.array(lab)) for u, (i, lab) in want.items()}


def test_folder_layout_matches_the_csv_reader(tmp_path):
    rng = np.random.default_rng(SEED)
    want = _tree(tmp_path / "fer", rng)
    got = read_fer2013(tmp_path / "fer")
    csv = load_fer2013(write_fer2013(tmp_path / "fer2013.csv", want))
    for u in FER_USAGES:
        assert len(got[u]) == 2 * 7
        np.testing.assert_array_equal(got[u].images, want[u].images)
        np.testing.assert_array_equal(got[u].labels, want[u].labels)
        np.testing.assert_array_equal(got[u].images, csv[u].images)  # two readers, one answer
        np.testing.assert_array_equal(got[u].labels, csv[u].labels)


def test_folder_without_prefixes_aliases_and_resize(tmp_path):
    root = tmp_path / "faces"
    (root / "train" / "Happiness").mkdir(parents=True)
    (root / "validation" / "surprised").mkdir(parents=True)
    (root / "test" / "ANGRY").mkdir(parents=True)
    big = np.zeros((96, 96), np.uint8)
    big[:, 48:] = 200  # resized with INTER_AREA: left half 0, right half 200
    cv2.imwrite(str(root / "train" / "Happiness" / "im0.png"), big)
    cv2.imwrite(str(root / "validation" / "surprised" / "im1.png"), np.full((48, 48), 7, np.uint8))
    colour = np.zeros((48, 48, 3), np.uint8)
    colour[..., 1] = 100  # pure green reads as grey 59 (0.587 * 100, OpenCV's BT.601 weights)
    cv2.imwrite(str(root / "test" / "ANGRY" / "im2.png"), colour)
    (root / "test" / "ANGRY" / ".DS_Store").write_bytes(b"junk")  # hidden files are skipped
    got = load_fer2013_folder(root)
    assert [len(got[u]) for u in FER_USAGES] == [1, 1, 1]
    assert got["Training"].labels[0] == FER_CLASSES.index("happy")
    assert got["PublicTest"].labels[0] == FER_CLASSES.index("surprise")
    assert got["PrivateTest"].labels[0] == FER_CLASSES.index("angry")
    img = got["Training"].images[0]
    assert img.shape == (48, 48) and (img[:, :24] == 0).all() and (img[:, 24:] == 200).all()
    assert abs(int(got["PrivateTest"].images[0, 0, 0]) - 59) <= 1


def test_folder_errors_name_the_problem(tmp_path):
    with pytest.raises(MalformedInputError, match="no such folder"):
        load_fer2013_folder(tmp_path / "missing")
    (tmp_path / "flat").mkdir()
    cv2.imwrite(str(tmp_path / "flat" / "a.png"), np.zeros((48, 48), np.uint8))
    with pytest.raises(MalformedInputError, match="not a FER2013 image-folder tree"):
        read_fer2013(tmp_path / "flat")
    unknown = tmp_path / "u" / "train" / "contempt"
    unknown.mkdir(parents=True)
    with pytest.raises(MalformedInputError, match=r"unknown class folder 'contempt'; valid: angry, disgust"):
        load_fer2013_folder(tmp_path / "u")
    bad = tmp_path / "b" / "train" / "sad"
    bad.mkdir(parents=True)
    (bad / "Training_1.jpg").write_bytes(b"\xff\xd8 not really a jpeg")
    with pytest.raises(MalformedInputError, match=r"Training_1\.jpg: unreadable image"):
        load_fer2013_folder(tmp_path / "b")
    empty = tmp_path / "e" / "train" / "sad"
    empty.mkdir(parents=True)
    with pytest.raises(MalformedInputError, match="no images"):
        load_fer2013_folder(tmp_path / "e")


def test_csv_impostors_get_a_clear_error(tmp_path):
    lfs = tmp_path / "fer2013.csv"
    lfs.write_text("version https://git-lfs.github.com/spec/v1\noid sha256:0123abcd\nsize 301072766\n")
    with pytest.raises(MalformedInputError, match="Git LFS pointer"):
        read_fer2013(lfs)
    html = tmp_path / "page.csv"
    html.write_text("\n  <!DOCTYPE html>\n<html><body>Sign in to Kaggle</body></html>\n")
    with pytest.raises(MalformedInputError, match="HTML/XML page"):
        load_fer2013(html)


@pytest.mark.parametrize("emotion", ["1_0", "\u0663", "1.0", " 1e0"])
def test_csv_numbers_are_plain_ascii(tmp_path, emotion):
    # int() accepts "1_0" and Arabic-Indic digits; a data file holds ASCII digits only.
    px = " ".join(["0"] * 2304)
    path = tmp_path / "f.csv"
    path.write_text(f"emotion,pixels,Usage\n{emotion},{px},Training\n", encoding="utf-8")
    with pytest.raises(MalformedInputError, match=r"f\.csv:2: emotion .* is not an integer"):
        load_fer2013(path)
    path.write_text(f"emotion,pixels,Usage\n1,{px[:-1]}1_0,Training\n", encoding="utf-8")
    with pytest.raises(MalformedInputError, match=r"f\.csv:2: pixels: value '1_0' is not an integer"):
        load_fer2013(path)
