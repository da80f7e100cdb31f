"""The PPO training curves (``envs.training.plot_curves``): labelled axes, a legend, right 95 % bands."""

import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from scipy import stats  # noqa: E402

from envs.training import _read_log, plot_curves  # noqa: E402
from seamless_sim import assets  # noqa: E402

Z95 = 1.959963984540054


@pytest.fixture
def figures(monkeypatch):
    """The figures plot_curves draws, kept open instead of closed so that the test can inspect them."""
    kept, close = [], plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: kept.append(fig))
    yield kept
    for fig in kept:
        close(fig)


def _rows():
    # 20 missed episodes (no decision time), then 20 successes with returns 0..19 / 19 and decision time 2 s.
    rows = [{"timesteps": 10 * (i + 1), "success": 0, "return": -1.0, "decision_time": None}
            for i in range(20)]  # fmt: skip
    rows += [{"timesteps": 210 + 10 * i, "success": 1, "return": i / 19, "decision_time": 2.0 + 0.1 * (i % 2)}
             for i in range(20)]  # fmt: skip
    return rows


def _band_at(ax, x):
    """(low, high) of the filled band's vertices at x."""
    (coll,) = ax.collections
    ys = [v[1] for p in coll.get_paths() for v in p.vertices if v[0] == pytest.approx(x)]
    return min(ys), max(ys)


def _mean_line(ax):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("mean of the last")]
    return np.asarray(line.get_ydata(), dtype=float)


def test_curves_have_labels_a_legend_and_a_full_success_axis(tmp_path, figures):
    path = plot_curves(_rows(), tmp_path / "curves.png", window=20)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 5_000
    (fig,) = figures
    success, ret, decision = fig.axes
    assert success.get_ylabel() == "success (ball in the preferred box) [%]"
    assert ret.get_ylabel() == "episode return" and decision.get_ylabel() == "decision time [s]"
    assert all(ax.get_xlabel() == "environment steps (PPO)" for ax in fig.axes)
    low, high = success.get_ylim()
    assert low <= 0 and high >= 100  # shares from 0, not cut
    legend = [t.get_text() for t in success.get_legend().get_texts()]
    assert legend == ["one training episode", "95 % interval of the mean", "mean of the last 20 episodes"]
    assert "20 episodes" in fig._suptitle.get_text()


def test_bands_are_the_wilson_and_t_intervals_of_the_window(tmp_path, figures):
    plot_curves(_rows(), tmp_path / "curves.png", window=20)
    success, ret, decision = figures[0].axes
    # The last window is the 20 successes: 100 %, Wilson's lower bound is n / (n + z^2).
    assert _mean_line(success)[-1] == pytest.approx(100.0)
    lo, hi = _band_at(success, 400)
    assert lo == pytest.approx(100 * 20 / (20 + Z95**2)) and hi == pytest.approx(100.0)
    # Halfway (episode 30): 10 of the last 20 succeed.
    p, n = 0.5, 20
    half = Z95 * math.sqrt(p * (1 - p) / n + Z95**2 / (4 * n * n)) / (1 + Z95**2 / n)
    centre = (p + Z95**2 / (2 * n)) / (1 + Z95**2 / n)
    assert _band_at(success, 300) == pytest.approx((100 * (centre - half), 100 * (centre + half)))
    # Returns of the last window: Student t interval of the mean (scipy as the reference).
    r = np.arange(20) / 19
    ref = stats.t.interval(0.95, len(r) - 1, loc=r.mean(), scale=stats.sem(r))
    assert _mean_line(ret)[-1] == pytest.approx(r.mean())
    assert _band_at(ret, 400) == pytest.approx(ref)
    # Decision times: the missed episodes have none; the window mean is over the decided ones only.
    d = _mean_line(decision)
    assert np.isnan(d[:20]).all() and d[-1] == pytest.approx(2.05)
    # No interval over fewer than 10 decided episodes (episode 28 has 8), one from 10 on (episode 30).
    with pytest.raises(ValueError):
        _band_at(decision, 280)
    dt = 2.0 + 0.1 * (np.arange(10) % 2)
    ref = stats.t.interval(0.95, 9, loc=dt.mean(), scale=stats.sem(dt))
    assert _band_at(decision, 300) == pytest.approx(ref)


def test_no_episodes_still_writes_a_figure(tmp_path, figures):
    path = plot_curves([], tmp_path / "empty.png")
    assert path.stat().st_size > 1_000


def test_committed_run_redraws(tmp_path, figures):
    rows = _read_log(assets.REPO_ROOT / "experiments" / "results" / "ppo_imitation" / "episodes.csv")
    assert len(rows) > 100
    plot_curves(rows, tmp_path / "ppo_curves.png")
    success = figures[0].axes[0]
    expected = 100 * np.mean([r["success"] for r in rows[-100:]])
    assert _mean_line(success)[-1] == pytest.approx(expected)
