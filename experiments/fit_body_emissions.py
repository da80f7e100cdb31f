r"""Fit the thesis' body emission table P(state | mood) on the training split of the real-motion corpus.

Usage::

    .venv/bin/python experiments/fit_body_emissions.py --bandai /work/data/bandai/dataset-1 \\
        [--corpus experiments/data/body_corpus.json] [--write assets/weights/body_emissions_bandai.json]

The ten body states come from ``body_states`` with the shipped thresholds; the rows are the smoothed state
frequencies of the training clips by mood (positive: happy; negative: sad and angry, pooled). Two choices are
made on the validation split, by the mean log-probability of the true mood per step under the body-only
filter (a proper scoring rule): the additive smoothing (0.5, 1, 5) and whether the extra styles (proud ->
positive, not-confident and tired -> negative) join the counts. The test split is not read. A four-row table
(happy, sad, angry, normal) is counted the same way for the four-class comparison and stored beside it.
"""

from __future__ import annotations

import argparse
import datetime
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from perception import MoodHMM, body_states, read_skeleton  # noqa: E402
from perception.body_mood import read_corpus  # noqa: E402
from perception.hmm.emission_sets import EmissionSet, count_states, fit_emissions, write_emission_set  # noqa: E402
from seamless_sim.provenance import source_state  # noqa: E402

MOOD_INDEX = {"positive": 0, "negative": 1}
STYLES4 = ("happy", "sad", "angry", "normal")
SMOOTHING = (0.5, 1.0, 5.0)
GATES = (0.10, 0.18, 0.30, 0.50, 0.80)  # [m/s] hands-moving gates compared on validation (0.18 is shipped)


def clip_states(clips: list, root: Path, motion_min: float | None = None) -> dict[str, np.ndarray]:
    """Body-state labels of each clip (by id); a clip whose file fails to load is reported and skipped."""
    out = {}
    kw = {} if motion_min is None else {"motion_min": motion_min}
    for c in clips:
        try:
            out[c.id] = np.asarray(body_states(read_skeleton(c.path(root)), **kw).labels)
        except Exception as exc:  # noqa: BLE001 - a failing file is noted, the rest goes on
            print(f"skipped {c.id}: {exc}", file=sys.stderr)
    return out


def val_score(table: np.ndarray, clips: list, states: dict) -> dict:
    """Mean log P(true mood) per valid step (body-only filter) and per-step accuracy on labelled clips."""
    hmm = MoodHMM(emissions=table)
    logp, right, n = 0.0, 0, 0
    for c in clips:
        lab = states[c.id]
        ok = lab >= 0
        p = hmm.filter(lab)[ok]
        truth = MOOD_INDEX[c.mood]
        pt = p if truth == 0 else 1 - p
        logp += float(np.log(np.maximum(pt, 1e-12)).sum())
        right += int(((p < 0.5).astype(int) == truth).sum())
        n += int(ok.sum())
    return {"mean_log_p_true": logp / max(n, 1), "step_accuracy": right / max(n, 1), "steps": n}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bandai", type=Path, required=True, help="folder with the dataset-1_*.bvh files")
    ap.add_argument("--corpus", type=Path, default=ROOT / "experiments/data/body_corpus.json")
    ap.add_argument(
        "--write", type=Path, default=None, help="write the chosen table here (emission-set JSON)"
    )
    args = ap.parse_args()
    clips, index = read_corpus(args.corpus)
    use = [c for c in clips if c.split in ("train", "validation")]  # the test split is never read here
    states = clip_states(use, args.bandai)
    use = [c for c in use if c.id in states]
    train = [c for c in use if c.split == "train"]
    val = [c for c in use if c.split == "validation" and c.core and c.mood != "neutral"]
    candidates = []
    for extras in (False, True):
        fit_clips = [c for c in train if c.mood in MOOD_INDEX and (c.core or extras)]
        counts = count_states([states[c.id] for c in fit_clips], [MOOD_INDEX[c.mood] for c in fit_clips])
        for s in SMOOTHING:
            table = fit_emissions(counts, s)
            score = val_score(table, val, states)
            candidates.append({"extras": extras, "smoothing": s, "counts": counts.tolist(), "table": table.tolist(),
                               "clips": len(fit_clips), "validation": score})  # fmt: skip
            print(
                f"extras={extras!s:5} smoothing={s:<4} clips {len(fit_clips):2d} | validation log p "
                f"{score['mean_log_p_true']:+.4f} step acc {score['step_accuracy']:.3f} ({score['steps']} steps)"
            )
    best = max(candidates, key=lambda d: d["validation"]["mean_log_p_true"])
    thesis_val = val_score(MoodHMM().emissionprob_, val, states)
    print(
        f"chosen: extras={best['extras']} smoothing={best['smoothing']}; thesis table on validation: "
        f"log p {thesis_val['mean_log_p_true']:+.4f} step acc {thesis_val['step_accuracy']:.3f}"
    )
    # Evidence on the state thresholds: the hands-moving gate (the one threshold body_states takes), with the
    # chosen smoothing and styles; reported, not shipped (the gate is shared by the whole body-state layer).
    gate_check = []
    for gate in GATES:
        st = clip_states(use, args.bandai, gate)
        fit_clips = [c for c in train if c.mood in MOOD_INDEX and (c.core or best["extras"]) and c.id in st]
        counts_g = count_states([st[c.id] for c in fit_clips], [MOOD_INDEX[c.mood] for c in fit_clips])
        score = val_score(fit_emissions(counts_g, best["smoothing"]), val, st)
        gate_check.append({"motion_min": gate, "validation": score})
        print(f"motion gate {gate:.2f} m/s | validation log p {score['mean_log_p_true']:+.4f} "
              f"step acc {score['step_accuracy']:.3f}")
    fit4 = [c for c in train if c.style in STYLES4]
    counts4 = count_states([states[c.id] for c in fit4], [STYLES4.index(c.style) for c in fit4], n_moods=4)
    table4 = fit_emissions(counts4, best["smoothing"])
    print("P(state | mood), rows positive / negative:")
    for row in np.asarray(best["table"]):
        print("  " + " ".join(f"{v:.3f}" for v in row))
    if args.write is not None:
        prov = {
            "source": index["licences"]["bandai-namco-research-motiondataset-1"]["attribution"],
            "licence": index["licences"]["bandai-namco-research-motiondataset-1"]["name"],
            "corpus_index": "experiments/data/body_corpus.json",
            "split": "train (contents " + ", ".join(index["splits"]["train"]) + ")",
            "chosen_on": "validation (contents " + ", ".join(index["splits"]["validation"]) + "): mean log "
            "P(true mood) per step of the body-only filter; the test split was not read",
            "moods": {"positive": ["happy"] + (["proud"] if best["extras"] else []),
                      "negative": ["sad", "angry"] + (["not-confident", "tired"] if best["extras"] else [])},
            "states": "body_states with the shipped thresholds and motion gate",
            "smoothing": best["smoothing"],
            "extras": best["extras"],
            "counts": best["counts"],
            "validation": best["validation"],
            "validation_thesis_table": thesis_val,
            "candidates": [{k: v for k, v in d.items() if k in ("extras", "smoothing", "clips", "validation")}
                           for d in candidates],
            "motion_gate_check": gate_check,
            "style_table": {"styles": list(STYLES4), "counts": counts4.tolist(), "table": table4.tolist()},
            "date": datetime.date.today().isoformat(),
            "command": "experiments/fit_body_emissions.py " + " ".join(sys.argv[1:]),
            "code": source_state(ROOT),
        }  # fmt: skip
        write_emission_set(args.write, EmissionSet("bandai_fitted", np.asarray(best["table"]), prov))
        print(f"wrote {args.write}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
