r"""The guessing game with composite real persons: recorded mocap bodies and FER2013 photos of the shown mood.

Usage::

    flock /tmp/seamless-train.lock .venv/bin/python experiments/game_real_persons.py \\
        --bandai /work/data/bandai/dataset-1 --fer /work/data/fer2013 [--episodes 60] [--seed 0]

The game's person (``Seamless/GuessingGame-v0``, the thesis policy ``envs.policies.ThesisPolicy``) shows real
FER2013 photographs of its expressions (``real_faces``, read by the shipped real-camera face CNN) and, instead
of the synthetic body, plays back recorded Bandai Namco Research Motiondataset 1 clips of the shown mood's
valence (``real_bodies``: happy -> positive; sad, angry -> negative; cut at each mood switch). Bodies: the
corpus index's ``test`` contents (``experiments/data/body_corpus.json``); faces: PrivateTest (FER2013
``test/``). Nothing was chosen on them here: the estimators are the shipped ones.

Cells (episode ``i`` has seed ``--seed + i`` in every cell, so the persons, their faces, preferences and
reactions are the same in all; only the body source and the estimator differ):

* ``synthetic_body``: the synthetic body (the game as shipped with ``real_faces``), the default estimator
  (the thesis' model and body table);
* ``real_body``: recorded bodies, the default estimator;
* ``real_body_fitted``: recorded bodies, the thesis' model with the body table fitted on the training
  contents (``emission_set("bandai_fitted")``), put in place of the env's estimator at each reset;
* ``real_body_fusion_fitted``: recorded bodies, the evidence-fusion model (shipped weights) with the fitted
  table;
* ``synthetic_body_fitted``, ``synthetic_body_fusion_fitted``: the same two estimators on the synthetic body;
* ``face_only``: the body channel off (the body source does not matter then).

The env exposes no way to give the learned body network's evidence to its estimator (the estimator computes
body states itself), so the network is not a cell. Writes ``OUT/game_real_persons.json`` and ``.png``.
Data: Bandai Namco Research Motiondataset (CC BY-NC 4.0, (c) 2022 Bandai Namco Research Inc.) and FER2013;
nothing from either is written out.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from seamless_sim.scripting import fail, markdown_table, run_config, write_results  # noqa: E402

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results" / "game_real_persons"
CORPUS = HERE / "data" / "body_corpus.json"
CELLS = ("synthetic_body", "real_body", "synthetic_body_fitted", "real_body_fitted",
         "synthetic_body_fusion_fitted", "real_body_fusion_fitted", "face_only")  # fmt: skip
LABELS = {
    "synthetic_body": "synthetic body\nthesis table",
    "real_body": "real body\nthesis table",
    "synthetic_body_fitted": "synthetic body\nfitted table",
    "real_body_fitted": "real body\nfitted table",
    "synthetic_body_fusion_fitted": "synthetic body\nfusion + fitted",
    "real_body_fusion_fitted": "real body\nfusion + fitted",
    "face_only": "face only",
}


def wilson(k: int, n: int) -> list[float]:
    """95 % Wilson score interval of ``k`` successes in ``n > 0`` trials."""
    p, z = k / n, 1.959963984540054
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return [max(0.0, centre - half), min(1.0, centre + half)]


def time_stats(times: list[float], seed: int) -> dict[str, Any]:
    """Mean (95 % t-interval) and median (95 % percentile bootstrap, 4000 resamples) of decision times [s]."""
    from seamless_sim import stats

    t = np.asarray(times, dtype=float)
    out: dict[str, Any] = {"n": int(t.size), "mean_s": None, "mean_ci95_s": None, "median_s": None,
                           "median_ci95_s": None}  # fmt: skip
    if t.size:
        out["mean_s"], out["median_s"] = float(t.mean()), float(np.median(t))
    if t.size >= 2:
        half = float(stats.t_ppf(0.975, t.size - 1)) * float(t.std(ddof=1)) / math.sqrt(t.size)
        out["mean_ci95_s"] = [out["mean_s"] - half, out["mean_s"] + half]
        rng = np.random.default_rng(seed)
        med = np.median(t[rng.integers(t.size, size=(4000, t.size))], axis=1)
        out["median_ci95_s"] = [float(np.percentile(med, 2.5)), float(np.percentile(med, 97.5))]
    return out


def make_env(cell: str, real_bodies: Any, faces: Any) -> Any:
    """The cell's env: the game with real faces, the cell's body source, and (by a wrapper) its estimator."""
    import gymnasium as gym

    import envs  # noqa: F401  (registers the ids)
    from perception.estimator import MoodEstimator
    from perception.hmm import MoodFusionHMM, MoodHMM, emission_set

    kwargs: dict[str, Any] = {"real_faces": faces}
    if cell.startswith("real_body") or cell == "face_only":
        kwargs["real_bodies"] = real_bodies
    if cell == "face_only":
        kwargs["use_body"] = False
    env = gym.make("Seamless/GuessingGame-v0", **kwargs)
    if not cell.endswith("_fitted"):
        return env
    fitted = emission_set("bandai_fitted").table

    class Estimator(gym.Wrapper):
        """Puts the cell's estimator in place of the env's after each reset (before any stream reaches it)."""

        def reset(self, **kw: Any) -> Any:
            out = self.env.reset(**kw)
            s = self.env.unwrapped.senses
            hmm = MoodFusionHMM(body_emissions=fitted) if "fusion" in cell else MoodHMM(emissions=fitted)
            s.estimator = MoodEstimator(hmm=hmm, classifier=s.face_classifier, use_body=s.use_body,
                                        use_face=s.use_face, face_stride=s.face_stride, t0=0.0)  # fmt: skip
            return out

    return Estimator(env)


def run_cell(cell: str, args: argparse.Namespace, real_bodies: Any, faces: Any) -> dict[str, Any]:
    """Play the cell's episodes; per-episode results and the summary."""
    from tqdm import tqdm

    from envs.rollout import EpisodeSpec, run_episode

    env = make_env(cell, real_bodies, faces)
    results = []
    t0 = time.perf_counter()
    try:
        for i in tqdm(range(args.episodes), desc=cell, disable=args.quiet):
            results.append(run_episode(EpisodeSpec(seed=args.seed + i, policy="thesis"), env=env))
    finally:
        env.close()
    wall = time.perf_counter() - t0
    n = len(results)
    k = sum(r.success for r in results)
    missed = sum(r.outcome == "missed" for r in results)
    times = [float(r.decision_time) for r in results if r.decision_time is not None]
    return {
        "cell": cell,
        "episodes": n,
        "success": k / n,
        "success_ci95": wilson(k, n),
        "missed": missed / n,
        "missed_ci95": wilson(missed, n),
        "truncated": int(sum(r.truncated for r in results)),
        "outcomes": {o: sum(str(r.outcome) == o for r in results) for o in ("A", "B", "missed", "None")},
        "decision_time": time_stats(times, args.seed),
        "wall_s": wall,
        "per_episode": [
            {
                "seed": r.seed,
                "preferred_box": r.preferred_box,
                "outcome": r.outcome,
                "success": bool(r.success),
                "decision_time_s": None if r.decision_time is None else round(float(r.decision_time), 2),
            }
            for r in results
        ],  # fmt: skip
    }


def _ci(ci: list[float] | None, digits: int) -> str:
    return "" if ci is None else f"[{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def paired(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """Successes of ``b`` against ``a`` on the same seeds: discordant counts and the exact McNemar p."""
    from scipy.stats import binomtest

    sa = [e["success"] for e in a["per_episode"]]
    sb = [e["success"] for e in b["per_episode"]]
    only_b = sum(y and not x for x, y in zip(sa, sb, strict=True))
    only_a = sum(x and not y for x, y in zip(sa, sb, strict=True))
    p = 1.0 if only_a + only_b == 0 else float(binomtest(only_b, only_a + only_b, 0.5).pvalue)
    return {"only_" + b["cell"]: only_b, "only_" + a["cell"]: only_a, "mcnemar_exact_p": p}


def plot(doc: dict[str, Any], path: Path) -> None:
    """Success and missed rates with Wilson intervals, decision time (mean, 95 % CI) per cell."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = [c for c in CELLS if c in doc["cells"]]
    res = [doc["cells"][c] for c in cells]
    x = np.arange(len(cells))
    fig, ax = plt.subplots(1, 2, figsize=(14, 4.6), dpi=100)
    for j, (key, name) in enumerate(
        (("success", "success (preferred box)"), ("missed", "missed (ball off the boxes)"))
    ):
        v = np.array([r[key] for r in res])
        ci = np.array([r[f"{key}_ci95"] for r in res])
        err = np.clip([v - ci[:, 0], ci[:, 1] - v], 0.0, None)  # Wilson bounds at 0 / 1 round to either side
        ax[0].bar(x + (j - 0.5) * 0.38, v, 0.38, yerr=err, capsize=3, label=name)
    ax[0].axhline(0.5, color="grey", ls=":", lw=1, label="chance (a guess)")
    ax[0].set(ylim=(0, 1.22), ylabel="share of games", title="outcome (95 % Wilson CI)")
    ax[0].set_xticks(x, [LABELS[c] for c in cells], fontsize=7)
    ax[0].legend(fontsize=8, loc="upper center", ncol=3)
    m = np.array([r["decision_time"]["mean_s"] or np.nan for r in res])
    ci = np.array([r["decision_time"]["mean_ci95_s"] or [np.nan, np.nan] for r in res])
    med = np.array([r["decision_time"]["median_s"] or np.nan for r in res])
    err = np.clip([m - ci[:, 0], ci[:, 1] - m], 0.0, None)
    ax[1].bar(x, m, 0.6, yerr=err, capsize=3, color="C2", label="mean (95 % t-CI)")
    ax[1].plot(x, med, "kD", ms=5, label="median")
    ax[1].set(ylabel="decision time [s] (game time of the release)", title="decision time, released games")
    ax[1].set_xticks(x, [LABELS[c] for c in cells], fontsize=7)
    ax[1].legend(fontsize=8)
    for a in ax:
        a.grid(axis="y", alpha=0.3)
    n = doc["cells"][cells[0]]["episodes"]
    fig.suptitle(f"guessing game, thesis policy, real FER2013 PrivateTest faces; bodies: test-split mocap or "
                 f"synthetic ({n} seeded games per cell)", fontsize=9)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run the cells, write the JSON and the figure, print a table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--bandai", type=Path, help="folder of the Bandai dataset-1 BVH files")
    parser.add_argument("--fer", type=Path, help="FER2013 csv or image-folder tree")
    parser.add_argument("--body-split", default="test", choices=("train", "validation", "test"))
    parser.add_argument("--face-split", default="PrivateTest")
    parser.add_argument("--episodes", type=int, default=60, help="games per cell")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first game")
    parser.add_argument("--cells", nargs="+", default=list(CELLS), choices=CELLS)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.add_argument("--plot-only", action="store_true", help="redraw the PNG and table from OUT's JSON")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be >= 1")
    if not args.plot_only and (args.bandai is None or args.fer is None):
        parser.error("--bandai and --fer are needed (except with --plot-only)")
    try:
        if args.plot_only:
            doc = json.loads((args.out / "game_real_persons.json").read_text())
            plot(doc, args.out / "game_real_persons.png")
            _print_table(doc)
            return 0
        import torch

        from perception.synthetic import RealFaceBank
        from perception.synthetic.recorded_body import RecordedBodyBank

        torch.set_num_threads(1)
        bodies = RecordedBodyBank.from_corpus(CORPUS, args.bandai, args.body_split)
        faces = RealFaceBank.from_fer2013(args.fer, args.face_split)
        doc: dict[str, Any] = {
            "config": run_config("game_real_persons.py", args, argv),
            "bodies": {
                "split": args.body_split,
                "clips": bodies.names,
                "valences": [int(v) for v in bodies.valences],
            },  # fmt: skip
            "faces": {"split": args.face_split, "photos": len(faces)},
            "cells": {},
        }
        args.out.mkdir(parents=True, exist_ok=True)
        for cell in args.cells:
            doc["cells"][cell] = run_cell(cell, args, bodies, faces)
            r = doc["cells"][cell]
            d = r["decision_time"]
            print(f"{cell}: success {r['success']:.3f} {_ci(r['success_ci95'], 3)}, "
                  f"missed {r['missed']:.3f}, decision mean {d['mean_s']} s, median {d['median_s']} s, "
                  f"{r['wall_s']:.0f} s wall", flush=True)  # fmt: skip
            write_results(args.out / "game_real_persons.json", doc)  # after every cell: a partial run is kept
        if "synthetic_body" in doc["cells"]:
            doc["paired_vs_synthetic_body"] = {
                c: paired(doc["cells"]["synthetic_body"], doc["cells"][c])
                for c in doc["cells"]
                if c != "synthetic_body"
            }
        write_results(args.out / "game_real_persons.json", doc)
        plot(doc, args.out / "game_real_persons.png")
    except Exception as exc:  # noqa: BLE001 - one line on stderr
        return fail("game_real_persons.py", exc)
    _print_table(doc)
    return 0


def _print_table(doc: dict[str, Any]) -> None:
    rows = []
    for c, r in doc["cells"].items():
        d = r["decision_time"]
        mean = "-" if d["mean_s"] is None else f"{d['mean_s']:.1f} {_ci(d['mean_ci95_s'], 1)}"
        median = "-" if d["median_s"] is None else f"{d['median_s']:.1f} {_ci(d['median_ci95_s'], 1)}"
        success = f"{r['success']:.3f} {_ci(r['success_ci95'], 2)}"
        rows.append([c, r["episodes"], success, f"{r['missed']:.3f}", r["truncated"], mean, median])
    print(markdown_table(["cell", "games", "success [95 % CI]", "missed", "truncated", "decision mean [s]",
                          "median [s]"], rows))  # fmt: skip
    for c, p in doc.get("paired_vs_synthetic_body", {}).items():
        print(f"paired vs synthetic_body, {c}: {p}")


if __name__ == "__main__":
    raise SystemExit(main())
