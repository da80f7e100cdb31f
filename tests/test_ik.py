"""Tests of the neural IK (seamless_sim.ik): FK(IK(x)) round trips, modes, flags, mirror, seeds, training."""

import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from seamless_sim import cli, ik, kinematics, robot
from seamless_sim.errors import InvalidInputError, NotFoundError
from seamless_sim.ik import data as ikdata
from seamless_sim.ik.model import NetConfig, build_module, default_weights_path, load_network, save_checkpoint
from seamless_sim.ik.refine import pose_and_jacobian, rotation_log
from seamless_sim.ik.train import TrainConfig, train_network

SEED = 20261214  # test targets; the shipped network was trained on seed 0 (and validated on 10007)
MM, DEG = 1e-3, np.radians(1.0)
LIM = robot.arm_limits("left")


def _targets(n, seed=SEED, arm="left", gesture_fraction=0.5):
    d = ikdata.sample_dataset(n, np.random.default_rng(seed), arm, gesture_fraction)
    return d.q, d.pos, d.rot


def _errors(arm, q, pos, rot=None):
    T = kinematics.fk(arm, q)
    pe = np.linalg.norm(T[..., :3, 3] - pos, axis=-1)
    re = None if rot is None else kinematics.rotation_error(T[..., :3, :3], rot)
    return pe, re


def _within_limits(q, arm="left"):
    lim = robot.arm_limits(arm)
    return bool(np.all((q >= lim[:, 0] - 1e-12) & (q <= lim[:, 1] + 1e-12)))


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


# --- kinematics helpers of the package ---------------------------------------------------------------


def test_import_does_not_load_torch():
    code = "import sys, seamless_sim.ik, seamless_sim.kinematics; assert 'torch' not in sys.modules, 'torch'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_public_names_import():
    import importlib

    for mod in ("seamless_sim.ik", "seamless_sim.ik.data", "seamless_sim.ik.model", "seamless_sim.ik.refine",
                "seamless_sim.ik.solver", "seamless_sim.ik.train"):
        m = importlib.import_module(mod)
        for name in m.__all__:
            assert hasattr(m, name), f"{mod}.{name}"
    assert callable(ik.solve) and ik.solve is ik.solver.solve


def test_fast_pose_and_jacobian_match_kinematics():
    q = np.random.default_rng(SEED).uniform(LIM[:, 0], LIM[:, 1], (200, 6))
    p, R, J = pose_and_jacobian(q)
    T = kinematics.fk("left", q)
    np.testing.assert_allclose(p, T[:, :3, 3], atol=1e-14)
    np.testing.assert_allclose(R, T[:, :3, :3], atol=1e-14)
    np.testing.assert_allclose(J, kinematics.jacobian("left", q), atol=1e-14)


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-4, 1.0, 3.0, np.pi - 1e-7, np.pi])
def test_rotation_log_inverts_exp(angle):
    rng = np.random.default_rng(SEED)
    axis = rng.normal(size=(20, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    w = axis * angle
    R = Rotation.from_rotvec(w).as_matrix()
    w_back = rotation_log(R)
    np.testing.assert_allclose(np.linalg.norm(w_back, axis=1), angle, atol=1e-7)
    if angle < np.pi - 1e-3:  # at pi the axis sign is arbitrary
        np.testing.assert_allclose(w_back, w, atol=1e-7)


# --- data --------------------------------------------------------------------------------------------


def test_dataset_seeded_within_limits_and_dense_in_gesture_workspace(tmp_path):
    a = ikdata.sample_dataset(4000, np.random.default_rng(1), "left", 0.5)
    b = ikdata.sample_dataset(4000, np.random.default_rng(1), "left", 0.5)
    np.testing.assert_array_equal(a.q, b.q)
    assert _within_limits(a.q)
    np.testing.assert_allclose(kinematics.fk("left", a.q)[:, :3, 3], a.pos)
    uniform = ikdata.sample_dataset(4000, np.random.default_rng(2), "left", 0.0)
    def in_box(d):
        return ikdata.GESTURE_WORKSPACE.contains(kinematics.fk_robot("left", d.q)[:, :3, 3]).mean()

    assert in_box(a) >= 0.5 > in_box(uniform) + 0.15  # about 0.25 of uniform samples land in the box
    path = ikdata.save_npz(tmp_path / "d.npz", a)
    c = ikdata.load_npz(path)
    np.testing.assert_array_equal(c.q, a.q)
    np.testing.assert_array_equal(c.rot, a.rot)
    assert c.arm == "left" and c.gesture_fraction == 0.5


def test_dataset_right_arm_is_mirrored_box():
    d = ikdata.sample_dataset(2000, np.random.default_rng(3), "right", 1.0)
    p = kinematics.fk_robot("right", d.q)[:, :3, 3] * [1, -1, 1]
    assert ikdata.GESTURE_WORKSPACE.contains(p).all()
    assert _within_limits(d.q, "right")


def test_load_npz_names_missing_field(tmp_path):
    np.savez(tmp_path / "bad.npz", q=np.zeros((3, 6)), pos=np.zeros((3, 3)), arm=np.array("left"))
    with pytest.raises(InvalidInputError, match="bad.npz: missing field 'rot'"):
        ikdata.load_npz(tmp_path / "bad.npz")


# --- shipped weights: accuracy ---------------------------------------------------------------------


def test_shipped_checkpoint_loads_with_weights_only():
    path = default_weights_path("left")
    assert path.is_file() and path.stat().st_size < 5e6
    net = load_network(path)
    assert net.meta["train"]["seed"] != SEED
    assert net.predict(np.zeros((2, 3)), None).shape == (2, net.config.heads, 6)


def test_fk_of_ik_full_pose_held_out():
    # Stated figure: >= 99 % of held-out reachable poses within 1 mm and 1 deg, median position <= 0.1 mm.
    q_true, pos, rot = _targets(2000)
    r = ik.solve("left", pos, rot)
    pe, re = _errors("left", r.q, pos, rot)
    np.testing.assert_allclose(r.pos_err, pe, atol=1e-12)
    np.testing.assert_allclose(r.rot_err, re, atol=1e-9)
    ok = (pe <= MM) & (re <= DEG)
    assert ok.mean() >= 0.99, ok.mean()
    np.testing.assert_array_equal(r.reached, ok)
    assert np.median(pe) <= 1e-4 and np.median(re) <= 1e-4
    assert _within_limits(r.q)
    assert r.valid.all()


def test_network_alone_is_honest_but_close():
    # The network alone is a start, not an answer: best hypothesis lands within a few centimetres.
    _, pos, rot = _targets(1000)
    net = load_network()
    cand = net.predict(pos, rot)
    from seamless_sim.ik.solver import rank_hypotheses

    _, pe, re = rank_hypotheses(cand, pos, rot)
    assert 1e-3 < np.median(pe[:, 0]) < 0.05
    assert np.median(re[:, 0]) < np.radians(10)


def test_position_only():
    _, pos, _ = _targets(1000, seed=SEED + 1)
    r = ik.solve("left", pos)
    pe, _ = _errors("left", r.q, pos)
    assert r.reached.all() and (pe <= MM).all()
    assert np.median(pe) < 1e-6
    np.testing.assert_array_equal(r.rot_err, 0.0)
    assert _within_limits(r.q)


def test_preferred_orientation_pursues_orientation_but_reached_depends_on_position():
    q_true, pos, rot = _targets(300, seed=SEED + 2)
    # Attainable orientation: preferred mode finds it too.
    r = ik.solve("left", pos, rot, orientation="preferred")
    assert r.reached.all()
    assert np.median(r.rot_err) < 1e-4
    # Hand turned 150 deg about x on top of a reachable pose: mostly unattainable. The position is still
    # reached (and precise), the orientation is best effort: much closer than ignoring it from the same seed,
    # and (without a seed) attained wherever the full-pose solver attains it.
    bad_rot = rot @ _rot_x(np.radians(150))
    seed = np.clip(q_true + 0.3, LIM[:, 0], LIM[:, 1])
    rp = ik.solve("left", pos, bad_rot, q_seed=seed, orientation="preferred")
    assert rp.reached.all() and rp.pos_err.max() < 1e-6
    pe, re = _errors("left", rp.q, pos, bad_rot)
    np.testing.assert_allclose(rp.rot_err, re, atol=1e-9)
    _, re0 = _errors("left", ik.solve("left", pos, q_seed=seed).q, pos, bad_rot)
    assert (rp.rot_err <= re0 + 1e-6).mean() >= 0.97
    assert rp.rot_err.mean() < re0.mean() - 1.0
    full = ik.solve("left", pos, bad_rot)
    rn = ik.solve("left", pos, bad_rot, orientation="preferred")
    assert rn.reached.all() and full.reached.sum() >= 20
    assert (rn.rot_err[full.reached] <= DEG).mean() >= 0.9


def test_batch_shapes_and_broadcasting():
    q_true, pos, rot = _targets(12, seed=SEED + 3)
    r = ik.solve("left", pos.reshape(3, 4, 3), rot.reshape(3, 4, 3, 3))
    assert r.q.shape == (3, 4, 6) and r.reached.shape == r.pos_err.shape == r.rot_err.shape == (3, 4)
    flat = ik.solve("left", pos, rot)
    np.testing.assert_array_equal(r.q.reshape(12, 6), flat.q)
    one = ik.solve("left", pos[5], rot[5])
    assert one.q.shape == (6,) and one.reached.shape == () and bool(one.reached)
    # One seed for a batch, one orientation for a batch.
    r = ik.solve("left", pos, q_seed=q_true[0])
    assert r.q.shape == (12, 6) and r.reached.all()
    r = ik.solve("left", pos[:1], rot, orientation="preferred")
    assert r.q.shape == (12, 6)
    assert ik.solve("left", np.zeros((0, 3))).q.shape == (0, 6)


def test_limits_respected_everywhere():
    rng = np.random.default_rng(SEED + 4)
    pos = rng.uniform(-1.0, 1.0, (300, 3))  # many unreachable
    rot = np.linalg.qr(rng.normal(size=(300, 3, 3)))[0]
    rot *= np.sign(np.linalg.det(rot))[:, None, None]
    for arm, r in (
        ("left", ik.solve("left", pos, rot)),
        ("left", ik.solve("left", pos)),
        ("right", ik.solve("right", pos, rot, orientation="preferred")),
    ):
        assert _within_limits(r.q, arm)
        assert np.isfinite(r.q).all() and np.isfinite(r.pos_err).all()
    assert _within_limits(ik.solve("right", pos).q, "right")


# --- right arm ----------------------------------------------------------------------------------------


def test_right_arm_through_the_mirror():
    q_true, pos, rot = _targets(500, seed=SEED + 5, arm="right")
    r = ik.solve("right", pos, rot)
    pe, re = _errors("right", r.q, pos, rot)
    assert r.reached.mean() >= 0.99 and np.median(pe) <= 1e-4
    np.testing.assert_allclose(r.pos_err, pe, atol=1e-12)
    assert _within_limits(r.q, "right")
    # Exactly the left arm's answer on the mirrored targets.
    TL = kinematics.mirror_pose(kinematics.fk("right", q_true))
    rl = ik.solve("left", TL[:, :3, 3], TL[:, :3, :3])
    np.testing.assert_array_equal(r.q, rl.q * robot.MIRROR_SIGN + 0.0)
    np.testing.assert_allclose(r.pos_err, rl.pos_err, atol=1e-12)
    np.testing.assert_array_equal(r.reached, rl.reached)


# --- unreachable and bad input --------------------------------------------------------------------------


def test_unreachable_far_away_gives_best_effort_and_true_residual():
    shoulder = np.array([0.0, -robot.SHOULDER_OFFSET, 0.0])
    direction = np.array([-0.3, -0.4, 0.2])  # forward, out and up from the left shoulder (left base frame)
    direction /= np.linalg.norm(direction)
    dists = np.array([0.8, 2.0, 1e3, 1e200])
    pos = shoulder + dists[:, None] * direction
    r = ik.solve("left", pos)
    assert not r.reached.any() and r.valid.all()
    assert np.isfinite(r.q).all() and _within_limits(r.q)
    hand = kinematics.fk("left", r.q)[:, :3, 3]
    np.testing.assert_allclose(r.pos_err[:3], np.linalg.norm(hand[:3] - pos[:3], axis=1), rtol=1e-12)
    # Best effort: the arm stretched towards the target, 0.695 m short of it.
    np.testing.assert_allclose(r.pos_err[:3], dists[:3] - 0.695, atol=2e-3)
    assert np.isfinite(r.pos_err[3]) and r.pos_err[3] > 1e199


def test_unreachable_too_close_and_impossible_orientation():
    shoulder = np.array([[0.0, -robot.SHOULDER_OFFSET, 0.0]])  # the hand cannot reach its own shoulder joint
    r = ik.solve("left", shoulder)
    assert not r.reached.any() and np.isfinite(r.q).all()
    pe, _ = _errors("left", r.q, shoulder)
    np.testing.assert_allclose(r.pos_err, pe, atol=1e-12)
    assert r.pos_err[0] > 0.05  # the closest the hand gets is about 0.1 m
    # A reachable position with an orientation the wrist cannot take: flagged with the true residuals.
    q_true, pos, rot = _targets(50, seed=SEED + 6)
    bad = rot @ _rot_x(np.pi)
    r = ik.solve("left", pos, bad)
    pe, re = _errors("left", r.q, pos, bad)
    np.testing.assert_allclose(r.pos_err, pe, atol=1e-12)
    np.testing.assert_allclose(r.rot_err, re, atol=1e-9)
    np.testing.assert_array_equal(r.reached, (pe <= MM) & (re <= DEG))
    assert (~r.reached).sum() >= 25


def test_nan_and_inf_targets_are_flagged_not_nan():
    q_true, pos, rot = _targets(7, seed=SEED + 7)
    pos = pos.copy()
    rot = rot.copy()
    pos[1, 0] = np.nan
    pos[2, 2] = np.inf
    rot[3, 1, 1] = np.nan
    rot[4] = rot[4] * 1.1  # not a rotation
    rot[5] = rot[5] @ np.diag([1.0, 1.0, -1.0])  # orthonormal but a reflection
    seed = q_true.copy()
    seed[0, 3] = np.nan  # a bad seed counts as no seed
    r = ik.solve("left", pos, rot, q_seed=seed)
    expected = [True, False, False, False, False, False, True]
    np.testing.assert_array_equal(r.valid, expected)
    np.testing.assert_array_equal(r.reached, expected)
    assert np.isfinite(r.q).all() and _within_limits(r.q)
    assert not np.isnan(r.pos_err).any() and not np.isnan(r.rot_err).any()
    assert np.isinf(r.pos_err[1:6]).all() and np.isinf(r.rot_err[1:6]).all()
    huge = ik.solve("left", pos[:1], np.full((1, 3, 3), 1e200))  # overflows R^T R: flagged, no warning
    assert not huge.valid[0] and np.isfinite(huge.q).all()
    np.testing.assert_allclose(r.q[1], seed[1])  # invalid target: the seed comes back
    r = ik.solve("right", np.full((2, 3), np.nan))
    assert not r.reached.any() and np.isfinite(r.q).all()
    np.testing.assert_array_equal(r.q, 0.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"pos": np.zeros(2)}, r"pos must have shape \(\.\.\., 3\)"),
        ({"pos": np.zeros(3), "rot": np.eye(4)}, r"rot must have shape"),
        ({"pos": np.zeros(3), "q_seed": np.zeros(5)}, r"q_seed must have shape"),
        ({"pos": np.zeros((4, 3)), "rot": np.tile(np.eye(3), (3, 1, 1))}, "do not broadcast"),
        ({"pos": np.array(["a", "b", "c"])}, "real numeric"),
        ({"pos": np.zeros(3), "pos_tol": 0.0}, "pos_tol"),
    ],
)
def test_wrong_shapes_raise_up_front(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        ik.solve("left", **kwargs)


def test_unknown_names():
    with pytest.raises(NotFoundError, match="valid: left, right"):
        ik.solve("middle", np.zeros(3))
    with pytest.raises(NotFoundError, match="required, preferred"):
        ik.solve("left", np.zeros(3), np.eye(3), orientation="maybe")


# --- seeds and determinism ------------------------------------------------------------------------------


def _second_branch(q_a, pos, rot):
    """Another exact solution of the pose FK(q_a), found from the fixed restart pool (no network)."""
    solver = ik.Solver(network=False)
    for s in solver.pool:
        r = solver.solve("left", pos, rot, q_seed=s, max_starts=1)
        inside = np.all((r.q > LIM[:, 0] + 0.1) & (r.q < LIM[:, 1] - 0.1))
        if r.pos_err < 1e-9 and r.rot_err < 1e-8 and inside and np.abs(r.q - q_a).max() > 0.5:
            return r.q
    return None


def test_q_seed_selects_the_seed_branch_full_pose():
    q_true, pos, rot = _targets(40, seed=SEED + 8)
    n_pairs = 0
    for q_a, p, R in zip(q_true, pos, rot):
        q_b = _second_branch(q_a, p, R)
        if q_b is None:
            continue
        n_pairs += 1
        for branch in (q_a, q_b):
            r = ik.solve("left", p, R, q_seed=np.clip(branch + 0.05, LIM[:, 0], LIM[:, 1]))
            assert r.reached
            assert np.abs(r.q - branch).max() < 0.05 + 1e-3
        if n_pairs == 5:
            break
    assert n_pairs == 5


def test_q_seed_position_only_stays_near_seed():
    rng = np.random.default_rng(SEED + 9)
    q0 = rng.uniform(LIM[:, 0] + 0.3, LIM[:, 1] - 0.3, (500, 6))
    delta = rng.normal(scale=0.05, size=(500, 6))
    pos = kinematics.fk("left", q0 + delta)[:, :3, 3]
    r = ik.solve("left", pos, q_seed=q0)
    assert r.reached.all()
    assert (r.n_starts == 1).all()  # solved from the seed
    moved = np.linalg.norm(r.q - q0, axis=1)
    assert np.all(moved <= 1.05 * np.linalg.norm(delta, axis=1) + 1e-6)  # a minimum-norm move from the seed


def test_deterministic():
    _, pos, rot = _targets(300, seed=SEED + 10)
    a = ik.solve("left", pos, rot)
    b = ik.solve("left", pos, rot)
    c = ik.Solver().solve("left", pos, rot)
    for x, y in ((a, b), (a, c)):
        np.testing.assert_array_equal(x.q, y.q)
        np.testing.assert_array_equal(x.pos_err, y.pos_err)


# --- training -------------------------------------------------------------------------------------------


def test_short_training_from_scratch_reaches_stated_error(tmp_path):
    # Stated figure for this tiny run (20k samples, 600 steps, 2 x 64 units, ~10 s): network alone below
    # 120 mm median (an untrained net lands ~400 mm away); with refinement >= 99 % of poses solved.
    cfg = TrainConfig(n_samples=20_000, steps=600, batch=512, lr=3e-3, seed=7, n_val=1000)
    net_cfg = NetConfig(hidden=64, layers=2, heads=4)
    module, net, meta = train_network(cfg, net_cfg, progress=False)
    assert meta["validation"]["pose_pos_mm_median"] < 120.0, meta["validation"]
    import torch

    with torch.random.fork_rng():
        torch.manual_seed(0)
        fresh = build_module(net_cfg)
    path_fresh = save_checkpoint(tmp_path / "fresh.pt", fresh, net_cfg, {})
    path = save_checkpoint(tmp_path / "tiny.pt", module, net_cfg, meta)
    from seamless_sim.ik.train import evaluate_network

    val = ikdata.sample_dataset(1000, np.random.default_rng(cfg.seed + 10_007), "left", 0.5)
    assert evaluate_network(load_network(path_fresh), val)["pose_pos_mm_median"] > 250.0
    loaded = load_network(path)
    _, pos, rot = _targets(200, seed=SEED + 11)
    np.testing.assert_allclose(loaded.predict(pos, rot), net.predict(pos, rot), atol=1e-6)
    with torch.no_grad():
        from seamless_sim.ik.model import decode_angles, encode_pose

        ref = decode_angles(module(torch.from_numpy(encode_pose(pos, rot, net_cfg))).numpy(), LIM)
    np.testing.assert_allclose(loaded.predict(pos, rot), ref, atol=1e-4)
    r = ik.solve("left", pos, rot, weights=path)
    assert r.reached.mean() >= 0.99


def test_training_is_seeded():
    cfg = TrainConfig(n_samples=2000, steps=20, batch=128, seed=3, n_val=100)
    net_cfg = NetConfig(hidden=16, layers=1, heads=2)
    _, a, _ = train_network(cfg, net_cfg, progress=False)
    _, b, _ = train_network(cfg, net_cfg, progress=False)
    x = np.random.default_rng(0).normal(size=(10, 3))
    np.testing.assert_array_equal(a.predict(x, None), b.predict(x, None))


def test_bad_checkpoint(tmp_path):
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(InvalidInputError, match="junk.pt"):
        load_network(tmp_path / "junk.pt")
    with pytest.raises(NotFoundError):
        load_network(tmp_path / "missing.pt")


def test_cli_train_ik_tiny(tmp_path, capsys):
    out = tmp_path / "w.pt"
    args = ["train-ik", "--out", str(out), "--samples", "3000", "--steps", "30", "--batch", "256", "--hidden",
            "32", "--layers", "1", "--heads", "2", "--no-progress", "--save-data", str(tmp_path / "d.npz")]
    assert cli.main(args) == 0
    assert "wrote" in capsys.readouterr().out
    assert load_network(out).config.hidden == 32 and out.with_suffix(".json").is_file()
    assert len(ikdata.load_npz(tmp_path / "d.npz")) == 3000
    assert cli.main(["train-ik", "--out", str(tmp_path / "w.txt"), "--steps", "1"]) == 2
    assert cli.main(["train-ik", "--out", str(tmp_path / "w2.pt"), "--data", str(tmp_path / "none.npz")]) == 2


@pytest.mark.slow
def test_longer_training_from_scratch():
    # Stated figure (~2 min on 2 cores): 200k samples, 4000 steps, 4 x 128 units -> below 30 mm median.
    cfg = TrainConfig(n_samples=200_000, steps=4000, seed=11, n_val=2000)
    _, _, meta = train_network(cfg, NetConfig(hidden=128, layers=4, heads=8), progress=False)
    assert meta["validation"]["pose_pos_mm_median"] < 30.0, meta["validation"]
