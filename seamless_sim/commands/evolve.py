"""``seamless-sim evolve``: evolve one mood's emotional gestures with the interactive GA (thesis 3.4.2.2)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = (
    "evolve emotional gestures with the interactive GA and a human or simulated rater; writes "
    "DIR/gestures.json and DIR/replay.rrd, saves every generation and resumes a run found in DIR"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    from seamless_sim.evolution import EvolutionConfig

    c = EvolutionConfig()
    parser.add_argument("--mood", required=True, choices=("positive", "negative"), help="mood to express")
    parser.add_argument(
        "--rater",
        default="simulated",
        choices=("human", "simulated"),
        help="who rates: a person at the terminal, or a panel of simulated raters (default)",
    )
    parser.add_argument("--out", required=True, type=Path, help="run directory (resumed if it holds a run)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the GA and of the simulated panel")
    parser.add_argument("--population", type=int, default=c.population, help="gestures in the population")
    parser.add_argument("--generations", type=int, default=c.max_generations, help="generation cap")
    parser.add_argument(
        "--stop", type=float, default=c.stop_fitness, help="stop at this average fitness (0-100)"
    )
    parser.add_argument("--panel", type=int, default=5, help="simulated raters in the panel")
    parser.add_argument("--noise", type=float, default=5.0, help="simulated rating noise (points, std)")
    parser.add_argument(
        "--no-rerate",
        action="store_true",
        help="rate each gesture once (the thesis re-rates the whole population every generation)",
    )
    parser.add_argument(
        "--clips",
        default="mp4",
        choices=("mp4", "rrd", "both", "none"),
        help="human rater: how each gesture is shown (files under DIR/clips)",
    )
    parser.add_argument(
        "--viewer", action="store_true", help="human rater: open each rrd clip in the rerun viewer"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Run (or resume) the evolution, then write the library and the replay."""
    from perception.io import DirectoryLock, prepare_output_dir
    from seamless_sim.errors import InvalidInputError

    if args.panel < 1:
        raise InvalidInputError(f"--panel must be >= 1, got {args.panel}")
    if args.noise < 0:
        raise InvalidInputError(f"--noise must be >= 0, got {args.noise}")
    # Before any work: the run folder must be writable, and no other evolve run may be using it.
    with DirectoryLock(prepare_output_dir(args.out), "evolve run"):
        return _run_locked(args)


def _run_locked(args: argparse.Namespace) -> int:
    import numpy as np

    from seamless_sim import evolution as E
    from seamless_sim import gestures as G
    from seamless_sim import replay
    from seamless_sim.errors import InvalidInputError, Interrupted
    config = E.EvolutionConfig(
        population=args.population,
        max_generations=args.generations,
        stop_fitness=args.stop,
        rerate=not args.no_rerate,
    )
    out: Path = args.out
    ga_seq, rater_seq = np.random.SeedSequence(args.seed).spawn(2)
    if args.rater == "simulated":
        rater = E.make_panel(args.mood, args.panel, np.random.default_rng(rater_seq), noise=args.noise)
    else:
        formats = {"mp4": ("mp4",), "rrd": ("rrd",), "both": ("mp4", "rrd"), "none": ()}[args.clips]
        rater = E.HumanRater(out / "clips", formats=formats, viewer=args.viewer)
    evaluator = G.GestureEvaluator(args.mood)
    meta = {
        "command": " ".join(sys.argv[1:]) or "evolve",
        "seed": args.seed,
        "rater": args.rater,
        "panel": args.panel if args.rater == "simulated" else None,
    }
    state = out / "state.json"
    if state.is_file():
        evo = E.Evolution.load(out, rater, evaluator, config=config)
        if evo.mood != args.mood:
            raise InvalidInputError(
                f"{out} holds a {evo.mood} run, not a {args.mood} one; pick another --out"
            )
        print(f"resuming {out} at generation {evo.generation} (average fitness {evo.average_fitness:.1f})")
    else:
        evo = E.Evolution(
            args.mood, rater, evaluator, config, rng=np.random.default_rng(ga_seq), out_dir=out, meta=meta
        )
    if args.rater == "human":
        print(f"Rate how {args.mood} each gesture looks, 0-100 (q stops; the same command resumes).")
    try:
        evo.run(progress=not args.no_progress and args.rater == "simulated")
    except KeyboardInterrupt:
        if evo.generation < 0:
            raise Interrupted(f"before the first generation was rated; nothing saved in {out}") from None
        raise Interrupted(f"generation {evo.generation} is saved in {out}; the same command resumes") from None
    except E.StopEvolution as exc:
        print(
            f"stopped ({exc}) during generation {evo.generation + 1}; generation {evo.generation} is saved "
            f"in {out}; run the same command to resume",
            file=sys.stderr,
        )
        return 0
    best = evo.ranked()[0]
    result = evaluator.evaluate(best.genome)
    rrd = replay.write_gesture_replay(
        result,
        out / "replay.rrd",
        history=evo.history,
        stop_fitness=config.stop_fitness,
        title=f"best {args.mood} gesture (id {best.id}, fitness {best.fitness:.1f})",
    )
    f = result.features
    print(
        f"{args.mood}: {evo.stop_reason} after generation {evo.generation}; "
        f"average fitness {evo.average_fitness:.1f}, best {best.fitness:.1f} (id {best.id}); "
        f"{evaluator.n_simulated} gestures simulated this session"
    )
    print(
        f"  best gesture measured: dy {f.dy:.3f} m, l2 {f.l2:.3f} m, dz {f.dz:.3f} m, "
        f"hand speed {f.speed:.3f} m/s, direction change {f.direction_change:.3f}"
    )
    print(f"wrote {out / 'gestures.json'} and {rrd}")
    evaluator.close()
    return 0
