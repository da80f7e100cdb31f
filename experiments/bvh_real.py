r"""Real public BVH files of many rig conventions, read unhinted: does each give an adult Kinect skeleton?

Usage::

    .venv/bin/python experiments/bvh_real.py --data /work/data/bvh_real \\
        [--extract /work/.mirror] --out experiments/results/bvh_real

The files are not in the repository (most licences forbid it, or say nothing). ``MANIFEST`` below names each
one: its public GitHub repository, commit, path and licence. ``--extract DIR`` writes them into ``--data``
from bare clones of those repositories found under ``DIR/<owner>+<name>/repo`` (``git show COMMIT:PATH``);
the three.js file is a transcribed excerpt (its header and first two frames), as noted.

Each file is read with ``read_skeleton(path)`` and no hint. Checks on the 25 Kinect joints, over all frames
(medians): shoulder width 0.25-0.50 m; each arm (upper arm + forearm) 0.40-0.70 m; each leg (hip-knee-ankle)
0.65-1.05 m; the head above the neck base; the head's 95th-percentile height above the lowest foot 1.2-2.0 m;
the hand beyond the wrist along the forearm in >= 95 % of frames; the left hip on the actor's left of the
way the feet point in >= 90 % of frames (left and right as the names or the pose gave them). The unit (or
the warning that there was none) is recorded. The four-legged rig is there to be refused. Writes
``bvh_real.json`` (sources, licences, measured values, pass/fail; no motion data) and ``bvh_real.png``
(one frame of each convention).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from perception import read_skeleton  # noqa: E402
from perception.errors import PerceptionError  # noqa: E402
from perception.io import write_text  # noqa: E402
from perception.streams.bvh import BvhUnitsWarning, find_humanoid, parse_bvh  # noqa: E402
from perception.streams.skeleton import JOINT_INDEX as J  # noqa: E402
from perception.view import KINECT_BONES  # noqa: E402

_CMU = (
    "CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu, NSF EIA-0196217): free to use, not to "
    "resell; repository MIT"
)
_BANDAI = "CC BY-NC 4.0 (c) 2022 Bandai Namco Research Inc.: evaluation only, not redistributed"
_FORTH = "FORTH MocapNET licence (personal, non-commercial research, no redistribution): evaluation only"
_AMMR = "AnyBody Technology licence (AMMR; copies only as GitHub forks): evaluation only"
_X = "Application/MocapExamples/"
_UNSTATED = "repository {}; the data's own licence is not stated: evaluation only"
_R = {
    "pybvh": ("VictorS-67/pybvh", "22a3b51f58e361ee6ac20731a567e0f89dc6aff5"),
    "dme": ("DeepMotionEditing/deep-motion-editing", "74fff8fb35e6378351d03fb14ee22fccae28b0bf"),
    "bvhpy": ("20tab/bvh-python", "b7e00585aef1c9577831ee08aa5e33553b329cc0"),
    "bandai": ("BandaiNamcoResearchInc/Bandai-Namco-Research-Motiondataset",
               "74ead3ba1ae4696404e6086233779f60de8bf9ef"),
    "mocapnet": ("FORTH-ModelBasedTracker/MocapNET", "5e9cb08b96724b69b64845400b5faad7001f2a6d"),
    "pymo": ("omimo/PyMO", "ba24f5f8d8911173f41e2ea1a367fa7955a6da9f"),
    "three": ("mrdoob/three.js", "4bd7c4d6a4805d83a659102601667abac49c0e58"),
    "mann": ("Digital-Humans-23/motion-matching", "ed104bc1d31629b0ec10864c1f4c68ab27b91f41"),
    "ammr": ("AnyBody/ammr", "ef387217a8c69ed97b237d6cd6eec92c77049b9f"),
    "ammr_neuron": ("AnyBody/ammr", "50c516f85e8082f47a3a2e6a24688884fd6c6d57"),
}  # fmt: skip
_B1 = "dataset/Bandai-Namco-Research-Motiondataset-1/data/dataset-1_"
_B2 = "dataset/Bandai-Namco-Research-Motiondataset-2/data/dataset-2_"
# id -> (convention, repository key, path in the repository, licence)
MANIFEST: dict[str, tuple[str, str, str, str]] = {
    "cmu_12_01_walk": ("CMU conversion", "pybvh", "bvh_data/cmu_12_01_walk.bvh", _CMU),
    "cmu_dme_example": ("CMU conversion", "dme", "blender_rendering/example.bvh", "BSD-2 repository; "
                        "motion retargeted to the CMU skeleton: evaluation only"),
    "xia_angry_13_000": ("CMU conversion", "dme", "style_transfer/data/xia_test/angry_13_000.bvh",
                         "Xia et al. 2015 style data retargeted to the CMU skeleton: evaluation only"),
    "xia_neutral_01_000": ("CMU conversion", "dme", "style_transfer/data/xia_test/neutral_01_000.bvh",
                           "Xia et al. 2015 style data retargeted to the CMU skeleton: evaluation only"),
    "xia_old_13_000": ("CMU conversion", "dme", "style_transfer/data/xia_test/old_13_000.bvh",
                       "Xia et al. 2015 style data retargeted to the CMU skeleton: evaluation only"),
    "mixamo_freebvh": ("Mixamo", "bvhpy", "tests/test_freebvh.bvh", _UNSTATED.format("MIT")),
    "bandai_bow_happy": ("Bandai Namco", "bandai", _B1 + "bow_happy_001.bvh", _BANDAI),
    "bandai_guide_sad": ("Bandai Namco", "bandai", _B1 + "guide_sad_001.bvh", _BANDAI),
    "bandai_walkback_active": ("Bandai Namco", "bandai", _B1 + "walk-back_active_001.bvh", _BANDAI),
    "bandai2_raise_both_001": ("Bandai Namco", "bandai", _B2 + "raise-up-both-hands_active_001.bvh", _BANDAI),
    "bandai2_raise_both_100": ("Bandai Namco", "bandai", _B2 + "raise-up-both-hands_active_100.bvh", _BANDAI),
    "collar_mocapbank": ("Collar/Shoulder/Elbow/Wrist", "bvhpy", "tests/test_mocapbank.bvh",
                         _UNSTATED.format("MIT")),
    "xsens_pybvh_test2": ("Xsens MVN", "pybvh", "bvh_data/bvh_test2.bvh", _UNSTATED.format("MIT")),
    "xsens_ammr_s01_trial02": ("Xsens MVN", "ammr", _X + "BVH_Xsens/BVH-files/S01_Trial02.bvh", _AMMR),
    "xsens_ammr_s02_trial01": ("Xsens MVN", "ammr", _X + "BVH_Xsens/BVH-files/S02_Trial01.bvh", _AMMR),
    "xsens_ammr_boxlift_t01": ("Xsens MVN", "ammr", _X + "BVH_BoxLift/BVH-files/S01_T01.bvh", _AMMR),
    "xsens_ammr_boxlift_t03": ("Xsens MVN", "ammr", _X + "BVH_BoxLift/BVH-files/S01_T03.bvh", _AMMR),
    "xsens_ammr_origin_s01": ("Xsens MVN", "ammr", _X + "BVH_Xsens_OptimizeOrigin/BVH-files/S01_Trial01.bvh",
                              _AMMR),
    "neuron_ammr_sit_stand": ("Perception Neuron", "ammr_neuron",
                              _X + "BVH_NeuronMoCap/BVH-files/Sit-Stand3_chr00.bvh", _AMMR),
    "humanik_zup_example": ("MotionBuilder/HumanIK names, z up", "pybvh", "bvh_data/bvh_example.bvh",
                            _UNSTATED.format("MIT")),
    "humanik_zup_test3": ("MotionBuilder/HumanIK names, z up", "pybvh", "bvh_data/bvh_test3.bvh",
                          _UNSTATED.format("MIT")),
    "humanik_zup_standard": ("MotionBuilder/HumanIK names, z up", "pybvh", "bvh_data/standard_skeleton.bvh",
                             _UNSTATED.format("MIT")),
    "makehuman_cmu_05_01": ("MakeHuman (MocapNET)", "mocapnet", "dataset/CMU_Sample_05_01.bvh", _FORTH),
    "makehuman_tpose": ("MakeHuman (MocapNET)", "mocapnet", "dataset/gestures/tpose.bvh", _FORTH),
    "makehuman_waveleft": ("MakeHuman (MocapNET)", "mocapnet", "dataset/gestures/waveleft.bvh", _FORTH),
    "makehuman_one_frame": ("MakeHuman (MocapNET)", "mocapnet", "dataset/headerWithHeadAndOneMotion.bvh",
                            _FORTH),
    "poser_pirouette": ("Poser (hip/abdomen/lshldr/lthigh)", "three", "examples/models/bvh/pirouette.bvh",
                        "repository MIT, the data's own licence not stated: evaluation only; header and "
                        "first 2 of 592 frames transcribed"),
    "no_neck_av_walk": ("Hips/Spine/Head, no neck joint", "pymo",
                        "demos/data/AV_8Walk_Meredith_HVHA_Rep1.bvh", _UNSTATED.format("MIT")),
    "quadruped_mann_dog": ("four-legged (MANN dog), must be refused", "mann",
                           "data/mocap/mann/D1_007_KAN01_001.bvh", "MANN data (Zhang, Starke et al. 2018): "
                           "evaluation only"),
}  # fmt: skip
RANGES = {"shoulder_width": (0.25, 0.50), "arm": (0.40, 0.70), "leg": (0.65, 1.05), "head_height": (1.2, 2.0)}


def _dist(x: np.ndarray, a: str, b: str) -> np.ndarray:
    return np.linalg.norm(x[:, J[a]] - x[:, J[b]], axis=-1)


def measure(path: Path) -> dict[str, Any]:
    """Read one file unhinted and run the checks.

    Args:
        path: The BVH file.

    Returns:
        The measured values, the checks (name -> bool) and ``loads``; or ``loads: False`` and the error.
    """
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            x = read_skeleton(path).xyz
        except PerceptionError as e:
            return {"loads": False, "error": str(e).replace(str(path), path.name)}
    seconds = time.perf_counter() - t0
    unit_warn = [str(w.message) for w in caught if issubclass(w.category, BvhUnitsWarning)]
    bvh = parse_bvh(path)
    body = find_humanoid(bvh, path)
    names = {
        "pelvis": bvh.names[body.pelvis], "chest": bvh.names[body.chest], "neck": bvh.names[body.neck],
        "head": bvh.names[body.head],
        "arms": [[bvh.names[j] for j in (a.upper, a.middle, a.lower)] for a in body.arms],
        "legs": [[bvh.names[j] for j in (g.upper, g.middle, g.lower)] for g in body.legs],
    }  # fmt: skip
    med = lambda v: float(np.median(v))  # noqa: E731
    arms = [
        med(_dist(x, f"Shoulder{s}", f"Elbow{s}") + _dist(x, f"Elbow{s}", f"Wrist{s}"))
        for s in ("Left", "Right")
    ]
    legs = [
        med(_dist(x, f"Hip{s}", f"Knee{s}") + _dist(x, f"Knee{s}", f"Ankle{s}")) for s in ("Left", "Right")
    ]
    feet = np.minimum.reduce([x[:, J[n], 1] for n in ("FootLeft", "FootRight", "AnkleLeft", "AnkleRight")])
    head_h = float(np.percentile(x[:, J["Head"], 1] - feet.min(), 95))
    hand_ok = []
    for s in ("Left", "Right"):
        fore = x[:, J[f"Wrist{s}"]] - x[:, J[f"Elbow{s}"]]
        hand = x[:, J[f"Hand{s}"]] - x[:, J[f"Wrist{s}"]]
        hand_ok.append(float(np.mean(np.einsum("fi,fi->f", fore, hand) > 0)))
    toes = [float(np.mean(x[:, J[f"Foot{s}"], 2] - x[:, J[f"Ankle{s}"], 2])) for s in ("Left", "Right")]
    # left and right against the pose, frame by frame: the actor's left is up x forward (the feet's way)
    fwd = sum(x[:, J[f"Foot{s}"]] - x[:, J[f"Ankle{s}"]] for s in ("Left", "Right"))
    fwd[:, 1] = 0.0
    leftward = np.cross(np.array([0.0, 1.0, 0.0]), fwd)
    hips = x[:, J["HipLeft"]] - x[:, J["HipRight"]]
    sides = float(np.mean(np.einsum("fi,fi->f", hips, leftward) > 0))
    values = {
        "frames": int(x.shape[0]), "seconds": round(seconds, 3),
        "shoulder_width": med(_dist(x, "ShoulderLeft", "ShoulderRight")), "arm": arms, "leg": legs,
        "head_above_neck_base": med(x[:, J["Head"], 1] - x[:, J["SpineShoulder"], 1]), "head_height": head_h,
        "hand_beyond_wrist": hand_ok, "toe_forward_z": toes, "sides_match_feet": sides,
    }  # fmt: skip
    lean = np.linalg.norm((x[:, J["Head"]] - x[:, J["SpineBase"]])[:, [0, 2]], axis=-1)
    upright = int(np.argmin(lean))  # the frame drawn: head most nearly above the pelvis
    inside = lambda v, k: RANGES[k][0] <= v <= RANGES[k][1]  # noqa: E731
    checks = {
        "shoulder_width": inside(values["shoulder_width"], "shoulder_width"),
        "arm": all(inside(v, "arm") for v in arms),
        "leg": all(inside(v, "leg") for v in legs),
        "head_above_neck": values["head_above_neck_base"] > 0,
        "head_height": inside(head_h, "head_height"),
        "hands_at_arm_end": all(v >= 0.95 for v in hand_ok),
        "sides_match_feet": sides >= 0.9,
    }
    return {
        "loads": True, "units": "scaled to a nominal adult (warned)" if unit_warn else "detected",
        "unit_warning": unit_warn[0].replace(str(path), path.name) if unit_warn else None,
        "mapping": names, "values": values, "checks": checks, "passed": all(checks.values()),
        "frame": x[upright].tolist(),
    }  # fmt: skip


def extract(mirror: Path, data: Path) -> None:
    """Write every manifest file that a bare clone under ``mirror`` holds into ``data``."""
    data.mkdir(parents=True, exist_ok=True)
    for fid, (_, key, rel, _) in MANIFEST.items():
        repo, commit = _R[key]
        git = mirror / repo.replace("/", "+") / "repo"
        if not git.is_dir() or (data / f"{fid}.bvh").exists():
            continue
        out = subprocess.run(["git", "--git-dir", str(git), "show", f"{commit}:{rel}"], capture_output=True)
        if out.returncode == 0:
            (data / f"{fid}.bvh").write_bytes(out.stdout)


def plot(results: dict[str, dict[str, Any]], out: Path) -> None:
    """The most upright frame of the first file of each convention, front and side views, as Kinect joints."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    firsts: dict[str, str] = {}
    for fid, r in results.items():
        if r["loads"]:
            firsts.setdefault(r["convention"], fid)
    n = len(firsts)
    fig, axes = plt.subplots(2, n, figsize=(2.3 * n, 6.4), squeeze=False)
    left = {J[k] for k in J if k.endswith("Left")}
    right = {J[k] for k in J if k.endswith("Right")}
    for c, (conv, fid) in enumerate(firsts.items()):
        f = np.asarray(results[fid]["frame"])
        for row, (ax_i, label) in enumerate(((0, "x [m]"), (2, "z [m] (depth)"))):
            ax = axes[row][c]
            for a, b in KINECT_BONES:
                colour = "tab:blue" if {a, b} & left else ("tab:red" if {a, b} & right else "k")
                ax.plot(f[[a, b], ax_i], f[[a, b], 1], "-", color=colour, lw=1.5)
            ax.plot(f[:, ax_i], f[:, 1], "o", color="0.3", ms=2)
            ax.set_aspect("equal")
            ax.set_xlabel(label, fontsize=7)
            ax.tick_params(labelsize=6)
            if c == 0:
                ax.set_ylabel("y [m] (up)", fontsize=7)
            if row == 0:
                ax.set_title(f"{conv}\n{fid}", fontsize=6.5)
    fig.suptitle("Real BVH files read unhinted: the most upright frame as the virtual Kinect sees it (front, "
                 "side; blue = left limbs, red = right)", fontsize=8)  # fmt: skip
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run the checks on every manifest file found in ``--data``; write JSON and PNG to ``--out``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=Path("/work/data/bvh_real"), help="folder of <id>.bvh files")
    ap.add_argument("--extract", type=Path, default=None, help="folder of bare clones to extract from first")
    ap.add_argument("--out", type=Path, default=HERE / "results" / "bvh_real")
    args = ap.parse_args(argv)
    if args.extract is not None:
        extract(args.extract, args.data)
    results: dict[str, dict[str, Any]] = {}
    for fid, (conv, key, rel, licence) in MANIFEST.items():
        path = args.data / f"{fid}.bvh"
        repo, commit = _R[key]
        src = {"convention": conv, "repo": repo, "commit": commit, "path": rel, "licence": licence}
        if not path.is_file():
            results[fid] = {**src, "loads": False, "error": "file not present"}
            continue
        results[fid] = {**src, **measure(path)}
        r = results[fid]
        status = ("PASS" if r["passed"] else "FAIL " + ",".join(k for k, v in r["checks"].items() if not v)) \
            if r["loads"] else "REFUSED " + r["error"][:110]  # fmt: skip
        print(f"{fid:24s} {conv[:34]:34s} {status}")
    args.out.mkdir(parents=True, exist_ok=True)
    plot(results, args.out / "bvh_real.png")
    humanoid = {k: v for k, v in results.items() if not k.startswith("quadruped")}
    summary = {
        "files": len(humanoid), "conventions": len({v["convention"] for v in humanoid.values()}),
        "load_unhinted": sum(v["loads"] for v in humanoid.values()),
        "pass_all_checks": sum(bool(v.get("passed")) for v in humanoid.values()),
        "quadruped_refused": not results["quadruped_mann_dog"]["loads"],
        "ranges": RANGES,
    }  # fmt: skip
    for r in results.values():
        r.pop("frame", None)
    write_text(
        args.out / "bvh_real.json", json.dumps({"summary": summary, "files": results}, indent=1) + "\n"
    )
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
