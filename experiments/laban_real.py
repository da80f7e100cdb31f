r"""Out-of-sample check of the moving gate on real Kinect V2 captures (Microsoft LabanotationSuite).

Usage::

    .venv/bin/python experiments/laban_real.py --data /work/data/laban \\
        [--ntu "/work/data/ntu/dataset sample"] --out experiments/results/laban_real [--truth-only]

The captures are not in the repository (one is, as a test fixture): get them from the public GitHub repository
microsoft/LabanotationSuite (MIT licence), files ``GestureAuthoringTools/LabanEditor/data_input/Ges0*.csv``
and ``GestureAuthoringTools/KinectReader/Data/joints.csv``, and pass their folder as ``--data``. They are in
the Kinect V2 body data CSV format (:mod:`perception.streams.kinect_csv`). Nothing is fitted on them: the
hand-motion estimate and the gate are the shipped ones (``perception.states.MOTION_SPEED_MIN``, calibrated on
the NTU samples), the dy reference is SpineMid.

Ground truth (fixed before the gate was run on these files, and independent of it):

* **reference signal**: each wrist's *heavily smoothed* speed, as in ``experiments/ntu_real.py``: only fully
  tracked samples (tracking state 2; inferred ones are interpolated over), linearly resampled from the
  recorded timestamps onto a 30 Hz grid starting at the first 100 ms step, a 15-frame (0.5 s) running median,
  a Gaussian of 0.25 s, central differences; per 100 ms step the mean over its three grid frames;
* **still second**: a 1 s window (10 steps, sliding by one step) in which both wrists' reference speed
  averages below 0.05 m/s (the definition ``ntu_real.py`` uses, unchanged);
* **moving second**: a 1 s window in which at least one wrist's reference speed averages at least 0.25 m/s
  (the hand travels at least 25 cm in that second: a visible gesture); windows between the two are not scored.
  The scores are also given for moving levels of 0.15 and 0.40 m/s.
* **still-wrist second** (a secondary, larger sample of real jitter): a 1 s window in which *one* wrist's
  reference speed averages below 0.05 m/s (the other may move). The gate averages both wrists, so these are
  not scored as states; the shipped gate statistic is measured on the still wrist alone by giving both
  wrist (and hand) tracks that wrist's samples.

A still second *reads still* if at least 90 % of its steps are immobile states (E..J), a moving second
*reads mobile* if at least 90 % of its steps are mobile states (A..D) (both also as mean shares, and the
moving ones also at a majority, 50 %).

Added after the first run of the gate on these files (diagnostics, not part of the fixed truth; labelled so in
the results): a sweep of the gate value (how the readings change, and what these files alone would need);
step-level truth (a step still / moving by its own reference speed, also "guarded" by its 0.5 s neighbours);
and a data-quality filter keeping only windows in which both wrists are fully tracked in at least 80 % of
the frames (the end of ``joints.csv`` has the right wrist inferred throughout, so its stillness there is
not observed by the state-2 reference). The tracking-state sensitivity (``min_tracking_state=2`` for the
gate's input) is reported as well.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from perception import SkeletonSequence, body_states, lma_features, read_skeleton  # noqa: E402
from perception.io import write_text  # noqa: E402
from perception.lma import step_grid  # noqa: E402
from perception.smoothing import gaussian_filter, median_filter  # noqa: E402
from perception.states import MOTION_SPEED_MIN, RAISED_DY_MIN, classify  # noqa: E402
from perception.streams.skeleton import JOINT_INDEX as J  # noqa: E402
from perception.thesis import BODY_STATES, STATE_PERIOD  # noqa: E402
from seamless_sim.scripting import fail, markdown_table, run_config, write_results  # noqa: E402

FPS = 30.0  # [Hz] grid of the reference signal
STILL_SPEED = 0.05  # [m/s] both wrists below: visibly still (as in ntu_real.py)
MOVE_SPEED = 0.25  # [m/s] one wrist at or above: visibly moving
MOVE_LEVELS = (0.15, 0.25, 0.40)  # [m/s] moving levels reported
STILL_MEDIAN = 15  # [frames]
STILL_SIGMA = 0.25  # [s]
SHARE_MIN = 0.9  # share of a second's steps that must agree
STEPS_PER_SECOND = int(round(1.0 / STATE_PERIOD))  # 10
IMMOBILE = np.arange(4, 10)  # E..J
NORMAL = np.array([5, 7, 9])  # F, H, J
NORMAL_MIN = 0.8  # the real-recording check: share of immobile hanging steps that must be normal-height
CAL_QUANTILE, CAL_MARGIN = 95.0, 1.25  # the rule the shipped gate came from (ntu_real.py)
COVERAGE_MIN = 0.8  # post-hoc: share of a window's frames in which each wrist must be fully tracked
SWEEP = np.round(np.arange(0.02, 0.601, 0.01), 3)  # [m/s] gate values scanned (analysis only, not a fit)
LABAN_FILES = (
    "Ges01_wavehand.csv",
    "Ges02_balancinghands.csv",
    "Ges03_drawlines.csv",
    "Ges04_comehere.csv",
    "Ges05_demopoint.csv",
    "Ges06_chickenwing.csv",
    "joints.csv",
)


def reference_signals(path: Path) -> dict[str, np.ndarray]:
    """Gate-independent signals of one file: heavily smoothed wrist speeds per frame and per 100 ms step.

    Returns:
        ``grid_t`` (F,) [s], ``frame_speed`` (F, 2) [m/s] (left, right wrist), ``step_t`` (N,) [s] step
        starts, ``wrist_speed`` (N, 2) [m/s], ``hanging`` (N,) bool: both wrists below SpineMid.
    """
    seq = read_skeleton(path, min_tracking_state=2)
    t0, n_steps = step_grid(seq.t)
    n_fr = int(np.floor((seq.t[-1] - t0) * FPS + 1e-6)) + 1
    grid = t0 + np.arange(n_fr) / FPS
    cols = [J["WristLeft"], J["WristRight"], J["SpineMid"]]
    pts = np.full((n_fr, 3, 3), np.nan)
    for a, j in enumerate(cols):
        ok = seq.tracked[:, j]
        if ok.sum() >= 2:
            for c in range(3):
                pts[:, a, c] = np.interp(grid, seq.t[ok], seq.xyz[ok, j, c])
    smooth = gaussian_filter(median_filter(pts, STILL_MEDIAN), STILL_SIGMA * FPS)
    speed = np.linalg.norm(np.gradient(smooth[:, :2], axis=0), axis=-1) * FPS  # (F, 2)
    step_t = t0 + np.arange(n_steps) * STATE_PERIOD
    step_speed = np.full((n_steps, 2), np.nan)
    hang = np.zeros(n_steps, dtype=bool)
    per = int(round(STATE_PERIOD * FPS))
    for i in range(n_steps):
        sl = slice(i * per, min(i * per + per, n_fr))
        if sl.start >= sl.stop:
            continue
        step_speed[i] = speed[sl].mean(axis=0)
        wy = smooth[sl, :2, 1].mean(axis=0)
        hang[i] = bool((wy < smooth[sl, 2, 1].mean()).all())
    return {
        "grid_t": grid,
        "frame_speed": speed,
        "step_t": step_t,
        "wrist_speed": step_speed,
        "hanging": hang,
    }


def truth_windows(step_speed: np.ndarray, move_speed: float = MOVE_SPEED) -> tuple[list[int], list[int]]:
    """First steps of the still and of the moving 1 s windows (10 steps, sliding by one step)."""
    still, moving = [], []
    for i in range(step_speed.shape[0] - STEPS_PER_SECOND + 1):
        w = step_speed[i : i + STEPS_PER_SECOND]
        if not np.isfinite(w).all():
            continue
        m = w.mean(axis=0)
        if (m < STILL_SPEED).all():
            still.append(i)
        elif (m >= move_speed).any():
            moving.append(i)
    return still, moving


def still_wrist_windows(step_speed: np.ndarray) -> dict[str, list[int]]:
    """Per wrist (``left``, ``right``): first steps of the 1 s windows where it averages below STILL_SPEED."""
    out: dict[str, list[int]] = {"left": [], "right": []}
    for i in range(step_speed.shape[0] - STEPS_PER_SECOND + 1):
        m = step_speed[i : i + STEPS_PER_SECOND].mean(axis=0)
        for w, side in enumerate(("left", "right")):
            if np.isfinite(m[w]) and m[w] < STILL_SPEED:
                out[side].append(i)
    return out


def _mask(starts: list[int], n: int) -> np.ndarray:
    m = np.zeros(n, dtype=bool)
    for i in starts:
        m[i : i + STEPS_PER_SECOND] = True
    return m


def _shade_truth(ax: object, f: dict, alpha: float) -> None:
    """Shade a file's still (blue) and moving (orange) truth steps."""
    st_t = f["_ref"]["step_t"]
    for m, color in ((f["_still_mask"], "tab:blue"), (f["_move_mask"], "tab:orange")):
        for i in np.flatnonzero(m):
            ax.axvspan(st_t[i], st_t[i] + STATE_PERIOD, color=color, alpha=alpha, lw=0)


def plot_truth(files: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(files)
    fig, axes = plt.subplots(n, 1, figsize=(9, 1.7 * n), squeeze=False)
    for r, f in enumerate(files):
        ax = axes[r, 0]
        ref = f["_ref"]
        _shade_truth(ax, f, alpha=0.18)
        ax.plot(ref["grid_t"], ref["frame_speed"][:, 0], color="tab:green", lw=1, label="left wrist")
        ax.plot(ref["grid_t"], ref["frame_speed"][:, 1], color="tab:purple", lw=1, label="right wrist")
        ax.axhline(STILL_SPEED, color="tab:blue", lw=0.6, ls=":")
        ax.axhline(MOVE_SPEED, color="tab:orange", lw=0.6, ls=":")
        ax.set_ylabel("m/s", fontsize=7)
        ax.set_title(
            f"{f['name']}: truth (blue still, orange moving), heavily smoothed wrist speed", fontsize=8
        )
        ax.tick_params(labelsize=7)
        if r == 0:
            ax.legend(fontsize=6, loc="upper right")
    axes[-1, 0].set_xlabel("t [s]", fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def analyse_truth(path: Path, dataset: str) -> dict:
    ref = reference_signals(path)
    n = ref["step_t"].size
    still, moving = truth_windows(ref["wrist_speed"])
    seq = read_skeleton(path)
    seq2 = read_skeleton(path, min_tracking_state=2)
    still_wrist = still_wrist_windows(ref["wrist_speed"])
    t0 = float(ref["step_t"][0]) if n else 0.0
    wr = seq2.tracked[:, [J["WristLeft"], J["WristRight"]]]

    def coverage(starts: list[int], cols: tuple[int, ...] = (0, 1)) -> list[float]:
        out = []
        for i in starts:
            sel = (seq2.t >= t0 + i * STATE_PERIOD - 1e-9) & (
                seq2.t < t0 + (i + STEPS_PER_SECOND) * STATE_PERIOD - 1e-9
            )
            out.append(float(wr[sel][:, list(cols)].mean(axis=0).min()) if sel.any() else 0.0)
        return out

    return {
        "name": path.stem,
        "dataset": dataset,
        "file": path.name,
        "frames": len(seq),
        "duration_s": float(seq.duration),
        "steps": int(n),
        "still_second_starts": still,
        "moving_second_starts": moving,
        "still_second_coverage": coverage(still),
        "moving_second_coverage": coverage(moving),
        "still_wrist_second_starts": still_wrist,
        "still_wrist_second_coverage": {
            s: coverage(still_wrist[s], (w,)) for w, s in enumerate(("left", "right"))
        },
        "moving_second_starts_by_level": {
            str(v): truth_windows(ref["wrist_speed"], v)[1] for v in MOVE_LEVELS
        },
        "wrist_speed": np.round(ref["wrist_speed"], 5).tolist(),
        "hanging": ref["hanging"].tolist(),
        "_ref": ref,
        "_still_mask": _mask(still, n),
        "_move_mask": _mask(moving, n),
        "_seq": seq,
        "_path": path,
    }


def letters(labels: np.ndarray) -> str:
    return "".join(BODY_STATES[i] if i >= 0 else "-" for i in labels.tolist())


def _shares(labels: np.ndarray, starts: list[int], states: np.ndarray) -> list[float]:
    return [float(np.isin(labels[i : i + STEPS_PER_SECOND], states).mean()) for i in starts]


def score(labels: np.ndarray, f: dict) -> dict:
    """The truth windows' readings under one labelling."""
    still = _shares(labels, f["still_second_starts"], IMMOBILE)
    out = {
        "still_seconds": len(still),
        "still_read_still": int(sum(v >= SHARE_MIN for v in still)),
        "still_immobile_share": still,
        "moving": {},
    }
    # Post-hoc data-quality filter: only windows in which both wrists are fully tracked in >= COVERAGE_MIN of
    # the frames (the truth interpolates over inferred samples, so elsewhere it is partly unobserved).
    cov_s = np.asarray(f["still_second_coverage"]) >= COVERAGE_MIN
    cov_m = np.asarray(f["moving_second_coverage"]) >= COVERAGE_MIN
    mob = np.asarray(_shares(labels, f["moving_second_starts"], np.arange(4)))
    out["covered"] = {
        "still_seconds": int(cov_s.sum()),
        "still_read_still": int((np.asarray(still) >= SHARE_MIN)[cov_s].sum()) if still else 0,
        "moving_seconds": int(cov_m.sum()),
        "moving_read_mobile_0.9": int((mob >= SHARE_MIN)[cov_m].sum()) if mob.size else 0,
        "moving_read_mobile_0.5": int((mob >= 0.5)[cov_m].sum()) if mob.size else 0,
    }
    for lvl, starts in f["moving_second_starts_by_level"].items():
        mob = _shares(labels, starts, np.arange(4))
        out["moving"][lvl] = {
            "seconds": len(mob),
            "read_mobile_0.9": int(sum(v >= SHARE_MIN for v in mob)),
            "read_mobile_0.5": int(sum(v >= 0.5 for v in mob)),
            "mean_mobile_share": float(np.mean(mob)) if mob else None,
        }
    hang = np.asarray(f["hanging"])
    imm = np.isin(labels, IMMOBILE)
    out["hanging_steps"] = int(hang.sum())
    out["hanging_immobile_steps"] = int((hang & imm).sum())
    out["hanging_immobile_normal"] = int((hang & imm & np.isin(labels, NORMAL)).sum())
    return out


def single_wrist_motion(seq: SkeletonSequence, side: str) -> np.ndarray:
    """Shipped gate statistic (``LMAFeatures.motion``) of one wrist alone: all wrist, hand tracks copy it."""
    src = "Left" if side == "left" else "Right"
    xyz = np.array(seq.xyz)
    tr = np.array(seq.tracked)
    for part in ("Wrist", "Hand"):
        for dst in ("Left", "Right"):
            xyz[:, J[part + dst]] = seq.xyz[:, J[part + src]]
            tr[:, J[part + dst]] = seq.tracked[:, J[part + src]]
    return np.asarray(lma_features(SkeletonSequence(seq.t, xyz, tr)).motion)


def analyse_gate(f: dict, min_tracking_state: int = 1) -> dict:
    seq = f["_seq"] if min_tracking_state == 1 else read_skeleton(f["_path"], min_tracking_state=2)
    st = body_states(seq)  # shipped defaults: SpineMid, MOTION_SPEED_MIN
    if st.t.size != f["steps"] or not np.allclose(st.t, f["_ref"]["step_t"]):
        raise RuntimeError(f"{f['name']}: step grids of truth and gate differ")
    motion = np.asarray(st.features.motion)
    dy = np.asarray(st.features.dy)
    still_m, move_m = f["_still_mask"], f["_move_mask"]
    cov = np.asarray(f["still_second_coverage"]) >= COVERAGE_MIN
    covered_still = _mask([i for i, c in zip(f["still_second_starts"], cov, strict=True) if c], f["steps"])
    fin = np.isfinite(dy)
    res = {
        "labels": st.labels.tolist(),
        "letters": letters(st.labels),
        "mobile_share": float(np.isin(st.labels, np.arange(4)).mean()),
        "invalid_share": float((st.labels < 0).mean()),
        "motion": np.round(np.nan_to_num(motion, nan=-1.0), 5).tolist(),
        "dy": np.round(np.nan_to_num(dy, nan=-9.0), 5).tolist(),
        "dy_range": [float(dy[fin].min()), float(dy[fin].max())] if fin.any() else None,
        "raised_share": float((dy[fin] >= RAISED_DY_MIN).mean()) if fin.any() else None,
        "motion_still_steps": motion[still_m & np.isfinite(motion)].tolist(),
        "motion_still_steps_covered": motion[covered_still & np.isfinite(motion)].tolist(),
        "motion_still_steps_not_covered": motion[still_m & ~covered_still & np.isfinite(motion)].tolist(),
        "motion_moving_steps": motion[move_m & np.isfinite(motion)].tolist(),
        "checks": score(st.labels, f),
        "post_hoc_step_level": step_level(st.labels, f),
        "_features": st.features,
    }
    if min_tracking_state == 1:
        sw = {}
        for side in ("left", "right"):
            m = single_wrist_motion(seq, side)
            mask = _mask(f["still_wrist_second_starts"][side], f["steps"]) & np.isfinite(m)
            per = [float((m[i : i + STEPS_PER_SECOND] < MOTION_SPEED_MIN).mean())
                   for i in f["still_wrist_second_starts"][side]]  # fmt: skip
            cov = np.asarray(f["still_wrist_second_coverage"][side]) >= COVERAGE_MIN
            sw[side] = {
                "seconds_covered": int(cov.sum()),
                "seconds_covered_below_gate_0.9": int((np.asarray(per) >= SHARE_MIN)[cov].sum())
                if per
                else 0,
                "steps": int(mask.sum()),
                "motion": m[mask].tolist(),
                "seconds": len(per),
                "seconds_below_gate_0.9": int(sum(v >= SHARE_MIN for v in per)),
            }
        res["still_wrist"] = sw
    return res


def step_level(labels: np.ndarray, f: dict) -> dict:
    """Post-hoc diagnostic (defined after the first gate run): step-level truth instead of 1 s windows.

    A step is still if both wrists' reference speed in it is below STILL_SPEED, moving if one wrist's is at
    least MOVE_SPEED; "guarded" also requires the same of every step within 0.5 s (so that a window edge or a
    pause does not decide it).
    """
    v = np.asarray(f["wrist_speed"], dtype=np.float64)
    fin = np.isfinite(v).all(axis=1)
    still = fin & (v < STILL_SPEED).all(axis=1)
    moving = fin & (v >= MOVE_SPEED).any(axis=1)
    h = STEPS_PER_SECOND // 2
    out = {}
    for name, m in (("still", still), ("moving", moving)):
        guard = np.array([m[max(i - h, 0) : i + h + 1].all() for i in range(m.size)], dtype=bool)
        for tag, mm in ((name, m), (name + "_guarded", guard)):
            want = IMMOBILE if name == "still" else np.arange(4)
            out[tag] = {"steps": int(mm.sum()), "agree": int(np.isin(labels[mm], want).sum())}
    return out


def _pct(x: list[float] | np.ndarray) -> dict | None:
    x = np.asarray(x, dtype=np.float64)
    if not x.size:
        return None
    return {"n": int(x.size), **{f"p{q}": float(np.percentile(x, q)) for q in (5, 50, 90, 95, 100)}}


def pooled(files: list[dict], key: str = "gate") -> dict:
    """Pooled readings and gate statistics over ``files``."""
    still = [v for f in files for v in f[key]["checks"]["still_immobile_share"]]
    out: dict = {
        "files": [f["name"] for f in files],
        "still_seconds": len(still),
        "still_read_still": int(sum(v >= SHARE_MIN for v in still)),
        "still_min_immobile_share": min(still) if still else None,
        "still_mean_immobile_share": float(np.mean(still)) if still else None,
        "moving": {},
    }
    for lvl in map(str, MOVE_LEVELS):
        ms = [f[key]["checks"]["moving"][lvl] for f in files]
        n = sum(m["seconds"] for m in ms)
        out["moving"][lvl] = {
            "seconds": n,
            "read_mobile_0.9": sum(m["read_mobile_0.9"] for m in ms),
            "read_mobile_0.5": sum(m["read_mobile_0.5"] for m in ms),
            "mean_mobile_share": (sum(m["mean_mobile_share"] * m["seconds"] for m in ms if m["seconds"]) / n)
            if n else None,
        }  # fmt: skip
    out["covered"] = {
        k: sum(f[key]["checks"]["covered"][k] for f in files) for k in files[0][key]["checks"]["covered"]
    }
    hi = sum(f[key]["checks"]["hanging_immobile_steps"] for f in files)
    hn = sum(f[key]["checks"]["hanging_immobile_normal"] for f in files)
    out["hanging_immobile_steps"] = hi
    out["normal_share_of_hanging_immobile"] = hn / hi if hi else None
    out["motion_still_steps"] = _pct([v for f in files for v in f[key]["motion_still_steps"]])
    for k in ("covered", "not_covered"):
        out[f"motion_still_steps_{k}"] = _pct([v for f in files for v in f[key][f"motion_still_steps_{k}"]])
    out["motion_moving_steps"] = _pct([v for f in files for v in f[key]["motion_moving_steps"]])
    out["post_hoc_step_level"] = {
        k: {c: sum(f[key]["post_hoc_step_level"][k][c] for f in files) for c in ("steps", "agree")}
        for k in files[0][key]["post_hoc_step_level"]
    }
    dys = [f[key]["dy_range"] for f in files if f[key]["dy_range"]]
    out["dy_range"] = [min(d[0] for d in dys), max(d[1] for d in dys)] if dys else None
    if key == "gate":
        sw = [v for f in files for side in ("left", "right") for v in f[key]["still_wrist"][side]["motion"]]
        out["still_wrist_motion"] = _pct(sw)
        out["still_wrist_seconds"] = sum(
            f[key]["still_wrist"][s]["seconds"] for f in files for s in ("left", "right")
        )
        for k in ("seconds_covered", "seconds_covered_below_gate_0.9"):
            out[f"still_wrist_{k}"] = sum(
                f[key]["still_wrist"][s][k] for f in files for s in ("left", "right")
            )
        out["still_wrist_seconds_below_gate_0.9"] = sum(
            f[key]["still_wrist"][s]["seconds_below_gate_0.9"] for f in files for s in ("left", "right")
        )
    return out


def sweep(files: list[dict]) -> dict:
    """Readings of the truth windows for each gate value in SWEEP (an analysis of the margin, not a fit)."""
    rows = []
    for thr in SWEEP:
        still = mob9 = mob5 = n_still = n_mob = 0
        for f in files:
            lab, _ = classify(f["gate"]["_features"], motion_min=float(thr))
            sc = score(lab, f)
            n_still += sc["still_seconds"]
            still += sc["still_read_still"]
            m = sc["moving"][str(MOVE_SPEED)]
            n_mob += m["seconds"]
            mob9 += m["read_mobile_0.9"]
            mob5 += m["read_mobile_0.5"]
        rows.append(
            {
                "gate": float(thr),
                "still_seconds": n_still,
                "still_read_still": still,
                "moving_seconds": n_mob,
                "moving_read_mobile_0.9": mob9,
                "moving_read_mobile_0.5": mob5,
            }
        )
    return {"moving_level": MOVE_SPEED, "rows": rows}


def lofo(files: list[dict]) -> dict:
    """Post-hoc: the calibration rule leave-one-file-out over all files.

    Each file with still seconds is read with the threshold the rule gives on the other files' still steps.
    """
    out = {}
    for f in files:
        if not f["still_second_starts"]:
            continue
        others = [v for o in files if o is not f for v in o["gate"]["motion_still_steps"]]
        if not others:
            continue
        thr = float(CAL_MARGIN * np.percentile(others, CAL_QUANTILE))
        lab, _ = classify(f["gate"]["_features"], motion_min=thr)
        sc = score(lab, f)
        mv = sc["moving"][str(MOVE_SPEED)]
        out[f["name"]] = {
            "threshold": thr,
            "still_seconds": sc["still_seconds"],
            "still_read_still": sc["still_read_still"],
            "still_immobile_share": sc["still_immobile_share"],
            "moving_seconds": mv["seconds"],
            "moving_read_mobile_0.5": mv["read_mobile_0.5"],
        }
    return out


def needs(files: list[dict], sw: dict) -> dict:
    """The gate these files alone would need: the calibration rule on their still steps; the sweep's range."""
    still = np.asarray([v for f in files for v in f["gate"]["motion_still_steps"]])
    out: dict = {"rule": f"{CAL_MARGIN} x percentile {CAL_QUANTILE} of motion over the still steps"}
    out["rule_threshold"] = float(CAL_MARGIN * np.percentile(still, CAL_QUANTILE)) if still.size else None
    sw_motion = np.asarray(
        [v for f in files for s in ("left", "right") for v in f["gate"]["still_wrist"][s]["motion"]]
    )
    out["rule_threshold_still_wrist"] = (float(CAL_MARGIN * np.percentile(sw_motion, CAL_QUANTILE))
                                         if sw_motion.size else None)  # fmt: skip
    rows = sw["rows"]
    ok_still = [r["gate"] for r in rows if r["still_seconds"] and r["still_read_still"] == r["still_seconds"]]
    ok_mob = [
        r["gate"]
        for r in rows
        if r["moving_seconds"] and r["moving_read_mobile_0.9"] >= 0.9 * r["moving_seconds"]
    ]
    ok_maj = [
        r["gate"]
        for r in rows
        if r["moving_seconds"] and r["moving_read_mobile_0.5"] >= 0.9 * r["moving_seconds"]
    ]
    out["lowest_gate_all_still_read_still"] = min(ok_still) if ok_still else None
    out["highest_gate_90pct_moving_majority_mobile"] = max(ok_maj) if ok_maj else None
    out["highest_gate_90pct_moving_read_mobile"] = max(ok_mob) if ok_mob else None
    return out


def _frac(k: int, n: int) -> str:
    return f"{k}/{n} ({k / n:.0%})" if n else "-"


def _maxes(sm: dict) -> str:
    c, n = sm["motion_still_steps_covered"], sm["motion_still_steps_not_covered"]
    return f"{c['p100'] if c else float('nan'):.3f} / {n['p100'] if n else float('nan'):.3f}"


def tables(files: list[dict], summary: dict, summary2: dict, need: dict, command: str, lofo: dict) -> str:
    """The results as markdown tables (per file, pooled, sensitivity, what the files alone would need)."""
    lvl = str(MOVE_SPEED)
    head = [
        "file",
        "dataset",
        "s",
        "still s read still",
        "moving s read mobile >=90%",
        ">=50%",
        "mean mobile share",
        "steps mobile",
        "dy range [m]",
        "hanging immobile normal",
    ]
    rows = []
    for f in files:
        g, c = f["gate"], f["gate"]["checks"]
        mv = c["moving"][lvl]
        dy = g["dy_range"]
        rows.append(
            [
                f["name"],
                f["dataset"],
                f"{f['duration_s']:.1f}",
                _frac(c["still_read_still"], c["still_seconds"]),
                _frac(mv["read_mobile_0.9"], mv["seconds"]),
                _frac(mv["read_mobile_0.5"], mv["seconds"]),
                f"{mv['mean_mobile_share']:.2f}" if mv["seconds"] else "-",
                f"{g['mobile_share']:.2f}",
                f"{dy[0]:.3f}..{dy[1]:.3f}" if dy else "-",
                _frac(c["hanging_immobile_normal"], c["hanging_immobile_steps"]),
            ]
        )
    text = f"# laban_real results\n\n`{command}`\n\n"
    text += f"Shipped gate {MOTION_SPEED_MIN} m/s, moving level {lvl} m/s.\n\n"
    text += markdown_table(head, rows) + "\n## Pooled\n\n"
    head2 = [
        "group",
        "tracking",
        "still s read still",
        "moving s >=90%",
        ">=50%",
        "mean mobile share",
        "covered still",
        "covered moving >=90%",
        ">=50%",
        "still-step motion p50/p95/max [m/s]",
        "max still-step motion, windows with both wrists state-2 / not [m/s]",
        "hanging normal",
        "dy range [m]",
    ]
    rows = []
    for name in summary:
        for tag, sm in (("state>=1 (shipped)", summary[name]), ("state 2 only", summary2[name])):
            mv, cv, ms = sm["moving"][lvl], sm["covered"], sm["motion_still_steps"]
            rows.append(
                [
                    name,
                    tag,
                    _frac(sm["still_read_still"], sm["still_seconds"]),
                    _frac(mv["read_mobile_0.9"], mv["seconds"]),
                    _frac(mv["read_mobile_0.5"], mv["seconds"]),
                    f"{mv['mean_mobile_share']:.2f}",
                    _frac(cv["still_read_still"], cv["still_seconds"]),
                    _frac(cv["moving_read_mobile_0.9"], cv["moving_seconds"]),
                    _frac(cv["moving_read_mobile_0.5"], cv["moving_seconds"]),
                    f"{ms['p50']:.3f}/{ms['p95']:.3f}/{ms['p100']:.3f}" if ms else "-",
                    _maxes(sm),
                    f"{sm['normal_share_of_hanging_immobile']:.2f}"
                    if sm["normal_share_of_hanging_immobile"] is not None
                    else "-",
                    f"{sm['dy_range'][0]:.3f}..{sm['dy_range'][1]:.3f}",
                ]
            )
    text += markdown_table(head2, rows) + "\n## Moving level sensitivity (shipped input)\n\n"
    rows = [
        [
            name,
            v,
            _frac(summary[name]["moving"][v]["read_mobile_0.9"], summary[name]["moving"][v]["seconds"]),
            _frac(summary[name]["moving"][v]["read_mobile_0.5"], summary[name]["moving"][v]["seconds"]),
        ]
        for name in summary
        for v in map(str, MOVE_LEVELS)
    ]
    text += markdown_table(["group", "moving level [m/s]", ">=90% mobile", ">=50% mobile"], rows)
    text += "\n## Still-wrist seconds and step-level diagnostics (shipped input)\n\n"
    rows = []
    for name, sm in summary.items():
        sw = sm["still_wrist_motion"]
        ph = sm["post_hoc_step_level"]
        rows.append(
            [
                name,
                _frac(sm["still_wrist_seconds_below_gate_0.9"], sm["still_wrist_seconds"]),
                _frac(sm["still_wrist_seconds_covered_below_gate_0.9"], sm["still_wrist_seconds_covered"]),
                f"{sw['p50']:.3f}/{sw['p95']:.3f}/{sw['p100']:.3f}" if sw else "-",
                *(
                    _frac(ph[k]["agree"], ph[k]["steps"])
                    for k in ("still", "still_guarded", "moving", "moving_guarded")
                ),
            ]
        )
    text += markdown_table(
        [
            "group",
            "still-wrist s below gate (>=90% of steps)",
            "of them with the wrist state-2 in >=80% of frames",
            "still-wrist motion p50/p95/max",
            "still steps immobile",
            "guarded",
            "moving steps mobile",
            "guarded",
        ],
        rows,
    )
    text += "\n## The gate these files alone would need (not applied)\n\n"
    rows = [
        [
            name,
            f"{n['rule_threshold']:.3f}" if n["rule_threshold"] is not None else "-",
            n["lowest_gate_all_still_read_still"],
            n["highest_gate_90pct_moving_majority_mobile"],
            n["highest_gate_90pct_moving_read_mobile"],
        ]
        for name, n in need.items()
    ]
    text += markdown_table(
        [
            "group",
            "rule 1.25 x p95 still motion",
            "lowest gate: all still s read still",
            "highest gate: >=90% moving s mobile by majority",
            "highest gate: >=90% moving s mobile in >=90% steps",
        ],
        rows,
    )
    if lofo:
        text += "\n## Post-hoc: the calibration rule leave-one-file-out over all files\n\n"
        rows = [
            [
                name,
                f"{v['threshold']:.3f}",
                _frac(v["still_read_still"], v["still_seconds"]),
                " ".join(f"{x:.1f}" for x in v["still_immobile_share"]),
                _frac(v["moving_read_mobile_0.5"], v["moving_seconds"]),
            ]
            for name, v in lofo.items()
        ]
        text += markdown_table(
            [
                "held-out file",
                "rule threshold from the others [m/s]",
                "still s read still",
                "immobile shares",
                "moving s mobile by majority",
            ],
            rows,
        )
    return text


def plot_gate(files: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(files)
    fig, axes = plt.subplots(n, 1, figsize=(9, 1.9 * n), squeeze=False)
    for r, f in enumerate(files):
        ax = axes[r, 0]
        ref = f["_ref"]
        st_t = ref["step_t"]
        _shade_truth(ax, f, alpha=0.15)
        ax.plot(ref["grid_t"], ref["frame_speed"].mean(axis=1), color="0.5", lw=0.8,
                label="truth signal (mean of the smoothed wrists)")  # fmt: skip
        g = f["gate"]
        motion = np.where(np.asarray(g["motion"]) < 0, np.nan, g["motion"])
        ax.step(st_t, motion, where="post", color="k", lw=1.1, label="gate statistic (motion)")
        ax.axhline(MOTION_SPEED_MIN, color="tab:red", lw=0.9, ls="--", label=f"gate {MOTION_SPEED_MIN} m/s")
        lab = np.asarray(g["labels"])
        top = max(1.0, float(np.nanmax(ref["frame_speed"].mean(axis=1))) * 1.05)
        mob = np.isin(lab, np.arange(4))
        ax.scatter(st_t[mob] + 0.05, np.full(mob.sum(), top * 0.97), marker="|", color="tab:red", s=30)
        ax.scatter(st_t[~mob & (lab >= 0)] + 0.05, np.full((~mob & (lab >= 0)).sum(), top * 0.97), marker="|",
                   color="tab:blue", s=30)  # fmt: skip
        c = g["checks"]
        mv = c["moving"][str(MOVE_SPEED)]
        ax.set_ylim(0, top)
        ax.set_title(f"{f['name']}: still s read still {c['still_read_still']}/{c['still_seconds']}, "
                     f"moving s read mobile (>=90% of steps) {mv['read_mobile_0.9']}/{mv['seconds']}, "
                     f"(>=50%) {mv['read_mobile_0.5']}/{mv['seconds']}; steps mobile {g['mobile_share']:.0%}",
                     fontsize=7)  # fmt: skip
        ax.set_ylabel("m/s", fontsize=7)
        ax.tick_params(labelsize=7)
        if r == 0:
            ax.legend(fontsize=6, loc="upper left", ncol=3)
    axes[-1, 0].set_xlabel("t [s]  (shading: truth, blue still / orange moving; ticks on top: read mobile "
                           "red, immobile blue)", fontsize=7)  # fmt: skip
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_sweep(sweeps: dict[str, dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9.5, 3.6))
    styles = {"laban": "-", "ntu": "--", "all": ":"}
    for name, sw in sweeps.items():
        rows = sw["rows"]
        g = [r["gate"] for r in rows]
        if rows[0]["still_seconds"]:
            n_still = rows[0]["still_seconds"]
            ax.plot(g, [r["still_read_still"] / n_still for r in rows], styles[name], color="tab:blue",
                    label=f"{name}: still s read still ({n_still})")  # fmt: skip
        if rows[0]["moving_seconds"]:
            n_mov = rows[0]["moving_seconds"]
            ax.plot(
                g,
                [r["moving_read_mobile_0.9"] / n_mov for r in rows],
                styles[name],
                color="tab:orange",
                label=f"{name}: moving s, >=90% of steps mobile ({n_mov})",
            )
            ax.plot(
                g,
                [r["moving_read_mobile_0.5"] / n_mov for r in rows],
                styles[name],
                color="tab:red",
                label=f"{name}: moving s, >=50% of steps mobile ({n_mov})",
            )
    ax.axvline(MOTION_SPEED_MIN, color="tab:red", lw=0.9, ls="--")
    ax.set_xlabel("gate on motion [m/s] (shipped: red line)")
    ax.set_ylabel("fraction of truth seconds")
    ax.legend(fontsize=6.5, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--data", type=Path, required=True, help="folder with the LabanotationSuite .csv captures"
    )
    ap.add_argument("--ntu", type=Path, default=None, help="folder with the NTU .skeleton samples (optional)")
    ap.add_argument("--out", type=Path, default=ROOT / "experiments/results/laban_real")
    ap.add_argument("--truth-only", action="store_true", help="only the ground truth (no gate), and its plot")
    args = ap.parse_args(argv)
    t_start = time.time()
    try:
        paths = [args.data / n for n in LABAN_FILES if (args.data / n).exists()]
        if not paths:
            raise FileNotFoundError(f"none of {', '.join(LABAN_FILES)} in {args.data}")
        files = [analyse_truth(p, "laban") for p in paths]
        if args.ntu is not None:
            ntu = sorted(args.ntu.glob("*.skeleton"))
            if not ntu:
                raise FileNotFoundError(f"no .skeleton files in {args.ntu}")
            files += [analyse_truth(p, "ntu") for p in ntu]
    except Exception as exc:  # one-line error
        return fail("laban_real.py", exc)
    args.out.mkdir(parents=True, exist_ok=True)
    plot_truth([f for f in files if f["dataset"] == "laban"], args.out / "laban_truth.png")
    doc = {
        "config": run_config("laban_real.py", args, argv, extra={
            "still_speed": STILL_SPEED, "move_speed": MOVE_SPEED, "move_levels": MOVE_LEVELS,
            "still_median_frames": STILL_MEDIAN, "still_sigma_s": STILL_SIGMA, "share_min": SHARE_MIN}),
        "files": [{k: v for k, v in f.items() if not k.startswith("_")} for f in files],
        "seconds": time.time() - t_start,
    }  # fmt: skip
    if args.truth_only:
        write_results(args.out / "laban_truth.json", doc)
        for f in files:
            print(f"{f['dataset']:5s} {f['name']:24s} {f['frames']:4d} frames {f['duration_s']:5.2f} s  "
                  f"still windows {len(f['still_second_starts']):3d}  moving windows "
                  f"{len(f['moving_second_starts']):3d}  still-wrist windows "
                  f"{sum(map(len, f['still_wrist_second_starts'].values())):3d}")  # fmt: skip
        return 0
    try:
        for f in files:
            f["gate"] = analyse_gate(f)
            f["gate_state2"] = analyse_gate(f, min_tracking_state=2)
    except Exception as exc:  # one-line error
        return fail("laban_real.py", exc)
    groups = {"laban": [f for f in files if f["dataset"] == "laban"]}
    if args.ntu is not None:
        groups["ntu"] = [f for f in files if f["dataset"] == "ntu"]
        groups["all"] = files
    sweeps = {k: sweep(v) for k, v in groups.items()}
    summary = {k: pooled(v) for k, v in groups.items()}
    summary_state2 = {k: pooled(v, "gate_state2") for k, v in groups.items()}
    need = {k: needs(v, sweeps[k]) for k, v in groups.items()}
    lofo_all = lofo(files)
    plot_gate(groups["laban"], args.out / "laban_gate.png")
    plot_sweep(sweeps, args.out / "laban_sweep.png")
    for f in files:
        for key in ("gate", "gate_state2"):
            f[key] = {k: v for k, v in f[key].items() if not k.startswith("_")}
    doc["files"] = [{k: v for k, v in f.items() if not k.startswith("_")} for f in files]
    doc["summary"] = summary
    doc["summary_min_tracking_state_2"] = summary_state2
    doc["gate_these_files_would_need"] = need
    doc["post_hoc_leave_one_file_out"] = lofo_all
    doc["sweep"] = sweeps
    doc["seconds"] = time.time() - t_start
    write_results(args.out / "laban_real.json", doc)
    write_text(
        args.out / "laban_real.md",
        tables(files, summary, summary_state2, need, doc["config"]["command"], lofo_all),
    )
    print(json.dumps({"summary": summary, "needs": need, "lofo": lofo_all}, indent=1))
    for f in files:
        c = f["gate"]["checks"]
        mv = c["moving"][str(MOVE_SPEED)]
        print(f"{f['dataset']:5s} {f['name']:22s} still {c['still_read_still']}/{c['still_seconds']}  moving "
              f"{mv['read_mobile_0.9']}/{mv['seconds']} (>=50%: {mv['read_mobile_0.5']})  dy "
              f"{f['gate']['dy_range']}  {f['gate']['letters']}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
