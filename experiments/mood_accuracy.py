"""Mood accuracy on held-out synthetic persons: the thesis HMM and the evidence-fusion option.

Held-out persons (``perception.synthetic.SyntheticPerson``, fresh random bodies and faces drawn from
``--seed``, expressiveness from the person's default distribution; the shipped face CNN was trained on other
random faces) give a skeleton stream and a stream of 48x48 face images. The body states are decoded from
the skeleton frames (``perception.states.body_states``) and the face images are classified by the shipped
CNN, one face per 100 ms step (as ``MoodEstimator`` does by default); the person renders only the face
frames that are classified (``face_frame_stride``, 3 = the first 30 Hz frame of each step), which gives the
same images as rendering all frames and classifying one per step, at a third of the cost. Two settings:

* **Switching**: ``--persons`` persons of ``--duration`` s whose mood switches every 5-20 s: share of steps
  where the *filtered* mood is right, excluding 1 s after each switch (target 0.90), and the same for the
  Viterbi path over the whole recording.
* **Clips**: ``--clips`` fixed-mood clips of 3 s, each a fresh person: share of clips whose *Viterbi* path is
  right on the majority of steps (target 0.97).

Models: ``thesis`` (``MoodHMM``: face -> transition matrix, Eq. 3-5..3-8; the default of ``MoodEstimator``)
and ``fusion`` (``MoodFusionHMM``: face group as a second observation, tempered emissions, sticky chain;
``MoodEstimator(model="fusion")``), each with both channels, body only and face only. The thesis model also
runs with a sticky 0.99 prior for body only, with the face generator's own scores instead of the CNN
(isolates the CNN) and with the generator's intended body states instead of the decoded ones (isolates
skeleton -> states). The fusion model uses its shipped defaults (``fusion_counted``: the counted refit, both
channels, on the same data, for a paired comparison); the script also refits them on
``--train-persons`` separate training persons, once by counting (``MoodFusionHMM.fit``) and once with
calibrated tempering weights (``MoodFusionHMM.fit(calibrate=True)``: the weights that maximise the filtered
log-likelihood of the true moods on the training persons; the held-out persons and clips are never used),
and prints both (``--use-fit`` / ``--use-calibrated`` evaluate with those instead of the shipped defaults).
``fusion_confidence`` is a third refit, paired with ``fusion`` on the same persons and clips: calibrated as
well, but its face symbol is (group, confidence bin), the top-class score split at ``--confidence-bins``
(default 0.9, 0.99, fixed before any held-out run; ``MoodFusionHMM(confidence_bins=...)``).
Per-mood accuracies compare with the thesis' 84.52 % (positive) and 86.20 % (negative) on real people;
accuracies by expressiveness tercile show who is hard to read.

Writes ``OUT/mood_accuracy.json`` (every number, the config and the command) and ``OUT/mood_accuracy.png``
(accuracies against the targets, and one person's timeline under both models).

Usage::

    flock /tmp/seamless-train.lock .venv/bin/python experiments/mood_accuracy.py \\
        --out experiments/results/mood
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
from tqdm import tqdm  # noqa: E402

from perception.estimator import MoodEstimate, MoodEstimator  # noqa: E402
from perception.face import FaceClassifier  # noqa: E402
from perception.hmm import MoodFusionHMM, MoodHMM  # noqa: E402
from perception.states import BodyStates, body_states  # noqa: E402
from perception.synthetic.person import SyntheticPerson  # noqa: E402
from perception.thesis import NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS  # noqa: E402

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results" / "mood"
TARGET_FILTERED = 0.90
TARGET_CLIPS = 0.97
THESIS = {"positive": 0.8452, "negative": 0.8620}
EXCLUDE_STEPS = 10  # 1 s after each switch
STICKY = np.array([[0.99, 0.01], [0.01, 0.99]])
FACE_FRAME_STRIDE = 3  # render the first 30 Hz frame of each 100 ms step: the one face per step classified
TERCILES = (0.0, 1 / 3, 2 / 3, 1.0)


def switch_mask(moods: np.ndarray, n: int) -> np.ndarray:
    """Steps counted by the switching metric: all but the first second after each switch."""
    keep = np.ones(n, dtype=bool)
    for s in np.flatnonzero(np.diff(moods[:n])) + 1:
        keep[s : s + EXCLUDE_STEPS] = False
    return keep


def record_person(
    seed: np.random.SeedSequence, moods: np.ndarray | None, n_steps: int, clf: FaceClassifier
) -> dict[str, Any]:
    """One person's streams, decoded body states and CNN-classified faces."""
    rng = np.random.default_rng(seed)
    person = SyntheticPerson(rng, face_images=True, face_scores=True, face_frame_stride=FACE_FRAME_STRIDE)
    if moods is None:
        moods = person.mood_timeline(n_steps)
    rec = person.record(moods)
    states = body_states(rec.skeleton)
    return {
        "rec": rec,
        "states": states,
        "cnn_faces": clf.classify(rec.faces),  # scores = the shipped CNN's, on the rendered images
        "moods": np.asarray(moods)[: len(states)],
        "expressiveness": person.traits.expressiveness,
    }


def intended_states(r: dict[str, Any]) -> BodyStates:
    st = r["states"]
    labels = st.labels.copy()
    m = min(len(st), len(r["rec"].states))
    labels[:m] = r["rec"].states[:m]
    return BodyStates(st.t, labels, labels >= 0, st.mobile, st.features)


def evaluate(r: dict[str, Any], estimators: dict[str, MoodEstimator]) -> dict[str, MoodEstimate]:
    """Every mode's estimate of one recording (CNN scores unless the mode says otherwise)."""
    out: dict[str, MoodEstimate] = {}
    for name, est in estimators.items():
        faces = r["rec"].faces if name == "generator_scores" else r["cnn_faces"]
        states = intended_states(r) if name == "intended_states" else r["states"]
        out[name] = est.estimate(states=states, faces=faces)
    return out


def cnn_quality(r: dict[str, Any], est: MoodEstimate) -> tuple[int, int, int]:
    """(frames classified, top-1 right, group right) against the shown expression of each step's face."""
    faces = r["rec"].faces
    step = np.floor((faces.t - est.t[0]) / 0.1 + 1e-6).astype(np.int64)
    has = est.face.any(axis=1)
    last = np.full(len(est), -1)
    ok = (step >= 0) & (step < len(est)) & faces.detected
    last[step[ok]] = np.flatnonzero(ok)
    sel = has & (last >= 0)
    shown = faces.labels[last[sel]].astype(np.int64)
    top = est.face[sel].argmax(axis=1)

    def group(c: np.ndarray) -> np.ndarray:
        return np.where(np.isin(c, POSITIVE_EMOTIONS), 0, np.where(np.isin(c, NEGATIVE_EMOTIONS), 1, 2))

    return int(sel.sum()), int((top == shown).sum()), int((group(top) == group(shown)).sum())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--persons", type=int, default=40, help="held-out switching persons")
    parser.add_argument("--duration", type=float, default=120.0, help="switching recording length [s]")
    parser.add_argument("--clips", type=int, default=1000, help="3 s fixed-mood clips (fresh person each)")
    parser.add_argument("--train-persons", type=int, default=20, help="persons for MoodFusionHMM.fit")
    parser.add_argument("--window", type=int, default=10, help="thesis face window [100 ms steps]")
    parser.add_argument("--use-fit", action="store_true", help="evaluate the fusion model refitted here")
    parser.add_argument(
        "--use-calibrated", action="store_true", help="evaluate the refit with calibrated tempering weights"
    )
    parser.add_argument("--plot-only", action="store_true",
                        help="redraw OUT/mood_accuracy.png from OUT/mood_accuracy.json (no accuracy is re-measured)")  # fmt: skip
    parser.add_argument(
        "--confidence-bins",
        default="0.9,0.99",
        help="comma-separated top-class score edges of the fusion_confidence refit (symbol = group, bin)",
    )
    args = parser.parse_args(argv)
    if args.plot_only:
        return _plot_only(args.out)
    try:
        conf_edges = tuple(float(x) for x in args.confidence_bins.split(",") if x.strip())
    except ValueError:
        parser.error(f"--confidence-bins must be comma-separated numbers, got {args.confidence_bins!r}")
    if min(args.persons, args.clips, args.train_persons) < 1 or args.duration < 10:
        parser.error("--persons, --clips, --train-persons must be >= 1 and --duration >= 10 s")
    if args.use_fit and args.use_calibrated:
        parser.error("--use-fit and --use-calibrated exclude each other")
    t_start = time.perf_counter()
    clf = FaceClassifier.load("synthetic", num_threads=1)
    root = np.random.SeedSequence(args.seed)
    s_train, s_test, s_clips = root.spawn(3)
    n_steps = int(round(args.duration / 0.1))

    train = [
        record_person(seed, None, n_steps, clf)
        for seed in tqdm(s_train.spawn(args.train_persons), desc="training persons (fusion fit)")
    ]
    shipped = MoodFusionHMM()
    # The fit sees the same inputs as the estimator: decoded states, one CNN face row per step.
    rows = [MoodEstimator(shipped).estimate(states=r["states"], faces=r["cnn_faces"]).face for r in train]
    train_obs, train_moods = [r["states"].labels for r in train], [r["moods"] for r in train]
    fitted = MoodFusionHMM.fit(train_obs, rows, train_moods)
    calibrated = MoodFusionHMM.fit(train_obs, rows, train_moods, calibrate=True)
    fusion = fitted if args.use_fit else calibrated if args.use_calibrated else shipped
    conf_fit = MoodFusionHMM.fit(train_obs, rows, train_moods, calibrate=True, confidence_bins=conf_edges)

    thesis = MoodHMM(window=args.window)
    estimators = {
        "thesis": MoodEstimator(thesis),
        "thesis_body_only": MoodEstimator(thesis, use_face=False),
        "thesis_body_only_sticky": MoodEstimator(thesis, use_face=False, fallback_transitions=STICKY),
        "thesis_face_only": MoodEstimator(thesis, use_body=False),
        "generator_scores": MoodEstimator(thesis),
        "intended_states": MoodEstimator(thesis),
        "fusion": MoodEstimator(fusion),
        "fusion_body_only": MoodEstimator(fusion, use_face=False),
        "fusion_face_only": MoodEstimator(fusion, use_body=False),
        # The counted refit (run-length weights) on both channels, paired with "fusion" on the same data.
        "fusion_counted": MoodEstimator(fitted),
        # Calibrated refit with (group, confidence bin) face symbols, paired with "fusion" on the same data.
        "fusion_confidence": MoodEstimator(conf_fit),
    }
    modes = list(estimators)
    sw: dict[str, dict[str, list[float]]] = {
        m: {"filtered": [], "viterbi": [], "pos": [], "neg": []} for m in modes
    }
    cnn = np.zeros(3, dtype=np.int64)
    agree, expr_sw = [], []
    example = None
    for i, seed in enumerate(tqdm(s_test.spawn(args.persons), desc="held-out switching persons")):
        r = record_person(seed, None, n_steps, clf)
        outs = evaluate(r, estimators)
        st, rec = r["states"], r["rec"]
        m_ = min(len(st), len(rec.states))
        agree.append(float(np.mean(st.labels[:m_] == rec.states[:m_])))
        expr_sw.append(r["expressiveness"])
        cnn += np.array(cnn_quality(r, outs["thesis"]))
        for m, est in outs.items():
            n = len(est)
            moods = r["moods"][:n]
            keep = switch_mask(moods, n)
            right = est.mood == moods
            sw[m]["filtered"].append(float(right[keep].mean()))
            sw[m]["viterbi"].append(float((est.path == moods)[keep].mean()))
            sw[m]["pos"].append(float(right[keep & (moods == 0)].mean()))
            sw[m]["neg"].append(float(right[keep & (moods == 1)].mean()))
        if i == 0:
            example = _example_doc(outs["thesis"], outs["fusion"], r["moods"][: len(outs["thesis"])],
                                   r["expressiveness"])  # fmt: skip

    clips: dict[str, dict[str, list[float]]] = {m: {"viterbi": [], "filtered": [], "mood": []} for m in modes}
    expr_clips = []
    for i, seed in enumerate(tqdm(s_clips.spawn(args.clips), desc="3 s clips")):
        mood = i % 2
        r = record_person(seed, np.full(30, mood), 30, clf)
        outs = evaluate(r, estimators)
        expr_clips.append(r["expressiveness"])
        cnn += np.array(cnn_quality(r, outs["thesis"]))
        for m, est in outs.items():
            clips[m]["viterbi"].append(float(np.mean(est.path == mood) > 0.5))
            clips[m]["filtered"].append(float(np.mean(est.mood == mood) > 0.5))
            clips[m]["mood"].append(mood)

    e_sw, e_cl = np.array(expr_sw), np.array(expr_clips)
    edges = np.quantile(np.concatenate([e_sw, e_cl]), TERCILES)
    summary: dict[str, Any] = {}
    for m in modes:
        cm = np.array(clips[m]["mood"])
        cv = np.array(clips[m]["viterbi"])
        f = np.array(sw[m]["filtered"])
        by_expr = {}
        for k in range(3):
            lo, hi = edges[k], edges[k + 1]
            in_sw = (e_sw >= lo) & ((e_sw <= hi) if k == 2 else (e_sw < hi))
            in_cl = (e_cl >= lo) & ((e_cl <= hi) if k == 2 else (e_cl < hi))
            by_expr[f"{lo:.2f}-{hi:.2f}"] = {
                "switching_filtered": float(f[in_sw].mean()) if in_sw.any() else None,
                "clips_viterbi_majority": float(cv[in_cl].mean()) if in_cl.any() else None,
            }
        summary[m] = {
            "switching_filtered": float(f.mean()),
            "switching_filtered_per_person_min": float(f.min()),
            "switching_viterbi": float(np.mean(sw[m]["viterbi"])),
            "switching_filtered_positive": float(np.nanmean(sw[m]["pos"])),
            "switching_filtered_negative": float(np.nanmean(sw[m]["neg"])),
            "clips_viterbi_majority": float(cv.mean()),
            "clips_viterbi_majority_positive": float(cv[cm == 0].mean()),
            "clips_viterbi_majority_negative": float(cv[cm == 1].mean()),
            "clips_filtered_majority": float(np.mean(clips[m]["filtered"])),
            "by_expressiveness_tercile": by_expr,
        }
    diagnosis = {
        "cnn_frames": int(cnn[0]),
        "cnn_top1_vs_shown": float(cnn[1] / max(cnn[0], 1)),
        "cnn_group_vs_shown": float(cnn[2] / max(cnn[0], 1)),
        "body_states_agreement": float(np.mean(agree)),
        "expressiveness_switching_persons": e_sw.round(3).tolist(),
        "expressiveness_mean_clips": float(e_cl.mean()),
    }

    def params(h: MoodFusionHMM) -> dict[str, Any]:
        return {
            "face_emissions": h.face_emissions_.round(4).tolist(),
            "body_weight": h.body_weight,
            "face_weight": h.face_weight,
            "switch_prob": h.switch_prob,
            "confidence_bins": list(h.confidence_bins),
        }

    results = {
        "command": " ".join([Path(sys.argv[0]).name, *(argv if argv is not None else sys.argv[1:])]),
        "config": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
        "face_frame_stride": FACE_FRAME_STRIDE,
        "targets": {"switching_filtered": TARGET_FILTERED, "clips_viterbi_majority": TARGET_CLIPS},
        "thesis_real_people": THESIS,
        "fusion_parameters": {
            "evaluated": params(fusion),
            "shipped": params(shipped),
            "fitted": params(fitted),
            "calibrated": params(calibrated),
            "calibration": calibrated.fit_info_,
            "confidence": params(conf_fit),
            "confidence_calibration": conf_fit.fit_info_,
        },
        "summary": summary,
        "diagnosis": diagnosis,
        "per_person": {m: sw[m] for m in modes},
        "per_clip_viterbi_majority": {m: [int(v) for v in clips[m]["viterbi"]] for m in modes},
        "example": example,
        "machine": {"python": platform.python_version()},
        "seconds": time.perf_counter() - t_start,
    }
    results["intervals_95"] = intervals(results)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "mood_accuracy.json").write_text(json.dumps(results, indent=2))
    _plot(results, example, args.out / "mood_accuracy.png")

    print(f"held-out: {args.persons} switching persons x {args.duration:.0f} s, {args.clips} clips of 3 s")
    print(f"{'mode':<24} {'filtered':>9} {'(min)':>6} {'viterbi':>8} {'pos':>6} {'neg':>6} {'clips':>6}")
    for m in modes:
        s = summary[m]
        print(
            f"{m:<24} {s['switching_filtered']:9.3f} {s['switching_filtered_per_person_min']:6.3f} "
            f"{s['switching_viterbi']:8.3f} {s['switching_filtered_positive']:6.3f} "
            f"{s['switching_filtered_negative']:6.3f} {s['clips_viterbi_majority']:6.3f}"
        )
    print(f"targets: filtered >= {TARGET_FILTERED}, clips >= {TARGET_CLIPS}; thesis (real people) {THESIS}")
    print("by expressiveness tercile (filtered / clips):")
    for m in ("thesis", "fusion", "fusion_face_only", "fusion_body_only"):
        cells = [
            f"{k}: {v['switching_filtered']:.3f} / {v['clips_viterbi_majority']:.3f}"
            for k, v in summary[m]["by_expressiveness_tercile"].items()
            if v["switching_filtered"] is not None and v["clips_viterbi_majority"] is not None
        ]
        print(f"  {m:<22} " + "   ".join(cells))
    print(
        f"CNN on the classified frames: top-1 {diagnosis['cnn_top1_vs_shown']:.3f}, group "
        f"{diagnosis['cnn_group_vs_shown']:.3f} ({diagnosis['cnn_frames']} frames); body states agree "
        f"with the intended ones at {diagnosis['body_states_agreement']:.3f} of the steps"
    )
    a, b = np.array(clips["fusion"]["viterbi"]), np.array(clips["fusion_counted"]["viterbi"])
    print(
        f"clips, fusion vs fusion_counted (same clips): {int((a > b).sum())} right only with the evaluated "
        f"fusion model, {int((b > a).sum())} right only with the counted refit"
    )
    c = np.array(clips["fusion_confidence"]["viterbi"])
    print(
        f"clips, fusion vs fusion_confidence (same clips): {int((a > c).sum())} right only with the "
        f"evaluated fusion model, {int((c > a).sum())} right only with the confidence-binned refit"
    )
    print(f"fusion model evaluated: {params(fusion)}")
    print(f"refitted on {args.train_persons} training persons: {params(fitted)}")
    info = calibrated.fit_info_ or {}
    ll0, ll1 = info.get("log_lik_counted", float("nan")), info.get("log_lik", float("nan"))
    print(
        f"calibrated on the same training persons: {params(calibrated)} (mean filtered log-likelihood per "
        f"step {ll0:.4f} counted -> {ll1:.4f})"
    )
    ci = conf_fit.fit_info_ or {}
    cl0, cl1 = ci.get("log_lik_counted", float("nan")), ci.get("log_lik", float("nan"))
    print(
        f"confidence-binned refit (edges {conf_edges}), calibrated on the training persons: "
        f"{params(conf_fit)} (log-likelihood per step {cl0:.4f} counted -> {cl1:.4f})"
    )
    print(f"wrote {args.out / 'mood_accuracy.json'} and {args.out / 'mood_accuracy.png'}")
    return 0


def intervals(results: dict[str, Any]) -> dict[str, dict[str, list[float]]]:
    """95 % intervals of each mode's accuracies, from the per-person and per-clip values of a results file.

    Switching (filtered and Viterbi): Student-t interval of the mean over the persons (each person one value).
    Clips: Wilson score interval of the share of clips right.
    """
    from envs.rollout import wilson_interval
    from seamless_sim.stats import t_interval

    out: dict[str, dict[str, list[float]]] = {}
    for m in results["summary"]:
        cells: dict[str, list[float]] = {}
        for key in ("filtered", "viterbi"):
            cells[f"switching_{key}"] = t_interval(results["per_person"][m][key])
        clips = results["per_clip_viterbi_majority"][m]
        cells["clips_viterbi_majority"] = wilson_interval(int(sum(clips)), len(clips))
        out[m] = cells
    return out


def example_timeline(results: dict[str, Any]) -> dict[str, Any] | None:
    """The first held-out switching person's timeline under the thesis and fusion models.

    Recomputed from the results file's seed for files that predate storing it; None when the file's fusion
    model was a refit (``--use-fit`` / ``--use-calibrated``), which only a full run reproduces.
    """
    if "example" in results:
        return results["example"]
    cfg = results["config"]
    if cfg.get("use_fit") or cfg.get("use_calibrated"):
        return None
    clf = FaceClassifier.load("synthetic", num_threads=1)
    _, s_test, _ = np.random.SeedSequence(cfg["seed"]).spawn(3)
    r = record_person(s_test.spawn(cfg["persons"])[0], None, int(round(cfg["duration"] / 0.1)), clf)
    est_t = MoodEstimator(MoodHMM(window=cfg["window"])).estimate(states=r["states"], faces=r["cnn_faces"])
    est_f = MoodEstimator(MoodFusionHMM()).estimate(states=r["states"], faces=r["cnn_faces"])
    return _example_doc(est_t, est_f, r["moods"][: len(est_t)], r["expressiveness"])


def _example_doc(est_t: MoodEstimate, est_f: MoodEstimate, moods: np.ndarray, expr: float) -> dict[str, Any]:
    return {
        "t": np.round(est_f.t, 4).tolist(),
        "p_positive_thesis": np.round(est_t.p_positive, 5).tolist(),
        "p_positive_fusion": np.round(est_f.p_positive, 5).tolist(),
        "true_mood": [int(v) for v in moods],
        "expressiveness": float(expr),
    }


def _plot(results: dict[str, Any], example: dict[str, Any] | None, path: Path) -> None:
    """Accuracies with 95 % intervals against the targets (axis from 0), and one person's timeline."""
    summary = results["summary"]
    ci = intervals(results)
    n_persons = len(next(iter(results["per_person"].values()))["filtered"])
    n_clips = len(next(iter(results["per_clip_viterbi_majority"].values())))
    fig, axes = plt.subplots(2, 1, figsize=(12, 8.2), gridspec_kw={"height_ratios": [1.35, 1]})
    modes = list(summary)
    x = np.arange(len(modes))
    w = 0.27
    ax = axes[0]
    for dx, key, label in (
        (-w, "switching_filtered", f"switching persons ({n_persons}): online filter right"),
        (0.0, "switching_viterbi", f"switching persons ({n_persons}): Viterbi path right"),
        (w, "clips_viterbi_majority", f"3 s fixed-mood clips ({n_clips}): Viterbi right on most steps"),
    ):
        y = np.array([summary[m][key] for m in modes])
        lo = y - np.array([ci[m][key][0] for m in modes])
        hi = np.array([ci[m][key][1] for m in modes]) - y
        ax.bar(x + dx, y, w, yerr=[lo, hi], capsize=2, error_kw={"lw": 0.8}, label=label)
    ax.axhline(TARGET_FILTERED, color="tab:blue", ls="--", lw=1, label=f"target, online filter: {TARGET_FILTERED}")
    ax.axhline(TARGET_CLIPS, color="tab:green", ls="--", lw=1, label=f"target, clips: {TARGET_CLIPS}")
    ax.axhline(0.5, color="k", lw=0.8, ls=":", label="chance: 0.5")
    ax.set_xticks(x, [m.replace("_", "\n") for m in modes], fontsize=7)
    ax.set_xlabel("mood model (thesis: face sets the transitions; fusion: face as a second observation) and input",
                  fontsize=8)  # fmt: skip
    ax.set_ylim(0.0, 1.05)
    ax.set_ylabel("share right (accuracy)")
    ax.legend(fontsize=7, ncol=2, loc="lower right", framealpha=0.95)
    ax.set_title("Mood accuracy on held-out synthetic persons (skeleton frames, face images through the CNN)\n"
                 "bars: 95 % intervals (Student t over persons; Wilson over clips); switching: the first second "
                 "after each switch is left out", fontsize=9)  # fmt: skip
    ax = axes[1]
    if example is not None:
        t = np.asarray(example["t"])
        ax.plot(t, example["p_positive_thesis"], color="tab:purple", lw=0.8, alpha=0.8,
                label="thesis model: P(positive)")  # fmt: skip
        ax.plot(t, example["p_positive_fusion"], color="tab:orange", lw=1.2, label="fusion model: P(positive)")
        ax.step(t, 1 - np.asarray(example["true_mood"]), where="post", color="tab:green", lw=2, alpha=0.4,
                label="true mood (1 = positive, 0 = negative)")  # fmt: skip
        ax.set_ylim(-0.05, 1.05)
        ax.legend(fontsize=7, loc="upper right", framealpha=0.95)
        ax.set_title(f"first held-out switching person (both channels, expressiveness "
                     f"{example['expressiveness']:.2f})", fontsize=9)  # fmt: skip
    else:
        ax.text(0.5, 0.5, "example timeline not available for a refitted fusion model", ha="center",
                transform=ax.transAxes)  # fmt: skip
    ax.set_xlabel("time in the recording [s]")
    ax.set_ylabel("P(positive mood)")
    fig.tight_layout()
    from perception.io import atomic_write

    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=110)
    plt.close(fig)


def _plot_only(out: Path) -> int:
    source = out / "mood_accuracy.json"
    try:
        results = json.loads(source.read_text())
    except (OSError, ValueError) as exc:
        print(f"mood_accuracy.py: error: cannot read {source}: {exc}", file=sys.stderr)
        return 2
    _plot(results, example_timeline(results), out / "mood_accuracy.png")
    print(f"redrew {out / 'mood_accuracy.png'} from {source}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
