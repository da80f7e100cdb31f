"""Paired t-test as in thesis Eq. 4-1..4-3; the Student t distribution comes from scipy."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import special
from scipy import stats as _sps

from seamless_sim.errors import InvalidInputError

__all__ = [
    "ALTERNATIVES",
    "PairedTTestResult",
    "paired_t_test",
    "paired_t_test_from_differences",
    "regularized_incomplete_beta",
    "t_cdf",
    "t_interval",
    "t_pdf",
    "t_ppf",
    "t_sf",
    "t_two_sided_p",
]

ALTERNATIVES = ("two-sided", "greater", "less")

_EPS = float(np.finfo(float).eps)
# A spread of differences below this many ulps of the data's magnitude is rounding noise (for example
# x = y + 0.1 in binary floats), not a variance: t would be a meaningless 1e15.
_ZERO_VARIANCE_ULPS = 16.0


# ---------------------------------------------------------------------------------------------------------
# The Student t distribution (scipy), with this package's argument checks


def _check_positive(name: str, v: object) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    bad = ~(np.isfinite(v) & (v > 0.0))
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InvalidInputError(f"{name}{list(idx) if idx else ''} must be finite and > 0, got {v[idx]}")
    return v


def _check_not_nan(name: str, v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if np.any(np.isnan(v)):
        idx = tuple(int(i) for i in np.argwhere(np.isnan(v))[0])
        raise InvalidInputError(f"{name}{list(idx) if idx else ''} is nan")
    return v


def _out(v: np.ndarray) -> float | np.ndarray:
    v = np.asarray(v, dtype=float)
    return float(v) if v.ndim == 0 else v


def regularized_incomplete_beta(
    a: float | np.ndarray, b: float | np.ndarray, x: float | np.ndarray
) -> float | np.ndarray:
    """Regularized incomplete beta function I_x(a, b) (``scipy.special.betainc``).

    Args:
        a: First shape parameter, > 0; broadcast with ``b`` and ``x``.
        b: Second shape parameter, > 0.
        x: Point in [0, 1].

    Returns:
        I_x(a, b) in [0, 1]: a float for scalar input, else an array of the broadcast shape.

    Raises:
        InvalidInputError: A parameter is not finite and > 0, or x is NaN or outside [0, 1].
    """
    a = _check_positive("a", a)
    b = _check_positive("b", b)
    x = _check_not_nan("x", x)
    if np.any((x < 0.0) | (x > 1.0)):
        raise InvalidInputError(f"x must lie in [0, 1], got {x[(x < 0.0) | (x > 1.0)][0]}")
    return _out(special.betainc(a, b, x))


def t_cdf(t: float | np.ndarray, df: float | np.ndarray) -> float | np.ndarray:
    """Student t cumulative distribution P(T <= t).

    ``scipy.stats.t.cdf``.

    Args:
        t: Statistic (dimensionless), any shape; +-inf allowed.
        df: Degrees of freedom, finite and > 0 (need not be an integer); broadcast with ``t``.

    Returns:
        P(T <= t): a float for scalar input, else an array of the broadcast shape.

    Raises:
        InvalidInputError: ``t`` is NaN or ``df`` is not finite and > 0.
    """
    return _out(_sps.t.cdf(_check_not_nan("t", t), _check_positive("df", df)))


def t_sf(t: float | np.ndarray, df: float | np.ndarray) -> float | np.ndarray:
    """Student t survival function P(T > t), accurate in the far upper tail (not computed as 1 - cdf).

    Args:
        t: Statistic, any shape.
        df: Degrees of freedom, finite and > 0; broadcast with ``t``.

    Returns:
        P(T > t), shaped like the broadcast of ``t`` and ``df`` (float for scalars).

    Raises:
        InvalidInputError: ``t`` is NaN or ``df`` is not finite and > 0.
    """
    return _out(_sps.t.sf(_check_not_nan("t", t), _check_positive("df", df)))


def t_two_sided_p(t: float | np.ndarray, df: float | np.ndarray) -> float | np.ndarray:
    """Two-sided p-value P(|T| >= |t|) = 2 P(T > |t|) (scipy's survival function: accurate in the far tails).

    Args:
        t: Statistic, any shape.
        df: Degrees of freedom, finite and > 0; broadcast with ``t``.

    Returns:
        The two-sided p-value in [0, 1] (float for scalars).

    Raises:
        InvalidInputError: ``t`` is NaN or ``df`` is not finite and > 0.
    """
    t = _check_not_nan("t", t)
    return _out(np.minimum(2.0 * _sps.t.sf(np.abs(t), _check_positive("df", df)), 1.0))


def t_pdf(t: float | np.ndarray, df: float | np.ndarray) -> float | np.ndarray:
    """Student t probability density.

    Args:
        t: Statistic, any shape.
        df: Degrees of freedom, finite and > 0; broadcast with ``t``.

    Returns:
        The density at ``t`` (float for scalars).

    Raises:
        InvalidInputError: ``t`` is NaN or ``df`` is not finite and > 0.
    """
    return _out(_sps.t.pdf(_check_not_nan("t", t), _check_positive("df", df)))


def t_interval(values: object, level: float = 0.95) -> list[float]:
    """Student-t confidence interval ``[low, high]`` of the mean of ``values`` (one value per unit).

    Args:
        values: The measurements, shape (n,); n >= 2 gives an interval, n == 1 gives [nan, nan].
        level: Two-sided confidence level in (0, 1).

    Returns:
        ``[mean - h, mean + h]`` with ``h = t_ppf((1 + level) / 2, n - 1) * sd / sqrt(n)`` (``sd`` with ddof 1).
    """
    v = _check_not_nan("values", np.asarray(values, dtype=float).ravel())
    if not 0.0 < float(level) < 1.0:
        raise InvalidInputError(f"level must lie in (0, 1), got {level!r}")
    if v.size == 0:
        raise InvalidInputError("values is empty")
    mean = float(v.mean())
    if v.size == 1:
        return [float("nan"), float("nan")]
    half = float(t_ppf((1.0 + float(level)) / 2.0, v.size - 1) * v.std(ddof=1) / np.sqrt(v.size))
    return [mean - half, mean + half]


def t_ppf(q: float | np.ndarray, df: float | np.ndarray) -> float | np.ndarray:
    """Student t quantile: the t with P(T <= t) = q (q = 0.975 gives the two-tailed 5 % critical value).

    ``scipy.stats.t.ppf``.

    Args:
        q: Cumulative probability in [0, 1] (0 and 1 give -inf and +inf).
        df: Degrees of freedom, finite and > 0; broadcast with ``q``.

    Returns:
        The quantile (float for scalars).

    Raises:
        InvalidInputError: ``q`` is NaN or outside [0, 1], or ``df`` is not finite and > 0.
    """
    q = _check_not_nan("q", q)
    if np.any((q < 0.0) | (q > 1.0)):
        raise InvalidInputError(f"q must lie in [0, 1], got {q[(q < 0.0) | (q > 1.0)][0]}")
    return _out(_sps.t.ppf(q, _check_positive("df", df)))


# ---------------------------------------------------------------------------------------------------------
# Paired t-test (thesis Eq. 4-1 .. 4-3)


@dataclass(frozen=True)
class PairedTTestResult:
    """Result of a paired t-test on n pairs; array fields have the batch shape of the input.

    Attributes:
        n: Number of pairs.
        df: Degrees of freedom, n - 1.
        mean: Mean difference dbar = sum(d_i) / n (Eq. 4-1), in the units of the scores.
        sd: Standard deviation of the differences S_D = sqrt(sum((d_i - dbar)^2) / (n - 1)) (Eq. 4-2).
        se: Standard error S_D / sqrt(n).
        t: t = (dbar - mu) / (S_D / sqrt(n)) (Eq. 4-3), dimensionless.
        p: p-value of ``t`` with ``df`` degrees of freedom under ``alternative``.
        mu: Hypothesised mean difference mu_d (the thesis' null hypothesis is mu_d = 0).
        alternative: "two-sided" (the thesis' test), "greater" (mean d > mu) or "less".
    """

    n: int
    df: int
    mean: float | np.ndarray
    sd: float | np.ndarray
    se: float | np.ndarray
    t: float | np.ndarray
    p: float | np.ndarray
    mu: float = 0.0
    alternative: str = "two-sided"

    def __post_init__(self) -> None:
        if self.alternative not in ALTERNATIVES:
            raise InvalidInputError(
                f"alternative must be one of {', '.join(ALTERNATIVES)}, got {self.alternative!r}"
            )
        if self.n < 2 or self.df != self.n - 1:
            raise InvalidInputError(f"need n >= 2 and df = n - 1, got n={self.n}, df={self.df}")


def _check_scores(name: str, v: object) -> np.ndarray:
    try:
        arr = np.asarray(v, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be an array of numbers: {exc}") from None
    if arr.ndim == 0:
        raise InvalidInputError(f"{name} must have shape (..., n), got a scalar")
    bad = ~np.isfinite(arr)
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InvalidInputError(f"{name}{list(idx)} is {arr[idx]}: every score must be finite")
    return arr


def _power_of_two(v: np.ndarray) -> np.ndarray:
    """A power of two in (v / 2, v] (1 where ``v`` is 0): dividing by it is exact and leaves values < 2."""
    return np.where(v > 0.0, np.ldexp(1.0, np.frexp(v)[1] - 1), 1.0)


def _check_n(n: int) -> None:
    if n < 2:
        raise InvalidInputError(f"a paired t-test needs n >= 2 pairs, got n = {n}")


def _test(d: np.ndarray, scale: np.ndarray, name: str, mu: float, alternative: str) -> PairedTTestResult:
    if alternative not in ALTERNATIVES:
        raise InvalidInputError(f"alternative must be one of {', '.join(ALTERNATIVES)}, got {alternative!r}")
    if not math.isfinite(mu):
        raise InvalidInputError(f"mu must be finite, got {mu}")
    n = d.shape[-1]
    _check_n(n)
    if not np.all(np.isfinite(d)):
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(d))[0])
        raise InvalidInputError(f"{name} overflows at {list(idx)}: the scores exceed the float range")
    # Eq. 4-1 and 4-2, each on values scaled by a power of two (exact, so the same bits as the plain formulas)
    # so that neither the sum nor the squares can overflow.
    unit = _power_of_two(np.max(np.abs(d), axis=-1))
    mean = unit * (np.sum(d / unit[..., None], axis=-1) / n)  # Eq. 4-1
    dev = d - mean[..., None]
    unit = _power_of_two(np.max(np.abs(dev), axis=-1))
    sd = unit * np.sqrt(np.sum((dev / unit[..., None]) ** 2, axis=-1) / (n - 1))  # Eq. 4-2
    flat = sd <= _ZERO_VARIANCE_ULPS * _EPS * scale
    if np.any(flat):
        idx = tuple(int(i) for i in np.argwhere(flat)[0])
        where = f" in batch row {list(idx)}" if idx else ""
        raise InvalidInputError(
            f"the differences {name}{where} have zero variance (every d = {float(mean[idx]):.6g}): "
            "S_D = 0, so t = (dbar - mu) / (S_D / sqrt(n)) is undefined"
        )
    se = sd / math.sqrt(n)
    t = (mean - mu) / se  # Eq. 4-3
    df = n - 1
    if alternative == "two-sided":
        p = t_two_sided_p(t, df)
    elif alternative == "greater":
        p = t_sf(t, df)
    else:
        p = t_cdf(t, df)

    def out(v: np.ndarray | float) -> float | np.ndarray:
        return float(v) if np.ndim(v) == 0 else np.asarray(v)

    return PairedTTestResult(
        n=n,
        df=df,
        mean=out(mean),
        sd=out(sd),
        se=out(se),
        t=out(t),
        p=out(p),
        mu=float(mu),
        alternative=alternative,
    )


def paired_t_test(
    x: object, y: object, *, mu: float = 0.0, alternative: str = "two-sided"
) -> PairedTTestResult:
    """Paired t-test of x against y exactly as thesis Eq. 4-1..4-3: d = x - y, dbar, S_D, t, df = n - 1.

    Same statistic and p as ``scipy.stats.ttest_rel(x, y, axis=-1)``.

    Args:
        x: Scores of the first method, shape (..., n) (the thesis: the model's accuracy per clip, in %).
        y: Scores of the second method on the same n subjects, same shape as ``x`` (the human judges').
        mu: Hypothesised mean difference mu_d under the null hypothesis.
        alternative: "two-sided" (the thesis), "greater" (mean of x - y > mu) or "less".

    Returns:
        The test result; fields are floats for 1-D input, arrays of shape (...) for batched input.

    Raises:
        InvalidInputError: Shapes differ, n < 2, a score is NaN or infinite, the differences have zero
            variance (t undefined), ``mu`` is not finite or ``alternative`` is unknown.
    """
    xa = _check_scores("x", x)
    ya = _check_scores("y", y)
    if xa.shape != ya.shape:
        raise InvalidInputError(
            f"x has shape {xa.shape} but y has shape {ya.shape}: paired samples need one y per x"
        )
    _check_n(xa.shape[-1])
    scale = np.maximum(np.max(np.abs(xa), axis=-1), np.max(np.abs(ya), axis=-1))
    with np.errstate(over="ignore"):  # an overflowing x - y is reported by _test
        d = xa - ya
    return _test(d, scale, "d = x - y", mu, alternative)


def paired_t_test_from_differences(
    d: object, *, mu: float = 0.0, alternative: str = "two-sided"
) -> PairedTTestResult:
    """Paired t-test from the differences d_i = x_i - y_i alone (the thesis tables' d column).

    Same as ``scipy.stats.ttest_1samp(d, mu, axis=-1)``.

    Args:
        d: Differences, shape (..., n).
        mu: Hypothesised mean difference mu_d under the null hypothesis.
        alternative: "two-sided", "greater" (mean d > mu) or "less".

    Returns:
        The test result (see ``paired_t_test``).

    Raises:
        InvalidInputError: n < 2, a difference is NaN or infinite, zero variance, bad ``mu`` or
            ``alternative``.
    """
    da = _check_scores("d", d)
    _check_n(da.shape[-1])
    return _test(da, np.max(np.abs(da), axis=-1), "d", mu, alternative)
