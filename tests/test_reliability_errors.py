"""Bad input gives the project's error type and a non-zero exit, never exit 0 or a bare TypeError/ValueError."""

from __future__ import annotations

import io
import sys

import numpy as np
import pytest

from perception.errors import MalformedInputError
from seamless_sim import cli
from seamless_sim.errors import InvalidInputError


# ------------------------------------------------------------------------------------------------ talk
@pytest.mark.parametrize(("say", "text"), [("", "an empty command"), ("   !! ", "an empty command"),
                                           ("dance", "unknown command 'dance'; valid: Hello, Take this")])  # fmt: skip
def test_talk_refuses_an_empty_or_unknown_say_before_starting(say, text, capsys):
    assert cli.main(["talk", "--say", "Hello", "--say", say]) == cli.EXIT_ERROR
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and text in captured.err, captured.err
    assert "robot>" not in captured.out  # refused before the robot heard anything


def test_talk_from_a_script_with_an_unknown_line_exits_non_zero(monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdin", io.StringIO("\nmake coffee\n"))
    assert cli.main(["talk"]) == cli.EXIT_ERROR
    captured = capsys.readouterr()
    assert "robot> Sorry, I don't know \"make coffee\"" in captured.out  # the robot still answered
    assert "1 unknown command(s): 'make coffee'" in captured.err and captured.err.count("\n") == 1


# -------------------------------------------------------------------------------------------------- IK
@pytest.mark.parametrize("bad", [1.5, "3", True, None, 0])
def test_ik_max_starts_must_be_an_integer(bad):
    from seamless_sim import ik

    with pytest.raises(InvalidInputError, match="max_starts"):
        ik.solve("left", [0.2, 0.1, 0.3], max_starts=bad)


@pytest.mark.parametrize("pos", [[[0.2, 0.1, 0.3], [0.1, 0.2]], [[0.2, 0.1, 0.3], 5]])
def test_ik_ragged_targets_give_the_projects_error(pos):
    from seamless_sim import ik

    with pytest.raises(InvalidInputError, match="pos must be a rectangular numeric array"):
        ik.solve("left", pos)


def test_ik_ragged_rotations_and_seeds_give_the_projects_error():
    from seamless_sim import ik

    with pytest.raises(InvalidInputError, match="rot must be a rectangular"):
        ik.solve("left", [0.2, 0.1, 0.3], [np.eye(3).tolist(), [[1, 0], [0, 1]]])
    with pytest.raises(InvalidInputError, match="q_seed must be a rectangular"):
        ik.solve("left", [0.2, 0.1, 0.3], q_seed=[[0] * 6, [0] * 5])


# ------------------------------------------------------------------------------------------ read_faces
@pytest.mark.parametrize("fps", [0, -1, 0.0, float("nan"), float("inf"), "30", True])
@pytest.mark.parametrize("kind", ["folder", "video", "npz"])
def test_read_faces_with_a_bad_fps_names_the_file(tmp_path, fps, kind):
    from perception.streams.face import read_faces

    path = {"folder": tmp_path / "frames", "video": tmp_path / "clip.mp4", "npz": tmp_path / "f.npz"}[kind]
    if kind == "folder":
        path.mkdir()
    else:
        path.write_bytes(b"")
    with pytest.raises(MalformedInputError) as err:
        read_faces(path, fps=fps)
    assert str(path) in str(err.value) and "fps" in str(err.value)


def test_read_faces_of_a_folder_without_fps_is_the_projects_error(tmp_path):
    from perception.streams.face import read_faces

    with pytest.raises(MalformedInputError, match="needs fps"):
        read_faces(tmp_path, fps=None)


# -------------------------------------------------------------------------------------------------- evolve
def test_a_finished_or_resumed_evolve_leaves_no_temporary_files(tmp_path):
    from seamless_sim import evolution as E
    from tests.test_evolution import FakeEvaluator

    out = tmp_path / "run"
    cfg = E.EvolutionConfig(population=5, max_generations=3, stop_fitness=100.0)
    panel = E.make_panel("positive", 3, np.random.default_rng(1))
    E.Evolution("positive", panel, FakeEvaluator(), cfg, rng=np.random.default_rng(2), out_dir=out).run()
    gens = out / "generations"
    killed = [gens / ".gen_0004.json.a1b2c3.tmp", gens / ".gen_0002.json.zz.tmp", out / ".state.json.q9.tmp"]
    for p in killed:  # what a kill during the atomic writes leaves
        p.write_text("{")
    cfg = E.EvolutionConfig(population=5, max_generations=5, stop_fitness=100.0)
    E.Evolution.load(out, panel, FakeEvaluator(), config=cfg).run()  # resumed and finished
    assert not [p for p in out.rglob("*.tmp")], sorted(out.rglob("*.tmp"))
    assert (gens / "gen_0005.json").is_file()

