"""BVH from real motion-capture files: a CMU conversion, and the habits of real files found on other rigs.

``tests/data/bvh/real/`` holds a few frames of a public CMU conversion (see its README). The other tests
write small files by hand in the shape that real files showed: clavicles that start on the chest joint and
are longer than the forearm (CMU), a z-up world (MotionBuilder-named exports), all-lower-case ``l``/``r``
names (MakeHuman, Poser), a joint at each metacarpal's base (Perception Neuron), a four-legged rig with
human joint names (the MANN dog); every convention with its names removed; and the real-file experiment
(experiments/bvh_real.py) on what is here.
"""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from perception import MalformedInputError, read_skeleton
from perception.streams.bvh import BvhUnitsWarning, find_humanoid, parse_bvh
from perception.streams.skeleton import JOINT_INDEX as J

DATA = Path(__file__).parent / "data" / "bvh"
CMU = DATA / "real" / "cmu_12_01_walk_5frames.bvh"


def _dist(x: np.ndarray, a: str, b: str) -> np.ndarray:
    return np.linalg.norm(x[:, J[a]] - x[:, J[b]], axis=-1)


def _left_joints(path: Path) -> tuple[str, ...]:
    """File joints of the left arm and leg (upper, middle, lower) as the structure search reads them."""
    bvh = parse_bvh(path)
    body = find_humanoid(bvh, path)
    arm = next(a for a in body.arms if a.side == 1)
    leg = next(g for g in body.legs if g.side == 1)
    return tuple(bvh.names[j] for j in (arm.upper, arm.middle, arm.lower, leg.upper, leg.middle, leg.lower))


def test_cmu_conversion_reads_as_an_adult() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        x = read_skeleton(CMU).xyz
    assert [w.category for w in caught] == [BvhUnitsWarning]  # its unit is 1/0.45 inch
    assert x.shape == (5, 25, 3)
    # LeftShoulder (offset 0 from Spine1) is the clavicle; the clavicle (3.6) is longer than the forearm (2.7)
    assert _left_joints(CMU) == ("LeftArm", "LeftForeArm", "LeftHand", "LeftUpLeg", "LeftLeg", "LeftFoot")
    width = _dist(x, "ShoulderLeft", "ShoulderRight")
    assert np.all((width > 0.25) & (width < 0.50))  # 0.46 m: this actor's LeftArm joints are 7.5 units apart
    arm = _dist(x, "ShoulderLeft", "ElbowLeft") + _dist(x, "ElbowLeft", "WristLeft")
    assert np.all((arm > 0.40) & (arm < 0.70))
    leg = _dist(x, "HipLeft", "KneeLeft") + _dist(x, "KneeLeft", "AnkleLeft")
    assert np.all((leg > 0.65) & (leg < 1.05))
    assert np.all(x[:, J["Head"], 1] > x[:, J["Neck"], 1])
    assert np.all(x[:, J["Neck"], 1] > x[:, J["SpineMid"], 1])


def test_cmu_clavicles_found_without_names(tmp_path: Path) -> None:
    # The same file with every joint renamed j0, j1, ...: the clavicles, which start at one point, cannot
    # be the shoulders, so the arm is read one joint further out by its structure alone.
    text = CMU.read_text()
    names = re.findall(r"(?m)^\s*(?:ROOT|JOINT)\s+(\S+)", text)
    count = iter(range(len(names)))
    plain = re.sub(r"(?m)^(\s*(?:ROOT|JOINT)\s+)\S+", lambda m: f"{m.group(1)}j{next(count)}", text)
    path = tmp_path / "cmu_plain.bvh"
    path.write_text(plain)
    bvh = parse_bvh(path)
    body = find_humanoid(bvh, path)
    uppers = {names[a.upper] for a in body.arms}
    middles = {names[a.middle] for a in body.arms}
    assert uppers == {"LeftArm", "RightArm"}
    assert middles == {"LeftForeArm", "RightForeArm"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BvhUnitsWarning)
        x, x0 = read_skeleton(path).xyz, read_skeleton(CMU).xyz
    # sides from the pose agree with the names; only the thumbs (named LThumb, RThumb) are now estimated
    keep = [J[n] for n in J if not n.startswith("Thumb")]
    np.testing.assert_allclose(x[:, keep], x0[:, keep], atol=1e-9)


@pytest.mark.parametrize(("rot", "axis"), [("90 0 0", "+z"), ("-90 0 0", "-z"), ("0 0 -90", "+x")])
def test_world_up_other_than_y(tmp_path: Path, rot: str, axis: str) -> None:
    # A y-up file put under a root turned so that the body's up is another axis of the file: the same
    # Kinect skeleton comes out (the sensor is placed relative to the actor).
    src = DATA / "conventions" / "mixamo.bvh"
    head, motion = src.read_text().split("MOTION", 1)
    body = head.split("HIERARCHY", 1)[1].replace("ROOT ", "JOINT ", 1)
    lines = motion.strip().splitlines()
    frames = [f"{rot} {ln}" for ln in lines[2:]]
    out = (
        "HIERARCHY\nROOT World\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xrotation Yrotation Zrotation\n"
        + body
        + "}\nMOTION\n"
        + "\n".join(lines[:2] + frames)
        + "\n"
    )
    path = tmp_path / f"up_{axis}.bvh"
    path.write_text(out)
    x, x0 = read_skeleton(path).xyz, read_skeleton(src).xyz
    np.testing.assert_allclose(x, x0, atol=1e-6)
    assert np.all(x[:, J["Head"], 1] > x[:, J["SpineBase"], 1] + 0.4)


def test_lower_case_l_r_prefixes_give_the_sides(tmp_path: Path) -> None:
    # MakeHuman-style names: lcollar/rcollar, lshoulder/rshoulder, lhip/rhip (one letter, no case change);
    # which limb is left comes from the l/r that alone tells the pair apart, not from the pose.
    src = DATA / "conventions" / "no_side_names.bvh"
    rename = {
        "j13": "lcollar", "j14": "lshoulder", "j15": "lelbow", "j16": "lhand",
        "j17": "rcollar", "j18": "rshoulder", "j19": "relbow", "j20": "rhand",
        "j1": "rhip", "j2": "rknee", "j3": "rfoot", "j4": "rtoe",
        "j5": "lhip", "j6": "lknee", "j7": "lfoot", "j8": "ltoe",
    }  # fmt: skip

    def renamed(names: dict[str, str]) -> Path:
        sub = lambda m: m.group(1) + names.get(m.group(2), m.group(2))  # noqa: E731
        text = re.sub(r"(?m)^(\s*JOINT\s+)(j\d+)\s*$", sub, src.read_text())
        path = tmp_path / f"{names['j13']}.bvh"
        path.write_text(text)
        return path

    assert _left_joints(renamed(rename)) == ("lshoulder", "lelbow", "lhand", "lhip", "lknee", "lfoot")
    # the same limbs with the letters swapped: now the other limbs are the left ones, the names decide
    swap = {k: {"l": "r", "r": "l"}[v[0]] + v[1:] for k, v in rename.items()}
    assert _left_joints(renamed(swap)) == ("lshoulder", "lelbow", "lhand", "lhip", "lknee", "lfoot")
    bvh = parse_bvh(renamed(swap))
    body = find_humanoid(bvh, "x")
    left_arm = next(a for a in body.arms if a.side == 1)
    assert bvh.names[left_arm.upper] == "lshoulder" and left_arm.chain[0] == bvh.names.index("lcollar")


def _dog() -> str:
    """A four-legged rig with human joint names: the spine runs forward (+z), the four legs hang down."""

    def chain(names: list[str], offsets: list[str], tip: str, depth: int) -> str:
        out, pad = [], "  " * depth
        for k, (n, o) in enumerate(zip(names, offsets, strict=True)):
            p = pad + "  " * k
            out.append(f"{p}JOINT {n}\n{p}{{\n{p}  OFFSET {o}\n{p}  CHANNELS 3 Zrotation Xrotation Yrotation")
        p = pad + "  " * len(names)
        out.append(f"{p}End Site\n{p}{{\n{p}  OFFSET {tip}\n{p}}}")
        out += [pad + "  " * k + "}" for k in reversed(range(len(names)))]
        return "\n".join(out)

    def limbs(side: str, x: float, up: str, mid: str, low: str, start: str, depth: int) -> str:
        return chain(
            [f"{side}{up}", f"{side}{mid}", f"{side}{low}"], [start, "0 -28 0", "0 -28 0"], "0 0 8", depth
        )

    legs = [limbs(s, x, "UpLeg", "Leg", "Foot", f"{x} 0 0", 1) for s, x in (("Left", 8), ("Right", -8))]
    arms = [limbs(s, x, "Arm", "ForeArm", "Hand", f"{x} -5 3", 3) for s, x in (("Left", 9), ("Right", -9))]
    head = chain(["Neck", "Head"], ["0 2 12", "0 4 8"], "0 0 8", 3)
    spine = (
        "  JOINT Spine\n  {\n    OFFSET 0 0 25\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
        "    JOINT Spine1\n    {\n      OFFSET 0 0 25\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
        + "\n".join([head, *arms])
        + "\n    }\n  }"
    )
    n_joints = 1 + 6 + 2 + 2 + 6
    frame = " ".join(["0 60 0"] + ["0"] * (3 * n_joints))
    return (
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation "
        "Xrotation Yrotation\n"
        + "\n".join([*legs, spine])
        + f"\n}}\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n{frame}\n{frame}\n"
    )


def test_four_legged_rig_with_human_names_is_refused(tmp_path: Path) -> None:
    # Its structure is a humanoid's (legs and a spine at the pelvis, arms and a neck up the spine), but the
    # head is ahead of the pelvis, not above it, while the legs hang down: no upright body to show.
    path = tmp_path / "dog.bvh"
    path.write_text(_dog())
    body = find_humanoid(parse_bvh(path), path)  # the structure alone accepts it
    assert len(body.arms) == 2
    with pytest.raises(
        MalformedInputError, match=r"dog.bvh:2: the body is not upright: .* (8\d|9\d) degrees"
    ):
        read_skeleton(path)


def _unnamed(path: Path, out: Path) -> Path:
    """The file with every ROOT and JOINT renamed j0, j1, ... (same order, so the same joint indices)."""
    count = iter(range(10**6))
    text = re.sub(
        r"(?m)^(\s*(?:ROOT|JOINT)\s+).+?\s*$", lambda m: f"{m.group(1)}j{next(count)}", path.read_text()
    )
    out.write_text(text)
    return out


@pytest.mark.parametrize("name", sorted(p.stem for p in (DATA / "conventions").glob("*.bvh")) + ["real_cmu"])
def test_structure_alone_finds_the_same_joints(tmp_path: Path, name: str) -> None:
    # Names only break ties: without any, every convention's shoulders, elbows, wrists, hips, knees and
    # ankles are the same joints (LAFAN1's bones all lie along x in the rest pose; CMU's clavicles start at
    # the chest joint and are longer than its forearms).
    src = CMU if name == "real_cmu" else DATA / "conventions" / f"{name}.bvh"
    plain = _unnamed(src, tmp_path / "plain.bvh")

    def joints(path: Path) -> set[tuple[int, int, int]]:
        body = find_humanoid(parse_bvh(path), path)
        return {(g.upper, g.middle, g.lower) for g in (*body.arms, *body.legs)}

    assert joints(plain) == joints(src)


def test_elbow_named_where_bone_lengths_mislead(tmp_path: Path) -> None:
    # The CMU clavicles moved off the chest joint (so they no longer start on the trunk): by bone lengths
    # alone the clavicle (3.6) and upper arm (4.9) would be read as upper arm and forearm; LeftForeArm
    # names the elbow.
    text = CMU.read_text()
    for side, x in (("Left", "1.0"), ("Right", "-1.0")):
        text = re.sub(rf"(JOINT {side}Shoulder\s*\{{\s*OFFSET)[^\n]*", rf"\g<1> {x} 0.5 0", text)
    path = tmp_path / "cmu_offset_clavicles.bvh"
    path.write_text(text)
    assert _left_joints(path)[:3] == ("LeftArm", "LeftForeArm", "LeftHand")
    plain = _unnamed(path, tmp_path / "plain.bvh")
    body = find_humanoid(parse_bvh(plain), plain)
    names = re.findall(r"(?m)^\s*(?:ROOT|JOINT)\s+(\S+)", text)
    assert {names[a.middle] for a in body.arms} == {"LeftArm", "RightArm"}  # what the lengths alone say


def test_palm_from_the_knuckle_not_the_metacarpal_base(tmp_path: Path) -> None:
    # Perception Neuron rigs put a joint at each metacarpal's base (LeftInHandMiddle, 3.7 cm from the
    # wrist) before the knuckle (LeftHandMiddle1): the palm is halfway to the knuckle.
    src = DATA / "conventions" / "mixamo.bvh"
    text = src.read_text()
    for side in ("Left", "Right"):
        text = text.replace(f"mixamorig:{side}HandMiddle1", f"mixamorig:{side}InHandMiddle")
        text = text.replace(f"mixamorig:{side}HandMiddle2", f"mixamorig:{side}HandMiddle1")
    path = tmp_path / "neuron_hand.bvh"
    path.write_text(text)
    bvh = parse_bvh(path)
    body = find_humanoid(bvh, path)
    assert {bvh.names[j] for j in body.middle if j is not None} == {
        "mixamorig:LeftHandMiddle1",
        "mixamorig:RightHandMiddle1",
    }
    x, x0 = read_skeleton(path).xyz, read_skeleton(src).xyz
    # the palm moved out by half the metacarpal; the wrists did not move
    np.testing.assert_allclose(x[:, J["WristLeft"]], x0[:, J["WristLeft"]], atol=1e-9)
    assert np.all(_dist(x, "WristLeft", "HandLeft") > _dist(x0, "WristLeft", "HandLeft") + 0.005)


def test_bvh_real_script_smoke(tmp_path: Path, run_script) -> None:
    # The real-file experiment on what is here: the CMU excerpt passes, the dog is refused, the rest of its
    # manifest is reported absent; JSON and figure written.
    data, out = tmp_path / "data", tmp_path / "out"
    data.mkdir()
    (data / "cmu_12_01_walk.bvh").write_bytes(CMU.read_bytes())
    (data / "quadruped_mann_dog.bvh").write_text(_dog())
    proc = run_script("bvh_real", "--data", str(data), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    got = json.loads((out / "bvh_real.json").read_text())
    files = got["files"]
    assert files["cmu_12_01_walk"]["passed"] is True
    assert files["cmu_12_01_walk"]["units"].startswith("scaled")
    assert files["cmu_12_01_walk"]["mapping"]["arms"][0][1].endswith("ForeArm")
    assert (
        files["quadruped_mann_dog"]["loads"] is False
        and "not upright" in files["quadruped_mann_dog"]["error"]
    )
    assert (files["mixamo_freebvh"]["loads"], files["mixamo_freebvh"]["error"]) == (False, "file not present")
    assert got["summary"]["load_unhinted"] == 1 and got["summary"]["quadruped_refused"] is True
    assert (out / "bvh_real.png").stat().st_size > 10_000


def test_seated_and_leaning_bodies_are_upright() -> None:
    # The upright rule on the clip-mean directions: a seated actor leaning back 20 degrees (thighs
    # forward, shins down) and a z-up file are accepted; spine or legs lying flat are not.
    from perception.streams.bvh.reader import _up_rotation

    def up(spine: list[float], legs: list[float]) -> np.ndarray:
        pelvis = np.zeros((1, 3))
        return _up_rotation("x.bvh:2", np.array([spine]), pelvis, -np.array([legs]))

    lean = np.radians(20.0)
    np.testing.assert_allclose(up([-np.sin(lean), np.cos(lean), 0], [0.43, 0.42, 0]), np.eye(3))
    np.testing.assert_allclose(up([0, 0, 0.6], [0, 0.05, 0.8]) @ [0, 0, 1.0], [0, 1.0, 0])  # z up
    for spine, legs in (([0, 0.1, 0.6], [0, 0.8, 0]), ([0, 0.6, 0], [0.8, 0.05, 0])):  # dog; legs flat
        with pytest.raises(MalformedInputError, match=r"x.bvh:2: the body is not upright"):
            up(spine, legs)
