"""Guessing-game study (thesis 4.2.2): the thesis policy's success rate and decision time against person traits.

The thesis' robot hovers the ball over box A and box B, scores each box from the decoded mood (+ positive,
- negative) and drops the ball when a score reaches 80 points (``envs.policies.ThesisPolicy`` on
``Seamless/GuessingGame-v0``, played by ``envs.rollout.run_episodes``). This script measures how often the
ball lands in the person's hidden preferred box (success rate, 95 % Wilson interval) and how long the
robot takes to release it (decision time, mean with a 95 % t-interval) in groups ("cells") of seeded persons:

* ``expressiveness``: the face's expressiveness fixed at each level, with the body channel (both channels)
  and without it (``use_body=False``: face only); the other traits are drawn from the default
  ``envs.person.PersonTraitRanges``.
* ``noise``: extra white Kinect joint noise (on top of the fitted model) fixed at each level (body channel on). Without the body channel the
  skeleton is not used at all, so the noise cannot matter: one face-only cell at the default ranges is the
  flat reference.
* ``control``: persons with no preference (``PersonTraitRanges(preference=(0, 0))``): their mood ignores
  the ball, so the policy can only guess (about 50 %).
* ``cnn``: default persons with face images through the shipped face CNN (the full pipeline), to tie the
  score-level cells to it.

Every cell except ``cnn`` uses ``face_images=False``: the person's face stream carries FER scores as if an
upstream classifier had run, which skips rendering and the CNN (the CNN is not what these cells study).
Episode ``i`` of every cell has seed ``--seed + i`` (the same preferred box in every cell). Writes
``OUT/exp3_game.json`` (config, command, every cell's summary and episodes) and ``OUT/exp3_game.png``.

Usage::

    flock /tmp/seamless-train.lock .venv/bin/python experiments/exp3_game.py --seed 0
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from seamless_sim.scripting import markdown_table, run_config, write_results

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results" / "exp3"


def build_cells(args: argparse.Namespace) -> list[dict[str, Any]]:
    """The cells to run: name, sweep, level, channel flags and the environment keyword arguments."""
    from envs.person import PersonTraitRanges

    cells: list[dict[str, Any]] = []

    def add(name: str, sweep: str, level: float | None, ranges: PersonTraitRanges, n: int, *,
            use_body: bool = True, face_images: bool = False) -> None:  # fmt: skip
        if n > 0:
            kwargs = {"person_ranges": ranges, "face_images": face_images, "use_body": use_body}
            cells.append({"name": name, "sweep": sweep, "level": level, "use_body": use_body,
                          "face_images": face_images, "episodes": n, "env_kwargs": kwargs})  # fmt: skip

    for e in args.expressiveness:
        for use_body in (True, False):
            ch = "both" if use_body else "face_only"
            add(f"expressiveness={e:g},{ch}", "expressiveness", e, PersonTraitRanges(expressiveness=(e, e)),
                args.episodes, use_body=use_body)  # fmt: skip
    for s in args.noise:
        add(f"noise={s:g},both", "noise", s, PersonTraitRanges(noise_std=(s, s)), args.episodes)
    add("default,face_only", "noise", None, PersonTraitRanges(), args.episodes, use_body=False)
    add("control,no_preference", "control", 0.0, PersonTraitRanges(preference=(0.0, 0.0)), args.control_episodes)
    add("cnn,both", "cnn", None, PersonTraitRanges(), args.cnn_episodes, face_images=True)
    return cells


def decision_time_stats(times: list[float]) -> dict[str, Any]:
    """Mean, SD, 95 % t-interval of the mean and median of the decision times [s] (released episodes only)."""
    from seamless_sim import stats

    t = np.asarray(times, dtype=float)
    out: dict[str, Any] = {"n": int(t.size), "mean_s": None, "sd_s": None, "ci95_s": None, "median_s": None}
    if t.size:
        out["mean_s"] = float(t.mean())
        out["median_s"] = float(np.median(t))
    if t.size >= 2:
        sd = float(t.std(ddof=1))
        half = float(stats.t_ppf(0.975, t.size - 1)) * sd / math.sqrt(t.size)
        out["sd_s"] = sd
        out["ci95_s"] = [out["mean_s"] - half, out["mean_s"] + half]
    return out


def cell_specs(cell: dict[str, Any], args: argparse.Namespace) -> list[Any]:
    """The episode specs of one cell."""
    from envs.rollout import EpisodeSpec

    return [EpisodeSpec(seed=args.seed + i, policy="thesis", env_kwargs=cell["env_kwargs"])
            for i in range(cell["episodes"])]  # fmt: skip


def run_cell(
    cell: dict[str, Any], args: argparse.Namespace, played: tuple[list[Any], float | None] | None = None
) -> dict[str, Any]:
    """Play one cell's episodes (or take ``played`` = (results, wall) from a run of the grid) and summarise."""
    from envs.rollout import run_episodes, summarize

    if played is None:
        specs = cell_specs(cell, args)
        t0 = time.perf_counter()
        results = run_episodes(specs, workers=args.workers, mode=args.mode, progress=not args.quiet)
        wall: float | None = time.perf_counter() - t0
    else:
        results, wall = played
    summary = summarize(results)
    times = [float(r.decision_time) for r in results if r.decision_time is not None]
    episodes = [
        {
            "seed": r.seed,
            "preferred_box": r.preferred_box,
            "outcome": r.outcome,
            "success": bool(r.success),
            "decision_time_s": None if r.decision_time is None else round(float(r.decision_time), 2),
            "truncated": bool(r.truncated),
            "expressiveness": round(r.traits["expressiveness"], 4),
            "noise_std": round(r.traits["noise_std"], 5),
        }
        for r in results
    ]
    return {
        "name": cell["name"],
        "sweep": cell["sweep"],
        "level": cell["level"],
        "use_body": cell["use_body"],
        "face_images": cell["face_images"],
        "person_ranges": {k: list(v) for k, v in vars(cell["env_kwargs"]["person_ranges"]).items()},
        "seeds": [results[0].seed, results[-1].seed],  # results come in spec order
        "episodes": summary["episodes"],
        "success_rate": summary["success_rate"],
        "success_ci95": summary["success_ci95"],
        "outcomes": summary["outcomes"],
        "truncated": summary["truncated"],
        "decision_time": decision_time_stats(times),
        "game_time_total_s": summary["game_time_total_s"],
        "wall_s": wall,
        "per_episode": episodes,
    }


def _err(c: dict[str, Any]) -> tuple[float, float]:
    lo, hi = c["success_ci95"]
    p = c["success_rate"]
    return 100 * (p - lo), 100 * (hi - p)


def plot(cells: list[dict[str, Any]], path: Path) -> None:
    """Success rate (top) and decision time (bottom) against expressiveness (left) and Kinect noise (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharex="col")
    by = {c["name"]: c for c in cells}
    control = next((c for c in cells if c["sweep"] == "control"), None)
    cnn = next((c for c in cells if c["sweep"] == "cnn"), None)
    face_ref = by.get("default,face_only")
    series = [
        ("expressiveness", True, "both channels", "tab:blue", "o"),
        ("expressiveness", False, "face only (use_body=False)", "tab:green", "s"),
        ("noise", True, "both channels", "tab:blue", "o"),
    ]
    for col, sweep in enumerate(("expressiveness", "noise")):
        for sw, use_body, label, color, mk in series:
            if sw != sweep:
                continue
            cs = sorted((c for c in cells if c["sweep"] == sw and c["use_body"] == use_body and c["level"] is not None),
                        key=lambda c: c["level"])  # fmt: skip
            if not cs:
                continue
            lv = np.array([c["level"] for c in cs]) * (1000.0 if sweep == "noise" else 1.0)
            succ = [100 * c["success_rate"] for c in cs]
            err = np.array([_err(c) for c in cs]).T
            axes[0, col].errorbar(lv, succ, yerr=err, color=color, marker=mk, capsize=3, label=label)
            dt = [c["decision_time"] for c in cs]
            mean = np.array([np.nan if d["mean_s"] is None else d["mean_s"] for d in dt])
            derr = np.array([[0, 0] if d["ci95_s"] is None else [d["mean_s"] - d["ci95_s"][0],
                             d["ci95_s"][1] - d["mean_s"]] for d in dt]).T  # fmt: skip
            axes[1, col].errorbar(lv, mean, yerr=derr, color=color, marker=mk, capsize=3, label=label)
        refs = [(control, "no-preference control", "tab:red"), (cnn, "face CNN on images, default persons",
                                                                   "tab:purple")]  # fmt: skip
        if sweep == "noise" and face_ref is not None:
            refs.insert(0, (face_ref, "face only, default persons (noise unused)", "tab:green"))
        for c, label, color in refs:
            if c is None:
                continue
            lo, hi = c["success_ci95"]
            axes[0, col].axhline(100 * c["success_rate"], color=color, ls="--", lw=1, label=label)
            axes[0, col].axhspan(100 * lo, 100 * hi, color=color, alpha=0.08)
            d = c["decision_time"]
            if d["mean_s"] is not None:
                axes[1, col].axhline(d["mean_s"], color=color, ls="--", lw=1, label=label)
                if d["ci95_s"] is not None:
                    axes[1, col].axhspan(*d["ci95_s"], color=color, alpha=0.08)
        axes[0, col].set_ylim(0, 105)
        axes[0, col].set_ylabel("success rate [%] (95 % Wilson CI)")
        axes[1, col].set_ylabel("decision time [s] (mean, 95 % CI)")
        axes[1, col].set_xlabel("face expressiveness" if sweep == "expressiveness" else "extra white joint noise SD [mm] (+ fitted Kinect model)")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
        axes[0, col].legend(fontsize=7, loc="lower right")
    n = cells[0]["episodes"] if cells else 0
    fig.suptitle(f"Guessing game, thesis policy (80-point threshold): {n} seeded persons per point", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def markdown(cells: list[dict[str, Any]]) -> str:
    """The README table, from the results (so that the report cannot drift from the JSON)."""
    rows = []
    for c in cells:
        lo, hi = c["success_ci95"]
        d = c["decision_time"]
        mean = "-" if d["mean_s"] is None else f"{d['mean_s']:.1f}"
        if d["ci95_s"] is not None:
            mean += f" [{d['ci95_s'][0]:.1f}, {d['ci95_s'][1]:.1f}]"
        med = "-" if d["median_s"] is None else f"{d['median_s']:.1f}"
        face = "images + CNN" if c["face_images"] else "FER scores"
        success = f"{100 * c['success_rate']:.1f} [{100 * lo:.1f}, {100 * hi:.1f}]"
        rows.append([f"`{c['name']}`", "yes" if c["use_body"] else "no", face, c["episodes"], success, mean, med,
                     c["truncated"]])  # fmt: skip
    header = ["cell", "body channel", "face", "persons", "success [%] (95 % Wilson CI)",
              "decision time mean [s] (95 % CI)", "median [s]", "truncated"]  # fmt: skip
    return markdown_table(header, rows, align="lllrrrrr")


def _print_cell(c: dict[str, Any]) -> None:
    lo, hi = c["success_ci95"]
    d = c["decision_time"]
    dt = "no release" if d["mean_s"] is None else f"{d['mean_s']:5.1f} s"
    if d["ci95_s"] is not None:
        dt += f" [{d['ci95_s'][0]:5.1f}, {d['ci95_s'][1]:5.1f}]"
    print(f"{c['name']:<30} success {100 * c['success_rate']:5.1f} % [{100 * lo:5.1f}, {100 * hi:5.1f}]  "
          f"decision {dt}  truncated {c['truncated']}/{c['episodes']}"
          + ("" if c["wall_s"] is None else f"  ({c['wall_s']:.0f} s)"))  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=0, help="seed of episode 0 of every cell")
    parser.add_argument("--episodes", type=int, default=16, help="persons per cell")
    parser.add_argument("--control-episodes", type=int, default=20, help="persons without a preference (0: skip)")
    parser.add_argument("--cnn-episodes", type=int, default=8, help="persons with face images + CNN (0: skip)")
    parser.add_argument("--expressiveness", type=float, nargs="*", default=[0.1, 0.3, 0.6, 0.9], metavar="E")
    parser.add_argument("--noise", type=float, nargs="*", default=[0.0, 0.02, 0.04, 0.08], metavar="M",
                        help="extra white Kinect joint noise SDs [m], on top of the fitted noise model")  # fmt: skip
    parser.add_argument("--workers", type=int, default=0, help="vector-env workers (0: one per core)")
    parser.add_argument("--mode", choices=("async", "sync", "serial", "ray"), default="async",
                        help="ray: the whole grid as one batch of Ray tasks (per-cell wall times are then not kept)")  # fmt: skip
    parser.add_argument("--address", default=None, help="with --mode ray: the Ray cluster to join (default: local)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    if args.episodes < 1 or args.control_episodes < 0 or args.cnn_episodes < 0:
        parser.error("--episodes must be >= 1, --control-episodes and --cnn-episodes >= 0")
    if any(not (math.isfinite(e) and 0.0 <= e <= 1.0) for e in args.expressiveness):
        parser.error(f"--expressiveness levels must lie in [0, 1], got {args.expressiveness}")
    if any(not (math.isfinite(s) and 0.0 <= s <= 0.1) for s in args.noise):
        parser.error(f"--noise levels must lie in [0, 0.1] m, got {args.noise}")
    import torch

    torch.set_num_threads(1)  # one env per core; two OpenMP threads stall on shared cores
    t0 = time.perf_counter()
    cells = build_cells(args)
    results = []
    if args.mode == "ray":
        from envs.rollout import run_episodes

        grid = [cell_specs(cell, args) for cell in cells]
        flat = run_episodes([s for specs in grid for s in specs], workers=args.workers, mode="ray",
                            progress=not args.quiet, address=args.address)  # fmt: skip
        start = 0
        for cell, specs in zip(cells, grid):
            results.append(run_cell(cell, args, (flat[start : start + len(specs)], None)))
            start += len(specs)
    else:
        for k, cell in enumerate(cells):
            if not args.quiet:
                print(f"[{k + 1}/{len(cells)}] {cell['name']}: {cell['episodes']} episodes", flush=True)
            results.append(run_cell(cell, args))
    wall = time.perf_counter() - t0
    args.out.mkdir(parents=True, exist_ok=True)
    png = args.out / "exp3_game.png"
    plot(results, png)
    config = run_config("exp3_game.py", args, argv, extra={"face_images": "False in every cell except 'cnn'"})
    out = {"config": config, "results": {"cells": results, "wall_s": wall, "plots": [png.name]}}
    (args.out / "exp3_tables.md").write_text(markdown(results))
    out["results"]["tables"] = "exp3_tables.md"
    path = write_results(args.out / "exp3_game.json", out)
    print()
    for c in results:
        _print_cell(c)
    print(f"\n{len(results)} cells, {sum(c['episodes'] for c in results)} episodes in {wall:.0f} s; wrote {path}, {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
