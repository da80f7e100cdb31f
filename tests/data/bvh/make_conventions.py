"""Write the hand-made BVH fixtures of tests/data/bvh/conventions/: one known body in eight rig conventions.

Every file holds the same adult (upper arm 0.29 m, forearm 0.25 m, thigh 0.43 m, shin 0.42 m, shoulders 0.36 m
apart; T-pose facing +z, y up, left at +x) and the same four frames of motion, written with the joint names,
tree shape, units, channel orders and rest-pose habits of one convention. Run from the repository root:
``python tests/data/bvh/make_conventions.py`` (needs scipy).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

OUT = Path(__file__).parent / "conventions"

# Anatomical points of the left side and the midline [m], relative to the pelvis, T-pose.
_L = {
    "hip": (0.09, -0.07, 0.0), "knee": (0.09, -0.50, 0.0), "ankle": (0.09, -0.92, 0.0),
    "toe": (0.09, -0.98, 0.13), "toe_end": (0.09, -0.98, 0.19),
    "collar": (0.02, 0.45, 0.0), "shoulder": (0.18, 0.46, 0.0), "arm_roll": (0.325, 0.46, 0.0),
    "elbow": (0.47, 0.46, 0.0), "fore_roll": (0.595, 0.46, 0.0), "wrist": (0.72, 0.46, 0.0),
    "thumb1": (0.75, 0.45, 0.04), "thumb2": (0.78, 0.44, 0.06), "index1": (0.81, 0.46, 0.025),
    "index2": (0.85, 0.46, 0.025), "middle1": (0.81, 0.46, 0.0), "middle2": (0.855, 0.46, 0.0),
}  # fmt: skip
_MID = {
    "pelvis": (0.0, 0.0, 0.0), "spine_lo": (0.0, 0.03, 0.0), "spine1": (0.0, 0.10, 0.0),
    "spine2": (0.0, 0.22, 0.0), "spine3": (0.0, 0.28, 0.0), "chest": (0.0, 0.34, 0.0), "neck": (0.0, 0.50, 0.0),
    "neck1": (0.0, 0.55, 0.0), "head": (0.0, 0.60, 0.0), "head_top": (0.0, 0.78, 0.0),
}  # fmt: skip
POINTS = {k: np.array(v) for k, v in _MID.items()}
for _k, _v in _L.items():
    POINTS[f"{_k}_l"] = np.array(_v)
    POINTS[f"{_k}_r"] = np.array(_v) * (-1, 1, 1)
PELVIS_HEIGHT = 0.98  # the toes (0.98 m below the pelvis) on the floor in the T-pose


def _rx(d: float) -> np.ndarray:
    return Rotation.from_euler("x", d, degrees=True).as_matrix()


def _ry(d: float) -> np.ndarray:
    return Rotation.from_euler("y", d, degrees=True).as_matrix()


def _rz(d: float) -> np.ndarray:
    return Rotation.from_euler("z", d, degrees=True).as_matrix()


# The motion: per frame, the root position [m] and rotations of the joints at some points (as in a T-pose rig).
FRAMES = [
    ((0.0, PELVIS_HEIGHT, 0.0), {}),
    ((0.1, PELVIS_HEIGHT, 0.2), {"pelvis": _ry(30), "shoulder_l": _rz(-70), "shoulder_r": _rz(70),
                                 "elbow_l": _ry(-30), "elbow_r": _ry(30)}),
    ((0.0, PELVIS_HEIGHT - 0.02, 0.4), {"hip_l": _rx(-20), "hip_r": _rx(20), "knee_l": _rx(15),
                                        "shoulder_l": _rz(-80), "shoulder_r": _rz(80)}),
    ((0.0, PELVIS_HEIGHT, 0.5), {"pelvis": _ry(-15), "shoulder_l": _rz(60), "elbow_l": _rz(40),
                                 "shoulder_r": _rz(-20)}),
]  # fmt: skip


def _frame(d: np.ndarray) -> np.ndarray:
    """A rest frame whose x axis points along ``d`` (LAFAN1-style rigs: every bone along its joint's x)."""
    x = d / np.linalg.norm(d)
    hint = np.array([0.0, 0.0, 1.0]) if abs(x[1]) > 0.9 else np.array([0.0, 1.0, 0.0])
    z = np.cross(x, hint)
    z /= np.linalg.norm(z)
    return np.stack([x, np.cross(z, x), z], axis=1)


def write(
    name: str, joints: list[tuple[str, str, str | None]], *, scale: float, order: str = "ZYX",
    rest: str = "tpose", all_positions: bool = False, ends: dict[str, str] | None = None,
) -> Path:  # fmt: skip
    """Write one convention. ``joints``: (name, point, parent name) in file order; ``scale``: file units per m."""
    index = {j[0]: i for i, j in enumerate(joints)}
    parent = [index[p] if p is not None else -1 for _, _, p in joints]
    pts = [POINTS[pt] for _, pt, _ in joints]
    d = [pts[i] - (pts[parent[i]] if parent[i] >= 0 else 0.0) for i in range(len(joints))]
    children: list[list[int]] = [[] for _ in joints]
    for i, p in enumerate(parent):
        if p >= 0:
            children[p].append(i)
    basis = [np.eye(3) for _ in joints]
    if rest == "xaxis":
        for i in range(len(joints)):
            kids = [c for c in children[i] if np.linalg.norm(d[c]) > 1e-9]
            if kids:
                basis[i] = _frame(d[kids[0]])
            elif parent[i] >= 0:
                basis[i] = basis[parent[i]]
    offsets = [(basis[parent[i]].T if parent[i] >= 0 else np.eye(3)) @ d[i] for i in range(len(joints))]
    ends = ends or {}
    lines = ["HIERARCHY"]
    rot_ch = " ".join(f"{a}rotation" for a in order)

    def channels(i: int) -> str:
        if parent[i] < 0 or all_positions:
            return f"CHANNELS 6 Xposition Yposition Zposition {rot_ch}"
        return f"CHANNELS 3 {rot_ch}"

    dfs: list[int] = []  # file order of the joints (the motion's channel order)

    def emit(i: int, depth: int) -> None:
        dfs.append(i)
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if parent[i] < 0 else 'JOINT'} {joints[i][0]}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET " + " ".join(f"{v * scale:.6f}" for v in offsets[i]))
        lines.append(f"{pad}  {channels(i)}")
        for c in children[i]:
            emit(c, depth + 1)
        if not children[i]:
            tip = POINTS[ends.get(joints[i][0], "")] - pts[i] if joints[i][0] in ends else d[i] * 0.3
            tip_local = basis[i].T @ tip
            lines.append(f"{pad}  End Site")
            lines.append(f"{pad}  {{")
            lines.append(f"{pad}    OFFSET " + " ".join(f"{v * scale:.6f}" for v in tip_local))
            lines.append(f"{pad}  }}")
        lines.append(f"{pad}}}")

    emit(0, 0)
    lines += ["MOTION", f"Frames: {len(FRAMES)}", "Frame Time: 0.033333"]
    point_of = [pt for _, pt, _ in joints]
    for root_pos, rots in FRAMES:
        vals: list[float] = []
        for i in dfs:
            q = rots.get(point_of[i], np.eye(3))
            if parent[i] >= 0 and point_of[i] == point_of[parent[i]]:
                q = np.eye(3)  # a zero-length helper joint at the same point does not rotate twice
            b_p = basis[parent[i]] if parent[i] >= 0 else np.eye(3)
            local = b_p.T @ q @ basis[i]
            eul = Rotation.from_matrix(local).as_euler(order, degrees=True)
            if parent[i] < 0:
                vals += [v * scale for v in root_pos]
            elif all_positions:
                vals += list(offsets[i] * scale)
            vals += list(eul)
        lines.append(" ".join(f"{v:.6f}" for v in vals))
    OUT.mkdir(exist_ok=True)
    path = OUT / f"{name}.bvh"
    path.write_text("\n".join(lines) + "\n")
    return path


def _arm(s: str, names: tuple[str, ...], chest: str, fingers: dict[str, tuple[str, ...]] | None = None,
         rolls: tuple[str, str] | None = None) -> list[tuple[str, str, str | None]]:  # fmt: skip
    """Collar (or ''), shoulder, elbow, wrist names for side ``s``; optional finger chains and roll leaves."""
    collar, shoulder, elbow, wrist = names
    out: list[tuple[str, str, str | None]] = []
    top = chest
    if collar:
        out.append((collar, f"collar_{s}", chest))
        top = collar
    out += [(shoulder, f"shoulder_{s}", top), (elbow, f"elbow_{s}", shoulder), (wrist, f"wrist_{s}", elbow)]
    if rolls:
        out += [(rolls[0], f"arm_roll_{s}", shoulder), (rolls[1], f"fore_roll_{s}", elbow)]
    for finger, chain in (fingers or {}).items():
        prev = wrist
        for k, jn in enumerate(chain):
            out.append((jn, f"{finger}{k + 1}_{s}", prev))
            prev = jn
    return out


def _leg(s: str, names: tuple[str, ...], pelvis: str) -> list[tuple[str, str, str | None]]:
    pts = ("hip", "knee", "ankle", "toe", "toe_end")
    out, prev = [], pelvis
    for jn, pt in zip(names, pts, strict=False):
        out.append((jn, f"{pt}_{s}", prev))
        prev = jn
    return out


def main() -> None:
    side = {"l": "Left", "r": "Right"}
    cmu_unit = 0.0254 / 0.45  # [m] the CMU conversions' length unit (ASF "length 0.45" inches)
    # CMU (cgspeed BVH conversion naming and units)
    j = [("Hips", "pelvis", None)]
    for s in "lr":
        S = side[s]
        j += [(f"{s.upper()}HipJoint", "pelvis", "Hips")]
        j += _leg(s, (f"{S}UpLeg", f"{S}Leg", f"{S}Foot", f"{S}ToeBase"), f"{s.upper()}HipJoint")
    j += [("LowerBack", "spine1", "Hips"), ("Spine", "spine2", "LowerBack"), ("Spine1", "chest", "Spine"),
          ("Neck", "neck", "Spine1"), ("Neck1", "neck1", "Neck"), ("Head", "head", "Neck1")]  # fmt: skip
    for s in "lr":
        S = side[s]
        j += _arm(s, (f"{S}Shoulder", f"{S}Arm", f"{S}ForeArm", f"{S}Hand"), "Spine1",
                  {"index": (f"{S}FingerBase", f"{S}HandIndex1"), "thumb": (f"{s.upper()}Thumb",)})  # fmt: skip
    write("cmu", j, scale=1 / cmu_unit, order="ZYX", ends={"Head": "head_top", "LeftToeBase": "toe_end_l",
                                                          "RightToeBase": "toe_end_r"})  # fmt: skip
    # Mixamo
    p = "mixamorig:"
    j = [(f"{p}Hips", "pelvis", None), (f"{p}Spine", "spine1", f"{p}Hips"), (f"{p}Spine1", "spine2", f"{p}Spine"),
         (f"{p}Spine2", "chest", f"{p}Spine1"), (f"{p}Neck", "neck", f"{p}Spine2"), (f"{p}Head", "head", f"{p}Neck"),
         (f"{p}HeadTop_End", "head_top", f"{p}Head")]  # fmt: skip
    for s in "lr":
        S = side[s]
        fingers = {
            f: tuple(f"{p}{S}Hand{f.title()}{k}" for k in (1, 2)) for f in ("thumb", "index", "middle")
        }
        j += _arm(
            s, (f"{p}{S}Shoulder", f"{p}{S}Arm", f"{p}{S}ForeArm", f"{p}{S}Hand"), f"{p}Spine2", fingers
        )
    for s in "lr":
        S = side[s]
        j += _leg(s, tuple(f"{p}{S}{n}" for n in ("UpLeg", "Leg", "Foot", "ToeBase", "Toe_End")), f"{p}Hips")
    write("mixamo", j, scale=100.0, order="ZXY")
    # Bandai Namco Research Motiondataset naming (hand-made; every joint with position channels)
    j = [("Hips", "pelvis", None), ("Spine", "spine1", "Hips"), ("Chest", "chest", "Spine"),
         ("Neck", "neck", "Chest"), ("Head", "head", "Neck")]  # fmt: skip
    for s in "lr":
        S = s.upper()
        j += _arm(s, (f"Shoulder_{S}", f"UpperArm_{S}", f"LowerArm_{S}", f"Hand_{S}"), "Chest")
    for s in "lr":
        S = s.upper()
        j += _leg(s, (f"UpperLeg_{S}", f"LowerLeg_{S}", f"Foot_{S}", f"Toes_{S}"), "Hips")
    write("bandai", j, scale=100.0, order="ZYX", all_positions=True, ends={"Head": "head_top"})
    # MotionBuilder / HumanIK: a Reference root, Spine..Spine3, Neck1, roll bones as leaves
    j = [("Reference", "pelvis", None), ("Hips", "pelvis", "Reference")]
    for s in "lr":
        S = side[s]
        j += _leg(s, (f"{S}UpLeg", f"{S}Leg", f"{S}Foot", f"{S}ToeBase"), "Hips")
    j += [("Spine", "spine1", "Hips"), ("Spine1", "spine2", "Spine"), ("Spine2", "spine3", "Spine1"),
          ("Spine3", "chest", "Spine2"), ("Neck", "neck", "Spine3"), ("Neck1", "neck1", "Neck"),
          ("Head", "head", "Neck1")]  # fmt: skip
    for s in "lr":
        S = side[s]
        fingers = {f: tuple(f"{S}Hand{f.title()}{k}" for k in (1, 2)) for f in ("thumb", "index", "middle")}
        j += _arm(s, (f"{S}Shoulder", f"{S}Arm", f"{S}ForeArm", f"{S}Hand"), "Spine3", fingers,
                  rolls=(f"{S}ArmRoll", f"{S}ForeArmRoll"))  # fmt: skip
    write("humanik", j, scale=100.0, order="ZXY", ends={"Head": "head_top"})
    # Collar / Shoulder / Elbow / Wrist (older optical pipelines): LeftShoulder is the shoulder joint here
    j = [("Hips", "pelvis", None), ("Ab", "spine1", "Hips"), ("Chest", "chest", "Ab"), ("Neck", "neck", "Chest"),
         ("Head", "head", "Neck")]  # fmt: skip
    for s in "lr":
        S = side[s]
        j += _arm(s, (f"{S}Collar", f"{S}Shoulder", f"{S}Elbow", f"{S}Wrist"), "Chest")
    for s in "lr":
        S = side[s]
        j += _leg(s, (f"{S}Hip", f"{S}Knee", f"{S}Ankle", f"{S}Toe"), "Hips")
    write("collar_shoulder_elbow_wrist", j, scale=100.0, order="ZXY", ends={"Head": "head_top"})
    # 3ds Max Biped: thighs hang from the spine, clavicles from the neck; inches
    j = [
        ("Bip01", "pelvis", None),
        ("Bip01 Pelvis", "pelvis", "Bip01"),
        ("Bip01 Spine", "spine_lo", "Bip01 Pelvis"),
    ]
    for s in "lr":
        S = s.upper()
        j += _leg(
            s, (f"Bip01 {S} Thigh", f"Bip01 {S} Calf", f"Bip01 {S} Foot", f"Bip01 {S} Toe0"), "Bip01 Spine"
        )
    j += [("Bip01 Spine1", "spine2", "Bip01 Spine"), ("Bip01 Spine2", "chest", "Bip01 Spine1"),
          ("Bip01 Neck", "neck", "Bip01 Spine2")]  # fmt: skip
    for s in "lr":
        S = s.upper()
        j += _arm(s, (f"Bip01 {S} Clavicle", f"Bip01 {S} UpperArm", f"Bip01 {S} Forearm", f"Bip01 {S} Hand"),
                  "Bip01 Neck", {"thumb": (f"Bip01 {S} Finger0", f"Bip01 {S} Finger01"),
                                 "middle": (f"Bip01 {S} Finger2", f"Bip01 {S} Finger21")})  # fmt: skip
    j += [("Bip01 Head", "head", "Bip01 Neck")]
    write("biped_3dsmax", j, scale=1 / 0.0254, order="ZXY", ends={"Bip01 Head": "head_top"})
    # LAFAN1 (hand-made): every bone along its parent joint's x axis, the pose made by the rotations; cm
    j = [("Hips", "pelvis", None)]
    for s in "lr":
        S = side[s]
        j += _leg(s, (f"{S}UpLeg", f"{S}Leg", f"{S}Foot", f"{S}Toe"), "Hips")
    j += [("Spine", "spine1", "Hips"), ("Spine1", "spine2", "Spine"), ("Spine2", "chest", "Spine1"),
          ("Neck", "neck", "Spine2"), ("Head", "head", "Neck")]  # fmt: skip
    for s in "lr":
        S = side[s]
        j += _arm(s, (f"{S}Shoulder", f"{S}Arm", f"{S}ForeArm", f"{S}Hand"), "Spine2")
    write("lafan1", j, scale=100.0, order="ZYX", rest="xaxis", ends={"Head": "head_top"})
    # Rokoko Studio naming: Thigh/Shin, Spine1..Spine4, numbered fingers; metres
    j = [("Hips", "pelvis", None)]
    for s in "lr":
        S = side[s]
        j += _leg(s, (f"{S}Thigh", f"{S}Shin", f"{S}Foot", f"{S}Toe", f"{S}ToeEnd"), "Hips")
    j += [("Spine1", "spine1", "Hips"), ("Spine2", "spine2", "Spine1"), ("Spine3", "spine3", "Spine2"),
          ("Spine4", "chest", "Spine3"), ("Neck", "neck", "Spine4"), ("Head", "head", "Neck")]  # fmt: skip
    for s in "lr":
        S = side[s]
        fingers = {"thumb": (f"{S}Finger1Metacarpal", f"{S}Finger1Proximal"),
                   "index": (f"{S}Finger2Metacarpal", f"{S}Finger2Proximal")}  # fmt: skip
        j += _arm(s, (f"{S}Shoulder", f"{S}Arm", f"{S}ForeArm", f"{S}Hand"), "Spine4", fingers)
    write("rokoko", j, scale=1.0, order="YXZ", ends={"Head": "head_top"})
    # No side in any name (sides from the pose); millimetres
    names = iter(f"j{k}" for k in range(100))
    j = [(next(names), "pelvis", None)]
    root = j[0][0]
    for s in "lr":
        j += _leg(s, tuple(next(names) for _ in range(4)), root)
    spine = [(next(names), pt, None) for pt in ("spine1", "chest", "neck", "head")]
    prev = root
    for n, pt, _ in spine:
        j.append((n, pt, prev))
        prev = n
    chest = spine[1][0]
    for s in "lr":
        j += _arm(s, tuple(next(names) for _ in range(4)), chest)
    write("no_side_names", j, scale=1000.0, order="XYZ", ends={spine[-1][0]: "head_top"})


if __name__ == "__main__":
    main()
