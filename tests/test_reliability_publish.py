"""Multi-file outputs published as a set (old set or new set after a kill at any point); temporary files cleaned;
training commands never write into the installed package."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from perception.io import finish_publish, publish_files, remove_stale_temps, resolve_published, user_data_dir
from seamless_sim import cli

REPO = Path(__file__).resolve().parents[1]
TINY_IK = ["--samples", "2000", "--steps", "2", "--batch", "64", "--hidden", "8", "--layers", "1", "--heads", "1",
           "--no-progress"]  # fmt: skip


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _old_set(d: Path) -> tuple[Path, Path]:
    (d / "w.pt").write_text("old weights")
    (d / "w.json").write_text("old record")
    return d / "w.pt", d / "w.json"


def test_publish_writes_the_set_and_an_error_leaves_the_old_one(tmp_path):
    w, r = _old_set(tmp_path)
    with pytest.raises(RuntimeError), publish_files(w, r) as (tw, tr):
        tw.write_text("new weights")
        raise RuntimeError("training failed while saving")
    assert (w.read_text(), r.read_text()) == ("old weights", "old record")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.json", "w.pt"]  # no temporary files left
    with publish_files(w, r) as (tw, tr):
        tw.write_text("new weights")
        tr.write_text("new record")
    assert (w.read_text(), r.read_text()) == ("new weights", "new record")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.json", "w.pt"]
    with pytest.raises(FileNotFoundError, match="did not write"), publish_files(w, r) as (tw, tr):
        tw.write_text("only one of the two")
    assert (w.read_text(), r.read_text()) == ("new weights", "new record")


_KILLER = textwrap.dedent("""
    import os, sys
    from pathlib import Path
    from perception.io import publish_files
    k, real, n = int(sys.argv[2]), os.replace, [0]
    def replace(a, b):
        n[0] += 1
        if n[0] == k:
            os._exit(9)  # killed before this rename
        return real(a, b)
    os.replace = replace
    d = Path(sys.argv[1])
    with publish_files(d / "w.pt", d / "w.json") as (tw, tr):
        tw.write_text("new weights")
        tr.write_text("new record")
""")


@pytest.mark.parametrize("kill_at", [1, 2, 3, 4, 99])
def test_a_kill_at_any_rename_leaves_readers_the_old_set_or_the_new_set(tmp_path, kill_at):
    """os.replace calls: 1 commits the journal, 2 and 3 move the files, 4 is the journal's removal (none)."""
    w, r = _old_set(tmp_path)
    proc = subprocess.run([sys.executable, "-c", _KILLER, str(tmp_path), str(kill_at)], capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert proc.returncode == (9 if kill_at <= 3 else 0), proc.stderr
    seen = (resolve_published(w).read_text(), resolve_published(r).read_text())
    assert seen == (("old weights", "old record") if kill_at == 1 else ("new weights", "new record"))
    remove_stale_temps(tmp_path, ["w.pt", "w.json"])  # what the next writer does first
    assert (w.read_text(), r.read_text()) == seen  # now on disk as well
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.json", "w.pt"]
    assert finish_publish(tmp_path) == []


def test_user_data_dir_follows_xdg_and_falls_back_to_home(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert user_data_dir() == tmp_path / "xdg" / "seamless-sim"
    monkeypatch.setenv("XDG_DATA_HOME", "relative/ignored")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert user_data_dir() == tmp_path / "home" / ".local" / "share" / "seamless-sim"


def test_train_ik_without_out_leaves_the_installed_weights_byte_identical(monkeypatch, tmp_path, capsys):
    from seamless_sim.ik.model import default_weights_path

    shipped = [default_weights_path("left"), default_weights_path("left").with_suffix(".json")]
    before = [_sha(p) for p in shipped]
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    assert cli.main(["train-ik", *TINY_IK]) == 0
    assert [_sha(p) for p in shipped] == before
    written = tmp_path / "data" / "seamless-sim" / "ik_left.pt"
    out = capsys.readouterr().out
    assert f"wrote {written} and ik_left.json" in out
    record = json.loads(written.with_suffix(".json").read_text())
    assert record["weights_sha256"] == _sha(written)  # the record names the weights it belongs to
    with pytest.raises(SystemExit):
        cli.main(["train-ik", "--help"])
    assert "never the installed weights" in " ".join(capsys.readouterr().out.split())


def test_train_ik_writes_through_a_symlink_and_keeps_the_link(tmp_path, capsys):
    from seamless_sim.ik.model import load_network

    real_dir = tmp_path / "real"
    real_dir.mkdir()
    target = real_dir / "net.pt"
    link = tmp_path / "link.pt"
    link.symlink_to(target)  # dangling until the first run
    for _ in range(2):
        assert cli.main(["train-ik", "--out", str(link), *TINY_IK]) == 0
        assert link.is_symlink() and os.readlink(link) == str(target)
        assert target.is_file() and (real_dir / "net.json").is_file()
        assert f"(through the link {link})" in capsys.readouterr().out
    assert load_network(link).config.hidden == 8


def test_train_ik_removes_what_a_killed_run_left(tmp_path):
    out = tmp_path / "ik.pt"
    stale = [tmp_path / ".ik.pt.k3j2.tmp", tmp_path / ".ik.json.8f7e6d5c.tmp"]
    for p in stale:
        p.write_text("half a file")
    other = tmp_path / ".notes.txt.1.tmp"  # not ours: kept
    other.write_text("x")
    assert cli.main(["train-ik", "--out", str(out), *TINY_IK]) == 0
    assert not any(p.exists() for p in stale) and other.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".notes.txt.1.tmp", "ik.json", "ik.pt"]


_IK_KILLER = textwrap.dedent("""
    import os, sys
    from pathlib import Path
    from seamless_sim import cli
    real, out = os.replace, Path(sys.argv[1])
    def replace(a, b):
        if Path(b) == out.with_suffix(".json"):
            os._exit(9)  # killed between the weights' rename and the record's
        return real(a, b)
    os.replace = replace
    sys.exit(cli.main(["train-ik", "--out", str(out), *sys.argv[2:]]))
""")


@pytest.mark.slow
def test_a_train_ik_killed_between_its_two_renames_still_reads_as_the_new_set(tmp_path):
    from seamless_sim.ik.model import load_network

    out = tmp_path / "ik.pt"
    assert cli.main(["train-ik", "--out", str(out), *TINY_IK, "--seed", "1"]) == 0
    old_record = json.loads(out.with_suffix(".json").read_text())
    proc = subprocess.run([sys.executable, "-c", _IK_KILLER, str(out), *TINY_IK, "--seed", "2"], capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 9, proc.stderr
    record = json.loads(resolve_published(out.with_suffix(".json")).read_text())
    assert record["weights_sha256"] != old_record["weights_sha256"]  # the new set ...
    assert record["weights_sha256"] == _sha(resolve_published(out))  # ... whole: its weights with its record
    assert load_network(out).meta["train"]["seed"] == record["train"]["seed"] == 2
    assert cli.main(["train-ik", "--out", str(out), *TINY_IK, "--seed", "3"]) == 0  # the next run tidies up
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ik.json", "ik.pt"]
    assert json.loads(out.with_suffix(".json").read_text())["weights_sha256"] == _sha(out)


TINY_FACE = ["--synthetic", "70", "--epochs", "1", "--val", "0", "--test", "70", "--batch-size", "35", "--no-progress",
             "--name", "m"]  # fmt: skip

_FACE_KILLER = textwrap.dedent("""
    import os, sys
    from pathlib import Path
    from seamless_sim import cli
    real, out = os.replace, Path(sys.argv[1])
    def replace(a, b):
        if Path(b) == out / "m.json":
            os._exit(9)  # killed between the weights' rename and the report's
        return real(a, b)
    os.replace = replace
    sys.exit(cli.main(["train-face", "--out", str(out), *sys.argv[2:]]))
""")


@pytest.mark.slow
def test_train_face_publishes_weights_and_report_as_a_set_and_cleans_up(tmp_path):
    from perception.face import load_checkpoint

    out = tmp_path / "run"
    out.mkdir()
    stale = out / ".m.pt.x1y2.tmp"
    stale.write_text("half a file")
    assert cli.main(["train-face", *TINY_FACE, "--seed", "1", "--out", str(out)]) == 0
    assert not stale.exists() and not any(p.name.startswith(".m.") for p in out.iterdir())
    proc = subprocess.run([sys.executable, "-c", _FACE_KILLER, str(out), *TINY_FACE, "--seed", "2"],
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 9, proc.stderr
    _, meta = load_checkpoint(out / "m.pt")
    report = json.loads(resolve_published(out / "m.json").read_text())
    assert meta["train_config"]["seed"] == report["train_config"]["seed"] == 2  # the new weights with the new report
    remove_stale_temps(out, ["m.pt", "m.json"])
    assert json.loads((out / "m.json").read_text())["train_config"]["seed"] == 2
