"""A learned policy against the thesis' rule on the same held-out persons, and the rule's threshold trade-off.

Plays ``ThesisPolicy`` at drop thresholds ``--thresholds`` (the thesis: 80 points) and, with ``--policy``, learned
policies (``ppo:OUT/ppo_game.json`` or any other ``rollout --policy`` value except a pickled ``sb3:`` zip, which
needs a trust flag this script does not take; ``LABEL=`` to name one) on the same seeded persons
(``--episodes`` from ``--seed``, default population) and on a no-preference control (``--control-episodes`` from
``--control-seed``). Reports success with 95 % Wilson intervals and decision time mean / median / 90th
percentile per cell, and plots success against mean decision time (the rule's curve, the learned policy's
point). JSON, Markdown and PNG go to --out.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path
from typing import Any

from seamless_sim.scripting import markdown_table, write_results

DEFAULT_OUT = Path(__file__).resolve().parent / "results" / "rl_vs_thesis"


def cells(args: argparse.Namespace) -> list[dict[str, Any]]:
    """The (name, policy, kwargs, population) cells of the run."""
    out = [{"name": f"thesis@{t:g}", "policy": "thesis", "policy_kwargs": {"threshold": t}, "control": False}
           for t in args.thresholds]  # fmt: skip
    learned = policies(args.policy)
    out += [{"name": label, "policy": spec, "policy_kwargs": {}, "control": False} for label, spec in learned]
    if args.control_episodes:
        out.append({"name": "thesis@80,control", "policy": "thesis", "policy_kwargs": {"threshold": 80.0},
                    "control": True})  # fmt: skip
        out += [{"name": f"{label},control", "policy": spec, "policy_kwargs": {}, "control": True}
                for label, spec in learned]  # fmt: skip
    return out


def policies(values: list[str] | None) -> list[tuple[str, str]]:
    """(label, rollout --policy value) of each ``--policy [LABEL=]SPEC``; one unlabelled policy is "learned"."""
    out = []
    for i, value in enumerate(values or []):
        label, sep, spec = value.partition("=")
        if not sep:
            label, spec = ("learned" if i == 0 else f"learned{i + 1}"), value
        out.append((label, spec))
    return out


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Play every cell; return the results document."""
    from envs.person import PersonTraitRanges
    from envs.rollout import EpisodeSpec, run_episodes, summarize

    rows = []
    for cell in cells(args):
        ranges = PersonTraitRanges(preference=(0.0, 0.0)) if cell["control"] else PersonTraitRanges()
        kwargs = {"person_ranges": ranges, "face_images": not args.face_scores}
        n, seed = (args.control_episodes, args.control_seed) if cell["control"] else (args.episodes, args.seed)
        specs = [EpisodeSpec(seed=seed + i, policy=cell["policy"], env_kwargs=kwargs,
                             policy_kwargs=cell["policy_kwargs"]) for i in range(n)]  # fmt: skip
        t0 = time.perf_counter()
        results = run_episodes(specs, workers=args.workers, mode=args.mode, progress=not args.quiet,
                               address=args.address)  # fmt: skip
        summary = summarize(results)
        summary["wall_s"] = time.perf_counter() - t0
        rows.append({**cell, "seeds": [seed, seed + n - 1], **summary})
        if not args.quiet:
            print(_line(rows[-1]), flush=True)
    return {"cells": rows}


def _fmt(v: float | None, unit: str = " s") -> str:
    return "-" if v is None else f"{v:.1f}{unit}"


def _line(c: dict[str, Any]) -> str:
    lo, hi = c["success_ci95"]
    return (f"{c['name']:<20} success {100 * c['success_rate']:5.1f} % [{100 * lo:5.1f}, {100 * hi:5.1f}]  decision "
            f"mean {_fmt(c['decision_time_mean_s'])}, median {_fmt(c['decision_time_median_s'])}, "
            f"p90 {_fmt(c['decision_time_p90_s'])}, truncated {c['truncated']}/{c['episodes']}")  # fmt: skip


def table(doc: dict[str, Any]) -> str:
    """The Markdown table of the cells."""
    header = ["cell", "persons", "success [%] (95 % Wilson CI)", "decision time mean / median / p90 [s]",
              "truncated"]  # fmt: skip
    rows = []
    for c in doc["cells"]:
        lo, hi = c["success_ci95"]
        times = " / ".join(_fmt(c[k], "") for k in ("decision_time_mean_s", "decision_time_median_s",
                                                     "decision_time_p90_s"))  # fmt: skip
        success = f"{100 * c['success_rate']:.1f} [{100 * lo:.1f}, {100 * hi:.1f}]"
        rows.append([f"`{c['name']}`", c["episodes"], success, times, c["truncated"]])
    return markdown_table(header, rows, align="lrrrr")


def plot(doc: dict[str, Any], path: Path) -> None:
    """Success against mean decision time: the rule's thresholds as a curve, each learned policy as a star.

    Vertical bars are the 95 % Wilson intervals of success. The success axis is cut below the lowest interval
    (marked on the axis and in its label). The results file keeps no
    per-game decision times, so the means carry no interval; the median and 90th percentile are in the table.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from perception.io import atomic_write

    cells = [c for c in doc["cells"] if not c["control"] and c["decision_time_mean_s"] is not None]
    rule = [c for c in cells if c["policy"] == "thesis"]
    learned = [c for c in cells if c["policy"] != "thesis"]
    n = sorted({c["episodes"] for c in cells})

    def errorbar(ax, group, fmt, **kw):
        x = [c["decision_time_mean_s"] for c in group]
        y = [100 * c["success_rate"] for c in group]
        lo = [100 * (c["success_rate"] - c["success_ci95"][0]) for c in group]
        hi = [100 * (c["success_ci95"][1] - c["success_rate"]) for c in group]
        ax.errorbar(x, y, yerr=[lo, hi], fmt=fmt, capsize=3, **kw)

    fig, ax = plt.subplots(figsize=(7.0, 4.8))
    errorbar(ax, rule, "o-", color="tab:blue", label="ThesisPolicy; number = its drop threshold [points]")
    for c in rule:
        ax.annotate(f"{c['policy_kwargs']['threshold']:g}", (c["decision_time_mean_s"], 100 * c["success_rate"]),
                    textcoords="offset points", xytext=(5, -11), fontsize=8, color="tab:blue")  # fmt: skip
    styles = iter(zip(["*", "P", "X", "D", "s"], ["tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]))
    for c in learned:
        marker, colour = next(styles, ("*", "tab:gray"))
        errorbar(ax, [c], marker, ms=12, color=colour, label=f"learned policy {c['name']!r}")
    bottom = min(100 * c["success_ci95"][0] for c in cells)
    cut = max(0.0, 5.0 * (bottom // 5.0) - 5.0)
    ax.set_ylim(cut, 101.0)
    if cut > 0:  # a broken-axis mark at the bottom of the y axis: the axis does not start at 0
        kw = {"transform": ax.transAxes, "color": "k", "clip_on": False, "lw": 1}
        for dy in (0.0, 0.025):
            ax.plot([-0.015, 0.015], [0.01 + dy, 0.03 + dy], **kw)
    ax.set_xlabel("mean decision time [s]")
    ax.set_ylabel(f"success (ball in the preferred box) [%]{f', axis cut at {cut:g}' if cut > 0 else ''}")
    persons = " / ".join(str(k) for k in n)
    ax.set_title(f"Learned policies against the thesis' rule on the same {persons} held-out persons\n"
                 "bars: 95 % Wilson interval of success", fontsize=10)  # fmt: skip
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=120)
    plt.close(fig)


def _plot_only(out: Path) -> int:
    import json

    from perception.io import write_text

    source = out / "rl_vs_thesis.json"
    try:
        results = json.loads(source.read_text())["results"]
    except (OSError, ValueError, KeyError) as exc:
        print(f"rl_vs_thesis.py: error: cannot read {source}: {exc}", file=sys.stderr)
        return 2
    write_text(out / "rl_vs_thesis.md", table(results))
    plot(results, out / "rl_vs_thesis.png")
    print(f"redrew {out / 'rl_vs_thesis.png'} and {out / 'rl_vs_thesis.md'} from {source}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", action="append", default=None, metavar="[LABEL=]SPEC",
                        help="a learned policy (a rollout --policy value, e.g. ppo:OUT/ppo_game.json), labelled "
                        "LABEL in the tables (default: learned); repeatable")  # fmt: skip
    parser.add_argument("--thresholds", type=float, nargs="+", default=[60.0, 70.0, 80.0, 90.0, 100.0])
    parser.add_argument("--episodes", type=int, default=200, help="held-out persons")
    parser.add_argument("--seed", type=int, default=1000, help="seed of the first held-out person")
    parser.add_argument("--control-episodes", type=int, default=200, help="no-preference persons (0: skip)")
    parser.add_argument("--control-seed", type=int, default=5000)
    parser.add_argument("--face-scores", action="store_true", help="persons give FER scores (no images, no CNN)")
    parser.add_argument("--workers", type=int, default=0)
    parser.add_argument("--mode", choices=("async", "sync", "serial", "ray"), default="async")
    parser.add_argument("--address", default=None, help="with --mode ray: the cluster to join")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--quiet", action="store_true")
    parser.add_argument("--plot-only", action="store_true",
                        help="redraw OUT/rl_vs_thesis.png and .md from OUT/rl_vs_thesis.json (no games played)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.plot_only:
        return _plot_only(args.out)
    if args.episodes < 1 or args.control_episodes < 0:
        parser.error("--episodes must be >= 1 and --control-episodes >= 0")
    if any(not 0 < t <= 1000 for t in args.thresholds):
        parser.error(f"--thresholds must be in (0, 1000] points, got {args.thresholds}")
    from perception.io import prepare_output_dir, write_text
    from seamless_sim.provenance import source_state

    out = prepare_output_dir(args.out)
    t0 = time.perf_counter()
    doc = run(args)
    doc["wall_s"] = time.perf_counter() - t0
    doc = {
        "config": {
            "command": "experiments/rl_vs_thesis.py " + " ".join(sys.argv[1:] if argv is None else argv),
            "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
            "python": platform.python_version(),
            "source": source_state(),
        },
        "results": doc,
    }
    write_results(out / "rl_vs_thesis.json", doc, indent=2)
    write_text(out / "rl_vs_thesis.md", table(doc["results"]))
    plot(doc["results"], out / "rl_vs_thesis.png")
    print(table(doc["results"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
