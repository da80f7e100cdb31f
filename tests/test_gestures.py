"""Gesture planner and executor: Eq. 3-10, limits and speeds, repairs and rejections, measured features."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from seamless_sim import gestures as G
from seamless_sim import kinematics, robot
from seamless_sim.errors import InvalidInputError, NotFoundError

# Hand-made typical gestures (found with gestures.symmetric_genome, both hands mirror-like):
# positive = forearms up beside the head, fast loop; negative = hands low and close in front, nearly still.
POSITIVE_ARM = (2.0, -0.5, 0.3, 1.6, 0.0, 0.0)
NEGATIVE_ARM = (0.0, -0.3, -1.0, 0.9, 0.0, 0.0)
_J = {n: i for i, n in enumerate(robot.JOINT_NAMES)}


@pytest.fixture(scope="module")
def checker():
    return G.CollisionChecker(0.01)


@pytest.fixture(scope="module")
def executed():
    """One positive and one negative gesture, planned and run on the twin (about 2 s)."""
    out = {}
    for mood, arm, v in (("positive", POSITIVE_ARM, 2.0), ("negative", NEGATIVE_ARM, 0.2)):
        genome, _ = G.clip_genome(G.symmetric_genome(arm, v, mood))
        ev = G.GestureEvaluator(mood)
        out[mood] = ev.evaluate(genome)
        ev.close()
    return out


def _planned_centroid(q16: np.ndarray) -> np.ndarray:
    """LMA centroid (dx, dy, dz) of a joint vector, from the kinematics (head, both hands)."""
    h = kinematics.fk_head(q16[[_J["neck_roll"], _J["neck_yaw"]]])[:3, 3]
    lh = kinematics.fk_robot("left", q16[[_J[n] for n in robot.arm_joint_names("left")]])[:3, 3]
    rh = kinematics.fk_robot("right", q16[[_J[n] for n in robot.arm_joint_names("right")]])[:3, 3]
    return G.LMA_AXES @ ((h + lh + rh) / 3.0 - np.asarray(robot.SPINE_BASE))


# ------------------------------------------------------------------------------------------- genome
def test_lma_axes_match_perception():
    from perception.lma import AXES_X_FORWARD_Z_UP

    np.testing.assert_array_equal(G.LMA_AXES, AXES_X_FORWARD_Z_UP)


def test_genome_box_inside_joint_limits_with_room_for_the_loop():
    lim = robot.arm_limits("right")
    cfg = G.GestureConfig()
    assert (G.GENOME_LOWER < G.GENOME_UPPER).all()
    assert (G.GENOME_LOWER[:6] >= lim[:, 0] + cfg.limit_margin).all()
    assert (G.GENOME_UPPER[:6] <= lim[:, 1] - cfg.limit_margin).all()
    a_max = G.GENOME_UPPER[9] / cfg.omega  # largest loop amplitude on the elbow
    assert G.GENOME_LOWER[3] - a_max >= lim[3, 0] + cfg.limit_margin
    assert G.GENOME_UPPER[3] + a_max <= lim[3, 1] - cfg.limit_margin
    assert len(G.GENE_NAMES) == G.GENES_PER_CHROMOSOME == 9 and G.GENOME_NAMES[-1] == "v"


def test_genome_validation_and_round_trip():
    g = (G.GENOME_LOWER + G.GENOME_UPPER) / 2
    assert np.array_equal(G.genome_from_dict(G.genome_to_dict(g)), g)
    with pytest.raises(InvalidInputError, match="shape"):
        G.check_genome(np.zeros(9))
    bad = g.copy()
    bad[7] = np.nan
    with pytest.raises(InvalidInputError, match="dy"):
        G.check_genome(bad)
    with pytest.raises(InvalidInputError, match="missing"):
        G.genome_from_dict({"dy": 0.1})
    high = g.copy()
    high[0] = 9.0
    clipped, repairs = G.clip_genome(high)
    assert clipped[0] == G.GENOME_UPPER[0] and repairs == [
        f"gene right_q1 clipped from 9 to {G.GENOME_UPPER[0]:.4g}"
    ]


def test_centroid_to_robot_is_the_inverse_of_the_lma_axes():
    d = np.array([0.05, 0.3, 0.2])
    c = G.centroid_to_robot(d)
    np.testing.assert_allclose(G.LMA_AXES @ (c - np.asarray(robot.SPINE_BASE)), d, atol=1e-15)
    # dx is to the robot's right (-y), dy up (+z), dz forward (+x).
    np.testing.assert_allclose(c - np.asarray(robot.SPINE_BASE), [0.2, -0.05, 0.3], atol=1e-15)


def test_random_genomes_within_bounds_and_seeded():
    a = [G.random_genome(np.random.default_rng(3), "negative") for _ in range(2)]
    assert np.array_equal(a[0], a[1])
    rng = np.random.default_rng(4)
    gs = np.array([G.random_genome(rng) for _ in range(30)])
    assert ((gs >= G.GENOME_LOWER) & (gs <= G.GENOME_UPPER)).all()
    assert np.ptp(gs[:, 7]) > 0.2  # hands at different heights: the centroid height varies


# ---------------------------------------------------------------------------------------- planning
def test_eq_3_10_holds_at_the_key_poses(executed):
    for mood, res in executed.items():
        plan = res.plan
        for k in range(3):
            np.testing.assert_allclose(
                _planned_centroid(plan.key_poses[k]), plan.centroid, atol=1.5e-3, err_msg=mood
            )
        # The left-hand targets are Eq. 3-10 (l = 3c - r - h) and the left arm reaches them.
        for k in range(3):
            q = plan.key_poses[k]
            lh = kinematics.fk_robot("left", q[[_J[n] for n in robot.arm_joint_names("left")]])[:3, 3]
            np.testing.assert_allclose(lh, plan.left_hand_targets[k], atol=1.1e-3)


def test_eq_3_10_holds_for_the_executed_gesture(executed):
    """The centroid measured from the simulated sites stays on the genes (servo lag included)."""
    for mood, res in executed.items():
        f = res.features
        assert f.n_steps >= 20
        np.testing.assert_allclose([f.dx, f.dy, f.dz], res.plan.centroid, atol=5e-3, err_msg=mood)
        assert f.centroid_error < 0.015, mood  # worst 100 ms step
        assert res.contacts == ()


def test_trajectory_respects_limits_speeds_and_starts_and_ends_home(executed):
    for res in executed.values():
        plan = res.plan
        cfg = plan.config
        q = plan.targets
        lo = np.array([j.lower for j in robot.JOINTS])
        hi = np.array([j.upper for j in robot.JOINTS])
        assert ((q >= lo - 1e-12) & (q <= hi + 1e-12)).all()
        np.testing.assert_array_equal(q[0], 0.0)
        np.testing.assert_array_equal(q[-1], 0.0)
        speed = np.abs(np.diff(q, axis=0)) * cfg.control_rate
        from seamless_sim.gestures.plan import _slew_limits

        slew = _slew_limits()
        loop = (plan.segment[1:] == 1) & (plan.segment[:-1] == 1)
        assert (speed[loop] <= cfg.speed_margin * slew * (1 + 1e-6)).all()
        assert (speed[~loop] <= max(cfg.lead_speed_margin, cfg.speed_margin) * slew * (1 + 1e-6)).all()
        # Smooth: joint accelerations stay bounded (no jumps in velocity anywhere, junctions included).
        acc = np.abs(np.diff(q, n=2, axis=0)) * cfg.control_rate**2
        assert acc.max() < 30.0
        assert abs(plan.duration - (len(plan.t) - 1) / cfg.control_rate) < 1e-9
        # The executed motion follows the plan and ends at home.
        assert np.abs(res.targets - res.q).max() < 0.25
        assert np.abs(res.q[-1]).max() < 0.03


def test_three_segments_are_the_loop_poses(executed):
    res = executed["positive"]
    plan = res.plan
    cfg = plan.config
    assert plan.amplitude == pytest.approx(plan.genome[9] / cfg.omega)
    right = [_J[n] for n in robot.arm_joint_names("right")]
    m = plan.key_poses[:, right]
    for k, phi in enumerate((0.0, 2 * math.pi / 3, 4 * math.pi / 3)):
        expect = plan.genome[:6].copy()
        expect[3] += plan.amplitude * math.cos(phi)
        expect[1] += plan.amplitude * cfg.kappa * math.sin(phi)
        np.testing.assert_allclose(m[k], expect, atol=1e-12)
    assert np.linalg.norm(m[1] - m[0]) > 0.2
    # Loops run n_cycles times through m1 -> m2 -> m3 and the phase ends where it started.
    ph = plan.phase[plan.segment == 1]
    assert ph[-1] == pytest.approx(2 * math.pi * cfg.n_cycles)
    assert (np.diff(ph) >= 0).all()
    poses = plan.segment_poses()
    assert list(poses) == ["m1", "m2", "m3"] and set(poses["m1"]) == set(robot.JOINT_NAMES)


def test_predefined_head_and_eyes_per_mood(executed):
    pos, neg = executed["positive"].plan, executed["negative"].plan
    roll = _J["neck_roll"]
    assert pos.targets[pos.segment == 1, roll].mean() < 0 < neg.targets[neg.segment == 1, roll].mean()
    assert np.ptp(pos.targets[pos.segment == 1, _J["neck_yaw"]]) > 2 * np.ptp(
        neg.targets[neg.segment == 1, _J["neck_yaw"]]
    )
    assert pos.eyes[pos.segment == 1, 2].min() > neg.eyes[neg.segment == 1, 2].max()  # wide vs small eyes
    assert neg.targets[neg.segment == 1, _J["left_grip"]].min() > 0.5  # the negative mood closes the hands


def test_executed_features_differ_by_mood_in_the_thesis_direction(executed):
    p, n = executed["positive"].features, executed["negative"].features
    assert p.dy > n.dy + 0.3 and p.l2 > n.l2 + 0.3 and p.speed > n.speed + 0.3
    assert p.speed > 0.39 and n.speed < 0.15  # Eq. 3-3 threshold, and the hands-moving gate
    assert n.l2 < 0.25 and n.dy < 0.14  # closed and not raised (Eq. 3-1, 3-2)


# --------------------------------------------------------------------------------- infeasible genes
def test_unreachable_left_hand_is_rejected_with_reason(checker):
    genome = np.array([0.9, -0.1, 0.3, 1.6, 0.0, 0.0, 0.0, 0.12, 0.25, 0.5])
    with pytest.raises(G.InfeasibleGestureError, match="left hand out of reach") as err:
        G.plan_gesture(genome, "negative", checker=checker)
    assert "from the left shoulder" in err.value.reason


def test_slightly_unreachable_left_hand_is_repaired(checker):
    genome = G.symmetric_genome((1.4, -0.3, 0.0, 0.5, 0.0, 0.0), 0.5, "positive")
    genome[8] += 0.02  # centroid 2 cm further forward: the left hand 6 cm beyond its reach
    plan = G.plan_gesture(genome, "positive", checker=checker)
    assert any("left hand out of reach" in r for r in plan.repairs)
    assert not np.allclose(plan.genome[6:9], genome[6:9])
    assert ((plan.genome >= G.GENOME_LOWER) & (plan.genome <= G.GENOME_UPPER)).all()
    np.testing.assert_array_equal(plan.genome_requested, genome)
    np.testing.assert_allclose(_planned_centroid(plan.key_poses[0]), plan.centroid, atol=1.5e-3)
    # The repaired genome is a fixed point: it plans to exactly the same gesture, without repairs.
    again = G.plan_gesture(plan.genome, "positive", checker=checker)
    assert again.repairs == ()
    np.testing.assert_array_equal(again.targets, plan.targets)


def test_self_collision_is_rejected_with_the_geoms(checker):
    genome, _ = G.clip_genome(G.symmetric_genome((0.9, 0.1, -1.0, 1.8, 0.0, 0.0), 0.5, "positive"))
    with pytest.raises(
        G.InfeasibleGestureError, match="centre pose collides: left_q5_forearm / right_q5_forearm"
    ):
        G.plan_gesture(genome, "positive", checker=checker)


def test_out_of_bounds_genes_are_clipped_and_loop_shrunk_at_limits(checker):
    genome, _ = G.clip_genome(G.symmetric_genome(POSITIVE_ARM, 2.0, "positive"))
    genome[9] = 5.0  # beyond the speed gene's bound
    cfg = G.GestureConfig(limit_margin=0.8)  # leave the elbow loop less room than v asks for
    plan = G.plan_gesture(genome, "positive", cfg, checker=checker)
    assert plan.repairs[0].startswith("gene v clipped from 5")
    assert any("stay inside the right-arm joint limits" in r for r in plan.repairs)
    assert plan.genome[9] < G.GENOME_UPPER[9]
    assert plan.amplitude == pytest.approx(plan.genome[9] / cfg.omega)


def test_bad_input_errors(checker):
    with pytest.raises(NotFoundError, match="valid: positive, negative"):
        G.plan_gesture(G.GENOME_LOWER, "happy", checker=checker)
    with pytest.raises(InvalidInputError):
        G.GestureConfig(period=0)
    with pytest.raises(InvalidInputError, match="measure"):
        G.GestureConfig(n_cycles=1, measure_margin=1.0)


def test_collision_checker(checker):
    assert checker.contacts(np.zeros(len(robot.JOINT_NAMES))) == []
    q = np.zeros(len(robot.JOINT_NAMES))
    q[_J["right_q1"]] = 0.9  # straight arm swung forward and down through the table edge
    hits = checker.contacts(q)
    assert any("table_top" in (a, b) for a, b, _ in hits)


def test_evaluator_caches_and_rejects_repeatably():
    ev = G.GestureEvaluator("negative")
    bad = np.array([0.9, -0.1, 0.3, 1.6, 0.0, 0.0, 0.0, 0.12, 0.25, 0.5])
    for _ in range(2):
        with pytest.raises(G.InfeasibleGestureError, match="out of reach"):
            ev.evaluate(bad)
    assert ev.n_simulated == 0


# ---------------------------------------------------------------------------------------- library
def test_features_and_library_round_trip(executed, tmp_path):
    res = executed["positive"]
    d = res.features.to_dict()
    assert G.GestureFeatures.from_dict(json.loads(json.dumps(d))) == res.features
    path = G.save_library(
        tmp_path / "lib.json", "positive", [{"genome": res.plan.genome, "fitness": 88.0}], meta={"x": 1}
    )
    mood, lib = G.load_library(path)
    assert mood == "positive" and lib[0]["fitness"] == 88.0
    np.testing.assert_array_equal(lib[0]["genome"], res.plan.genome)
    (tmp_path / "bad.json").write_text(
        '{"format": "seamless-gestures", "mood": "positive", "gestures": [{"genome": {"dy": 1}}]}'
    )
    with pytest.raises(InvalidInputError, match="gesture 0: bad genome"):
        G.load_library(tmp_path / "bad.json")
    (tmp_path / "junk.json").write_text("{")
    with pytest.raises(InvalidInputError, match="not JSON"):
        G.load_library(tmp_path / "junk.json")
    with pytest.raises(NotFoundError):
        G.load_library(tmp_path / "none.json")


@pytest.mark.render
def test_render_clip_and_segments(executed, tmp_path):
    plan = executed["negative"].plan
    res = G.render_gesture(plan, tmp_path / "g.mp4", width=96, height=72, fps=10)
    assert (tmp_path / "g.mp4").stat().st_size > 1000
    np.testing.assert_allclose(
        res.q, executed["negative"].q, atol=1e-12
    )  # rendering does not change the physics
    img = G.render_segments(plan, tmp_path / "m.png", width=64, height=64)
    assert img.shape == (64, 192, 3) and (tmp_path / "m.png").is_file()
