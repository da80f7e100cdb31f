import argparse
import json
from pathlib import Path

from seamless_sim import scripting
from seamless_sim.provenance import REPO


def test_markdown_table_rule_and_alignment():
    md = scripting.markdown_table(["a", "b"], [[1, "x"], ["`y`", 2.5]], align="lr")
    assert md == "| a | b |\n| --- | ---: |\n| 1 | x |\n| `y` | 2.5 |\n"


def test_run_config_order_paths_and_extra():
    args = argparse.Namespace(seed=3, data=str(REPO / "experiments" / "data" / "x.json"), out=REPO / "o")
    cfg = scripting.run_config("demo.py", args, ["--seed", "3"], paths=("data",), extra={"note": "n"})
    assert list(cfg) == ["command", "args", "python", "numpy", "note", "source"]
    assert cfg["command"] == "experiments/demo.py --seed 3"
    assert cfg["args"] == {"seed": 3, "data": "experiments/data/x.json", "out": "o"}


def test_write_results_and_fail(tmp_path, capsys):
    path = scripting.write_results(tmp_path / "r.json", {"a": [1, 2]})
    assert Path(path).read_text() == json.dumps({"a": [1, 2]}, indent=1) + "\n"
    assert scripting.fail("demo.py", ValueError("bad --x")) == 2
    assert capsys.readouterr().err == "demo.py: error: ValueError: bad --x\n"
