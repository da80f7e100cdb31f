"""BVH reader: hand-written CMU-style (inches) and Mixamo-style (cm) files, FK against scipy, errors, mapping."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from perception import MalformedInputError, body_states, read_skeleton
from perception.streams.bvh import BvhUnitsWarning, forward_kinematics, parse_bvh
from perception.streams.skeleton import JOINT_INDEX as J

DATA = Path(__file__).parent / "data" / "bvh"
CMU = DATA / "cmu_style_inches.bvh"
MIXAMO = DATA / "mixamo_style_cm.bvh"
CONVENTIONS = sorted((DATA / "conventions").glob("*.bvh"))


def _fk_scipy(path: Path) -> dict[str, np.ndarray]:
    """Independent FK: scipy's intrinsic Euler rotations in each joint's channel order, chain by chain."""
    bvh = parse_bvh(path)
    n_f = bvh.motion.shape[0]
    out, rots = {}, {}
    col = 0
    for j, name in enumerate(bvh.names):
        chans = bvh.channels[j]
        vals = bvh.motion[:, col : col + len(chans)]
        col += len(chans)
        rot_ch = [(c[0].upper(), k) for k, c in enumerate(chans) if c.lower().endswith("rotation")]
        seq = "".join(a for a, _ in rot_ch)  # upper case = intrinsic
        r = Rotation.from_euler(seq, vals[:, [k for _, k in rot_ch]], degrees=True)
        pos_ch = [k for k, c in enumerate(chans) if c.lower().endswith("position")]
        t = vals[:, pos_ch] if pos_ch else np.tile(bvh.offsets[j], (n_f, 1))
        if len(pos_ch) == 3:  # position channels in X, Y, Z order whatever the file's order
            t = vals[:, [pos_ch[[c[0].upper() for c in chans if c.lower().endswith("position")].index(a)]
                         for a in "XYZ"]]  # fmt: skip
        p = bvh.parents[j]
        if p < 0:
            out[name], rots[name] = t, r
        else:
            parent = bvh.names[p]
            out[name] = out[parent] + rots[parent].apply(t)
            rots[name] = rots[parent] * r
    return out


@pytest.mark.parametrize("path", [CMU, MIXAMO, *CONVENTIONS], ids=lambda p: p.stem)
def test_forward_kinematics_matches_scipy(path: Path) -> None:
    bvh = parse_bvh(path)
    pos, _ = forward_kinematics(bvh)
    ref = _fk_scipy(path)
    for j, name in enumerate(bvh.names):
        np.testing.assert_allclose(pos[:, j], ref[name], atol=1e-9, err_msg=name)
    if path in CONVENTIONS:
        return
    # frame 0 is the rest pose at (0, 35, 0): the left hand sits 1 + 5 + 11 + 10 = 27 units left of the spine
    # and 35 + 2 + 4 + 4 + 3 = 48 units up (the shoulders branch off Spine1, 3 above it)
    j = bvh.names.index(next(n for n in bvh.names if n.endswith("LeftHand")))
    scale = 2.54 if path == MIXAMO else 1.0
    np.testing.assert_allclose(pos[0, j], np.array([27.0, 48.0, 0.0]) * scale, atol=1e-9)


def test_cmu_inches_map_onto_a_plausible_kinect_skeleton() -> None:
    seq = read_skeleton(CMU)
    assert seq.xyz.shape == (3, 25, 3) and seq.tracked.all()
    np.testing.assert_allclose(np.diff(seq.t), 0.0083333)
    x = seq.xyz[0]  # T-pose facing the sensor
    inch = 0.0254
    # lengths in metres: forearm 10 in, upper arm 11 in, shin 16 in
    assert np.linalg.norm(x[J["WristLeft"]] - x[J["ElbowLeft"]]) == pytest.approx(10 * inch)
    assert np.linalg.norm(x[J["ElbowRight"]] - x[J["ShoulderRight"]]) == pytest.approx(11 * inch)
    assert np.linalg.norm(x[J["AnkleLeft"]] - x[J["KneeLeft"]]) == pytest.approx(16 * inch)
    # camera frame: the person's right at +x, head up, 2.5 m away, sensor 0.8 m above the lowest foot point
    assert x[J["HandRight"], 0] > 0.5 and x[J["HandLeft"], 0] < -0.5
    assert x[J["Head"], 1] > x[J["SpineShoulder"], 1] > x[J["SpineMid"], 1] > x[J["SpineBase"], 1]
    assert x[J["SpineBase"], 2] == pytest.approx(2.5 + 0.0, abs=0.05)
    feet = [J[n] for n in ("FootLeft", "FootRight", "AnkleLeft", "AnkleRight")]
    assert seq.xyz[:, feet, 1].min() == pytest.approx(-0.8, abs=1e-9)  # the lowest foot point of the clip
    # SpineMid halfway along the hips-neck chain (2 + 4 + 4 + 4 = 14 in): 7 in above the hips
    assert x[J["SpineMid"], 1] - x[J["SpineBase"], 1] == pytest.approx(7 * inch)
    # the same file read as centimetres is 2.54 times smaller
    cm = read_skeleton(CMU, bvh={"units": "cm"}).xyz[0]
    assert np.linalg.norm(cm[J["WristLeft"]] - cm[J["ElbowLeft"]]) == pytest.approx(0.10)


def test_mixamo_cm_with_fingers() -> None:
    seq = read_skeleton(MIXAMO)  # detected as centimetres
    x = seq.xyz[0]
    # palm centre halfway between the wrist and the middle finger base (4 in = 10.16 cm out)
    assert np.linalg.norm(x[J["HandLeft"]] - x[J["WristLeft"]]) == pytest.approx(0.0508)
    assert np.linalg.norm(x[J["HandTipLeft"]] - x[J["WristLeft"]]) == pytest.approx(0.2032)
    # the same body as the CMU file, in other units and names: identical Kinect joints where both define them
    cmu = read_skeleton(CMU).xyz
    for name in ("SpineBase", "SpineMid", "ShoulderLeft", "ElbowLeft", "WristLeft", "KneeRight", "Head"):
        np.testing.assert_allclose(seq.xyz[:, J[name]], cmu[:, J[name]], atol=1e-9, err_msg=name)
    states = body_states(seq)
    assert len(states) == 1


def _edit(tmp_path: Path, src: Path, old: str, new: str, count: int = 1) -> Path:
    text = src.read_text()
    assert old in text
    p = tmp_path / src.name
    p.write_text(text.replace(old, new, count))
    return p


def test_malformed_files_name_line_and_channel(tmp_path: Path) -> None:
    lines = CMU.read_text().splitlines()
    frame1 = len(lines) - 1  # 1-based line number of the second frame (the file ends with frame 2)
    vals = lines[frame1 - 1].split()
    vals[24] = "abc"  # channels: Hips 1-6, LowerBack, Spine, Spine1, Neck, Head, LeftShoulder 7-24, LeftArm 25-27
    bad = tmp_path / "bad.bvh"
    bad.write_text("\n".join(lines[: frame1 - 1] + [" ".join(vals)] + lines[frame1:]) + "\n")
    with pytest.raises(MalformedInputError, match=rf"bad.bvh:{frame1}: frame 1, channel 25 \(LeftArm Zrotation\)"):
        read_skeleton(bad)
    short = tmp_path / "short.bvh"
    short.write_text("\n".join(lines[: frame1 - 1] + [" ".join(vals[:30])] + lines[frame1:]) + "\n")
    with pytest.raises(MalformedInputError, match=r"expected 69 channel values, got 30; first missing: channel 31"):
        read_skeleton(short)
    with pytest.raises(MalformedInputError, match=r"ends after 2 of 3 frames"):
        p = tmp_path / "trunc.bvh"
        p.write_text("\n".join(lines[:-1]) + "\n")
        read_skeleton(p)
    p = _edit(tmp_path, CMU, "CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 3 Zrotation Yrotation")
    with pytest.raises(MalformedInputError, match=r":9: CHANNELS: count says 3, 2 names follow"):
        read_skeleton(p)
    p = _edit(tmp_path, CMU, "OFFSET 0 2 0", "OFFSET 0 two 0")
    with pytest.raises(MalformedInputError, match=r":8: OFFSET value 2: not a number: 'two'"):
        read_skeleton(p)
    p = tmp_path / "x.bvh"
    p.write_text("MOTION\n")
    with pytest.raises(MalformedInputError, match=r"x.bvh:1: expected 'HIERARCHY'"):
        read_skeleton(p)


def test_joint_names_are_only_hints(tmp_path: Path) -> None:
    # a renamed elbow is still the elbow: the structure places it
    p = _edit(tmp_path, CMU, "JOINT LeftForeArm", "JOINT LeftLowerThing")
    np.testing.assert_allclose(read_skeleton(p).xyz, read_skeleton(CMU).xyz, atol=1e-12)
    # units that fit no adult: scaled to a nominal adult, with a warning; a factor still overrides
    with pytest.warns(BvhUnitsWarning, match=r"tiny.bvh:2: the units are not m, cm, mm or inches.*pass units="):
        read_skeleton(_scaled(tmp_path, 0.001))
    # (only the OFFSETs were scaled, not the root's position channels: compare the body about its SpineBase)
    rel = lambda x: x - x[:, J["SpineBase"] : J["SpineBase"] + 1]  # noqa: E731
    seq = read_skeleton(_scaled(tmp_path, 0.001), bvh={"units": 25.4})
    np.testing.assert_allclose(rel(seq.xyz), rel(read_skeleton(CMU).xyz), atol=1e-9)


def _scaled(tmp_path: Path, factor: float) -> Path:
    """The CMU fixture with every OFFSET multiplied by ``factor`` (a body far too small for any unit)."""
    out = []
    for line in CMU.read_text().splitlines():
        toks = line.split()
        if toks and toks[0] == "OFFSET":
            line = line[: line.index("OFFSET")] + "OFFSET " + " ".join(f"{float(v) * factor:g}" for v in toks[1:])
        out.append(line)
    p = tmp_path / "tiny.bvh"
    p.write_text("\n".join(out) + "\n")
    return p
