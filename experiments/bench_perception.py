"""Perception benchmark: skeleton -> features -> states -> mood, Viterbi against hmmlearn, face CNN images/s.

Every figure is the best of ``--repeat`` runs, measured in this process, on one core (the script pins numpy,
BLAS and torch to one thread before importing them, unless ``--threads`` says otherwise). Parts:

* ``pipeline``: a synthetic recording (``perception.synthetic.SyntheticPerson``, skeleton only) through
  ``body_states`` (LMA features + Table 3-10) and the mood HMM (filter + Viterbi); frames/s and the factor
  over real time (30 frames/s). Also the online path: 100 ms chunks through ``BodyStateTracker`` and
  ``MoodOnlineFilter``. Target: >= 1000x real time, i.e. >= 30,000 frames/s.
* ``viterbi``: ``MoodHMM.decode`` against hmmlearn's ``CategoricalHMM.decode`` on the same model (thesis
  emissions, a constant sticky transition matrix), a batch of 10,000 sequences of 100 steps and one sequence
  of 1,000,000 steps; symbols/s and ratios; states and log-probabilities compared. Targets: >= 3x on the
  batch, >= 1x on the long sequence. Also our face-driven (time-varying) Viterbi and the forward filter, which
  hmmlearn does not offer.
* ``face``: ``FaceClassifier.predict_proba`` images/s at batch 1 and 64 (the shipped checkpoint).

Usage::

    flock /tmp/seamless-train.lock .venv/bin/python experiments/bench_perception.py \
        --out experiments/results/bench
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results" / "bench"
PARTS = ("pipeline", "viterbi", "face")


def _pin_threads(n: int) -> None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
        os.environ[var] = str(n)


def best_time(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Best wall time [s] of ``repeat`` calls, and the last result."""
    best = float("inf")
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_pipeline(args: argparse.Namespace) -> dict[str, Any]:
    import numpy as np

    from perception.hmm import MoodHMM
    from perception.states import BodyStateTracker, body_states
    from perception.synthetic.person import SyntheticPerson

    rng = np.random.default_rng(args.seed)
    n_steps = int(round(args.duration / 0.1))
    person = SyntheticPerson(rng, face_images=False, face_scores=True)
    moods = person.mood_timeline(n_steps)
    rec = person.record(moods)
    seq = rec.skeleton
    n_frames = len(seq)
    hmm = MoodHMM()
    # Face-driven transitions as in live use (scores from the generator: the CNN is benchmarked separately).
    face = np.zeros((n_steps, 7))

    def batch() -> Any:
        st = body_states(seq)
        tr = hmm.transitions(face[: len(st)])
        return hmm.filter(st.labels, transitions=tr), hmm.viterbi(st.labels, transitions=tr)

    t_states, st = best_time(lambda: body_states(seq), args.repeat)
    t_total, _ = best_time(batch, args.repeat)
    labels = st.labels
    t_mood, _ = best_time(
        lambda: (hmm.filter(labels, face=face[: len(labels)]), hmm.viterbi(labels, face=face[: len(labels)])),
        args.repeat,
    )

    chunk = 0.1

    def online() -> int:
        tracker = BodyStateTracker()
        filt = hmm.online()
        n = 0
        t_end = float(seq.t[0])
        i = 0
        while i < n_frames:
            t_end += chunk
            j = int(np.searchsorted(seq.t, t_end, side="left"))
            if j > i:
                for s in tracker.push(seq[i:j]).labels.tolist():
                    filt.step(int(s))
                    n += 1
            i = j
        for s in tracker.flush().labels.tolist():
            filt.step(int(s))
            n += 1
        return n

    t_online, n_online = best_time(online, max(1, args.repeat // 2))
    # Live use as in the guessing game: a person rendered 100 ms at a time (face images included) and the
    # estimator fed each chunk (body states online, one CNN face per classified step at batch 1).
    from perception.estimator import MoodEstimator
    from perception.face import FaceClassifier

    def live(
        face_stride: int, face_fps: float = 30.0, frame_stride: int = 1, model: str = "thesis", n_live: int = 300
    ) -> tuple[float, float]:
        p = SyntheticPerson(
            np.random.default_rng(args.seed + 1),
            face_images=True,
            face_scores=False,
            face_fps=face_fps,
            face_frame_stride=frame_stride,
        )
        # The cartoon faces are read by the CNN trained on them, as in the game.
        est = MoodEstimator(
            model=model,
            classifier=FaceClassifier.load("synthetic"),
            face_stride=face_stride,
            use_given_scores=False,
        )
        t_gen = t_est = 0.0
        for m in p.mood_timeline(n_live):
            t0 = time.perf_counter()
            c = p.step(int(m))
            t1 = time.perf_counter()
            est.push(c.skeleton, c.faces)
            t_est += time.perf_counter() - t1
            t_gen += t1 - t0
        return 1e3 * t_gen / n_live, 1e3 * t_est / n_live

    live_res = {}
    configs = {
        # 30 Hz faces, all rendered; the estimator classifies the last face of every (k-th) step.
        "stride_1": dict(face_stride=1),
        "stride_3": dict(face_stride=3),
        # The guessing game before: a 10 Hz face camera, every face rendered, every 2nd step classified.
        "game_10hz_stride_2": dict(face_stride=2, face_fps=10.0),
        # Rendering only the faces that are classified: 30 Hz expression process, every 6th frame delivered
        # (5 Hz: one face every 2nd step); thesis and fusion estimators.
        "game_frame_stride_6": dict(face_stride=1, frame_stride=6),
        "game_frame_stride_6_fusion": dict(face_stride=1, frame_stride=6, model="fusion"),
    }
    for name, cfg in configs.items():
        gen_ms, est_ms = live(**cfg)  # type: ignore[arg-type]
        live_res[name] = {"config": cfg, "person_ms_per_step": gen_ms, "estimator_ms_per_step": est_ms}
        print(
            f"[pipeline] live {name} {cfg}: SyntheticPerson.step {gen_ms:.2f} ms + "
            f"MoodEstimator.push {est_ms:.2f} ms per 100 ms step = {100.0 / (gen_ms + est_ms):.0f}x real time"
        )

    fps = 30.0
    res = {
        "live": live_res,
        "frames": n_frames,
        "steps": len(labels),
        "recording_s": n_frames / fps,
        "batch_states_s": t_states,
        "batch_mood_s": t_mood,
        "batch_total_s": t_total,
        "batch_frames_per_s": n_frames / t_total,
        "batch_x_real_time": n_frames / fps / t_total,
        "states_frames_per_s": n_frames / t_states,
        "mood_steps_per_s": len(labels) / t_mood,
        "online_s": t_online,
        "online_steps": n_online,
        "online_frames_per_s": n_frames / t_online,
        "online_x_real_time": n_frames / fps / t_online,
        "online_ms_per_100ms_chunk": 1e3 * t_online / max(n_online, 1),
        "target_frames_per_s": 30_000,
    }
    print(
        f"[pipeline] {n_frames} frames ({n_frames / fps:.0f} s): batch skeleton->states->mood "
        f"{res['batch_frames_per_s']:,.0f} frames/s = {res['batch_x_real_time']:,.0f}x real time "
        f"(states {t_states * 1e3:.1f} ms, mood {t_mood * 1e3:.1f} ms; target >= 30,000 frames/s = 1000x)"
    )
    print(
        f"[pipeline] online, 100 ms chunks: {res['online_frames_per_s']:,.0f} frames/s = "
        f"{res['online_x_real_time']:,.0f}x real time ({res['online_ms_per_100ms_chunk']:.2f} ms per step)"
    )
    return res


def bench_viterbi(args: argparse.Namespace) -> dict[str, Any]:
    import numpy as np
    from hmmlearn.hmm import CategoricalHMM

    import hmmlearn
    from perception.hmm import MoodHMM

    rng = np.random.default_rng(args.seed)
    a = np.array([[0.95, 0.05], [0.1, 0.9]])
    ours = MoodHMM()
    ref = CategoricalHMM(n_components=2, n_features=10, init_params="", params="")
    ref.startprob_ = ours.startprob_.copy()
    ref.transmat_ = a.copy()
    ref.emissionprob_ = ours.emissionprob_.copy()
    res: dict[str, Any] = {"hmmlearn_version": hmmlearn.__version__, "transmat": a.tolist()}

    # Observations drawn from the model itself, so that the paths are realistic (long runs of one mood).
    cum = np.cumsum(ours.emissionprob_, axis=1)

    def sample(n_seq: int, n: int) -> Any:
        states = np.empty((n_seq, n), dtype=np.int64)
        if n_seq == 1:
            # Alternating runs with geometric lengths (mean 1 / a_switch).
            parts, total, s = [], 0, int(rng.random() < 0.5)
            while total < n:
                run = int(rng.geometric(a[s, 1 - s]))
                parts.append(np.full(run, s))
                total += run
                s = 1 - s
            states[0] = np.concatenate(parts)[:n]
        else:
            s = (rng.random(n_seq) < 0.5).astype(np.int64)
            for t in range(n):
                if t:
                    s = np.where(rng.random(n_seq) < a[s, 1 - s], 1 - s, s)
                states[:, t] = s
        u = rng.random((n_seq, n))
        x = np.empty((n_seq, n), dtype=np.int64)
        for k in (0, 1):
            m = states == k
            x[m] = np.searchsorted(cum[k], u[m], side="right")
        return np.minimum(x, 9)

    cases = {"batch_10000x100": sample(10_000, 100), "single_1000000": sample(1, 1_000_000)[0]}
    for name, x in cases.items():
        n_sym = x.size
        if x.ndim == 2:
            xr = x.reshape(-1, 1)
            lengths = [x.shape[1]] * x.shape[0]
            t_ref, (lp_ref, s_ref) = best_time(lambda: ref.decode(xr, lengths=lengths), args.repeat)
        else:
            t_ref, (lp_ref, s_ref) = best_time(lambda: ref.decode(x.reshape(-1, 1)), args.repeat)
        t_dec, (lp, s) = best_time(lambda: ours.decode(x, transitions=a), args.repeat)
        t_vit, _ = best_time(lambda: ours.viterbi(x, transitions=a), args.repeat)
        lp_total = float(np.sum(lp))
        agree = float(np.mean(np.asarray(s).ravel() == s_ref))
        # Where paths differ, both must be optimal (exact ties broken differently).
        lp_of_ref_path = float(np.sum(ours.log_joint(x, s_ref.reshape(x.shape), a)))
        same_score = bool(abs(lp_of_ref_path - lp_total) < 1e-6 * n_sym)
        entry = {
            "symbols": n_sym,
            "hmmlearn_decode_s": t_ref,
            "ours_decode_s": t_dec,
            "ours_viterbi_s": t_vit,
            "hmmlearn_symbols_per_s": n_sym / t_ref,
            "ours_decode_symbols_per_s": n_sym / t_dec,
            "ours_viterbi_symbols_per_s": n_sym / t_vit,
            "ratio_decode": t_ref / t_dec,
            "ratio_viterbi": t_ref / t_vit,
            "log_prob_hmmlearn": float(lp_ref),
            "log_prob_ours": lp_total,
            "path_agreement": agree,
            "hmmlearn_path_scores_equal": same_score,
            "target_ratio": 3.0 if x.ndim == 2 else 1.0,
        }
        res[name] = entry
        print(
            f"[viterbi] {name}: hmmlearn decode {n_sym / t_ref:,.0f} sym/s ({t_ref * 1e3:.1f} ms); "
            f"ours decode {n_sym / t_dec:,.0f} sym/s ({t_dec * 1e3:.1f} ms) = {t_ref / t_dec:.2f}x, "
            f"viterbi only {t_ref / t_vit:.2f}x (target >= {entry['target_ratio']:.0f}x); paths agree {agree:.4%}, "
            f"log p {lp_total:.6f} vs {float(lp_ref):.6f}"
        )

    # Time-varying (face-driven) transitions, and the forward filter: no hmmlearn counterpart.
    for name, (n_seq, n) in {"batch_10000x100": (10_000, 100), "single_1000000": (1, 1_000_000)}.items():
        x = cases[name]
        face = rng.dirichlet(np.full(7, 0.3), size=(n_seq, n)).reshape(*x.shape, 7)
        trans = ours.transitions(face)
        t_tv, _ = best_time(lambda: ours.viterbi(x, transitions=trans), args.repeat)
        t_f, _ = best_time(lambda: ours.filter(x, transitions=trans), args.repeat)
        t_fc, _ = best_time(lambda: ours.filter(x, transitions=a), args.repeat)
        res[name]["time_varying_viterbi_symbols_per_s"] = x.size / t_tv
        res[name]["time_varying_filter_symbols_per_s"] = x.size / t_f
        res[name]["constant_filter_symbols_per_s"] = x.size / t_fc
        print(
            f"[viterbi] {name}: face-driven Viterbi {x.size / t_tv:,.0f} sym/s, "
            f"filter {x.size / t_f:,.0f} sym/s (constant transitions: filter {x.size / t_fc:,.0f} sym/s)"
        )
    return res


def bench_face(args: argparse.Namespace) -> dict[str, Any]:
    import numpy as np
    import torch

    from perception.face import FaceClassifier
    from perception.synthetic import synthetic_face_dataset

    clf = FaceClassifier.load("synthetic")
    images, _ = synthetic_face_dataset(256, np.random.default_rng(args.seed))
    res: dict[str, Any] = {"torch_threads": torch.get_num_threads(), "checkpoint": clf.meta.get("path")}
    for batch in (1, 64):
        n_calls = max(1, min(200, 2048 // batch)) if batch == 1 else 8
        sel = [images[(i * batch) % 256 : (i * batch) % 256 + batch] for i in range(n_calls)]
        sel = [s if len(s) == batch else images[:batch] for s in sel]
        clf.predict_proba(sel[0])  # warm-up

        def run_all(sel: list[Any] = sel) -> None:
            for s in sel:
                clf.predict_proba(s)

        t, _ = best_time(run_all, args.repeat)
        ips = n_calls * batch / t
        res[f"batch_{batch}_images_per_s"] = ips
        res[f"batch_{batch}_ms_per_call"] = 1e3 * t / n_calls
        print(f"[face] batch {batch}: {ips:,.0f} images/s ({1e3 * t / n_calls:.2f} ms per call)")
    return res


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--part", choices=(*PARTS, "all"), default="all")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--repeat", type=int, default=5, help="runs per measurement (best counts)")
    parser.add_argument("--duration", type=float, default=120.0, help="pipeline: recording length [s]")
    parser.add_argument("--threads", type=int, default=1, help="numpy/BLAS/torch threads (1 = one core)")
    args = parser.parse_args(argv)
    _pin_threads(args.threads)
    import torch

    torch.set_num_threads(args.threads)
    parts = PARTS if args.part == "all" else (args.part,)
    results: dict[str, Any] = {
        "command": " ".join([Path(sys.argv[0]).name, *(argv if argv is not None else sys.argv[1:])]),
        "config": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
        "machine": {
            "python": platform.python_version(),
            "processor": platform.processor(),
            "cpus": os.cpu_count(),
        },
    }
    for part in parts:
        results[part] = {"pipeline": bench_pipeline, "viterbi": bench_viterbi, "face": bench_face}[part](args)
    args.out.mkdir(parents=True, exist_ok=True)
    name = "bench_perception.json" if args.part == "all" else f"bench_perception_{args.part}.json"
    path = args.out / name
    path.write_text(json.dumps(results, indent=2))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
