import json
from pathlib import Path

import pytest

from seamless_sim import thesis_tables

DATA = Path(__file__).resolve().parents[1] / "experiments" / "data" / "thesis_tables.json"


def test_table_4_4_audit_finds_the_copy_error_and_reproduces_the_printed_t():
    data = json.loads(DATA.read_text())
    tables = data["tables"]
    res = thesis_tables.analyse_table("4-4", tables["4-4"], tables["4-5"], tables)
    assert res["n"] == 15 and res["df"] == 14
    assert res["t_test"]["printed_d"]["reproduces_printed_t"]
    assert not res["t_test"]["raw_pairs"]["reproduces_printed_t"]
    picked = [r["picked_repair"] for r in res["rows_with_d_not_x_minus_y"] if r["picked_repair"]]
    assert [(p["field"], p["repaired"]) for p in picked] == [("y", "41.714")]


def test_appendix_b_audit_and_the_judges_scores():
    data = json.loads(DATA.read_text())
    errs = {(e["df"], e["printed"]) for e in thesis_tables.audit_appendix_b(data["appendix_b"])}
    assert errs == {("3", "1.256"), ("8", "2.869"), ("Z", "0.064")}
    human = thesis_tables.thesis_human_scores(DATA)
    assert set(human) == {"positive", "negative"}
    assert human["positive"]["n"] == 15 and human["negative"]["n"] == 13
    assert human["positive"]["repairs"] == [{"clip": 4, "field": "y", "value": "41.714"}]
    assert thesis_tables.N_JUDGES == 175
    assert thesis_tables.parse_number("0.061") == pytest.approx(0.061)
