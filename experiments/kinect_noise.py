"""Fit the Kinect joint-noise model to real NTU RGB+D recordings and compare real with synthetic jitter.

Usage::

    .venv/bin/python experiments/kinect_noise.py --data "/work/data/ntu/dataset sample" \\
        --out experiments/results/kinect_noise [--seed 0]

Still joints: a joint is still in a frame when its heavily smoothed speed (15-frame running median, then a
0.25 s Gaussian, central differences; the same smoothing as ``experiments/ntu_real.py``) is below 0.05 m/s.
Over the still frames of each joint group (``perception.synthetic.kinect_noise.JOINT_GROUPS``) the script
measures the raw frame-to-frame speed (|x[k+1] - x[k]| x 30 Hz; inferred joints included, as the NTU reader
counts them by default), its median and 90th percentile, the lag-one correlation of the residual (raw minus
smoothed), the share of inferred frames (NTU tracking state 1) and the mean length of the inferred runs.

Fit per group: glitch episodes from the inferred runs (mean length = the runs' mean, start rate so that the
share of frames in an episode equals the inferred share), ``rho`` = the residual's lag-one correlation,
then ``sigma``, ``glitch_sigma``, the start rate (x 0.5, 1, 2) and the redraw probability (0.3, 1) by a grid
search (then a finer one over the two SDs) that matches the log median and log 90th percentile of the
still-joint speed on a simulated still joint (about 5 min on one core). The shipped parameters
(``KinectNoise.fitted``) are that fit, with the torso adjusted by hand on synthetic persons (see there). Check: synthetic persons
(``SyntheticBody`` with the fitted default noise, several minutes of every state) go through the same
still-joint measurement; the target is median and 90th percentile within 25 % of the real ones.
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

from perception import read_skeleton  # noqa: E402
from perception.smoothing import fill_gaps, gaussian_filter, median_filter  # noqa: E402
from perception.synthetic.kinect_noise import JOINT_GROUPS, GroupNoise, KinectNoise, KinectNoiseProcess  # noqa: E402
from perception.synthetic import SyntheticBody  # noqa: E402
from perception.thesis import KINECT_JOINTS  # noqa: E402

STILL_SPEED = 0.05  # [m/s]
FPS = 30.0
TOLERANCE = 0.25
J = {n: i for i, n in enumerate(KINECT_JOINTS)}


def still_stats(
    xyz: np.ndarray, inferred: np.ndarray | None = None, truly_still: np.ndarray | None = None
) -> dict:
    """Still-joint statistics per group of one uniformly sampled recording (T, 25, 3).

    ``truly_still`` (T,) bool, for synthetic persons: frames known to be in a held posture (the heavy
    smoothing alone would also pass fast oscillations, which it filters away).
    """
    smooth = gaussian_filter(median_filter(fill_gaps(xyz), 15), 7.5)
    vs = np.linalg.norm(np.gradient(smooth, axis=0), axis=-1) * FPS
    if truly_still is not None:
        vs = np.where(truly_still[:, None], vs, np.inf)
    raw_v = np.linalg.norm(np.diff(xyz, axis=0), axis=-1) * FPS
    out = {}
    for g, names in JOINT_GROUPS.items():
        v, res, res1, infer, runs = [], [], [], [], []
        for n in names:
            j = J[n]
            still = vs[:, j] < STILL_SPEED
            ok = still[1:] & still[:-1] & np.isfinite(raw_v[:, j])
            v.append(raw_v[ok, j])
            r = xyz[:, j] - smooth[:, j]
            res.append(r[1:][ok])
            res1.append(r[:-1][ok])
            if inferred is not None:
                infer.append(inferred[:, j])
                a = np.diff(np.concatenate([[0], inferred[:, j].astype(int), [0]]))
                runs += (np.flatnonzero(a == -1) - np.flatnonzero(a == 1)).tolist()
        out[g] = {"speed": np.concatenate(v), "res": np.concatenate(res), "res_prev": np.concatenate(res1),
                  "inferred": np.concatenate(infer) if infer else None, "runs": runs}  # fmt: skip
    return out


def pool(stats: list[dict]) -> dict[str, dict]:
    out = {}
    for g in JOINT_GROUPS:
        sp = np.concatenate([s[g]["speed"] for s in stats])
        res = np.concatenate([s[g]["res"] for s in stats])
        res1 = np.concatenate([s[g]["res_prev"] for s in stats])
        rho = (
            float(np.mean([np.corrcoef(res[:, c], res1[:, c])[0, 1] for c in range(3)]))
            if res.size > 6
            else 0.0
        )
        d = {
            "n": int(sp.size),
            "median": float(np.median(sp)),
            "p90": float(np.percentile(sp, 90)),
            "rho": rho,
        }
        if stats[0][g]["inferred"] is not None:
            d["inferred_share"] = float(np.concatenate([s[g]["inferred"] for s in stats]).mean())
            runs = [r for s in stats for r in s[g]["runs"]]
            d["inferred_run_frames"] = float(np.mean(runs)) if runs else 1.0
        out[g] = d
    return out


def residual_psd(stats: list[dict], group: str) -> tuple[np.ndarray, np.ndarray]:
    """Mean periodogram of the still residual of a group (segments of 32 frames) [m^2/Hz] over f [Hz]."""
    res = np.concatenate([s[group]["res"] for s in stats])
    seg = 32
    n = res.shape[0] // seg
    if n == 0:
        return np.zeros(0), np.zeros(0)
    x = res[: n * seg].reshape(n, seg, 3)
    x = x - x.mean(axis=1, keepdims=True)
    w = np.hanning(seg)[None, :, None]
    p = (np.abs(np.fft.rfft(x * w, axis=1)) ** 2).mean(axis=(0, 2)) / (FPS * (w**2).sum())
    return np.fft.rfftfreq(seg, 1 / FPS), p


def simulate_group(p: GroupNoise, n_frames: int, seed: int) -> dict:
    noise = KinectNoise({g: p for g in JOINT_GROUPS})
    xyz = KinectNoiseProcess(noise, np.random.default_rng(seed)).sample(n_frames) + np.array([0.0, 0.0, 2.5])
    return still_stats(xyz)


def fit_group(real: dict, n_frames: int, seed: int) -> tuple[GroupNoise, dict]:
    """Stage 1: match median and p90 of the still-joint speed on a simulated still joint (grid search)."""
    share = min(real.get("inferred_share", 0.0), 0.9)
    length = max(real.get("inferred_run_frames", 1.0), 1.0)
    rate0 = share / max(1.0 - share, 1e-6) / length
    rho = float(np.clip(real["rho"], 0.0, 0.95))
    target = np.log([real["median"], real["p90"]])

    def make(sig: float, gsig: float, rate: float, redraw: float) -> GroupNoise:
        return GroupNoise(sigma=sig, rho=rho, glitch_rate=min(rate, 1.0), glitch_frames=length, glitch_sigma=gsig,
                          redraw=redraw)  # fmt: skip

    def err(p: GroupNoise) -> float:
        s = simulate_group(p, n_frames, seed)[
            "torso"
        ]  # every group has the same noise here; torso has 9 joints
        if s["speed"].size < 50:
            return np.inf
        got = np.log([np.median(s["speed"]), np.percentile(s["speed"], 90)])
        return float(((got - target) ** 2).sum())

    best = (np.inf, None)
    for sig in np.geomspace(3e-4, 0.02, 9):
        for gsig in np.geomspace(0.003, 0.1, 9):
            for rate_f in (0.5, 1.0, 2.0):
                for redraw in (0.3, 1.0):
                    p = make(sig, gsig, rate0 * rate_f, redraw)
                    e = err(p)
                    if e < best[0]:
                        best = (e, p)
    p0 = best[1]
    for sig in p0.sigma * np.geomspace(0.7, 1.4, 5):
        for gsig in p0.glitch_sigma * np.geomspace(0.7, 1.4, 5):
            p = make(sig, gsig, p0.glitch_rate, p0.redraw)
            e = err(p)
            if e < best[0]:
                best = (e, p)
    return best[1], {"stage1_error": float(best[0])}


def rounded(p: GroupNoise) -> GroupNoise:
    return GroupNoise(sigma=round(p.sigma, 5), rho=round(p.rho, 2), glitch_rate=round(p.glitch_rate, 4),
                      glitch_frames=round(p.glitch_frames, 1), glitch_sigma=round(p.glitch_sigma, 4),
                      redraw=round(p.redraw, 2))  # fmt: skip


def synthetic_check(noise: KinectNoise | None, seed: int, n_persons: int, seconds: float) -> list[dict]:
    """Still-joint statistics of synthetic persons (every frame kept: no drops, to keep frames consecutive)."""
    stats = []
    root = np.random.SeedSequence(seed)
    for i, ss in enumerate(root.spawn(n_persons)):
        kw = {} if noise is None else {"kinect_noise": noise}
        body = SyntheticBody(np.random.default_rng(ss), drop_rate=0.0, **kw)
        moods = np.repeat([i % 2], int(round(seconds * 10)))
        chunk = body.advance(moods)
        st = chunk.states
        # Held posture: a still state that began at least 0.5 s (5 steps) ago.
        held = np.array(
            [st[k] >= 4 and k >= 5 and (st[k - 5 : k + 1] == st[k]).all() for k in range(st.size)]
        )
        stats.append(still_stats(np.array(chunk.skeleton.xyz), truly_still=np.repeat(held, 3)))
    return stats


def plot(real_stats, syn_stats, white_stats, real_pool, syn_pool, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = list(JOINT_GROUPS)
    fig, axes = plt.subplots(2, len(groups), figsize=(3.2 * len(groups), 6.0))
    bins = np.geomspace(1e-3, 10.0, 50)
    for c, g in enumerate(groups):
        ax = axes[0, c]
        for st, lab, col in ((real_stats, "real NTU", "k"), (syn_stats, "synthetic, fitted", "tab:red"),
                             (white_stats, "synthetic, 5 mm white (old)", "tab:blue")):  # fmt: skip
            v = np.concatenate([s[g]["speed"] for s in st])
            ax.hist(v, bins=bins, density=True, histtype="step", color=col, label=lab, lw=1.2)
            ax.axvline(np.median(v), color=col, ls="--", lw=0.7)
        ax.set_xscale("log")
        ax.set_title(f"{g}: median {real_pool[g]['median']:.3f} / {syn_pool[g]['median']:.3f}, "
                     f"p90 {real_pool[g]['p90']:.2f} / {syn_pool[g]['p90']:.2f}", fontsize=7)  # fmt: skip
        ax.set_xlabel("still-joint speed, frame to frame [m/s]", fontsize=7)
        ax.tick_params(labelsize=7)
        ax = axes[1, c]
        for st, lab, col in ((real_stats, "real", "k"), (syn_stats, "fitted", "tab:red"),
                             (white_stats, "white 5 mm", "tab:blue")):  # fmt: skip
            f, p = residual_psd(st, g)
            if f.size:
                ax.semilogy(f[1:], p[1:], color=col, label=lab)
        ax.set_xlabel("frequency [Hz]", fontsize=7)
        ax.set_ylabel("residual PSD [m^2/Hz]", fontsize=7)
        ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=6)
    fig.suptitle(
        "Kinect jitter of still joints: real NTU samples vs synthetic (titles: real / fitted)", fontsize=9
    )
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, required=True, help="folder with the NTU .skeleton files")
    ap.add_argument("--out", type=Path, default=ROOT / "experiments/results/kinect_noise")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fit-frames", type=int, default=6000, help="simulated frames per fit evaluation")
    ap.add_argument("--persons", type=int, default=6)
    ap.add_argument("--seconds", type=float, default=120.0, help="per synthetic person")
    ap.add_argument("--no-fit", action="store_true", help="check the shipped parameters only")
    args = ap.parse_args()
    t0 = time.time()
    paths = sorted(args.data.glob("*.skeleton"))
    if not paths:
        print(f"no .skeleton files in {args.data}", file=sys.stderr)
        return 2
    real_stats = []
    for p in paths:
        s1 = read_skeleton(p)
        s2 = read_skeleton(p, min_tracking_state=2)
        frame = np.rint(s1.t * FPS).astype(int)
        if not (np.diff(frame) == 1).all():
            print(f"{p.name}: dropped frames; skipped", file=sys.stderr)
            continue
        real_stats.append(still_stats(np.array(s1.xyz), np.array(s1.tracked & ~s2.tracked)))
    real_pool = pool(real_stats)
    fitted = {}
    if not args.no_fit:
        stage1 = {}
        for g in JOINT_GROUPS:
            p, info = fit_group(real_pool[g], args.fit_frames, args.seed)
            stage1[g] = p
            fitted[g] = {"stage1": p.__dict__, **info}
            print(g, p, info, flush=True)
    shipped = KinectNoise.fitted()
    syn_stats = synthetic_check(shipped, args.seed, args.persons, args.seconds)
    white_stats = synthetic_check(KinectNoise.white(0.005), args.seed, args.persons, args.seconds)
    syn_pool, white_pool = pool(syn_stats), pool(white_stats)
    check = {}
    for g in JOINT_GROUPS:
        r, s = real_pool[g], syn_pool[g]
        check[g] = {"real_median": r["median"], "synthetic_median": s["median"], "median_ratio": s["median"] / r["median"],
                    "real_p90": r["p90"], "synthetic_p90": s["p90"], "p90_ratio": s["p90"] / r["p90"],
                    "white_5mm_median": white_pool[g]["median"], "white_5mm_p90": white_pool[g]["p90"],
                    "within_25_percent": bool(abs(s["median"] / r["median"] - 1) <= TOLERANCE
                                              and abs(s["p90"] / r["p90"] - 1) <= TOLERANCE)}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    plot(real_stats, syn_stats, white_stats, real_pool, syn_pool, args.out / "jitter_real_vs_synthetic.png")
    result = {
        "config": {
            "command": " ".join(sys.argv),
            "data": str(args.data),
            "files": [p.name for p in paths],
            "seed": args.seed,
            "persons": args.persons,
            "seconds": args.seconds,
        },  # fmt: skip
        "real": real_pool,
        "fitted_now": fitted,
        "shipped": {g: p.__dict__ for g, p in shipped.groups.items()},
        "synthetic_shipped": syn_pool,
        "synthetic_white_5mm": white_pool,
        "check": check,
        "all_within_25_percent": all(c["within_25_percent"] for c in check.values()),
        "seconds": time.time() - t0,
    }
    (args.out / "kinect_noise.json").write_text(json.dumps(result, indent=1))
    for g, c in check.items():
        print(f"{g:7s} median real {c['real_median']:.4f} syn {c['synthetic_median']:.4f} ({c['median_ratio']:.2f}) "
              f"p90 real {c['real_p90']:.3f} syn {c['synthetic_p90']:.3f} ({c['p90_ratio']:.2f}) "
              f"| white 5 mm {c['white_5mm_median']:.3f} / {c['white_5mm_p90']:.3f}")  # fmt: skip
    print("all within 25 %:", result["all_within_25_percent"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
