"""Body-only mood on real motion capture of acted emotions: the Bandai Namco Research Motiondataset.

Usage::

    .venv/bin/python experiments/body_real.py \\
        --data /work/data/bandai/dataset/Bandai-Namco-Research-Motiondataset-1/data \\
        --out experiments/results/body_real [--seed 0]

The dataset (CC BY-NC 4.0, (c) 2022 Bandai Namco Research Inc.; public GitHub repository
BandaiNamcoResearchInc/Bandai-Namco-Research-Motiondataset) is not in the repository: pass the folder of
``dataset-1_{motion}_{style}_{id}.bvh`` files as ``--data``. Its dataset 1 performs the same motions (walk,
run, bow, wave, ...) in the styles happy, sad, angry and normal among others; here it is a development set:
nothing is fitted or tuned on it, the numbers are reported as they come out.

Per clip: ``read_skeleton`` (the BVH reader maps the Bandai hierarchy onto the 25 Kinect joints, seen by a
virtual Kinect 2.5 m in front of the actor), ``body_states`` with the shipped defaults, and the thesis' HMM on
the body states alone (no face: 0.5/0.5 transitions, so filter and Viterbi reduce to a per-step choice by
the emission rows). Two sensor conditions: the clean mocap, and the mocap with the Kinect noise model fitted
to real recordings (``perception.synthetic.kinect_noise``, seeded). Per style: the state distribution, the Table
3-9 features (dx, dy, dz, l2; mean over valid steps) against the thesis' positive and negative means, the
share of steps decoded positive, and per-clip verdicts (majority of Viterbi steps, and mean filtered
P(positive) > 0.5). Pairs: happy (positive) vs sad (negative), happy vs angry (negative): the share of clips
called right.

It also plots one frame of each BVH hierarchy it is given with ``--show`` (default: the two hand-written
test fixtures, CMU style in inches and Mixamo style in cm, and the first Bandai clip, cm) as Kinect skeletons.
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

from perception import MoodHMM, SkeletonSequence, body_states, read_skeleton  # noqa: E402
from perception.synthetic.kinect_noise import KinectNoise, KinectNoiseProcess  # noqa: E402
from perception.thesis import BODY_STATE_TABLE, BODY_STATES, KINECT_BONES, TRIANGLE_BY_MOOD  # noqa: E402

STYLES = ("happy", "sad", "angry", "normal")
TRUTH = {"happy": 0, "sad": 1, "angry": 1}  # thesis moods: anger is a negative mood
FEATURES = ("dx", "dy", "dz", "l2")
MOBILE = [i for i, r in enumerate(BODY_STATE_TABLE) if r["motion"] == "mobile"]  # hands moving (A-D)


def with_noise(seq: SkeletonSequence, rng: np.random.Generator) -> SkeletonSequence:
    """The recording plus the fitted Kinect noise (30 Hz frames assumed, as in this dataset)."""
    noise = KinectNoiseProcess(KinectNoise.fitted(), rng).sample(len(seq))
    return SkeletonSequence(seq.t, np.asarray(seq.xyz) + noise, seq.tracked)


def clip_result(seq: SkeletonSequence, hmm: MoodHMM) -> dict:
    st = body_states(seq)
    lab = st.labels
    ok = st.valid
    f = st.features
    path = hmm.viterbi(lab)
    p_pos = hmm.filter(lab)
    return {
        "steps": int(len(st)),
        "valid": int(ok.sum()),
        "letters": st.letters,
        "counts": np.bincount(lab[ok], minlength=len(BODY_STATES)).tolist(),
        "features": {n: float(np.nanmean(getattr(f, n)[ok])) if ok.any() else None for n in FEATURES},
        "viterbi_positive_share": float((path[ok] == 0).mean()) if ok.any() else None,
        "filter_mean_p_positive": float(np.nanmean(p_pos[ok])) if ok.any() else None,
    }


def summarize(clips: list[dict]) -> dict:
    out = {}
    for style in STYLES:
        cs = [c for c in clips if c["style"] == style]
        if not cs:
            continue
        counts = np.sum([c["counts"] for c in cs], axis=0)
        valid = [c for c in cs if c["valid"]]
        out[style] = {
            "clips": len(cs),
            "steps": int(sum(c["valid"] for c in cs)),
            "state_share": {s: float(v) for s, v in zip(BODY_STATES, counts / max(counts.sum(), 1))},
            "mobile_share": float(counts[MOBILE].sum() / max(counts.sum(), 1)),
            "features": {n: float(np.mean([c["features"][n] for c in valid])) for n in FEATURES},
            "viterbi_positive_share_of_steps": float(
                np.sum([c["viterbi_positive_share"] * c["valid"] for c in valid]) / max(sum(c["valid"] for c in valid), 1)
            ),
            "clips_called_positive_viterbi": int(sum(c["viterbi_positive_share"] > 0.5 for c in valid)),
            "clips_called_positive_filter": int(sum(c["filter_mean_p_positive"] > 0.5 for c in valid)),
        }
    return out


def pairs(summary: dict) -> dict:
    out = {}
    for a, b in (("happy", "sad"), ("happy", "angry")):
        if a not in summary or b not in summary:
            continue
        sa, sb = summary[a], summary[b]
        res = {}
        for dec in ("viterbi", "filter"):
            right = sa[f"clips_called_positive_{dec}"] + (sb["clips"] - sb[f"clips_called_positive_{dec}"])
            res[dec] = {"right": int(right), "clips": int(sa["clips"] + sb["clips"]),
                        "accuracy": right / (sa["clips"] + sb["clips"])}  # fmt: skip
        res["steps_right"] = (
            sa["viterbi_positive_share_of_steps"] * sa["steps"] + (1 - sb["viterbi_positive_share_of_steps"]) * sb["steps"]
        ) / max(sa["steps"] + sb["steps"], 1)
        out[f"{a}_vs_{b}"] = res
    return out


def plot_states(summaries: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    conds = list(summaries)
    fig, axes = plt.subplots(1, len(conds) + 1, figsize=(5.2 * (len(conds) + 1), 3.6))
    for ax, cond in zip(axes, conds):
        s = summaries[cond]
        w = 0.8 / len(s)
        for k, style in enumerate(s):
            share = [s[style]["state_share"][b] for b in BODY_STATES]
            ax.bar(np.arange(len(BODY_STATES)) + k * w, share, w, label=style)
        ax.set_xticks(np.arange(len(BODY_STATES)) + 0.4 - w / 2, BODY_STATES)
        ax.set_title(f"body states per style ({cond})", fontsize=9)
        ax.set_ylabel("share of steps")
        ax.legend(fontsize=7)
    ax = axes[-1]
    s = summaries[conds[0]]
    x = np.arange(len(FEATURES))
    w = 0.8 / (len(s) + 2)
    for k, mood in enumerate(("positive", "negative")):
        ax.bar(x + k * w, [TRIANGLE_BY_MOOD[mood][n] for n in FEATURES], w, label=f"thesis {mood}", color=["0.2", "0.6"][k])
    for k, style in enumerate(s):
        ax.bar(x + (k + 2) * w, [s[style]["features"][n] for n in FEATURES], w, label=style)
    ax.set_xticks(x + 0.4 - w / 2, FEATURES)
    ax.set_ylabel("[m]")
    ax.set_title(f"Table 3-9 features ({conds[0]})", fontsize=9)
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_frames(paths: list[Path], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(paths), figsize=(3.0 * len(paths), 4.2))
    for ax, p in zip(np.atleast_1d(axes), paths):
        seq = read_skeleton(p)
        x = np.asarray(seq.xyz[0])
        for a, b in KINECT_BONES:
            ax.plot([x[a, 0], x[b, 0]], [x[a, 1], x[b, 1]], "k-", lw=1.5)
        ax.plot(x[:, 0], x[:, 1], "o", ms=3, color="tab:red")
        ax.set_aspect("equal")
        height = x[:, 1].max() - x[:, 1].min()
        ax.set_title(f"{p.name}\n(frame 0; height {height:.2f} m)", fontsize=7)
        ax.set_xlabel("camera x [m] (person's right)", fontsize=7)
        ax.tick_params(labelsize=7)
    np.atleast_1d(axes)[0].set_ylabel("camera y [m]", fontsize=7)
    fig.suptitle("BVH files mapped onto the Kinect joints (virtual sensor 2.5 m in front)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, required=True, help="folder with the dataset-1_*.bvh files")
    ap.add_argument("--out", type=Path, default=ROOT / "experiments/results/body_real")
    ap.add_argument("--seed", type=int, default=0, help="seed of the Kinect noise added in the noisy condition")
    ap.add_argument("--show", type=Path, nargs="*", default=None, help="BVH files to plot one frame of")
    args = ap.parse_args()
    t0 = time.time()
    files = sorted(p for p in args.data.glob("dataset-1_*.bvh") if p.stem.split("_")[2] in STYLES)
    if not files:
        print(f"no dataset-1_*_{{{','.join(STYLES)}}}_*.bvh files in {args.data}", file=sys.stderr)
        return 2
    hmm = MoodHMM()
    seeds = np.random.SeedSequence(args.seed).spawn(len(files))
    clips = {"mocap": [], "mocap_plus_kinect_noise": []}
    for p, ss in zip(files, seeds):
        _, motion, style, _ = p.stem.split("_")
        seq = read_skeleton(p)
        for cond, s in (("mocap", seq), ("mocap_plus_kinect_noise", with_noise(seq, np.random.default_rng(ss)))):
            r = clip_result(s, hmm)
            clips[cond].append({"file": p.name, "motion": motion, "style": style, **r})
    summaries = {c: summarize(v) for c, v in clips.items()}
    result = {
        "config": {"command": " ".join(sys.argv), "data": str(args.data), "seed": args.seed, "clips": len(files),
                   "split": "development set (nothing fitted on it)"},  # fmt: skip
        "thesis_table_3_9": TRIANGLE_BY_MOOD,
        "summary": summaries,
        "pairs": {c: pairs(s) for c, s in summaries.items()},
        "clips": clips,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    plot_states(summaries, args.out / "body_real_states.png")
    show = args.show if args.show is not None else [
        ROOT / "tests/data/bvh/cmu_style_inches.bvh", ROOT / "tests/data/bvh/mixamo_style_cm.bvh", files[0]]  # fmt: skip
    plot_frames(show, args.out / "bvh_frames.png")
    result["seconds"] = time.time() - t0
    (args.out / "body_real.json").write_text(json.dumps(result, indent=1))
    for cond, s in summaries.items():
        print(f"== {cond}")
        for style, d in s.items():
            feats = " ".join(f"{n} {d['features'][n]:+.3f}" for n in FEATURES)
            top = sorted(d["state_share"].items(), key=lambda kv: -kv[1])[:4]
            print(f"{style:7s} clips {d['clips']:2d} mobile {d['mobile_share']:.2f} {feats} | positive steps "
                  f"{d['viterbi_positive_share_of_steps']:.2f} | clips positive: viterbi {d['clips_called_positive_viterbi']}"
                  f" filter {d['clips_called_positive_filter']} | top states {top}")  # fmt: skip
        print(json.dumps(result["pairs"][cond]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
