"""The BVH reader benchmark runs end to end on tiny files (current reader only) and records what it saw."""

from __future__ import annotations

import json
from pathlib import Path


def test_bench_readers_bvh_smoke(tmp_path: Path, run_script) -> None:
    out = tmp_path / "out"
    proc = run_script("bench_readers_bvh", "--no-old", "--mb", "0.05", "--frames-2000", "5", "--cases",
                      "header_1e9", "valid_100mb", "joints_2000", "fifo", "--out", str(out))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    cases = {c["case"]: c for c in json.loads((out / "bvh.json").read_text())["cases"]}
    assert cases["header_1e9"]["new"]["outcome"].startswith("MalformedInputError: ")
    assert ":133: Frames: 1000000000 is more than the limit" in cases["header_1e9"]["new"]["outcome"]
    assert cases["valid_100mb"]["new"]["outcome"].startswith("read ")
    assert cases["joints_2000"]["new"]["outcome"] == "read 5 frames"
    assert "take.bvh: not a regular file" in cases["fifo"]["new"]["outcome"]
    assert all(c["old"] is None for c in cases.values())
