"""LMA features: hand-computed triangles, speeds and elbow spectra, invariances, gaps, and the points API."""

from __future__ import annotations

import numpy as np
import pytest

from perception import PerceptionError, SkeletonSequence, lma_features, lma_features_from_points
from perception.lma import (
    AXES_KINECT,
    AXES_X_FORWARD_Z_UP,
    DC_WINDOW,
    MAX_GAP,
    direction_change,
    elbow_angle,
    features_of_joints,
    features_of_joints_many,
    kinect_feature_joints,
    step_grid,
    triangle_features,
)
from perception.streams.skeleton import JOINT_INDEX as J
from perception.streams.skeleton import N_JOINTS
from perception.synthetic import synthesize_body

SEED = 31

# A standing person 2 m from the sensor (camera frame: x = the person's right, y up, z away).
BASE = {
    "SpineBase": (0.0, -0.2, 2.0),
    "SpineMid": (0.0, 0.05, 2.0),
    "Neck": (0.0, 0.3, 2.0),
    "Head": (0.0, 0.4, 2.0),
    "ShoulderLeft": (-0.17, 0.22, 2.0),
    "ElbowLeft": (-0.2, -0.06, 2.0),
    "WristLeft": (-0.2, -0.31, 2.0),
    "HandLeft": (-0.2, -0.38, 2.0),
    "ShoulderRight": (0.17, 0.22, 2.0),
    "ElbowRight": (0.2, -0.06, 2.0),
    "WristRight": (0.2, -0.31, 2.0),
    "HandRight": (0.2, -0.38, 2.0),
}


def skeleton(n_frames: int, fps: float = 30.0, **moves) -> SkeletonSequence:
    """Static BASE pose; ``moves[name]`` (T, 3) replaces a joint's track (other joints at (0, 0, 2))."""
    xyz = np.zeros((n_frames, N_JOINTS, 3))
    xyz[:, :, 2] = 2.0
    for name, p in BASE.items():
        xyz[:, J[name]] = p
    for name, p in moves.items():
        xyz[:, J[name]] = p
    return SkeletonSequence(np.arange(n_frames) / fps, xyz)


def test_triangle_features_by_hand() -> None:
    head = np.array([0.0, 0.4, 2.0])
    lh, rh = np.array([-0.3, 0.1, 1.7]), np.array([0.3, 0.1, 1.8])
    ref = np.array([0.0, -0.2, 2.0])
    f = triangle_features(head, lh, rh, ref)
    # centroid (0, 0.2, 1.8333): dx = 0, dy = 0.4, dz = 2.0 - 1.8333 (toward the camera)
    assert f["dx"] == pytest.approx(0.0)
    assert f["dy"] == pytest.approx(0.4)
    assert f["dz"] == pytest.approx(1 / 6)
    assert f["l1"] == pytest.approx(np.sqrt(0.09 + 0.09 + 0.09))
    assert f["l2"] == pytest.approx(np.sqrt(0.36 + 0.01))
    assert f["l3"] == pytest.approx(np.sqrt(0.09 + 0.09 + 0.04))
    assert elbow_angle([0, 1, 0], [0, 0, 0], [1, 0, 0]) == pytest.approx(np.pi / 2)
    assert elbow_angle([0, 1, 0], [0, 0, 0], [0, -2, 0]) == pytest.approx(np.pi)
    assert np.isnan(elbow_angle([0, 1, 0], [0, 0, 0], [np.nan, 0, 0]))


def test_static_skeleton_features_are_exact() -> None:
    seq = skeleton(90)
    f = lma_features(seq)
    assert len(f) == 30 and f.valid.all()
    # centroid y = (0.4 - 0.38 - 0.38) / 3 = -0.12; minus SpineMid y 0.05 -> -0.17 (the default reference)
    np.testing.assert_allclose(f.dy, -0.17, atol=1e-12)
    # the first version's reference, SpineBase y -0.2 -> 0.08
    np.testing.assert_allclose(lma_features(seq, reference="SpineBase").dy, 0.08, atol=1e-12)
    with pytest.raises(PerceptionError, match="valid: SpineBase, SpineMid"):
        lma_features(seq, reference="Pelvis")
    np.testing.assert_allclose(f.dx, 0.0, atol=1e-12)
    np.testing.assert_allclose(f.dz, 0.0, atol=1e-12)
    np.testing.assert_allclose(f.l2, 0.4, atol=1e-12)
    np.testing.assert_allclose(f.l1, np.hypot(0.2, 0.78), atol=1e-12)
    np.testing.assert_allclose(f.shoulder_width, 0.34, atol=1e-12)
    np.testing.assert_allclose(f.speed, 0.0, atol=1e-12)
    np.testing.assert_allclose(f.motion, 0.0, atol=1e-12)
    np.testing.assert_allclose(f.direction_change, 0.0, atol=1e-9)
    np.testing.assert_allclose(f.t, np.arange(30) * 0.1, atol=1e-12)


def test_constant_hand_velocity_reads_its_speed() -> None:
    n = 120
    t = np.arange(n) / 30.0
    v = 0.3  # m/s, both hands, toward the camera
    moves = {j: np.array(BASE[j]) + np.outer(t, [0.0, 0.0, -v]) for j in ("HandLeft", "HandRight")}
    moves |= {j: np.array(BASE[j]) + np.outer(t, [0.0, 0.0, -v]) for j in ("WristLeft", "WristRight")}
    f = lma_features(skeleton(n, **moves))
    inner = slice(3, -3)  # away from the recording's ends
    np.testing.assert_allclose(f.speed[inner], v, rtol=1e-9)
    np.testing.assert_allclose(f.motion[inner], v, rtol=1e-9)
    # dz grows by 2/3 v per second: the centroid moves with two of its three corners
    np.testing.assert_allclose(np.diff(f.dz[inner]), 2 / 3 * v * 0.1, rtol=1e-6)


def _arm_with_elbow_angle(theta: np.ndarray, side: str) -> dict[str, np.ndarray]:
    """Upper arm hanging from the shoulder, forearm swung forward so that the elbow angle is ``theta``."""
    sh = np.array(BASE[f"Shoulder{side}"])
    el = sh + [0.0, -0.28, 0.0]
    fore = np.stack([np.zeros_like(theta), np.cos(np.pi - theta), -np.sin(np.pi - theta)], axis=1)
    n = theta.size
    return {
        f"Shoulder{side}": np.tile(sh, (n, 1)),
        f"Elbow{side}": np.tile(el, (n, 1)),
        f"Wrist{side}": el + 0.25 * fore,
        f"Hand{side}": el + 0.32 * fore,
    }


@pytest.mark.parametrize(("amp", "freq"), [(0.3, 1.5), (0.45, 2.0), (0.2, 3.0)])
def test_direction_change_reads_elbow_oscillation_amplitude(amp: float, freq: float) -> None:
    n = 180
    t = np.arange(n) / 30.0
    theta = 1.8 + amp * np.sin(2 * np.pi * freq * t + 0.3)
    moves = {**_arm_with_elbow_angle(theta, "Left"), **_arm_with_elbow_angle(theta, "Right")}
    f = lma_features(skeleton(n, **moves))
    inner = slice(12, -12)  # full 2 s windows
    # both elbows -> sum of amplitudes 2 * amp (within the spectral scalloping of the 0.25 Hz grid)
    np.testing.assert_allclose(f.direction_change[inner], 2 * amp, rtol=0.03)
    # one elbow missing -> the other one counts twice
    moves_l = _arm_with_elbow_angle(theta, "Left")
    seq = skeleton(n, **moves_l)
    xyz = np.array(seq.xyz)
    tracked = np.array(seq.tracked)
    tracked[:, J["ElbowRight"]] = False
    one = lma_features(SkeletonSequence(seq.t, xyz, tracked))
    np.testing.assert_allclose(one.direction_change[inner], 2 * amp, rtol=0.03)


def test_direction_change_ignores_slow_bends() -> None:
    # a steady 0.5 rad/s flexion is not a change of direction
    t = np.arange(61) / 30.0
    ramp = 1.0 + 0.5 * t
    assert direction_change(np.stack([ramp, ramp]))[()] == pytest.approx(0.0, abs=1e-9)
    sine = 1.5 + 0.4 * np.sin(2 * np.pi * 1.5 * t)
    assert direction_change(np.stack([sine, sine + ramp - 1.0])) == pytest.approx(0.8, rel=0.03)
    # too little data in the window
    holes = np.full(61, np.nan)
    holes[:20] = 1.0
    assert np.isnan(direction_change(np.stack([holes, holes])))


def test_features_do_not_move_with_the_skeleton() -> None:
    rng = np.random.default_rng(SEED)
    seq, _ = synthesize_body(np.repeat([0, 1], 60), rng)
    a = lma_features(seq)
    b = lma_features(seq.translated([1.7, -0.9, 3.3]))
    np.testing.assert_array_equal(a.valid, b.valid)
    np.testing.assert_allclose(a.as_array(), b.as_array(), atol=1e-9, equal_nan=True)


def test_short_gaps_are_interpolated_long_ones_flagged() -> None:
    n = 150
    t = np.arange(n) / 30.0
    lh = np.array(BASE["HandLeft"]) + np.outer(t, [0.0, 0.0, -0.2])
    rh = np.array(BASE["HandRight"]) + np.outer(t, [0.0, 0.0, -0.2])
    full = skeleton(n, HandLeft=lh, HandRight=rh)
    # dropped frames: remove 2 of every 10 frames
    keep = (np.arange(n) % 10) >= 2
    keep[0] = keep[-1] = True
    dropped = full[keep]
    a, b = lma_features(full), lma_features(dropped)
    np.testing.assert_allclose(b.dz, a.dz, atol=1e-9)  # linear motion is interpolated exactly
    np.testing.assert_allclose(b.speed[3:-3], a.speed[3:-3], rtol=1e-6)
    # the left hand untracked for 1 s (> MAX_GAP): those steps have no triangle
    tracked = np.array(full.tracked)
    tracked[45:75, J["HandLeft"]] = False
    c = lma_features(SkeletonSequence(full.t, full.xyz, tracked))
    assert not c.valid[15:25].any() and c.valid[:14].all() and c.valid[26:].all()
    assert np.isnan(c.dy[15:25]).all() and np.isfinite(c.dy[c.valid]).all()
    # ... but 0.3 s (< MAX_GAP) is bridged
    tracked = np.array(full.tracked)
    tracked[45 : 45 + int(0.3 * 30), J["HandLeft"]] = False
    assert 0.3 < MAX_GAP and lma_features(SkeletonSequence(full.t, full.xyz, tracked)).valid.all()


def test_step_grid() -> None:
    assert step_grid(np.array([0.0, 1 / 30, 0.1, 0.2 - 1 / 30])) == (0.0, 2)
    assert step_grid(np.array([1 / 30, 0.1]))[0] == 0.0  # first frame dropped: grid still from 0
    t0, n = step_grid(np.array([12.34, 12.5]))
    assert t0 == pytest.approx(12.3) and n == 3
    assert step_grid(np.zeros(0)) == (0.0, 0)
    with pytest.raises(ValueError, match="after the first frame"):
        step_grid(np.array([0.0, 0.1]), t0=0.05)


def test_points_api_matches_skeleton_features_in_a_robot_frame() -> None:
    rng = np.random.default_rng(SEED + 1)
    seq, _ = synthesize_body(np.repeat([0, 1], 50), rng, drop_rate=0.0, hand_dropout_rate=0.0, flaky_rate=0.0,
                             limb_dropout_rate=0.0)  # fmt: skip
    ref = lma_features(seq)

    # Kinect camera (x = right of the person, y up, z away) -> a z-up frame with x forward (toward the camera)
    # and y to the person's left: x_r = -z_c, y_r = -x_c, z_r = y_c.
    def to_robot(p: np.ndarray) -> np.ndarray:
        return np.stack([-p[:, 2], -p[:, 0], p[:, 1]], axis=1) + [5.0, -1.0, 0.7]

    pts = {name: to_robot(seq.joint(name)) for name in BASE}
    got = lma_features_from_points(
        seq.t,
        pts["Head"],
        pts["HandLeft"],
        pts["HandRight"],
        pts["ShoulderLeft"],
        pts["ShoulderRight"],
        pts["SpineMid"],
        left_elbow=pts["ElbowLeft"],
        right_elbow=pts["ElbowRight"],
        left_wrist=pts["WristLeft"],
        right_wrist=pts["WristRight"],
        axes=AXES_X_FORWARD_Z_UP,
        hand_motion="robust",
    )
    np.testing.assert_allclose(got.as_array(), ref.as_array(), atol=1e-9, equal_nan=True)
    # elbow angles straight from "encoders" instead of elbow positions
    ang = np.stack(
        [
            elbow_angle(seq.joint("ShoulderLeft"), seq.joint("ElbowLeft"), seq.joint("WristLeft")),
            elbow_angle(seq.joint("ShoulderRight"), seq.joint("ElbowRight"), seq.joint("WristRight")),
        ],
        axis=1,
    )
    enc = lma_features_from_points(
        seq.t, pts["Head"], pts["HandLeft"], pts["HandRight"], pts["ShoulderLeft"], pts["ShoulderRight"],
        pts["SpineMid"], elbow_angles=ang, axes=AXES_X_FORWARD_Z_UP,
    )  # fmt: skip
    # angles of noisy positions are smoothed after (not before) the angle: close, not identical
    np.testing.assert_allclose(enc.direction_change, ref.direction_change, atol=0.05)
    np.testing.assert_allclose(enc.dy, ref.dy, atol=1e-9)
    # no elbows at all: no direction change, but everything else
    bare = lma_features_from_points(
        seq.t, pts["Head"], pts["HandLeft"], pts["HandRight"], pts["ShoulderLeft"], pts["ShoulderRight"],
        pts["SpineMid"], axes=AXES_X_FORWARD_Z_UP,
    )  # fmt: skip
    assert np.isnan(bare.direction_change).all() and bare.valid.all()
    with pytest.raises(ValueError, match="head: expected shape"):
        lma_features_from_points(seq.t, pts["Head"][:-1], *[pts["Head"]] * 5)
    with pytest.raises(ValueError, match="not strictly increasing"):
        lma_features_from_points(seq.t[::-1], *[pts["Head"]] * 6)
    assert AXES_KINECT.shape == (3, 3) and DC_WINDOW == 2.0


def test_fast_on_grid_resampling_equals_interpolation() -> None:
    from perception import lma

    rng = np.random.default_rng(SEED + 2)
    n = 200
    keep = rng.random(n) > 0.15
    t = (np.arange(n) / 30.0)[keep] + 0.4
    x = rng.normal(size=(t.size, 4, 3))
    valid = rng.random((t.size, 4)) > 0.2
    valid[40:70, 1] = False  # a gap longer than MAX_GAP for one joint
    grid = 0.3 + np.arange(-20, 240) / 30.0
    fast = lma._resample(t, x, valid, grid)
    slow = lma._resample_interp(t, x, valid, grid)
    np.testing.assert_array_equal(np.isnan(fast), np.isnan(slow))
    np.testing.assert_allclose(fast, slow, atol=1e-12, equal_nan=True)
    assert np.isnan(fast).any() and np.isfinite(fast).any()


def test_features_of_many_streams_equal_one_call_each() -> None:
    # Streams of different lengths, drop rates and step ranges (two of the same length, one longer, one empty)
    # in one call: each result equals its own features_of_joints call, bit for bit.
    streams = []
    for k, (drop, steps) in enumerate([(0.0, (10, 15)), (0.2, (30, 35)), (0.05, (0, 40)), (0.0, (7, 7))]):
        seq, _ = synthesize_body(np.repeat([k % 2], 60), np.random.default_rng(100 + k), drop_rate=drop)
        pos, valid = kinect_feature_joints(seq)
        streams.append((seq.t, pos, valid, 0.0, steps))
    got = features_of_joints_many(streams)
    for (t, pos, valid, t0, steps), g in zip(streams, got, strict=True):
        want = features_of_joints(t, pos, valid, t0=t0, steps=steps)
        assert len(g) == steps[1] - steps[0]
        for a, b in zip(g.as_array().T, want.as_array().T, strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
        assert np.array_equal(g.t, want.t) and np.array_equal(g.valid, want.valid)
