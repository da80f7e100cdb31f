"""The thesis' printed t-test tables (Tables 4-4, 4-5, Appendix B): audit, repairs and the judges' scores."""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

import numpy as np

from seamless_sim import stats

__all__ = [
    "N_JUDGES",
    "analyse_table",
    "appendix_b_p",
    "audit_appendix_b",
    "parse_number",
    "reconstruct_full_precision",
    "thesis_human_scores",
]

# Printed x, y, d carry 3 decimals: |x - y - d| can reach 0.0005 (y rounded) + 0.0005 (d rounded).
_ROW_TOL = 0.001 + 1e-9
# Thesis 4.2.1: 42 male + 133 female judges; every human score should be a whole number of them, in %.
N_JUDGES = 42 + 133


def parse_number(s: str) -> float:
    """A number as the thesis prints it (a string) -> float."""
    return float(s)


def _decimals(s: str) -> int:
    return len(s.split(".")[1]) if "." in s else 0


def _fmt(v: float, like: str) -> str:
    """``v`` printed with as many decimals as the thesis string ``like``."""
    return f"{v:.{_decimals(like)}f}"


def _digits_changed(a: str, b: str) -> int | None:
    """How many characters differ between two equally long number strings (None if the lengths differ)."""
    return sum(c != d for c, d in zip(a, b, strict=True)) if len(a) == len(b) else None


def _is_adjacent_transposition(a: str, b: str) -> bool:
    diff = [i for i, (c, d) in enumerate(zip(a, b, strict=False)) if c != d]
    return (
        len(a) == len(b)
        and len(diff) == 2
        and diff[1] == diff[0] + 1
        and a[diff[0]] == b[diff[1]]
        and a[diff[1]] == b[diff[0]]
    )


def _on_judge_grid(y: float, decimals: int = 3) -> bool:
    """True if y (in %, rounded to ``decimals``) is k / 175 * 100 for a whole number k of judges."""
    k = y * N_JUDGES / 100.0
    return abs(k - round(k)) <= 0.5 * 10.0**-decimals * N_JUDGES / 100.0 + 1e-9


def _test_summary(res: stats.PairedTTestResult, printed: dict) -> dict:
    out = {"n": res.n, "df": res.df, "dbar": res.mean, "S_D": res.sd, "t": res.t, "p": res.p}
    out["t_rounded"] = _fmt(res.t, printed["t"])
    out["p_rounded"] = _fmt(res.p, printed["p"])
    out["reproduces_printed_t"] = out["t_rounded"] == printed["t"]
    out["reproduces_printed_p"] = out["p_rounded"] == printed["p"]
    return out


def _from_summary(dbar: float, sd: float, n: int, printed: dict, how: str) -> dict:
    """Compute t = dbar / (S_D / sqrt(n)) and its two-sided p from given (printed) intermediate values."""
    t = dbar / (sd / math.sqrt(n))
    p = stats.t_two_sided_p(t, n - 1)
    return {
        "how": how,
        "dbar": dbar,
        "S_D": sd,
        "t": t,
        "p": p,
        "t_rounded": _fmt(t, printed["t"]),
        "p_rounded": _fmt(p, printed["p"]),
        "reproduces_printed_t": _fmt(t, printed["t"]) == printed["t"],
        "reproduces_printed_p": _fmt(p, printed["p"]) == printed["p"],
    }


def _repair_candidates(xs: str, ys: str, ds: str) -> list[dict]:
    """The three single-field repairs that make d = x - y hold for one row, with evidence for each."""
    x, y, d = parse_number(xs), parse_number(ys), parse_number(ds)
    cands = [("x", xs, f"{y + d:.3f}"), ("y", ys, f"{x - d:.3f}"), ("d", ds, f"{x - y:.3f}")]
    out = []
    for field, printed, repaired in cands:
        c = {
            "field": field,
            "printed": printed,
            "repaired": repaired,
            "characters_changed": _digits_changed(printed, repaired),
            "adjacent_transposition": _is_adjacent_transposition(printed, repaired),
        }
        if field == "y":
            c["repaired_y_on_175_judge_grid"] = _on_judge_grid(parse_number(repaired))
        out.append(c)
    return out


def _pick_repair(row: dict, printed_d_in_dbar: bool) -> dict | None:
    """The repair the evidence singles out, with the reason; None where the table cannot decide.

    The printed dbar is the mean of the printed d column, so d is what the thesis computed with and the copy
    error is in x or y. Every human score is a share of the 175 judges (k / 175 * 100 %), which tells them
    apart.
    """
    if not printed_d_in_dbar:
        return None
    by = {c["field"]: c for c in row["candidates"]}
    if not row["printed_y_on_175_judge_grid"] and by["y"]["repaired_y_on_175_judge_grid"]:
        why = "the printed y is not a whole number of the 175 judges; y = x - d is"
        return {**by["y"], "reason": why}
    if row["printed_y_on_175_judge_grid"] and not by["y"]["repaired_y_on_175_judge_grid"]:
        why = "the printed y is a whole number of the 175 judges and y = x - d is not, so x is the copy error"
        return {**by["x"], "reason": why}
    return None


def _same_value_elsewhere(value: str, tables: dict) -> list[str]:
    """Where else in the two tables' x and y columns the printed string occurs (as 'Table 4-4 x clip 5')."""
    return [
        f"Table {name} {col} clip {clip}"
        for name, tab in tables.items()
        for col in ("x", "y")
        for clip, s in zip(tab["clip"], tab[col], strict=True)
        if s == value
    ]


def analyse_table(name: str, tab: dict, other: dict | None, tables: dict) -> dict:
    """Audit one thesis t-test table and re-compute its statistics every way the printed numbers allow.

    Args:
        name: Table name ("4-4").
        tab: The table as typed in (strings, see experiments/data/thesis_tables.json).
        other: The other table, to detect columns copied from it.
        tables: All tables by name, to find where else a suspect printed value occurs.

    Returns:
        A JSON-ready dict of every check and number.
    """
    printed = tab["printed"]
    n = len(tab["x"])
    if n != printed["n"]:
        raise ValueError(f"table {name}: {n} rows but the thesis says n = {printed['n']}")
    x = np.array([parse_number(s) for s in tab["x"]])
    y = np.array([parse_number(s) for s in tab["y"]])
    d = np.array([parse_number(s) for s in tab["d"]])
    dd = np.array([parse_number(s) for s in tab["d_minus_dbar"]])
    dd2 = np.array([parse_number(s) for s in tab["d_minus_dbar_sq"]])
    res: dict = {"title": tab["title"], "mood": tab["mood"], "n": n, "df": n - 1, "printed": printed}

    res["rows_with_d_not_x_minus_y"], res["human_scores_off_175_judge_grid"] = _row_checks(tab, x, y, d)
    rows = res["rows_with_d_not_x_minus_y"]
    _dbar_checks(name, tab, x, y, d, rows, tables, res)
    res["deviation_columns"] = _deviation_columns(tab, other, x, y, d, dd, dd2)
    res["S_D"] = _s_d(printed, x, y, d, dd2)
    res["t_test"] = _t_tests(tab, x, y, d, dd2, rows)
    return res


def _row_checks(tab: dict, x: np.ndarray, y: np.ndarray, d: np.ndarray) -> tuple[list[dict], list]:
    """Rows whose printed d is not x - y (with repair candidates), and clips whose y is off the judge grid."""
    n = len(x)
    rows = []
    for i in range(n):
        if abs(x[i] - y[i] - d[i]) > _ROW_TOL:
            rows.append(
                {
                    "clip": tab["clip"][i],
                    "x": tab["x"][i],
                    "y": tab["y"][i],
                    "printed_d": tab["d"][i],
                    "x_minus_y": round(float(x[i] - y[i]), 3),
                    "printed_y_on_175_judge_grid": _on_judge_grid(y[i]),
                    "candidates": _repair_candidates(tab["x"][i], tab["y"][i], tab["d"][i]),
                }
            )
    off_grid = [tab["clip"][i] for i in range(n) if not _on_judge_grid(y[i])]
    return rows, off_grid


def _dbar_checks(
    name: str,
    tab: dict,
    x: np.ndarray,
    y: np.ndarray,
    d: np.ndarray,
    rows: list[dict],
    tables: dict,
    res: dict,
) -> None:
    """Which d column the printed dbar was taken from (``res["dbar"]``); each bad row's repair is picked."""
    printed = tab["printed"]
    res["dbar"] = {
        "printed": printed["dbar"],
        "mean_printed_d": float(d.mean()),
        "mean_x_minus_y": float((x - y).mean()),
        "printed_d_reproduces": _fmt(d.mean(), printed["dbar"]) == printed["dbar"],
        "x_minus_y_reproduces": _fmt((x - y).mean(), printed["dbar"]) == printed["dbar"],
    }
    for r in rows:
        r["picked_repair"] = _pick_repair(r, res["dbar"]["printed_d_reproduces"])
        for c in r["candidates"]:
            if c["field"] in ("x", "y"):
                c["printed_value_also_at"] = [
                    w
                    for w in _same_value_elsewhere(c["printed"], tables)
                    if w != f"Table {name} {c['field']} clip {r['clip']}"
                ]


def _deviation_columns(
    tab: dict,
    other: dict | None,
    x: np.ndarray,
    y: np.ndarray,
    d: np.ndarray,
    dd: np.ndarray,
    dd2: np.ndarray,
) -> dict:
    """The printed d - dbar and (d - dbar)^2 columns against d, their SUM, and copies from the other table."""
    printed = tab["printed"]
    n = len(x)
    dev = d - d.mean()
    dev_ok = np.abs(dd - dev) <= 0.001 + 1e-9
    sq_ok = np.abs(dd2 - dd**2) <= np.abs(dd) * 0.001 + 0.0005 + 1e-9  # square of a value rounded to 0.001
    col = {
        "rows_matching_d_minus_dbar": int(dev_ok.sum()),
        "rows_matching_square_of_printed_d_minus_dbar": int(sq_ok.sum()),
        "sum_printed_d_minus_dbar": round(float(dd.sum()), 3),
        "sum_printed_squares": round(float(dd2.sum()), 3),
        "sum_squares_from_printed_d": float(np.sum(dev**2)),
        "sum_squares_from_x_minus_y": float(np.sum(((x - y) - (x - y).mean()) ** 2)),
        "printed_SUM": printed["sum_sq"],
        "printed_SUM_is_sum_of_printed_squares": f"{dd2.sum():.3f}" == printed["sum_sq"],
        "printed_SUM_minus_SS_of_printed_d": float(parse_number(printed["sum_sq"]) - np.sum(dev**2)),
    }
    if other is not None:
        m = min(n, len(other["d_minus_dbar"]))
        col["d_minus_dbar_copied_from_other_table"] = tab["d_minus_dbar"][:m] == other["d_minus_dbar"][
            :m
        ] and n <= len(other["d_minus_dbar"])
        col["squares_copied_from_other_table"] = tab["d_minus_dbar_sq"][:m] == other["d_minus_dbar_sq"][
            :m
        ] and n <= len(other["d_minus_dbar_sq"])
    return col


def _s_d(printed: dict, x: np.ndarray, y: np.ndarray, d: np.ndarray, dd2: np.ndarray) -> dict:
    """S_D re-computed from every column, and whether the printed one is rounded or truncated."""
    n = len(x)
    sd_d = float(np.std(d, ddof=1))
    out = {
        "printed": printed["S_D"],
        "from_printed_d": sd_d,
        "from_x_minus_y": float(np.std(x - y, ddof=1)),
        "from_printed_SUM": math.sqrt(parse_number(printed["sum_sq"]) / (n - 1)),
        "from_printed_squares_column": math.sqrt(dd2.sum() / (n - 1)),
    }
    if printed["S_D"] is not None:
        out["printed_d_rounds_to_printed"] = _fmt(sd_d, printed["S_D"]) == printed["S_D"]
        out["printed_d_truncates_to_printed"] = math.floor(
            sd_d * 10 ** _decimals(printed["S_D"])
        ) / 10 ** _decimals(printed["S_D"]) == parse_number(printed["S_D"])

    return out


def _t_tests(
    tab: dict, x: np.ndarray, y: np.ndarray, d: np.ndarray, dd2: np.ndarray, rows: list[dict]
) -> dict:
    """Every t and p: from raw pairs, printed d, printed summaries, repairs, full-precision judges."""
    printed = tab["printed"]
    n = len(x)
    dbar_p = parse_number(printed["dbar"])
    ways = {
        "raw_pairs": _test_summary(stats.paired_t_test(x, y), printed),
        "printed_d": _test_summary(stats.paired_t_test_from_differences(d), printed),
        "printed_dbar_and_SUM": _from_summary(
            dbar_p,
            math.sqrt(parse_number(printed["sum_sq"]) / (n - 1)),
            n,
            printed,
            "dbar and SUM as printed",
        ),
        "printed_dbar_and_squares_column": _from_summary(
            dbar_p,
            math.sqrt(dd2.sum() / (n - 1)),
            n,
            printed,
            "dbar as printed, S_D from the printed squares",
        ),
    }
    if printed["S_D"] is not None:
        ways["printed_dbar_and_S_D"] = _from_summary(
            dbar_p, parse_number(printed["S_D"]), n, printed, "dbar and S_D as printed"
        )
    xr, yr = x.copy(), y.copy()
    repairs = []
    for r in rows:
        rep = r["picked_repair"]
        if rep is not None:
            i = tab["clip"].index(r["clip"])
            (xr if rep["field"] == "x" else yr)[i] = parse_number(rep["repaired"])
            repairs.append({"clip": r["clip"], "field": rep["field"], "value": rep["repaired"]})
    if repairs:
        ways["repaired_raw_pairs"] = _test_summary(stats.paired_t_test(xr, yr), printed)
        ways["repaired_raw_pairs"]["repairs"] = repairs
    if all(_on_judge_grid(v) for v in yr):
        ways["full_precision_judges"] = reconstruct_full_precision(tab, xr, yr, repairs)
    return ways


def _trunc(v: float, like: str) -> str:
    """``v`` truncated toward zero to as many decimals as ``like`` (how a hand copy of more digits reads)."""
    k = 10 ** _decimals(like)
    return _fmt(math.trunc(v * k) / k, like)


def reconstruct_full_precision(tab: dict, x: np.ndarray, y: np.ndarray, repairs: list[dict]) -> dict:
    """Re-do the thesis' arithmetic with each human score as the exact share k / 175 of the judges.

    The printed y are those shares rounded to 3 decimals; a spreadsheet would have carried all digits. Every
    intermediate column is compared with the printed one to the printed decimals.

    Args:
        tab: The table as typed in.
        x: Model scores (repaired where a copy error was found), shape (n,).
        y: Human scores (repaired likewise), shape (n,), each on the 175-judge grid.
        repairs: The repairs applied, for the record.

    Returns:
        Numbers, per-column match counts and the t-test of the reconstruction.
    """
    printed = tab["printed"]
    k = np.round(y * N_JUDGES / 100.0)
    y_exact = k * 100.0 / N_JUDGES
    d = x - y_exact
    res = stats.paired_t_test(x, y_exact)
    dev = d - res.mean
    ss = float(np.sum(dev**2))

    def matches(values: np.ndarray, col: str) -> int:
        return sum(_fmt(v, s) == s for v, s in zip(values, tab[col], strict=True))

    out = _test_summary(res, printed)
    out.update(
        {
            "how": "y = k / 175 exactly" + (" after the repairs" if repairs else ""),
            "judges_per_clip": [int(v) for v in k],
            "repairs": repairs,
            "rows_matching_printed_d": matches(d, "d"),
            "rows_matching_printed_d_minus_dbar": matches(dev, "d_minus_dbar"),
            "rows_matching_printed_squares": matches(dev**2, "d_minus_dbar_sq"),
            "sum_squares": ss,
            "sum_squares_matches_printed_SUM": _fmt(ss, printed["sum_sq"]) == printed["sum_sq"],
            "dbar_rounded": _fmt(res.mean, printed["dbar"]),
            "dbar_truncated": _trunc(res.mean, printed["dbar"]),
        }
    )
    if printed["S_D"] is not None:
        out["S_D_rounded"] = _fmt(res.sd, printed["S_D"])
        out["S_D_truncated"] = _trunc(res.sd, printed["S_D"])
    return out


def _critical(tab_b: dict, df: int) -> tuple[list[float], list[str]]:
    row = tab_b["rows"].get(str(df))
    if row is None:
        raise ValueError(f"Appendix B has no row for df = {df}")
    return [parse_number(s) for s in row], row


def appendix_b_p(tab_b: dict, t: float, df: int) -> dict:
    """What the thesis' t table (Appendix B) says about the two-sided p of ``t``, against the exact p.

    Args:
        tab_b: Appendix B as typed in.
        t: The statistic.
        df: Degrees of freedom.

    Returns:
        The bracketing columns, linear and log-linear interpolation of p, and the exact p.
    """
    crit, _ = _critical(tab_b, df)
    two = [parse_number(s) for s in tab_b["two_tails"]]
    at = abs(t)
    j = max(i for i, c in enumerate(crit) if c <= at)  # columns increase with t
    out = {"df": df, "t": t, "exact_p": stats.t_two_sided_p(t, df)}
    if j + 1 >= len(crit):
        out.update({"bracket_p": [0.0, two[-1]], "bracket_t": [crit[-1], math.inf]})
        return out
    t0, t1, p0, p1 = crit[j], crit[j + 1], two[j], two[j + 1]
    w = (at - t0) / (t1 - t0)
    out.update(
        {
            "bracket_t": [t0, t1],
            "bracket_p": [p1, p0],
            "linear_interpolation_p": p0 + w * (p1 - p0),
            "log_linear_interpolation_p": math.exp(math.log(p0) + w * (math.log(p1) - math.log(p0))),
            "exact_critical_t": [stats.t_ppf(1 - p0 / 2, df), stats.t_ppf(1 - p1 / 2, df)],
        }
    )
    return out


def audit_appendix_b(tab_b: dict) -> list[dict]:
    """Every Appendix B entry that differs from the exact quantile rounded to the printed decimals."""
    cum = [parse_number(s) for s in tab_b["cumulative_probability"]]
    bad = []
    for key, row in tab_b["rows"].items():
        for c, s in zip(cum, row, strict=True):
            exact = statistics.NormalDist().inv_cdf(c) if key == "Z" else stats.t_ppf(c, float(key))
            if _fmt(exact, s) != s:
                bad.append({"df": key, "cumulative_probability": c, "printed": s, "exact": exact})
    return bad


def thesis_human_scores(data_path: str | Path) -> dict:
    """The thesis judges' scores per mood (Tables 4-4, 4-5; y column, repaired where part (a) finds a copy error).

    Returns:
        ``{"positive": {...}, "negative": {...}}`` with the table, n, mean, SD (n - 1), the scores and the
        repairs applied; also the model's (x) mean for reference.
    """
    tables = json.loads(Path(data_path).read_text())["tables"]
    names = list(tables)
    out = {}
    for i, name in enumerate(names):
        tab = tables[name]
        r = analyse_table(name, tab, tables[names[1 - i]] if len(names) == 2 else None, tables)
        x = np.array([parse_number(s) for s in tab["x"]])
        y = np.array([parse_number(s) for s in tab["y"]])
        repairs = []
        for row in r["rows_with_d_not_x_minus_y"]:
            rep = row["picked_repair"]
            if rep is not None:
                i_clip = tab["clip"].index(row["clip"])
                (x if rep["field"] == "x" else y)[i_clip] = parse_number(rep["repaired"])
                repairs.append({"clip": row["clip"], "field": rep["field"], "value": rep["repaired"]})
        out[tab["mood"]] = {
            "table": name,
            "n": len(y),
            "human_mean": float(y.mean()),
            "human_sd": float(y.std(ddof=1)),
            "model_mean": float(x.mean()),
            "model_sd": float(x.std(ddof=1)),
            "repairs": repairs,
        }
    if set(out) != {"positive", "negative"}:
        raise ValueError(f"{data_path}: expected one positive and one negative table, got {sorted(out)}")
    return out
