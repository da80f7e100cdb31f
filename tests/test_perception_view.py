"""The rerun view of perception: ``perceive --rrd`` files pass ``rerun rrd verify``, hold what was seen."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from seamless_sim import cli

DATA = Path(__file__).parent / "data"
RERUN = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")


def _verify(path):
    if RERUN is None:
        pytest.skip("the rerun command line is not installed")
    out = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr


def _chunks(path, kind="recording"):
    """(entity path, record batch) of every chunk of the file's recording (or blueprint) store."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    store = (reader.recordings() if kind == "recording" else reader.blueprints())[0]
    return [(c.entity_path, c.to_record_batch()) for c in reader.stream(store=store).to_chunks()]


def _series(chunks, entity, column):
    """(times [s], values) of one column of one entity, in time order."""
    import pyarrow as pa

    t, v = [], []
    for path, rb in chunks:
        names = rb.schema.names
        if path != entity or "time" not in names or column not in names:
            continue
        t += [ns / 1e9 for ns in rb.column(names.index("time")).cast(pa.int64()).to_pylist()]  # duration [ns]
        v += rb.column(names.index(column)).to_pylist()
    order = np.argsort(t, kind="stable")
    return np.asarray(t)[order], [v[i] for i in order]


def test_synthetic_person_view(tmp_path, capsys):
    rrd, js = tmp_path / "view.rrd", tmp_path / "view.json"
    code = cli.main(["perceive", "--synthetic", "positive", "--duration", "3", "--seed", "2",
                     "--rrd", str(rrd),
                     "--json", str(js)])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    assert f"rrd: {rrd}" in capsys.readouterr().out
    _verify(rrd)
    assert not list(tmp_path.glob(".*.tmp"))  # written under a temporary name, then renamed
    doc = json.loads(js.read_text())
    chunks = _chunks(rrd)
    entities = {p for p, _ in chunks}
    for e in ("/perception/body", "/perception/body/skeleton/joints", "/perception/body/skeleton/bones",
              "/perception/body/skeleton/triangle", "/perception/body/skeleton/centroid",
              "/perception/face/crop",
              "/perception/face/scores", "/perception/state", "/perception/mood/p_positive",
              "/perception/mood/viterbi", "/perception/mood/true", "/perception/log"):  # fmt: skip
        assert e in entities, e
    # The plotted values are the perceived ones: P(positive), the Viterbi path, the true mood, the states.
    t, p = _series(chunks, "/perception/mood/p_positive", "Scalars:scalars")
    np.testing.assert_allclose(t, doc["t"], atol=1e-9)
    np.testing.assert_allclose([x[0] for x in p], doc["p_positive"], atol=1e-6)
    _, vit = _series(chunks, "/perception/mood/viterbi", "Scalars:scalars")
    np.testing.assert_array_equal([x[0] for x in vit], 1 - np.asarray(doc["viterbi"]))
    _, true = _series(chunks, "/perception/mood/true", "Scalars:scalars")
    assert [x[0] for x in true] == [1.0] * len(doc["t"])  # a positive person throughout
    _, states = _series(chunks, "/perception/state", "StateChange:state")
    assert [s[0] for s in states] == ["ABCDEFGHIJ"[s] if s >= 0 else "no data" for s in doc["states"]]
    # One skeleton frame per 30 Hz frame, and the blueprint names the views' origins.
    tj, joints = _series(chunks, "/perception/body/skeleton/joints", "Points3D:positions")
    assert 85 <= len(tj) <= 90 and all(1 <= len(j) <= 25 for j in joints)
    bp = _chunks(rrd, "blueprint")
    flat = set()
    for _, rb in bp:
        if "ViewBlueprint:space_origin" in rb.schema.names:
            for row in rb.column(rb.schema.names.index("ViewBlueprint:space_origin")).to_pylist():
                flat.update(row if isinstance(row, list) else [row])
    assert {"perception/body", "perception/face/crop", "perception/face/scores", "perception/state",
            "perception/mood", "perception/log"} <= {f.strip("/") for f in flat}, flat  # fmt: skip


def test_real_recording_view_draws_tracked_joints_only(tmp_path, capsys):
    from perception.streams.skeleton import read_skeleton

    src = DATA / "kinect_csv" / "Ges01_wavehand.csv"
    rrd = tmp_path / "real.rrd"
    assert cli.main(["perceive", str(src), "--rrd", str(rrd)]) == 0, capsys.readouterr().err
    _verify(rrd)
    seq = read_skeleton(src)
    t, joints = _series(_chunks(rrd), "/perception/body/skeleton/joints", "Points3D:positions")
    np.testing.assert_allclose(t, seq.t - 0.0, atol=1e-6)
    assert [len(j) for j in joints] == seq.tracked.sum(axis=1).tolist()
    np.testing.assert_allclose(
        np.asarray(joints[0]), seq.xyz[0][seq.tracked[0]], atol=1e-6
    )  # float32 in rerun


def test_live_view_of_a_video(tmp_path, capsys):
    import cv2

    from perception.synthetic import FaceTraits, render_scene

    rng = np.random.default_rng(7)
    traits = FaceTraits.sample(rng, expressiveness=0.9)
    video = tmp_path / "v.avi"
    w = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (320, 240))
    for _ in range(30):  # 1 s of a smiling cartoon face
        w.write(cv2.cvtColor(render_scene(traits, 3, rng)[0], cv2.COLOR_GRAY2BGR))
    w.release()
    rrd = tmp_path / "live.rrd"
    code = cli.main(["perceive", "--live", str(video), "--checkpoint", "synthetic", "--as-fast-as-possible",
                     "--rrd", str(rrd)])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0
    _verify(rrd)
    chunks = _chunks(rrd)
    t, crops = _series(chunks, "/perception/face/crop", "Image:buffer")
    n_faces = int(re.search(r"30 frames \((\d+) with a face\)", out).group(1))
    assert len(t) == len(crops) == n_faces >= 20  # one crop per frame with a face
    np.testing.assert_allclose(t * 30, np.round(t * 30), atol=1e-6)  # at the frames' own times
    tp, _ = _series(chunks, "/perception/mood/p_positive", "Scalars:scalars")
    assert len(tp) == 10
    assert "/perception/mood/viterbi" in {p for p, _ in chunks}


def test_failed_view_leaves_no_file(tmp_path):
    from perception.view import PerceptionView

    path = tmp_path / "x.rrd"
    with pytest.raises(RuntimeError), PerceptionView(path):
        raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_rerun_and_opencv_are_imported_only_on_use():
    code = ("import sys, perception.live, perception.view; "
            "print(sorted(m for m in ('rerun', 'cv2', 'torch', 'mujoco') if m in sys.modules))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout


@pytest.mark.render
def test_rollout_replay_draws_the_person_with_the_perception_view(tmp_path):
    # The game replay draws the person as perception's view does: joints, bones, head-hands triangle.
    from envs.episode import EpisodeSpec
    from envs.recording import record_episode

    _, paths = record_episode(EpisodeSpec(seed=1, env_kwargs={"face_images": False}), tmp_path, video=False,
                              width=96, height=72)  # fmt: skip
    (rrd,) = paths
    _verify(rrd)
    chunks = _chunks(rrd)
    entities = {p for p, _ in chunks}
    assert {"/world/person/joints", "/world/person/bones", "/world/person/triangle",
            "/world/person/centroid"} <= entities, sorted(e for e in entities if "person" in e)  # fmt: skip
    t, joints = _series(chunks, "/world/person/joints", "Points3D:positions")
    assert len(t) > 10 and all(len(j) >= 20 for j in joints)  # the synthetic person is (nearly) fully tracked
    _, tri = _series(chunks, "/world/person/triangle", "LineStrips3D:strips")
    assert len(tri) > 10


def test_public_names_import():
    import perception.live
    import perception.view

    for module in (perception.live, perception.view):
        missing = [n for n in module.__all__ if not hasattr(module, n)]
        assert not missing, (module.__name__, missing)
        public = {
            n
            for n, v in vars(module).items()
            if not n.startswith("_") and getattr(v, "__module__", "") == module.__name__
        }
        assert public <= set(module.__all__), (module.__name__, sorted(public - set(module.__all__)))


def test_spawn_without_a_viewer_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    import perception.view as pv

    monkeypatch.setattr(pv.shutil, "which", lambda *a, **k: None)
    monkeypatch.setenv("PATH", str(tmp_path))  # no rerun executable anywhere
    code = cli.main(["perceive", "--synthetic", "positive", "--duration", "1", "--spawn"])
    err = capsys.readouterr().err
    assert code == cli.EXIT_ERROR and err.count("\n") == 1, err
    assert "cannot start the rerun viewer: Failed to find Rerun Viewer executable" in err
