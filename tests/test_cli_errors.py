"""One-line reasons and non-zero exits: bad arguments and files, unwritable outputs, checked before work."""

import time

import numpy as np
import pytest

from seamless_sim import cli


def _one_line_error(capsys, argv, match):
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == cli.EXIT_ERROR, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert match in err, err
    return err


def test_servo_demo_fps_0(tmp_path, capsys):
    _one_line_error(capsys, ["servo-demo", "--fps", "0", "--out", str(tmp_path)], "--fps must be >= 1, got 0")


def test_train_ik_junk_data(tmp_path, capsys):
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"this is not a zip archive")
    _one_line_error(capsys, ["train-ik", "--data", str(junk), "--out", str(tmp_path / "ik.pt"), "--no-progress"],
                    f"{junk}: not a readable .npz file")  # fmt: skip


def test_train_ik_checks_its_output_before_training(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    t0 = time.perf_counter()
    _one_line_error(capsys, ["train-ik", "--out", str(blocker / "ik.pt"), "--no-progress"], str(blocker))
    assert time.perf_counter() - t0 < 10  # no training happened


def test_perceive_huge_npz_header(tmp_path, capsys):
    import io
    import zipfile

    from perception.thesis import KINECT_JOINTS

    members = {"format": np.array("seamless-skeleton"), "version": np.array(1), "joints": np.array(KINECT_JOINTS),
               "t": np.zeros(2), "tracked": np.ones((2, 25), bool)}  # fmt: skip
    path = tmp_path / "huge.npz"
    with zipfile.ZipFile(path, "w") as zf:
        for name, a in members.items():
            buf = io.BytesIO()
            np.save(buf, a)
            zf.writestr(name + ".npy", buf.getvalue())
        buf = io.BytesIO()
        np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": (10**10, 25, 3)})
        zf.writestr("xyz.npy", buf.getvalue())
    # --checkpoint synthetic: the file is read after the face CNN loads; keep the test off the fer2013 weights
    _one_line_error(capsys, ["perceive", str(path), "--checkpoint", "synthetic"], "header says shape (10000000000, 25, 3)")


def test_perceive_checks_its_outputs_first(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    _one_line_error(capsys, ["perceive", "--synthetic", "positive", "--json", str(blocker / "x.json")], str(blocker))


def test_missing_input_file_names_it(tmp_path, capsys):
    err = _one_line_error(capsys, ["perceive", str(tmp_path / "nope.skeleton"), "--checkpoint", "synthetic"],
                          "nope.skeleton")  # fmt: skip
    assert "[Errno" not in err


def test_ctrl_c_is_one_line_and_exit_130(monkeypatch, capsys):
    from seamless_sim.commands import info

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(info, "run", interrupted)
    assert cli.main(["info"]) == cli.EXIT_INTERRUPTED
    assert capsys.readouterr().err == "seamless-sim info: interrupted\n"


@pytest.mark.parametrize("flag", ["--version"])
def test_version_flag(flag, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main([flag])
    assert exc.value.code == 0 and capsys.readouterr().out.startswith("seamless-sim ")


def test_talk_validates_fps_and_video_location(tmp_path, capsys):
    _one_line_error(capsys, ["talk", "--fps", "0", "--say", "Hello"], "--fps must be >= 1, got 0")
    blocker = tmp_path / "file"
    blocker.write_text("")
    _one_line_error(capsys, ["talk", "--say", "Hello", "--video", str(blocker / "x.mp4")], str(blocker))
