"""``seamless-sim rollout`` (and ``experiments/rollout.py``): seeded guessing-game episodes with a policy.

Appends each episode to ``OUT/episodes.jsonl`` as it ends (so a crash loses at most the episodes in flight),
``--resume`` plays only the missing seeds, and ``summary.json`` / ``episodes.csv`` are written (atomically) at
the end. The episodes run through ``envs.rollout.run_episodes`` (vector env, serial, native or Ray).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from envs.episode import EpisodeResult, EpisodeSpec
from envs.errors import EnvError
from envs.guessing_game_joint_v0 import ACTION_JOINTS
from envs.guessing_game_v0 import GameConfig
from envs.person import PersonTraitRanges, sample_traits
from envs.policies import PICKLE_RISK, make_policy
from envs.recording import record_episode
from envs.rollout import run_episodes, summarize
from perception.errors import PerceptionError
from perception.io import DirectoryLock, prepare_output_dir, write_text
from seamless_sim import cli
from seamless_sim.errors import Interrupted, InvalidInputError, NotFoundError

HELP = "run guessing-game episodes headless with a policy and a person population; write a JSON/CSV summary"

ENV_IDS = ("Seamless/GuessingGame-v0", "Seamless/GuessingGameJoint-v0")
EPISODES_LOG = "episodes.jsonl"  # one finished episode per line, appended (and fsynced) as each one ends
RUN_FILE = "run.json"  # the settings that determine the episodes, to check a --resume against
# Written from the log at the end: episodes.csv first, summary.json last, so that a summary.json beside an
# episodes.csv always belongs to it. Both are removed before a run plays anything.
RESULT_FILES = ("summary.json", "episodes.csv")
# Arguments that change how a run executes or what it records, not which episodes it plays (``verbose`` and
# ``command`` come from the ``seamless-sim`` parser). ``workers`` and ``mode`` are kept in the summary's ``run``.
_RUN_CONTROL = ("workers", "mode", "address", "processes", "quiet", "out", "resume", "overwrite", "video", "rrd",
                "verbose", "command", "trust_pickle")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``seamless-sim rollout`` / ``experiments/rollout.py``."""
    parser.add_argument("--episodes", type=int, default=20, help="number of episodes (seeds seed .. seed+N-1)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument("--policy", default="thesis", metavar="POLICY",
                        help="thesis, random, MODULE:CALLABLE (a class is instantiated per episode, given action_space, seed, rng if it takes them; a function "
                             "or object is called as policy(obs, info) -> action), ppo:POLICY.json (a learned policy in the safe "
                             "format: JSON config + weights-only .pt), or sb3:ALGO:MODEL.zip (a saved Stable-Baselines3 "
                             "model, e.g. sb3:PPO:ppo_game.zip; needs --trust-pickle)")  # fmt: skip
    parser.add_argument("--trust-pickle", action="store_true",
                        help=f"allow an sb3:ALGO:MODEL.zip policy. Risk: {PICKLE_RISK}; use it only for files you "
                             "made or trust")  # fmt: skip
    parser.add_argument("--env", default=ENV_IDS[0], help=f"environment id: {', '.join(ENV_IDS)}")
    parser.add_argument("--workers", type=int, default=0,
                        help="vector-env workers, or Ray actors with --mode ray (0: one per core of the machine / cluster)")  # fmt: skip
    parser.add_argument("--mode", choices=("async", "sync", "native", "serial", "ray"), default="async",
                        help="async: AsyncVectorEnv (one process per worker); sync: SyncVectorEnv; native: the native "
                             "vector env, --workers games (0: up to 16 per process; same episodes); serial: one env; "
                             "ray: Ray tasks (pip install 'seamless-sim[ray]'), see --address")  # fmt: skip
    parser.add_argument("--processes", type=int, default=1,
                        help="with --mode native: processes the games are spread over (one per free core; the same "
                             "episodes)")  # fmt: skip
    parser.add_argument("--address", default=None,
                        help="with --mode ray: the cluster to join (auto, HOST:6379, ray://HOST:10001); "
                             "default: start a local one")  # fmt: skip
    parser.add_argument("--preference", type=float, default=None,
                        help="fix the persons' preference weight (0 = no preference, 1 = full)")  # fmt: skip
    parser.add_argument("--expressiveness", type=float, nargs=2, default=None, metavar=("LO", "HI"))
    parser.add_argument("--noise", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                        help="Kinect joint noise range [m]")  # fmt: skip
    parser.add_argument("--face-scores", action="store_true",
                        help="persons give FER scores directly (skip face images and the CNN: faster)")  # fmt: skip
    parser.add_argument("--no-body", action="store_true", help="perceive without the body channel")
    parser.add_argument("--no-face", action="store_true", help="perceive without the face channel")
    parser.add_argument("--scoring", choices=("zero_sum", "hovered"), default="zero_sum")
    parser.add_argument("--video", type=int, nargs="*", default=[], metavar="SEED",
                        help="episodes (seeds of this run) to save as .mp4")
    parser.add_argument("--rrd", type=int, nargs="*", default=[], metavar="SEED",
                        help="episodes (seeds of this run) to save as .rrd")
    parser.add_argument("--out", type=Path, default=Path("out/rollout"), help="output directory")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true",
                       help=f"finish the run in --out: keep its finished episodes ({EPISODES_LOG}), play the rest")  # fmt: skip
    again.add_argument("--overwrite", action="store_true", help="replace the results of an earlier run in --out")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def specs_from_args(args: argparse.Namespace) -> list[EpisodeSpec]:
    """The episode specs an argument namespace asks for."""
    if args.episodes < 1:
        raise InvalidInputError(f"--episodes must be >= 1, got {args.episodes}")
    if args.seed < 0:
        raise InvalidInputError(f"--seed must be >= 0 (a Gymnasium seed), got {args.seed}")
    if args.env not in ENV_IDS:
        raise NotFoundError("environment", args.env, ENV_IDS)
    ranges: dict[str, tuple[float, float]] = {}
    if args.preference is not None:
        if not 0.0 <= args.preference <= 1.0:
            raise InvalidInputError(f"--preference must be in [0, 1], got {args.preference}")
        ranges["preference"] = (args.preference, args.preference)
    if args.expressiveness is not None:
        ranges["expressiveness"] = tuple(args.expressiveness)
    if args.noise is not None:
        ranges["noise_std"] = tuple(args.noise)
    person_ranges = PersonTraitRanges(**ranges)
    _check_ranges(ranges)
    if args.no_body and args.no_face:
        raise InvalidInputError("--no-body and --no-face together leave the robot no perception channel; drop one")
    kwargs: dict[str, Any] = {
        "person_ranges": person_ranges,
        "face_images": not args.face_scores,
        "use_body": not args.no_body,
        "use_face": not args.no_face,
    }
    if args.env == "Seamless/GuessingGame-v0":
        kwargs["config"] = GameConfig(scoring=args.scoring)
    policy_kwargs = {"trust_pickle": True} if getattr(args, "trust_pickle", False) else {}
    return [EpisodeSpec(seed=args.seed + i, policy=args.policy, env_id=args.env, env_kwargs=kwargs,
                        policy_kwargs=dict(policy_kwargs)) for i in range(args.episodes)]  # fmt: skip


_FLAGS = {"expressiveness": "--expressiveness", "noise_std": "--noise", "preference": "--preference"}


def _check_ranges(given: dict[str, tuple[float, float]]) -> None:
    """Refuse a trait range no person can be drawn from, here rather than in the env's worker processes."""
    for name, (lo, hi) in given.items():
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise InvalidInputError(f"{_FLAGS[name]} {lo:g} {hi:g}: LO and HI must be finite numbers with LO <= HI")
    for name, (lo, hi) in given.items():
        for end in (lo, hi):  # the range's ends are the extreme persons: both must be valid traits
            try:
                sample_traits(np.random.default_rng(0), PersonTraitRanges(**{name: (end, end)}))
            except (EnvError, PerceptionError, ValueError) as exc:
                raise InvalidInputError(f"{_FLAGS[name]} {lo:g} {hi:g}: {exc}") from None


def _action_space(env_id: str) -> Any:
    """The action space of a registered id, without building the env."""
    if env_id == "Seamless/GuessingGameJoint-v0":
        return spaces.Box(-1.0, 1.0, (len(ACTION_JOINTS),), np.float32)
    return spaces.Discrete(3)


def _settings(args: argparse.Namespace) -> dict[str, Any]:
    """The arguments that determine the episodes (JSON-ready)."""
    return {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()
            if k not in _RUN_CONTROL and not k.startswith("_")}  # fmt: skip


def _result_from_dict(d: dict[str, Any]) -> EpisodeResult:
    return EpisodeResult(**{f.name: d[f.name] for f in fields(EpisodeResult)})


def _read_log(path: Path) -> list[EpisodeResult]:
    """Finished episodes of an earlier run; a last line cut short by a crash is dropped (and cut off the file)."""
    if not path.is_file():
        return []
    raw = path.read_bytes()
    complete = raw[: raw.rfind(b"\n") + 1]  # a line without its newline was being written when the run died
    results: list[EpisodeResult] = []
    for lineno, line in enumerate(complete.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            results.append(_result_from_dict(json.loads(line)))
        except (ValueError, KeyError, TypeError) as exc:
            raise InvalidInputError(f"{path}:{lineno}: not an episode record ({exc})") from None
    if len(complete) < len(raw):
        with open(path, "r+b") as fh:
            fh.truncate(len(complete))
    return results


def _prepare_out(args: argparse.Namespace, settings: dict[str, Any]) -> dict[int, EpisodeResult]:
    """Check ``--out`` before any episode runs; returns the episodes already finished there (``--resume``)."""
    out = prepare_output_dir(args.out)
    log, run_file = out / EPISODES_LOG, out / RUN_FILE
    earlier = log.exists() or run_file.exists() or (out / "summary.json").exists()
    done: dict[int, EpisodeResult] = {}
    if args.resume and run_file.is_file():
        try:
            saved = json.loads(run_file.read_text())["settings"]
        except (ValueError, KeyError, TypeError) as exc:
            raise InvalidInputError(f"{run_file}: not a rollout run file ({exc})") from None
        diff = sorted(k for k in set(saved) | set(settings) if saved.get(k) != settings.get(k))
        if diff:
            changes = ", ".join(f"--{k.replace('_', '-')} {saved.get(k)!r} -> {settings.get(k)!r}" for k in diff)
            raise InvalidInputError(f"{out} holds a run with other settings ({changes}); resume with the same ones")
        done = {r.seed: r for r in _read_log(log)}
    elif args.resume:
        if earlier:
            raise InvalidInputError(f"{out} holds results but no {RUN_FILE}; it cannot be resumed (use --overwrite)")
    elif earlier and not args.overwrite:
        raise InvalidInputError(f"{out} already holds a rollout; pass --resume to finish it, --overwrite to "
                                "replace it, or pick another --out")  # fmt: skip
    # From here on the folder's summary and table are out of date (they are written again at the end); the
    # summary goes first, so that no moment shows a summary beside a log it does not describe.
    for name in RESULT_FILES:
        (out / name).unlink(missing_ok=True)
    if not args.resume:
        log.unlink(missing_ok=True)
    write_text(run_file, json.dumps({"settings": settings}, indent=2, default=str) + "\n")
    return done


def _write_results(out: Path, results: Sequence[EpisodeResult], summary: dict[str, Any]) -> None:
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    trait_names = sorted(results[0].traits)
    w.writerow([f.name for f in fields(EpisodeResult) if f.name != "traits"] + trait_names)
    for r in results:
        row = asdict(r)
        traits = row.pop("traits")
        w.writerow(list(row.values()) + [traits[t] for t in trait_names])
    write_text(out / "episodes.csv", buf.getvalue())
    write_text(out / "summary.json", json.dumps(summary, indent=2, default=str) + "\n")  # last: the set is complete


def run(args: argparse.Namespace) -> int:
    """Run the rollouts, saving each episode as it ends; then write the summary and the table."""
    if args.address is not None and args.mode != "ray":
        raise InvalidInputError(f"--address {args.address} joins a Ray cluster: it needs --mode ray")
    if args.workers < 0:
        raise InvalidInputError(f"--workers {args.workers}: must be >= 0 (0: one per core)")
    if args.processes < 1:
        raise InvalidInputError(f"--processes {args.processes}: must be >= 1")
    if args.processes > 1 and args.mode != "native":
        raise InvalidInputError(f"--processes {args.processes} spreads the native vector env over processes: it "
                                "needs --mode native")  # fmt: skip
    specs = specs_from_args(args)
    for flag, seeds in (("--video", args.video), ("--rrd", args.rrd)):
        outside = sorted(set(seeds) - {s.seed for s in specs})
        if outside:
            raise InvalidInputError(f"{flag} {' '.join(map(str, outside))}: not a seed of this run (seeds "
                                    f"{specs[0].seed}..{specs[-1].seed})")  # fmt: skip
    # A bad --policy fails now, not in the first episode.
    make_policy(args.policy, seed=args.seed, action_space=_action_space(args.env), **specs[0].policy_kwargs)
    settings = _settings(args)
    lock = DirectoryLock(prepare_output_dir(args.out), "rollout")  # a concurrent run or --resume on --out refuses
    try:
        return _run_locked(args, specs, settings)
    finally:
        lock.release()


def _run_locked(args: argparse.Namespace, specs: list[EpisodeSpec], settings: dict[str, Any]) -> int:
    done = _prepare_out(args, settings)
    out: Path = args.out
    wanted = {s.seed for s in specs}
    done = {seed: r for seed, r in done.items() if seed in wanted}
    todo = [s for s in specs if s.seed not in done]
    if done:
        print(f"resuming {out}: {len(done)} of {len(specs)} episodes already finished")
    t0 = time.perf_counter()
    new: list[EpisodeResult] = []
    with open(out / EPISODES_LOG, "a", encoding="utf-8") as log:

        def save(i: int, result: EpisodeResult) -> None:
            log.write(json.dumps(asdict(result)) + "\n")
            log.flush()
            os.fsync(log.fileno())
            done[result.seed] = result
            new.append(result)

        try:
            run_episodes(todo, workers=args.workers, mode=args.mode, progress=not args.quiet, on_result=save,
                         address=args.address, processes=args.processes)  # fmt: skip
        except KeyboardInterrupt:
            raise Interrupted(f"{len(done)} of {len(specs)} episodes saved in {out}; the same command with "
                              "--resume finishes the run") from None  # fmt: skip
    wall = time.perf_counter() - t0
    results = [done[s.seed] for s in specs]
    summary = summarize(results)
    # Timing covers the episodes this invocation played (all of them, unless it resumed a run).
    summary["wall_time_s"] = wall
    summary["real_time_factor"] = sum(r.game_time for r in new) / wall if new else None
    summary["config"] = settings
    summary["run"] = {"workers": args.workers, "mode": args.mode, "address": args.address,
                      "processes": args.processes}  # fmt: skip
    _write_results(out, results, summary)
    for seed in sorted(set(args.video) | set(args.rrd)):
        spec = next(s for s in specs if s.seed == seed)
        _, paths = record_episode(spec, out, video=seed in args.video, rrd=seed in args.rrd)
        for p in paths:
            print(f"wrote {p}")
    lo, hi = summary["success_ci95"]
    print(f"{summary['episodes']} episodes, policy {args.policy}: success {100 * summary['success_rate']:.1f} % "
          f"(95 % CI {100 * lo:.1f}-{100 * hi:.1f}), outcomes {summary['outcomes']}, truncated {summary['truncated']}")  # fmt: skip
    if summary["decision_time_mean_s"] is not None:
        print(f"decision time: mean {summary['decision_time_mean_s']:.1f} s, median "
              f"{summary['decision_time_median_s']:.1f} s, 90th percentile {summary['decision_time_p90_s']:.1f} s")  # fmt: skip
    speed = f" (x{summary['real_time_factor']:.1f} real time)" if new else ""
    print(f"{wall:.1f} s wall for {sum(r.game_time for r in new):.0f} s of game time{speed}; wrote "
          f"{out / 'summary.json'}, {out / 'episodes.csv'}")  # fmt: skip
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``experiments/rollout.py`` (errors and Ctrl-C as in the ``seamless-sim`` command line)."""
    return cli.main(["rollout", *(sys.argv[1:] if argv is None else argv)])
