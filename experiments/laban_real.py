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
  averages below 0.05 m/s (the definition of issue 12's must-show, unchanged);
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
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from perception import read_skeleton  # noqa: E402
from perception.lma import step_grid  # noqa: E402
from perception.streams.skeleton import JOINT_INDEX as J  # noqa: E402
from perception.thesis import STATE_PERIOD  # noqa: E402
from seamless_sim.scripting import fail, run_config, write_results  # noqa: E402

FPS = 30.0  # [Hz] grid of the reference signal
STILL_SPEED = 0.05  # [m/s] both wrists below: visibly still (issue 12's definition)
MOVE_SPEED = 0.25  # [m/s] one wrist at or above: visibly moving
MOVE_LEVELS = (0.15, 0.25, 0.40)  # [m/s] moving levels reported
STILL_MEDIAN = 15  # [frames]
STILL_SIGMA = 0.25  # [s]
SHARE_MIN = 0.9  # share of a second's steps that must agree
STEPS_PER_SECOND = int(round(1.0 / STATE_PERIOD))  # 10
LABAN_FILES = (
    "Ges01_wavehand.csv",
    "Ges02_balancinghands.csv",
    "Ges03_drawlines.csv",
    "Ges04_comehere.csv",
    "Ges05_demopoint.csv",
    "Ges06_chickenwing.csv",
    "joints.csv",
)


def _medfilt(x: np.ndarray, taps: int) -> np.ndarray:
    h = taps // 2
    xp = np.pad(x, [(h, h)] + [(0, 0)] * (x.ndim - 1), mode="edge")
    return np.median(np.lib.stride_tricks.sliding_window_view(xp, taps, axis=0), axis=-1)


def _gauss(x: np.ndarray, sigma_frames: float) -> np.ndarray:
    r = int(np.ceil(3 * sigma_frames))
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma_frames) ** 2)
    k /= k.sum()
    xp = np.pad(x, [(r, r)] + [(0, 0)] * (x.ndim - 1), mode="edge")
    return np.einsum("k...t,t->k...", np.lib.stride_tricks.sliding_window_view(xp, 2 * r + 1, axis=0), k)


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
    smooth = _gauss(_medfilt(pts, STILL_MEDIAN), STILL_SIGMA * FPS)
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


def plot_truth(files: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(files)
    fig, axes = plt.subplots(n, 1, figsize=(9, 1.7 * n), squeeze=False)
    for r, f in enumerate(files):
        ax = axes[r, 0]
        ref = f["_ref"]
        st_t = ref["step_t"]
        for m, color in ((f["_still_mask"], "tab:blue"), (f["_move_mask"], "tab:orange")):
            for i in np.flatnonzero(m):
                ax.axvspan(st_t[i], st_t[i] + STATE_PERIOD, color=color, alpha=0.18, lw=0)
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
    return {
        "name": path.stem,
        "dataset": dataset,
        "file": path.name,
        "frames": len(seq),
        "duration_s": float(seq.duration),
        "steps": int(n),
        "still_second_starts": still,
        "moving_second_starts": moving,
        "still_wrist_second_starts": still_wrist_windows(ref["wrist_speed"]),
        "moving_second_starts_by_level": {
            str(v): truth_windows(ref["wrist_speed"], v)[1] for v in MOVE_LEVELS
        },
        "wrist_speed": np.round(ref["wrist_speed"], 5).tolist(),
        "hanging": ref["hanging"].tolist(),
        "_ref": ref,
        "_still_mask": _mask(still, n),
        "_move_mask": _mask(moving, n),
        "_seq": seq,
    }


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
    raise NotImplementedError("gate evaluation: next commit")


if __name__ == "__main__":
    raise SystemExit(main())
