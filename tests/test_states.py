"""Body states A..J: hand-built skeletons for every state, threshold edges, flagged steps, online tracker."""

from __future__ import annotations

import numpy as np
import pytest

from perception import BodyStates, BodyStateTracker, SkeletonSequence, body_states
from perception.lma import LMAFeatures
from perception.states import INVALID, LATENCY, MOTION_SPEED_MIN, classify
from perception.streams.skeleton import JOINT_INDEX as J
from perception.streams.skeleton import N_JOINTS
from perception.synthetic import SyntheticBody
from perception.thesis import (
    BODY_STATES,
    DIRECTION_CHANGE_HIGH,
    HAND_SPEED_HIGH,
    L2_CLOSED_MAX,
    RAISED_DY_MIN,
)

SEED = 41
FPS = 30.0
HEAD_Y, REF_Y = 0.4, -0.2
SHOULDER_X = 0.17  # shoulder width 0.34 m


def _base(n: int) -> np.ndarray:
    xyz = np.zeros((n, N_JOINTS, 3))
    xyz[:, :, 2] = 2.0
    xyz[:, J["SpineBase"]] = (0.0, REF_Y - 0.25, 2.0)
    xyz[:, J["SpineMid"]] = (0.0, REF_Y, 2.0)  # the centroid reference
    xyz[:, J["Head"]] = (0.0, HEAD_Y, 2.0)
    xyz[:, J["ShoulderLeft"]] = (-SHOULDER_X, 0.22, 2.0)
    xyz[:, J["ShoulderRight"]] = (SHOULDER_X, 0.22, 2.0)
    return xyz


def still(dy: float, l2: float, n: int = 90) -> SkeletonSequence:
    """Hands held still so that the triangle has the given dy and l2 (elbows halfway to the shoulders)."""
    xyz = _base(n)
    y = (3.0 * (dy + REF_Y) - HEAD_Y) / 2.0  # hand height giving this dy
    for side, sx in (("Left", -1.0), ("Right", 1.0)):
        hand = np.array([sx * l2 / 2, y, 1.7])
        sh = xyz[0, J[f"Shoulder{side}"]]
        xyz[:, J[f"Elbow{side}"]] = sh + [0.0, -0.28, 0.0]
        xyz[:, J[f"Wrist{side}"]] = hand + [0.0, 0.03, 0.0]
        xyz[:, J[f"Hand{side}"]] = hand
    return SkeletonSequence(np.arange(n) / FPS, xyz)


def pumping(amp: float, freq: float, n: int = 150) -> SkeletonSequence:
    """Both forearms swing about fixed elbows: elbow angle 1.8 + amp sin(2 pi f t); hands 0.25 m out."""
    xyz = _base(n)
    t = np.arange(n) / FPS
    theta = 1.8 + amp * np.sin(2 * np.pi * freq * t)
    for side in ("Left", "Right"):
        sh = xyz[0, J[f"Shoulder{side}"]]
        el = sh + [0.0, -0.28, 0.0]
        fore = np.stack([np.zeros(n), np.cos(np.pi - theta), -np.sin(np.pi - theta)], axis=1)
        xyz[:, J[f"Elbow{side}"]] = el
        xyz[:, J[f"Wrist{side}"]] = el + 0.25 * fore
        xyz[:, J[f"Hand{side}"]] = el + 0.25 * fore
    return SkeletonSequence(t, xyz)


def circling(speed: float, freq: float = 0.8, n: int = 150) -> SkeletonSequence:
    """Both whole arms (shoulder to hand, so the elbow angle is fixed) circle at a constant speed [m/s]."""
    xyz = _base(n)
    t = np.arange(n) / FPS
    r = speed / (2 * np.pi * freq)
    circle = r * np.stack([np.cos(2 * np.pi * freq * t), np.sin(2 * np.pi * freq * t), np.zeros(n)], axis=1)
    for side, sx in (("Left", -1.0), ("Right", 1.0)):
        sh = np.array([sx * SHOULDER_X, 0.22, 2.0])
        el = sh + [0, -0.28, 0]
        chain = {"Shoulder": sh, "Elbow": el, "Wrist": el + [0, 0, -0.25], "Hand": el + [0, 0, -0.32]}
        for name, p in chain.items():
            xyz[:, J[f"{name}{side}"]] = p + circle
    return SkeletonSequence(t, xyz)


# (expected state, skeleton): each hand-built so that its features sit well inside one state.
CASES = {
    "A": lambda: pumping(amp=0.28, freq=0.9),  # dc 0.56, hand speed ~0.28 m/s
    "B": lambda: pumping(amp=0.35, freq=2.0),  # dc 0.70, ~0.8 m/s
    "C": lambda: circling(speed=0.25),  # dc 0, 0.25 m/s
    "D": lambda: circling(speed=0.70),  # dc 0, 0.7 m/s
    "E": lambda: still(dy=0.30, l2=0.10),  # closed, raised
    "F": lambda: still(dy=0.05, l2=0.50),  # opened (> 0.34), normal
    "G": lambda: still(dy=0.30, l2=0.27),  # neutral, raised
    "H": lambda: still(dy=0.05, l2=0.10),  # closed, normal
    "I": lambda: still(dy=0.30, l2=0.50),  # opened, raised
    "J": lambda: still(dy=0.05, l2=0.27),  # neutral, normal
}


@pytest.mark.parametrize("letter", list(CASES))
def test_hand_built_skeleton_gives_its_state(letter: str) -> None:
    seq = CASES[letter]()
    res = body_states(seq)
    inner = slice(10, len(res) - 10)  # full windows (1 s each side)
    assert res.valid.all()
    assert set(res.letters[inner]) == {letter}, (res.letters, res.features)
    assert res.mobile[inner].all() == (letter in "ABCD")


def test_state_features_are_where_the_builders_put_them() -> None:
    f = body_states(pumping(amp=0.28, freq=0.9)).features
    inner = slice(10, -10)
    # 0.9 Hz is 1.8 cycles per 2 s window: the linear detrend takes up to 10 % depending on the phase
    np.testing.assert_allclose(f.direction_change[inner], 0.56, rtol=0.1)
    assert (f.speed[inner] < HAND_SPEED_HIGH).all() and (f.motion[inner] > MOTION_SPEED_MIN).all()
    g = body_states(circling(speed=0.7)).features
    # the 11-frame Savitzky-Golay derivative passes 0.8 Hz at 0.919 (the 5-frame median flattens the
    # turning points a little more)
    np.testing.assert_allclose(g.speed[inner], 0.7 * 0.9191, rtol=0.005)
    assert (g.direction_change[inner] < 0.02).all()
    h = body_states(still(dy=0.05, l2=0.27)).features
    np.testing.assert_allclose(h.dy, 0.05, atol=1e-12)
    np.testing.assert_allclose(h.l2, 0.27, atol=1e-12)


def _features(**over) -> LMAFeatures:
    n = 1
    base = dict(
        t=np.zeros(n), dx=np.zeros(n), dy=np.full(n, 0.3), dz=np.zeros(n), l1=np.ones(n), l2=np.full(n, 0.25),
        l3=np.ones(n), shoulder_width=np.full(n, 0.34), speed=np.zeros(n), motion=np.zeros(n),
        direction_change=np.zeros(n), valid=np.ones(n, dtype=bool),
    )  # fmt: skip
    base.update({k: np.atleast_1d(np.asarray(v, dtype=base[k].dtype)) for k, v in over.items()})
    return LMAFeatures(**base)


@pytest.mark.parametrize(
    ("over", "letter"),
    [
        ({"dy": RAISED_DY_MIN}, "G"),  # Eq. 3-1: dy >= 0.14 is raised
        ({"dy": np.nextafter(RAISED_DY_MIN, 0)}, "J"),
        ({"l2": L2_CLOSED_MAX}, "E"),  # Eq. 3-2: l2 <= 0.19 is closed
        ({"l2": np.nextafter(L2_CLOSED_MAX, 1)}, "G"),
        ({"l2": 0.34}, "I"),  # l2 >= shoulder width is opened
        ({"l2": 0.3399}, "G"),
        ({"l2": 0.18, "shoulder_width": 0.15}, "E"),  # closed wins where the ranges overlap
        ({"motion": MOTION_SPEED_MIN}, "C"),  # the moving gate
        ({"motion": np.nextafter(MOTION_SPEED_MIN, 0)}, "G"),
        ({"motion": 0.3, "speed": HAND_SPEED_HIGH}, "D"),  # Eq. 3-3
        ({"motion": 0.3, "direction_change": DIRECTION_CHANGE_HIGH}, "A"),  # Eq. 3-4
        ({"motion": 0.3, "direction_change": 0.5, "speed": 0.5}, "B"),
        ({"valid": False}, "-"),
        ({"motion": 0.3, "direction_change": np.nan}, "-"),  # mobile, but no elbow: cannot tell
        ({"direction_change": np.nan}, "G"),  # still: the elbows do not matter
    ],
)
def test_thresholds_at_their_edges(over: dict, letter: str) -> None:
    labels, mobile = classify(_features(**over))
    assert ("-" if labels[0] == INVALID else BODY_STATES[labels[0]]) == letter


def test_steps_without_data_are_flagged_never_guessed() -> None:
    seq = still(dy=0.3, l2=0.5, n=150)
    keep = (seq.t < 1.0) | (seq.t >= 2.5)  # 1.5 s without any frame
    gap = seq[keep]
    res = body_states(gap)
    assert len(res) == 50 and res.labels.dtype == np.int64
    assert (res.labels[res.valid] == BODY_STATES.index("I")).all()
    # steps whose frames are gone, farther than MAX_GAP / 2 from data on both sides of the gap
    assert (res.labels[12:23] == INVALID).all() and not res.valid[12:23].any()
    assert np.isnan(res.features.dy[~res.valid]).all() and np.isfinite(res.features.dy[res.valid]).all()
    assert res.letters.count("-") == (~res.valid).sum()
    # both hands untracked for 2 s
    tracked = np.array(seq.tracked)
    tracked[30:90, [J["HandLeft"], J["HandRight"]]] = False
    res2 = body_states(SkeletonSequence(seq.t, seq.xyz, tracked))
    assert (res2.labels[13:28] == INVALID).all()
    assert (res2.labels[:8] >= 0).all() and (res2.labels[33:] >= 0).all()
    assert len(body_states(SkeletonSequence.empty())) == 0


def test_tracker_equals_batch_on_a_noisy_stream() -> None:
    body = SyntheticBody(np.random.default_rng(SEED))
    moods = np.repeat([0, 1, 0], 80)
    chunks = [body.advance(int(m)) for m in moods]
    seq = SkeletonSequence.concatenate([c.skeleton for c in chunks])
    ref = body_states(seq)
    tracker = BodyStateTracker()
    parts, delays = [], []
    for c in chunks:
        out = tracker.push(c.skeleton)
        if len(out):
            delays.append(c.t[-1] + 0.1 - (out.t[-1] + 0.1))  # chunk end minus the newest step's end
        parts.append(out)
    parts.append(tracker.flush())
    got = BodyStates.concatenate(parts)
    np.testing.assert_array_equal(got.t, ref.t)
    np.testing.assert_array_equal(got.labels, ref.labels)
    np.testing.assert_allclose(got.features.as_array(), ref.features.as_array(), atol=1e-12, equal_nan=True)
    assert max(delays) <= LATENCY + 0.1 + 1e-9
    with pytest.raises(ValueError, match="not after the last frame"):
        tracker.push(chunks[0].skeleton)


@pytest.mark.parametrize("suffix", [".skeleton", ".npz", ".csv"])
def test_states_survive_every_file_format(tmp_path, suffix: str) -> None:
    from perception import read_skeleton, synthesize_body, write_skeleton

    seq, _ = synthesize_body(np.repeat([0, 1], 40), np.random.default_rng(SEED + 5))
    seq = seq.shifted(-seq.t[0])  # NTU files have no timestamps: they start at 0 s
    back = read_skeleton(write_skeleton(tmp_path / f"s{suffix}", seq))
    a, b = body_states(seq), body_states(back)
    np.testing.assert_array_equal(a.labels, b.labels)
    np.testing.assert_allclose(a.features.as_array(), b.features.as_array(), atol=1e-12, equal_nan=True)


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def test_many_trackers_at_once_equal_each_on_its_own() -> None:
    # Five persons (different moods, noise and dropped frames), pushed in chunks of uneven lengths, one
    # tracker each; push_many must give every tracker exactly (bit for bit) what its own push gives.
    rng = np.random.default_rng(SEED + 11)
    streams = []
    for k in range(5):
        body = SyntheticBody(np.random.default_rng(SEED + 20 + k), drop_rate=0.1 * (k % 3))
        moods = np.repeat([k % 2, 1 - k % 2], 40)
        seq = SkeletonSequence.concatenate([body.advance(int(m)).skeleton for m in moods])
        cuts = np.sort(rng.choice(np.arange(1, len(seq)), size=12, replace=False))
        streams.append([seq[a:b] for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(seq)], strict=True)])
    alone, together = [BodyStateTracker() for _ in streams], [BodyStateTracker() for _ in streams]
    n_emitted = 0
    for r in range(13):
        got = BodyStateTracker.push_many(together, [s[r] for s in streams])
        for tracker, s, g in zip(alone, streams, got, strict=True):
            want = tracker.push(s[r])
            n_emitted += len(want)
            assert _same_bits(g.t, want.t) and _same_bits(np.asarray(g.labels), np.asarray(want.labels))
            assert _same_bits(g.features.as_array(), want.features.as_array())
    assert n_emitted > 300  # the comparison covered real output, with different step counts per push
    later = streams[0][-1][-1:].shifted(1.0)
    with pytest.raises(ValueError, match="chunk 1 starts at"):
        BodyStateTracker.push_many(together[:2], [later, streams[1][0]])
    # Nothing was taken: the valid chunk can still be pushed, with the same result as on its own.
    assert _same_bits(together[0].push(later).features.as_array(), alone[0].push(later).features.as_array())


def _step_features(**cols: list[float]) -> LMAFeatures:
    n = len(cols["dy"])
    zero = np.zeros(n)
    return LMAFeatures(t=np.arange(n) * 0.1, dx=zero, dz=zero, l1=zero + 0.5, l3=zero + 0.5,
                       shoulder_width=zero + 0.34, valid=np.ones(n, dtype=bool),
                       **{k: np.asarray(v, dtype=float) for k, v in cols.items()})  # fmt: skip


def test_the_table_is_a_partition_and_classify_reads_it() -> None:
    from perception.thesis import BODY_STATE_TABLE, BodyStateRule, check_body_state_table

    check_body_state_table(BODY_STATE_TABLE)
    with pytest.raises(ValueError, match="matches"):  # a gap: J's steps have no state
        check_body_state_table(BODY_STATE_TABLE[:-1])
    with pytest.raises(ValueError, match="matches"):  # an overlap
        check_body_state_table((*BODY_STATE_TABLE, BodyStateRule("K", {"hands": "closed"}, (0.1, 0.1))))
    with pytest.raises(ValueError, match="unknown condition"):
        BodyStateRule("K", {"hands": "crossed"}, (0.1, 0.1))
    # classify takes the labels from the table: reversing the table reverses the labels
    f = _step_features(dy=[0.3, 0.0, 0.3], l2=[0.1, 0.6, 0.3], speed=[0.1, 0.1, 0.1], motion=[0.0, 0.0, 0.3],
                  direction_change=[0.0, 0.0, 0.9])  # fmt: skip
    labels, _ = classify(f)
    assert "".join(BODY_STATES[i] for i in labels) == "EFA"
    rev, _ = classify(f, table=BODY_STATE_TABLE[::-1])
    assert [BODY_STATE_TABLE[::-1][i].letter for i in rev] == ["E", "F", "A"]


_ELEVEN_STATES = r"""
import json, numpy as np
import perception.thesis as th

# An eleventh state: the fast circling gesture D split by height, K its raised form. Only the table changes.
rows = list(th.BODY_STATE_TABLE)
d = rows[3]
rows[3] = th.BodyStateRule("D", {**d.condition, "height": "normal"}, d.emission)
rows.append(th.BodyStateRule("K", {**d.condition, "height": "raised"}, (0.10, 0.10)))
th.check_body_state_table(rows)
th.BODY_STATE_TABLE, th.BODY_STATES = tuple(rows), tuple(r.letter for r in rows)
th.EMISSIONS = th.body_state_emissions(rows)

import gymnasium as gym
import envs
from envs.game import NO_STATE
from perception import MoodHMM, body_states
from perception.synthetic import synthesize_body

env = gym.make("Seamless/GuessingGame-v0", face_images=False)
obs, _ = env.reset(seed=0)
for _ in range(12):
    obs, *_ = env.step(0)
n_obs, body_state = env.observation_space["body_state"].n, int(obs["body_state"])
moods = np.repeat([0, 1, 0, 1, 0, 1], 150)
sk, intended = synthesize_body(moods, np.random.default_rng(5))
dec = body_states(sk)
ok = dec.valid
agree = {th.BODY_STATES[s]: float((dec.labels[ok & (intended == s)] == s).mean())
         for s in range(len(rows)) if (ok & (intended == s)).sum() >= 10}
hmm = MoodHMM()  # its default emissions now have 11 columns: label 10 (K) is a valid observation
path = hmm.viterbi(dec.labels)
print(json.dumps({"n_obs": int(n_obs), "no_state": int(NO_STATE), "body_state": body_state,
                  "intended": sorted(set(th.BODY_STATES[i] for i in intended.tolist())),
                  "decoded": sorted(set(th.BODY_STATES[i] for i in dec.labels[ok].tolist())),
                  "agree": agree, "path_len": int(path.size)}))
"""


def test_an_eleventh_state_changes_the_table_and_nothing_else() -> None:
    # A subprocess puts an 11-state table in place before anything reads it: the classifier, the synthetic
    # person, the mood model and the env's observation space all follow, with no other change.
    import json
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", _ELEVEN_STATES], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["n_obs"] == 12 and got["no_state"] == 11 and 0 <= got["body_state"] <= 11
    assert got["intended"] == sorted("ABCDEFGHIJK")  # the generator performs the new state too
    assert {"D", "K"} <= set(got["decoded"])
    assert got["agree"]["K"] > 0.6 and got["agree"]["D"] > 0.6, got["agree"]
    assert got["path_len"] == 900
