"""Experiment II (thesis 4.2): mood perception vs human judges, paired t-tests.

Parts (``--part``), each writing ``OUT/<part>.json`` and its PNG plots:

* ``thesis``: re-computes the thesis' paired t-tests (Tables 4-4 and 4-5) from the typed-in tables
  (``experiments/data/thesis_tables.json``), from the raw (x, y) pairs and from the printed d column,
  audits every printed column, sum and statistic, and checks the p-values against the thesis' t table
  (Appendix B).

* ``synthetic``: the same protocol on synthetic narrators (``perception.synthetic.SyntheticPerson``):
  per clip (one narrator telling a positive or a negative story), the model's score (share of the clip's
  100 ms steps whose Viterbi mood is right, face crops through the shipped CNN) against simulated human
  judges' score (share of judges who name the mood; :class:`JudgeModel`, calibrated to the thesis' judges),
  paired t-tests per replicate and pooled, accuracy per mood and channel, confusion matrices, and sweeps
  over Kinect joint noise and dropped frames with both channels, body only and face only (the thesis model),
  plus the optional fusion model (``MoodEstimator(model="fusion")``) on both channels. Narrators come from
  SyntheticPerson's default population (expressiveness uniform on 0.4..1). Defaults: about 3.5 min on 2 cores.
  ``--mode ray`` runs each replicate as a Ray task (``docs/distributed.md``); the results are the serial run's.

A new part is a function ``run_<part>(args, out_dir) -> dict`` added to ``PARTS`` (and its flags to ``main``).

Usage::

    .venv/bin/python experiments/exp2_mood.py --part thesis --out experiments/results/exp2
    flock /tmp/seamless-train.lock .venv/bin/python experiments/exp2_mood.py --part synthetic --seed 0 \
        --out experiments/results/exp2
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from perception.judges import FACE_FPS as _FACE_FPS
from perception.judges import (
    JudgeModel,
    calibrate_judge,
    clip_evidence,
    judge_knowledge,
)
from perception.judges import record_clip as _record_clip
from perception.judges import stratified_normal as _stratified_normal
from perception.thesis import BODY_STATES, STATE_PERIOD
from seamless_sim import stats
from seamless_sim.errors import InvalidInputError, SeamlessError
from seamless_sim.provenance import relative_to_repo
from seamless_sim.scripting import (
    add_task_map_arguments,
    check_task_map_arguments,
    fail,
    run_config,
    write_results,
)
from seamless_sim.thesis_tables import N_JUDGES as _N_JUDGES
from seamless_sim.thesis_tables import analyse_table, appendix_b_p, audit_appendix_b, thesis_human_scores
from seamless_sim.thesis_tables import parse_number as _num

if TYPE_CHECKING:
    from perception.estimator import MoodEstimate

HERE = Path(__file__).resolve().parent
DEFAULT_DATA = HERE / "data" / "thesis_tables.json"
DEFAULT_OUT = HERE / "results" / "exp2"

def plot_tables(results: dict, tables: dict, path: Path) -> None:
    """Paired scores per clip (top) and differences with the printed d (bottom), one column per table."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex="col", gridspec_kw={"height_ratios": [3, 2]})
    for k, (name, tab) in enumerate(tables.items()):
        r = results[name]
        clip = np.array(tab["clip"])
        x = np.array([_num(s) for s in tab["x"]])
        y = np.array([_num(s) for s in tab["y"]])
        d = np.array([_num(s) for s in tab["d"]])
        bad = {row["clip"] for row in r["rows_with_d_not_x_minus_y"]}
        ax = axes[0, k]
        ax.vlines(clip, np.minimum(x, y), np.maximum(x, y), color="0.7", lw=2, zorder=1)
        ax.scatter(clip, x, color="tab:blue", label="model (x)", zorder=2)
        ax.scatter(clip, y, color="tab:orange", marker="s", label="human judges (y)", zorder=2)
        ax.set_ylabel("accuracy [%]")
        ax.set_ylim(0, 105)
        tt = r["t_test"]
        ax.set_title(
            f"Table {name} ({tab['mood']} clips, n = {r['n']}): thesis t = {r['printed']['t']}, "
            f"p = {r['printed']['p']}\n"
            f"from raw (x, y): t = {tt['raw_pairs']['t']:.4f}, p = {tt['raw_pairs']['p']:.4f}; "
            f"from printed d: t = {tt['printed_d']['t']:.4f}, p = {tt['printed_d']['p']:.4f}",
            fontsize=9,
        )
        ax.legend(loc="lower left", fontsize=8)
        ax = axes[1, k]
        colors = ["tab:red" if c in bad else "tab:green" for c in clip]
        ax.bar(clip, d, color=colors, alpha=0.6, label="printed d")
        ax.scatter(clip, x - y, color="k", marker="_", s=200, label="x - y from printed x, y")
        ax.axhline(d.mean(), color="tab:green", ls="--", lw=1, label=f"mean printed d = {d.mean():.4f}")
        ax.axhline(0, color="k", lw=0.5)
        for row in r["rows_with_d_not_x_minus_y"]:
            rep = row.get("picked_repair")
            note = f"d={row['printed_d']}\nx-y={row['x_minus_y']:.3f}"
            if rep:
                note += f"\n{rep['field']} {rep['printed']}->{rep['repaired']}?"
            ax.annotate(
                note,
                (row["clip"], _num(row["printed_d"])),
                fontsize=7,
                color="tab:red",
                xytext=(4, 4),
                textcoords="offset points",
                bbox={"fc": "white", "alpha": 0.85, "lw": 0},
            )
        ax.set_xlabel("clip")
        ax.set_ylabel("d = x - y [%]")
        ax.set_xticks(clip)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.28), ncol=3, fontsize=7, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _print_report(res: dict) -> None:
    for name, r in res["tables"].items():
        print(
            f"\nTable {name} ({r['mood']}, n = {r['n']}, df = {r['df']}): printed t = {r['printed']['t']}, "
            f"p = {r['printed']['p']}"
        )
        print(f"  {'computed from':<48} {'dbar':>9} {'S_D':>9} {'t':>8} {'p':>9}  t/p rounded  = printed?")
        for key, w in r["t_test"].items():
            lab = w.get("how", key.replace("_", " "))
            if "repairs" in w:
                lab += " " + ", ".join(f"{q['field']}{q['clip']}={q['value']}" for q in w["repairs"])
            ok = (
                ("yes" if w["reproduces_printed_t"] else "no")
                + "/"
                + ("yes" if w["reproduces_printed_p"] else "no")
            )
            print(
                f"  {lab:<48} {w['dbar']:9.4f} {w['S_D']:9.4f} {w['t']:8.4f} {w['p']:9.5f}  "
                f"{w['t_rounded']:>5} {w['p_rounded']:>6}  {ok}"
            )
        fp = r["t_test"].get("full_precision_judges")
        if fp:
            n = r["n"]
            print(
                f"  with y = k/175 exactly: printed d {fp['rows_matching_printed_d']}/{n}, "
                f"d - dbar {fp['rows_matching_printed_d_minus_dbar']}/{n}, "
                f"squares {fp['rows_matching_printed_squares']}/{n} rows match to the last digit; "
                f"SUM {fp['sum_squares']:.4f} ({'=' if fp['sum_squares_matches_printed_SUM'] else '!='} "
                f"printed {r['printed']['sum_sq']}); "
                f"dbar {fp['dbar']:.6f} rounds to {fp['dbar_rounded']}, truncates to {fp['dbar_truncated']}"
                + (
                    f"; S_D {fp['S_D']:.5f} rounds to {fp['S_D_rounded']}, truncates to {fp['S_D_truncated']}"
                    if "S_D_rounded" in fp
                    else ""
                )
            )
        for row in r["rows_with_d_not_x_minus_y"]:
            rep = row["picked_repair"]
            print(
                f"  clip {row['clip']}: printed d = {row['printed_d']} but x - y = {row['x_minus_y']:.3f}"
                + (
                    f"; copy error {rep['field']} {rep['printed']} -> {rep['repaired']} ({rep['reason']})"
                    if rep
                    else ""
                )
            )
        db = r["dbar"]
        print(
            f"  dbar printed {db['printed']}: mean of printed d {db['mean_printed_d']:.4f}, "
            f"mean of x - y {db['mean_x_minus_y']:.4f}"
        )
        c = r["deviation_columns"]
        print(
            f"  d - dbar column: {c['rows_matching_d_minus_dbar']}/{r['n']} rows match d - dbar "
            f"(column sum {c['sum_printed_d_minus_dbar']}); "
            f"printed squares sum to {c['sum_printed_squares']}, "
            f"printed SUM = {c['printed_SUM']}, SS of printed d = {c['sum_squares_from_printed_d']:.3f}"
        )
        if c.get("d_minus_dbar_copied_from_other_table"):
            print("  the d - dbar and (d - dbar)^2 columns are the other table's first rows, verbatim")
        sd = r["S_D"]
        print(
            f"  S_D {'printed ' + sd['printed'] if sd['printed'] else 'not printed'}: "
            f"from printed d {sd['from_printed_d']:.5f}, "
            f"from x - y {sd['from_x_minus_y']:.5f}, from printed SUM {sd['from_printed_SUM']:.5f}"
        )
        b = r["appendix_b"]
        print(
            f"  Appendix B row df = {b['df']}: {b['bracket_t'][0]} <= |t| < {b['bracket_t'][1]} gives only "
            f"{b['bracket_p'][0]} < p < {b['bracket_p'][1]}; linear interpolation p = "
            f"{b['linear_interpolation_p']:.4f}, log-linear {b['log_linear_interpolation_p']:.4f}, "
            f"exact {b['exact_p']:.5f}"
        )
    print("\nAppendix B entries that differ from the exact quantile:")
    for e in res["appendix_b_errors"]:
        print(
            f"  df = {e['df']}, t_{e['cumulative_probability']}: "
            f"printed {e['printed']}, exact {e['exact']:.4f}"
        )
    cl = res["text_claims"]
    print(
        f"\nText: model > 70 % on {cl['model_clips_over_70']['computed']} clips (thesis "
        f"{cl['model_clips_over_70']['printed']}), humans on {cl['human_clips_over_70']['computed']} "
        f"(thesis {cl['human_clips_over_70']['printed']})"
    )


def run_thesis(args: argparse.Namespace, out_dir: Path) -> dict:
    """Part (a): the thesis' own tables."""
    data_path = Path(args.data)
    raw = data_path.read_bytes()
    data = json.loads(raw)
    tables = data["tables"]
    names = list(tables)
    res: dict = {
        "data_file": relative_to_repo(data_path),
        "data_sha256": hashlib.sha256(raw).hexdigest(),
        "tables": {},
    }
    for i, name in enumerate(names):
        other = tables[names[1 - i]] if len(names) == 2 else None
        r = analyse_table(name, tables[name], other, tables)
        r["appendix_b"] = appendix_b_p(data["appendix_b"], r["t_test"]["printed_d"]["t"], r["df"])
        res["tables"][name] = r
    res["appendix_b_errors"] = audit_appendix_b(data["appendix_b"])
    claims = data["text_claims"]
    xs = [_num(s) for t in tables.values() for s in t["x"]]
    ys = [_num(s) for t in tables.values() for s in t["y"]]
    res["text_claims"] = {
        "model_clips_over_70": {
            "printed": claims["model_clips_over_70_percent"],
            "computed": sum(v > 70 for v in xs),
        },
        "human_clips_over_70": {
            "printed": claims["human_clips_over_70_percent"],
            "computed": sum(v > 70 for v in ys),
        },
        "accuracy_positive_is_clip": [
            c
            for c, s in zip(tables["4-4"]["clip"], tables["4-4"]["x"], strict=True)
            if _num(s) == _num(claims["accuracy_positive_percent"])
        ],
        "accuracy_negative_is_clip": [
            c
            for c, s in zip(tables["4-5"]["clip"], tables["4-5"]["x"], strict=True)
            if _num(s) == _num(claims["accuracy_negative_percent"])
        ],
        "n_judges": _N_JUDGES,
    }
    _print_report(res)
    png = out_dir / "thesis_pairs.png"
    plot_tables(res["tables"], tables, png)
    res["plots"] = [png.name]
    print(f"\nwrote {png}")
    return res


# ---------------------------------------------------------------------------------------------------------
# Part (b): the thesis' protocol on synthetic narrators

# Channels of the thesis model (MoodHMM), plus the optional fusion model (MoodFusionHMM) on both channels.
_CHANNELS = ("both", "body_only", "face_only", "fusion")
_SKELETON_CHANNELS = ("both", "body_only", "fusion")  # the channels that read the skeleton (sensor sweeps)
_CHANNEL_LABELS = {"both": "both", "body_only": "body only", "face_only": "face only",
                   "fusion": "fusion, both"}  # fmt: skip
_MOODS = ("positive", "negative")


def _mean_ci(v: np.ndarray) -> dict:
    """Mean and 95 % t-interval of the mean of ``v`` (n >= 2), with the SD."""
    v = np.asarray(v, dtype=float)
    n = v.size
    m = float(v.mean())
    if n < 2:
        return {"n": n, "mean": m, "sd": None, "ci95": None}
    sd = float(v.std(ddof=1))
    half = float(stats.t_ppf(0.975, n - 1)) * sd / math.sqrt(n)
    return {"n": n, "mean": m, "sd": sd, "ci95": [m - half, m + half]}


def _t_tests(x: np.ndarray, y: np.ndarray) -> list[dict | None]:
    """Paired t-tests of x against y along the last axis, batched over the leading axes (flattened).

    Returns one dict (n, dbar, S_D, t, p) per batch row; None where the test is undefined (S_D = 0).
    """
    x2 = np.asarray(x, dtype=float).reshape(-1, np.shape(x)[-1])
    y2 = np.broadcast_to(np.asarray(y, dtype=float), np.shape(x)).reshape(x2.shape)

    def row(r: stats.PairedTTestResult, i: int | None) -> dict:
        def g(v: float | np.ndarray) -> float:
            return float(v if i is None else np.asarray(v)[i])

        return {"n": r.n, "dbar": g(r.mean), "S_D": g(r.sd), "t": g(r.t), "p": g(r.p)}

    try:
        res = stats.paired_t_test(x2, y2)
        return [row(res, i) for i in range(x2.shape[0])]
    except InvalidInputError:  # one flat row spoils the batch: test row by row
        out: list[dict | None] = []
        for i in range(x2.shape[0]):
            try:
                out.append(row(stats.paired_t_test(x2[i], y2[i]), None))
            except InvalidInputError:
                out.append(None)
        return out


def _model_scores(est: MoodEstimate, mood: int) -> tuple[float, float]:
    """(Viterbi, filtered) share of the clip's steps decoded as its mood, in % (the thesis' accuracy per clip)."""
    return 100.0 * float(np.mean(est.path == mood)), 100.0 * float(np.mean(est.mood == mood))


def _check_synthetic_args(args: argparse.Namespace) -> int:
    n_steps = round(args.clip_seconds / STATE_PERIOD)
    if not (math.isfinite(args.clip_seconds) and args.clip_seconds >= 2.0):
        raise ValueError(f"--clip-seconds must be >= 2, got {args.clip_seconds}")
    if abs(n_steps * STATE_PERIOD - args.clip_seconds) > 1e-9:
        raise ValueError(f"--clip-seconds must be a multiple of {STATE_PERIOD} s, got {args.clip_seconds}")
    for name in ("positive_clips", "negative_clips"):
        if getattr(args, name) < 2:
            raise ValueError(f"--{name.replace('_', '-')} must be >= 2 (a t-test needs 2 pairs)")
    for name in ("replicates", "judges", "glimpses"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name} must be >= 1, got {getattr(args, name)}")
    if args.calibration_clips < 4:
        raise ValueError(f"--calibration-clips must be >= 4, got {args.calibration_clips}")
    for name, levels, hi in (("noise-levels", args.noise_levels, 0.1), ("drop-levels", args.drop_levels, 0.5)):
        if not levels or any(not (math.isfinite(v) and 0.0 <= v <= hi) for v in levels):
            raise ValueError(f"--{name} must be values in [0, {hi}], got {levels}")
    return n_steps


def run_replicate(
    moods: np.ndarray,
    clip_seeds: list[np.random.SeedSequence],
    judge_seeds: list[np.random.SeedSequence],
    *,
    n_steps: int,
    noise_std: float,
    drop_rate: float,
    judges: dict[str, JudgeModel],
    n_judges: int,
    sweeps: dict[str, list[tuple[float, float]]],
    keep_examples: bool = False,
) -> dict:
    """One replicate's clips: model scores per channel, the judges' scores and the sensor sweeps.

    A Ray task of ``--mode ray`` (a replicate is 28 clips at the thesis' counts, seconds of work): plain
    arguments in, per-clip arrays (in clip order) and counters back, merged by :func:`run_synthetic`.

    Args:
        moods: (n,) each clip's mood, 0 = positive, 1 = negative.
        clip_seeds: Each clip's seed sequence (the narrator, their behaviour and the sensor noise).
        judge_seeds: Each clip's seed sequence of its judges.
        n_steps: 100 ms steps per clip.
        noise_std: The default sensor's extra white joint noise SD [m].
        drop_rate: The default sensor's share of dropped frames.
        judges: Judge models by name.
        n_judges: Judges per clip.
        sweeps: Sweep name -> (noise_std [m], drop_rate) per level.
        keep_examples: Also return the first clip of each mood's estimates (every channel), for the plot.

    Returns:
        ``x``, ``x_filtered`` (channel -> (n,) model scores [%]), ``y`` (judge -> (n,) [%]),
        ``expressiveness`` (n,), ``sweep_x`` (sweep -> channel -> (levels, n)), the counters ``conf_steps``
        (channel -> (2, 2)), ``sweep_states`` (sweep -> (levels, 11)), ``sweep_agree`` (sweep -> (levels,
        2)), ``n_steps_decoded`` (n,), ``same_behaviour`` and ``examples`` (mood -> (estimates, mood)).
    """
    from perception.estimator import MoodEstimator
    from perception.face import FaceClassifier
    from perception.states import body_states

    classifier = FaceClassifier.load("synthetic", num_threads=1)
    estimators = {
        "both": MoodEstimator(),
        "body_only": MoodEstimator(use_face=False),
        "face_only": MoodEstimator(use_body=False),
        "fusion": MoodEstimator(model="fusion"),
    }
    n = len(moods)
    x = {ch: np.zeros(n) for ch in _CHANNELS}
    x_filtered = {ch: np.zeros(n) for ch in _CHANNELS}
    y = {name: np.zeros(n) for name in judges}
    conf_steps = {ch: np.zeros((2, 2), dtype=np.int64) for ch in _CHANNELS}
    sweep_x = {k: {ch: np.zeros((len(v), n)) for ch in _CHANNELS} for k, v in sweeps.items()}
    # Decoded body states per sweep level (A..J, then missing) and their agreement with the performed ones.
    sweep_states = {k: np.zeros((len(v), len(BODY_STATES) + 1), dtype=np.int64) for k, v in sweeps.items()}
    sweep_agree = {k: np.zeros((len(v), 2), dtype=np.int64) for k, v in sweeps.items()}
    expressiveness = np.zeros(n)
    same_behaviour = True
    n_steps_decoded = []
    examples: dict = {}  # mood -> the first clip of that mood (estimates of every channel), for the plot
    for c in range(n):
        mood = int(moods[c])
        rec, expressiveness[c] = _record_clip(clip_seeds[c], mood, n_steps, noise_std, drop_rate, images=True)
        faces = classifier.classify(rec.faces)  # the shipped CNN on the 48x48 crops, once per clip
        states = body_states(rec.skeleton)
        ests = {ch: e.estimate(states=states, faces=faces) for ch, e in estimators.items()}
        for ch, est in ests.items():
            x[ch][c], x_filtered[ch][c] = _model_scores(est, mood)
            conf_steps[ch][mood] += np.bincount(est.path, minlength=2)
        n_steps_decoded.append(len(ests["both"]))
        if keep_examples:
            examples.setdefault(mood, (ests, mood))
        groups, shown_states = clip_evidence(rec)
        r_judge = np.random.default_rng(judge_seeds[c])
        for name, judge in judges.items():
            y[name][c] = judge.score(judge.step_llr(groups, shown_states), mood, r_judge, n_judges)
        for key, settings in sweeps.items():
            for k, (noise, drop) in enumerate(settings):
                rec2, _ = _record_clip(clip_seeds[c], mood, n_steps, noise, drop, images=False)
                same_behaviour &= bool(np.array_equal(rec2.states, rec.states))
                st2 = body_states(rec2.skeleton)
                lab = np.asarray(st2.labels, dtype=np.int64)
                sweep_states[key][k] += np.bincount(np.where(lab < 0, len(BODY_STATES), lab),
                                                    minlength=len(BODY_STATES) + 1)  # fmt: skip
                m_ = min(lab.size, rec2.states.size)
                sweep_agree[key][k] += (int(np.sum(lab[:m_] == rec2.states[:m_])), m_)
                for ch in _SKELETON_CHANNELS:
                    est = estimators[ch].estimate(states=st2, faces=faces)
                    sweep_x[key][ch][k, c] = _model_scores(est, mood)[0]
                sweep_x[key]["face_only"][k, c] = x["face_only"][c]  # no skeleton in it: unchanged
    return {"x": x, "x_filtered": x_filtered, "y": y, "expressiveness": expressiveness, "sweep_x": sweep_x,
            "conf_steps": conf_steps, "sweep_states": sweep_states, "sweep_agree": sweep_agree,
            "n_steps_decoded": n_steps_decoded, "same_behaviour": same_behaviour,
            "examples": examples}  # fmt: skip


def run_synthetic(args: argparse.Namespace, out_dir: Path) -> dict:
    """Part (b): the thesis' clip protocol on synthetic narrators, simulated judges, sensor and channel sweeps."""
    from tqdm import tqdm

    from perception.estimator import MoodEstimator
    from perception.synthetic.person import PersonTraits
    from seamless_sim.tasks import map_tasks

    t_start = time.perf_counter()
    n_steps = _check_synthetic_args(args)
    targets = thesis_human_scores(args.data)
    default = PersonTraits()
    n_by_mood = (args.positive_clips, args.negative_clips)
    moods_one = np.repeat([0, 1], n_by_mood)  # one replicate: positive clips, then negative clips
    n_rep = args.replicates
    moods = np.tile(moods_one, n_rep)
    n_clips = moods.size
    root = np.random.SeedSequence(args.seed)
    s_cal, s_clips, s_judges = root.spawn(3)

    # --- the judges: knowledge and calibration on separate clips (scores-only faces: no rendering needed)
    cal_moods = np.arange(args.calibration_clips) % 2
    cal_evidence = []
    for seed, mood in zip(
        tqdm(s_cal.spawn(args.calibration_clips), desc="judge calibration clips"), cal_moods, strict=True
    ):
        rec, _ = _record_clip(seed, int(mood), n_steps, default.noise_std, default.drop_rate, images=False)
        cal_evidence.append((*clip_evidence(rec), int(mood)))
    face_llr, body_llr = judge_knowledge(cal_evidence)
    base = JudgeModel(face_llr, body_llr, args.glimpses)
    r_cal = np.random.default_rng(s_cal.spawn(1)[0])
    n_cal_judges = 128
    cal_glimpses = np.stack(
        [base.glimpse_llr(base.step_llr(g, s), r_cal, n_cal_judges) for g, s, _ in cal_evidence]
    )
    cal_z = _stratified_normal(r_cal, cal_moods)
    calibrated, achieved = calibrate_judge(base, cal_glimpses, cal_moods, cal_z, targets, args.judges)
    judges = {"thesis_calibrated": calibrated, "attentive": base}
    print(
        f"judges: {args.glimpses} glimpses; thesis-calibrated temperature {calibrated.temperature:.3g}, "
        f"bias {calibrated.bias:+.3f} logit, shared impression SD {calibrated.impression_sd:.3f} logit "
        f"(calibration clips: {achieved['positive_mean']:.1f} / {achieved['negative_mean']:.1f} %, "
        f"SD {achieved['pooled_sd']:.1f}; thesis {achieved['target_positive_mean']:.1f} / "
        f"{achieved['target_negative_mean']:.1f} %, SD {achieved['target_pooled_sd']:.1f})"
    )

    # --- the clips, one replicate per task: model (CNN on face images) and judges, then the sensor sweeps on
    # the same narrators; merged in clip order
    sweeps = {
        "noise_std": [(v, default.drop_rate) for v in args.noise_levels],
        "drop_rate": [(default.noise_std, v) for v in args.drop_levels],
    }
    per = moods_one.size
    clip_seeds = s_clips.spawn(n_clips)
    judge_seeds = s_judges.spawn(n_clips)
    tasks = [{"moods": moods_one, "clip_seeds": clip_seeds[r * per : (r + 1) * per],
              "judge_seeds": judge_seeds[r * per : (r + 1) * per], "keep_examples": r == 0}
             for r in range(n_rep)]  # fmt: skip
    common = {"n_steps": n_steps, "noise_std": default.noise_std, "drop_rate": default.drop_rate,
              "judges": judges, "n_judges": args.judges, "sweeps": sweeps}  # fmt: skip
    names = [f"replicate {r}" for r in range(n_rep)]
    task_map: dict = {}  # timings and pickled sizes of the tasks
    reps = map_tasks(run_replicate, tasks, mode=args.mode, common=common, names=names, address=args.address,
                     workers=args.workers, desc="replicates (CNN on face images, judges, sensor sweeps)",
                     stats=task_map)  # fmt: skip

    def merged(key: str) -> dict:
        """A per-clip result of every replicate, concatenated in clip order (channel or judge -> array)."""
        return {name: np.concatenate([o[key][name] for o in reps], axis=-1) for name in reps[0][key]}

    x, x_filtered, y = merged("x"), merged("x_filtered"), merged("y")
    expressiveness = np.concatenate([o["expressiveness"] for o in reps])
    sweep_x = {k: {ch: np.concatenate([o["sweep_x"][k][ch] for o in reps], axis=-1) for ch in _CHANNELS}
               for k in sweeps}  # fmt: skip
    conf_steps = {ch: sum(o["conf_steps"][ch] for o in reps) for ch in _CHANNELS}
    sweep_states = {k: sum(o["sweep_states"][k] for o in reps) for k in sweeps}
    sweep_agree = {k: sum(o["sweep_agree"][k] for o in reps) for k in sweeps}
    same_behaviour = all(o["same_behaviour"] for o in reps)
    n_steps_decoded = [n for o in reps for n in o["n_steps_decoded"]]
    examples = reps[0]["examples"]

    results = _summarize_synthetic(
        args, targets, judges, achieved, moods, x, x_filtered, y, conf_steps, sweeps, sweep_x, expressiveness
    )
    results["behaviour_identical_across_sensor_settings"] = same_behaviour
    fusion = MoodEstimator(model="fusion").hmm  # the shipped defaults in use (they are refitted now and then)
    results["fusion_parameters"] = {
        "body_weight": fusion.body_weight,
        "face_weight": fusion.face_weight,
        "switch_prob": fusion.switch_prob,
        "face_emissions": np.asarray(fusion.face_emissions_).tolist(),
    }
    for key in sweeps:
        cnt = sweep_states[key]
        results["sweeps"][key]["decoded_states"] = {
            "labels": [*BODY_STATES, "missing"],
            "share": (cnt / np.maximum(cnt.sum(axis=1, keepdims=True), 1)).tolist(),
            "agreement_with_performed": (sweep_agree[key][:, 0] / np.maximum(sweep_agree[key][:, 1], 1)).tolist(),
        }
    results["steps_per_clip"] = {"recorded": n_steps, "decoded_min": int(min(n_steps_decoded)),
                                 "decoded_max": int(max(n_steps_decoded))}  # fmt: skip
    _print_synthetic(results)
    pngs = [out_dir / "synthetic_pairs.png", out_dir / "synthetic_sweeps.png"]
    plot_synthetic_pairs(results, examples, pngs[0])
    plot_synthetic_sweeps(results, pngs[1])
    results["plots"] = [p.name for p in pngs]
    md = out_dir / "synthetic_tables.md"
    md.write_text(markdown_synthetic(results))
    results["tables"] = md.name
    results["seconds"] = time.perf_counter() - t_start
    results["task_map"] = task_map
    print(f"\nwrote {pngs[0]}, {pngs[1]} and {md} ({results['seconds']:.0f} s)")
    return results


def _confusion(counts: np.ndarray) -> dict:
    counts = np.asarray(counts, dtype=np.int64)
    rows = counts / np.maximum(counts.sum(axis=1, keepdims=True), 1)
    return {"labels": list(_MOODS), "counts": counts.tolist(), "row_normalised": rows.tolist()}


def _summarize_synthetic(
    args: argparse.Namespace,
    targets: dict,
    judges: dict,
    achieved: dict,
    moods: np.ndarray,
    x: dict,
    x_filtered: dict,
    y: dict,
    conf_steps: dict,
    sweeps: dict,
    sweep_x: dict,
    expressiveness: np.ndarray,
) -> dict:
    from perception.synthetic.person import DEFAULT_EXPRESSIVENESS, PersonTraits

    n_rep = args.replicates
    per = args.positive_clips + args.negative_clips
    rep = np.repeat(np.arange(n_rep), per)
    default = PersonTraits()
    res: dict = {
        "protocol": {
            "clip_seconds": args.clip_seconds,
            "clips_per_replicate": {"positive": args.positive_clips, "negative": args.negative_clips},
            "replicates": n_rep,
            "judges_per_clip": args.judges,
            "face_fps": _FACE_FPS,
            "narrator_expressiveness_uniform": list(DEFAULT_EXPRESSIVENESS),
            "channels": {
                "both": "thesis model (MoodHMM), body + face",
                "body_only": "thesis model, body only",
                "face_only": "thesis model, face only",
                "fusion": "MoodFusionHMM, body + face",
            },
            "default_sensor": {"noise_std_m": default.noise_std, "drop_rate": default.drop_rate},
            "model_score": "share of the clip's 100 ms steps whose Viterbi mood is the clip's mood, in %",
            "human_score": "share of the clip's simulated judges who name its mood, in %",
        },
        "thesis": targets,
        "judges": {name: j.describe() for name, j in judges.items()},
        "judge_calibration": achieved,
    }
    res["expressiveness"] = _mean_ci(expressiveness)

    # --- replicate 0 in the thesis' table form, and every replicate's t-tests (batched)
    tables: dict = {}
    reps: dict = {name: {} for name in judges}
    pooled: dict = {name: {} for name in judges}
    pooled_fusion: dict = {name: {} for name in judges}  # the fusion model's scores against the same judges
    for m, mood_name in enumerate(_MOODS):
        sel = moods == m
        xm = x["both"][sel].reshape(n_rep, -1)
        for name in judges:
            ym = y[name][sel].reshape(n_rep, -1)
            tt = _t_tests(xm, ym)
            ok = [t for t in tt if t is not None]
            reps[name][mood_name] = {
                "t": [None if t is None else t["t"] for t in tt],
                "p": [None if t is None else t["p"] for t in tt],
                "dbar": [None if t is None else t["dbar"] for t in tt],
                "share_p_below_0.05": float(np.mean([t["p"] < 0.05 for t in ok])) if ok else None,
                "share_model_better_p_below_0.05": float(np.mean([t["p"] < 0.05 and t["dbar"] > 0 for t in ok]))
                if ok
                else None,
            }
            pooled[name][mood_name] = _t_tests(x["both"][sel], y[name][sel])[0]
            pooled_fusion[name][mood_name] = _t_tests(x["fusion"][sel], y[name][sel])[0]
        d = xm[0] - y["thesis_calibrated"][sel].reshape(n_rep, -1)[0]
        rows = []
        for i in range(d.size):
            rows.append(
                {
                    "clip": i + 1,
                    "x": float(xm[0, i]),
                    "y": float(y["thesis_calibrated"][sel].reshape(n_rep, -1)[0, i]),
                    "d": float(d[i]),
                    "d_minus_dbar": float(d[i] - d.mean()),
                    "d_minus_dbar_sq": float((d[i] - d.mean()) ** 2),
                    "expressiveness": float(expressiveness[sel].reshape(n_rep, -1)[0, i]),
                    "y_attentive": float(y["attentive"][sel].reshape(n_rep, -1)[0, i]),
                }
            )
        tables[mood_name] = {
            "clips": rows,
            "t_test_thesis_calibrated": _t_tests(xm[0], y["thesis_calibrated"][sel].reshape(n_rep, -1)[0])[0],
            "t_test_attentive": _t_tests(xm[0], y["attentive"][sel].reshape(n_rep, -1)[0])[0],
        }
    res["replicate_0"] = tables
    res["replicates"] = reps
    res["pooled"] = pooled
    res["pooled_fusion"] = pooled_fusion
    res["replicate_of_clip"] = rep.tolist()

    # --- accuracy per mood and channel, confusion matrices
    acc: dict = {}
    for ch in _CHANNELS:
        acc[ch] = {}
        for m, mood_name in enumerate(_MOODS):
            sel = moods == m
            acc[ch][mood_name] = {
                "viterbi": _mean_ci(x[ch][sel]),
                "filtered": _mean_ci(x_filtered[ch][sel]),
                "clips_majority_right": float(np.mean(x[ch][sel] > 50.0)),
            }
        acc[ch]["both_moods_viterbi"] = _mean_ci(x[ch])
    acc["judges"] = {
        name: {mood_name: _mean_ci(y[name][moods == m]) for m, mood_name in enumerate(_MOODS)} for name in judges
    }
    res["accuracy"] = acc
    clip_conf = {}
    for ch in _CHANNELS:
        counts = np.zeros((2, 2), dtype=np.int64)
        for m in (0, 1):
            right = x[ch][moods == m] > 50.0
            counts[m, m] += int(right.sum())
            counts[m, 1 - m] += int((~right).sum())
        clip_conf[ch] = _confusion(counts)
    judge_conf = {}
    for name in judges:
        counts = np.zeros((2, 2), dtype=np.int64)
        for m in (0, 1):
            right = y[name][moods == m] > 50.0
            counts[m, m] += int(right.sum())
            counts[m, 1 - m] += int((~right).sum())
        judge_conf[name] = _confusion(counts)
    res["confusion"] = {
        "steps": {ch: _confusion(conf_steps[ch]) for ch in _CHANNELS},
        "clips_majority": clip_conf,
        "judges_majority": judge_conf,
    }

    # --- sweeps: model accuracy per level, channel and mood; pooled t-test against the calibrated judges
    sw: dict = {}
    for key, settings in sweeps.items():
        levels = [s[0] if key == "noise_std" else s[1] for s in settings]
        entry: dict = {"levels": levels, "default": getattr(default, key), "channels": {}}
        for ch in _CHANNELS:
            entry["channels"][ch] = {}
            for m, mood_name in enumerate(_MOODS):
                sel = moods == m
                xs = sweep_x[key][ch][:, sel]
                cis = [_mean_ci(row) for row in xs]
                tt = _t_tests(xs, y["thesis_calibrated"][sel])
                entry["channels"][ch][mood_name] = {
                    "mean": [c["mean"] for c in cis],
                    "ci95": [c["ci95"] for c in cis],
                    "t_vs_judges": [None if t is None else t["t"] for t in tt],
                    "p_vs_judges": [None if t is None else t["p"] for t in tt],
                }
            allx = sweep_x[key][ch]
            entry["channels"][ch]["both_moods"] = {"mean": allx.mean(axis=1).tolist()}
        sw[key] = entry
    res["sweeps"] = sw
    res["per_clip"] = {
        "mood": moods.tolist(),
        "expressiveness": expressiveness.tolist(),
        "x": {ch: x[ch].tolist() for ch in _CHANNELS},
        "y": {name: y[name].tolist() for name in judges},
    }
    return res


def _fmt_t(t: dict | None) -> str:
    if t is None:
        return "undefined (S_D = 0)"
    return f"dbar {t['dbar']:+7.2f}, S_D {t['S_D']:6.2f}, t {t['t']:+7.3f}, p {t['p']:.3g} (n = {t['n']})"


def _print_synthetic(res: dict) -> None:
    p = res["protocol"]
    print(
        f"\nSynthetic narrators: {p['replicates']} replicate(s) of {p['clips_per_replicate']['positive']} positive + "
        f"{p['clips_per_replicate']['negative']} negative clips of {p['clip_seconds']:g} s, "
        f"{p['judges_per_clip']} judges per clip"
    )
    for mood in _MOODS:
        th = res["thesis"][mood]
        print(f"\n{mood} clips (thesis Table {th['table']}: model {th['model_mean']:.1f} %, "
              f"judges {th['human_mean']:.1f} % +- {th['human_sd']:.1f})")  # fmt: skip
        for ch in _CHANNELS:
            a = res["accuracy"][ch][mood]
            v = a["viterbi"]
            ci = f" [{v['ci95'][0]:.1f}, {v['ci95'][1]:.1f}]" if v["ci95"] else ""
            print(f"  model {ch:<10} Viterbi {v['mean']:5.1f} %{ci}, filtered {a['filtered']['mean']:5.1f} %, "
                  f"clips right {100 * a['clips_majority_right']:5.1f} %")  # fmt: skip
        for name, j in res["accuracy"]["judges"].items():
            print(f"  judges {name:<18} {j[mood]['mean']:5.1f} % (SD {j[mood]['sd'] or 0:.1f})")
        r0 = res["replicate_0"][mood]
        print(f"  replicate 0, model vs thesis-calibrated judges: {_fmt_t(r0['t_test_thesis_calibrated'])}")
        print(f"  replicate 0, model vs attentive judges:         {_fmt_t(r0['t_test_attentive'])}")
        for name in res["replicates"]:
            rr = res["replicates"][name][mood]
            print(f"  all replicates vs {name}: p < 0.05 in {100 * (rr['share_p_below_0.05'] or 0):.0f} % "
                  f"(model better in {100 * (rr['share_model_better_p_below_0.05'] or 0):.0f} %); "
                  f"pooled {_fmt_t(res['pooled'][name][mood])}")  # fmt: skip
    cs = res["confusion"]["steps"]["both"]["row_normalised"]
    print(f"\nstep confusion (both channels, rows true positive/negative): {np.round(cs, 3).tolist()}")
    for key, sw in res["sweeps"].items():
        print(f"\nsweep {key} (default {sw['default']}): model Viterbi accuracy, positive / negative clips [%]")
        for ch in _CHANNELS:
            c = sw["channels"][ch]
            cells = "  ".join(
                f"{lv:g}: {a:5.1f}/{b:5.1f}"
                for lv, a, b in zip(sw["levels"], c["positive"]["mean"], c["negative"]["mean"], strict=True)
            )
            print(f"  {ch:<10} {cells}")
    print(f"\nbehaviour identical across sensor settings: {res['behaviour_identical_across_sensor_settings']}")


def _ci_txt(v: dict) -> str:
    return f"{v['mean']:.1f}" + (f" [{v['ci95'][0]:.1f}, {v['ci95'][1]:.1f}]" if v["ci95"] else "")


def _t_txt(t: dict | None) -> tuple[str, str, str, str]:
    if t is None:
        return ("-", "-", "undefined", "-")
    return (f"{t['dbar']:+.2f}", f"{t['S_D']:.2f}", f"{t['t']:.2f}", f"{t['p']:.2g}")


def markdown_synthetic(res: dict) -> str:
    """The README tables of part (b), from the results (so that the report cannot drift from the JSON)."""
    p = res["protocol"]
    lines = [
        f"Replicate 0 ({p['clips_per_replicate']['positive']} positive + {p['clips_per_replicate']['negative']} "
        f"negative clips of {p['clip_seconds']:g} s, {p['judges_per_clip']} judges per clip), model (both "
        "channels) vs judges, paired t-test (`results.replicate_0.<mood>`):",
        "",
        "| clips | judges | model x [%] | judges y [%] | dbar | S_D | t | p (two-sided) | thesis t, p |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    thesis_tp = {"positive": "2.03, 0.061", "negative": "3.40, 0.005"}
    for mood in _MOODS:
        r0 = res["replicate_0"][mood]
        xs = np.mean([r["x"] for r in r0["clips"]])
        for name, key, ykey in (("thesis-calibrated", "t_test_thesis_calibrated", "y"),
                                ("attentive", "t_test_attentive", "y_attentive")):  # fmt: skip
            ys = np.mean([r[ykey] for r in r0["clips"]])
            dbar, sd, t, pv = _t_txt(r0[key])
            lines.append(f"| {mood} | {name} | {xs:.1f} | {ys:.1f} | {dbar} | {sd} | {t} | {pv} | {thesis_tp[mood]} |")
    lines += [
        "",
        f"All {p['replicates']} replicates (`results.replicates`, `results.pooled`, "
        "`results.pooled_fusion`):",
        "",
        "| clips | judges | replicates with p < 0.05 and model better | t per replicate (min .. max) | "
        "pooled: n, dbar, t, p | fusion model pooled: dbar, t, p |",
        "| --- | --- | ---: | --- | --- | --- |",
    ]
    for mood in _MOODS:
        for name, label in (("thesis_calibrated", "thesis-calibrated"), ("attentive", "attentive")):
            rr = res["replicates"][name][mood]
            ts = [t for t in rr["t"] if t is not None]
            pooled = res["pooled"][name][mood]
            pl = "undefined" if pooled is None else (
                f"{pooled['n']}, {pooled['dbar']:+.2f}, {pooled['t']:.2f}, {pooled['p']:.2g}")
            pf = res["pooled_fusion"][name][mood]
            pl += " | undefined" if pf is None else f" | {pf['dbar']:+.2f}, {pf['t']:.2f}, {pf['p']:.2g}"
            share = rr["share_model_better_p_below_0.05"]
            lines.append(
                f"| {mood} | {label} | {'-' if share is None else f'{100 * share:.0f} %'} | "
                f"{min(ts):.2f} .. {max(ts):.2f} | {pl} |" if ts else f"| {mood} | {label} | - | - | {pl} |"
            )
    lines += [
        "",
        "Accuracy per mood, all clips (mean per clip [%] with 95 % CI; `results.accuracy`):",
        "",
        "| | positive, Viterbi | negative, Viterbi | positive, filtered | negative, filtered | clips right "
        "(majority) pos / neg |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for ch in _CHANNELS:
        a = res["accuracy"][ch]
        lines.append(
            f"| model, {_CHANNEL_LABELS[ch]} | {_ci_txt(a['positive']['viterbi'])} | "
            f"{_ci_txt(a['negative']['viterbi'])} | {_ci_txt(a['positive']['filtered'])} | "
            f"{_ci_txt(a['negative']['filtered'])} | {100 * a['positive']['clips_majority_right']:.0f} % / "
            f"{100 * a['negative']['clips_majority_right']:.0f} % |"
        )
    for name, j in res["accuracy"]["judges"].items():
        cm = res["confusion"]["judges_majority"][name]["row_normalised"]
        lines.append(
            f"| judges, {name.replace('_', '-')} | {_ci_txt(j['positive'])} | {_ci_txt(j['negative'])} | | | "
            f"{100 * cm[0][0]:.0f} % / {100 * cm[1][1]:.0f} % |"
        )
    th = res["thesis"]
    lines.append(
        f"| thesis (real narrators): model / judges | {th['positive']['model_mean']:.1f} / "
        f"{th['positive']['human_mean']:.1f} | {th['negative']['model_mean']:.1f} / "
        f"{th['negative']['human_mean']:.1f} | | | |"
    )
    lines += [
        "",
        "Confusion, rows = true mood, columns = decoded (positive, negative); per 100 ms step (Viterbi) and per "
        "clip (majority of its steps) (`results.confusion`):",
        "",
        "| | " + " | ".join(f"steps: {_CHANNEL_LABELS[ch]}" for ch in _CHANNELS)
        + " | clips: both | clips: fusion |",
        "| --- " * (len(_CHANNELS) + 3) + "|",
    ]
    for i, mood in enumerate(_MOODS):
        cells = []
        for ch in _CHANNELS:
            r = res["confusion"]["steps"][ch]["row_normalised"][i]
            cells.append(f"{r[0]:.3f} / {r[1]:.3f}")
        for ch in ("both", "fusion"):
            c = res["confusion"]["clips_majority"][ch]["counts"][i]
            cells.append(f"{c[0]} / {c[1]}")
        lines.append(f"| true {mood} | " + " | ".join(cells) + " |")
    for key, sw in res["sweeps"].items():
        unit = (1000.0, "extra white joint noise SD [mm]") if key == "noise_std" else (100.0, "dropped frames [%]")
        lines += [
            "",
            f"Sweep over {unit[1]} (default {sw['default'] * unit[0]:g}), model Viterbi accuracy [%], positive / "
            f"negative clips (`results.sweeps.{key}`):",
            "",
            "| " + unit[1] + " | " + " | ".join(_CHANNEL_LABELS[ch] for ch in _CHANNELS)
            + " | body states decoded = performed |",
            "| ---: " * (len(_CHANNELS) + 2) + "|",
        ]
        for k, lv in enumerate(sw["levels"]):
            cells = []
            for ch in _CHANNELS:
                c = sw["channels"][ch]
                cells.append(f"{c['positive']['mean'][k]:.1f} / {c['negative']['mean'][k]:.1f}")
            agree = sw.get("decoded_states", {}).get("agreement_with_performed")
            cells.append("-" if agree is None else f"{100 * agree[k]:.1f} %")
            lines.append(f"| {lv * unit[0]:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_synthetic_pairs(res: dict, examples: dict, path: Path) -> None:
    """Replicate 0's pairs per clip (thesis Figure 4-4 style), accuracies by channel, confusion, two timelines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 2, figsize=(11, 10.5), gridspec_kw={"height_ratios": [3, 2.6, 2]})
    for k, mood in enumerate(_MOODS):
        r0 = res["replicate_0"][mood]
        clip = np.array([r["clip"] for r in r0["clips"]])
        xs = np.array([r["x"] for r in r0["clips"]])
        ys = np.array([r["y"] for r in r0["clips"]])
        ya = np.array([r["y_attentive"] for r in r0["clips"]])
        ax = axes[0, k]
        ax.vlines(clip, np.minimum(xs, ys), np.maximum(xs, ys), color="0.75", lw=2, zorder=1)
        ax.scatter(clip, xs, color="tab:blue", label="model (both channels)", zorder=2)
        ax.scatter(clip, ys, color="tab:orange", marker="s", label="judges, thesis-calibrated", zorder=2)
        ax.scatter(clip, ya, color="tab:green", marker="^", s=18, label="judges, attentive", zorder=2)
        t = r0["t_test_thesis_calibrated"]
        th = res["thesis"][mood]
        ttxt = "undefined" if t is None else f"t = {t['t']:.2f}, p = {t['p']:.3g}"
        ax.set_title(
            f"replicate 0, {mood} clips (n = {clip.size}): model vs calibrated judges {ttxt}\n"
            f"thesis Table {th['table']}: model {th['model_mean']:.1f} %, judges {th['human_mean']:.1f} %",
            fontsize=9,
        )
        ax.set_ylim(0, 105)
        ax.set_xticks(clip)
        ax.set_xlabel("clip")
        ax.set_ylabel("accuracy [%]")
        ax.legend(fontsize=7, loc="lower left")
    ax = axes[1, 0]
    names = [*_CHANNELS, *[f"judges {n}" for n in res["accuracy"]["judges"]]]
    w = 0.38
    for k, mood in enumerate(_MOODS):
        vals, errs = [], []
        for ch in _CHANNELS:
            v = res["accuracy"][ch][mood]["viterbi"]
            vals.append(v["mean"])
            errs.append(0 if v["ci95"] is None else v["mean"] - v["ci95"][0])
        for n in res["accuracy"]["judges"]:
            v = res["accuracy"]["judges"][n][mood]
            vals.append(v["mean"])
            errs.append(0 if v["ci95"] is None else v["mean"] - v["ci95"][0])
        ax.bar(np.arange(len(names)) + (k - 0.5) * w, vals, w, yerr=errs, capsize=2, label=f"{mood} clips")
    for k, mood in enumerate(_MOODS):
        th = res["thesis"][mood]
        ax.axhline(th["model_mean"], color=f"C{k}", ls="--", lw=0.8)
    ax.axhline(50, color="k", lw=0.5)
    ax.set_xticks(np.arange(len(names)), [n.replace("_", " ").replace("judges ", "judges\n") for n in names],
                  fontsize=7)  # fmt: skip
    ax.set_ylim(0, 105)
    ax.set_ylabel("mean accuracy per clip [%]")
    ax.set_title("all clips: mean and 95 % CI (dashed: thesis model means)", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    ax = axes[1, 1]
    cm = np.array(res["confusion"]["steps"]["both"]["row_normalised"])
    ax.imshow(cm, vmin=0, vmax=1, cmap="Blues")
    counts = res["confusion"]["steps"]["both"]["counts"]
    for i in range(2):
        for j in range(2):
            ax.text(j, i, f"{cm[i, j]:.3f}\n({counts[i][j]} steps)", ha="center", va="center",
                    color="white" if cm[i, j] > 0.5 else "black", fontsize=9)  # fmt: skip
    ax.set_xticks([0, 1], [f"decoded {m}" for m in _MOODS])
    ax.set_yticks([0, 1], [f"true {m}" for m in _MOODS])
    ax.set_title("confusion per 100 ms step (Viterbi, both channels)", fontsize=9)
    for k in (0, 1):
        ax = axes[2, k]
        if k not in examples:
            ax.axis("off")
            continue
        ests, mood = examples[k]
        for ch, col in zip(_CHANNELS, ("tab:purple", "tab:brown", "tab:cyan", "tab:olive"), strict=True):
            e = ests[ch]
            ax.plot(e.t, e.p_positive, color=col, lw=0.8, label=f"P(positive), {ch.replace('_', ' ')}")
        e = ests["both"]
        ax.step(e.t, 1 - e.path, where="post", color="k", lw=1, label="Viterbi, both (1 = positive)")
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel("t [s]")
        ax.set_title(f"first {_MOODS[mood]} clip of replicate 0", fontsize=9)
        ax.legend(fontsize=6, loc="center right")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def plot_synthetic_sweeps(res: dict, path: Path) -> None:
    """Model accuracy against Kinect joint noise and dropped frames, per channel and mood; the judges' level."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, grid = plt.subplots(2, 2, figsize=(11, 7.6), sharex="col", gridspec_kw={"height_ratios": [3, 2]})
    axes = grid[0]
    labels = {"noise_std": "extra white joint noise SD [mm] (+ fitted Kinect model)", "drop_rate": "dropped skeleton frames [%]"}
    scale = {"noise_std": 1000.0, "drop_rate": 100.0}
    colors = {"both": "tab:blue", "body_only": "tab:red", "face_only": "tab:green", "fusion": "tab:purple"}
    for ax, (key, sw) in zip(axes, res["sweeps"].items(), strict=True):
        lv = np.array(sw["levels"]) * scale[key]
        for ch in _CHANNELS:
            for mood, ls, mk in (("positive", "-", "o"), ("negative", "--", "s")):
                c = sw["channels"][ch][mood]
                mean = np.array(c["mean"])
                ax.plot(lv, mean, ls=ls, marker=mk, ms=3, color=colors[ch],
                        label=f"{ch.replace('_', ' ')}, {mood}")  # fmt: skip
                if all(ci is not None for ci in c["ci95"]):
                    lo = np.array([ci[0] for ci in c["ci95"]])
                    hi = np.array([ci[1] for ci in c["ci95"]])
                    ax.fill_between(lv, lo, hi, color=colors[ch], alpha=0.08)
        for mood, ls in (("positive", "-"), ("negative", "--")):
            ax.axhline(res["accuracy"]["judges"]["thesis_calibrated"][mood]["mean"], color="tab:orange", ls=ls,
                       lw=1, label=f"judges (thesis-calibrated), {mood}")  # fmt: skip
        ax.axvline(sw["default"] * scale[key], color="0.6", lw=0.8, ls=":")
        ax.set_ylim(0, 102)  # room for the fusion model at 100 %
        ax.grid(alpha=0.3)
        ax2 = grid[1, list(res["sweeps"]).index(key)]
        for ch in _CHANNELS:
            c = sw["channels"][ch]
            bal = 0.5 * (np.array(c["positive"]["mean"]) + np.array(c["negative"]["mean"]))
            ax2.plot(lv, bal, marker="o", ms=3, color=colors[ch], label=ch.replace("_", " "))
        agree = 100 * np.array(sw["decoded_states"]["agreement_with_performed"])
        ax2.plot(lv, agree, color="k", ls=":", lw=1, label="body states decoded = performed")
        j = res["accuracy"]["judges"]["thesis_calibrated"]
        ax2.axhline(0.5 * (j["positive"]["mean"] + j["negative"]["mean"]), color="tab:orange", lw=1,
                    label="judges (thesis-calibrated)")  # fmt: skip
        ax2.axhline(50, color="k", lw=0.5)
        ax2.axvline(sw["default"] * scale[key], color="0.6", lw=0.8, ls=":")
        ax2.set_ylim(0, 102)
        ax2.set_xlabel(labels[key])
        ax2.grid(alpha=0.3)
    axes[0].set_ylabel("model accuracy per clip (Viterbi) [%]")
    grid[1, 0].set_ylabel("mean of both moods [%]")
    grid[1, 1].legend(fontsize=6.5, loc="lower left", ncol=2)
    axes[1].legend(fontsize=6.5, loc="lower left", ncol=2)
    fig.suptitle("What each channel contributes: sensor sweeps on the same narrators (dotted: default sensor)",
                 fontsize=10)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


# Part name -> runner(args, out_dir) -> JSON-ready results; each part writes OUT/<part>.json.
PARTS: dict[str, Callable[[argparse.Namespace, Path], dict]] = {"thesis": run_thesis, "synthetic": run_synthetic}


def _jsonable(v: object) -> object:
    if isinstance(v, dict):
        return {str(k): _jsonable(w) for k, w in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(w) for w in v]
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else str(f)
    if isinstance(v, (np.integer, np.bool_)):
        return v.item()
    return v


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--part", choices=sorted(PARTS), default="thesis", help="which part to run")
    parser.add_argument("--data", default=str(DEFAULT_DATA), help="typed-in thesis tables (JSON)")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output directory for JSON and PNG files")
    syn = parser.add_argument_group("part synthetic")
    syn.add_argument("--seed", type=int, default=0, help="root seed of narrators, judges and calibration")
    syn.add_argument("--replicates", type=int, default=8, help="repetitions of the whole clip protocol")
    syn.add_argument("--positive-clips", type=int, default=15, help="positive clips per replicate (thesis: 15)")
    syn.add_argument("--negative-clips", type=int, default=13, help="negative clips per replicate (thesis: 13)")
    syn.add_argument("--clip-seconds", type=float, default=30.0, help="clip length [s], one narrator each")
    syn.add_argument("--judges", type=int, default=175, help="simulated judges per clip (thesis: 42 + 133)")
    syn.add_argument("--glimpses", type=int, default=5, help="moments of a clip each judge takes in")
    syn.add_argument("--calibration-clips", type=int, default=80,
                     help="separate clips that fix the judges' knowledge and calibration")  # fmt: skip
    syn.add_argument("--noise-levels", type=float, nargs="+", default=[0.0, 0.005, 0.01, 0.02, 0.04, 0.07, 0.1],
                     metavar="M", help="extra white Kinect joint noise SDs to sweep [m], on top of the fitted model")  # fmt: skip
    syn.add_argument("--drop-levels", type=float, nargs="+", default=[0.0, 0.02, 0.1, 0.2, 0.3, 0.5],
                     metavar="P", help="dropped-frame shares to sweep")  # fmt: skip
    add_task_map_arguments(syn, "replicate")
    args = parser.parse_args(argv)
    check_task_map_arguments(parser, args)
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    try:
        results = PARTS[args.part](args, out_dir)
    except (OSError, ValueError, KeyError, SeamlessError) as exc:  # a bad data file, a failed task: one line
        return fail("exp2_mood.py", exc)
    config = run_config("exp2_mood.py", args, argv, paths=("data", "out"))
    path = write_results(out_dir / f"{args.part}.json", _jsonable({"config": config, "results": results}))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
