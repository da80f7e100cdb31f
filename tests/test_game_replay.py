"""The guessing game's rerun replay (`envs.recording`): it verifies, stores its layout, its lane is right."""

import numpy as np
import pytest

from envs.episode import EpisodeSpec, run_episode
from perception.thesis import BODY_STATES
from seamless_sim import replay

pytestmark = pytest.mark.skipif(replay.rerun_cli() is None, reason="rerun command line not installed")
FAST = {"face_images": False}  # FER scores straight from the person: same game, no CNN


def _column(rrd, entity, column):
    """(times [s], values) of one column of one entity of the file's recording, in time order."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    reader = RrdReader(rrd)
    t, v = [], []
    for chunk in reader.stream(store=reader.recordings()[0]).to_chunks():
        rb = chunk.to_record_batch()
        names = rb.schema.names
        if chunk.entity_path != entity or "time" not in names or column not in names:
            continue
        t += [ns / 1e9 for ns in rb.column(names.index("time")).cast(pa.int64()).to_pylist()]
        v += rb.column(names.index(column)).to_pylist()
    order = np.argsort(t, kind="stable")
    return np.asarray(t)[order], [v[i] for i in order]


@pytest.fixture(scope="module")
def game_rrd(tmp_path_factory):
    from envs.recording import record_episode

    spec = EpisodeSpec(seed=1, env_kwargs=FAST)
    result, (rrd,) = record_episode(spec, tmp_path_factory.mktemp("game"), video=False)
    assert result == run_episode(spec)  # recording does not change the episode
    return rrd


def test_game_replay_verifies_and_stores_its_layout(game_rrd):
    ok, out = replay.verify_recording(game_rrd)
    assert ok, out
    summary = replay.summarize_recording(game_rrd)
    views = {(v["kind"], v["origin"], v["name"]): v["contents"] for v in summary["views"]}
    kinds = sorted((k, o) for k, o, _ in views)
    assert kinds == [("3D", "world"), ("3D", "world/person"), ("StateTimeline", "game/state"),
                     ("TextLog", "game/events"), ("TimeSeries", "game"), ("TimeSeries", "game"),
                     ("TimeSeries", "joints")]  # fmt: skip
    plots = sorted(c for (k, o, _), c in views.items() if o == "game")
    assert plots == [["/game/p_positive", "/game/true_mood"], ["/game/score_A", "/game/score_B"]]
    ents = summary["entities"]
    for (_, origin, _), contents in views.items():  # every panel shows something the file holds
        for q in [c for c in contents if c != "$origin/**"] or ["/" + origin]:
            assert any(e == q or e.startswith(q + "/") for e in ents), (origin, q)
    assert ents["/world/person/joints"]["rows"] > 0 and ents["/game/events"]["rows"] == 2


def test_body_state_lane_spells_the_logged_states(game_rrd):
    t_num, num = _column(game_rrd, "/game/body_state", "Scalars:scalars")
    t_lane, lane = _column(game_rrd, "/game/state", "StateChange:state")
    assert len(t_lane) == len(t_num) > 100 and np.allclose(t_lane, t_num)
    codes = [int(round(x[0])) for x in num]
    expected = [BODY_STATES[c] if c < len(BODY_STATES) else "no data" for c in codes]
    assert [s[0] for s in lane] == expected
    assert "no data" in expected and len(set(expected) - {"no data"}) >= 2  # none yet, then states
