"""Rerun replays: recordings pass `rerun rrd verify` and hold what they promise; the replay/evolve CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from seamless_sim import cli, replay
from seamless_sim import gestures as G
from seamless_sim.errors import InvalidInputError, NotFoundError

# Hand-made typical gestures (the same as tests/test_gestures.py): arms up and fast / hands low and still.
POSITIVE_ARM = (2.0, -0.5, 0.3, 1.6, 0.0, 0.0)

pytestmark = pytest.mark.skipif(replay.rerun_cli() is None, reason="rerun command line not installed")


@pytest.fixture(scope="module")
def gesture():
    ev = G.GestureEvaluator("positive")
    res = ev.evaluate(G.clip_genome(G.symmetric_genome(POSITIVE_ARM, 1.5, "positive"))[0])
    ev.close()
    return res


def test_gesture_replay_verifies_and_holds_robot_joints_lma_and_fitness(gesture, tmp_path):
    history = [{"generation": g, "mean": 40.0 + g, "max": 60.0 + g, "min": 20.0 + g} for g in range(6)]
    path = replay.write_gesture_replay(
        gesture, tmp_path / "g.rrd", history=history, stop_fitness=80.0, every=2
    )
    ok, out = replay.verify_recording(path)
    assert ok, out
    ents = replay.summarize_recording(path)["entities"]
    n = len(gesture.t[::2])
    assert ents["/world/right_q4_link"]["rows"] == n  # link poses over time
    assert (
        ents["/world/table"]["rows"] == 0 and ents["/world/table"]["static_rows"] >= 1
    )  # the table stands still
    assert ents["/world/right_q3_link/right_q3_upper_arm_visual"]["static_rows"] >= 1  # geometry
    assert ents["/joints/right_q4/measured"]["rows"] == n and ents["/joints/right_q4/target"]["rows"] == n
    assert ents["/world/tracks/left_hand"]["rows"] == n and "/world/tracks/left_hand/trail" in ents
    assert ents["/world/lma/triangle"]["rows"] == n and "/world/lma/centroid" in ents
    assert ents["/lma/dy"]["rows"] > 50
    assert ents["/fitness/mean"]["timelines"]["generation"] == [0.0, 5.0]
    lo, hi = ents["/world/right_q4_link"]["timelines"]["time"]
    assert lo == 0.0 and hi == pytest.approx(gesture.t[::2][-1])
    assert "/gesture" in ents
    # The stored layout: the 3D scene and one panel per series group, each over entities the file holds.
    views = replay.summarize_recording(path)["views"]
    assert [(v["kind"], v["origin"]) for v in views] == [
        ("3D", "world"), ("TextDocument", "gesture"), ("TimeSeries", "eyes"), ("TimeSeries", "fitness"),
        ("TimeSeries", "joints"), ("TimeSeries", "lma")]  # fmt: skip
    assert_views_show_logged_entities(views, ents)


def assert_views_show_logged_entities(views, ents):
    """Each view's origin (or each entity its query names) is an entity in the file, or a parent of one."""
    for v in views:
        queries = [q for q in v["contents"] if q != "$origin/**"] or ["/" + v["origin"].strip("/")]
        for q in queries:
            q = q.lstrip("+ ").rstrip("/")
            assert any(e == q or e.startswith(q + "/") for e in ents), (v, q)


def test_gesture_replay_without_history_has_no_fitness_panel(gesture, tmp_path):
    path = replay.write_gesture_replay(gesture, tmp_path / "g.rrd", every=4)
    summary = replay.summarize_recording(path)
    origins = [v["origin"] for v in summary["views"]]
    assert "fitness" not in origins and {"world", "joints", "lma", "eyes", "gesture"} == set(origins)
    assert_views_show_logged_entities(summary["views"], summary["entities"])


def test_twin_recorder_logs_any_episode(tmp_path):
    from seamless_sim.twin import Twin

    twin = Twin()
    rec_samples = replay.TwinRecorder(every=5)
    twin.move_to(right_q2=-0.8, right_q4=0.8, duration=0.5, callback=rec_samples)
    steps = round(twin.time / twin.dt)  # move_to stretches the move to the servos' rate limits
    n = -(-steps // 5)
    assert steps >= 50 and len(rec_samples) == n
    rec = replay.new_recording(tmp_path / "ep.rrd")
    rec_samples.log(rec)
    replay.close_recording(rec)
    ok, out = replay.verify_recording(tmp_path / "ep.rrd")
    assert ok, out
    summary = replay.summarize_recording(tmp_path / "ep.rrd")
    ents = summary["entities"]
    assert ents["/world/right_q2_link"]["rows"] == n and ents["/joints/right_q2/target"]["rows"] == n
    assert "/world/tracks/head" in ents
    assert summary["views"] == []  # no blueprint given: the viewer's own layout


def test_model_geometry_skips_the_floor_and_robot_collision_duplicates(tmp_path):
    from seamless_sim.twin import Twin

    rec = replay.new_recording(tmp_path / "geo.rrd")
    paths = replay.log_model_geometry(rec, Twin().model)
    assert "world/table/table_top" in paths and "world/ball/ball" in paths
    assert not any("floor" in p for p in paths)
    assert "world/trunk/torso_visual" in paths and "world/trunk/torso" not in paths
    replay.close_recording(rec)
    assert replay.verify_recording(tmp_path / "geo.rrd")[0]


def test_summarize_errors(tmp_path):
    with pytest.raises(NotFoundError):
        replay.summarize_recording(tmp_path / "none.rrd")
    (tmp_path / "junk.rrd").write_bytes(b"not a recording at all")
    with pytest.raises(InvalidInputError):
        replay.summarize_recording(tmp_path / "junk.rrd")


def test_replay_command_summarises_verifies_and_resimulates(gesture, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    path = replay.write_gesture_replay(gesture, tmp_path / "g.rrd")
    assert cli.main(["replay", str(path)]) == 0
    out = capsys.readouterr().out
    assert "/world/right_q4_link" in out and "time 0.." in out
    assert "layout: 5 views" in out and "TextDocument  /gesture" in out
    assert cli.main(["replay", str(path), "--verify"]) == 0
    assert "verified without error" in capsys.readouterr().out
    lib = G.save_library(
        tmp_path / "gestures.json", "positive", [{"genome": gesture.plan.genome, "fitness": 90.0}]
    )
    assert cli.main(["replay", str(lib), "--no-video", "--rrd", str(tmp_path / "again.rrd")]) == 0
    out = capsys.readouterr().out
    assert f"dy {gesture.features.dy:.3f}" in out  # deterministic re-simulation
    assert replay.verify_recording(tmp_path / "again.rrd")[0]
    assert cli.main(["replay", str(lib), "--rank", "2"]) == 2
    (tmp_path / "x.txt").write_text("x")
    assert cli.main(["replay", str(tmp_path / "x.txt")]) == 2
    assert "expected a .rrd replay" in capsys.readouterr().err


def test_evolve_command_end_to_end_and_resume(tmp_path, capsys):
    base = [
        "evolve",
        "--mood",
        "negative",
        "--rater",
        "simulated",
        "--population",
        "2",
        "--panel",
        "2",
        "--seed",
        "3",
        "--no-progress",
    ]
    assert cli.main([*base, "--out", str(tmp_path / "full"), "--generations", "2", "--stop", "100"]) == 0
    assert cli.main([*base, "--out", str(tmp_path / "split"), "--generations", "1", "--stop", "100"]) == 0
    assert cli.main([*base, "--out", str(tmp_path / "split"), "--generations", "2", "--stop", "100"]) == 0
    out = capsys.readouterr().out
    assert "resuming" in out and "wrote" in out
    for d in ("full", "split"):
        assert replay.verify_recording(tmp_path / d / "replay.rrd")[0]
        views = replay.summarize_recording(tmp_path / d / "replay.rrd")["views"]
        assert ("TimeSeries", "fitness") in [(v["kind"], v["origin"]) for v in views]  # the run's history
    a = json.loads((tmp_path / "full" / "gestures.json").read_text())
    b = json.loads((tmp_path / "split" / "gestures.json").read_text())
    assert a["mood"] == "negative" and len(a["gestures"]) == 2 and a["generations"] == 2
    assert a["gestures"] == b["gestures"]
    assert set(a["gestures"][0]["segments"]) == {"m1", "m2", "m3"}
    g0 = np.array(list(a["gestures"][0]["genome"].values()))
    assert ((g0 >= G.GENOME_LOWER) & (g0 <= G.GENOME_UPPER)).all()
    # Resuming a negative run as positive is refused with a one-line reason.
    assert cli.main([*base[:2], "positive", *base[3:], "--out", str(tmp_path / "full")]) == 2
    assert "negative run" in capsys.readouterr().err


def test_evolve_command_with_a_human_at_the_terminal(tmp_path, capsys, monkeypatch):
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO("50\nabc\n70\n80\n90\n"))
    args = [
        "evolve",
        "--mood",
        "positive",
        "--rater",
        "human",
        "--clips",
        "none",
        "--population",
        "2",
        "--generations",
        "1",
        "--no-rerate",
        "--out",
        str(tmp_path),
    ]
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    assert "not a number" in out and "wrote" in out
    lib = json.loads((tmp_path / "gestures.json").read_text())
    assert sorted(g["fitness"] for g in lib["gestures"]) == [70.0, 90.0]
    # Input closed part-way: the run stops cleanly, saved, and says how to resume.
    monkeypatch.setattr("sys.stdin", io.StringIO("55\n"))
    assert cli.main([*args[:-1], str(tmp_path / "b")]) == 0
    assert "run the same command to resume" in capsys.readouterr().err
