"""The seamless-sim command line: subcommands run, bad input exits non-zero, doc tables and --help are current."""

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


def test_robot_doc_tables_match_the_code():
    page = (assets.REPO_ROOT / "docs" / "robot.md").read_text()
    stale = "docs/robot.md's {} table is stale: paste it from `seamless-sim info --markdown`"
    assert info.joint_markdown() in page, stale.format("joint")
    assert info.gains_markdown() in page, stale.format("gains")


def test_demo_without_video(tmp_path, capsys):
    assert cli.main(["servo-demo", "--no-video", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "servo_demo.json").read_text())
    assert summary["final_error_deg"]["right_q2"] < 0.1


@pytest.mark.smoke
def test_every_command_has_help():
    for name in cli.COMMANDS:
        with pytest.raises(SystemExit) as exc:
            cli.main([name, "--help"])
        assert exc.value.code == 0


def test_unknown_command_and_console_script():
    res = subprocess.run([sys.executable, "-m", "seamless_sim.cli", "fly"], capture_output=True, text=True)
    assert res.returncode != 0 and "invalid choice" in res.stderr


def _subparsers(parser):
    (sub,) = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    return sub.choices


@pytest.mark.smoke
def test_every_help_shows_its_defaults():
    """Each option with a value default shows it in its help (``(default: X)`` from cli.HelpFormatter, or its text)."""
    import argparse

    missing = []
    subs = _subparsers(cli.build_parser())
    assert set(subs) == set(cli.COMMANDS)
    for name, parser in subs.items():
        assert isinstance(parser._get_formatter(), cli.HelpFormatter), name
        for action in parser._actions:
            default = action.default
            if any(default is v for v in (None, False, True, argparse.SUPPRESS)) or action.nargs == 0:
                continue
            help_text = " ".join(parser._get_formatter()._expand_help(action).split())
            values = default if isinstance(default, list | tuple) else [default]
            shown = [(str(v), format(v, "g") if isinstance(v, float) else str(v)) for v in values]
            if not all(a in help_text or b in help_text for a, b in shown):
                missing.append(f"{name} {'/'.join(action.option_strings) or action.dest}={default!r}: {help_text!r}")
    assert not missing, "\n".join(missing)


def test_help_formatter_adds_value_defaults_only():
    import argparse

    p = argparse.ArgumentParser(formatter_class=cli.HelpFormatter)
    p.add_argument("--n", type=int, default=0, help="count")
    p.add_argument("--flag", action="store_true", help="a flag")
    p.add_argument("--path", default=None, help="a path")
    p.add_argument("--mode", default="a", help="mode (default a: fast)")
    text = " ".join(p.format_help().split())
    assert "count (default: 0)" in text  # 0 is a value, not "no default"
    assert "a flag (default" not in text and "a path (default" not in text
    assert "(default a: fast)" in text and "fast) (default" not in text
