"""Skeleton -> body-state recovery on synthetic narrators at Kinect-like noise.

Synthetic persons (``perception.SyntheticBody``: the Kinect noise model fitted to real recordings, 2 % dropped frames,
untracked hands now and then) tell stories whose mood switches every 5-20 s. ``perception.body_states``
decodes their skeletons; the script prints the agreement with the generator's intended states over all
100 ms steps, the per-state recall and the confusion matrix (rows intended, columns decoded, last column
= flagged steps), and saves them as ``confusion.png`` and ``results.json`` in ``--out``. It also checks
the generated state frequencies against the emission rows and the mean triangle against thesis Table 3-9,
and times the generator (one 100 ms step per call, as the guessing-game environment calls it), the online
tracker and the batch decoder against real time.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from perception import BodyStateTracker, SyntheticBody, body_states  # noqa: E402
from perception.thesis import BODY_STATES, EMISSIONS, MOODS, STATE_PERIOD, TRIANGLE_BY_MOOD  # noqa: E402

HERE = Path(__file__).parent


def switching_moods(rng: np.random.Generator, n_steps: int, lo: float, hi: float) -> np.ndarray:
    """Mood per 100 ms step, switching after uniform lo..hi seconds."""
    out: list[int] = []
    m = int(rng.integers(2))
    while len(out) < n_steps:
        out += [m] * int(rng.integers(round(lo / STATE_PERIOD), round(hi / STATE_PERIOD) + 1))
        m = 1 - m
    return np.array(out[:n_steps], dtype=np.int64)


def time_online(seed: int, seconds: float) -> dict[str, float]:
    """CPU time per 100 ms step of SyntheticBody.advance and BodyStateTracker.push, one step per call."""
    rng = np.random.default_rng(seed)
    moods = switching_moods(rng, int(seconds / STATE_PERIOD), 5.0, 20.0)
    body = SyntheticBody(rng)
    tracker = BodyStateTracker()
    t_gen = t_track = 0.0
    for m in moods:
        t0 = time.perf_counter()
        chunk = body.advance(int(m))
        t1 = time.perf_counter()
        tracker.push(chunk.skeleton)
        t_track += time.perf_counter() - t1
        t_gen += t1 - t0
    n = moods.size
    return {"generator_ms_per_step": 1e3 * t_gen / n, "tracker_ms_per_step": 1e3 * t_track / n}


def plot_confusion(cm: np.ndarray, agreement: float, path: Path) -> None:
    rows = cm.sum(axis=1, keepdims=True)
    frac = np.divide(cm, rows, out=np.zeros(cm.shape), where=rows > 0)
    fig, ax = plt.subplots(figsize=(7.5, 6.2))
    im = ax.imshow(frac, cmap="Blues", vmin=0, vmax=1)
    for i in range(cm.shape[0]):
        for j in range(cm.shape[1]):
            if cm[i, j]:
                ax.text(j, i, str(cm[i, j]), ha="center", va="center", fontsize=7,
                        color="white" if frac[i, j] > 0.5 else "black")  # fmt: skip
    ax.set_xticks(range(len(BODY_STATES) + 1), [*BODY_STATES, "-"])
    ax.set_yticks(range(len(BODY_STATES)), BODY_STATES)
    ax.set_xlabel("decoded by body_states ('-' = flagged, no usable data)")
    ax.set_ylabel("intended by SyntheticBody")
    ax.set_title(f"Body states at Kinect-like noise: {100 * agreement:.1f} % of 100 ms steps agree")
    fig.colorbar(im, ax=ax, label="fraction of the intended state's steps")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--out", type=Path, default=HERE / "results" / "state_recovery", help="output folder")
    p.add_argument("--persons", type=int, default=8, help="synthetic persons (default 8)")
    p.add_argument("--seconds", type=float, default=300.0, help="story length per person [s] (default 300)")
    p.add_argument("--switch", type=float, nargs=2, default=(5.0, 20.0), metavar=("MIN", "MAX"),
                   help="mood switch interval [s] (default 5 20)")  # fmt: skip
    p.add_argument("--noise", type=float, default=0.0,
                   help="extra white sensor noise per joint and axis [m], on top of the fitted Kinect model")
    p.add_argument("--drop", type=float, default=0.02, help="fraction of dropped frames")
    args = p.parse_args()
    if args.persons < 1 or args.seconds < 1.0 or args.switch[0] <= 0 or args.switch[1] < args.switch[0]:
        p.error("need --persons >= 1, --seconds >= 1 and 0 < MIN <= MAX for --switch")
    args.out.mkdir(parents=True, exist_ok=True)

    rng = np.random.default_rng(args.seed)
    n_steps = int(round(args.seconds / STATE_PERIOD))
    intended_all, decoded_all, moods_all, tri_all = [], [], [], []
    per_person = []
    t_decode = 0.0
    for _ in tqdm(range(args.persons), desc="persons"):
        moods = switching_moods(rng, n_steps, *args.switch)
        body = SyntheticBody(rng, noise_std=args.noise, drop_rate=args.drop)
        chunk = body.advance(moods)
        t0 = time.perf_counter()
        res = body_states(chunk.skeleton)
        t_decode += time.perf_counter() - t0
        labels = res.labels[:n_steps]
        per_person.append(float((labels == chunk.states).mean()))
        intended_all.append(chunk.states)
        decoded_all.append(labels)
        moods_all.append(moods)
        f = res.features
        tri = np.stack([f.dx, f.dy, f.dz, f.l2], axis=1)[:n_steps]
        tri[~f.valid[:n_steps]] = np.nan
        tri_all.append(tri)
    intended = np.concatenate(intended_all)
    decoded = np.concatenate(decoded_all)
    moods = np.concatenate(moods_all)
    tri = np.concatenate(tri_all)
    agreement = float((decoded == intended).mean())
    n_states = len(BODY_STATES)
    cm = np.zeros((n_states, n_states + 1), dtype=np.int64)  # last column: flagged steps
    np.add.at(cm, (intended, np.where(decoded >= 0, decoded, n_states)), 1)
    recall = {BODY_STATES[s]: float(cm[s, s] / cm[s].sum()) if cm[s].sum() else None for s in range(n_states)}

    freq = {}
    triangle = {}
    for m, name in enumerate(MOODS):
        sel = moods == m
        freq[name] = (np.bincount(intended[sel], minlength=n_states) / sel.sum()).round(4).tolist()
        ok = sel & np.isfinite(tri).all(axis=1)
        triangle[name] = dict(zip(("dx", "dy", "dz", "l2"), tri[ok].mean(axis=0).round(4).tolist()))

    timing = time_online(args.seed + 1, 60.0)
    story_s = args.persons * args.seconds
    timing["decode_realtime_factor"] = story_s / t_decode

    lo, hi = args.switch
    print(f"persons {args.persons} x {args.seconds:.0f} s, mood switches every {lo:g}-{hi:g} s, "
          f"fitted Kinect noise + {1e3 * args.noise:g} mm white, {100 * args.drop:g} % dropped frames")  # fmt: skip
    people = ", ".join(f"{100 * a:.1f}" for a in per_person)
    print(f"agreement with the intended states: {100 * agreement:.2f} % of {intended.size} steps "
          f"(per person {people}); flagged steps {100 * (decoded < 0).mean():.2f} %")  # fmt: skip
    print("per-state recall: " + "  ".join(f"{k} {100 * v:.1f}" for k, v in recall.items() if v is not None))
    print(f"confusion (rows intended {BODY_STATES[0]}..{BODY_STATES[-1]}, columns decoded "
          f"{BODY_STATES[0]}..{BODY_STATES[-1]}, -):")
    print("      " + " ".join(f"{c:>5}" for c in [*BODY_STATES, "-"]))
    for s in range(n_states):
        print(f"  {BODY_STATES[s]}   " + " ".join(f"{v:5d}" for v in cm[s]))
    for name in MOODS:
        print(f"{name}: state frequencies {freq[name]}")
        print(f"{' ' * len(name)}  emission row       {EMISSIONS[MOODS.index(name)].round(4).tolist()}")
        print(f"{' ' * len(name)}  mean triangle {triangle[name]} vs Table 3-9 {TRIANGLE_BY_MOOD[name]}")
    gen, trk = timing["generator_ms_per_step"], timing["tracker_ms_per_step"]
    print(f"generator {gen:.3f} ms CPU per 100 ms step ({100 / gen:.0f}x real time), "
          f"online tracker {trk:.3f} ms per step ({100 / trk:.0f}x), "
          f"batch body_states {timing['decode_realtime_factor']:.0f}x real time")  # fmt: skip

    plot_confusion(cm, agreement, args.out / "confusion.png")
    out = {
        "config": {k: (str(v) if isinstance(v, Path) else (list(v) if isinstance(v, tuple) else v))
                   for k, v in vars(args).items()},  # fmt: skip
        "agreement": agreement,
        "per_person_agreement": per_person,
        "flagged_fraction": float((decoded < 0).mean()),
        "recall": recall,
        "confusion": {"rows": list(BODY_STATES), "columns": [*BODY_STATES, "-"], "counts": cm.tolist()},
        "state_frequencies": freq,
        "emission_rows": {name: EMISSIONS[m].round(4).tolist() for m, name in enumerate(MOODS)},
        "mean_triangle": triangle,
        "table_3_9": TRIANGLE_BY_MOOD,
        "timing": timing,
        "machine": platform.platform(),
    }
    (args.out / "results.json").write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {args.out / 'confusion.png'} and {args.out / 'results.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
