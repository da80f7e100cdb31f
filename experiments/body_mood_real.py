r"""Body mood on real acted-emotion motion capture: the thesis' table, the fitted table and the learned network.

Usage::

    .venv/bin/python experiments/body_mood_real.py --bandai /work/data/bandai/dataset-1 \\
        --fer /work/data/fer2013 --out experiments/results/body_mood_real [--seed 0] [--repeats 10]

Needs ``experiments/results/body_mood_real/loco_net.json`` from ``experiments/train_body_mood.py --loco``.
Data: Bandai Namco Research Motiondataset 1 (CC BY-NC 4.0, (c) 2022 Bandai Namco Research Inc.), the clips of
``experiments/data/body_corpus.json``; FER2013 image folders (``test/`` = PrivateTest, ``validation/`` =
PublicTest), e.g. a checkout of RecepTahirGunlu/Duygu-Tanima. Nothing from either is written out.

Body only, on two held-out sets: the fixed split's ``test`` contents (shipped fitted table and network, both
fitted on ``train``), and leave-one-content-out over all ten emotional contents (each clip judged by a table
counted and a network trained without its content; the network's epochs and the table's smoothing were fixed
on the validation split). Tasks: happy vs sad, positive vs negative (happy vs sad + angry) and the four styles;
per clip (mean P over its steps) and per 100 ms step, with 95 % Wilson intervals and confusion matrices.

Face + body: composite persons, a real mocap body with a sequence of real FER2013 faces of the same valence
(happy for positive; angry, fear, sad for negative; a new photo every second) on the body's 100 ms clock; the
face CNN is the shipped real-camera checkpoint. Face only, body only, and fused (the thesis' model: face ->
transitions; and the evidence-fusion model, with its shipped weights and recalibrated on validation composites
= validation-split bodies + PublicTest faces). Test composites use test-split bodies and PrivateTest faces.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
import zlib
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import torch  # noqa: E402

from perception import MoodFusionHMM, MoodHMM, SkeletonSequence, body_states, read_skeleton  # noqa: E402
from perception.body_mood import BODY_CLASSES, BodyMoodModel, read_corpus, step_joints, windows  # noqa: E402
from perception.face import FaceClassifier  # noqa: E402
from perception.hmm import MISSING, emission_set  # noqa: E402
from perception.hmm.emission_sets import count_states, fit_emissions  # noqa: E402
from perception.io import write_text  # noqa: E402
from perception.streams.fer2013 import load_fer2013_folder  # noqa: E402
try:  # the noise model's module moved between releases
    from perception.synthetic.kinect_noise import KinectNoise, KinectNoiseProcess
except ImportError:  # pragma: no cover
    from perception.synthetic.kinect_noise import KinectNoise, KinectNoiseProcess  # noqa: E402
from perception.thesis import FER_CLASSES  # noqa: E402
from seamless_sim.provenance import source_state  # noqa: E402

EMOTIONAL = ("happy", "sad", "angry")
TASKS = {
    "happy_vs_sad": {"styles": {"happy": 0, "sad": 1}, "classes": ["positive", "negative"]},
    "positive_vs_negative": {
        "styles": {"happy": 0, "sad": 1, "angry": 1},
        "classes": ["positive", "negative"],
    },
    "four_styles": {"styles": {s: i for i, s in enumerate(BODY_CLASSES)}, "classes": list(BODY_CLASSES)},
}
FACE_POOLS = {0: ("happy",), 1: ("angry", "fear", "sad")}  # disgust left out: the folder copy is augmented
FACE_HOLD = 10  # steps each photo is shown (1 s)
ANCHORS = [
    {"method": "STEP (Bhattacharya et al. 2020)", "data": "Emotion-Gait, gait", "task": "4 classes", "accuracy": "0.88-0.89"},
    {"method": "ProxEmo (Narayanan et al. 2020)", "data": "Emotion-Gait, gait", "task": "4 classes", "accuracy": "0.824"},
    {"method": "MDT-GCN", "data": "Emotion-Gait, gait", "task": "4 classes", "accuracy": "0.901"},
    {"method": "Piana et al.", "data": "Kinect, 6 emotions", "task": "6 classes", "accuracy": "0.613 (human observers 0.619)"},
    {"method": "Li et al.", "data": "Kinect gait", "task": "angry vs neutral / happy vs neutral", "accuracy": "0.805 / 0.754"},
]  # fmt: skip


# ------------------------------------------------------------------------------------------------ data
def wilson_interval(k: int, n: int) -> list[float]:
    """95 % Wilson score interval ``[low, high]`` of ``k`` successes in ``n > 0`` trials."""
    p, z = k / n, 1.959963984540054
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return [centre - half, centre + half]


def with_kinect_noise(seq: SkeletonSequence, clip_id: str, seed: int) -> SkeletonSequence:
    """The clip plus the Kinect noise model fitted to real recordings, seeded by (seed, clip id).

    The same rule as ``train_body_mood.py --loco`` (seed = the network's seed, 0), so both see one noisy copy.
    """
    rng = np.random.default_rng([seed, zlib.crc32(clip_id.encode())])
    noise = KinectNoiseProcess(KinectNoise.fitted(), rng).sample(len(seq))
    return SkeletonSequence(seq.t, np.asarray(seq.xyz) + noise, seq.tracked)


def load_bodies(
    clips: list, root: Path, net: BodyMoodModel, noise_seed: int | None = None
) -> dict[str, dict]:
    """Per clip id: body-state labels and the shipped network's P (N, 4); failing files are reported.

    With ``noise_seed`` the clips get the fitted Kinect noise first (:func:`with_kinect_noise`).
    """
    out = {}
    for c in clips:
        try:
            seq = read_skeleton(c.path(root))
        except Exception as exc:  # noqa: BLE001 - a failing file is noted, the rest goes on
            print(f"skipped {c.id}: {exc}", file=sys.stderr)
            continue
        if noise_seed is not None:
            seq = with_kinect_noise(seq, c.id, noise_seed)
        st = body_states(seq)
        t, p = net.proba(seq)
        if len(t) != len(st) or not np.allclose(t, st.t):
            raise SystemExit(f"{c.id}: network steps and body-state steps differ")
        out[c.id] = {
            "clip": c,
            "labels": np.asarray(st.labels),
            "p_net": p,
            "valid_net": step_joints(seq).valid,
        }
    return out


def loco_net(bodies: dict, path: Path, key: str = "proba") -> dict[str, np.ndarray]:
    """Leave-one-content-out network probabilities per clip (N, 4), NaN on steps without a body.

    ``key``: ``"proba"`` (clean clips, valid steps only) or ``"proba_kinect_noise"`` (every step).
    """
    d = json.loads(path.read_text())
    out = {}
    for cid, b in bodies.items():
        if cid in d.get(key, {}):
            q = np.asarray(d[key][cid], dtype=np.float64)
            if key == "proba":
                p = np.full((len(b["labels"]), len(BODY_CLASSES)), np.nan)
                p[b["valid_net"]] = q
            else:
                p = q
            out[cid] = p
    return out


# ------------------------------------------------------------------------------------------------ models
def fitted_tables(bodies: dict, exclude_content: str | None, prov: dict) -> tuple[np.ndarray, np.ndarray]:
    """(2, 10) mood table and (4, 10) style table counted on core clips, leaving out one content."""
    cl = [b for b in bodies.values() if b["clip"].core and b["clip"].content != exclude_content]
    two = [b for b in cl if b["clip"].mood in ("positive", "negative")]
    c2 = count_states([b["labels"] for b in two], [0 if b["clip"].mood == "positive" else 1 for b in two])
    c4 = count_states([b["labels"] for b in cl], [BODY_CLASSES.index(b["clip"].style) for b in cl], n_moods=4)
    return fit_emissions(c2, prov["smoothing"]), fit_emissions(c4, prov["smoothing"])


def hmm_p(table: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Body-only filtered P(positive) per step, NaN where the step has no symbol."""
    p = MoodHMM(emissions=table).filter(labels)
    return np.where(labels >= 0, p, np.nan)


def style_post(table4: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Per-step posterior over the four styles from a (4, 10) table (uniform prior), NaN rows if no state."""
    p = np.full((len(labels), 4), np.nan)
    ok = labels >= 0
    e = table4[:, labels[ok]].T
    p[ok] = e / e.sum(1, keepdims=True)
    return p


def model_outputs(b: dict, table2: np.ndarray, table4: np.ndarray, p_net: np.ndarray) -> dict[str, dict]:
    """Per model: 'p2' (N,) P(positive) and optionally 'p4' (N, 4)."""
    lab = b["labels"]
    odds = emission_set("net_odds").table
    sym = BodyMoodModel.symbols(p_net)
    return {
        "thesis_table": {"p2": hmm_p(emission_set("thesis").table, lab)},
        "fitted_table": {"p2": hmm_p(table2, lab), "p4": style_post(table4, lab)},
        "network": {"p2": BodyMoodModel.p_positive(p_net), "p4": p_net},
        "network_via_hmm": {"p2": np.where(sym >= 0, MoodHMM(emissions=odds).filter(sym), np.nan)},
    }


# ------------------------------------------------------------------------------------------------ metrics
def rate(k: int, n: int) -> dict:
    return {
        "right": int(k),
        "n": int(n),
        "accuracy": k / n if n else None,
        "ci95": wilson_interval(k, n) if n else None,
    }


def score_task(items: list[tuple[int, np.ndarray]], n_classes: int) -> dict:
    """items: (truth, per-step probabilities) with P(positive) (N,) for two classes or (N, K) otherwise."""
    conf_clip = np.zeros((n_classes, n_classes), dtype=int)
    conf_step = np.zeros((n_classes, n_classes), dtype=int)
    for truth, p in items:
        if n_classes == 2:
            q = p[np.isfinite(p)]
            if not q.size:
                continue
            conf_clip[truth, int(q.mean() < 0.5)] += 1
            np.add.at(conf_step[truth], (q < 0.5).astype(int), 1)
        else:
            q = p[np.isfinite(p).all(1)]
            if not q.size:
                continue
            conf_clip[truth, int(q.mean(0).argmax())] += 1
            np.add.at(conf_step[truth], q.argmax(1), 1)
    out = {}
    for name, c in (("clips", conf_clip), ("steps", conf_step)):
        recall = [c[i, i] / c[i].sum() for i in range(n_classes) if c[i].sum()]
        out[name] = {**rate(int(np.trace(c)), int(c.sum())), "balanced_accuracy": float(np.mean(recall)),
                     "confusion": c.tolist()}  # fmt: skip
    return out


def mcnemar(a: np.ndarray, b: np.ndarray) -> dict:
    """Exact two-sided McNemar test of paired verdicts: ``a`` right where ``b`` wrong, and the reverse."""
    n01, n10 = int((a & ~b).sum()), int((~a & b).sum())
    n = n01 + n10
    k = min(n01, n10)
    p = min(1.0, 2 * sum(math.comb(n, i) for i in range(k + 1)) / 2**n) if n else 1.0
    return {"only_this_right": n01, "only_face_right": n10, "p_two_sided": p}


def evaluate(ids: list[str], bodies: dict, outputs: dict[str, dict[str, dict]]) -> dict:
    res: dict = {}
    for task, spec in TASKS.items():
        k = len(spec["classes"])
        for model in outputs[ids[0]]:
            key = "p2" if k == 2 else "p4"
            if key not in outputs[ids[0]][model]:
                continue
            items = [(spec["styles"][bodies[i]["clip"].style], outputs[i][model][key]) for i in ids
                     if bodies[i]["clip"].style in spec["styles"]]  # fmt: skip
            res.setdefault(task, {})[model] = score_task(items, k)
    return res


# ------------------------------------------------------------------------------------------------ composites
def face_bank(fer: Path, clf: FaceClassifier) -> dict[str, dict[int, np.ndarray]]:
    """FER scores of the pool images per split ('PrivateTest', 'PublicTest') and mood (0 pos, 1 neg)."""
    data = load_fer2013_folder(fer, progress=True)
    out: dict[str, dict[int, np.ndarray]] = {}
    for split in ("PrivateTest", "PublicTest"):
        faces = data[split]
        out[split] = {}
        for mood, names in FACE_POOLS.items():
            keep = np.isin(faces.labels, [FER_CLASSES.index(n) for n in names])
            out[split][mood] = clf.predict_proba(faces.images[keep])
    return out


def face_track(scores: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 7) FER scores: a new random photo of the pool every FACE_HOLD steps."""
    picks = rng.integers(0, len(scores), size=(n + FACE_HOLD - 1) // FACE_HOLD)
    return np.repeat(scores[picks], FACE_HOLD, axis=0)[:n]


def composites(ids: list[str], bodies: dict, outputs: dict, bank: dict[int, np.ndarray], repeats: int,
               seed: np.random.SeedSequence) -> list[dict]:  # fmt: skip
    """One record per (body clip, face sequence) of the happy / sad / angry clips."""
    out = []
    for cid in ids:
        b = bodies[cid]
        if b["clip"].style not in EMOTIONAL:
            continue
        mood = 0 if b["clip"].style == "happy" else 1
        for r, ss in enumerate(seed.spawn(repeats)):
            face = face_track(bank[mood], len(b["labels"]), np.random.default_rng(ss))
            out.append({"id": cid, "repeat": r, "mood": mood, "face": face, "labels": b["labels"],
                        "outputs": outputs[cid]})  # fmt: skip
    return out


def composite_models(table2: np.ndarray, val_comps: list[dict]) -> dict[str, Any]:
    """The fused models per body table: thesis model, fusion (shipped weights), fusion recalibrated."""
    tables = {"thesis_table": emission_set("thesis").table, "fitted_table": table2,
              "network": emission_set("net_odds").table}  # fmt: skip
    models: dict[str, Any] = {}
    for name, t in tables.items():
        obs = [body_symbols(c, name) for c in val_comps]
        cal = MoodFusionHMM.fit(obs, [c["face"] for c in val_comps], [np.full(len(o), c["mood"]) for o, c in
                                zip(obs, val_comps, strict=True)], body_emissions=t, calibrate=True)  # fmt: skip
        models[name] = {"thesis_model": MoodHMM(emissions=t), "fusion": MoodFusionHMM(body_emissions=t),
                        "fusion_calibrated": cal}  # fmt: skip
    return models


def body_symbols(c: dict, name: str) -> np.ndarray:
    if name == "network":
        return BodyMoodModel.symbols(c["outputs"]["network"]["p4"])
    return np.where(c["labels"] >= 0, c["labels"], MISSING)


def score_composites(comps: list[dict], models: dict) -> dict:
    face_only = MoodFusionHMM()
    rows: dict[str, list[tuple[int, np.ndarray]]] = {"face_only": []}
    for c in comps:
        n = len(c["labels"])
        rows["face_only"].append((c["mood"], face_only.filter(np.full(n, MISSING), c["face"])))
        for name, ms in models.items():
            rows.setdefault(f"body_only/{name}", []).append((c["mood"], c["outputs"][name]["p2"]))
            obs = body_symbols(c, name)
            rows.setdefault(f"fused_thesis_model/{name}", []).append(
                (c["mood"], ms["thesis_model"].filter(obs, face=c["face"]))
            )
            for k in ("fusion", "fusion_calibrated"):
                rows.setdefault(f"fused_{k}/{name}", []).append((c["mood"], ms[k].filter(obs, c["face"])))
    res = {k: score_task(v, 2) for k, v in rows.items()}
    # Paired against face only, per composite (exact McNemar test on the discordant clip verdicts).
    right = {k: np.array([int(np.nanmean(p) < 0.5) == m for m, p in v]) for k, v in rows.items()}
    res["paired_vs_face_only"] = {k: mcnemar(right[k], right["face_only"]) for k in rows if k != "face_only"}
    res["fusion_calibrated_weights"] = {n: {"body_weight": m["fusion_calibrated"].body_weight,
                                            "face_weight": m["fusion_calibrated"].face_weight,
                                            "face_emissions": m["fusion_calibrated"].face_emissions_.tolist()}
                                        for n, m in models.items()}  # fmt: skip
    res["composites"] = len(comps)
    res["body_clips"] = len({c["id"] for c in comps})
    return res


# ------------------------------------------------------------------------------------------------ speed, plot
def speed(net: BodyMoodModel, seq_path: Path) -> dict:
    torch.set_num_threads(1)
    seq = read_skeleton(seq_path)
    sj = step_joints(seq)
    x = windows(sj)
    net.predict_windows(x[:1])
    t0 = time.perf_counter()
    n1 = 300
    for i in range(n1):
        net.predict_windows(x[i % len(x) : i % len(x) + 1])
    single = (time.perf_counter() - t0) / n1
    t0 = time.perf_counter()
    reps = 20
    for _ in range(reps):
        net.proba(seq)
    whole = (time.perf_counter() - t0) / reps
    return {"threads": 1, "one_window_ms": single * 1e3, "clip_steps": len(sj), "clip_ms": whole * 1e3,
            "steps_per_second_batch": len(sj) / whole, "realtime_factor_online": 0.1 / single}  # fmt: skip


def plot(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    models = ["thesis_table", "fitted_table", "network"]
    for ax, task in zip(axes[:2], ("happy_vs_sad", "positive_vs_negative"), strict=True):
        x = np.arange(len(models))
        for k, (setname, off) in enumerate((("test", -0.2), ("loco", 0.2))):
            for unit, mk in (("clips", "o"), ("steps", "s")):
                vals = [res["body"][setname][task][m][unit] for m in models]
                acc = [v["accuracy"] for v in vals]
                err = np.array([[a - v["ci95"][0], v["ci95"][1] - a] for a, v in zip(acc, vals, strict=True)]).T
                ax.errorbar(x + off + (0.06 if unit == "steps" else -0.06), acc, yerr=err, fmt=mk, capsize=3,
                            color=f"C{k}", mfc="white" if unit == "steps" else f"C{k}",
                            label=f"{setname} ({unit})")  # fmt: skip
        ax.axhline({"happy_vs_sad": 0.85, "positive_vs_negative": 0.75}[task], color="0.4", ls="--", lw=1,
                   label="target")  # fmt: skip
        ax.axhline(0.5, color="0.8", lw=1)
        ax.set_xticks(x, [m.replace("_", " ") for m in models])
        ax.set_ylim(0, 1.05)
        ax.set_title(f"body only: {task.replace('_', ' ')} (95 % Wilson)", fontsize=9)
        ax.legend(fontsize=7, loc="lower right")
    ax = axes[2]
    comp = res["composites"]["test"]
    f = comp["face_only"]["clips"]
    ax.axhspan(f["ci95"][0], f["ci95"][1], color="0.85", label=f"face only {f['accuracy']:.3f}")
    ax.axhline(f["accuracy"], color="0.4", lw=1)
    series = (
        ("body_only", "body only"),
        ("fused_thesis_model", "fused: thesis model"),
        ("fused_fusion", "fused: fusion model"),
        ("fused_fusion_calibrated", "fused: fusion, recalibrated"),
    )
    x = np.arange(len(models))
    for k, (key, label) in enumerate(series):
        vals = [comp[f"{key}/{m}"]["clips"] for m in models]
        acc = [v["accuracy"] for v in vals]
        err = np.array([[a - v["ci95"][0], v["ci95"][1] - a] for a, v in zip(acc, vals, strict=True)]).T
        ax.errorbar(x + (k - 1.5) * 0.15, acc, yerr=err, fmt="o", capsize=3, color=f"C{k}", label=label)
    ax.set_xticks(x, [f"body: {m.replace('_', ' ')}" for m in models], fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_title(f"composite persons, per clip (test bodies + PrivateTest faces, n = {comp['composites']})",
                 fontsize=9)  # fmt: skip
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------------------------------------ main
def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bandai", type=Path, required=True, help="folder with the dataset-1_*.bvh files")
    ap.add_argument("--fer", type=Path, required=True, help="FER2013 image folders (test/, validation/)")
    ap.add_argument("--corpus", type=Path, default=ROOT / "experiments/data/body_corpus.json")
    ap.add_argument("--out", type=Path, default=ROOT / "experiments/results/body_mood_real")
    ap.add_argument("--seed", type=int, default=0, help="seed of the face sequences")
    ap.add_argument("--repeats", type=int, default=10, help="face sequences per body clip")
    args = ap.parse_args()
    torch.set_num_threads(1)
    t_start = time.time()
    clips, index = read_corpus(args.corpus)
    core = [c for c in clips if c.core]
    net = BodyMoodModel.load()
    fitted = emission_set("bandai_fitted")
    prov = fitted.provenance
    bodies = load_bodies(core, args.bandai, net)
    # Fixed split: the shipped table and network (both fitted on train).
    shipped4 = np.asarray(prov["style_table"]["table"])
    out_fixed = {i: model_outputs(b, fitted.table, shipped4, b["p_net"]) for i, b in bodies.items()}
    by_split = {s: [i for i, b in bodies.items() if b["clip"].split == s] for s in ("validation", "test")}
    # Leave one content out: tables counted and networks trained without the clip's content.
    emo_contents = sorted({b["clip"].content for b in bodies.values() if b["clip"].style in EMOTIONAL})
    p_loco = loco_net(bodies, args.out / "loco_net.json")
    tables = {h: fitted_tables(bodies, h, prov) for h in emo_contents}
    loco_ids = [i for i, b in bodies.items() if b["clip"].content in emo_contents and i in p_loco]
    out_loco = {i: model_outputs(bodies[i], *tables[bodies[i]["clip"].content], p_loco[i]) for i in loco_ids}
    res: dict[str, Any] = {
        "config": {
            **{k: str(v) for k, v in vars(args).items()},
            "face_hold_steps": FACE_HOLD,
            "face_pools": {str(k): list(v) for k, v in FACE_POOLS.items()},
        },  # fmt: skip
        "command": "experiments/body_mood_real.py " + " ".join(sys.argv[1:]),
        "code": source_state(ROOT),
        "platform": platform.platform(),
        "torch": torch.__version__,
        "splits": index["splits"],
        "licences": index["licences"],
        "body": {
            "test": evaluate(by_split["test"], bodies, out_fixed),
            "validation": evaluate(by_split["validation"], bodies, out_fixed),
            "loco": evaluate(loco_ids, bodies, out_loco),
        },  # fmt: skip
        "anchors": ANCHORS,
    }
    # Seed spread of the leave-one-content-out network: other seeds' predictions, if present.
    spread = {}
    for f in sorted(args.out.glob("loco_net_seed*.json")):
        p_s = loco_net(bodies, f)
        ids_s = [i for i in loco_ids if i in p_s]
        out_s = {i: model_outputs(bodies[i], *tables[bodies[i]["clip"].content], p_s[i]) for i in ids_s}
        ev = evaluate(ids_s, bodies, out_s)
        spread[f.stem] = {t: {u: ev[t]["network"][u]["accuracy"] for u in ("clips", "steps")} for t in ev}
    res["body"]["loco_network_other_seeds"] = spread
    # The same held-out sets with the Kinect noise model on the mocap (tables and network as above).
    noisy = load_bodies(core, args.bandai, net, noise_seed=0)
    out_fixed_n = {i: model_outputs(b, fitted.table, shipped4, b["p_net"]) for i, b in noisy.items()}
    p_loco_n = loco_net(noisy, args.out / "loco_net.json", "proba_kinect_noise")
    ids_n = [i for i in loco_ids if i in p_loco_n]
    out_loco_n = {i: model_outputs(noisy[i], *tables[noisy[i]["clip"].content], p_loco_n[i]) for i in ids_n}
    res["body"]["test_kinect_noise"] = evaluate(by_split["test"], noisy, out_fixed_n)
    if ids_n:
        res["body"]["loco_kinect_noise"] = evaluate(ids_n, noisy, out_loco_n)
    # Composite persons.
    clf = FaceClassifier.load(num_threads=1)
    bank = face_bank(args.fer, clf)
    root = np.random.SeedSequence(args.seed)
    s_val, s_test, s_loco = root.spawn(3)
    val_comps = composites(by_split["validation"], bodies, out_fixed, bank["PublicTest"], args.repeats, s_val)
    test_comps = composites(by_split["test"], bodies, out_fixed, bank["PrivateTest"], args.repeats, s_test)
    loco_comps = composites(loco_ids, bodies, out_loco, bank["PrivateTest"], args.repeats, s_loco)
    models = composite_models(fitted.table, val_comps)
    res["composites"] = {"test": score_composites(test_comps, models), "loco": score_composites(loco_comps, models),
                         "face_cnn": clf.meta.get("path"),
                         "calibrated_on": f"{len(val_comps)} validation composites (validation-split bodies, "
                                          "PublicTest faces)"}  # fmt: skip
    res["speed"] = speed(net, bodies[by_split["test"][0]]["clip"].path(args.bandai))
    res["seconds"] = time.time() - t_start
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "body_mood_real.json", json.dumps(res, indent=1) + "\n")
    plot(res, args.out / "body_mood_real.png")
    for name, sp in res["body"]["loco_network_other_seeds"].items():
        print(f"== LOCO network, {name}: " + "; ".join(f"{t} clips {v['clips']:.3f} steps {v['steps']:.3f}"
                                                       for t, v in sp.items()))  # fmt: skip
    for setname in res["body"]:
        if setname == "loco_network_other_seeds":
            continue
        print(f"== body only, {setname}")
        for task, models_res in res["body"][setname].items():
            for m, r in models_res.items():
                c, s = r["clips"], r["steps"]
                print(f"{task:21s} {m:16s} clips {c['right']:2d}/{c['n']:2d} {c['accuracy']:.3f} "
                      f"[{c['ci95'][0]:.2f}, {c['ci95'][1]:.2f}] bal {c['balanced_accuracy']:.3f} | steps "
                      f"{s['accuracy']:.3f} [{s['ci95'][0]:.2f}, {s['ci95'][1]:.2f}] (n {s['n']})")  # fmt: skip
    for setname in ("test", "loco"):
        comp = res["composites"][setname]
        print(f"== composites, {setname} ({comp['composites']} persons, {comp['body_clips']} bodies)")
        for k, r in comp.items():
            if isinstance(r, dict) and "clips" in r:
                c, s = r["clips"], r["steps"]
                print(f"{k:38s} clips {c['accuracy']:.3f} [{c['ci95'][0]:.2f}, {c['ci95'][1]:.2f}] | steps "
                      f"{s['accuracy']:.3f} [{s['ci95'][0]:.2f}, {s['ci95'][1]:.2f}]")  # fmt: skip
    print(json.dumps(res["speed"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
