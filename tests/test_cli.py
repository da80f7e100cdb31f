"""The seamless-sim command line: subcommands run, bad input exits non-zero, README tables are current."""

import json
import subprocess
import sys

import pytest

from seamless_sim import assets, cli
from seamless_sim.commands import info


def test_info_json(capsys):
    assert cli.main(["info", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["joint"] for r in rows][:3] == ["neck_roll", "neck_yaw", "left_q1"]
    assert rows[2]["torque_limit_nm"] == 30.0


def test_info_table(capsys):
    assert cli.main(["info"]) == 0
    out = capsys.readouterr().out
    assert "left_q4" in out and "EC 60 flat" in out


def test_build_assets_check_passes_on_committed_files(capsys):
    assert cli.main(["build-assets", "--check"]) == 0


def test_build_assets_writes_elsewhere(tmp_path, capsys):
    assert cli.main(["build-assets", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "scene.xml").read_text() == assets.SCENE_XML.read_text()


def test_readme_tables_match_the_code():
    readme = (assets.REPO_ROOT / "README.md").read_text()
    assert info.joint_markdown() in readme, "README joint table is stale: paste `seamless-sim info --markdown`"
    assert info.gains_markdown() in readme, "README gains table is stale: paste `seamless-sim info --markdown`"


def test_demo_without_video(tmp_path, capsys):
    assert cli.main(["servo-demo", "--no-video", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "servo_demo.json").read_text())
    assert summary["final_error_deg"]["right_q2"] < 0.1


def test_every_command_has_help():
    for name in cli.COMMANDS:
        with pytest.raises(SystemExit) as exc:
            cli.main([name, "--help"])
        assert exc.value.code == 0


def test_unknown_command_and_console_script():
    res = subprocess.run([sys.executable, "-m", "seamless_sim.cli", "fly"], capture_output=True, text=True)
    assert res.returncode != 0 and "invalid choice" in res.stderr
