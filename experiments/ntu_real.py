"""Body states on real NTU RGB+D Kinect V2 recordings, before and after the real-bodies changes.

Usage::

    .venv/bin/python experiments/ntu_real.py --data "/work/data/ntu/dataset sample" \\
        --out experiments/results/ntu_real [--before-commit e6c9c2d]

The NTU sample files are not in the repository (their licence is the NTU RGB+D release agreement); get them
from the public GitHub repository LevelCA/NTU-RGB-D-skeleton-dataset-visualization, folder
``dataset sample/``, and pass that folder as ``--data``.

Per file: the body-state timeline and the share of steps per state with the current code ("after") and,
with ``--before-commit``, with the ``perception`` package of that commit ("before", run in a subprocess
from ``git archive``), side by side. It also measures the two real-recording checks, with definitions that
do not use the gate:

* **visibly still seconds**: every 1 s window (10 steps, sliding by one step) in which both wrists' heavily
  smoothed speed averages below 0.05 m/s. Heavily smoothed: only fully tracked wrist samples (NTU tracking
  state 2; inferred and untracked samples are interpolated over), a 15-frame (0.5 s) running median, a
  Gaussian of 0.25 s, central differences. In each such second the share of immobile steps (E..J) must
  be at least 0.9.
* **hands hanging**: steps in which both (heavily smoothed) wrists are below the (smoothed) SpineMid; of the
  immobile ones at least 0.8 must be normal-height states (F, H, J).

It also reports the gate statistic (``LMAFeatures.motion``) over the still steps, and, for a calibration
rule (threshold = 1.25 x the 95th percentile of ``motion`` over the still steps of the calibration
files), the threshold each file would get by leave-one-file-out and the checks under it.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from perception import body_states, read_skeleton  # noqa: E402
from perception.smoothing import fill_gaps, gaussian_filter, median_filter  # noqa: E402
from perception.states import MOTION_SPEED_MIN, classify  # noqa: E402
from perception.streams.skeleton import JOINT_INDEX as J  # noqa: E402
from perception.thesis import BODY_STATE_TABLE, BODY_STATES, STATE_PERIOD  # noqa: E402

STILL_SPEED = 0.05  # [m/s] visibly still wrists
STILL_MEDIAN = 15  # [frames]
STILL_SIGMA = 0.25  # [s]
IMMOBILE_MIN = 0.9
NORMAL_MIN = 0.8
CAL_QUANTILE = 95.0
CAL_MARGIN = 1.25
# States by their condition in the thesis' table: hands moving (A-D), still (E-J), still at normal height
# (F, H, J).
MOBILE = np.array([i for i, r in enumerate(BODY_STATE_TABLE) if r["motion"] == "mobile"])
IMMOBILE = np.array([i for i, r in enumerate(BODY_STATE_TABLE) if r["motion"] == "still"])
NORMAL = np.array([i for i in IMMOBILE if BODY_STATE_TABLE[i]["height"] == "normal"])

_BEFORE_SCRIPT = r"""
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from perception import read_skeleton, body_states
out = {}
for p in sys.argv[2:]:
    b = body_states(read_skeleton(p))
    out[p] = {"t": b.t.tolist(), "labels": b.labels.tolist(), "dy": np.nan_to_num(b.features.dy, nan=-9).tolist(),
              "motion": np.nan_to_num(b.features.motion, nan=-9).tolist()}
print(json.dumps(out))
"""


def reference_signals(path: Path, step_t: np.ndarray) -> dict[str, np.ndarray]:
    """Gate-independent per-step signals: heavily smoothed wrist speeds and wrist / SpineMid heights."""
    seq = read_skeleton(path, min_tracking_state=2)
    fps = 30.0
    frame = np.rint(seq.t * fps).astype(int)
    n_fr = frame[-1] + 1
    pts = np.full((n_fr, 3, 3), np.nan)  # wrist left, wrist right, SpineMid on the full 30 Hz grid
    pts[frame] = seq.xyz[:, [J["WristLeft"], J["WristRight"], J["SpineMid"]]]
    smooth = gaussian_filter(median_filter(fill_gaps(pts), STILL_MEDIAN), STILL_SIGMA * fps)
    speed = np.linalg.norm(np.gradient(smooth[:, :2], axis=0), axis=-1) * fps  # (F, 2)
    n = step_t.size
    step_speed = np.full((n, 2), np.nan)
    hang = np.zeros(n, dtype=bool)
    for i in range(n):
        a = int(np.rint(step_t[i] * fps))
        sl = slice(max(a, 0), min(a + 3, n_fr))
        if sl.start >= sl.stop:
            continue
        step_speed[i] = speed[sl].mean(axis=0)
        wy = smooth[sl, :2, 1].mean(axis=0)
        hang[i] = bool((wy < smooth[sl, 2, 1].mean()).all())
    return {"wrist_speed": step_speed, "hanging": hang}


def still_seconds(step_speed: np.ndarray) -> list[int]:
    """First steps of the 1 s windows (10 steps) in which both wrists average below STILL_SPEED."""
    spw = int(round(1.0 / STATE_PERIOD))
    out = []
    for i in range(step_speed.shape[0] - spw + 1):
        w = step_speed[i : i + spw]
        if np.isfinite(w).all() and (w.mean(axis=0) < STILL_SPEED).all():
            out.append(i)
    return out


def checks(labels: np.ndarray, seconds: list[int], hanging: np.ndarray) -> dict:
    """The two real-recording checks on one file's labels."""
    spw = int(round(1.0 / STATE_PERIOD))
    per_second = [float(np.isin(labels[i : i + spw], IMMOBILE).mean()) for i in seconds]
    imm = np.isin(labels, IMMOBILE)
    hang_imm = hanging & imm
    return {
        "still_seconds": len(seconds),
        "immobile_share_per_still_second": per_second,
        "still_seconds_meeting_0.9": int(sum(v >= IMMOBILE_MIN for v in per_second)),
        "hanging_steps": int(hanging.sum()),
        "hanging_immobile_steps": int(hang_imm.sum()),
        "hanging_immobile_normal": int((hang_imm & np.isin(labels, NORMAL)).sum()),
    }


def shares(labels: np.ndarray) -> dict[str, float]:
    n = max(labels.size, 1)
    out = {s: float((labels == i).sum() / n) for i, s in enumerate(BODY_STATES)}
    out["invalid"] = float((labels < 0).sum() / n)
    return out


def run_before(commit: str, paths: list[Path]) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        arch = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "perception"], capture_output=True,
                              check=True).stdout  # fmt: skip
        subprocess.run(["tar", "-x", "-C", tmp], input=arch, check=True)
        res = subprocess.run([sys.executable, "-c", _BEFORE_SCRIPT, tmp, *map(str, paths)], capture_output=True,
                             text=True, check=True, cwd=tmp)  # fmt: skip
    return json.loads(res.stdout)


def letters(labels: np.ndarray) -> str:
    return "".join(BODY_STATES[i] if i >= 0 else "-" for i in labels.tolist())


def plot(files: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(files)
    cols = 2 if any("before" in f for f in files) else 1
    fig, axes = plt.subplots(n, cols, figsize=(7 * cols, 1.9 * n), squeeze=False, sharey=True)
    cmap = plt.get_cmap("tab10")
    for r, f in enumerate(files):
        runs = [("after", f["after"])] if cols == 1 else [("before", f.get("before")), ("after", f["after"])]
        for c, (name, res) in enumerate(runs):
            ax = axes[r, c]
            if res is None:
                ax.set_axis_off()
                continue
            t = np.asarray(res["t"])
            lab = np.asarray(res["labels"])
            for i in f["still_second_starts"]:
                ax.axvspan(t[i], t[i] + 1.0, color="0.88", lw=0)
            hang = np.asarray(f["hanging"])
            ax.plot(t[hang] + 0.05, np.full(hang.sum(), -0.8), "k_", ms=6)
            ok = lab >= 0
            ax.scatter(t[ok] + 0.05, lab[ok], c=[cmap(v) for v in lab[ok]], s=14, marker="s")
            ax.set_yticks(range(len(BODY_STATES)), list(BODY_STATES))
            ax.set_ylim(-1.2, len(BODY_STATES) - 0.4)
            ax.axhline(MOBILE.max() + 0.5, color="0.6", lw=0.6, ls=":")  # mobile states below, still above
            sh = res["shares"]
            mob = sum(sh[BODY_STATES[s]] for s in MOBILE)
            normal = sum(sh[BODY_STATES[s]] for s in NORMAL)
            ax.set_title(f"{f['name']} {name}: mobile {mob:.0%}, normal-height {normal:.0%}", fontsize=8)
            ax.tick_params(labelsize=7)
            if r == n - 1:
                ax.set_xlabel("t [s] (grey: visibly still second; bar: hands hanging)", fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, required=True, help="folder with the NTU .skeleton files")
    ap.add_argument("--out", type=Path, default=ROOT / "experiments/results/ntu_real")
    ap.add_argument("--before-commit", default=None, help="git commit whose perception package is 'before'")
    ap.add_argument("--motion-min", type=float, default=MOTION_SPEED_MIN, help="gate [m/s] for 'after'")
    args = ap.parse_args()
    t_start = time.time()
    paths = sorted(args.data.glob("*.skeleton"))
    if not paths:
        print(f"no .skeleton files in {args.data}", file=sys.stderr)
        return 2
    before = run_before(args.before_commit, paths) if args.before_commit else {}
    files = []
    for p in paths:
        seq = read_skeleton(p)
        st = body_states(seq, motion_min=args.motion_min)
        ref = reference_signals(p, st.t)
        secs = still_seconds(ref["wrist_speed"])
        still_steps = np.zeros(len(st), dtype=bool)
        for i in secs:
            still_steps[i : i + int(round(1.0 / STATE_PERIOD))] = True
        rec = {
            "name": p.stem,
            "file": p.name,
            "duration_s": float(seq.t[-1] - seq.t[0] + 1 / 30),
            "frames": len(seq),
            "still_second_starts": secs,
            "hanging": ref["hanging"].tolist(),
            "still_steps": still_steps.tolist(),
            "after": {
                "t": st.t.tolist(),
                "labels": st.labels.tolist(),
                "letters": letters(st.labels),
                "shares": shares(st.labels),
                "checks": checks(st.labels, secs, ref["hanging"]),
                "motion": np.nan_to_num(st.features.motion, nan=-1).tolist(),
                "dy": np.nan_to_num(st.features.dy, nan=-9).tolist(),
            },
            "_features": st.features,
        }
        if str(p) in before:
            b = before[str(p)]
            lab = np.asarray(b["labels"])
            rec["before"] = {"t": b["t"], "labels": b["labels"], "letters": letters(lab), "shares": shares(lab),
                             "checks": checks(lab, secs, ref["hanging"]), "motion": b["motion"], "dy": b["dy"]}  # fmt: skip
        files.append(rec)

    # Gate statistic over the still steps, and leave-one-file-out calibration of the rule.
    still_motion = {f["name"]: np.asarray(f["after"]["motion"])[np.asarray(f["still_steps"])] for f in files}
    pooled = np.concatenate(list(still_motion.values()))
    calib = {"rule": f"threshold = {CAL_MARGIN} x percentile {CAL_QUANTILE} of motion over the still steps",
             "pooled_still_steps": int(pooled.size)}  # fmt: skip
    if pooled.size:
        calib |= {"pooled_percentiles": {q: float(np.percentile(pooled, q)) for q in (50, 90, 95, 100)},
                  "all_files_threshold": float(CAL_MARGIN * np.percentile(pooled, CAL_QUANTILE))}  # fmt: skip
    lofo = {}
    for f in files:
        others = [v for k, v in still_motion.items() if k != f["name"] and v.size]
        if not others:
            continue
        thr = float(CAL_MARGIN * np.percentile(np.concatenate(others), CAL_QUANTILE))
        lab, _ = classify(f["_features"], motion_min=thr)
        secs = f["still_second_starts"]
        lofo[f["name"]] = {"threshold": thr, "checks": checks(lab, secs, np.asarray(f["hanging"]))}
    calib["leave_one_file_out"] = lofo

    def pooled_checks(key: str) -> dict:
        per = [v for f in files if key in f for v in f[key]["checks"]["immobile_share_per_still_second"]]
        hi = sum(f[key]["checks"]["hanging_immobile_steps"] for f in files if key in f)
        hn = sum(f[key]["checks"]["hanging_immobile_normal"] for f in files if key in f)
        return {"still_seconds": len(per), "min_immobile_share": min(per) if per else None,
                "mean_immobile_share": float(np.mean(per)) if per else None,
                "seconds_meeting_0.9": int(sum(v >= IMMOBILE_MIN for v in per)),
                "hanging_immobile_steps": hi, "normal_share_of_hanging_immobile": hn / hi if hi else None}  # fmt: skip

    summary = {"after": pooled_checks("after")}
    if before:
        summary["before"] = pooled_checks("before")
    args.out.mkdir(parents=True, exist_ok=True)
    plot(files, args.out / "ntu_states.png")
    for f in files:
        del f["_features"]
    result = {
        "config": {
            "command": " ".join(sys.argv),
            "data": str(args.data),
            "before_commit": args.before_commit,
            "motion_min": args.motion_min,
            "still_speed": STILL_SPEED,
            "still_median_frames": STILL_MEDIAN,
            "still_sigma_s": STILL_SIGMA,
        },  # fmt: skip
        "summary": summary,
        "calibration": calib,
        "files": files,
        "seconds": time.time() - t_start,
    }
    (args.out / "ntu_real.json").write_text(json.dumps(result, indent=1))
    print(json.dumps({"summary": summary, "calibration": calib}, indent=1))
    for f in files:
        for key in ("before", "after"):
            if key in f:
                print(f"{f['name']} {key:6s} {f[key]['letters']}")
        print(f"{f['name']} still  " + "".join("S" if s else "." for s in f["still_steps"]))
        print(f"{f['name']} hang   " + "".join("h" if s else "." for s in f["hanging"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
