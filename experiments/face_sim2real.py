r"""Sim-to-real faces: the simulated person shows real FER2013 photographs instead of cartoons.

The same seeded persons (same body, same expression process, same moods) are run twice: once with the
cartoon faces read by the CNN trained on cartoons (``FaceClassifier.load("synthetic")``, what every other
experiment uses), once with real FER2013 **PrivateTest** photographs of the same shown expressions
(:class:`perception.synthetic.RealFaceBank`; one photo held per expression episode) read by the
real-camera CNN (``"fer2013"``, never trained or selected on PrivateTest). Only the pixels and the CNN differ,
so every difference below is the gap between reading cartoons and reading real faces.

* **mood accuracy**, the protocol of ``experiments/mood_accuracy.py`` with the thesis model
  (``MoodHMM(window=10)``): ``--persons`` switching persons of ``--duration`` s (filtered accuracy excluding
  1 s after each switch, Viterbi accuracy), ``--clips`` 3 s fixed-mood clips (Viterbi majority), each with
  both channels and face only; plus the CNN's agreement with the shown expression (top-1 and valence group).
* **guessing game**: ``--episodes`` seeded episodes of ``Seamless/GuessingGame-v0`` with the thesis policy
  (seeds ``--game-seed`` onwards, as ``experiments/results/rollout/thesis_200``), both channels and face
  only: success with 95 % Wilson interval, decision time.

Writes ``OUT/sim2real.json`` and ``OUT/sim2real.png``.

Usage (the committed results)::

    .venv/bin/python experiments/face_sim2real.py --data DIR/fer2013 --out experiments/results/face_sim2real
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from tqdm import tqdm  # noqa: E402

from envs.rollout import wilson_interval  # noqa: E402
from perception.estimator import MoodEstimator  # noqa: E402
from perception.face import FaceClassifier  # noqa: E402
from perception.io import write_text  # noqa: E402
from perception.hmm import MoodHMM  # noqa: E402
from perception.states import body_states  # noqa: E402
from perception.synthetic.person import SyntheticPerson  # noqa: E402
from perception.synthetic import RealFaceBank  # noqa: E402
from perception.thesis import NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS, STATE_PERIOD  # noqa: E402
from seamless_sim.provenance import source_state  # noqa: E402

DEFAULT_OUT = Path(__file__).parent / "results" / "face_sim2real"
EXCLUDE_STEPS = 10  # 1 s after each mood switch, as mood_accuracy.py
FACE_FRAME_STRIDE = 3  # one 30 Hz face per 100 ms step, as mood_accuracy.py
CONDITIONS = ("cartoon", "real")


def _group(c: np.ndarray) -> np.ndarray:
    return np.where(np.isin(c, POSITIVE_EMOTIONS), 0, np.where(np.isin(c, NEGATIVE_EMOTIONS), 1, 2))


def _record(seed: np.random.SeedSequence, moods: np.ndarray | None, n_steps: int, bank: RealFaceBank | None,
            clf: FaceClassifier) -> dict[str, Any]:  # fmt: skip
    person = SyntheticPerson(
        np.random.default_rng(seed), face_images=True, face_scores=True, face_frame_stride=FACE_FRAME_STRIDE,
        real_faces=bank,
    )  # fmt: skip
    if moods is None:
        moods = person.mood_timeline(n_steps)
    rec = person.record(moods)
    states = body_states(rec.skeleton)
    faces = clf.classify(rec.faces)
    shown = rec.faces.labels[rec.faces.detected].astype(np.int64)
    top = faces.scores[rec.faces.detected].argmax(axis=1)
    return {
        "states": states,
        "faces": faces,
        "moods": np.asarray(moods)[: len(states)],
        "top1": (int((top == shown).sum()), int(shown.size)),
        "group": (int((_group(top) == _group(shown)).sum()), int(shown.size)),
    }


def mood_part(args: argparse.Namespace, banks: dict[str, RealFaceBank | None],
              clfs: dict[str, FaceClassifier]) -> dict[str, Any]:  # fmt: skip
    thesis = MoodHMM(window=10)
    estimators = {"both": MoodEstimator(thesis), "face_only": MoodEstimator(thesis, use_body=False)}
    root = np.random.SeedSequence(args.seed)
    s_persons, s_clips = root.spawn(2)
    n_steps = int(round(args.duration / STATE_PERIOD))
    res: dict[str, Any] = {}
    for cond in CONDITIONS:
        hits = {k: [0, 0] for k in ("top1", "group")}
        switching = {m: {"filtered": [], "viterbi": []} for m in estimators}
        for seed in tqdm(s_persons.spawn(args.persons), desc=f"{cond}: switching persons"):
            r = _record(seed, None, n_steps, banks[cond], clfs[cond])
            for k in hits:
                hits[k][0] += r[k][0]
                hits[k][1] += r[k][1]
            moods = r["moods"]
            keep = np.ones(len(moods), bool)
            for s in np.flatnonzero(np.diff(moods)) + 1:
                keep[s : s + EXCLUDE_STEPS] = False
            for m, est in estimators.items():
                e = est.estimate(states=r["states"], faces=r["faces"])
                n = min(len(e), len(moods))
                switching[m]["filtered"].append(float((e.mood[:n] == moods[:n])[keep[:n]].mean()))
                switching[m]["viterbi"].append(float((e.path[:n] == moods[:n]).mean()))
        clips = {m: 0 for m in estimators}
        clip_seeds = s_clips.spawn(args.clips)
        for i, seed in enumerate(tqdm(clip_seeds, desc=f"{cond}: 3 s clips")):
            mood = i % 2
            r = _record(seed, np.full(30, mood), 30, banks[cond], clfs[cond])
            for m, est in estimators.items():
                e = est.estimate(states=r["states"], faces=r["faces"])
                clips[m] += int((e.path == mood).mean() > 0.5)
        res[cond] = {
            "cnn_top1_vs_shown": hits["top1"][0] / max(hits["top1"][1], 1),
            "cnn_group_vs_shown": hits["group"][0] / max(hits["group"][1], 1),
            "faces_classified": hits["top1"][1],
            **{
                m: {
                    "switching_filtered": float(np.mean(switching[m]["filtered"])),
                    "switching_viterbi": float(np.mean(switching[m]["viterbi"])),
                    "clips_viterbi": clips[m] / args.clips,
                    "clips_ci95": wilson_interval(clips[m], args.clips),
                }
                for m in estimators
            },
        }
        c = res[cond]
        print(
            f"{cond}: CNN top-1 vs shown {c['cnn_top1_vs_shown']:.3f}, group {c['cnn_group_vs_shown']:.3f}; "
            f"both: switching {c['both']['switching_filtered']:.3f} filtered / "
            f"{c['both']['switching_viterbi']:.3f} Viterbi, clips {c['both']['clips_viterbi']:.3f}; "
            "face only: "
            f"{c['face_only']['switching_filtered']:.3f} / {c['face_only']['switching_viterbi']:.3f}, "
            f"clips {c['face_only']['clips_viterbi']:.3f}"
        )
    return res


def game_part(args: argparse.Namespace, bank: RealFaceBank) -> dict[str, Any]:
    import gymnasium as gym

    import envs  # noqa: F401  (registers the ids)
    from envs.rollout import EpisodeSpec, run_episode, summarize

    res: dict[str, Any] = {}
    for channels, kw in (("both", {}), ("face_only", {"use_body": False})):
        for cond in CONDITIONS:
            extra = {"real_faces": bank} if cond == "real" else {}
            env = gym.make("Seamless/GuessingGame-v0", **kw, **extra)
            results = []
            try:
                for i in tqdm(range(args.episodes), desc=f"game {channels} {cond}"):
                    spec = EpisodeSpec(seed=args.game_seed + i, policy="thesis")
                    results.append(run_episode(spec, env=env))
            finally:
                env.close()
            summary = summarize(results)
            res[f"{channels}_{cond}"] = {
                "episodes": summary["episodes"],
                "success": summary["success_rate"],
                "success_ci95": summary["success_ci95"],
                "truncated": summary["truncated"],
                "decision_time_mean_s": summary["decision_time_mean_s"],
                "decision_time_median_s": summary["decision_time_median_s"],
                "successes_by_seed": [int(r.success) for r in results],
            }
            g = res[f"{channels}_{cond}"]
            print(
                f"game {channels} {cond}: success {g['success']:.3f} "
                f"({g['success_ci95'][0]:.3f}-{g['success_ci95'][1]:.3f}), truncated {g['truncated']}, "
                f"decision {g['decision_time_mean_s']:.1f} s mean"
            )
    return res


def _plot(doc: dict[str, Any], path: Path) -> None:
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8), dpi=100)
    mood = doc.get("mood", {})
    labels = [
        "CNN group\nvs shown",
        "switching\nfiltered",
        "switching\nViterbi",
        "3 s clips",
        "face only\nclips",
    ]
    for j, cond in enumerate(CONDITIONS):
        if cond not in mood:
            continue
        c = mood[cond]
        vals = [c["cnn_group_vs_shown"], c["both"]["switching_filtered"], c["both"]["switching_viterbi"],
                c["both"]["clips_viterbi"], c["face_only"]["clips_viterbi"]]  # fmt: skip
        ax[0].bar(np.arange(len(vals)) + (j - 0.5) * 0.38, vals, 0.38, label=cond)
    ax[0].set_xticks(range(len(labels)), labels, fontsize=8)
    ax[0].set(ylim=(0, 1.05), ylabel="accuracy", title="mood accuracy (thesis model)")
    ax[0].legend(fontsize=8, loc="lower right")
    game = doc.get("game", {})
    keys = [k for k in ("both_cartoon", "both_real", "face_only_cartoon", "face_only_real") if k in game]
    vals = [game[k]["success"] for k in keys]
    err = np.array([[game[k]["success"] - game[k]["success_ci95"][0] for k in keys],
                    [game[k]["success_ci95"][1] - game[k]["success"] for k in keys]])  # fmt: skip
    ax[1].bar(range(len(keys)), vals, yerr=err if keys else None, capsize=3,
              color=["C0", "C1", "C0", "C1"][: len(keys)])  # fmt: skip
    ax[1].set_xticks(range(len(keys)), [k.replace("_", "\n", 1) for k in keys], fontsize=8)
    ax[1].set(ylim=(0, 1.05), ylabel="success", title="guessing game (thesis policy), 95 % CI")
    for a in ax:
        a.grid(axis="y", alpha=0.3)
    fig.suptitle("cartoon faces + cartoon CNN vs real FER2013 faces + real-camera CNN (same persons)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, required=True, help="FER2013 csv or image-folder tree")
    parser.add_argument("--split", default="PrivateTest", help="split whose photos the person shows")
    parser.add_argument("--persons", type=int, default=100, help="switching persons")
    parser.add_argument("--duration", type=float, default=60.0, help="switching recording length [s]")
    parser.add_argument("--clips", type=int, default=400, help="3 s fixed-mood clips")
    parser.add_argument("--episodes", type=int, default=100, help="game episodes per condition")
    parser.add_argument("--game-seed", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--skip-game", action="store_true")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    if min(args.persons, args.clips, args.episodes) < 1 or args.duration < 10:
        parser.error("--persons, --clips, --episodes must be >= 1 and --duration >= 10 s")
    args.out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    bank = RealFaceBank.from_fer2013(args.data, args.split)
    banks: dict[str, RealFaceBank | None] = {"cartoon": None, "real": bank}
    clfs = {"cartoon": FaceClassifier.load("synthetic", num_threads=1),
            "real": FaceClassifier.load("fer2013", num_threads=1)}  # fmt: skip
    doc: dict[str, Any] = {
        "command": " ".join([Path(sys.argv[0]).name, *(argv if argv is not None else sys.argv[1:])]),
        "config": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
        "bank": {"source": Path(args.data).name + f" ({args.split})", "images": len(bank)},
        "checkpoints": {c: Path(clf.meta["path"]).name for c, clf in clfs.items()},
        "source": source_state(),
        "platform": platform.platform(),
    }
    doc["mood"] = mood_part(args, banks, clfs)
    if not args.skip_game:
        doc["game"] = game_part(args, bank)
    doc["seconds"] = round(time.perf_counter() - t0, 1)
    write_text(args.out / "sim2real.json", json.dumps(doc, indent=2) + "\n")
    _plot(doc, args.out / "sim2real.png")
    print(f"done in {doc['seconds']:.0f} s; results in {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
