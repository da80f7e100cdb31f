"""BVH mapped by structure: one known body in nine rig conventions, other units, and hierarchies with no body.

The fixtures (tests/data/bvh/conventions/, written by make_conventions.py) all hold the same adult: upper arm
0.29 m, forearm 0.25 m, thigh 0.43 m, shin 0.42 m, shoulders 0.36 m apart, hips 0.18 m apart.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from perception import MalformedInputError, PerceptionError, body_states, read_skeleton
from perception.streams.bvh import BvhUnitsWarning, parse_bvh
from perception.streams.bvh.structure import name_side
from perception.streams.skeleton import JOINT_INDEX as J

DATA = Path(__file__).parent / "data" / "bvh" / "conventions"
# convention file -> (joint names that must become ShoulderLeft, ElbowLeft, WristLeft, HipLeft, KneeLeft)
CONVENTIONS = {
    "cmu": ("LeftArm", "LeftForeArm", "LeftHand", "LeftUpLeg", "LeftLeg"),
    "mixamo": ("mixamorig:LeftArm", "mixamorig:LeftForeArm", "mixamorig:LeftHand", "mixamorig:LeftUpLeg",
               "mixamorig:LeftLeg"),
    "bandai": ("UpperArm_L", "LowerArm_L", "Hand_L", "UpperLeg_L", "LowerLeg_L"),
    "humanik": ("LeftArm", "LeftForeArm", "LeftHand", "LeftUpLeg", "LeftLeg"),
    "collar_shoulder_elbow_wrist": ("LeftShoulder", "LeftElbow", "LeftWrist", "LeftHip", "LeftKnee"),
    "biped_3dsmax": ("Bip01 L UpperArm", "Bip01 L Forearm", "Bip01 L Hand", "Bip01 L Thigh", "Bip01 L Calf"),
    "lafan1": ("LeftArm", "LeftForeArm", "LeftHand", "LeftUpLeg", "LeftLeg"),
    "rokoko": ("LeftArm", "LeftForeArm", "LeftHand", "LeftThigh", "LeftShin"),
    "no_side_names": None,
}  # fmt: skip
CORE = ("ShoulderLeft", "ElbowLeft", "WristLeft", "ShoulderRight", "ElbowRight", "WristRight", "HipLeft",
        "KneeLeft", "AnkleLeft", "HipRight", "KneeRight", "AnkleRight")  # fmt: skip


def _read(path: Path, **kw: object) -> tuple[np.ndarray, list[warnings.WarningMessage]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        xyz = read_skeleton(path, bvh=kw or None).xyz
    return xyz, list(caught)


def _dist(x: np.ndarray, a: str, b: str) -> np.ndarray:
    return np.linalg.norm(x[:, J[a]] - x[:, J[b]], axis=-1)


def test_every_convention_is_there() -> None:
    assert sorted(p.stem for p in DATA.glob("*.bvh")) == sorted(CONVENTIONS)


@pytest.mark.parametrize("name", list(CONVENTIONS))
def test_convention_gives_an_adult_kinect_skeleton(name: str) -> None:
    x, caught = _read(DATA / f"{name}.bvh")
    # only the CMU conversion's unit (inches / 0.45) is none of m, cm, mm, inch
    assert [w.category for w in caught] == ([BvhUnitsWarning] if name == "cmu" else [])
    # the known body, in every frame (rotations keep bone lengths)
    np.testing.assert_allclose(_dist(x, "ShoulderLeft", "ShoulderRight"), 0.36, atol=1e-4)
    np.testing.assert_allclose(_dist(x, "HipLeft", "HipRight"), 0.18, atol=1e-4)
    for side in ("Left", "Right"):
        np.testing.assert_allclose(_dist(x, f"Shoulder{side}", f"Elbow{side}"), 0.29, atol=1e-4)
        np.testing.assert_allclose(_dist(x, f"Elbow{side}", f"Wrist{side}"), 0.25, atol=1e-4)
        np.testing.assert_allclose(_dist(x, f"Hip{side}", f"Knee{side}"), 0.43, atol=1e-4)
        np.testing.assert_allclose(_dist(x, f"Knee{side}", f"Ankle{side}"), 0.42, atol=1e-4)
        arm = _dist(x, f"Shoulder{side}", f"Elbow{side}") + _dist(x, f"Elbow{side}", f"Wrist{side}")
        leg = _dist(x, f"Hip{side}", f"Knee{side}") + _dist(x, f"Knee{side}", f"Ankle{side}")
        assert ((0.45 <= arm) & (arm <= 0.75)).all() and ((0.7 <= leg) & (leg <= 1.05)).all()
        # the hand lies beyond the wrist along the forearm, within a hand's length
        fore = x[:, J[f"Wrist{side}"]] - x[:, J[f"Elbow{side}"]]
        hand = x[:, J[f"Hand{side}"]] - x[:, J[f"Wrist{side}"]]
        cos = (fore * hand).sum(-1) / np.linalg.norm(fore, axis=-1) / np.linalg.norm(hand, axis=-1)
        assert (cos > 0.95).all() and (np.linalg.norm(hand, axis=-1) < 0.15).all()
    assert (x[:, J["Head"], 1] > x[:, J["Neck"], 1]).all()
    assert (x[:, J["Neck"], 1] > x[:, J["SpineShoulder"], 1]).all()
    assert (x[:, J["SpineShoulder"], 1] > x[:, J["SpineMid"], 1]).all()
    # frame 0 is a T-pose facing the sensor (within the clip's mean facing): the person's left hand on the
    # sensor's right (-x), 1.44 m from the other
    assert x[0, J["WristLeft"], 0] < x[0, J["SpineBase"], 0] - 0.7 < x[0, J["WristRight"], 0] - 1.4
    assert _dist(x, "WristLeft", "WristRight")[0] == pytest.approx(1.44, abs=1e-4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BvhUnitsWarning)
        assert len(body_states(read_skeleton(DATA / f"{name}.bvh"))) >= 1


def test_conventions_agree_joint_for_joint() -> None:
    ref, _ = _read(DATA / "mixamo.bvh")
    idx = [J[n] for n in CORE]
    for name in CONVENTIONS:
        x, _ = _read(DATA / f"{name}.bvh")
        np.testing.assert_allclose(x[:, idx], ref[:, idx], atol=1e-4, err_msg=name)


@pytest.mark.parametrize("name", [n for n, v in CONVENTIONS.items() if v is not None])
def test_structure_picks_the_named_joints(name: str) -> None:
    """The joints the structure picks are the ones the convention means (by name, checked here only)."""
    from perception.streams.bvh import find_humanoid

    bvh = parse_bvh(DATA / f"{name}.bvh")
    body = find_humanoid(bvh, name)
    arm = next(a for a in body.arms if a.side > 0)
    leg = next(g for g in body.legs if g.side > 0)
    got = tuple(bvh.names[j] for j in (arm.upper, arm.middle, arm.lower, leg.upper, leg.middle))
    assert got == CONVENTIONS[name]


def _rescaled(tmp_path: Path, src: Path, factor: float, name: str) -> Path:
    """``src`` with every length (OFFSETs, End Sites and position channels) multiplied by ``factor``."""
    bvh = parse_bvh(src)
    pos_cols = [
        k for k, c in enumerate(c for ch in bvh.channels for c in ch) if c.lower().endswith("position")
    ]
    out, motion = [], False
    for line in src.read_text().splitlines():
        toks = line.split()
        if toks and toks[0] == "OFFSET":
            line = (
                line[: line.index("OFFSET")]
                + "OFFSET "
                + " ".join(f"{float(v) * factor:.9g}" for v in toks[1:])
            )
        elif motion and toks and re.fullmatch(r"[-+0-9.eE]+", toks[0]):
            vals = [float(v) for v in toks]
            for k in pos_cols:
                vals[k] *= factor
            line = " ".join(f"{v:.9g}" for v in vals)
        motion = motion or line.startswith("Frame Time")
        out.append(line)
    p = tmp_path / name
    p.write_text("\n".join(out) + "\n")
    return p


# mixamo.bvh is in cm: times 0.1 it is in decimetres; times 0.0037 it is a body scaled by 0.37 in metres
@pytest.mark.parametrize(
    ("times", "to_m", "label"), [(0.1, 0.1, "decimetres"), (0.0037, 1 / 0.37, "0.37 scale")]
)
def test_a_unit_that_is_none_of_m_cm_mm_inch_loads_with_a_warning(
    tmp_path: Path, times: float, to_m: float, label: str
) -> None:
    p = _rescaled(tmp_path, DATA / "mixamo.bvh", times, "odd_units.bvh")
    x, caught = _read(p)
    assert len(caught) == 1 and caught[0].category is BvhUnitsWarning, label
    msg = str(caught[0].message)
    assert msg.startswith(f"{p}:2: the units are not m, cm, mm or inches") and "nominal 1.7 m adult" in msg
    # the fixture's body is the nominal one (its hips-to-head plus leg path is 1.45 m), so nothing changes
    ref, _ = _read(DATA / "mixamo.bvh")
    np.testing.assert_allclose(x, ref, atol=1e-6)
    # an explicit factor or unit is used as given, without a warning
    x2, caught = _read(p, units=to_m)
    assert not caught
    np.testing.assert_allclose(x2, ref, atol=1e-6)


def test_height_override_scales_the_body(tmp_path: Path) -> None:
    x, caught = _read(DATA / "cmu.bvh", height=1.87)
    assert not caught  # no guess made
    np.testing.assert_allclose(_dist(x, "ShoulderLeft", "ShoulderRight"), 0.36 * 1.87 / 1.70, atol=1e-4)
    np.testing.assert_allclose(_dist(x, "HipLeft", "KneeLeft"), 0.43 * 1.87 / 1.70, atol=1e-4)
    x_cm, _ = _read(DATA / "mixamo.bvh", units="cm")
    x_m, _ = _read(DATA / "mixamo.bvh", units="m")  # a 145 m giant, as asked
    np.testing.assert_allclose(_dist(x_m, "HipLeft", "KneeLeft"), 100 * _dist(x_cm, "HipLeft", "KneeLeft"))
    for bad, match in (({"units": "cm", "height": 1.8}, "not both"), ({"height": 9.0}, "height must be in"),
                       ({"units": "furlong"}, "units must be"), ({"units": -2.0}, "positive")):  # fmt: skip
        with pytest.raises(PerceptionError, match=match):
            read_skeleton(DATA / "mixamo.bvh", bvh=bad)


def test_names_tell_sides_in_every_style() -> None:
    for left in ("LeftArm", "mixamorig:LeftArm", "UpperArm_L", "Bip01 L UpperArm", "lShldr", "L_Elbow",
                 "LHipJoint", "leftshoulder", "Character1_LeftHand"):  # fmt: skip
        assert name_side(left) == 1, left
        assert name_side(left.replace("Left", "Right").replace("left", "right").replace("L", "R")
                         .replace("lS", "rS")) == -1, left  # fmt: skip
    for neither in ("Hips", "Spine1", "Head", "Bip01 Neck", "LowerBack", "Chest"):
        assert name_side(neither) == 0, neither


def test_sides_from_the_pose_whichever_way_the_actor_faces(tmp_path: Path) -> None:
    """No side in any name: turned by 180 degrees (root Y rotation, channel 5), the body is the same about its
    pelvis; a reader that took +z as the front would swap left and right."""
    src = DATA / "no_side_names.bvh"
    lines = src.read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("Frame Time:")) + 1
    for i in range(start, len(lines)):
        vals = lines[i].split()
        vals[4] = f"{float(vals[4]) + 180.0:.6f}"
        lines[i] = " ".join(vals)
    turned = tmp_path / "turned.bvh"
    turned.write_text("\n".join(lines) + "\n")
    x, _ = _read(src)
    y, _ = _read(turned)
    base = J["SpineBase"]
    np.testing.assert_allclose(y - y[:, base : base + 1], x - x[:, base : base + 1], atol=1e-6)
    assert (y[0, J["WristLeft"], 0] < y[0, J["WristRight"], 0] - 1.0) and (x[0, J["WristLeft"], 0] < -0.5)


def test_a_very_wide_tree_is_searched_quickly(tmp_path: Path) -> None:
    """4,000 children of the root (all leaves): refused as no humanoid; the search looks at a bounded number."""
    kids = "".join(_joint(f"leaf{k}", "1 0 0") for k in range(4000))
    p = tmp_path / "wide.bvh"
    p.write_text(_hierarchy(_joint("root", "0 0 0", kids, root=True), 6 + 4000))
    with pytest.raises(MalformedInputError, match=r"wide.bvh:2: no humanoid skeleton found.*4001 joints"):
        read_skeleton(p)


def _hierarchy(body: str, n_ch: int = 0) -> str:
    return f"HIERARCHY\n{body}MOTION\nFrames: 1\nFrame Time: 0.01\n" + " ".join(["0"] * n_ch) + "\n"


def _joint(name: str, off: str, inner: str = "", root: bool = False) -> str:
    ch = (
        "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
        if root
        else "CHANNELS 1 Xrotation"
    )
    end = "" if inner else "End Site\n{\nOFFSET 0 1 0\n}\n"
    return f"{'ROOT' if root else 'JOINT'} {name}\n{{\nOFFSET {off}\n{ch}\n{inner}{end}}}\n"


def test_no_humanoid_is_a_clear_error(tmp_path: Path) -> None:
    # two legs and a spine, but no arms
    leg = lambda s, x: _joint(
        f"{s}Hip", f"{x} -1 0", _joint(f"{s}Knee", "0 -40 0", _joint(f"{s}Ankle", "0 -40 0"))
    )  # noqa: E731
    spine = _joint("Spine", "0 10 0", _joint("Chest", "0 20 0", _joint("Head", "0 20 0")))
    p = tmp_path / "legs.bvh"
    p.write_text(_hierarchy(_joint("Hips", "0 0 0", leg("L", 9) + leg("R", -9) + spine, root=True), 6 + 8))
    with pytest.raises(MalformedInputError, match=r"legs.bvh:2: no humanoid skeleton found: no two arms and a neck "
                       r"branching from one joint up the spine from 'Hips' \(the chest\); the file has 10 joints "
                       r"under 'Hips'.*branching at 'Hips' \(3 children\)"):  # fmt: skip
        read_skeleton(p)
    # a plain chain: nothing branches
    chain = ""
    for k in range(30, 0, -1):
        chain = _joint(f"bone{k}", "0 1 0", chain)
    p = tmp_path / "chain.bvh"
    p.write_text(_hierarchy(_joint("root", "0 0 0", chain, root=True), 6 + 30))
    with pytest.raises(MalformedInputError, match=r"chain.bvh:2: no humanoid skeleton found: no two legs and a spine "
                       r"branching from one joint \(the pelvis\); the file has 31 joints under 'root', the longest "
                       r"chain 31 joints, branching at no joint"):  # fmt: skip
        read_skeleton(p)
