"""Mood accuracy of the HMM estimator on held-out synthetic persons (issue 3), with a per-component diagnosis.

Held-out persons (``perception.streams.person.SyntheticPerson``, fresh random bodies and faces drawn from
``--seed``; the shipped face CNN was trained on other random faces) give a skeleton stream and a stream of
48x48 face images. ``MoodEstimator`` decodes body states from the skeleton frames and classifies the face
images with the CNN (one face per 100 ms step), then runs the thesis HMM. Two settings:

* **Switching**: ``--persons`` persons of ``--duration`` s whose mood switches every 5-20 s: share of steps
  where the *filtered* mood is right, excluding 1 s after each switch (target 0.90), and the same for the
  Viterbi path over the whole recording.
* **Clips**: ``--clips`` fixed-mood clips of 3 s, each a fresh person: share of clips whose *Viterbi* path is
  right on the majority of steps (target 0.97).

Channels: both, body only (the thesis' 0.5/0.5 transitions without a face, and a sticky 0.99 prior for
comparison), face only (every body state missing). Per-mood accuracies compare with the thesis' 84.52 %
(positive) and 86.20 % (negative) on real people.

Diagnosis (which component limits the accuracy): the same persons with (a) the face generator's own
scores instead of the CNN (isolates the CNN), (b) the generator's intended body states instead of the
decoded ones (isolates skeleton -> states), (c) an *evidence-fusion reference*, a diagnostic HMM that treats
the face group (positive/negative/neutral, with its confidence) as a second observation instead of as the
transition matrix, with emission tables counted on ``--train-persons`` separate training persons and a
constant sticky prior: it shows what these streams support with another fusion rule. Also the CNN's
top-1 and group accuracy on the frames it classified, and the body-state agreement.

Writes ``OUT/mood_accuracy.json`` (every number, the config and the command) and ``OUT/mood_accuracy.png``
(accuracies against the targets, and one person's timeline).

Usage::

    flock /tmp/seamless-train.lock .venv/bin/python experiments/mood_accuracy.py \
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
from perception.mood import DiscreteHMM, MoodHMM  # noqa: E402
from perception.states import body_states  # noqa: E402
from perception.streams.person import SyntheticPerson  # noqa: E402
from perception.thesis import EMISSIONS, NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS  # noqa: E402

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results" / "mood"
TARGET_FILTERED = 0.90
TARGET_CLIPS = 0.97
THESIS = {"positive": 0.8452, "negative": 0.8620}
EXCLUDE_STEPS = 10  # 1 s after each switch
STICKY = np.array([[0.99, 0.01], [0.01, 0.99]])
_CONF_BINS = np.array([0.0, 0.4, 0.6, 0.8, 1.01])


def switch_mask(moods: np.ndarray, n: int) -> np.ndarray:
    """Steps counted by the switching metric: all but the first second after each switch."""
    keep = np.ones(n, dtype=bool)
    for s in np.flatnonzero(np.diff(moods[:n])) + 1:
        keep[s : s + EXCLUDE_STEPS] = False
    return keep


def face_symbols(face: np.ndarray) -> np.ndarray:
    """Evidence-fusion reference: face group x confidence bin per step, 0..9 (8 neutral, 9 no face)."""
    conf = face.max(axis=1)
    top = face.argmax(axis=1)
    b = np.clip(np.digitize(conf, _CONF_BINS) - 1, 0, 3)
    sym = np.where(np.isin(top, POSITIVE_EMOTIONS), b, np.where(np.isin(top, NEGATIVE_EMOTIONS), 4 + b, 8))
    return np.where(conf > 0, sym, 9)


def evidence_reference(train: list[dict[str, Any]], body_weight: float = 0.3) -> DiscreteHMM:
    """Diagnostic HMM: observation = (body state, face symbol), emissions P(body)^w * P(face | mood).

    P(face symbol | mood) is counted on the training persons (add-one smoothing); the body rows are the
    thesis' (down-weighted by ``body_weight`` because a body state is held for seconds, not drawn anew every
    100 ms); the transitions are a constant sticky prior.
    """
    counts = np.ones((2, 10))
    for r in train:
        np.add.at(counts, (r["moods"], face_symbols(r["est"].face)), 1)
    pf = counts / counts.sum(axis=1, keepdims=True)
    pb = np.concatenate([EMISSIONS**body_weight, np.ones((2, 1))], axis=1)  # column 10: body missing
    em = (pb[:, :, None] * pf[:, None, :]).reshape(2, -1)
    return DiscreteHMM([0.5, 0.5], em, STICKY)


def evidence_obs(est: MoodEstimate) -> np.ndarray:
    body = np.where(est.states < 0, 10, est.states)
    return body * 10 + face_symbols(est.face)


def record_person(seed: np.random.SeedSequence, moods: np.ndarray | None, n_steps: int) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    person = SyntheticPerson(rng, face_images=True, face_scores=True)
    if moods is None:
        moods = person.mood_timeline(n_steps)
    rec = person.record(moods)
    return {"rec": rec, "moods": moods, "expressiveness": person.traits.expressiveness}


def evaluate(
    r: dict[str, Any], estimators: dict[str, MoodEstimator], ref: DiscreteHMM | None
) -> dict[str, Any]:
    """Every mode's estimate of one recording (CNN on images unless the mode says otherwise)."""
    rec = r["rec"]
    states = body_states(rec.skeleton)
    out: dict[str, Any] = {}
    for name, est in estimators.items():
        if name == "intended_states":
            from perception.states import BodyStates

            labels = states.labels.copy()
            m = min(len(states), len(rec.states))
            labels[:m] = rec.states[:m]
            valid = labels >= 0
            intended = BodyStates(states.t, labels, valid, states.mobile, states.features)
            out[name] = est.estimate(states=intended, faces=rec.faces)
        else:
            out[name] = est.estimate(states=states, faces=rec.faces)
    if ref is not None:
        base = out["both"]
        obs = evidence_obs(base)
        p = ref.filter_proba(obs)[:, 0]
        out["evidence_reference"] = MoodEstimate(base.t, base.states, base.face, p, ref.viterbi(obs))
    m = min(len(states), len(rec.states))
    r["states_agreement"] = float(np.mean(states.labels[:m] == rec.states[:m]))
    return out


def cnn_quality(r: dict[str, Any], est: MoodEstimate) -> tuple[int, int, int]:
    """(frames classified, top-1 right, group right) against the shown expression of each step's face."""
    faces = r["rec"].faces
    step = np.floor((faces.t - est.t[0]) / 0.1 + 1e-6).astype(np.int64)
    has = est.face.any(axis=1)
    # The classified frame is the step's last detected one; its shown class is in faces.labels.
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
    parser.add_argument("--persons", type=int, default=20, help="held-out switching persons")
    parser.add_argument("--duration", type=float, default=120.0, help="switching recording length [s]")
    parser.add_argument("--clips", type=int, default=200, help="3 s fixed-mood clips (fresh person each)")
    parser.add_argument("--train-persons", type=int, default=8, help="persons for the reference tables")
    parser.add_argument("--window", type=int, default=10, help="face window [100 ms steps]")
    args = parser.parse_args(argv)
    if min(args.persons, args.clips, args.train_persons) < 1 or args.duration < 10:
        parser.error("--persons, --clips, --train-persons must be >= 1 and --duration >= 10 s")
    t_start = time.perf_counter()
    hmm = MoodHMM(window=args.window)
    estimators = {
        "both": MoodEstimator(hmm, use_given_scores=False),
        "body_only": MoodEstimator(hmm, use_face=False),
        "body_only_sticky": MoodEstimator(hmm, use_face=False, fallback_transitions=STICKY),
        "face_only": MoodEstimator(hmm, use_body=False, use_given_scores=False),
        "generator_scores": MoodEstimator(hmm, use_given_scores=True),
        "intended_states": MoodEstimator(hmm, use_given_scores=False),
    }
    root = np.random.SeedSequence(args.seed)
    s_train, s_test, s_clips = root.spawn(3)
    n_steps = int(round(args.duration / 0.1))

    train = []
    for seed in tqdm(s_train.spawn(args.train_persons), desc="training persons (reference tables)"):
        r = record_person(seed, None, n_steps)
        r["est"] = estimators["both"].estimate(r["rec"].skeleton, r["rec"].faces)
        r["moods"] = r["moods"][: len(r["est"])]
        train.append(r)
    ref = evidence_reference(train)

    modes = [*estimators, "evidence_reference"]
    sw: dict[str, dict[str, list[float]]] = {
        m: {"filtered": [], "viterbi": [], "pos": [], "neg": []} for m in modes
    }
    cnn = np.zeros(3, dtype=np.int64)
    agree = []
    example = None
    for i, seed in enumerate(tqdm(s_test.spawn(args.persons), desc="held-out switching persons")):
        r = record_person(seed, None, n_steps)
        outs = evaluate(r, estimators, ref)
        agree.append(r["states_agreement"])
        cnn += np.array(cnn_quality(r, outs["both"]))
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
            example = (outs["both"], r["moods"][: len(outs["both"])])

    clips: dict[str, dict[str, list[float]]] = {m: {"viterbi": [], "filtered": [], "mood": []} for m in modes}
    for i, seed in enumerate(tqdm(s_clips.spawn(args.clips), desc="3 s clips")):
        mood = i % 2
        r = record_person(seed, np.full(30, mood), 30)
        outs = evaluate(r, estimators, ref)
        cnn += np.array(cnn_quality(r, outs["both"]))
        for m, est in outs.items():
            clips[m]["viterbi"].append(float(np.mean(est.path == mood) > 0.5))
            clips[m]["filtered"].append(float(np.mean(est.mood == mood) > 0.5))
            clips[m]["mood"].append(mood)

    summary: dict[str, Any] = {}
    for m in modes:
        cm = np.array(clips[m]["mood"])
        cv = np.array(clips[m]["viterbi"])
        summary[m] = {
            "switching_filtered": float(np.mean(sw[m]["filtered"])),
            "switching_filtered_per_person_min": float(np.min(sw[m]["filtered"])),
            "switching_viterbi": float(np.mean(sw[m]["viterbi"])),
            "switching_filtered_positive": float(np.nanmean(sw[m]["pos"])),
            "switching_filtered_negative": float(np.nanmean(sw[m]["neg"])),
            "clips_viterbi_majority": float(cv.mean()),
            "clips_viterbi_majority_positive": float(cv[cm == 0].mean()),
            "clips_viterbi_majority_negative": float(cv[cm == 1].mean()),
            "clips_filtered_majority": float(np.mean(clips[m]["filtered"])),
        }
    diagnosis = {
        "cnn_frames": int(cnn[0]),
        "cnn_top1_vs_shown": float(cnn[1] / max(cnn[0], 1)),
        "cnn_group_vs_shown": float(cnn[2] / max(cnn[0], 1)),
        "body_states_agreement": float(np.mean(agree)),
    }
    results = {
        "command": " ".join([Path(sys.argv[0]).name, *(argv if argv is not None else sys.argv[1:])]),
        "config": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
        "targets": {"switching_filtered": TARGET_FILTERED, "clips_viterbi_majority": TARGET_CLIPS},
        "thesis_real_people": THESIS,
        "summary": summary,
        "diagnosis": diagnosis,
        "per_person": {m: sw[m] for m in modes},
        "machine": {"python": platform.python_version()},
        "seconds": time.perf_counter() - t_start,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "mood_accuracy.json").write_text(json.dumps(results, indent=2))
    _plot(summary, example, args.out / "mood_accuracy.png")

    print(f"held-out: {args.persons} switching persons x {args.duration:.0f} s, {args.clips} clips of 3 s")
    print(f"{'mode':<20} {'filtered':>9} {'(min)':>6} {'viterbi':>8} {'pos':>6} {'neg':>6} {'clips':>6}")
    for m in modes:
        s = summary[m]
        print(
            f"{m:<20} {s['switching_filtered']:9.3f} {s['switching_filtered_per_person_min']:6.3f} "
            f"{s['switching_viterbi']:8.3f} {s['switching_filtered_positive']:6.3f} "
            f"{s['switching_filtered_negative']:6.3f} {s['clips_viterbi_majority']:6.3f}"
        )
    print(f"targets: filtered >= {TARGET_FILTERED}, clips >= {TARGET_CLIPS}; thesis (real people) {THESIS}")
    print(
        f"CNN on the classified frames: top-1 {diagnosis['cnn_top1_vs_shown']:.3f}, group "
        f"{diagnosis['cnn_group_vs_shown']:.3f} ({diagnosis['cnn_frames']} frames); body states agree "
        f"with the intended ones at {diagnosis['body_states_agreement']:.3f} of the steps"
    )
    print(f"wrote {args.out / 'mood_accuracy.json'} and {args.out / 'mood_accuracy.png'}")
    return 0


def _plot(summary: dict[str, Any], example: Any, path: Path) -> None:
    fig, axes = plt.subplots(2, 1, figsize=(11, 7.5), gridspec_kw={"height_ratios": [1.2, 1]})
    modes = list(summary)
    x = np.arange(len(modes))
    w = 0.27
    ax = axes[0]
    ax.bar(x - w, [summary[m]["switching_filtered"] for m in modes], w, label="switching: filtered")
    ax.bar(x, [summary[m]["switching_viterbi"] for m in modes], w, label="switching: Viterbi")
    clip_acc = [summary[m]["clips_viterbi_majority"] for m in modes]
    ax.bar(x + w, clip_acc, w, label="3 s clips: Viterbi majority")
    ax.axhline(TARGET_FILTERED, color="tab:blue", ls="--", lw=1, label="target filtered 0.90")
    ax.axhline(TARGET_CLIPS, color="tab:green", ls="--", lw=1, label="target clips 0.97")
    ax.axhline(0.5, color="k", lw=0.5)
    ax.set_xticks(x, [m.replace("_", "\n") for m in modes], fontsize=8)
    ax.set_ylim(0.4, 1.0)
    ax.set_ylabel("accuracy")
    ax.legend(fontsize=7, ncol=3, loc="lower right")
    ax.set_title("Mood accuracy on held-out synthetic persons (face CNN on images unless noted)")
    if example is not None:
        est, moods = example
        ax = axes[1]
        ax.plot(est.t, est.p_positive, color="tab:purple", lw=1, label="filtered P(positive)")
        ax.step(est.t, 1 - est.path, where="post", color="k", lw=1, alpha=0.7, label="Viterbi (1 = positive)")
        ax.step(est.t, 1 - moods, where="post", color="tab:green", lw=2, alpha=0.4, label="true mood")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("mood")
        ax.set_ylim(-0.05, 1.05)
        ax.legend(fontsize=7, loc="upper right")
        ax.set_title("first held-out person (both channels)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
