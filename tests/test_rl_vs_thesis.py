"""experiments/rl_vs_thesis.py: the thesis rule's threshold sweep on shared persons, tables and plot."""

import json


def test_threshold_sweep_on_the_same_persons(tmp_path, run_script):
    out = tmp_path / "r"
    argv = ["--thresholds", "60", "80", "--episodes", "2", "--seed", "31", "--control-episodes", "1",
            "--face-scores", "--mode", "serial", "--quiet", "--out", str(out), "--policy", "rnd=random"]  # fmt: skip
    res = run_script("rl_vs_thesis", *argv)
    assert res.returncode == 0, res.stderr
    doc = json.loads((out / "rl_vs_thesis.json").read_text())
    cells = {c["name"]: c for c in doc["results"]["cells"]}
    assert set(cells) == {"thesis@60", "thesis@80", "thesis@80,control", "rnd", "rnd,control"}
    assert cells["rnd"]["policy"] == "random" and cells["rnd"]["seeds"] == [31, 32]
    assert cells["thesis@60"]["seeds"] == cells["thesis@80"]["seeds"] == [31, 32]
    # Same persons, same play until a score first reaches 60: the lower threshold never drops later.
    assert cells["thesis@60"]["decision_time_mean_s"] < cells["thesis@80"]["decision_time_mean_s"]
    assert "| `thesis@80,control` | 1 |" in (out / "rl_vs_thesis.md").read_text()
    assert (out / "rl_vs_thesis.png").stat().st_size > 10_000

