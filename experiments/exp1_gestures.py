"""Experiment I (thesis 4.1): evolve 10 positive and 10 negative gestures with a panel of simulated raters.

Each mood is evolved ``--runs`` times (independent seeds) by the interactive GA of ``seamless_sim.evolution``
with a panel of simulated raters; run 0's final population is the mood's "10 gestures" (thesis Tables 4-2,
4-3).
The script writes, under ``--out``:

* ``exp1.json``: configuration, per-run results (generations, stop reason, final average fitness), the final
  gestures' measured LMA features, pooled statistics by mood, the comparison with the thesis and the checks;
* ``fitness.png``: population fitness per generation (thesis Figure 4-1);
* ``distributions.png``: dy, l2 and hand speed of the final gestures by mood (and of the initial populations);
* ``gestures.png`` (with ``--render``): the segments m1, m2, m3 of the best gesture of each mood.

The run directories (one GA run each, resumable) go under ``--work``. ``--mode ray`` runs each (mood, run) GA
run as a Ray task (``docs/distributed.md``); the results are the serial run's.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from perception.io import write_text
from seamless_sim.errors import SeamlessError
from seamless_sim.scripting import add_task_map_arguments, check_task_map_arguments, fail

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
THESIS = {
    "positive_dy_max": 0.546,
    "negative_dy": 0.159,
    "final_fitness": [70.0, 90.0],
    "table_3_9": {"positive": {"dy": 0.316, "l2": 0.623}, "negative": {"dy": 0.122, "l2": 0.302}},
}
FEATURES = ("dx", "dy", "dz", "l2", "speed", "direction_change")
CHECKS = ("centroid_error", "tracking_error", "n_steps")  # Eq. 3-10 as executed, servo lag, steps measured


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0, help="master seed (each run's seed is derived from it)")
    p.add_argument(
        "--out", type=Path, default=HERE / "results" / "exp1", help="results directory (JSON, PNG)"
    )
    p.add_argument("--work", type=Path, default=ROOT / "out" / "exp1", help="GA run directories (resumable)")
    p.add_argument("--runs", type=int, default=3, help="independent GA runs per mood")
    p.add_argument("--population", type=int, default=10, help="gestures per population (thesis: 10)")
    p.add_argument("--generations", type=int, default=200, help="generation cap per run")
    p.add_argument("--stop", type=float, default=80.0, help="stop at this average fitness")
    p.add_argument("--panel", type=int, default=5, help="simulated raters per panel")
    p.add_argument("--noise", type=float, default=5.0, help="rating noise of each rater (points)")
    p.add_argument(
        "--render", action="store_true", help="also render the best gestures' segments (gestures.png)"
    )
    add_task_map_arguments(p, "GA run")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    check_task_map_arguments(p, args)
    return args


def _stats(x: list[float]) -> dict[str, float]:
    a = np.asarray(x, dtype=float)
    return {
        "mean": float(a.mean()),
        "sd": float(a.std(ddof=1)) if len(a) > 1 else 0.0,
        "min": float(a.min()),
        "max": float(a.max()),
        "n": int(len(a)),
    }


def run_ga(
    mood: str,
    run: int,
    seq: np.random.SeedSequence,
    *,
    population: int,
    generations: int,
    stop: float,
    panel: int,
    noise: float,
    out_dir: Path,
    progress: bool = False,
) -> dict:
    """One GA run of ``mood`` (resumed when ``out_dir`` holds it); returns the run's record for exp1.json.

    ``seq`` is the run's own seed sequence: its two children seed the GA and the rater panel. A Ray task
    of ``--mode ray`` (plain arguments, the record back).
    """
    from seamless_sim import evolution as E
    from seamless_sim import gestures as G

    ga_seq, rater_seq = seq.spawn(2)
    cfg = E.EvolutionConfig(population=population, max_generations=generations, stop_fitness=stop)
    evaluator = G.GestureEvaluator(mood)
    raters = E.make_panel(mood, panel, np.random.default_rng(rater_seq), noise=noise)
    timing_file = out_dir / "exp1_timing.json"
    t0 = time.perf_counter()
    evo = E.run_evolution(
        mood, raters, evaluator, cfg, rng=np.random.default_rng(ga_seq), out_dir=out_dir, progress=progress
    )
    wall = time.perf_counter() - t0
    if timing_file.is_file():  # a finished run reloaded: keep the time it took when it ran
        timing = json.loads(timing_file.read_text())
    else:
        timing = {"wall_s": wall, "gestures_simulated": evaluator.n_simulated}
        write_text(timing_file, json.dumps(timing) + "\n")
    wall = timing["wall_s"]
    init = json.loads((out_dir / "generations" / "gen_0000.json").read_text())["population"]
    final = [
        {
            "id": ind.id,
            "fitness": ind.fitness,
            "n_ratings": len(ind.ratings),
            "born": ind.born,
            "genome": G.genome_to_dict(ind.genome),
            "repairs": list(ind.repairs),
            **{k: float(ind.features[k]) for k in (*FEATURES, *CHECKS)},
            "state_counts": ind.features["state_counts"],
        }
        for ind in evo.ranked()
    ]
    evaluator.close()
    return {
        "run": run,
        "dir": str(out_dir.relative_to(ROOT)) if out_dir.is_relative_to(ROOT) else str(out_dir),
        "generations": evo.generation,
        "stop_reason": evo.stop_reason,
        "final_average_fitness": evo.average_fitness,
        "initial_average_fitness": evo.history[0]["mean"],
        "reached_stop": evo.average_fitness >= stop,
        "wall_s": wall,
        "gestures_simulated": timing["gestures_simulated"],
        "s_per_simulated_gesture": wall / max(timing["gestures_simulated"], 1),
        "infeasible_draws": evo.n_infeasible,
        "infeasible_reasons": evo.infeasible_reasons,
        "history": [{k: h[k] for k in ("generation", "mean", "max", "min")} for h in evo.history],
        "final": final,
        "initial": [{k: float(p["features"][k]) for k in FEATURES} | {"fitness": p["fitness"]} for p in init],
    }


def run_all(args: argparse.Namespace, stats: dict) -> dict[str, list[dict]]:
    """Every (mood, run) GA run, serially or as Ray tasks (``--mode``); the records by mood, in run order.

    ``stats`` gets the task map's timings and pickled sizes (``seamless_sim.tasks.map_tasks``).
    """
    from tqdm import tqdm

    from seamless_sim.tasks import map_tasks

    tasks, names = [], []
    for mood in ("positive", "negative"):
        seqs = np.random.SeedSequence([args.seed, 0 if mood == "positive" else 1]).spawn(args.runs)
        for r, seq in enumerate(seqs):
            tasks.append({"mood": mood, "run": r, "seq": seq, "out_dir": args.work / f"{mood}_run{r}"})
            names.append(f"{mood} run {r}")
    config = {"population": args.population, "generations": args.generations, "stop": args.stop,
              "panel": args.panel, "noise": args.noise,
              # one bar per run in serial mode; on Ray the driver's bar counts the runs
              "progress": args.mode == "serial" and not args.no_progress}  # fmt: skip

    def report(i: int, rec: dict) -> None:
        tqdm.write(
            f"{names[i]}: {rec['stop_reason']} at generation {rec['generations']}, average fitness "
            f"{rec['final_average_fitness']:.1f} (initial {rec['initial_average_fitness']:.1f}), "
            f"{rec['wall_s']:.0f} s"
        )

    records = map_tasks(run_ga, tasks, mode=args.mode, common=config, names=names, address=args.address,
                        workers=args.workers, progress=args.mode == "ray" and not args.no_progress,
                        desc="GA runs", on_result=report, stats=stats)  # fmt: skip
    by_mood: dict[str, list[dict]] = {"positive": [], "negative": []}
    for task, rec in zip(tasks, records, strict=True):
        by_mood[task["mood"]].append(rec)
    return by_mood


def summarize(results: dict[str, list[dict]], args: argparse.Namespace) -> dict:
    pooled = {
        m: {k: [g[k] for run in runs for g in run["final"]] for k in (*FEATURES, *CHECKS, "fitness")}
        for m, runs in results.items()
    }
    stats = {m: {k: _stats(v) for k, v in feats.items()} for m, feats in pooled.items()}
    tests = {}
    try:
        from scipy.stats import mannwhitneyu

        for k in ("dy", "l2", "speed", "direction_change"):
            u = mannwhitneyu(pooled["positive"][k], pooled["negative"][k], alternative="greater")
            tests[k] = {"mann_whitney_u": float(u.statistic), "p_one_sided_positive_greater": float(u.pvalue)}
    except ImportError:  # scipy is in the test/bench extras
        tests = {"note": "scipy not installed: no rank test"}
    final_avg = {m: [run["final_average_fitness"] for run in runs] for m, runs in results.items()}
    checks = {
        "both_moods_average_fitness_at_least_stop": all(
            f >= args.stop for fs in final_avg.values() for f in fs
        ),
        "positive_higher_dy": stats["positive"]["dy"]["mean"] > stats["negative"]["dy"]["mean"],
        "positive_wider_l2": stats["positive"]["l2"]["mean"] > stats["negative"]["l2"]["mean"],
        "positive_faster": stats["positive"]["speed"]["mean"] > stats["negative"]["speed"]["mean"],
    }
    # Eq. 3-10 as executed: mean measured centroid over the loops minus the centroid genes, per gesture.
    eq310 = {}
    for m, runs in results.items():
        off = np.array(
            [[g[k] - g["genome"][k] for k in ("dx", "dy", "dz")] for run in runs for g in run["final"]]
        )
        eq310[m] = {
            "mean_offset_m": off.mean(axis=0).tolist(),
            "max_abs_offset_m": np.abs(off).max(axis=0).tolist(),
            "worst_step_m": stats[m]["centroid_error"]["max"],
        }
    main = {m: runs[0]["final"] for m, runs in results.items()}
    thesis_cmp = {
        "positive_dy_max": {
            "thesis": THESIS["positive_dy_max"],
            "ours_run0": max(g["dy"] for g in main["positive"]),
            "ours_all_runs": stats["positive"]["dy"]["max"],
        },
        "negative_dy": {
            "thesis": THESIS["negative_dy"],
            "ours_run0_mean": float(np.mean([g["dy"] for g in main["negative"]])),
            "ours_all_runs_mean": stats["negative"]["dy"]["mean"],
        },
        "final_fitness": {
            "thesis_range": THESIS["final_fitness"],
            **{
                f"ours_{m}_run0_range": [
                    min(g["fitness"] for g in main[m]),
                    max(g["fitness"] for g in main[m]),
                ]
                for m in main
            },
        },
    }
    return {
        "final_average_fitness": final_avg,
        "final_gestures": stats,
        "rank_tests": tests,
        "eq_3_10_executed": eq310,
        "thesis": thesis_cmp,
        "checks": checks,
    }


def plot(results: dict[str, list[dict]], args: argparse.Namespace, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"positive": "tab:orange", "negative": "tab:blue"}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, (mood, runs) in zip(axes, results.items(), strict=True):
        for run in runs:
            gen = [h["generation"] for h in run["history"]]
            ax.plot(
                gen,
                [h["mean"] for h in run["history"]],
                color=colors[mood],
                lw=1.5 if run["run"] == 0 else 0.8,
                alpha=1.0 if run["run"] == 0 else 0.5,
                label="population mean" if run["run"] == 0 else None,
            )
            ax.plot(
                gen,
                [h["max"] for h in run["history"]],
                color=colors[mood],
                ls=":",
                lw=0.8,
                label="best member" if run["run"] == 0 else None,
            )
        ax.axhline(args.stop, color="grey", ls="--", lw=1, label=f"stop condition ({args.stop:g})")
        ax.axhspan(*THESIS["final_fitness"], color="grey", alpha=0.12, label="thesis final fitness 70-90")
        ax.set_title(f"{mood}: {len(runs)} runs (run 0 bold)")
        ax.set_xlabel("generation")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    axes[0].set_ylabel("fitness (simulated panel, 0-100)")
    axes[0].set_ylim(0, 100)
    fig.suptitle("Experiment I: evolution of fitness (cf. thesis Figure 4-1)")
    fig.tight_layout()
    p1 = out / "fitness.png"
    fig.savefig(p1, dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    specs = (("dy", "centroid height dy [m]"), ("l2", "hand distance l2 [m]"), ("speed", "hand speed [m/s]"))
    rng = np.random.default_rng(0)
    for ax, (key, label) in zip(axes, specs, strict=True):
        for i, mood in enumerate(("positive", "negative")):
            fin = [g[key] for run in results[mood] for g in run["final"]]
            ini = [g[key] for run in results[mood] for g in run["initial"]]
            ax.scatter(
                i - 0.18 + rng.uniform(-0.06, 0.06, len(ini)),
                ini,
                s=10,
                color="grey",
                alpha=0.5,
                label="initial population" if i == 0 else None,
            )
            ax.boxplot([fin], positions=[i + 0.12], widths=0.25, showfliers=False)
            ax.scatter(
                i + 0.12 + rng.uniform(-0.07, 0.07, len(fin)),
                fin,
                s=14,
                color=colors[mood],
                label=f"final, {mood}",
            )
        if key == "dy":
            ax.axhline(
                THESIS["positive_dy_max"],
                color=colors["positive"],
                ls="--",
                lw=1,
                label="thesis: positive up to 0.546",
            )
            ax.axhline(
                THESIS["negative_dy"], color=colors["negative"], ls="--", lw=1, label="thesis: negative 0.159"
            )
            ax.axhline(0.14, color="k", ls=":", lw=1, label="raised (Eq. 3-1)")
        if key == "l2":
            for mood in ("positive", "negative"):
                ax.axhline(
                    THESIS["table_3_9"][mood]["l2"],
                    color=colors[mood],
                    ls="--",
                    lw=1,
                    label=f"Table 3-9 {mood}",
                )
            ax.axhline(0.4, color="k", ls=":", lw=1, label="robot shoulder width")
        if key == "speed":
            ax.axhline(0.39, color="k", ls=":", lw=1, label="high speed (Eq. 3-3)")
        ax.set_xticks([0, 1], ["positive", "negative"])
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Experiment I: measured LMA features of the final gestures (all runs) by mood")
    fig.tight_layout()
    p2 = out / "distributions.png"
    fig.savefig(p2, dpi=110)
    plt.close(fig)
    return [p1, p2]


def render_best(results: dict[str, list[dict]], out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from seamless_sim import gestures as G

    fig, axes = plt.subplots(2, 1, figsize=(9, 6.4))
    for ax, mood in zip(axes, ("positive", "negative"), strict=True):
        best = results[mood][0]["final"][0]
        plan = G.plan_gesture(G.genome_from_dict(best["genome"]), mood)
        ax.imshow(G.render_segments(plan, width=300, height=300))
        ax.set_axis_off()
        ax.set_title(
            f"best {mood} gesture (fitness {best['fitness']:.1f}): m1 | m2 | m3   "
            f"dy {best['dy']:.2f} m, l2 {best['l2']:.2f} m, speed {best['speed']:.2f} m/s",
            fontsize=9,
        )
    fig.tight_layout()
    path = out / "gestures.png"
    fig.savefig(path, dpi=72)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.runs < 1 or args.population < 2 or args.generations < 0 or args.panel < 1:
        print(
            "exp1_gestures: need --runs >= 1, --population >= 2, --generations >= 0, --panel >= 1",
            file=sys.stderr,
        )
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    try:
        task_map: dict = {}
        results = run_all(args, task_map)
    except SeamlessError as exc:  # a run failed (the message names it) or Ray is missing: one line
        return fail("exp1_gestures.py", exc)
    summary = summarize(results, args)
    plots = plot(results, args, args.out)
    if args.render:
        plots.append(render_best(results, args.out))
    doc = {
        "experiment": "I: evolved gestures (thesis 4.1)",
        "command": "python experiments/exp1_gestures.py "
        + " ".join(argv if argv is not None else sys.argv[1:]),
        "config": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
        "wall_s": time.perf_counter() - t0,
        "task_map": task_map,
        "summary": summary,
        "runs": {
            m: [{k: v for k, v in run.items() if k != "initial"} for run in runs]
            for m, runs in results.items()
        },
        "plots": [str(p.relative_to(args.out)) if p.is_relative_to(args.out) else str(p) for p in plots],
    }
    write_text(args.out / "exp1.json", json.dumps(doc, indent=1, default=float) + "\n")
    s = summary["final_gestures"]
    print("\nfinal gestures (all runs), mean +- sd:")
    for k in ("dy", "l2", "speed", "direction_change", "fitness"):
        print(
            f"  {k:<17} positive {s['positive'][k]['mean']:.3f} +- {s['positive'][k]['sd']:.3f}   "
            f"negative {s['negative'][k]['mean']:.3f} +- {s['negative'][k]['sd']:.3f}"
        )
    print(
        "final average fitness per run:",
        {m: [round(f, 1) for f in v] for m, v in summary["final_average_fitness"].items()},
    )
    print("checks:", summary["checks"])
    print(f"wrote {args.out / 'exp1.json'} and {', '.join(str(p) for p in plots)}")
    return 0 if all(summary["checks"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
