import dataclasses
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from scipy import special
from scipy import stats as sps

from seamless_sim import stats
from seamless_sim.errors import InvalidInputError, SeamlessError

SEED = 20261213
REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "experiments" / "data" / "thesis_tables.json"


def _rng(offset=0):
    seed = SEED + offset
    print(f"seed {seed}")
    return np.random.default_rng(seed)


def _random_pairs(rng):
    n = int(rng.choice([2, 3, 4, 5, 8, 13, 15, 30, 100, 500]))
    kind = rng.integers(4)
    scale = 10.0 ** rng.uniform(-3, 3)
    if kind == 0:  # scores in % like the thesis
        x = rng.uniform(0, 100, n)
        y = rng.uniform(0, 100, n)
    elif kind == 1:  # strongly paired: y = x + shift + small noise
        x = rng.normal(50, 20, n) * scale
        y = x + rng.normal(rng.normal(0, 1), 0.3, n) * scale
    elif kind == 2:  # heavy tails
        x = rng.standard_t(2, n) * scale
        y = rng.standard_t(2, n) * scale
    else:  # large offset, small spread
        x = 1e4 + rng.normal(0, 1, n) * scale
        y = 1e4 + rng.normal(0.5, 1, n) * scale
    return x, y


# ---------------------------------------------------------------------------------------------------------
# Paired t-test against scipy


@pytest.mark.parametrize("alternative", stats.ALTERNATIVES)
def test_paired_t_test_matches_scipy_ttest_rel(alternative):
    rng = _rng(stats.ALTERNATIVES.index(alternative))
    for _ in range(150):
        x, y = _random_pairs(rng)
        mu = 0.0 if rng.random() < 0.5 else float(rng.normal(0, np.std(x - y)))
        res = stats.paired_t_test(x, y, mu=mu, alternative=alternative)
        d = x - y
        ref = (
            sps.ttest_1samp(d, mu, alternative=alternative)
            if mu
            else sps.ttest_rel(x, y, alternative=alternative)
        )
        assert res.n == len(x) and res.df == len(x) - 1 == ref.df
        np.testing.assert_allclose(res.mean, np.mean(d), rtol=1e-13, atol=1e-13 * np.max(np.abs(d)))
        np.testing.assert_allclose(res.sd, np.std(d, ddof=1), rtol=1e-12)
        np.testing.assert_allclose(res.se, res.sd / math.sqrt(res.n), rtol=1e-14)
        np.testing.assert_allclose(res.t, ref.statistic, rtol=1e-10)
        np.testing.assert_allclose(res.p, ref.pvalue, rtol=1e-9, atol=1e-300)
        assert res.mu == mu and res.alternative == alternative


def test_paired_t_test_follows_thesis_equations_literally():
    rng = _rng(10)
    x, y = rng.uniform(0, 100, 15), rng.uniform(0, 100, 15)
    d = [xi - yi for xi, yi in zip(x, y, strict=True)]
    n = len(d)
    dbar = sum(d) / n  # Eq. 4-1
    s_d = math.sqrt(sum((di - dbar) ** 2 for di in d) / (n - 1))  # Eq. 4-2
    t = (dbar - 0.0) / (s_d / math.sqrt(n))  # Eq. 4-3
    res = stats.paired_t_test(x, y)
    assert res.mean == pytest.approx(dbar, rel=1e-14)
    assert res.sd == pytest.approx(s_d, rel=1e-14)
    assert res.t == pytest.approx(t, rel=1e-13)
    # two-sided p from the t distribution with n - 1 degrees of freedom
    assert res.p == pytest.approx(2 * sps.t.sf(abs(t), n - 1), rel=1e-11)


def test_batched_input_matches_scipy_along_last_axis():
    rng = _rng(11)
    x = rng.normal(0, 1, (4, 3, 12))
    y = x + rng.normal(0.3, 1, (4, 3, 12))
    res = stats.paired_t_test(x, y)
    ref = sps.ttest_rel(x, y, axis=-1)
    assert res.t.shape == res.p.shape == res.mean.shape == res.sd.shape == (4, 3)
    np.testing.assert_allclose(res.t, ref.statistic, rtol=1e-11)
    np.testing.assert_allclose(res.p, ref.pvalue, rtol=1e-10)
    single = stats.paired_t_test(x[2, 1], y[2, 1])
    assert single.t == pytest.approx(res.t[2, 1], rel=1e-14)


def test_from_differences_matches_ttest_1samp():
    rng = _rng(12)
    for _ in range(100):
        x, y = _random_pairs(rng)
        d = x - y
        mu = float(rng.normal(0, np.std(d)))
        for alt in stats.ALTERNATIVES:
            res = stats.paired_t_test_from_differences(d, mu=mu, alternative=alt)
            ref = sps.ttest_1samp(d, mu, alternative=alt)
            np.testing.assert_allclose(res.t, ref.statistic, rtol=1e-10)
            np.testing.assert_allclose(res.p, ref.pvalue, rtol=1e-9, atol=1e-300)
        assert stats.paired_t_test_from_differences(d).t == pytest.approx(
            stats.paired_t_test(x, y).t, rel=1e-12
        )


def test_edge_cases_match_scipy():
    cases = [
        ([1.0, 2.0], [0.0, 0.5]),  # n = 2, df = 1 (Cauchy)
        ([1.0, 2.0, 3.0], [1.0, 2.0, 3.5]),  # one nonzero difference
        ([0.0, 0.0, 1e-9], [0.0, 0.0, 0.0]),  # tiny but real spread
        ([1.0, 1.0 + 1e-9, 1.0], [0.0, 0.0, 0.0]),  # spread 1e-9 around a mean of 1
        ([5.0] * 50 + [6.0], [5.0] * 51),  # large n, one outlier
        (list(range(100)), [v + 2 + (-1) ** v * 1e-6 for v in range(100)]),  # huge t, p ~ 0
    ]
    for x, y in cases:
        res = stats.paired_t_test(x, y)
        ref = sps.ttest_rel(x, y)
        np.testing.assert_allclose(res.t, ref.statistic, rtol=1e-9)
        np.testing.assert_allclose(res.p, ref.pvalue, rtol=1e-8, atol=1e-300)
        assert 0.0 <= res.p <= 1.0
    # extreme magnitudes: neither the sum nor the squares overflow (the plain formulas would)
    d = np.array([1.5e308, 1.5e308, -1e308])
    res = stats.paired_t_test(d, np.zeros(3))
    assert res.mean == pytest.approx((2 / 3) * 1e308, rel=1e-15)
    assert res.sd == pytest.approx(float(np.std(d / 1e308, ddof=1)) * 1e308, rel=1e-14)
    assert res.t == pytest.approx(sps.ttest_1samp(d / 1e308, 0.0).statistic, rel=1e-13)
    with pytest.raises(InvalidInputError, match=r"overflows at \[0\]"):
        stats.paired_t_test([1.7e308, 0.0], [-1.7e308, 1.0])
    # zero mean difference -> t = 0, p = 1
    res = stats.paired_t_test([1.0, 2.0, 3.0], [2.0, 1.0, 3.0])
    assert res.t == 0.0 and res.p == 1.0


def test_result_is_frozen_with_plain_floats():
    res = stats.paired_t_test([1.0, 2.0, 4.0], [0.5, 2.5, 2.0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.t = 0.0
    for field in ("mean", "sd", "se", "t", "p"):
        assert type(getattr(res, field)) is float
    assert type(res.n) is int and type(res.df) is int
    with pytest.raises(InvalidInputError):
        stats.PairedTTestResult(n=3, df=2, mean=0, sd=1, se=1, t=0, p=1, alternative="both")
    with pytest.raises(InvalidInputError):
        stats.PairedTTestResult(n=3, df=3, mean=0, sd=1, se=1, t=0, p=1)


# ---------------------------------------------------------------------------------------------------------
# Input validation


@pytest.mark.parametrize(
    ("x", "y", "match"),
    [
        ([1.0, 2.0, 3.0], [1.0, 2.0], r"x has shape \(3,\) but y has shape \(2,\)"),
        ([[1.0, 2.0]], [1.0, 2.0], r"shape \(1, 2\) but y has shape \(2,\)"),
        ([1.0], [2.0], r"n >= 2 pairs, got n = 1"),
        ([], [], r"n >= 2 pairs, got n = 0"),
        ([1.0, 2.0, float("nan")], [0.0, 1.0, 2.0], r"x\[2\] is nan"),
        ([1.0, 2.0, 3.0], [0.0, float("inf"), 2.0], r"y\[1\] is inf"),
        ([[1.0, 2.0], [3.0, float("nan")]], [[0.0, 0.0], [0.0, 0.0]], r"x\[1, 1\] is nan"),
        (3.0, 2.0, r"x must have shape \(\.\.\., n\), got a scalar"),
        (["a", "b"], [1.0, 2.0], r"x must be an array of numbers"),
        ([4.0, 5.0, 6.0], [1.0, 2.0, 3.0], r"zero variance \(every d = 3\)"),
        ([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], r"zero variance \(every d = 0\)"),
        (
            [[1.0, 2.0], [4.0, 5.0]],
            [[0.0, 0.0], [1.0, 2.0]],
            r"in batch row \[1\] have zero variance \(every d = 3\)",
        ),
    ],
)
def test_invalid_input_raises_clear_error(x, y, match):
    with pytest.raises(InvalidInputError, match=match) as info:
        stats.paired_t_test(x, y)
    assert isinstance(info.value, SeamlessError) and isinstance(info.value, ValueError)


def test_rounding_noise_counts_as_zero_variance():
    # x - 0.1 in binary floats: the differences are 0.1 give or take an ulp, which is not a variance
    x = np.array([0.3, 0.7, 1.1, 123.4])
    y = x - 0.1
    d = x - y
    assert np.std(d, ddof=1) > 0.0  # numpy sees a (meaningless) spread
    with pytest.raises(InvalidInputError, match="zero variance"):
        stats.paired_t_test(x, y)
    with pytest.raises(InvalidInputError, match="zero variance"):
        stats.paired_t_test_from_differences([0.1, 0.1, 0.1])


def test_other_arguments_are_checked():
    with pytest.raises(InvalidInputError, match="alternative must be one of"):
        stats.paired_t_test([1.0, 2.0], [0.0, 0.5], alternative="both")
    with pytest.raises(InvalidInputError, match="mu must be finite"):
        stats.paired_t_test([1.0, 2.0], [0.0, 0.5], mu=float("nan"))
    with pytest.raises(InvalidInputError, match=r"d\[1\] is nan"):
        stats.paired_t_test_from_differences([1.0, float("nan")])
    with pytest.raises(InvalidInputError, match="t is nan"):
        stats.t_cdf(float("nan"), 3)
    for bad in (0.0, -1.0, float("inf"), float("nan")):
        with pytest.raises(InvalidInputError, match="df must be finite and > 0"):
            stats.t_two_sided_p(1.0, bad)
    with pytest.raises(InvalidInputError, match=r"df\[1\] must be finite"):
        stats.t_sf([1.0, 2.0], [3.0, -1.0])
    with pytest.raises(InvalidInputError, match=r"q must lie in \[0, 1\]"):
        stats.t_ppf(1.5, 3)
    with pytest.raises(InvalidInputError, match=r"x must lie in \[0, 1\]"):
        stats.regularized_incomplete_beta(1.0, 2.0, -0.1)
    with pytest.raises(InvalidInputError, match="a must be finite and > 0"):
        stats.regularized_incomplete_beta(0.0, 2.0, 0.5)


# ---------------------------------------------------------------------------------------------------------
# Student t distribution without scipy, checked against scipy and closed forms

_DFS = [0.3, 1.0, 2.0, 3.5, 7.0, 12.0, 14.0, 30.0, 100.0, 1e3, 1e5]
_TS = np.array([0.0, 1e-8, 1e-3, 0.1, 0.5, 1.0, 1.5, 2.0, 2.03, 3.4, 5.0, 10.0, 40.0, 1e3, 1e6])


@pytest.mark.parametrize("df", _DFS)
def test_t_distribution_matches_scipy(df):
    t = np.concatenate([-_TS[::-1], _TS])
    rtol = 1e-12 if df <= 1e3 else 1e-10
    tiny = 1e-290  # below this scipy and we both run into the float range
    # scipy 1.17's t.cdf is off by ~3e-9 at |t| <= 1e-3 for df = 1 (0.500000004743 at t = 1e-8, exact
    # 0.5 + atan(1e-8) / pi = 0.500000003183); those points are checked against closed forms below.
    near0 = np.abs(t) < 1e-2 if df == 1.0 else np.zeros(t.shape, bool)
    for ours, ref in [
        (stats.t_cdf(t, df), sps.t.cdf(t, df)),
        (stats.t_sf(t, df), sps.t.sf(t, df)),
        (stats.t_pdf(t, df), sps.t.pdf(t, df)),
        (stats.t_two_sided_p(t, df), 2 * sps.t.sf(np.abs(t), df)),
    ]:
        assert ours.shape == t.shape
        m = (ref > tiny) & ~near0
        np.testing.assert_allclose(ours[m], ref[m], rtol=rtol)
        assert np.all(ours[ref <= tiny] <= 1e-280)


def test_t_distribution_random_against_scipy():
    rng = _rng(20)
    df = np.exp(rng.uniform(np.log(0.2), np.log(2000), 2000))
    t = rng.standard_t(2, 2000) * rng.choice([0.01, 1.0, 10.0], 2000)
    np.testing.assert_allclose(stats.t_cdf(t, df), sps.t.cdf(t, df), rtol=1e-11)
    np.testing.assert_allclose(stats.t_two_sided_p(t, df), 2 * sps.t.sf(np.abs(t), df), rtol=1e-11)


def test_t_closed_forms_for_one_and_two_degrees_of_freedom():
    t = np.array([-1e12, -300.0, -7.0, -1.0, -0.01, -1e-8, 0.0, 1e-8, 1e-3, 0.3, 2.0, 50.0, 1e9])
    # df = 1 is the Cauchy distribution: F(t) = atan2(1, -t) / pi, written so that both tails stay exact.
    # scipy 1.17's t.cdf is off by up to 3e-9 relative near t = 0 for df = 1 (1.5e-9 absolute at t = 1e-8):
    # far below what a p-value needs, so the distribution is scipy's and the tolerance says so.
    np.testing.assert_allclose(stats.t_cdf(t, 1.0), np.arctan2(1.0, -t) / np.pi, rtol=1e-8)
    np.testing.assert_allclose(stats.t_sf(t, 1.0), np.arctan2(1.0, t) / np.pi, rtol=1e-8)
    # df = 2: F(t) = 1/2 + t / (2 sqrt(2 + t^2)); upper tail written without cancellation
    np.testing.assert_allclose(
        stats.t_cdf(t[t >= 0], 2.0), 0.5 + t[t >= 0] / (2 * np.sqrt(2 + t[t >= 0] ** 2)), rtol=1e-8
    )
    pos = t[t > 0]
    sf2 = 1.0 / (np.sqrt(2 + pos * pos) * (np.sqrt(2 + pos * pos) + pos))
    np.testing.assert_allclose(stats.t_sf(pos, 2.0), sf2, rtol=1e-8)
    assert stats.t_two_sided_p(math.inf, 5) == 0.0
    assert stats.t_cdf(-math.inf, 5) == 0.0 and stats.t_cdf(math.inf, 5) == 1.0
    # far tail of df = 1 below 1e-200: 2 / (pi t)
    assert stats.t_two_sided_p(1e200, 1.0) == pytest.approx(2 / (math.pi * 1e200), rel=1e-12)


def test_t_ppf_matches_scipy_and_inverts_cdf():
    q = np.array([1e-300, 1e-12, 1e-4, 0.0005, 0.025, 0.3, 0.5, 0.6, 0.95, 0.975, 0.995, 0.999, 1 - 1e-12])
    # scipy 1.17's t.ppf is unreliable below q ~ 1e-200 (+inf for q = 1e-300, df = 3), so the checks start
    # at 1e-12, which no test statistic of this project comes near.
    np.testing.assert_allclose(stats.t_ppf(q[1:], 0.5), sps.t.ppf(q[1:], 0.5), rtol=1e-11)
    for df in [1.0, 2.0, 3.0, 12.0, 14.0, 60.0, 1000.0]:
        ours = stats.t_ppf(q[1:], df)
        np.testing.assert_allclose(ours, sps.t.ppf(q[1:], df), rtol=1e-11)
        np.testing.assert_allclose(stats.t_cdf(ours, df), q[1:], rtol=1e-9)
    assert stats.t_ppf(0.0, 3) == -math.inf and stats.t_ppf(1.0, 3) == math.inf and stats.t_ppf(0.5, 3) == 0.0
    # Appendix B values used for the thesis' tests: two-tailed 5 % and 1 % critical values
    assert round(stats.t_ppf(0.975, 14), 3) == 2.145
    assert round(stats.t_ppf(0.995, 12), 3) == 3.055


def test_regularized_incomplete_beta_matches_scipy():
    rng = _rng(30)
    a = np.exp(rng.uniform(np.log(0.1), np.log(500), 3000))
    b = np.exp(rng.uniform(np.log(0.1), np.log(500), 3000))
    x = rng.uniform(0, 1, 3000)
    ours = stats.regularized_incomplete_beta(a, b, x)
    ref = special.betainc(a, b, x)
    np.testing.assert_allclose(ours, ref, rtol=1e-11, atol=1e-15)
    # symmetry I_x(a, b) = 1 - I_{1-x}(b, a), and the endpoints
    np.testing.assert_allclose(ours, 1 - stats.regularized_incomplete_beta(b, a, 1 - x), atol=1e-13)
    assert stats.regularized_incomplete_beta(2.0, 3.0, 0.0) == 0.0
    assert stats.regularized_incomplete_beta(2.0, 3.0, 1.0) == 1.0
    # I_x(1, 1) = x and I_x(a, 1) = x^a
    assert stats.regularized_incomplete_beta(1.0, 1.0, 0.37) == pytest.approx(0.37, rel=1e-14)
    assert stats.regularized_incomplete_beta(3.5, 1.0, 0.6) == pytest.approx(0.6**3.5, rel=1e-13)


# ---------------------------------------------------------------------------------------------------------
# The thesis' Tables 4-4 and 4-5 (experiments/data/thesis_tables.json), to the printed precision


def _table(name):
    tab = json.loads(DATA.read_text())["tables"][name]
    return {
        k: np.array([float(v) for v in tab[k]]) for k in ("x", "y", "d", "d_minus_dbar", "d_minus_dbar_sq")
    }


def test_thesis_t_and_p_reproduced_from_printed_d_column():
    # Table 4-4: thesis t = 2.03, p = 0.061 (n = 15); Table 4-5: t = 3.40, p = 0.005 (n = 13)
    pos = stats.paired_t_test_from_differences(_table("4-4")["d"])
    assert pos.n == 15 and f"{pos.t:.2f}" == "2.03" and f"{pos.p:.3f}" == "0.061"
    assert f"{pos.mean:.4f}" == "14.0047"  # the printed dbar
    neg = stats.paired_t_test_from_differences(_table("4-5")["d"])
    assert neg.n == 13 and f"{neg.t:.2f}" == "3.40" and f"{neg.p:.3f}" == "0.005"
    assert f"{neg.mean:.3f}" == "22.918"
    # scipy agrees on the exact values
    assert pos.p == pytest.approx(sps.ttest_1samp(_table("4-4")["d"], 0.0).pvalue, rel=1e-10)


def test_thesis_raw_pairs_reproduce_table_4_5_but_not_table_4_4():
    neg = stats.paired_t_test(_table("4-5")["x"], _table("4-5")["y"])
    assert f"{neg.t:.2f}" == "3.40" and f"{neg.p:.3f}" == "0.005"
    pos = stats.paired_t_test(_table("4-4")["x"], _table("4-4")["y"])
    # clip 4 prints d = 46.676 but x - y = 88.390 - 47.714 = 40.676: the raw pairs give other numbers
    assert f"{pos.t:.2f}" == "2.01" and f"{pos.p:.3f}" == "0.064"
    y = _table("4-4")["y"].copy()
    y[3] = 41.714  # = 73 / 175 judges; the printed 47.714 is no whole number of the 175 judges
    fixed = stats.paired_t_test(_table("4-4")["x"], y)
    assert f"{fixed.t:.2f}" == "2.03" and f"{fixed.p:.3f}" == "0.061"


def test_thesis_tables_copy_errors_are_where_the_report_says():
    t44, t45 = _table("4-4"), _table("4-5")
    bad44 = np.flatnonzero(np.abs(t44["x"] - t44["y"] - t44["d"]) > 0.001 + 1e-9) + 1
    bad45 = np.flatnonzero(np.abs(t45["x"] - t45["y"] - t45["d"]) > 0.001 + 1e-9) + 1
    assert bad44.tolist() == [4] and bad45.tolist() == [8]
    # Table 4-5's d - dbar and (d - dbar)^2 columns are Table 4-4's first 13 rows
    np.testing.assert_array_equal(t45["d_minus_dbar"], t44["d_minus_dbar"][:13])
    np.testing.assert_array_equal(t45["d_minus_dbar_sq"], t44["d_minus_dbar_sq"][:13])
    # every human score is k / 175 (42 + 133 judges), except Table 4-4 clip 4
    k = np.concatenate([t44["y"], t45["y"]]) * 1.75
    off = np.flatnonzero(np.abs(k - np.round(k)) > 0.001)
    assert off.tolist() == [3]


def test_exp2_thesis_part_writes_json_and_plot(tmp_path, run_script):
    proc = run_script("exp2_mood", "--part", "thesis", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "copy error y 47.714 -> 41.714" in out and "copy error x 96.310 -> 96.130" in out
    res = json.loads((tmp_path / "thesis.json").read_text())["results"]
    t44, t45 = res["tables"]["4-4"], res["tables"]["4-5"]
    assert (
        t44["t_test"]["printed_d"]["reproduces_printed_t"]
        and t44["t_test"]["printed_d"]["reproduces_printed_p"]
    )
    assert not t44["t_test"]["raw_pairs"]["reproduces_printed_t"]
    assert t44["t_test"]["repaired_raw_pairs"]["reproduces_printed_p"]
    assert t45["t_test"]["raw_pairs"]["reproduces_printed_p"]
    assert not t45["t_test"]["printed_dbar_and_squares_column"]["reproduces_printed_t"]
    assert t45["deviation_columns"]["d_minus_dbar_copied_from_other_table"]
    assert not t45["deviation_columns"]["printed_SUM_is_sum_of_printed_squares"]
    assert t44["deviation_columns"]["printed_SUM_is_sum_of_printed_squares"]
    assert t44["S_D"]["printed_d_truncates_to_printed"] and not t44["S_D"]["printed_d_rounds_to_printed"]
    # with every human score the exact share k / 175 of the judges and the two copy errors repaired, the
    # printed d column and SUM of both tables (and Table 4-4's deviation columns) come out to the last digit
    fp44, fp45 = t44["t_test"]["full_precision_judges"], t45["t_test"]["full_precision_judges"]
    assert fp44["repairs"] == [{"clip": 4, "field": "y", "value": "41.714"}]
    assert fp45["repairs"] == [{"clip": 8, "field": "x", "value": "96.130"}]
    assert fp44["judges_per_clip"][3] == 73
    assert fp44["rows_matching_printed_d"] == fp44["rows_matching_printed_d_minus_dbar"] == 15
    assert fp44["rows_matching_printed_squares"] == 15 and fp44["sum_squares_matches_printed_SUM"]
    assert fp45["rows_matching_printed_d"] == 13 and fp45["sum_squares_matches_printed_SUM"]
    assert fp44["dbar_truncated"] == "14.0047" != fp44["dbar_rounded"]
    assert fp44["S_D_truncated"] == "26.677" != fp44["S_D_rounded"]
    assert fp44["reproduces_printed_t"] and fp44["reproduces_printed_p"] and fp45["reproduces_printed_p"]
    b = t44["appendix_b"]
    assert b["bracket_p"] == [0.05, 0.1] and b["linear_interpolation_p"] == pytest.approx(0.0646, abs=1e-4)
    errs = {(e["df"], e["printed"]) for e in res["appendix_b_errors"]}
    assert errs == {("3", "1.256"), ("8", "2.869"), ("Z", "0.064")}
    assert res["text_claims"]["model_clips_over_70"] == {"printed": 17, "computed": 17}
    assert res["text_claims"]["human_clips_over_70"] == {"printed": 5, "computed": 5}
    assert (tmp_path / "thesis_pairs.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _thesis_text():
    """The thesis' plain text (J. Inthiam, "Mood perception model for social robot based on human facial and
    bodily expression"), from the file that SEAMLESS_THESIS_TXT names; skipped without it."""
    c = os.environ.get("SEAMLESS_THESIS_TXT", "")
    if c and Path(c).is_file():
        return Path(c).read_text().splitlines()
    pytest.skip("thesis text not found (set SEAMLESS_THESIS_TXT to its plain-text file)")


def test_typed_tables_match_the_thesis_text():
    lines = _thesis_text()
    data = json.loads(DATA.read_text())
    for tab in data["tables"].values():
        first, last = tab["source_lines"]["rows"]
        rows = [lines[i - 1].split("\t") for i in range(first, last + 1)]
        cols = ("x", "y", "d", "d_minus_dbar", "d_minus_dbar_sq")
        assert [[str(c)] + [tab[k][i] for k in cols] for i, c in enumerate(tab["clip"])] == rows
        footer = lines[tab["source_lines"]["footer"] - 1]
        assert tab["printed"]["dbar"] in footer and f"SUM={tab['printed']['sum_sq']}" in footer
        text = " ".join(
            lines[i - 1] for i in range(tab["source_lines"]["text"][0], tab["source_lines"]["text"][1] + 1)
        )
        assert f"t-value = {tab['printed']['t']}, p-value = {tab['printed']['p']}" in text
    b = data["appendix_b"]
    first, last = b["source_lines"]["rows"]
    rows = [lines[i - 1].split("\t") for i in range(first, last + 1)]
    assert [[k] + v for k, v in b["rows"].items()] == rows


def test_exp2_missing_data_file_exits_nonzero_with_one_line(tmp_path, run_script):
    proc = run_script("exp2_mood", "--data", tmp_path / "missing.json", "--out", tmp_path)
    assert proc.returncode == 2
    err = proc.stderr.strip()
    assert err.startswith("exp2_mood.py: error: FileNotFoundError") and "\n" not in err
