"""`perceive --plot`'s timeline (`plot_timeline`): labelled axes, legends, dots coloured by mobility."""

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

from perception.estimator import MoodEstimate  # noqa: E402
from seamless_sim.commands.perceive import plot_timeline  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def figures(monkeypatch):
    """The figures plot_timeline draws, kept open instead of closed so that the test can inspect them."""
    kept, close = [], plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: kept.append(fig))
    yield kept
    for fig in kept:
        close(fig)


def _estimate(path=True):
    # 12 steps: states A..J, then missing, then B; happy faces on even steps, sad on odd, none on the last.
    states = np.array([0, 1, 2, 3, 4, 5, 6, 7, 8, 9, -1, 1])
    face = np.zeros((12, 7))
    for i in range(11):
        face[i, 3 if i % 2 == 0 else 4] = 0.5 + i / 40  # 3 happy, 4 sad (FER-2013 order)
    p = np.linspace(0.9, 0.1, 12)
    return MoodEstimate(t=np.arange(12) * 0.1, states=states, face=face, p_positive=p,
                        path=(p < 0.5).astype(np.int8) if path else None)  # fmt: skip


def test_timeline_has_labels_legends_and_mobility_colours(tmp_path, figures):
    out = plot_timeline(_estimate(), tmp_path / "sub" / "t.png", "title", truth=np.zeros(12, dtype=int))
    assert out == tmp_path / "sub" / "t.png" and out.read_bytes()[:8] == PNG
    (fig,) = figures
    body, face, mood = fig.axes
    assert body.get_ylabel() == "body state (per 100 ms step)"
    assert face.get_ylabel().replace("\n", " ") == "face CNN confidence (+ positive / - negative group)"
    assert mood.get_ylabel().replace("\n", " ") == "P(positive) / mood (1 = positive)"
    assert mood.get_xlabel() == "time [s]"
    assert [t.get_text() for t in body.get_legend().get_texts()] == ["mobile (A-D)", "immobile (E-J)"]
    assert [t.get_text() for t in face.get_legend().get_texts()] == ["positive face", "negative face"]
    assert [t.get_text() for t in mood.get_legend().get_texts()] == [
        "filtered P(positive)", "Viterbi (1 = positive)", "true mood"]  # fmt: skip
    mobile, still = body.collections
    assert sorted(mobile.get_offsets()[:, 1]) == [0, 1, 1, 2, 3]  # A-D, and the B after the gap
    assert sorted(still.get_offsets()[:, 1]) == [4, 5, 6, 7, 8, 9]  # E-J; the missing step is not drawn
    orange, blue = matplotlib.colors.to_rgba("tab:orange"), matplotlib.colors.to_rgba("tab:blue")
    assert tuple(mobile.get_facecolor()[0]) == orange and tuple(still.get_facecolor()[0]) == blue
    assert [tick.get_text() for tick in body.get_yticklabels()] == list("ABCDEFGHIJ")


def test_timeline_without_a_viterbi_path(tmp_path, figures):
    plot_timeline(_estimate(path=False), tmp_path / "t.png")
    labels = [t.get_text() for t in figures[0].axes[2].get_legend().get_texts()]
    assert labels == ["filtered P(positive)"]


def test_a_failed_plot_leaves_the_old_png(tmp_path, figures, monkeypatch):
    target = tmp_path / "t.png"
    target.write_bytes(b"old")

    def broken(self, fh, **kwargs):
        fh.write(PNG)  # part of a PNG, then a failure
        raise RuntimeError("disk full")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        plot_timeline(_estimate(), target)
    assert target.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["t.png"]
